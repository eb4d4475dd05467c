//! The project's OBJ parser against tobj (the reference) wherever tobj is right: the same
//! models, names, materials and triangles (each corner's position, normal and texture
//! coordinate, bit for bit); and the grammar where whitted deliberately differs.

mod common;

use proptest::prelude::*;
use std::path::{Path, PathBuf};
use whitted::scene::obj::{parse, ObjData, ObjModel, Parser};

fn dir() -> PathBuf {
    common::scratch("obj-fast")
}

/// A model's triangles as corner attribute bits (independent of vertex numbering).
fn corners(m: &ObjModel) -> Vec<Vec<u32>> {
    m.indices
        .iter()
        .map(|&i| {
            let i = i as usize;
            let mut c: Vec<u32> = m.positions[3 * i..3 * i + 3].iter().map(|x| x.to_bits()).collect();
            if !m.normals.is_empty() {
                c.extend(m.normals[3 * i..3 * i + 3].iter().map(|x| x.to_bits()));
            }
            if !m.uvs.is_empty() {
                c.extend(m.uvs[2 * i..2 * i + 2].iter().map(|x| x.to_bits()));
            }
            c
        })
        .collect()
}

fn same_models(fast: &ObjData, tobj: &ObjData) -> Result<(), String> {
    if fast.models.len() != tobj.models.len() {
        return Err(format!(
            "{} models vs tobj's {}: {:?} vs {:?}",
            fast.models.len(),
            tobj.models.len(),
            fast.models.iter().map(|m| (&m.name, &m.material)).collect::<Vec<_>>(),
            tobj.models.iter().map(|m| (&m.name, &m.material)).collect::<Vec<_>>()
        ));
    }
    for (a, b) in fast.models.iter().zip(&tobj.models) {
        if a.name != b.name || a.material != b.material {
            return Err(format!(
                "model {:?}/{:?} vs {:?}/{:?}",
                a.name, a.material, b.name, b.material
            ));
        }
        let (ca, cb) = (corners(a), corners(b));
        if ca != cb {
            let first = ca.iter().zip(&cb).position(|(x, y)| x != y);
            return Err(format!(
                "model '{}': {} vs {} corners, first difference at {first:?}",
                a.name,
                ca.len(),
                cb.len()
            ));
        }
    }
    Ok(())
}

fn same_as_tobj(path: &Path) -> Result<(), String> {
    let fast = parse(path, Parser::Fast).map_err(|e| e.to_string())?;
    let tobj = parse(path, Parser::Tobj).map_err(|e| e.to_string())?;
    same_models(&fast, &tobj)
}

fn write(name: &str, text: &str) -> PathBuf {
    let p = dir().join(name);
    std::fs::write(&p, text).unwrap();
    p
}

#[test]
fn the_repository_meshes_parse_the_same() {
    for f in ["torus.obj", "knot.obj", "blob.obj"] {
        let p = common::repo().join("scenes/assets").join(f);
        same_as_tobj(&p).unwrap_or_else(|e| panic!("{f}: {e}"));
    }
}

#[test]
fn the_whole_grammar_parses_as_tobj_reads_it() {
    let quad = "v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\n";
    let uvs = "vt 0 0\nvt 1 0\nvt 1 1\nvt 0 1 0\n";
    for (name, text) in [
        ("vt.obj", format!("{quad}{uvs}f 1/1 2/2 3/3\n")),
        ("vtvn.obj", format!("{quad}{uvs}vn 0 0 1\nf 1/1/1 2/2/1 3/3/1 4/4/1\n")),
        ("vn.obj", format!("{quad}vn 0 0 1\nf 1//1 2//1 3//1\n")),
        (
            "negative.obj",
            format!("{quad}{uvs}f -4/-4 -3/-3 -2/-2\nv 5 5 0\nf -5/1 -4/-1 -1/-2\n"),
        ),
        (
            "pentagon.obj",
            "v 0 0 0\nv 2 0 0\nv 3 1 0\nv 1 2 0\nv -1 1 0\nf 1 2 3 4 5\n".into(),
        ),
        ("colour.obj", format!("{}f 1 2 3\n", quad.replace('\n', " 1 0.5 0\n"))),
        ("bom.obj", format!("\u{feff}{quad}f 1 2 3\n")),
        ("nonewline.obj", format!("{quad}f 1 2 3")),
        ("crlf.obj", format!("{quad}{uvs}f 1/1 2/2 3/3\n").replace('\n', "\r\n")),
        ("long.obj", format!("{quad}# {}\nf 1 2 3\n", "x".repeat(200_000))),
        ("vtab.obj", format!("{quad}f 1\u{b}2 3\n")),
        (
            "groups.obj",
            format!("{quad}o a\nf 1 2 3\ng b c\nf 1 3 4\ng\nf 2 3 4\n"),
        ),
        // One texture coordinate per position (not of its number), in one model and in two,
        // every position used or not; and a seam (a position with two).
        (
            "per_position.obj",
            format!("{quad}{uvs}vn 0 0 1\nf 1/4/1 2/3/1 3/2/1\nf 1/4/1 3/2/1 4/1/1\n"),
        ),
        (
            "per_position_unused.obj",
            format!("{quad}{uvs}v 7 7 7\nf 1/4 2/3 3/2\nf 1/4 3/2 4/1\n"),
        ),
        (
            "per_position_models.obj",
            format!("{quad}{uvs}o a\nf 1/4 2/3 3/2\no b\nf 1/4 3/2 4/1\n"),
        ),
        ("seam.obj", format!("{quad}{uvs}f 1/4 2/3 3/2\nf 1/1 3/2 4/1\n")),
        (
            "seam_models.obj",
            format!("{quad}{uvs}o a\nf 1/4 2/3 3/2\nf 1/1 3/2 4/1\no b\nf 2/1 3/3 4/1\n"),
        ),
        ("aligned.obj", format!("{quad}{uvs}f 1/1 2/2 3/3\nf 1/1 3/3 4/4\n")),
    ] {
        let p = write(name, &text);
        same_as_tobj(&p).unwrap_or_else(|e| panic!("{name}: {e}"));
    }
}

fn triangles(text: &str) -> (ObjData, Vec<[[f32; 3]; 3]>) {
    let data = parse(&write("case.obj", text), Parser::Fast).unwrap();
    let tris = data
        .models
        .iter()
        .flat_map(|m| {
            m.indices.chunks(3).map(|t| {
                t.iter()
                    .map(|&i| {
                        let i = 3 * i as usize;
                        [m.positions[i], m.positions[i + 1], m.positions[i + 2]]
                    })
                    .collect::<Vec<_>>()
                    .try_into()
                    .unwrap()
            })
        })
        .collect();
    (data, tris)
}

#[test]
fn where_whitted_differs_from_tobj() {
    // A concave polygon is ear-clipped: its triangles cover its area exactly (tobj's fan from
    // the first corner covers the notch).
    let (_, t) = triangles("v 0 0 0\nv 1 0.5 0\nv 2 0 0\nv 1 2 0\nf 1 2 3 4\n");
    let area: f32 = t
        .iter()
        .map(|[a, b, c]| {
            let (a, b, c) = (glam::Vec3::from(*a), glam::Vec3::from(*b), glam::Vec3::from(*c));
            (b - a).cross(c - a).z / 2.0
        })
        .sum();
    assert!((area - 1.5).abs() < 1e-6, "{t:?}");
    // Indented statements are statements (tobj keeps "o " in the name).
    let (d, _) = triangles("v 0 0 0\nv 1 0 0\nv 0 1 0\n  o indented name\n\tf 1 2 3\n");
    assert_eq!(d.models[0].name, "indented name");
    // `\` continues a line.
    let (_, t) = triangles("v 0 0 0\nv 1 \\\n 0 0\nv 0 1 0\nf 1 2 \\\r\n 3\n");
    assert_eq!(t, [[[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]]]);
    // Unknown statements are skipped, one warning per kind with its first line.
    let (d, t) = triangles("v 0 0 0\nv 1 0 0\nv 0 1 0\nl 1 2\nl 2 3\ncurv 0 1 1 2\nf 1 2\nf 1 2 3\n");
    assert_eq!(t.len(), 1);
    assert_eq!(d.warnings.len(), 3, "{:?}", d.warnings);
    assert!(
        d.warnings[0].starts_with("line 4: 'l' skipped (and 1 more)"),
        "{:?}",
        d.warnings
    );
    assert!(d.warnings[1].starts_with("line 6: 'curv'"), "{:?}", d.warnings);
    assert!(d.warnings[2].starts_with("line 7: a face of fewer"), "{:?}", d.warnings);
}

#[test]
fn problems_name_their_line() {
    for (text, want) in [
        ("v 0 0 0\nv 1 0\n", "line 2: v needs three numbers"),
        ("v 0 0 0\n\n\nvn 0 x 1\n", "line 4: vn: 'x' is not a number"),
        ("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 0\n", "line 4: face corner '0' is 0"),
        ("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1/1/1/1 2 3\n", "more than three parts"),
        (
            "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 4\n",
            "line 4: face refers to vertex 4, but 3 vertices are defined",
        ),
        (
            "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 -4\n",
            "line 4: face refers to vertex -4",
        ),
        (
            "v 0 0 0\nv 1 0 0\nv 0 1 0\nvt 0 0\nf 1/2 2/1 3/1\n",
            "line 5: face refers to texture coordinate 2",
        ),
    ] {
        let e = parse(&write("bad.obj", text), Parser::Fast).unwrap_err().to_string();
        assert!(e.contains(want), "{text:?}: {e}");
    }
}

/// An OBJ of every statement tobj reads correctly: objects, groups, materials, triangles and
/// convex polygons with any corner form, relative indices, CRLF.
fn obj_text() -> impl Strategy<Value = String> {
    let vertex = (-100i32..100, -100i32..100, -100i32..100)
        .prop_map(|(x, y, z)| (x as f32 * 0.37, y as f32 * 1.3e-3, z as f32 * 7.1));
    (
        prop::collection::vec(vertex, 3..40),
        prop::collection::vec((0u8..10, any::<u32>(), any::<u32>(), any::<u32>(), any::<u32>()), 1..60),
        any::<bool>(),
        0u8..4,
        any::<bool>(),
    )
        .prop_map(|(verts, ops, crlf, form, relative)| {
            let n = verts.len() as u32 + 8;
            let eol = if crlf { "\r\n" } else { "\n" };
            let mut s = format!("# generated{eol}mtllib test.mtl{eol}");
            // A convex octagon first (vertices 1-8) for polygons, then the random vertices.
            for k in 0..8 {
                let a = k as f32 * std::f32::consts::TAU / 8.0;
                s += &format!("v {} {} 5{eol}", a.cos(), a.sin());
            }
            for (x, y, z) in &verts {
                s += &format!("v {x} {y} {z}{eol}");
            }
            for k in 0..n {
                s += &format!("vn {} {} {}{eol}", k % 3, k % 5, 1 + k % 2);
                s += &format!("vt {} {}{eol}", k as f32 / 7.0, k % 4);
            }
            let corner = |i: u32, j: u32| {
                let (i, j) = if relative {
                    (format!("-{}", n + 1 - i), format!("-{}", n + 1 - j))
                } else {
                    (i.to_string(), j.to_string())
                };
                match form {
                    0 => i,
                    1 => format!("{i}/{j}"),
                    2 => format!("{i}//{j}"),
                    _ => format!("{i}/{j}/{i}"),
                }
            };
            for (op, a, b, c, d) in ops {
                let (a, b, c, d) = (a % n + 1, b % n + 1, c % n + 1, d % n + 1);
                match op {
                    0 => s += &format!("o part{a}{eol}"),
                    1 => s += &format!("g{eol}"),
                    2 => s += &format!("usemtl {}{eol}", ["red", "blue"][(a % 2) as usize]),
                    3 => {
                        let k = 4 + a % 5;
                        let first = b % 8;
                        let poly: Vec<String> = (0..k).map(|i| corner((first + i) % 8 + 1, d)).collect();
                        s += &format!("f {}{eol}", poly.join(" "));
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
    fn random_objs_parse_exactly_like_tobj(text in obj_text()) {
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

#[test]
fn a_ring_cut_open_by_a_bridge_keeps_its_hole() {
    // LightWave3D's export of an annulus as one 66-corner polygon whose outline runs round the
    // outside, across a bridge, round the hole and back (assimp's test model): its area is the
    // shoelace area of the outline, 0.24550.
    let p = common::repo().join("tests/data/assimp/concave_polygon.obj");
    let d = parse(&p, Parser::Fast).unwrap();
    let m = &d.models[0];
    let at = |i: u32| glam::Vec3::from_slice(&m.positions[3 * i as usize..]);
    let (mut signed, mut total) = (0.0f32, 0.0f32);
    for t in m.indices.chunks(3) {
        let a = (at(t[1]) - at(t[0])).cross(at(t[2]) - at(t[0])).x / 2.0;
        signed += a;
        total += a.abs();
    }
    assert_eq!(m.indices.len() / 3, 64);
    assert!((signed.abs() - 0.24550).abs() < 1e-4, "{signed}");
    assert!(
        (total - signed.abs()).abs() < 1e-4,
        "overlapping triangles: {total} vs {signed}"
    );
}

/// Lines of OBJ-like tokens in any order: whatever the parser makes of them, it never panics,
/// and a file it accepts has every index in range.
fn token_soup() -> impl Strategy<Value = String> {
    let token = prop::sample::select(vec![
        "v",
        "vt",
        "vn",
        "f",
        "o",
        "g",
        "s",
        "usemtl",
        "mtllib",
        "l",
        "p",
        "#",
        "\\",
        "1",
        "2",
        "3",
        "-1",
        "-4",
        "0",
        "0.5",
        "-2.5e3",
        "nan",
        "1/2",
        "1//1",
        "-1/-1/-1",
        "2/3/4/5",
        "/",
        "//",
        "x",
        "99999999999",
        "\r",
        "\t",
        "\u{feff}",
    ]);
    prop::collection::vec(prop::collection::vec(token, 0..8), 0..40)
        .prop_map(|lines| lines.iter().map(|l| l.join(" ")).collect::<Vec<_>>().join("\n"))
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 500, ..ProptestConfig::default() })]

    #[test]
    fn any_token_soup_is_an_error_or_a_consistent_mesh(text in token_soup()) {
        let p = dir().join("soup.obj");
        std::fs::write(&p, &text).unwrap();
        if let Ok(d) = parse(&p, Parser::Fast) {
            for m in &d.models {
                let n = (m.positions.len() / 3) as u32;
                prop_assert!(m.indices.iter().all(|&i| i < n));
                prop_assert!(m.uvs.is_empty() || m.uvs.len() / 2 == n as usize);
                prop_assert!(m.normals.is_empty() || m.normals.len() / 3 == n as usize);
            }
        }
    }
}
