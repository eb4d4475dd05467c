//! What `assemble` hands to `single_index`: the models' plans (their segments of chunks), the
//! file's elements, and a face corner's resolved indices.

use super::super::triangulate::triangulate;
use super::number::{resolve, MISSING};
use super::triangles::{Corner, Triangles};
use glam::Vec3;
use std::ops::Range;

/// Why the chunks do not make models.
pub enum Problem {
    /// A statement that cannot be read: its line (in the file) and what is wrong.
    Line(usize, String),
    /// A face refers to an element that does not exist (the caller finds the line).
    IndexOutOfRange,
}

/// Part of a model: a range of one chunk's triangles and polygons.
pub(super) struct Segment {
    pub chunk: usize,
    pub tris: Range<usize>,
    pub polys: Range<usize>,
    /// The smoothing group its faces are in (0: flat).
    pub smooth: u32,
}

pub(super) struct Plan {
    pub name: String,
    pub material: Option<String>,
    pub segments: Vec<Segment>,
}

/// Element counts before each chunk, and in the whole file.
#[derive(Clone, Copy, Default)]
pub(super) struct Counts {
    pub v: usize,
    pub t: usize,
    pub n: usize,
}

pub(super) type Faces = (Triangles, Vec<super::parse::Poly>, Vec<Corner>);

pub(super) struct Elements<'a> {
    pub pos: &'a [f32],
    pub uv: &'a [f32],
    pub nrm: &'a [f32],
    pub total: Counts,
    pub bases: &'a [Counts],
    pub faces: &'a [Faces],
}

/// A corner with its indices resolved to 0-based file-wide ones (`MISSING` kept).
#[derive(Clone, Copy, PartialEq, Eq, Hash)]
pub(super) struct Resolved {
    pub v: u32,
    pub t: u32,
    pub n: u32,
}

impl Elements<'_> {
    #[inline(always)]
    fn resolve(&self, c: Corner, base: Counts) -> Option<Resolved> {
        let total = self.total;
        Some(Resolved {
            v: resolve(c.v, base.v, total.v)?,
            t: if c.t == MISSING {
                MISSING
            } else {
                resolve(c.t, base.t, total.t)?
            },
            n: if c.n == MISSING {
                MISSING
            } else {
                resolve(c.n, base.n, total.n)?
            },
        })
    }

    /// Every triangle of the plan, polygons triangulated, in file order.
    pub fn for_each_triangle(&self, plan: &Plan, mut f: impl FnMut([Resolved; 3])) -> Option<()> {
        plan.segments
            .iter()
            .try_for_each(|s| self.for_each_triangle_in(s, &mut f))
    }

    /// Every triangle of a segment, polygons triangulated, in file order.
    #[inline]
    pub fn for_each_triangle_in<F: FnMut([Resolved; 3])>(&self, s: &Segment, f: &mut F) -> Option<()> {
        let base = self.bases[s.chunk];
        let (tris, polys, corners) = &self.faces[s.chunk];
        let triangles = |range: Range<usize>, f: &mut F| -> Option<()> {
            for k in range {
                f([
                    self.resolve(tris.corner(3 * k), base)?,
                    self.resolve(tris.corner(3 * k + 1), base)?,
                    self.resolve(tris.corner(3 * k + 2), base)?,
                ]);
            }
            Some(())
        };
        let mut next_tri = s.tris.start;
        let (mut poly, mut poly_pos, mut poly_tris) = (Vec::new(), Vec::new(), Vec::new());
        for p in &polys[s.polys.clone()] {
            let upto = p.tris_before.max(s.tris.start).min(s.tris.end);
            triangles(next_tri..upto, f)?;
            next_tri = upto;
            poly.clear();
            for &c in &corners[p.start..p.start + p.len] {
                poly.push(self.resolve(c, base)?);
            }
            poly_pos.clear();
            poly_pos.extend(poly.iter().map(|c| self.position(c.v)));
            poly_tris.clear();
            triangulate(&poly_pos, &mut poly_tris);
            for t in &poly_tris {
                f(t.map(|k| poly[k as usize]));
            }
        }
        triangles(next_tri..s.tris.end, f)
    }

    fn position(&self, v: u32) -> Vec3 {
        let i = 3 * v as usize;
        Vec3::new(self.pos[i], self.pos[i + 1], self.pos[i + 2])
    }
}
