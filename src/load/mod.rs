//! Loaders: files to the scene model (`scene/`). OBJ (`obj/`, with its MTL libraries and their
//! texture maps), PLY (`ply/`), TOML scene files, placements files; how the files a scene names
//! are found. Nothing in `scene/` parses a file; everything here builds `scene` types.

mod description;
pub mod edits;
pub mod file_read;
pub mod find_file;
pub mod gltf;
pub mod light_spec;
pub mod map_options;
pub mod mtl;
pub mod obj;
pub mod placements;
pub mod ply;
mod suggest;
#[cfg(test)]
pub(crate) mod temp_file;
mod toml_scene;
pub mod triangulate;

use crate::error::{Error, Result};
use crate::scene::{lowercase_extension, Material, Object, Scene, Shape, UpAxis};
use std::path::Path;

/// The meshes of an `.obj` (with its materials and their images) or a `.ply` file.
pub fn load_meshes(path: &Path, library: obj::Library) -> Result<Vec<obj::LoadedMesh>> {
    library.sources.push(path.to_path_buf());
    if lowercase_extension(path).as_deref() == Some("ply") {
        return Ok(vec![obj::LoadedMesh {
            mesh: ply::load(path, library.warnings)?,
            material: None,
        }]);
    }
    obj::load(path, library)
}

/// Refuses, with a sentence that says what it is, an input whitted does not render: a folder,
/// an empty file, or a file of a kind a scene names rather than renders.
fn check_input(path: &Path) -> Result<()> {
    let shown = path.display();
    let meta = std::fs::metadata(path).map_err(|e| Error::io(path, e))?;
    let why = if meta.is_dir() {
        Some(format!("{shown} is a directory, not a scene or mesh file"))
    } else if meta.len() == 0 {
        Some(format!("{shown} is empty"))
    } else {
        match lowercase_extension(path).as_deref() {
            Some("mtl") => Some(format!(
                "{shown} is a material library: render the .obj whose `mtllib` names it"
            )),
            Some("png" | "jpg" | "jpeg" | "exr" | "hdr" | "tga" | "bmp" | "tif" | "tiff") => Some(format!(
                "{shown} is an image: whitted renders .toml scenes, .gltf or .glb files and .obj or .ply meshes (images are their textures)"
            )),
            Some("csv") => Some(format!(
                "{shown} looks like a placements file: a scene's mesh object names it with `instances = \"...\"`"
            )),
            _ => None,
        }
    };
    why.map_or(Ok(()), |w| Err(Error::InvalidInput(w)))
}

/// How a file is read: a bare mesh's (or glTF file's) up axis, and which glTF scene and
/// camera.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct LoadOptions {
    /// The axis that is up in the file, turned to +Y.
    pub up: UpAxis,
    /// The glTF scene and camera.
    pub gltf: gltf::GltfOptions,
}

impl Scene {
    /// Loads a `.toml` scene, a glTF file, or a bare `.obj` or `.ply` mesh (auto-framed
    /// camera, default lights).
    pub fn load(path: &Path) -> Result<Scene> {
        Self::load_with(path, &LoadOptions::default())
    }

    /// [`Scene::load`], a bare mesh turned so that its `up` axis is +Y before it is framed.
    /// A scene file sets its own camera's `up`: any `up` but +Y is refused for one.
    pub fn load_with_up(path: &Path, up: UpAxis) -> Result<Scene> {
        Self::load_with(
            path,
            &LoadOptions {
                up,
                ..Default::default()
            },
        )
    }

    /// [`Scene::load`] with `options`.
    pub fn load_with(path: &Path, options: &LoadOptions) -> Result<Scene> {
        let up = options.up;
        if up != UpAxis::Y && lowercase_extension(path).as_deref() == Some("toml") {
            return Err(Error::InvalidInput(format!(
                "--up {} turns a bare mesh; {} is a scene file, whose camera sets its own `up` (or `rotate` its objects)",
                up.name(),
                path.display()
            )));
        }
        check_input(path)?;
        let mut scene = match lowercase_extension(path).as_deref() {
            Some("toml") => Self::from_toml_file(path),
            Some("obj") | Some("ply") => Self::from_obj_up(path, up),
            Some("gltf") | Some("glb") => Self::from_gltf(path, options),
            _ => Err(Error::InvalidInput(format!(
                "{}: unknown input type (expected a .toml scene, a .gltf or .glb file, or an .obj or .ply mesh)",
                path.display()
            ))),
        }?;
        scene.sources.extend(scene.images.iter().map(|i| i.path.clone()));
        scene.sources.sort();
        scene.sources.dedup();
        Ok(scene)
    }

    /// Loads a `.toml` scene.
    pub fn from_toml_file(path: &Path) -> Result<Scene> {
        let text = std::fs::read_to_string(path).map_err(|e| Error::io(path, e))?;
        let dir = find_file::folder_of(path);
        let scene = Self::from_toml_str(&text, dir).map_err(|e| match e {
            Error::InvalidInput(message) => Error::SceneFile {
                path: path.into(),
                message,
            },
            other => other,
        });
        let mut scene = scene?;
        scene.sources.push(path.to_path_buf());
        Ok(scene)
    }

    /// Parses a scene; mesh paths are relative to `dir`.
    pub fn from_toml_str(text: &str, dir: &Path) -> Result<Scene> {
        toml_scene::from_toml_str(text, dir)
    }

    /// A glTF file as a scene: its camera (or the bare-mesh framing), its lights (or the
    /// bare-mesh lights if it has none), an image of its camera's aspect ratio.
    pub fn from_gltf(path: &Path, options: &LoadOptions) -> Result<Scene> {
        let mut scene = Scene {
            materials: vec![Material::default_grey()],
            ..Default::default()
        };
        let loaded = gltf::load_into(path, &mut scene, options.up.to_y_up(), None, &options.gltf)?;
        let lights = std::mem::take(&mut scene.lights);
        scene.frame_as_bare_mesh(loaded.camera.as_ref().and_then(|c| c.aspect), lights.is_empty())?;
        if !lights.is_empty() {
            scene.lights = lights;
        }
        if let Some(c) = loaded.camera {
            scene.camera = Some(c.camera);
        }
        scene.finish()?;
        Ok(scene)
    }

    /// A bare mesh (OBJ or PLY): camera framed on its bounds, two directional lights, default
    /// settings.
    pub fn from_obj(path: &Path) -> Result<Scene> {
        Self::from_obj_up(path, UpAxis::Y)
    }

    /// [`Scene::from_obj`] with the mesh turned so that its `up` axis is +Y.
    pub fn from_obj_up(path: &Path, up: UpAxis) -> Result<Scene> {
        let mut materials = vec![Material::default_grey()];
        let mut images = Vec::new();
        let mut warnings = Vec::new();
        let mut sources = Vec::new();
        let library = obj::Library {
            materials: &mut materials,
            images: &mut images,
            warnings: &mut warnings,
            sources: &mut sources,
        };
        let objects = load_meshes(path, library)?
            .into_iter()
            .map(|mut lm| {
                if up != UpAxis::Y {
                    lm.mesh.transform(up.to_y_up());
                }
                Object {
                    shape: Shape::Mesh(lm.mesh),
                    material: lm.material.unwrap_or(0),
                }
            })
            .collect();
        let mut scene = Self::framed_with_images(objects, materials, images)?;
        scene.warnings = warnings;
        scene.sources = sources;
        Ok(scene)
    }
}
