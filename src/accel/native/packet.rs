//! Packets of up to eight coherent rays (neighbouring primary rays) traced through one tree
//! together: a node's eight boxes are tested once for the whole packet, with interval bounds
//! over its rays (Wald et al., "Interactive Rendering with Coherent Ray Tracing", 2001; the
//! interval test of Boulos et al., "Packet-based Whitted and Distribution Ray Tracing", 2007),
//! and a leaf's box is then tested for each ray (in SIMD lanes over the rays) before each ray
//! that enters it tests the leaf's primitives with its own single-ray test.
//!
//! Why the answers are the single-ray ones: the interval bounds are computed with the same
//! roundings as each ray's own box test, from the packet's extreme origin and reciprocal
//! direction, and rounding is monotone, so the packet's entry bound is at most, and its exit
//! bound at least, what any of its rays computes; a node one ray would enter, the packet
//! enters. A leaf's rays are those whose own box test (the single-ray test, lane by lane)
//! passes, and each tests the leaf with its own `t_max`. Only the order leaves are visited in
//! differs, which decides only between hits at exactly the same `t` (docs/ARCHITECTURE.md,
//! "Coherent packets").

use super::build::STACK_SIZE;
use super::leaf::{LaneHits, Leaf};
use super::node::{far_limit, BoxRay, Node8, FAR_SLACK, LEAF_BIT, WIDTH};
use super::simd::Compilation;
use super::WideBvh;
use crate::geometry::{Aabb, Hit, Ray};
use arrayvec::ArrayVec;
use glam::Vec4;
use std::marker::PhantomData;

/// Rays in a packet.
pub(crate) const PACKET: usize = 8;

/// The packet's rays in lanes (two halves of four), and the interval bounds over them.
pub(crate) struct Packet<'r, C> {
    pub rays: &'r [Ray],
    /// Which compilation of the queries uses it (`simd.rs`).
    compiled: PhantomData<C>,
    /// Which of min/max is the near plane per axis: the same for every ray of a packet.
    near: [usize; 3],
    far: [usize; 3],
    /// Per ray, in lanes: origin, reciprocal direction and its widened form (as `BoxRay`).
    org: [[Vec4; 2]; 3],
    inv: [[Vec4; 2]; 3],
    inv_far: [[Vec4; 2]; 3],
    /// Per axis, splat: the origin coordinate that gives the smallest entry distance to the
    /// near plane (the largest for a positive direction, the smallest for a negative), and the
    /// one that gives the largest exit distance from the far plane.
    org_near: [Vec4; 3],
    org_far: [Vec4; 3],
    /// Per axis, splat: the least and greatest reciprocal (and widened reciprocal) over the rays.
    inv_lo: [Vec4; 3],
    inv_hi: [Vec4; 3],
    inv_far_lo: [Vec4; 3],
    inv_far_hi: [Vec4; 3],
}

impl<'r, C: Compilation> Packet<'r, C> {
    /// The packet of `rays` (one to [`PACKET`]), or `None` when their directions' signs differ
    /// on some axis (they then enter boxes through different planes: trace them singly).
    pub fn new(rays: &'r [Ray]) -> Option<Self> {
        debug_assert!(!rays.is_empty() && rays.len() <= PACKET);
        // Origins and directions in lanes; unused lanes copy the first ray, so that the
        // interval bounds need no masking.
        let mut org = [[Vec4::ZERO; 2]; 3];
        let mut dir = [[Vec4::ZERO; 2]; 3];
        for lane in 0..PACKET {
            let ray = rays.get(lane).unwrap_or(&rays[0]);
            for a in 0..3 {
                org[a][lane / 4][lane % 4] = ray.origin[a];
                dir[a][lane / 4][lane % 4] = ray.dir[a];
            }
        }
        // Which plane is near: `BoxRay::new`'s choice, by the sign bit (the reciprocal's sign
        // is the direction's, -0.0 included), which every ray must share.
        let (mut near, mut far) = ([0; 3], [0; 3]);
        for a in 0..3 {
            let negative = dir[a][0].is_negative_bitmask() | dir[a][1].is_negative_bitmask() << 4;
            match negative {
                0 => (near[a], far[a]) = (a, 3 + a),
                0xff => (near[a], far[a]) = (3 + a, a),
                _ => return None,
            }
        }
        // The reciprocals as `BoxRay::new` computes them (`Aabb::inv_dir`, then widened by
        // `FAR_SLACK`, both kept finite), four lanes at a time.
        let limit = |v: Vec4| v.clamp(Vec4::splat(-f32::MAX), Vec4::splat(f32::MAX));
        let inv = dir.map(|d| d.map(|d| limit(d.recip())));
        let inv_far = inv.map(|i| i.map(|i| limit(i * FAR_SLACK)));
        let lo = |v: [Vec4; 2]| Vec4::splat(v[0].min(v[1]).min_element());
        let hi = |v: [Vec4; 2]| Vec4::splat(v[0].max(v[1]).max_element());
        Some(Packet {
            rays,
            compiled: PhantomData,
            near,
            far,
            org,
            inv,
            inv_far,
            // The origin coordinate giving the smallest entry and the largest exit distance.
            org_near: std::array::from_fn(|a| if near[a] == a { hi(org[a]) } else { lo(org[a]) }),
            org_far: std::array::from_fn(|a| if near[a] == a { lo(org[a]) } else { hi(org[a]) }),
            inv_lo: inv.map(lo),
            inv_hi: inv.map(hi),
            inv_far_lo: inv_far.map(lo),
            inv_far_hi: inv_far.map(hi),
        })
    }

    /// A lower bound of every ray's entry distance into each of the eight children, and the
    /// mask of those some ray may enter within `[t_min, t_max_far]`.
    #[inline(always)]
    fn test(&self, n: &Node8, t_min: f32, t_max_far: f32) -> ([f32; WIDTH], u32) {
        let (n0, m0) = self.test_half(n, 0, t_min, t_max_far);
        let (n1, m1) = self.test_half(n, 1, t_min, t_max_far);
        let mut dist = [0.0; WIDTH];
        n0.write_to_slice(&mut dist[..4]);
        n1.write_to_slice(&mut dist[4..]);
        (dist, m0 | m1 << 4)
    }

    /// [`Packet::test`] on the children of one half of the node's lanes (a method, not a
    /// closure: the compiler kept the closure out of line).
    #[inline(always)]
    fn test_half(&self, n: &Node8, h: usize, t_min: f32, t_max_far: f32) -> (Vec4, u32) {
        let b = &n.bounds;
        let (mut near, mut far) = (Vec4::splat(t_min), Vec4::splat(t_max_far));
        for a in 0..3 {
            // `(b − o)·inv` over an interval of `inv`: the product is monotone in `inv` for a
            // fixed `b − o`, so its extremes are at the interval's ends.
            let d = b[self.near[a]][h] - self.org_near[a];
            near = near.max((d * self.inv_lo[a]).min(d * self.inv_hi[a]));
            let d = b[self.far[a]][h] - self.org_far[a];
            far = far.min((d * self.inv_far_lo[a]).max(d * self.inv_far_hi[a]));
        }
        (near, near.cmple(far).bitmask())
    }

    /// The rays (a mask over lanes) whose own box test enters `b` within `t_min` and their
    /// far limits: [`BoxRay::test`]'s arithmetic, lane by lane over the rays.
    #[inline(always)]
    fn rays_entering(&self, b: &Aabb, t_min: f32, t_max_far: &[Vec4; 2]) -> u32 {
        let planes = [b.min.x, b.min.y, b.min.z, b.max.x, b.max.y, b.max.z];
        let half = |h: usize| {
            let tn = |a: usize| (Vec4::splat(planes[self.near[a]]) - self.org[a][h]) * self.inv[a][h];
            let tf = |a: usize| (Vec4::splat(planes[self.far[a]]) - self.org[a][h]) * self.inv_far[a][h];
            let near = tn(0).max(tn(1)).max(tn(2).max(Vec4::splat(t_min)));
            let far = tf(0).min(tf(1)).min(tf(2).min(t_max_far[h]));
            near.cmple(far).bitmask()
        };
        (half(0) | half(1) << 4) & ((1 << self.rays.len()) - 1)
    }
}

/// Pushes onto a traversal stack (entries of node or leaf, entry bound, rays).
type Stack = ArrayVec<(u32, f32, u32), STACK_SIZE>;

impl<L: bytemuck::Pod> WideBvh<L> {
    /// Visits the leaves some of the packet's rays enter within `(t_min, t_max[r])`, nearest
    /// box first, skipping those every ray's closest hit so far is nearer than:
    /// `visit(leaf, rays, t_max)` tests a leaf for the rays in the mask `rays` (each of which
    /// entered its box by its own box test) and narrows their `t_max`.
    /// Gives up (returns false, the rays' `t_max` as narrowed so far) after `budget` interior
    /// nodes: the interval test of rays that diverge (a packet spanning many small triangles)
    /// enters nodes that few of its rays enter, and single rays are faster from there.
    #[inline(always)]
    pub fn walk_packet<'a, C: Compilation>(
        &'a self,
        p: &Packet<C>,
        t_min: f32,
        t_max: &mut [f32; PACKET],
        budget: usize,
        mut visit: impl FnMut(&'a L, u32, &mut [f32; PACKET]),
    ) -> bool {
        if self.nodes.is_empty() {
            return true;
        }
        let mut nodes_left = budget;
        let n = p.rays.len();
        let (nodes, leaves): (&[Node8], &'a [L]) = (&self.nodes, &self.leaves);
        let far_limits = |t_max: &[f32; PACKET]| {
            let f = t_max.map(far_limit);
            [Vec4::from_slice(&f[..4]), Vec4::from_slice(&f[4..])]
        };
        let widest = |t_max: &[f32; PACKET]| t_max[..n].iter().fold(f32::NEG_INFINITY, |a, &b| a.max(b));
        let all = (1u32 << n) - 1;
        let mut stack: Stack = ArrayVec::new();
        stack.push((0, t_min, all));
        let mut t_far = widest(t_max);
        while let Some((index, entry, rays)) = stack.pop() {
            if entry > t_far {
                continue; // every ray's closest hit so far is nearer than the box
            }
            if index & LEAF_BIT != 0 {
                visit(&leaves[(index & !LEAF_BIT) as usize], rays, t_max);
                t_far = widest(t_max);
                continue;
            }
            if nodes_left == 0 {
                return false;
            }
            nodes_left -= 1;
            let node = &nodes[index as usize];
            let (dist, mut mask) = p.test(node, t_min, far_limit(t_far));
            // Leaves are filtered ray by ray now, nodes carry the packet on.
            let base = stack.len();
            let mut limits = None;
            while mask != 0 {
                let lane = mask.trailing_zeros() as usize;
                mask &= mask - 1;
                let child = node.children[lane];
                let rays = if child & LEAF_BIT != 0 {
                    let limits = limits.get_or_insert_with(|| far_limits(t_max));
                    p.rays_entering(&node.child_box(lane), t_min, limits)
                } else {
                    all
                };
                if rays == 0 {
                    continue;
                }
                stack.push((child, dist[lane], rays));
                // Insertion into the new entries, kept farthest first.
                let new = &mut stack[base..];
                let mut j = new.len() - 1;
                while j > 0 && new[j - 1].1 < new[j].1 {
                    new.swap(j - 1, j);
                    j -= 1;
                }
            }
        }
        true
    }
}

impl<L: Leaf> WideBvh<L> {
    /// The closest hit of each of the packet's rays with `t` in `(t_min, t_max[r])`, counting
    /// only the hits `accept` accepts (as [`WideBvh::closest_where`]): where one is found,
    /// `t_max[r]` becomes its `t` and `best[r]` the hit.
    #[inline(always)]
    pub fn closest_packet<C: Compilation, F: Fn(&L, &LaneHits, usize) -> bool>(
        &self,
        p: &Packet<C>,
        t_min: f32,
        t_max: &mut [f32; PACKET],
        best: &mut [Option<Hit>; PACKET],
        accept: &F,
    ) {
        let mut prepared: [Option<L::RayData>; PACKET] = Default::default();
        let mut found: [Option<(&L, usize, f32, f32)>; PACKET] = [None; PACKET];
        let complete = self.walk_packet(
            p,
            t_min,
            t_max,
            PACKET_NODE_BUDGET,
            #[inline(always)]
            |leaf, mut rays, t_max| {
                while rays != 0 {
                    let r = rays.trailing_zeros() as usize;
                    rays &= rays - 1;
                    let ray = &p.rays[r];
                    let data = prepared[r].get_or_insert_with(|| L::prepare(ray));
                    let hits = leaf.intersect(data, ray, t_min, t_max[r]);
                    let mut mask = hits.mask;
                    while mask != 0 {
                        let lane = mask.trailing_zeros() as usize;
                        mask &= mask - 1;
                        if hits.t[lane] < t_max[r] && accept(leaf, &hits, lane) {
                            t_max[r] = hits.t[lane];
                            found[r] = Some((leaf, lane, hits.u[lane], hits.v[lane]));
                        }
                    }
                }
            },
        );
        for (r, f) in found.iter().enumerate() {
            if let Some((leaf, lane, u, v)) = *f {
                best[r] = Some(leaf.hit(lane, &p.rays[r], t_max[r], u, v));
            }
        }
        if !complete {
            // Each ray on its own, below the closest hit the packet found it.
            for (r, ray) in p.rays.iter().enumerate() {
                if let Some(h) = self.closest_where(&BoxRay::<C>::new(ray), ray, t_min, t_max[r], accept) {
                    (t_max[r], best[r]) = (h.t, Some(h));
                }
            }
        }
    }
}

/// Interior nodes a packet visits before its rays go on one by one (see
/// [`WideBvh::walk_packet`]). Measured with `whitted bench` (coherent over single-ray primary
/// rays, native): at the inputs' own resolutions 16 lost up to a third of the packets' gain
/// and 32 none against no limit; at 64x48, where eight neighbouring pixels span many
/// triangles of the 10M mesh, no limit was 60x slower than single rays, 32 about 1.5x.
pub const PACKET_NODE_BUDGET: usize = 32;
