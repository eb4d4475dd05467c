//! Deterministic mesh generators that write OBJ files, so tests, benchmarks and scenes get
//! meshes of any size without committing them.

use crate::error::{Error, Result};
use glam::Vec3;
use std::f32::consts::TAU;
use std::io::Write;
use std::path::Path;

/// One OBJ object: positions, per-vertex normals, triangles (0-based), optional material name.
#[derive(Clone, Debug, Default)]
pub struct ObjObject {
    /// The `o` name.
    pub name: String,
    /// Vertex positions.
    pub positions: Vec<Vec3>,
    /// Vertex normals (same indexing), or empty.
    pub normals: Vec<Vec3>,
    /// Triangles as vertex indices.
    pub triangles: Vec<[u32; 3]>,
    /// The `usemtl` name, if any.
    pub material: Option<String>,
}

/// A torus around the y axis: `rings × sides` quads, each split in two triangles.
pub fn torus(name: &str, major: f32, minor: f32, rings: u32, sides: u32) -> ObjObject {
    let (rings, sides) = (rings.max(3), sides.max(3));
    let mut o = ObjObject {
        name: name.into(),
        ..Default::default()
    };
    for i in 0..rings {
        let a = TAU * i as f32 / rings as f32;
        let (ca, sa) = (a.cos(), a.sin());
        for j in 0..sides {
            let b = TAU * j as f32 / sides as f32;
            let (cb, sb) = (b.cos(), b.sin());
            let n = Vec3::new(ca * cb, sb, sa * cb);
            o.positions.push(Vec3::new(ca * major, 0.0, sa * major) + minor * n);
            o.normals.push(n);
        }
    }
    let idx = |i: u32, j: u32| (i % rings) * sides + (j % sides);
    for i in 0..rings {
        for j in 0..sides {
            let (a, b, c, d) = (idx(i, j), idx(i + 1, j), idx(i + 1, j + 1), idx(i, j + 1));
            // Wound so that (v1−v0)×(v2−v0) points outward.
            o.triangles.push([a, c, b]);
            o.triangles.push([a, d, c]);
        }
    }
    o
}

/// A sphere made bumpy by a smooth deterministic displacement: about `4·n²` triangles.
pub fn bumpy_sphere(name: &str, radius: f32, n: u32) -> ObjObject {
    let (rows, cols) = (n.max(4), 2 * n.max(4));
    let bump = |d: Vec3| 1.0 + 0.08 * ((7.0 * d.x).sin() * (5.0 * d.y).sin() * (6.0 * d.z).cos());
    let mut o = ObjObject {
        name: name.into(),
        ..Default::default()
    };
    for r in 0..=rows {
        let theta = std::f32::consts::PI * r as f32 / rows as f32;
        for c in 0..cols {
            let phi = TAU * c as f32 / cols as f32;
            let d = Vec3::new(theta.sin() * phi.cos(), theta.cos(), theta.sin() * phi.sin());
            o.positions.push(radius * bump(d) * d);
        }
    }
    let idx = |r: u32, c: u32| r * cols + (c % cols);
    for r in 0..rows {
        for c in 0..cols {
            let (a, b, cc, d) = (idx(r, c), idx(r + 1, c), idx(r + 1, c + 1), idx(r, c + 1));
            if r != 0 {
                o.triangles.push([a, d, b]);
            }
            if r + 1 != rows {
                o.triangles.push([d, cc, b]);
            }
        }
    }
    o.normals = vertex_normals(&o.positions, &o.triangles);
    o
}

/// An axis-aligned box with each face split into `k × k` quads (flat-shaded: no normals).
pub fn subdivided_box(name: &str, center: Vec3, half: Vec3, k: u32) -> ObjObject {
    let k = k.max(1);
    let mut o = ObjObject {
        name: name.into(),
        ..Default::default()
    };
    // Each face: an origin corner and two edge vectors whose cross product points outward.
    let faces = [
        (
            Vec3::new(1.0, -1.0, -1.0),
            Vec3::new(0.0, 2.0, 0.0),
            Vec3::new(0.0, 0.0, 2.0),
        ), // +x
        (
            Vec3::new(-1.0, -1.0, -1.0),
            Vec3::new(0.0, 0.0, 2.0),
            Vec3::new(0.0, 2.0, 0.0),
        ), // -x
        (
            Vec3::new(-1.0, 1.0, -1.0),
            Vec3::new(0.0, 0.0, 2.0),
            Vec3::new(2.0, 0.0, 0.0),
        ), // +y
        (
            Vec3::new(-1.0, -1.0, -1.0),
            Vec3::new(2.0, 0.0, 0.0),
            Vec3::new(0.0, 0.0, 2.0),
        ), // -y
        (
            Vec3::new(-1.0, -1.0, 1.0),
            Vec3::new(2.0, 0.0, 0.0),
            Vec3::new(0.0, 2.0, 0.0),
        ), // +z
        (
            Vec3::new(-1.0, -1.0, -1.0),
            Vec3::new(0.0, 2.0, 0.0),
            Vec3::new(2.0, 0.0, 0.0),
        ), // -z
    ];
    for (corner, eu, ev) in faces {
        let base = o.positions.len() as u32;
        for j in 0..=k {
            for i in 0..=k {
                let p = corner + eu * (i as f32 / k as f32) + ev * (j as f32 / k as f32);
                o.positions.push(center + p * half);
            }
        }
        let idx = |i: u32, j: u32| base + j * (k + 1) + i;
        for j in 0..k {
            for i in 0..k {
                o.triangles.push([idx(i, j), idx(i + 1, j), idx(i + 1, j + 1)]);
                o.triangles.push([idx(i, j), idx(i + 1, j + 1), idx(i, j + 1)]);
            }
        }
    }
    o
}

/// An "architectural" scene of many small objects: an `n × n` grid of buildings of hashed
/// heights (faces split `k × k`), each with a small roof box, on a ground slab.
pub fn city(n: u32, k: u32) -> Vec<ObjObject> {
    let mut out = vec![subdivided_box(
        "ground",
        Vec3::new(0.0, -0.05, 0.0),
        Vec3::new(n as f32, 0.05, n as f32),
        4,
    )];
    for gz in 0..n {
        for gx in 0..n {
            let h = crate::render::sampling::hash(gx * 7919 + gz * 104_729);
            let height = 0.3 + 2.5 * (h & 0xffff) as f32 / 65535.0;
            let width = 0.25 + 0.45 * ((h >> 16) & 0xff) as f32 / 255.0;
            let x = 2.0 * gx as f32 - n as f32 + 1.0;
            let z = 2.0 * gz as f32 - n as f32 + 1.0;
            let half = Vec3::new(width, 0.5 * height, width);
            out.push(subdivided_box(
                &format!("building_{gx}_{gz}"),
                Vec3::new(x, 0.5 * height, z),
                half,
                k,
            ));
            let roof = Vec3::new(0.3 * width, 0.1, 0.3 * width);
            out.push(subdivided_box(
                &format!("roof_{gx}_{gz}"),
                Vec3::new(x, height + 0.1, z),
                roof,
                1,
            ));
        }
    }
    out
}

impl ObjObject {
    /// The object as a scene mesh (zero-area triangles dropped).
    pub fn into_mesh(self) -> crate::scene::Mesh {
        let flat: Vec<f32> = self.positions.iter().flat_map(|p| p.to_array()).collect();
        let normals: Vec<f32> = if self.normals.len() == self.positions.len() {
            self.normals.iter().flat_map(|n| n.to_array()).collect()
        } else {
            Vec::new()
        };
        let indices: Vec<u32> = self.triangles.iter().flatten().copied().collect();
        crate::scene::Mesh::new(self.name, flat, normals, indices)
            .expect("generated meshes are well-formed")
            .0
    }

    /// Triangles.
    pub fn triangle_count(&self) -> usize {
        self.triangles.len()
    }
}

/// A scene of generated objects with the framing camera and default lights of a bare mesh.
pub fn scene_of(objects: Vec<ObjObject>) -> crate::scene::Scene {
    use crate::scene::{Material, Object, Scene, Shape};
    let objects = objects
        .into_iter()
        .map(|o| Object {
            shape: Shape::Mesh(o.into_mesh()),
            material: 0,
        })
        .collect();
    Scene::framed(objects, vec![Material::default_grey()]).expect("generated scenes are well-formed")
}

/// A displaced terrain of about `triangles` triangles over `[-1, 1]²`, split into about
/// `objects` square tiles (shared edges duplicated per tile), with analytic normals.
pub fn terrain(triangles: u64, objects: u32) -> Vec<ObjObject> {
    let tiles = (objects.max(1) as f64).sqrt().round().max(1.0) as u32;
    let per_tile = (triangles as f64 / (tiles as f64 * tiles as f64) / 2.0)
        .sqrt()
        .round()
        .max(1.0) as u32;
    let height = |x: f32, z: f32| 0.15 * (3.1 * x).sin() * (2.3 * z).cos() + 0.05 * (11.0 * x + 7.0 * z).sin();
    let normal = |x: f32, z: f32| {
        let dx = 0.15 * 3.1 * (3.1 * x).cos() * (2.3 * z).cos() + 0.05 * 11.0 * (11.0 * x + 7.0 * z).cos();
        let dz = -0.15 * 2.3 * (3.1 * x).sin() * (2.3 * z).sin() + 0.05 * 7.0 * (11.0 * x + 7.0 * z).cos();
        Vec3::new(-dx, 1.0, -dz).normalize()
    };
    let mut out = Vec::new();
    let n = per_tile;
    for ty in 0..tiles {
        for tx in 0..tiles {
            let mut o = ObjObject {
                name: format!("tile_{tx}_{ty}"),
                ..Default::default()
            };
            for j in 0..=n {
                for i in 0..=n {
                    let x = -1.0 + 2.0 * (tx * n + i) as f32 / (tiles * n) as f32;
                    let z = -1.0 + 2.0 * (ty * n + j) as f32 / (tiles * n) as f32;
                    o.positions.push(Vec3::new(x, height(x, z), z));
                    o.normals.push(normal(x, z));
                }
            }
            let idx = |i: u32, j: u32| j * (n + 1) + i;
            for j in 0..n {
                for i in 0..n {
                    // Counter-clockwise seen from above (+y).
                    o.triangles.push([idx(i, j), idx(i, j + 1), idx(i + 1, j)]);
                    o.triangles.push([idx(i + 1, j), idx(i, j + 1), idx(i + 1, j + 1)]);
                }
            }
            out.push(o);
        }
    }
    out
}

/// Area-weighted vertex normals.
pub fn vertex_normals(p: &[Vec3], tris: &[[u32; 3]]) -> Vec<Vec3> {
    let mut n = vec![Vec3::ZERO; p.len()];
    for t in tris {
        let [a, b, c] = t.map(|i| p[i as usize]);
        let fnrm = (b - a).cross(c - a);
        for &i in t {
            n[i as usize] += fnrm;
        }
    }
    n.iter().map(|v| v.normalize_or(Vec3::Y)).collect()
}

/// Writes objects to an OBJ file (with `mtllib` if `mtllib` is given), atomically.
pub fn write_obj(path: &Path, objects: &[ObjObject], mtllib: Option<&str>) -> Result<()> {
    write_obj_with(path, objects, mtllib, false)
}

/// As [`write_obj`]; with `uvs`, also texture coordinates (a planar projection) and faces in
/// the `v/vt/vn` form. Their `vt` are written in the reverse order of the `v`, so that the
/// three indices of a corner differ, as in real exports (and the loader's general path runs).
pub fn write_obj_with(path: &Path, objects: &[ObjObject], mtllib: Option<&str>, uvs: bool) -> Result<()> {
    crate::render::output::atomic_write(path, |tmp| {
        let f = std::fs::File::create(tmp).map_err(|e| e.to_string())?;
        let mut w = std::io::BufWriter::new(f);
        write_obj_to_with(&mut w, objects, mtllib, uvs).map_err(|e| e.to_string())?;
        w.flush().map_err(|e| e.to_string())
    })
    .map_err(|e| match e {
        Error::Output { path, message } => Error::Output { path, message },
        other => other,
    })
}

/// Writes OBJ text of `objects` (naming `mtllib` if given) to `w`.
pub fn write_obj_to(w: &mut impl Write, objects: &[ObjObject], mtllib: Option<&str>) -> std::io::Result<()> {
    write_obj_to_with(w, objects, mtllib, false)
}

/// As [`write_obj_to`], with texture coordinates if `uvs` (see [`write_obj_with`]).
pub fn write_obj_to_with(
    w: &mut impl Write,
    objects: &[ObjObject],
    mtllib: Option<&str>,
    uvs: bool,
) -> std::io::Result<()> {
    writeln!(w, "# generated by whitted")?;
    if let Some(lib) = mtllib {
        writeln!(w, "mtllib {lib}")?;
    }
    let mut base = 1u32;
    for o in objects {
        writeln!(w, "o {}", o.name)?;
        if let Some(m) = &o.material {
            writeln!(w, "usemtl {m}")?;
        }
        for p in &o.positions {
            writeln!(w, "v {:.5} {:.5} {:.5}", p.x, p.y, p.z)?;
        }
        for n in &o.normals {
            writeln!(w, "vn {:.5} {:.5} {:.5}", n.x, n.y, n.z)?;
        }
        let count = o.positions.len() as u32;
        if uvs {
            // A planar projection from above, over the object's box.
            let (lo, hi) = o
                .positions
                .iter()
                .fold((Vec3::splat(f32::MAX), Vec3::splat(f32::MIN)), |(lo, hi), p| {
                    (lo.min(*p), hi.max(*p))
                });
            let size = (hi - lo).max(Vec3::splat(1e-6));
            for p in o.positions.iter().rev() {
                writeln!(w, "vt {:.5} {:.5}", (p.x - lo.x) / size.x, (p.z - lo.z) / size.z)?;
            }
        }
        let has_n = o.normals.len() == o.positions.len();
        for t in &o.triangles {
            let [a, b, c] = t.map(|i| i + base);
            if uvs {
                // The vt of vertex i (0-based in the object) is written at position count-1-i.
                let [ta, tb, tc] = t.map(|i| base + count - 1 - i);
                if has_n {
                    writeln!(w, "f {a}/{ta}/{a} {b}/{tb}/{b} {c}/{tc}/{c}")?;
                } else {
                    writeln!(w, "f {a}/{ta} {b}/{tb} {c}/{tc}")?;
                }
            } else if has_n {
                writeln!(w, "f {a}//{a} {b}//{b} {c}//{c}")?;
            } else {
                writeln!(w, "f {a} {b} {c}")?;
            }
        }
        base += o.positions.len() as u32;
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn torus_normals_point_outward_and_match_winding() {
        let t = torus("t", 1.0, 0.3, 12, 8);
        assert_eq!(t.triangles.len(), 12 * 8 * 2);
        for tri in &t.triangles {
            let [a, b, c] = tri.map(|i| t.positions[i as usize]);
            let ng = (b - a).cross(c - a);
            let vn = t.normals[tri[0] as usize];
            assert!(ng.dot(vn) > 0.0);
        }
    }

    #[test]
    fn subdivided_box_is_outward_and_sized() {
        let b = subdivided_box("b", Vec3::ZERO, Vec3::ONE, 3);
        assert_eq!(b.triangles.len(), 6 * 9 * 2);
        for tri in &b.triangles {
            let [p, q, r] = tri.map(|i| b.positions[i as usize]);
            assert!((q - p).cross(r - p).dot(p + q + r) > 0.0);
        }
        let c = city(3, 2);
        assert_eq!(c.len(), 1 + 2 * 9);
    }

    #[test]
    fn bumpy_sphere_is_closed_and_outward() {
        let s = bumpy_sphere("s", 1.0, 8);
        for tri in &s.triangles {
            let [a, b, c] = tri.map(|i| s.positions[i as usize]);
            assert!((b - a).cross(c - a).dot(a + b + c) > 0.0);
        }
    }
}
