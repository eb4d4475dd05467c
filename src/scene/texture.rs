//! Image textures: decoded once per file (PNG, JPEG, TGA, BMP, told apart by their bytes, not
//! their names), stored as they came at 8 bits per channel, and sampled with bilinear
//! filtering in linear space. Colour maps are sRGB-encoded and decoded through a table; masks
//! and exponent maps are linear. OBJ's convention puts `v = 0` at the image's bottom row.

use glam::{Vec2, Vec3};
use std::path::{Path, PathBuf};

/// Widest and tallest image accepted: a header claiming more is refused before anything is
/// allocated (16384² RGBA is 1 GiB).
pub const MAX_TEXTURE_SIDE: u32 = 16384;
/// The most memory one decode may allocate.
const MAX_DECODE_BYTES: u64 = 1 << 30;

/// A decoded image: `channels` (1 grey, 2 grey+alpha, 3 RGB, 4 RGBA) bytes per texel, rows
/// top to bottom.
#[derive(Clone, Debug, PartialEq)]
pub struct Image {
    /// The file it came from.
    pub path: PathBuf,
    width: u32,
    height: u32,
    channels: u8,
    texels: Vec<u8>,
    /// Whether it has an alpha channel with a texel below fully opaque.
    translucent: bool,
}

/// How a material uses an image.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TextureRef {
    /// Index into the scene's images.
    pub image: u32,
    /// `-clamp on`: coordinates outside [0, 1] take the edge texel (otherwise they repeat).
    pub clamp: bool,
}

/// The sRGB transfer function's inverse for each 8-bit value.
fn srgb_table() -> &'static [f32; 256] {
    static TABLE: std::sync::OnceLock<[f32; 256]> = std::sync::OnceLock::new();
    TABLE.get_or_init(|| {
        std::array::from_fn(|i| {
            let c = i as f32 / 255.0;
            if c <= 0.04045 {
                c / 12.92
            } else {
                ((c + 0.055) / 1.055).powf(2.4)
            }
        })
    })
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
        if reader.format().is_none() {
            return Err("is not an image whitted can read (PNG, JPEG, TGA or BMP)".into());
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
        let (channels, texels) = match img {
            D::ImageLuma8(i) => (1, i.into_raw()),
            D::ImageLumaA8(i) => (2, i.into_raw()),
            D::ImageRgb8(i) => (3, i.into_raw()),
            D::ImageRgba8(i) => (4, i.into_raw()),
            other if other.color().has_alpha() => (4, other.to_rgba8().into_raw()),
            other => (3, other.to_rgb8().into_raw()),
        };
        Self::new(path, width, height, channels, texels)
    }

    /// An image from raw texels (`channels` bytes each, rows top to bottom).
    pub fn new(path: &Path, width: u32, height: u32, channels: u8, texels: Vec<u8>) -> Image {
        assert_eq!(texels.len(), width as usize * height as usize * channels as usize);
        let translucent = matches!(channels, 2 | 4)
            && texels
                .chunks_exact(channels as usize)
                .any(|t| t[channels as usize - 1] < 255);
        Image {
            path: path.into(),
            width,
            height,
            channels,
            texels,
            translucent,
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
        self.texels.capacity()
    }

    /// The four texels around `uv` and their bilinear weights.
    #[inline]
    fn footprint(&self, uv: Vec2, clamp: bool) -> ([usize; 4], [f32; 4]) {
        let wrap = |x: f32| if clamp { x.clamp(0.0, 1.0) } else { x - x.floor() };
        let (w, h) = (self.width as f32, self.height as f32);
        // Texel centres at half-integers; v = 0 is the bottom row.
        let x = wrap(uv.x) * w - 0.5;
        let y = (1.0 - wrap(uv.y)) * h - 0.5;
        let (x0, y0) = (x.floor(), y.floor());
        let (fx, fy) = (x - x0, y - y0);
        let index = |i: f32, n: u32| -> usize {
            let i = i as i64;
            let n = n as i64;
            (if clamp { i.clamp(0, n - 1) } else { i.rem_euclid(n) }) as usize
        };
        let (xa, xb) = (index(x0, self.width), index(x0 + 1.0, self.width));
        let (ya, yb) = (index(y0, self.height), index(y0 + 1.0, self.height));
        let row = self.width as usize;
        (
            [ya * row + xa, ya * row + xb, yb * row + xa, yb * row + xb],
            [(1.0 - fx) * (1.0 - fy), fx * (1.0 - fy), (1.0 - fx) * fy, fx * fy],
        )
    }

    /// The linear RGB of an sRGB-encoded colour map at `uv` (grey images give grey).
    pub fn colour(&self, uv: Vec2, clamp: bool) -> Vec3 {
        if !uv.is_finite() {
            return Vec3::ONE;
        }
        let (texels, weights) = self.footprint(uv, clamp);
        let table = srgb_table();
        let c = self.channels as usize;
        let mut sum = Vec3::ZERO;
        for (t, w) in texels.into_iter().zip(weights) {
            let px = &self.texels[t * c..t * c + c];
            let rgb = if c >= 3 {
                Vec3::new(table[px[0] as usize], table[px[1] as usize], table[px[2] as usize])
            } else {
                Vec3::splat(table[px[0] as usize])
            };
            sum += rgb * w;
        }
        sum
    }

    /// A linear value at `uv`: the alpha channel if `alpha` and there is one, else the first.
    pub fn value(&self, uv: Vec2, clamp: bool, alpha: bool) -> f32 {
        if !uv.is_finite() {
            return 1.0;
        }
        let (texels, weights) = self.footprint(uv, clamp);
        let c = self.channels as usize;
        let k = if alpha && self.has_alpha() { c - 1 } else { 0 };
        let mut sum = 0.0;
        for (t, w) in texels.into_iter().zip(weights) {
            sum += self.texels[t * c + k] as f32 * w;
        }
        sum / 255.0
    }
}

/// Finds the file an MTL names, relative to the MTL's folder `dir`: as written, then matching
/// each component without regard to case (files made on Windows), then by its base name in
/// `dir` (absolute paths from the exporting machine).
pub fn find(dir: &Path, name: &str) -> Option<PathBuf> {
    let name = name.replace('\\', "/");
    let direct = dir.join(&name);
    if direct.exists() {
        return Some(direct);
    }
    let relative = Path::new(&name);
    if relative.is_relative() {
        if let Some(p) = find_ignoring_case(dir, relative) {
            return Some(p);
        }
    }
    let base = relative.file_name()?;
    let in_dir = dir.join(base);
    if in_dir.exists() {
        return Some(in_dir);
    }
    find_ignoring_case(dir, Path::new(base))
}

fn find_ignoring_case(dir: &Path, relative: &Path) -> Option<PathBuf> {
    let mut at = dir.to_path_buf();
    for part in relative.components() {
        use std::path::Component;
        match part {
            Component::Normal(want) => {
                let want = want.to_string_lossy().to_lowercase();
                let found = std::fs::read_dir(&at)
                    .ok()?
                    .filter_map(|e| e.ok())
                    .find(|e| e.file_name().to_string_lossy().to_lowercase() == want)?;
                at = found.path();
            }
            Component::CurDir => {}
            Component::ParentDir => at.push(".."),
            _ => return None,
        }
    }
    Some(at)
}

#[cfg(test)]
mod tests {
    use super::*;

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
        assert_eq!(img.colour(Vec2::new(0.25, 0.25), true), Vec3::ONE);
        assert_eq!(img.colour(Vec2::new(0.25, 0.75), true), Vec3::ZERO);
        assert_eq!(img.value(Vec2::new(0.25, 0.75), true, true), 0.0);
        assert_eq!(img.value(Vec2::new(0.75, 0.75), true, true), 1.0);
        assert!(img.is_translucent());
    }

    #[test]
    fn filtering_is_bilinear_in_linear_space_and_wraps() {
        let img = checker2x2();
        // Halfway between a black and a white texel: 0.5 in linear space (not sRGB 0.5).
        let mid = img.colour(Vec2::new(0.5, 0.25), true);
        assert!((mid - Vec3::splat(0.5)).abs().max_element() < 1e-6, "{mid}");
        // Repeat: u = 1.25 is u = 0.25; clamp: it is the right edge.
        assert_eq!(img.colour(Vec2::new(1.25, 0.25), false), Vec3::ONE);
        assert_eq!(img.colour(Vec2::new(1.25, 0.25), true), Vec3::ZERO);
        // sRGB 128 is linear ~0.216.
        let grey = Image::new(Path::new("g.png"), 1, 1, 1, vec![128]);
        assert!((grey.colour(Vec2::ZERO, false).x - 0.2158605).abs() < 1e-5);
        assert!((grey.value(Vec2::ZERO, false, false) - 128.0 / 255.0).abs() < 1e-6);
    }

    #[test]
    fn names_are_found_as_exporters_write_them() {
        let d = std::env::temp_dir().join(format!("whitted-find-{}", std::process::id()));
        std::fs::create_dir_all(d.join("Textures")).unwrap();
        std::fs::write(d.join("Textures/Leaf.PNG"), b"x").unwrap();
        let want = Some(d.join("Textures/Leaf.PNG"));
        assert_eq!(find(&d, "Textures/Leaf.PNG"), want);
        assert_eq!(find(&d, "textures\\leaf.png"), want);
        std::fs::write(d.join("bark.jpg"), b"x").unwrap();
        assert_eq!(find(&d, "C:\\Users\\artist\\maps\\bark.jpg"), Some(d.join("bark.jpg")));
        assert_eq!(find(&d, "missing.png"), None);
        std::fs::remove_dir_all(d).unwrap();
    }
}
