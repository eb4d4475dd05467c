//! Watertight ray/triangle intersection (Woop, Benthin and Wald, JCGT 2013).
//!
//! The ray is sheared so that it points along +z from the origin; the triangle's 2D edge
//! functions are then evaluated exactly enough that a ray through a shared edge or vertex hits
//! at least one of the triangles that share it (falling back to f64 when an edge function is
//! zero in f32). The course notes' "intersect the plane, then test against the edges" in a form that
//! agrees with Embree along shared edges.

use super::Ray;
use glam::{Vec3, Vec3A};

/// Per-ray precomputation for [`intersect`]: the permutation and shear of the ray.
#[derive(Clone, Copy, Debug)]
pub struct RayShear {
    pub origin: Vec3,
    kx: usize,
    ky: usize,
    kz: usize,
    sx: f32,
    sy: f32,
    sz: f32,
}

impl RayShear {
    /// The axis permutation `[kx, ky, kz]` and shear `[sx, sy, sz]` (for SIMD versions of the test).
    pub fn parts(&self) -> ([usize; 3], [f32; 3]) {
        ([self.kx, self.ky, self.kz], [self.sx, self.sy, self.sz])
    }

    /// Branch-free, by a table lookup: for incoherent rays the dominant axis and its sign are
    /// coin tosses to the branch predictor, and glam reads a vector's lane at a run-time index
    /// through a `match`, a chain of branches per component (incoherent rays 0.96-1.00x the
    /// time of the branching form, in one process). The table ([`AXES`]) takes the choice from
    /// two vector masks, where selects took about twenty instructions, which the compiler
    /// spends on every ray, at the start of the traversal, whether it reaches a leaf or not
    /// (docs/ARCHITECTURE.md "Traversal"). (Inlined always: the native queries' compilations
    /// for AVX2 and AVX-512 call it per ray, and a copy kept out of line would be the
    /// baseline's.)
    #[inline(always)]
    pub fn new(ray: &Ray) -> Self {
        let dir = Vec3A::from(ray.dir);
        let a = dir.abs();
        // The comparisons that choose the dominant axis, and the components' signs, as the
        // bits of an index into the table of permutations: two masks from vector comparisons.
        let larger = Vec3A::new(a.x, a.x, a.y).cmpge(Vec3A::new(a.y, a.z, a.z)).bitmask();
        let [kx, ky, kz] = AXES[(larger | dir.is_negative_bitmask() << 3) as usize & 63];
        let (kx, ky, kz) = (kx as usize, ky as usize, kz as usize);
        // A fourth lane and the indices' masks: reads with no bounds checks.
        let d = dir.extend(0.0).to_array();
        let (kx, ky, kz) = (kx & 3, ky & 3, kz & 3);
        let sz = 1.0 / d[kz];
        Self {
            origin: ray.origin,
            kx,
            ky,
            kz,
            sx: d[kx] * sz,
            sy: d[ky] * sz,
            sz,
        }
    }
}

/// [`RayShear`]'s permutation `[kx, ky, kz]` for each index of six bits: bit 0 whether
/// `|x| ≥ |y|`, bit 1 `|x| ≥ |z|`, bit 2 `|y| ≥ |z|` (which choose the dominant axis `kz`, the
/// first of the greatest), bits 3–5 the signs of `x`, `y` and `z`. `kx` and `ky` follow `kz`
/// cyclically, swapped where `kz`'s component is negative, to keep the winding.
const AXES: [[u8; 3]; 64] = {
    let mut table = [[0; 3]; 64];
    let mut i = 0;
    while i < 64 {
        let kz = if i & 1 != 0 && i & 2 != 0 {
            0
        } else if i & 4 != 0 {
            1
        } else {
            2
        };
        let (kx, ky) = ((kz + 1) % 3, (kz + 2) % 3);
        table[i] = if i >> (3 + kz) & 1 != 0 {
            [ky, kx, kz]
        } else {
            [kx, ky, kz]
        };
        i += 1;
    }
    table
};

/// `(t, u, v)` of the hit with `t` in `(t_min, t_max)`, with Embree's barycentrics
/// (`p = (1-u-v)·v0 + u·v1 + v·v2`). Both faces count.
#[inline]
pub fn intersect(s: &RayShear, v0: Vec3, v1: Vec3, v2: Vec3, t_min: f32, t_max: f32) -> Option<(f32, f32, f32)> {
    let a = v0 - s.origin;
    let b = v1 - s.origin;
    let c = v2 - s.origin;
    let (kx, ky, kz) = (s.kx, s.ky, s.kz);
    let ax = a[kx] - s.sx * a[kz];
    let ay = a[ky] - s.sy * a[kz];
    let bx = b[kx] - s.sx * b[kz];
    let by = b[ky] - s.sy * b[kz];
    let cx = c[kx] - s.sx * c[kz];
    let cy = c[ky] - s.sy * c[kz];

    let mut u = cx * by - cy * bx; // weight of v0
    let mut v = ax * cy - ay * cx; // weight of v1
    let mut w = bx * ay - by * ax; // weight of v2
    if u == 0.0 || v == 0.0 || w == 0.0 {
        // An edge function is exactly zero in f32: decide the edge case in f64.
        let f = |p: f32, q: f32, r: f32, s_: f32| (p as f64 * q as f64 - r as f64 * s_ as f64) as f32;
        u = f(cx, by, cy, bx);
        v = f(ax, cy, ay, cx);
        w = f(bx, ay, by, ax);
    }
    if (u < 0.0 || v < 0.0 || w < 0.0) && (u > 0.0 || v > 0.0 || w > 0.0) {
        return None;
    }
    let det = u + v + w;
    if det == 0.0 {
        return None; // ray in the triangle's plane, or a degenerate triangle
    }
    let az = s.sz * a[kz];
    let bz = s.sz * b[kz];
    let cz = s.sz * c[kz];
    let t_scaled = u * az + v * bz + w * cz;
    let inv_det = 1.0 / det;
    let t = t_scaled * inv_det;
    if !(t > t_min && t < t_max) {
        return None;
    }
    Some((t, v * inv_det, w * inv_det))
}

/// Unit geometric normal `(v1 − v0) × (v2 − v0)`, Embree's convention.
pub fn normal(v0: Vec3, v1: Vec3, v2: Vec3) -> Vec3 {
    (v1 - v0).cross(v2 - v0).normalize_or_zero()
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The table's permutation is the one the branching form chooses: the first axis of the
    /// greatest magnitude as `kz`, the others cyclically after it, swapped where `kz`'s component
    /// is negative; ties, zeros and signed zeros included.
    #[test]
    fn the_shear_table_chooses_the_dominant_axis_and_keeps_the_winding() {
        let values = [0.0, -0.0, 1.0, -1.0, 2.0, -2.0, 0.5, -3.0];
        for &x in &values {
            for &y in &values {
                for &z in &values {
                    let d = [x, y, z];
                    if d.iter().all(|c| *c == 0.0) {
                        continue;
                    }
                    let a = d.map(f32::abs);
                    let kz = if a[0] >= a[1] && a[0] >= a[2] {
                        0
                    } else if a[1] >= a[2] {
                        1
                    } else {
                        2
                    };
                    let (mut kx, mut ky) = ((kz + 1) % 3, (kz + 2) % 3);
                    if d[kz] < 0.0 {
                        std::mem::swap(&mut kx, &mut ky);
                    }
                    let ray = Ray::new(Vec3::ZERO, Vec3::from(d));
                    let (k, s) = RayShear::new(&ray).parts();
                    assert_eq!(k, [kx, ky, kz], "direction {d:?}");
                    assert_eq!(s[2].to_bits(), (1.0 / d[kz]).to_bits());
                    assert_eq!(s[0].to_bits(), (d[kx] * s[2]).to_bits());
                }
            }
        }
    }

    fn tri() -> [Vec3; 3] {
        [
            Vec3::new(0.0, 0.0, 0.0),
            Vec3::new(1.0, 0.0, 0.0),
            Vec3::new(0.0, 1.0, 0.0),
        ]
    }

    fn shoot(o: Vec3, d: Vec3) -> Option<(f32, f32, f32)> {
        let [a, b, c] = tri();
        intersect(&RayShear::new(&Ray::new(o, d)), a, b, c, 0.0, f32::INFINITY)
    }

    #[test]
    fn hit_inside_gives_barycentrics() {
        let (t, u, v) = shoot(Vec3::new(0.25, 0.5, 2.0), -Vec3::Z).unwrap();
        assert!((t - 2.0).abs() < 1e-6);
        assert!((u - 0.25).abs() < 1e-6 && (v - 0.5).abs() < 1e-6);
        // And from behind (both faces count).
        assert!(shoot(Vec3::new(0.25, 0.5, -2.0), Vec3::Z).is_some());
    }

    #[test]
    fn miss_outside() {
        assert!(shoot(Vec3::new(0.8, 0.8, 1.0), -Vec3::Z).is_none());
        assert!(shoot(Vec3::new(-0.1, 0.5, 1.0), -Vec3::Z).is_none());
    }

    #[test]
    fn behind_origin_is_ignored() {
        assert!(shoot(Vec3::new(0.25, 0.25, 1.0), Vec3::Z).is_none());
    }

    #[test]
    fn ray_in_plane_misses() {
        assert!(shoot(Vec3::new(-1.0, 0.25, 0.0), Vec3::X).is_none());
    }

    #[test]
    fn grazing_shared_edge_hits_one_of_two_triangles() {
        // Two triangles sharing the diagonal from (1,0,0) to (0,1,0).
        let a = [
            Vec3::new(0.0, 0.0, 0.0),
            Vec3::new(1.0, 0.0, 0.0),
            Vec3::new(0.0, 1.0, 0.0),
        ];
        let b = [
            Vec3::new(1.0, 0.0, 0.0),
            Vec3::new(1.0, 1.0, 0.0),
            Vec3::new(0.0, 1.0, 0.0),
        ];
        let mut misses = 0;
        // Interior points of the diagonal (its ends are corners of the square the two make).
        for i in 1..1000 {
            let s = i as f32 / 1000.0;
            let p = Vec3::new(1.0 - s, s, 0.0);
            // Slightly oblique so the shear is non-trivial.
            let ray = Ray::new(p + Vec3::new(0.3, 0.1, 1.0), -Vec3::new(0.3, 0.1, 1.0));
            let sh = RayShear::new(&ray);
            let ha = intersect(&sh, a[0], a[1], a[2], 0.0, f32::INFINITY);
            let hb = intersect(&sh, b[0], b[1], b[2], 0.0, f32::INFINITY);
            if ha.is_none() && hb.is_none() {
                misses += 1;
            }
        }
        assert_eq!(misses, 0, "rays through the shared edge slipped through");
    }

    #[test]
    fn shared_vertex_is_watertight() {
        // A fan of six triangles around the origin; rays at the centre vertex must hit one.
        let ring: Vec<Vec3> = (0..6)
            .map(|k| {
                let a = k as f32 * std::f32::consts::TAU / 6.0;
                Vec3::new(a.cos(), a.sin(), 0.0)
            })
            .collect();
        for dir in [Vec3::new(0.1, 0.2, -1.0), Vec3::new(-0.3, 0.05, -1.0), -Vec3::Z] {
            let ray = Ray::new(Vec3::ZERO - 3.0 * dir, dir);
            let sh = RayShear::new(&ray);
            let hits = (0..6)
                .filter(|&k| intersect(&sh, Vec3::ZERO, ring[k], ring[(k + 1) % 6], 0.0, f32::INFINITY).is_some())
                .count();
            assert!(hits >= 1);
        }
    }

    #[test]
    fn degenerate_triangle_never_hits() {
        let sh = RayShear::new(&Ray::new(Vec3::new(0.5, 0.0, 1.0), -Vec3::Z));
        assert!(intersect(&sh, Vec3::ZERO, Vec3::X, Vec3::new(2.0, 0.0, 0.0), 0.0, f32::INFINITY).is_none());
    }

    #[test]
    fn normal_follows_embree_winding() {
        let [a, b, c] = tri();
        assert_eq!(normal(a, b, c), Vec3::Z);
    }
}
