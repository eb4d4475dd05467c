//! Triangle meshes, stored the way Embree shares them (no copies).

use crate::geometry::{triangle, Aabb};
use glam::Vec3;

/// A triangle mesh. Positions are a flat `f32` array with one float of padding at the end,
/// because Embree reads each vertex with a 16-byte load (the last one would run off the end).
#[derive(Clone, Debug, Default)]
pub struct Mesh {
    pub name: String,
    positions: Vec<f32>,
    /// Per-vertex shading normals (same indexing as positions), or empty.
    pub normals: Vec<Vec3>,
    pub indices: Vec<[u32; 3]>,
}

impl Mesh {
    /// A mesh from flat `xyz` positions and triangles. Checks that every index is in range and
    /// every coordinate finite; drops zero-area triangles and returns how many it dropped.
    pub fn new(
        name: impl Into<String>,
        mut positions: Vec<f32>,
        normals: Vec<Vec3>,
        indices: Vec<[u32; 3]>,
    ) -> Result<(Self, usize), String> {
        let name = name.into();
        if positions.len() % 3 != 0 {
            return Err(format!("mesh '{name}': position array length is not a multiple of 3"));
        }
        if let Some(i) = positions.iter().position(|x| !x.is_finite()) {
            return Err(format!(
                "mesh '{name}': vertex {} has a non-finite coordinate",
                i / 3 + 1
            ));
        }
        let n = (positions.len() / 3) as u64;
        if !normals.is_empty() && normals.len() as u64 != n {
            return Err(format!("mesh '{name}': {} normals for {n} vertices", normals.len()));
        }
        if let Some(bad) = indices.iter().flatten().find(|&&i| i as u64 >= n) {
            return Err(format!(
                "mesh '{name}': vertex index {bad} out of range (mesh has {n} vertices)"
            ));
        }
        positions.reserve_exact(1);
        positions.push(0.0);
        let mut mesh = Mesh {
            name,
            positions,
            normals,
            indices,
        };
        let before = mesh.indices.len();
        let keep: Vec<bool> = (0..before).map(|i| mesh.is_proper(i)).collect();
        let mut k = keep.iter();
        mesh.indices.retain(|_| *k.next().unwrap_or(&true));
        mesh.indices.shrink_to_fit();
        let dropped = before - mesh.indices.len();
        if !mesh.normals.iter().all(|n| n.is_finite()) {
            mesh.normals.clear();
        }
        Ok((mesh, dropped))
    }

    fn is_proper(&self, prim: usize) -> bool {
        let [a, b, c] = self.triangle(prim as u32);
        (b - a).cross(c - a).length_squared() > 0.0
    }

    pub fn vertex_count(&self) -> usize {
        (self.positions.len() - 1) / 3
    }

    pub fn triangle_count(&self) -> usize {
        self.indices.len()
    }

    #[inline]
    pub fn vertex(&self, i: u32) -> Vec3 {
        let i = i as usize * 3;
        Vec3::new(self.positions[i], self.positions[i + 1], self.positions[i + 2])
    }

    #[inline]
    pub fn triangle(&self, prim: u32) -> [Vec3; 3] {
        let [a, b, c] = self.indices[prim as usize];
        [self.vertex(a), self.vertex(b), self.vertex(c)]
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

    pub fn bounds(&self) -> Aabb {
        let mut b = Aabb::EMPTY;
        for i in 0..self.vertex_count() as u32 {
            b.grow(self.vertex(i));
        }
        b
    }

    /// Scales then translates every vertex; normals follow the inverse transpose.
    pub fn transform(&mut self, scale: Vec3, translate: Vec3) {
        let n = self.vertex_count();
        for v in self.positions[..3 * n].chunks_exact_mut(3) {
            for k in 0..3 {
                v[k] = v[k] * scale[k] + translate[k];
            }
        }
        for nrm in &mut self.normals {
            *nrm = (*nrm / scale).normalize_or_zero();
        }
        if scale.x * scale.y * scale.z < 0.0 {
            // A mirroring scale flips the winding; swap two indices to keep normals outward.
            for t in &mut self.indices {
                t.swap(1, 2);
            }
        }
    }

    /// Bytes held by the mesh's arrays.
    pub fn memory_bytes(&self) -> usize {
        self.positions.capacity() * 4 + self.normals.capacity() * 12 + self.indices.capacity() * 12
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rejects_out_of_range_indices_and_nan() {
        assert!(Mesh::new("m", vec![0.0; 9], vec![], vec![[0, 1, 3]]).is_err());
        assert!(Mesh::new("m", vec![0.0, f32::NAN, 0.0], vec![], vec![]).is_err());
    }

    #[test]
    fn drops_zero_area_faces() {
        let p = vec![0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 2.0, 0.0, 0.0];
        let (m, dropped) = Mesh::new("m", p, vec![], vec![[0, 1, 2], [0, 1, 3], [0, 0, 2]]).unwrap();
        assert_eq!((m.triangle_count(), dropped), (1, 2));
        assert_eq!(m.vertex_count(), 4);
        assert_eq!(m.positions_padded().len(), 13);
    }

    #[test]
    fn transform_scales_then_translates() {
        let p = vec![0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0, 0.0];
        let (mut m, _) = Mesh::new("m", p, vec![], vec![[0, 1, 2]]).unwrap();
        m.transform(Vec3::splat(2.0), Vec3::new(0.0, 0.0, 1.0));
        assert_eq!(m.vertex(1), Vec3::new(2.0, 0.0, 1.0));
        assert_eq!(m.geometric_normal(0), Vec3::Z);
    }
}
