//! The native BVH's sizes, which every part of it shares: the node width, the leaf blocks, the
//! tree's limits and the traversal stack they bound. Kept apart so that the node, the builder,
//! the traversals and the instruction sets can all name them without naming each other.

use super::prim_ref::PrimRef;
use super::sah::MAX_SAH_DEPTH;

/// Children per node.
pub(crate) const WIDTH: usize = 8;
/// Primitives per leaf block.
pub(crate) const LEAF_SIZE: usize = 4;

/// The leaf sizes a build may ask for: one block of four or two (`MAX_LEAF_BLOCKS`).
pub const LEAF_PRIMITIVES: [usize; 2] = [LEAF_SIZE, LEAF_SIZE * MAX_LEAF_BLOCKS];

/// The most blocks (of `LEAF_SIZE` primitives) in one leaf. The builder splits a node's
/// parts into blocks while the node has child slots left; a node it reaches with at most two
/// blocks' worth becomes one leaf instead of a node of tiny leaves. Measured against one-block
/// leaves (medians of alternating rounds on the same rays): 2-8% faster on the 1M sphere's
/// coherent and incoherent rays, within noise on the city's. Leaf sizes chosen by SAH (node
/// visits weighted as 1 to 4 block tests, up to two, three or eight blocks, as Embree's builders
/// do with up to seven) traced no faster than this rule, and leaves of up to eight blocks
/// traced the city's coherent packets 16% slower: a packet tests each block for every ray
/// that enters the leaf.
pub(crate) const MAX_LEAF_BLOCKS: usize = 2;
/// The most primitives one tree holds (the indices a `PrimRef` can carry).
pub const MAX_PRIMITIVES: usize = PrimRef::MAX_INDEX;

/// The most interior nodes on any path from the root to a leaf.
///
/// Proof. A node at depth `d` splits its primitives by SAH while `d < MAX_SAH_DEPTH` and by
/// count (`median_partition`) from then on. A median split gives halves of `⌊n/2⌋` and `⌈n/2⌉`
/// and the further splits of a node only shrink its parts, so each child of a node of `n`
/// primitives at depth `d ≥ MAX_SAH_DEPTH` has at most `⌈n/2⌉`. A node at depth
/// `MAX_SAH_DEPTH + k` therefore holds at most `⌈N/2^k⌉` of the `N ≤ MAX_PRIMITIVES`
/// primitives, and it is interior only if that exceeds its tree's leaf size (at least 1: the
/// top level over instances has one instance to a leaf), so `k < log2(N)`. Interior depths are
/// thus below `MAX_SAH_DEPTH + ⌈log2(MAX_PRIMITIVES)⌉`, and this is the number of interior
/// levels. `a_tree_from_adversarial_input_stays_within_its_depth_bound`
/// in `tests.rs` builds the deepest trees we know how to provoke and checks them against it.
pub(crate) const MAX_INTERIOR_LEVELS: usize = MAX_SAH_DEPTH + ceil_log2(MAX_PRIMITIVES);

/// Entries a traversal stack needs. Traversal keeps, for each interior level of the path it is
/// on, at most the `WIDTH − 1` children it has not visited yet, and momentarily all `WIDTH`
/// children of the deepest node: `(WIDTH − 1)·levels + 1` entries.
pub(crate) const STACK_SIZE: usize = (WIDTH - 1) * MAX_INTERIOR_LEVELS + 1;

const fn ceil_log2(n: usize) -> usize {
    (usize::BITS - (n - 1).leading_zeros()) as usize
}
