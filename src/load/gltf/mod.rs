//! glTF 2.0 (`.gltf` with external or embedded buffers, `.glb`) into the scene model: the
//! `gltf` crate parses and validates the document; buffers are read here (`file.rs`,
//! `accessor.rs`); the scene's node hierarchy places meshes, cameras and lights (`graph.rs`); a
//! mesh placed by several nodes is loaded once and instanced. docs/gltf.md says what maps to
//! what.

mod accessor;
pub mod camera;
mod file;
mod graph;
mod lights;
mod materials;
mod primitive;
mod write;

pub use camera::CameraChoice;
pub use file::SUPPORTED_EXTENSIONS;
pub use write::write_glb;

use crate::error::{Error, Result};
use crate::scene::{Instance, Object, Prototype, Scene, Shape};
use file::{describe, Source};
use glam::Affine3A;
use std::collections::HashMap;
use std::path::Path;

/// How a glTF file is read: which of its scenes, and which of its cameras.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct GltfOptions {
    /// `--gltf-scene N`: the scene to render (default: the file's `scene`, else the first).
    pub scene: Option<usize>,
    /// `--camera-index` or `--camera-name`.
    pub camera: CameraChoice,
}

/// What a glTF file brought besides geometry, materials and lights.
pub struct Loaded {
    /// The camera chosen, if the file has one.
    pub camera: Option<camera::Chosen>,
    /// How many lights it added.
    pub lights: usize,
}

/// A glTF file's geometry, materials and lights added to `scene`, placed by `to_world`; every
/// object takes `material` when given (a TOML object's override).
pub fn load_into(
    path: &Path,
    scene: &mut Scene,
    to_world: Affine3A,
    material: Option<u32>,
    options: &GltfOptions,
) -> Result<Loaded> {
    let bad = |message: String| Error::Gltf {
        path: path.to_path_buf(),
        message,
    };
    let source = Source::open(path).map_err(bad)?;
    for e in file::unsupported_used(&source.document) {
        scene
            .warnings
            .push(format!("{}: uses {e}, which whitted ignores", path.display()));
    }
    let roots = graph::roots(&source.document, options.scene).map_err(bad)?;
    let placed = graph::walk(&source.document, &roots, to_world).map_err(bad)?;
    if !placed.singular.is_empty() {
        scene.warnings.push(format!(
            "{}: {} node(s) with a singular or non-finite transform (scale 0 hides a node) are skipped, the first {}",
            path.display(),
            placed.singular.len(),
            placed.singular[0]
        ));
    }
    let files = add_meshes(&source, &placed, material, scene).map_err(bad)?;
    let lights = source.document.lights().map(|l| l.collect::<Vec<_>>()).unwrap_or_default();
    for &(l, _, m) in &placed.lights {
        scene.lights.push(lights::light(&lights[l], &m).map_err(bad)?);
    }
    let camera = camera::choose(&source.document, &placed, &options.camera).map_err(bad)?;
    scene.sources.push(path.to_path_buf());
    scene.sources.extend(source.files.iter().cloned());
    scene.sources.extend(files);
    Ok(Loaded {
        camera,
        lights: placed.lights.len(),
    })
}

/// The converted primitives of one glTF mesh: `(mesh, material)` pairs, or their prototypes
/// once the mesh is placed more than once.
enum Parts {
    Meshes(Vec<(crate::scene::Mesh, u32)>),
    Prototypes(Vec<(u32, u32)>),
}

/// Adds an object (or an instance) for each primitive of each placed mesh; the image files
/// read.
fn add_meshes(
    source: &Source,
    placed: &graph::Placements,
    material: Option<u32>,
    scene: &mut Scene,
) -> std::result::Result<Vec<std::path::PathBuf>, String> {
    let mut uses: HashMap<usize, usize> = HashMap::new();
    for &(m, ..) in &placed.meshes {
        *uses.entry(m).or_default() += 1;
    }
    let mut by_material: HashMap<Option<usize>, (u32, bool, bool)> = HashMap::new();
    let mut parts: HashMap<usize, Parts> = HashMap::new();
    let (mut not_triangles, mut dropped) = (0usize, 0usize);
    let mut images = std::mem::take(&mut scene.images);
    let mut warnings = Vec::new();
    let mut converter = materials::Materials::new(source, &mut images, &mut warnings);
    let meshes: Vec<gltf::Mesh> = source.document.meshes().collect();
    for &(m, _, to_world) in &placed.meshes {
        if !parts.contains_key(&m) {
            let mesh = &meshes[m];
            let mut list = Vec::new();
            for p in mesh.primitives() {
                let what = format!("{}, primitive {}", describe("mesh", m, mesh.name()), p.index());
                let gm = p.material();
                let (mat, normal_mapped, invisible) = match by_material.get(&gm.index()) {
                    Some(&c) => c,
                    None => {
                        let c = converter.convert(&gm)?;
                        let entry = (scene.materials.len() as u32, c.material.maps.normal.is_some(), c.invisible);
                        scene.materials.push(c.material);
                        by_material.insert(gm.index(), entry);
                        entry
                    }
                };
                if invisible {
                    continue;
                }
                let name = mesh.name().map_or_else(|| format!("mesh {m}"), str::to_string);
                match primitive::convert(source, &p, &name, normal_mapped).map_err(|e| format!("{what}: {e}"))? {
                    primitive::Converted::Mesh(mesh, d) => {
                        dropped += d;
                        if normal_mapped && !mesh.has_tangents() {
                            scene.warnings.push(format!(
                                "{}: {what}: its material's normal map needs normals and texture coordinates for a tangent frame; it is not applied",
                                source.path.display()
                            ));
                        }
                        list.push((mesh, material.unwrap_or(mat)));
                    }
                    primitive::Converted::NotTriangles => not_triangles += 1,
                }
            }
            let entry = if uses[&m] > 1 {
                let mut protos = Vec::new();
                for (mesh, mat) in list {
                    protos.push((scene.prototypes.len() as u32, mat));
                    scene.prototypes.push(Prototype::new(mesh));
                }
                Parts::Prototypes(protos)
            } else {
                Parts::Meshes(list)
            };
            parts.insert(m, entry);
        }
        match parts.get_mut(&m).expect("inserted above") {
            Parts::Meshes(list) => {
                for (mut mesh, mat) in std::mem::take(list) {
                    mesh.transform(to_world);
                    scene.objects.push(Object {
                        shape: Shape::Mesh(mesh),
                        material: mat,
                    });
                }
            }
            Parts::Prototypes(protos) => {
                for &(proto, mat) in protos.iter() {
                    scene.objects.push(Object {
                        shape: Shape::Instance(Instance::new(proto, to_world)),
                        material: mat,
                    });
                }
            }
        }
    }
    let files = std::mem::take(&mut converter.files);
    drop(converter);
    scene.images = images;
    scene.warnings.extend(warnings);
    let shown = source.path.display();
    if not_triangles > 0 {
        scene.warnings.push(format!(
            "{shown}: {not_triangles} primitive(s) of points or lines are skipped (whitted renders surfaces)"
        ));
    }
    if dropped > 0 {
        scene
            .warnings
            .push(format!("{shown}: {dropped} zero-area triangle(s) dropped"));
    }
    Ok(files)
}
