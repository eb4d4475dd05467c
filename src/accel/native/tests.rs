//! The native BVH against brute force, and its depth bound against adversarial input.

use super::layout::{MAX_INTERIOR_LEVELS, MAX_LEAF_BLOCKS, STACK_SIZE};
use super::leaf::Leaf;
use super::node::{leaf_blocks, leaf_child, EMPTY, LEAF_BIT, MAX_BLOCKS};
use super::*;
use crate::geometry::triangle::{self, RayShear};
use crate::geometry::{Aabb, Sphere};
use crate::scene::{Mesh, Object};
use glam::Vec3;

pub(super) use crate::util::random::SplitMix64;

/// A closed, bumpy sphere of `2n(2n - 1)` triangles about the origin: a mesh whose tree has
/// every kind of node, for the layout's tests.
pub(super) fn bumpy_sphere(n: u32) -> Mesh {
    let (rows, cols) = (n.max(4), 2 * n.max(4));
    let mut positions = Vec::new();
    for r in 0..=rows {
        let theta = std::f32::consts::PI * r as f32 / rows as f32;
        for c in 0..cols {
            let phi = std::f32::consts::TAU * c as f32 / cols as f32;
            let d = Vec3::new(theta.sin() * phi.cos(), theta.cos(), theta.sin() * phi.sin());
            let bump = 1.0 + 0.08 * ((7.0 * d.x).sin() * (5.0 * d.y).sin() * (6.0 * d.z).cos());
            positions.extend_from_slice(&(bump * d).to_array());
        }
    }
    let at = |r: u32, c: u32| r * cols + c % cols;
    let mut indices = Vec::new();
    for r in 0..rows {
        for c in 0..cols {
            let (a, b, cc, d) = (at(r, c), at(r + 1, c), at(r + 1, c + 1), at(r, c + 1));
            if r != 0 {
                indices.extend([a, d, b]);
            }
            if r + 1 != rows {
                indices.extend([d, cc, b]);
            }
        }
    }
    Mesh::new("bumpy", positions, Vec::new(), indices).unwrap().0
}

pub(super) fn soup(n: usize, spheres: usize, rng: &mut SplitMix64) -> Scene {
    let mut pos = Vec::new();
    let mut idx = Vec::new();
    for i in 0..n {
        let c = rng.vec3(10.0);
        for _ in 0..3 {
            let p = c + rng.vec3(1.0);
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
            shape: Shape::Sphere(Sphere::new(rng.vec3(10.0), 0.2 + rng.f32())),
            material: 0,
        });
    }
    scene.finish().unwrap();
    scene
}

/// Keeps in `best` the closest of its hit and mesh `m`'s (geometry `g`) under the sheared ray.
fn every_triangle(g: u32, m: &Mesh, sh: &RayShear, best: &mut Option<(u32, u32, f32)>) {
    for p in 0..m.triangle_count() as u32 {
        let [a, b, c] = m.triangle(p);
        let t_max = best.map_or(f32::INFINITY, |b| b.2);
        if let Some((t, _, _)) = triangle::intersect(sh, a, b, c, 0.0, t_max) {
            *best = Some((g, p, t));
        }
    }
}

/// The closest hit by testing every primitive: the ground truth for the BVH.
fn brute_force(scene: &Scene, ray: &Ray) -> Option<(u32, u32, f32)> {
    let sh = RayShear::new(ray);
    let mut best: Option<(u32, u32, f32)> = None;
    for (g, o) in scene.objects.iter().enumerate() {
        let t_max = best.map_or(f32::INFINITY, |b| b.2);
        match &o.shape {
            Shape::Mesh(m) => every_triangle(g as u32, m, &sh, &mut best),
            // The same test in object space, as both backends make it.
            Shape::Instance(i) => {
                let sh = RayShear::new(&i.ray_to_object(ray));
                every_triangle(g as u32, &scene.prototype(i).mesh, &sh, &mut best);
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
    let mut rng = SplitMix64(42);
    for (n, spheres) in [(1, 0), (7, 2), (300, 5), (5000, 20)] {
        let scene = soup(n, spheres, &mut rng);
        let bvh = NativeAccel::build(&scene).unwrap();
        if n == 5000 {
            // The soup's triangles overlap: some leaves hold two blocks, so both kinds are tested.
            let blocks = leaf_block_counts(&bvh.triangles);
            assert!(blocks.contains(&1) && blocks.contains(&MAX_LEAF_BLOCKS), "{blocks:?}");
        }
        for _ in 0..2000 {
            let ray = Ray::new(rng.vec3(24.0), rng.vec3(2.0));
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
fn two_levels_match_brute_force_on_instanced_soups() {
    let mut rng = SplitMix64(7);
    for (n, copies) in [(1, 1), (40, 3), (300, 60)] {
        let mut scene = soup(n, 2, &mut rng);
        let Shape::Mesh(mesh) = scene.objects.remove(0).shape else {
            unreachable!()
        };
        scene.prototypes.push(crate::scene::Prototype::new(mesh));
        for _ in 0..copies {
            // Turned, unevenly scaled, sometimes mirrored, and moved.
            let mirror = if rng.f32() < 0.3 { -1.0 } else { 1.0 };
            let m = glam::Affine3A::from_translation(rng.vec3(30.0))
                * glam::Affine3A::from_axis_angle(rng.vec3(1.0).normalize_or(Vec3::Y), 6.0 * rng.f32())
                * glam::Affine3A::from_scale(Vec3::new(mirror * (0.3 + rng.f32()), 0.3 + rng.f32(), 0.3 + rng.f32()));
            scene.objects.push(Object {
                shape: Shape::Instance(crate::scene::Instance::new(0, m)),
                material: 0,
            });
        }
        let bvh = NativeAccel::build(&scene).unwrap();
        let mut hits = 0;
        for _ in 0..2000 {
            let ray = Ray::new(rng.vec3(50.0), rng.vec3(2.0));
            let want = brute_force(&scene, &ray);
            let got = bvh.intersect(&ray, 0.0, f32::INFINITY);
            match (want, got) {
                (None, None) => {}
                (Some((g, p, t)), Some(h)) => {
                    hits += 1;
                    assert_eq!((g, p), (h.geom_id, h.prim_id), "n={n}");
                    assert_eq!(t, h.t);
                }
                other => panic!("n={n}: brute force and two levels disagree: {other:?}"),
            }
            assert_eq!(bvh.occluded(&ray, 0.0, f32::INFINITY), want.is_some());
            if let Some((_, _, t)) = want {
                assert!(!bvh.occluded(&ray, 0.0, t * 0.999));
            }
        }
        assert!(copies < 10 || hits > 50, "n={n}: only {hits} hits");
    }
}

#[test]
fn covering_boxes_hold_every_vertex_and_fit_their_limit() {
    let mut rng = SplitMix64(11);
    let scene = soup(5000, 0, &mut rng);
    let Shape::Mesh(mesh) = &scene.objects[0].shape else {
        unreachable!()
    };
    let bvh = WideBvh::build(&TriangleSource::new(vec![(0, mesh)])).unwrap();
    for limit in [1, 8, 64, 512] {
        let cover = bvh.covering_boxes(limit);
        assert!(
            !cover.is_empty() && cover.len() <= limit.max(8),
            "limit {limit}: {} boxes",
            cover.len()
        );
        for p in (0..mesh.vertex_count() as u32).map(|i| mesh.vertex(i)) {
            assert!(
                cover.iter().any(|b| b.contains(p)),
                "limit {limit}: {p} is outside every box"
            );
        }
    }
    // More boxes cover less: a turned instance's world box from them is tighter.
    let turned = crate::scene::Instance::new(0, glam::Affine3A::from_rotation_y(0.7));
    let union = |cover: &[Aabb]| cover.iter().fold(Aabb::EMPTY, |b, c| b.union(&turned.world_bounds(c)));
    let (coarse, fine) = (union(&bvh.covering_boxes(8)), union(&bvh.covering_boxes(512)));
    assert!(fine.area() < coarse.area(), "{fine:?} is not inside {coarse:?}");
    let empty: WideBvh<Tri4> = WideBvh::build(&TriangleSource::new(vec![])).unwrap();
    assert!(empty.covering_boxes(8).is_empty());
}

/// A hit's identity and its `t` and `u` bit for bit: what packets and single rays must share.
#[test]
fn empty_scene_has_no_hits() {
    let scene = Scene::default();
    let bvh = NativeAccel::build(&scene).unwrap();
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
    let bvh = NativeAccel::build(&scene).unwrap();
    let depth = interior_levels(&bvh.triangles);
    assert!(depth > 20, "the input should make a deep tree, got {depth} levels");
    let mut rng = SplitMix64(7);
    for k in 0..800 {
        // From behind triangle k's plane, straight at it, and a random ray from there.
        let x = 1.1f32.powi(k);
        let axial = Ray::new(Vec3::new(0.999 * x, 0.0, 0.0), Vec3::X);
        let random = Ray::new(Vec3::new(0.5 * x, 0.0, 0.0), rng.vec3(2.0));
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
    let bvh = NativeAccel::build(&scene).unwrap();
    let ray = Ray::new(Vec3::new(0.3, 0.3, 1.0), -Vec3::Z);
    assert!(bvh.intersect(&ray, 0.0, f32::INFINITY).is_some());
    assert!(max_leaf_lanes(&bvh.triangles) <= super::layout::LEAF_SIZE);
    // And spheres: identical spheres have coincident centroids too.
    let mut scene = Scene::default();
    for _ in 0..100 {
        scene.objects.push(Object {
            shape: Shape::Sphere(Sphere::new(Vec3::ZERO, 1.0)),
            material: 0,
        });
    }
    let bvh = NativeAccel::build(&scene).unwrap();
    assert!(max_leaf_lanes(&bvh.spheres) <= super::layout::LEAF_SIZE);
    let hit = bvh.intersect(&Ray::new(Vec3::new(0.0, 0.0, 5.0), -Vec3::Z), 0.0, f32::INFINITY);
    assert_eq!(hit.map(|h| h.t), Some(4.0));
}

/// Interior levels on the longest path from the root.
fn interior_levels<L: Leaf>(bvh: &WideBvh<L>) -> usize {
    fn below<L: Leaf>(bvh: &WideBvh<L>, index: u32) -> usize {
        if index == EMPTY || index & LEAF_BIT != 0 {
            return 0;
        }
        let children = bvh.nodes[super::node::node_index(index)].children;
        1 + children.iter().map(|&c| below(bvh, c)).max().unwrap_or(0)
    }
    if bvh.nodes.is_empty() {
        0
    } else {
        below(bvh, 0)
    }
}

/// The number of blocks of each leaf in the tree.
fn leaf_block_counts<L: Leaf>(bvh: &WideBvh<L>) -> Vec<usize> {
    let leaves = bvh
        .nodes
        .iter()
        .flat_map(|n| n.children)
        .filter(|&c| c != EMPTY && c & LEAF_BIT != 0);
    leaves.map(|c| leaf_blocks(c).len()).collect()
}

#[test]
fn a_leaf_child_index_gives_back_its_blocks() {
    for first in [0, 1, 12_345, MAX_BLOCKS - MAX_LEAF_BLOCKS] {
        for blocks in 1..=MAX_LEAF_BLOCKS {
            let index = leaf_child(first, blocks);
            assert!(index & LEAF_BIT != 0 && index != EMPTY);
            assert_eq!(leaf_blocks(index), first..first + blocks);
        }
    }
}

fn max_leaf_lanes<L: Leaf>(bvh: &WideBvh<L>) -> usize {
    bvh.leaves.iter().map(Leaf::occupied).max().unwrap_or(0)
}

#[test]
fn the_stack_bound_covers_the_deepest_tree_the_builder_can_make() {
    // (WIDTH - 1) entries per interior level, plus one.
    assert_eq!(STACK_SIZE, 7 * MAX_INTERIOR_LEVELS + 1);
    // 24 SAH levels, then median splits down to leaves of one (the top level over instances).
    assert_eq!(MAX_INTERIOR_LEVELS, 24 + 30);
}

/// A mesh of the given triangles (flat positions, three vertices each) and index list.
fn mesh_scene(pos: Vec<f32>, idx: Vec<u32>) -> Scene {
    let (mesh, _) = Mesh::new("adversarial", pos, vec![], idx).unwrap();
    let mut scene = Scene::default();
    scene.objects.push(Object {
        shape: Shape::Mesh(mesh),
        material: 0,
    });
    scene
}

/// Triangles along +x at exponentially growing distances, each facing the x axis.
fn exponential_chain(n: i32, pos: &mut Vec<f32>) {
    for k in 0..n {
        let x = 1.1f32.powi(k);
        pos.extend([x, -0.1 * x, -0.1 * x, x, 0.1 * x, -0.1 * x, x, 0.0, 0.1 * x]);
    }
}

#[test]
fn a_tree_from_adversarial_input_stays_within_its_depth_bound() {
    let mut rng = SplitMix64(3);
    let mut cases: Vec<(&str, Scene)> = Vec::new();
    // Exponentially spaced triangles: binned SAH peels a few far ones off at a time.
    let mut pos = Vec::new();
    exponential_chain(800, &mut pos);
    let n = pos.len() as u32 / 3;
    cases.push(("exponential", mesh_scene(pos, (0..n).collect())));
    // Clusters within clusters, eight scales of a thousandfold each (down to f32's resolution).
    let mut pos = Vec::new();
    for _ in 0..60_000 {
        let mut c = Vec3::ZERO;
        let mut scale = 1.0f32;
        for _ in 0..(rng.f32() * 8.0) as usize {
            c += rng.vec3(scale);
            scale *= 0.03;
        }
        for _ in 0..3 {
            let p = c + rng.vec3(scale * 0.1);
            pos.extend([p.x, p.y, p.z]);
        }
    }
    let n = pos.len() as u32 / 3;
    cases.push(("nested clusters", mesh_scene(pos, (0..n).collect())));
    // Two million copies of one triangle (no split separates them: median splits all the way
    // down), at the near end of an exponential chain.
    let mut pos = vec![0.0, -0.5, -0.5, 0.0, 0.5, -0.5, 0.0, 0.0, 0.5];
    exponential_chain(400, &mut pos);
    let n = pos.len() as u32 / 3;
    let mut idx: Vec<u32> = (0..n).collect();
    for _ in 0..2_000_000 {
        idx.extend([0, 1, 2]);
    }
    cases.push(("duplicates", mesh_scene(pos, idx)));

    let mut deepest = 0;
    for (name, scene) in &cases {
        let bvh = NativeAccel::build(scene).unwrap();
        let levels = interior_levels(&bvh.triangles);
        assert!(levels <= MAX_INTERIOR_LEVELS, "{name}: {levels} levels");
        deepest = deepest.max(levels);
        // Rays from all over at the geometry, with both queries, against brute force.
        let mut rays = vec![Ray::new(Vec3::new(-1.0, 0.01, 0.02), Vec3::X)];
        // (Fewer for the big case: brute force there is two million tests a ray.)
        let count = if scene.triangle_count() > 100_000 { 40 } else { 300 };
        for _ in 0..count {
            rays.push(Ray::new(rng.vec3(4.0), rng.vec3(2.0)));
            rays.push(Ray::new(rng.vec3(0.01), rng.vec3(2.0)));
        }
        for ray in rays {
            let want = brute_force(scene, &ray);
            let got = bvh.intersect(&ray, 0.0, f32::INFINITY);
            assert_eq!(want.map(|w| w.2), got.map(|h| h.t), "{name}: {ray:?}");
            assert_eq!(bvh.occluded(&ray, 0.0, f32::INFINITY), want.is_some(), "{name}");
        }
    }
    assert!(deepest > 20, "the inputs should make deep trees, got {deepest} levels");
}
