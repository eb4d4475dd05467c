//! Placements files: one copy of a mesh per row, `tx, ty, tz, rx, ry, rz, scale` (a
//! translation, rotations in degrees about X then Y then Z, and a uniform scale), comma- or
//! space-separated. Blank lines and `#` comments are skipped, as is a header row of names.

use crate::error::{Error, Result};
use glam::{Affine3A, Vec3};
use std::path::Path;

/// The columns of a row, in order.
pub const COLUMNS: [&str; 7] = ["tx", "ty", "tz", "rx", "ry", "rz", "scale"];

/// One row: the placement's scale, then rotation, then translation.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Placement {
    /// Where the copy goes.
    pub translate: Vec3,
    /// Degrees about X, then Y, then Z.
    pub rotate: Vec3,
    /// Uniform scale (positive).
    pub scale: f32,
}

impl Placement {
    /// The map from the mesh's space to the world.
    pub fn to_world(&self) -> Affine3A {
        let r = self.rotate * (std::f32::consts::PI / 180.0);
        Affine3A::from_translation(self.translate)
            * Affine3A::from_rotation_z(r.z)
            * Affine3A::from_rotation_y(r.y)
            * Affine3A::from_rotation_x(r.x)
            * Affine3A::from_scale(Vec3::splat(self.scale))
    }

    /// The row as a placements file writes it.
    pub fn row(&self) -> String {
        let (t, r) = (self.translate, self.rotate);
        format!("{},{},{},{},{},{},{}", t.x, t.y, t.z, r.x, r.y, r.z, self.scale)
    }
}

/// The header row a placements file may start with.
pub fn header() -> String {
    COLUMNS.join(",")
}

/// Rows in a file, counted without parsing them (an upper bound: comments count too), so a
/// scene can be sized before it is read.
pub fn count_rows(path: &Path) -> Result<usize> {
    let bytes = std::fs::read(path).map_err(|e| Error::io(path, e))?;
    let lines = memchr::memchr_iter(b'\n', &bytes).count();
    Ok(lines + usize::from(!bytes.is_empty() && !bytes.ends_with(b"\n")))
}

/// Every row of a placements file; an error names the file and line of a bad row.
pub fn read(path: &Path) -> Result<Vec<Placement>> {
    let bad = |line: usize, message: String| Error::InvalidInput(format!("{} line {line}: {message}", path.display()));
    let bytes = std::fs::read(path).map_err(|e| Error::io(path, e))?;
    let text = std::str::from_utf8(&bytes)
        .map_err(|e| Error::InvalidInput(format!("{}: not UTF-8 text ({e})", path.display())))?;
    let mut out = Vec::new();
    for (k, raw) in text.lines().enumerate() {
        let line = k + 1;
        let row = raw.split('#').next().unwrap_or("").trim();
        if row.is_empty() {
            continue;
        }
        let fields: Vec<&str> = row
            .split(|c: char| c == ',' || c.is_whitespace())
            .filter(|f| !f.is_empty())
            .collect();
        if out.is_empty() && fields.iter().all(|f| f.parse::<f32>().is_err()) {
            if fields
                .iter()
                .map(|f| f.to_ascii_lowercase())
                .eq(COLUMNS.iter().map(|c| c.to_string()))
            {
                continue; // the header
            }
            return Err(bad(
                line,
                format!("a header row must be {}, got '{row}'", COLUMNS.join(", ")),
            ));
        }
        if fields.len() != COLUMNS.len() {
            return Err(bad(
                line,
                format!(
                    "expected {} values ({}), got {}",
                    COLUMNS.len(),
                    COLUMNS.join(", "),
                    fields.len()
                ),
            ));
        }
        let mut v = [0f32; 7];
        for (slot, (field, name)) in v.iter_mut().zip(fields.iter().zip(COLUMNS)) {
            *slot = match field.parse::<f32>() {
                Ok(x) if x.is_finite() => x,
                _ => return Err(bad(line, format!("{name} must be a finite number, got '{field}'"))),
            };
        }
        if !(v[6] > 0.0 && v[6].is_normal()) {
            return Err(bad(line, format!("scale must be positive, got {}", v[6])));
        }
        out.push(Placement {
            translate: Vec3::new(v[0], v[1], v[2]),
            rotate: Vec3::new(v[3], v[4], v[5]),
            scale: v[6],
        });
    }
    if out.is_empty() {
        return Err(Error::InvalidInput(format!(
            "{}: no placements in the file",
            path.display()
        )));
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    use crate::load::temp_file::TempFile;

    /// A placements file under the system's temporary folder, removed on drop.
    fn file(text: &str) -> (TempFile, std::path::PathBuf) {
        let t = TempFile::new("placements", "csv", text.as_bytes());
        let p = t.path().to_path_buf();
        (t, p)
    }

    #[test]
    fn reads_rows_with_header_comments_and_either_separator() {
        let (_t, p) = file("tx,ty,tz,rx,ry,rz,scale\n# a comment\n1,2,3,0,90,0,2\n\n4 5 6  0 0 0 0.5 # tail\n");
        let rows = read(&p).unwrap();
        assert_eq!(rows.len(), 2);
        assert_eq!(rows[0].translate, Vec3::new(1.0, 2.0, 3.0));
        assert_eq!(rows[1].scale, 0.5);
        assert!(count_rows(&p).unwrap() >= 2);
        let m = rows[0].to_world();
        assert!((m.transform_point3(Vec3::X) - Vec3::new(1.0, 2.0, 1.0)).length() < 1e-5);
        // A row written back reads the same.
        let (_t2, p2) = file(&format!("{}\n{}\n", header(), rows[0].row()));
        assert_eq!(read(&p2).unwrap()[0], rows[0]);
    }

    #[test]
    fn bad_rows_name_their_line() {
        for (text, needle) in [
            ("1,2,3,0,0,0,1\n1,2,3\n", "line 2: expected 7 values"),
            (
                "1,2,3,0,0,0,1\n1,2,x,0,0,0,1\n",
                "line 2: tz must be a finite number, got 'x'",
            ),
            ("1,2,3,0,0,0,0\n", "line 1: scale must be positive"),
            ("1,2,3,0,0,0,-1\n", "line 1: scale must be positive"),
            ("1,2,3,0,0,nan,1\n", "line 1: rz must be a finite number"),
            ("x,y,z\n", "line 1: a header row must be"),
            ("# nothing\n", "no placements"),
        ] {
            let (_t, p) = file(text);
            let e = read(&p).unwrap_err().to_string();
            assert!(e.contains(needle), "{text:?}: {e}");
        }
    }
}
