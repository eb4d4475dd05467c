//! The options of an MTL texture statement (`map_Kd -s 2 2 1 -clamp on wood.png`), as the
//! Wavefront MTL specification defines them. The ones that change the picture are kept:
//! `-s` and `-o` (scale and offset of the texture coordinates), `-clamp`, `-mm` (base and gain
//! of the values) and `-imfchan` (the channel a scalar map reads); `-bm` is kept for bump maps.
//! The rest (`-blendu`, `-blendv`, `-type`, `-texres`, `-boost`, `-cc`, `-t`, `-colorspace`) are
//! parsed so that the file name is right, and named in `ignored` for a notice.

pub use crate::scene::Channel;
use crate::scene::{TextureRef, Wrap};
use glam::{Affine2, Vec2};

/// A texture statement's options.
#[derive(Clone, Debug, PartialEq)]
pub struct MapOptions {
    /// `-clamp`, `-mm` and `-imfchan`: how the map is read, as the material will read it (its
    /// `image` and transform are set when the file is bound, [`MapOptions::texture`]).
    pub lookup: TextureRef,
    /// `-s`: texture coordinates are multiplied by this, then `offset` is added.
    pub scale: Vec2,
    /// `-o`.
    pub offset: Vec2,
    /// `-bm`: the bump multiplier (for bump maps).
    pub bump: f32,
    /// Options given that are outside this renderer's model, as written (`-blendu`).
    pub ignored: Vec<&'static str>,
}

impl Default for MapOptions {
    fn default() -> Self {
        Self {
            lookup: TextureRef::plain(0),
            scale: Vec2::ONE,
            offset: Vec2::ZERO,
            bump: 1.0,
            ignored: Vec::new(),
        }
    }
}

impl MapOptions {
    /// How a material reads image `image` under these options.
    pub fn texture(&self, image: u32) -> TextureRef {
        TextureRef {
            image,
            transform: Affine2::from_scale_angle_translation(self.scale, 0.0, self.offset),
            ..self.lookup
        }
    }
}

/// The options that take arguments, with how many: (name, fewest, most). Numbers are parsed
/// greedily up to `most`.
const OPTIONS: &[(&str, usize, usize)] = &[
    ("-s", 1, 3),
    ("-o", 1, 3),
    ("-t", 1, 3),
    ("-mm", 1, 2),
    ("-bm", 1, 1),
    ("-clamp", 1, 1),
    ("-imfchan", 1, 1),
    ("-blendu", 1, 1),
    ("-blendv", 1, 1),
    ("-type", 1, 1),
    ("-texres", 1, 1),
    ("-boost", 1, 1),
    ("-cc", 1, 1),
    ("-colorspace", 1, 1),
];

/// A texture statement's file and options: the file is what is left after the options, with
/// `\` made `/`; it may hold spaces. `Err` names an option whose value is not what the
/// specification allows, or says the file name is missing.
pub fn parse_map_statement(rest: &str) -> Result<(String, MapOptions), String> {
    let mut s = rest;
    let mut o = MapOptions::default();
    loop {
        let (word, after) = split_word(s);
        let Some(&(name, fewest, most)) = OPTIONS.iter().find(|(n, _, _)| *n == word) else {
            break;
        };
        let mut args: Vec<&str> = Vec::new();
        let mut probe = after;
        while args.len() < most {
            let (w, next) = split_word(probe);
            let numeric = w.parse::<f32>().is_ok();
            if w.is_empty() || (args.len() >= fewest && !numeric) {
                break;
            }
            args.push(w);
            probe = next;
        }
        if args.len() < fewest {
            return Err(format!("{name} needs a value"));
        }
        s = probe;
        apply(&mut o, name, &args)?;
    }
    let file = s.trim().replace('\\', "/");
    if file.is_empty() {
        return Err("no file name".into());
    }
    Ok((file, o))
}

fn apply(o: &mut MapOptions, name: &'static str, args: &[&str]) -> Result<(), String> {
    let numbers = || -> Result<Vec<f32>, String> {
        args.iter()
            .map(|a| {
                a.parse::<f32>()
                    .ok()
                    .filter(|x| x.is_finite())
                    .ok_or_else(|| format!("{name} needs numbers, got '{a}'"))
            })
            .collect()
    };
    match name {
        "-s" | "-o" => {
            let v = numbers()?;
            // One number applies to u; v takes the second when given (the third, w, is for 3D
            // textures).
            let uv = Vec2::new(v[0], v.get(1).copied().unwrap_or(if name == "-s" { 1.0 } else { 0.0 }));
            if name == "-s" {
                o.scale = uv;
            } else {
                o.offset = uv;
            }
        }
        "-mm" => {
            let v = numbers()?;
            o.lookup.base = v[0];
            o.lookup.gain = v.get(1).copied().unwrap_or(1.0);
        }
        "-bm" => o.bump = numbers()?[0],
        "-clamp" => {
            o.lookup.wrap = match args[0].to_ascii_lowercase().as_str() {
                "on" => [Wrap::Clamp; 2],
                "off" => [Wrap::Repeat; 2],
                other => return Err(format!("-clamp takes on or off, got '{other}'")),
            }
        }
        "-imfchan" => {
            o.lookup.channel = match args[0] {
                "r" => Channel::R,
                "g" => Channel::G,
                "b" => Channel::B,
                "m" => Channel::Matte,
                "l" => Channel::Luminance,
                "z" => return Err("-imfchan z (depth) is not a channel of an image whitted reads".into()),
                other => return Err(format!("-imfchan takes r, g, b, m, l or z, got '{other}'")),
            }
        }
        _ => {
            if !o.ignored.contains(&name) {
                o.ignored.push(name);
            }
        }
    }
    Ok(())
}

/// The first word of `s` and what follows it.
fn split_word(s: &str) -> (&str, &str) {
    let s = s.trim_start();
    let end = s.find(char::is_whitespace).unwrap_or(s.len());
    (&s[..end], &s[end..])
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_option_is_parsed_and_the_file_is_what_is_left() {
        let (file, o) = parse_map_statement(
            "-s 2 3 1 -o 0.5 0.25 0 -clamp on -mm 0.1 0.8 -imfchan g -bm 0.5 -blendu off -blendv off \
             -type sphere -texres 512 -boost 1.5 -cc on -t 0.1 0.1 -colorspace sRGB maps\\wood grain.png",
        )
        .unwrap();
        assert_eq!(file, "maps/wood grain.png");
        assert_eq!((o.scale, o.offset), (Vec2::new(2.0, 3.0), Vec2::new(0.5, 0.25)));
        assert_eq!(o.lookup.wrap, [Wrap::Clamp; 2]);
        assert_eq!(
            (o.lookup.base, o.lookup.gain, o.lookup.channel, o.bump),
            (0.1, 0.8, Channel::G, 0.5)
        );
        assert_eq!(
            o.ignored,
            [
                "-blendu",
                "-blendv",
                "-type",
                "-texres",
                "-boost",
                "-cc",
                "-t",
                "-colorspace"
            ]
        );
    }

    #[test]
    fn short_forms_and_defaults() {
        let (file, o) = parse_map_statement("-s 4 tex.png").unwrap();
        assert_eq!((file.as_str(), o.scale), ("tex.png", Vec2::new(4.0, 1.0)));
        let (_, o) = parse_map_statement("-mm 0.2 a.png").unwrap();
        assert_eq!((o.lookup.base, o.lookup.gain), (0.2, 1.0));
        let (file, o) = parse_map_statement("plain.png").unwrap();
        assert_eq!((file.as_str(), o), ("plain.png", MapOptions::default()));
        // A file whose name is a number still counts as the file once the option has its value.
        assert_eq!(parse_map_statement("-bm 1 2.png").unwrap().0, "2.png");
    }

    #[test]
    fn bad_values_are_refused_by_name() {
        for (text, want) in [
            ("-clamp maybe t.png", "-clamp takes on or off"),
            ("-imfchan q t.png", "-imfchan takes"),
            ("-s x t.png", "-s needs numbers"),
            ("-s", "-s needs a value"),
            ("-clamp on", "no file name"),
        ] {
            let e = parse_map_statement(text).unwrap_err();
            assert!(e.contains(want), "{text}: {e}");
        }
    }
}
