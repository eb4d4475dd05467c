//! Ray differentials (Igehy, "Tracing Ray Differentials", SIGGRAPH 1999; pbrt-v4 §10.1): the
//! rays through the next pixel across and the next pixel down, carried beside a ray so that
//! where it lands can say how much of the surface one pixel covers.

use super::Ray;

/// The two neighbouring rays of a ray: through the next pixel across (`rx`) and down (`ry`).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Differential {
    /// The ray one pixel across.
    pub rx: Ray,
    /// The ray one pixel down.
    pub ry: Ray,
}

impl Differential {
    /// The differential of rays `s` times as far from `base` as these (pbrt's
    /// `ScaleDifferentials`): `1/√spp` when a pixel takes `spp` samples, each of which then
    /// stands for that share of it.
    pub fn scaled(&self, base: &Ray, s: f32) -> Differential {
        let scale = |r: &Ray| {
            Ray::new(
                base.origin + (r.origin - base.origin) * s,
                base.dir + (r.dir - base.dir) * s,
            )
        };
        Differential {
            rx: scale(&self.rx),
            ry: scale(&self.ry),
        }
    }

    /// Whether every number is finite.
    pub fn is_finite(&self) -> bool {
        [self.rx, self.ry]
            .iter()
            .all(|r| r.origin.is_finite() && r.dir.is_finite())
    }
}
