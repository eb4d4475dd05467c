//! Changes to a loaded scene that the command line asks for and a job's manifest records:
//! the camera, extra lights, and a bare mesh's up axis. `load::edits` applies them.

use serde::{Deserialize, Serialize};

/// Edits of the scene given beside it (`--camera-position`, `--look-at`, `--fov`, `--light`,
/// `--headlight`, `--up`, `--environment`, and a glTF file's `--gltf-scene`, `--camera-index`,
/// `--camera-name`); the default changes nothing.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct SceneEdits {
    /// Put the camera here.
    pub camera_position: Option<[f32; 3]>,
    /// Point the camera at this point.
    pub look_at: Option<[f32; 3]>,
    /// The camera's vertical field of view in degrees.
    pub fov: Option<f32>,
    /// Lights to add, as `--light` writes them (`point:X,Y,Z[:I]`, ...).
    pub lights: Vec<String>,
    /// A point light of intensity 1 at the camera.
    pub headlight: bool,
    /// A bare mesh's up axis (`y`, `-y`, `z`, `-z`, `x`, `-x`).
    pub up: Option<String>,
    /// A glTF file's scene to render.
    pub gltf_scene: Option<usize>,
    /// A glTF file's camera to look through, by its index.
    pub camera_index: Option<usize>,
    /// A glTF file's camera to look through, by its name (or its node's).
    pub camera_name: Option<String>,
    /// An environment map (latitude-longitude) for rays that leave the scene, replacing the
    /// scene's image but keeping its `[environment]` options.
    pub environment: Option<std::path::PathBuf>,
}

impl SceneEdits {
    /// Whether any edit moves the camera.
    pub fn moves_camera(&self) -> bool {
        self.camera_position.is_some() || self.look_at.is_some() || self.fov.is_some()
    }

    /// Whether it changes nothing.
    pub fn is_empty(&self) -> bool {
        *self == SceneEdits::default()
    }
}
