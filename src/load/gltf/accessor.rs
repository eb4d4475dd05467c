//! Accessors read into whitted's arrays: every byte range checked against its buffer view and
//! buffer before anything is allocated or read, strides and normalized integers honoured,
//! sparse substitutions applied (glTF 2.0, "Accessors"). Tightly packed floats and `u32`
//! indices, what exporters write for large meshes, are one copy each.

use super::file::Source;
use crate::page_buffer::PageBuffer;
use gltf::accessor::{DataType, Dimensions};
use rayon::prelude::*;

/// Elements converted per parallel piece.
const PIECE: usize = 1 << 15;

/// Where an accessor's elements are: buffer `buffer` from byte `start`, `stride` apart,
/// `span` bytes from the first element's start to the last one's end.
struct Layout {
    buffer: usize,
    start: usize,
    stride: usize,
    span: usize,
}

impl Layout {
    /// The bytes of the elements (and of whatever lies between them).
    fn bytes<'s>(&self, source: &'s Source) -> Result<std::borrow::Cow<'s, [u8]>, String> {
        source.range(self.buffer, self.start, self.span)
    }
}

fn components(d: Dimensions) -> usize {
    match d {
        Dimensions::Scalar => 1,
        Dimensions::Vec2 => 2,
        Dimensions::Vec3 => 3,
        Dimensions::Vec4 | Dimensions::Mat2 => 4,
        Dimensions::Mat3 => 9,
        Dimensions::Mat4 => 16,
    }
}

fn type_name(d: Dimensions) -> &'static str {
    match d {
        Dimensions::Scalar => "SCALAR",
        Dimensions::Vec2 => "VEC2",
        Dimensions::Vec3 => "VEC3",
        Dimensions::Vec4 => "VEC4",
        Dimensions::Mat2 => "MAT2",
        Dimensions::Mat3 => "MAT3",
        Dimensions::Mat4 => "MAT4",
    }
}

/// Where buffer view `view`'s `count` elements of `size` bytes from `offset` are: `Err` if
/// they would run past the view or the view past its buffer.
fn layout(
    source: &Source,
    view: &gltf::buffer::View,
    offset: usize,
    count: usize,
    size: usize,
) -> Result<Layout, String> {
    let buffer = view.buffer().index();
    let buffer_len = source.buffer_len(buffer);
    let view_end = view.offset().checked_add(view.length());
    if view_end.is_none_or(|end| end > buffer_len) {
        return Err(format!(
            "its buffer view {} (bytes {}..{}) runs past the end of buffer {buffer} ({buffer_len} bytes)",
            view.index(),
            view.offset(),
            view.offset().saturating_add(view.length()),
        ));
    }
    let stride = view.stride().unwrap_or(size);
    if stride < size {
        return Err(format!(
            "its buffer view {} has a byteStride of {stride}, less than an element's {size} bytes",
            view.index()
        ));
    }
    let need = match count {
        0 => Some(offset),
        n => (n - 1).checked_mul(stride).and_then(|b| b.checked_add(offset + size)),
    };
    match need {
        Some(end) if end <= view.length() => Ok(Layout {
            buffer,
            start: view.offset() + offset.min(view.length()),
            stride,
            span: end - offset.min(end),
        }),
        _ => Err(format!(
            "its {count} elements of {size} bytes from byte {offset} run past the end of buffer view {} ({} bytes)",
            view.index(),
            view.length()
        )),
    }
}

/// One component at `b` of type `t`, as a float (normalized integers to [0, 1] or [−1, 1]).
#[inline]
fn component(b: &[u8], t: DataType, normalized: bool) -> f32 {
    let (v, scale) = match t {
        DataType::F32 => return f32::from_le_bytes([b[0], b[1], b[2], b[3]]),
        DataType::I8 => (b[0] as i8 as f32, 127.0),
        DataType::U8 => (b[0] as f32, 255.0),
        DataType::I16 => (i16::from_le_bytes([b[0], b[1]]) as f32, 32767.0),
        DataType::U16 => (u16::from_le_bytes([b[0], b[1]]) as f32, 65535.0),
        DataType::U32 => (u32::from_le_bytes([b[0], b[1], b[2], b[3]]) as f32, 4294967295.0),
    };
    if normalized {
        (v / scale).max(-1.0)
    } else {
        v
    }
}

/// Refuses an accessor whose elements would not fit in memory (a sparse accessor without a
/// buffer view can claim any count: nothing in the file bounds it).
fn check_count(count: usize, n: usize) -> Result<(), String> {
    let bytes = (count as u64).saturating_mul(4 * n as u64);
    let limit = crate::util::memory::available_bytes().unwrap_or(u64::MAX / 2);
    if bytes > limit {
        return Err(format!(
            "it claims {count} elements ({:.1} GiB), more than this machine's free memory",
            bytes as f64 / (1u64 << 30) as f64
        ));
    }
    Ok(())
}

/// The accessor's `n`-component float elements, flat, with room for `spare` more values (a
/// mesh pads its positions by one).
pub fn floats(source: &Source, acc: &gltf::Accessor, n: usize, spare: usize) -> Result<PageBuffer<f32>, String> {
    let d = acc.dimensions();
    if components(d) != n {
        return Err(format!("it is {}, where {n} components are needed", type_name(d)));
    }
    let (t, count) = (acc.data_type(), acc.count());
    check_count(count, n)?;
    let mut out = PageBuffer::zeroed_with_room(count * n, spare);
    if let Some(view) = acc.view() {
        let size = acc.size();
        let at = layout(source, &view, acc.offset(), count, size)?;
        let normalized = acc.normalized();
        let csize = size / n;
        if t == DataType::F32 && at.stride == size && cfg!(target_endian = "little") {
            source.read_into(at.buffer, at.start, bytemuck::cast_slice_mut(&mut out[..]))?;
        } else {
            let (bytes, stride) = (at.bytes(source)?, at.stride);
            let bytes: &[u8] = &bytes;
            out.par_chunks_mut(PIECE * n).enumerate().for_each(|(k, piece)| {
                for (i, e) in piece.chunks_exact_mut(n).enumerate() {
                    let base = (k * PIECE + i) * stride;
                    for (c, v) in e.iter_mut().enumerate() {
                        *v = component(&bytes[base + c * csize..], t, normalized);
                    }
                }
            });
        }
    }
    if let Some(sparse) = acc.sparse() {
        apply_sparse(source, acc, &sparse, n, &mut out)?;
    }
    Ok(out)
}

/// Replaces the elements a sparse accessor lists.
fn apply_sparse(
    source: &Source,
    acc: &gltf::Accessor,
    sparse: &gltf::accessor::sparse::Sparse,
    n: usize,
    out: &mut [f32],
) -> Result<(), String> {
    let count = sparse.count();
    let (t, normalized) = (acc.data_type(), acc.normalized());
    let csize = acc.size() / n;
    let idx = sparse.indices();
    let isize = match idx.index_type() {
        gltf::accessor::sparse::IndexType::U8 => 1,
        gltf::accessor::sparse::IndexType::U16 => 2,
        gltf::accessor::sparse::IndexType::U32 => 4,
    };
    let ia = layout(source, &idx.view(), idx.offset(), count, isize).map_err(|e| format!("its sparse indices: {e}"))?;
    let values = sparse.values();
    let va = layout(source, &values.view(), values.offset(), count, acc.size())
        .map_err(|e| format!("its sparse values: {e}"))?;
    let (ib, vb) = (ia.bytes(source)?, va.bytes(source)?);
    for k in 0..count {
        let b = &ib[k * isize..];
        let i = match isize {
            1 => b[0] as usize,
            2 => u16::from_le_bytes([b[0], b[1]]) as usize,
            _ => u32::from_le_bytes([b[0], b[1], b[2], b[3]]) as usize,
        };
        if i >= acc.count() {
            return Err(format!("its sparse index {i} is past its {} elements", acc.count()));
        }
        for c in 0..n {
            out[i * n + c] = component(&vb[k * va.stride + c * csize..], t, normalized);
        }
    }
    Ok(())
}

/// A scalar accessor of unsigned integers (a primitive's indices).
pub fn indices(source: &Source, acc: &gltf::Accessor) -> Result<PageBuffer<u32>, String> {
    if acc.dimensions() != Dimensions::Scalar {
        return Err(format!("indices are {}, not SCALAR", type_name(acc.dimensions())));
    }
    let t = acc.data_type();
    if !matches!(t, DataType::U8 | DataType::U16 | DataType::U32) {
        return Err(format!("indices are of type {t:?}, not an unsigned integer"));
    }
    if acc.sparse().is_some() {
        return Err("it is a sparse accessor of indices, which whitted does not read".into());
    }
    let count = acc.count();
    check_count(count, 1)?;
    let mut out = PageBuffer::zeroed(count);
    if let Some(view) = acc.view() {
        let size = acc.size();
        let at = layout(source, &view, acc.offset(), count, size)?;
        if t == DataType::U32 && at.stride == 4 && cfg!(target_endian = "little") {
            source.read_into(at.buffer, at.start, bytemuck::cast_slice_mut(&mut out[..]))?;
        } else {
            let (bytes, stride) = (at.bytes(source)?, at.stride);
            let bytes: &[u8] = &bytes;
            out.par_chunks_mut(PIECE).enumerate().for_each(|(k, piece)| {
                for (i, v) in piece.iter_mut().enumerate() {
                    let b = &bytes[(k * PIECE + i) * stride..];
                    *v = match t {
                        DataType::U8 => b[0] as u32,
                        DataType::U16 => u16::from_le_bytes([b[0], b[1]]) as u32,
                        _ => u32::from_le_bytes([b[0], b[1], b[2], b[3]]),
                    };
                }
            });
        }
    }
    Ok(out)
}
