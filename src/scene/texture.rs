//! Image textures: decoded once per file (PNG, JPEG, TGA, BMP, OpenEXR and Radiance HDR, told
//! apart by their bytes, not their names), stored at the precision they came in (8 or 16 bits
//! a channel, or 32-bit floats), and sampled with bilinear filtering in linear space. 8- and
//! 16-bit colour maps are sRGB-encoded and decoded on lookup; EXR and HDR maps are linear; masks
//! and exponent maps read the stored values as they are. OBJ's convention puts `v = 0` at the
//! image's bottom row.

use glam::{Affine2, Vec2, Vec3};
use std::path::{Path, PathBuf};

/// Widest and tallest image accepted: a header claiming more is refused before anything is
/// allocated (16384² RGBA is 1 GiB).
pub const MAX_TEXTURE_SIDE: u32 = 16384;
/// The most memory one decode may allocate.
const MAX_DECODE_BYTES: u64 = 1 << 30;

/// Texel storage at the file's own precision.
#[derive(Clone, Debug, PartialEq)]
enum Texels {
    /// 8-bit PNG, JPEG, TGA, BMP: sRGB-encoded for colour.
    U8(Vec<u8>),
    /// 16-bit PNG: sRGB-encoded for colour.
    U16(Vec<u16>),
    /// EXR, HDR: linear.
    F32(Vec<f32>),
}

/// A decoded image: `channels` (1 grey, 2 grey+alpha, 3 RGB, 4 RGBA) values per texel, rows
/// top to bottom.
#[derive(Clone, Debug, PartialEq)]
pub struct Image {
    /// The file it came from.
    pub path: PathBuf,
    width: u32,
    height: u32,
    channels: u8,
    texels: Texels,
    /// Whether it has an alpha channel with a texel below fully opaque.
    translucent: bool,
}

/// Which channel a scalar map (`map_Ns`, `map_d`, bump) reads: `-imfchan r|g|b|m|l|z`.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum Channel {
    /// No `-imfchan`: the alpha channel for a mask that has one, else the first.
    #[default]
    Default,
    /// Red (or grey).
    R,
    /// Green.
    G,
    /// Blue.
    B,
    /// `m`, matte: the alpha channel (the first if there is none).
    Matte,
    /// `l`, luminance: Rec. 709 weights of the linear channels.
    Luminance,
}

/// What a texture lookup does with a coordinate outside [0, 1], along one axis.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum Wrap {
    /// The image repeats (MTL's default, glTF's `REPEAT`).
    #[default]
    Repeat,
    /// The edge texel continues (MTL `-clamp on`, glTF `CLAMP_TO_EDGE`).
    Clamp,
    /// The image repeats mirrored every other time (glTF `MIRRORED_REPEAT`).
    Mirror,
}

/// How a material uses an image: the image and the options that change the lookup (MTL's
/// `-s`, `-o`, `-clamp`, `-mm`, `-imfchan`; glTF's samplers and `KHR_texture_transform`).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TextureRef {
    /// Index into the scene's images.
    pub image: u32,
    /// What happens outside [0, 1] along u and along v.
    pub wrap: [Wrap; 2],
    /// Which of the surface's texture coordinate sets it reads (0, or 1 for glTF's
    /// `TEXCOORD_1`).
    pub set: u8,
    /// The nearest texel instead of the bilinear blend of four (a glTF sampler's `NEAREST`
    /// magnification filter: pixel art).
    pub nearest: bool,
    /// Maps the surface's texture coordinates to the image's (`v = 0` at the bottom row): MTL
    /// `-s` then `-o`, or glTF's texture transform with its `v` axis turned over.
    pub transform: Affine2,
    /// `-mm`: a value `x` read becomes `base + gain · x`.
    pub base: f32,
    /// See `base`.
    pub gain: f32,
    /// `-imfchan`: which channel a scalar map reads.
    pub channel: Channel,
}

impl TextureRef {
    /// The texture coordinates the image is read at.
    #[inline]
    fn lookup(&self, uv: Vec2) -> Vec2 {
        self.transform.transform_point2(uv)
    }

    /// Channel `channel` of this map at `uv`, as stored (glTF's metallic-roughness texture).
    #[inline]
    pub fn value_of(&self, images: &[Image], uv: Vec2, channel: Channel) -> f32 {
        let v = images[self.image as usize].value_at(self.lookup(uv), self.wrap, self.nearest, channel, false);
        self.base + self.gain * v
    }

    /// The coordinates of the set this map reads, of a surface point's `uvs`.
    #[inline]
    pub fn uv_of(&self, uvs: &[Vec2; 2]) -> Vec2 {
        uvs[(self.set as usize).min(1)]
    }

    /// A plain lookup of image `image`: repeating, untransformed, values as stored.
    pub fn plain(image: u32) -> Self {
        TextureRef {
            image,
            wrap: [Wrap::Repeat; 2],
            set: 0,
            nearest: false,
            transform: Affine2::IDENTITY,
            base: 0.0,
            gain: 1.0,
            channel: Channel::Default,
        }
    }

    /// The linear colour of this colour map at `uv` (`images`: the scene's).
    #[inline]
    pub fn colour(&self, images: &[Image], uv: Vec2) -> Vec3 {
        let c = images[self.image as usize].colour_at(self.lookup(uv), self.wrap, self.nearest);
        Vec3::splat(self.base) + self.gain * c
    }

    /// The value of this scalar map at `uv`; `mask`: an alpha mask, which reads the alpha
    /// channel by default.
    #[inline]
    pub fn value(&self, images: &[Image], uv: Vec2, mask: bool) -> f32 {
        let v = images[self.image as usize].value_at(self.lookup(uv), self.wrap, self.nearest, self.channel, mask);
        self.base + self.gain * v
    }
}

/// The sRGB transfer function's inverse.
#[inline]
fn srgb_to_linear(c: f32) -> f32 {
    if c <= 0.04045 {
        c / 12.92
    } else {
        ((c + 0.055) / 1.055).powf(2.4)
    }
}

/// [`srgb_to_linear`] for each 8-bit value.
fn srgb_table() -> &'static [f32; 256] {
    static TABLE: std::sync::OnceLock<[f32; 256]> = std::sync::OnceLock::new();
    TABLE.get_or_init(|| std::array::from_fn(|i| srgb_to_linear(i as f32 / 255.0)))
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
        let len = match &texels {
            Texels::U8(t) => t.len(),
            Texels::U16(t) => t.len(),
            Texels::F32(t) => t.len(),
        };
        assert_eq!(len, width as usize * height as usize * channels as usize);
        let mut image = Image {
            path: path.into(),
            width,
            height,
            channels,
            texels,
            translucent: false,
        };
        let c = channels as usize;
        image.translucent =
            matches!(channels, 2 | 4) && (0..width as usize * height as usize).any(|t| image.raw(t * c + c - 1) < 1.0);
        image
    }

    /// Stored value `i`, as read: 8 and 16 bits scaled to [0, 1], floats as they are.
    #[inline]
    fn raw(&self, i: usize) -> f32 {
        match &self.texels {
            Texels::U8(t) => t[i] as f32 / 255.0,
            Texels::U16(t) => t[i] as f32 / 65535.0,
            Texels::F32(t) => t[i],
        }
    }

    /// Stored value `i` as a linear colour component.
    #[inline]
    fn linear(&self, i: usize) -> f32 {
        match &self.texels {
            Texels::U8(t) => srgb_table()[t[i] as usize],
            Texels::U16(t) => srgb_to_linear(t[i] as f32 / 65535.0),
            Texels::F32(t) => t[i],
        }
    }

    /// Whether it has an alpha channel.
    pub fn has_alpha(&self) -> bool {
        matches!(self.channels, 2 | 4)
    }

    /// Whether its alpha channel is below opaque anywhere.
    pub fn is_translucent(&self) -> bool {
        self.translucent
    }

    /// Bytes held.
    pub fn memory_bytes(&self) -> usize {
        match &self.texels {
            Texels::U8(t) => t.capacity(),
            Texels::U16(t) => 2 * t.capacity(),
            Texels::F32(t) => 4 * t.capacity(),
        }
    }

    /// The four texels around `uv` and their bilinear weights (or the nearest texel alone).
    #[inline]
    fn footprint(&self, uv: Vec2, wrap: [Wrap; 2], nearest: bool) -> ([usize; 4], [f32; 4]) {
        let fold = |x: f32, w: Wrap| match w {
            Wrap::Clamp => x.clamp(0.0, 1.0),
            Wrap::Repeat => x - x.floor(),
            // Period 2: [0, 1] as it is, [1, 2] turned over.
            Wrap::Mirror => 1.0 - ((x - 2.0 * (0.5 * x).floor()) - 1.0).abs(),
        };
        let (w, h) = (self.width as f32, self.height as f32);
        // Texel centres at half-integers; v = 0 is the bottom row.
        let x = fold(uv.x, wrap[0]) * w - 0.5;
        let y = (1.0 - fold(uv.y, wrap[1])) * h - 0.5;
        let (x0, y0) = (x.floor(), y.floor());
        let (fx, fy) = (x - x0, y - y0);
        let index = |i: f32, n: u32, w: Wrap| -> usize {
            let i = i as i64;
            let n = n as i64;
            (match w {
                Wrap::Repeat => i.rem_euclid(n),
                // Past an edge a clamped or mirrored image shows its edge texel again.
                Wrap::Clamp | Wrap::Mirror => i.clamp(0, n - 1),
            }) as usize
        };
        let row = self.width as usize;
        if nearest {
            let (xn, yn) = (
                index((x + 0.5).floor(), self.width, wrap[0]),
                index((y + 0.5).floor(), self.height, wrap[1]),
            );
            return ([yn * row + xn; 4], [1.0, 0.0, 0.0, 0.0]);
        }
        let (xa, xb) = (index(x0, self.width, wrap[0]), index(x0 + 1.0, self.width, wrap[0]));
        let (ya, yb) = (index(y0, self.height, wrap[1]), index(y0 + 1.0, self.height, wrap[1]));
        (
            [ya * row + xa, ya * row + xb, yb * row + xa, yb * row + xb],
            [(1.0 - fx) * (1.0 - fy), fx * (1.0 - fy), (1.0 - fx) * fy, fx * fy],
        )
    }

    /// The linear RGB of a colour map at `uv` (grey images give grey), bilinear.
    pub fn colour(&self, uv: Vec2, wrap: [Wrap; 2]) -> Vec3 {
        self.colour_at(uv, wrap, false)
    }

    /// [`Image::colour`], of the nearest texel if `nearest`.
    pub fn colour_at(&self, uv: Vec2, wrap: [Wrap; 2], nearest: bool) -> Vec3 {
        if !uv.is_finite() {
            return Vec3::ONE;
        }
        let (texels, weights) = self.footprint(uv, wrap, nearest);
        let c = self.channels as usize;
        let mut sum = Vec3::ZERO;
        for (t, w) in texels.into_iter().zip(weights) {
            let rgb = if c >= 3 {
                Vec3::new(self.linear(t * c), self.linear(t * c + 1), self.linear(t * c + 2))
            } else {
                Vec3::splat(self.linear(t * c))
            };
            sum += rgb * w;
        }
        sum
    }

    /// A scalar value at `uv`, as stored: the channel `channel` names, or by default the alpha
    /// channel if `mask` and there is one, else the first.
    pub fn value(&self, uv: Vec2, wrap: [Wrap; 2], channel: Channel, mask: bool) -> f32 {
        self.value_at(uv, wrap, false, channel, mask)
    }

    /// [`Image::value`], of the nearest texel if `nearest`.
    pub fn value_at(&self, uv: Vec2, wrap: [Wrap; 2], nearest: bool, channel: Channel, mask: bool) -> f32 {
        if !uv.is_finite() {
            return 1.0;
        }
        let (texels, weights) = self.footprint(uv, wrap, nearest);
        let c = self.channels as usize;
        let alpha = self.has_alpha().then_some(c - 1);
        let colour = |k: usize| if c >= 3 { k } else { 0 };
        let k = match channel {
            Channel::Default if mask => alpha.unwrap_or(0),
            Channel::Default | Channel::R => 0,
            Channel::G => colour(1),
            Channel::B => colour(2),
            Channel::Matte => alpha.unwrap_or(0),
            Channel::Luminance => usize::MAX,
        };
        let mut sum = 0.0;
        for (t, w) in texels.into_iter().zip(weights) {
            let v = if k != usize::MAX {
                self.raw(t * c + k)
            } else if c >= 3 {
                0.2126 * self.raw(t * c) + 0.7152 * self.raw(t * c + 1) + 0.0722 * self.raw(t * c + 2)
            } else {
                self.raw(t * c)
            };
            sum += v * w;
        }
        sum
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
