//! The placed meshes added to the scene: each primitive converted once, with its material
//! converted once; a mesh placed once is moved into the world, one placed more often becomes
//! prototypes and instances (docs/ARCHITECTURE.md, "Instancing").

use super::file::{describe, Source};
use super::{graph, materials, primitive};
use crate::scene::{Instance, Mesh, Object, Prototype, Scene, Shape};
use std::collections::HashMap;
use std::path::PathBuf;

/// One glTF mesh converted: its primitives with their materials, or the prototypes made of
/// them once the mesh is placed more than once.
enum Parts {
    Meshes(Vec<(Mesh, u32)>),
    Prototypes(Vec<(u32, u32)>),
}

/// A glTF material in the scene: its index, whether it has a normal map, whether it draws.
#[derive(Clone, Copy)]
struct Converted {
    index: u32,
    normal_mapped: bool,
    invisible: bool,
}

/// What the conversion has done so far.
struct Adder<'s> {
    source: &'s Source,
    /// `material` of a TOML object, replacing the file's.
    material: Option<u32>,
    by_material: HashMap<Option<usize>, Converted>,
    not_triangles: usize,
    dropped: usize,
}

/// Adds an object (or an instance) for each primitive of each placed mesh to `scene`; the
/// image files read.
pub fn add(
    source: &Source,
    placed: &graph::Placements,
    material: Option<u32>,
    scene: &mut Scene,
) -> Result<Vec<PathBuf>, String> {
    let mut uses: HashMap<usize, usize> = HashMap::new();
    for &(m, ..) in &placed.meshes {
        *uses.entry(m).or_default() += 1;
    }
    let mut images = std::mem::take(&mut scene.images);
    let mut warnings = Vec::new();
    let mut converter = materials::Materials::new(source, &mut images, &mut warnings);
    let mut adder = Adder {
        source,
        material,
        by_material: HashMap::new(),
        not_triangles: 0,
        dropped: 0,
    };
    let meshes: Vec<gltf::Mesh> = source.document.meshes().collect();
    let mut parts: HashMap<usize, Parts> = HashMap::new();
    for &(m, _, to_world) in &placed.meshes {
        let entry = match parts.entry(m) {
            std::collections::hash_map::Entry::Occupied(e) => e.into_mut(),
            std::collections::hash_map::Entry::Vacant(e) => {
                let list = adder.mesh(&meshes[m], &mut converter, scene)?;
                e.insert(if uses[&m] > 1 {
                    prototypes(list, scene)
                } else {
                    Parts::Meshes(list)
                })
            }
        };
        place(entry, to_world, scene);
    }
    let files = std::mem::take(&mut converter.files);
    drop(converter);
    scene.images = images;
    scene.warnings.extend(warnings);
    adder.notices(scene);
    Ok(files)
}

/// Prototypes of a mesh's converted primitives.
fn prototypes(list: Vec<(Mesh, u32)>, scene: &mut Scene) -> Parts {
    let mut protos = Vec::new();
    for (mesh, mat) in list {
        protos.push((scene.prototypes.len() as u32, mat));
        scene.prototypes.push(Prototype::new(mesh));
    }
    Parts::Prototypes(protos)
}

/// One placement of a converted mesh: its meshes moved into the world (a mesh placed once is
/// placed only this once), or instances of its prototypes.
fn place(parts: &mut Parts, to_world: glam::Affine3A, scene: &mut Scene) {
    match parts {
        Parts::Meshes(list) => {
            for (mut mesh, material) in std::mem::take(list) {
                mesh.transform(to_world);
                scene.objects.push(Object {
                    shape: Shape::Mesh(mesh),
                    material,
                });
            }
        }
        Parts::Prototypes(protos) => {
            for &(proto, material) in protos.iter() {
                scene.objects.push(Object {
                    shape: Shape::Instance(Instance::new(proto, to_world)),
                    material,
                });
            }
        }
    }
}

impl Adder<'_> {
    /// The scene material of glTF material `m`, converted the first time it is asked for.
    fn material(
        &mut self,
        m: &gltf::Material,
        converter: &mut materials::Materials,
        scene: &mut Scene,
    ) -> Result<Converted, String> {
        if let Some(&c) = self.by_material.get(&m.index()) {
            return Ok(c);
        }
        let c = converter.convert(m)?;
        let entry = Converted {
            index: scene.materials.len() as u32,
            normal_mapped: c.material.maps.normal.is_some(),
            invisible: c.invisible,
        };
        scene.materials.push(c.material);
        self.by_material.insert(m.index(), entry);
        Ok(entry)
    }

    /// The primitives of `mesh` as scene meshes with their materials.
    fn mesh(
        &mut self,
        mesh: &gltf::Mesh,
        converter: &mut materials::Materials,
        scene: &mut Scene,
    ) -> Result<Vec<(Mesh, u32)>, String> {
        let name = mesh
            .name()
            .map_or_else(|| format!("mesh {}", mesh.index()), str::to_string);
        let mut list = Vec::new();
        for p in mesh.primitives() {
            let what = format!(
                "{}, primitive {}",
                describe("mesh", mesh.index(), mesh.name()),
                p.index()
            );
            let mat = self.material(&p.material(), converter, scene)?;
            if mat.invisible {
                continue;
            }
            let converted =
                primitive::convert(self.source, &p, &name, mat.normal_mapped).map_err(|e| format!("{what}: {e}"))?;
            let Some((m, dropped)) = converted else {
                self.not_triangles += 1;
                continue;
            };
            self.dropped += dropped;
            if mat.normal_mapped && !m.has_tangents() {
                scene.warnings.push(format!(
                    "{}: {what}: its material's normal map needs normals and texture coordinates for a tangent frame; it is not applied",
                    self.source.path.display()
                ));
            }
            list.push((m, self.material.unwrap_or(mat.index)));
        }
        Ok(list)
    }

    /// One notice each for what was skipped and dropped.
    fn notices(&self, scene: &mut Scene) {
        let shown = self.source.path.display();
        if self.not_triangles > 0 {
            scene.warnings.push(format!(
                "{shown}: {} primitive(s) of points or lines are skipped (whitted renders surfaces)",
                self.not_triangles
            ));
        }
        if self.dropped > 0 {
            scene
                .warnings
                .push(format!("{shown}: {} zero-area triangle(s) dropped", self.dropped));
        }
    }
}
