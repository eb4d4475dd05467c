//! Choosing where to split a node: binned SAH over all three axes (Wald, "On fast Construction of
//! SAH-based Bounding Volume Hierarchies", 2007), and a median split that bounds the depth.

use super::prim_ref::{half_area, Extent, PrimRef, BINNING_CHUNK, PARALLEL_BINNING};
use glam::{Vec3, Vec4};
use rayon::prelude::*;

/// SAH bins: many where a split decides the fate of many primitives, few in the small nodes
/// at the bottom, which are most of the nodes and where clearing and sweeping the bins
/// would cost more than binning the primitives. Embree grows its bins with the node (4 +
/// n/20, up to 32 from 560 primitives); 32 bins from 512 primitives instead of from 16384
/// made the city's tree trace 3-5% faster at no measurable cost in build time (the bins
/// are few against the primitives there). Below 64 primitives, 4 bins (as Embree's 4 + n/20)
/// rather than 8 built the city, the spheres and the forest 5-8% faster, and the trees traced
/// as fast (0.99-1.01x, every kind of ray, in-process A/B); the spheres' blocks are less full,
/// their trees 5% larger (60-62 bytes a triangle, Embree's 65-67), the city's the same.
const BINS_LARGE: usize = 32;
const BINS: usize = 16;
const BINS_SMALL: usize = 4;
/// Node sizes (primitives) from which the larger bin counts are used.
const LARGE_NODE: usize = 512;
const SMALL_NODE: usize = 64;

/// From this node depth on, splits are median splits by count, which halve every part: see
/// `MAX_TREE_DEPTH` in `build.rs` for the bound this gives.
pub(crate) const MAX_SAH_DEPTH: usize = 24;

/// Splits `refs` (extent `ext`) in two in place: the left side's length and both sides'
/// extents. The left side is never empty and never everything.
pub(crate) fn split(refs: &mut [PrimRef], ext: &Extent, depth: usize, leaf_size: usize) -> (usize, Extent, Extent) {
    let n = refs.len();
    let sah = if depth >= MAX_SAH_DEPTH {
        None
    } else {
        match n {
            n if n >= LARGE_NODE => sah_partition::<BINS_LARGE>(refs, ext, leaf_size),
            n if n >= SMALL_NODE => sah_partition::<BINS>(refs, ext, leaf_size),
            _ => sah_partition::<BINS_SMALL>(refs, ext, leaf_size),
        }
    };
    match sah {
        Some((m, l, r)) if m > 0 && m < n => (m, l, r),
        _ => median_partition(refs, ext),
    }
}

/// The axis along which `e` is longest (the first of equals).
pub(crate) fn widest_axis(e: Vec3) -> usize {
    if e.x >= e.y && e.x >= e.z {
        0
    } else if e.y >= e.z {
        1
    } else {
        2
    }
}

/// Splits in the middle by count along the widest centroid axis: both sides get half.
fn median_partition(refs: &mut [PrimRef], ext: &Extent) -> (usize, Extent, Extent) {
    let axis = widest_axis((ext.chi - ext.clo).truncate());
    let mid = refs.len() / 2;
    refs.select_nth_unstable_by(mid, |a, b| a.centroid2()[axis].total_cmp(&b.centroid2()[axis]));
    (mid, Extent::of(&refs[..mid]), Extent::of(&refs[mid..]))
}

/// Bin coordinates run from 0 to `BINS − 1` over the centroid box and round to the nearest
/// bin (so the end bins are half as wide): adding 2²³ to a float in that range leaves the
/// rounded whole number in the low mantissa bits, without the branches and compares of a
/// saturating `as` cast. Any monotonic binning is a valid one; binning and partitioning just
/// have to agree, so both use `bin`.
const TWO_23: f32 = 8_388_608.0;

/// The scale from centroid offsets to bin coordinates.
fn bin_scale<const BINS: usize>(ext: &Extent) -> Vec4 {
    let size = ext.chi - ext.clo;
    Vec4::select(
        size.cmpgt(Vec4::ZERO),
        Vec4::splat((BINS - 1) as f32) / size,
        Vec4::ZERO,
    )
}

/// The bin of one centroid coordinate `c` (`lo` and `scale` along the same axis).
#[inline(always)]
fn bin<const BINS: usize>(c: f32, lo: f32, scale: f32) -> usize {
    let f = ((c - lo) * scale).max(0.0).min((BINS - 1) as f32);
    (f + TWO_23).to_bits() as usize % BINS
}

/// The bins of centroid `c` along the three axes: [`bin`] lane by lane, in SIMD.
#[inline(always)]
fn bins_of<const BINS: usize>(c: Vec4, lo: Vec4, scale: Vec4) -> [usize; 3] {
    let f = ((c - lo) * scale).max(Vec4::ZERO).min(Vec4::splat((BINS - 1) as f32));
    let bits = (f + Vec4::splat(TWO_23)).to_array();
    let lane = |x: f32| x.to_bits() as usize % BINS;
    [lane(bits[0]), lane(bits[1]), lane(bits[2])]
}

/// The best binned-SAH split of `refs` (centroid box `ext`), partitioned in place: the left
/// side's length and both sides' extents, or `None` when every centroid coincides.
fn sah_partition<const BINS: usize>(
    refs: &mut [PrimRef],
    ext: &Extent,
    leaf_size: usize,
) -> Option<(usize, Extent, Extent)> {
    let size = ext.chi - ext.clo;
    let scale = bin_scale::<BINS>(ext);
    let bin_refs = |refs: &[PrimRef]| Bins::<BINS>::of(refs, ext.clo, scale);
    // The largest nodes, near the root, are binned on all threads: until the root's children
    // exist there is nothing else for the other threads to do.
    let bins = if refs.len() >= PARALLEL_BINNING {
        refs.par_chunks(BINNING_CHUNK)
            .map(bin_refs)
            .reduce(Bins::empty, |mut a, b| {
                a.merge(&b);
                a
            })
    } else {
        bin_refs(refs)
    };
    // Borrowed, not moved out: the bins are kilobytes, and each move was a copy.
    let (lo, hi, count) = (&bins.lo, &bins.hi, &bins.count);
    // The cheapest split so far (cost, axis, boundary bin), chosen without branches: which
    // boundary beats the best so far is a coin toss to the branch predictor.
    // (`found`, not an infinite cost, marks the first: a huge node's costs can overflow.)
    let (mut best, mut found) = ((f32::INFINITY, 0, 0), false);
    // Leaves are tested `leaf_size` primitives at a time, so costs count leaf blocks: a count
    // rounded up to whole blocks by a shift (a division per bin was a tenth of the sweep), and
    // converted from `i32`, which is one instruction (from `usize`, several).
    debug_assert!(leaf_size.is_power_of_two());
    let (round, shift) = (leaf_size as u32 - 1, leaf_size.trailing_zeros());
    let blocks = |count: u32| ((count + round) >> shift) as i32 as f32;
    for axis in 0..3 {
        if size[axis] <= 0.0 {
            continue;
        }
        let mut right = [(0.0f32, 0u32); BINS];
        let (mut l, mut h, mut c) = (Vec4::splat(f32::INFINITY), Vec4::splat(f32::NEG_INFINITY), 0);
        for i in (1..BINS).rev() {
            l = l.min(lo[axis][i]);
            h = h.max(hi[axis][i]);
            c += count[axis][i];
            right[i] = (if c > 0 { half_area(l, h) } else { 0.0 }, c);
        }
        let (mut l, mut h, mut c) = (Vec4::splat(f32::INFINITY), Vec4::splat(f32::NEG_INFINITY), 0);
        for i in 0..BINS - 1 {
            l = l.min(lo[axis][i]);
            h = h.max(hi[axis][i]);
            c += count[axis][i];
            let (ra, rc) = right[i + 1];
            let cost = half_area(l, h) * blocks(c) + ra * blocks(rc);
            let valid = c > 0 && rc > 0;
            let better = valid && (!found || cost < best.0);
            best = std::hint::select_unpredictable(better, (cost, axis, i + 1), best);
            found |= valid;
        }
    }
    if !found {
        return None;
    }
    let (_, axis, boundary) = best;
    let (lo, scale) = (ext.clo[axis], scale[axis]);
    let store = partition(refs, |r| bin::<BINS>(r.centroid2()[axis], lo, scale) < boundary);
    debug_assert_eq!(store, count[axis][..boundary].iter().sum::<u32>() as usize);
    let (l, r) = refs.split_at(store);
    Some((store, Extent::of_all(l), Extent::of_all(r)))
}

/// Reorders `refs` so that those `is_left` come first; how many they are. Large sets are
/// partitioned on all threads: blocks of a fixed size (the result does not depend on the
/// number of threads) each in place, then the right-hand references of the blocks that end up
/// on the left swap places with the left-hand ones of the blocks on the right, run by run.
fn partition(refs: &mut [PrimRef], is_left: impl Fn(&PrimRef) -> bool + Sync) -> usize {
    const BLOCK: usize = BINNING_CHUNK;
    if refs.len() < PARALLEL_BINNING {
        return partition_block(refs, &is_left);
    }
    let lefts: Vec<usize> = refs
        .par_chunks_mut(BLOCK)
        .map(|b| partition_block(b, &is_left))
        .collect();
    let total: usize = lefts.iter().sum();
    // Misplaced runs: right-hand references below `total`, left-hand ones from it on.
    let (mut low_runs, mut high_runs) = (Vec::new(), Vec::new());
    for (k, &l) in lefts.iter().enumerate() {
        let (s, e) = (k * BLOCK, ((k + 1) * BLOCK).min(refs.len()));
        let m = s + l;
        if m < total {
            low_runs.push((m, e.min(total)));
        }
        if m > total {
            high_runs.push((s.max(total), m));
        }
    }
    // Equal-length pieces of the two lists, paired in order, as disjoint slices.
    let (low, high) = refs.split_at_mut(total);
    let (mut low, mut high) = ((low, 0), (high, total));
    let mut pairs = Vec::with_capacity(low_runs.len() + high_runs.len());
    let (mut i, mut j) = (0, 0);
    let (mut a, mut b) = (low_runs.first().copied(), high_runs.first().copied());
    while let (Some((a0, a1)), Some((b0, b1))) = (a, b) {
        let len = (a1 - a0).min(b1 - b0);
        pairs.push((carve(&mut low, a0, len), carve(&mut high, b0, len)));
        a = if a0 + len == a1 {
            i += 1;
            low_runs.get(i).copied()
        } else {
            Some((a0 + len, a1))
        };
        b = if b0 + len == b1 {
            j += 1;
            high_runs.get(j).copied()
        } else {
            Some((b0 + len, b1))
        };
    }
    debug_assert!(a.is_none() && b.is_none(), "as many misplaced on each side");
    pairs.into_par_iter().for_each(|(x, y)| x.swap_with_slice(y));
    total
}

/// The piece `start..start + len` of `rest`, a slice beginning at `rest.1` that keeps what
/// follows the piece.
fn carve<'a>(rest: &mut (&'a mut [PrimRef], usize), start: usize, len: usize) -> &'a mut [PrimRef] {
    let (_, tail) = std::mem::take(&mut rest.0).split_at_mut(start - rest.1);
    let (piece, tail) = tail.split_at_mut(len);
    *rest = (tail, start + len);
    piece
}

/// [`partition`] on this thread: a branch-free Lomuto partition. Every element is swapped with
/// the first right-hand one, which is harmless when it belongs on the right too, and the
/// boundary advances when it belongs on the left. (The side is a coin toss to the branch
/// predictor.)
fn partition_block(refs: &mut [PrimRef], is_left: &impl Fn(&PrimRef) -> bool) -> usize {
    let mut store = 0;
    for i in 0..refs.len() {
        let r = refs[i];
        let left = is_left(&r);
        refs[i] = refs[store];
        refs[store] = r;
        store += left as usize;
    }
    store
}

/// Per axis and bin: the bounds and number of the references whose centroids fall in it.
struct Bins<const BINS: usize> {
    lo: [[Vec4; BINS]; 3],
    hi: [[Vec4; BINS]; 3],
    count: [[u32; BINS]; 3],
}

impl<const BINS: usize> Bins<BINS> {
    fn empty() -> Self {
        Bins {
            lo: [[Vec4::splat(f32::INFINITY); BINS]; 3],
            hi: [[Vec4::splat(f32::NEG_INFINITY); BINS]; 3],
            count: [[0; BINS]; 3],
        }
    }

    fn of(refs: &[PrimRef], clo: Vec4, scale: Vec4) -> Self {
        // Two sets of bins, for alternate references, merged at the end: consecutive
        // references (neighbours in space after the splits above) often fall in the same
        // bins, and with one set each update would wait on the last one's store.
        if refs.len() >= 128 {
            let (mut even, mut odd) = (Self::empty(), Self::empty());
            let mut pairs = refs.chunks_exact(2);
            for p in &mut pairs {
                even.add(&p[0], clo, scale);
                odd.add(&p[1], clo, scale);
            }
            for r in pairs.remainder() {
                even.add(r, clo, scale);
            }
            even.merge(&odd);
            return even;
        }
        let mut bins = Self::empty();
        for r in refs {
            bins.add(r, clo, scale);
        }
        bins
    }

    #[inline(always)]
    fn add(&mut self, r: &PrimRef, clo: Vec4, scale: Vec4) {
        let b = bins_of::<BINS>(r.centroid2(), clo, scale);
        for (axis, &k) in b.iter().enumerate() {
            self.lo[axis][k] = self.lo[axis][k].min(r.lo);
            self.hi[axis][k] = self.hi[axis][k].max(r.hi);
            self.count[axis][k] += 1;
        }
    }

    fn merge(&mut self, o: &Self) {
        for axis in 0..3 {
            for k in 0..BINS {
                self.lo[axis][k] = self.lo[axis][k].min(o.lo[axis][k]);
                self.hi[axis][k] = self.hi[axis][k].max(o.hi[axis][k]);
                self.count[axis][k] += o.count[axis][k];
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use glam::Vec3;

    /// The parallel partition puts exactly the left-hand references first, each once, for
    /// sizes around its block size and for every share of left-hand ones.
    #[test]
    fn the_parallel_partition_keeps_every_reference_on_its_side() {
        const BLOCK: usize = BINNING_CHUNK;
        for (n, share) in [
            (PARALLEL_BINNING, 0.5),
            (PARALLEL_BINNING + 17, 0.03),
            (3 * BLOCK + 5 + PARALLEL_BINNING, 0.97),
            (PARALLEL_BINNING + 1, 0.0),
            (PARALLEL_BINNING + 2, 1.0),
            (1000, 0.4),
        ] {
            let mut rng = crate::util::random::SplitMix64::new(n as u64);
            let mut refs: Vec<PrimRef> = (0..n)
                .map(|k| {
                    let c = rng.f32();
                    PrimRef::new(Vec3::splat(c), Vec3::splat(c), 0, k)
                })
                .collect();
            let is_left = |r: &PrimRef| r.lo.x < share;
            let want = refs.iter().filter(|r| is_left(r)).count();
            let got = partition(&mut refs, is_left);
            assert_eq!(got, want, "{n} references, {share} left");
            assert!(refs[..got].iter().all(is_left) && !refs[got..].iter().any(is_left));
            let mut ids: Vec<u32> = refs.iter().map(|r| r.id().1).collect();
            ids.sort_unstable();
            assert!(
                ids.iter().enumerate().all(|(k, &i)| i as usize == k),
                "each reference once"
            );
        }
    }
}
