//! An instanced scene's assets, made rather than committed: a small tree (a trunk and a crown
//! of stacked cones, two materials) and placements scattering copies of it over a square of the
//! ground plane (`whitted generate tree`, `whitted generate scatter`). Deterministic: the same
//! seed gives the same bytes.

use super::generate::{write_obj, ObjObject};
use crate::error::{Error, Result};
use crate::load::placements::{header, Placement};
use glam::{Vec2, Vec3};
use std::f32::consts::TAU;
use std::io::Write;
use std::path::Path;

/// A surface of revolution about +Y of the polyline `profile` (radius, height), with `sides`
/// segments around. Each profile segment gets its own ring of vertices with that segment's
/// normal, so creases stay sharp and the faces around stay smooth.
fn lathe(name: &str, profile: &[Vec2], sides: u32) -> ObjObject {
    let mut o = ObjObject {
        name: name.into(),
        ..Default::default()
    };
    for seg in profile.windows(2) {
        let (a, b) = (seg[0], seg[1]);
        let along = b - a;
        // Outward in the (radius, height) plane: the tangent turned clockwise.
        let n2 = Vec2::new(along.y, -along.x).normalize_or_zero();
        let base = o.positions.len() as u32;
        for j in 0..sides {
            let phi = TAU * j as f32 / sides as f32;
            let (c, s) = (phi.cos(), phi.sin());
            let normal = Vec3::new(n2.x * c, n2.y, n2.x * s);
            for p in [a, b] {
                o.positions.push(Vec3::new(p.x * c, p.y, p.x * s));
                o.normals.push(normal);
            }
        }
        for j in 0..sides {
            let k = (j + 1) % sides;
            let (a0, b0, a1, b1) = (base + 2 * j, base + 2 * j + 1, base + 2 * k, base + 2 * k + 1);
            for tri in [[a0, b0, b1], [a0, b1, a1]] {
                let [p, q, r] = tri.map(|i| o.positions[i as usize]);
                let ng = (q - p).cross(r - p);
                if ng.length_squared() == 0.0 {
                    continue; // the collapsed side of a ring at the axis
                }
                // Wound so that (v1−v0)×(v2−v0) points the way the normals do.
                if ng.dot(o.normals[tri[0] as usize]) < 0.0 {
                    o.triangles.push([tri[0], tri[2], tri[1]]);
                } else {
                    o.triangles.push(tri);
                }
            }
        }
    }
    o
}

/// A tree about 3 units tall, its trunk's foot at the origin: the trunk (material `bark`) and
/// a crown of four cones (material `leaves`), about 220 triangles.
pub fn tree() -> Vec<ObjObject> {
    let sides = 14;
    let mut trunk = lathe(
        "trunk",
        &[Vec2::new(0.13, 0.0), Vec2::new(0.09, 1.1), Vec2::new(0.0, 1.1)],
        sides,
    );
    trunk.material = Some("bark".into());
    let mut crown = ObjObject {
        name: "crown".into(),
        material: Some("leaves".into()),
        ..Default::default()
    };
    for tier in 0..4 {
        let f = tier as f32;
        let (y, r, h) = (0.7 + 0.5 * f, 0.95 - 0.18 * f, 1.0 - 0.08 * f);
        let cone = lathe(
            "tier",
            &[Vec2::new(0.0, y), Vec2::new(r, y), Vec2::new(0.0, y + h)],
            sides,
        );
        let base = crown.positions.len() as u32;
        crown.positions.extend(cone.positions);
        crown.normals.extend(cone.normals);
        crown
            .triangles
            .extend(cone.triangles.iter().map(|t| t.map(|i| i + base)));
    }
    vec![trunk, crown]
}

/// The materials of [`tree`]'s OBJ.
const TREE_MTL: &str = "# whitted generate tree: the materials of the tree\n\
newmtl bark\nKd 0.35 0.22 0.12\nKs 0.02 0.02 0.02\nNs 8\n\n\
newmtl leaves\nKd 0.12 0.42 0.16\nKs 0.08 0.1 0.08\nNs 24\n";

/// Writes [`tree`] to `path` with its MTL beside it (the OBJ's name with `.mtl`).
pub fn write_tree(path: &Path) -> Result<()> {
    let mtl = path.with_extension("mtl");
    let mtl_name = mtl
        .file_name()
        .and_then(|n| n.to_str())
        .unwrap_or("tree.mtl")
        .to_string();
    std::fs::write(&mtl, TREE_MTL).map_err(|e| Error::io(&mtl, e))?;
    write_obj(path, &tree(), Some(&mtl_name))
}

/// How [`scatter`] places copies.
#[derive(Clone, Copy, Debug)]
pub struct Scatter {
    /// How many.
    pub count: usize,
    /// The seed of the placements.
    pub seed: u64,
    /// Half the side of the square (centred on the origin, in the plane y = 0) they cover.
    pub extent: f32,
    /// The smallest and largest uniform scale.
    pub scale: (f32, f32),
    /// The radius of a circle about the origin left empty (0: none).
    pub clearing: f32,
}

/// `count` placements over the square: positions uniform (outside the clearing), turned about +Y
/// at random, scaled uniformly between the two scales.
pub fn scatter(s: &Scatter) -> Vec<Placement> {
    let mut rng = crate::util::random::SplitMix64::new(s.seed);
    let mut next = move || rng.f32();
    // A clearing wider than the square's inscribed circle would leave too little to sample.
    let clearing = s.clearing.min(0.9 * s.extent);
    (0..s.count)
        .map(|_| {
            let (x, z) = loop {
                let (x, z) = ((2.0 * next() - 1.0) * s.extent, (2.0 * next() - 1.0) * s.extent);
                if x * x + z * z >= clearing * clearing {
                    break (x, z);
                }
            };
            let turn = (360.0 * next() * 10.0).round() / 10.0;
            let scale = s.scale.0 + (s.scale.1 - s.scale.0) * next();
            // Rounded so the file stays short and reads back to the same floats.
            let r = |v: f32| (v * 1000.0).round() / 1000.0;
            Placement {
                translate: Vec3::new(r(x), 0.0, r(z)),
                rotate: Vec3::new(0.0, turn, 0.0),
                scale: r(scale).max(0.001),
            }
        })
        .collect()
}

/// Writes placements as a placements file (a header row, then one row each).
pub fn write_placements(path: &Path, placements: &[Placement]) -> Result<()> {
    let io = |e| Error::io(path, e);
    let mut w = std::io::BufWriter::new(std::fs::File::create(path).map_err(io)?);
    writeln!(w, "{}", header()).map_err(io)?;
    for p in placements {
        writeln!(w, "{}", p.row()).map_err(io)?;
    }
    w.flush().map_err(io)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_tree_is_closed_enough_and_wound_outward() {
        for part in tree() {
            assert!(!part.triangles.is_empty());
            for t in &part.triangles {
                let [a, b, c] = t.map(|i| part.positions[i as usize]);
                let ng = (b - a).cross(c - a);
                assert!(ng.length() > 0.0);
                assert!(ng.dot(part.normals[t[0] as usize]) > 0.0);
            }
        }
    }

    #[test]
    fn scatter_is_deterministic_and_stays_in_its_square() {
        let s = Scatter {
            count: 500,
            seed: 9,
            extent: 20.0,
            scale: (0.5, 1.5),
            clearing: 5.0,
        };
        let (a, b) = (scatter(&s), scatter(&s));
        assert_eq!(a, b);
        assert_ne!(a, scatter(&Scatter { seed: 10, ..s }));
        for p in &a {
            assert!(p.translate.x.abs() <= 20.0 && p.translate.z.abs() <= 20.0 && p.translate.y == 0.0);
            assert!(p.translate.length() >= 5.0 - 1e-3, "in the clearing: {p:?}");
            assert!((0.5..=1.5).contains(&p.scale));
            assert!((0.0..=360.0).contains(&p.rotate.y));
        }
    }
}
