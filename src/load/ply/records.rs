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
    let (offsets, size, list_at) = record_layout(e, face_list)?;
    let count = e.count as usize;
    let records = Records {
        bytes: body.bytes.get(body.at..body.at + count.checked_mul(size)?)?,
        size,
        count,
        big: body.big,
    };
    let result = if e.name == "vertex" {
        records.vertices(e, &offsets)
    } else if let Some(list) = list_at {
        records.triangles(list, vertices?)?
    } else {
        Fixed::Skipped
    };
    body.at += count * size;
    Some(result)
}

/// Where a triangle's list sits in a record: its offset, count type and index type.
type ListAt = (usize, Scalar, Scalar);

/// The offset of each property in a record, the record's size, and where the face list sits;
/// `None` when the entries have no one size (a list other than a face's).
fn record_layout(e: &Element, face_list: Option<usize>) -> Option<(Vec<usize>, usize, Option<ListAt>)> {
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
    Some((offsets, size, list_at))
}

/// An element's body as `count` records of `size` bytes.
struct Records<'a> {
    bytes: &'a [u8],
    size: usize,
    count: usize,
    big: bool,
}

impl Records<'_> {
    /// The vertices' positions, normals and texture coordinates.
    fn vertices(&self, e: &Element, offsets: &[usize]) -> Fixed {
        let layout = vertex_layout(e);
        let types: Vec<Scalar> = e
            .properties
            .iter()
            .map(|p| match p {
                Property::Scalar(_, t) => *t,
                Property::List(_, c, _) => *c,
            })
            .collect();
        let positions = self.gather(&types, offsets, &layout.xyz, 1);
        let normals = if layout.normal.iter().all(Option::is_some) {
            self.gather(&types, offsets, &layout.normal, 0)
        } else {
            Vec::new()
        };
        let uvs = if layout.uv.iter().all(Option::is_some) {
            self.gather(&types, offsets, &layout.uv, 0)
        } else {
            Vec::new()
        };
        Fixed::Vertices(positions, normals, uvs)
    }

    /// The properties `props` of every record as `f32`s, with room for `pad` more.
    fn gather(&self, types: &[Scalar], offsets: &[usize], props: &[Option<usize>], pad: usize) -> Vec<f32> {
        use rayon::prelude::*;
        let (size, big) = (self.size, self.big);
        // The common case, little-endian f32 everywhere, read without the general conversion.
        let all_f32_le = !big && types.iter().all(|t| *t == Scalar::F32);
        let props: Vec<usize> = props.iter().flatten().copied().collect();
        let w = props.len();
        let mut out = vec![0f32; w * self.count];
        out.par_chunks_mut(w * 4096)
            .zip(self.bytes.par_chunks(size * 4096))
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
    }

    /// The triangles of faces that are all triangles with whole indices, checked against the
    /// `nv` vertices; `None` for the general path.
    fn triangles(&self, (at, c, t): ListAt, nv: u64) -> Option<Fixed> {
        use rayon::prelude::*;
        let (size, big) = (self.size, self.big);
        if !self
            .bytes
            .par_chunks_exact(size.max(1))
            .all(|r| c.read(&r[at..], big) == 3.0)
        {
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
        let mut out = vec![0u32; 3 * self.count];
        let all_in_range = out
            .par_chunks_mut(3 * 4096)
            .zip(self.bytes.par_chunks(size * 4096))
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
            let (face, r) = self
                .bytes
                .chunks_exact(size)
                .enumerate()
                .find(|(_, r)| !(0..3).all(|j| in_range(index(r, j))))?;
            let bad = (0..3).map(|j| index(r, j)).find(|&x| !in_range(x)).unwrap_or(0.0);
            return Some(Fixed::BadIndex(face, bad as u64));
        }
        Some(Fixed::Triangles(out))
    }
}
