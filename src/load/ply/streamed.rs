//! The fast path of the commonest binary PLY: little-endian, `float` vertex properties, faces that
//! are all triangles (a one-byte count, 32-bit indices), other elements of fixed size. Its
//! elements sit at offsets the header determines, so the file is read in cache-sized pieces on
//! every core and each piece decoded as it arrives, straight into the mesh's arrays, with the
//! mesh's checks (finite coordinates, indices in range, triangles with area) made on the way:
//! no copy of the whole file, and no second pass over what was decoded. Anything else, or
//! anything wrong, answers `None`, and the general reader (`mod.rs`) reads the file and says
//! what it holds or what is wrong with it.

use super::header::{header, vertex_layout, Element, Format, Property, Scalar, MAX_HEADER};
use crate::load::file_read::read_at;
use crate::scene::mesh::{has_area, Mesh};
use rayon::prelude::*;
use std::fs::File;
use std::path::Path;

/// Records per piece: a few hundred KiB, so a piece stays in cache while it is decoded.
const PIECE_RECORDS: usize = 1 << 14;

/// The mesh and the header's warnings, if the file is of the kind this path reads and
/// everything in it is right.
pub(super) fn load(path: &Path) -> Option<(Mesh, Vec<String>)> {
    let file = File::open(path).ok()?;
    let len = file.metadata().ok()?.len();
    let mut prefix = vec![0u8; (len as usize).min(MAX_HEADER)];
    let got = read_at(&file, &mut prefix, 0).ok()?;
    prefix.truncate(got);
    let h = header(path, &prefix).ok()?;
    if h.format != Format::Little {
        return None;
    }
    // Where each element starts, every entry of every element before the faces a fixed size.
    let mut at = h.body as u64;
    let (mut vertex, mut face) = (None, None);
    for e in &h.elements {
        let size = record_size(e)? as u64;
        match e.name.as_str() {
            "vertex" if vertex.is_none() && face.is_none() => vertex = Some((e, at)),
            "face" if face.is_none() && vertex.is_some() => face = Some((e, at)),
            _ => {}
        }
        at = at.checked_add(e.count.checked_mul(size)?)?;
    }
    if at > len {
        return None; // truncated: the general reader says where
    }
    let ((ve, vat), (fe, fat)) = (vertex?, face?);
    let (positions, normals, uvs) = vertices(&file, ve, vat)?;
    let indices = triangles(&file, fe, fat, &positions)?;
    let name = path
        .file_stem()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_default();
    let mesh = Mesh::from_checked(name, positions, normals, indices);
    let mesh = if uvs.is_empty() { mesh } else { mesh.with_uvs(uvs).ok()? };
    Some((mesh, h.skipped))
}

/// A property's size in an entry: a scalar's, or a triangle's count and three indices (the only
/// list this path reads); `None` for any other list.
fn property_size(e: &Element, p: &Property) -> Option<usize> {
    match p {
        Property::Scalar(_, t) => Some(t.size()),
        Property::List(n, Scalar::U8 | Scalar::I8, Scalar::I32 | Scalar::U32)
            if e.name == "face" && (n == "vertex_indices" || n == "vertex_index") =>
        {
            Some(1 + 3 * 4)
        }
        Property::List(..) => None,
    }
}

/// The size of an entry.
fn record_size(e: &Element) -> Option<usize> {
    e.properties.iter().map(|p| property_size(e, p)).sum()
}

/// Byte offsets of properties in an entry (only asked of elements `record_size` accepted).
fn offsets(e: &Element) -> Vec<usize> {
    let mut at = 0;
    e.properties
        .iter()
        .map(|p| {
            let o = at;
            at += property_size(e, p).unwrap_or(0);
            o
        })
        .collect()
}

/// Reads piece `k` of an element starting at `start` (`records` entries of `size` bytes) into
/// `buf`; `None` when the file ends early (it shrank while being read).
fn read_piece(file: &File, buf: &mut Vec<u8>, start: u64, k: usize, records: usize, size: usize) -> Option<()> {
    buf.resize(records * size, 0);
    let offset = start + (k * PIECE_RECORDS * size) as u64;
    (read_at(file, buf, offset).ok()? == buf.len()).then_some(())
}

/// Decodes an element's entries piece by piece into `out` (`W` values an entry), `decode`
/// turning one entry's bytes into its values and saying whether they are acceptable.
fn decode<T: Send + Copy, const W: usize>(
    file: &File,
    e: &Element,
    start: u64,
    out: &mut [[T; W]],
    decode: impl Fn(&[u8]) -> ([T; W], bool) + Sync,
) -> Option<()> {
    let size = record_size(e)?;
    let ok = out
        .par_chunks_mut(PIECE_RECORDS)
        .enumerate()
        .map_init(Vec::new, |buf: &mut Vec<u8>, (k, dst)| {
            read_piece(file, buf, start, k, dst.len(), size)?;
            let mut ok = true;
            for (d, r) in dst.iter_mut().zip(buf.chunks_exact(size)) {
                let (v, fine) = decode(r);
                *d = v;
                ok &= fine;
            }
            ok.then_some(())
        })
        .all(|r| r.is_some());
    ok.then_some(())
}

/// Decodes the vertex element's positions and normals (`normals` empty: none) in one pass piece
/// by piece: whether every position and every normal is finite.
fn positions_and_normals(
    file: &File,
    e: &Element,
    start: u64,
    positions: &mut [[f32; 3]],
    normals: &mut [[f32; 3]],
    decode: impl Fn(&[u8]) -> ([f32; 3], [f32; 3]) + Sync,
) -> Option<(bool, bool)> {
    let size = record_size(e)?;
    let pieces = positions.len().div_ceil(PIECE_RECORDS);
    let normal_pieces: Vec<&mut [[f32; 3]]> = if normals.is_empty() {
        (0..pieces).map(|_| Default::default()).collect()
    } else {
        normals.chunks_mut(PIECE_RECORDS).collect()
    };
    let finite = |v: &[f32; 3]| v.iter().fold(true, |ok, x| ok & x.is_finite());
    positions
        .par_chunks_mut(PIECE_RECORDS)
        .zip(normal_pieces)
        .enumerate()
        .map_init(Vec::new, |buf: &mut Vec<u8>, (k, (dst, nrm))| {
            read_piece(file, buf, start, k, dst.len(), size)?;
            let (mut p_ok, mut n_ok) = (true, true);
            for (j, r) in buf.chunks_exact(size).enumerate() {
                let (p, n) = decode(r);
                dst[j] = p;
                p_ok &= finite(&p);
                if let Some(slot) = nrm.get_mut(j) {
                    *slot = n;
                    n_ok &= finite(&n);
                }
            }
            Some((p_ok, n_ok))
        })
        .try_reduce(|| (true, true), |a, b| Some((a.0 && b.0, a.1 && b.1)))
}

/// Positions (with the mesh's padding), normals (empty when absent or not all finite) and
/// texture coordinates, or `None` when a property is not a `float` or a position not finite.
fn vertices(file: &File, e: &Element, start: u64) -> Option<(Vec<f32>, Vec<f32>, Vec<f32>)> {
    let layout = vertex_layout(e);
    let off = offsets(e);
    let float_at = |p: usize| match &e.properties[p] {
        Property::Scalar(_, Scalar::F32) => Some(off[p]),
        _ => None,
    };
    let xyz = layout.xyz.map(|p| p.and_then(float_at));
    let [Some(x), Some(y), Some(z)] = xyz else { return None };
    let normal = match layout.normal {
        [Some(a), Some(b), Some(c)] => Some([float_at(a)?, float_at(b)?, float_at(c)?]),
        _ => None,
    };
    let uv = match layout.uv {
        [Some(u), Some(v)] => Some([float_at(u)?, float_at(v)?]),
        _ => None,
    };
    let n = e.count as usize;
    let f = |r: &[u8], o: usize| f32::from_le_bytes([r[o], r[o + 1], r[o + 2], r[o + 3]]);
    // Three consecutive floats, as writers lay out x y z and nx ny nz: one load of 12 bytes.
    let f3 = |r: &[u8], [a, b, c]: [usize; 3]| {
        if cfg!(target_endian = "little") && b == a + 4 && c == a + 8 {
            bytemuck::pod_read_unaligned::<[f32; 3]>(&r[a..a + 12])
        } else {
            [f(r, a), f(r, b), f(r, c)]
        }
    };
    // One more entry than needed: the mesh's one float of padding then fits without a copy.
    let mut positions = vec![[0f32; 3]; n + 1];
    positions.truncate(n);
    let mut normals = vec![[0f32; 3]; if normal.is_some() { n } else { 0 }];
    let (positions_fine, normals_fine) = positions_and_normals(file, e, start, &mut positions, &mut normals, |r| {
        let p = f3(r, [x, y, z]);
        let n = normal.map_or([0.0; 3], |n| f3(r, n));
        (p, n)
    })?;
    if !positions_fine {
        return None;
    }
    // Non-finite normals drop the mesh's normals (as `Mesh::new` does), not the fast path.
    let normals: Vec<f32> = if normals_fine {
        bytemuck::allocation::cast_vec(normals)
    } else {
        Vec::new()
    };
    let mut uvs = Vec::new();
    if let Some([u, v]) = uv {
        let mut out = vec![[0f32; 2]; n];
        decode(file, e, start, &mut out, |r| ([f(r, u), f(r, v)], true))?;
        uvs = bytemuck::allocation::cast_vec(out);
    }
    Some((bytemuck::allocation::cast_vec(positions), normals, uvs))
}

/// The triangles, or `None` when a face is not a triangle, refers to a vertex that does not
/// exist, or has no area (the general path drops those and says how many).
fn triangles(file: &File, e: &Element, start: u64, positions: &[f32]) -> Option<Vec<u32>> {
    let list = e.properties.iter().position(|p| matches!(p, Property::List(..)))?;
    let at = offsets(e)[list];
    let vertex_count = (positions.len() / 3) as u64;
    let vertex = |i: u32| {
        let k = 3 * i as usize;
        glam::Vec3::new(positions[k], positions[k + 1], positions[k + 2])
    };
    let mut out = vec![[0u32; 3]; e.count as usize];
    decode(file, e, start, &mut out, |r| {
        let tri = if cfg!(target_endian = "little") {
            bytemuck::pod_read_unaligned::<[u32; 3]>(&r[at + 1..at + 13])
        } else {
            let index = |j: usize| {
                let o = at + 1 + 4 * j;
                u32::from_le_bytes([r[o], r[o + 1], r[o + 2], r[o + 3]])
            };
            [index(0), index(1), index(2)]
        };
        // A signed index below zero reads as one above any vertex count here.
        let fine = r[at] == 3
            && tri.iter().all(|&i| (i as u64) < vertex_count)
            && has_area(vertex(tri[0]), vertex(tri[1]), vertex(tri[2]));
        (tri, fine)
    })?;
    Some(bytemuck::allocation::cast_vec(out))
}
