//! The traversal of a tree by a packet of rays ([`Packet`]): a walk over the nodes with the
//! packet's interval test, and the closest-hit query built on it, each ray testing the leaves
//! it enters with its own arithmetic (see `packet.rs` for why the answers are the single-ray
//! ones).

use super::layout::{LEAF_SIZE, STACK_SIZE};
use super::leaf::{prepared, Leaf};
use super::node::{child_box_in, child_in, far_limit, leaf_blocks, BoxRay, Node8, NodeUnits, LEAF_BIT};
use super::packet::{greatest, Packet, PACKET};
use super::simd::Compilation;
use super::traverse::{self, prefetch_child};
use super::WideBvh;
use crate::geometry::Hit;
use arrayvec::ArrayVec;

/// The largest `t_max` of the rays in `active`. (Functions rather than closures and
/// `array::map`, which the compiler keeps out of line, where they lose the compilation's
/// instruction set.)
#[inline(always)]
fn widest(t_max: &[f32; PACKET], active: u32) -> f32 {
    let mut used = [f32::NEG_INFINITY; PACKET];
    for (r, (u, &t)) in used.iter_mut().zip(t_max).enumerate() {
        *u = if active >> r & 1 != 0 { t } else { f32::NEG_INFINITY };
    }
    greatest(&used)
}

/// The far limits of each ray's `t_max`.
#[inline(always)]
fn far_limits(t_max: &[f32; PACKET]) -> [f32; PACKET] {
    let mut limits = [0.0; PACKET];
    for (limit, &t) in limits.iter_mut().zip(t_max) {
        *limit = far_limit(t);
    }
    limits
}

/// Whether a triangle leaf is tested for `rays` (a mask over lanes) a triangle at a time, the
/// rays in lanes, rather than ray by ray: when that takes fewer vector operations. A ray's test
/// of a leaf block's triangles is one four-lane register's worth; a triangle's test of the
/// packet's rays is `PACKET / C::LANES` registers' (one with AVX2's eight lanes, two with the
/// baseline's four, where it never pays). With AVX2, measured in one process on the bench's
/// primary rays: the city's packets 0.89x the time, the forest's 0.94x, the cut-out's 0.90x;
/// from four rays rather than five, the 100k sphere's were 1.035x.
#[inline(always)]
fn by_triangle<C: Compilation>(rays: u32) -> bool {
    rays.count_ones() as usize * C::LANES > LEAF_SIZE * PACKET
}

/// What testing leaves for a packet's rays sets up once, at the first leaf that needs it.
struct LeafScratch<L: Leaf> {
    /// Each ray's set-up for its own test.
    rays: [Option<L::RayData>; PACKET],
    /// The packet's set-up for leaves tested a triangle at a time.
    packet: Option<Option<L::PacketData>>,
}

impl<L: Leaf> Default for LeafScratch<L> {
    fn default() -> Self {
        LeafScratch {
            rays: Default::default(),
            packet: None,
        }
    }
}

/// Tests `leaf` for the packet's rays in `rays` (each within `(t_min, t_max[r])`): a triangle
/// at a time with the rays in lanes where that takes fewer operations ([`by_triangle`]), else
/// ray by ray, each ray meeting the primitives in lane order either way, so that it keeps the
/// same hit where two are at the same `t`. `hit(t_max, r, lane, t, u, v)` hears of each hit
/// nearer than the ray's `t_max` as it stands, and may narrow it (to `t` for the closest hit,
/// to minus infinity once an any-hit query has its answer).
#[inline(always)]
fn test_leaf<C: Compilation, L: Leaf>(
    leaf: &L,
    p: &Packet<C>,
    mut rays: u32,
    t_min: f32,
    t_max: &mut [f32; PACKET],
    scratch: &mut LeafScratch<L>,
    mut hit: impl FnMut(&mut [f32; PACKET], usize, usize, f32, f32, f32),
) {
    if by_triangle::<C>(rays) {
        let data = match &mut scratch.packet {
            Some(data) => data,
            None => scratch.packet.insert(L::prepare_packet(p)),
        };
        if let Some(data) = data {
            for lane in 0..LEAF_SIZE {
                let Some(hits) = leaf.intersect_rays(data, p, lane, rays, t_min, t_max) else {
                    break;
                };
                let mut mask = hits.mask;
                while mask != 0 {
                    let r = mask.trailing_zeros() as usize;
                    mask &= mask - 1;
                    if hits.t[r] < t_max[r] {
                        hit(t_max, r, lane, hits.t[r], hits.u[r], hits.v[r]);
                    }
                }
            }
            return;
        }
    }
    while rays != 0 {
        let r = rays.trailing_zeros() as usize;
        rays &= rays - 1;
        let ray = p.ray(r);
        let data = prepared::<L>(&mut scratch.rays[r], &ray);
        let hits = leaf.intersect(data, &ray, t_min, t_max[r]);
        let mut mask = hits.mask;
        while mask != 0 {
            let lane = mask.trailing_zeros() as usize;
            mask &= mask - 1;
            if hits.t[lane] < t_max[r] {
                hit(t_max, r, lane, hits.t[lane], hits.u[lane], hits.v[lane]);
            }
        }
    }
}

/// A packet's traversal stack: entries of node or leaf, entry bound, rays.
pub(crate) type PacketStack = ArrayVec<(u32, f32, u32), STACK_SIZE>;

impl<L: bytemuck::Pod> WideBvh<L> {
    /// Visits the leaves some of the packet's rays enter within `(t_min, t_max[r])` (`t_min >= 0`,
    /// as [`Packet::test`] needs), nearest box first, skipping those every ray's closest hit so far
    /// is nearer than:
    /// `visit(leaf, rays, t_max)` tests a leaf for the rays in the mask `rays` (each of which
    /// entered its box by its own box test) and narrows their `t_max`.
    /// Gives up after `budget` interior nodes (returns false, the rays' `t_max` as narrowed so
    /// far, and in `stack` what is left to visit): the interval test of rays that diverge (a
    /// packet spanning many small triangles) enters nodes that few of its rays enter, and single
    /// rays are faster from there.
    #[inline(always)]
    pub fn walk_packet<'a, C: Compilation>(
        &'a self,
        p: &Packet<C>,
        t_min: f32,
        t_max: &mut [f32; PACKET],
        budget: usize,
        stack: &mut PacketStack,
        mut visit: impl FnMut(&'a L, u32, &mut [f32; PACKET]),
    ) -> bool {
        stack.clear();
        let mut nodes_left = budget;
        let (nodes, leaves): (&[Node8], &'a [L]) = (&self.nodes, &self.leaves);
        let Some(units) = NodeUnits::new(nodes) else {
            return true;
        };
        let all = p.active;
        stack.push((0, t_min, all));
        let mut t_far = widest(t_max, all);
        while let Some((mut index, mut entry, mut rays)) = stack.pop() {
            if entry > t_far {
                continue; // every ray's closest hit so far is nearer than the box
            }
            loop {
                if index & LEAF_BIT != 0 {
                    for leaf in &leaves[leaf_blocks(index)] {
                        visit(leaf, rays, t_max);
                    }
                    t_far = widest(t_max, all);
                    break;
                }
                if nodes_left == 0 {
                    stack.push((index, entry, rays));
                    return false;
                }
                nodes_left -= 1;
                let node = units.floats(index as usize);
                let (dist, mut mask) = p.test(node, t_min, far_limit(t_far));
                if mask != 0 && mask & (mask - 1) == 0 {
                    // One hit child, a node: on with it, without a push and a pop (the forest's
                    // packets 4-5% faster, the city's 1-3%, in-process A/B).
                    let child = child_in(node, mask.trailing_zeros() as usize);
                    if child & LEAF_BIT == 0 {
                        index = child;
                        continue;
                    }
                }
                // Leaves are filtered ray by ray now, nodes carry the packet on.
                let base = stack.len();
                // (Eagerly: one multiplication, where `Option::get_or_insert_with` was compiled out
                // of line, for the baseline: see `simd.rs`.)
                let limits = far_limits(t_max);
                while mask != 0 {
                    let lane = mask.trailing_zeros() as usize;
                    mask &= mask - 1;
                    let child = child_in(node, lane);
                    let rays = if child & LEAF_BIT != 0 {
                        p.rays_entering(&child_box_in(node, lane), t_min, &limits)
                    } else {
                        all
                    };
                    if rays == 0 {
                        continue;
                    }
                    prefetch_child(units, leaves, child);
                    stack.push((child, dist[lane], rays));
                    // Insertion into the new entries, kept farthest first.
                    let new = &mut stack[base..];
                    let mut j = new.len() - 1;
                    while j > 0 && new[j - 1].1 < new[j].1 {
                        new.swap(j - 1, j);
                        j -= 1;
                    }
                }
                // On with the nearest of them, just entered within `t_far`, without the outer
                // loop's test (the city's packets 3.6% fewer instructions, counted by Callgrind;
                // their time within the noise).
                if stack.len() == base {
                    break;
                }
                (index, entry, rays) = stack.pop().expect("pushed above");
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
    pub fn closest_packet<C: Compilation, F: Fn(&L, usize, f32, f32, f32) -> bool>(
        &self,
        p: &Packet<C>,
        t_min: f32,
        t_max: &mut [f32; PACKET],
        best: &mut [Option<Hit>; PACKET],
        accept: &F,
    ) {
        // Not an empty tree's set-up (its rays' slots for their leaf data, the hits found): the
        // city's packets, which test 6.6 nodes each, 1.6% fewer instructions.
        if self.is_empty() {
            return;
        }
        let mut scratch = LeafScratch::<L>::default();
        let mut found: [Option<(&L, usize, f32, f32)>; PACKET] = [None; PACKET];
        let mut stack = PacketStack::new();
        let complete = self.walk_packet(
            p,
            t_min,
            t_max,
            PACKET_NODE_BUDGET,
            &mut stack,
            #[inline(always)]
            |leaf, rays, t_max| {
                test_leaf(
                    leaf,
                    p,
                    rays,
                    t_min,
                    t_max,
                    &mut scratch,
                    #[inline(always)]
                    |t_max, r, lane, t, u, v| {
                        if accept(leaf, lane, u, v, t) {
                            t_max[r] = t;
                            found[r] = Some((leaf, lane, u, v));
                        }
                    },
                )
            },
        );
        for (r, f) in found.iter().enumerate() {
            if let Some((leaf, lane, u, v)) = *f {
                best[r] = Some(leaf.hit(lane, &p.ray(r), t_max[r], u, v));
            }
        }
        if !complete {
            self.finish_singly(p, &stack, t_min, t_max, best, accept);
        }
    }

    /// Which of the packet's rays hit anything with `t` in `(t_min, t_max[r])` that `accept`
    /// accepts (as [`WideBvh::any_where`]): each one that does gets its bit in `blocked` and a
    /// `t_max` of minus infinity, which every box and leaf test after that fails, so a blocked
    /// ray is carried on (its lanes are the packet's) but tests nothing more. Rays already in
    /// `blocked` must come with that `t_max`.
    #[inline(always)]
    pub fn any_packet<C: Compilation, F: Fn(&L, usize, f32, f32, f32) -> bool>(
        &self,
        p: &Packet<C>,
        t_min: f32,
        t_max: &mut [f32; PACKET],
        blocked: &mut u32,
        accept: &F,
    ) {
        if self.is_empty() || p.active & !*blocked == 0 {
            return;
        }
        let mut scratch = LeafScratch::<L>::default();
        let mut stack = PacketStack::new();
        let complete = self.walk_packet(
            p,
            t_min,
            t_max,
            PACKET_NODE_BUDGET,
            &mut stack,
            #[inline(always)]
            |leaf, rays, t_max| {
                test_leaf(
                    leaf,
                    p,
                    rays,
                    t_min,
                    t_max,
                    &mut scratch,
                    #[inline(always)]
                    |t_max, r, lane, t, u, v| {
                        if accept(leaf, lane, u, v, t) {
                            t_max[r] = f32::NEG_INFINITY;
                            *blocked |= 1 << r;
                        }
                    },
                )
            },
        );
        if complete {
            return;
        }
        // The packet gave up: each ray still open goes on on its own from the entries left
        // that it is in (an any-hit answer does not depend on the order of the leaves).
        let mut open = p.active & !*blocked;
        while open != 0 {
            let r = open.trailing_zeros() as usize;
            open &= open - 1;
            let ray = p.ray(r);
            let br = BoxRay::<C>::new(&ray);
            if self.any_where_from(
                &br,
                &ray,
                #[inline(always)]
                |own: &mut ArrayVec<u32, STACK_SIZE>| {
                    for &(index, _, rays) in stack.iter() {
                        if rays & (1 << r) != 0 {
                            own.push(index);
                        }
                    }
                },
                t_min,
                t_max[r],
                accept,
            ) {
                t_max[r] = f32::NEG_INFINITY;
                *blocked |= 1 << r;
            }
        }
    }

    /// Each ray of a packet that gave up on its own from where the packet stopped: the entries
    /// left in `stack` that it is in, in the same order, below the closest hit the packet found
    /// it.
    #[inline(always)]
    fn finish_singly<C: Compilation, F: Fn(&L, usize, f32, f32, f32) -> bool>(
        &self,
        p: &Packet<C>,
        stack: &PacketStack,
        t_min: f32,
        t_max: &mut [f32; PACKET],
        best: &mut [Option<Hit>; PACKET],
        accept: &F,
    ) {
        for r in 0..p.len {
            if p.active >> r & 1 == 0 {
                continue;
            }
            let ray = &p.ray(r);
            let br = BoxRay::<C>::new(ray);
            let hit = self.closest_where_from(
                &br,
                ray,
                #[inline(always)]
                |own: &mut traverse::Stack| {
                    for &(index, entry, rays) in stack {
                        if rays & (1 << r) != 0 {
                            own.push((index, entry));
                        }
                    }
                    own.pop()
                },
                t_min,
                t_max[r],
                accept,
            );
            if let Some(h) = hit {
                (t_max[r], best[r]) = (h.t, Some(h));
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
