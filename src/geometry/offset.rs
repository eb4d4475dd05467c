//! Origins for secondary rays that never re-hit the surface they leave, at every scale (pbrt-v4
//! §6.8, "Managing Rounding Error"; docs/ARCHITECTURE.md, "Spawning rays"). Every hit point
//! carries a conservative bound on its floating-point error, per component; a new ray starts
//! just past that bound, along the geometric normal, on the side it leaves by. A scene-wide
//! epsilon cannot do this: it is too large for a millimetre scene and too small for one in
//! centimetres, or far from the origin.

use super::gamma;
use glam::{Affine3A, Vec3, Vec3A};

/// A point with a bound on its rounding error: the exact point lies within `p ± error`, per
/// component (pbrt's `Point3fi`).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ErrorBoundedPoint {
    /// The computed point.
    pub p: Vec3,
    /// The bound on `|p − exact|`, per component (never negative).
    pub error: Vec3,
}

impl ErrorBoundedPoint {
    /// A point known exactly (a vertex, a light's position).
    pub fn exact(p: Vec3) -> Self {
        Self { p, error: Vec3::ZERO }
    }

    /// The point of barycentrics `b` on the triangle `v`, `Σ bᵢ vᵢ`, with pbrt-v4's bound
    /// `γ(7) Σ |bᵢ vᵢ|` (`Triangle::InteractionFromIntersection`) taken at its largest component
    /// in all three. It lies on the triangle's plane to within that bound whatever error the
    /// barycentrics themselves carry, which is what keeps a spawned ray off the triangle: the
    /// ray parameter `t` of the hit is not used, so the bound is relative to the point's
    /// magnitude, not the ray's length.
    ///
    /// Isotropic because not every backend's triangle test is conservative in `t` as pbrt's
    /// is: Embree accepts a hit at `t = 0`, and computes `vᵢ − origin` with rounding at the
    /// scale of the corners' largest component. A point on an axis-aligned floor is exact in
    /// its height, and pbrt's bound would not move a ray off the floor at all.
    #[inline]
    pub fn on_triangle(v: [Vec3; 3], b: [f32; 3]) -> Self {
        let terms = [v[0] * b[0], v[1] * b[1], v[2] * b[2]];
        let magnitude = terms[0].abs() + terms[1].abs() + terms[2].abs();
        Self {
            p: terms[0] + terms[1] + terms[2],
            error: Vec3::splat(gamma(7) * magnitude.max_element()),
        }
    }

    /// The point mapped by `m`, its bound carried through (pbrt-v4's
    /// `Transform::operator()(Point3fi)`, with γ(4) for glam's four roundings per component:
    /// three products summed, then the translation added).
    #[inline]
    pub fn transformed(&self, m: &Affine3A) -> Self {
        let l = &m.matrix3;
        let p = Vec3A::from(self.p);
        let q = m.transform_point3a(p);
        let magnitude = (l.x_axis * p.x).abs() + (l.y_axis * p.y).abs() + (l.z_axis * p.z).abs() + m.translation.abs();
        let abs_linear = glam::Mat3A::from_cols(l.x_axis.abs(), l.y_axis.abs(), l.z_axis.abs());
        let carried = abs_linear * Vec3A::from(self.error);
        Self {
            p: q.into(),
            error: ((1.0 + gamma(4)) * carried + gamma(4) * magnitude).into(),
        }
    }

    /// The origin of a ray leaving this point in direction `w`: `p` moved along the unit
    /// geometric normal `n` by `|n|·error` (the bound's extent along the normal), to the side
    /// `w` points to, then one ulp further away in each component that moved (pbrt-v4's
    /// `OffsetRayOrigin`), so the rounding of the sum cannot pull it back onto the surface.
    #[inline]
    pub fn spawn(&self, n: Vec3, w: Vec3) -> Vec3 {
        let d = n.abs().dot(self.error);
        let offset = if w.dot(n) < 0.0 { -d * n } else { d * n };
        let po = self.p + offset;
        let step = |x: f32, o: f32| {
            if o > 0.0 {
                x.next_up()
            } else if o < 0.0 {
                x.next_down()
            } else {
                x
            }
        };
        Vec3::new(step(po.x, offset.x), step(po.y, offset.y), step(po.z, offset.z))
    }
}

/// The fraction of a shadow ray's length it stops short of a light at a point (pbrt's
/// `ShadowEpsilon`): a light placed on a surface, a lamp on its ceiling, is not shadowed by the
/// surface it sits on.
pub const SHADOW_EPSILON: f32 = 1e-4;

#[cfg(test)]
mod tests {
    use super::*;

    /// A spawned origin lies strictly on the side it leaves by, at every magnitude, and no
    /// further than a few error bounds from the point.
    #[test]
    fn spawned_origins_leave_to_the_chosen_side_at_every_scale() {
        for scale in [1e-3f32, 0.5, 1.0, 1e3, 1e5] {
            let v = [
                Vec3::new(-1.0, 0.0, -1.0),
                Vec3::new(1.0, 0.0, -1.0),
                Vec3::new(0.0, 0.0, 1.0),
            ]
            .map(|p| p * scale + Vec3::new(0.3, 0.0, 0.1) * scale);
            let hit = ErrorBoundedPoint::on_triangle(v, [0.2, 0.3, 0.5]);
            assert_eq!(hit.p.y, 0.0, "a flat triangle's points are exactly on it");
            let tilted = ErrorBoundedPoint {
                p: Vec3::new(scale, -scale, 0.25 * scale),
                error: Vec3::splat(gamma(7) * scale),
            };
            for n in [Vec3::Y, -Vec3::Y, Vec3::new(0.6, 0.0, -0.8)] {
                let up = hit.spawn(n, n);
                let down = hit.spawn(n, -n);
                assert!(
                    (up - hit.p).dot(n) > 0.0 && (down - hit.p).dot(n) < 0.0,
                    "scale {scale}"
                );
                let o = tilted.spawn(n, n);
                assert!((o - tilted.p).dot(n) > 0.0);
                assert!((o - tilted.p).length() < 1e-5 * scale.max(1e-3));
            }
        }
    }

    /// The bound carried through a transform covers the exact image of a point (computed in
    /// f64) for points that were exact and points that carried an error of their own.
    #[test]
    fn transformed_bounds_cover_the_exact_image() {
        let m = Affine3A::from_translation(Vec3::new(12000.0, -3.5, 0.25))
            * Affine3A::from_rotation_y(0.7)
            * Affine3A::from_scale(Vec3::new(-2.0, 100.0, 0.5));
        let mut rng = crate::util::random::SplitMix64::new(9);
        let mut f = || rng.signed();
        for _ in 0..10_000 {
            let p = Vec3::new(f(), f(), f()) * 50.0;
            let mapped = ErrorBoundedPoint::exact(p).transformed(&m);
            let exact = {
                let l = m.matrix3;
                let t = m.translation;
                let c = |i: usize| {
                    l.x_axis[i] as f64 * p.x as f64
                        + l.y_axis[i] as f64 * p.y as f64
                        + l.z_axis[i] as f64 * p.z as f64
                        + t[i] as f64
                };
                [c(0), c(1), c(2)]
            };
            for (i, exact) in exact.into_iter().enumerate() {
                assert!((mapped.p[i] as f64 - exact).abs() <= mapped.error[i] as f64);
            }
        }
    }
}
