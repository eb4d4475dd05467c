//! The interior node: eight children's boxes in SIMD lanes, and the ray-box test on all eight.

use crate::geometry::{gamma, Aabb, Ray, SLAB_SLACK};
use glam::{Vec3, Vec4};

/// Children per node.
pub(crate) const WIDTH: usize = 8;
/// Child slot flag: the index is a leaf's, not a node's.
pub(crate) const LEAF_BIT: u32 = 1 << 31;
/// An unused child slot.
pub(crate) const EMPTY: u32 = u32::MAX;

/// Eight children's boxes, one per lane, and their indices (a node, `LEAF_BIT | leaf`, or `EMPTY`).
#[derive(Clone, Copy, Debug, bytemuck::Pod, bytemuck::Zeroable)]
#[repr(C, align(32))]
pub(crate) struct Node8 {
    /// `bounds[plane][half]`, planes `[min_x, min_y, min_z, max_x, max_y, max_z]`, the halves
    /// holding lanes 0–3 and 4–7.
    pub bounds: [[Vec4; 2]; 6],
    pub children: [u32; WIDTH],
}

impl Node8 {
    /// A node without children: empty lanes get inverted boxes, which no ray enters.
    pub fn empty() -> Node8 {
        let (inf, ninf) = ([Vec4::splat(f32::INFINITY); 2], [Vec4::splat(f32::NEG_INFINITY); 2]);
        Node8 {
            bounds: [inf, inf, inf, ninf, ninf, ninf],
            children: [EMPTY; WIDTH],
        }
    }

    pub fn set_child(&mut self, lane: usize, bounds: Aabb, index: u32) {
        let (half, l) = (lane / 4, lane % 4);
        for axis in 0..3 {
            self.bounds[axis][half][l] = bounds.min[axis];
            self.bounds[3 + axis][half][l] = bounds.max[axis];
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
        let (half, l) = (lane / 4, lane % 4);
        let b = |plane: usize| self.bounds[plane][half][l];
        Aabb::new(Vec3::new(b(0), b(1), b(2)), Vec3::new(b(3), b(4), b(5)))
    }
}

/// The per-ray constants of the box test: which of min/max is the near plane per axis.
pub(crate) struct BoxRay {
    near: [usize; 3],
    far: [usize; 3],
    inv: [Vec4; 3],
    /// `inv` widened by [`FAR_SLACK`], for the far planes: the slack then costs no
    /// multiplication in the test, where it would lengthen every node's dependency chain.
    inv_far: [Vec4; 3],
    org: [Vec4; 3],
}

/// [`SLAB_SLACK`] folded into the reciprocal direction: the far distance then takes two more
/// roundings (of the widened reciprocal and of the widening), so it is `1 + 2γ(5)`.
pub(crate) const FAR_SLACK: f32 = 1.0 + 2.0 * gamma(5);

impl BoxRay {
    #[inline]
    pub fn new(ray: &Ray) -> Self {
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

    /// The far limit to pass to [`BoxRay::test`] for a query up to `t_max`.
    #[inline(always)]
    pub fn far_limit(t_max: f32) -> f32 {
        t_max * SLAB_SLACK
    }

    /// Entry distances of the eight children and the mask of those the ray enters in
    /// `[t_min, t_max_far]` (`t_max_far` from [`BoxRay::far_limit`]). `(b − o)·inv` rather
    /// than `b·inv − o·inv`: the latter cancels and breaks the error bound.
    #[inline(always)]
    pub fn test(&self, n: &Node8, t_min: f32, t_max_far: f32) -> ([f32; WIDTH], u32) {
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
