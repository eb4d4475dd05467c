use super::{gamma, Aabb, ErrorBoundedPoint, Ray};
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

    /// The point `p` found near the plane (a ray's `origin + t·dir`, whose error grows with the
    /// ray's length) moved onto it, `p − (n·p + d) n`, with a bound that grows with `|p|` and
    /// `d` only: the signed distance `n·p + d` is off by at most `γ(4)(|n|·|p| + |d|)`, and each
    /// component of the result takes two roundings of its own.
    pub fn surface_point(&self, p: Vec3) -> ErrorBoundedPoint {
        let n = self.normal;
        let h = n.dot(p) + self.d;
        let q = p - h * n;
        let h_error = gamma(4) * (n.abs().dot(p.abs()) + self.d.abs());
        ErrorBoundedPoint {
            p: q,
            error: (1.0 + gamma(2)) * h_error * n.abs() + gamma(2) * (q.abs() + (h * n).abs()),
        }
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

    /// [`Plane::intersect`] for `N` rays in lanes (`org[axis][lane]`, as a packet holds them),
    /// its operations lane by lane, so each lane gets its ray's bits: each lane's `t` where it
    /// hits, infinity where it does not.
    #[inline(always)]
    pub fn intersect_lanes<const N: usize>(
        &self,
        org: &[[f32; N]; 3],
        dir: &[[f32; N]; 3],
        t_min: f32,
        t_max: &[f32; N],
    ) -> [f32; N] {
        let (n, lo, hi) = (self.normal, self.reach.min, self.reach.max);
        let mut t_hit = [f32::INFINITY; N];
        for r in 0..N {
            let denom = n.x * dir[0][r] + n.y * dir[1][r] + n.z * dir[2][r];
            let t = -(n.x * org[0][r] + n.y * org[1][r] + n.z * org[2][r] + self.d) / denom;
            let inside = |a: usize| {
                let p = org[a][r] + t * dir[a][r];
                (p >= lo[a]) & (p <= hi[a])
            };
            let hit = (denom != 0.0) & (t > t_min) & (t < t_max[r]) & t.is_finite();
            t_hit[r] = if hit & inside(0) & inside(1) & inside(2) {
                t
            } else {
                f32::INFINITY
            };
        }
        t_hit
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

    /// Each lane answers as the ray's own test, bit for bit: tilted and axis-aligned planes with
    /// a reach, rays parallel to them, lying in them, starting behind them, leaving the reach,
    /// and each with its own `t_max`.
    #[test]
    fn lanes_answer_as_single_rays() {
        let mut rng = crate::util::random::SplitMix64::new(5);
        let mut f = || rng.signed();
        let (mut hits, mut misses) = (0, 0);
        for round in 0..3000 {
            let normal = match round % 3 {
                0 => Vec3::Y,
                1 => Vec3::new(f(), f(), f()),
                _ => Vec3::new(0.0, 1.0, (round % 5) as f32 * 0.25),
            };
            let mut p = Plane::new(normal + Vec3::splat(1e-3), Vec3::new(f(), f(), f()) * 4.0);
            p.reach = Aabb::new(Vec3::splat(-8.0), Vec3::splat(8.0));
            let rays: [Ray; 8] = std::array::from_fn(|r| {
                let origin = Vec3::new(f(), f(), f()) * 6.0;
                let dir = match r {
                    // Parallel to the plane, and in it.
                    0 => p.normal.any_orthonormal_vector(),
                    1 => return Ray::new(origin - p.normal * (p.normal.dot(origin) + p.d), Vec3::X),
                    _ => Vec3::new(f(), f(), f()) * if r == 7 { 30.0 } else { 1.0 },
                };
                Ray::new(origin, dir)
            });
            let org = std::array::from_fn(|a| rays.map(|r| r.origin[a]));
            let dir = std::array::from_fn(|a| rays.map(|r| r.dir[a]));
            let t_max: [f32; 8] = std::array::from_fn(|r| if r % 3 == 0 { f32::INFINITY } else { 4.0 * f().abs() });
            let t_min = if round % 4 == 0 { 0.5 } else { 0.0 };
            let got = p.intersect_lanes(&org, &dir, t_min, &t_max);
            for (r, ray) in rays.iter().enumerate() {
                let want = p.intersect(ray, t_min, t_max[r]).unwrap_or(f32::INFINITY);
                assert_eq!(got[r].to_bits(), want.to_bits(), "round {round}, ray {r}");
                if want.is_finite() {
                    hits += 1;
                } else {
                    misses += 1;
                }
            }
        }
        assert!(hits > 4000 && misses > 4000, "{hits} hits, {misses} misses");
    }
}
