//! A textured, cut-out scene's assets, made rather than committed as binaries: a picket fence
//! (`map_Kd` planks, `map_d` gaps), a bush of leaves (a `map_Kd` whose alpha channel is the
//! leaf's outline, as San Miguel's foliage is written) and a brick crate (`map_Kd` alone).
//! Everything is deterministic: the same bytes every time.

use crate::error::{Error, Result};
use glam::{Vec2, Vec3};
use std::io::Write;
use std::path::Path;

/// The images, by file name: (name, width, height, channels, texels).
fn images() -> Vec<(&'static str, u32, u32, u8, Vec<u8>)> {
    let mut out = Vec::new();
    // Planks: vertical boards with grain, pointed tops; the mask is a separate grey image.
    let (w, h) = (128u32, 128u32);
    let mut planks = Vec::with_capacity((w * h * 3) as usize);
    let mut mask = Vec::with_capacity((w * h) as usize);
    for y in 0..h {
        for x in 0..w {
            let board = x / 32;
            let fx = (x % 32) as f32 / 32.0; // across the board
            let fy = 1.0 - y as f32 / h as f32; // up the fence
            let grain = ((fx * 9.0 + board as f32 * 1.7).sin() * 0.5 + 0.5) * 0.25 + 0.75;
            let shade = 0.8 + 0.2 * ((board * 37 % 11) as f32 / 10.0);
            let rgb = Vec3::new(0.86, 0.62, 0.38) * grain * shade;
            planks.extend(rgb.to_array().map(|c| (c.clamp(0.0, 1.0) * 255.0).round() as u8));
            // A gap between boards, a pointed top, and a knot hole in every other board.
            let in_board = (0.12..0.88).contains(&fx);
            let under_point = fy < 0.82 + 0.16 * (1.0 - (fx - 0.5).abs() * 2.0);
            let knot = board % 2 == 1 && Vec2::new(fx - 0.5, (fy - 0.55) * 2.0).length() < 0.16;
            mask.push(if in_board && under_point && !knot { 255 } else { 0 });
        }
    }
    out.push(("planks.png", w, h, 3, planks));
    out.push(("planks_mask.png", w, h, 1, mask));
    // A leaf: green with a lighter midrib, alpha its outline (a pointed ellipse).
    let (w, h) = (64u32, 64u32);
    let mut leaf = Vec::with_capacity((w * h * 4) as usize);
    for y in 0..h {
        for x in 0..w {
            let p = Vec2::new(x as f32 + 0.5, y as f32 + 0.5) / 32.0 - Vec2::ONE; // [-1, 1]²
            let half_width = 0.55 * (1.0 - p.y * p.y).max(0.0).sqrt() * (1.0 - 0.35 * p.y);
            let inside = p.x.abs() < half_width;
            let rib = (p.x.abs() < 0.04) as u8 as f32;
            let vein = (((p.y + p.x.abs() * 0.8) * 9.0).sin() > 0.93) as u8 as f32;
            let g = Vec3::new(0.16, 0.48, 0.12) * (0.8 + 0.2 * p.y) + Vec3::new(0.3, 0.3, 0.15) * (rib + 0.5 * vein);
            leaf.extend(g.to_array().map(|c| (c.clamp(0.0, 1.0) * 255.0).round() as u8));
            leaf.push(if inside { 255 } else { 0 });
        }
    }
    out.push(("leaf.png", w, h, 4, leaf));
    // Bricks: running bond with mortar.
    let (w, h) = (128u32, 128u32);
    let mut bricks = Vec::with_capacity((w * h * 3) as usize);
    for y in 0..h {
        for x in 0..w {
            let row = y / 16;
            let xs = (x + if row % 2 == 1 { 16 } else { 0 }) % w;
            let mortar = y % 16 < 2 || xs % 32 < 2;
            let brick = (xs / 32 + row * 5) % 7;
            let c = if mortar {
                Vec3::splat(0.78)
            } else {
                Vec3::new(0.62, 0.2, 0.12) * (0.85 + 0.05 * brick as f32)
            };
            bricks.extend(c.to_array().map(|c| (c.clamp(0.0, 1.0) * 255.0).round() as u8));
        }
    }
    out.push(("bricks.png", w, h, 3, bricks));
    out
}

const MTL: &str = "# whitted generate cutout: the materials of cutout.obj
newmtl fence
Kd 1 1 1
Ks 0.05 0.05 0.05
Ns 20
map_Kd planks.png
map_d planks_mask.png

newmtl leaves
Kd 1 1 1
map_Kd leaf.png

newmtl bricks
Kd 1 1 1
Ks 0.15 0.15 0.15
Ns 40
map_Kd -clamp on bricks.png
";

/// Quads as OBJ text: each quad's four corners (counter-clockwise from the front) with uvs.
fn quads(out: &mut String, next: &mut u32, quads: &[[(Vec3, Vec2); 4]]) {
    use std::fmt::Write;
    for q in quads {
        for (p, _) in q {
            let _ = writeln!(out, "v {:.5} {:.5} {:.5}", p.x, p.y, p.z);
        }
        for (_, t) in q {
            let _ = writeln!(out, "vt {:.5} {:.5}", t.x, t.y);
        }
        let i = *next;
        let _ = writeln!(
            out,
            "f {}/{} {}/{} {}/{} {}/{}",
            i,
            i,
            i + 1,
            i + 1,
            i + 2,
            i + 2,
            i + 3,
            i + 3
        );
        *next += 4;
    }
}

fn obj_text() -> String {
    let uv = [
        Vec2::new(0.0, 0.0),
        Vec2::new(1.0, 0.0),
        Vec2::new(1.0, 1.0),
        Vec2::new(0.0, 1.0),
    ];
    let quad = |o: Vec3, a: Vec3, b: Vec3, uv_scale: Vec2| {
        let c = [o, o + a, o + a + b, o + b];
        std::array::from_fn::<_, 4, _>(|k| (c[k], uv[k] * uv_scale))
    };
    let mut s =
        String::from("# whitted generate cutout: a picket fence, a bush and a brick crate\nmtllib cutout.mtl\n");
    let mut next = 1;
    // The fence: a 4 x 1.2 panel seen from +z, its texture repeated four times across.
    s += "o fence\nusemtl fence\n";
    quads(
        &mut s,
        &mut next,
        &[quad(
            Vec3::new(-3.0, 0.0, -1.0),
            Vec3::X * 4.0,
            Vec3::Y * 1.3,
            Vec2::new(4.0, 1.0),
        )],
    );
    // The bush: leaves around a stem, each a 0.35-unit quad turned about the vertical.
    s += "o bush\nusemtl leaves\n";
    let mut leaves = Vec::new();
    for k in 0..40u32 {
        let a = k as f32 * 2.399_963; // the golden angle
        let h = 0.15 + 0.75 * (k as f32 / 40.0);
        let r = 0.15 + 0.25 * (1.0 - (h - 0.5).abs() * 1.6).max(0.0);
        let centre = Vec3::new(1.9 + r * a.cos(), h, 0.2 + r * a.sin());
        let out = Vec3::new(a.cos(), 0.35, a.sin()).normalize();
        let side = out.cross(Vec3::Y).normalize();
        let up = side.cross(out).normalize();
        let (side, up) = (side * 0.18, (up * 0.5 + out * 0.5).normalize() * 0.36);
        leaves.push(quad(centre - side, side * 2.0, up, Vec2::ONE));
    }
    quads(&mut s, &mut next, &leaves);
    // The crate: a 0.8-unit cube, bricks on each face.
    s += "o crate\nusemtl bricks\n";
    let (o, e) = (Vec3::new(-2.2, 0.0, 0.6), 0.8);
    let faces = [
        quad(o + Vec3::new(0.0, 0.0, e), Vec3::X * e, Vec3::Y * e, Vec2::ONE),
        quad(o + Vec3::new(e, 0.0, e), -Vec3::Z * e, Vec3::Y * e, Vec2::ONE),
        quad(o + Vec3::new(e, 0.0, 0.0), -Vec3::X * e, Vec3::Y * e, Vec2::ONE),
        quad(o, Vec3::Z * e, Vec3::Y * e, Vec2::ONE),
        quad(o + Vec3::new(0.0, e, e), Vec3::X * e, -Vec3::Z * e, Vec2::ONE),
    ];
    quads(&mut s, &mut next, &faces);
    s
}

/// Writes `cutout.obj`'s geometry to `obj`, and `cutout.mtl` and its textures beside it.
pub fn write_cutout(obj: &Path) -> Result<()> {
    let dir = obj
        .parent()
        .filter(|d| !d.as_os_str().is_empty())
        .unwrap_or(Path::new("."));
    let write = |path: &Path, bytes: &[u8]| {
        crate::render::output::atomic_write(path, |tmp| {
            let mut f = std::fs::File::create(tmp).map_err(|e| e.to_string())?;
            f.write_all(bytes).map_err(|e| e.to_string())
        })
    };
    for (name, w, h, channels, texels) in images() {
        let mut png = Vec::new();
        {
            let mut enc = png::Encoder::new(&mut png, w, h);
            enc.set_color(match channels {
                1 => png::ColorType::Grayscale,
                3 => png::ColorType::Rgb,
                _ => png::ColorType::Rgba,
            });
            enc.set_depth(png::BitDepth::Eight);
            let mut wr = enc.write_header().map_err(|e| Error::InvalidInput(e.to_string()))?;
            wr.write_image_data(&texels)
                .map_err(|e| Error::InvalidInput(e.to_string()))?;
        }
        write(&dir.join(name), &png)?;
    }
    write(&dir.join("cutout.mtl"), MTL.as_bytes())?;
    write(obj, obj_text().as_bytes())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_masks_have_holes_and_solid_parts() {
        for (name, _, _, channels, t) in images() {
            let alpha: Vec<u8> = match (name, channels) {
                ("planks_mask.png", 1) => t,
                ("leaf.png", 4) => t.chunks(4).map(|p| p[3]).collect(),
                _ => continue,
            };
            let holes = alpha.iter().filter(|&&a| a == 0).count();
            assert!(
                holes > alpha.len() / 10 && holes < alpha.len() * 9 / 10,
                "{name}: {holes}"
            );
        }
    }
}
