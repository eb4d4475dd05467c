//! Tangent frames for normal maps: MikkTSpace (Mikkelsen, "Simulation of Wrinkled Surfaces
//! Revisited", 2008), the convention Blender, Substance and glTF bake normal maps in, computed
//! by the `mikktspace` crate for meshes that carry no tangents of their own. The texture
//! coordinates are whitted's (`v` up the image), so a bitangent points up the image, where a
//! normal map's green channel points.

use super::Mesh;

/// The mesh's positions, normals and texture coordinates as `mikktspace` asks for them, and
/// the tangents it gives.
struct Faces<'a> {
    positions: &'a [f32],
    normals: &'a [f32],
    uvs: &'a [f32],
    indices: &'a [u32],
    tangents: Vec<f32>,
}

impl Faces<'_> {
    fn vertex(&self, face: usize, vert: usize) -> usize {
        self.indices[3 * face + vert] as usize
    }
}

impl mikktspace::Geometry for Faces<'_> {
    fn num_faces(&self) -> usize {
        self.indices.len() / 3
    }
    fn num_vertices_of_face(&self, _face: usize) -> usize {
        3
    }
    fn position(&self, face: usize, vert: usize) -> [f32; 3] {
        let i = 3 * self.vertex(face, vert);
        [self.positions[i], self.positions[i + 1], self.positions[i + 2]]
    }
    fn normal(&self, face: usize, vert: usize) -> [f32; 3] {
        let i = 3 * self.vertex(face, vert);
        [self.normals[i], self.normals[i + 1], self.normals[i + 2]]
    }
    fn tex_coord(&self, face: usize, vert: usize) -> [f32; 2] {
        let i = 2 * self.vertex(face, vert);
        [self.uvs[i], self.uvs[i + 1]]
    }
    fn set_tangent_encoded(&mut self, tangent: [f32; 4], face: usize, vert: usize) {
        // Vertices shared by faces of different frames get the last face's; exporters split
        // such vertices where the frames differ (a seam), so the shared ones agree.
        let i = 4 * self.vertex(face, vert);
        self.tangents[i..i + 4].copy_from_slice(&tangent);
    }
}

/// Per-vertex MikkTSpace tangents (flat `xyzw`) of a mesh with normals and texture
/// coordinates; `None` for one without, or where the algorithm gives up.
pub fn mikktspace_tangents(mesh: &Mesh) -> Option<Vec<f32>> {
    let (positions, normals, uvs, indices) = mesh.arrays();
    if normals.is_empty() || uvs.is_empty() || indices.is_empty() {
        return None;
    }
    let mut faces = Faces {
        positions,
        normals,
        uvs,
        indices,
        tangents: vec![0.0; 4 * mesh.vertex_count()],
    };
    for t in faces.tangents.chunks_exact_mut(4) {
        t.copy_from_slice(&[1.0, 0.0, 0.0, 1.0]);
    }
    mikktspace::generate_tangents(&mut faces).then_some(faces.tangents)
}

#[cfg(test)]
mod tests {
    use super::*;
    use glam::Vec3;

    #[test]
    fn a_flat_quad_gets_its_u_direction_and_a_bitangent_up_its_v() {
        // A quad in z = 0 whose u runs along -y and v along +x: T = -y, and B = w (N x T)
        // must be +x (v up the image).
        let positions = vec![0.0, 0.0, 0.0, 0.0, -1.0, 0.0, 1.0, -1.0, 0.0, 1.0, 0.0, 0.0];
        let normals = [0.0, 0.0, 1.0].repeat(4);
        let (mesh, _) = Mesh::new("q", positions, normals, vec![0, 1, 2, 0, 2, 3]).unwrap();
        let mesh = mesh.with_uvs(vec![0.0, 0.0, 1.0, 0.0, 1.0, 1.0, 0.0, 1.0]).unwrap();
        let t = mikktspace_tangents(&mesh).unwrap();
        for v in t.chunks_exact(4) {
            let tangent = Vec3::new(v[0], v[1], v[2]);
            assert!((tangent - Vec3::NEG_Y).length() < 1e-5, "{tangent}");
            let b = Vec3::Z.cross(tangent) * v[3];
            assert!((b - Vec3::X).length() < 1e-5, "{b}");
        }
    }
}
