//! Camera animation: keyframes interpolated linearly (position, look-at, up, field of view) and
//! held outside their range, or a turntable orbiting the camera around the scene's centre.

use super::Camera;
use glam::{Quat, Vec3};

/// A camera at a frame.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CameraKey {
    /// The frame number.
    pub frame: u32,
    /// The camera there.
    pub camera: Camera,
}

/// How the camera moves over the frames.
#[derive(Clone, Debug, PartialEq)]
pub enum Animation {
    /// Keyframes sorted by frame, at least one, no frame twice.
    Keys(Vec<CameraKey>),
    /// `frames` frames of one full orbit of `camera` about the line through `center` along `axis`.
    Turntable {
        /// Frames of the orbit (frame `frames` would equal frame 0).
        frames: u32,
        /// The orbit's axis (unit length).
        axis: Vec3,
        /// The point the axis goes through.
        center: Vec3,
        /// The camera at frame 0.
        camera: Camera,
    },
}

impl Animation {
    /// The camera at `frame`.
    pub fn camera_at(&self, frame: u32) -> Camera {
        match self {
            Animation::Keys(keys) => {
                let after = keys.partition_point(|k| k.frame <= frame);
                if after == 0 {
                    return keys[0].camera;
                }
                if after == keys.len() {
                    return keys[keys.len() - 1].camera;
                }
                let (a, b) = (&keys[after - 1], &keys[after]);
                let t = (frame - a.frame) as f32 / (b.frame - a.frame) as f32;
                let (ca, cb) = (a.camera, b.camera);
                Camera {
                    position: ca.position.lerp(cb.position, t),
                    look_at: ca.look_at.lerp(cb.look_at, t),
                    up: ca.up.lerp(cb.up, t),
                    fov: ca.fov + (cb.fov - ca.fov) * t,
                }
            }
            Animation::Turntable {
                frames,
                axis,
                center,
                camera,
            } => {
                let angle = std::f32::consts::TAU * (frame % frames) as f32 / *frames as f32;
                let q = Quat::from_axis_angle(*axis, angle);
                Camera {
                    position: *center + q * (camera.position - *center),
                    look_at: *center + q * (camera.look_at - *center),
                    up: q * camera.up,
                    fov: camera.fov,
                }
            }
        }
    }

    /// The first and last frames the animation defines.
    pub fn frames(&self) -> (u32, u32) {
        match self {
            Animation::Keys(keys) => (keys[0].frame, keys[keys.len() - 1].frame),
            Animation::Turntable { frames, .. } => (0, frames - 1),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn cam(x: f32, fov: f32) -> Camera {
        Camera {
            position: Vec3::new(x, 0.0, 5.0),
            look_at: Vec3::new(x, 0.0, 0.0),
            up: Vec3::Y,
            fov,
        }
    }

    #[test]
    fn keyframes_interpolate_linearly_and_hold_outside() {
        let a = Animation::Keys(vec![
            CameraKey {
                frame: 10,
                camera: cam(0.0, 40.0),
            },
            CameraKey {
                frame: 20,
                camera: cam(10.0, 60.0),
            },
        ]);
        assert_eq!(a.camera_at(0), cam(0.0, 40.0));
        assert_eq!(a.camera_at(10), cam(0.0, 40.0));
        assert_eq!(a.camera_at(15), cam(5.0, 50.0));
        assert_eq!(a.camera_at(20), cam(10.0, 60.0));
        assert_eq!(a.camera_at(99), cam(10.0, 60.0));
        assert_eq!(a.frames(), (10, 20));
    }

    #[test]
    fn a_turntable_orbits_the_centre() {
        let a = Animation::Turntable {
            frames: 4,
            axis: Vec3::Y,
            center: Vec3::ZERO,
            camera: cam(0.0, 45.0),
        };
        let quarter = a.camera_at(1);
        assert!(
            (quarter.position - Vec3::new(5.0, 0.0, 0.0)).length() < 1e-5,
            "{quarter:?}"
        );
        assert!(quarter.look_at.length() < 1e-6);
        assert!((a.camera_at(4).position - a.camera_at(0).position).length() < 1e-6);
        assert_eq!(a.frames(), (0, 3));
    }
}
