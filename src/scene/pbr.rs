//! glTF's metallic-roughness material in the Whitted/Hall model: one table, used for a
//! material's constant coefficients at load and, where its base colour or metallic-roughness
//! is textured, at each hit (docs/gltf.md, "Materials"; docs/ARCHITECTURE.md, "The model").
//!
//! The Whitted model has a perfect mirror, a Blinn highlight and Lambertian diffuse. A glTF
//! surface of base colour `C`, metalness `m` and perceptual roughness `r` becomes:
//! - `F0 = F0ᵢ (1 − m) + C m`, the reflectance at normal incidence, with the dielectric's
//!   `F0ᵢ = ((η − 1)/(η + 1))²` of its index `η` (`KHR_materials_ior`; 0.04 at the default 1.5);
//! - the mirror `kr = F0 g` with the gloss `g = (1 − r)²`: a rough surface blurs its
//!   reflection away, which a mirror cannot show, so it fades instead;
//! - the diffuse `kd = C (1 − m g)` (and `ka = kd`): a dielectric's body colour, plus the broad
//!   lobe of a rough metal, which the mirror no longer carries;
//! - the highlight with the Blinn exponent that matches GGX's `α = r²` near its peak,
//!   `ns = 2/α² − 2` (Walter et al., "Microfacet Models for Refraction", EGSR 2007), within
//!   [1, 10⁴], and the colour `ks = F0 · min(1, (ns + 8)/8π)`: the lobe's normalisation, as for
//!   MTL, so a rough surface's broad highlight is weak rather than a wash.

use super::footprint::Footprint;
use super::texture::{Channel, Image, TextureRef};
use glam::Vec3;

/// A dielectric's reflectance at normal incidence, for index of refraction `ior` (Fresnel's
/// equations at normal incidence).
pub fn dielectric_f0(ior: f32) -> f32 {
    let r = (ior - 1.0) / (ior + 1.0);
    r * r
}
/// The sharpest highlight the table gives (a roughness of about 0.12 and below).
const MAX_EXPONENT: f32 = 1.0e4;

/// A glTF material's textured terms: what [`super::Material::at`] evaluates at each hit.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct MetalRough {
    /// `baseColorFactor` (linear RGB).
    pub base: Vec3,
    /// `metallicFactor`.
    pub metallic: f32,
    /// `roughnessFactor`.
    pub roughness: f32,
    /// `KHR_materials_transmission`'s factor: the share of the diffuse that is transmitted.
    pub transmission: f32,
    /// `KHR_materials_ior` (1.5 without it).
    pub ior: f32,
    /// What share of the surface is there: glTF's `BLEND` alpha, 1 otherwise; the terms are
    /// scaled by it (the rest of the light goes straight through, as the material's `kt`).
    pub coverage: f32,
    /// `baseColorTexture` (sRGB), multiplying `base`.
    pub base_map: Option<TextureRef>,
    /// `metallicRoughnessTexture`: roughness in green, metalness in blue, multiplying the factors.
    pub metal_rough_map: Option<TextureRef>,
}

/// The Whitted coefficients of one point of a metallic-roughness surface.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct WhittedTerms {
    /// Diffuse (and ambient) reflectance.
    pub kd: Vec3,
    /// Highlight colour.
    pub ks: Vec3,
    /// Highlight exponent.
    pub ns: f32,
    /// Mirror reflectance.
    pub kr: Vec3,
}

/// The table of the module notes, for base colour `c`, metalness `m`, roughness `r`, the
/// share `transmission` of the body that lets light through (taken from the diffuse) and the
/// index of refraction `ior`.
pub fn whitted_terms(c: Vec3, m: f32, r: f32, transmission: f32, ior: f32) -> WhittedTerms {
    let (m, r) = (m.clamp(0.0, 1.0), r.clamp(0.0, 1.0));
    let f0 = Vec3::splat(dielectric_f0(ior) * (1.0 - m)) + c * m;
    let gloss = (1.0 - r) * (1.0 - r);
    let alpha = (r * r).max(1e-4);
    let ns = (2.0 / (alpha * alpha) - 2.0).clamp(1.0, MAX_EXPONENT);
    WhittedTerms {
        kd: c * (1.0 - m * gloss) * (1.0 - transmission.clamp(0.0, 1.0)),
        ks: f0 * super::highlight_scale(ns),
        ns,
        kr: f0 * gloss,
    }
}

impl MetalRough {
    /// The terms over the footprint `f` (`images`: the scene's).
    pub fn at(&self, f: &Footprint, images: &[Image]) -> WhittedTerms {
        let base = match &self.base_map {
            Some(t) => self.base * t.sample_colour(images, f),
            None => self.base,
        };
        let (mut m, mut r) = (self.metallic, self.roughness);
        if let Some(t) = &self.metal_rough_map {
            r *= t.sample_channel(images, f, Channel::G);
            m *= t.sample_channel(images, f, Channel::B);
        }
        let t = whitted_terms(base, m, r, self.transmission, self.ior);
        let k = self.coverage;
        WhittedTerms {
            kd: t.kd * k,
            ks: t.ks * k,
            ns: t.ns,
            kr: t.kr * k,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_table_at_its_corners() {
        let c = Vec3::new(0.8, 0.4, 0.2);
        // A smooth dielectric: its colour as diffuse, a 4% mirror and the sharpest highlight.
        let t = whitted_terms(c, 0.0, 0.0, 0.0, 1.5);
        assert_eq!((t.kd, t.ns), (c, MAX_EXPONENT));
        assert!((t.kr - Vec3::splat(0.04)).abs().max_element() < 1e-6, "{}", t.kr);
        // A polished metal: no diffuse, a mirror tinted by its colour.
        let t = whitted_terms(c, 1.0, 0.0, 0.0, 1.5);
        assert_eq!((t.kd, t.kr, t.ks), (Vec3::ZERO, c, c));
        // A fully rough metal: no mirror; its colour goes to the broad (diffuse) lobe.
        let t = whitted_terms(c, 1.0, 1.0, 0.0, 1.5);
        assert_eq!((t.kd, t.kr, t.ns), (c, Vec3::ZERO, 1.0));
        // Half roughness: GGX alpha 0.25 is a Blinn exponent of 30.
        assert!((whitted_terms(c, 0.0, 0.5, 0.0, 1.5).ns - 30.0).abs() < 1e-3);
        // A fully transmitting dielectric has no diffuse.
        assert_eq!(whitted_terms(c, 0.0, 0.0, 1.0, 1.5).kd, Vec3::ZERO);
        // KHR_materials_ior: an index of 2 reflects a ninth at normal incidence.
        assert!((whitted_terms(c, 0.0, 0.0, 0.0, 2.0).ks.x - 1.0 / 9.0).abs() < 1e-6);
    }

    #[test]
    fn coverage_scales_the_textured_terms() {
        let full = MetalRough {
            base: Vec3::splat(0.8),
            metallic: 0.5,
            roughness: 0.2,
            transmission: 0.0,
            ior: 1.5,
            coverage: 1.0,
            base_map: None,
            metal_rough_map: None,
        };
        let quarter = MetalRough { coverage: 0.25, ..full };
        let f = Footprint::point(Vec3::ZERO, [glam::Vec2::ZERO; 2]);
        let (a, b) = (full.at(&f, &[]), quarter.at(&f, &[]));
        assert!((b.kd - a.kd * 0.25).abs().max_element() < 1e-6 && (b.kr - a.kr * 0.25).abs().max_element() < 1e-6);
        assert_eq!(a.ns, b.ns);
    }

    #[test]
    fn the_mirror_fades_and_the_highlight_widens_as_roughness_grows() {
        let c = Vec3::splat(0.9);
        let mut last = whitted_terms(c, 1.0, 0.0, 0.0, 1.5);
        for k in 1..=10 {
            let t = whitted_terms(c, 1.0, k as f32 / 10.0, 0.0, 1.5);
            assert!(
                t.kr.x < last.kr.x && t.ns <= last.ns && t.kd.x > last.kd.x,
                "{k}: {t:?}"
            );
            last = t;
        }
    }
}
