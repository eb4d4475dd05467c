//! Triangle meshes, stored the way Embree shares them (no copies).

use crate::geometry::{triangle, Aabb};
use crate::page_buffer::PageBuffer;
use glam::{Vec2, Vec3};
use rayon::prelude::*;

/// A triangle mesh, laid out as Embree shares it: flat `f32` positions with one float of
/// padding at the end (Embree reads each vertex with a 16-byte load, the last would run off
/// the end), flat `u32` triangle indices, and optional flat per-vertex normals. The loader's
/// arrays are kept as they come (no copies).
#[derive(Clone, Debug, Default)]
pub struct Mesh {
    /// The object's name in its file.
    pub name: String,
    positions: PageBuffer<f32>,
    /// Per-vertex shading normals, flat `xyz` (same indexing as positions), or empty.
    normals: PageBuffer<f32>,
    /// Per-vertex texture coordinates, flat `uv` (same indexing as positions), or empty.
    uvs: PageBuffer<f32>,
    /// A second set of texture coordinates (glTF's `TEXCOORD_1`), or empty.
    uvs1: PageBuffer<f32>,
    /// Per-vertex tangents, flat `xyzw` (`w` the bitangent's sign, glTF's convention), for
    /// normal maps, or empty.
    tangents: PageBuffer<f32>,
    indices: PageBuffer<u32>,
}

/// Whether a triangle has area: the test by which meshes drop their degenerate triangles.
#[inline]
pub(crate) fn has_area(a: Vec3, b: Vec3, c: Vec3) -> bool {
    (b - a).cross(c - a).length_squared() > 0.0
}

/// Whether every value is finite: a fold without an early exit, which vectorises (an early
/// exit per value does not), over pieces in parallel.
pub(crate) fn all_finite(values: &[f32]) -> bool {
    values
        .par_chunks(1 << 16)
        .all(|c| c.iter().fold(true, |ok, x| ok & x.is_finite()))
}

#[inline(always)]
fn vertex_of(positions: &[f32], i: u32) -> Vec3 {
    let i = i as usize * 3;
    Vec3::new(positions[i], positions[i + 1], positions[i + 2])
}

impl Mesh {
    /// A mesh from flat `xyz` positions, flat normals (or none) and flat triangle indices.
    /// Checks that every index is in range and every coordinate finite; drops zero-area
    /// triangles (compacting in place) and returns how many it dropped.
    pub fn new(
        name: impl Into<String>,
        positions: impl Into<PageBuffer<f32>>,
        normals: impl Into<PageBuffer<f32>>,
        indices: impl Into<PageBuffer<u32>>,
    ) -> Result<(Self, usize), String> {
        let name = name.into();
        let (mut positions, normals, indices) = (positions.into(), normals.into(), indices.into());
        if !positions.len().is_multiple_of(3) || !indices.len().is_multiple_of(3) || !normals.len().is_multiple_of(3) {
            return Err(format!("mesh '{name}': array lengths are not multiples of 3"));
        }
        if !all_finite(&positions) {
            let i = positions.iter().position(|x| !x.is_finite()).unwrap_or(0);
            return Err(format!(
                "mesh '{name}': vertex {} has a non-finite coordinate",
                i / 3 + 1
            ));
        }
        let n = (positions.len() / 3) as u64;
        if !normals.is_empty() && normals.len() as u64 != 3 * n {
            return Err(format!("mesh '{name}': {} normals for {n} vertices", normals.len() / 3));
        }
        positions.reserve_exact(1);
        positions.push(0.0);
        let mut mesh = Mesh {
            name,
            positions,
            normals,
            uvs: PageBuffer::default(),
            uvs1: PageBuffer::default(),
            tangents: PageBuffer::default(),
            indices,
        };
        // One parallel pass, in blocks: every index in range (else `OUT`), and which triangles
        // have area.
        const OUT: u8 = 2;
        const BLOCK: usize = 4096;
        let mut status = vec![0u8; mesh.indices.len() / 3];
        status
            .par_chunks_mut(BLOCK)
            .zip(mesh.indices.par_chunks(3 * BLOCK))
            .for_each(|(status, tris)| {
                let p: &[f32] = &mesh.positions;
                for (s, t) in status.iter_mut().zip(tris.chunks_exact(3)) {
                    let (a, b, c) = (t[0] as usize, t[1] as usize, t[2] as usize);
                    *s = if a.max(b).max(c) as u64 >= n {
                        OUT
                    } else {
                        let v = |i: usize| Vec3::new(p[3 * i], p[3 * i + 1], p[3 * i + 2]);
                        u8::from(has_area(v(a), v(b), v(c)))
                    };
                }
            });
        if let Some(t) = memchr::memchr(OUT, &status) {
            let bad = mesh.tri(t as u32).into_iter().find(|&i| i as u64 >= n).unwrap_or(0);
            return Err(format!(
                "mesh '{}': vertex index {bad} out of range (mesh has {n} vertices)",
                mesh.name
            ));
        }
        let before = mesh.triangle_count();
        // Runs of kept triangles moved down whole (a few zero-area ones in millions, as at a
        // sphere's poles, make a few moves, not a pass deciding triangle by triangle).
        let idx = &mut mesh.indices;
        let (mut kept, mut t) = (0, 0);
        while t < before {
            t = memchr::memchr(1, &status[t..]).map_or(before, |k| t + k);
            let end = memchr::memchr(0, &status[t..]).map_or(before, |k| t + k);
            if kept != t {
                idx.copy_within(3 * t..3 * end, 3 * kept);
            }
            kept += end - t;
            t = end;
        }
        mesh.indices.truncate(3 * kept);
        // Give the memory back only when it is worth a copy.
        if kept < before - before / 16 {
            mesh.indices.shrink_to_fit();
        }
        if !all_finite(&mesh.normals) {
            mesh.normals = PageBuffer::default();
        }
        Ok((mesh, before - kept))
    }

    /// A mesh from arrays already known to be what [`Mesh::new`] checks: every position finite,
    /// every index in range, every triangle with area, the normals finite (or none). The
    /// positions' capacity should have room for the one float of padding (else it is copied).
    /// For readers that check while they decode (`ply/streamed.rs`).
    pub(crate) fn from_checked(name: String, positions: Vec<f32>, normals: Vec<f32>, indices: Vec<u32>) -> Self {
        let mut positions = PageBuffer::from(positions);
        positions.push(0.0);
        Mesh {
            name,
            positions,
            normals: normals.into(),
            uvs: PageBuffer::default(),
            uvs1: PageBuffer::default(),
            tangents: PageBuffer::default(),
            indices: indices.into(),
        }
    }

    /// Vertex indices of a triangle.
    #[inline]
    pub fn tri(&self, prim: u32) -> [u32; 3] {
        let (idx, i): (&[u32], _) = (&self.indices, 3 * prim as usize);
        [idx[i], idx[i + 1], idx[i + 2]]
    }

    /// The mesh with per-vertex texture coordinates (flat `uv`, one pair per vertex).
    pub fn with_uvs(self, uvs: impl Into<PageBuffer<f32>>) -> Result<Self, String> {
        let uvs = uvs.into();
        if !all_finite(&uvs) {
            return Err(format!("mesh '{}': a texture coordinate is not finite", self.name));
        }
        self.with_finite_uvs(uvs)
    }

    /// [`Mesh::with_uvs`] for texture coordinates the caller has found finite (the OBJ loader,
    /// which warns and drops them otherwise): only their count is checked.
    pub(crate) fn with_finite_uvs(mut self, uvs: PageBuffer<f32>) -> Result<Self, String> {
        if uvs.len() != 2 * self.vertex_count() {
            return Err(format!(
                "mesh '{}': {} texture coordinates for {} vertices",
                self.name,
                uvs.len() / 2,
                self.vertex_count()
            ));
        }
        self.uvs = uvs;
        Ok(self)
    }

    /// The mesh with a second set of texture coordinates (flat `uv`, one pair per vertex).
    pub fn with_second_uvs(mut self, uvs: impl Into<PageBuffer<f32>>) -> Result<Self, String> {
        let uvs = uvs.into();
        if !all_finite(&uvs) || uvs.len() != 2 * self.vertex_count() {
            return Err(format!(
                "mesh '{}': its second texture coordinates are not finite, or not one pair a vertex",
                self.name
            ));
        }
        self.uvs1 = uvs;
        Ok(self)
    }

    /// Whether the mesh has a second set of texture coordinates (else set 1 reads set 0).
    pub fn has_second_uvs(&self) -> bool {
        !self.uvs1.is_empty()
    }

    /// The texture coordinates of set `set` (0 or 1) at barycentrics `(u, v)` of a triangle
    /// (set 1 falls back to set 0 where the mesh has no second set).
    #[inline]
    pub fn uv_set_at(&self, set: usize, prim: u32, u: f32, v: f32) -> Vec2 {
        if set == 0 || self.uvs1.is_empty() {
            return self.uv_at(prim, u, v);
        }
        let [a, b, c] = self.tri(prim);
        let at = |i: u32| Vec2::new(self.uvs1[2 * i as usize], self.uvs1[2 * i as usize + 1]);
        at(a) * (1.0 - u - v) + at(b) * u + at(c) * v
    }

    /// The mesh with per-vertex tangents (flat `xyzw`, one a vertex).
    pub fn with_tangents(mut self, tangents: impl Into<PageBuffer<f32>>) -> Result<Self, String> {
        self.set_tangents(tangents)?;
        Ok(self)
    }

    /// Gives the mesh per-vertex tangents (as [`Mesh::with_tangents`]); unchanged on `Err`.
    pub fn set_tangents(&mut self, tangents: impl Into<PageBuffer<f32>>) -> Result<(), String> {
        let tangents = tangents.into();
        if !all_finite(&tangents) || tangents.len() != 4 * self.vertex_count() {
            return Err(format!(
                "mesh '{}': its tangents are not finite, or not one xyzw a vertex",
                self.name
            ));
        }
        self.tangents = tangents;
        Ok(())
    }

    /// Whether the mesh has tangents.
    pub fn has_tangents(&self) -> bool {
        !self.tangents.is_empty()
    }

    /// The tangent at barycentrics `(u, v)` of a triangle (its corners' interpolated, not
    /// normalised) and the bitangent's sign (its first corner's).
    #[inline]
    pub fn tangent_at(&self, prim: u32, u: f32, v: f32) -> (Vec3, f32) {
        let [a, b, c] = self.tri(prim);
        let t = |i: u32| {
            let i = 4 * i as usize;
            Vec3::new(self.tangents[i], self.tangents[i + 1], self.tangents[i + 2])
        };
        let w = self.tangents[4 * a as usize + 3];
        (
            t(a) * (1.0 - u - v) + t(b) * u + t(c) * v,
            if w < 0.0 { -1.0 } else { 1.0 },
        )
    }

    /// Positions, normals, texture coordinates and indices as flat arrays, for computing
    /// tangents.
    pub(crate) fn arrays(&self) -> (&[f32], &[f32], &[f32], &[u32]) {
        (
            &self.positions[..3 * self.vertex_count()],
            &self.normals,
            &self.uvs,
            &self.indices,
        )
    }

    /// Whether the mesh has texture coordinates.
    pub fn has_uvs(&self) -> bool {
        !self.uvs.is_empty()
    }

    /// The texture coordinates of a vertex.
    #[inline]
    pub fn uv(&self, i: u32) -> Vec2 {
        let (uvs, i): (&[f32], _) = (&self.uvs, 2 * i as usize);
        Vec2::new(uvs[i], uvs[i + 1])
    }

    /// The texture coordinates at barycentrics `(u, v)` of a triangle: its vertices' `vt`
    /// interpolated, or `(u, v)` itself when the mesh has none.
    #[inline]
    pub fn uv_at(&self, prim: u32, u: f32, v: f32) -> Vec2 {
        if !self.has_uvs() {
            return Vec2::new(u, v);
        }
        let [a, b, c] = self.tri(prim);
        self.uv(a) * (1.0 - u - v) + self.uv(b) * u + self.uv(c) * v
    }

    /// The mesh with smooth vertex normals if it has none (one smoothing group over every
    /// triangle; see `scene/smooth.rs`).
    pub fn smoothed(mut self) -> Self {
        if self.has_normals() || self.indices.is_empty() {
            return self;
        }
        let all = [super::smooth::SmoothRun {
            triangles: self.triangle_count() as u32,
            group: 1,
        }];
        let positions = &self.positions[..3 * self.vertex_count()];
        if let Some(super::smooth::Smoothed::Normals(n)) =
            super::smooth::smooth_normals(positions, &[], &self.indices, &all)
        {
            self.normals = n.into();
        }
        self
    }

    /// Whether the mesh has per-vertex shading normals.
    pub fn has_normals(&self) -> bool {
        !self.normals.is_empty()
    }

    /// The (unnormalised, as the file gave it) shading normal of a vertex.
    #[inline]
    pub fn normal(&self, i: u32) -> Vec3 {
        vertex_of(&self.normals, i)
    }

    /// The flat index array (for sharing with Embree).
    pub fn indices_flat(&self) -> &[u32] {
        &self.indices
    }

    /// Vertices.
    pub fn vertex_count(&self) -> usize {
        (self.positions.len() - 1) / 3
    }

    /// Triangles.
    pub fn triangle_count(&self) -> usize {
        self.indices.len() / 3
    }

    #[inline]
    /// The position of a vertex.
    pub fn vertex(&self, i: u32) -> Vec3 {
        vertex_of(&self.positions, i)
    }

    #[inline]
    /// The three corners of a triangle.
    pub fn triangle(&self, prim: u32) -> [Vec3; 3] {
        // (Each array borrowed as a slice once: a `PageBuffer` index goes through its `Deref`.)
        let (p, idx): (&[f32], &[u32]) = (&self.positions, &self.indices);
        let i = 3 * prim as usize;
        // (No `array::map`: it may be compiled out of line, and this is in the build's loops.)
        [vertex_of(p, idx[i]), vertex_of(p, idx[i + 1]), vertex_of(p, idx[i + 2])]
    }

    /// Unit geometric normal of a triangle, Embree's winding convention.
    pub fn geometric_normal(&self, prim: u32) -> Vec3 {
        let [a, b, c] = self.triangle(prim);
        triangle::normal(a, b, c)
    }

    /// The padded flat position array (for sharing with Embree).
    pub fn positions_padded(&self) -> &[f32] {
        &self.positions
    }

    /// The box around every vertex.
    pub fn bounds(&self) -> Aabb {
        self.positions[..3 * self.vertex_count()]
            .par_chunks(3 * 4096)
            .map(|c| {
                c.chunks_exact(3).fold(Aabb::EMPTY, |mut b, p| {
                    b.grow(Vec3::new(p[0], p[1], p[2]));
                    b
                })
            })
            .reduce(|| Aabb::EMPTY, |a, b| a.union(&b))
    }

    /// Moves every vertex by the affine map `m`; normals follow its inverse transpose, and a
    /// mirroring map (negative determinant) swaps two indices of each triangle so that the
    /// winding, and with it the geometric normal, still points outward.
    pub fn transform(&mut self, m: glam::Affine3A) {
        if m == glam::Affine3A::IDENTITY {
            return;
        }
        let n = self.vertex_count();
        self.positions[..3 * n].par_chunks_mut(3 * 1024).for_each(|c| {
            for v in c.chunks_exact_mut(3) {
                let p = m.transform_point3(Vec3::new(v[0], v[1], v[2]));
                v.copy_from_slice(&p.to_array());
            }
        });
        let normal_map = glam::Mat3::from(m.matrix3).inverse().transpose();
        self.normals.par_chunks_mut(3 * 1024).for_each(|c| {
            for nrm in c.chunks_exact_mut(3) {
                let v = (normal_map * Vec3::new(nrm[0], nrm[1], nrm[2])).normalize_or_zero();
                nrm.copy_from_slice(&v.to_array());
            }
        });
        let mirrors = m.matrix3.determinant() < 0.0;
        // Tangents are directions on the surface: the linear part maps them, and a mirror
        // turns the bitangent's handedness over (it is a cross product with the normal).
        self.tangents.par_chunks_mut(4 * 1024).for_each(|c| {
            for t in c.chunks_exact_mut(4) {
                let v = m.transform_vector3(Vec3::new(t[0], t[1], t[2])).normalize_or_zero();
                t[..3].copy_from_slice(&v.to_array());
                if mirrors {
                    t[3] = -t[3];
                }
            }
        });
        if mirrors {
            for t in self.indices.chunks_exact_mut(3) {
                t.swap(1, 2);
            }
        }
    }

    /// Bytes held by the mesh's arrays.
    pub fn memory_bytes(&self) -> usize {
        self.positions.memory_bytes()
            + self.normals.memory_bytes()
            + self.uvs.memory_bytes()
            + self.uvs1.memory_bytes()
            + self.tangents.memory_bytes()
            + self.indices.memory_bytes()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rejects_out_of_range_indices_and_nan() {
        assert!(Mesh::new("m", vec![0.0; 9], vec![], vec![0, 1, 3]).is_err());
        assert!(Mesh::new("m", vec![0.0, f32::NAN, 0.0], vec![], vec![]).is_err());
    }

    #[test]
    fn drops_zero_area_faces() {
        let p = vec![0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 2.0, 0.0, 0.0];
        let (m, dropped) = Mesh::new("m", p, vec![], vec![0, 1, 2, 0, 1, 3, 0, 0, 2]).unwrap();
        assert_eq!((m.triangle_count(), dropped), (1, 2));
        assert_eq!(m.vertex_count(), 4);
        assert_eq!(m.positions_padded().len(), 13);
    }

    /// A mesh made from arrays in huge-page mappings (as the OBJ loader makes them) checks,
    /// compacts and pads them as it does vectors.
    #[test]
    fn mapped_arrays_make_the_same_mesh_as_vectors() {
        let n = 1 << 16; // vertices: 768 KiB of positions, 1.5 MiB of indices, both mapped
        let positions: Vec<f32> = (0..3 * n).map(|i| ((i * 7919) % 1000) as f32).collect();
        let mut indices: Vec<u32> = (0..2 * n as u32)
            .flat_map(|t| [t % n as u32, (t + 1) % n as u32, (t * 3 + 5) % n as u32])
            .collect();
        // Every seventh triangle flat (a repeated corner), so the compaction moves runs.
        for t in (0..indices.len() / 3).step_by(7) {
            indices[3 * t + 1] = indices[3 * t];
        }
        let mapped = |v: &[f32], room: usize| {
            let mut b = PageBuffer::zeroed_with_room(v.len(), room);
            b.copy_from_slice(v);
            b
        };
        let mut mapped_indices = PageBuffer::<u32>::zeroed(indices.len());
        mapped_indices.copy_from_slice(&indices);
        assert!(mapped_indices.is_mapped());
        let (want, want_dropped) = Mesh::new("v", positions.clone(), positions.clone(), indices).unwrap();
        for room in [0, 1] {
            let (got, dropped) = Mesh::new(
                "m",
                mapped(&positions, room),
                mapped(&positions, 0),
                mapped_indices.clone(),
            )
            .unwrap();
            assert_eq!(dropped, want_dropped);
            assert_eq!(got.positions_padded(), want.positions_padded());
            assert_eq!(got.indices_flat(), want.indices_flat());
            assert_eq!(got.triangle(5), want.triangle(5));
            assert_eq!(got.normal(77), want.normal(77));
            assert!(got.memory_bytes() >= 4 * (3 * n + got.indices_flat().len()));
        }
    }

    #[test]
    fn zero_area_faces_anywhere_leave_the_others_in_order() {
        // Positions 0-2 make a triangle with area; 3 repeats 0, so any face using 0 and 3 is flat.
        let p = vec![0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0];
        let (good, flat) = ([0, 1, 2], [0, 3, 1]);
        for pattern in [
            0b1u32,
            0b1000_0000,
            0b1100_0011,
            0b0101_0101,
            0b1111_1110,
            0b1111_1111,
            0,
        ] {
            let mut indices = Vec::new();
            let mut want = Vec::new();
            for k in 0..8u32 {
                if pattern >> k & 1 == 1 {
                    indices.extend(flat);
                } else {
                    // Each kept face a different rotation of the good one, to see the order.
                    let r = (k % 3) as usize;
                    let face = [good[r], good[(r + 1) % 3], good[(r + 2) % 3]];
                    indices.extend(face);
                    want.extend(face);
                }
            }
            match Mesh::new("m", p.clone(), vec![], indices) {
                Ok((m, dropped)) => {
                    assert_eq!(m.indices, want, "{pattern:08b}");
                    assert_eq!(dropped, pattern.count_ones() as usize);
                }
                Err(e) => panic!("{pattern:08b}: {e}"),
            }
        }
    }

    #[test]
    fn transform_scales_then_translates() {
        let p = vec![0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0, 0.0];
        let (mut m, _) = Mesh::new("m", p, vec![], vec![0, 1, 2]).unwrap();
        m.transform(glam::Affine3A::from_scale_rotation_translation(
            Vec3::splat(2.0),
            glam::Quat::IDENTITY,
            Vec3::new(0.0, 0.0, 1.0),
        ));
        assert_eq!(m.vertex(1), Vec3::new(2.0, 0.0, 1.0));
        assert_eq!(m.geometric_normal(0), Vec3::Z);
    }
}
