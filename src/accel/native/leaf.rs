//! What the tree is generic over: the primitives it is built from, and how its leaves store and
//! test them. Triangles (`tri4.rs`) and spheres (`sphere4.rs`) are the two kinds of leaf.

use super::packet::{Packet, RayHits, PACKET};
use super::prim_ref::PrimRef;
use super::simd::Compilation;
use crate::geometry::{Hit, Ray};

/// Up to `LEAF_SIZE` primitives stored together and tested at once.
pub(crate) trait Leaf: bytemuck::Pod + Send + Sync {
    /// What a ray needs to test this kind of leaf, set up at the first leaf it reaches.
    type RayData;
    fn prepare(ray: &Ray) -> Self::RayData;
    /// Per lane: whether it is hit with `t` in `(t_min, t_max)` (bit `lane` of the mask), and
    /// `t`, `u`, `v` (valid where hit).
    fn intersect(&self, r: &Self::RayData, ray: &Ray, t_min: f32, t_max: f32) -> LaneHits;
    /// What a packet of rays needs to test this kind of leaf a primitive at a time, its rays
    /// in lanes (`tri4_leaf.rs`); `Infallible` for a kind without that test.
    type PacketData;
    /// The packet's set-up for that test, or `None` when it has none for these rays (they are
    /// then tested one by one).
    fn prepare_packet<C: Compilation>(p: &Packet<C>) -> Option<Self::PacketData>;
    /// Lane `lane`'s primitive against the rays in `rays`, each within `(t_min, t_max[r])`;
    /// `None` for an empty lane (lanes are filled from the first).
    fn intersect_rays<C: Compilation>(
        &self,
        data: &Self::PacketData,
        p: &Packet<C>,
        lane: usize,
        rays: u32,
        t_min: f32,
        t_max: &[f32; PACKET],
    ) -> Option<RayHits>;
    /// The hit record of lane `lane`, hit at `t` with barycentrics `u`, `v`.
    fn hit(&self, lane: usize, ray: &Ray, t: f32, u: f32, v: f32) -> Hit;
    /// Lane `lane`'s `[geom_id, prim_id]`.
    fn ids(&self, lane: usize) -> [u32; 2];
    /// Lanes holding a primitive.
    #[cfg(test)]
    fn occupied(&self) -> usize;
}

/// The ray's set-up for leaves of kind `L`, made at the first leaf it reaches (many rays reach
/// none). Not `Option::get_or_insert_with`, which the compiler kept out of line, compiled for
/// the baseline (see `simd.rs`).
#[inline(always)]
pub(crate) fn prepared<'a, L: Leaf>(slot: &'a mut Option<L::RayData>, ray: &Ray) -> &'a L::RayData {
    match slot {
        Some(data) => data,
        None => slot.insert(L::prepare(ray)),
    }
}

/// Which lanes of a leaf a ray hits, and where. Arrays, not `Vec4`s: glam indexes a `Vec4`
/// lane by a `match`, which compiles to a jump table, an indirect branch per hit read.
pub(crate) struct LaneHits {
    pub mask: u32,
    pub t: [f32; 4],
    pub u: [f32; 4],
    pub v: [f32; 4],
}

impl LaneHits {
    pub const NONE: LaneHits = LaneHits {
        mask: 0,
        t: [0.0; 4],
        u: [0.0; 4],
        v: [0.0; 4],
    };
}

/// The primitives a tree is built over, read in place.
pub(crate) trait Primitives: Sync {
    /// What the tree's leaves hold: a kind of [`Leaf`], or the top level's instances.
    type Leaf: bytemuck::Pod + Send + Sync;
    /// The most primitives a leaf's block holds.
    const LEAF_SIZE: usize = super::layout::LEAF_SIZE;
    /// The most blocks in one leaf (see `layout::MAX_LEAF_BLOCKS`).
    const MAX_LEAF_BLOCKS: usize = super::layout::MAX_LEAF_BLOCKS;
    fn len(&self) -> usize;
    /// A reference for every primitive.
    fn prim_refs(&self) -> Vec<PrimRef>;
    /// The leaf block holding these (at most [`Primitives::LEAF_SIZE`], at least one) primitives.
    fn leaf(&self, refs: &[PrimRef]) -> Self::Leaf;
}

/// A lane's ids when it holds no primitive.
pub(crate) const NO_PRIMITIVE: [u32; 2] = [u32::MAX; 2];
