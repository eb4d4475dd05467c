//! Image textures: decoded images (`image.rs`) with their mip pyramids (`pyramid.rs`), looked
//! up over a pixel's footprint (`filter.rs`), and how materials use them ([`TextureRef`]).
//! See docs/ARCHITECTURE.md, "Texture filtering".

mod filter;
mod image;
mod level;
mod pyramid;
mod wrap;

pub use self::image::{Image, MAX_TEXTURE_SIDE};
pub use filter::{Lookup, MAX_ANISOTROPY};
pub use wrap::Wrap;

use super::footprint::Footprint;
use glam::{Affine2, Vec2, Vec3};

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
    /// The nearest texel where a texel covers more than a pixel, instead of the bilinear blend
    /// of four (a glTF sampler's `NEAREST` magnification filter: pixel art).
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

    /// Where this map reads over a surface's footprint: its coordinate set, transformed, and
    /// turned to the image's `st = (u, 1 − v)`.
    #[inline]
    fn lookup_over(&self, f: &Footprint) -> Lookup {
        let k = (self.set as usize).min(1);
        let m = self.transform.matrix2;
        let st = |d: Vec2| Vec2::new(d.x, -d.y);
        let uv = self.lookup(f.uv[k]);
        Lookup {
            st: Vec2::new(uv.x, 1.0 - uv.y),
            dx: st(m * f.duvdx[k]),
            dy: st(m * f.duvdy[k]),
            wrap: self.wrap,
        }
    }

    /// Channel `channel` of this map at `uv`, as stored (glTF's metallic-roughness texture).
    #[inline]
    pub fn value_of(&self, images: &[Image], uv: Vec2, channel: Channel) -> f32 {
        let v = images[self.image as usize].value_at(self.lookup(uv), self.wrap, self.nearest, channel, false);
        self.base + self.gain * v
    }

    /// [`TextureRef::value_of`] over the footprint `f`, by its filter.
    #[inline]
    pub fn sample_channel(&self, images: &[Image], f: &Footprint, channel: Channel) -> f32 {
        let q = self.lookup_over(f);
        let v = images[self.image as usize].sample_value(&q, f.filter, self.nearest, channel, false);
        self.base + self.gain * v
    }

    /// [`TextureRef::colour`] over the footprint `f`, by its filter.
    #[inline]
    pub fn sample_colour(&self, images: &[Image], f: &Footprint) -> Vec3 {
        let q = self.lookup_over(f);
        let c = images[self.image as usize].sample_colour(&q, f.filter, self.nearest);
        Vec3::splat(self.base) + self.gain * c
    }

    /// [`TextureRef::value`] over the footprint `f`, by its filter.
    #[inline]
    pub fn sample_value(&self, images: &[Image], f: &Footprint, mask: bool) -> f32 {
        let q = self.lookup_over(f);
        let v = images[self.image as usize].sample_value(&q, f.filter, self.nearest, self.channel, mask);
        self.base + self.gain * v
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
