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
mod meshes;
mod primitive;
mod write;

pub use camera::CameraChoice;
pub use file::SUPPORTED_EXTENSIONS;
pub use write::write_glb;

use crate::error::{Error, Result};
use crate::scene::Scene;
use file::Source;
use glam::Affine3A;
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
    let files = meshes::add(&source, &placed, material, scene).map_err(bad)?;
    let lights = source
        .document
        .lights()
        .map(|l| l.collect::<Vec<_>>())
        .unwrap_or_default();
    for &(l, _, m) in &placed.lights {
        scene.lights.push(lights::light(&lights[l], &m).map_err(bad)?);
    }
    let camera = camera::choose(&source.document, &placed, &options.camera).map_err(bad)?;
    scene.sources.push(path.to_path_buf());
    scene.sources.extend(source.files.iter().cloned());
    scene.sources.extend(files);
    Ok(Loaded { camera })
}
