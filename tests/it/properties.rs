//! Property tests that would catch a real bug in either backend: random triangle soups, spheres
//! and planes traced by random rays through both backends; the sphere quadratic against an
//! independent (geometric) formulation; watertightness of a closed mesh at its shared edges and
//! vertices; rays that start on a surface; scenes at 1e5 and 1e-3 scale.

use crate::common;

use glam::{DVec3, Vec3};
use proptest::prelude::*;
use whitted::accel::{self, Accel, Backend};
use whitted::geometry::{ErrorBoundedPoint, Plane, Ray, Sphere};
use whitted::scene::{Material, Mesh, Object, Scene, Shape};
use whitted::tools::validate::{compare_hits, same_t, Verdict};

fn vec3(r: f32) -> impl Strategy<Value = Vec3> {
    (-r..r, -r..r, -r..r).prop_map(|(x, y, z)| Vec3::new(x, y, z))
}

fn direction() -> impl Strategy<Value = Vec3> {
    vec3(1.0)
        .prop_filter("non-zero", |v| v.length() > 1e-3)
        .prop_map(|v| v.normalize())
}

/// A scene of a triangle soup, spheres and planes, scaled by `scale`.
fn soup_scene(tris: &[(Vec3, Vec3, Vec3)], spheres: &[(Vec3, f32)], planes: &[(Vec3, Vec3)], scale: f32) -> Scene {
    let mut scene = Scene {
        materials: vec![Material::default_grey()],
        ..Default::default()
    };
    if !tris.is_empty() {
        let pos: Vec<f32> = tris
            .iter()
            .flat_map(|(a, b, c)| [*a, *b, *c])
            .flat_map(|v| (v * scale).to_array())
            .collect();
        let idx: Vec<u32> = (0..3 * tris.len() as u32).collect();
        let (mesh, _) = Mesh::new("soup", pos, vec![], idx).unwrap();
        if mesh.triangle_count() > 0 {
            scene.objects.push(Object {
                shape: Shape::Mesh(mesh),
                material: 0,
            });
        }
    }
    for (c, r) in spheres {
        scene.objects.push(Object {
            shape: Shape::Sphere(Sphere::new(*c * scale, r * scale)),
            material: 0,
        });
    }
    for (n, p) in planes {
        scene.objects.push(Object {
            shape: Shape::Plane(Plane::new(*n, *p * scale)),
            material: 0,
        });
    }
    scene.camera = Some(whitted::scene::Camera {
        position: Vec3::splat(10.0 * scale),
        look_at: Vec3::ZERO,
        up: Vec3::Y,
        fov: 40.0,
    });
    scene.finish().unwrap();
    scene
}

fn backends(scene: &Scene) -> Vec<Box<dyn Accel + '_>> {
    Backend::available()
        .into_iter()
        .map(|b| accel::build(scene, b).unwrap())
        .collect()
}

fn check_parity(scene: &Scene, rays: &[Ray]) -> Result<(), TestCaseError> {
    let accs = backends(scene);
    if accs.len() < 2 {
        return Ok(());
    }
    let (a, b) = (&accs[0], &accs[1]);
    for ray in rays {
        let (ha, hb) = (
            a.intersect(ray, 0.0, f32::INFINITY),
            b.intersect(ray, 0.0, f32::INFINITY),
        );
        let v = compare_hits(scene, ray, ha.as_ref(), hb.as_ref());
        prop_assert!(v != Verdict::Mismatch, "ray {:?}: embree {:?} native {:?}", ray, ha, hb);
        if v == Verdict::Agree {
            let t_max = ha.map_or(1e6, |h| h.t * 0.999);
            prop_assert_eq!(
                a.occluded(ray, 0.0, t_max),
                b.occluded(ray, 0.0, t_max),
                "occluded before the hit, ray {:?}",
                ray
            );
            let far = ha.map_or(1e6, |h| h.t * 1.001);
            prop_assert_eq!(
                a.occluded(ray, 0.0, far),
                b.occluded(ray, 0.0, far),
                "occluded past the hit, ray {:?}",
                ray
            );
        }
    }
    Ok(())
}

/// Triangles, spheres (centre, radius) and planes (normal, point).
type SceneParts = (Vec<(Vec3, Vec3, Vec3)>, Vec<(Vec3, f32)>, Vec<(Vec3, Vec3)>);

fn scene_strategy() -> impl Strategy<Value = SceneParts> {
    let tri = (vec3(5.0), vec3(1.5), vec3(1.5)).prop_map(|(c, d1, d2)| (c, c + d1, c + d2));
    (
        prop::collection::vec(tri, 0..120),
        prop::collection::vec((vec3(5.0), 0.05f32..2.0), 0..6),
        prop::collection::vec((direction(), vec3(5.0)), 0..2),
    )
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 48, ..ProptestConfig::default() })]

    #[test]
    fn random_scenes_and_rays_agree((tris, spheres, planes) in scene_strategy(),
                                    rays in prop::collection::vec((vec3(8.0), direction()), 64)) {
        let scene = soup_scene(&tris, &spheres, &planes, 1.0);
        let rays: Vec<Ray> = rays.into_iter().map(|(o, d)| Ray::new(o, d)).collect();
        check_parity(&scene, &rays)?;
    }

    #[test]
    fn huge_and_tiny_scenes_agree((tris, spheres, planes) in scene_strategy(),
                                  rays in prop::collection::vec((vec3(8.0), direction()), 32),
                                  huge in any::<bool>()) {
        let scale = if huge { 2e4 } else { 2e-4 }; // coordinates around 1e5 and 1e-3
        let scene = soup_scene(&tris, &spheres, &planes, scale);
        let rays: Vec<Ray> = rays.into_iter().map(|(o, d)| Ray::new(o * scale, d)).collect();
        check_parity(&scene, &rays)?;
    }

    #[test]
    fn sphere_quadratic_matches_the_geometric_solution(c in vec3(100.0), r in 0.01f32..50.0,
                                                       o in vec3(200.0), d in direction()) {
        // Geometric method in f64: project the centre onto the ray, then Pythagoras.
        let (c64, o64, d64) = (c.as_dvec3(), o.as_dvec3(), d.as_dvec3());
        let tc = (c64 - o64).dot(d64);
        let d2 = (c64 - o64).length_squared() - tc * tc;
        let r64 = r as f64;
        let want = if d2 > r64 * r64 { None } else {
            let h = (r64 * r64 - d2).sqrt();
            [tc - h, tc + h].into_iter().find(|t| *t > 1e-3 * r64.max(1.0))
        };
        let got = Sphere::new(c, r).intersect(&Ray::new(o, d), 0.0, f32::INFINITY);
        let margin = (r64 * r64 - d2).abs() / (r64 * r64);
        match (want, got) {
            (Some(w), Some(g)) => prop_assert!((w - g as f64).abs() <= 1e-4 * w.abs().max(r64), "want {w} got {g}"),
            (None, None) => {}
            // Only a near-tangent ray (or a root at the origin) may differ in whether it hits.
            _ => prop_assert!(margin < 1e-3 || tc.abs() < 1e-2 * r64, "want {want:?} got {got:?}, margin {margin}"),
        }
    }
}

/// A closed mesh: the bumpy sphere (shared edges and vertices everywhere).
fn closed_mesh_scene() -> Scene {
    let mut scene =
        whitted::tools::generate::scene_of(vec![whitted::tools::generate::torus("closed", 1.0, 0.4, 48, 24)]);
    scene.finish().unwrap();
    scene
}

#[test]
fn rays_at_shared_edges_and_vertices_never_slip_through() {
    let scene = closed_mesh_scene();
    let Shape::Mesh(mesh) = &scene.objects[0].shape else {
        unreachable!()
    };
    let accs = backends(&scene);
    let mut rng = common::Rng::new(5);
    let mut targets = Vec::new();
    for t in 0..mesh.triangle_count() as u32 {
        let [a, b, c] = mesh.triangle(t);
        let n = mesh.geometric_normal(t);
        let s = rng.next_f32();
        // A vertex, an edge midpoint, and a point anywhere along an edge.
        for (kind, target) in [("vertex", a), ("edge", 0.5 * (a + b)), ("edge", b + s * (c - b))] {
            // From outside, roughly along the surface normal, so the ray crosses the surface
            // (at a silhouette a ray may only graze an edge, and then missing is right).
            let dir = -(n + 0.4 * rng.unit_vector()).normalize();
            targets.push((kind, target, dir));
        }
    }
    let mut slipped = Vec::new();
    for acc in &accs {
        acc.prepare_thread();
        let (mut at_vertices, mut at_edges) = (0, 0);
        for (kind, target, dir) in &targets {
            let origin = *target - 2.0 * *dir;
            match acc.intersect(&Ray::new(origin, *dir), 0.0, 10.0) {
                Some(h) if h.t <= 2.0 * (1.0 + 1e-4) => {}
                other => {
                    if *kind == "vertex" {
                        at_vertices += 1;
                    } else {
                        at_edges += 1;
                    }
                    eprintln!(
                        "{:?}: {kind} target {target:?} from {origin:?}: {other:?}",
                        acc.backend()
                    );
                }
            }
        }
        slipped.push((acc.backend(), at_vertices, at_edges));
    }
    println!(
        "slipped through (backend, at vertices, at edges) of {} rays: {slipped:?}",
        targets.len()
    );
    for (backend, at_vertices, at_edges) in slipped {
        match backend {
            Backend::Native => assert_eq!((at_vertices, at_edges), (0, 0), "the native test must be watertight"),
            // Embree's robust mode is known to let rays through exactly at vertices
            // (RenderKit/embree issues 174 and 181, open); at edges it must hold.
            Backend::Embree => {
                assert_eq!(at_edges, 0, "Embree slipped through shared edges");
                assert!(
                    at_vertices * 100 <= targets.len() / 3,
                    "Embree slipped through {at_vertices} vertices"
                );
            }
        }
    }
}

#[test]
fn rays_leaving_a_surface_do_not_hit_it_again() {
    let scene = closed_mesh_scene();
    let Shape::Mesh(mesh) = &scene.objects[0].shape else {
        unreachable!()
    };
    let accs = backends(&scene);
    let mut rng = common::Rng::new(9);
    for acc in &accs {
        acc.prepare_thread();
        for t in (0..mesh.triangle_count() as u32).step_by(3) {
            let [a, b, c] = mesh.triangle(t);
            let (u, v) = (rng.range(0.05, 0.45), rng.range(0.05, 0.45));
            let p = ErrorBoundedPoint::on_triangle([a, b, c], [1.0 - u - v, u, v]);
            let n = mesh.geometric_normal(t);
            // Outwards from the outside of a closed, star-shaped surface: nothing to hit... except
            // the bumps; but never the triangle the ray leaves.
            let mut d = rng.unit_vector();
            if d.dot(n) < 0.0 {
                d = -d;
            }
            let ray = Ray::new(p.spawn(n, d), d);
            if let Some(h) = acc.intersect(&ray, 0.0, f32::INFINITY) {
                assert!(
                    !(h.prim_id == t && h.t < 1e-3),
                    "{:?}: self-hit on triangle {t} at t = {}",
                    acc.backend(),
                    h.t
                );
            }
            // Inwards: the first hit is on the far side, not the triangle itself.
            let inward = Ray::new(p.spawn(n, -d), -d);
            let h = acc
                .intersect(&inward, 0.0, f32::INFINITY)
                .expect("a ray into a closed mesh hits it");
            assert!(h.prim_id != t || h.t > 1e-3, "{:?}: self-hit going in", acc.backend());
        }
    }
}

#[test]
fn hits_and_t_agree_with_analytic_spheres_at_every_scale() {
    for scale in [1e-3f32, 1.0, 1e5] {
        let scene = soup_scene(&[], &[(Vec3::ZERO, 1.0)], &[], scale);
        for acc in backends(&scene) {
            acc.prepare_thread();
            let ray = Ray::new(Vec3::new(0.0, 0.0, 5.0 * scale), -Vec3::Z);
            let h = acc.intersect(&ray, 0.0, f32::INFINITY).unwrap();
            assert!(
                same_t(h.t, 4.0 * scale),
                "{:?} at scale {scale}: t = {}",
                acc.backend(),
                h.t
            );
            let exact = DVec3::new(0.0, 0.0, 1.0);
            assert!((h.normal().as_dvec3() - exact).length() < 1e-4);
        }
    }
}
