//! The fast path of binary PLY bodies: elements whose entries all have one size, decoded in
//! parallel as arrays of records.

use super::header::{vertex_layout, Element, Property, Scalar};
use super::Body;

/// What the fast path for binary elements of fixed-size entries made.
pub(super) enum Fixed {
    /// Positions (with room for the mesh's padding), normals and texture coordinates.
    Vertices(Vec<f32>, Vec<f32>, Vec<f32>),
    /// Triangle indices, every one in range.
    Triangles(Vec<u32>),
    /// A face (its number) refers to a vertex that does not exist.
    BadIndex(usize, u64),
    /// An element whisted does not use, stepped over.
    Skipped,
}

/// Binary elements whose entries all have the same size (no lists; or faces that are all
/// triangles, as most binary PLYs hold) are read in parallel as an array of records, since
/// nothing in one entry says where the next starts. `None`: the general path reads it (the
/// count was checked against the bytes left before this is called).
pub(super) fn fixed_records(
    e: &Element,
    body: &mut Body,
    face_list: Option<usize>,
    vertices: Option<u64>,
) -> Option<Fixed> {
    use rayon::prelude::*;
    let big = body.big;
    let count = e.count as usize;
    // Offsets of each scalar property in a record, and where a triangle's list sits.
    let mut offsets = Vec::with_capacity(e.properties.len());
    let mut size = 0;
    let mut list_at = None;
    for (k, p) in e.properties.iter().enumerate() {
        match p {
            Property::Scalar(_, t) => {
                offsets.push(size);
                size += t.size();
            }
            Property::List(_, c, t) if face_list == Some(k) => {
                offsets.push(size);
                list_at = Some((size, *c, *t));
                size += c.size() + 3 * t.size();
            }
            Property::List(..) => return None,
        }
    }
    let bytes = body.bytes.get(body.at..body.at + count.checked_mul(size)?)?;
    let records = || bytes.par_chunks_exact(size.max(1));
    let result = if e.name == "vertex" {
        let layout = vertex_layout(e);
        let types: Vec<Scalar> = e
            .properties
            .iter()
            .map(|p| match p {
                Property::Scalar(_, t) => *t,
                Property::List(_, c, _) => *c,
            })
            .collect();
        let (types, offsets) = (&types, &offsets);
        // The common case, little-endian f32 everywhere, read without the general conversion.
        let all_f32_le = !big && types.iter().all(|t| *t == Scalar::F32);
        let gather = |props: &[Option<usize>], pad: usize| -> Vec<f32> {
            if all_f32_le {
                match *props {
                    [Some(a), Some(b), Some(c)] => {
                        return gather_f32_le(bytes, size, [a, b, c].map(|p| offsets[p]), pad)
                    }
                    [Some(a), Some(b)] => return gather_f32_le(bytes, size, [a, b].map(|p| offsets[p]), pad),
                    _ => {}
                }
            }
            let props: Vec<usize> = props.iter().flatten().copied().collect();
            let w = props.len();
            let mut out = vec![0f32; w * count];
            out.par_chunks_mut(w * 4096)
                .zip(bytes.par_chunks(size * 4096))
                .for_each(|(dst, src)| {
                    for (d, r) in dst.chunks_exact_mut(w).zip(src.chunks_exact(size)) {
                        for (x, &a) in d.iter_mut().zip(&props) {
                            let o = offsets[a];
                            *x = if all_f32_le {
                                f32::from_le_bytes([r[o], r[o + 1], r[o + 2], r[o + 3]])
                            } else {
                                types[a].read(&r[o..], big) as f32
                            };
                        }
                    }
                });
            out.reserve_exact(pad);
            out
        };
        let positions = gather(&layout.xyz, 1);
        let normals = if layout.normal.iter().all(Option::is_some) {
            gather(&layout.normal, 0)
        } else {
            Vec::new()
        };
        let uvs = if layout.uv.iter().all(Option::is_some) {
            gather(&layout.uv, 0)
        } else {
            Vec::new()
        };
        Fixed::Vertices(positions, normals, uvs)
    } else if let Some((at, c, t)) = list_at {
        let nv = vertices?;
        if !records().all(|r| c.read(&r[at..], big) == 3.0) {
            return None; // polygons, or a count that is wrong: the general path says which
        }
        if matches!(t, Scalar::F32 | Scalar::F64) {
            return None; // float indices: the general path checks each is whole
        }
        let first = at + c.size();
        // The common case, 32-bit little-endian indices, read without the general conversion.
        let u32_le = !big && matches!(t, Scalar::I32 | Scalar::U32);
        if u32_le && matches!(c, Scalar::U8 | Scalar::I8) {
            if let Some(out) = triangles_u32_le(bytes, size, at, nv, t == Scalar::I32) {
                body.at += count * size;
                return Some(Fixed::Triangles(out));
            }
        }
        let signed = t == Scalar::I32;
        let index = |r: &[u8], j: usize| -> f64 {
            if u32_le {
                let o = first + 4 * j;
                let x = u32::from_le_bytes([r[o], r[o + 1], r[o + 2], r[o + 3]]);
                if signed {
                    x as i32 as f64
                } else {
                    x as f64
                }
            } else {
                t.read(&r[first + j * t.size()..], big)
            }
        };
        let in_range = |x: f64| x >= 0.0 && x < nv as f64;
        let mut out = vec![0u32; 3 * count];
        let all_in_range = out
            .par_chunks_mut(3 * 4096)
            .zip(bytes.par_chunks(size * 4096))
            .map(|(dst, src)| {
                let mut ok = true;
                for (d, r) in dst.chunks_exact_mut(3).zip(src.chunks_exact(size)) {
                    for (j, x) in d.iter_mut().enumerate() {
                        let i = index(r, j);
                        ok &= in_range(i);
                        *x = i as u32;
                    }
                }
                ok
            })
            .reduce(|| true, |a, b| a && b);
        if !all_in_range {
            // Rare: find the first offender for the message.
            let (face, r) = bytes
                .chunks_exact(size)
                .enumerate()
                .find(|(_, r)| !(0..3).all(|j| in_range(index(r, j))))?;
            let bad = (0..3).map(|j| index(r, j)).find(|&x| !in_range(x)).unwrap_or(0.0);
            return Some(Fixed::BadIndex(face, bad as u64));
        }
        Fixed::Triangles(out)
    } else {
        Fixed::Skipped
    };
    body.at += count * size;
    Some(result)
}

/// The properties at byte offsets `offsets` of each `size`-byte record, little-endian `f32`s, as
/// a flat array with room for `pad` more values. One pass, written in place (no zeroing first).
fn gather_f32_le<const W: usize>(bytes: &[u8], size: usize, offsets: [usize; W], pad: usize) -> Vec<f32> {
    use rayon::prelude::*;
    let count = bytes.len() / size;
    let mut out: Vec<[f32; W]> = Vec::with_capacity(count + pad.div_ceil(W));
    out.par_extend(
        bytes
            .par_chunks_exact(size)
            .map(|r| offsets.map(|o| f32::from_le_bytes([r[o], r[o + 1], r[o + 2], r[o + 3]]))),
    );
    // Same alignment, and the length and capacity are whole numbers of f32s.
    bytemuck::allocation::cast_vec(out)
}

/// Faces of a one-byte count (at byte `at`) and three 32-bit little-endian indices after it,
/// read in one pass that also checks each count is 3 and each index below `vertices`; `None`
/// when one is not (the slower paths then find which and say so).
fn triangles_u32_le(bytes: &[u8], size: usize, at: usize, vertices: u64, signed: bool) -> Option<Vec<u32>> {
    use rayon::prelude::*;
    use std::sync::atomic::{AtomicBool, Ordering};
    let bad = AtomicBool::new(false);
    let count = bytes.len() / size;
    // A signed index below zero reads as one above every 32-bit vertex count.
    let limit = if signed {
        vertices.min(i32::MAX as u64 + 1)
    } else {
        vertices
    };
    let mut out: Vec<[u32; 3]> = Vec::with_capacity(count);
    out.par_extend(bytes.par_chunks_exact(size).map(|r| {
        let i = |j: usize| {
            let o = at + 1 + 4 * j;
            u32::from_le_bytes([r[o], r[o + 1], r[o + 2], r[o + 3]])
        };
        let tri = [i(0), i(1), i(2)];
        if r[at] != 3 || tri.iter().any(|&i| i as u64 >= limit) {
            bad.store(true, Ordering::Relaxed);
        }
        tri
    }));
    if bad.load(Ordering::Relaxed) {
        return None;
    }
    Some(bytemuck::allocation::cast_vec(out))
}
