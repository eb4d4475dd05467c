//! The native backend: an 8-wide BVH, generic over its kind of leaf, built twice, once over the
//! scene's triangles (four to a leaf, tested in SIMD lanes, `tri4.rs`) and once over its spheres
//! (`sphere4.rs`). Planes are unbounded and few, so they are tested directly. Every primitive
//! test is the function Embree's user-geometry callbacks (or, for triangles, the scalar test of
//! `geometry::triangle`) compute, so the two backends answer alike. See docs/ARCHITECTURE.md.
//!
//! - `prim_ref.rs`: the boxes the builder sorts; `sah.rs`: where to split a node;
//!   `build.rs`: the top-down build, the layout, and the proof of the stack bound;
//! - `node.rs`: the node layout and its box test; `traverse.rs`: closest and any-hit queries;
//!   `packet.rs`: packets of coherent rays; `instances.rs`: the instances' two-level tree;
//! - `leaf.rs`: the traits a kind of primitive implements; `triangles.rs`, `tri4.rs`,
//!   `sphere4.rs`: the two kinds; `tri4_leaf.rs`: a triangle block as a leaf, and against a packet's rays;
//! - `simd.rs`: the instruction sets the queries are compiled for, chosen at run time.
//!
//! The arrays live in `crate::page_buffer`'s huge pages.

mod build;
mod instances;
mod layout;
mod leaf;
mod node;
mod packet;
#[cfg(test)]
mod packet_tests;
mod packet_traverse;
mod prim_ref;
mod sah;
mod simd;
mod sphere4;
#[cfg(test)]
mod tests;
mod traverse;
mod tri4;
mod tri4_leaf;
mod triangles;

use crate::accel::{Accel, Backend};
use crate::error::Result;
use crate::geometry::{Hit, Plane, Ray};
use crate::page_buffer::FrozenBuffer;
use crate::scene::{Scene, Shape};
pub use build::LEAN_FROM;
use instances::InstanceTree;
use leaf::Leaf;
use node::{BoxRay, Node8};
use packet::{Packet, PACKET};
use simd::Compilation;
pub use simd::Isa;
use sphere4::{Sphere4, SphereSource};
use tri4::Tri4;
use triangles::TriangleSource;

pub use layout::{LEAF_PRIMITIVES, MAX_PRIMITIVES};

/// A tree of [`Node8`] nodes over leaves of kind `L`, both arrays in depth-first order.
pub(crate) struct WideBvh<L: bytemuck::Pod> {
    nodes: FrozenBuffer<Node8>,
    leaves: FrozenBuffer<L>,
}

impl<L: bytemuck::Pod> WideBvh<L> {
    fn memory_bytes(&self) -> usize {
        self.nodes.memory_bytes() + self.leaves.memory_bytes()
    }
}

/// The native acceleration structure of a scene.
pub struct NativeAccel<'s> {
    /// Opaque triangles: hits need no test beyond the triangle's.
    triangles: WideBvh<Tri4>,
    /// Triangles of meshes whose material has an alpha mask: each hit is also put to
    /// [`Scene::is_solid`], as Embree's filter functions put it (so opaque meshes pay nothing).
    masked: WideBvh<Tri4>,
    spheres: WideBvh<Sphere4>,
    planes: Vec<(u32, Plane)>,
    /// Placements of shared meshes: a top level over them, a tree per prototype below.
    instances: InstanceTree<'s>,
    scene: &'s Scene,
    /// What the queries are compiled for (`simd.rs`).
    isa: Isa,
}

impl<'s> NativeAccel<'s> {
    /// Builds on the current rayon pool (`ThreadPool::install` limits its threads).
    pub fn build(scene: &'s Scene) -> Result<NativeAccel<'s>> {
        Self::build_with(scene, &crate::accel::BuildConfig::default())
    }

    /// As [`NativeAccel::build`], with the leaf size and instruction set of `config`.
    pub fn build_with(scene: &'s Scene, config: &crate::accel::BuildConfig) -> Result<NativeAccel<'s>> {
        config.check()?;
        let leaf = config.leaf_primitives;
        let mut meshes = Vec::new();
        let mut masked = Vec::new();
        let mut spheres = Vec::new();
        let mut planes = Vec::new();
        let mut instances = Vec::new();
        for (gid, o) in scene.objects.iter().enumerate() {
            let geom_id = gid as u32;
            match &o.shape {
                Shape::Mesh(m) if scene.is_masked(geom_id) => masked.push((geom_id, m)),
                Shape::Mesh(m) => meshes.push((geom_id, m)),
                Shape::Instance(i) => instances.push((geom_id, i)),
                Shape::Sphere(s) => spheres.push((geom_id, *s)),
                Shape::Plane(p) => planes.push((geom_id, *p)),
            }
        }
        let triangles = TriangleSource::new(meshes);
        let masked = TriangleSource::new(masked);
        let spheres = SphereSource(spheres);
        let ((triangles, masked), (spheres, instances)) = rayon::join(
            || {
                rayon::join(
                    || WideBvh::build_with(&triangles, leaf),
                    || WideBvh::build_with(&masked, leaf),
                )
            },
            || {
                rayon::join(
                    || WideBvh::build(&spheres),
                    || InstanceTree::build(scene, instances, leaf),
                )
            },
        );
        Ok(NativeAccel {
            triangles: triangles?,
            masked: masked?,
            spheres: spheres?,
            planes,
            instances: instances?,
            scene,
            isa: config.native_isa(),
        })
    }

    /// The same structure queried with another instruction set (one of [`Isa::available`]).
    pub fn with_isa(self, isa: Isa) -> Self {
        NativeAccel { isa, ..self }
    }

    /// The alpha test of a hit on a masked mesh.
    #[inline]
    fn solid(&self) -> impl Fn(&Tri4, usize, f32, f32, f32) -> bool + '_ {
        |leaf, lane, u, v, t| {
            let [geom_id, prim_id] = leaf.ids(lane);
            self.scene.is_solid(geom_id, prim_id, u, v, t)
        }
    }
}

impl NativeAccel<'_> {
    /// The closest plane hit of each of the packet's rays, narrowing its `t_max`: each ray meets
    /// the planes in the same order as [`NativeAccel::closest_plane`], with the same arithmetic.
    #[inline(always)]
    fn closest_planes_packet<C: Compilation>(
        &self,
        p: &Packet<C>,
        t_max: &mut [f32; PACKET],
        best: &mut [Option<Hit>; PACKET],
    ) {
        for (geom_id, plane) in &self.planes {
            let t = plane.intersect_lanes(&p.org, &p.dir, 0.0, t_max);
            for r in 0..p.len {
                if t[r] < t_max[r] {
                    t_max[r] = t[r];
                    best[r] = Some(plane_hit(*geom_id, plane, t[r]));
                }
            }
        }
    }

    /// The closest plane hit, narrowing `t_max`.
    #[inline]
    fn closest_plane(&self, ray: &Ray, t_min: f32, t_max: &mut f32, best: &mut Option<Hit>) {
        for (geom_id, p) in &self.planes {
            if let Some(t) = p.intersect(ray, t_min, *t_max) {
                *t_max = t;
                *best = Some(plane_hit(*geom_id, p, t));
            }
        }
    }
}

impl NativeAccel<'_> {
    /// [`Accel::intersect`], inlined into each of `simd.rs`'s compilations.
    #[inline(always)]
    fn closest_hit<C: Compilation>(&self, ray: &Ray, t_min: f32, t_max: f32) -> Option<Hit> {
        let mut best: Option<Hit> = None;
        let mut t_max = t_max;
        self.closest_plane(ray, t_min, &mut t_max, &mut best);
        if self.spheres.is_empty() && self.triangles.is_empty() && self.masked.is_empty() && self.instances.is_empty() {
            return best;
        }
        // One box-test set-up for every tree.
        let br = BoxRay::<C>::new(ray);
        if let Some(h) = self.spheres.closest(&br, ray, t_min, t_max) {
            t_max = h.t;
            best = Some(h);
        }
        if let Some(h) = self.triangles.closest(&br, ray, t_min, t_max) {
            t_max = h.t;
            best = Some(h);
        }
        if !self.masked.is_empty() {
            if let Some(h) = self.masked.closest_where(&br, ray, t_min, t_max, &self.solid()) {
                t_max = h.t;
                best = Some(h);
            }
        }
        if !self.instances.is_empty() {
            if let Some(h) = self.instances.closest(&br, ray, t_min, t_max) {
                best = Some(h);
            }
        }
        best
    }

    /// Packets of eight neighbouring rays (`packet.rs`) through the planes and every tree; a
    /// packet whose directions' signs differ goes ray by ray.
    #[inline(always)]
    fn closest_hits_coherent<C: Compilation>(&self, rays: &[Ray], out: &mut Vec<Option<Hit>>) {
        for chunk in rays.chunks(PACKET) {
            // Matched by reference: moved out of the `Option`, the packet was copied (50
            // instructions a packet, counted by Callgrind).
            let made = Packet::<C>::new(chunk);
            let Some(packet) = &made else {
                // A loop, not a closure: the closure would be compiled out of line, for the
                // baseline (see `simd.rs`).
                for ray in chunk {
                    out.push(self.closest_hit::<C>(ray, 0.0, f32::INFINITY));
                }
                continue;
            };
            let mut t_max = [f32::INFINITY; PACKET];
            let mut best: [Option<Hit>; PACKET] = [None; PACKET];
            // The planes in lanes (the forest's packets 0.94x the time, the showcase's 0.91x,
            // in one process).
            self.closest_planes_packet(packet, &mut t_max, &mut best);
            self.spheres
                .closest_packet(packet, 0.0, &mut t_max, &mut best, &|_, _, _, _, _| true);
            self.triangles
                .closest_packet(packet, 0.0, &mut t_max, &mut best, &|_, _, _, _, _| true);
            self.masked
                .closest_packet(packet, 0.0, &mut t_max, &mut best, &self.solid());
            if !self.instances.is_empty() {
                self.instances.closest_packet(packet, 0.0, &mut t_max, &mut best);
            }
            out.extend_from_slice(&best[..chunk.len()]);
        }
    }

    /// Packets of eight neighbouring shadow rays through the planes and every tree, each ray
    /// leaving the query at its first hit (`WideBvh::any_packet`); a packet whose directions'
    /// signs differ goes ray by ray.
    #[inline(always)]
    fn any_hits_coherent<C: Compilation>(&self, rays: &[Ray], t_max: &[f32], out: &mut Vec<bool>) {
        for (chunk, limits) in rays.chunks(PACKET).zip(t_max.chunks(PACKET)) {
            let made = Packet::<C>::new(chunk);
            let Some(packet) = &made else {
                for (ray, &t) in chunk.iter().zip(limits) {
                    out.push(self.any_hit::<C>(ray, 0.0, t));
                }
                continue;
            };
            let mut t = [f32::NEG_INFINITY; PACKET];
            t[..chunk.len()].copy_from_slice(limits);
            let mut blocked = 0u32;
            for (r, ray) in chunk.iter().enumerate() {
                if self.planes.iter().any(|(_, p)| p.intersect(ray, 0.0, t[r]).is_some()) {
                    (t[r], blocked) = (f32::NEG_INFINITY, blocked | 1 << r);
                }
            }
            self.triangles
                .any_packet(packet, 0.0, &mut t, &mut blocked, &|_, _, _, _, _| true);
            self.spheres
                .any_packet(packet, 0.0, &mut t, &mut blocked, &|_, _, _, _, _| true);
            self.masked.any_packet(packet, 0.0, &mut t, &mut blocked, &self.solid());
            self.instances.any_packet(packet, 0.0, &mut t, &mut blocked);
            out.extend((0..chunk.len()).map(|r| blocked >> r & 1 != 0));
        }
    }

    /// [`Accel::occluded`], inlined into each of `simd.rs`'s compilations.
    #[inline(always)]
    fn any_hit<C: Compilation>(&self, ray: &Ray, t_min: f32, t_max: f32) -> bool {
        if self
            .planes
            .iter()
            .any(|(_, p)| p.intersect(ray, t_min, t_max).is_some())
        {
            return true;
        }
        if self.spheres.is_empty() && self.triangles.is_empty() && self.masked.is_empty() && self.instances.is_empty() {
            return false;
        }
        let br = BoxRay::<C>::new(ray);
        self.spheres.any(&br, ray, t_min, t_max)
            || self.triangles.any(&br, ray, t_min, t_max)
            || (!self.masked.is_empty() && self.masked.any_where(&br, ray, t_min, t_max, &self.solid()))
            || (!self.instances.is_empty() && self.instances.any(&br, ray, t_min, t_max))
    }
}

impl Accel for NativeAccel<'_> {
    fn intersect(&self, ray: &Ray, t_min: f32, t_max: f32) -> Option<Hit> {
        simd::intersect(self, ray, t_min, t_max)
    }

    fn intersect_coherent(&self, rays: &[Ray], out: &mut Vec<Option<Hit>>) {
        simd::intersect_coherent(self, rays, out)
    }

    fn occluded(&self, ray: &Ray, t_min: f32, t_max: f32) -> bool {
        simd::occluded(self, ray, t_min, t_max)
    }

    fn occluded_coherent(&self, rays: &[Ray], t_max: &[f32], out: &mut Vec<bool>) {
        debug_assert_eq!(rays.len(), t_max.len());
        simd::occluded_coherent(self, rays, t_max, out)
    }

    fn backend(&self) -> Backend {
        Backend::Native
    }

    fn instruction_set(&self) -> Option<&'static str> {
        Some(self.isa.description())
    }

    fn memory_bytes(&self) -> usize {
        self.triangles.memory_bytes()
            + self.masked.memory_bytes()
            + self.spheres.memory_bytes()
            + self.planes.capacity() * std::mem::size_of::<(u32, Plane)>()
            + self.instances.memory_bytes()
    }
}

/// The hit record of plane `geom_id` at `t`.
#[inline(always)]
fn plane_hit(geom_id: u32, p: &Plane, t: f32) -> Hit {
    Hit {
        t,
        geom_id,
        prim_id: 0,
        u: 0.0,
        v: 0.0,
        ng: p.normal,
    }
}
