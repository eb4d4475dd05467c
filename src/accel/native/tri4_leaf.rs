//! [`Tri4`] as the leaf of a tree: its [`Leaf`] implementation, and its test against a packet's
//! rays a triangle at a time, the rays in lanes (as Embree's packet intersectors test a leaf):
//! where most of a packet's rays reach a leaf, four tests of eight rays do the work of up to
//! eight tests of four triangles. The arithmetic is `tri4.rs`'s (and so the scalar test's)
//! operation for operation, lane by lane, so each ray gets the bits its own test gives
//! (docs/ARCHITECTURE.md, "Coherent packets").

use super::leaf::{LaneHits, Leaf};
use super::packet::{Packet, RayHits, PACKET};
use super::simd::Compilation;
use super::tri4::{intersect4, ShearedRay, Tri4};
use crate::geometry::triangle::{self, RayShear};
use crate::geometry::{Hit, Ray};

/// A packet's rays in the form the watertight test wants, in lanes: every ray's axis
/// permutation is the same (the test's `kx`, `ky`, `kz`), and each has its own shear.
pub(crate) struct ShearedPacket {
    k: [usize; 3],
    /// Each ray's origin along `kx`, `ky` and `kz`.
    o: [[f32; PACKET]; 3],
    /// Each ray's shear `sx`, `sy`, `sz`.
    s: [[f32; PACKET]; 3],
}

/// A lane's flag as a sign bit, for `Compilation::signs` to gather into a mask.
#[inline(always)]
fn sign_bit(c: bool) -> f32 {
    f32::from_bits((c as u32) << 31)
}

impl ShearedPacket {
    /// The packet's shears, or `None` when its rays' dominant axes differ (they are then
    /// tested one by one). Every lane holds a ray (`Packet`'s unused lanes copy one in use).
    #[inline(always)]
    pub fn new<C: Compilation>(p: &Packet<C>) -> Option<Self> {
        // `RayShear::new`'s choices, lane by lane, as sign masks: the dominant axis `kz` (the
        // first of the greatest magnitudes), then whether its component is negative.
        let d = &p.dir;
        let (mut x_first, mut y_first) = ([0.0f32; PACKET], [0.0f32; PACKET]);
        for r in 0..PACKET {
            let (ax, ay, az) = (d[0][r].abs(), d[1][r].abs(), d[2][r].abs());
            let x = (ax >= ay) & (ax >= az);
            x_first[r] = sign_bit(x);
            y_first[r] = sign_bit(!x & (ay >= az));
        }
        const ALL: u32 = (1 << PACKET) - 1;
        let kz = match (C::signs(&x_first), C::signs(&y_first)) {
            (ALL, 0) => 0,
            (0, ALL) => 1,
            (0, 0) => 2,
            _ => return None,
        };
        let mut negative = [0.0f32; PACKET];
        for r in 0..PACKET {
            negative[r] = sign_bit(d[kz][r] < 0.0);
        }
        let (mut kx, mut ky) = ((kz + 1) % 3, (kz + 2) % 3);
        match C::signs(&negative) {
            0 => {}
            ALL => std::mem::swap(&mut kx, &mut ky),
            _ => return None,
        }
        let mut s = [[0.0; PACKET]; 3];
        for r in 0..PACKET {
            let sz = 1.0 / d[kz][r];
            s[0][r] = d[kx][r] * sz;
            s[1][r] = d[ky][r] * sz;
            s[2][r] = sz;
        }
        let o = [p.org[kx], p.org[ky], p.org[kz]];
        Some(ShearedPacket { k: [kx, ky, kz], o, s })
    }
}

/// Triangle `lane` of `tri` against the rays in `rays`: `tri4::intersect4`'s arithmetic with
/// the triangle's coordinates splatted and the rays' in lanes. Where an edge function is an
/// exact zero, the scalar test decides that ray in f64, as it does for a single ray.
#[inline(always)]
pub(crate) fn intersect_rays<C: Compilation>(
    sp: &ShearedPacket,
    p: &Packet<C>,
    tri: &Tri4,
    lane: usize,
    rays: u32,
    t_min: f32,
    t_max: &[f32; PACKET],
) -> RayHits {
    let [kx, ky, kz] = sp.k;
    let v = tri.lanes();
    let vert = |i: usize| [v[i][kx][lane], v[i][ky][lane], v[i][kz][lane]];
    let (va, vb, vc) = (vert(0), vert(1), vert(2));
    let (o, s) = (&sp.o, &sp.s);
    let mut e = [[0.0; PACKET]; 3];
    let mut z = [[0.0; PACKET]; 3];
    let mut candidate = [0.0f32; PACKET];
    let mut zero = [0.0f32; PACKET];
    // Where the edge functions' signs disagree (some negative and some positive): no hit.
    let mut mixed = [0.0f32; PACKET];
    for r in 0..PACKET {
        let rel = |vt: &[f32; 3], i: usize| vt[i] - o[i][r];
        let (a_x, a_y, a_z) = (rel(&va, 0), rel(&va, 1), rel(&va, 2));
        let (b_x, b_y, b_z) = (rel(&vb, 0), rel(&vb, 1), rel(&vb, 2));
        let (c_x, c_y, c_z) = (rel(&vc, 0), rel(&vc, 1), rel(&vc, 2));
        let ax = a_x - s[0][r] * a_z;
        let ay = a_y - s[1][r] * a_z;
        let bx = b_x - s[0][r] * b_z;
        let by = b_y - s[1][r] * b_z;
        let cx = c_x - s[0][r] * c_z;
        let cy = c_y - s[1][r] * c_z;
        let (eu, ev, ew) = (cx * by - cy * bx, ax * cy - ay * cx, bx * ay - by * ax);
        e[0][r] = eu;
        e[1][r] = ev;
        e[2][r] = ew;
        z[0][r] = a_z;
        z[1][r] = b_z;
        z[2][r] = c_z;
        let any_zero = (eu == 0.0) | (ev == 0.0) | (ew == 0.0);
        let neg = (eu < 0.0) | (ev < 0.0) | (ew < 0.0);
        let pos = (eu > 0.0) | (ev > 0.0) | (ew > 0.0);
        candidate[r] = sign_bit(any_zero | (neg ^ pos));
        zero[r] = sign_bit(any_zero);
        mixed[r] = sign_bit(neg & pos);
    }
    let mut hits = RayHits {
        mask: 0,
        t: [0.0; PACKET],
        u: [0.0; PACKET],
        v: [0.0; PACKET],
    };
    if C::signs(&candidate) & rays == 0 {
        return hits;
    }
    let mut hit = [0.0f32; PACKET];
    for r in 0..PACKET {
        let (eu, ev, ew) = (e[0][r], e[1][r], e[2][r]);
        let det = eu + ev + ew;
        let az = s[2][r] * z[0][r];
        let bz = s[2][r] * z[1][r];
        let cz = s[2][r] * z[2][r];
        let t_scaled = eu * az + ev * bz + ew * cz;
        let inv_det = 1.0 / det;
        let t = t_scaled * inv_det;
        hit[r] = sign_bit(!mixed[r].is_sign_negative() & (det != 0.0) & (t > t_min) & (t < t_max[r]));
        hits.t[r] = t;
        hits.u[r] = ev * inv_det;
        hits.v[r] = ew * inv_det;
    }
    hits.mask = C::signs(&hit) & rays;
    let mut zeros = C::signs(&zero) & rays;
    if zeros == 0 {
        return hits;
    }
    let [a, b, c] = tri.vertices(lane);
    while zeros != 0 {
        let r = zeros.trailing_zeros() as usize;
        zeros &= zeros - 1;
        match triangle::intersect(&RayShear::new(&p.ray(r)), a, b, c, t_min, t_max[r]) {
            Some((t, u, v)) => {
                hits.mask |= 1 << r;
                (hits.t[r], hits.u[r], hits.v[r]) = (t, u, v);
            }
            None => hits.mask &= !(1 << r),
        }
    }
    hits
}

impl Leaf for Tri4 {
    type RayData = ShearedRay;

    #[inline(always)]
    fn prepare(ray: &Ray) -> ShearedRay {
        ShearedRay::new(RayShear::new(ray))
    }

    type PacketData = ShearedPacket;

    #[inline(always)]
    fn prepare_packet<C: Compilation>(p: &Packet<C>) -> Option<ShearedPacket> {
        ShearedPacket::new(p)
    }

    #[inline(always)]
    fn intersect_rays<C: Compilation>(
        &self,
        data: &ShearedPacket,
        p: &Packet<C>,
        lane: usize,
        rays: u32,
        t_min: f32,
        t_max: &[f32; PACKET],
    ) -> Option<RayHits> {
        if self.is_empty_lane(lane) {
            return None;
        }
        Some(intersect_rays(data, p, self, lane, rays, t_min, t_max))
    }

    #[inline(always)]
    fn intersect(&self, r: &ShearedRay, _ray: &Ray, t_min: f32, t_max: f32) -> LaneHits {
        let (hit, t, u, v) = intersect4(r, self, t_min, t_max);
        LaneHits {
            mask: hit.bitmask(),
            t: t.to_array(),
            u: u.to_array(),
            v: v.to_array(),
        }
    }

    fn hit(&self, lane: usize, _ray: &Ray, t: f32, u: f32, v: f32) -> Hit {
        let [a, b, c] = self.vertices(lane);
        let [geom_id, prim_id] = self.ids[lane];
        Hit {
            t,
            geom_id,
            prim_id,
            u,
            v,
            ng: (b - a).cross(c - a),
        }
    }

    #[inline]
    fn ids(&self, lane: usize) -> [u32; 2] {
        self.ids[lane]
    }

    #[cfg(test)]
    fn occupied(&self) -> usize {
        (0..4).filter(|&lane| !self.is_empty_lane(lane)).count()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::accel::native::simd::Baseline;
    use glam::Vec3;

    /// Each ray of a packet gets, from every triangle, the bits its own four-lane test gives:
    /// rays through the triangles' vertices and edges (exact zero edge functions), their
    /// insides and past them, each with its own `t_max`, in leaves of one to four triangles.
    /// Packets whose rays' dominant axes differ get no shears.
    #[test]
    fn each_ray_answers_as_its_own_test() {
        let mut rng = crate::util::random::SplitMix64::new(11);
        let mut f = || rng.f32();
        // Small whole coordinates: rays through vertices and edge midpoints give exact zeros.
        let grid = |u: f32| (u * 8.0).floor() - 4.0;
        let (mut hits, mut on_edges, mut mixed) = (0, 0, 0);
        for round in 0..6000 {
            let n = 1 + round % 4;
            let tris: Vec<[Vec3; 3]> = (0..n)
                .map(|_| [(); 3].map(|_| Vec3::new(grid(f()), grid(f()), grid(f()))))
                .collect();
            let leaf = Tri4::new(&tris, [[0, 0]; 4]);
            // Directions sharing their signs and (but for every seventh packet) their
            // dominant axis, with whole components.
            let signs = Vec3::new(f(), f(), f()).map(|s| if s < 0.5 { -1.0 } else { 1.0 });
            let (kz, mixing) = (round % 3, round % 7 == 0);
            let rays: Vec<Ray> = (0..PACKET)
                .map(|r| {
                    let [a, b, c] = tris[r % n];
                    let target = match r % 4 {
                        0 => a,
                        1 => (a + b) * 0.5,
                        2 => (a + b + c) / 3.0,
                        _ => Vec3::new(grid(f()), grid(f()), grid(f())),
                    };
                    let mut off = Vec3::new(f(), f(), f()).map(|u| 1.0 + (u * 4.0).floor());
                    if !mixing {
                        off[kz] += 8.0;
                    }
                    Ray::new(target + off * signs, -off * signs)
                })
                .collect();
            let p = Packet::<Baseline>::new(&rays).expect("the directions' signs agree");
            let shears: Vec<_> = rays.iter().map(|r| RayShear::new(r).parts()).collect();
            let Some(sp) = ShearedPacket::new(&p) else {
                assert!(shears.iter().any(|s| s.0 != shears[0].0), "round {round}: one axis");
                mixed += 1;
                continue;
            };
            for (r, (k, s)) in shears.iter().enumerate() {
                assert_eq!(sp.k, *k, "round {round}");
                let lanes = [sp.s[0][r], sp.s[1][r], sp.s[2][r]].map(f32::to_bits);
                assert_eq!(lanes, s.map(f32::to_bits), "round {round}, ray {r}");
            }
            let t_max: [f32; PACKET] = std::array::from_fn(|_| match f() {
                u if u < 0.5 => f32::INFINITY,
                u => 40.0 * (u - 0.5),
            });
            let rays_in = if round % 5 == 0 { (f() * 255.0) as u32 + 1 } else { 0xff };
            for lane in 0..n {
                let got = intersect_rays(&sp, &p, &leaf, lane, rays_in, 0.0, &t_max);
                assert_eq!(got.mask & !rays_in, 0, "round {round}: a ray not asked about");
                for (r, ray) in rays.iter().enumerate().filter(|(r, _)| rays_in >> r & 1 != 0) {
                    let want = leaf.intersect(&ShearedRay::new(RayShear::new(ray)), ray, 0.0, t_max[r]);
                    let hit = want.mask >> lane & 1 != 0;
                    assert_eq!(got.mask >> r & 1 != 0, hit, "round {round}, lane {lane}, ray {r}");
                    if hit {
                        let bits = |t: f32, u: f32, v: f32| [t, u, v].map(f32::to_bits);
                        assert_eq!(
                            bits(got.t[r], got.u[r], got.v[r]),
                            bits(want.t[lane], want.u[lane], want.v[lane]),
                            "round {round}, lane {lane}, ray {r}"
                        );
                        hits += 1;
                        on_edges += (r % 4 < 2) as usize;
                    }
                }
            }
        }
        assert!(
            hits > 5_000 && on_edges > 2_000 && mixed > 100,
            "{hits} hits, {on_edges} through vertices or edges, {mixed} packets of mixed axes"
        );
    }
}
