use glam::Vec3;

/// An axis-aligned bounding box. The empty box has `min = +inf`, `max = -inf`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Aabb {
    pub min: Vec3,
    pub max: Vec3,
}

impl Default for Aabb {
    fn default() -> Self {
        Self::EMPTY
    }
}

impl Aabb {
    pub const EMPTY: Aabb = Aabb {
        min: Vec3::splat(f32::INFINITY),
        max: Vec3::splat(f32::NEG_INFINITY),
    };

    pub fn new(min: Vec3, max: Vec3) -> Self {
        Self { min, max }
    }

    pub fn from_point(p: Vec3) -> Self {
        Self { min: p, max: p }
    }

    pub fn is_empty(&self) -> bool {
        self.min.cmpgt(self.max).any()
    }

    pub fn grow(&mut self, p: Vec3) {
        self.min = self.min.min(p);
        self.max = self.max.max(p);
    }

    pub fn union(&self, o: &Aabb) -> Aabb {
        Aabb {
            min: self.min.min(o.min),
            max: self.max.max(o.max),
        }
    }

    pub fn center(&self) -> Vec3 {
        0.5 * (self.min + self.max)
    }

    pub fn extent(&self) -> Vec3 {
        (self.max - self.min).max(Vec3::ZERO)
    }

    pub fn diagonal(&self) -> f32 {
        if self.is_empty() {
            0.0
        } else {
            self.extent().length()
        }
    }

    /// Surface area; zero for an empty box.
    pub fn area(&self) -> f32 {
        if self.is_empty() {
            return 0.0;
        }
        let e = self.extent();
        2.0 * (e.x * e.y + e.y * e.z + e.z * e.x)
    }

    pub fn contains(&self, p: Vec3) -> bool {
        p.cmpge(self.min).all() && p.cmple(self.max).all()
    }

    /// The reciprocal of a ray direction for [`Aabb::hit`], clamped to finite values so that an
    /// axis-parallel ray lying exactly on a slab computes `0·big = 0` rather than `0·inf = NaN`.
    #[inline(always)]
    pub fn inv_dir(dir: Vec3) -> Vec3 {
        dir.recip().clamp(Vec3::splat(-f32::MAX), Vec3::splat(f32::MAX))
    }

    /// Slab test against a ray given its reciprocal direction (from [`Aabb::inv_dir`]);
    /// returns the entry distance. Boxes are closed: a ray touching a face hits.
    #[inline(always)]
    pub fn hit(&self, origin: Vec3, inv_dir: Vec3, t_min: f32, t_max: f32) -> Option<f32> {
        let t0 = (self.min - origin) * inv_dir;
        let t1 = (self.max - origin) * inv_dir;
        // Plain comparisons (one instruction each) rather than `f32::min`/`max`, whose NaN
        // handling costs three: nothing here is NaN (finite boxes, a clamped reciprocal).
        let min = |a: f32, b: f32| if a < b { a } else { b };
        let max = |a: f32, b: f32| if a > b { a } else { b };
        let near = max(max(min(t0.x, t1.x), min(t0.y, t1.y)), max(min(t0.z, t1.z), t_min));
        let far = min(min(max(t0.x, t1.x), max(t0.y, t1.y)), min(max(t0.z, t1.z), t_max));
        // Robust traversal (Ize 2013): `(b − o)·inv` is off by at most γ(3) relatively, so the
        // far bound is widened by 2γ(3) and rounding never culls a ray through an edge or corner.
        const SLACK: f32 = 1.0 + 2.0 * (3.0 * f32::EPSILON * 0.5) / (1.0 - 3.0 * f32::EPSILON * 0.5);
        if near <= far * SLACK {
            Some(near)
        } else {
            None
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn empty_box_has_no_area_and_unions_cleanly() {
        let e = Aabb::EMPTY;
        assert!(e.is_empty());
        assert_eq!(e.area(), 0.0);
        let b = Aabb::new(Vec3::ZERO, Vec3::ONE);
        assert_eq!(e.union(&b), b);
        assert_eq!(b.area(), 6.0);
    }

    #[test]
    fn slab_test_handles_axis_parallel_rays() {
        let b = Aabb::new(Vec3::ZERO, Vec3::ONE);
        let dir = Vec3::new(1.0, 0.0, 0.0);
        let inv = Aabb::inv_dir(dir);
        // Origin exactly on the y = 0 slab: 0·inf is NaN, which min/max must ignore.
        assert!(b.hit(Vec3::new(-1.0, 0.0, 0.5), inv, 0.0, f32::INFINITY).is_some());
        assert!(b.hit(Vec3::new(-1.0, 2.0, 0.5), inv, 0.0, f32::INFINITY).is_none());
        assert!(b.hit(Vec3::new(-1.0, 0.5, 0.5), inv, 0.0, 0.5).is_none());
    }
}
