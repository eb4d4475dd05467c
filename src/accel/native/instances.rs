//! The native backend's two levels for instanced meshes: a tree over the instances' world boxes
//! (the top level), and one tree of triangles per prototype (the bottom level), built once and
//! shared by every instance of it. The parts of a file placed together (consecutive objects
//! under one map) are one instance of one tree over all their triangles. A ray that reaches an
//! instance's leaf is mapped into the prototype's space and traced there; the hit comes back
//! with its part's object id and its normal in world space, as Embree reports instanced hits
//! (docs/ARCHITECTURE.md, "Instancing").

use super::leaf::{Leaf, Primitives};
use super::node::BoxRay;
use super::packet::{lane_ray, Packet, PACKET};
use super::packet_traverse::PacketStack;
use super::prim_ref::PrimRef;
use super::simd::Compilation;
use super::tri4::Tri4;
use super::triangles::TriangleSource;
use super::WideBvh;
use crate::error::Result;
use crate::geometry::{Aabb, Hit, Ray};
use crate::scene::{Instance, Scene};
use glam::{Affine3A, Mat3A, Vec3, Vec3A, Vec4};
use rayon::prelude::*;

/// Corner mappings the instances' world boxes may take in all (see `InstanceTree::build`).
const COVER_BUDGET: usize = 1 << 24;

/// One instance, the top level's leaf: what a traversal needs of it, in the leaf array
/// itself, so that reaching an instance costs one load (prefetched with the node's other hit
/// children) rather than a leaf's index and then the record it names. Plain `Vec4`s, which
/// are `Pod`, as the leaf array needs; two cache lines.
#[derive(Clone, Copy, Debug, bytemuck::Pod, bytemuck::Zeroable)]
#[repr(C)]
pub(crate) struct InstanceLeaf {
    /// The world-to-object map's columns (the last its translation); `w` lanes unused.
    to_object: [Vec4; 4],
    /// The object-to-world map of normals, by columns.
    normal_to_world: [Vec4; 3],
    /// Its first part's index in `Scene::objects`.
    object: u32,
    /// Its tree in `InstanceTree::bottoms`.
    bottom: u32,
    /// Whether a part's material has an alpha mask (its hits then take the alpha test): 0 or 1.
    masked: u32,
    unused: u32,
}

impl InstanceLeaf {
    fn new(object: u32, i: &Instance, bottom: u32, masked: bool) -> Self {
        let m = i.to_object;
        let n = i.normal_to_world;
        InstanceLeaf {
            to_object: [m.x_axis, m.y_axis, m.z_axis, m.translation].map(|c| c.extend(0.0)),
            normal_to_world: [n.x_axis, n.y_axis, n.z_axis].map(|c| c.extend(0.0)),
            object,
            bottom,
            masked: masked as u32,
            unused: 0,
        }
    }

    #[inline(always)]
    fn object_map(&self) -> Affine3A {
        let c = |k: usize| Vec3A::from_vec4(self.to_object[k]);
        Affine3A::from_cols(c(0), c(1), c(2), c(3))
    }

    #[inline(always)]
    fn normal_to_world(&self, ng: Vec3) -> Vec3 {
        let c = |k: usize| Vec3A::from_vec4(self.normal_to_world[k]);
        Vec3::from(Mat3A::from_cols(c(0), c(1), c(2)).mul_vec3a(ng.into()))
    }

    /// A packet's rays in object space, in lanes: `object_ray`'s arithmetic in the same order
    /// (glam's `transform_point3` and `transform_vector3`), so each lane is its ray's map bit for
    /// bit, computed for the eight at once rather than ray by ray and gathered again.
    #[inline(always)]
    fn map_lanes<C: Compilation>(&self, p: &Packet<C>) -> Lanes {
        let m: [[f32; 4]; 4] = bytemuck::cast(self.to_object);
        let (mut org, mut dir) = ([[0.0; PACKET]; 3], [[0.0; PACKET]; 3]);
        for a in 0..3 {
            for i in 0..PACKET {
                let (o, d) = (&p.org, &p.dir);
                org[a][i] = m[0][a] * o[0][i] + m[1][a] * o[1][i] + m[2][a] * o[2][i] + m[3][a];
                dir[a][i] = m[0][a] * d[0][i] + m[1][a] * d[1][i] + m[2][a] * d[2][i];
            }
        }
        (org, dir)
    }

    #[inline(always)]
    fn masked(&self) -> bool {
        self.masked != 0
    }
}

/// The instances' world boxes, as the top level's primitives.
struct InstanceBoxes {
    boxes: Vec<Aabb>,
    leaves: Vec<InstanceLeaf>,
}

impl Primitives for InstanceBoxes {
    type Leaf = InstanceLeaf;
    const LEAF_SIZE: usize = 1;
    const MAX_LEAF_BLOCKS: usize = 1;

    fn len(&self) -> usize {
        self.boxes.len()
    }

    fn prim_refs(&self) -> Vec<PrimRef> {
        self.boxes
            .par_iter()
            .enumerate()
            .map(|(i, b)| PrimRef::new(b.min, b.max, 0, i))
            .collect()
    }

    fn leaf(&self, refs: &[PrimRef]) -> InstanceLeaf {
        self.leaves[refs[0].id().1 as usize]
    }
}

/// Every instance of a scene, over the prototypes' shared trees.
pub(crate) struct InstanceTree<'s> {
    top: WideBvh<InstanceLeaf>,
    /// One tree per kind of [`Placement`]: its prototypes' triangles, each part's numbered by
    /// its place in the placement (the hit's object is the leaf's first plus that number).
    bottoms: Vec<WideBvh<Tri4>>,
    scene: &'s Scene,
}

/// Instances of consecutive objects under one map: the parts of one mesh file placed once (a
/// tree's trunk and crown), each a prototype of its own in the scene. The native backend traces
/// them as one instance of a tree over all their triangles, so that a ray is mapped and walks a
/// tree once per placement, not once per part (the forest has half as many instances so).
struct Placement<'a> {
    /// The first part's object; the others follow it.
    object: u32,
    instance: &'a Instance,
    /// The parts' prototypes, in their objects' order.
    prototypes: Vec<u32>,
}

/// `instances` (object ids ascending) as placements: an instance joins the one before when its
/// object follows that one's last, its map is the same and its prototype is not already in it.
fn placements<'a>(instances: &[(u32, &'a Instance)]) -> Vec<Placement<'a>> {
    let mut out: Vec<Placement<'a>> = Vec::new();
    for &(object, i) in instances {
        if let Some(last) = out.last_mut() {
            let next = last.object + last.prototypes.len() as u32;
            if object == next && i.to_world == last.instance.to_world && !last.prototypes.contains(&i.prototype) {
                last.prototypes.push(i.prototype);
                continue;
            }
        }
        out.push(Placement {
            object,
            instance: i,
            prototypes: vec![i.prototype],
        });
    }
    out
}

impl<'s> InstanceTree<'s> {
    /// The two levels over `instances` (each with its object id, ascending); the meshes' trees
    /// have leaves of at most `max_leaf` triangles.
    pub fn build(scene: &'s Scene, instances: Vec<(u32, &Instance)>, max_leaf: usize) -> Result<Self> {
        let placements = placements(&instances);
        // One bottom tree per distinct list of prototypes, and how many placements use it.
        let mut kinds: Vec<&[u32]> = Vec::new();
        let mut kind_of = std::collections::HashMap::new();
        let mut uses: Vec<usize> = Vec::new();
        let bottom_of: Vec<u32> = placements
            .iter()
            .map(|p| {
                let k = *kind_of.entry(&p.prototypes[..]).or_insert_with(|| {
                    kinds.push(&p.prototypes);
                    uses.push(0);
                    kinds.len() - 1
                });
                uses[k] += 1;
                k as u32
            })
            .collect();
        let bottoms = kinds
            .par_iter()
            .map(|parts| {
                let meshes = parts
                    .iter()
                    .enumerate()
                    .map(|(j, &k)| (j as u32, &scene.prototypes[k as usize].mesh))
                    .collect();
                WideBvh::build_with(&TriangleSource::new(meshes), max_leaf)
            })
            .collect::<Result<Vec<_>>>()?;
        // Each instance's world box from its tree's upper boxes mapped, as many of them as keep
        // the work near `COVER_BUDGET` corner mappings for the whole scene.
        let covers: Vec<Vec<Aabb>> = bottoms
            .par_iter()
            .zip(&uses)
            .map(|(tree, &n)| match COVER_BUDGET / n.max(1) / 8 {
                0..8 => Vec::new(),
                limit => tree.covering_boxes(limit.min(512)),
            })
            .collect();
        let boxes = InstanceBoxes {
            boxes: placements
                .par_iter()
                .zip(&bottom_of)
                .map(|(p, &k)| match &covers[k as usize][..] {
                    [] => p.prototypes.iter().fold(Aabb::EMPTY, |b, &q| {
                        b.union(&p.instance.world_bounds(&scene.prototypes[q as usize].bounds))
                    }),
                    cover => cover
                        .iter()
                        .fold(Aabb::EMPTY, |b, c| b.union(&p.instance.world_bounds(c))),
                })
                .collect(),
            leaves: placements
                .iter()
                .zip(&bottom_of)
                .map(|(p, &k)| {
                    let masked = (0..p.prototypes.len() as u32).any(|j| scene.is_masked(p.object + j));
                    InstanceLeaf::new(p.object, p.instance, k, masked)
                })
                .collect(),
        };
        Ok(InstanceTree {
            top: WideBvh::build(&boxes)?,
            bottoms,
            scene,
        })
    }

    pub fn is_empty(&self) -> bool {
        self.top.is_empty()
    }

    /// The alpha test of a hit on a masked instance (whose first part is `object`).
    #[inline]
    fn solid(&self, object: u32) -> impl Fn(&Tri4, usize, f32, f32, f32) -> bool + '_ {
        move |leaf, lane, u, v, t| {
            let [part, prim_id] = leaf.ids(lane);
            self.scene.is_solid(object + part, prim_id, u, v, t)
        }
    }

    /// The closest instanced hit with `t` in `(t_min, t_max)`; `br` is the world ray's set-up.
    #[inline(always)]
    pub fn closest<C: Compilation>(&self, br: &BoxRay<C>, ray: &Ray, t_min: f32, t_max: f32) -> Option<Hit> {
        let mut best: Option<(&InstanceLeaf, Hit)> = None;
        self.top.walk_closest(
            br,
            t_min,
            t_max,
            #[inline(always)]
            |p, t_max| {
                let local = object_ray(p, ray);
                let lbr = BoxRay::<C>::new(&local);
                let bottom = &self.bottoms[p.bottom as usize];
                let hit = if p.masked() {
                    bottom.closest_where(&lbr, &local, t_min, t_max, &self.solid(p.object))
                } else {
                    bottom.closest(&lbr, &local, t_min, t_max)
                };
                match hit {
                    Some(h) => {
                        best = Some((p, h));
                        h.t
                    }
                    None => t_max,
                }
            },
        );
        best.map(|(p, h)| Hit {
            geom_id: p.object + h.geom_id,
            ng: p.normal_to_world(h.ng),
            ..h
        })
    }

    /// The closest instanced hit of each of the packet's rays with `t` in `(t_min, t_max[r])`,
    /// narrowing `t_max[r]` and setting `best[r]` where one is found. The top level is walked
    /// by the packet; at an instance, the rays that enter its box are mapped into its space and
    /// go on as a packet of their own (ray by ray when the map turned their directions' signs
    /// apart).
    #[inline(always)]
    pub fn closest_packet<C: Compilation>(
        &self,
        p: &Packet<C>,
        t_min: f32,
        t_max: &mut [f32; PACKET],
        best: &mut [Option<Hit>; PACKET],
    ) {
        // (The top level over the instances is walked by the packet to the end.)
        let mut stack = PacketStack::new();
        self.top.walk_packet(
            p,
            t_min,
            t_max,
            usize::MAX,
            &mut stack,
            #[inline(always)]
            |placed, rays, t_max| {
                let bottom = &self.bottoms[placed.bottom as usize];
                // The packet's rays in the instance's space, in lanes (the entering ones in
                // use), and the same `t_max`: the directions are not renormalised, so `t` is
                // the same.
                let lanes = placed.map_lanes(p);
                let n = p.len;
                let mut local_best: [Option<Hit>; PACKET] = [None; PACKET];
                if placed.masked() {
                    let solid = self.solid(placed.object);
                    closest_local::<C, _>(bottom, n, rays, lanes, t_min, t_max, &mut local_best, &solid);
                } else {
                    closest_local::<C, _>(
                        bottom,
                        n,
                        rays,
                        lanes,
                        t_min,
                        t_max,
                        &mut local_best,
                        &|_, _, _, _, _| true,
                    );
                }
                for (r, h) in local_best.iter().enumerate() {
                    if let Some(h) = *h {
                        best[r] = Some(Hit {
                            geom_id: placed.object + h.geom_id,
                            ng: placed.normal_to_world(h.ng),
                            ..h
                        });
                    }
                }
            },
        );
    }

    /// Which of the packet's rays hit any instance with `t` in `(t_min, t_max[r])`, as
    /// [`WideBvh::any_packet`] answers it (a ray that does gets its bit in `blocked` and a
    /// `t_max` of minus infinity); the top level walked as in [`InstanceTree::closest_packet`].
    #[inline(always)]
    pub fn any_packet<C: Compilation>(&self, p: &Packet<C>, t_min: f32, t_max: &mut [f32; PACKET], blocked: &mut u32) {
        if self.is_empty() || p.active & !*blocked == 0 {
            return;
        }
        let mut stack = PacketStack::new();
        self.top.walk_packet(
            p,
            t_min,
            t_max,
            usize::MAX,
            &mut stack,
            #[inline(always)]
            |placed, rays, t_max| {
                let rays = rays & !*blocked;
                if rays == 0 {
                    return;
                }
                let bottom = &self.bottoms[placed.bottom as usize];
                let lanes = placed.map_lanes(p);
                if placed.masked() {
                    let solid = self.solid(placed.object);
                    any_local::<C, _>(bottom, p.len, rays, lanes, t_min, t_max, blocked, &solid);
                } else {
                    any_local::<C, _>(bottom, p.len, rays, lanes, t_min, t_max, blocked, &|_, _, _, _, _| true);
                }
            },
        );
    }

    /// Whether any instance is hit with `t` in `(t_min, t_max)`.
    #[inline(always)]
    pub fn any<C: Compilation>(&self, br: &BoxRay<C>, ray: &Ray, t_min: f32, t_max: f32) -> bool {
        self.top.walk_any(
            br,
            t_min,
            t_max,
            #[inline(always)]
            |p| {
                let local = object_ray(p, ray);
                let lbr = BoxRay::<C>::new(&local);
                let bottom = &self.bottoms[p.bottom as usize];
                if p.masked() {
                    bottom.any_where(&lbr, &local, t_min, t_max, &self.solid(p.object))
                } else {
                    bottom.any(&lbr, &local, t_min, t_max)
                }
            },
        )
    }

    pub fn memory_bytes(&self) -> usize {
        self.top.memory_bytes() + self.bottoms.iter().map(WideBvh::memory_bytes).sum::<usize>()
    }
}

/// The closest hits of the rays `active` of `len`, in a prototype's space, given in lanes
/// (`t_max` and `best` as for [`WideBvh::closest_packet`]): as a packet, or ray by ray when
/// their directions' signs differ.
#[allow(clippy::too_many_arguments)]
#[inline(always)]
fn closest_local<C: Compilation, F: Fn(&Tri4, usize, f32, f32, f32) -> bool>(
    bottom: &WideBvh<Tri4>,
    len: usize,
    active: u32,
    (org, dir): Lanes,
    t_min: f32,
    t_max: &mut [f32; PACKET],
    best: &mut [Option<Hit>; PACKET],
    accept: &F,
) {
    // By reference, as in `NativeAccel::closest_hits_coherent`.
    match &Packet::<C>::from_lanes(len, active, org, dir) {
        Some(packet) => bottom.closest_packet(packet, t_min, t_max, best, accept),
        None => {
            let mut open = active;
            while open != 0 {
                let r = open.trailing_zeros() as usize;
                open &= open - 1;
                let ray = &lane_ray(&org, &dir, r);
                if let Some(h) = bottom.closest_where(&BoxRay::<C>::new(ray), ray, t_min, t_max[r], accept) {
                    (t_max[r], best[r]) = (h.t, Some(h));
                }
            }
        }
    }
}

/// Which of the rays `active` of `len`, in a prototype's space, given in lanes, hit anything
/// (`t_max` and `blocked` as for [`WideBvh::any_packet`]): as a packet, or ray by ray when their
/// directions' signs differ.
#[allow(clippy::too_many_arguments)]
#[inline(always)]
fn any_local<C: Compilation, F: Fn(&Tri4, usize, f32, f32, f32) -> bool>(
    bottom: &WideBvh<Tri4>,
    len: usize,
    active: u32,
    (org, dir): Lanes,
    t_min: f32,
    t_max: &mut [f32; PACKET],
    blocked: &mut u32,
    accept: &F,
) {
    match &Packet::<C>::from_lanes(len, active, org, dir) {
        Some(packet) => bottom.any_packet(packet, t_min, t_max, blocked, accept),
        None => {
            let mut open = active;
            while open != 0 {
                let r = open.trailing_zeros() as usize;
                open &= open - 1;
                let ray = &lane_ray(&org, &dir, r);
                if bottom.any_where(&BoxRay::<C>::new(ray), ray, t_min, t_max[r], accept) {
                    t_max[r] = f32::NEG_INFINITY;
                    *blocked |= 1 << r;
                }
            }
        }
    }
}

/// Origins and directions of a packet's rays in lanes, `[axis][lane]`.
type Lanes = ([[f32; PACKET]; 3], [[f32; PACKET]; 3]);

/// The world ray in an instance's object space (the direction mapped, not normalised, so `t`
/// means the same in both spaces).
#[inline(always)]
fn object_ray(p: &InstanceLeaf, ray: &Ray) -> Ray {
    let map = p.object_map();
    Ray::new(map.transform_point3(ray.origin), map.transform_vector3(ray.dir))
}
