//! What the builder sorts: one box per primitive, and the running extent of a set of them.

use crate::geometry::Aabb;
use glam::{Vec3, Vec4};
use rayon::prelude::*;

/// A primitive's box for the build. `lo.w` carries the primitive's index in its source and
/// `hi.w` the index of the source's part it belongs to (a mesh), which the box arithmetic
/// ignores. They are stored as the bits of *normal* floats (offset by the bits of 1.0): raw
/// small integers would be denormals, and every min/max on them would take a microcode assist
/// on threads without DAZ. Flattening then reads each primitive straight from its part,
/// without a lookup that would be one more cache miss per primitive.
#[derive(Clone, Copy, bytemuck::Zeroable)]
pub(crate) struct PrimRef {
    pub lo: Vec4,
    pub hi: Vec4,
}

impl PrimRef {
    const INDEX_BIAS: u32 = 0x3F80_0000;
    /// Indices up to this fit as normal floats: the most primitives one tree can hold.
    pub const MAX_INDEX: usize = (0x7F00_0000 - Self::INDEX_BIAS) as usize;

    pub fn new(lo: Vec3, hi: Vec3, part: usize, prim: usize) -> Self {
        PrimRef {
            lo: lo.extend(f32::from_bits(prim as u32 + Self::INDEX_BIAS)),
            hi: hi.extend(f32::from_bits(part as u32 + Self::INDEX_BIAS)),
        }
    }

    /// The primitive's part (its mesh) and its index there.
    pub fn id(&self) -> (usize, u32) {
        let part = self.hi.w.to_bits() - Self::INDEX_BIAS;
        (part as usize, self.lo.w.to_bits() - Self::INDEX_BIAS)
    }

    /// Twice the centroid (the factor cancels everywhere it is used).
    #[inline(always)]
    pub fn centroid2(&self) -> Vec4 {
        self.lo + self.hi
    }
}

/// Box and centroid box of a set of references, accumulated as they go by.
#[derive(Clone, Copy)]
pub(crate) struct Extent {
    pub lo: Vec4,
    pub hi: Vec4,
    /// Bounds of the doubled centroids.
    pub clo: Vec4,
    pub chi: Vec4,
}

/// Sets from this many references are measured (and binned, and partitioned) on all threads,
/// in chunks of [`BINNING_CHUNK`]. As low as 2^16 because the root's later splits (70k-130k
/// references on the city) binned on one thread left the others idle: from 2^17, two-thread
/// builds of the city and the 1M sphere were 1-3% slower (in-process A/B).
pub(crate) const PARALLEL_BINNING: usize = 1 << 16;
/// The references a thread measures, bins or partitions at a time; a fixed size, so that no
/// result depends on the number of threads.
pub(crate) const BINNING_CHUNK: usize = 1 << 15;

impl Extent {
    pub const EMPTY: Extent = Extent {
        lo: Vec4::splat(f32::INFINITY),
        hi: Vec4::splat(f32::NEG_INFINITY),
        clo: Vec4::splat(f32::INFINITY),
        chi: Vec4::splat(f32::NEG_INFINITY),
    };

    #[inline(always)]
    fn add(&mut self, r: &PrimRef) {
        self.lo = self.lo.min(r.lo);
        self.hi = self.hi.max(r.hi);
        let c = r.centroid2();
        self.clo = self.clo.min(c);
        self.chi = self.chi.max(c);
    }

    pub fn union(&self, o: &Extent) -> Extent {
        Extent {
            lo: self.lo.min(o.lo),
            hi: self.hi.max(o.hi),
            clo: self.clo.min(o.clo),
            chi: self.chi.max(o.chi),
        }
    }

    /// [`Extent::of`], on all threads for large sets.
    pub fn of_all(refs: &[PrimRef]) -> Extent {
        if refs.len() >= PARALLEL_BINNING {
            refs.par_chunks(BINNING_CHUNK)
                .map(Extent::of)
                .reduce(|| Extent::EMPTY, |a, b| a.union(&b))
        } else {
            Extent::of(refs)
        }
    }

    pub fn of(refs: &[PrimRef]) -> Extent {
        let mut e = Extent::EMPTY;
        refs.iter().for_each(|r| e.add(r));
        e
    }

    pub fn aabb(&self) -> Aabb {
        Aabb::new(self.lo.truncate(), self.hi.truncate())
    }

    /// Half the surface area of the box (enough for SAH comparisons).
    pub fn half_area(&self) -> f32 {
        half_area(self.lo, self.hi)
    }
}

/// Half the surface area of a box given by its corners.
#[inline(always)]
pub(crate) fn half_area(lo: Vec4, hi: Vec4) -> f32 {
    let e = (hi - lo).truncate();
    e.x * e.y + e.y * e.z + e.z * e.x
}
