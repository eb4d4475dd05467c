//! `KHR_lights_punctual` lights in whitted's units, and the glTF camera a render looks through.
//!
//! Units (docs/gltf.md, "Lights"): glTF gives point and spot lights in candela and
//! directional lights in lux; a viewer shows a white Lambertian surface lit by `E` lux at
//! normal incidence with radiance `E/π` (the Khronos sample viewer, three.js). whitted's
//! diffuse term is `kd · I · (N·L)`, so a glTF intensity `E` becomes `I = E/π`, times the
//! light's colour. Point and spot lights fall off with the square of the distance, and to
//! nothing at their `range` by the extension's recommended window.

use super::file::describe;
use crate::scene::Light;
use glam::{Affine3A, Vec3};
use gltf::khr_lights_punctual::Kind;

/// Light `l` placed by `to_world` (it shines down its node's −Z).
pub fn light(l: &gltf::khr_lights_punctual::Light, to_world: &Affine3A) -> Result<Light, String> {
    let what = describe("light", l.index(), l.name());
    let intensity = Vec3::from(l.color()) * l.intensity() / std::f32::consts::PI;
    if !intensity.is_finite() || intensity.min_element() < 0.0 {
        return Err(format!(
            "{what}: its colour and intensity must be finite and non-negative"
        ));
    }
    let position = to_world.transform_point3(Vec3::ZERO);
    let direction = to_world.transform_vector3(-Vec3::Z).normalize_or_zero();
    if direction == Vec3::ZERO {
        return Err(format!("{what}: its node's transform leaves it no direction"));
    }
    let range = match l.range() {
        Some(r) if r > 0.0 => r,
        Some(r) => return Err(format!("{what}: its range must be positive, got {r}")),
        None => f32::INFINITY,
    };
    Ok(match l.kind() {
        Kind::Directional => Light::Directional { direction, intensity },
        Kind::Point => Light::Point {
            position,
            intensity,
            inverse_square: true,
            range,
        },
        Kind::Spot {
            inner_cone_angle,
            outer_cone_angle,
        } => {
            let outer = outer_cone_angle.clamp(0.0, std::f32::consts::FRAC_PI_2);
            let inner = inner_cone_angle.clamp(0.0, outer);
            Light::Spot {
                position,
                direction,
                intensity,
                inverse_square: true,
                range,
                cos_falloff: inner.cos(),
                cos_cone: outer.cos(),
            }
        }
    })
}
