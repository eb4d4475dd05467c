//! The TOML scene file (docs/ARCHITECTURE.md and the README's "Scene files"), as serde sees it.
//! Unknown keys are errors, so typos are caught rather than silently ignored. Objects and lights
//! are flat tables whose keys keep their place in the file (`Spanned`), so an error names the
//! key's own line rather than its table's, and a value of the wrong kind is reported by toml at
//! the value itself.

use crate::settings::number_or_triple;
use serde::Deserialize;
use serde::Deserializer;
use std::collections::BTreeMap;
use toml::Spanned;

pub type Vec3Desc = [f32; 3];

/// A colour: one number for grey or `[r, g, b]`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ColorDesc(pub [f32; 3]);

impl ColorDesc {
    pub fn rgb(self) -> glam::Vec3 {
        glam::Vec3::from(self.0)
    }
}

impl<'de> Deserialize<'de> for ColorDesc {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        number_or_triple(d).map(ColorDesc)
    }
}

/// A uniform scale or one per axis.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ScaleDesc(pub [f32; 3]);

impl ScaleDesc {
    pub fn vec(self) -> glam::Vec3 {
        glam::Vec3::from(self.0)
    }
}

impl<'de> Deserialize<'de> for ScaleDesc {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        number_or_triple(d).map(ScaleDesc)
    }
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SceneDesc {
    pub camera: CameraDesc,
    #[serde(default)]
    pub render: BTreeMap<String, Spanned<toml::Value>>,
    #[serde(default)]
    pub lights: Vec<Spanned<LightDesc>>,
    #[serde(default)]
    pub materials: BTreeMap<String, Spanned<MaterialDesc>>,
    #[serde(default)]
    pub objects: Vec<Spanned<ObjectDesc>>,
    pub animation: Option<AnimationDesc>,
    pub environment: Option<Spanned<EnvironmentDesc>>,
}

/// The `[environment]` table: a latitude-longitude image around the scene.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct EnvironmentDesc {
    /// The image, relative to the scene file.
    pub path: Spanned<String>,
    pub intensity: Option<Spanned<ColorDesc>>,
    /// Degrees about the up axis.
    pub rotate: Option<Spanned<f32>>,
    pub up: Option<Spanned<Vec3Desc>>,
    /// Its mean colour as the ambient light.
    pub ambient: Option<bool>,
}

/// The `[animation]` table: camera keyframes, or a turntable.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct AnimationDesc {
    #[serde(default)]
    pub camera: Vec<Spanned<KeyframeDesc>>,
    pub turntable: Option<Spanned<TurntableDesc>>,
}

/// `[[animation.camera]]`: the camera at a frame; what it leaves out comes from `[camera]`.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct KeyframeDesc {
    pub frame: u32,
    pub position: Option<Spanned<Vec3Desc>>,
    pub look_at: Option<Spanned<Vec3Desc>>,
    pub up: Option<Spanned<Vec3Desc>>,
    pub fov: Option<Spanned<f32>>,
}

/// `turntable = { frames = N, axis = [0, 1, 0] }`.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TurntableDesc {
    pub frames: u32,
    pub axis: Option<Vec3Desc>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CameraDesc {
    pub position: Spanned<Vec3Desc>,
    pub look_at: Spanned<Vec3Desc>,
    pub up: Option<Spanned<Vec3Desc>>,
    pub fov: Option<Spanned<f32>>,
}

/// A `[[lights]]` table: `kind` says which keys apply.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LightDesc {
    /// `"point"`, `"directional"` or `"spot"`.
    pub kind: Spanned<String>,
    pub position: Option<Spanned<Vec3Desc>>,
    pub direction: Option<Spanned<Vec3Desc>>,
    pub intensity: Option<Spanned<ColorDesc>>,
    /// `"none"` (the course notes' default) or `"inverse_square"`.
    pub falloff: Option<Spanned<Falloff>>,
    /// Spot lights: the half-angle of the full beam, in degrees.
    pub falloff_angle: Option<Spanned<f32>>,
    /// Spot lights: the half-angle past which no light goes, in degrees.
    pub cone_angle: Option<Spanned<f32>>,
}

#[derive(Clone, Copy, Debug, Default, Deserialize, PartialEq, Eq)]
#[serde(rename_all = "snake_case")]
pub enum Falloff {
    #[default]
    None,
    InverseSquare,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MaterialDesc {
    pub ka: Option<ColorDesc>,
    pub kd: Option<ColorDesc>,
    pub ks: Option<ColorDesc>,
    pub ns: Option<f32>,
    pub kr: Option<ColorDesc>,
    pub kt: Option<ColorDesc>,
    pub nt: Option<f32>,
    pub ior: Option<f32>,
    /// Emitted colour, added to the shaded result (lights nothing else).
    pub ke: Option<ColorDesc>,
    pub checker: Option<CheckerDesc>,
    /// Split `kr + kt` by the dielectric Fresnel equations instead of constant coefficients.
    pub fresnel: Option<bool>,
}

/// `checker = { kd = [r, g, b], size = 1.0 }`: alternate cells use this `kd`.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CheckerDesc {
    pub kd: ColorDesc,
    #[serde(default = "default_checker_size")]
    pub size: f32,
}

fn default_checker_size() -> f32 {
    1.0
}

/// An `[[objects]]` table: `kind` says which keys apply.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ObjectDesc {
    /// `"sphere"`, `"plane"` or `"mesh"`.
    pub kind: Spanned<String>,
    pub center: Option<Spanned<Vec3Desc>>,
    pub radius: Option<Spanned<f32>>,
    pub normal: Option<Spanned<Vec3Desc>>,
    pub point: Option<Spanned<Vec3Desc>>,
    pub path: Option<Spanned<String>>,
    pub material: Option<Spanned<String>>,
    pub scale: Option<Spanned<ScaleDesc>>,
    /// Degrees about X, then Y, then Z (after `scale`, before `translate`).
    pub rotate: Option<Spanned<Vec3Desc>>,
    pub translate: Option<Spanned<Vec3Desc>>,
    /// Instead of `scale`/`rotate`/`translate`: a 4x4 row-major matrix or a list of steps.
    pub transform: Option<Spanned<TransformDesc>>,
    /// A placements file: one copy of the mesh per row, each placed after the object's own
    /// transform (see `load/placements.rs`).
    pub instances: Option<Spanned<String>>,
    /// Meshes without normals: smooth vertex normals (area-weighted, positions welded by
    /// coordinates), as OBJ's `s 1` gives.
    pub smooth: Option<Spanned<bool>>,
}

/// `transform = [[...], [...], [...], [...]]` (row-major, points as columns) or
/// `transform = [{ scale = 2 }, { rotate = [0, 90, 0], translate = [1, 0, 0] }]` (applied in
/// order, each step scale, then rotate, then translate).
#[derive(Debug, Deserialize)]
#[serde(untagged)]
pub enum TransformDesc {
    Matrix([[f32; 4]; 4]),
    Steps(Vec<StepDesc>),
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct StepDesc {
    pub scale: Option<ScaleDesc>,
    pub rotate: Option<Vec3Desc>,
    pub translate: Option<Vec3Desc>,
}
