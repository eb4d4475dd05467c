//! Light sources: point, directional and spot lights, all seen through shadow rays.

use crate::geometry::{Ray, SHADOW_EPSILON};
use glam::Vec3;

/// A light: `intensity` is RGB. Point and spot lights have no falloff with distance (as in the
/// course notes) unless `inverse_square` is set.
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
        /// Beyond this distance it gives no light, fading smoothly to it (glTF's `range`);
        /// infinite for most lights.
        range: f32,
    },
    /// A light infinitely far away, shining one way.
    Directional {
        /// The way the light travels (unit length).
        direction: Vec3,
        /// Its RGB intensity.
        intensity: Vec3,
    },
    /// A point light shining in a cone, as pbrt's spot light: full intensity within
    /// `cos_falloff` of its axis, none beyond `cos_cone`, and a smoothstep in between.
    Spot {
        /// Where it is.
        position: Vec3,
        /// The cone's axis, the way the light travels (unit length).
        direction: Vec3,
        /// Its RGB intensity on the axis (at unit distance when it falls off).
        intensity: Vec3,
        /// Whether it falls off with the square of the distance.
        inverse_square: bool,
        /// As for a point light.
        range: f32,
        /// Cosine of the half-angle within which the light is at full intensity.
        cos_falloff: f32,
        /// Cosine of the half-angle beyond which there is no light.
        cos_cone: f32,
    },
}

impl Light {
    /// The RGB intensity (on the axis, for a spot light).
    pub fn intensity(&self) -> Vec3 {
        match *self {
            Light::Point { intensity, .. } | Light::Directional { intensity, .. } | Light::Spot { intensity, .. } => {
                intensity
            }
        }
    }

    /// Where the light is, for lights that have a position.
    pub fn position(&self) -> Option<Vec3> {
        match *self {
            Light::Point { position, .. } | Light::Spot { position, .. } => Some(position),
            Light::Directional { .. } => None,
        }
    }

    /// The intensity arriving at a point that sees the light in unit direction `l`, `dist` away.
    pub fn intensity_towards(&self, l: Vec3, dist: f32) -> Vec3 {
        let falloff = |i: Vec3, inverse_square: bool, range: f32| {
            let i = i * range_window(dist, range);
            if inverse_square {
                i / (dist * dist).max(f32::MIN_POSITIVE)
            } else {
                i
            }
        };
        match *self {
            Light::Point {
                intensity,
                inverse_square,
                range,
                ..
            } => falloff(intensity, inverse_square, range),
            Light::Spot {
                direction,
                intensity,
                inverse_square,
                range,
                cos_falloff,
                cos_cone,
                ..
            } => falloff(
                intensity * spot_falloff(-l.dot(direction), cos_cone, cos_falloff),
                inverse_square,
                range,
            ),
            Light::Directional { intensity, .. } => intensity,
        }
    }

    /// Unit direction from `p` towards the light and the distance to it (infinite for
    /// directional lights).
    pub fn towards(&self, p: Vec3) -> (Vec3, f32) {
        match *self {
            Light::Point { position, .. } | Light::Spot { position, .. } => {
                let d = position - p;
                let dist = d.length();
                (d / dist, dist)
            }
            Light::Directional { direction, .. } => (-direction, f32::INFINITY),
        }
    }

    /// The shadow ray from `origin` (a spawned point, see `ErrorBoundedPoint::spawn`) towards
    /// the light, unit length, and how far it may go: to just short of the light's position by
    /// [`SHADOW_EPSILON`] of the distance, so that a surface the light sits on does not block
    /// it; infinitely far for a directional light.
    pub fn shadow_ray(&self, origin: Vec3) -> (Ray, f32) {
        let (l, dist) = self.towards(origin);
        (Ray::new(origin, l), dist * (1.0 - SHADOW_EPSILON))
    }
}

/// The share of a light left at `dist` from it under a `range`: the smooth window that glTF's
/// `KHR_lights_punctual` recommends, `clamp(1 − (d/range)⁴, 0, 1)²`; 1 for an infinite range.
pub fn range_window(dist: f32, range: f32) -> f32 {
    if !range.is_finite() {
        return 1.0;
    }
    let x = (dist / range).powi(4);
    let w = (1.0 - x).clamp(0.0, 1.0);
    w * w
}

/// A spot light's share of its intensity at angle cosine `cos` from its axis: 0 outside the
/// cone, 1 inside the falloff angle, and a smoothstep on the cosine in between (pbrt-v4's
/// `SmoothStep(cosFalloffEnd, cosFalloffStart, cosθ)`).
pub fn spot_falloff(cos: f32, cos_cone: f32, cos_falloff: f32) -> f32 {
    if cos >= cos_falloff {
        return 1.0;
    }
    if cos <= cos_cone {
        return 0.0;
    }
    let t = ((cos - cos_cone) / (cos_falloff - cos_cone)).clamp(0.0, 1.0);
    t * t * (3.0 - 2.0 * t)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_range_window_fades_to_zero_at_the_range() {
        assert_eq!(range_window(5.0, f32::INFINITY), 1.0);
        assert_eq!(range_window(0.0, 2.0), 1.0);
        assert_eq!(range_window(2.0, 2.0), 0.0);
        assert_eq!(range_window(3.0, 2.0), 0.0);
        assert!((range_window(1.0, 2.0) - (15.0f32 / 16.0).powi(2)).abs() < 1e-6);
    }

    #[test]
    fn spot_falloff_is_one_inside_zero_outside_and_smooth_between() {
        let (cone, falloff) = (30f32.to_radians().cos(), 20f32.to_radians().cos());
        assert_eq!(spot_falloff(1.0, cone, falloff), 1.0);
        assert_eq!(spot_falloff(falloff, cone, falloff), 1.0);
        assert_eq!(spot_falloff(cone, cone, falloff), 0.0);
        assert_eq!(spot_falloff(0.0, cone, falloff), 0.0);
        // Halfway in cosine is half the light (the smoothstep's midpoint), and it only falls.
        let mid = 0.5 * (cone + falloff);
        assert!((spot_falloff(mid, cone, falloff) - 0.5).abs() < 1e-6);
        let mut last = 1.0;
        for k in 0..=100 {
            let c = falloff + (cone - falloff) * k as f32 / 100.0;
            let f = spot_falloff(c, cone, falloff);
            assert!(f <= last + 1e-7);
            last = f;
        }
        // A hard edge when both angles are equal.
        assert_eq!(spot_falloff(cone + 1e-4, cone, cone), 1.0);
        assert_eq!(spot_falloff(cone - 1e-4, cone, cone), 0.0);
    }
}
