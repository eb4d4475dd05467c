//! Top-down construction: each node takes up to eight children by repeatedly splitting its
//! largest child (as Embree's BVH8 builders do), subtrees are built in parallel with rayon,
//! then laid out depth first into the node and leaf arrays, subtrees in parallel too.
//!
//! Large trees are built lean (docs/ARCHITECTURE.md, "Memory"): the top levels first, their
//! subtrees then one at a time from the last references to the first, each laid out into arrays
//! of its own as soon as it is built, and the references it used handed back to the system, so
//! that the references (32 bytes a primitive) and the finished arrays (about 62) are never all
//! held at once. The tree is the one the whole build makes, its nodes and leaves in another
//! order.

use super::layout::{MAX_PRIMITIVES, WIDTH};
use super::leaf::Primitives;
use super::node::{leaf_child, node_ref, Node8, MAX_BLOCKS, MAX_NODES};
use super::prim_ref::{Extent, PrimRef};
use super::sah::split;
use super::WideBvh;
use crate::error::{Error, Result};
use crate::geometry::Aabb;
use crate::page_buffer::PageBuffer;
use arrayvec::ArrayVec;
use rayon::prelude::*;

/// Subtrees with more primitives than this are built on several threads.
const PARALLEL_THRESHOLD: usize = 8192;
/// Subtrees with more leaves than this are flattened on several threads (gathering the
/// primitives from the meshes misses the cache).
const PARALLEL_FLATTEN: usize = 2048;
/// Trees over at least this many primitives are built lean (see the module notes).
pub const LEAN_FROM: usize = 1 << 20;
/// A lean build's subtrees hold at most this share of the primitives: about this many
/// subtrees, each with its scratch (its build nodes and its own arrays) held alone.
const LEAN_PARTS: usize = 64;
/// The deferred subtrees are built in batches of about this share of the primitives, a batch
/// on all threads (one at a time left the second thread idle through the smaller ones).
const LEAN_BATCHES: usize = 8;

/// A node of the tree while it is built; leaves are ranges of the sorted references.
enum BuildNode {
    /// `count` references from `start`, in `blocks` leaf blocks.
    Leaf {
        bounds: Aabb,
        start: usize,
        count: usize,
        blocks: usize,
    },
    Inner {
        bounds: Aabb,
        children: Vec<BuildNode>,
        /// Inner nodes and leaves in this subtree, itself included: the flattening hands every
        /// subtree its own ranges of the arrays up front, so subtrees are written in parallel.
        counts: (usize, usize),
    },
    /// A subtree of a lean build, built later (it counts as empty until then).
    Deferred(Box<Deferred>),
}

/// What building a deferred subtree takes: its references' range, extent and depth.
#[derive(Clone, Copy)]
struct Deferred {
    start: usize,
    count: usize,
    ext: Extent,
    depth: usize,
}

impl BuildNode {
    fn bounds(&self) -> Aabb {
        match self {
            BuildNode::Leaf { bounds, .. } | BuildNode::Inner { bounds, .. } => *bounds,
            BuildNode::Deferred(d) => d.ext.aabb(),
        }
    }

    /// Inner nodes and leaves in this subtree.
    fn counts(&self) -> (usize, usize) {
        match self {
            BuildNode::Leaf { blocks, .. } => (0, *blocks),
            BuildNode::Inner { counts, .. } => *counts,
            BuildNode::Deferred(_) => (0, 0),
        }
    }

    fn inner(bounds: Aabb, children: Vec<BuildNode>) -> BuildNode {
        let counts = children.iter().fold((1, 0), |(n, l), c| {
            let (cn, cl) = c.counts();
            (n + cn, l + cl)
        });
        BuildNode::Inner {
            bounds,
            children,
            counts,
        }
    }
}

/// How leaves are made: blocks of `size` primitives, at most `max` primitives to a leaf; and
/// below the root, subtrees of at most `defer` primitives are left for later (zero: none).
#[derive(Clone, Copy)]
struct LeafShape {
    size: usize,
    max: usize,
    defer: usize,
}

fn build_node(refs: &mut [PrimRef], start: usize, ext: Extent, depth: usize, shape: LeafShape) -> BuildNode {
    let bounds = ext.aabb();
    let n = refs.len();
    if depth > 0 && n <= shape.defer {
        return BuildNode::Deferred(Box::new(Deferred {
            start,
            count: n,
            ext,
            depth,
        }));
    }
    // A node reached with at most `max` primitives is one leaf (at most `MAX_LEAF_BLOCKS`
    // blocks); a larger one still splits its parts down to single blocks while it has child
    // slots to fill.
    if n <= shape.max {
        return BuildNode::Leaf {
            bounds,
            start,
            count: n,
            blocks: n.div_ceil(shape.size),
        };
    }
    // Up to eight parts: keep splitting the part with the largest area that can still be split.
    let mut parts: ArrayVec<(usize, usize, Extent), WIDTH> = ArrayVec::new();
    parts.push((0, n, ext));
    while parts.len() < WIDTH {
        let Some(k) = (0..parts.len())
            .filter(|&k| parts[k].1 - parts[k].0 > shape.size)
            .max_by(|&a, &b| parts[a].2.half_area().total_cmp(&parts[b].2.half_area()))
        else {
            break;
        };
        let (s, e, pext) = parts[k];
        let (m, l, r) = split(&mut refs[s..e], &pext, depth, shape.size);
        parts[k] = (s, s + m, l);
        parts.push((s + m, e, r));
    }
    parts.sort_by_key(|p| p.0);
    // Disjoint slices for the children.
    let mut slices: ArrayVec<_, WIDTH> = ArrayVec::new();
    let mut rest = &mut refs[..];
    let mut offset = 0;
    for &(s, e, pext) in &parts {
        let (_, tail) = rest.split_at_mut(s - offset);
        let (mine, tail) = tail.split_at_mut(e - s);
        slices.push((mine, start + s, pext));
        rest = tail;
        offset = e;
    }
    let total: usize = slices.iter().map(|(s, _, _)| s.len()).sum();
    let children: Vec<BuildNode> = if total > PARALLEL_THRESHOLD {
        slices
            .into_iter()
            .collect::<Vec<_>>()
            .into_par_iter()
            .map(|(sl, st, ex)| build_node(sl, st, ex, depth + 1, shape))
            .collect()
    } else {
        slices
            .into_iter()
            .map(|(sl, st, ex)| build_node(sl, st, ex, depth + 1, shape))
            .collect()
    };
    BuildNode::inner(bounds, children)
}

impl<L: bytemuck::Pod + Send + Sync> WideBvh<L> {
    /// The tree over `prims`; an error when there are more than [`MAX_PRIMITIVES`].
    pub fn build<P: Primitives<Leaf = L>>(prims: &P) -> Result<Self> {
        Self::build_with(prims, P::LEAF_SIZE * P::MAX_LEAF_BLOCKS)
    }

    /// As [`WideBvh::build`], with leaves of at most `max_leaf` primitives (clamped to what
    /// `P`'s leaves hold).
    pub fn build_with<P: Primitives<Leaf = L>>(prims: &P, max_leaf: usize) -> Result<Self> {
        Self::build_lean_from(prims, max_leaf, LEAN_FROM)
    }

    /// As [`WideBvh::build_with`], built lean from `lean_from` primitives.
    pub(crate) fn build_lean_from<P: Primitives<Leaf = L>>(
        prims: &P,
        max_leaf: usize,
        lean_from: usize,
    ) -> Result<Self> {
        if prims.len() == 0 {
            return Ok(WideBvh {
                nodes: PageBuffer::zeroed(0).into(),
                leaves: PageBuffer::zeroed(0).into(),
            });
        }
        if prims.len() > MAX_PRIMITIVES {
            return Err(Error::InvalidInput(format!(
                "{} primitives of one kind are more than the native BVH holds ({MAX_PRIMITIVES}); \
                 try --backend embree",
                prims.len()
            )));
        }
        let mut refs = prims.prim_refs();
        let ext = Extent::of_all(&refs);
        let shape = LeafShape {
            size: P::LEAF_SIZE,
            max: max_leaf.clamp(P::LEAF_SIZE, P::LEAF_SIZE * P::MAX_LEAF_BLOCKS),
            defer: 0,
        };
        // Every leaf of the top must be deferred: it is laid out only after its references go.
        let shape = match prims.len() {
            n if n >= lean_from && n > shape.max => LeafShape {
                defer: (n / LEAN_PARTS).max(shape.max),
                ..shape
            },
            _ => shape,
        };
        let root = match build_node(&mut refs, 0, ext, 0, shape) {
            leaf @ BuildNode::Leaf { .. } => BuildNode::inner(leaf.bounds(), vec![leaf]),
            inner => inner,
        };
        let (nodes, leaves) = if shape.defer == 0 {
            lay_out_whole(&root, &refs, prims)?
        } else {
            build_deferred(&root, refs, shape, prims)?
        };
        Ok(WideBvh {
            nodes: nodes.into(),
            leaves: leaves.into(),
        })
    }
}

/// The whole build's tree `root` laid out into arrays of its size.
fn lay_out_whole<P: Primitives>(
    root: &BuildNode,
    refs: &[PrimRef],
    prims: &P,
) -> Result<(PageBuffer<Node8>, PageBuffer<P::Leaf>)> {
    let (inner, leaves) = root.counts();
    fits(inner, leaves, prims.len())?;
    let (mut nodes, mut leaves) = (PageBuffer::zeroed(inner), PageBuffer::zeroed(leaves));
    let out = Flat {
        nodes: &mut nodes,
        leaves: &mut leaves,
        node_base: 0,
        leaf_base: 0,
    };
    flatten(root, out, refs, prims, &[]);
    Ok((nodes, leaves))
}

/// An error when a tree of `inner` nodes and `leaves` leaf blocks over `prims` primitives is
/// larger than the child references can name.
fn fits(inner: usize, leaves: usize, prims: usize) -> Result<()> {
    if leaves > MAX_BLOCKS {
        return Err(Error::InvalidInput(format!(
            "{prims} primitives of one kind make more leaf blocks than the native BVH holds ({MAX_BLOCKS}); \
             try --backend embree"
        )));
    }
    if inner > MAX_NODES {
        return Err(Error::InvalidInput(format!(
            "{prims} primitives of one kind make more nodes than the native BVH holds ({MAX_NODES}); \
             try --backend embree"
        )));
    }
    Ok(())
}

/// The lean build's second half: `top`'s deferred subtrees built from the last to the first (a
/// batch of them at a time, on all threads) and each laid out behind the top's nodes and the
/// subtrees before it, while the references behind them are handed back; then the top laid
/// out over them. The arrays are mapped with room to spare for a typical tree (address space,
/// not memory, until used): they move only for a tree of unusually small leaves.
fn build_deferred<P: Primitives>(
    top: &BuildNode,
    mut refs: Vec<PrimRef>,
    shape: LeafShape,
    prims: &P,
) -> Result<(PageBuffer<Node8>, PageBuffer<P::Leaf>)> {
    let mut deferred = Vec::new();
    collect_deferred(top, &mut deferred);
    let n = refs.len();
    let top_inner = top.counts().0;
    // Room for blocks half full (a block of one primitive is always full) and a node to every
    // four blocks (the trees measured have one to six or seven).
    let block_room = (2 * n / P::LEAF_SIZE).min(n);
    let mut nodes =
        PageBuffer::mapped_with_room(top_inner, block_room / 4).unwrap_or_else(|| PageBuffer::zeroed(top_inner));
    let mut leaves = PageBuffer::mapped_with_room(0, block_room).unwrap_or_else(|| PageBuffer::zeroed(0));
    let shape = LeafShape { defer: 0, ..shape };
    let mut children = Vec::with_capacity(deferred.len());
    let mut end = deferred.len();
    while end > 0 {
        let begin = batch_start(&deferred[..end], n / LEAN_BATCHES);
        let group = &deferred[begin..end];
        let first = group[0].start;
        let subs = build_batch(&mut refs[first..], group, shape);
        // The last subtree first, each in its own share of the arrays' new elements.
        let (node_at, leaf_at) = (nodes.len(), leaves.len());
        let (inner, blocks) = subs
            .iter()
            .fold((0, 0), |(i, b), s| (i + s.counts().0, b + s.counts().1));
        fits(node_at + inner, leaf_at + blocks, n)?;
        nodes.grow(node_at + inner);
        leaves.grow(leaf_at + blocks);
        let mut jobs = Vec::with_capacity(subs.len());
        let (mut node_rest, mut leaf_rest) = (&mut nodes[node_at..], &mut leaves[leaf_at..]);
        let (mut node_base, mut leaf_base) = (node_at, leaf_at);
        for sub in subs.iter().rev() {
            let (inner, blocks) = sub.counts();
            let (my_nodes, tail) = std::mem::take(&mut node_rest).split_at_mut(inner);
            node_rest = tail;
            let (my_leaves, tail) = std::mem::take(&mut leaf_rest).split_at_mut(blocks);
            leaf_rest = tail;
            let out = Flat {
                nodes: my_nodes,
                leaves: my_leaves,
                node_base,
                leaf_base,
            };
            jobs.push((sub, out));
            (node_base, leaf_base) = (node_base + inner, leaf_base + blocks);
        }
        let laid: Vec<u32> = jobs
            .into_par_iter()
            .map(|(sub, out)| lay_out(sub, out, &refs, prims))
            .collect();
        children.extend(group.iter().rev().zip(laid).map(|(d, child)| (d.start, child)));
        drop(subs);
        // Realloc shrinks a mapped block where it is: the pages behind it go back now.
        refs.truncate(first);
        refs.shrink_to_fit();
        end = begin;
    }
    children.reverse();
    let out = Flat {
        nodes: &mut nodes[..top_inner],
        leaves: &mut [],
        node_base: 0,
        leaf_base: 0,
    };
    flatten(top, out, &refs, prims, &children);
    Ok((nodes, leaves))
}

/// Where the batch ending the deferred subtrees `deferred` begins: the last of them, up to
/// `limit` references (at least one subtree).
fn batch_start(deferred: &[Deferred], limit: usize) -> usize {
    let mut begin = deferred.len() - 1;
    let mut size = deferred[begin].count;
    while begin > 0 && size + deferred[begin - 1].count <= limit {
        begin -= 1;
        size += deferred[begin].count;
    }
    begin
}

/// The deferred subtrees `group`, whose references `refs` begin with, built on all threads.
fn build_batch(refs: &mut [PrimRef], group: &[Deferred], shape: LeafShape) -> Vec<BuildNode> {
    let mut slices = Vec::with_capacity(group.len());
    let mut rest = refs;
    for d in group {
        let (mine, tail) = rest.split_at_mut(d.count);
        slices.push((mine, *d));
        rest = tail;
    }
    slices
        .into_par_iter()
        .map(|(refs, d)| build_node(refs, d.start, d.ext, d.depth, shape))
        .collect()
}

/// A deferred subtree `sub` laid out into its share `out`; its parent's reference to it.
fn lay_out<P: Primitives>(sub: &BuildNode, out: Flat<P::Leaf>, refs: &[PrimRef], prims: &P) -> u32 {
    match sub {
        BuildNode::Leaf {
            start, count, blocks, ..
        } => {
            write_leaf(out.leaves, &refs[*start..start + count], prims);
            leaf_child(out.leaf_base, *blocks)
        }
        _ => {
            let node = out.node_base;
            flatten(sub, out, refs, prims, &[]);
            node_ref(node)
        }
    }
}

/// `node`'s deferred subtrees, in the order of their references.
fn collect_deferred(node: &BuildNode, out: &mut Vec<Deferred>) {
    match node {
        BuildNode::Deferred(d) => out.push(**d),
        BuildNode::Inner { children, .. } => children.iter().for_each(|c| collect_deferred(c, out)),
        BuildNode::Leaf { .. } => {}
    }
}

/// The leaf blocks of `refs`, in order.
fn write_leaf<P: Primitives>(blocks: &mut [P::Leaf], refs: &[PrimRef], prims: &P) {
    for (block, refs) in blocks.iter_mut().zip(refs.chunks(P::LEAF_SIZE)) {
        *block = prims.leaf(refs);
    }
}

/// A subtree's share of the node and leaf arrays, and the indices of their first elements.
struct Flat<'a, L> {
    nodes: &'a mut [Node8],
    leaves: &'a mut [L],
    node_base: usize,
    leaf_base: usize,
}

/// Writes inner node `node` and its subtree depth first into `out`, which holds exactly its
/// share: the node first, then each child's subtree (or leaf) in child order. A deferred child
/// is named by its entry in `parts` (by where its references began), already laid out.
fn flatten<P: Primitives>(node: &BuildNode, out: Flat<P::Leaf>, refs: &[PrimRef], prims: &P, parts: &[(usize, u32)]) {
    let BuildNode::Inner {
        children,
        counts: (_, subtree_leaves),
        ..
    } = node
    else {
        unreachable!("flatten is called on inner nodes")
    };
    let Some((me, mut nodes)) = out.nodes.split_first_mut() else {
        unreachable!("a subtree's share holds its root")
    };
    let mut leaves = out.leaves;
    let (mut node_at, mut leaf_at) = (out.node_base + 1, out.leaf_base);
    let mut n = Node8::empty();
    let mut subtrees: ArrayVec<(&BuildNode, Flat<P::Leaf>), WIDTH> = ArrayVec::new();
    for (lane, child) in children.iter().enumerate() {
        let (child_nodes, child_leaves) = child.counts();
        let (my_nodes, rest) = std::mem::take(&mut nodes).split_at_mut(child_nodes);
        nodes = rest;
        let (my_leaves, rest) = std::mem::take(&mut leaves).split_at_mut(child_leaves);
        leaves = rest;
        let index = match child {
            BuildNode::Leaf {
                start, count, blocks, ..
            } => {
                write_leaf(my_leaves, &refs[*start..start + count], prims);
                leaf_child(leaf_at, *blocks)
            }
            BuildNode::Deferred(d) => {
                let k = parts.partition_point(|&(start, _)| start < d.start);
                parts[k].1
            }
            BuildNode::Inner { .. } => {
                subtrees.push((
                    child,
                    Flat {
                        nodes: my_nodes,
                        leaves: my_leaves,
                        node_base: node_at,
                        leaf_base: leaf_at,
                    },
                ));
                node_ref(node_at)
            }
        };
        n.set_child(lane, child.bounds(), index);
        node_at += child_nodes;
        leaf_at += child_leaves;
    }
    *me = n;
    if *subtree_leaves > PARALLEL_FLATTEN {
        subtrees
            .into_iter()
            .collect::<Vec<_>>()
            .into_par_iter()
            .for_each(|(child, out)| flatten(child, out, refs, prims, parts));
    } else {
        for (child, out) in subtrees {
            flatten(child, out, refs, prims, parts);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::super::node::{leaf_blocks, node_index, EMPTY, LEAF_BIT};
    use super::super::tests::bumpy_sphere;
    use super::super::tri4::Tri4;
    use super::super::triangles::TriangleSource;
    use super::*;

    /// The tree is the same, byte for byte, whatever the number of threads: a mesh large enough
    /// that its root is binned and partitioned in parallel chunks (`PARALLEL_BINNING`) and its
    /// subtrees built and laid out on several threads.
    #[test]
    fn the_tree_does_not_depend_on_the_number_of_threads() {
        let mesh = bumpy_sphere(158);
        assert!(mesh.triangle_count() > 1 << 16);
        let bytes = |threads: usize| -> (Vec<u8>, Vec<u8>) {
            let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().unwrap();
            let b = pool.install(|| WideBvh::build(&TriangleSource::new(vec![(0, &mesh)])).unwrap());
            let (nodes, leaves): (&[u8], &[u8]) = (bytemuck::cast_slice(&b.nodes), bytemuck::cast_slice(&b.leaves));
            (nodes.to_vec(), leaves.to_vec())
        };
        let one = bytes(1);
        for threads in [2, 3] {
            assert!(bytes(threads) == one, "{threads} threads built another tree");
        }
    }

    /// The tree below the child reference `index`: each node's bytes with its references
    /// replaced by what they name, depth first; a leaf's blocks.
    fn canonical(bvh: &WideBvh<Tri4>, index: u32, out: &mut Vec<u8>) {
        if index == EMPTY {
            out.push(0);
        } else if index & LEAF_BIT != 0 {
            out.push(1);
            out.extend_from_slice(bytemuck::cast_slice(&bvh.leaves[leaf_blocks(index)]));
        } else {
            let mut node = bvh.nodes[node_index(index)];
            let children = std::mem::replace(&mut node.children, [0; WIDTH]);
            out.push(2);
            out.extend_from_slice(bytemuck::bytes_of(&node));
            children.iter().for_each(|&c| canonical(bvh, c, out));
        }
    }

    /// A lean build makes the whole build's tree, node for node and block for block, only laid
    /// out in another order; and it too does not depend on the number of threads.
    #[test]
    fn a_lean_build_makes_the_same_tree() {
        let mesh = bumpy_sphere(158);
        let source = TriangleSource::new(vec![(0, &mesh)]);
        let whole = WideBvh::build_lean_from(&source, 8, usize::MAX).unwrap();
        let tree = |threads: usize| {
            let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().unwrap();
            pool.install(|| WideBvh::build_lean_from(&source, 8, 1000).unwrap())
        };
        let lean = tree(1);
        assert_eq!(
            (lean.nodes.len(), lean.leaves.len()),
            (whole.nodes.len(), whole.leaves.len())
        );
        let bytes = |bvh: &WideBvh<Tri4>| -> Vec<u8> {
            let nodes: &[u8] = bytemuck::cast_slice(&bvh.nodes);
            [nodes, bytemuck::cast_slice(&bvh.leaves)].concat()
        };
        assert!(
            bytes(&lean) != bytes(&whole),
            "the lean build laid the tree out as the whole build does"
        );
        let (mut a, mut b) = (Vec::new(), Vec::new());
        canonical(&lean, 0, &mut a);
        canonical(&whole, 0, &mut b);
        assert!(a == b, "the lean build made another tree");
        for threads in [2, 3] {
            assert!(
                bytes(&tree(threads)) == bytes(&lean),
                "{threads} threads built another lean tree"
            );
        }
    }
}
