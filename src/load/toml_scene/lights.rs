//! `[[lights]]` tables: point, directional and spot lights.

use super::*;

pub(super) fn light(doc: &Doc, k: usize, l: &Spanned<LightDesc>) -> Result<Light> {
    let d = l.get_ref();
    let kind = d.kind.get_ref().as_str();
    let what = format!("[[lights]] entry {k} ({kind})");
    let intensity = doc.colour(needed(doc, &d.intensity, "intensity", &what, l)?, "intensity")?;
    let inverse_square = d
        .falloff
        .as_ref()
        .is_some_and(|f| *f.get_ref() == Falloff::InverseSquare);
    let direction = |doc: &Doc| -> Result<Vec3> {
        let dir = needed(doc, &d.direction, "direction", &what, l)?;
        let v = doc.finite3(dir, "direction")?;
        if v == Vec3::ZERO {
            return Err(doc.at(dir, "direction is [0, 0, 0]; it needs a direction"));
        }
        Ok(v.normalize())
    };
    match kind {
        "point" => {
            unused(doc, &d.direction, "direction", &what)?;
            unused(doc, &d.cone_angle, "cone_angle", &what)?;
            unused(doc, &d.falloff_angle, "falloff_angle", &what)?;
            Ok(Light::Point {
                position: doc.finite3(needed(doc, &d.position, "position", &what, l)?, "position")?,
                intensity,
                inverse_square,
                range: f32::INFINITY,
            })
        }
        "directional" => {
            unused(doc, &d.position, "position", &what)?;
            unused(doc, &d.falloff, "falloff", &what)?;
            unused(doc, &d.cone_angle, "cone_angle", &what)?;
            unused(doc, &d.falloff_angle, "falloff_angle", &what)?;
            Ok(Light::Directional {
                direction: direction(doc)?,
                intensity,
            })
        }
        "spot" => {
            let position = doc.finite3(needed(doc, &d.position, "position", &what, l)?, "position")?;
            let direction = direction(doc)?;
            let cone = needed(doc, &d.cone_angle, "cone_angle", &what, l)?;
            let cone_deg = doc.number(cone, "cone_angle")?;
            if !(cone_deg > 0.0 && cone_deg < 180.0) {
                return Err(doc.at(cone, format!("cone_angle must be in (0, 180) degrees, got {cone_deg}")));
            }
            let falloff_deg = match &d.falloff_angle {
                Some(f) => {
                    let v = doc.number(f, "falloff_angle")?;
                    if !(0.0..=cone_deg).contains(&v) {
                        return Err(doc.at(
                            f,
                            format!("falloff_angle must be between 0 and cone_angle ({cone_deg}) degrees, got {v}"),
                        ));
                    }
                    v
                }
                None => cone_deg,
            };
            Ok(Light::Spot {
                position,
                direction,
                intensity,
                inverse_square,
                range: f32::INFINITY,
                cos_falloff: falloff_deg.to_radians().cos(),
                cos_cone: cone_deg.to_radians().cos(),
            })
        }
        other => Err(doc.at(
            &d.kind,
            format!("unknown light kind '{other}' (expected point, directional or spot)"),
        )),
    }
}
