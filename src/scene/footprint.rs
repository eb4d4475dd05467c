//! What a pixel sees of a surface around a hit: the point, how it moves from one pixel to the
//! next (from the ray's differentials, Igehy 1999), and the texture coordinates' footprint;
//! what filtered texture lookups and the filtered checker read (docs/ARCHITECTURE.md,
//! "Texture filtering").

use super::{Mesh, Scene, Shape};
use crate::settings::TextureFilter;
use glam::{Vec2, Vec3};

/// A surface point and the part of the surface one pixel covers there.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Footprint {
    /// The point.
    pub p: Vec3,
    /// How far the point moves one pixel across the image.
    pub dpdx: Vec3,
    /// How far it moves one pixel down.
    pub dpdy: Vec3,
    /// Both texture coordinate sets at the point.
    pub uv: [Vec2; 2],
    /// How they change one pixel across.
    pub duvdx: [Vec2; 2],
    /// How they change one pixel down.
    pub duvdy: [Vec2; 2],
    /// How lookups cover the footprint.
    pub filter: TextureFilter,
}

impl Footprint {
    /// A point with no footprint: lookups read the texels there, as bilinear does.
    pub fn point(p: Vec3, uv: [Vec2; 2]) -> Self {
        Footprint {
            p,
            dpdx: Vec3::ZERO,
            dpdy: Vec3::ZERO,
            uv,
            duvdx: [Vec2::ZERO; 2],
            duvdy: [Vec2::ZERO; 2],
            filter: TextureFilter::Bilinear,
        }
    }
}

impl Scene {
    /// Builds the mip pyramid of every image (the environment's too) that the texture filter
    /// reads, in parallel; those built already are kept.
    pub fn prepare_textures(&self) {
        use rayon::prelude::*;
        if self.settings.texture_filter.uses_pyramid() {
            let environment = self.environment.iter().map(|e| &e.image);
            let images: Vec<&super::Image> = self.images.iter().chain(environment).collect();
            images.par_iter().for_each(|i| i.build_pyramid());
        }
    }

    /// How a triangle's point moves along its texture coordinates of set `set`, in world
    /// space: `(∂p/∂u, ∂p/∂v)` (pbrt's `Triangle::InteractionFromIntersection`); `None` off
    /// meshes or where the coordinates are degenerate.
    pub fn uv_frame(&self, geom_id: u32, prim_id: u32, set: usize) -> Option<(Vec3, Vec3)> {
        let (m, to_world): (&Mesh, Option<glam::Affine3A>) = match &self.objects[geom_id as usize].shape {
            Shape::Mesh(m) => (m, None),
            Shape::Instance(i) => (&self.prototype(i).mesh, Some(i.to_world)),
            _ => return None,
        };
        let [p0, p1, p2] = m
            .triangle(prim_id)
            .map(|p| to_world.map_or(p, |w| w.transform_point3(p)));
        let uv = |u, v| m.uv_set_at(set, prim_id, u, v);
        let (uv0, uv1, uv2) = (uv(0.0, 0.0), uv(1.0, 0.0), uv(0.0, 1.0));
        let (duv02, duv12) = (uv0 - uv2, uv1 - uv2);
        let (dp02, dp12) = (p0 - p2, p1 - p2);
        let det = duv02.x * duv12.y - duv02.y * duv12.x;
        if det.abs() < 1e-12 {
            return None;
        }
        let dpdu = (duv12.y * dp02 - duv02.y * dp12) / det;
        let dpdv = (duv02.x * dp12 - duv12.x * dp02) / det;
        (dpdu.is_finite() && dpdv.is_finite()).then_some((dpdu, dpdv))
    }

    /// How far apart the camera's neighbouring samples are, in radians: a pixel's angle over
    /// √spp.
    pub fn sample_spread(&self) -> f32 {
        let s = &self.settings;
        2.0 * (self.camera().fov.to_radians() * 0.5).tan() / s.height.max(1) as f32 / (s.samples.max(1) as f32).sqrt()
    }

    /// The footprint an alpha test reads at texture coordinates `uv` (set `set`) of a
    /// triangle hit at distance `t`: a cone of the camera's sample spread, met face on (the
    /// backends know no more of the ray), so a grazing view is filtered less than shading is.
    pub(super) fn mask_footprint(&self, geom_id: u32, prim_id: u32, set: usize, uv: Vec2, t: f32) -> Footprint {
        let mut f = Footprint::point(Vec3::ZERO, [uv; 2]);
        let width = t * self.sample_spread();
        if let Some((dpdu, dpdv)) = self.uv_frame(geom_id, prim_id, set) {
            let (du, dv) = (width / dpdu.length(), width / dpdv.length());
            if du.is_finite() && dv.is_finite() {
                f.duvdx = [Vec2::new(du, 0.0); 2];
                f.duvdy = [Vec2::new(0.0, dv); 2];
                f.filter = TextureFilter::Trilinear;
            }
        }
        f
    }
}
