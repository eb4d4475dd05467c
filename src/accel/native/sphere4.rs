//! Spheres as the tree's primitives, up to four to a leaf, each tested with
//! [`Sphere::intersect`], the function Embree's user-geometry callbacks call too.

use super::layout::LEAF_SIZE;
use super::leaf::{LaneHits, Leaf, Primitives, NO_PRIMITIVE};
use super::packet::{Packet, RayHits, PACKET};
use super::prim_ref::PrimRef;
use super::simd::Compilation;
use crate::geometry::{Hit, Ray, Sphere};
use glam::Vec4;

/// Up to four spheres: `xyz` the centre, `w` the radius (NaN in an empty lane).
#[derive(Clone, Copy, Debug, bytemuck::Pod, bytemuck::Zeroable)]
#[repr(C, align(16))]
pub(crate) struct Sphere4 {
    spheres: [Vec4; LEAF_SIZE],
    /// Each lane's `[geom_id, prim_id]`.
    ids: [[u32; 2]; LEAF_SIZE],
}

impl Sphere4 {
    fn sphere(&self, lane: usize) -> Sphere {
        let s = self.spheres[lane];
        Sphere::new(s.truncate(), s.w)
    }
}

impl Leaf for Sphere4 {
    type RayData = ();

    fn prepare(_ray: &Ray) {}

    type PacketData = std::convert::Infallible;

    fn prepare_packet<C: Compilation>(_: &Packet<C>) -> Option<Self::PacketData> {
        None
    }

    fn intersect_rays<C: Compilation>(
        &self,
        data: &Self::PacketData,
        _: &Packet<C>,
        _: usize,
        _: u32,
        _: f32,
        _: &[f32; PACKET],
    ) -> Option<RayHits> {
        match *data {}
    }

    // Inlined always, as the triangle leaf's test is: otherwise it stays one out-of-line copy
    // compiled for the baseline, called from every compilation's traversal (`simd.rs`).
    #[inline(always)]
    fn intersect(&self, _: &(), ray: &Ray, t_min: f32, t_max: f32) -> LaneHits {
        let mut hits = LaneHits::NONE;
        for lane in 0..LEAF_SIZE {
            if self.ids[lane] == NO_PRIMITIVE {
                break; // lanes are filled from the first
            }
            if let Some(t) = self.sphere(lane).intersect(ray, t_min, t_max) {
                hits.mask |= 1 << lane;
                hits.t[lane] = t;
            }
        }
        hits
    }

    fn hit(&self, lane: usize, ray: &Ray, t: f32, _u: f32, _v: f32) -> Hit {
        let [geom_id, prim_id] = self.ids[lane];
        Hit {
            t,
            geom_id,
            prim_id,
            u: 0.0,
            v: 0.0,
            ng: self.sphere(lane).normal_at(ray.at(t)),
        }
    }

    #[inline]
    fn ids(&self, lane: usize) -> [u32; 2] {
        self.ids[lane]
    }

    #[cfg(test)]
    fn occupied(&self) -> usize {
        self.ids.iter().filter(|&&id| id != NO_PRIMITIVE).count()
    }
}

/// The scene's spheres, each with its geometry id.
pub(crate) struct SphereSource(pub Vec<(u32, Sphere)>);

impl Primitives for SphereSource {
    type Leaf = Sphere4;

    fn len(&self) -> usize {
        self.0.len()
    }

    fn prim_refs(&self) -> Vec<PrimRef> {
        let bounds = |(k, (_, s)): (usize, &(u32, Sphere))| {
            let b = s.bounds();
            PrimRef::new(b.min, b.max, 0, k)
        };
        self.0.iter().enumerate().map(bounds).collect()
    }

    fn leaf(&self, refs: &[PrimRef]) -> Sphere4 {
        let mut leaf = Sphere4 {
            spheres: [Vec4::splat(f32::NAN); LEAF_SIZE],
            ids: [NO_PRIMITIVE; LEAF_SIZE],
        };
        for (lane, r) in refs.iter().enumerate() {
            let (geom, s) = self.0[r.id().1 as usize];
            leaf.spheres[lane] = s.center.extend(s.radius);
            leaf.ids[lane] = [geom, 0];
        }
        leaf
    }
}
