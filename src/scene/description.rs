//! The TOML scene file of DESIGN.md §4, as serde sees it. Unknown keys are errors, so typos
//! are caught rather than silently ignored.

use serde::Deserialize;
use std::collections::BTreeMap;

pub type Vec3Desc = [f32; 3];

/// A colour: one number for grey or `[r, g, b]`.
#[derive(Clone, Copy, Debug, Deserialize, PartialEq)]
#[serde(untagged)]
pub enum ColorDesc {
    Scalar(f32),
    Rgb([f32; 3]),
}

impl ColorDesc {
    pub fn rgb(self) -> glam::Vec3 {
        match self {
            ColorDesc::Scalar(s) => glam::Vec3::splat(s),
            ColorDesc::Rgb(c) => glam::Vec3::from(c),
        }
    }
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SceneDesc {
    pub camera: CameraDesc,
    #[serde(default)]
    pub render: RenderDesc,
    #[serde(default)]
    pub lights: Vec<LightDesc>,
    #[serde(default)]
    pub materials: BTreeMap<String, MaterialDesc>,
    #[serde(default)]
    pub objects: Vec<ObjectDesc>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CameraDesc {
    pub position: Vec3Desc,
    pub look_at: Vec3Desc,
    #[serde(default = "default_up")]
    pub up: Vec3Desc,
    #[serde(default = "default_fov")]
    pub fov: f32,
}

fn default_up() -> Vec3Desc {
    [0.0, 1.0, 0.0]
}

fn default_fov() -> f32 {
    45.0
}

/// The `[render]` table; what it leaves out comes from `RenderSettings::default()`.
#[derive(Debug, Default, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct RenderDesc {
    pub width: Option<u32>,
    pub height: Option<u32>,
    pub samples: Option<u32>,
    pub max_depth: Option<u32>,
    pub background: Option<ColorDesc>,
    pub ambient: Option<ColorDesc>,
}

#[derive(Debug, Deserialize)]
#[serde(tag = "kind", rename_all = "lowercase", deny_unknown_fields)]
pub enum LightDesc {
    Point {
        position: Vec3Desc,
        intensity: ColorDesc,
        /// `"none"` (the course notes' default) or `"inverse_square"`.
        #[serde(default)]
        falloff: Falloff,
    },
    Directional {
        direction: Vec3Desc,
        intensity: ColorDesc,
    },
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

#[derive(Debug, Deserialize)]
#[serde(tag = "kind", rename_all = "lowercase", deny_unknown_fields)]
pub enum ObjectDesc {
    Sphere {
        center: Vec3Desc,
        radius: f32,
        material: Option<String>,
    },
    Plane {
        normal: Vec3Desc,
        point: Vec3Desc,
        material: Option<String>,
    },
    Mesh {
        path: String,
        material: Option<String>,
        scale: Option<ScaleDesc>,
        translate: Option<Vec3Desc>,
    },
}

/// A uniform scale or one per axis.
#[derive(Clone, Copy, Debug, Deserialize)]
#[serde(untagged)]
pub enum ScaleDesc {
    Uniform(f32),
    PerAxis([f32; 3]),
}

impl ScaleDesc {
    pub fn vec(self) -> glam::Vec3 {
        match self {
            ScaleDesc::Uniform(s) => glam::Vec3::splat(s),
            ScaleDesc::PerAxis(s) => glam::Vec3::from(s),
        }
    }
}
