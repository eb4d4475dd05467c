//! glTF materials in the Whitted/Hall model (the table in `scene/pbr.rs`; docs/gltf.md,
//! "Materials") and their textures: samplers' wrap modes, `KHR_texture_transform`, images from
//! files, buffer views or data URIs, each decoded once and shared.

use super::file::{decode_data_uri, describe, Source};
use crate::scene::pbr::{whitted_terms, MetalRough};
use crate::scene::{AlphaMap, Image, Material, NormalMap, TextureRef, Wrap};
use glam::{Affine2, Mat2, Vec2, Vec3};
use gltf::material::AlphaMode;
use gltf::texture::WrappingMode;
use std::collections::HashMap;
use std::path::PathBuf;

/// Under `BLEND`, an alpha at or above this is opaque; below it, the uncovered share `1 − α`
/// becomes straight-through transmission (and a partial shadow).
const OPAQUE_ENOUGH: f32 = 0.999;

/// Turns glTF materials into scene materials, decoding each image the first time a material
/// uses it.
pub struct Materials<'a> {
    source: &'a Source,
    /// The scene's images, to which decoded ones are added.
    pub images: &'a mut Vec<Image>,
    /// Notices for the scene.
    pub warnings: &'a mut Vec<String>,
    /// Files read for images.
    pub files: Vec<PathBuf>,
    decoded: HashMap<usize, u32>,
}

/// One material converted.
pub struct Converted {
    /// The material.
    pub material: Material,
    /// `MASK` with nothing left of the surface, or `BLEND` at alpha 0: draw nothing.
    pub invisible: bool,
}

impl<'a> Materials<'a> {
    /// A converter adding images to `images` and notices to `warnings`.
    pub fn new(source: &'a Source, images: &'a mut Vec<Image>, warnings: &'a mut Vec<String>) -> Self {
        Materials {
            source,
            images,
            warnings,
            files: Vec::new(),
            decoded: HashMap::new(),
        }
    }

    /// glTF material `m` (the default material when `m.index()` is `None`).
    pub fn convert(&mut self, m: &gltf::Material) -> Result<Converted, String> {
        let what = match m.index() {
            Some(i) => describe("material", i, m.name()),
            None => "the default material".into(),
        };
        let pbr = m.pbr_metallic_roughness();
        let [r, g, b, alpha] = pbr.base_color_factor();
        let base = Vec3::new(r, g, b);
        let texture = |info: Option<gltf::texture::Info>, this: &mut Self| -> Result<Option<TextureRef>, String> {
            let Some(info) = info else { return Ok(None) };
            let (t, set) = this.texture(&info).map_err(|e| format!("{what}: {e}"))?;
            Ok(Some(this.with_set(t, set, &what)))
        };
        let base_map = texture(pbr.base_color_texture(), self)?;
        let metal_rough_map = texture(pbr.metallic_roughness_texture(), self)?;
        let emissive_map = texture(m.emissive_texture(), self)?;
        let transmission = m.transmission().map_or(0.0, |t| t.transmission_factor());
        let (metallic, roughness) = (pbr.metallic_factor(), pbr.roughness_factor());
        let ior = m.ior().filter(|i| i.is_finite() && *i >= 1.0).unwrap_or(1.5);
        let terms = whitted_terms(base, metallic, roughness, transmission, ior);
        let mut mat = Material {
            name: m.name().map_or_else(|| what.clone(), str::to_string),
            ka: terms.kd,
            kd: terms.kd,
            ks: terms.ks,
            ns: terms.ns,
            kr: terms.kr,
            nt: terms.ns,
            ke: Vec3::from(m.emissive_factor()) * m.emissive_strength().unwrap_or(1.0),
            from_library: true,
            ..Material::default_grey()
        };
        mat.maps.ke = emissive_map;
        if let Some(n) = m.normal_texture() {
            let (t, set) = self
                .texture_of(&n.texture(), n.tex_coord(), None)
                .map_err(|e| format!("{what}: {e}"))?;
            mat.maps.normal = Some(NormalMap {
                texture: self.with_set(t, set, &what),
                scale: n.scale(),
            });
        }
        if base_map.is_some() || metal_rough_map.is_some() {
            mat.metal_rough = Some(MetalRough {
                base,
                metallic,
                roughness,
                transmission,
                ior,
                coverage: 1.0,
                base_map,
                metal_rough_map,
            });
        }
        if transmission > 0.0 {
            // The transmitted share, tinted by the base colour's factor (not its texture), and
            // split with the mirror by the Fresnel equations at the material's index.
            mat.kt = base * transmission * (1.0 - metallic.clamp(0.0, 1.0));
            mat.ior = ior;
            mat.fresnel = true;
        }
        if m.unlit() {
            mat.unlit = true;
            mat.kd = base;
        }
        let invisible = self.alpha(m, &mut mat, alpha, base_map);
        Ok(Converted {
            material: mat,
            invisible,
        })
    }

    /// `t` reading coordinate set `set`: 0 or 1 (whitted's meshes carry two), else 0 with a
    /// notice.
    fn with_set(&mut self, t: TextureRef, set: u32, what: &str) -> TextureRef {
        if set > 1 {
            self.warnings.push(format!(
                "{}: {what} reads TEXCOORD_{set}; whitted reads the first two sets, and uses TEXCOORD_0 for it",
                self.source.path.display()
            ));
        }
        TextureRef {
            set: if set == 1 { 1 } else { 0 },
            ..t
        }
    }

    /// `alphaMode`: `MASK` is a cut-out at `alphaCutoff` of the base colour's alpha; `BLEND`
    /// is coverage: the constant alpha lets `1 − α` of the light straight through (no
    /// refraction) and a texture's alpha cuts out at one half. Whether nothing is left.
    fn alpha(&mut self, m: &gltf::Material, mat: &mut Material, alpha: f32, base_map: Option<TextureRef>) -> bool {
        let mode = m.alpha_mode();
        let cutoff = match mode {
            AlphaMode::Opaque => return false,
            AlphaMode::Mask => m.alpha_cutoff().unwrap_or(0.5),
            AlphaMode::Blend => crate::scene::ALPHA_CUTOFF,
        };
        if let Some(t) = base_map.filter(|t| self.images[t.image as usize].has_alpha()) {
            mat.maps.alpha = Some(AlphaMap {
                texture: t,
                scale: if mode == AlphaMode::Mask { alpha } else { 1.0 },
                cutoff,
            });
        }
        match mode {
            AlphaMode::Mask => base_map.is_none() && alpha < cutoff,
            _ => {
                if alpha < OPAQUE_ENOUGH && !mat.unlit {
                    let clear = 1.0 - alpha.clamp(0.0, 1.0);
                    mat.kt += Vec3::splat(clear);
                    (mat.ka, mat.kd, mat.ks, mat.kr) = (mat.ka * alpha, mat.kd * alpha, mat.ks * alpha, mat.kr * alpha);
                    if let Some(pbr) = &mut mat.metal_rough {
                        pbr.coverage = alpha;
                    }
                    if !mat.fresnel {
                        // Straight through: no bending, and no transmitted highlight to speak of.
                        mat.ior = 1.0;
                        mat.nt = 1.0e4;
                    }
                }
                alpha <= 0.0
            }
        }
    }

    /// A texture reference (image, wrap modes, transform) and the coordinate set it reads.
    fn texture(&mut self, info: &gltf::texture::Info) -> Result<(TextureRef, u32), String> {
        self.texture_of(&info.texture(), info.tex_coord(), info.texture_transform())
    }

    /// [`Materials::texture`] from its parts (a normal texture's info has no transform here).
    fn texture_of(
        &mut self,
        texture: &gltf::Texture,
        tex_coord: u32,
        transform: Option<gltf::texture::TextureTransform>,
    ) -> Result<(TextureRef, u32), String> {
        let image = self.image(&texture.source())?;
        let sampler = texture.sampler();
        let wrap = |w: WrappingMode| match w {
            WrappingMode::ClampToEdge => Wrap::Clamp,
            WrappingMode::MirroredRepeat => Wrap::Mirror,
            WrappingMode::Repeat => Wrap::Repeat,
        };
        let mut set = tex_coord;
        let mut lookup = Affine2::IDENTITY;
        if let Some(t) = transform {
            lookup = uv_transform(t.offset().into(), t.rotation(), t.scale().into());
            set = t.tex_coord().unwrap_or(set);
        }
        Ok((
            TextureRef {
                wrap: [wrap(sampler.wrap_s()), wrap(sampler.wrap_t())],
                nearest: sampler.mag_filter() == Some(gltf::texture::MagFilter::Nearest),
                transform: lookup,
                ..TextureRef::plain(image)
            },
            set,
        ))
    }

    /// The scene image of glTF image `image`, decoded the first time it is asked for.
    fn image(&mut self, image: &gltf::image::Image) -> Result<u32, String> {
        if let Some(&i) = self.decoded.get(&image.index()) {
            return Ok(i);
        }
        let what = describe("image", image.index(), image.name());
        let decoded = match image.source() {
            gltf::image::Source::View { view, .. } => {
                let bytes = self
                    .source
                    .range(view.buffer().index(), view.offset(), view.length())
                    .map_err(|e| format!("{what}: its buffer view {}: {e}", view.index()))?;
                Image::decode(&self.source.path, &bytes)
            }
            gltf::image::Source::Uri { uri, .. } => match decode_data_uri(uri) {
                Some(bytes) => Image::decode(&self.source.path, &bytes.map_err(|e| format!("{what}: {e}"))?),
                None => {
                    let file = self.source.resolve(uri).map_err(|e| format!("{what}: {e}"))?;
                    let img = Image::load(&file).map_err(|e| format!("{what}: {} {e}", file.display()));
                    self.files.push(file);
                    img.map_err(|e| e.to_string())
                }
            },
        }
        .map_err(|e| if e.starts_with(&what) { e } else { format!("{what} {e}") })?;
        let index = self.images.len() as u32;
        self.images.push(decoded);
        self.decoded.insert(image.index(), index);
        Ok(index)
    }
}

/// `KHR_texture_transform` (`T · R · S` on glTF texture coordinates, whose `v` runs down the
/// image) as a map of whitted's coordinates (whose `v` runs up): flip, transform, flip back.
pub fn uv_transform(offset: Vec2, rotation: f32, scale: Vec2) -> Affine2 {
    let flip = Affine2::from_mat2_translation(Mat2::from_diagonal(Vec2::new(1.0, -1.0)), Vec2::new(0.0, 1.0));
    let (s, c) = rotation.sin_cos();
    // The extension's rotation, by its reference implementation and the TextureTransformTest
    // sample: u' = c·u + s·v, v' = −s·u + c·v.
    let rotate = Mat2::from_cols(Vec2::new(c, -s), Vec2::new(s, c));
    let gltf = Affine2::from_mat2_translation(rotate * Mat2::from_diagonal(scale), offset);
    flip * gltf * flip
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn texture_transform_matches_the_extensions_glsl_in_gltf_coordinates() {
        let (offset, rotation, scale) = (Vec2::new(0.25, 0.5), 0.3f32, Vec2::new(2.0, 3.0));
        let t = uv_transform(offset, rotation, scale);
        let gltf_uv = Vec2::new(0.2, 0.7);
        // uv' = T R S uv with R's columns (cos, −sin) and (sin, cos).
        let (s, c) = rotation.sin_cos();
        let su = gltf_uv * scale;
        let expected = Vec2::new(c * su.x + s * su.y, -s * su.x + c * su.y) + offset;
        let whitted_uv = Vec2::new(gltf_uv.x, 1.0 - gltf_uv.y);
        let got = t.transform_point2(whitted_uv);
        assert!(
            (got - Vec2::new(expected.x, 1.0 - expected.y)).abs().max_element() < 1e-6,
            "{got}"
        );
    }
}
