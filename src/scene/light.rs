//! Light sources.

use glam::Vec3;

/// A light: `intensity` is RGB. Point lights have no falloff (as in the seed).
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Light {
    Point {
        position: Vec3,
        intensity: Vec3,
    },
    /// `direction` is the way the light travels (unit length).
    Directional {
        direction: Vec3,
        intensity: Vec3,
    },
}

impl Light {
    pub fn intensity(&self) -> Vec3 {
        match *self {
            Light::Point { intensity, .. } | Light::Directional { intensity, .. } => intensity,
        }
    }

    /// Unit direction from `p` towards the light and the distance to it (infinite for
    /// directional lights).
    pub fn towards(&self, p: Vec3) -> (Vec3, f32) {
        match *self {
            Light::Point { position, .. } => {
                let d = position - p;
                let dist = d.length();
                (d / dist, dist)
            }
            Light::Directional { direction, .. } => (-direction, f32::INFINITY),
        }
    }
}
