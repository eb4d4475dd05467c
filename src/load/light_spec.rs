//! Lights written on one line, as `--light` takes them:
//!
//! - `point:X,Y,Z[:I]`
//! - `dir:DX,DY,DZ[:I]` (the way the light travels)
//! - `spot:X,Y,Z:TX,TY,TZ[:I[:CONE[:FALLOFF]]]` (aimed at the point T; the cone's and the full
//!   beam's half-angles in degrees, 30 and 25 by default)
//!
//! `I` is one grey intensity or `R,G,B`, 1 by default. Every number is checked here.

use crate::scene::Light;
use glam::Vec3;

/// The light a `--light` value describes, or why it does not describe one.
pub fn parse_light(spec: &str) -> Result<Light, String> {
    let parts: Vec<&str> = spec.split(':').collect();
    let fail = |why: String| Err(format!("--light {spec}: {why}"));
    let (kind, args) = (parts[0].trim().to_ascii_lowercase(), &parts[1..]);
    let most = match kind.as_str() {
        "point" | "dir" | "directional" => 2,
        "spot" => 5,
        other => return fail(format!("'{other}' is not a kind of light (point, dir or spot)")),
    };
    let least = if kind == "spot" { 2 } else { 1 };
    if args.len() < least || args.len() > most {
        return fail(format!(
            "{kind} takes {least} to {most} ':'-separated parts, got {}",
            args.len()
        ));
    }
    let intensity = match args.get(least) {
        Some(text) => colour(text).map_err(|e| format!("--light {spec}: intensity {e}"))?,
        None => Vec3::ONE,
    };
    match kind.as_str() {
        "point" => Ok(Light::Point {
            position: point(args[0]).map_err(|e| format!("--light {spec}: position {e}"))?,
            intensity,
            inverse_square: false,
            range: f32::INFINITY,
        }),
        "spot" => {
            let position = point(args[0]).map_err(|e| format!("--light {spec}: position {e}"))?;
            let target = point(args[1]).map_err(|e| format!("--light {spec}: target {e}"))?;
            let axis = target - position;
            if axis == Vec3::ZERO {
                return fail("the target is the light's own position".into());
            }
            let angle = |k: usize, default: f32, name: &str| -> Result<f32, String> {
                let Some(text) = args.get(k) else {
                    return Ok(default);
                };
                let a: f32 = text
                    .trim()
                    .parse()
                    .map_err(|_| format!("--light {spec}: {name} '{text}' is not a number"))?;
                if !(a > 0.0 && a < 180.0) {
                    return Err(format!("--light {spec}: {name} must be in (0, 180) degrees, got {a}"));
                }
                Ok(a)
            };
            let cone = angle(3, 30.0, "cone angle")?;
            let falloff = angle(4, cone.min(25.0), "falloff angle")?;
            if falloff > cone {
                return fail(format!("the falloff angle {falloff} is wider than the cone {cone}"));
            }
            Ok(Light::Spot {
                position,
                direction: axis.normalize(),
                intensity,
                inverse_square: false,
                range: f32::INFINITY,
                cos_falloff: falloff.to_radians().cos(),
                cos_cone: cone.to_radians().cos(),
            })
        }
        _ => {
            let d = point(args[0]).map_err(|e| format!("--light {spec}: direction {e}"))?;
            if d == Vec3::ZERO {
                return fail("the direction is 0,0,0".into());
            }
            Ok(Light::Directional {
                direction: d.normalize(),
                intensity,
            })
        }
    }
}

/// `X,Y,Z`, finite.
fn point(text: &str) -> Result<Vec3, String> {
    let v = numbers(text)?;
    match v.as_slice() {
        [x, y, z] => Ok(Vec3::new(*x, *y, *z)),
        _ => Err(format!("'{text}' needs three numbers X,Y,Z")),
    }
}

/// `I` or `R,G,B`, finite and not negative.
fn colour(text: &str) -> Result<Vec3, String> {
    let v = numbers(text)?;
    let c = match v.as_slice() {
        [g] => Vec3::splat(*g),
        [r, g, b] => Vec3::new(*r, *g, *b),
        _ => return Err(format!("'{text}' needs one number or three (R,G,B)")),
    };
    if c.min_element() < 0.0 {
        return Err(format!("'{text}' is negative"));
    }
    Ok(c)
}

fn numbers(text: &str) -> Result<Vec<f32>, String> {
    text.split(',')
        .map(|w| {
            w.trim()
                .parse::<f32>()
                .ok()
                .filter(|x| x.is_finite())
                .ok_or_else(|| format!("'{text}': '{}' is not a finite number", w.trim()))
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn each_kind_with_and_without_its_optional_parts() {
        assert_eq!(
            parse_light("point:1,2,3").unwrap(),
            Light::Point {
                position: Vec3::new(1.0, 2.0, 3.0),
                intensity: Vec3::ONE,
                inverse_square: false,
                range: f32::INFINITY
            }
        );
        assert_eq!(parse_light("point:0,5,0:0.5").unwrap().intensity(), Vec3::splat(0.5));
        let Light::Directional { direction, intensity } = parse_light("dir:0,-2,0:1,0.5,0.25").unwrap() else {
            panic!()
        };
        assert_eq!((direction, intensity), (-Vec3::Y, Vec3::new(1.0, 0.5, 0.25)));
        let Light::Spot {
            direction,
            cos_cone,
            cos_falloff,
            ..
        } = parse_light("spot:0,4,0:0,0,0:2:40:20").unwrap()
        else {
            panic!()
        };
        assert_eq!(direction, -Vec3::Y);
        assert!((cos_cone - 40f32.to_radians().cos()).abs() < 1e-6);
        assert!((cos_falloff - 20f32.to_radians().cos()).abs() < 1e-6);
        assert!(parse_light("spot:0,4,0:0,0,0").is_ok());
    }

    #[test]
    fn bad_lights_say_what_is_wrong() {
        for (spec, want) in [
            ("lamp:0,0,0", "not a kind of light"),
            ("point", "takes 1 to 2"),
            ("point:1,2", "needs three numbers"),
            ("point:1,2,nan", "not a finite number"),
            ("point:0,0,0:-1", "negative"),
            ("dir:0,0,0", "direction is 0,0,0"),
            ("spot:1,1,1:1,1,1", "own position"),
            ("spot:0,1,0:0,0,0:1:200", "(0, 180)"),
            ("spot:0,1,0:0,0,0:1:20:30", "wider than the cone"),
        ] {
            let e = parse_light(spec).unwrap_err();
            assert!(e.contains(want) && e.contains(spec), "{spec}: {e}");
        }
    }
}
