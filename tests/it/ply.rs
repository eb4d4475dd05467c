//! PLY meshes: real files (Blender, VCGLIB, Greg Turk's example) read as the independent
//! `ply-rs` reader reads them; the project's own PLY writer and OBJ path give the same mesh;
//! PLY renders from the command line and in scenes; bad files are refused with exit code 2.

use crate::common;

use ply_rs::ply::{DefaultElement, Property};
use std::path::{Path, PathBuf};
use std::process::Command;
use whitted::load::ply;
use whitted::scene::{Scene, Shape};

fn whitted(args: &[&str]) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_whitted")).args(args).output().unwrap()
}

fn dir() -> PathBuf {
    common::scratch("ply")
}

fn number(p: &Property) -> f64 {
    match *p {
        Property::Char(x) => x as f64,
        Property::UChar(x) => x as f64,
        Property::Short(x) => x as f64,
        Property::UShort(x) => x as f64,
        Property::Int(x) => x as f64,
        Property::UInt(x) => x as f64,
        Property::Float(x) => x as f64,
        Property::Double(x) => x,
        _ => f64::NAN,
    }
}

fn list(p: &Property) -> Vec<u32> {
    match p {
        Property::ListUChar(v) => v.iter().map(|&x| x as u32).collect(),
        Property::ListInt(v) => v.iter().map(|&x| x as u32).collect(),
        Property::ListUInt(v) => v.clone(),
        Property::ListUShort(v) => v.iter().map(|&x| x as u32).collect(),
        _ => Vec::new(),
    }
}

/// The file as ply-rs reads it: vertex positions and face corner lists.
fn reference(path: &Path) -> (Vec<[f32; 3]>, Vec<Vec<u32>>) {
    let mut f = std::fs::File::open(path).unwrap();
    let p = ply_rs::parser::Parser::<DefaultElement>::new()
        .read_ply(&mut f)
        .unwrap();
    let v = p.payload["vertex"]
        .iter()
        .map(|e| ["x", "y", "z"].map(|k| number(&e[k]) as f32))
        .collect();
    let faces = p.payload["face"]
        .iter()
        .map(|e| list(e.get("vertex_indices").or(e.get("vertex_index")).unwrap()))
        .collect();
    (v, faces)
}

#[test]
fn real_files_read_as_ply_rs_reads_them() {
    for f in [
        "house_ok_ascii.ply",
        "house_2_ok_little_endian.ply",
        "greg_turk_example1_ok_ascii.ply",
    ] {
        let path = common::repo().join("tests/data/ply-rs").join(f);
        let mesh = ply::load(&path, &mut Vec::new()).unwrap_or_else(|e| panic!("{f}: {e}"));
        let (v, faces) = reference(&path);
        assert_eq!(mesh.vertex_count(), v.len(), "{f}");
        for (i, p) in v.iter().enumerate() {
            assert_eq!(mesh.vertex(i as u32).to_array(), *p, "{f}: vertex {i}");
        }
        // Each polygon of n corners becomes n - 2 triangles over its own corners.
        assert_eq!(
            mesh.triangle_count(),
            faces.iter().map(|f| f.len() - 2).sum::<usize>(),
            "{f}"
        );
        let mut t = 0;
        for face in &faces {
            for _ in 0..face.len() - 2 {
                assert!(mesh.tri(t).iter().all(|i| face.contains(i)), "{f}: triangle {t}");
                t += 1;
            }
        }
    }
}

#[test]
fn generated_ply_and_obj_are_the_same_mesh_and_ply_rs_agrees() {
    let d = dir();
    let (ply_path, obj_path) = (d.join("s.ply"), d.join("s.obj"));
    for p in [&ply_path, &obj_path] {
        let o = whitted(&["generate", "torus", "--triangles", "5000", "-o", p.to_str().unwrap()]);
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    }
    let from_ply = ply::load(&ply_path, &mut Vec::new()).unwrap();
    let obj = Scene::load(&obj_path).unwrap();
    let Shape::Mesh(from_obj) = &obj.objects[0].shape else {
        panic!()
    };
    assert_eq!(from_ply.triangle_count(), from_obj.triangle_count());
    for t in 0..from_ply.triangle_count() as u32 {
        // The OBJ holds five decimals; the PLY the floats themselves.
        for (a, b) in from_ply.triangle(t).iter().zip(from_obj.triangle(t)) {
            assert!((*a - b).abs().max_element() <= 6e-6, "triangle {t}: {a} vs {b}");
        }
    }
    assert!(from_ply.has_normals());
    let (v, faces) = reference(&ply_path);
    assert_eq!(
        (v.len(), faces.len()),
        (from_ply.vertex_count(), from_ply.triangle_count())
    );
}

#[test]
fn ply_renders_bare_and_in_scenes() {
    let d = dir();
    let mesh = common::repo().join("tests/data/ply-rs/house_ok_ascii.ply");
    let out = d.join("house.png");
    let o = whitted(&[
        "render",
        mesh.to_str().unwrap(),
        "-o",
        out.to_str().unwrap(),
        "--width",
        "32",
        "--height",
        "32",
    ]);
    assert!(
        o.status.success() && out.exists(),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
    let scene = format!(
        "[camera]\nposition = [0, 0, 6]\nlook_at = [0, 0, 0]\n\n[[objects]]\nkind = \"mesh\"\npath = \"{}\"\nrotate = [0, 0, 90]\n",
        mesh.display()
    );
    let s = Scene::from_toml_str(&scene, &d).unwrap();
    let Shape::Mesh(m) = &s.objects[0].shape else { panic!() };
    // Vertex 0 (1, -1, 0) turned 90 degrees about Z.
    assert!(
        (m.vertex(0) - glam::Vec3::new(1.0, 1.0, 0.0)).length() < 1e-6,
        "{}",
        m.vertex(0)
    );
}

#[test]
fn a_header_line_ply_does_not_define_is_skipped_with_a_warning() {
    // Blender 2.47's exporter wrote its banner as a bare header line (assimp's Wuson.ply).
    let path = common::repo().join("tests/data/assimp/Wuson.ply");
    let mut warnings = Vec::new();
    let mesh = ply::load(&path, &mut warnings).unwrap();
    assert_eq!((mesh.vertex_count(), mesh.triangle_count()), (11184, 3732));
    assert_eq!(warnings.len(), 1, "{warnings:?}");
    assert!(
        warnings[0].contains("line 3: skipped a header line PLY does not define ('Created by Blender3D 247"),
        "{warnings:?}"
    );
    let out = dir().join("wuson.png");
    let o = whitted(&[
        "render",
        path.to_str().unwrap(),
        "-o",
        out.to_str().unwrap(),
        "--width",
        "64",
        "--height",
        "48",
    ]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(o.status.success() && out.exists(), "{err}");
    assert!(err.contains("skipped a header line"), "{err}");
    // A PLY keyword with the wrong words is still refused, as before.
    let bad = dir().join("bad_property.ply");
    std::fs::write(
        &bad,
        "ply\nformat ascii 1.0\nelement vertex 1\nproperty float\nend_header\n0\n",
    )
    .unwrap();
    let e = ply::load(&bad, &mut Vec::new()).unwrap_err().to_string();
    assert!(
        e.contains("line 4: cannot read PLY header line 'property float'"),
        "{e}"
    );
}

#[test]
fn bad_ply_files_are_refused_with_exit_code_2_and_no_output() {
    let d = dir();
    let head = "ply\nformat binary_little_endian 1.0\nelement vertex 3\nproperty float x\nproperty float y\nproperty float z\nelement face 1\nproperty list uchar int vertex_indices\nend_header\n";
    for (name, bytes, want) in [
        ("truncated.ply", [head.as_bytes(), &[0u8; 20]].concat(), "claims 3 vertex elements, more than the 20 bytes"),
        ("truncated_face.ply", [head.as_bytes(), &[0u8; 36], &[3, 0, 0, 0, 0]].concat(), "ends inside face 0 of 1"),
        ("huge.ply", head.replace("vertex 3", "vertex 4000000000").into_bytes(), "more than the"),
        ("noheader.ply", b"ply\nformat ascii 1.0\nelement vertex 1\n".to_vec(), "no end_header"),
        ("ascii_short.ply", b"ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\nproperty float z\nend_header\n0 0 0\n1 0\n".to_vec(), "body line 2"),
    ] {
        let p = d.join(name);
        std::fs::write(&p, bytes).unwrap();
        let out = d.join(format!("{name}.png"));
        let o = whitted(&["render", p.to_str().unwrap(), "-o", out.to_str().unwrap()]);
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "{name}: {err}");
        assert!(err.contains(want), "{name}: {err}");
        assert!(!err.contains("panicked") && !out.exists(), "{name}: {err}");
    }
}
