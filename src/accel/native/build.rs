//! Top-down construction: each node takes up to eight children by repeatedly splitting its
//! largest child (as Embree's BVH8 builders do), subtrees are built in parallel with rayon,
//! then laid out depth first into the node and leaf arrays, subtrees in parallel too.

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
}

impl BuildNode {
    fn bounds(&self) -> Aabb {
        match self {
            BuildNode::Leaf { bounds, .. } | BuildNode::Inner { bounds, .. } => *bounds,
        }
    }

    /// Inner nodes and leaves in this subtree.
    fn counts(&self) -> (usize, usize) {
        match self {
            BuildNode::Leaf { blocks, .. } => (0, *blocks),
            BuildNode::Inner { counts, .. } => *counts,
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

/// How leaves are made: blocks of `size` primitives, at most `max` primitives to a leaf.
#[derive(Clone, Copy)]
struct LeafShape {
    size: usize,
    max: usize,
}

fn build_node(refs: &mut [PrimRef], start: usize, ext: Extent, depth: usize, shape: LeafShape) -> BuildNode {
    let bounds = ext.aabb();
    let n = refs.len();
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
        };
        let root = match build_node(&mut refs, 0, ext, 0, shape) {
            leaf @ BuildNode::Leaf { .. } => BuildNode::inner(leaf.bounds(), vec![leaf]),
            inner => inner,
        };
        let (inner, leaves) = root.counts();
        if leaves > MAX_BLOCKS {
            return Err(Error::InvalidInput(format!(
                "{} primitives of one kind make more leaf blocks than the native BVH holds ({MAX_BLOCKS}); \
                 try --backend embree",
                prims.len()
            )));
        }
        if inner > MAX_NODES {
            return Err(Error::InvalidInput(format!(
                "{} primitives of one kind make more nodes than the native BVH holds ({MAX_NODES}); \
                 try --backend embree",
                prims.len()
            )));
        }
        let (mut nodes, mut leaves) = (PageBuffer::zeroed(inner), PageBuffer::zeroed(leaves));
        let out = Flat {
            nodes: &mut nodes,
            leaves: &mut leaves,
            node_base: 0,
            leaf_base: 0,
        };
        flatten(&root, out, &refs, prims);
        Ok(WideBvh {
            nodes: nodes.into(),
            leaves: leaves.into(),
        })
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
/// share: the node first, then each child's subtree (or leaf) in child order.
fn flatten<P: Primitives>(node: &BuildNode, out: Flat<P::Leaf>, refs: &[PrimRef], prims: &P) {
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
                let refs = refs[*start..start + count].chunks(P::LEAF_SIZE);
                for (block, refs) in my_leaves.iter_mut().zip(refs) {
                    *block = prims.leaf(refs);
                }
                leaf_child(leaf_at, *blocks)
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
            .for_each(|(child, out)| flatten(child, out, refs, prims));
    } else {
        for (child, out) in subtrees {
            flatten(child, out, refs, prims);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::super::tests::bumpy_sphere;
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
}
