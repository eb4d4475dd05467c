//! An environment map: a latitude–longitude image of what lies around the scene, seen by the
//! rays that leave it (primary, reflected and refracted) and filtered over their differentials.
//! In the Whitted model it lights nothing, unless `ambient` takes its mean colour as the
//! ambient term (docs/textures.md, "Environment maps").

use super::texture::{Image, Lookup, Wrap};
use crate::geometry::Differential;
use crate::settings::TextureFilter;
use glam::{Vec2, Vec3};
use std::f32::consts::PI;
use std::path::Path;

/// A latitude–longitude environment: the image's top row is straight up, its centre column
/// the direction the default camera looks (−Z with +Y up), `u` turning towards +X.
#[derive(Clone, Debug, PartialEq)]
pub struct Environment {
    /// The image (linear: OpenEXR or Radiance HDR; 8-bit images are decoded from sRGB).
    pub image: Image,
    /// Multiplies every texel.
    pub intensity: Vec3,
    /// Degrees the environment is turned about its up axis (counter-clockwise seen from above).
    pub rotate: f32,
    /// Which way is up.
    pub up: Vec3,
    /// Whether its mean colour is the scene's ambient light.
    pub ambient: bool,
    /// The frame `(right, up, back)` the angles are measured in.
    frame: [Vec3; 3],
    /// The mean radiance over the sphere of directions (texels weighted by their solid angle).
    mean: Vec3,
}

impl Environment {
    /// The environment of `image`; `Err` says which value is wrong.
    pub fn new(image: Image, intensity: Vec3, rotate: f32, up: Vec3, ambient: bool) -> Result<Self, String> {
        if !intensity.is_finite() || intensity.min_element() < 0.0 {
            return Err(format!(
                "environment intensity must be finite and non-negative, got {intensity}"
            ));
        }
        if !rotate.is_finite() {
            return Err(format!(
                "environment rotate must be a finite number of degrees, got {rotate}"
            ));
        }
        let up = up.normalize_or_zero();
        if !up.is_finite() || up == Vec3::ZERO {
            return Err("environment up must be a non-zero direction".into());
        }
        // −Z is forward unless up lies along it; then −Y.
        let forward = if up.cross(Vec3::NEG_Z).length() > 1e-3 {
            Vec3::NEG_Z
        } else {
            Vec3::NEG_Y
        };
        let back = -(forward - up * up.dot(forward)).normalize();
        let right = up.cross(back);
        let mut env = Environment {
            image,
            intensity,
            rotate,
            up,
            ambient,
            frame: [right, up, back],
            mean: Vec3::ZERO,
        };
        env.mean = env.solid_angle_mean();
        Ok(env)
    }

    /// Loads `path` as an environment with the default options (intensity 1, not turned, +Y
    /// up, no ambient). `Err` names the file and says why.
    pub fn load(path: &Path) -> Result<Self, String> {
        let image = Image::load(path).map_err(|e| format!("environment map {}: {e}", path.display()))?;
        Self::new(image, Vec3::ONE, 0.0, Vec3::Y, false)
    }

    /// The image's `st = (u, 1 − v)` that direction `dir` reads.
    #[inline]
    fn st(&self, dir: Vec3) -> Vec2 {
        let [right, up, back] = self.frame;
        let d = dir.normalize_or_zero();
        // Turning the environment by `rotate` brings what lay that far clockwise to the front.
        let phi = d.dot(right).atan2(-d.dot(back)) + self.rotate.to_radians();
        let theta = d.dot(up).clamp(-1.0, 1.0).acos();
        Vec2::new(0.5 + phi / (2.0 * PI), theta / PI)
    }

    /// What a ray leaving the scene along `dir` sees, over the footprint of its differential
    /// `d` (if any) by `filter`.
    pub fn radiance(&self, dir: Vec3, d: Option<&Differential>, filter: TextureFilter) -> Vec3 {
        let st = self.st(dir);
        // The footprint: where the neighbouring rays read, the shorter way round in u.
        let delta = |other: Vec3| {
            let mut v = self.st(other) - st;
            v.x -= v.x.round();
            if v.is_finite() {
                v
            } else {
                Vec2::ZERO
            }
        };
        let (dx, dy) = d.map_or((Vec2::ZERO, Vec2::ZERO), |d| (delta(d.rx.dir), delta(d.ry.dir)));
        let q = Lookup {
            st,
            dx,
            dy,
            wrap: [Wrap::Repeat, Wrap::Clamp],
        };
        self.intensity * self.image.sample_colour(&q, filter, false)
    }

    /// Its mean radiance over all directions (times the intensity): the ambient light it
    /// gives when `ambient` is set.
    pub fn mean(&self) -> Vec3 {
        self.intensity * self.mean
    }

    /// The mean of the texels weighted by the solid angle of their row (`sin θ`).
    fn solid_angle_mean(&self) -> Vec3 {
        let (w, h) = (self.image.width(), self.image.height());
        let (mut sum, mut weights) = (Vec3::ZERO, 0.0f64);
        for y in 0..h {
            let theta = (y as f32 + 0.5) / h as f32 * PI;
            let weight = theta.sin();
            let mut row = Vec3::ZERO;
            for x in 0..w {
                row += self.image.colour_at(
                    Vec2::new((x as f32 + 0.5) / w as f32, 1.0 - (y as f32 + 0.5) / h as f32),
                    [Wrap::Repeat, Wrap::Clamp],
                    true,
                );
            }
            sum += row * weight;
            weights += (weight * w as f32) as f64;
        }
        if weights > 0.0 {
            sum / weights as f32
        } else {
            Vec3::ZERO
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A 4 x 2 environment: top row red, green, blue, white; bottom row black.
    fn env(up: Vec3, rotate: f32) -> Environment {
        let mut t = vec![0.0f32; 4 * 2 * 3];
        for (k, c) in [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0], [1.0, 1.0, 1.0]]
            .iter()
            .enumerate()
        {
            t[3 * k..3 * k + 3].copy_from_slice(c);
        }
        let image = Image::new_linear(Path::new("env.exr"), 4, 2, 3, t);
        Environment::new(image, Vec3::ONE, rotate, up, false).unwrap()
    }

    #[test]
    fn directions_map_to_the_latitude_longitude_image() {
        let e = env(Vec3::Y, 0.0);
        let near = |d: Vec3| e.radiance(d, None, TextureFilter::Nearest);
        // Forward (−Z) is the centre column, between green (u 0.25..0.5) and blue (0.5..0.75);
        // turning towards +X goes right (blue), towards −X left (green); behind is the seam.
        assert_eq!(near(Vec3::new(0.2, 0.3, -1.0)), Vec3::Z);
        assert_eq!(near(Vec3::new(-0.2, 0.3, -1.0)), Vec3::Y);
        assert_eq!(near(Vec3::new(1.0, 0.3, 0.2)), Vec3::ONE);
        assert_eq!(near(Vec3::new(-1.0, 0.3, 0.2)), Vec3::X);
        // Below the horizon: the bottom row.
        assert_eq!(near(Vec3::new(0.2, -0.3, -1.0)), Vec3::ZERO);
        // Turned 90 degrees counter-clockwise seen from above: what was at +X is forward.
        let turned = env(Vec3::Y, 90.0);
        assert_eq!(
            turned.radiance(Vec3::new(0.2, 0.3, -1.0), None, TextureFilter::Nearest),
            Vec3::ONE
        );
        // With +Z up, the top row is towards +Z.
        let z_up = env(Vec3::Z, 0.0);
        assert_eq!(
            z_up.radiance(Vec3::new(0.2, 1.0, -0.3), None, TextureFilter::Nearest),
            Vec3::ZERO
        );
        assert_ne!(
            z_up.radiance(Vec3::new(0.2, 0.3, 1.0), None, TextureFilter::Nearest),
            Vec3::ZERO
        );
    }

    #[test]
    fn the_mean_weights_rows_by_solid_angle() {
        // Equal rows of 2 x 2: the mean is the rows' average whatever the weights.
        let e = env(Vec3::Y, 0.0);
        assert!(
            (e.mean() - Vec3::splat(0.25)).abs().max_element() < 1e-6,
            "{}",
            e.mean()
        );
        assert!(Environment::new(e.image.clone(), Vec3::splat(-1.0), 0.0, Vec3::Y, false).is_err());
        assert!(Environment::new(e.image.clone(), Vec3::ONE, 0.0, Vec3::ZERO, false).is_err());
    }
}
