//! Mesh placement in scene files: `scale`, `rotate` (degrees about X, then Y, then Z) and
//! `translate` in that order, or a `transform` (a matrix, or steps); normals by the inverse
//! transpose; singular or non-finite transforms refused with the key's line.

use crate::common;

use glam::Vec3;
use whitted::scene::{Scene, Shape};

fn scene_with(placement: &str) -> Result<Scene, String> {
    static NEXT: std::sync::atomic::AtomicUsize = std::sync::atomic::AtomicUsize::new(0);
    let k = NEXT.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
    let d = common::scratch("transforms").join(k.to_string());
    std::fs::create_dir_all(&d).unwrap();
    // One triangle with vertex normals along +z, at x = 1.
    std::fs::write(
        d.join("t.obj"),
        "v 1 0 0\nv 1 1 0\nv 1 0 1\nvn 0 0 1\nvn 0 0 1\nvn 0 0 1\nf 1//1 2//2 3//3\n",
    )
    .unwrap();
    let text = format!(
        "[camera]\nposition = [0, 0, 10]\nlook_at = [0, 0, 0]\n\n[[objects]]\nkind = \"mesh\"\npath = \"t.obj\"\n{placement}\n"
    );
    Scene::from_toml_str(&text, &d).map_err(|e| e.to_string())
}

fn vertices(s: &Scene) -> (Vec<Vec3>, Vec3) {
    let Shape::Mesh(m) = &s.objects[0].shape else {
        panic!("a mesh")
    };
    ((0..3).map(|i| m.vertex(i)).collect(), m.normal(0))
}

fn close(a: Vec3, b: Vec3) -> bool {
    (a - b).abs().max_element() < 1e-5
}

#[test]
fn rotations_apply_about_x_then_y_then_z_after_scale_and_before_translate() {
    // (1, 0, 0) scaled by 2 -> (2, 0, 0); about X: unchanged; about Y by 90: (0, 0, -2); about Z
    // by 90: (0, 0, -2) stays; then translate.
    let s = scene_with("scale = 2\nrotate = [0, 90, 90]\ntranslate = [0, 0, 5]").unwrap();
    let (v, n) = vertices(&s);
    assert!(close(v[0], Vec3::new(0.0, 0.0, 3.0)), "{:?}", v[0]);
    // (1, 1, 0)·2 = (2, 2, 0) -> about Y: (0, 2, -2) -> about Z: (-2, 0, -2) -> + (0, 0, 5).
    assert!(close(v[1], Vec3::new(-2.0, 0.0, 3.0)), "{:?}", v[1]);
    // The normal +z -> about Y: +x -> about Z: +y.
    assert!(close(n.normalize(), Vec3::Y), "{n:?}");
    // X first: about X by 90 then Z by 90 moves (1, 1, 0) to (1, 0, 1) then to (0, 1, 1).
    let s = scene_with("rotate = [90, 0, 90]").unwrap();
    assert!(
        close(vertices(&s).0[1], Vec3::new(0.0, 1.0, 1.0)),
        "{:?}",
        vertices(&s).0[1]
    );
}

#[test]
fn a_matrix_and_steps_give_the_same_placement() {
    let steps =
        scene_with("transform = [{ scale = [1, 2, 1] }, { rotate = [0, 0, 90], translate = [1, 2, 3] }]").unwrap();
    // Row-major: x' = -2y + 1, y' = x + 2, z' = z + 3.
    let matrix = scene_with("transform = [[0, -2, 0, 1], [1, 0, 0, 2], [0, 0, 1, 3], [0, 0, 0, 1]]").unwrap();
    let (a, b) = (vertices(&steps).0, vertices(&matrix).0);
    for (p, q) in a.iter().zip(&b) {
        assert!(close(*p, *q), "{p:?} vs {q:?}");
    }
    assert!(close(b[1], Vec3::new(-1.0, 3.0, 3.0)));
}

#[test]
fn a_mirror_keeps_the_normals_outward_and_the_winding_with_them() {
    let s = scene_with("scale = [1, 1, -1]").unwrap();
    let Shape::Mesh(m) = &s.objects[0].shape else { panic!() };
    let shading = m.normal(0).normalize();
    assert!(close(shading, -Vec3::Z), "{shading:?}");
    // The geometric normal (from the winding) is the mirror image of the original, +x (the
    // mirror maps the plane x = 1 to itself, outside to outside): the winding was swapped.
    assert!(close(m.geometric_normal(0), Vec3::X), "{:?}", m.geometric_normal(0));
}

#[test]
fn singular_projective_or_doubled_transforms_are_refused_with_their_line() {
    for (placement, want) in [
        (
            "transform = [[1, 0, 0, 0], [0, 0, 0, 0], [0, 0, 1, 0], [0, 0, 0, 1]]",
            "line 8: mesh transform is singular",
        ),
        (
            "transform = [[1, 0, 0, 0], [0, 1, 0, 0], [0, 0, 1, 0], [0, 0, 1, 1]]",
            "last row must be [0, 0, 0, 1]",
        ),
        ("transform = [{ scale = [1, 0, 1] }]", "singular"),
        ("transform = [{ scale = 1e30 }, { scale = 1e30 }]", "not finite"),
        ("scale = 2\ntransform = [{ scale = 2 }]", "either transform or scale"),
        ("rotate = [0, 1e40, 0]", "mesh rotate must be finite"),
        ("transform = \"twice\"", "line 8"),
    ] {
        let e = scene_with(placement).unwrap_err();
        assert!(e.contains(want), "{placement}: {e}");
    }
}
