//! The project's OBJ parser against tobj (the reference) wherever tobj is right: the same
//! models, names, materials and triangles (each corner's position, normal and texture
//! coordinate, bit for bit); and the grammar where whitted deliberately differs.

use crate::common;

use proptest::prelude::*;
use std::path::{Path, PathBuf};
use whitted::load::obj::{parse, ObjData, ObjModel, Parser};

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

/// An octahedron's eight faces (outward winding), corners as positions.
fn octahedron() -> Vec<[[f64; 3]; 3]> {
    let (px, nx, py, ny, pz, nz) = (
        [1.5, 0.0, 0.0],
        [-1.0, 0.0, 0.0],
        [0.0, 2.0, 0.0],
        [0.0, -0.5, 0.0],
        [0.0, 0.0, 1.0],
        [0.0, 0.0, -1.0],
    );
    vec![
        [px, py, pz],
        [pz, py, nx],
        [nx, py, nz],
        [nz, py, px],
        [pz, ny, px],
        [nx, ny, pz],
        [nz, ny, nx],
        [px, ny, nz],
    ]
}

/// What a smoothing group should give at `p`, computed here in f64: the normalised sum of the
/// cross products (area-weighted normals) of the faces in `faces` that touch `p`.
fn expected_normal(faces: &[[[f64; 3]; 3]], p: [f64; 3]) -> [f64; 3] {
    let mut sum = [0.0; 3];
    for f in faces.iter().filter(|f| f.contains(&p)) {
        let e1: Vec<f64> = (0..3).map(|k| f[1][k] - f[0][k]).collect();
        let e2: Vec<f64> = (0..3).map(|k| f[2][k] - f[0][k]).collect();
        let c = [
            e1[1] * e2[2] - e1[2] * e2[1],
            e1[2] * e2[0] - e1[0] * e2[2],
            e1[0] * e2[1] - e1[1] * e2[0],
        ];
        for k in 0..3 {
            sum[k] += c[k];
        }
    }
    let len = sum.iter().map(|x| x * x).sum::<f64>().sqrt();
    sum.map(|x| x / len)
}

/// The octahedron as OBJ text: with shared vertices, or each face with vertices of its own
/// (equal coordinates, different indices); `groups[f]` is face f's `s` statement.
fn octahedron_obj(shared: bool, groups: &[&str]) -> String {
    let faces = octahedron();
    let mut text = String::new();
    let mut points: Vec<[f64; 3]> = Vec::new();
    let mut face_lines = Vec::new();
    for f in &faces {
        let mut ids = Vec::new();
        for p in f {
            let at = points.iter().position(|q| q == p).filter(|_| shared);
            let id = at.unwrap_or_else(|| {
                points.push(*p);
                points.len() - 1
            });
            ids.push(id + 1);
        }
        face_lines.push(format!("f {} {} {}\n", ids[0], ids[1], ids[2]));
    }
    for p in &points {
        text += &format!("v {} {} {}\n", p[0], p[1], p[2]);
    }
    for (f, line) in face_lines.iter().enumerate() {
        text += groups[f.min(groups.len() - 1)];
        text += "\n";
        text += line;
    }
    text
}

/// Each triangle corner's position and normal in a loaded mesh.
fn corner_normals(path: &Path) -> Vec<([f64; 3], Option<[f64; 3]>)> {
    let s = whitted::scene::Scene::load(path).unwrap();
    let mut out = Vec::new();
    for o in &s.objects {
        let whitted::scene::Shape::Mesh(m) = &o.shape else {
            panic!()
        };
        for t in 0..m.triangle_count() as u32 {
            for v in m.tri(t) {
                let p = m.vertex(v).to_array().map(|x| x as f64);
                let n = m.has_normals().then(|| m.normal(v).to_array().map(|x| x as f64));
                out.push((p, n));
            }
        }
    }
    out
}

fn close(a: [f64; 3], b: [f64; 3]) -> bool {
    (0..3).all(|k| (a[k] - b[k]).abs() < 1e-6)
}

#[test]
fn smoothing_groups_give_area_weighted_normals_whether_positions_share_an_index_or_coordinates() {
    let faces = octahedron();
    for shared in [true, false] {
        let path = dir().join(format!("octa-s1-{shared}.obj"));
        std::fs::write(&path, octahedron_obj(shared, &["s 1"])).unwrap();
        for (p, n) in corner_normals(&path) {
            let n = n.expect("s 1 gives normals");
            assert!(close(n, expected_normal(&faces, p)), "shared {shared}: at {p:?} {n:?}");
        }
    }
}

#[test]
fn s_off_stays_flat_and_separate_groups_do_not_mix() {
    let faces = octahedron();
    let off = dir().join("octa-off.obj");
    std::fs::write(&off, octahedron_obj(true, &["s off"])).unwrap();
    assert!(corner_normals(&off).iter().all(|(_, n)| n.is_none()), "s off: flat");
    let zero = dir().join("octa-0.obj");
    std::fs::write(&zero, octahedron_obj(true, &["s 0"])).unwrap();
    assert!(corner_normals(&zero).iter().all(|(_, n)| n.is_none()), "s 0: flat");
    // The upper four faces in group 1, the lower four in group 2: at the equator each half has
    // its own normal; one lower face flat instead.
    let mut groups = vec!["s 1"; 4];
    groups.extend(["s 2", "s 2", "s 2", "s off"]);
    let two = dir().join("octa-two.obj");
    std::fs::write(&two, octahedron_obj(true, &groups)).unwrap();
    let corners = corner_normals(&two);
    for (k, (p, n)) in corners.iter().enumerate() {
        let face = k / 3;
        let n = n.unwrap();
        let want = match face {
            0..=3 => expected_normal(&faces[0..4], *p),
            4..=6 => expected_normal(&faces[4..7], *p),
            _ => expected_normal(&faces[7..8], *p),
        };
        assert!(close(n, want), "face {face} at {p:?}: {n:?} vs {want:?}");
    }
}

#[test]
fn a_ply_without_normals_is_smoothed_when_the_scene_asks() {
    let d = dir();
    let faces = octahedron();
    let mut points: Vec<[f32; 3]> = Vec::new();
    let mut tris = Vec::new();
    for f in &faces {
        let ids = f.map(|p| {
            let p = p.map(|x| x as f32);
            match points.iter().position(|q| *q == p) {
                Some(i) => i as u32,
                None => {
                    points.push(p);
                    points.len() as u32 - 1
                }
            }
        });
        tris.push(ids);
    }
    whitted::load::ply::write(&d.join("octa.ply"), &points, &[], &tris).unwrap();
    for smooth in [false, true] {
        let toml = d.join(format!("octa-{smooth}.toml"));
        std::fs::write(
            &toml,
            format!(
                "[camera]\nposition = [0, 0, 5]\nlook_at = [0, 0, 0]\n\
                 [[objects]]\nkind = \"mesh\"\npath = \"octa.ply\"\nsmooth = {smooth}\n"
            ),
        )
        .unwrap();
        for (p, n) in corner_normals(&toml) {
            match (smooth, n) {
                (false, None) => {}
                (true, Some(n)) => assert!(close(n, expected_normal(&faces, p)), "{p:?}"),
                other => panic!("smooth = {smooth}: {other:?}"),
            }
        }
    }
}
