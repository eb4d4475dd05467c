//! The [`SceneEdits`] the command line gives and a job's manifest records, applied to a loaded
//! scene: a camera moved, lights added, a headlight. A bare mesh's default lights give way to
//! `--light`s, and a bare mesh seen from inside its bounds (an interior, which the default
//! lights outside it cannot reach) gets a headlight.

use super::gltf::{CameraChoice, GltfOptions};
use super::light_spec::parse_light;
use super::LoadOptions;
use crate::error::{Error, Result};
use crate::scene::{Environment, Light, Scene, UpAxis};
use crate::settings::SceneEdits;
use glam::Vec3;
use std::path::Path;

/// The up axis `edits` names (+Y when none).
pub fn up_axis(edits: &SceneEdits) -> Result<UpAxis> {
    UpAxis::parse(edits.up.as_deref().unwrap_or("y")).map_err(Error::InvalidInput)
}

/// How `edits` ask for the scene's file to be read: its up axis, and a glTF file's scene and
/// camera. Asking for a glTF camera twice is refused.
pub fn load_options(edits: &SceneEdits) -> Result<LoadOptions> {
    let camera = match (edits.camera_index, &edits.camera_name) {
        (Some(_), Some(_)) => {
            return Err(Error::InvalidInput(
                "give --camera-index or --camera-name, not both".into(),
            ))
        }
        (Some(i), None) => CameraChoice::Index(i),
        (None, Some(n)) => CameraChoice::Name(n.clone()),
        (None, None) => CameraChoice::First,
    };
    Ok(LoadOptions {
        up: up_axis(edits)?,
        gltf: GltfOptions {
            scene: edits.gltf_scene,
            camera,
        },
    })
}

impl Scene {
    /// Applies `edits`; `bare_mesh` is the mesh's path when the scene is a bare mesh. Returns
    /// what the user should hear about.
    pub fn apply_edits(&mut self, edits: &SceneEdits, bare_mesh: Option<&Path>) -> Result<Vec<String>> {
        let mut notices = Vec::new();
        if edits.moves_camera() {
            let mut c = self.camera();
            c.position = edits.camera_position.map(Vec3::from).unwrap_or(c.position);
            c.look_at = edits.look_at.map(Vec3::from).unwrap_or(c.look_at);
            c.fov = edits.fov.unwrap_or(c.fov);
            c.validate()
                .map_err(|e| Error::InvalidInput(format!("--camera-position/--look-at/--fov: {e}")))?;
            self.camera = Some(c);
            if self.animation.take().is_some() {
                notices.push("the camera given on the command line replaces the scene's animation".into());
            }
        }
        if let Some(path) = &edits.environment {
            let loaded = Environment::load(path).map_err(Error::InvalidInput)?;
            let env = match self.environment.take() {
                Some(e) => Environment::new(loaded.image, e.intensity, e.rotate, e.up, e.ambient),
                None => Ok(loaded),
            };
            self.environment = Some(env.map_err(Error::InvalidInput)?);
            self.sources.push(path.clone());
            self.sources.sort();
            self.sources.dedup();
        }
        let lights = edits
            .lights
            .iter()
            .map(|l| parse_light(l))
            .collect::<std::result::Result<Vec<_>, _>>()
            .map_err(Error::InvalidInput)?;
        if bare_mesh.is_some() && !lights.is_empty() {
            self.lights.clear();
        }
        self.lights.extend(lights);
        let eye = self.camera().position;
        let interior =
            bare_mesh.filter(|_| edits.lights.is_empty() && !edits.headlight && self.geometry_bounds().contains(eye));
        if let Some(path) = interior {
            notices.push(format!(
                "the camera is inside {}'s bounds (an interior): a headlight lights it; --light adds lights of your own",
                path.display()
            ));
        }
        if edits.headlight || interior.is_some() {
            self.lights.push(Light::Point {
                position: eye,
                intensity: Vec3::ONE,
                inverse_square: false,
                range: f32::INFINITY,
            });
        }
        Ok(notices)
    }
}
