//! Front-to-back traversal: all eight boxes of a node tested at once, the hit children visited
//! nearest first, subtrees entered beyond the closest hit skipped, and an early exit for
//! `any`. The stack is a fixed array whose size [`STACK_SIZE`] is proven large enough in
//! `build.rs`. The walks take the leaf test as a closure, so the same loop serves a tree of
//! primitives and the top level over instances (`instances.rs`).

use super::layout::{STACK_SIZE, WIDTH};
use super::leaf::{prepared, Leaf};
use super::node::{child_in, far_limit, leaf_blocks, node_index, BoxRay, Node8, NodeUnits, LEAF_BIT};
use super::simd::{prefetch, Compilation};
use super::WideBvh;
use crate::geometry::{Aabb, Hit, Ray};
use arrayvec::ArrayVec;

/// A single ray's traversal stack: entries of node or leaf and entry distance.
pub(crate) type Stack = LineAligned<ArrayVec<(u32, f32), STACK_SIZE>>;

/// A value aligned to a cache line. A walk's stack is one, so that the function holding it
/// realigns its stack frame: with the ABI's 16 bytes only, whether the frame's hot 32-byte spill
/// slots straddled cache lines depended on where the stack started, and in some starts they did
/// (under `setarch -R`, twelve starts 70 bytes apart by the environment's size: the city's
/// primary rays at 0.76-0.95x Embree's time, incoherent 0.84-0.92x; realigned, 0.75-0.78x and
/// 0.85-0.88x in every start; with AVX2, incoherent 0.85-0.97x against 0.85-0.87x).
#[repr(align(64))]
pub(crate) struct LineAligned<T>(pub T);

impl<T> std::ops::Deref for LineAligned<T> {
    type Target = T;
    #[inline(always)]
    fn deref(&self) -> &T {
        &self.0
    }
}

impl<T> std::ops::DerefMut for LineAligned<T> {
    #[inline(always)]
    fn deref_mut(&mut self) -> &mut T {
        &mut self.0
    }
}

impl<L: bytemuck::Pod> WideBvh<L> {
    /// Whether the tree holds nothing (every query misses without a look).
    pub fn is_empty(&self) -> bool {
        self.nodes.is_empty()
    }

    /// Boxes that together hold everything in the tree, at most `limit` of them (at least the
    /// root's children): the tree's levels are opened breadth first while they fit, so the
    /// boxes are as many and as tight as `limit` allows. A mapped instance's world box is the
    /// union of these mapped, much tighter than the mapped box of the whole prototype.
    pub fn covering_boxes(&self, limit: usize) -> Vec<Aabb> {
        let Some(root) = self.nodes.first() else {
            return Vec::new();
        };
        let mut level: Vec<(Aabb, u32)> = (0..WIDTH).filter_map(|lane| root.child(lane)).collect();
        loop {
            let mut next = Vec::new();
            for &(b, index) in &level {
                if index & LEAF_BIT != 0 {
                    next.push((b, index));
                } else {
                    let node = &self.nodes[node_index(index)];
                    next.extend((0..WIDTH).filter_map(|lane| node.child(lane)));
                }
            }
            if next.len() > limit || next.len() == level.len() {
                return level.into_iter().map(|(b, _)| b).collect();
            }
            level = next;
        }
    }

    /// Visits the leaves whose boxes the ray enters within `(t_min, t_max)`, nearest box first,
    /// skipping any entered beyond the closest hit so far: `visit(leaf, t_max)` tests a leaf
    /// and returns the new `t_max` (smaller when it found a closer hit). Returns the last one.
    #[inline(always)]
    pub fn walk_closest<'a, C: Compilation, V: FnMut(&'a L, f32) -> f32>(
        &'a self,
        br: &BoxRay<C>,
        t_min: f32,
        t_max: f32,
        visit: V,
    ) -> f32 {
        self.walk_closest_from(
            br,
            #[inline(always)]
            |_| Some((0, t_min)),
            t_min,
            t_max,
            visit,
        )
    }

    /// As [`WideBvh::walk_closest`], from the entries `start` puts on the empty stack
    /// (children's references and entry bounds, the nearest last) and the one it returns, visited
    /// first, rather than the root: a packet's rays go on alone from where the packet stopped
    /// (`packet.rs`). (A closure, not a slice of entries, so that the root's walk starts at the
    /// root without a trip through the stack: the null rays' instructions 3% fewer, those of the
    /// bunny's rays that escape 3%, counted by Callgrind.)
    #[inline(always)]
    pub fn walk_closest_from<
        'a,
        C: Compilation,
        S: FnOnce(&mut Stack) -> Option<(u32, f32)>,
        V: FnMut(&'a L, f32) -> f32,
    >(
        &'a self,
        br: &BoxRay<C>,
        start: S,
        t_min: f32,
        mut t_max: f32,
        mut visit: V,
    ) -> f32 {
        // The arrays as plain slices once, ahead of the loop (each `FrozenBuffer` deref is two loads).
        let (nodes, leaves): (&[Node8], &'a [L]) = (&self.nodes, &self.leaves);
        let Some(units) = NodeUnits::new(nodes) else {
            return t_max;
        };
        // Uninitialised storage: zeroing the whole array per ray would cost more than a node.
        let mut stack: Stack = LineAligned(ArrayVec::new());
        let Some((start_index, mut entry)) = start(&mut stack) else {
            return t_max;
        };
        // A `usize` through the loop: the references' loads extend them for free, where a `u32`
        // took an extension on every step's chain, from a reference to its node's address.
        let mut index = start_index as usize;
        // Recomputed only when a leaf narrows `t_max`, not at every node.
        let mut t_max_far = far_limit(t_max);
        loop {
            // Skipped if entered beyond the closest hit found since it was pushed.
            if entry <= t_max {
                loop {
                    if index & LEAF_BIT as usize != 0 {
                        for leaf in &leaves[leaf_blocks(index as u32)] {
                            t_max = visit(leaf, t_max);
                        }
                        t_max_far = far_limit(t_max);
                        break;
                    }
                    let node = units.floats(index);
                    let (dist, mut mask) = br.test(node, t_min, t_max_far);
                    if mask == 0 {
                        break;
                    }
                    // Visit the nearest hit child now; push the others far-to-near.
                    let first = mask.trailing_zeros() as usize;
                    mask &= mask - 1;
                    if mask == 0 {
                        index = child_in(node, first) as usize;
                        continue;
                    }
                    let second = mask.trailing_zeros() as usize;
                    // Every hit child is prefetched: most are pushed and visited later, and their
                    // loads would otherwise miss the cache then; the one visited next (known only
                    // once they are ordered) arrives while they are (incoherent rays 2-4% faster
                    // than without the first hit child's prefetch, in one process).
                    let mut rest = mask | 1 << first;
                    while rest != 0 {
                        let lane = rest.trailing_zeros() as usize;
                        rest &= rest - 1;
                        prefetch_child(units, leaves, child_in(node, lane));
                    }
                    if mask & (mask - 1) == 0 {
                        // Two children, the commonest case after one: no sorting.
                        let (a, b) = (
                            (child_in(node, first), dist[first]),
                            (child_in(node, second), dist[second]),
                        );
                        // Which is nearer is a coin toss to the branch predictor: select instead.
                        let swap = b.1 < a.1;
                        stack.push(std::hint::select_unpredictable(swap, a, b));
                        index = std::hint::select_unpredictable(swap, b.0, a.0) as usize;
                        continue;
                    }
                    match push_farther(&mut stack, node, &dist, first, mask) {
                        Some(nearest) => index = nearest as usize,
                        None => break,
                    }
                }
            }
            match stack.pop() {
                Some((next, e)) => (index, entry) = (next as usize, e),
                None => break,
            }
        }
        t_max
    }

    /// Visits the leaves whose boxes the ray enters within `(t_min, t_max)`, in no particular
    /// order, until `visit(leaf)` says it found a hit: whether one did.
    #[inline(always)]
    pub fn walk_any<'a, C: Compilation, V: FnMut(&'a L) -> bool>(
        &'a self,
        br: &BoxRay<C>,
        t_min: f32,
        t_max: f32,
        visit: V,
    ) -> bool {
        self.walk_any_from(
            br,
            #[inline(always)]
            |stack| stack.push(0),
            t_min,
            t_max,
            visit,
        )
    }

    /// [`WideBvh::walk_any`] from the nodes and leaves `start` puts on the stack rather than
    /// from the root (where a packet left off).
    #[inline(always)]
    pub fn walk_any_from<'a, C: Compilation, V: FnMut(&'a L) -> bool>(
        &'a self,
        br: &BoxRay<C>,
        start: impl FnOnce(&mut ArrayVec<u32, STACK_SIZE>),
        t_min: f32,
        t_max: f32,
        mut visit: V,
    ) -> bool {
        let (nodes, leaves): (&[Node8], &'a [L]) = (&self.nodes, &self.leaves);
        let Some(units) = NodeUnits::new(nodes) else {
            return false;
        };
        let t_max_far = far_limit(t_max);
        let mut stack = LineAligned(ArrayVec::<u32, STACK_SIZE>::new());
        start(&mut stack);
        while let Some(top) = stack.pop() {
            // A `usize`, as in `walk_closest_from`.
            let mut index = top as usize;
            loop {
                if index & LEAF_BIT as usize != 0 {
                    // A loop, not `Iterator::any(&mut visit)`: the `&mut` closure's call was
                    // compiled out of line, for the baseline (see `simd.rs`), with the whole
                    // instance walk in it.
                    for leaf in &leaves[leaf_blocks(index as u32)] {
                        if visit(leaf) {
                            return true;
                        }
                    }
                    break;
                }
                let node = units.floats(index);
                let mut mask = br.enters(node, t_min, t_max_far);
                if mask == 0 {
                    break;
                }
                // On with the first hit child, without a trip through the stack (a store and a
                // reload on the way to the next node); the others are pushed and prefetched.
                // (Shadow rays 4-5% faster than pushing them all and popping the last.) Where
                // there are others, the first is prefetched before they are pushed (the large
                // meshes' shadow rays 2% faster).
                let first = mask.trailing_zeros() as usize;
                mask &= mask - 1;
                if mask != 0 {
                    prefetch_child(units, leaves, child_in(node, first));
                }
                while mask != 0 {
                    let lane = mask.trailing_zeros() as usize;
                    mask &= mask - 1;
                    prefetch_child(units, leaves, child_in(node, lane));
                    stack.push(child_in(node, lane));
                }
                index = child_in(node, first) as usize;
            }
        }
        false
    }
}

/// Prefetches a child's node or its leaf's first block (by address: a prefetch needs no bounds
/// check, as it never faults).
#[inline(always)]
pub(crate) fn prefetch_child<L>(units: NodeUnits, leaves: &[L], reference: u32) {
    if reference & LEAF_BIT != 0 {
        prefetch(leaves.as_ptr().wrapping_add(leaf_blocks(reference).start));
    } else {
        prefetch(units.address(reference));
    }
}

impl<L: Leaf> WideBvh<L> {
    /// The closest hit with `t` in `(t_min, t_max)`; `br` is the ray's box-test set-up, shared
    /// by the trees a query visits.
    #[inline(always)]
    pub fn closest<C: Compilation>(&self, br: &BoxRay<C>, ray: &Ray, t_min: f32, t_max: f32) -> Option<Hit> {
        self.closest_where(br, ray, t_min, t_max, &|_, _, _, _, _| true)
    }

    /// As [`WideBvh::closest`], counting only the hits `accept` accepts (given the leaf, the
    /// lane and the hit's barycentrics): the alpha test of cut-out surfaces. The opaque trees pass a
    /// closure that reads nothing, so their traversal is what it was without one.
    #[inline(always)]
    pub fn closest_where<C: Compilation, F: Fn(&L, usize, f32, f32, f32) -> bool>(
        &self,
        br: &BoxRay<C>,
        ray: &Ray,
        t_min: f32,
        t_max: f32,
        accept: &F,
    ) -> Option<Hit> {
        self.closest_where_from(
            br,
            ray,
            #[inline(always)]
            |_| Some((0, t_min)),
            t_min,
            t_max,
            accept,
        )
    }

    /// As [`WideBvh::closest_where`], from the entries `start` (see
    /// [`WideBvh::walk_closest_from`]).
    #[inline(always)]
    pub fn closest_where_from<
        C: Compilation,
        S: FnOnce(&mut Stack) -> Option<(u32, f32)>,
        F: Fn(&L, usize, f32, f32, f32) -> bool,
    >(
        &self,
        br: &BoxRay<C>,
        ray: &Ray,
        start: S,
        t_min: f32,
        t_max: f32,
        accept: &F,
    ) -> Option<Hit> {
        // The leaf test's set-up waits for the first leaf: many rays reach none.
        let mut prepared_data: Option<L::RayData> = None;
        let mut best: Option<(&L, usize, f32, f32)> = None; // (leaf, lane, u, v)
        let t = self.walk_closest_from(
            br,
            start,
            t_min,
            t_max,
            #[inline(always)]
            |leaf, mut t_max| {
                let r = prepared::<L>(&mut prepared_data, ray);
                let hits = leaf.intersect(r, ray, t_min, t_max);
                let mut mask = hits.mask;
                while mask != 0 {
                    let lane = mask.trailing_zeros() as usize;
                    mask &= mask - 1;
                    if hits.t[lane] < t_max && accept(leaf, lane, hits.u[lane], hits.v[lane], hits.t[lane]) {
                        t_max = hits.t[lane];
                        best = Some((leaf, lane, hits.u[lane], hits.v[lane]));
                    }
                }
                t_max
            },
        );
        best.map(|(leaf, lane, u, v)| leaf.hit(lane, ray, t, u, v))
    }

    /// Whether anything is hit with `t` in `(t_min, t_max)` (`br` as for [`WideBvh::closest`]).
    #[inline(always)]
    pub fn any<C: Compilation>(&self, br: &BoxRay<C>, ray: &Ray, t_min: f32, t_max: f32) -> bool {
        self.any_where(br, ray, t_min, t_max, &|_, _, _, _, _| true)
    }

    /// As [`WideBvh::any`], counting only the hits `accept` accepts (see
    /// [`WideBvh::closest_where`]).
    #[inline(always)]
    pub fn any_where<C: Compilation, F: Fn(&L, usize, f32, f32, f32) -> bool>(
        &self,
        br: &BoxRay<C>,
        ray: &Ray,
        t_min: f32,
        t_max: f32,
        accept: &F,
    ) -> bool {
        self.any_where_from(
            br,
            ray,
            #[inline(always)]
            |stack| stack.push(0),
            t_min,
            t_max,
            accept,
        )
    }

    /// [`WideBvh::any_where`] from the nodes and leaves `start` puts on the stack.
    #[inline(always)]
    pub fn any_where_from<C: Compilation, F: Fn(&L, usize, f32, f32, f32) -> bool>(
        &self,
        br: &BoxRay<C>,
        ray: &Ray,
        start: impl FnOnce(&mut ArrayVec<u32, STACK_SIZE>),
        t_min: f32,
        t_max: f32,
        accept: &F,
    ) -> bool {
        let mut prepared_data: Option<L::RayData> = None;
        self.walk_any_from(
            br,
            start,
            t_min,
            t_max,
            #[inline(always)]
            |leaf| {
                let r = prepared::<L>(&mut prepared_data, ray);
                let hits = leaf.intersect(r, ray, t_min, t_max);
                let mut mask = hits.mask;
                while mask != 0 {
                    let lane = mask.trailing_zeros() as usize;
                    mask &= mask - 1;
                    if accept(leaf, lane, hits.u[lane], hits.v[lane], hits.t[lane]) {
                        return true;
                    }
                }
                false
            },
        )
    }
}

/// Puts the farther of two stack entries first, without a branch (which is nearer is a coin
/// toss to the branch predictor).
#[inline(always)]
fn order(a: &mut (u32, f32), b: &mut (u32, f32)) {
    let swap = b.1 > a.1;
    let (x, y) = (*a, *b);
    *a = std::hint::select_unpredictable(swap, y, x);
    *b = std::hint::select_unpredictable(swap, x, y);
}

/// Three or more hit children of `node` (`first`, and the others in `mask`): pushes all but the
/// nearest, farthest first, and returns the nearest's reference. Three or four (common where
/// boxes overlap, as instances' do) are sorted by a network of branch-free exchanges, as Embree
/// sorts them, where an insertion branches on every comparison (the forest's rays 5-9% faster,
/// the city's incoherent ones 2-3%); five or more are pushed and sorted by insertion.
#[inline(always)]
fn push_farther(
    stack: &mut Stack,
    node: &[f32; 8 * WIDTH],
    dist: &[f32; WIDTH],
    first: usize,
    mut mask: u32,
) -> Option<u32> {
    let second = mask.trailing_zeros() as usize;
    let third_mask = mask & (mask - 1);
    let entry = |lane: u32| (child_in(node, lane as usize), dist[lane as usize]);
    let (mut e0, mut e1) = (entry(first as u32), entry(second as u32));
    let mut e2 = entry(third_mask.trailing_zeros());
    let fourth_mask = third_mask & (third_mask - 1);
    if fourth_mask == 0 {
        order(&mut e0, &mut e1);
        order(&mut e1, &mut e2);
        order(&mut e0, &mut e1);
        stack.push(e0);
        stack.push(e1);
        return Some(e2.0);
    }
    if fourth_mask & (fourth_mask - 1) == 0 {
        let mut e3 = entry(fourth_mask.trailing_zeros());
        order(&mut e0, &mut e1);
        order(&mut e2, &mut e3);
        order(&mut e0, &mut e2);
        order(&mut e1, &mut e3);
        order(&mut e1, &mut e2);
        stack.push(e0);
        stack.push(e1);
        stack.push(e2);
        return Some(e3.0);
    }
    let base = stack.len();
    stack.push((child_in(node, first), dist[first]));
    while mask != 0 {
        let lane = mask.trailing_zeros() as usize;
        mask &= mask - 1;
        stack.push((child_in(node, lane), dist[lane]));
        // Insertion into the new entries, kept farthest first.
        let new = &mut stack[base..];
        let mut j = new.len() - 1;
        while j > 0 && new[j - 1].1 < new[j].1 {
            new.swap(j - 1, j);
            j -= 1;
        }
    }
    stack.pop().map(|(nearest, _)| nearest)
}
