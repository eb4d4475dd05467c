//! The fast OBJ parser gives exactly tobj's models (names, positions, normals, indices,
//! material ids) on every file in its subset, and declines everything else.

mod common;

use proptest::prelude::*;
use std::path::{Path, PathBuf};
use whitted::scene::obj::{parse_fast, parse_models, Parser};

fn dir() -> PathBuf {
    let d = std::env::temp_dir().join(format!("whitted-fastobj-{}", std::process::id()));
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn same_as_tobj(path: &Path) -> Result<(), String> {
    let fast = parse_fast(path)
        .map_err(|e| e.to_string())?
        .ok_or("the fast parser declined")?;
    let ((models, mtl), _) = parse_models(path, Parser::Tobj).map_err(|e| e.to_string())?;
    let bits = |v: &[f32]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
    if fast.0.len() != models.len() {
        return Err(format!("{} models vs tobj's {}", fast.0.len(), models.len()));
    }
    for (a, b) in fast.0.iter().zip(&models) {
        let same = a.name == b.name
            && bits(&a.mesh.positions) == bits(&b.mesh.positions)
            && bits(&a.mesh.normals) == bits(&b.mesh.normals)
            && a.mesh.indices == b.mesh.indices
            && a.mesh.material_id == b.mesh.material_id;
        if !same {
            return Err(format!(
                "model '{}' differs: {} vs {} positions, {} vs {} normals, indices equal {}, materials {:?} vs {:?}",
                a.name,
                a.mesh.positions.len(),
                b.mesh.positions.len(),
                a.mesh.normals.len(),
                b.mesh.normals.len(),
                a.mesh.indices == b.mesh.indices,
                a.mesh.material_id,
                b.mesh.material_id
            ));
        }
    }
    let names = |m: &Result<Vec<tobj::Material>, tobj::LoadError>| {
        m.as_ref()
            .map(|v| v.iter().map(|x| x.name.clone()).collect::<Vec<_>>())
            .ok()
    };
    if names(&fast.1) != names(&mtl) {
        return Err(format!("materials differ: {:?} vs {:?}", names(&fast.1), names(&mtl)));
    }
    Ok(())
}

#[test]
fn the_repository_meshes_parse_the_same() {
    for f in ["torus.obj", "knot.obj", "blob.obj"] {
        let p = common::repo().join("scenes/assets").join(f);
        same_as_tobj(&p).unwrap_or_else(|e| panic!("{f}: {e}"));
    }
}

#[test]
fn files_outside_the_subset_are_declined() {
    let d = dir();
    for (name, text) in [
        ("vt.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nvt 0 0\nf 1/1 2/1 3/1\n"),
        ("negative.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf -3 -2 -1\n"),
        (
            "polygon.obj",
            "v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nv 0 2 0\nf 1 2 3 4 5\n",
        ),
        ("colour.obj", "v 0 0 0 1 0 0\nv 1 0 0 1 0 0\nv 0 1 0 1 0 0\nf 1 2 3\n"),
        ("bad.obj", "v 0 0 x\n"),
    ] {
        let p = d.join(name);
        std::fs::write(&p, text).unwrap();
        assert!(parse_fast(&p).unwrap().is_none(), "{name} should go to tobj");
    }
}

/// An OBJ in the subset: several objects and groups, materials, quads, normals shared or not.
fn obj_text() -> impl Strategy<Value = String> {
    let vertex = (-100i32..100, -100i32..100, -100i32..100)
        .prop_map(|(x, y, z)| (x as f32 * 0.37, y as f32 * 1.3e-3, z as f32 * 7.1));
    (
        prop::collection::vec(vertex, 3..40),
        prop::collection::vec((0u8..8, any::<u32>(), any::<u32>(), any::<u32>(), any::<u32>()), 1..60),
        any::<bool>(),
        any::<bool>(),
    )
        .prop_map(|(verts, ops, crlf, with_normals)| {
            let n = verts.len() as u32;
            let eol = if crlf { "\r\n" } else { "\n" };
            let mut s = format!("# generated{eol}mtllib test.mtl{eol}");
            for (x, y, z) in &verts {
                s += &format!("v {x} {y} {z}{eol}");
                if with_normals {
                    s += &format!("vn {} {} {}{eol}", y, z, x);
                }
            }
            for (op, a, b, c, d) in ops {
                let (a, b, c, d) = (a % n + 1, b % n + 1, c % n + 1, d % n + 1);
                let corner = |i: u32, j: u32| {
                    if with_normals {
                        format!("{i}//{j}")
                    } else {
                        format!("{i}")
                    }
                };
                match op {
                    0 => s += &format!("o part{a}{eol}"),
                    1 => s += &format!("g{eol}"),
                    2 => s += &format!("usemtl {}{eol}", ["red", "blue", "nosuch"][(a % 3) as usize]),
                    3 => {
                        s += &format!(
                            "f {} {} {} {}{eol}",
                            corner(a, a),
                            corner(b, b),
                            corner(c, c),
                            corner(d, d)
                        )
                    }
                    4 => s += &format!("f {} {} {}{eol}", corner(a, d), corner(b, c), corner(c, b)),
                    5 => s += &format!("s 1{eol}"),
                    _ => s += &format!("f {}   {} {}{eol}", corner(a, a), corner(b, b), corner(c, c)),
                }
            }
            s
        })
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 200, ..ProptestConfig::default() })]

    #[test]
    fn random_objs_in_the_subset_parse_exactly_like_tobj(text in obj_text()) {
        let d = dir();
        std::fs::write(d.join("test.mtl"), "newmtl red\nKd 1 0 0\nnewmtl blue\nKd 0 0 1\n").unwrap();
        let p = d.join("random.obj");
        std::fs::write(&p, &text).unwrap();
        if let Err(e) = same_as_tobj(&p) {
            return Err(TestCaseError::fail(format!("{e}\n{text}")));
        }
    }
}

#[test]
fn odd_but_valid_files_parse_the_same_or_go_to_tobj() {
    let d = dir();
    std::fs::write(d.join("broken.mtl"), "newmtl\nKd a b c\n").unwrap();
    let tri = "v 0 0 0\nv 1 0 0\nv 0 1 0\n";
    for (name, text) in [
        ("bom.obj", format!("\u{feff}{tri}f 1 2 3\n")),
        ("nonewline.obj", format!("{tri}f 1 2 3")),
        ("crlf.obj", format!("{tri}f 1 2 3\n").replace('\n', "\r\n")),
        ("long.obj", format!("{tri}# {}\nf 1 2 3\n", "x".repeat(200_000))),
        (
            "degenerate.obj",
            "v 0 0 0\nv 1 0 0\nv 2 0 0\nv 0 1 0\nf 1 2 3\nf 1 2 4\n".to_string(),
        ),
        ("nomtl.obj", format!("mtllib missing.mtl\n{tri}usemtl x\nf 1 2 3\n")),
        ("brokenmtl.obj", format!("mtllib broken.mtl\n{tri}usemtl x\nf 1 2 3\n")),
        ("vtab.obj", format!("{tri}f 1\u{b}2 3\n")),
        ("indented.obj", format!("{tri}  o indented name\nf 1 2 3\n")),
        (
            "quads.obj",
            "v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nf 1 2 3 4\n".to_string(),
        ),
    ] {
        let p = d.join(name);
        std::fs::write(&p, text).unwrap();
        match parse_fast(&p).unwrap() {
            Some(_) => same_as_tobj(&p).unwrap_or_else(|e| panic!("{name}: {e}")),
            None => println!("{name}: declined, tobj parses it"),
        }
    }
}

#[test]
fn texture_coordinates_reach_the_surface_point() {
    use whitted::geometry::Ray;
    use whitted::render::SurfacePoint;
    use whitted::scene::{Scene, Shape};
    let path = dir().join("uv.obj");
    std::fs::write(
        &path,
        "v 0 0 0\nv 1 0 0\nv 0 1 0\nvt 0.25 0.5\nvt 0.75 0.5\nvt 0.25 1\nf 1/1 2/2 3/3\n",
    )
    .unwrap();
    let scene = Scene::load(&path).unwrap();
    let Shape::Mesh(m) = &scene.objects[0].shape else {
        panic!("a mesh")
    };
    assert!(m.has_uvs());
    for b in whitted::accel::Backend::available() {
        let accel = whitted::accel::build(&scene, b).unwrap();
        // Through the triangle at barycentrics (0.5, 0.25): uv = 0.25 (0.25, 0.5) + 0.5 (0.75, 0.5) + 0.25 (0.25, 1).
        let ray = Ray::new(glam::Vec3::new(0.5, 0.25, 1.0), -glam::Vec3::Z);
        let hit = accel.intersect(&ray, 0.0, f32::INFINITY).unwrap();
        let s = SurfacePoint::new(&scene, &ray, &hit);
        let want = glam::Vec2::new(0.5, 0.625);
        assert!((s.uv - want).length() < 1e-5, "{b}: {:?}", s.uv);
    }
}
