//! A latitude–longitude sky to light tests and examples with an environment map without
//! committing one: a blue gradient that pales to the horizon, a small bright sun, and a grey
//! ground with a grid, written as OpenEXR or Radiance HDR (linear).

use crate::error::{Error, Result};
use glam::Vec3;
use std::f32::consts::PI;
use std::path::Path;

/// Where the sun stands: degrees above the horizon, and degrees of turn from the front (−Z)
/// towards +X.
const SUN_ELEVATION: f32 = 35.0;
const SUN_AZIMUTH: f32 = 40.0;
/// The sun's angular radius, in degrees (the real one is 0.27).
const SUN_RADIUS: f32 = 2.5;

/// The sky's linear radiance in direction `d` (unit, +Y up).
pub fn sky_radiance(d: Vec3) -> Vec3 {
    let (el, az) = (SUN_ELEVATION.to_radians(), SUN_AZIMUTH.to_radians());
    let sun = Vec3::new(el.cos() * az.sin(), el.sin(), -el.cos() * az.cos());
    if d.y < 0.0 {
        // The ground: grey, with grid lines every 15 degrees of azimuth and at two depths.
        let phi = d.x.atan2(-d.z).to_degrees();
        let line =
            (phi / 15.0 - (phi / 15.0).round()).abs() < 0.04 || (d.y + 0.2).abs() < 0.01 || (d.y + 0.6).abs() < 0.01;
        return if line {
            Vec3::splat(0.08)
        } else {
            Vec3::new(0.32, 0.3, 0.27)
        };
    }
    let zenith = Vec3::new(0.12, 0.28, 0.75);
    let horizon = Vec3::new(0.75, 0.85, 1.0);
    let sky = horizon.lerp(zenith, d.y.powf(0.6));
    if d.dot(sun) >= SUN_RADIUS.to_radians().cos() {
        sky + Vec3::new(40.0, 36.0, 30.0)
    } else {
        sky + Vec3::new(1.0, 0.8, 0.5) * d.dot(sun).max(0.0).powi(64) * 0.6
    }
}

/// The sky as `width × width/2` linear RGB texels, rows top to bottom.
pub fn sky_texels(width: u32) -> Vec<f32> {
    let height = width / 2;
    let mut t = Vec::with_capacity(3 * (width * height) as usize);
    for y in 0..height {
        let theta = (y as f32 + 0.5) / height as f32 * PI;
        for x in 0..width {
            let phi = ((x as f32 + 0.5) / width as f32 - 0.5) * 2.0 * PI;
            let d = Vec3::new(theta.sin() * phi.sin(), theta.cos(), -theta.sin() * phi.cos());
            t.extend(sky_radiance(d).to_array());
        }
    }
    t
}

/// Writes the sky, `width` texels around, to `path` (.exr or .hdr).
pub fn write_sky(path: &Path, width: u32) -> Result<()> {
    let texels = sky_texels(width);
    let image = image::Rgb32FImage::from_raw(width, width / 2, texels)
        .ok_or_else(|| Error::Render("the sky's texels do not fill the image".into()))?;
    let format = match crate::scene::lowercase_extension(path).as_deref() {
        Some("hdr") => image::ImageFormat::Hdr,
        _ => image::ImageFormat::OpenExr,
    };
    crate::util::atomic_file::atomic_write(path, |tmp| {
        image::DynamicImage::ImageRgb32F(image)
            .save_with_format(tmp, format)
            .map_err(|e| e.to_string())
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_sun_is_bright_the_ground_grey_and_the_sky_blue() {
        let (el, az) = (SUN_ELEVATION.to_radians(), SUN_AZIMUTH.to_radians());
        let sun = Vec3::new(el.cos() * az.sin(), el.sin(), -el.cos() * az.cos());
        assert!(sky_radiance(sun).x > 10.0);
        assert!(sky_radiance(Vec3::Y).z > sky_radiance(Vec3::Y).x);
        let ground = sky_radiance(Vec3::new(0.03, -0.4, -1.0).normalize());
        assert!((ground - Vec3::new(0.32, 0.3, 0.27)).length() < 1e-6);
        assert_eq!(sky_texels(16).len(), 16 * 8 * 3);
    }
}
