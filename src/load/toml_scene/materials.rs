//! `[materials.NAME]` tables.

use super::*;

pub(super) fn material(name: &str, m: &MaterialDesc) -> std::result::Result<Material, String> {
    let d = Material::default_grey();
    let col = |c: Option<ColorDesc>, v: Vec3| c.map(|c| c.rgb()).unwrap_or(v);
    let kd = col(m.kd, d.kd);
    let mat = Material {
        name: name.to_string(),
        ka: col(m.ka, kd),
        kd,
        ks: col(m.ks, Vec3::ZERO),
        ns: m.ns.unwrap_or(32.0),
        kr: col(m.kr, Vec3::ZERO),
        kt: col(m.kt, Vec3::ZERO),
        nt: m.nt.unwrap_or(m.ns.unwrap_or(32.0)),
        ior: m.ior.unwrap_or(1.5),
        ke: col(m.ke, Vec3::ZERO),
        checker: m.checker.as_ref().map(|c| {
            let kd2 = c.kd.rgb();
            Checker {
                size: c.size,
                kd: kd2,
                // ka follows kd unless the material gave its own.
                ka: if m.ka.is_some() { col(m.ka, kd) } else { kd2 },
            }
        }),
        fresnel: m.fresnel.unwrap_or(false),
        unlit: false,
        from_library: false,
        maps: Default::default(),
        metal_rough: None,
    };
    if let Some(c) = &mat.checker {
        if !(c.size > 0.0 && c.size.is_finite()) {
            return Err(format!(
                "material '{name}': checker size must be positive, got {}",
                c.size
            ));
        }
    }
    mat.check()?;
    Ok(mat)
}
