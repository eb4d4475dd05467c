//! Origins for secondary rays that never re-hit the surface they leave: Wächter and Binder,
//! "A Fast and Robust Method for Avoiding Self-Intersection", Ray Tracing Gems ch. 6. The point
//! is pushed along the geometric normal by a few ulps of its own magnitude (a fixed epsilon is
//! too big for small scenes and too small for large ones), with a small absolute push near zero.

use glam::Vec3;

const ORIGIN: f32 = 1.0 / 32.0;
const FLOAT_SCALE: f32 = 1.0 / 65536.0;
const INT_SCALE: f32 = 256.0;

/// `p` moved off the surface to the side `n` points to (`n` unit, geometric).
pub fn offset_ray_origin(p: Vec3, n: Vec3) -> Vec3 {
    let mut out = Vec3::ZERO;
    for k in 0..3 {
        let of_i = (INT_SCALE * n[k]) as i32;
        let bits = p[k].to_bits() as i32;
        let moved = f32::from_bits(bits.wrapping_add(if p[k] < 0.0 { -of_i } else { of_i }) as u32);
        out[k] = if p[k].abs() < ORIGIN {
            p[k] + FLOAT_SCALE * n[k]
        } else {
            moved
        };
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn moves_to_the_normal_side_at_every_scale() {
        for scale in [1e-3f32, 0.5, 1.0, 1e3, 1e5] {
            let p = Vec3::new(scale, -scale, 0.25 * scale);
            for n in [Vec3::X, -Vec3::X, Vec3::Y, -Vec3::Y, Vec3::new(0.6, 0.0, -0.8)] {
                let q = offset_ray_origin(p, n);
                assert!((q - p).dot(n) > 0.0, "scale {scale} n {n:?}");
                assert!((q - p).length() < 1e-3 * scale.max(1.0));
            }
        }
    }
}
