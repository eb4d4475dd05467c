//! Surface materials: the seed's coefficients.

use glam::Vec3;

/// The seed's material: `ka`, `kd`, `ks` (highlight, exponent `ns`), `kr` (mirror), `kt`
/// (transmission, highlight exponent `nt`) and the index of refraction `ior`.
#[derive(Clone, Debug, PartialEq)]
pub struct Material {
    pub name: String,
    pub ka: Vec3,
    pub kd: Vec3,
    pub ks: Vec3,
    pub ns: f32,
    pub kr: Vec3,
    pub kt: Vec3,
    pub nt: f32,
    pub ior: f32,
}

impl Material {
    /// The default grey diffuse material given to meshes without an MTL.
    pub fn default_grey() -> Self {
        Self {
            name: "default".into(),
            ka: Vec3::splat(0.7),
            kd: Vec3::splat(0.7),
            ks: Vec3::ZERO,
            ns: 1.0,
            kr: Vec3::ZERO,
            kt: Vec3::ZERO,
            nt: 1.0,
            ior: 1.0,
        }
    }
}

impl Default for Material {
    fn default() -> Self {
        Self::default_grey()
    }
}
