//! The interior node: eight children's boxes in SIMD lanes, and the ray-box test on all eight.

use super::simd::Compilation;
use crate::geometry::{gamma, Aabb, Ray, SLAB_SLACK};
use glam::Vec3;
use std::marker::PhantomData;

/// Children per node.
pub(crate) const WIDTH: usize = 8;
/// Child slot flag: the index is a leaf's, not a node's.
pub(crate) const LEAF_BIT: u32 = 1 << 31;
/// An unused child slot.
pub(crate) const EMPTY: u32 = u32::MAX;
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
/// A leaf child's index holds its first block and, from this bit up to [`LEAF_BIT`], its
/// blocks less one: the traversal knows how many to test without reading them first (Embree
/// encodes them so too).
const BLOCKS_SHIFT: u32 = 31 - (usize::BITS - (MAX_LEAF_BLOCKS - 1).leading_zeros());
/// The most blocks one tree holds: the indices a leaf child can carry.
pub(crate) const MAX_BLOCKS: usize = 1 << BLOCKS_SHIFT;

/// A leaf child's index: `blocks` (1 to [`MAX_LEAF_BLOCKS`]) blocks from `first`.
pub(crate) fn leaf_child(first: usize, blocks: usize) -> u32 {
    debug_assert!(first < MAX_BLOCKS && (1..=MAX_LEAF_BLOCKS).contains(&blocks));
    LEAF_BIT | ((blocks as u32 - 1) << BLOCKS_SHIFT) | first as u32
}

/// The blocks of a leaf child's index, as a range of the leaf array.
#[inline(always)]
pub(crate) fn leaf_blocks(index: u32) -> std::ops::Range<usize> {
    let first = (index & (MAX_BLOCKS as u32 - 1)) as usize;
    let blocks = ((index & !LEAF_BIT) >> BLOCKS_SHIFT) as usize + 1;
    first..first + blocks
}

/// Eight children's boxes, one per lane, and their indices (a node, a [`leaf_child`], or `EMPTY`).
/// The indices sit between the lower and the upper planes: a node is three and a half cache
/// lines, so wherever it starts, the line holding them also holds planes, which the box test
/// loads at once. (After the planes, they had a line to themselves in every other node, whose
/// load waited for the box test's result; the city traced 1-2% faster this way.)
#[derive(Clone, Copy, Debug, bytemuck::Pod, bytemuck::Zeroable)]
#[repr(C, align(32))]
pub(crate) struct Node8 {
    /// `lower[axis][lane]`: the children's minimum planes.
    lower: [[f32; WIDTH]; 3],
    pub children: [u32; WIDTH],
    /// `upper[axis][lane]`: the children's maximum planes.
    upper: [[f32; WIDTH]; 3],
}

impl Node8 {
    /// A node without children: empty lanes get inverted boxes, which no ray enters.
    pub fn empty() -> Node8 {
        Node8 {
            lower: [[f32::INFINITY; WIDTH]; 3],
            children: [EMPTY; WIDTH],
            upper: [[f32::NEG_INFINITY; WIDTH]; 3],
        }
    }

    /// The node as seven rows of eight lanes: the three lower planes, the children's indices,
    /// the three upper planes. The box tests index it by [`row`].
    #[inline(always)]
    pub fn rows(&self) -> &[[f32; WIDTH]; 7] {
        bytemuck::cast_ref(self)
    }

    pub fn set_child(&mut self, lane: usize, bounds: Aabb, index: u32) {
        let (lo, hi) = (bounds.min.to_array(), bounds.max.to_array());
        for axis in 0..3 {
            self.lower[axis][lane] = lo[axis];
            self.upper[axis][lane] = hi[axis];
        }
        self.children[lane] = index;
    }

    /// The box and index of a used child slot (`None` for an empty one).
    pub fn child(&self, lane: usize) -> Option<(Aabb, u32)> {
        let index = self.children[lane];
        (index != EMPTY).then(|| (self.child_box(lane), index))
    }

    /// The box of a child slot (inverted for an empty one).
    #[inline(always)]
    pub fn child_box(&self, lane: usize) -> Aabb {
        let (lo, hi) = (&self.lower, &self.upper);
        Aabb::new(
            Vec3::new(lo[0][lane], lo[1][lane], lo[2][lane]),
            Vec3::new(hi[0][lane], hi[1][lane], hi[2][lane]),
        )
    }
}

/// The per-ray constants of the box test: which of min/max is the near plane per axis, and the
/// origin and reciprocals splatted over the eight lanes. The test is written lane by lane over
/// arrays so that the compiler vectorises it for the target it compiles for: two SSE halves by
/// default, one AVX2 register in the clones `simd.rs` dispatches to.
pub(crate) struct BoxRay<C> {
    /// The near and far planes' rows in a node ([`Node8::rows`]), per axis.
    near: [usize; 3],
    far: [usize; 3],
    inv: [[f32; WIDTH]; 3],
    /// `inv` widened by [`FAR_SLACK`], for the far planes: the slack then costs no
    /// multiplication in the test, where it would lengthen every node's dependency chain.
    inv_far: [[f32; WIDTH]; 3],
    org: [[f32; WIDTH]; 3],
    /// Which compilation of the queries uses it (`simd.rs`).
    compiled: PhantomData<C>,
}

/// The row of [`Node8::rows`] holding plane `p` of `[min_x, min_y, min_z, max_x, max_y, max_z]`.
pub(crate) fn row(p: usize) -> usize {
    p + p / 3
}

/// The far limit to pass to [`BoxRay::test`] for a query up to `t_max`.
#[inline(always)]
pub(crate) fn far_limit(t_max: f32) -> f32 {
    t_max * SLAB_SLACK
}

/// [`SLAB_SLACK`] folded into the reciprocal direction: the far distance then takes two more
/// roundings (of the widened reciprocal and of the widening), so it is `1 + 2γ(5)`.
pub(crate) const FAR_SLACK: f32 = 1.0 + 2.0 * gamma(5);

/// `maxps`'s semantics (the second operand where either is NaN), which the compiler emits for it.
#[inline(always)]
pub(crate) fn max(a: f32, b: f32) -> f32 {
    if a > b {
        a
    } else {
        b
    }
}

/// `minps`'s semantics, as [`max`].
#[inline(always)]
pub(crate) fn min(a: f32, b: f32) -> f32 {
    if a < b {
        a
    } else {
        b
    }
}

impl<C: Compilation> BoxRay<C> {
    #[inline(always)]
    pub fn new(ray: &Ray) -> Self {
        let inv = Aabb::inv_dir(ray.dir);
        let mut near = [0; 3];
        let mut far = [0; 3];
        for a in 0..3 {
            // Negative (or -0.0) directions enter through the max plane.
            let neg = inv[a].is_sign_negative();
            near[a] = row(if neg { 3 + a } else { a });
            far[a] = row(if neg { a } else { 3 + a });
        }
        let o = ray.origin;
        // Kept finite: an infinite reciprocal would make 0·∞ = NaN on a box face.
        let wide = (inv * FAR_SLACK).clamp(Vec3::splat(-f32::MAX), Vec3::splat(f32::MAX));
        let lanes = |v: Vec3| [[v.x; WIDTH], [v.y; WIDTH], [v.z; WIDTH]];
        BoxRay {
            near,
            far,
            inv: lanes(inv),
            inv_far: lanes(wide),
            org: lanes(o),
            compiled: PhantomData,
        }
    }

    /// Entry distances of the eight children and the mask of those the ray enters in
    /// `[t_min, t_max_far]` (`t_max_far` from [`far_limit`]). `(b − o)·inv` rather
    /// than `b·inv − o·inv`: the latter cancels and breaks the error bound.
    #[inline(always)]
    pub fn test(&self, n: &Node8, t_min: f32, t_max_far: f32) -> ([f32; WIDTH], u32) {
        // `min(6)` tells the compiler the rows are in range: no bounds check per node. (No
        // `array::map`, which may be compiled out of line, for the baseline: see `simd.rs`.)
        let rows = n.rows();
        let plane = |r: usize| &rows[r.min(6)];
        let [n0, n1, n2] = [plane(self.near[0]), plane(self.near[1]), plane(self.near[2])];
        let [f0, f1, f2] = [plane(self.far[0]), plane(self.far[1]), plane(self.far[2])];
        let (o, inv, inv_far) = (&self.org, &self.inv, &self.inv_far);
        let mut dist = [0.0; WIDTH];
        let mut exit = [0.0; WIDTH];
        for i in 0..WIDTH {
            let tn = |p: &[f32; WIDTH], a: usize| (p[i] - o[a][i]) * inv[a][i];
            let tf = |p: &[f32; WIDTH], a: usize| (p[i] - o[a][i]) * inv_far[a][i];
            dist[i] = max(max(tn(n0, 0), tn(n1, 1)), max(tn(n2, 2), t_min));
            exit[i] = min(min(tf(f0, 0), tf(f1, 1)), min(tf(f2, 2), t_max_far));
        }
        (dist, C::enters(&dist, &exit))
    }
}
