//! A colour as settings write it: one number for grey, or `[r, g, b]`.

use glam::Vec3;
use serde::de::{self, Deserializer, SeqAccess, Visitor};
use serde::{Deserialize, Serialize, Serializer};
use std::fmt;

/// A linear RGB colour.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Rgb(pub Vec3);

impl Rgb {
    /// The same value in every channel.
    pub fn grey(v: f32) -> Rgb {
        Rgb(Vec3::splat(v))
    }

    /// `r,g,b` or one grey number, as the command line writes colours.
    pub fn parse(text: &str) -> Result<Rgb, String> {
        let parts: Vec<&str> = text.split(',').map(str::trim).collect();
        let number = |p: &str| {
            p.parse::<f32>()
                .map_err(|_| format!("'{p}' in '{text}' is not a number"))
        };
        match parts.as_slice() {
            [g] => Ok(Rgb::grey(number(g)?)),
            [r, g, b] => Ok(Rgb(Vec3::new(number(r)?, number(g)?, number(b)?))),
            _ => Err(format!("'{text}' is not a colour: one grey number or R,G,B")),
        }
    }
}

impl From<Vec3> for Rgb {
    fn from(v: Vec3) -> Rgb {
        Rgb(v)
    }
}

impl Serialize for Rgb {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        self.0.to_array().serialize(s)
    }
}

impl<'de> Deserialize<'de> for Rgb {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        number_or_triple(d).map(|c| Rgb(Vec3::from(c)))
    }
}

/// A number, or a list of three: what colours and scales accept.
pub(crate) fn number_or_triple<'de, D: Deserializer<'de>>(d: D) -> Result<[f32; 3], D::Error> {
    struct V;
    impl<'de> Visitor<'de> for V {
        type Value = [f32; 3];
        fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
            f.write_str("a number or [r, g, b]")
        }
        fn visit_f64<E: de::Error>(self, v: f64) -> Result<[f32; 3], E> {
            Ok([v as f32; 3])
        }
        fn visit_i64<E: de::Error>(self, v: i64) -> Result<[f32; 3], E> {
            Ok([v as f32; 3])
        }
        fn visit_u64<E: de::Error>(self, v: u64) -> Result<[f32; 3], E> {
            Ok([v as f32; 3])
        }
        fn visit_seq<A: SeqAccess<'de>>(self, mut seq: A) -> Result<[f32; 3], A::Error> {
            let mut out = [0.0; 3];
            for (k, slot) in out.iter_mut().enumerate() {
                *slot = seq
                    .next_element::<f32>()?
                    .ok_or_else(|| de::Error::invalid_length(k, &"three numbers"))?;
            }
            if seq.next_element::<de::IgnoredAny>()?.is_some() {
                return Err(de::Error::invalid_length(4, &"three numbers"));
            }
            Ok(out)
        }
    }
    d.deserialize_any(V)
}
