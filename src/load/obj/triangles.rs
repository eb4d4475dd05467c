//! How a chunk stores its triangles: position indices, and texture and normal indices only
//! where they say something the position indices do not.

use super::number::{MISSING, RELATIVE};

/// A face corner: stored position, texture-coordinate and normal indices (`MISSING` if absent).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Corner {
    /// Position.
    pub v: u32,
    /// Texture coordinate.
    pub t: u32,
    /// Normal.
    pub n: u32,
}

/// The texture or normal indices of a chunk's triangle corners, stored only when they say
/// something the position indices do not: most files give every corner the same form, and
/// many (generated and scanned meshes) give a position, its texture coordinate and its normal
/// the same number. A third of the memory the parse writes for such files.
#[derive(Clone, Debug, Default, PartialEq)]
pub enum Attr {
    /// No corner so far has this attribute.
    #[default]
    Missing,
    /// Every corner's index equals its position index (both absolute).
    Same,
    /// Each corner's own (`MISSING` where a corner has none).
    Own(Vec<u32>),
}

impl Attr {
    /// Adds a triangle's three indices `a`, whose position indices are `v`, after the chunk's
    /// earlier position indices `before`.
    #[inline(always)]
    pub(super) fn push(&mut self, a: [u32; 3], v: [u32; 3], before: &[u32]) {
        let same = a == v && (v[0] | v[1] | v[2]) & RELATIVE == 0;
        match self {
            Attr::Missing if a == [MISSING; 3] => {}
            Attr::Missing if same && before.is_empty() => *self = Attr::Same,
            Attr::Same if same => {}
            Attr::Own(own) => own.extend_from_slice(&a),
            _ => {
                let mut own = match self {
                    Attr::Same => before.to_vec(),
                    _ => vec![MISSING; before.len()],
                };
                own.extend_from_slice(&a);
                *self = Attr::Own(own);
            }
        }
    }

    /// The index of corner `k` (of the chunk's triangles), whose position index is `v`.
    #[inline(always)]
    pub fn get(&self, k: usize, v: u32) -> u32 {
        match self {
            Attr::Missing => MISSING,
            Attr::Same => v,
            Attr::Own(own) => own[k],
        }
    }
}

/// A chunk's triangles: position indices, three per triangle, and the corners' other indices.
#[derive(Default)]
pub struct Triangles {
    pub v: Vec<u32>,
    pub t: Attr,
    pub n: Attr,
    /// Whether some position index is relative (negative in the file).
    pub relative: bool,
}

impl Triangles {
    /// How many.
    pub fn len(&self) -> usize {
        self.v.len() / 3
    }

    /// Corner `k`.
    #[inline(always)]
    pub fn corner(&self, k: usize) -> Corner {
        let v = self.v[k];
        Corner {
            v,
            t: self.t.get(k, v),
            n: self.n.get(k, v),
        }
    }

    #[inline(always)]
    pub(super) fn push(&mut self, tri: [Corner; 3]) {
        let v = tri.map(|c| c.v);
        self.relative |= (v[0] | v[1] | v[2]) & RELATIVE != 0;
        self.t.push(tri.map(|c| c.t), v, &self.v);
        self.n.push(tri.map(|c| c.n), v, &self.v);
        self.v.extend_from_slice(&v);
    }
}
