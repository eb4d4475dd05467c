//! PLY meshes (Turk's format, as scanners and the Stanford repository write it): `ascii`,
//! `binary_little_endian` and `binary_big_endian`; vertex `x y z` (any numeric type), optional
//! `nx ny nz`, texture coordinates under their common names (`u v`, `s t`, `texture_u
//! texture_v`, `texture_s texture_t`); faces as a list property (`vertex_indices` or
//! `vertex_index`, any count and index types), polygons triangulated as OBJ's are. Other
//! elements and properties are skipped. Every count is checked against the bytes left before
//! anything is allocated for it, so a header claiming billions of elements in a small file is
//! an error, not an allocation.

use super::triangulate::triangulate;
use super::Mesh;
use crate::error::{Error, Result};
use std::path::Path;

/// The longest header read (real ones are a few hundred bytes).
const MAX_HEADER: usize = 1 << 20;

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Format {
    Ascii,
    Little,
    Big,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Scalar {
    I8,
    U8,
    I16,
    U16,
    I32,
    U32,
    F32,
    F64,
}

impl Scalar {
    fn parse(name: &str) -> Option<Scalar> {
        Some(match name {
            "char" | "int8" => Scalar::I8,
            "uchar" | "uint8" => Scalar::U8,
            "short" | "int16" => Scalar::I16,
            "ushort" | "uint16" => Scalar::U16,
            "int" | "int32" => Scalar::I32,
            "uint" | "uint32" => Scalar::U32,
            "float" | "float32" => Scalar::F32,
            "double" | "float64" => Scalar::F64,
            _ => return None,
        })
    }

    fn size(self) -> usize {
        match self {
            Scalar::I8 | Scalar::U8 => 1,
            Scalar::I16 | Scalar::U16 => 2,
            Scalar::I32 | Scalar::U32 | Scalar::F32 => 4,
            Scalar::F64 => 8,
        }
    }

    /// The value at the start of `b` (at least `size` bytes) as f64.
    #[inline(always)]
    fn read(self, b: &[u8], big: bool) -> f64 {
        macro_rules! get {
            ($t:ty, $n:expr) => {{
                let a: [u8; $n] = b[..$n].try_into().unwrap_or([0; $n]);
                (if big {
                    <$t>::from_be_bytes(a)
                } else {
                    <$t>::from_le_bytes(a)
                }) as f64
            }};
        }
        match self {
            Scalar::I8 => b[0] as i8 as f64,
            Scalar::U8 => b[0] as f64,
            Scalar::I16 => get!(i16, 2),
            Scalar::U16 => get!(u16, 2),
            Scalar::I32 => get!(i32, 4),
            Scalar::U32 => get!(u32, 4),
            Scalar::F32 => get!(f32, 4),
            Scalar::F64 => get!(f64, 8),
        }
    }
}

#[derive(Clone, Debug)]
enum Property {
    Scalar(String, Scalar),
    List(String, Scalar, Scalar),
}

#[derive(Clone, Debug)]
struct Element {
    name: String,
    count: u64,
    properties: Vec<Property>,
}

struct Header {
    format: Format,
    elements: Vec<Element>,
    /// Where the body starts.
    body: usize,
}

fn bad(path: &Path, message: impl Into<String>) -> Error {
    Error::Obj {
        path: path.into(),
        message: message.into(),
    }
}

fn header(path: &Path, bytes: &[u8]) -> Result<Header> {
    let limit = bytes.len().min(MAX_HEADER);
    let end = (0..limit.saturating_sub(10))
        .find(|&i| bytes[i..].starts_with(b"end_header") && (i == 0 || bytes[i - 1] == b'\n'))
        .ok_or_else(|| bad(path, "PLY header has no end_header line (or is not a PLY file)"))?;
    let mut body = end + b"end_header".len();
    match bytes.get(body..body + 2) {
        Some([b'\r', b'\n']) => body += 2,
        _ if bytes.get(body) == Some(&b'\n') => body += 1,
        _ => {}
    }
    let text = String::from_utf8_lossy(&bytes[..end]);
    let mut lines = text.lines().enumerate();
    if lines.next().map(|(_, l)| l.trim()) != Some("ply") {
        return Err(bad(path, "not a PLY file (its first line is not 'ply')"));
    }
    let mut format = None;
    let mut elements: Vec<Element> = Vec::new();
    for (k, line) in lines {
        let n = k + 1;
        let words: Vec<&str> = line.split_whitespace().collect();
        match words.as_slice() {
            [] | ["comment", ..] | ["obj_info", ..] => {}
            ["format", f, _version] => {
                format = Some(match *f {
                    "ascii" => Format::Ascii,
                    "binary_little_endian" => Format::Little,
                    "binary_big_endian" => Format::Big,
                    other => return Err(bad(path, format!("line {n}: unknown PLY format '{other}'"))),
                })
            }
            ["element", name, count] => {
                let count = count
                    .parse::<u64>()
                    .map_err(|_| bad(path, format!("line {n}: element count '{count}' is not a number")))?;
                elements.push(Element {
                    name: name.to_string(),
                    count,
                    properties: Vec::new(),
                });
            }
            ["property", "list", count_type, index_type, name] => {
                let (Some(c), Some(i)) = (Scalar::parse(count_type), Scalar::parse(index_type)) else {
                    return Err(bad(
                        path,
                        format!("line {n}: unknown property type in '{}'", line.trim()),
                    ));
                };
                if matches!(c, Scalar::F32 | Scalar::F64) {
                    return Err(bad(path, format!("line {n}: a list count must be an integer type")));
                }
                let e = elements
                    .last_mut()
                    .ok_or_else(|| bad(path, format!("line {n}: property before any element")))?;
                e.properties.push(Property::List(name.to_string(), c, i));
            }
            ["property", t, name] => {
                let t = Scalar::parse(t).ok_or_else(|| bad(path, format!("line {n}: unknown property type '{t}'")))?;
                let e = elements
                    .last_mut()
                    .ok_or_else(|| bad(path, format!("line {n}: property before any element")))?;
                e.properties.push(Property::Scalar(name.to_string(), t));
            }
            _ => {
                return Err(bad(
                    path,
                    format!("line {n}: cannot read PLY header line '{}'", line.trim()),
                ))
            }
        }
    }
    let format = format.ok_or_else(|| bad(path, "PLY header has no format line"))?;
    Ok(Header { format, elements, body })
}

/// Where each wanted vertex property is in a vertex record.
#[derive(Default)]
struct VertexLayout {
    xyz: [Option<usize>; 3],
    normal: [Option<usize>; 3],
    uv: [Option<usize>; 2],
}

fn vertex_layout(e: &Element) -> VertexLayout {
    let find = |names: &[&str]| {
        e.properties
            .iter()
            .position(|p| matches!(p, Property::Scalar(n, _) if names.contains(&n.as_str())))
    };
    VertexLayout {
        xyz: [find(&["x"]), find(&["y"]), find(&["z"])],
        normal: [find(&["nx"]), find(&["ny"]), find(&["nz"])],
        uv: [
            find(&["u", "s", "texture_u", "texture_s"]),
            find(&["v", "t", "texture_v", "texture_t"]),
        ],
    }
}

/// A reader over the body that knows how many bytes are left.
struct Body<'a> {
    bytes: &'a [u8],
    at: usize,
    big: bool,
}

impl Body<'_> {
    fn left(&self) -> usize {
        self.bytes.len() - self.at
    }
}

/// The mesh of a PLY file.
pub fn load(path: &Path) -> Result<Mesh> {
    let meta = std::fs::metadata(path).map_err(|e| Error::io(path, e))?;
    if meta.is_dir() {
        return Err(bad(path, "is a directory, not a PLY file"));
    }
    let bytes = read_parallel(path)?;
    parse(path, &bytes)
}

/// The file's bytes, read by all cores at once (reading from the page cache is a copy, which
/// one core does at half the speed of two).
fn read_parallel(path: &Path) -> Result<Vec<u8>> {
    use rayon::prelude::*;
    let io = |e| Error::io(path, e);
    #[cfg(unix)]
    {
        use std::os::unix::fs::FileExt;
        const PIECE: usize = 8 << 20;
        let file = std::fs::File::open(path).map_err(io)?;
        let len = file.metadata().map_err(io)?.len() as usize;
        let mut buf = vec![0u8; len];
        buf.par_chunks_mut(PIECE)
            .enumerate()
            .try_for_each(|(k, piece)| file.read_exact_at(piece, (k * PIECE) as u64))
            .map_err(io)?;
        Ok(buf)
    }
    #[cfg(not(unix))]
    {
        std::fs::read(path).map_err(io)
    }
}

fn parse(path: &Path, bytes: &[u8]) -> Result<Mesh> {
    let h = header(path, bytes)?;
    let mut positions: Vec<f32> = Vec::new();
    let mut normals: Vec<f32> = Vec::new();
    let mut uvs: Vec<f32> = Vec::new();
    let mut indices: Vec<u32> = Vec::new();
    let mut vertices: Option<u64> = None;
    let mut ascii = AsciiBody {
        text: &bytes[h.body..],
        at: 0,
        line: 0,
    };
    let mut body = Body {
        bytes: &bytes[h.body..],
        at: 0,
        big: h.format == Format::Big,
    };
    let mut polygon = Vec::new();
    let mut corners = Vec::new();
    let mut tris = Vec::new();
    for e in &h.elements {
        let is_vertex = e.name == "vertex";
        let face_list = (e.name == "face")
            .then(|| {
                e.properties
                    .iter()
                    .position(|p| matches!(p, Property::List(n, ..) if n == "vertex_indices" || n == "vertex_index"))
            })
            .flatten();
        let layout = vertex_layout(e);
        if is_vertex {
            if layout.xyz.iter().any(Option::is_none) {
                return Err(bad(path, "the vertex element has no x, y and z properties"));
            }
            if vertices.is_some() {
                return Err(bad(path, "more than one vertex element"));
            }
            vertices = Some(e.count);
        }
        let has_normals = layout.normal.iter().all(Option::is_some);
        let has_uvs = layout.uv.iter().all(Option::is_some);
        // Each entry is at least this many bytes (binary) or one line (ascii): refuse counts the
        // rest of the file cannot hold before reserving anything for them.
        let min_bytes: usize = e
            .properties
            .iter()
            .map(|p| match p {
                Property::Scalar(_, t) => t.size(),
                Property::List(_, c, _) => c.size(),
            })
            .sum::<usize>()
            .max(1);
        let (left, unit) = match h.format {
            Format::Ascii => (ascii.text.len() - ascii.at, 2usize), // a value and a line end
            _ => (body.left(), min_bytes),
        };
        if e.count > (left / unit) as u64 {
            return Err(bad(
                path,
                format!(
                    "the header claims {} {} elements, more than the {} bytes after it can hold",
                    e.count, e.name, left
                ),
            ));
        }
        let count = e.count as usize;
        if is_vertex {
            positions.reserve_exact(3 * count + 1);
            if has_normals {
                normals.reserve_exact(3 * count);
            }
            if has_uvs {
                uvs.reserve_exact(2 * count);
            }
        }
        if h.format != Format::Ascii {
            if let Some(done) = fixed_records(e, &mut body, face_list, vertices) {
                match done {
                    Fixed::Vertices(p, n, t) => {
                        positions = p;
                        normals = n;
                        uvs = t;
                    }
                    Fixed::Triangles(t) => indices.extend(t),
                    Fixed::BadIndex(face, i) => {
                        return Err(bad(
                            path,
                            format!(
                                "face {face} refers to vertex {i}, but the file has {} vertices",
                                vertices.unwrap_or(0)
                            ),
                        ))
                    }
                    Fixed::Skipped => {}
                }
                continue;
            }
        }
        let mut values: Vec<f64> = vec![0.0; e.properties.len()];
        for entry in 0..count {
            polygon.clear();
            // Read one entry's scalar values (and the face list, if this is it).
            for (k, p) in e.properties.iter().enumerate() {
                let want_list = face_list == Some(k);
                match (h.format, p) {
                    (Format::Ascii, Property::Scalar(..)) => values[k] = ascii.number(path)?,
                    (Format::Ascii, Property::List(..)) => {
                        let n = ascii.number(path)?;
                        if !(n >= 0.0 && n.fract() == 0.0) {
                            return Err(bad(
                                path,
                                format!("line {}: list count {n} is not a count", ascii.line_no()),
                            ));
                        }
                        for _ in 0..n as u64 {
                            let x = ascii.number(path)?;
                            if want_list {
                                polygon.push(x);
                            }
                        }
                    }
                    (_, Property::Scalar(_, t)) => {
                        if body.left() < t.size() {
                            return Err(truncated(path, e, entry));
                        }
                        values[k] = t.read(&body.bytes[body.at..], body.big);
                        body.at += t.size();
                    }
                    (_, Property::List(_, c, t)) => {
                        if body.left() < c.size() {
                            return Err(truncated(path, e, entry));
                        }
                        let n = c.read(&body.bytes[body.at..], body.big);
                        body.at += c.size();
                        if n < 0.0 {
                            return Err(bad(path, format!("{} {entry}: a negative list count", e.name)));
                        }
                        let n = n as usize;
                        if body.left() < n * t.size() {
                            return Err(truncated(path, e, entry));
                        }
                        if want_list {
                            for j in 0..n {
                                polygon.push(t.read(&body.bytes[body.at + j * t.size()..], body.big));
                            }
                        }
                        body.at += n * t.size();
                    }
                }
            }
            if h.format == Format::Ascii {
                ascii.end_line(path)?;
            }
            if is_vertex {
                for a in layout.xyz.iter().flatten() {
                    positions.push(values[*a] as f32);
                }
                if has_normals {
                    normals.extend(layout.normal.iter().flatten().map(|&a| values[a] as f32));
                }
                if has_uvs {
                    uvs.extend(layout.uv.iter().flatten().map(|&a| values[a] as f32));
                }
            } else if face_list.is_some() {
                let nv = vertices.ok_or_else(|| bad(path, "faces come before any vertex element"))?;
                if polygon.len() < 3 {
                    return Err(bad(
                        path,
                        format!("face {entry} has {} vertices; a face needs at least 3", polygon.len()),
                    ));
                }
                if let Some(&i) = polygon
                    .iter()
                    .find(|&&i| !(i >= 0.0 && i < nv as f64 && i.fract() == 0.0))
                {
                    return Err(bad(
                        path,
                        format!("face {entry} refers to vertex {i}, but the file has {nv} vertices"),
                    ));
                }
                if polygon.len() == 3 {
                    indices.extend(polygon.iter().map(|&i| i as u32));
                } else {
                    corners.clear();
                    corners.extend(polygon.iter().map(|&i| {
                        let i = 3 * i as usize;
                        glam::Vec3::new(positions[i], positions[i + 1], positions[i + 2])
                    }));
                    tris.clear();
                    triangulate(&corners, &mut tris);
                    for t in &tris {
                        indices.extend(t.iter().map(|&k| polygon[k as usize] as u32));
                    }
                }
            }
        }
    }
    if vertices.is_none() {
        return Err(bad(path, "no vertex element"));
    }
    let name = path
        .file_stem()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_default();
    let (mesh, _dropped) = Mesh::new(name, positions, normals, indices).map_err(|m| bad(path, m))?;
    if mesh.triangle_count() == 0 {
        return Err(bad(path, "no faces to render"));
    }
    if uvs.is_empty() {
        Ok(mesh)
    } else {
        mesh.with_uvs(uvs).map_err(|m| bad(path, m))
    }
}

/// What the fast path for binary elements of fixed-size entries made.
enum Fixed {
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
fn fixed_records(e: &Element, body: &mut Body, face_list: Option<usize>, vertices: Option<u64>) -> Option<Fixed> {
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

fn truncated(path: &Path, e: &Element, entry: usize) -> Error {
    bad(
        path,
        format!("the file ends inside {} {entry} of {} (truncated?)", e.name, e.count),
    )
}

/// The text body of an ascii PLY: numbers, one entry per line.
struct AsciiBody<'a> {
    text: &'a [u8],
    at: usize,
    line: usize,
}

impl AsciiBody<'_> {
    fn line_no(&self) -> usize {
        self.line + 1
    }

    fn number(&mut self, path: &Path) -> Result<f64> {
        while self.at < self.text.len() && matches!(self.text[self.at], b' ' | b'\t' | b'\r') {
            self.at += 1;
        }
        let start = self.at;
        while self.at < self.text.len() && !self.text[self.at].is_ascii_whitespace() {
            self.at += 1;
        }
        if start == self.at {
            return Err(bad(
                path,
                format!(
                    "body line {}: a value is missing (the entry ends early or the file is truncated)",
                    self.line_no()
                ),
            ));
        }
        let word = std::str::from_utf8(&self.text[start..self.at]).unwrap_or("?");
        word.parse::<f64>()
            .map_err(|_| bad(path, format!("body line {}: '{word}' is not a number", self.line_no())))
    }

    fn end_line(&mut self, path: &Path) -> Result<()> {
        while self.at < self.text.len() && matches!(self.text[self.at], b' ' | b'\t' | b'\r') {
            self.at += 1;
        }
        match self.text.get(self.at) {
            None => Ok(()),
            Some(b'\n') => {
                self.at += 1;
                self.line += 1;
                Ok(())
            }
            Some(_) => Err(bad(
                path,
                format!("body line {}: more values than the header declares", self.line_no()),
            )),
        }
    }
}

/// Writes a mesh's positions, normals (if any) and triangles as binary little-endian PLY.
pub fn write(path: &Path, positions: &[[f32; 3]], normals: &[[f32; 3]], triangles: &[[u32; 3]]) -> Result<()> {
    use std::io::Write;
    crate::render::output::atomic_write(path, |tmp| {
        let f = std::fs::File::create(tmp).map_err(|e| e.to_string())?;
        let mut w = std::io::BufWriter::new(f);
        let with_normals = normals.len() == positions.len() && !normals.is_empty();
        let mut head = format!(
            "ply\nformat binary_little_endian 1.0\ncomment generated by whitted\nelement vertex {}\nproperty float x\nproperty float y\nproperty float z\n",
            positions.len()
        );
        if with_normals {
            head += "property float nx\nproperty float ny\nproperty float nz\n";
        }
        head += &format!(
            "element face {}\nproperty list uchar uint vertex_indices\nend_header\n",
            triangles.len()
        );
        let io = |e: std::io::Error| e.to_string();
        w.write_all(head.as_bytes()).map_err(io)?;
        for (k, p) in positions.iter().enumerate() {
            for x in p {
                w.write_all(&x.to_le_bytes()).map_err(io)?;
            }
            if with_normals {
                for x in &normals[k] {
                    w.write_all(&x.to_le_bytes()).map_err(io)?;
                }
            }
        }
        for t in triangles {
            w.write_all(&[3]).map_err(io)?;
            for i in t {
                w.write_all(&i.to_le_bytes()).map_err(io)?;
            }
        }
        w.flush().map_err(io)
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn mesh(bytes: &[u8]) -> std::result::Result<Mesh, String> {
        parse(Path::new("t.ply"), bytes).map_err(|e| e.to_string())
    }

    const SQUARE: &str = "ply\nformat ascii 1.0\ncomment a unit square\nelement vertex 4\nproperty float x\nproperty float y\nproperty float z\nproperty float s\nproperty float t\nelement face 1\nproperty list uchar int vertex_index\nend_header\n0 0 0 0 0\n1 0 0 1 0\n1 1 0 1 1\n0 1 0 0 1\n4 0 1 2 3\n";

    #[test]
    fn ascii_with_texture_coordinates_and_a_quad() {
        let m = mesh(SQUARE.as_bytes()).unwrap();
        assert_eq!(m.triangle_count(), 2);
        assert!(m.has_uvs());
        assert_eq!(m.uv(2), glam::Vec2::new(1.0, 1.0));
    }

    #[test]
    fn big_and_little_endian_agree_and_other_elements_are_skipped() {
        let build = |big: bool| {
            let fmt = if big {
                "binary_big_endian"
            } else {
                "binary_little_endian"
            };
            let mut b = format!("ply\nformat {fmt} 1.0\nelement vertex 3\nproperty double x\nproperty double y\nproperty double z\nproperty uchar red\nelement face 1\nproperty uchar flags\nproperty list uchar ushort vertex_indices\nelement edge 1\nproperty int a\nproperty int b\nend_header\n").into_bytes();
            for p in [[0.0f64, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]] {
                for x in p {
                    b.extend(if big { x.to_be_bytes() } else { x.to_le_bytes() });
                }
                b.push(200);
            }
            b.extend([7, 3]);
            for i in [0u16, 1, 2] {
                b.extend(if big { i.to_be_bytes() } else { i.to_le_bytes() });
            }
            b.extend([0u8; 8]);
            b
        };
        let (a, b) = (mesh(&build(false)).unwrap(), mesh(&build(true)).unwrap());
        assert_eq!(a.triangle(0), b.triangle(0));
        assert_eq!(a.vertex(1), glam::Vec3::X);
    }

    #[test]
    fn bad_files_are_refused_with_a_reason() {
        let head = "ply\nformat binary_little_endian 1.0\nelement vertex 3\nproperty float x\nproperty float y\nproperty float z\nelement face 1\nproperty list uchar int vertex_indices\nend_header\n";
        let mut good = head.as_bytes().to_vec();
        for x in [0f32, 0., 0., 1., 0., 0., 0., 1., 0.] {
            good.extend(x.to_le_bytes());
        }
        good.push(3);
        for i in [0i32, 1, 2] {
            good.extend(i.to_le_bytes());
        }
        assert!(mesh(&good).is_ok());
        let with = |from: &str, to: &str| {
            let end = good.windows(11).position(|w| w == b"end_header\n").unwrap() + 11;
            let head = String::from_utf8_lossy(&good[..end]).replace(from, to);
            [head.as_bytes(), &good[end..]].concat()
        };
        let mut oob = good.clone();
        let n = oob.len();
        oob[n - 4..].copy_from_slice(&7i32.to_le_bytes());
        let mut two = good.clone();
        let at = n - 13;
        two[at] = 2;
        let mut nan = good.clone();
        nan[head.len()..head.len() + 4].copy_from_slice(&f32::NAN.to_le_bytes());
        for (bytes, want) in [
            (good[..good.len() - 3].to_vec(), "ends inside face 0"),
            (with("element vertex 3", "element vertex 4294967296"), "more than the"),
            (with("element face 1", "element face 4000000000"), "more than the"),
            (oob, "refers to vertex 7"),
            (two, "a face needs at least 3"),
            (
                with("binary_little_endian", "binary_middle_endian"),
                "unknown PLY format",
            ),
            (nan, "non-finite"),
            (head.replace("end_header\n", "").into_bytes(), "no end_header"),
            (b"solid cube\nfacet normal 0 0 1\n".to_vec(), "no end_header"),
            (
                with("property float z", "property quad z"),
                "unknown property type 'quad'",
            ),
        ] {
            let e = mesh(&bytes).unwrap_err();
            assert!(e.contains(want), "{want}: {e}");
        }
    }
}
