//! The general PLY reader: each element in turn, entry by entry, ascii or binary (fixed-size
//! binary records go to `records.rs`), into the mesh's arrays; faces triangulated, strips split.

use super::header::{vertex_layout, Element, Format, Property};
use super::records::{fixed_records, Fixed};
use super::{bad, truncated, AsciiBody, Body};
use crate::error::Result;
use crate::load::triangulate::triangulate;
use crate::scene::Mesh;
use std::path::Path;

/// What the elements read so far hold.
#[derive(Default)]
pub(super) struct Arrays {
    positions: Vec<f32>,
    normals: Vec<f32>,
    uvs: Vec<f32>,
    indices: Vec<u32>,
    /// The vertex element's count, once it has been read.
    vertices: Option<u64>,
    /// Scratch for triangulating polygons.
    corners: Vec<glam::Vec3>,
    tris: Vec<[u32; 3]>,
}

/// What an element is to the mesh.
#[derive(Clone, Copy, PartialEq)]
enum Kind {
    Vertices,
    /// Faces, with the index of their list property.
    Faces(usize),
    /// Triangle strips (Cyberware's and the Stanford repository's scans): one list of vertex
    /// indices per entry, -1 starting a new strip.
    Strips(usize),
    Other,
}

impl Kind {
    fn of(e: &Element) -> Kind {
        let list = || {
            e.properties
                .iter()
                .position(|p| matches!(p, Property::List(n, ..) if n == "vertex_indices" || n == "vertex_index"))
        };
        match e.name.as_str() {
            "vertex" => Kind::Vertices,
            "face" => list().map_or(Kind::Other, Kind::Faces),
            "tristrips" => list().map_or(Kind::Other, Kind::Strips),
            _ => Kind::Other,
        }
    }

    fn list(self) -> Option<usize> {
        match self {
            Kind::Faces(k) | Kind::Strips(k) => Some(k),
            _ => None,
        }
    }
}

/// The body, ascii or binary, and where reading has got to.
pub(super) struct Reader<'a> {
    pub(super) path: &'a Path,
    pub(super) format: Format,
    pub(super) ascii: AsciiBody<'a>,
    pub(super) body: Body<'a>,
}

impl Reader<'_> {
    /// Reads one element's entries into `a`.
    pub(super) fn element(&mut self, e: &Element, a: &mut Arrays) -> Result<()> {
        let path = self.path;
        let kind = Kind::of(e);
        let layout = vertex_layout(e);
        if kind == Kind::Vertices {
            if layout.xyz.iter().any(Option::is_none) {
                return Err(bad(path, "the vertex element has no x, y and z properties"));
            }
            if a.vertices.is_some() {
                return Err(bad(path, "more than one vertex element"));
            }
            a.vertices = Some(e.count);
        }
        self.check_count(e)?;
        let count = e.count as usize;
        let has_normals = layout.normal.iter().all(Option::is_some);
        let has_uvs = layout.uv.iter().all(Option::is_some);
        if kind == Kind::Vertices {
            a.positions.reserve_exact(3 * count + 1);
            a.normals.reserve_exact(if has_normals { 3 * count } else { 0 });
            a.uvs.reserve_exact(if has_uvs { 2 * count } else { 0 });
        }
        if self.format != Format::Ascii && !matches!(kind, Kind::Strips(_)) {
            if let Some(done) = fixed_records(e, &mut self.body, kind.list(), a.vertices) {
                return a.take(path, done);
            }
        }
        let mut values: Vec<f64> = vec![0.0; e.properties.len()];
        let mut polygon = Vec::new();
        for entry in 0..count {
            polygon.clear();
            self.entry(e, entry, kind.list(), &mut values, &mut polygon)?;
            match kind {
                Kind::Vertices => {
                    a.positions
                        .extend(layout.xyz.iter().flatten().map(|&k| values[k] as f32));
                    if has_normals {
                        a.normals
                            .extend(layout.normal.iter().flatten().map(|&k| values[k] as f32));
                    }
                    if has_uvs {
                        a.uvs.extend(layout.uv.iter().flatten().map(|&k| values[k] as f32));
                    }
                }
                Kind::Strips(_) => a.add_strips(path, entry, &polygon)?,
                Kind::Faces(_) => a.add_face(path, entry, &polygon)?,
                Kind::Other => {}
            }
        }
        Ok(())
    }

    /// Refuses a count the rest of the file cannot hold, before anything is reserved for it:
    /// each entry is at least its properties' bytes (binary) or a value and a line end (ascii).
    fn check_count(&self, e: &Element) -> Result<()> {
        let min_bytes: usize = e
            .properties
            .iter()
            .map(|p| match p {
                Property::Scalar(_, t) => t.size(),
                Property::List(_, c, _) => c.size(),
            })
            .sum::<usize>()
            .max(1);
        let (left, unit) = match self.format {
            Format::Ascii => (self.ascii.text.len() - self.ascii.at, 2usize),
            _ => (self.body.left(), min_bytes),
        };
        if e.count > (left / unit) as u64 {
            return Err(bad(
                self.path,
                format!(
                    "the header claims {} {} elements, more than the {} bytes after it can hold",
                    e.count, e.name, left
                ),
            ));
        }
        Ok(())
    }

    /// Reads one entry's scalar values into `values` and, of the property `list`, the list's
    /// values into `polygon`.
    fn entry(
        &mut self,
        e: &Element,
        entry: usize,
        list: Option<usize>,
        values: &mut [f64],
        polygon: &mut Vec<f64>,
    ) -> Result<()> {
        let path = self.path;
        for (k, p) in e.properties.iter().enumerate() {
            let wanted = list == Some(k);
            match (self.format, p) {
                (Format::Ascii, Property::Scalar(..)) => values[k] = self.ascii.number(path)?,
                (Format::Ascii, Property::List(..)) => {
                    let n = self.ascii.number(path)?;
                    if !(n >= 0.0 && n.fract() == 0.0) {
                        return Err(bad(
                            path,
                            format!("line {}: list count {n} is not a count", self.ascii.line_no()),
                        ));
                    }
                    for _ in 0..n as u64 {
                        let x = self.ascii.number(path)?;
                        if wanted {
                            polygon.push(x);
                        }
                    }
                }
                (_, Property::Scalar(_, t)) => {
                    let body = &mut self.body;
                    if body.left() < t.size() {
                        return Err(truncated(path, e, entry));
                    }
                    values[k] = t.read(&body.bytes[body.at..], body.big);
                    body.at += t.size();
                }
                (_, Property::List(_, c, t)) => self.binary_list(e, entry, (c, t), wanted, polygon)?,
            }
        }
        if self.format == Format::Ascii {
            self.ascii.end_line(path)?;
        }
        Ok(())
    }

    /// A binary list property: its count, then its values, kept in `polygon` if `wanted`.
    fn binary_list(
        &mut self,
        e: &Element,
        entry: usize,
        (count, value): (&super::header::Scalar, &super::header::Scalar),
        wanted: bool,
        polygon: &mut Vec<f64>,
    ) -> Result<()> {
        let (path, body) = (self.path, &mut self.body);
        if body.left() < count.size() {
            return Err(truncated(path, e, entry));
        }
        let n = count.read(&body.bytes[body.at..], body.big);
        body.at += count.size();
        if n < 0.0 {
            return Err(bad(path, format!("{} {entry}: a negative list count", e.name)));
        }
        let n = n as usize;
        if body.left() < n * value.size() {
            return Err(truncated(path, e, entry));
        }
        if wanted {
            for j in 0..n {
                polygon.push(value.read(&body.bytes[body.at + j * value.size()..], body.big));
            }
        }
        body.at += n * value.size();
        Ok(())
    }
}

impl Arrays {
    /// Takes what the fixed-record reader read.
    fn take(&mut self, path: &Path, done: Fixed) -> Result<()> {
        match done {
            Fixed::Vertices(p, n, t) => (self.positions, self.normals, self.uvs) = (p, n, t),
            Fixed::Triangles(t) if self.indices.is_empty() => self.indices = t,
            Fixed::Triangles(t) => self.indices.extend(t),
            Fixed::BadIndex(face, i) => {
                return Err(bad(
                    path,
                    format!(
                        "face {face} refers to vertex {i}, but the file has {} vertices",
                        self.vertices.unwrap_or(0)
                    ),
                ))
            }
            Fixed::Skipped => {}
        }
        Ok(())
    }

    /// One entry of triangle strips.
    fn add_strips(&mut self, path: &Path, entry: usize, list: &[f64]) -> Result<()> {
        let nv = self
            .vertices
            .ok_or_else(|| bad(path, "triangle strips come before any vertex element"))?;
        if let Some(i) = bad_index(list, nv, true) {
            return Err(bad(
                path,
                format!("triangle strip {entry} refers to vertex {i}, but the file has {nv} vertices"),
            ));
        }
        for strip in list.split(|&i| i == -1.0) {
            strip_triangles(strip, &mut self.indices);
        }
        Ok(())
    }

    /// One face, triangulated as OBJ's polygons are.
    fn add_face(&mut self, path: &Path, entry: usize, polygon: &[f64]) -> Result<()> {
        let nv = self
            .vertices
            .ok_or_else(|| bad(path, "faces come before any vertex element"))?;
        if polygon.len() < 3 {
            return Err(bad(
                path,
                format!("face {entry} has {} vertices; a face needs at least 3", polygon.len()),
            ));
        }
        if let Some(i) = bad_index(polygon, nv, false) {
            return Err(bad(
                path,
                format!("face {entry} refers to vertex {i}, but the file has {nv} vertices"),
            ));
        }
        if polygon.len() == 3 {
            self.indices.extend(polygon.iter().map(|&i| i as u32));
            return Ok(());
        }
        let positions = &self.positions;
        self.corners.clear();
        self.corners.extend(polygon.iter().map(|&i| {
            let i = 3 * i as usize;
            glam::Vec3::new(positions[i], positions[i + 1], positions[i + 2])
        }));
        self.tris.clear();
        triangulate(&self.corners, &mut self.tris);
        for t in &self.tris {
            self.indices.extend(t.iter().map(|&k| polygon[k as usize] as u32));
        }
        Ok(())
    }

    /// The mesh they make.
    pub(super) fn into_mesh(self, path: &Path) -> Result<Mesh> {
        if self.vertices.is_none() {
            return Err(bad(path, "no vertex element"));
        }
        let name = path
            .file_stem()
            .map(|s| s.to_string_lossy().into_owned())
            .unwrap_or_default();
        let (mesh, _dropped) = Mesh::new(name, self.positions, self.normals, self.indices).map_err(|m| bad(path, m))?;
        if mesh.triangle_count() == 0 {
            return Err(bad(path, "no faces to render"));
        }
        if self.uvs.is_empty() {
            Ok(mesh)
        } else {
            mesh.with_uvs(self.uvs).map_err(|m| bad(path, m))
        }
    }
}

/// The first of `list`'s values that is no vertex index of `vertices` (nor, where `restarts`,
/// the strips' `-1`).
fn bad_index(list: &[f64], vertices: u64, restarts: bool) -> Option<f64> {
    let valid = |i: f64| (i >= 0.0 && i < vertices as f64 && i.fract() == 0.0) || (restarts && i == -1.0);
    list.iter().copied().find(|&i| !valid(i))
}

/// The triangles of one strip: each index after the first two makes a triangle with the two
/// before it, every other one turned round so that all keep the first one's winding. A
/// triangle that repeats an index (strips use them to turn corners) has no area and is
/// dropped with the other degenerate faces.
fn strip_triangles(strip: &[f64], indices: &mut Vec<u32>) {
    for (j, w) in strip.windows(3).enumerate() {
        let [a, b, c] = [w[0] as u32, w[1] as u32, w[2] as u32];
        if j % 2 == 0 {
            indices.extend([a, b, c]);
        } else {
            indices.extend([b, a, c]);
        }
    }
}
