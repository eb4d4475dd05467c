//! The pinhole camera (docs/ARCHITECTURE.md, "Camera, film and sampling contracts").

use crate::geometry::{Differential, Ray};
use glam::Vec3;

/// A pinhole at `position` looking at `look_at`; `fov` is the vertical field of view in degrees.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Camera {
    /// The eye (the pinhole).
    pub position: Vec3,
    /// The point the view centres on.
    pub look_at: Vec3,
    /// Which way is up (+Y by default); must not be parallel to the view.
    pub up: Vec3,
    /// Vertical field of view, in degrees.
    pub fov: f32,
}

/// A camera prepared for an image size: an orthonormal basis scaled to the image plane.
#[derive(Clone, Copy, Debug)]
pub struct CameraRays {
    origin: Vec3,
    forward: Vec3,
    right: Vec3,
    up: Vec3,
    width: f32,
    height: f32,
}

impl Camera {
    /// Checks that the camera is usable: finite, not looking at itself, `up` not along the view.
    pub fn validate(&self) -> Result<(), String> {
        let fwd = self.look_at - self.position;
        if !(self.position.is_finite() && self.look_at.is_finite() && self.up.is_finite()) {
            return Err("camera position, look_at and up must be finite".into());
        }
        if fwd.length_squared() == 0.0 {
            return Err("camera look_at equals its position".into());
        }
        if self.up.length_squared() == 0.0 || fwd.normalize().cross(self.up.normalize()).length() < 1e-6 {
            return Err("camera up is parallel to its view direction".into());
        }
        if !(self.fov > 0.0 && self.fov < 180.0) {
            return Err(format!("camera fov must be in (0, 180) degrees, got {}", self.fov));
        }
        Ok(())
    }

    /// The camera's rays for a `width × height` image.
    pub fn rays(&self, width: u32, height: u32) -> CameraRays {
        let forward = (self.look_at - self.position).normalize();
        let right = forward.cross(self.up).normalize();
        let up = right.cross(forward);
        let half_h = (self.fov.to_radians() * 0.5).tan();
        let half_w = half_h * width as f32 / height as f32;
        CameraRays {
            origin: self.position,
            forward,
            right: right * half_w,
            up: up * half_h,
            width: width as f32,
            height: height as f32,
        }
    }
}

impl CameraRays {
    /// The primary ray through image point `(px, py)` in pixels; row 0 is the top, so the
    /// centre of pixel `(x, y)` is `(x + 0.5, y + 0.5)`. The direction is unit length.
    pub fn ray(&self, px: f32, py: f32) -> Ray {
        let sx = 2.0 * px / self.width - 1.0;
        let sy = 1.0 - 2.0 * py / self.height;
        let dir = (self.forward + sx * self.right + sy * self.up).normalize();
        Ray::new(self.origin, dir)
    }

    /// The primary ray through `(px, py)` and its differential: the rays through the points
    /// one pixel across and one down, scaled by `scale` (`1/√spp` for `spp` samples a pixel).
    pub fn ray_with_differential(&self, px: f32, py: f32, scale: f32) -> (Ray, Differential) {
        let sx = 2.0 * px / self.width - 1.0;
        let sy = 1.0 - 2.0 * py / self.height;
        let u = self.forward + sx * self.right + sy * self.up;
        // One pixel across moves the image point by 2/width of `right`, one down by 2/height
        // of `up`; the neighbours share the origin, so scaling is along their directions.
        let (across, down) = (u + (2.0 / self.width) * self.right, u - (2.0 / self.height) * self.up);
        let dir = u.normalize();
        let ray = Ray::new(self.origin, dir);
        let neighbour = |v: Vec3| Ray::new(self.origin, dir + (v.normalize() - dir) * scale);
        (
            ray,
            Differential {
                rx: neighbour(across),
                ry: neighbour(down),
            },
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn cam() -> Camera {
        Camera {
            position: Vec3::new(0.0, 0.0, 5.0),
            look_at: Vec3::ZERO,
            up: Vec3::Y,
            fov: 90.0,
        }
    }

    #[test]
    fn centre_pixel_looks_forward() {
        let r = cam().rays(101, 101).ray(50.5, 50.5);
        assert!((r.dir - -Vec3::Z).length() < 1e-6);
    }

    #[test]
    fn row_zero_is_the_top_and_fov_is_vertical() {
        let rays = cam().rays(200, 100);
        let top = rays.ray(100.0, 0.0);
        assert!((top.dir.y / -top.dir.z - 1.0).abs() < 1e-5); // tan(45°)
        let right = rays.ray(200.0, 50.0);
        assert!((right.dir.x / -right.dir.z - 2.0).abs() < 1e-5); // aspect 2
    }

    #[test]
    fn differentials_are_the_rays_through_the_neighbouring_pixels() {
        let rays = cam().rays(200, 100);
        let (r, d) = rays.ray_with_differential(40.3, 70.6, 1.0);
        assert_eq!(r, rays.ray(40.3, 70.6));
        assert!((d.rx.dir - rays.ray(41.3, 70.6).dir).length() < 1e-6);
        assert!((d.ry.dir - rays.ray(40.3, 71.6).dir).length() < 1e-6);
        let (_, half) = rays.ray_with_differential(40.3, 70.6, 0.5);
        assert!((half.rx.dir - r.dir - (d.rx.dir - r.dir) * 0.5).length() < 1e-7);
    }

    #[test]
    fn up_parallel_to_view_is_refused() {
        let mut c = cam();
        c.up = Vec3::Z;
        assert!(c.validate().is_err());
        c.up = Vec3::Y;
        assert!(c.validate().is_ok());
    }
}
