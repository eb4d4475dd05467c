//! Light sources.

use glam::Vec3;

/// A light: `intensity` is RGB. Point lights have no falloff (as in the seed) unless
/// `inverse_square` is set.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Light {
    Point {
        position: Vec3,
        intensity: Vec3,
        inverse_square: bool,
    },
    /// `direction` is the way the light travels (unit length).
    Directional { direction: Vec3, intensity: Vec3 },
}

impl Light {
    pub fn intensity(&self) -> Vec3 {
        match *self {
            Light::Point { intensity, .. } | Light::Directional { intensity, .. } => intensity,
        }
    }

    /// The intensity arriving at distance `dist`.
    pub fn intensity_at(&self, dist: f32) -> Vec3 {
        match *self {
            Light::Point {
                intensity,
                inverse_square: true,
                ..
            } => intensity / (dist * dist).max(f32::MIN_POSITIVE),
            _ => self.intensity(),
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
