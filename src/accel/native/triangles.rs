//! The triangles of a scene's meshes as the tree's primitives: numbered mesh by mesh and read
//! in place, never copied until they are packed into leaves.

use super::layout::LEAF_SIZE;
use super::leaf::Primitives;
use super::prim_ref::PrimRef;
use super::tri4::Tri4;
use crate::scene::Mesh;
use arrayvec::ArrayVec;
use glam::Vec3;
use rayon::prelude::*;

pub(crate) struct TriangleSource<'a> {
    /// Each mesh with its geometry id.
    meshes: Vec<(u32, &'a Mesh)>,
    len: usize,
}

impl<'a> TriangleSource<'a> {
    pub fn new(meshes: Vec<(u32, &'a Mesh)>) -> Self {
        let len = meshes.iter().map(|(_, m)| m.triangle_count()).sum();
        TriangleSource { meshes, len }
    }
}

impl Primitives for TriangleSource<'_> {
    type Leaf = Tri4;

    fn len(&self) -> usize {
        self.len
    }

    /// Built on all threads, in chunks of a mesh each.
    fn prim_refs(&self) -> Vec<PrimRef> {
        const CHUNK: usize = 1 << 16;
        // Fresh zero pages (calloc), written by the parallel jobs below: `vec![x; n]` of a
        // non-zero `x` would first fill them all on this thread (10M triangles: 250 ms of a
        // two-thread build that takes 2.8 s).
        let mut refs: Vec<PrimRef> = bytemuck::zeroed_vec(self.len);
        let mut jobs = Vec::new();
        let mut rest = &mut refs[..];
        for (k, (_, mesh)) in self.meshes.iter().enumerate() {
            let (mine, tail) = rest.split_at_mut(mesh.triangle_count());
            rest = tail;
            jobs.extend(
                mine.chunks_mut(CHUNK)
                    .enumerate()
                    .map(|(c, chunk)| (k, c * CHUNK, chunk)),
            );
        }
        jobs.into_par_iter().for_each(|(k, first, chunk)| {
            let mesh = self.meshes[k].1;
            for (j, r) in chunk.iter_mut().enumerate() {
                let prim = first + j;
                let v = mesh.triangle(prim as u32);
                *r = PrimRef::new(v[0].min(v[1]).min(v[2]), v[0].max(v[1]).max(v[2]), k, prim);
            }
        });
        refs
    }

    fn leaf(&self, refs: &[PrimRef]) -> Tri4 {
        let mut packet: ArrayVec<[Vec3; 3], LEAF_SIZE> = ArrayVec::new();
        let mut ids = [super::leaf::NO_PRIMITIVE; LEAF_SIZE];
        for (id, r) in ids.iter_mut().zip(refs) {
            let (k, prim) = r.id();
            let (geom, mesh) = self.meshes[k];
            packet.push(mesh.triangle(prim));
            *id = [geom, prim];
        }
        Tri4::new(&packet, ids)
    }
}
