//! An 8-wide BVH over triangles: binned SAH splits (all three axes, 8 to 32 bins) chosen top-down,
//! each node taking up to eight children by repeatedly splitting its largest child (as Embree's
//! BVH8 builders do), subtrees built in parallel with rayon, then laid out depth-first with
//! the children's boxes in SIMD lanes (two `Vec4` halves) and the triangles packed four to a
//! leaf in BVH order. Traversal tests all eight boxes of a node and visits hit children nearest
//! first. Eight rather than four children: the tree is a third shallower, so a ray waits on
//! fewer dependent node loads, which is what bounds traversal of meshes larger than the cache.
//! The arrays live in pages advised for huge pages (`page_buffer`), as Embree's do.

use super::page_buffer::PageBuffer;
use super::tri4::{intersect4, ShearedRay, Tri4};
use crate::geometry::triangle::RayShear;
use crate::geometry::{Aabb, Ray};
use arrayvec::ArrayVec;
use glam::{Vec3, Vec4};
use rayon::prelude::*;

/// SAH bins: many where a split decides the fate of many triangles, few in the small nodes
/// at the bottom, which are most of the nodes and where clearing and sweeping the bins
/// would cost more than binning the triangles.
const BINS_LARGE: usize = 32;
const BINS: usize = 16;
const BINS_SMALL: usize = 8;
/// Node sizes (triangles) from which the larger bin counts are used.
const LARGE_NODE: usize = 1 << 14;
const SMALL_NODE: usize = 64;
/// Triangles per leaf: one `Tri4`.
const LEAF_SIZE: usize = 4;
/// Children per node.
const WIDTH: usize = 8;
/// Subtrees with more triangles than this are built on several threads.
const PARALLEL_THRESHOLD: usize = 8192;
/// Past this depth splits are median splits, which bounds the depth (this plus log8 of the
/// triangle count, under 36) and so the traversal stack (seven entries per level).
const MAX_SAH_DEPTH: usize = 24;
const STACK_SIZE: usize = 256;
/// Child slot flag: the index is a leaf's `Tri4`, not a node.
const LEAF_BIT: u32 = 1 << 31;
const EMPTY: u32 = u32::MAX;
const NO_TRIANGLE: u32 = u32::MAX;

/// The triangles of a scene's meshes, numbered consecutively, read in place (no copy).
pub(crate) struct TriangleSource<'a> {
    meshes: Vec<(u32, &'a crate::scene::Mesh)>,
    /// First global triangle number of each mesh, and the total at the end.
    starts: Vec<usize>,
}

impl<'a> TriangleSource<'a> {
    pub fn new(meshes: Vec<(u32, &'a crate::scene::Mesh)>) -> Self {
        let mut starts = Vec::with_capacity(meshes.len() + 1);
        let mut n = 0;
        for (_, m) in &meshes {
            starts.push(n);
            n += m.triangle_count();
        }
        starts.push(n);
        TriangleSource { meshes, starts }
    }

    pub fn len(&self) -> usize {
        *self.starts.last().unwrap_or(&0)
    }

    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// Triangle `prim` of mesh `k`: its vertices and its geometry and primitive ids.
    #[inline]
    pub fn get(&self, k: usize, prim: u32) -> ([Vec3; 3], (u32, u32)) {
        let (geom, mesh) = self.meshes[k];
        (mesh.triangle(prim), (geom, prim))
    }

    /// A reference for every triangle, built on all threads.
    fn prim_refs(&self) -> Vec<PrimRef> {
        const CHUNK: usize = 1 << 16;
        let mut refs = vec![PrimRef::new(Vec3::ZERO, Vec3::ZERO, 0, 0); self.len()];
        let mut jobs = Vec::new();
        let mut rest = &mut refs[..];
        for (k, (_, mesh)) in self.meshes.iter().enumerate() {
            let (mine, tail) = rest.split_at_mut(mesh.triangle_count());
            rest = tail;
            jobs.extend(
                mine.chunks_mut(CHUNK)
                    .enumerate()
                    .map(|(c, chunk)| (k, c * CHUNK, chunk)),
            );
        }
        jobs.into_par_iter().for_each(|(k, first, chunk)| {
            for (j, r) in chunk.iter_mut().enumerate() {
                let prim = first + j;
                let (v, _) = self.get(k, prim as u32);
                *r = PrimRef::new(v[0].min(v[1]).min(v[2]), v[0].max(v[1]).max(v[2]), k, prim);
            }
        });
        refs
    }
}

/// Eight children's boxes, one per lane, and their indices.
#[derive(Clone, Copy, Debug, bytemuck::Pod, bytemuck::Zeroable)]
#[repr(C, align(32))]
pub(crate) struct Node8 {
    /// `bounds[plane][half]`, planes `[min_x, min_y, min_z, max_x, max_y, max_z]`, the halves
    /// holding lanes 0–3 and 4–7.
    bounds: [[Vec4; 2]; 6],
    children: [u32; WIDTH],
}

pub(crate) struct Bvh8 {
    nodes: PageBuffer<Node8>,
    tris: PageBuffer<Tri4>,
}

/// A triangle's box for the build: `lo.w` carries the triangle's index, which the box
/// arithmetic ignores. It is stored as the bits of a *normal* float (offset by the bits of
/// 1.0): raw small integers would be denormals, and every min/max on them would take a
/// microcode assist on threads without DAZ (a 3× slower build).
#[derive(Clone, Copy)]
struct PrimRef {
    lo: Vec4,
    hi: Vec4,
}

impl PrimRef {
    const INDEX_BIAS: u32 = 0x3F80_0000;
    /// Indices up to this fit as normal floats.
    const MAX_INDEX: usize = (0x7F00_0000 - Self::INDEX_BIAS) as usize;

    /// The triangle's mesh (its index in the `TriangleSource`) and its index there.
    fn triangle(&self) -> (usize, u32) {
        let mesh = self.hi.w.to_bits() - Self::INDEX_BIAS;
        (mesh as usize, self.lo.w.to_bits() - Self::INDEX_BIAS)
    }

    /// `hi.w` carries the mesh like `lo.w` the triangle: flattening reads the triangle straight
    /// from its mesh, without a lookup that would be one more cache miss per triangle.
    fn new(lo: Vec3, hi: Vec3, mesh: usize, prim: usize) -> Self {
        PrimRef {
            lo: lo.extend(f32::from_bits(prim as u32 + Self::INDEX_BIAS)),
            hi: hi.extend(f32::from_bits(mesh as u32 + Self::INDEX_BIAS)),
        }
    }
    /// Twice the centroid (the factor cancels everywhere it is used).
    fn centroid2(&self) -> Vec4 {
        self.lo + self.hi
    }
}

/// Box and centroid box of a set of references, accumulated as they go by.
#[derive(Clone, Copy)]
struct Extent {
    lo: Vec4,
    hi: Vec4,
    clo: Vec4,
    chi: Vec4,
}

impl Extent {
    const EMPTY: Extent = Extent {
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

    fn union(&self, o: &Extent) -> Extent {
        Extent {
            lo: self.lo.min(o.lo),
            hi: self.hi.max(o.hi),
            clo: self.clo.min(o.clo),
            chi: self.chi.max(o.chi),
        }
    }

    /// [`Extent::of`], on all threads for large sets.
    fn of_all(refs: &[PrimRef]) -> Extent {
        if refs.len() >= PARALLEL_BINNING {
            refs.par_chunks(PARALLEL_BINNING / 4)
                .map(Extent::of)
                .reduce(|| Extent::EMPTY, |a, b| a.union(&b))
        } else {
            Extent::of(refs)
        }
    }

    fn of(refs: &[PrimRef]) -> Extent {
        let mut e = Extent::EMPTY;
        refs.iter().for_each(|r| e.add(r));
        e
    }

    fn aabb(&self) -> Aabb {
        Aabb::new(self.lo.truncate(), self.hi.truncate())
    }
}

/// Half the surface area of a box given by its corners (enough for SAH comparisons).
#[inline(always)]
fn half_area(lo: Vec4, hi: Vec4) -> f32 {
    let e = (hi - lo).truncate();
    e.x * e.y + e.y * e.z + e.z * e.x
}

enum BuildNode {
    Leaf {
        bounds: Aabb,
        start: usize,
        count: usize,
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
            BuildNode::Leaf { .. } => (0, 1),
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

/// Bin coordinates run from 0 to `BINS − 1` over the centroid box and round to the nearest
/// bin (so the end bins are half as wide): adding 2²³ to a float in that range leaves the
/// rounded whole number in the low mantissa bits, without the branches and compares of a
/// saturating `as` cast (which were the build's hottest instructions). Any monotonic binning
/// is a valid one; binning and partitioning just have to agree, so both use `bin`.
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
fn sah_partition<const BINS: usize>(refs: &mut [PrimRef], ext: &Extent) -> Option<(usize, Extent, Extent)> {
    let size = ext.chi - ext.clo;
    let scale = bin_scale::<BINS>(ext);
    let bin_refs = |refs: &[PrimRef]| Bins::<BINS>::of(refs, ext.clo, scale);
    // The largest nodes, near the root, are binned on all threads: until the root's children
    // exist there is nothing else for the other threads to do.
    let Bins { lo, hi, count } = if refs.len() >= PARALLEL_BINNING {
        refs.par_chunks(PARALLEL_BINNING / 4)
            .map(bin_refs)
            .reduce(Bins::empty, |a, b| a.merge(&b))
    } else {
        bin_refs(refs)
    };
    let mut best: Option<(f32, usize, usize)> = None;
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
            if c == 0 || rc == 0 {
                continue;
            }
            // Leaves are tested four triangles at a time: cost in units of packets.
            let cost = half_area(l, h) * (c as usize).div_ceil(LEAF_SIZE) as f32
                + ra * (rc as usize).div_ceil(LEAF_SIZE) as f32;
            if best.is_none_or(|(bc, _, _)| cost < bc) {
                best = Some((cost, axis, i + 1));
            }
        }
    }
    let (_, axis, boundary) = best?;
    // Branch-free Lomuto partition: every element is swapped with the first right-hand one,
    // which is harmless when it belongs on the right too, and the boundary advances when it
    // belongs on the left. (The side is a coin toss to the branch predictor.)
    let (lo, scale) = (ext.clo[axis], scale[axis]);
    let mut store = 0;
    for i in 0..refs.len() {
        let r = refs[i];
        let is_left = bin::<BINS>(r.centroid2()[axis], lo, scale) < boundary;
        refs[i] = refs[store];
        refs[store] = r;
        store += is_left as usize;
    }
    debug_assert_eq!(store, count[axis][..boundary].iter().sum::<u32>() as usize);
    let (l, r) = refs.split_at(store);
    Some((store, Extent::of_all(l), Extent::of_all(r)))
}

/// Nodes from this many references bin (and measure their children) on all threads.
const PARALLEL_BINNING: usize = 1 << 17;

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
        let mut bins = Self::empty();
        for r in refs {
            let b = bins_of::<BINS>(r.centroid2(), clo, scale);
            for (axis, &k) in b.iter().enumerate() {
                bins.lo[axis][k] = bins.lo[axis][k].min(r.lo);
                bins.hi[axis][k] = bins.hi[axis][k].max(r.hi);
                bins.count[axis][k] += 1;
            }
        }
        bins
    }

    fn merge(mut self, o: &Self) -> Self {
        for axis in 0..3 {
            for k in 0..BINS {
                self.lo[axis][k] = self.lo[axis][k].min(o.lo[axis][k]);
                self.hi[axis][k] = self.hi[axis][k].max(o.hi[axis][k]);
                self.count[axis][k] += o.count[axis][k];
            }
        }
        self
    }
}

/// Splits in the middle by count along the widest centroid axis.
fn median_partition(refs: &mut [PrimRef], ext: &Extent) -> (usize, Extent, Extent) {
    let e = ext.chi - ext.clo;
    let axis = if e.x >= e.y && e.x >= e.z {
        0
    } else if e.y >= e.z {
        1
    } else {
        2
    };
    let mid = refs.len() / 2;
    refs.select_nth_unstable_by(mid, |a, b| a.centroid2()[axis].total_cmp(&b.centroid2()[axis]));
    (mid, Extent::of(&refs[..mid]), Extent::of(&refs[mid..]))
}

fn split(refs: &mut [PrimRef], ext: &Extent, depth: usize) -> (usize, Extent, Extent) {
    let n = refs.len();
    let sah = if depth >= MAX_SAH_DEPTH {
        None
    } else {
        match n {
            n if n >= LARGE_NODE => sah_partition::<BINS_LARGE>(refs, ext),
            n if n >= SMALL_NODE => sah_partition::<BINS>(refs, ext),
            _ => sah_partition::<BINS_SMALL>(refs, ext),
        }
    };
    match sah {
        Some((m, l, r)) if m > 0 && m < n => (m, l, r),
        _ => median_partition(refs, ext),
    }
}

fn build_node(refs: &mut [PrimRef], start: usize, ext: Extent, depth: usize) -> BuildNode {
    let bounds = ext.aabb();
    if refs.len() <= LEAF_SIZE {
        return BuildNode::Leaf {
            bounds,
            start,
            count: refs.len(),
        };
    }
    // Up to eight parts: keep splitting the part with the largest area that can still be split.
    let mut parts: ArrayVec<(usize, usize, Extent), WIDTH> = ArrayVec::new();
    parts.push((0, refs.len(), ext));
    while parts.len() < WIDTH {
        let Some(k) = (0..parts.len())
            .filter(|&k| parts[k].1 - parts[k].0 > LEAF_SIZE)
            .max_by(|&a, &b| {
                half_area(parts[a].2.lo, parts[a].2.hi).total_cmp(&half_area(parts[b].2.lo, parts[b].2.hi))
            })
        else {
            break;
        };
        let (s, e, pext) = parts[k];
        let (m, l, r) = split(&mut refs[s..e], &pext, depth);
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
            .map(|(sl, st, ex)| build_node(sl, st, ex, depth + 1))
            .collect()
    } else {
        slices
            .into_iter()
            .map(|(sl, st, ex)| build_node(sl, st, ex, depth + 1))
            .collect()
    };
    BuildNode::inner(bounds, children)
}

impl Bvh8 {
    pub fn build(tris: &TriangleSource) -> Bvh8 {
        if tris.is_empty() {
            return Bvh8 {
                nodes: PageBuffer::zeroed(0),
                tris: PageBuffer::zeroed(0),
            };
        }
        assert!(
            tris.len() <= PrimRef::MAX_INDEX,
            "more than {} triangles in one BVH",
            PrimRef::MAX_INDEX
        );
        let mut refs = tris.prim_refs();
        let ext = refs
            .par_chunks(65536)
            .map(Extent::of)
            .reduce(|| Extent::EMPTY, |a, b| a.union(&b));
        let root = build_node(&mut refs, 0, ext, 0);
        let root = match root {
            leaf @ BuildNode::Leaf { .. } => BuildNode::inner(leaf.bounds(), vec![leaf]),
            inner => inner,
        };
        let (inner, leaves) = root.counts();
        let mut bvh = Bvh8 {
            nodes: PageBuffer::zeroed(inner),
            tris: PageBuffer::zeroed(leaves),
        };
        let out = Flat {
            nodes: &mut bvh.nodes,
            leaves: &mut bvh.tris,
            node_base: 0,
            leaf_base: 0,
        };
        flatten(&root, out, &refs, tris);
        bvh
    }

    /// Node levels from the root to the deepest leaf.
    #[cfg(test)]
    pub fn depth(&self) -> usize {
        fn below(bvh: &Bvh8, index: u32) -> usize {
            if index == EMPTY || index & LEAF_BIT != 0 {
                return 0;
            }
            1 + bvh.nodes[index as usize]
                .children
                .iter()
                .map(|&c| below(bvh, c))
                .max()
                .unwrap_or(0)
        }
        if self.nodes.is_empty() {
            0
        } else {
            below(self, 0)
        }
    }

    #[cfg(test)]
    pub fn max_leaf_lanes(&self) -> usize {
        let lanes = |t: &Tri4| t.ids.iter().filter(|i| i[1] != NO_TRIANGLE).count();
        self.tris.iter().map(lanes).max().unwrap_or(0)
    }

    pub fn memory_bytes(&self) -> usize {
        self.nodes.memory_bytes() + self.tris.memory_bytes()
    }
}

/// A subtree's share of the node and leaf arrays, and the indices of their first elements.
struct Flat<'a> {
    nodes: &'a mut [Node8],
    leaves: &'a mut [Tri4],
    node_base: usize,
    leaf_base: usize,
}

/// Subtrees with more leaves than this are flattened on several threads (the gathers of the
/// triangles from the meshes miss the cache, and took 2 s of a 10M-triangle build on one).
const PARALLEL_FLATTEN: usize = 2048;

/// Writes inner node `node` and its subtree depth first into `out`, which holds exactly its
/// share: the node first, then each child's subtree (or leaf) in child order.
fn flatten(node: &BuildNode, out: Flat, refs: &[PrimRef], tris: &TriangleSource) {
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
    // Empty lanes get inverted boxes, which no ray enters.
    let (inf, ninf) = ([Vec4::splat(f32::INFINITY); 2], [Vec4::splat(f32::NEG_INFINITY); 2]);
    let mut n = Node8 {
        bounds: [inf, inf, inf, ninf, ninf, ninf],
        children: [EMPTY; WIDTH],
    };
    let mut subtrees: ArrayVec<(&BuildNode, Flat), WIDTH> = ArrayVec::new();
    for (lane, child) in children.iter().enumerate() {
        let b = child.bounds();
        let (half, l) = (lane / 4, lane % 4);
        for axis in 0..3 {
            n.bounds[axis][half][l] = b.min[axis];
            n.bounds[3 + axis][half][l] = b.max[axis];
        }
        let (child_nodes, child_leaves) = child.counts();
        let (my_nodes, rest) = std::mem::take(&mut nodes).split_at_mut(child_nodes);
        nodes = rest;
        let (my_leaves, rest) = std::mem::take(&mut leaves).split_at_mut(child_leaves);
        leaves = rest;
        n.children[lane] = match child {
            BuildNode::Leaf { start, count, .. } => {
                let mut packet: ArrayVec<[Vec3; 3], LEAF_SIZE> = ArrayVec::new();
                let mut ids = [[NO_TRIANGLE; 2]; 4];
                for (id, r) in ids.iter_mut().zip(&refs[*start..start + count]) {
                    let (k, prim) = r.triangle();
                    let (v, (geom, prim)) = tris.get(k, prim);
                    packet.push(v);
                    *id = [geom, prim];
                }
                my_leaves[0] = Tri4::new(&packet, ids);
                LEAF_BIT | leaf_at as u32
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
                node_at as u32
            }
        };
        node_at += child_nodes;
        leaf_at += child_leaves;
    }
    *me = n;
    if *subtree_leaves > PARALLEL_FLATTEN {
        subtrees
            .into_iter()
            .collect::<Vec<_>>()
            .into_par_iter()
            .for_each(|(child, out)| flatten(child, out, refs, tris));
    } else {
        for (child, out) in subtrees {
            flatten(child, out, refs, tris);
        }
    }
}

/// The per-ray constants of the box test: which of min/max is the near plane per axis.
struct BoxRay {
    near: [usize; 3],
    far: [usize; 3],
    inv: [Vec4; 3],
    /// `inv` widened by [`FAR_SLACK`], for the far planes: the slack then costs no
    /// multiplication in the test, where it would lengthen every node's dependency chain.
    inv_far: [Vec4; 3],
    org: [Vec4; 3],
}

/// Rounding slack of the slab test: `(b − o)·inv` is off by at most γ(3) relatively, so the far
/// distance is widened by 2γ(3) and a ray through a box's edge or corner is never culled
/// (Ize, "Robust BVH Ray Traversal", JCGT 2013; PBRT's `1 + 2γ(3)`).
pub(crate) const SLAB_SLACK: f32 = 1.0 + 2.0 * gamma(3);

/// The slack folded into the reciprocal direction: the far distance then takes two more
/// roundings (of the widened reciprocal and of the widening), so it is `1 + 2γ(5)`.
const FAR_SLACK: f32 = 1.0 + 2.0 * gamma(5);

/// γ(n) = nu/(1 − nu) with the unit roundoff u, the relative error bound of n roundings.
const fn gamma(n: u32) -> f32 {
    let nu = n as f32 * f32::EPSILON * 0.5;
    nu / (1.0 - nu)
}

impl BoxRay {
    fn new(ray: &Ray) -> Self {
        let inv = Aabb::inv_dir(ray.dir);
        let mut near = [0; 3];
        let mut far = [0; 3];
        for a in 0..3 {
            // Negative (or -0.0) directions enter through the max plane.
            let neg = inv[a].is_sign_negative();
            near[a] = if neg { 3 + a } else { a };
            far[a] = if neg { a } else { 3 + a };
        }
        let o = ray.origin;
        // Kept finite: an infinite reciprocal would make 0·∞ = NaN on a box face.
        let wide = (inv * FAR_SLACK).clamp(Vec3::splat(-f32::MAX), Vec3::splat(f32::MAX));
        BoxRay {
            near,
            far,
            inv: [Vec4::splat(inv.x), Vec4::splat(inv.y), Vec4::splat(inv.z)],
            inv_far: [Vec4::splat(wide.x), Vec4::splat(wide.y), Vec4::splat(wide.z)],
            org: [Vec4::splat(o.x), Vec4::splat(o.y), Vec4::splat(o.z)],
        }
    }

    /// Entry distances of the eight children and the mask of those the ray enters in
    /// `[t_min, t_max]` (`t_max_far` is `t_max` widened by [`SLAB_SLACK`]). `(b − o)·inv`
    /// rather than `b·inv − o·inv`: the latter cancels and breaks the error bound.
    #[inline(always)]
    fn test(&self, n: &Node8, t_min: f32, t_max_far: f32) -> ([f32; WIDTH], u32) {
        let b = &n.bounds;
        let half = |h: usize| {
            let tn = |a: usize| (b[self.near[a]][h] - self.org[a]) * self.inv[a];
            let tf = |a: usize| (b[self.far[a]][h] - self.org[a]) * self.inv_far[a];
            let near = tn(0).max(tn(1)).max(tn(2).max(Vec4::splat(t_min)));
            let far = tf(0).min(tf(1)).min(tf(2).min(Vec4::splat(t_max_far)));
            (near, near.cmple(far).bitmask())
        };
        let (n0, m0) = half(0);
        let (n1, m1) = half(1);
        let mut dist = [0.0; WIDTH];
        n0.write_to_slice(&mut dist[..4]);
        n1.write_to_slice(&mut dist[4..]);
        (dist, m0 | m1 << 4)
    }
}

/// The closest triangle hit.
pub(crate) struct TriHit {
    pub t: f32,
    pub u: f32,
    pub v: f32,
    pub geom_id: u32,
    pub prim_id: u32,
    /// Unit geometric normal, Embree's winding convention.
    pub ng: Vec3,
}

impl Bvh8 {
    pub fn closest(&self, ray: &Ray, t_min: f32, mut t_max: f32) -> Option<TriHit> {
        if self.nodes.is_empty() {
            return None;
        }
        let br = BoxRay::new(ray);
        // The triangle test's set-up (a division among it) waits for the first leaf: many
        // rays reach none.
        let mut sheared: Option<ShearedRay> = None;
        // The arrays as plain slices once, not through `PageBuffer`'s deref at every step.
        let (nodes, leaves): (&[Node8], &[Tri4]) = (&self.nodes, &self.tris);
        let mut best: Option<(usize, usize, f32, f32)> = None; // (Tri4, lane, u, v)
                                                               // Uninitialised storage: zeroing a 2 KiB array per ray is a measurable cost.
        let mut stack: ArrayVec<(u32, f32), STACK_SIZE> = ArrayVec::new();
        stack.push((0, t_min));
        while let Some((mut index, entry)) = stack.pop() {
            if entry > t_max {
                continue; // entered beyond the closest hit found since it was pushed
            }
            loop {
                if index & LEAF_BIT != 0 {
                    let leaf = (index & !LEAF_BIT) as usize;
                    let sr = sheared.get_or_insert_with(|| ShearedRay::new(RayShear::new(ray)));
                    let (hit, t, u, v) = intersect4(sr, &leaves[leaf], t_min, t_max);
                    let mut mask = hit.bitmask();
                    while mask != 0 {
                        let lane = mask.trailing_zeros() as usize;
                        mask &= mask - 1;
                        if t[lane] < t_max {
                            t_max = t[lane];
                            best = Some((leaf, lane, u[lane], v[lane]));
                        }
                    }
                    break;
                }
                let node = &nodes[index as usize];
                let (dist, mut mask) = br.test(node, t_min, t_max * SLAB_SLACK);
                if mask == 0 {
                    break;
                }
                // Visit the nearest hit child now; push the others far-to-near.
                let first = mask.trailing_zeros() as usize;
                mask &= mask - 1;
                if mask == 0 {
                    index = node.children[first];
                    continue;
                }
                let second = mask.trailing_zeros() as usize;
                if mask & (mask - 1) == 0 {
                    // Two children, the commonest case after one: no sorting.
                    let (a, b) = (
                        (node.children[first], dist[first]),
                        (node.children[second], dist[second]),
                    );
                    // Which is nearer is a coin toss to the branch predictor: select instead.
                    let swap = b.1 < a.1;
                    stack.push(std::hint::select_unpredictable(swap, a, b));
                    index = std::hint::select_unpredictable(swap, b.0, a.0);
                    continue;
                }
                let base = stack.len();
                stack.push((node.children[first], dist[first]));
                while mask != 0 {
                    let lane = mask.trailing_zeros() as usize;
                    mask &= mask - 1;
                    stack.push((node.children[lane], dist[lane]));
                    // Insertion into the new entries, kept farthest first.
                    let new = &mut stack[base..];
                    let mut j = new.len() - 1;
                    while j > 0 && new[j - 1].1 < new[j].1 {
                        new.swap(j - 1, j);
                        j -= 1;
                    }
                }
                match stack.pop() {
                    Some((nearest, _)) => index = nearest,
                    None => break,
                }
            }
        }
        best.map(|(leaf, lane, u, v)| {
            let [a, b, c] = self.tris[leaf].vertices(lane);
            let [geom_id, prim_id] = self.tris[leaf].ids[lane];
            TriHit {
                t: t_max,
                u,
                v,
                geom_id,
                prim_id,
                ng: (b - a).cross(c - a),
            }
        })
    }

    pub fn any(&self, ray: &Ray, t_min: f32, t_max: f32) -> bool {
        if self.nodes.is_empty() {
            return false;
        }
        let br = BoxRay::new(ray);
        // The triangle test's set-up (a division among it) waits for the first leaf: many
        // rays reach none.
        let mut sheared: Option<ShearedRay> = None;
        let (nodes, leaves): (&[Node8], &[Tri4]) = (&self.nodes, &self.tris);
        let t_max_far = t_max * SLAB_SLACK;
        let mut stack: ArrayVec<u32, STACK_SIZE> = ArrayVec::new();
        stack.push(0);
        while let Some(index) = stack.pop() {
            if index & LEAF_BIT != 0 {
                let tri = &leaves[(index & !LEAF_BIT) as usize];
                let sr = sheared.get_or_insert_with(|| ShearedRay::new(RayShear::new(ray)));
                if intersect4(sr, tri, t_min, t_max).0.any() {
                    return true;
                }
                continue;
            }
            let node = &nodes[index as usize];
            let (_, mut mask) = br.test(node, t_min, t_max_far);
            while mask != 0 {
                let lane = mask.trailing_zeros() as usize;
                mask &= mask - 1;
                stack.push(node.children[lane]);
            }
        }
        false
    }
}
