use super::{gamma, Aabb, ErrorBoundedPoint, Ray};
use glam::Vec3;

/// The course notes' sphere: centre `C`, radius `r`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Sphere {
    /// The centre `C`.
    pub center: Vec3,
    /// The radius `r`.
    pub radius: f32,
}

impl Sphere {
    /// A sphere of centre `center` and radius `radius`.
    pub fn new(center: Vec3, radius: f32) -> Self {
        Self { center, radius }
    }

    /// The box around the sphere.
    pub fn bounds(&self) -> Aabb {
        let r = Vec3::splat(self.radius);
        Aabb::new(self.center - r, self.center + r)
    }

    /// Outward unit normal at a point on the surface.
    pub fn normal_at(&self, p: Vec3) -> Vec3 {
        ((p - self.center) / self.radius).normalize()
    }

    /// The point `p` found near the surface (a ray's `origin + t·dir`, whose error grows with
    /// the ray's length) moved onto it, `C + r (p − C)/|p − C|`, with a bound that grows with the
    /// point's magnitude only: pbrt-v4's `γ(5)|p − C|` for the re-projection (`Sphere::
    /// InteractionFromIntersection`), one rounding more for the subtraction of `C`, and one of
    /// `|p|` for adding it back.
    pub fn surface_point(&self, p: Vec3) -> ErrorBoundedPoint {
        let q = p - self.center;
        let len = q.length();
        if len == 0.0 || !len.is_finite() {
            return ErrorBoundedPoint {
                p,
                error: gamma(5) * (p.abs() + Vec3::splat(self.radius)),
            };
        }
        let q = q * (self.radius / len);
        let p = self.center + q;
        ErrorBoundedPoint {
            p,
            error: gamma(6) * q.abs() + gamma(2) * (p.abs() + self.center.abs()),
        }
    }

    /// The nearest root of `a t² + b t + c = 0` in `(t_min, t_max)`, with `a = d·d`,
    /// `b = 2 d·(P1 − C)`, `c = |P1 − C|² − r²` (the course notes' `c`, regrouped).
    ///
    /// Numerically careful (Haines et al., Ray Tracing Gems ch. 7): the discriminant is taken from
    /// the closest-approach vector rather than `b² − 4ac`, which cancels catastrophically for small
    /// or distant spheres, and the roots come from `q = −½(b + sign(b)√Δ)` so neither subtracts
    /// nearly equal numbers. A tangent ray (Δ = 0) touches once and counts as a hit.
    #[inline]
    pub fn intersect(&self, ray: &Ray, t_min: f32, t_max: f32) -> Option<f32> {
        let d = ray.dir;
        let f = ray.origin - self.center;
        let a = d.dot(d);
        if a == 0.0 || !a.is_finite() {
            return None;
        }
        let half_b = f.dot(d); // b / 2
        let r2 = self.radius * self.radius;
        // f − (f·d / a) d: the vector from the centre to the ray's closest approach.
        let l = f - (half_b / a) * d;
        let quarter_disc = a * (r2 - l.dot(l)); // Δ / 4
        if quarter_disc < 0.0 {
            return None;
        }
        let c = f.dot(f) - r2;
        let q = -(half_b + half_b.signum() * quarter_disc.sqrt());
        let (t0, t1) = if q == 0.0 {
            // Tangent through the centre's plane with b = 0 and Δ = 0: one root.
            (0.0, 0.0)
        } else {
            let (x, y) = (c / q, q / a);
            if x <= y {
                (x, y)
            } else {
                (y, x)
            }
        };
        if t0 > t_min && t0 < t_max {
            Some(t0)
        } else if t1 > t_min && t1 < t_max {
            Some(t1)
        } else {
            None
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn unit() -> Sphere {
        Sphere::new(Vec3::ZERO, 1.0)
    }

    #[test]
    fn head_on_hits_front_surface() {
        let ray = Ray::new(Vec3::new(0.0, 0.0, 5.0), Vec3::new(0.0, 0.0, -1.0));
        let t = unit().intersect(&ray, 0.0, f32::INFINITY).unwrap();
        assert!((t - 4.0).abs() < 1e-6);
    }

    #[test]
    fn unnormalised_direction_gives_parametric_t() {
        let ray = Ray::new(Vec3::new(0.0, 0.0, 5.0), Vec3::new(0.0, 0.0, -2.0));
        let t = unit().intersect(&ray, 0.0, f32::INFINITY).unwrap();
        assert!((t - 2.0).abs() < 1e-6);
    }

    #[test]
    fn tangent_ray_touches_once() {
        let ray = Ray::new(Vec3::new(-5.0, 1.0, 0.0), Vec3::X);
        let t = unit().intersect(&ray, 0.0, f32::INFINITY).unwrap();
        assert!((t - 5.0).abs() < 1e-4);
        let above = Ray::new(Vec3::new(-5.0, 1.0001, 0.0), Vec3::X);
        assert!(unit().intersect(&above, 0.0, f32::INFINITY).is_none());
    }

    #[test]
    fn origin_inside_hits_far_side() {
        let ray = Ray::new(Vec3::new(0.0, 0.0, 0.5), Vec3::Z);
        let t = unit().intersect(&ray, 0.0, f32::INFINITY).unwrap();
        assert!((t - 0.5).abs() < 1e-6);
    }

    #[test]
    fn hits_behind_origin_are_ignored() {
        let ray = Ray::new(Vec3::new(0.0, 0.0, 5.0), Vec3::Z);
        assert!(unit().intersect(&ray, 0.0, f32::INFINITY).is_none());
    }

    #[test]
    fn t_max_clips_hits() {
        let ray = Ray::new(Vec3::new(0.0, 0.0, 5.0), -Vec3::Z);
        assert!(unit().intersect(&ray, 0.0, 3.9).is_none());
        assert!(unit().intersect(&ray, 4.1, 10.0).is_some()); // back side at t = 6
    }

    #[test]
    fn small_distant_sphere_keeps_precision() {
        // b² − 4ac loses every digit here; the careful form does not.
        let s = Sphere::new(Vec3::new(0.0, 0.0, -1.0e4), 1.0e-2);
        let ray = Ray::new(Vec3::ZERO, -Vec3::Z);
        let t = s.intersect(&ray, 0.0, f32::INFINITY).unwrap();
        assert!((t - (1.0e4 - 1.0e-2)).abs() < 2e-3, "t = {t}");
    }

    #[test]
    fn zero_direction_misses() {
        let ray = Ray::new(Vec3::new(0.0, 0.0, 0.5), Vec3::ZERO);
        assert!(unit().intersect(&ray, 0.0, f32::INFINITY).is_none());
    }
}
