//! Decoded images: read once per file (PNG, JPEG, TGA, BMP, OpenEXR and Radiance HDR, told
//! apart by their bytes, not their names), stored at the precision they came in (8 or 16 bits
//! a channel, or 32-bit floats), with a mip pyramid built the first time a filter needs one.
//! 8- and 16-bit colour is sRGB-encoded and decoded on lookup; EXR and HDR are linear; masks
//! and exponent maps read the stored values as they are. OBJ's convention puts `v = 0` at the
//! image's bottom row.

use super::filter::{filtered, Lookup, Pyramid};
use super::level::{Component, Level, Texels};
use super::pyramid::pyramid;
use super::{Channel, Wrap};
use crate::settings::TextureFilter;
use glam::{Vec2, Vec3};
use std::path::{Path, PathBuf};
use std::sync::OnceLock;

/// Widest and tallest image accepted: a header claiming more is refused before anything is
/// allocated (16384² RGBA is 1 GiB).
pub const MAX_TEXTURE_SIDE: u32 = 16384;
/// The most memory one decode may allocate.
const MAX_DECODE_BYTES: u64 = 1 << 30;

/// A decoded image: `channels` (1 grey, 2 grey+alpha, 3 RGB, 4 RGBA) values per texel, rows
/// top to bottom, and the levels of its mip pyramid once a lookup has needed them.
#[derive(Clone, Debug, PartialEq)]
pub struct Image {
    /// The file it came from.
    pub path: PathBuf,
    base: Level,
    below: OnceLock<Vec<Level>>,
    /// Whether it has an alpha channel with a texel below fully opaque.
    translucent: bool,
}

impl Image {
    /// Decodes `path`, whatever its extension says. `Err` says why in a few words.
    pub fn load(path: &Path) -> Result<Image, String> {
        if path.is_dir() {
            return Err("is a folder, not an image".into());
        }
        let reader = image::ImageReader::open(path)
            .map_err(|e| e.to_string())?
            .with_guessed_format()
            .map_err(|e| e.to_string())?;
        Self::read(path, reader)
    }

    /// Decodes an image held in memory (a glTF buffer view or data URI), whatever its MIME type
    /// says; `name` is what messages and `whitted info` call it.
    pub fn decode(name: &Path, bytes: &[u8]) -> Result<Image, String> {
        let reader = image::ImageReader::new(std::io::Cursor::new(bytes))
            .with_guessed_format()
            .map_err(|e| e.to_string())?;
        Self::read(name, reader)
    }

    fn read<R: std::io::BufRead + std::io::Seek>(path: &Path, reader: image::ImageReader<R>) -> Result<Image, String> {
        if reader.format().is_none() {
            return Err("is not an image whitted can read (PNG, JPEG, TGA, BMP, EXR or HDR)".into());
        }
        let mut reader = reader;
        let mut limits = image::Limits::default();
        limits.max_image_width = Some(MAX_TEXTURE_SIDE);
        limits.max_image_height = Some(MAX_TEXTURE_SIDE);
        limits.max_alloc = Some(MAX_DECODE_BYTES);
        reader.limits(limits);
        let img = reader.decode().map_err(|e| match e {
            image::ImageError::Limits(_) => format!(
                "claims dimensions beyond the limit of {MAX_TEXTURE_SIDE}x{MAX_TEXTURE_SIDE} texels (or 1 GiB); not loaded"
            ),
            other => other.to_string(),
        })?;
        Ok(Self::from_dynamic(path, img))
    }

    fn from_dynamic(path: &Path, img: image::DynamicImage) -> Image {
        use image::DynamicImage as D;
        let (width, height) = (img.width(), img.height());
        let alpha = img.color().has_alpha();
        let (channels, texels) = match img {
            D::ImageLuma8(i) => (1, Texels::U8(i.into_raw())),
            D::ImageLumaA8(i) => (2, Texels::U8(i.into_raw())),
            D::ImageRgb8(i) => (3, Texels::U8(i.into_raw())),
            D::ImageRgba8(i) => (4, Texels::U8(i.into_raw())),
            D::ImageLuma16(i) => (1, Texels::U16(i.into_raw())),
            D::ImageLumaA16(i) => (2, Texels::U16(i.into_raw())),
            D::ImageRgb16(i) => (3, Texels::U16(i.into_raw())),
            D::ImageRgba16(i) => (4, Texels::U16(i.into_raw())),
            D::ImageRgb32F(i) => (3, Texels::F32(i.into_raw())),
            D::ImageRgba32F(i) => (4, Texels::F32(i.into_raw())),
            other if alpha => (4, Texels::U8(other.to_rgba8().into_raw())),
            other => (3, Texels::U8(other.to_rgb8().into_raw())),
        };
        Self::with_texels(path, width, height, channels, texels)
    }

    /// An image from raw 8-bit texels (`channels` bytes each, rows top to bottom).
    pub fn new(path: &Path, width: u32, height: u32, channels: u8, texels: Vec<u8>) -> Image {
        Self::with_texels(path, width, height, channels, Texels::U8(texels))
    }

    /// An image from linear float texels (`channels` each, rows top to bottom), as EXR gives.
    pub fn new_linear(path: &Path, width: u32, height: u32, channels: u8, texels: Vec<f32>) -> Image {
        Self::with_texels(path, width, height, channels, Texels::F32(texels))
    }

    fn with_texels(path: &Path, width: u32, height: u32, channels: u8, texels: Texels) -> Image {
        assert_eq!(texels.len(), width as usize * height as usize * channels as usize);
        let base = Level {
            width,
            height,
            channels,
            texels,
        };
        let c = channels as usize;
        let translucent =
            matches!(channels, 2 | 4) && (0..width as usize * height as usize).any(|t| base.raw(t * c + c - 1) < 1.0);
        Image {
            path: path.into(),
            base,
            below: OnceLock::new(),
            translucent,
        }
    }

    /// Texels a row.
    pub fn width(&self) -> u32 {
        self.base.width
    }

    /// Rows.
    pub fn height(&self) -> u32 {
        self.base.height
    }

    /// Whether it has an alpha channel.
    pub fn has_alpha(&self) -> bool {
        matches!(self.base.channels, 2 | 4)
    }

    /// Whether its alpha channel is below opaque anywhere.
    pub fn is_translucent(&self) -> bool {
        self.translucent
    }

    /// Whether it looks like a tangent-space normal map (RGB around (0.5, 0.5, 1): the flat
    /// normal and small tilts of it), by the mean of up to 64 x 64 of its texels. Blender's
    /// OBJ exporter writes normal maps as `map_Bump`; a height map is grey.
    pub fn looks_like_normal_map(&self) -> bool {
        let l = &self.base;
        let c = l.channels as usize;
        if c < 3 {
            return false;
        }
        let (sx, sy) = ((l.width / 64).max(1), (l.height / 64).max(1));
        let (mut sum, mut n) = (Vec3::ZERO, 0.0);
        for y in (0..l.height).step_by(sy as usize) {
            for x in (0..l.width).step_by(sx as usize) {
                let t = l.index(x as usize, y as usize);
                sum += Vec3::new(l.raw(t * c), l.raw(t * c + 1), l.raw(t * c + 2));
                n += 1.0;
            }
        }
        let m = sum / n;
        m.z > 0.7 && (m.x - 0.5).abs() < 0.15 && (m.y - 0.5).abs() < 0.15
    }

    /// Bytes held: the image, and its pyramid once built.
    pub fn memory_bytes(&self) -> usize {
        let below = self
            .below
            .get()
            .map_or(0, |l| l.iter().map(|l| l.texels.memory_bytes()).sum());
        self.base.texels.memory_bytes() + below
    }

    /// Bytes its mip pyramid takes (built or not).
    pub fn pyramid_bytes(&self) -> usize {
        let per_texel = self.base.texels.memory_bytes() / (self.base.width as usize * self.base.height as usize).max(1);
        let (mut w, mut h, mut texels) = (self.base.width, self.base.height, 0usize);
        while w > 1 || h > 1 {
            (w, h) = ((w / 2).max(1), (h / 2).max(1));
            texels += w as usize * h as usize;
        }
        texels * per_texel
    }

    /// Builds the mip pyramid if it is not built yet (lookups with a filter that reads it do
    /// so themselves; a renderer calls this first to build them all in parallel).
    pub fn build_pyramid(&self) {
        self.below.get_or_init(|| pyramid(&self.base));
    }

    fn pyramid(&self, filter: TextureFilter) -> Pyramid<'_> {
        let below = if filter.uses_pyramid() {
            self.below.get_or_init(|| pyramid(&self.base)).as_slice()
        } else {
            &[]
        };
        Pyramid {
            base: &self.base,
            below,
        }
    }

    /// The linear RGB of a colour map at `uv` (grey images give grey), bilinear.
    pub fn colour(&self, uv: Vec2, wrap: [Wrap; 2]) -> Vec3 {
        self.colour_at(uv, wrap, false)
    }

    /// [`Image::colour`], of the nearest texel if `nearest`.
    pub fn colour_at(&self, uv: Vec2, wrap: [Wrap; 2], nearest: bool) -> Vec3 {
        let filter = if nearest {
            TextureFilter::Nearest
        } else {
            TextureFilter::Bilinear
        };
        self.sample_colour(&point(uv, wrap), filter, false)
    }

    /// The linear RGB over the footprint `q` (its `st` is `(u, 1 − v)`) by `filter`;
    /// `nearest_up_close`: the nearest texel where one texel covers more than a pixel.
    pub fn sample_colour(&self, q: &Lookup, filter: TextureFilter, nearest_up_close: bool) -> Vec3 {
        if !q.st.is_finite() {
            return Vec3::ONE;
        }
        filtered(self.pyramid(filter), filter, q, nearest_up_close, |l, t| l.rgb(t))
    }

    /// A scalar value at `uv`, as stored: the channel `channel` names, or by default the alpha
    /// channel if `mask` and there is one, else the first.
    pub fn value(&self, uv: Vec2, wrap: [Wrap; 2], channel: Channel, mask: bool) -> f32 {
        self.value_at(uv, wrap, false, channel, mask)
    }

    /// [`Image::value`], of the nearest texel if `nearest`.
    pub fn value_at(&self, uv: Vec2, wrap: [Wrap; 2], nearest: bool, channel: Channel, mask: bool) -> f32 {
        let filter = if nearest {
            TextureFilter::Nearest
        } else {
            TextureFilter::Bilinear
        };
        self.sample_value(&point(uv, wrap), filter, false, channel, mask)
    }

    /// [`Image::value`] over the footprint `q`, as [`Image::sample_colour`].
    pub fn sample_value(
        &self,
        q: &Lookup,
        filter: TextureFilter,
        nearest_up_close: bool,
        channel: Channel,
        mask: bool,
    ) -> f32 {
        if !q.st.is_finite() {
            return 1.0;
        }
        let c = self.base.channels as usize;
        let alpha = self.has_alpha().then_some(c - 1);
        let colour = |k: usize| Component::Stored(if c >= 3 { k } else { 0 });
        let k = match channel {
            Channel::Default if mask => Component::Stored(alpha.unwrap_or(0)),
            Channel::Default | Channel::R => Component::Stored(0),
            Channel::G => colour(1),
            Channel::B => colour(2),
            Channel::Matte => Component::Stored(alpha.unwrap_or(0)),
            Channel::Luminance => Component::Luminance,
        };
        filtered(self.pyramid(filter), filter, q, nearest_up_close, |l, t| {
            l.component(t, k)
        })
    }
}

/// A lookup at `uv` with no footprint.
fn point(uv: Vec2, wrap: [Wrap; 2]) -> Lookup {
    Lookup {
        st: Vec2::new(uv.x, 1.0 - uv.y),
        dx: Vec2::ZERO,
        dy: Vec2::ZERO,
        wrap,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const C: [Wrap; 2] = [Wrap::Clamp; 2];
    const R: [Wrap; 2] = [Wrap::Repeat; 2];

    fn checker2x2() -> Image {
        // Top row: black, white; bottom row: white, black (RGBA, top-left transparent).
        let t = vec![
            0, 0, 0, 0, 255, 255, 255, 255, //
            255, 255, 255, 255, 0, 0, 0, 255,
        ];
        Image::new(Path::new("c.png"), 2, 2, 4, t)
    }

    #[test]
    fn v_zero_is_the_bottom_row_and_texel_centres_are_exact() {
        let img = checker2x2();
        // Centre of the bottom-left texel: (0.25, 0.25) in uv.
        assert_eq!(img.colour(Vec2::new(0.25, 0.25), C), Vec3::ONE);
        assert_eq!(img.colour(Vec2::new(0.25, 0.75), C), Vec3::ZERO);
        assert_eq!(img.value(Vec2::new(0.25, 0.75), C, Channel::Default, true), 0.0);
        assert_eq!(img.value(Vec2::new(0.75, 0.75), C, Channel::Default, true), 1.0);
        assert!(img.is_translucent());
    }

    #[test]
    fn normal_maps_are_told_from_height_maps() {
        let normal = Image::new(Path::new("n.png"), 2, 1, 3, vec![128, 128, 255, 150, 120, 240]);
        let height = Image::new(Path::new("h.png"), 2, 1, 3, vec![20, 20, 20, 240, 240, 240]);
        let grey = Image::new(Path::new("g.png"), 2, 1, 1, vec![128, 255]);
        assert!(normal.looks_like_normal_map());
        assert!(!height.looks_like_normal_map() && !grey.looks_like_normal_map());
    }

    #[test]
    fn nearest_takes_one_texel() {
        let img = checker2x2();
        // Just right of the middle: bilinear blends, nearest takes the right texel.
        assert!(img.colour(Vec2::new(0.52, 0.25), C).x < 0.95);
        assert_eq!(img.colour_at(Vec2::new(0.52, 0.25), C, true), Vec3::ZERO);
        assert_eq!(img.colour_at(Vec2::new(0.48, 0.25), C, true), Vec3::ONE);
    }

    #[test]
    fn mirrored_repeat_turns_every_other_tile_over() {
        // One row: black, white. u = 1.25 mirrored is u = 0.75 (white); repeated, 0.25 (black).
        let img = Image::new(Path::new("m.png"), 2, 1, 1, vec![0, 255]);
        let m = [Wrap::Mirror, Wrap::Repeat];
        assert_eq!(img.colour(Vec2::new(1.25, 0.5), m), Vec3::ONE);
        assert_eq!(img.colour(Vec2::new(1.25, 0.5), R), Vec3::ZERO);
        assert_eq!(img.colour(Vec2::new(-0.25, 0.5), m), Vec3::ZERO);
        assert_eq!(img.colour(Vec2::new(2.25, 0.5), m), Vec3::ZERO);
    }

    #[test]
    fn filtering_is_bilinear_in_linear_space_and_wraps() {
        let img = checker2x2();
        // Halfway between a black and a white texel: 0.5 in linear space (not sRGB 0.5).
        let mid = img.colour(Vec2::new(0.5, 0.25), C);
        assert!((mid - Vec3::splat(0.5)).abs().max_element() < 1e-6, "{mid}");
        // Repeat: u = 1.25 is u = 0.25; clamp: it is the right edge.
        assert_eq!(img.colour(Vec2::new(1.25, 0.25), R), Vec3::ONE);
        assert_eq!(img.colour(Vec2::new(1.25, 0.25), C), Vec3::ZERO);
        // sRGB 128 is linear ~0.216.
        let grey = Image::new(Path::new("g.png"), 1, 1, 1, vec![128]);
        assert!((grey.colour(Vec2::ZERO, R).x - 0.2158605).abs() < 1e-5);
        assert!((grey.value(Vec2::ZERO, R, Channel::Default, false) - 128.0 / 255.0).abs() < 1e-6);
    }
}
