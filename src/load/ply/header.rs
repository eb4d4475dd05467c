//! The PLY header: format, elements and their properties, and where a vertex record keeps
//! the properties whitted reads.

use super::bad;
use crate::error::Result;
use std::path::Path;

/// The longest header read (real ones are a few hundred bytes).
pub(super) const MAX_HEADER: usize = 1 << 20;

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(super) enum Format {
    Ascii,
    Little,
    Big,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(super) enum Scalar {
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
    pub(super) fn parse(name: &str) -> Option<Scalar> {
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

    pub(super) fn size(self) -> usize {
        match self {
            Scalar::I8 | Scalar::U8 => 1,
            Scalar::I16 | Scalar::U16 => 2,
            Scalar::I32 | Scalar::U32 | Scalar::F32 => 4,
            Scalar::F64 => 8,
        }
    }

    /// The value at the start of `b` (at least `size` bytes) as f64.
    #[inline(always)]
    pub(super) fn read(self, b: &[u8], big: bool) -> f64 {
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
pub(super) enum Property {
    Scalar(String, Scalar),
    List(String, Scalar, Scalar),
}

#[derive(Clone, Debug)]
pub(super) struct Element {
    pub(super) name: String,
    pub(super) count: u64,
    pub(super) properties: Vec<Property>,
}

pub(super) struct Header {
    pub(super) format: Format,
    pub(super) elements: Vec<Element>,
    /// Where the body starts.
    pub(super) body: usize,
    /// Warnings about header lines skipped.
    pub(super) skipped: Vec<String>,
}

pub(super) fn header(path: &Path, bytes: &[u8]) -> Result<Header> {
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
    let mut skipped = Vec::new();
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
            // A line that is no PLY statement at all: Blender 2.4's exporter wrote its banner
            // without `comment`. Readers such as assimp's skip it; so does this one, saying so.
            [first, ..] if !["format", "element", "property"].contains(first) => {
                skipped.push(format!(
                    "line {n}: skipped a header line PLY does not define ('{}')",
                    line.trim()
                ));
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
    Ok(Header {
        format,
        elements,
        body,
        skipped,
    })
}

/// Where each wanted vertex property is in a vertex record.
#[derive(Default)]
pub(super) struct VertexLayout {
    pub(super) xyz: [Option<usize>; 3],
    pub(super) normal: [Option<usize>; 3],
    pub(super) uv: [Option<usize>; 2],
}

pub(super) fn vertex_layout(e: &Element) -> VertexLayout {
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
