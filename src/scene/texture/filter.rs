//! Texture lookups over a footprint: nearest, bilinear, trilinear (Williams, "Pyramidal
//! Parametrics", SIGGRAPH 1983) and the elliptically weighted average (Heckbert, "Fundamentals
//! of Texture Mapping and Image Warping", 1989), as pbrt-v4's `MIPMap::Filter` does them, over
//! pyramids of any size (docs/ARCHITECTURE.md, "Texture filtering").

use super::level::Level;
use super::wrap::Wrap;
use crate::settings::TextureFilter;
use glam::Vec2;
use std::ops::{Add, Mul};

/// What a lookup adds up: a colour or a single value.
pub trait Texel: Copy + Default + Add<Output = Self> + Mul<f32, Output = Self> {}
impl Texel for f32 {}
impl Texel for glam::Vec3 {}

/// The longest an EWA footprint may be for its width: past it the ellipse is widened, which
/// blurs a little across the direction of a very grazing view instead of reading hundreds of
/// texels (pbrt's default).
pub const MAX_ANISOTROPY: f32 = 8.0;
/// Entries of the Gaussian weight table over the ellipse's squared radius.
const WEIGHT_TABLE: usize = 128;

/// An image and the levels of its mip pyramid below it.
#[derive(Clone, Copy)]
pub struct Pyramid<'a> {
    /// The full-size image.
    pub base: &'a Level,
    /// Levels 1, 2, ... (empty when the filter needs none).
    pub below: &'a [Level],
}

impl Pyramid<'_> {
    fn level(&self, k: usize) -> &Level {
        if k == 0 {
            self.base
        } else {
            &self.below[(k - 1).min(self.below.len() - 1)]
        }
    }

    fn count(&self) -> usize {
        1 + self.below.len()
    }
}

/// Where a lookup reads: `st = (u, 1 − v)` in image widths (rows run down), and the footprint
/// of a pixel there, the changes of `st` from one pixel to the next across (`dx`) and down
/// (`dy`) the image.
#[derive(Clone, Copy, Debug)]
pub struct Lookup {
    /// The centre.
    pub st: Vec2,
    /// One pixel across.
    pub dx: Vec2,
    /// One pixel down.
    pub dy: Vec2,
    /// What happens past the edges along s and t.
    pub wrap: [Wrap; 2],
}

/// `filter` over the footprint of `q` in `p`; `texel` reads one texel (by index) of a level.
/// `nearest_up_close`: the nearest texel where a texel covers more than a pixel (a glTF
/// sampler's `NEAREST` magnification).
pub fn filtered<T: Texel>(
    p: Pyramid,
    filter: TextureFilter,
    q: &Lookup,
    nearest_up_close: bool,
    texel: impl Fn(&Level, usize) -> T + Copy,
) -> T {
    let size = Vec2::new(p.base.width as f32, p.base.height as f32);
    let (dx, dy) = (q.dx * size, q.dy * size);
    let widest = dx.abs().max(dy.abs()).max_element();
    if nearest_up_close && widest <= 1.0 || filter == TextureFilter::Nearest {
        return nearest(p.base, q, texel);
    }
    if filter == TextureFilter::Bilinear || p.below.is_empty() || !widest.is_finite() {
        return bilinear(p.base, q, texel);
    }
    if filter == TextureFilter::Trilinear {
        return between_levels(p, widest.log2(), |l| bilinear(l, q, texel));
    }
    // EWA: the longer axis first; a footprint too thin for its length is widened.
    let (mut d0, mut d1) = (q.dx, q.dy);
    let (mut long, mut short) = (dx.length(), dy.length());
    if long < short {
        std::mem::swap(&mut d0, &mut d1);
        std::mem::swap(&mut long, &mut short);
    }
    if short * MAX_ANISOTROPY < long {
        let widen = long / (short * MAX_ANISOTROPY).max(f32::MIN_POSITIVE);
        if !widen.is_finite() {
            return bilinear(p.base, q, texel);
        }
        d1 *= widen;
        short *= widen;
    }
    // Up close (a texel wider than the footprint) the ellipse is the reconstruction filter's
    // own size: bilinear is that, at a quarter of the cost.
    if short == 0.0 || long <= 1.0 {
        return bilinear(p.base, q, texel);
    }
    between_levels(p, short.log2(), |l| ewa(l, q, d0, d1, texel))
}

/// `lookup` on the levels either side of fractional level `lod` (texels of `2^lod` full-size
/// texels), blended; the full-size image below 0, the last level past it.
fn between_levels<T: Texel>(p: Pyramid, lod: f32, lookup: impl Fn(&Level) -> T) -> T {
    let last = (p.count() - 1) as f32;
    if lod <= 0.0 {
        return lookup(p.base);
    }
    if lod >= last {
        return lookup(p.level(p.count() - 1));
    }
    let k = lod.floor();
    let f = lod - k;
    let k = k as usize;
    lookup(p.level(k)) * (1.0 - f) + lookup(p.level(k + 1)) * f
}

/// Texel coordinates of `q`'s centre on `l` (texel centres at half-integers).
#[inline]
fn texel_space(l: &Level, q: &Lookup) -> Vec2 {
    Vec2::new(
        q.wrap[0].fold(q.st.x) * l.width as f32 - 0.5,
        q.wrap[1].fold(q.st.y) * l.height as f32 - 0.5,
    )
}

/// The texel of `l` nearest `q`'s centre.
pub fn nearest<T: Texel>(l: &Level, q: &Lookup, texel: impl Fn(&Level, usize) -> T) -> T {
    let c = texel_space(l, q);
    let x = q.wrap[0].texel((c.x + 0.5).floor() as i64, l.width);
    let y = q.wrap[1].texel((c.y + 0.5).floor() as i64, l.height);
    texel(l, l.index(x, y))
}

/// The four texels of `l` around `q`'s centre, weighted bilinearly.
pub fn bilinear<T: Texel>(l: &Level, q: &Lookup, texel: impl Fn(&Level, usize) -> T) -> T {
    let c = texel_space(l, q);
    let (x0, y0) = (c.x.floor(), c.y.floor());
    let (fx, fy) = (c.x - x0, c.y - y0);
    let (x0, y0) = (x0 as i64, y0 as i64);
    let (xa, xb) = (q.wrap[0].texel(x0, l.width), q.wrap[0].texel(x0 + 1, l.width));
    let (ya, yb) = (q.wrap[1].texel(y0, l.height), q.wrap[1].texel(y0 + 1, l.height));
    texel(l, l.index(xa, ya)) * ((1.0 - fx) * (1.0 - fy))
        + texel(l, l.index(xb, ya)) * (fx * (1.0 - fy))
        + texel(l, l.index(xa, yb)) * ((1.0 - fx) * fy)
        + texel(l, l.index(xb, yb)) * (fx * fy)
}

/// The Gaussian-weighted average of the texels of `l` inside the ellipse with axes `d0`, `d1`
/// (in image widths) around `q`'s centre, widened by a texel so it always holds one.
fn ewa<T: Texel>(l: &Level, q: &Lookup, d0: Vec2, d1: Vec2, texel: impl Fn(&Level, usize) -> T) -> T {
    let size = Vec2::new(l.width as f32, l.height as f32);
    let c = texel_space(l, q);
    let (d0, d1) = (d0 * size, d1 * size);
    // The implicit ellipse A s² + B s t + C t² < 1 (pbrt-v4's `MIPMap::EWA`).
    let mut a = d0.y * d0.y + d1.y * d1.y + 1.0;
    let mut b = -2.0 * (d0.x * d0.y + d1.x * d1.y);
    let mut cc = d0.x * d0.x + d1.x * d1.x + 1.0;
    let inv_f = 1.0 / (a * cc - b * b * 0.25);
    a *= inv_f;
    b *= inv_f;
    cc *= inv_f;
    let det = 4.0 * a * cc - b * b;
    if !(det > 0.0 && det.is_finite()) {
        return bilinear(l, q, texel);
    }
    let (s_half, t_half) = (2.0 * (det * cc).sqrt() / det, 2.0 * (a * det).sqrt() / det);
    let (s0, s1) = ((c.x - s_half).ceil() as i64, (c.x + s_half).floor() as i64);
    let (t0, t1) = ((c.y - t_half).ceil() as i64, (c.y + t_half).floor() as i64);
    let table = weight_table();
    let (mut sum, mut weights) = (T::default(), 0.0f32);
    for it in t0..=t1 {
        let tt = it as f32 - c.y;
        // The row's span inside the ellipse: the roots of A s² + (B t) s + (C t² − 1) = 0.
        let disc = (b * tt) * (b * tt) - 4.0 * a * (cc * tt * tt - 1.0);
        if disc < 0.0 {
            continue;
        }
        let root = disc.sqrt();
        let lo = ((c.x + (-b * tt - root) / (2.0 * a)).ceil() as i64).max(s0);
        let hi = ((c.x + (-b * tt + root) / (2.0 * a)).floor() as i64).min(s1);
        if lo > hi {
            continue;
        }
        let row = q.wrap[1].texel(it, l.height);
        let mut column = q.wrap[0].texel(lo, l.width);
        for is in lo..=hi {
            let ss = is as f32 - c.x;
            let r2 = a * ss * ss + b * ss * tt + cc * tt * tt;
            if r2 < 1.0 {
                let w = table[((r2 * WEIGHT_TABLE as f32) as usize).min(WEIGHT_TABLE - 1)];
                sum = sum + texel(l, l.index(column, row)) * w;
                weights += w;
            }
            // The next column: one step along a repeating image, else wrapped afresh.
            column = match q.wrap[0] {
                Wrap::Repeat if column + 1 < l.width as usize => column + 1,
                Wrap::Repeat => 0,
                w => w.texel(is + 1, l.width),
            };
        }
    }
    if weights > 0.0 {
        sum * (1.0 / weights)
    } else {
        bilinear(l, q, texel)
    }
}

/// `e^(−2 r²) − e^(−2)` over the squared radius `r²` in [0, 1).
fn weight_table() -> &'static [f32; WEIGHT_TABLE] {
    static TABLE: std::sync::OnceLock<[f32; WEIGHT_TABLE]> = std::sync::OnceLock::new();
    TABLE.get_or_init(|| {
        std::array::from_fn(|i| {
            let r2 = i as f32 / (WEIGHT_TABLE - 1) as f32;
            (-2.0 * r2).exp() - (-2.0f32).exp()
        })
    })
}

#[cfg(test)]
mod tests {
    use super::super::level::Texels;
    use super::super::pyramid::pyramid;
    use super::*;

    /// A grey image of vertical stripes one texel wide, 0 and 1.
    fn stripes(n: u32) -> Level {
        let texels = (0..n * n).map(|i| (i % n % 2) as f32).collect();
        Level {
            width: n,
            height: n,
            channels: 1,
            texels: Texels::F32(texels),
        }
    }

    fn lookup(dx: Vec2, dy: Vec2) -> Lookup {
        Lookup {
            st: Vec2::new(0.37, 0.61),
            dx,
            dy,
            wrap: [Wrap::Repeat; 2],
        }
    }

    #[test]
    fn a_wide_footprint_averages_and_a_small_one_does_not() {
        let base = stripes(64);
        let below = pyramid(&base);
        let p = Pyramid {
            base: &base,
            below: &below,
        };
        let value = |l: &Level, t: usize| l.raw(t);
        let wide = lookup(Vec2::new(8.0 / 64.0, 0.0), Vec2::new(0.0, 8.0 / 64.0));
        for f in [TextureFilter::Ewa, TextureFilter::Trilinear] {
            let v: f32 = filtered(p, f, &wide, false, value);
            assert!((v - 0.5).abs() < 0.02, "{f:?}: {v}");
        }
        // Bilinear ignores the footprint: at the centre of a texel it reads that texel.
        let mut centre = wide;
        centre.st = Vec2::new(4.5 / 64.0, 0.5);
        let v: f32 = filtered(p, TextureFilter::Bilinear, &centre, false, value);
        assert_eq!(v, 0.0);
        // A footprint under a texel reads like bilinear.
        let mut small = centre;
        small.dx = Vec2::new(0.1 / 64.0, 0.0);
        small.dy = Vec2::new(0.0, 0.1 / 64.0);
        let e: f32 = filtered(p, TextureFilter::Trilinear, &small, false, value);
        assert_eq!(e, 0.0);
    }

    #[test]
    fn ewa_is_anisotropic() {
        // Stripes along t: a footprint long along t and thin across keeps them; one long
        // across s averages them away, where trilinear blurs both to the mean.
        let base = stripes(256);
        let below = pyramid(&base);
        let p = Pyramid {
            base: &base,
            below: &below,
        };
        let value = |l: &Level, t: usize| l.raw(t);
        let mut along = lookup(Vec2::new(0.2 / 256.0, 0.0), Vec2::new(0.0, 6.0 / 256.0));
        along.st = Vec2::new(5.5 / 256.0, 0.5); // the centre of a white stripe
        let e: f32 = filtered(p, TextureFilter::Ewa, &along, false, value);
        let t: f32 = filtered(p, TextureFilter::Trilinear, &along, false, value);
        assert!(e > 0.75, "ewa {e}");
        assert!((t - 0.5).abs() < 0.1, "trilinear {t}");
        let across = lookup(Vec2::new(6.0 / 256.0, 0.0), Vec2::new(0.0, 0.2 / 256.0));
        let e: f32 = filtered(p, TextureFilter::Ewa, &across, false, value);
        assert!((e - 0.5).abs() < 0.1, "ewa across {e}");
    }

    #[test]
    fn weights_fall_to_zero_at_the_rim() {
        let t = weight_table();
        assert!((t[0] - (1.0 - (-2.0f32).exp())).abs() < 1e-6);
        assert!(t[WEIGHT_TABLE - 1].abs() < 1e-6);
        assert!(t.windows(2).all(|w| w[0] > w[1]));
    }
}
