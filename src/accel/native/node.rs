//! The interior node: eight children's boxes in SIMD lanes, and the ray-box test on all eight.

use super::layout::{MAX_LEAF_BLOCKS, WIDTH};
use super::simd::Compilation;
use crate::geometry::{gamma, Aabb, Ray, SLAB_SLACK};
use glam::{Vec3, Vec3A};
use std::marker::PhantomData;

/// Child slot flag: the index is a leaf's, not a node's.
pub(crate) const LEAF_BIT: u32 = 1 << 31;
/// An unused child slot.
pub(crate) const EMPTY: u32 = u32::MAX;
/// A leaf child's index holds its first block and, from this bit up to [`LEAF_BIT`], its
/// blocks less one: the traversal knows how many to test without reading them first (Embree
/// encodes them so too).
const BLOCKS_SHIFT: u32 = 31 - (usize::BITS - (MAX_LEAF_BLOCKS - 1).leading_zeros());
/// The most blocks one tree holds: the indices a leaf child can carry.
pub(crate) const MAX_BLOCKS: usize = 1 << BLOCKS_SHIFT;

/// An interior node's child reference counts eight-byte units of the node array, `NODE_UNITS` a
/// node, so that the node's address is the array's plus eight times the reference, one
/// addressing mode, where an index put a shift and an addition on every step's chain of
/// dependent loads, from a child's reference to its planes (see docs/ARCHITECTURE.md, "Layout").
pub(crate) const NODE_UNITS: usize = size_of::<Node8>() / size_of::<Unit>();
/// The node array's unit of [`NODE_UNITS`].
pub(crate) type Unit = [f32; 2];
/// The most interior nodes one tree holds: the references a child can carry below [`LEAF_BIT`].
pub(crate) const MAX_NODES: usize = LEAF_BIT as usize / NODE_UNITS;

/// The child reference of the node at `index` (below [`MAX_NODES`]) in the node array.
pub(crate) fn node_ref(index: usize) -> u32 {
    debug_assert!(index < MAX_NODES);
    (index * NODE_UNITS) as u32
}

/// The index in the node array of the node a child reference names.
#[inline(always)]
pub(crate) fn node_index(reference: u32) -> usize {
    reference as usize / NODE_UNITS
}

/// The node array as the traversal reads it: units, addressed by child reference.
#[derive(Clone, Copy)]
pub(crate) struct NodeUnits<'a> {
    units: &'a [Unit],
    /// The last reference a node can start at.
    last: usize,
}

impl<'a> NodeUnits<'a> {
    /// `None` for an empty array.
    #[inline(always)]
    pub fn new(nodes: &'a [Node8]) -> Option<Self> {
        let units: &[Unit] = bytemuck::cast_slice(nodes);
        let last = units.len().checked_sub(NODE_UNITS)?;
        Some(NodeUnits { units, last })
    }

    /// The node a child reference names, as its floats (see [`rows`]). One comparison
    /// with the last reference, from which the compiler knows the whole node in bounds, where
    /// slicing alone took an addition too.
    #[inline(always)]
    pub fn floats(self, reference: usize) -> &'a [f32; 8 * WIDTH] {
        assert!(reference <= self.last, "a child reference beyond the node array");
        let node: &[Unit; NODE_UNITS] = self.units[reference..reference + NODE_UNITS].try_into().unwrap();
        bytemuck::cast_ref(node)
    }

    /// Where the node a child reference names starts (for a prefetch, which never faults).
    #[inline(always)]
    pub fn address(self, reference: u32) -> *const Node8 {
        self.units.as_ptr().wrapping_add(reference as usize).cast()
    }
}

/// Lane `lane`'s child reference in a node's floats.
#[inline(always)]
pub(crate) fn child_in(floats: &[f32; 8 * WIDTH], lane: usize) -> u32 {
    floats[3 * WIDTH + lane].to_bits()
}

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

/// Eight children's boxes, one per lane, and their references (a node's, see [`NODE_UNITS`]; a
/// [`leaf_child`]; or `EMPTY`).
/// The references sit between the lower and the upper planes, so the line holding them also holds
/// planes, which the box test loads at once. (After the planes, they had a line to themselves in
/// every other node, whose load waited for the box test's result; the city traced 1-2% faster
/// this way.) Padded to 256 bytes and aligned to a cache line: a node spans four lines either
/// way (224 bytes aligned to 32 did too), and its address is then a shift of its index, where
/// 224 put a multiplication on every step's chain of dependent loads (see docs/ARCHITECTURE.md,
/// "Layout").
#[derive(Clone, Copy, Debug, bytemuck::Pod, bytemuck::Zeroable)]
#[repr(C, align(64))]
pub(crate) struct Node8 {
    /// `lower[axis][lane]`: the children's minimum planes.
    lower: [[f32; WIDTH]; 3],
    pub children: [u32; WIDTH],
    /// `upper[axis][lane]`: the children's maximum planes.
    upper: [[f32; WIDTH]; 3],
    /// Unused (zero): the padding to 256 bytes.
    padding: [u32; WIDTH],
}

const _: () = assert!(size_of::<Node8>() == 256 && align_of::<Node8>() == 64);

impl Node8 {
    /// A node without children: empty lanes get a box at infinity, which no ray enters.
    pub fn empty() -> Node8 {
        Node8 {
            lower: [[f32::INFINITY; WIDTH]; 3],
            children: [EMPTY; WIDTH],
            upper: [[f32::INFINITY; WIDTH]; 3],
            padding: [0; WIDTH],
        }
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
        child_box_in(bytemuck::cast_ref(self), lane)
    }
}

/// A node's floats (as [`NodeUnits::floats`] gives them) as eight rows of eight lanes: the three
/// lower planes, the children's references, the three upper planes and the padding. The box
/// tests index them by [`near_far_rows`].
#[inline(always)]
pub(crate) fn rows(floats: &[f32; 8 * WIDTH]) -> &[[f32; WIDTH]; 8] {
    bytemuck::cast_ref(floats)
}

/// [`Node8::child_box`] of a node's floats.
#[inline(always)]
pub(crate) fn child_box_in(floats: &[f32; 8 * WIDTH], lane: usize) -> Aabb {
    let rows = rows(floats);
    Aabb::new(
        Vec3::new(rows[0][lane], rows[1][lane], rows[2][lane]),
        Vec3::new(rows[4][lane], rows[5][lane], rows[6][lane]),
    )
}

/// The per-ray constants of the box tests: the origin, the negated reciprocal direction and
/// the same widened for the far planes, splatted over the eight lanes, and where in a node
/// each axis's near and far planes are. The tests are written lane by lane over arrays so
/// that the compiler vectorises them for the target it compiles for: two SSE halves by
/// default, one AVX2 register in the clones `simd.rs` dispatches to.
pub(crate) struct BoxRay<C> {
    org: [[f32; WIDTH]; 3],
    /// `−inv`: `(o − b)·(−inv)` is `(b − o)·inv` bit for bit (negation is exact and rounding
    /// symmetric), and its subtraction takes the plane straight from memory.
    neg_inv: [[f32; WIDTH]; 3],
    /// `−inv·FAR_SLACK`: the far distances come out widened, with no multiplication on the
    /// way from a node's planes to its mask.
    neg_inv_far: [[f32; WIDTH]; 3],
    /// Per axis, the offset in a node's floats (see [`rows`]) of the plane
    /// the ray enters by, and of the one it leaves by.
    near: [usize; 3],
    far: [usize; 3],
    /// Which compilation of the queries uses it (`simd.rs`).
    compiled: PhantomData<C>,
}

/// The [`rows`] holding axis `a`'s near and far planes for a ray whose
/// direction along it is negative (`-0.0` included) or not: the lower plane is row `a`, the
/// upper row `4 + a`.
#[inline(always)]
pub(crate) fn near_far_rows(a: usize, negative: bool) -> (usize, usize) {
    // Arithmetic rather than a select: it runs in every ray's set-up.
    let n = negative as usize;
    (a + 4 * n, a + 4 * (1 - n))
}

/// The far limit to pass to [`BoxRay::test`] for a query up to `t_max`: finite even for an
/// unbounded query, so that an empty child's box at infinity, whose entry distance is +∞, is
/// never entered (nor is a box the ray reaches only at +∞, that is never).
#[inline(always)]
pub(crate) fn far_limit(t_max: f32) -> f32 {
    min(t_max * SLAB_SLACK, f32::MAX)
}

/// [`SLAB_SLACK`] for the far distance as the box tests compute it: two more roundings than
/// the subtraction, the reciprocal and the product, so it is `1 + 2γ(5)`. [`BoxRay::test`]
/// widens the reciprocal (its product, and the factor's own rounding), [`BoxRay::enters`] the
/// minimum over the axes (a positive factor keeps the minimum the minimum).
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
        let lanes = |v: Vec3A| [[v.x; WIDTH], [v.y; WIDTH], [v.z; WIDTH]];
        // In SIMD lanes (`Vec3A`), where `Vec3`'s scalar lanes took a comparison and an
        // extraction per axis for the offsets and three per axis for the widening below.
        let neg_inv = -Vec3A::from(Aabb::inv_dir(ray.dir));
        // The planes' offsets in a node's floats. (The reciprocal's sign is the direction's,
        // -0.0 included, so `−inv` is positive where the direction is negative.)
        let positive = !neg_inv.is_negative_bitmask();
        let (mut near, mut far) = ([0; 3], [0; 3]);
        for a in 0..3 {
            let (n, f) = near_far_rows(a, positive >> a & 1 != 0);
            (near[a], far[a]) = (n * WIDTH, f * WIDTH);
        }
        BoxRay {
            org: lanes(ray.origin.into()),
            neg_inv: lanes(neg_inv),
            // Kept finite as the reciprocal is: a ray in the plane of a box's far face, with
            // that axis's direction zero, then leaves the box at 0 (as `enters` has it, and as
            // Embree culls it), where ∞·0 would make the axis's far distance NaN, ignored.
            neg_inv_far: lanes((neg_inv * FAR_SLACK).clamp(Vec3A::splat(-f32::MAX), Vec3A::splat(f32::MAX))),
            near,
            far,
            compiled: PhantomData,
        }
    }

    /// Entry distances of the eight children and the mask of those the ray enters in
    /// `[t_min, t_max_far]` (`t_max_far` from [`far_limit`]). `(b − o)·inv` rather
    /// than `b·inv − o·inv`: the latter cancels and breaks the error bound.
    ///
    /// Each axis's near and far planes are the ray's own choice, as in Embree's traversal: no
    /// minimum and maximum per axis to sort a pair of distances, and the far planes' widening
    /// in their reciprocal, so that the path from a node's planes to its mask is a
    /// subtraction, a product and two comparisons deep. The entry distances are the lesser of
    /// each axis's pair's, bit for bit (rounding is monotone). Against [`BoxRay::enters`]'s
    /// arithmetic, two executables alternating: the spheres' incoherent rays 0.93-0.99x the
    /// time, the city's rays mostly faster (0.97-1.05x); the small scenes' primary rays, whose
    /// set-up weighs more, 1.02-1.07x (and still 0.7-0.8x Embree's).
    #[inline(always)]
    pub fn test(&self, flat: &[f32; 8 * WIDTH], t_min: f32, t_max_far: f32) -> ([f32; WIDTH], u32) {
        // (No `array::map`, which may be compiled out of line, for the baseline: see `simd.rs`.)
        // Offsets into the floats rather than rows: the load's address is the node's plus four
        // times the offset, one addressing mode, where a row's index took a shift per plane.
        // `min`: no bounds check per node.
        let plane = |first: usize| -> &[f32; WIDTH] { flat[first.min(6 * WIDTH)..][..WIDTH].try_into().unwrap() };
        let pn = [plane(self.near[0]), plane(self.near[1]), plane(self.near[2])];
        let pf = [plane(self.far[0]), plane(self.far[1]), plane(self.far[2])];
        let (o, ninv, ninv_far) = (&self.org, &self.neg_inv, &self.neg_inv_far);
        let mut dist = [0.0; WIDTH];
        let mut exit = [0.0; WIDTH];
        for i in 0..WIDTH {
            let t_near = |a: usize| (o[a][i] - pn[a][i]) * ninv[a][i];
            let t_far = |a: usize| (o[a][i] - pf[a][i]) * ninv_far[a][i];
            dist[i] = max(max(t_near(0), t_near(1)), max(t_near(2), t_min));
            exit[i] = min(min(t_far(0), t_far(1)), min(t_far(2), t_max_far));
        }
        (dist, C::enters(&dist, &exit))
    }

    /// The mask of [`BoxRay::test`] (up to the far distances' last roundings), for any-hit
    /// rays: both planes of each axis, the lesser distance the near one, the greater the far
    /// one, so that no plane's address waits on an offset chosen per ray. (With `test`'s
    /// arithmetic the city's shadow rays were 1.04-1.08x the time, two executables
    /// alternating; the 1M sphere's 0.97x.)
    #[inline(always)]
    pub fn enters(&self, flat: &[f32; 8 * WIDTH], t_min: f32, t_max_far: f32) -> u32 {
        let rows = rows(flat);
        let (o, ninv) = (&self.org, &self.neg_inv);
        let mut dist = [0.0; WIDTH];
        let mut exit = [0.0; WIDTH];
        for i in 0..WIDTH {
            let t = |r: usize, a: usize| (o[a][i] - rows[r][i]) * ninv[a][i];
            let (x0, x1) = (t(0, 0), t(4, 0));
            let (y0, y1) = (t(1, 1), t(5, 1));
            let (z0, z1) = (t(2, 2), t(6, 2));
            dist[i] = max(max(min(x0, x1), min(y0, y1)), max(min(z0, z1), t_min));
            exit[i] = min(min(min(max(x0, x1), max(y0, y1)), max(z0, z1)) * FAR_SLACK, t_max_far);
        }
        C::enters(&dist, &exit)
    }
}

#[cfg(test)]
mod tests {
    use super::super::simd::Baseline;
    use super::super::tests::bumpy_sphere;
    use super::super::tests::SplitMix64;
    use super::super::triangles::TriangleSource;
    use super::super::WideBvh;
    use super::*;

    /// Every interior child's reference names its node: read as units, the node's floats are
    /// those of the node array's element it stands for, and the references reach every node
    /// once. The largest index a reference carries stays clear of the leaf bit.
    #[test]
    fn child_references_name_their_nodes() {
        let mesh = bumpy_sphere(40);
        let bvh = WideBvh::build(&TriangleSource::new(vec![(0, &mesh)])).unwrap();
        let nodes: &[Node8] = &bvh.nodes;
        assert!(nodes.len() > 100);
        let units = NodeUnits::new(nodes).unwrap();
        let mut seen = vec![false; nodes.len()];
        let mut pending = vec![0];
        while let Some(reference) = pending.pop() {
            let index = node_index(reference);
            assert_eq!(node_ref(index), reference);
            assert!(!std::mem::replace(&mut seen[index], true), "node {index} reached twice");
            let floats = units.floats(reference as usize);
            // As bits: an empty slot's reference is a NaN among the floats.
            let bits = |f: &[f32; 8 * WIDTH]| f.map(f32::to_bits);
            assert_eq!(bits(floats), bits(bytemuck::cast_ref(&nodes[index])));
            for lane in 0..WIDTH {
                let child = child_in(floats, lane);
                assert_eq!(child, nodes[index].children[lane]);
                if child != EMPTY && child & LEAF_BIT == 0 {
                    pending.push(child);
                }
            }
        }
        assert!(seen.iter().all(|&s| s), "a node no reference reaches");
        assert!(node_ref(MAX_NODES - 1) < LEAF_BIT);
        assert_eq!(node_index(node_ref(MAX_NODES - 1)), MAX_NODES - 1);
    }

    /// The slab test of one box in f64, with a zero direction component handled exactly: whether
    /// the ray's points with `t` in `[t_min, t_max]` meet the box, by how much it misses, and
    /// where it enters.
    fn reference_slab(b: &Aabb, ray: &Ray, t_min: f64, t_max: f64) -> (bool, f64, f64) {
        let (mut near, mut far) = (t_min, t_max);
        for a in 0..3 {
            let (o, d) = (ray.origin[a] as f64, ray.dir[a] as f64);
            let (lo, hi) = (b.min[a] as f64, b.max[a] as f64);
            if d == 0.0 {
                if o < lo || o > hi {
                    return (false, f64::INFINITY, f64::INFINITY);
                }
                continue;
            }
            let (t0, t1) = ((lo - o) / d, (hi - o) / d);
            near = near.max(t0.min(t1));
            far = far.min(t0.max(t1));
        }
        (near <= far, near - far, near)
    }

    #[test]
    fn the_box_test_enters_every_box_a_ray_meets_and_never_an_empty_slot() {
        let mut rng = SplitMix64(17);
        let mut checked = (0, 0);
        for round in 0..20_000 {
            // Seven boxes (one slot left empty), some of them flat, some touching the origin's planes.
            let mut node = Node8::empty();
            let origin = rng.vec3(4.0);
            let mut boxes = Vec::new();
            for lane in 0..WIDTH - 1 {
                let c = if lane % 3 == 0 {
                    origin + rng.vec3(0.5)
                } else {
                    rng.vec3(4.0)
                };
                let mut e = rng.vec3(2.0).abs();
                if lane == 2 {
                    e.y = 0.0;
                }
                let mut b = Aabb::new(c - e, c + e);
                if lane == 4 {
                    (b.min.x, b.max.x) = (origin.x, origin.x + e.x); // the ray starts on a face
                }
                if lane == 6 {
                    (b.min.x, b.max.x) = (origin.x - e.x, origin.x); // and on a far face
                }
                node.set_child(lane, b, lane as u32);
                boxes.push(b);
            }
            // Directions with zero components (of both signs), at a corner or along an edge of a
            // box (where only the far distance's slack keeps it entered), and general ones.
            let mut dir = rng.vec3(2.0);
            let corner = |b: &Aabb, k: u32| {
                Vec3::new(
                    if k & 1 != 0 { b.max.x } else { b.min.x },
                    if k & 2 != 0 { b.max.y } else { b.min.y },
                    if k & 4 != 0 { b.max.z } else { b.min.z },
                )
            };
            match round % 5 {
                0 => dir.x = 0.0,
                1 => (dir.y, dir.z) = (-0.0, 0.0),
                2 => dir = corner(&boxes[1], round as u32 / 5 % 8) - origin,
                3 => dir = corner(&boxes[5], round as u32 / 5 % 8).lerp(corner(&boxes[5], 7), 0.5) - origin,
                _ => {}
            }
            if dir == Vec3::ZERO {
                continue;
            }
            let ray = Ray::new(origin, dir);
            let t_max = if round % 2 == 0 {
                f32::INFINITY
            } else {
                1.0 + 4.0 * rng.f32()
            };
            let br = BoxRay::<Baseline>::new(&ray);
            let (dist, mask) = br.test(bytemuck::cast_ref(&node), 0.0, far_limit(t_max));
            let any_mask = br.enters(bytemuck::cast_ref(&node), 0.0, far_limit(t_max));
            assert_eq!(mask >> (WIDTH - 1), 0, "the empty slot was entered: {ray:?}");
            assert_eq!(any_mask >> (WIDTH - 1), 0, "the empty slot was entered: {ray:?}");
            // Along the planes of lanes 4's and 6's faces (`dir.x` is +0.0), both tests decide
            // alike: the ray leaves the box whose upper face holds it at 0, as Embree decides
            // (a zero times a widened reciprocal that overflowed would be a NaN, which the far
            // distance ignores: the box entered all along the ray).
            let in_far_face = dir.x == 0.0;
            if in_far_face {
                assert_eq!(mask, any_mask, "{ray:?}");
            }
            let inv = Aabb::inv_dir(ray.dir);
            for (lane, b) in boxes.iter().enumerate() {
                let (mut meets, miss, entry) = reference_slab(b, &ray, 0.0, t_max as f64);
                meets &= !(in_far_face && lane == 6);
                for (entered, test) in [(mask >> lane & 1 != 0, "test"), (any_mask >> lane & 1 != 0, "enters")] {
                    if meets {
                        assert!(entered, "{test} culled a box it meets: {b:?} {ray:?} t_max {t_max}");
                    } else if miss > 1e-3 {
                        assert!(!entered, "{test} entered a box it misses by {miss}: {b:?} {ray:?}");
                    }
                }
                checked.0 += meets as usize;
                checked.1 += (!meets && miss > 1e-3) as usize;
                // The entry distance is the lesser of each axis's two, whichever the sign.
                let t = |p: f32, a: usize| (p - ray.origin[a]) * inv[a];
                let lesser = |a: usize| min(t(b.min[a], a), t(b.max[a], a));
                let want = max(max(lesser(0), lesser(1)), max(lesser(2), 0.0));
                assert_eq!(dist[lane].to_bits(), want.to_bits(), "{b:?} {ray:?}");
                if meets {
                    // The entry distance (which orders the visits) is the exact one, rounded.
                    let err = (dist[lane] as f64 - entry).abs();
                    assert!(err <= 1e-5 * entry.abs().max(1.0), "entry {} for {entry}", dist[lane]);
                }
            }
        }
        assert!(checked.0 > 10_000 && checked.1 > 10_000, "{checked:?}");
    }
}
