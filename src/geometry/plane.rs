use super::{Aabb, Ray};
use glam::Vec3;

/// The course notes' plane `a x + b y + c z + d = 0`, with `(a, b, c)` unit length.
///
/// Embree's user geometry needs finite bounds, so a plane carries a `reach`: the box (usually
/// the scene bounds grown a thousandfold, see `scene::Scene::finish`) outside of which it does
/// not exist. Both backends call [`Plane::intersect`], which applies it, so they agree exactly.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Plane {
    /// Unit normal `(a, b, c)`.
    pub normal: Vec3,
    /// The plane's `d`: `n·p + d = 0` on the plane.
    pub d: f32,
    /// The finite box the plane is clipped to, the same in both backends (`Scene::finish` sets it).
    pub reach: Aabb,
}

impl Plane {
    /// The plane through `point` with the given (non-zero) normal, unbounded until given a reach.
    pub fn new(normal: Vec3, point: Vec3) -> Self {
        let n = normal.normalize();
        Self {
            normal: n,
            d: -n.dot(point),
            reach: Aabb::new(Vec3::splat(f32::MIN), Vec3::splat(f32::MAX)),
        }
    }

    /// The part of `reach` the plane passes through (what Embree is told its bounds are).
    pub fn bounds(&self) -> Aabb {
        // Project the reach box onto the plane: for an axis-aligned plane the box is flat.
        let n = self.normal;
        let mut b = self.reach;
        for axis in 0..3 {
            if n[axis].abs() == 1.0 {
                let v = -self.d * n[axis];
                b.min[axis] = v;
                b.max[axis] = v;
            }
        }
        b
    }

    /// `t = −(a x1 + b y1 + c z1 + d) / (a dx + b dy + c dz)`; a zero denominator means the ray
    /// is parallel to the plane: no hit. Hits outside `reach` are no hits.
    #[inline]
    pub fn intersect(&self, ray: &Ray, t_min: f32, t_max: f32) -> Option<f32> {
        let denom = self.normal.dot(ray.dir);
        if denom == 0.0 {
            return None;
        }
        let t = -(self.normal.dot(ray.origin) + self.d) / denom;
        if t > t_min && t < t_max && t.is_finite() && self.reach.contains(ray.at(t)) {
            Some(t)
        } else {
            None
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn floor() -> Plane {
        Plane::new(Vec3::Y, Vec3::ZERO)
    }

    #[test]
    fn downward_ray_hits_floor() {
        let ray = Ray::new(Vec3::new(1.0, 2.0, 3.0), Vec3::new(0.0, -1.0, 0.0));
        assert_eq!(floor().intersect(&ray, 0.0, f32::INFINITY), Some(2.0));
    }

    #[test]
    fn parallel_ray_misses() {
        let ray = Ray::new(Vec3::new(0.0, 1.0, 0.0), Vec3::X);
        assert_eq!(floor().intersect(&ray, 0.0, f32::INFINITY), None);
        let on = Ray::new(Vec3::ZERO, Vec3::X);
        assert_eq!(floor().intersect(&on, 0.0, f32::INFINITY), None);
    }

    #[test]
    fn plane_behind_origin_is_ignored() {
        let ray = Ray::new(Vec3::new(0.0, 2.0, 0.0), Vec3::Y);
        assert_eq!(floor().intersect(&ray, 0.0, f32::INFINITY), None);
    }

    #[test]
    fn reach_limits_the_plane() {
        let mut p = floor();
        p.reach = Aabb::new(Vec3::splat(-10.0), Vec3::splat(10.0));
        let near = Ray::new(Vec3::new(0.0, 1.0, 0.0), Vec3::new(1.0, -1.0, 0.0));
        assert!(p.intersect(&near, 0.0, f32::INFINITY).is_some());
        let far = Ray::new(Vec3::new(0.0, 1.0, 0.0), Vec3::new(100.0, -1.0, 0.0));
        assert!(p.intersect(&far, 0.0, f32::INFINITY).is_none());
        let b = p.bounds();
        assert_eq!(b.min.y, 0.0);
        assert_eq!(b.max.y, 0.0);
    }

    #[test]
    fn offset_tilted_plane() {
        let p = Plane::new(Vec3::new(1.0, 1.0, 0.0), Vec3::new(1.0, 0.0, 0.0));
        let ray = Ray::new(Vec3::new(0.0, 0.0, 0.0), Vec3::X);
        let t = p.intersect(&ray, 0.0, f32::INFINITY).unwrap();
        assert!((t - 1.0).abs() < 1e-6);
    }
}
