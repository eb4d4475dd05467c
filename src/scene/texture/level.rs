//! One level of an image's mip pyramid: its texels at the precision the file gave, and what a
//! texel reads as (a linear colour, or a value as stored).

/// Texel storage at the file's own precision.
#[derive(Clone, Debug, PartialEq)]
pub enum Texels {
    /// 8-bit PNG, JPEG, TGA, BMP: sRGB-encoded for colour.
    U8(Vec<u8>),
    /// 16-bit PNG: sRGB-encoded for colour.
    U16(Vec<u16>),
    /// EXR, HDR: linear.
    F32(Vec<f32>),
}

impl Texels {
    /// Values held.
    pub fn len(&self) -> usize {
        match self {
            Texels::U8(t) => t.len(),
            Texels::U16(t) => t.len(),
            Texels::F32(t) => t.len(),
        }
    }

    /// Gives back what the values do not use.
    pub fn shrink_to_fit(&mut self) {
        match self {
            Texels::U8(t) => t.shrink_to_fit(),
            Texels::U16(t) => t.shrink_to_fit(),
            Texels::F32(t) => t.shrink_to_fit(),
        }
    }

    /// Bytes held.
    pub fn memory_bytes(&self) -> usize {
        match self {
            Texels::U8(t) => t.capacity(),
            Texels::U16(t) => 2 * t.capacity(),
            Texels::F32(t) => 4 * t.capacity(),
        }
    }
}

/// `width × height` texels of `channels` values each (1 grey, 2 grey+alpha, 3 RGB, 4 RGBA),
/// rows top to bottom.
#[derive(Clone, Debug, PartialEq)]
pub struct Level {
    /// Texels a row.
    pub width: u32,
    /// Rows.
    pub height: u32,
    /// Values a texel.
    pub channels: u8,
    /// The values.
    pub texels: Texels,
}

/// Which of a texel's values a scalar lookup reads.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Component {
    /// Value `k` of the texel, as stored.
    Stored(usize),
    /// Rec. 709 luminance of the stored colour values.
    Luminance,
}

impl Level {
    /// Stored value `i`, as read: 8 and 16 bits scaled to [0, 1], floats as they are.
    #[inline]
    pub fn raw(&self, i: usize) -> f32 {
        match &self.texels {
            Texels::U8(t) => t[i] as f32 / 255.0,
            Texels::U16(t) => t[i] as f32 / 65535.0,
            Texels::F32(t) => t[i],
        }
    }

    /// Stored value `i` as a linear colour component.
    #[inline]
    pub fn linear(&self, i: usize) -> f32 {
        match &self.texels {
            Texels::U8(t) => srgb_table()[t[i] as usize],
            Texels::U16(t) => srgb_to_linear(t[i] as f32 / 65535.0),
            Texels::F32(t) => t[i],
        }
    }

    /// The linear RGB of texel `t` (grey images give grey).
    #[inline]
    pub fn rgb(&self, t: usize) -> glam::Vec3 {
        let c = self.channels as usize;
        if c >= 3 {
            glam::Vec3::new(self.linear(t * c), self.linear(t * c + 1), self.linear(t * c + 2))
        } else {
            glam::Vec3::splat(self.linear(t * c))
        }
    }

    /// Component `k` of texel `t`, as stored.
    #[inline]
    pub fn component(&self, t: usize, k: Component) -> f32 {
        let c = self.channels as usize;
        match k {
            Component::Stored(k) => self.raw(t * c + k),
            Component::Luminance if c >= 3 => {
                0.2126 * self.raw(t * c) + 0.7152 * self.raw(t * c + 1) + 0.0722 * self.raw(t * c + 2)
            }
            Component::Luminance => self.raw(t * c),
        }
    }

    /// Texel `(x, y)` of the level's rows (top to bottom), as an index.
    #[inline]
    pub fn index(&self, x: usize, y: usize) -> usize {
        y * self.width as usize + x
    }
}

/// The sRGB transfer function's inverse.
#[inline]
pub fn srgb_to_linear(c: f32) -> f32 {
    if c <= 0.04045 {
        c / 12.92
    } else {
        ((c + 0.055) / 1.055).powf(2.4)
    }
}

/// The sRGB transfer function.
#[inline]
pub fn linear_to_srgb(c: f32) -> f32 {
    if c <= 0.0031308 {
        12.92 * c
    } else {
        1.055 * c.powf(1.0 / 2.4) - 0.055
    }
}

/// The 8-bit sRGB value nearest linear `c` (as `round(255 · linear_to_srgb(c))`), by a search
/// of the values' midpoints instead of a power per call.
#[inline]
pub fn linear_to_srgb8(c: f32) -> u8 {
    static MIDPOINTS: std::sync::OnceLock<[f32; 255]> = std::sync::OnceLock::new();
    let m = MIDPOINTS.get_or_init(|| std::array::from_fn(|k| srgb_to_linear((k as f32 + 0.5) / 255.0)));
    m.partition_point(|&t| t <= c) as u8
}

/// [`srgb_to_linear`] for each 8-bit value.
fn srgb_table() -> &'static [f32; 256] {
    static TABLE: std::sync::OnceLock<[f32; 256]> = std::sync::OnceLock::new();
    TABLE.get_or_init(|| std::array::from_fn(|i| srgb_to_linear(i as f32 / 255.0)))
}
