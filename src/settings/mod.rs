//! How an image is rendered, beyond the scene's contents: one [`RenderSettings`] that the
//! scene file's `[render]` table, a job's manifest and the command line all set, key for key,
//! through [`SettingsLayer`]s resolved in one place ([`RenderSettings::resolve`]). Each key is
//! declared once, below: its type, its default, its check and its documentation, from which the
//! reference tables are tested (docs/ARCHITECTURE.md, "Settings").

mod aov;
mod backend;
mod edits;
mod exr;
mod png;
mod reference;
mod rgb;
mod texture_filter;

pub use aov::{Aov, AovSet};
pub use backend::Backend;
pub use edits::SceneEdits;
pub use exr::ExrCompression;
pub use png::PngCompression;
pub use reference::reference_table;
pub(crate) use rgb::number_or_triple;
pub use rgb::Rgb;
pub use texture_filter::TextureFilter;

use glam::Vec3;
use serde::{Deserialize, Serialize};

/// Largest image side accepted, in pixels.
pub const MAX_IMAGE_SIDE: u32 = 65535;
/// Most samples per pixel accepted.
pub const MAX_SAMPLES: u32 = 65536;
/// Deepest recursion accepted (each level is a stack frame of the integrator).
pub const MAX_DEPTH: u32 = 64;
/// Largest exposure, in stops either way: 2^64 keeps every pixel a finite float.
pub const MAX_EXPOSURE: f32 = 64.0;

/// One settings key, for reference tables and their tests.
#[derive(Clone, Copy, Debug)]
pub struct Key {
    /// Its name in the scene file and the manifest; the flag is `--` and the name with `-`.
    pub name: &'static str,
    /// What it does.
    pub doc: &'static str,
}

impl Key {
    /// The command-line flag that sets it.
    pub fn flag(&self) -> String {
        format!("--{}", self.name.replace('_', "-"))
    }
}

/// A key present in a layer is set, even to `null` (an `Option` key set to none).
fn set<'de, D: serde::Deserializer<'de>, T: Deserialize<'de>>(d: D) -> Result<Option<T>, D::Error> {
    T::deserialize(d).map(Some)
}

/// Declares every key once: [`RenderSettings`] holds each, [`SettingsLayer`] may set each,
/// [`KEYS`] lists them, and each value passes its check wherever it comes from.
macro_rules! settings {
    ($( $(#[doc = $doc:literal])+ $name:ident: $ty:ty = $default:expr, check $check:expr; )+) => {
        /// How an image is rendered. `Default` is the one table of defaults.
        #[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
        #[serde(default, deny_unknown_fields)]
        pub struct RenderSettings {
            $( $(#[doc = $doc])+ pub $name: $ty, )+
        }

        impl Default for RenderSettings {
            fn default() -> Self {
                Self { $( $name: $default, )+ }
            }
        }

        /// What one source (the scene file, a manifest, the command line) says about the
        /// settings: each key it sets, and nothing for the others.
        #[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
        #[serde(deny_unknown_fields)]
        pub struct SettingsLayer {
            $(
                $(#[doc = $doc])+
                #[serde(default, skip_serializing_if = "Option::is_none", deserialize_with = "set")]
                pub $name: Option<$ty>,
            )+
        }

        impl SettingsLayer {
            /// Checks every value it sets; the message names the key.
            pub fn check(&self) -> Result<(), String> {
                $( if let Some(v) = &self.$name { ($check)(stringify!($name), v)?; } )+
                Ok(())
            }

            /// Sets each key it has in `s`.
            fn lay_over(&self, s: &mut RenderSettings) {
                $( if let Some(v) = &self.$name { s.$name = v.clone(); } )+
            }

            /// This layer with `over`'s keys laid on it.
            pub fn with(&self, over: &SettingsLayer) -> SettingsLayer {
                SettingsLayer { $( $name: over.$name.clone().or_else(|| self.$name.clone()), )+ }
            }

            /// Every key set: what a manifest records.
            pub fn complete(s: &RenderSettings) -> SettingsLayer {
                SettingsLayer { $( $name: Some(s.$name.clone()), )+ }
            }
        }

        /// Every key, in declaration order.
        pub const KEYS: &[Key] = &[ $( Key { name: stringify!($name), doc: concat!($($doc),+) }, )+ ];
    };
}

settings! {
    /// Image width in pixels.
    width: u32 = 640, check check::side;
    /// Image height in pixels.
    height: u32 = 480, check check::side;
    /// Samples per pixel: a stratified jittered grid, 1 = the pixel centre.
    samples: u32 = 1, check check::samples;
    /// Specular bounces after the primary hit, 0 = local shading only.
    max_depth: u32 = 5, check check::depth;
    /// Colour of rays that leave the scene.
    background: Rgb = Rgb(Vec3::ZERO), check check::colour;
    /// Ambient light `Ia`.
    ambient: Rgb = Rgb(Vec3::splat(0.1)), check check::colour;
    /// Whitted's adaptive supersampling instead of `samples`: refine pixels whose corners
    /// differ by more than this in any channel.
    adaptive: Option<f32> = None, check check::threshold;
    /// Picks the jitter pattern: any number gives a different, equally good one.
    seed: u32 = 0, check check::any;
    /// Exposure in stops: the image is scaled by 2^stops before it is written.
    exposure: f32 = 0.0, check check::stops;
    /// Extra EXR channels: depth (Z), normal (N.X N.Y N.Z), albedo (albedo.R/G/B).
    aovs: AovSet = AovSet::NONE, check check::any;
    /// Write EXR colour as half floats instead of 32-bit floats.
    half: bool = false, check check::any;
    /// Write coverage as alpha: RGBA PNG (straight colour), an `A` channel in EXR (colour
    /// premultiplied); rays that leave the scene from the camera add no colour.
    alpha: bool = false, check check::any;
    /// How hard a PNG is compressed: fast, default or best (the same picture; smaller files,
    /// slower to write).
    png_compression: PngCompression = PngCompression::Fast, check check::any;
    /// How an EXR is compressed: none, rle, zips, zip or piz (all lossless; smaller files,
    /// slower to write).
    exr_compression: ExrCompression = ExrCompression::Rle, check check::any;
    /// How image textures and the checker are filtered over each pixel's footprint: ewa,
    /// trilinear, bilinear (no footprint) or nearest.
    texture_filter: TextureFilter = TextureFilter::Ewa, check check::any;
    /// The intersection backend: embree when built in, else native.
    backend: Backend = Backend::default_available(), check check::any;
}

impl RenderSettings {
    /// The settings of `layers`, lowest first: defaults < scene file < job manifest < command
    /// line. Each layer's values are checked and set what they name; a layer above the first
    /// that gives only one side of the image keeps the aspect ratio of what lies below it (the
    /// first lies on the defaults, which are no picture's shape).
    pub fn resolve(layers: &[&SettingsLayer]) -> Result<RenderSettings, String> {
        let mut s = RenderSettings::default();
        for (k, layer) in layers.iter().enumerate() {
            layer.check()?;
            let (w0, h0) = (s.width.max(1) as f64, s.height.max(1) as f64);
            layer.lay_over(&mut s);
            // The other side at the aspect below, refused (not clamped) out of range.
            let keep = |given: &str, side: u32, other: &str, ratio: f64| {
                let v = (side as f64 * ratio).round().max(1.0);
                if v > MAX_IMAGE_SIDE as f64 {
                    return Err(format!(
                        "{given} {side} at the scene's aspect ratio makes the {other} {v}, more than {MAX_IMAGE_SIDE}; give both"
                    ));
                }
                Ok(v as u32)
            };
            match (k > 0, layer.width, layer.height) {
                (true, Some(w), None) => s.height = keep("width", w, "height", h0 / w0)?,
                (true, None, Some(h)) => s.width = keep("height", h, "width", w0 / h0)?,
                _ => {}
            }
        }
        Ok(s)
    }

    /// The samples a pixel takes, for messages: the grid's, or none with `adaptive`.
    pub fn sampling(&self) -> String {
        match self.adaptive {
            Some(t) => format!("adaptive threshold {t}"),
            None if self.samples == 1 => "1 sample per pixel".into(),
            None => format!("{} samples per pixel", self.samples),
        }
    }
}

/// The checks of the keys' values; each message names the key. The command line's parsers call
/// the same functions, so a value is refused with the same words wherever it is written.
pub mod check {
    use super::*;

    fn range(key: &str, v: u32, lo: u32, hi: u32) -> Result<(), String> {
        if (lo..=hi).contains(&v) {
            Ok(())
        } else {
            Err(format!("{key} must be from {lo} to {hi}, got {v}"))
        }
    }

    /// An image side, 1 to [`MAX_IMAGE_SIDE`].
    pub fn side(key: &str, v: &u32) -> Result<(), String> {
        range(key, *v, 1, MAX_IMAGE_SIDE)
    }

    /// Samples per pixel, 1 to [`MAX_SAMPLES`].
    pub fn samples(key: &str, v: &u32) -> Result<(), String> {
        range(key, *v, 1, MAX_SAMPLES)
    }

    /// Bounces, 0 to [`MAX_DEPTH`].
    pub fn depth(key: &str, v: &u32) -> Result<(), String> {
        range(key, *v, 0, MAX_DEPTH)
    }

    /// A colour: finite and non-negative.
    pub fn colour(key: &str, c: &Rgb) -> Result<(), String> {
        let x = c.0;
        if !x.is_finite() || x.min_element() < 0.0 {
            return Err(format!(
                "{key} must be finite and non-negative, got [{}, {}, {}]",
                x.x, x.y, x.z
            ));
        }
        Ok(())
    }

    /// An adaptive threshold: finite and at least 0.
    pub fn threshold(key: &str, t: &Option<f32>) -> Result<(), String> {
        match t {
            Some(t) if !t.is_finite() => Err(format!("{key} {t} is not a finite number")),
            Some(t) if *t < 0.0 => Err(format!("{key} {t} is negative; it must be at least 0")),
            _ => Ok(()),
        }
    }

    /// Stops of exposure whose scale, 2^stops, keeps every pixel a finite float.
    pub fn stops(key: &str, v: &f32) -> Result<(), String> {
        if !v.is_finite() {
            return Err(format!("{key} {v} is not a finite number"));
        }
        if v.abs() > MAX_EXPOSURE {
            return Err(format!(
                "{key} {v} is outside -{MAX_EXPOSURE} to {MAX_EXPOSURE} stops (2^stops would overflow the image's values)"
            ));
        }
        Ok(())
    }

    /// Every value of the type is fine.
    pub fn any<T>(_key: &str, _v: &T) -> Result<(), String> {
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn keys_are_the_serialized_fields() {
        let json = serde_json::to_value(RenderSettings::default()).unwrap();
        let fields: Vec<&str> = json.as_object().unwrap().keys().map(String::as_str).collect();
        let mut keys: Vec<&str> = KEYS.iter().map(|k| k.name).collect();
        let mut sorted = fields.clone();
        sorted.sort_unstable();
        keys.sort_unstable();
        assert_eq!(sorted, keys);
        let layer = SettingsLayer::complete(&RenderSettings::default());
        let set = serde_json::to_value(&layer).unwrap();
        assert_eq!(
            set.as_object().unwrap().len(),
            KEYS.len(),
            "a complete layer sets every key"
        );
    }

    #[test]
    fn layers_resolve_in_order_and_one_side_keeps_the_aspect() {
        let scene = SettingsLayer {
            width: Some(400),
            samples: Some(4),
            ..Default::default()
        };
        // On the defaults, a width alone leaves the default height.
        let s = RenderSettings::resolve(&[&scene]).unwrap();
        assert_eq!((s.width, s.height, s.samples), (400, 480, 4));
        let cli = SettingsLayer {
            width: Some(200),
            max_depth: Some(0),
            ..Default::default()
        };
        let s = RenderSettings::resolve(&[&scene, &cli]).unwrap();
        assert_eq!((s.width, s.height, s.samples, s.max_depth), (200, 240, 4, 0));
        let manifest = SettingsLayer::complete(&s);
        let again = RenderSettings::resolve(&[&scene, &manifest, &SettingsLayer::default()]).unwrap();
        // A side that the aspect would take out of range is refused, not clamped.
        let wide = SettingsLayer {
            width: Some(400),
            height: Some(100),
            ..Default::default()
        };
        let tall = SettingsLayer {
            height: Some(60000),
            ..Default::default()
        };
        let e = RenderSettings::resolve(&[&wide, &tall]).unwrap_err();
        assert_eq!(
            e,
            "height 60000 at the scene's aspect ratio makes the width 240000, more than 65535; give both"
        );
        assert_eq!(again, s, "a complete layer is the settings it records");
        // Through JSON, as a manifest keeps it: "adaptive": null still says "not adaptive".
        let adaptive_scene = SettingsLayer {
            adaptive: Some(Some(0.1)),
            ..Default::default()
        };
        let json: SettingsLayer = serde_json::from_str(&serde_json::to_string(&manifest).unwrap()).unwrap();
        assert_eq!(json, manifest);
        assert_eq!(
            RenderSettings::resolve(&[&adaptive_scene, &json]).unwrap().adaptive,
            None
        );
    }

    #[test]
    fn every_layer_is_checked_with_the_keys_name() {
        let bad = SettingsLayer {
            samples: Some(0),
            ..Default::default()
        };
        let e = RenderSettings::resolve(&[&SettingsLayer::default(), &bad]).unwrap_err();
        assert_eq!(e, "samples must be from 1 to 65536, got 0");
        let dark = SettingsLayer {
            ambient: Some(Rgb(Vec3::new(0.1, -1.0, 0.0))),
            ..Default::default()
        };
        assert!(dark
            .check()
            .unwrap_err()
            .starts_with("ambient must be finite and non-negative"));
        let glare = SettingsLayer {
            exposure: Some(65.0),
            ..Default::default()
        };
        assert!(glare.check().unwrap_err().contains("outside -64 to 64"));
    }

    #[test]
    fn a_layer_reads_and_writes_the_scene_files_words() {
        let layer: SettingsLayer =
            toml::from_str("width = 32\nambient = 0.2\nbackground = [0, 0.5, 1]\naovs = [\"depth\", \"albedo\"]\nbackend = \"native\"\nadaptive = 0.05")
                .unwrap();
        assert_eq!(layer.ambient, Some(Rgb(Vec3::splat(0.2))));
        assert_eq!(layer.aovs, Some(AovSet::of(&[Aov::Depth, Aov::Albedo])));
        assert_eq!(layer.backend, Some(Backend::Native));
        assert_eq!(layer.adaptive, Some(Some(0.05)));
        let back: SettingsLayer = toml::from_str(&toml::to_string(&layer).unwrap()).unwrap();
        assert_eq!(back, layer);
        let e = toml::from_str::<SettingsLayer>("widht = 3").unwrap_err().to_string();
        assert!(e.contains("unknown field `widht`"), "{e}");
    }
}
