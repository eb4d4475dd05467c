//! A mesh primitive made into a whitted [`Mesh`]: triangle lists as they are, strips and fans
//! unrolled into lists, positions, normals, two sets of texture coordinates, and tangents
//! where a normal map needs them (glTF 2.0, "Meshes"). Primitives without normals keep none, which shades them flat, as the
//! specification asks. glTF puts `v = 0` at an image's top row and whitted at its bottom:
//! `v` is turned over here.

use super::accessor;
use super::file::Source;
use crate::page_buffer::PageBuffer;
use crate::scene::Mesh;
use gltf::mesh::{Mode, Semantic};

/// Triangle-list indices of a strip or fan of `n` vertices (glTF 2.0, "Primitive"), or of
/// `n` vertices drawn as a list without indices.
fn unroll(mode: Mode, ids: &[u32]) -> Vec<u32> {
    let n = ids.len();
    let mut out = Vec::with_capacity(3 * n.saturating_sub(2));
    match mode {
        Mode::TriangleStrip => {
            for i in 0..n.saturating_sub(2) {
                // Every other triangle is turned so that all face the same way.
                if i % 2 == 0 {
                    out.extend([ids[i], ids[i + 1], ids[i + 2]]);
                } else {
                    out.extend([ids[i + 1], ids[i], ids[i + 2]]);
                }
            }
        }
        Mode::TriangleFan => {
            for i in 1..n.saturating_sub(1) {
                out.extend([ids[0], ids[i], ids[i + 1]]);
            }
        }
        _ => out.extend_from_slice(&ids[..n - n % 3]),
    }
    out
}

/// Primitive `p` as a mesh named `name`, and how many zero-area triangles it dropped; `None`
/// for points and lines, which a ray tracer of surfaces does not draw. With tangents if
/// `tangents` (its material has a normal map): its own `TANGENT`s, else MikkTSpace's.
pub fn convert(
    source: &Source,
    p: &gltf::Primitive,
    name: &str,
    tangents: bool,
) -> Result<Option<(Mesh, usize)>, String> {
    let mode = p.mode();
    if !matches!(mode, Mode::Triangles | Mode::TriangleStrip | Mode::TriangleFan) {
        return Ok(None);
    }
    let Some(pos) = p.get(&Semantic::Positions) else {
        return Err("has no POSITION attribute".into());
    };
    let count = pos.count();
    let attribute = |semantic: Semantic, n: usize, spare: usize| -> Result<Option<PageBuffer<f32>>, String> {
        let Some(acc) = p.get(&semantic) else {
            return Ok(None);
        };
        let label = semantic.to_string();
        if acc.count() != count {
            return Err(format!(
                "its {label} has {} elements for {count} positions",
                acc.count()
            ));
        }
        accessor::floats(source, &acc, n, spare)
            .map(Some)
            .map_err(|e| format!("its {label} (accessor {}): {e}", acc.index()))
    };
    let positions = attribute(Semantic::Positions, 3, 1)?.unwrap_or_default();
    let normals = attribute(Semantic::Normals, 3, 0)?.unwrap_or_default();
    let uvs = attribute(Semantic::TexCoords(0), 2, 0)?;
    let uvs1 = attribute(Semantic::TexCoords(1), 2, 0)?;
    let given_tangents = if tangents {
        attribute(Semantic::Tangents, 4, 0)?
    } else {
        None
    };
    let indices = match p.indices() {
        Some(acc) => {
            let ids =
                accessor::indices(source, &acc).map_err(|e| format!("its indices (accessor {}): {e}", acc.index()))?;
            if mode == Mode::Triangles && ids.len() % 3 == 0 {
                ids
            } else {
                unroll(mode, &ids).into()
            }
        }
        None => {
            let ids: Vec<u32> = (0..count as u32).collect();
            unroll(mode, &ids).into()
        }
    };
    let (mut mesh, dropped) = Mesh::new(name, positions, normals, indices)?;
    let flip = |mut uvs: PageBuffer<f32>| {
        for uv in uvs.chunks_exact_mut(2) {
            uv[1] = 1.0 - uv[1];
        }
        uvs
    };
    if let Some(uvs) = uvs {
        mesh = mesh.with_uvs(flip(uvs))?;
    }
    if let Some(uvs) = uvs1 {
        mesh = mesh.with_second_uvs(flip(uvs))?;
    }
    if tangents {
        let tangents = match given_tangents {
            Some(t) => Some(t),
            None => crate::scene::tangents::mikktspace_tangents(&mesh).map(PageBuffer::from),
        };
        if let Some(t) = tangents {
            mesh = mesh.with_tangents(t)?;
        }
    }
    Ok(Some((mesh, dropped)))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn strips_and_fans_unroll_facing_one_way() {
        let ids = [0, 1, 2, 3, 4];
        assert_eq!(unroll(Mode::TriangleStrip, &ids), vec![0, 1, 2, 2, 1, 3, 2, 3, 4]);
        assert_eq!(unroll(Mode::TriangleFan, &ids), vec![0, 1, 2, 0, 2, 3, 0, 3, 4]);
        assert_eq!(unroll(Mode::Triangles, &ids), vec![0, 1, 2]);
        assert!(unroll(Mode::TriangleStrip, &[0, 1]).is_empty());
    }
}
