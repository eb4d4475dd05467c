//! Packets of up to eight coherent rays (neighbouring primary rays) traced through one tree
//! together: a node's eight boxes are tested once for the whole packet, with interval bounds
//! over its rays (Wald et al., "Interactive Rendering with Coherent Ray Tracing", 2001; the
//! interval test of Boulos et al., "Packet-based Whitted and Distribution Ray Tracing", 2007),
//! and a leaf's box is then tested for each ray (in SIMD lanes over the rays) before each ray
//! that enters it tests the leaf's primitives with its own single-ray test, or, where many
//! enter a triangle leaf, the leaf is tested a triangle at a time against them in lanes
//! (`tri4_leaf.rs`), with each ray's own arithmetic.
//!
//! Why the answers are the single-ray ones: the interval bounds are computed with the same
//! roundings as each ray's own box test, from the packet's extreme origin and reciprocal
//! direction, and rounding is monotone, so the packet's entry bound is at most, and its exit
//! bound at least, what any of its rays computes; a node one ray would enter, the packet
//! enters. A leaf's rays are those whose own box test (the single-ray test, lane by lane)
//! passes, and each tests the leaf with its own `t_max`. Only the order leaves are visited in
//! differs, which decides only between hits at exactly the same `t` (docs/ARCHITECTURE.md,
//! "Coherent packets").

use super::layout::WIDTH;
use super::node::{max, min, near_far_rows, rows, FAR_SLACK};
use super::simd::Compilation;
use crate::geometry::{Aabb, Ray};
use glam::Vec3;
use std::marker::PhantomData;

/// Rays in a packet.
pub(crate) const PACKET: usize = 8;

/// The packet's rays in lanes, and the interval bounds over them. As in `node.rs`, the lanes
/// are arrays the compiler vectorises to each compilation's width.
///
/// Aligned to a cache line, as the single-ray stacks are (`traverse::LineAligned`, which says
/// why), so that its rows never straddle lines and the query holding it realigns its frame
/// (under `setarch -R`, twelve stack starts: the forest's packets 0.82-0.91x Embree's time
/// unaligned, 0.81-0.83x aligned; the city's 0.90-1.00x and 0.91-0.92x).
#[repr(align(64))]
pub(crate) struct Packet<C> {
    /// How many rays the packet holds (its first lanes).
    pub len: usize,
    /// The rays in use (a mask over lanes): all `len`, or at an instance those that
    /// entered its box. The others' lanes copy a ray in use, so that the bounds need no mask.
    pub active: u32,
    /// Which compilation of the queries uses it (`simd.rs`).
    compiled: PhantomData<C>,
    /// Which of min/max is the near plane per axis, the same for every ray of a packet: its row
    /// in a node (`node::rows`).
    near: [usize; 3],
    far: [usize; 3],
    /// Per ray, in lanes: origin, direction and reciprocal direction (as `BoxRay`).
    pub org: [[f32; PACKET]; 3],
    pub dir: [[f32; PACKET]; 3],
    inv: [[f32; PACKET]; 3],
    /// Per axis: the origin coordinate that gives the smallest entry distance to the near plane
    /// (the largest for a positive direction, the smallest for a negative), and the one that
    /// gives the largest exit distance from the far plane.
    org_near: [f32; 3],
    org_far: [f32; 3],
    /// Per axis, of the rays' reciprocals: the one that gives the smallest entry distance to the
    /// near plane where the box is ahead (the one of least magnitude), and the one that gives the
    /// largest exit distance from the far plane (of greatest magnitude). See [`Packet::test`].
    inv_near: [f32; 3],
    inv_far: [f32; 3],
}

impl<C: Compilation> Packet<C> {
    /// The packet of `rays` (one to [`PACKET`]), or `None` when their directions' signs differ
    /// on some axis (they then enter boxes through different planes: trace them singly).
    /// Inlined, so that each compilation vectorises it to its own width.
    #[inline(always)]
    pub fn new(rays: &[Ray]) -> Option<Self> {
        debug_assert!(!rays.is_empty() && rays.len() <= PACKET);
        // Origins and directions in lanes; unused lanes copy the first ray, so that the
        // interval bounds need no masking.
        let mut org = [[0.0; PACKET]; 3];
        let mut dir = [[0.0; PACKET]; 3];
        for lane in 0..PACKET {
            let ray = rays.get(lane).unwrap_or(&rays[0]);
            for a in 0..3 {
                org[a][lane] = ray.origin[a];
                dir[a][lane] = ray.dir[a];
            }
        }
        Self::filled(rays.len(), (1 << rays.len()) - 1, org, dir)
    }

    /// The packet of the rays `active` of `len` rays (its bit set for each in use, at least
    /// one), given in lanes (`org[axis][lane]`), as [`Packet::new`].
    #[inline(always)]
    pub fn from_lanes(
        len: usize,
        active: u32,
        mut org: [[f32; PACKET]; 3],
        mut dir: [[f32; PACKET]; 3],
    ) -> Option<Self> {
        debug_assert!(active != 0 && active >> len == 0);
        if active == (1 << len) - 1 {
            // Every ray in use, and the lanes past `len` already copy the first (`new`): no
            // blend (the forest's packets 0.95x the time, in-process A/B).
            return Self::filled(len, active, org, dir);
        }
        // The lanes not in use copy the first in use.
        let first = active.trailing_zeros() as usize;
        // Blended by bits, each lane's bit of `active` as a mask of all ones or all zeros (a
        // select per lane on the bit was 4-5% of the forest's packet time in perf; this way
        // its packets are 2-3% faster, in-process A/B).
        let mut keep = [0u32; PACKET];
        for (lane, k) in keep.iter_mut().enumerate() {
            *k = (active >> lane & 1).wrapping_neg();
        }
        for a in 0..3 {
            let (o, d) = (org[a][first].to_bits(), dir[a][first].to_bits());
            for lane in 0..PACKET {
                let k = keep[lane];
                org[a][lane] = f32::from_bits(org[a][lane].to_bits() & k | o & !k);
                dir[a][lane] = f32::from_bits(dir[a][lane].to_bits() & k | d & !k);
            }
        }
        Self::filled(len, active, org, dir)
    }

    /// As [`Packet::from_lanes`], where the lanes not in `active` already copy one that is.
    #[inline(always)]
    fn filled(len: usize, active: u32, org: [[f32; PACKET]; 3], dir: [[f32; PACKET]; 3]) -> Option<Self> {
        // Which plane is near: `BoxRay::new`'s choice, by the sign bit (the reciprocal's sign
        // is the direction's, -0.0 included), which every ray must share: one `movmskps` per
        // axis (the sign bits' AND and OR over the lanes were reduced in scalar registers:
        // packets 0.94-0.97x the time with the mask, in one process).
        const NEGATIVE: u32 = (1 << PACKET) - 1;
        let mut negative = [false; 3];
        for a in 0..3 {
            negative[a] = match C::signs(&dir[a]) {
                0 => false,
                NEGATIVE => true,
                _ => return None,
            };
        }
        // The reciprocals as `BoxRay::new` computes them (`Aabb::inv_dir`, kept finite), and
        // their least and greatest over the rays. Loops, not `array::map`, which is compiled
        // out of line and so for the baseline only. (`min` and `max` as `minps` and `maxps`:
        // the values are finite, and `f32::min`'s NaN handling would cost instructions.)
        let limit = |v: f32| max(min(v, f32::MAX), -f32::MAX);
        let mut inv = [[0.0; PACKET]; 3];
        let (mut inv_lo, mut inv_hi) = ([0.0; 3], [0.0; 3]);
        let (mut org_lo, mut org_hi) = ([0.0; 3], [0.0; 3]);
        let range = |v: &[f32; PACKET]| (least(v), greatest(v));
        for a in 0..3 {
            for lane in 0..PACKET {
                inv[a][lane] = limit(1.0 / dir[a][lane]);
            }
            // Each axis's extremes reduced in registers, then stored once.
            (inv_lo[a], inv_hi[a]) = range(&inv[a]);
            (org_lo[a], org_hi[a]) = range(&org[a]);
        }
        // The origin coordinate giving the smallest entry and the largest exit distance.
        let (mut org_near, mut org_far) = (org_lo, org_hi);
        let (mut near, mut far) = ([0; 3], [0; 3]);
        let (mut inv_near, mut inv_far) = (inv_hi, inv_lo);
        for a in 0..3 {
            if !negative[a] {
                (org_near[a], org_far[a]) = (org_hi[a], org_lo[a]);
                (inv_near[a], inv_far[a]) = (inv_lo[a], inv_hi[a]);
            }
            (near[a], far[a]) = near_far_rows(a, negative[a]);
        }
        Some(Packet {
            len,
            active,
            compiled: PhantomData,
            near,
            far,
            org,
            dir,
            inv,
            org_near,
            org_far,
            inv_near,
            inv_far,
        })
    }

    /// Ray `r`, from its lanes: the packet's rays need no copy of their own, and an instance's
    /// rays, mapped in lanes, are never gathered into `Ray`s (that cost the forest's packets
    /// 6%, in-process A/B); a triangle leaf reads the ray only to prepare its test.
    #[inline(always)]
    pub fn ray(&self, r: usize) -> Ray {
        lane_ray(&self.org, &self.dir, r)
    }

    /// A lower bound of every ray's entry distance into each of the eight children, and the
    /// mask of those some ray may enter within `[t_min, t_max_far]`, for `t_min >= 0`.
    ///
    /// One product per plane: `(b − o)·inv` over the rays' interval of `inv` (all of one sign)
    /// is least, where the near plane is ahead (`b − o` of the direction's sign), at `inv_near`,
    /// and greatest, where the far plane is ahead, at `inv_far`. Where a plane is behind, the
    /// product is negative with either end: the near one is then raised to `t_min` anyway, and a
    /// far one below 0 culls the box, as it does for every ray (whose exit is negative too).
    #[inline(always)]
    pub(super) fn test(&self, floats: &[f32; 8 * WIDTH], t_min: f32, t_max_far: f32) -> ([f32; WIDTH], u32) {
        debug_assert!(t_min >= 0.0);
        // `& 7`: no bounds check per node, in one instruction (the `min(6)` of `BoxRay::test`
        // took a comparison and a move for each plane, whose choice the loop does not keep).
        let rows = rows(floats);
        let plane = |r: usize| &rows[r & 7];
        let pn = [plane(self.near[0]), plane(self.near[1]), plane(self.near[2])];
        let pf = [plane(self.far[0]), plane(self.far[1]), plane(self.far[2])];
        let mut dist = [0.0; WIDTH];
        let mut exit = [0.0; WIDTH];
        for i in 0..WIDTH {
            let (mut near, mut far) = (t_min, f32::INFINITY);
            for a in 0..3 {
                near = max(near, (pn[a][i] - self.org_near[a]) * self.inv_near[a]);
                far = min(far, (pf[a][i] - self.org_far[a]) * self.inv_far[a]);
            }
            dist[i] = near;
            // Widened as `BoxRay::enters` widens it, after the same roundings.
            exit[i] = min(far * FAR_SLACK, t_max_far);
        }
        (dist, C::enters(&dist, &exit))
    }

    /// The rays (a mask over lanes) whose own box test enters `b` within `t_min` and their
    /// far limits: [`BoxRay::enters`]'s arithmetic, lane by lane over the rays.
    #[inline(always)]
    pub(super) fn rays_entering(&self, b: &Aabb, t_min: f32, t_max_far: &[f32; PACKET]) -> u32 {
        // Laid out as a node's rows (the fourth and the eighth unused), which `near` and `far`
        // index.
        let planes = [b.min.x, b.min.y, b.min.z, 0.0, b.max.x, b.max.y, b.max.z, 0.0];
        let plane = |r: usize| planes[r & 7];
        let pn = [plane(self.near[0]), plane(self.near[1]), plane(self.near[2])];
        let pf = [plane(self.far[0]), plane(self.far[1]), plane(self.far[2])];
        let (o, inv) = (&self.org, &self.inv);
        let mut near = [0.0; PACKET];
        let mut far = [0.0; PACKET];
        for r in 0..PACKET {
            // The near plane's distance is the lesser of an axis's two, the far one's the
            // greater: `BoxRay::enters`'s values exactly.
            let tn = |a: usize| (pn[a] - o[a][r]) * inv[a][r];
            let tf = |a: usize| (pf[a] - o[a][r]) * inv[a][r];
            near[r] = max(max(tn(0), tn(1)), max(tn(2), t_min));
            far[r] = min(min(min(tf(0), tf(1)), tf(2)) * FAR_SLACK, t_max_far[r]);
        }
        C::enters(&near, &far) & self.active
    }
}

/// Eight values reduced by `op` (`min` or `max`), halving: three steps of dependent vector
/// operations, where a running reduction would be seven scalar ones. (The values are not NaN,
/// so the order does not matter.)
#[inline(always)]
fn halving(v: &[f32; PACKET], op: fn(f32, f32) -> f32) -> f32 {
    let mut h = [0.0; 4];
    for i in 0..4 {
        h[i] = op(v[i], v[i + 4]);
    }
    op(op(h[0], h[2]), op(h[1], h[3]))
}

/// The greatest of eight values.
#[inline(always)]
pub(super) fn greatest(v: &[f32; PACKET]) -> f32 {
    halving(v, max)
}

/// The least of eight values.
#[inline(always)]
fn least(v: &[f32; PACKET]) -> f32 {
    halving(v, min)
}

/// Which of the rays hit one triangle (a mask over lanes) with `t` in `(t_min, t_max[r])`, and
/// each ray's `t`, `u` and `v` (valid where hit).
pub(crate) struct RayHits {
    pub mask: u32,
    pub t: [f32; PACKET],
    pub u: [f32; PACKET],
    pub v: [f32; PACKET],
}

/// Ray `r` of rays given in lanes (`org[axis][lane]`, `dir[axis][lane]`).
#[inline(always)]
pub(crate) fn lane_ray(org: &[[f32; PACKET]; 3], dir: &[[f32; PACKET]; 3], r: usize) -> Ray {
    Ray::new(
        Vec3::new(org[0][r], org[1][r], org[2][r]),
        Vec3::new(dir[0][r], dir[1][r], dir[2][r]),
    )
}
