//! The native backend. Triangles go into a 4-wide BVH (`wide`: SIMD box tests, triangles four
//! to a leaf in BVH order); spheres into a binary binned-SAH BVH (`build`, `traverse`); planes
//! are unbounded and few, so they are tested directly, through the same `Plane::intersect` (and
//! reach) that Embree's callbacks use.

mod build;
mod page_buffer;
mod traverse;
mod tri4;
mod wide;

use crate::accel::{Accel, Backend};
use crate::geometry::{Hit, Plane, Ray, Sphere};
use crate::scene::{Scene, Shape};
use glam::Vec3;
use wide::Bvh8;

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
    /// Triangles go to the 4-wide tree; the binary tree still takes them (its tests use them).
    #[cfg_attr(not(test), allow(dead_code))]
    Triangle([Vec3; 3]),
    Sphere(Sphere),
}

#[derive(Clone, Copy, Debug)]
pub(crate) struct Item {
    pub prim: Primitive,
    pub geom_id: u32,
    pub prim_id: u32,
}

/// A binary BVH over arbitrary items (used for the spheres).
pub(crate) struct BinaryBvh {
    nodes: Vec<Node>,
    items: Vec<Item>,
}

impl BinaryBvh {
    fn build(items: Vec<Item>) -> Self {
        let (nodes, items) = build::build(items);
        BinaryBvh { nodes, items }
    }

    fn memory_bytes(&self) -> usize {
        self.nodes.capacity() * std::mem::size_of::<Node>() + self.items.capacity() * std::mem::size_of::<Item>()
    }
}

pub struct Bvh {
    triangles: Bvh8,
    spheres: BinaryBvh,
    planes: Vec<(u32, Plane)>,
}

impl Bvh {
    pub fn build(scene: &Scene) -> Bvh {
        let mut meshes = Vec::new();
        let mut spheres = Vec::new();
        let mut planes = Vec::new();
        for (gid, o) in scene.objects.iter().enumerate() {
            let geom_id = gid as u32;
            match &o.shape {
                Shape::Mesh(m) => meshes.push((geom_id, m)),
                Shape::Sphere(s) => spheres.push(Item {
                    prim: Primitive::Sphere(*s),
                    geom_id,
                    prim_id: 0,
                }),
                Shape::Plane(p) => planes.push((geom_id, *p)),
            }
        }
        let tris = wide::TriangleSource::new(meshes);
        let (triangles, spheres) = rayon::join(|| Bvh8::build(&tris), || BinaryBvh::build(spheres));
        Bvh {
            triangles,
            spheres,
            planes,
        }
    }
}

impl Accel for Bvh {
    fn intersect(&self, ray: &Ray, t_min: f32, t_max: f32) -> Option<Hit> {
        let mut best: Option<Hit> = None;
        let mut t_max = t_max;
        for (geom_id, p) in &self.planes {
            if let Some(t) = p.intersect(ray, t_min, t_max) {
                t_max = t;
                best = Some(Hit {
                    t,
                    geom_id: *geom_id,
                    prim_id: 0,
                    u: 0.0,
                    v: 0.0,
                    ng: p.normal,
                });
            }
        }
        if let Some((t, i, u, v)) = self.spheres.closest_item(ray, t_min, t_max) {
            t_max = t;
            best = Some(self.spheres.item_hit(ray, t, i, u, v));
        }
        if let Some(h) = self.triangles.closest(ray, t_min, t_max) {
            best = Some(Hit {
                t: h.t,
                geom_id: h.geom_id,
                prim_id: h.prim_id,
                u: h.u,
                v: h.v,
                ng: h.ng,
            });
        }
        best
    }

    fn occluded(&self, ray: &Ray, t_min: f32, t_max: f32) -> bool {
        self.planes
            .iter()
            .any(|(_, p)| p.intersect(ray, t_min, t_max).is_some())
            || self.spheres.any_item(ray, t_min, t_max)
            || self.triangles.any(ray, t_min, t_max)
    }

    fn backend(&self) -> Backend {
        Backend::Native
    }

    fn memory_bytes(&self) -> usize {
        self.triangles.memory_bytes()
            + self.spheres.memory_bytes()
            + self.planes.capacity() * std::mem::size_of::<(u32, Plane)>()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::triangle::{self, RayShear};
    use crate::scene::{Mesh, Object};

    struct Lcg(u64);
    impl Lcg {
        fn f(&mut self) -> f32 {
            self.0 = self
                .0
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            (self.0 >> 40) as f32 / (1u64 << 24) as f32
        }
        fn v(&mut self, s: f32) -> Vec3 {
            Vec3::new(self.f() - 0.5, self.f() - 0.5, self.f() - 0.5) * s
        }
    }

    fn soup(n: usize, spheres: usize, rng: &mut Lcg) -> Scene {
        let mut pos = Vec::new();
        let mut idx = Vec::new();
        for i in 0..n {
            let c = rng.v(10.0);
            for _ in 0..3 {
                let p = c + rng.v(1.0);
                pos.extend([p.x, p.y, p.z]);
            }
            let k = 3 * i as u32;
            idx.extend([k, k + 1, k + 2]);
        }
        let (mesh, _) = Mesh::new("soup", pos, vec![], idx).unwrap();
        let mut scene = Scene {
            materials: vec![crate::scene::Material::default_grey()],
            ..Default::default()
        };
        scene.objects.push(Object {
            shape: Shape::Mesh(mesh),
            material: 0,
        });
        for _ in 0..spheres {
            scene.objects.push(Object {
                shape: Shape::Sphere(Sphere::new(rng.v(10.0), 0.2 + rng.f())),
                material: 0,
            });
        }
        scene.finish().unwrap();
        scene
    }

    /// The closest hit by testing every primitive: the ground truth for the BVH.
    fn brute_force(scene: &Scene, ray: &Ray) -> Option<(u32, u32, f32)> {
        let sh = RayShear::new(ray);
        let mut best: Option<(u32, u32, f32)> = None;
        for (g, o) in scene.objects.iter().enumerate() {
            let t_max = best.map_or(f32::INFINITY, |b| b.2);
            match &o.shape {
                Shape::Mesh(m) => {
                    for p in 0..m.triangle_count() as u32 {
                        let [a, b, c] = m.triangle(p);
                        let t_max = best.map_or(f32::INFINITY, |b| b.2);
                        if let Some((t, _, _)) = triangle::intersect(&sh, a, b, c, 0.0, t_max) {
                            best = Some((g as u32, p, t));
                        }
                    }
                }
                Shape::Sphere(s) => {
                    if let Some(t) = s.intersect(ray, 0.0, t_max) {
                        best = Some((g as u32, 0, t));
                    }
                }
                Shape::Plane(p) => {
                    if let Some(t) = p.intersect(ray, 0.0, t_max) {
                        best = Some((g as u32, 0, t));
                    }
                }
            }
        }
        best
    }

    #[test]
    fn bvh_matches_brute_force_on_random_soups() {
        let mut rng = Lcg(42);
        for (n, spheres) in [(1, 0), (7, 2), (300, 5), (5000, 20)] {
            let scene = soup(n, spheres, &mut rng);
            let bvh = Bvh::build(&scene);
            for _ in 0..2000 {
                let ray = Ray::new(rng.v(24.0), rng.v(2.0));
                let want = brute_force(&scene, &ray);
                let got = bvh.intersect(&ray, 0.0, f32::INFINITY);
                match (want, got) {
                    (None, None) => {}
                    (Some((g, p, t)), Some(h)) => {
                        assert_eq!((g, p), (h.geom_id, h.prim_id), "n={n}");
                        assert_eq!(t, h.t);
                    }
                    other => panic!("n={n}: brute force and BVH disagree: {other:?}"),
                }
                assert_eq!(bvh.occluded(&ray, 0.0, f32::INFINITY), want.is_some());
                if let Some((_, _, t)) = want {
                    // Limited to just before the closest hit, nothing is hit.
                    assert!(!bvh.occluded(&ray, 0.0, t * 0.999));
                }
            }
        }
    }

    #[test]
    fn empty_scene_has_no_hits() {
        let scene = Scene::default();
        let bvh = Bvh::build(&scene);
        let ray = Ray::new(Vec3::ZERO, Vec3::X);
        assert!(bvh.intersect(&ray, 0.0, f32::INFINITY).is_none());
        assert!(!bvh.occluded(&ray, 0.0, f32::INFINITY));
    }

    #[test]
    fn a_deep_unbalanced_tree_fits_the_traversal_stack() {
        // Exponentially spaced triangles: binned SAH splits off a few far ones at a time, so
        // the tree is as deep as the depth cap allows, then median splits take over.
        let mut pos = Vec::new();
        for k in 0..800 {
            let x = 1.1f32.powi(k);
            pos.extend([x, -0.1 * x, -0.1 * x, x, 0.1 * x, -0.1 * x, x, 0.0, 0.1 * x]);
        }
        let idx: Vec<u32> = (0..pos.len() as u32 / 3).collect();
        let (mesh, _) = Mesh::new("deep", pos, vec![], idx).unwrap();
        let mut scene = Scene::default();
        scene.objects.push(Object {
            shape: Shape::Mesh(mesh),
            material: 0,
        });
        let bvh = Bvh::build(&scene);
        let depth = bvh.triangles.depth();
        assert!(depth > 20, "the input should make a deep tree, got {depth} levels");
        let mut rng = Lcg(7);
        for k in 0..800 {
            // From behind triangle k's plane, straight at it, and a random ray from there.
            let x = 1.1f32.powi(k);
            let axial = Ray::new(Vec3::new(0.999 * x, 0.0, 0.0), Vec3::X);
            let random = Ray::new(Vec3::new(0.5 * x, 0.0, 0.0), rng.v(2.0));
            for ray in [axial, random] {
                let want = brute_force(&scene, &ray).map(|(g, p, _)| (g, p));
                let got = bvh.intersect(&ray, 0.0, f32::INFINITY).map(|h| (h.geom_id, h.prim_id));
                assert_eq!(want, got, "triangle {k}");
                assert_eq!(bvh.occluded(&ray, 0.0, f32::INFINITY), want.is_some());
            }
        }
    }

    #[test]
    fn many_coincident_centroids_build_a_bounded_tree() {
        // Identical triangles: no SAH split exists; the build must still terminate with small leaves.
        let pos: Vec<f32> = (0..3000)
            .flat_map(|i| [(i % 3) as f32, ((i % 3) == 1) as u8 as f32, 0.0])
            .collect();
        let idx: Vec<u32> = (0..3000u32).collect();
        let (mesh, _) = Mesh::new("same", pos, vec![], idx).unwrap();
        let mut scene = Scene::default();
        scene.objects.push(Object {
            shape: Shape::Mesh(mesh),
            material: 0,
        });
        let bvh = Bvh::build(&scene);
        let ray = Ray::new(Vec3::new(0.3, 0.3, 1.0), -Vec3::Z);
        assert!(bvh.intersect(&ray, 0.0, f32::INFINITY).is_some());
        assert!(bvh.triangles.max_leaf_lanes() <= 4);
        // The binary builder too (it serves the spheres, but takes any item).
        let Shape::Mesh(m) = &scene.objects[0].shape else {
            unreachable!()
        };
        let items = (0..m.triangle_count() as u32)
            .map(|p| Item {
                prim: Primitive::Triangle(m.triangle(p)),
                geom_id: 0,
                prim_id: p,
            })
            .collect();
        let binary = BinaryBvh::build(items);
        assert!(binary.nodes.iter().all(|n| n.count as usize <= build::MAX_LEAF));
        assert!(binary.closest_item(&ray, 0.0, f32::INFINITY).is_some());
    }
}
