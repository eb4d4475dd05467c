//! Surface materials: the course notes' coefficients, the classic checker, and optional Fresnel.

use super::pbr::MetalRough;
use super::texture::{Channel, Image, TextureRef};
use glam::{Vec2, Vec3};

/// A 3D checkerboard in world space: cells of `size`, alternating the material's own
/// `ka`/`kd` with these (Whitted's floor).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Checker {
    /// Edge of a square, in world units.
    pub size: f32,
    /// The other squares' ambient colour.
    pub ka: Vec3,
    /// The other squares' diffuse colour.
    pub kd: Vec3,
}

/// The course notes' material: `ka`, `kd`, `ks` (highlight, exponent `ns`), `kr` (mirror), `kt`
/// (transmission, highlight exponent `nt`) and the index of refraction `ior`.
#[derive(Clone, Debug, PartialEq)]
pub struct Material {
    /// The name scenes and MTL files use.
    pub name: String,
    /// Ambient reflectance.
    pub ka: Vec3,
    /// Diffuse reflectance.
    pub kd: Vec3,
    /// Specular (highlight) reflectance.
    pub ks: Vec3,
    /// Highlight exponent.
    pub ns: f32,
    /// Mirror reflectance (weight of the reflected ray).
    pub kr: Vec3,
    /// Transmittance (weight of the refracted ray and of Hall's transmitted highlight).
    pub kt: Vec3,
    /// Transmitted-highlight exponent.
    pub nt: f32,
    /// Index of refraction inside the surface (outside is 1).
    pub ior: f32,
    /// Emitted colour (MTL `Ke`), added to the shaded result. It lights nothing else: in the
    /// Whitted model only the scene's lights cast light and shadows.
    pub ke: Vec3,
    /// Whitted's checkerboard, alternating with `ka`/`kd`.
    pub checker: Option<Checker>,
    /// Split `kr + kt` between reflection and transmission by the dielectric Fresnel equations
    /// instead of using the constant coefficients.
    pub fresnel: bool,
    /// Constant colour `kd`, no lighting (MTL `illum 0`).
    pub unlit: bool,
    /// Whether an MTL library defined it (libraries often hold materials no object uses).
    pub from_library: bool,
    /// Image maps that multiply the coefficients, and the alpha mask.
    pub maps: Maps,
    /// A glTF metallic-roughness surface with textures: `kd`, `ks`, `ns` and `kr` come from its
    /// table at each hit instead (`scene/pbr.rs`).
    pub metal_rough: Option<MetalRough>,
}

/// A material's image maps (MTL `map_Ka`, `map_Kd`, `map_Ks`, `map_Ns`, `map_d`).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Maps {
    /// Multiplies `ka` (sRGB colour).
    pub ka: Option<TextureRef>,
    /// Multiplies `kd` (sRGB colour).
    pub kd: Option<TextureRef>,
    /// Multiplies `ks` (sRGB colour).
    pub ks: Option<TextureRef>,
    /// Multiplies `ns` (linear).
    pub ns: Option<TextureRef>,
    /// Multiplies `ke` (sRGB colour).
    pub ke: Option<TextureRef>,
    /// Where the surface is absent (alpha below the map's cutoff).
    pub alpha: Option<AlphaMap>,
    /// Tilts the shading normal (a tangent-space normal map: glTF's `normalTexture`).
    pub normal: Option<NormalMap>,
}

/// A tangent-space normal map: RGB in [0, 1] encode a unit normal's XYZ in [−1, 1] along the
/// tangent, the bitangent and the surface normal; `scale` multiplies X and Y (glTF's
/// `normalTexture.scale`).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct NormalMap {
    /// The image (read as linear values).
    pub texture: TextureRef,
    /// How far it tilts the normal.
    pub scale: f32,
}

impl NormalMap {
    /// The tangent-space normal at a point whose texture coordinates are `uvs`.
    pub fn at(&self, uvs: &[Vec2; 2], images: &[Image]) -> Vec3 {
        let uv = self.texture.uv_of(uvs);
        let c = |ch| 2.0 * self.texture.value_of(images, uv, ch) - 1.0;
        Vec3::new(c(Channel::R) * self.scale, c(Channel::G) * self.scale, c(Channel::B))
    }
}

/// Alpha below this is a hole, unless the material says otherwise (glTF's `alphaCutoff`).
pub const ALPHA_CUTOFF: f32 = 0.5;

/// An alpha mask: the image's alpha channel (its first channel if it has none), times `scale`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct AlphaMap {
    /// The image.
    pub texture: TextureRef,
    /// MTL `d` for illumination models without transparency, else 1 (glTF: the base colour
    /// factor's alpha).
    pub scale: f32,
    /// Alpha below this is a hole ([`ALPHA_CUTOFF`] but for glTF's `alphaCutoff`).
    pub cutoff: f32,
}

/// The coefficients at a surface point, after the checker and the image maps.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Coefficients {
    /// Ambient reflectance.
    pub ka: Vec3,
    /// Diffuse reflectance.
    pub kd: Vec3,
    /// Specular reflectance.
    pub ks: Vec3,
    /// Highlight exponent.
    pub ns: f32,
    /// Emitted colour.
    pub ke: Vec3,
    /// Mirror reflectance.
    pub kr: Vec3,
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
            ke: Vec3::ZERO,
            checker: None,
            fresnel: false,
            unlit: false,
            from_library: false,
            maps: Maps::default(),
            metal_rough: None,
        }
    }

    /// `(ka, kd)` at a world-space point (the checker alternates them).
    /// Checks every coefficient, naming the first that is wrong.
    pub fn check(&self) -> Result<(), String> {
        let name = &self.name;
        let checker = self.checker.map(|c| [("checker kd", c.kd), ("checker ka", c.ka)]);
        for (key, c) in [
            ("kd", self.kd),
            ("ka", self.ka),
            ("ks", self.ks),
            ("kr", self.kr),
            ("kt", self.kt),
            ("ke", self.ke),
        ]
        .into_iter()
        .chain(checker.into_iter().flatten())
        {
            if !c.is_finite() || c.min_element() < 0.0 {
                return Err(format!(
                    "material '{name}': {key} must be finite and non-negative, got [{}, {}, {}]",
                    c.x, c.y, c.z
                ));
            }
        }
        for (key, e) in [("ns", self.ns), ("nt", self.nt)] {
            if !(e.is_finite() && e >= 0.0) {
                return Err(format!(
                    "material '{name}': {key} must be finite and non-negative, got {e}"
                ));
            }
        }
        if !(self.ior.is_finite() && self.ior > 0.0) {
            return Err(format!(
                "material '{name}': ior must be positive and finite, got {}",
                self.ior
            ));
        }
        Ok(())
    }

    /// The coefficients at world point `p` with texture coordinate sets `uvs`: the checker's
    /// cell, then the image maps (`images` is the scene's).
    pub fn at(&self, p: Vec3, uvs: [Vec2; 2], images: &[Image]) -> Coefficients {
        let (mut ka, mut kd) = self.ambient_diffuse_at(p);
        let (mut ks, mut ns, mut kr) = (self.ks, self.ns, self.kr);
        let m = &self.maps;
        let mut ke = self.ke;
        if let Some(pbr) = &self.metal_rough {
            let t = pbr.at(&uvs, images);
            (ka, kd, ks, ns, kr) = (t.kd, t.kd, t.ks, t.ns, t.kr);
        }
        if m.kd.is_none() && m.ka.is_none() && m.ks.is_none() && m.ns.is_none() && m.ke.is_none() {
            return Coefficients { ka, kd, ks, ns, ke, kr };
        }
        if let Some(t) = &m.ke {
            ke *= t.colour(images, t.uv_of(&uvs));
        }
        if let Some(t) = &m.kd {
            kd *= t.colour(images, t.uv_of(&uvs));
        }
        if let Some(t) = &m.ka {
            ka *= t.colour(images, t.uv_of(&uvs));
        }
        if let Some(t) = &m.ks {
            ks *= t.colour(images, t.uv_of(&uvs));
        }
        if let Some(t) = &m.ns {
            ns = (ns * t.value(images, t.uv_of(&uvs), false)).max(1.0);
        }
        Coefficients { ka, kd, ks, ns, ke, kr }
    }

    /// Whether the material has an alpha mask (its surfaces need the alpha test).
    pub fn has_mask(&self) -> bool {
        self.maps.alpha.is_some()
    }

    /// Whether the surface is there at `uv` (not in a hole of the alpha mask).
    #[inline]
    pub fn is_solid_at(&self, uv: Vec2, images: &[Image]) -> bool {
        match &self.maps.alpha {
            None => true,
            Some(a) => a.scale * a.texture.value(images, uv, true) >= a.cutoff,
        }
    }

    /// The ambient and diffuse reflectance at `p` (the checker's where it applies).
    pub fn ambient_diffuse_at(&self, p: Vec3) -> (Vec3, Vec3) {
        match &self.checker {
            Some(c) => {
                // A thousandth of a cell of offset keeps points on an axis-aligned plane through
                // a cell boundary (e.g. y = 0 hit at ±1e-7) in one cell.
                let q = (p / c.size + 1e-3).floor();
                if (q.x as i64 + q.y as i64 + q.z as i64) & 1 == 0 {
                    (self.ka, self.kd)
                } else {
                    (c.ka, c.kd)
                }
            }
            None => (self.ka, self.kd),
        }
    }

    /// `(kr, kt)` for a ray meeting the surface with `cos_i = N·V` and relative index
    /// `eta = η_transmitted / η_incident`; `kr`: the mirror reflectance at the point.
    pub fn reflect_transmit(&self, kr: Vec3, cos_i: f32, eta: f32) -> (Vec3, Vec3) {
        if !self.fresnel {
            return (kr, self.kt);
        }
        let f = fresnel_dielectric(cos_i, eta);
        let budget = kr + self.kt;
        if self.kt.max_element() > 0.0 {
            (budget * f, budget * (1.0 - f))
        } else {
            // An opaque Fresnel reflector (MTL illum 5): kr is the reflectance at normal
            // incidence, rising to 1 at grazing angles (Schlick's curve through it).
            let k = (1.0 - cos_i.clamp(0.0, 1.0)).powi(5);
            (kr + (Vec3::ONE - kr) * k, Vec3::ZERO)
        }
    }
}

impl Default for Material {
    fn default() -> Self {
        Self::default_grey()
    }
}

/// What a highlight colour is multiplied by for exponent `ns`: the Blinn–Phong lobe's energy
/// normalisation `(ns + 8) / 8π`, capped at 1. Narrow highlights (`ns` ≥ 17) keep their colour;
/// broad ones (MTL's `Ns 0` with a non-zero `Ks` from 3ds Max, glTF's rough surfaces) become
/// broad and weak instead of washing the surface out.
pub fn highlight_scale(ns: f32) -> f32 {
    ((ns + 8.0) / (8.0 * std::f32::consts::PI)).min(1.0)
}

/// Unpolarised Fresnel reflectance of a dielectric interface; 1 under total internal reflection.
pub fn fresnel_dielectric(cos_i: f32, eta: f32) -> f32 {
    let cos_i = cos_i.clamp(0.0, 1.0);
    let sin2_t = (1.0 - cos_i * cos_i) / (eta * eta);
    if sin2_t >= 1.0 {
        return 1.0;
    }
    let cos_t = (1.0 - sin2_t).sqrt();
    let rs = (cos_i - eta * cos_t) / (cos_i + eta * cos_t);
    let rp = (eta * cos_i - cos_t) / (eta * cos_i + cos_t);
    0.5 * (rs * rs + rp * rp)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn fresnel_at_normal_incidence_and_past_the_critical_angle() {
        assert!((fresnel_dielectric(1.0, 1.5) - 0.04).abs() < 1e-6);
        assert!((fresnel_dielectric(0.0, 1.5) - 1.0).abs() < 1e-6);
        assert_eq!(fresnel_dielectric(0.3, 1.0 / 1.5), 1.0); // sin θ > 1/1.5: TIR
    }

    #[test]
    fn checker_alternates_and_is_stable_on_a_boundary_plane() {
        let mut m = Material::default_grey();
        m.checker = Some(Checker {
            size: 1.0,
            ka: Vec3::ZERO,
            kd: Vec3::X,
        });
        let a = m.ambient_diffuse_at(Vec3::new(0.5, 1e-7, 0.5)).1;
        let b = m.ambient_diffuse_at(Vec3::new(0.5, -1e-7, 0.5)).1;
        let c = m.ambient_diffuse_at(Vec3::new(1.5, 0.0, 0.5)).1;
        assert_eq!(a, b);
        assert_ne!(a, c);
    }

    #[test]
    fn fresnel_split_keeps_the_budget() {
        let mut m = Material::default_grey();
        m.kr = Vec3::splat(0.1);
        m.kt = Vec3::splat(0.9);
        m.fresnel = true;
        let (r, t) = m.reflect_transmit(m.kr, 0.7, 1.5);
        assert!((r + t - Vec3::ONE).abs().max_element() < 1e-6);
        assert!(r.x < 0.1);
    }
}
