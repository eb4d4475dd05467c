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
