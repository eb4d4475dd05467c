//! MTL → the course notes' coefficients. The mapping (also in the README):
//!
//! | MTL      | whitted                                                                |
//! |----------|------------------------------------------------------------------------|
//! | `Ka`     | `ka` (absent: `kd`, so an MTL without `Ka` is not black in the shade)   |
//! | `Kd`     | `kd`                                                                   |
//! | `Ks`,`Ns`| `ks`, `ns` (the Blinn highlight); also `kr` for the reflective `illum`s |
//! | `Ni`     | `ior`                                                                  |
//! | `d`/`Tr` | transparency `1 − d` (`Tr` = `1 − d`), used when `Tf` is absent         |
//! | `Tf`     | `kt` (transmission filter colour)                                      |
//!
//! `illum`: 0 constant colour `Kd`, no lighting; 1 diffuse, no highlight; 2 diffuse and
//! highlight; 3 plus ray-traced reflection (`kr = Ks`); 4 glass: reflection and transparency
//! (`kt`), refraction with `Ni`; 5 reflection with Fresnel; 6 refraction, reflection without
//! Fresnel; 7 refraction and reflection with Fresnel. 8 and 9 ("no ray tracing" variants of 3
//! and 4) are treated as 3 and 4, since every reflection here is ray traced; 10 (shadows onto
//! invisible surfaces) is treated as 2. Without `illum`, 2. For `illum` 0–3 a `d` below 1 makes
//! the surface see-through without bending rays (`ior` 1), as `d` means in those models.

use super::Material;
use glam::Vec3;

fn parse_rgb(s: &str) -> Option<Vec3> {
    let v: Vec<f32> = s.split_whitespace().filter_map(|w| w.parse().ok()).collect();
    match v.as_slice() {
        [g] => Some(Vec3::splat(*g)),
        [r, g, b, ..] => Some(Vec3::new(*r, *g, *b)),
        _ => None,
    }
}

pub fn from_mtl(m: &tobj::Material) -> Material {
    let kd = m.diffuse.map(Vec3::from).unwrap_or(Vec3::splat(0.7)).max(Vec3::ZERO);
    let ks = m.specular.map(Vec3::from).unwrap_or(Vec3::ZERO).max(Vec3::ZERO);
    let ka = m.ambient.map(Vec3::from).unwrap_or(kd).max(Vec3::ZERO);
    let ns = m.shininess.unwrap_or(1.0).max(1.0);
    let param = |k: &str| m.unknown_param.get(k).map(String::as_str);
    let opacity = m
        .dissolve
        .or_else(|| {
            param("Tr")
                .and_then(|t| t.trim().parse::<f32>().ok())
                .map(|tr| 1.0 - tr)
        })
        .unwrap_or(1.0)
        .clamp(0.0, 1.0);
    let tf = param("Tf").and_then(parse_rgb).map(|c| c.clamp(Vec3::ZERO, Vec3::ONE));
    let transmission = tf.unwrap_or(Vec3::splat(1.0 - opacity));
    let ior = m.optical_density.filter(|n| *n > 0.0).unwrap_or(1.5);

    let mut mat = Material {
        name: m.name.clone(),
        ka,
        kd,
        ks,
        ns,
        kr: Vec3::ZERO,
        kt: Vec3::ZERO,
        nt: ns,
        ior: 1.0,
        checker: None,
        fresnel: false,
        unlit: false,
        from_library: true,
    };
    let illum = m.illumination_model.unwrap_or(2);
    match illum {
        0 => mat.unlit = true,
        1 => mat.ks = Vec3::ZERO,
        3 | 8 => mat.kr = ks,
        4 | 6 | 9 => {
            mat.kr = ks;
            mat.kt = transmission;
            mat.ior = ior;
        }
        5 => {
            mat.kr = ks;
            mat.fresnel = true;
        }
        7 => {
            mat.kr = ks;
            mat.kt = transmission;
            mat.ior = ior;
            mat.fresnel = true;
        }
        _ => {}
    }
    if illum <= 3 && opacity < 1.0 {
        mat.kt = Vec3::splat(1.0 - opacity);
    }
    if mat.kt.max_element() > 0.0 {
        // What is transmitted is not also reflected diffusely.
        mat.kd *= Vec3::ONE - mat.kt;
        mat.ka *= Vec3::ONE - mat.kt;
    }
    mat
}

#[cfg(test)]
mod tests {
    use super::*;

    fn mtl(text: &str) -> Material {
        let (mats, _) = tobj::load_mtl_buf(&mut text.as_bytes()).unwrap();
        from_mtl(&mats[0])
    }

    #[test]
    fn plain_diffuse_and_highlight() {
        let m = mtl("newmtl a\nKd 0.5 0.25 0.1\nKs 0.3 0.3 0.3\nNs 50\nillum 2\n");
        assert_eq!(m.kd, Vec3::new(0.5, 0.25, 0.1));
        assert_eq!(m.ka, m.kd);
        assert_eq!((m.ks, m.ns), (Vec3::splat(0.3), 50.0));
        assert_eq!((m.kr, m.kt), (Vec3::ZERO, Vec3::ZERO));
    }

    #[test]
    fn illum_models_map_to_reflection_and_refraction() {
        assert!(mtl("newmtl a\nKd 1 1 1\nillum 0\n").unlit);
        assert_eq!(mtl("newmtl a\nKs 0.5 0.5 0.5\nillum 1\n").ks, Vec3::ZERO);
        assert_eq!(mtl("newmtl a\nKs 0.8 0.8 0.8\nillum 3\n").kr, Vec3::splat(0.8));
        let glass = mtl("newmtl g\nKd 0 0 0\nKs 0.1 0.1 0.1\nNi 1.33\nTf 0.9 0.95 1.0\nillum 6\n");
        assert_eq!(
            (glass.kt, glass.ior, glass.fresnel),
            (Vec3::new(0.9, 0.95, 1.0), 1.33, false)
        );
        let fresnel = mtl("newmtl g\nKs 1 1 1\nNi 1.5\nd 0.1\nillum 7\n");
        assert!(fresnel.fresnel);
        assert!((fresnel.kt - Vec3::splat(0.9)).abs().max_element() < 1e-6);
        assert!(mtl("newmtl m\nKs 0.04 0.04 0.04\nillum 5\n").fresnel);
        assert_eq!(mtl("newmtl a\nKs 0.8 0.8 0.8\nillum 8\n").kr, Vec3::splat(0.8));
    }

    #[test]
    fn dissolve_and_tr_are_transparency() {
        let a = mtl("newmtl a\nKd 1 1 1\nd 0.25\nillum 2\n");
        assert_eq!((a.kt, a.ior), (Vec3::splat(0.75), 1.0));
        let b = mtl("newmtl a\nKd 1 1 1\nTr 0.75\nillum 2\n");
        assert_eq!(b.kt, Vec3::splat(0.75));
    }
}
