//! Instancing: a mesh file placed more than once is loaded once, and its placements (rotated,
//! scaled, mirrored, with their own materials, with alpha cut-outs) answer every query as
//! copies of the mesh placed the same way would, in both backends; placements files; the
//! memory estimate and its refusal.

use crate::common;

use common::Rng;
use glam::Vec3;
use std::path::{Path, PathBuf};
use whitted::accel::{self, Backend};
use whitted::geometry::{Hit, Ray};
use whitted::render::SurfacePoint;
use whitted::scene::{Scene, Shape};
use whitted::tools::validate::{same_t, t_error_bound};

fn dir(name: &str) -> PathBuf {
    let d = common::scratch("instancing").join(name);
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// Placements as scene-file keys: a rotation, a mirror with a non-uniform scale, a matrix.
const PLACEMENTS: [&str; 4] = [
    "translate = [-2.5, 0.5, 0]\nrotate = [60, 0, 0]",
    "scale = [-1, 1.3, 0.7]\nrotate = [0, 30, 20]\ntranslate = [0.3, 0.6, 0]\nmaterial = \"red\"",
    "transform = [[0.8, 0.3, 0, 2.5], [0, 0.8, 0.2, 0.5], [0.1, 0, -0.9, 0], [0, 0, 0, 1]]",
    "scale = 0.5\ntranslate = [0, 2.0, -1]",
];

/// A scene placing `mesh` (a file in `d`) as `PLACEMENTS`; with `copies`, each placement
/// names its own copy of the file, so nothing is shared.
fn placed(d: &Path, mesh: &str, copies: bool) -> Scene {
    let mut text = String::from(
        "[camera]\nposition = [0, 3, 9]\nlook_at = [0, 0.5, 0]\n\n[materials.red]\nkd = [0.8, 0.1, 0.1]\n\n\
         [[objects]]\nkind = \"plane\"\nnormal = [0, 1, 0]\npoint = [0, -0.6, 0]\n",
    );
    for (k, p) in PLACEMENTS.iter().enumerate() {
        let path = if copies {
            let (stem, ext) = mesh.rsplit_once('.').unwrap();
            let copy = format!("{stem}_copy{k}.{ext}");
            std::fs::copy(d.join(mesh), d.join(&copy)).unwrap();
            copy
        } else {
            mesh.to_string()
        };
        text += &format!("\n[[objects]]\nkind = \"mesh\"\npath = \"{path}\"\n{p}\n");
    }
    Scene::from_toml_str(&text, d).unwrap()
}

/// A torus with normals and texture coordinates, written by the project's generator.
fn torus(d: &Path) -> &'static str {
    let status = std::process::Command::new(env!("CARGO_BIN_EXE_whitted"))
        .args(["generate", "torus", "--triangles", "3000", "--uvs", "-o"])
        .arg(d.join("torus.obj"))
        .status()
        .unwrap();
    assert!(status.success());
    "torus.obj"
}

fn rays_at(scene: &Scene, n: usize, seed: u64) -> Vec<Ray> {
    let b = scene.geometry_bounds();
    let mut rng = Rng::new(seed);
    (0..n)
        .map(|_| {
            // From a box around everything towards a point inside the meshes' bounds.
            let target = Vec3::new(
                rng.range(b.min.x, b.max.x),
                rng.range(b.min.y, b.max.y),
                rng.range(b.min.z, b.max.z),
            );
            let origin = b.center() + 1.5 * b.diagonal() * rng.unit_vector();
            Ray::new(origin, target - origin)
        })
        .collect()
}

/// Two answers to one ray the same: the same object and triangle at the same distance, the
/// same geometric normal direction, and the same shading record.
fn same_answer(ray: &Ray, sa: &Scene, a: Option<&Hit>, sb: &Scene, b: Option<&Hit>) -> Result<(), String> {
    match (a, b) {
        (None, None) => Ok(()),
        (Some(x), Some(y)) => {
            let t_ok = same_t(x.t, y.t) || (x.t - y.t).abs() <= t_error_bound(ray, x.t.max(y.t));
            if x.geom_id != y.geom_id || x.prim_id != y.prim_id || !t_ok {
                return Err(format!("{x:?} vs {y:?}"));
            }
            if x.normal().dot(y.normal()) < 0.9999 {
                return Err(format!("normals {:?} vs {:?}", x.normal(), y.normal()));
            }
            let (p, q) = (SurfacePoint::new(sa, ray, x), SurfacePoint::new(sb, ray, y));
            if p.ns.dot(q.ns) < 0.9999 || p.front != q.front {
                return Err(format!("shading {:?}/{} vs {:?}/{}", p.ns, p.front, q.ns, q.front));
            }
            if p.material.name != q.material.name {
                return Err(format!("materials {} vs {}", p.material.name, q.material.name));
            }
            Ok(())
        }
        _ => Err(format!("{a:?} vs {b:?}")),
    }
}

/// Whether a hit lies within rounding of a triangle's edge or grazes it, where two correct
/// tests may differ.
fn marginal(ray: &Ray, h: Option<&Hit>) -> bool {
    h.is_some_and(|h| {
        let w = 1.0 - h.u - h.v;
        h.u.min(h.v).min(w) < 1e-4 || (h.normal().dot(ray.dir.normalize())).abs() < 1e-3
    })
}

#[test]
fn a_file_placed_more_than_once_is_loaded_once_and_a_single_placement_stays_a_mesh() {
    let d = dir("shared");
    let mesh = torus(&d);
    let shared = placed(&d, mesh, false);
    assert_eq!(shared.prototypes.len(), 1);
    assert_eq!(shared.count(|s| matches!(s, Shape::Instance(_))), PLACEMENTS.len());
    assert_eq!(
        shared.triangle_count(),
        PLACEMENTS.len() * shared.unique_triangle_count()
    );
    let copies = placed(&d, mesh, true);
    assert!(copies.prototypes.is_empty());
    assert_eq!(copies.count(|s| matches!(s, Shape::Mesh(_))), PLACEMENTS.len());
    assert_eq!(copies.triangle_count(), shared.triangle_count());
    // The bounds agree (the instances' boxes hold the placed vertices).
    let (a, b) = (shared.geometry_bounds(), copies.geometry_bounds());
    assert!(a.min.cmple(b.min + 1e-4).all() && a.max.cmpge(b.max - 1e-4).all());
}

#[test]
fn instances_answer_as_copies_placed_the_same_way_in_both_backends() {
    let d = dir("copies");
    let mesh = torus(&d);
    answers_as_copies(&d, mesh);
}

/// A file of several parts (each its own material, so its own object and prototype) placed
/// many times: the native backend traces each placement's parts as one instance, and its hits
/// must still name each part's own object.
#[test]
fn a_file_of_several_parts_placed_many_times_answers_as_copies_in_both_backends() {
    let d = dir("parts");
    let torus = std::fs::read_to_string(d.join(torus(&d))).unwrap();
    std::fs::write(
        d.join("parts.mtl"),
        "newmtl a\nKd 0.8 0.8 0.8\nnewmtl b\nKd 0.2 0.4 0.9\n",
    )
    .unwrap();
    // The torus, then a quad through its hole and a triangle across it, in another material.
    let extra = "usemtl b\nv -1.5 -0.2 -1.5\nv 1.5 -0.2 -1.5\nv 1.5 0.2 1.5\nv -1.5 0.2 1.5\nf -4 -3 -2 -1\n\
                 v -2 0.5 0\nv 2 0.5 0\nv 0 0.5 2\nf -3 -2 -1\n";
    std::fs::write(
        d.join("parts.obj"),
        format!("mtllib parts.mtl\nusemtl a\n{torus}\n{extra}"),
    )
    .unwrap();
    let scene = placed(&d, "parts.obj", false);
    let parts = scene
        .objects
        .iter()
        .filter(|o| matches!(o.shape, Shape::Instance(_)))
        .count();
    assert_eq!(parts, 2 * PLACEMENTS.len(), "two parts per placement");
    answers_as_copies(&d, "parts.obj");
}

/// `mesh` placed as `PLACEMENTS`, shared and as copies, answers alike in each backend.
fn answers_as_copies(d: &Path, mesh: &str) {
    let (shared, copies) = (placed(d, mesh, false), placed(d, mesh, true));
    let rays = rays_at(&shared, 20_000, 7);
    for backend in Backend::available() {
        let (a, b) = (
            accel::build(&shared, backend).unwrap(),
            accel::build(&copies, backend).unwrap(),
        );
        let (mut hits, mut unexplained) = (0, Vec::new());
        for ray in &rays {
            let (x, y) = (
                a.intersect(ray, 0.0, f32::INFINITY),
                b.intersect(ray, 0.0, f32::INFINITY),
            );
            hits += x.is_some() as usize;
            if let Err(e) = same_answer(ray, &shared, x.as_ref(), &copies, y.as_ref()) {
                if !(marginal(ray, x.as_ref()) || marginal(ray, y.as_ref())) {
                    unexplained.push(e);
                }
            }
            // Shadow queries, to the first hit's distance and beyond it.
            let t = x.map_or(1e3, |h| h.t);
            for t_max in [0.5 * t, 2.0 * t] {
                if a.occluded(ray, 0.0, t_max) != b.occluded(ray, 0.0, t_max) && !marginal(ray, x.as_ref()) {
                    unexplained.push(format!("occluded to {t_max}: {ray:?}"));
                }
            }
        }
        assert!(hits > rays.len() / 4, "{backend}: only {hits} hits");
        assert!(
            unexplained.len() <= rays.len() / 2000,
            "{backend}: {} differ: {:#?}",
            unexplained.len(),
            &unexplained[..unexplained.len().min(5)]
        );
        // Packets of primary-like rays, as the renderer traces them.
        let mut packet = Vec::new();
        a.intersect_coherent(&rays[..64], &mut packet);
        for (ray, h) in rays[..64].iter().zip(&packet) {
            let single = a.intersect(ray, 0.0, f32::INFINITY);
            assert_eq!(
                h.map(|h| (h.geom_id, h.prim_id)),
                single.map(|h| (h.geom_id, h.prim_id))
            );
        }
    }
}

#[test]
#[cfg(feature = "embree")]
fn embree_and_native_agree_on_instances_and_on_rays_grazing_their_boundaries() {
    let d = dir("parity");
    let mesh = torus(&d);
    let scene = placed(&d, mesh, false);
    use whitted::tools::validate::compare_backends;
    let (e, n) = (
        accel::build(&scene, Backend::Embree).unwrap(),
        accel::build(&scene, Backend::Native).unwrap(),
    );
    let mut rays = rays_at(&scene, 20_000, 11);
    // Rays along the faces and edges of each instance's world box, and through its corners.
    let mut rng = Rng::new(5);
    for o in &scene.objects {
        let Shape::Instance(i) = &o.shape else { continue };
        let b = scene.instance_bounds(i);
        for _ in 0..500 {
            let corner = Vec3::new(
                if rng.next_f32() < 0.5 { b.min.x } else { b.max.x },
                if rng.next_f32() < 0.5 { b.min.y } else { b.max.y },
                rng.range(b.min.z, b.max.z),
            );
            let origin = corner + 20.0 * rng.unit_vector();
            rays.push(Ray::new(origin, corner - origin));
            rays.push(Ray::new(corner - 5.0 * Vec3::X, Vec3::X));
        }
    }
    let r = compare_backends(&scene, e.as_ref(), n.as_ref(), &rays);
    assert!(r.agreement() >= 0.999, "agreement {}", r.agreement());
    assert!(
        r.mismatches.is_empty(),
        "{:#?}",
        &r.mismatches[..r.mismatches.len().min(5)]
    );
    assert!(r.occlusion_mismatches.is_empty(), "{:#?}", r.occlusion_mismatches);
}

/// A 2 x 1 quad in z = 0 whose left half is a hole (`map_d`), and a backdrop file.
fn cutout_assets(d: &Path) {
    image::save_buffer(d.join("mask.png"), &[0, 255], 2, 1, image::ExtendedColorType::L8).unwrap();
    std::fs::write(d.join("q.mtl"), "newmtl m\nKd 1 1 1\nmap_d -clamp on mask.png\n").unwrap();
    std::fs::write(
        d.join("q.obj"),
        "mtllib q.mtl\no quad\nusemtl m\nv 0 0 0\nv 2 0 0\nv 2 1 0\nv 0 1 0\nvt 0 0\nvt 1 0\nvt 1 1\nvt 0 1\n\
         f 1/1 2/2 3/3 4/4\n",
    )
    .unwrap();
}

#[test]
fn cut_outs_hold_under_instances_with_each_instance_its_own_material() {
    let d = dir("cutout");
    cutout_assets(&d);
    // Object 0: the quad at z = 0 with its own (masked) material; object 1: the same quad at
    // z = -1 with a plain material, so solid everywhere; object 2: a mirrored, rotated copy at
    // z = -2 with the mask again.
    let text = "[camera]\nposition = [1, 0.5, 5]\nlook_at = [1, 0.5, 0]\n\n[materials.solid]\nkd = 0.5\n\n\
        [[objects]]\nkind = \"mesh\"\npath = \"q.obj\"\n\n\
        [[objects]]\nkind = \"mesh\"\npath = \"q.obj\"\ntranslate = [0, 0, -1]\nmaterial = \"solid\"\n\n\
        [[objects]]\nkind = \"mesh\"\npath = \"q.obj\"\nscale = [-1, 1, 1]\nrotate = [0, 0, 180]\ntranslate = [0, 1, -2]\n";
    let scene = Scene::from_toml_str(text, &d).unwrap();
    assert_eq!(scene.prototypes.len(), 1);
    assert!(scene.is_masked(0) && !scene.is_masked(1) && scene.is_masked(2));
    let down = |x: f32| Ray::new(Vec3::new(x, 0.5, 5.0), -Vec3::Z);
    let up = |x: f32| Ray::new(Vec3::new(x, 0.5, -3.0), Vec3::Z);
    for b in Backend::available() {
        let a = accel::build(&scene, b).unwrap();
        let first = |r: Ray| a.intersect(&r, 0.0, f32::INFINITY).map(|h| h.geom_id);
        assert_eq!(
            first(down(0.3)),
            Some(1),
            "{b}: through object 0's hole to the solid copy"
        );
        assert_eq!(first(down(1.7)), Some(0), "{b}: object 0's solid half");
        // The mirror and the half-turn about Z map x to x and y to 1 - y: the hole stays left.
        assert_eq!(first(up(0.3)), Some(1), "{b}: through object 2's hole from behind");
        assert_eq!(first(up(1.7)), Some(2), "{b}: object 2's solid half");
        // Shadow rays through the holes, as Embree's occlusion filter sees them under instances.
        let from_back = |x: f32| Ray::new(Vec3::new(x, 0.5, -1.5), Vec3::Z);
        assert!(
            !a.occluded(&Ray::new(Vec3::new(0.3, 0.5, -0.5), Vec3::Z), 0.0, 10.0),
            "{b}"
        );
        assert!(
            a.occluded(&Ray::new(Vec3::new(1.7, 0.5, -0.5), Vec3::Z), 0.0, 10.0),
            "{b}"
        );
        assert!(a.occluded(&from_back(0.3), 0.0, 10.0), "{b}: object 1 is solid");
        let behind = |x: f32| Ray::new(Vec3::new(x, 0.5, -3.0), Vec3::Z);
        assert!(a.occluded(&behind(1.7), 0.0, 1.5), "{b}: object 2's solid half");
        assert!(!a.occluded(&behind(0.3), 0.0, 1.9), "{b}: object 2's hole");
        assert!(a.occluded(&behind(0.3), 0.0, 2.5), "{b}: object 1 beyond it");
        assert!(a
            .intersect_shadow(&Ray::new(Vec3::new(0.3, 0.5, -0.5), Vec3::Z), 0.0, 10.0)
            .is_none());
        // Packets call the filter with eight lanes.
        let rays: Vec<Ray> = (0..16).map(|k| down(0.06 + 0.125 * k as f32)).collect();
        let mut hits = Vec::new();
        a.intersect_coherent(&rays, &mut hits);
        let ids: Vec<u32> = hits.iter().map(|h| h.unwrap().geom_id).collect();
        let want: Vec<u32> = rays.iter().map(|r| if r.origin.x < 1.0 { 1 } else { 0 }).collect();
        assert_eq!(ids, want, "{b}: packets");
    }
}

fn whitted(args: &[&str], env: &[(&str, &str)]) -> std::process::Output {
    let mut c = std::process::Command::new(env!("CARGO_BIN_EXE_whitted"));
    c.args(args);
    for (k, v) in env {
        c.env(k, v);
    }
    c.output().unwrap()
}

#[test]
fn placements_files_place_copies_and_bad_rows_name_their_line() {
    let d = dir("csv");
    let mesh = torus(&d);
    std::fs::write(
        d.join("p.csv"),
        "tx,ty,tz,rx,ry,rz,scale\n0,0,0,0,0,0,1\n3,0,0,0,90,0,0.5\n-3,0,0,90,0,0,2\n",
    )
    .unwrap();
    let scene_text = |csv: &str| {
        format!("[camera]\nposition = [0, 3, 12]\nlook_at = [0, 0, 0]\n\n[[objects]]\nkind = \"mesh\"\npath = \"{mesh}\"\nscale = 0.5\ninstances = \"{csv}\"\n")
    };
    let scene = Scene::from_toml_str(&scene_text("p.csv"), &d).unwrap();
    assert_eq!(scene.count(|s| matches!(s, Shape::Instance(_))), 3);
    // The object's own transform comes first, then the row's: row 2 scales by 0.5 * 0.5.
    let Shape::Instance(i) = &scene.objects[1].shape else {
        panic!()
    };
    let p = i.to_world.transform_point3(Vec3::new(1.0, 0.0, 0.0));
    assert!((p - Vec3::new(3.0, 0.0, -0.25)).length() < 1e-5, "{p:?}");
    std::fs::write(d.join("bad.csv"), "0,0,0,0,0,0,1\n1,2,3,0,0\n").unwrap();
    std::fs::write(d.join("bad.toml"), scene_text("bad.csv")).unwrap();
    let out = whitted(
        &[
            "render",
            d.join("bad.toml").to_str().unwrap(),
            "-o",
            d.join("bad.png").to_str().unwrap(),
        ],
        &[],
    );
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{err}");
    assert!(err.contains("bad.csv line 2: expected 7 values"), "{err}");
    assert!(!d.join("bad.png").exists());
    // A placements file that is not there, and instances of a mesh that fails to load.
    for (text, needle) in [
        (scene_text("missing.csv"), "missing.csv"),
        (scene_text("p.csv").replace(mesh, "nothing.obj"), "nothing.obj"),
    ] {
        std::fs::write(d.join("bad.toml"), text).unwrap();
        let out = whitted(&["info", d.join("bad.toml").to_str().unwrap()], &[]);
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{err}");
        assert!(err.contains(needle) && err.contains("line "), "{err}");
        assert!(!err.contains("panicked"), "{err}");
    }
}

#[test]
fn ten_million_instances_are_refused_with_the_memory_they_would_need() {
    let d = dir("huge");
    let mesh = torus(&d);
    // 100 objects of 100 000 rows each: ten million instances, sized before anything loads.
    let mut rows = String::from("tx,ty,tz,rx,ry,rz,scale\n");
    for k in 0..100_000 {
        rows += &format!("{},0,{},0,{},0,1\n", k % 1000, k / 1000, k % 360);
    }
    std::fs::write(d.join("rows.csv"), rows).unwrap();
    let mut text = String::from("[camera]\nposition = [0, 3, 12]\nlook_at = [0, 0, 0]\n");
    for _ in 0..100 {
        text += &format!("\n[[objects]]\nkind = \"mesh\"\npath = \"{mesh}\"\ninstances = \"rows.csv\"\n");
    }
    std::fs::write(d.join("huge.toml"), text).unwrap();
    let scene = d.join("huge.toml");
    let out = whitted(
        &["info", scene.to_str().unwrap()],
        &[(whitted::render::memory::MEMORY_LIMIT_VAR, "4G")],
    );
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{err}");
    let gib = 10_000_100.0 * whitted::scene::INSTANCE_BYTES as f64 / (1u64 << 30) as f64;
    assert!(
        err.contains(&format!(
            "places 10000100 instances, which would need about {gib:.1} GiB of memory (4.0 GiB available)"
        )),
        "{err}"
    );
}

#[test]
fn info_counts_instanced_and_stored_triangles() {
    let d = dir("info");
    let mesh = torus(&d);
    let mut text = String::from("[camera]\nposition = [0, 3, 9]\nlook_at = [0, 0.5, 0]\n");
    for p in PLACEMENTS.iter().take(3) {
        text += &format!(
            "\n[[objects]]\nkind = \"mesh\"\npath = \"{mesh}\"\n{}\n",
            p.replace("material = \"red\"", "")
        );
    }
    std::fs::write(d.join("s.toml"), text).unwrap();
    let out = whitted(&["info", d.join("s.toml").to_str().unwrap()], &[]);
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let scene = Scene::load(&d.join("s.toml")).unwrap();
    let stored = scene.unique_triangle_count();
    assert!(
        text.contains(&format!(
            "triangles  {} instanced, {stored} stored (3 instances of 1 shared mesh)",
            3 * stored
        )),
        "{text}"
    );
}

#[test]
fn the_forest_assets_are_what_the_generators_make() {
    // scenes/forest.toml's header names the commands; the committed files must be their output.
    let d = dir("assets");
    let run = |args: &[&str]| {
        let out = whitted(args, &[]);
        assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    };
    let tree = d.join("tree.obj");
    let csv = d.join("forest.csv");
    run(&["generate", "tree", "-o", tree.to_str().unwrap()]);
    run(&[
        "generate",
        "scatter",
        "--count",
        "2500",
        "--seed",
        "7",
        "--extent",
        "40",
        "--scale",
        "0.6-1.4",
        "--clearing",
        "9",
        "-o",
        csv.to_str().unwrap(),
    ]);
    let assets = common::repo().join("scenes/assets");
    for name in ["tree.obj", "tree.mtl", "forest.csv"] {
        let made = std::fs::read(d.join(name)).unwrap();
        let committed = std::fs::read(assets.join(name)).unwrap();
        assert!(
            made == committed,
            "scenes/assets/{name} differs from what the generator makes"
        );
    }
}

/// Native packets through the forest's 5,000 instances (mapped into each instance's space in
/// lanes, eight rays at once) answer as single rays do: the same `t`, bit for bit, and the same
/// primitive except where two are hit at exactly that `t`.
#[test]
fn native_packets_through_instances_answer_as_single_rays() {
    let scene = Scene::load(&Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes/forest.toml")).unwrap();
    let a = accel::build(&scene, Backend::Native).unwrap();
    let (w, h) = (200, 112);
    let cam = scene.camera().rays(w, h);
    let (mut instanced, mut other_prim) = (0, 0);
    for y in 0..h {
        let row: Vec<Ray> = (0..w).map(|x| cam.ray(x as f32 + 0.5, y as f32 + 0.5)).collect();
        let mut packets = Vec::new();
        a.intersect_coherent(&row, &mut packets);
        for (ray, got) in row.iter().zip(&packets) {
            let want = a.intersect(ray, 0.0, f32::INFINITY);
            assert_eq!(got.map(|h| h.t.to_bits()), want.map(|h| h.t.to_bits()), "{ray:?}");
            if let (Some(g), Some(s)) = (got, want) {
                instanced += matches!(scene.objects[s.geom_id as usize].shape, Shape::Instance(_)) as usize;
                if (g.geom_id, g.prim_id) != (s.geom_id, s.prim_id) {
                    other_prim += 1;
                } else {
                    assert_eq!(
                        g.ng.to_array().map(f32::to_bits),
                        s.ng.to_array().map(f32::to_bits),
                        "{ray:?}"
                    );
                }
            }
        }
    }
    assert!(instanced > (w * h / 6) as usize, "only {instanced} rays hit instances");
    assert!(
        other_prim <= (w * h / 1000) as usize,
        "{other_prim} rays hit another primitive at the same t"
    );
}
