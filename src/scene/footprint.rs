//! What a pixel sees of a surface around a hit: the point, how it moves from one pixel to the
//! next (from the ray's differentials, Igehy 1999), and the texture coordinates' footprint;
//! what filtered texture lookups and the filtered checker read (docs/ARCHITECTURE.md,
//! "Texture filtering").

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
