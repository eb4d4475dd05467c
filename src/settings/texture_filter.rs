//! How image textures and the procedural checker are filtered over a pixel's footprint
//! (docs/ARCHITECTURE.md, "Texture filtering").

use serde::{Deserialize, Serialize};

/// How a texture lookup covers the part of the surface a pixel sees.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum TextureFilter {
    /// An elliptically weighted average over the pixel's anisotropic footprint, on the two
    /// nearest levels of the image's mip pyramid (Heckbert 1989, as pbrt-v4's `MIPMap`);
    /// the checker integrated over the footprint's box.
    #[default]
    Ewa,
    /// The bilinear lookups of the two levels whose texels match the footprint's width,
    /// blended (Williams 1983); the checker integrated as for `ewa`.
    Trilinear,
    /// The four nearest texels of the full-size image, whatever the footprint; the checker
    /// point-sampled. Aliases at a distance.
    Bilinear,
    /// The nearest texel of the full-size image; the checker point-sampled.
    Nearest,
}

impl TextureFilter {
    /// Every filter, the best first.
    pub const ALL: [TextureFilter; 4] = [
        TextureFilter::Ewa,
        TextureFilter::Trilinear,
        TextureFilter::Bilinear,
        TextureFilter::Nearest,
    ];

    /// The name the command line and scene files use.
    pub fn name(self) -> &'static str {
        match self {
            TextureFilter::Ewa => "ewa",
            TextureFilter::Trilinear => "trilinear",
            TextureFilter::Bilinear => "bilinear",
            TextureFilter::Nearest => "nearest",
        }
    }

    /// Whether it reads the mip pyramid (and so needs one built).
    pub fn uses_pyramid(self) -> bool {
        matches!(self, TextureFilter::Ewa | TextureFilter::Trilinear)
    }
}
