//! PLY meshes (Turk's format, as scanners and the Stanford repository write it): `ascii`,
//! `binary_little_endian` and `binary_big_endian`; vertex `x y z` (any numeric type), optional
//! `nx ny nz`, texture coordinates under their common names (`u v`, `s t`, `texture_u
//! texture_v`, `texture_s texture_t`); faces as a list property (`vertex_indices` or
//! `vertex_index`, any count and index types), polygons triangulated as OBJ's are, or as
//! triangle strips (a `tristrips` element, as Cyberware's scanner software wrote). Other
//! elements and properties are skipped. Every count is checked against the bytes left before
//! anything is allocated for it, so a header claiming billions of elements in a small file is
//! an error, not an allocation.

mod elements;
mod header;
mod records;
mod streamed;
mod write;

pub use write::write;

use crate::error::{Error, Result};
use crate::scene::Mesh;
use elements::{Arrays, Reader};
use header::{header, Element, Format};
use std::path::Path;

/// A PLY problem, as the loaders report file problems.
pub(super) fn bad(path: &Path, message: impl Into<String>) -> Error {
    Error::Obj {
        path: path.into(),
        message: message.into(),
    }
}

/// A reader over the body that knows how many bytes are left.
pub(super) struct Body<'a> {
    pub(super) bytes: &'a [u8],
    pub(super) at: usize,
    pub(super) big: bool,
}

impl Body<'_> {
    fn left(&self) -> usize {
        self.bytes.len() - self.at
    }
}

/// The mesh of a PLY file; what the user should hear about it goes to `warnings`.
pub fn load(path: &Path, warnings: &mut Vec<String>) -> Result<Mesh> {
    let meta = std::fs::metadata(path).map_err(|e| Error::io(path, e))?;
    if meta.is_dir() {
        return Err(bad(path, "is a directory, not a PLY file"));
    }
    let shown = path.display();
    if let Some((mesh, skipped)) = streamed::load(path) {
        warnings.extend(skipped.into_iter().map(|w| format!("{shown}: {w}")));
        return Ok(mesh);
    }
    let bytes = super::file_read::read_parallel(path)?;
    let (mesh, skipped) = parse(path, &bytes)?;
    warnings.extend(skipped.into_iter().map(|w| format!("{shown}: {w}")));
    Ok(mesh)
}

/// The mesh and the header's warnings.
fn parse(path: &Path, bytes: &[u8]) -> Result<(Mesh, Vec<String>)> {
    let h = header(path, bytes)?;
    let mut reader = Reader {
        path,
        format: h.format,
        ascii: AsciiBody {
            text: &bytes[h.body..],
            at: 0,
            line: 0,
        },
        body: Body {
            bytes: &bytes[h.body..],
            at: 0,
            big: h.format == Format::Big,
        },
    };
    let mut arrays = Arrays::default();
    for e in &h.elements {
        reader.element(e, &mut arrays)?;
    }
    Ok((arrays.into_mesh(path)?, h.skipped))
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

#[cfg(test)]
mod tests {
    use super::*;

    /// The file parsed from memory, and loaded from disk (the streamed path where it applies)
    /// to the same mesh or the same error.
    fn mesh(bytes: &[u8]) -> std::result::Result<Mesh, String> {
        let file = crate::load::temp_file::TempFile::new("ply-unit", "ply", bytes);
        let parsed = parse(file.path(), bytes).map(|(m, _)| m).map_err(|e| e.to_string());
        let loaded = load(file.path(), &mut Vec::new()).map_err(|e| e.to_string());
        drop(file);
        match (&parsed, &loaded) {
            (Ok(a), Ok(b)) => {
                assert_eq!(a.positions_padded(), b.positions_padded());
                assert_eq!(a.indices_flat(), b.indices_flat());
                assert_eq!(a.has_normals(), b.has_normals());
                assert_eq!(a.has_uvs(), b.has_uvs());
                for i in 0..a.vertex_count() as u32 {
                    if a.has_normals() {
                        assert_eq!(a.normal(i), b.normal(i));
                    }
                    if a.has_uvs() {
                        assert_eq!(a.uv(i), b.uv(i));
                    }
                }
            }
            (a, b) => assert_eq!(a.as_ref().err(), b.as_ref().err()),
        }
        parsed
    }

    const SQUARE: &str = "ply\nformat ascii 1.0\ncomment a unit square\nelement vertex 4\nproperty float x\nproperty float y\nproperty float z\nproperty float s\nproperty float t\nelement face 1\nproperty list uchar int vertex_index\nend_header\n0 0 0 0 0\n1 0 0 1 0\n1 1 0 1 1\n0 1 0 0 1\n4 0 1 2 3\n";

    #[test]
    fn ascii_with_texture_coordinates_and_a_quad() {
        let m = mesh(SQUARE.as_bytes()).unwrap();
        assert_eq!(m.triangle_count(), 2);
        assert!(m.has_uvs());
        assert_eq!(m.uv(2), glam::Vec2::new(1.0, 1.0));
    }

    /// Triangle strips as Cyberware's software wrote them (the Stanford repository's Igea):
    /// every triangle of a strip wound as its first, `-1` starting a new strip, the triangles
    /// that turn corners on a repeated index dropped; ascii and binary alike.
    #[test]
    fn triangle_strips_keep_their_winding_and_restart_at_minus_one() {
        let head = "ply\nformat FORMAT 1.0\nelement vertex 6\nproperty float x\nproperty float y\nproperty float z\nelement tristrips 1\nproperty list int int vertex_indices\nend_header\n";
        let xy = [
            (0.0f32, 0.0f32),
            (0.0, 1.0),
            (1.0, 0.0),
            (1.0, 1.0),
            (2.0, 0.0),
            (2.0, 1.0),
        ];
        let strip: [i32; 11] = [0, 1, 2, 3, 4, 5, -1, 3, 5, 4, 4];
        let ascii = {
            let mut t = head.replace("FORMAT", "ascii");
            for (x, y) in xy {
                t += &format!("{x} {y} 0\n");
            }
            t += &format!("{} {}\n", strip.len(), strip.map(|i| i.to_string()).join(" "));
            t.into_bytes()
        };
        let binary = {
            let mut b = head.replace("FORMAT", "binary_little_endian").into_bytes();
            for (x, y) in xy {
                for c in [x, y, 0.0] {
                    b.extend(c.to_le_bytes());
                }
            }
            b.extend((strip.len() as i32).to_le_bytes());
            for i in strip {
                b.extend(i.to_le_bytes());
            }
            b
        };
        let (a, b) = (mesh(&ascii).unwrap(), mesh(&binary).unwrap());
        assert_eq!(a.indices_flat(), b.indices_flat());
        // 0-5 is four triangles; after the restart, 3 5 4 is one and 5 4 4 none.
        assert_eq!(a.indices_flat(), [0, 1, 2, 2, 1, 3, 2, 3, 4, 4, 3, 5, 3, 5, 4]);
        for t in 0..a.triangle_count() as u32 {
            let [p, q, r] = a.triangle(t);
            assert!((q - p).cross(r - p).z < 0.0, "triangle {t} is wound the other way");
        }
        let bad = String::from_utf8(ascii.clone()).unwrap().replace(" -1 ", " 6 ");
        assert!(mesh(bad.as_bytes())
            .unwrap_err()
            .contains("triangle strip 0 refers to vertex 6"));
        let bad = String::from_utf8(ascii).unwrap().replace(" -1 ", " -2 ");
        assert!(mesh(bad.as_bytes()).unwrap_err().contains("refers to vertex -2"));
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
    fn the_streamed_path_and_the_general_one_agree() {
        // Little-endian floats with normals, texture coordinates and an extra property, an
        // extra element, and faces with another property: the streamed path's kind of file.
        let head = "ply\nformat binary_little_endian 1.0\nelement vertex 4\nproperty float x\nproperty float y\nproperty float z\nproperty float nx\nproperty float ny\nproperty float nz\nproperty uchar red\nproperty float u\nproperty float v\nelement face FACES\nproperty list uchar uint vertex_indices\nproperty int flags\nelement edge 1\nproperty int a\nend_header\n";
        let build = |faces: &[&[u32]]| {
            let mut b = head.replace("FACES", &faces.len().to_string()).into_bytes();
            for (k, p) in [[0f32, 0., 0.], [1., 0., 0.], [1., 1., 0.], [0., 1., 0.]]
                .iter()
                .enumerate()
            {
                for x in p.iter().chain(&[0., 0., 1.]) {
                    b.extend(x.to_le_bytes());
                }
                b.push(9);
                b.extend((k as f32 * 0.25).to_le_bytes());
                b.extend(0.5f32.to_le_bytes());
            }
            for f in faces {
                b.push(f.len() as u8);
                for i in *f {
                    b.extend(i.to_le_bytes());
                }
                b.extend(7i32.to_le_bytes());
            }
            b.extend(5i32.to_le_bytes());
            b
        };
        let m = mesh(&build(&[&[0, 1, 2], &[0, 2, 3]])).unwrap();
        assert_eq!((m.triangle_count(), m.has_normals(), m.has_uvs()), (2, true, true));
        // A degenerate triangle (dropped), a quad, an index out of range: the general path's.
        assert_eq!(mesh(&build(&[&[0, 1, 2], &[0, 0, 3]])).unwrap().triangle_count(), 1);
        assert_eq!(mesh(&build(&[&[0, 1, 2, 3]])).unwrap().triangle_count(), 2);
        assert!(mesh(&build(&[&[0, 1, 9]])).unwrap_err().contains("refers to vertex 9"));
        let whole = build(&[&[0, 1, 2]]);
        assert!(mesh(&whole[..whole.len() - 6]).is_err());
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
