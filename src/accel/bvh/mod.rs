//! The native backend: a binned-SAH BVH over the scene's triangles and spheres, built in
//! parallel, flattened depth-first, with primitive data copied into BVH order so a leaf's
//! primitives sit together in memory. Planes are unbounded and few, so they are tested
//! directly, through the same `Plane::intersect` (and reach) that Embree's callbacks use.

mod build;
mod traverse;

use crate::accel::{Accel, Backend};
use crate::geometry::{Hit, Plane, Ray, Sphere};
use crate::scene::{Scene, Shape};
use glam::Vec3;

/// A node: 32 bytes. Interior nodes (`count == 0`) have their left child right after them and
/// their right child at `offset`; leaves hold `count` primitives from `offset`.
#[derive(Clone, Copy, Debug)]
#[repr(C, align(32))]
pub(crate) struct Node {
    pub min: Vec3,
    pub offset: u32,
    pub max: Vec3,
    pub count: u32,
}

/// A primitive in BVH order.
#[derive(Clone, Copy, Debug)]
pub(crate) enum Primitive {
    Triangle([Vec3; 3]),
    Sphere(Sphere),
}

#[derive(Clone, Copy, Debug)]
pub(crate) struct Item {
    pub prim: Primitive,
    pub geom_id: u32,
    pub prim_id: u32,
}

pub struct Bvh {
    nodes: Vec<Node>,
    items: Vec<Item>,
    planes: Vec<(u32, Plane)>,
}

impl Bvh {
    pub fn build(scene: &Scene) -> Bvh {
        let mut items = Vec::with_capacity(scene.triangle_count() + scene.objects.len());
        let mut planes = Vec::new();
        for (gid, o) in scene.objects.iter().enumerate() {
            let geom_id = gid as u32;
            match &o.shape {
                Shape::Mesh(m) => items.extend((0..m.triangle_count() as u32).map(|p| Item {
                    prim: Primitive::Triangle(m.triangle(p)),
                    geom_id,
                    prim_id: p,
                })),
                Shape::Sphere(s) => items.push(Item {
                    prim: Primitive::Sphere(*s),
                    geom_id,
                    prim_id: 0,
                }),
                Shape::Plane(p) => planes.push((geom_id, *p)),
            }
        }
        let (nodes, items) = build::build(items);
        Bvh { nodes, items, planes }
    }

    pub fn node_count(&self) -> usize {
        self.nodes.len()
    }
}

impl Accel for Bvh {
    fn intersect(&self, ray: &Ray, t_min: f32, t_max: f32) -> Option<Hit> {
        self.closest(ray, t_min, t_max)
    }

    fn occluded(&self, ray: &Ray, t_min: f32, t_max: f32) -> bool {
        self.any(ray, t_min, t_max)
    }

    fn backend(&self) -> Backend {
        Backend::Native
    }

    fn memory_bytes(&self) -> usize {
        self.nodes.capacity() * std::mem::size_of::<Node>()
            + self.items.capacity() * std::mem::size_of::<Item>()
            + self.planes.capacity() * std::mem::size_of::<(u32, Plane)>()
    }
}
