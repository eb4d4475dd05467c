//! Four triangles in SIMD-friendly layout (structure of arrays, glam's SSE `Vec4` lanes) and the
//! watertight test of `geometry::triangle` on all four at once. The arithmetic is the scalar
//! test's, operation for operation, so both give bit-identical `t`, `u` and `v`.

use crate::geometry::triangle::{self, RayShear};
use glam::{BVec4A, Vec3, Vec4};

/// Up to four triangles: `v[vertex][axis]` holds that coordinate of each lane's triangle.
/// Unused lanes have NaN vertices, which fail every comparison.
#[derive(Clone, Copy, Debug, bytemuck::Pod, bytemuck::Zeroable)]
#[repr(C, align(16))]
pub(crate) struct Tri4 {
    pub v: [[Vec4; 3]; 3],
    /// Each lane's `[geom_id, prim_id]`, read only for the final hit, but beside the
    /// vertices: a separate array would cost every hit ray a cache miss of its own.
    pub ids: [[u32; 2]; 4],
}

impl Tri4 {
    pub fn new(tris: &[[Vec3; 3]], ids: [[u32; 2]; 4]) -> Self {
        assert!(tris.len() <= 4 && !tris.is_empty());
        let mut v = [[Vec4::splat(f32::NAN); 3]; 3];
        for (lane, verts) in tris.iter().enumerate() {
            for (k, vert) in verts.iter().enumerate() {
                for axis in 0..3 {
                    v[k][axis][lane] = vert[axis];
                }
            }
        }
        Tri4 { v, ids }
    }

    /// The coordinates as arrays: glam indexes a `Vec4`'s lanes by a `match`, a jump table.
    pub(crate) fn lanes(&self) -> &[[[f32; 4]; 3]; 3] {
        bytemuck::cast_ref(&self.v)
    }

    pub(crate) fn is_empty_lane(&self, lane: usize) -> bool {
        self.lanes()[0][0][lane].is_nan()
    }

    pub fn vertices(&self, lane: usize) -> [Vec3; 3] {
        let v = self.lanes();
        let get = |k: usize| Vec3::new(v[k][0][lane], v[k][1][lane], v[k][2][lane]);
        [get(0), get(1), get(2)]
    }
}

/// The ray in the form the four-lane test wants: origin and shear splatted across lanes.
pub(crate) struct ShearedRay {
    pub shear: RayShear,
    o: [Vec4; 3],
    sx: Vec4,
    sy: Vec4,
    sz: Vec4,
    k: [usize; 3],
}

impl ShearedRay {
    #[inline(always)]
    pub fn new(shear: RayShear) -> Self {
        let o = shear.origin;
        let (k, s) = shear.parts();
        ShearedRay {
            shear,
            o: [Vec4::splat(o.x), Vec4::splat(o.y), Vec4::splat(o.z)],
            sx: Vec4::splat(s[0]),
            sy: Vec4::splat(s[1]),
            sz: Vec4::splat(s[2]),
            k,
        }
    }
}

/// Per lane: whether it hits with `t` in `(t_min, t_max)`, and `t`, `u`, `v` (valid where it hits).
#[inline(always)]
pub(crate) fn intersect4(r: &ShearedRay, tri: &Tri4, t_min: f32, t_max: f32) -> (BVec4A, Vec4, Vec4, Vec4) {
    let [kx, ky, kz] = r.k;
    let rel = |vert: usize, axis: usize| tri.v[vert][axis] - r.o[axis];
    let (a_x, a_y, a_z) = (rel(0, kx), rel(0, ky), rel(0, kz));
    let (b_x, b_y, b_z) = (rel(1, kx), rel(1, ky), rel(1, kz));
    let (c_x, c_y, c_z) = (rel(2, kx), rel(2, ky), rel(2, kz));
    let ax = a_x - r.sx * a_z;
    let ay = a_y - r.sy * a_z;
    let bx = b_x - r.sx * b_z;
    let by = b_y - r.sy * b_z;
    let cx = c_x - r.sx * c_z;
    let cy = c_y - r.sy * c_z;
    let u = cx * by - cy * bx;
    let v = ax * cy - ay * cx;
    let w = bx * ay - by * ax;
    let zero = Vec4::ZERO;
    let any_zero = u.cmpeq(zero) | v.cmpeq(zero) | w.cmpeq(zero);
    // Most leaves are missed on the edge signs alone: skip the depth and the division then. A
    // lane may hit only where the signs agree (negative or positive, not both: an unused
    // lane's NaNs are neither) or where one is an exact zero.
    let (neg, pos) = (
        u.cmplt(zero) | v.cmplt(zero) | w.cmplt(zero),
        u.cmpgt(zero) | v.cmpgt(zero) | w.cmpgt(zero),
    );
    if !(any_zero | (neg ^ pos)).any() {
        return (BVec4A::FALSE, zero, zero, zero);
    }
    let mut result = finish(r, u, v, w, a_z, b_z, c_z, t_min, t_max);
    if any_zero.any() {
        // An exact zero edge function: the scalar test decides that lane in f64.
        let (mut hit, mut t, mut uu, mut vv) = (result.0.bitmask(), result.1, result.2, result.3);
        for lane in 0..4 {
            if any_zero.test(lane) && !tri.is_empty_lane(lane) {
                let [p, q, s] = tri.vertices(lane);
                match triangle::intersect(&r.shear, p, q, s, t_min, t_max) {
                    Some((tt, a, b)) => {
                        hit |= 1 << lane;
                        t[lane] = tt;
                        uu[lane] = a;
                        vv[lane] = b;
                    }
                    None => hit &= !(1 << lane),
                }
            }
        }
        let mask = BVec4A::new(hit & 1 != 0, hit & 2 != 0, hit & 4 != 0, hit & 8 != 0);
        result = (mask, t, uu, vv);
    }
    result
}

#[allow(clippy::too_many_arguments)]
#[inline(always)]
fn finish(
    r: &ShearedRay,
    u: Vec4,
    v: Vec4,
    w: Vec4,
    a_z: Vec4,
    b_z: Vec4,
    c_z: Vec4,
    t_min: f32,
    t_max: f32,
) -> (BVec4A, Vec4, Vec4, Vec4) {
    let zero = Vec4::ZERO;
    let neg = u.cmplt(zero) | v.cmplt(zero) | w.cmplt(zero);
    let pos = u.cmpgt(zero) | v.cmpgt(zero) | w.cmpgt(zero);
    let det = u + v + w;
    let az = r.sz * a_z;
    let bz = r.sz * b_z;
    let cz = r.sz * c_z;
    let t_scaled = u * az + v * bz + w * cz;
    let inv_det = Vec4::ONE / det;
    let t = t_scaled * inv_det;
    let hit = !(neg & pos) & det.cmpne(zero) & t.cmpgt(Vec4::splat(t_min)) & t.cmplt(Vec4::splat(t_max));
    (hit, t, v * inv_det, w * inv_det)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::accel::native::leaf::Leaf;
    use crate::geometry::Ray;

    /// Every lane answers as the scalar test, in leaves of one to four triangles (the unused
    /// lanes' NaNs must neither keep nor stop the early exit), for rays through the triangles'
    /// vertices and edges (exact zero edge functions), their insides, and past them.
    #[test]
    fn each_lane_answers_as_the_scalar_test() {
        let mut rng = crate::util::random::SplitMix64::new(3);
        let mut f = || rng.f32();
        // Small whole coordinates: rays through vertices and edge midpoints give exact zeros.
        let grid = |u: f32| (u * 8.0).floor() - 4.0;
        let (mut hits, mut on_edges) = (0, 0);
        for round in 0..20_000 {
            let n = 1 + round % 4;
            let tris: Vec<[Vec3; 3]> = (0..n)
                .map(|_| [(); 3].map(|_| Vec3::new(grid(f()), grid(f()), grid(f()))))
                .collect();
            let leaf = Tri4::new(&tris, [[0, 0]; 4]);
            let [a, b, c] = tris[(round / 4) % n];
            let mode = round % 5;
            let target = match mode {
                0 => a,
                1 => (a + b) * 0.5,
                2 => (a + b + c) / 3.0,
                3 => a + (b - a) * f() * 0.5 + (c - a) * f() * 0.5,
                _ => Vec3::new(grid(f()), grid(f()), grid(f())),
            };
            let origin = Vec3::new(grid(f()), grid(f()), grid(f())) * 3.0;
            if (target - origin).length() < 1e-3 {
                continue;
            }
            let ray = Ray::new(origin, target - origin);
            let shear = RayShear::new(&ray);
            let got = leaf.intersect(&ShearedRay::new(shear), &ray, 0.0, f32::INFINITY);
            for (lane, [p, q, s]) in tris.iter().enumerate() {
                let want = triangle::intersect(&shear, *p, *q, *s, 0.0, f32::INFINITY);
                assert_eq!(
                    got.mask & (1 << lane) != 0,
                    want.is_some(),
                    "round {round}, lane {lane}"
                );
                if let Some((t, u, v)) = want {
                    let bits = |x: f32| x.to_bits();
                    assert_eq!(
                        (bits(got.t[lane]), bits(got.u[lane]), bits(got.v[lane])),
                        (bits(t), bits(u), bits(v)),
                        "round {round}, lane {lane}"
                    );
                    hits += 1;
                    on_edges += (mode < 2) as usize;
                }
            }
            assert_eq!(got.mask >> n, 0, "an unused lane hit");
        }
        assert!(
            hits > 5_000 && on_edges > 2_000,
            "{hits} hits, {on_edges} through vertices or edges"
        );
    }
}
