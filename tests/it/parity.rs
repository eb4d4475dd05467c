//! Embree and the native BVH give the same answers: on every scene's primary rays, from inside
//! spheres, parallel to planes, and for shadow rays.
#![cfg(feature = "embree")]

use crate::common;

use common::{load, scene_files, Rng};
use glam::Vec3;
use whitted::accel::{self, Accel, Backend};
use whitted::geometry::Ray;
use whitted::scene::{Light, Scene, Shape};
use whitted::tools::validate::{compare_backends, primary_rays, same_t};

/// At least 99.9% agreement, and every disagreement explained by a tie or an edge.
fn assert_parity(path: &std::path::Path, r: &whitted::tools::validate::ParityReport) {
    assert!(
        r.agreement() >= 0.999,
        "{}: agreement {}",
        path.display(),
        r.agreement()
    );
    let worst = &r.mismatches[..r.mismatches.len().min(5)];
    assert!(
        r.mismatches.is_empty(),
        "{}: unexplained disagreements {worst:#?}",
        path.display()
    );
}

fn both(scene: &Scene) -> (Box<dyn Accel + '_>, Box<dyn Accel + '_>) {
    (
        accel::build(scene, Backend::Embree).unwrap(),
        accel::build(scene, Backend::Native).unwrap(),
    )
}

#[test]
fn primary_rays_agree_on_every_scene() {
    for path in scene_files() {
        let scene = load(&path);
        let (e, n) = both(&scene);
        let rays = primary_rays(&scene);
        let r = compare_backends(&scene, e.as_ref(), n.as_ref(), &rays);
        println!(
            "{}: {} rays, agree {:.5}, ties {}, edges {}, unexplained {}",
            path.display(),
            r.rays,
            r.agreement(),
            r.ties,
            r.edges,
            r.mismatches.len()
        );
        assert_parity(&path, &r);
        assert!(
            r.occlusion_mismatches.is_empty(),
            "{}: occlusion {:#?}",
            path.display(),
            r.occlusion_mismatches
        );
    }
}

#[test]
fn rays_from_inside_spheres_hit_the_sphere_at_its_radius() {
    for path in scene_files() {
        let scene = load(&path);
        let (e, n) = both(&scene);
        let mut rng = Rng::new(7);
        for (gid, o) in scene.objects.iter().enumerate() {
            let Shape::Sphere(s) = &o.shape else { continue };
            for _ in 0..500 {
                let start = s.center + 0.3 * s.radius * rng.unit_vector();
                let ray = rng.ray_from(start);
                let he = e
                    .intersect(&ray, 0.0, f32::INFINITY)
                    .expect("embree: a ray from inside must hit");
                let hn = n
                    .intersect(&ray, 0.0, f32::INFINITY)
                    .expect("native: a ray from inside must hit");
                assert_eq!((he.geom_id, hn.geom_id), (gid as u32, gid as u32));
                assert!(same_t(he.t, hn.t), "{} vs {}", he.t, hn.t);
                assert!((ray.at(hn.t).distance(s.center) - s.radius).abs() < 1e-4 * s.radius);
                // The outward normal points along the ray when leaving.
                assert!(he.ng.dot(ray.dir) > 0.0 && hn.ng.dot(ray.dir) > 0.0);
            }
        }
    }
}

#[test]
fn rays_parallel_to_a_plane_miss_it_in_both_backends() {
    let scene = load(&common::repo().join("scenes/default.toml"));
    let (e, n) = both(&scene);
    let mut rng = Rng::new(11);
    for (gid, o) in scene.objects.iter().enumerate() {
        let Shape::Plane(p) = &o.shape else { continue };
        let (t1, t2) = (p.normal.any_orthonormal_pair().0, p.normal.any_orthonormal_pair().1);
        for _ in 0..2000 {
            let a = rng.range(0.0, std::f32::consts::TAU);
            let dir = a.cos() * t1 + a.sin() * t2;
            // Above the plane, far from everything else so nothing else interferes.
            let origin = -p.d * p.normal + p.normal * rng.range(1e-3, 0.5) + 50.0 * dir;
            let ray = Ray::new(origin, dir);
            for acc in [&e, &n] {
                let h = acc.intersect(&ray, 0.0, f32::INFINITY);
                assert!(
                    h.is_none_or(|h| h.geom_id != gid as u32),
                    "{:?} hit the plane it runs parallel to",
                    acc.backend()
                );
            }
        }
    }
}

#[test]
fn shadow_rays_agree() {
    for path in scene_files() {
        let scene = load(&path);
        let (e, n) = both(&scene);
        let s = &scene.settings;
        let cam = scene.camera().rays(s.width, s.height);
        let (mut total, mut agree) = (0usize, 0usize);
        for y in (0..s.height).step_by(3) {
            for x in (0..s.width).step_by(3) {
                let ray = cam.ray(x as f32 + 0.5, y as f32 + 0.5);
                let Some(hit) = n.intersect(&ray, 0.0, f32::INFINITY) else {
                    continue;
                };
                let unit = hit.normal();
                let ng = if unit.dot(ray.dir) < 0.0 { unit } else { -unit };
                let p = scene.hit_point(&ray, &hit).spawn(ng, ng);
                for light in &scene.lights {
                    let (shadow, dist) = light.shadow_ray(p);
                    total += 1;
                    if e.occluded(&shadow, 0.0, dist) == n.occluded(&shadow, 0.0, dist) {
                        agree += 1;
                    }
                    if let Light::Point { .. } = light {
                        // Segment end inside the range: a light never occludes itself.
                        assert!(dist.is_finite());
                    }
                }
            }
        }
        let share = agree as f64 / total.max(1) as f64;
        println!("{}: {total} shadow rays, agreement {share:.5}", path.display());
        assert!(share >= 0.999, "{}: shadow agreement {share}", path.display());
    }
}

#[test]
fn random_rays_through_the_scene_agree() {
    for path in scene_files() {
        let scene = load(&path);
        let (e, n) = both(&scene);
        let b = scene.geometry_bounds();
        let mut rng = Rng::new(3);
        let rays: Vec<Ray> = (0..20_000)
            .map(|_| {
                let o = Vec3::new(
                    rng.range(b.min.x, b.max.x),
                    rng.range(b.min.y, b.max.y),
                    rng.range(b.min.z, b.max.z),
                );
                rng.ray_from(o)
            })
            .collect();
        let r = compare_backends(&scene, e.as_ref(), n.as_ref(), &rays);
        assert_parity(&path, &r);
    }
}

#[test]
fn embree_is_version_4() {
    let dev = whitted::accel::embree::Device::new("verbose=0").unwrap();
    assert!(dev.version() >= 40000, "Embree {}", dev.version());
}

#[test]
fn both_backends_render_the_same_picture() {
    use whitted::render::{render, RenderOptions};
    for path in scene_files() {
        let scene = load(&path);
        let (e, n) = both(&scene);
        let opts = RenderOptions::default();
        let (fe, _) = render(&scene, e.as_ref(), &opts).unwrap();
        let (fn_, _) = render(&scene, n.as_ref(), &opts).unwrap();
        let psnr = fe.psnr(&fn_).unwrap();
        println!("{}: PSNR embree vs native {psnr:.1} dB", path.display());
        assert!(psnr >= 50.0, "{}: PSNR {psnr}", path.display());
    }
}

/// A scene over an OBJ written from `obj`, seen from `eye` looking at the origin.
fn obj_scene(name: &str, obj: &str, eye: &str) -> Scene {
    let dir = common::scratch("parity");
    std::fs::write(dir.join(format!("{name}.obj")), obj).unwrap();
    let toml = format!(
        "[camera]\nposition = {eye}\nlook_at = [0, 0, 0]\n[render]\nwidth = 64\nheight = 48\n\
         [[lights]]\nkind = \"point\"\nposition = [1, 3, 2]\nintensity = 1\n\
         [[objects]]\nkind = \"mesh\"\npath = \"{name}.obj\"\n"
    );
    Scene::from_toml_str(&toml, &dir).unwrap()
}

#[test]
fn validate_explains_coplanar_faces_and_still_catches_a_real_fault() {
    use whitted::tools::validate::validate;
    // Two coplanar quads over each other (an exporter's doubled faces) seen from close by.
    let quad = |z: f32, k: u32| {
        format!(
            "v -2 -2 {z}\nv 2 -2 {z}\nv 2 2 {z}\nv -2 2 {z}\nf {} {} {}\nf {} {} {}\n",
            k + 1,
            k + 2,
            k + 3,
            k + 1,
            k + 3,
            k + 4
        )
    };
    let doubled = obj_scene(
        "doubled",
        &format!("o a\n{}o b\n{}", quad(0.0, 0), quad(0.0, 4)),
        "[0.3, 0.2, 0.0003]",
    );
    let (e, n) = both(&doubled);
    let report = validate("doubled", &doubled, e.as_ref(), n.as_ref(), 3000);
    let primary = &report.families["primary"];
    assert!(report.passed, "{:?}", report.families);
    assert_eq!(primary.unexplained, 0);

    // The same quad, with one of its triangles moved in the native backend only: a fault.
    let good = obj_scene("good", &quad(0.0, 0), "[0.5, 0.4, 3]");
    let shifted = quad(0.0, 0).replacen("v 2 2 0", "v 2 2 0.05", 1);
    let bad = obj_scene("bad", &shifted, "[0.5, 0.4, 3]");
    let e = accel::build(&good, Backend::Embree).unwrap();
    let n = accel::build(&bad, Backend::Native).unwrap();
    let report = validate("fault", &good, e.as_ref(), n.as_ref(), 3000);
    assert!(
        !report.passed,
        "a moved triangle must fail validation: {:?}",
        report.families
    );
    assert!(report.families["primary"].unexplained > 0);
    // The image comparison counts every pixel: the moved triangle's pixels are in the PSNR and
    // reported as differing and unexplained, not left out.
    let px = &report.pixels;
    assert!(px.total > 2000, "{px:?}");
    assert!(px.differing > 0 && px.unexplained > 0, "{px:?}");
    assert_eq!(px.differing, px.ties + px.explained + px.unexplained + px.unchecked);
    assert!(
        px.agreement < 1.0 && report.psnr_db.is_finite(),
        "{px:?} {}",
        report.psnr_db
    );
}

#[test]
fn a_hit_at_the_origin_against_one_beyond_it_is_a_precision_case() {
    use whitted::geometry::Hit;
    use whitted::tools::validate::{compare_hits, Verdict};
    // A ray that starts on the quad: one backend counts the quad at t = 0, the other the
    // surface beyond. Hits at different distances both away from the origin stay a mismatch.
    let scene = obj_scene("origin", "v -2 -2 0\nv 2 -2 0\nv 2 2 0\nf 1 2 3\n", "[0.5, 0.4, 3]");
    let ray = Ray::new(Vec3::new(1.0, -0.5, 0.0), Vec3::new(0.0, 0.0, 1.0));
    let hit = |t: f32| Hit {
        t,
        geom_id: 0,
        prim_id: 0,
        u: 0.3,
        v: 0.3,
        ng: Vec3::Z,
    };
    let other = |t: f32| Hit { geom_id: 1, ..hit(t) };
    assert_eq!(
        compare_hits(&scene, &ray, Some(&hit(0.0)), Some(&other(5.0))),
        Verdict::Precision
    );
    assert_eq!(
        compare_hits(&scene, &ray, Some(&other(5.0)), Some(&hit(1e-7))),
        Verdict::Precision
    );
    assert_eq!(
        compare_hits(&scene, &ray, Some(&hit(0.5)), Some(&other(5.0))),
        Verdict::Mismatch
    );
}
