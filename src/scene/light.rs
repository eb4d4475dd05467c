//! Light sources.

use glam::Vec3;

/// A light: `intensity` is RGB. Point lights have no falloff (as in the course notes) unless
/// `inverse_square` is set.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Light {
    /// A light at a point, shining in every direction.
    Point {
        /// Where it is.
        position: Vec3,
        /// Its RGB intensity (at unit distance when it falls off).
        intensity: Vec3,
        /// Whether it falls off with the square of the distance.
        inverse_square: bool,
    },
    /// A light infinitely far away, shining one way.
    Directional {
        /// The way the light travels (unit length).
        direction: Vec3,
        /// Its RGB intensity.
        intensity: Vec3,
    },
}

impl Light {
    /// The RGB intensity.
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
