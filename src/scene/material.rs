//! Surface materials: the course notes' coefficients, the classic checker, and optional Fresnel.

use super::footprint::Footprint;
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
    /// Tilts the shading normal (a tangent-space normal map: glTF's `normalTexture`, MTL's
    /// `norm`).
    pub normal: Option<NormalMap>,
    /// Tilts the shading normal by the slope of a height map (MTL's `bump`/`map_Bump`).
    pub bump: Option<BumpMap>,
}

/// A height map: its value (the texture's channel, by default the first), times `scale`
/// (MTL `-bm`), displaces the surface along its normal, in the units of the texture
/// coordinates (pbrt's `BumpMap`). Only the shading normal moves.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BumpMap {
    /// The image.
    pub texture: TextureRef,
    /// The height of a value of 1.
    pub scale: f32,
}

impl BumpMap {
    /// The bumped normal of a surface of unit normal `n` whose point moves by `dpdu` and `dpdv`
    /// along its texture coordinates, over the footprint `f`: the heights' slopes by finite
    /// differences half the footprint wide (at least a two-thousandth of the image, as pbrt),
    /// and `n' = (∂p/∂u + h_u n) × (∂p/∂v + h_v n)`, turned to `n`'s side.
    pub fn bumped(&self, n: Vec3, dpdu: Vec3, dpdv: Vec3, f: &Footprint, images: &[Image]) -> Vec3 {
        let k = (self.texture.set as usize).min(1);
        let width = |a: f32, b: f32| {
            let w = 0.5 * (a.abs() + b.abs());
            if w > 0.0 && w.is_finite() {
                w
            } else {
                5e-4
            }
        };
        let (du, dv) = (width(f.duvdx[k].x, f.duvdy[k].x), width(f.duvdx[k].y, f.duvdy[k].y));
        let height = |offset: Vec2| {
            let mut at = *f;
            at.uv[k] += offset;
            self.scale * self.texture.sample_value(images, &at, false)
        };
        let h = height(Vec2::ZERO);
        let hu = (height(Vec2::new(du, 0.0)) - h) / du;
        let hv = (height(Vec2::new(0.0, dv)) - h) / dv;
        let m = (dpdu + hu * n).cross(dpdv + hv * n).normalize_or_zero();
        if !m.is_finite() || m == Vec3::ZERO {
            return n;
        }
        if m.dot(n) < 0.0 {
            -m
        } else {
            m
        }
    }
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
    /// The tangent-space normal over the footprint `f`.
    pub fn at(&self, f: &Footprint, images: &[Image]) -> Vec3 {
        let c = |ch| 2.0 * self.texture.sample_channel(images, f, ch) - 1.0;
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

    /// The coefficients over the footprint `f`: the checker's cells, then the image maps
    /// (`images` is the scene's), each by the footprint's filter.
    pub fn at(&self, f: &Footprint, images: &[Image]) -> Coefficients {
        let (mut ka, mut kd) = self.ambient_diffuse(f);
        let (mut ks, mut ns, mut kr) = (self.ks, self.ns, self.kr);
        let m = &self.maps;
        let mut ke = self.ke;
        if let Some(pbr) = &self.metal_rough {
            let t = pbr.at(f, images);
            (ka, kd, ks, ns, kr) = (t.kd, t.kd, t.ks, t.ns, t.kr);
        }
        if m.kd.is_none() && m.ka.is_none() && m.ks.is_none() && m.ns.is_none() && m.ke.is_none() {
            return Coefficients { ka, kd, ks, ns, ke, kr };
        }
        if let Some(t) = &m.ke {
            ke *= t.sample_colour(images, f);
        }
        let kd_map = m.kd.as_ref().map(|t| t.sample_colour(images, f));
        if let Some(c) = kd_map {
            kd *= c;
        }
        if let Some(t) = &m.ka {
            // The ambient map is most often the diffuse one (MTL's `Ka` follows `Kd`): read once.
            ka *= match kd_map {
                Some(c) if m.kd == m.ka => c,
                _ => t.sample_colour(images, f),
            };
        }
        if let Some(t) = &m.ks {
            ks *= t.sample_colour(images, f);
        }
        if let Some(t) = &m.ns {
            ns = (ns * t.sample_value(images, f, false)).max(1.0);
        }
        Coefficients { ka, kd, ks, ns, ke, kr }
    }

    /// Whether shading it reads a pixel's footprint: a checker or an image map to filter, or
    /// mirror and glass rays that carry their differentials on.
    pub fn uses_footprint(&self) -> bool {
        let m = &self.maps;
        let maps = m.ka.is_some()
            || m.kd.is_some()
            || m.ks.is_some()
            || m.ns.is_some()
            || m.ke.is_some()
            || m.normal.is_some()
            || m.bump.is_some();
        let specular = self.kr.max_element() > 0.0 || self.kt.max_element() > 0.0 || self.metal_rough.is_some();
        self.checker.is_some() || maps || specular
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

    /// The ambient and diffuse reflectance over the footprint `f`: the checker's squares
    /// point-sampled, or averaged over the footprint by filters that use one.
    pub fn ambient_diffuse(&self, f: &Footprint) -> (Vec3, Vec3) {
        let Some(c) = &self.checker else {
            return (self.ka, self.kd);
        };
        // A thousandth of a cell of offset keeps points on an axis-aligned plane through a
        // cell boundary (e.g. y = 0 hit at ±1e-7) in one cell.
        let q = f.p / c.size + 1e-3;
        let share = if f.filter.uses_pyramid() {
            checker_share(q, 0.5 * (f.dpdx.abs() + f.dpdy.abs()) / c.size)
        } else {
            let q = q.floor();
            ((q.x as i64 + q.y as i64 + q.z as i64) & 1) as f32
        };
        if share == 0.0 {
            (self.ka, self.kd)
        } else if share == 1.0 {
            (c.ka, c.kd)
        } else {
            (self.ka.lerp(c.ka, share), self.kd.lerp(c.kd, share))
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

/// The share of the box of half-widths `half` around `q` (in cells) that lies in the checker's
/// odd squares (those whose cell coordinates sum to an odd number): the box filter of the
/// checker in closed form. Along each axis the share of odd cells is the integral of the
/// square wave over the box's side; the three axes alternate independently, so the odd share
/// of their sum is `(1 − Π(1 − 2 oᵢ)) / 2`.
fn checker_share(q: Vec3, half: Vec3) -> f32 {
    // The integral of the square wave that is 1 on odd cells, from 0 to x.
    use crate::util::float::floor;
    let odd_integral = |x: f32| floor(0.5 * x) + (x - 2.0 * floor(0.5 * x) - 1.0).max(0.0);
    let odd = |x: f32, h: f32| {
        let x = x - 2.0 * floor(0.5 * x); // the same parity, near zero: exact sums
        if h < 1e-4 {
            (floor(x) as i64 & 1) as f32
        } else {
            ((odd_integral(x + h) - odd_integral(x - h)) / (2.0 * h)).clamp(0.0, 1.0)
        }
    };
    let product = (1.0 - 2.0 * odd(q.x, half.x)) * (1.0 - 2.0 * odd(q.y, half.y)) * (1.0 - 2.0 * odd(q.z, half.z));
    0.5 * (1.0 - product)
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
        let a = m
            .ambient_diffuse(&Footprint::point(Vec3::new(0.5, 1e-7, 0.5), [Vec2::ZERO; 2]))
            .1;
        let b = m
            .ambient_diffuse(&Footprint::point(Vec3::new(0.5, -1e-7, 0.5), [Vec2::ZERO; 2]))
            .1;
        let c = m
            .ambient_diffuse(&Footprint::point(Vec3::new(1.5, 0.0, 0.5), [Vec2::ZERO; 2]))
            .1;
        assert_eq!(a, b);
        assert_ne!(a, c);
    }

    #[test]
    fn the_filtered_checker_is_the_squares_average_over_the_box() {
        // Point-like boxes are the cell's colour.
        assert_eq!(checker_share(Vec3::new(0.5, 0.0, 0.5), Vec3::ZERO), 0.0);
        assert_eq!(checker_share(Vec3::new(1.5, 0.0, 0.5), Vec3::ZERO), 1.0);
        // A box a cell wide across a boundary: half and half; two cells wide anywhere: half.
        assert!((checker_share(Vec3::new(1.0, 0.5, 0.5), Vec3::new(0.5, 0.0, 0.0)) - 0.5).abs() < 1e-6);
        assert!((checker_share(Vec3::new(0.3, 0.5, 7.1), Vec3::new(1.0, 0.0, 1.0)) - 0.5).abs() < 1e-6);
        // Against a brute-force average over the box, far from the origin too.
        for (q, h) in [
            (Vec3::new(0.2, 0.5, 0.7), Vec3::new(0.3, 0.0, 0.9)),
            (Vec3::new(1001.6, -3.5, 20.2), Vec3::new(0.05, 0.0, 2.7)),
        ] {
            let n = 400;
            let mut odd = 0;
            for i in 0..n {
                for j in 0..n {
                    let x = q.x - h.x + (i as f32 + 0.5) / n as f32 * 2.0 * h.x;
                    let z = q.z - h.z + (j as f32 + 0.5) / n as f32 * 2.0 * h.z;
                    odd += (x.floor() as i64 + q.y.floor() as i64 + z.floor() as i64) & 1;
                }
            }
            let expected = odd as f32 / (n * n) as f32;
            assert!((checker_share(q, h) - expected).abs() < 0.01, "{q} {h}");
        }
    }

    #[test]
    fn a_rising_height_map_tilts_the_normal_back_down_its_slope() {
        // Heights rising along u (a 2 x 1 ramp, clamped): the surface faces back towards −u.
        let image = Image::new_linear(std::path::Path::new("ramp.exr"), 2, 1, 1, vec![0.0, 1.0]);
        let mut texture = TextureRef::plain(0);
        texture.wrap = [super::super::texture::Wrap::Clamp; 2];
        let bump = BumpMap { texture, scale: 0.1 };
        let f = Footprint::point(Vec3::ZERO, [Vec2::new(0.5, 0.5); 2]);
        let n = bump.bumped(Vec3::Z, Vec3::X, Vec3::Y, &f, &[image]);
        // h rises by 1 across the middle half texel... its slope there is 2 per unit u.
        let expected = Vec3::new(-0.2, 0.0, 1.0).normalize();
        assert!((n - expected).length() < 1e-3, "{n}");
        // Flat heights leave the normal alone.
        let flat = Image::new_linear(std::path::Path::new("flat.exr"), 2, 1, 1, vec![0.5, 0.5]);
        assert_eq!(bump.bumped(Vec3::Z, Vec3::X, Vec3::Y, &f, &[flat]), Vec3::Z);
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
