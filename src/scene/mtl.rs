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
use std::path::Path;

/// Reads an MTL library with the project's own parser (tobj's panics on some lines that real
/// exporters write, such as a one-value `Kd 0.5`), in the form tobj's OBJ loader takes.
/// Lenient as MTL readers are: colours of one value are grey and extra values are ignored,
/// keys without values and unknown keys are skipped, `Tr` counts only without `d`, text that is
/// not UTF-8 is decoded lossily, and a `newmtl` without a name gets one.
pub fn load_mtl(path: &Path) -> tobj::MTLLoadResult {
    let bytes = std::fs::read(path).map_err(|_| tobj::LoadError::OpenFileFailed)?;
    let (materials, problems) = parse_mtl_checked(&String::from_utf8_lossy(&bytes));
    // tobj's callback has no room for warnings: they wait here for the OBJ loader.
    WARNINGS.with(|w| {
        w.borrow_mut()
            .extend(problems.into_iter().map(|p| format!("{}: {p}", path.display())))
    });
    let index = name_index(&materials);
    Ok((materials, index))
}

/// Each material's index by name (a later `newmtl` of the same name wins, as in tobj), in
/// whichever map type the caller (tobj's loader) wants.
fn name_index<M: FromIterator<(String, usize)>>(materials: &[tobj::Material]) -> M {
    materials.iter().enumerate().map(|(k, m)| (m.name.clone(), k)).collect()
}

thread_local! {
    static WARNINGS: std::cell::RefCell<Vec<String>> = const { std::cell::RefCell::new(Vec::new()) };
}

/// The warnings of the libraries [`load_mtl`] read on this thread since the last call.
pub fn take_warnings() -> Vec<String> {
    WARNINGS.with(|w| std::mem::take(&mut *w.borrow_mut()))
}

/// See [`load_mtl`].
#[cfg(test)]
pub fn parse_mtl(text: &str) -> (Vec<tobj::Material>, std::collections::HashMap<String, usize>) {
    let (materials, _) = parse_mtl_checked(text);
    let index = name_index(&materials);
    (materials, index)
}

/// The materials of an MTL text, and what it had to skip: one line for each kind of problem, at
/// its first line.
fn parse_mtl_checked(text: &str) -> (Vec<tobj::Material>, Vec<String>) {
    let problems: std::cell::RefCell<Vec<(&'static str, String)>> = Default::default();
    let problem = |kind: &'static str, message: String| {
        let mut p = problems.borrow_mut();
        if !p.iter().any(|(k, _)| *k == kind) {
            p.push((kind, message));
        }
    };
    let mut materials: Vec<tobj::Material> = Vec::new();
    let mut unnamed = 0;
    // `\` at a line's end continues it.
    let joined = text.replace("\\\r\n", " ").replace("\\\n", " ");
    for (n, raw) in joined.lines().enumerate() {
        let line = raw.split('#').next().unwrap_or("").trim();
        let (key, rest) = split_word(line);
        let rest = rest.trim();
        if key.is_empty() {
            continue;
        }
        if key == "newmtl" {
            let name = if rest.is_empty() {
                unnamed += 1;
                problem(
                    "name",
                    format!("line {}: newmtl without a name (called 'unnamed {unnamed}')", n + 1),
                );
                format!("unnamed {unnamed}")
            } else {
                rest.to_string()
            };
            materials.push(tobj::Material {
                name,
                ..Default::default()
            });
            continue;
        }
        let Some(m) = materials.last_mut() else {
            continue; // a statement before any newmtl
        };
        let number = || {
            let v = rest.split_whitespace().next().and_then(|w| w.parse::<f32>().ok());
            if v.is_none() {
                problem(
                    "number",
                    format!("line {}: {key} needs a number, got '{rest}' (skipped)", n + 1),
                );
            }
            v
        };
        let rgb = |rest: &str| {
            let c = colour(rest);
            if c.is_none() {
                problem(
                    "colour",
                    format!(
                        "line {}: {key} needs one or three numbers, got '{rest}' (skipped)",
                        n + 1
                    ),
                );
            }
            c
        };
        match key {
            "Ka" => m.ambient = rgb(rest).or(m.ambient),
            "Kd" => m.diffuse = rgb(rest).or(m.diffuse),
            "Ks" => m.specular = rgb(rest).or(m.specular),
            "Ke" => m.emissive = rgb(rest).or(m.emissive),
            "Ns" => m.shininess = number().or(m.shininess),
            "Ni" => m.optical_density = number().or(m.optical_density),
            "d" => m.dissolve = number().or(m.dissolve),
            "illum" => {
                if let Some(i) = rest.split_whitespace().next().and_then(|w| w.parse::<u8>().ok()) {
                    m.illumination_model = Some(i);
                }
            }
            "map_Ka" | "map_Kd" | "map_Ks" | "map_Ns" | "map_d" | "map_bump" | "map_Bump" | "bump" | "norm" => {
                let Some(file) = texture_file(rest) else { continue };
                let slot = match key {
                    "map_Ka" => &mut m.ambient_texture,
                    "map_Kd" => &mut m.diffuse_texture,
                    "map_Ks" => &mut m.specular_texture,
                    "map_Ns" => &mut m.shininess_texture,
                    "map_d" => &mut m.dissolve_texture,
                    _ => &mut m.normal_texture,
                };
                *slot = Some(file);
            }
            _ if !rest.is_empty() => {
                m.unknown_param.insert(key.to_string(), rest.to_string());
            }
            _ => {}
        }
    }
    let problems = problems.into_inner().into_iter().map(|(_, m)| m).collect();
    (materials, problems)
}

/// A colour statement's value: one number is grey, three (or more) are RGB, two are refused.
fn colour(rest: &str) -> Option<[f32; 3]> {
    let v: Vec<f32> = rest
        .split_whitespace()
        .take(3)
        .map_while(|w| w.parse().ok())
        .filter(|x: &f32| x.is_finite())
        .collect();
    match v.as_slice() {
        [g] => Some([*g; 3]),
        [r, g, b] => Some([*r, *g, *b]),
        _ => None,
    }
}

/// A texture statement's file: what is left after its options (each with its number of
/// arguments), with `\` made `/`; the name may hold spaces.
fn texture_file(rest: &str) -> Option<String> {
    let mut s = rest;
    loop {
        let (word, after) = split_word(s);
        let takes = match word {
            "-bm" | "-texres" | "-imfchan" | "-boost" | "-clamp" | "-blendu" | "-blendv" | "-cc" | "-type"
            | "-colorspace" => 1,
            "-mm" => 2,
            // One to three numbers.
            "-s" | "-o" | "-t" => {
                let mut probe = after;
                let mut n = 0;
                while n < 3 {
                    let (w, next) = split_word(probe);
                    if w.parse::<f32>().is_err() {
                        break;
                    }
                    n += 1;
                    probe = next;
                }
                n.max(1)
            }
            _ => break,
        };
        s = after;
        for _ in 0..takes {
            s = split_word(s).1;
        }
    }
    let name = s.trim().replace('\\', "/");
    (!name.is_empty()).then_some(name)
}

/// The first word of `s` and what follows it.
fn split_word(s: &str) -> (&str, &str) {
    let s = s.trim_start();
    let end = s.find(char::is_whitespace).unwrap_or(s.len());
    (&s[..end], &s[end..])
}

pub fn from_mtl(m: &tobj::Material) -> Material {
    let kd = m.diffuse.map(Vec3::from).unwrap_or(Vec3::splat(0.7)).max(Vec3::ZERO);
    let ks = m.specular.map(Vec3::from).unwrap_or(Vec3::ZERO).max(Vec3::ZERO);
    let ka = m.ambient.map(Vec3::from).unwrap_or(kd).max(Vec3::ZERO);
    let ns = m.shininess.unwrap_or(1.0).max(1.0);
    let param = |k: &str| m.unknown_param.get(k).map(String::as_str);
    // `Tr` only when there is no `d`.
    let opacity = m
        .dissolve
        .or_else(|| {
            param("Tr")
                .and_then(|t| t.trim().parse::<f32>().ok())
                .map(|tr| 1.0 - tr)
        })
        .unwrap_or(1.0)
        .clamp(0.0, 1.0);
    let tf = param("Tf")
        .and_then(colour)
        .map(|c| Vec3::from(c).clamp(Vec3::ZERO, Vec3::ONE));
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
        let (mats, _) = parse_mtl(text);
        from_mtl(&mats[0])
    }

    #[test]
    fn agrees_with_tobj_where_tobj_is_right() {
        let text = "# exported\nnewmtl wood\nNs 96.0\nKa 1.0 1.0 1.0\nKd 0.64 0.5 0.3\nKs 0.5 0.5 0.5\n\
                    Ke 0 0 0\nNi 1.45\nd 1.0\nillum 2\nmap_Kd wood.png\nnewmtl glass\nKd 0 0 0\nNi 1.5\n\
                    d 0.2\nillum 4\nTf 0.9 0.9 1\n";
        let (ours, our_index) = parse_mtl(text);
        let (theirs, their_index) = tobj::load_mtl_buf(&mut text.as_bytes()).unwrap();
        assert_eq!(ours.len(), theirs.len());
        for (a, b) in ours.iter().zip(&theirs) {
            assert_eq!(
                (&a.name, a.ambient, a.diffuse, a.specular, a.shininess, a.dissolve),
                (&b.name, b.ambient, b.diffuse, b.specular, b.shininess, b.dissolve)
            );
            assert_eq!(
                (a.optical_density, a.illumination_model),
                (b.optical_density, b.illumination_model)
            );
            assert_eq!(a.diffuse_texture, b.diffuse_texture);
            assert_eq!(a.unknown_param.get("Tf"), b.unknown_param.get("Tf"));
        }
        assert_eq!(our_index.get("glass"), their_index.get("glass"));
    }

    #[test]
    fn lines_real_exporters_write_never_panic() {
        // Where tobj panics or keeps the wrong text, whitted is lenient and exact.
        let text = "Kd 1 1 1\nnewmtl\nKd 0.5\nKs\nKa 0.1 0.2\nNs abc\nnewmtl four\nKd 0.1 0.2 0.3 0.4\n\
                    map_Kd -s 1 1 1 -o 0.5 -bm 2 -clamp on tex\\wood grain.png\nTr 0.25\n\x01\x02 junk\n";
        let (mats, index) = parse_mtl(text);
        assert_eq!(mats.len(), 2);
        assert_eq!(mats[0].name, "unnamed 1");
        assert_eq!(mats[0].diffuse, Some([0.5; 3]), "one value is grey");
        assert_eq!(mats[0].specular, None, "a key without a value is skipped");
        assert_eq!(mats[0].ambient, None, "two values are no colour");
        assert_eq!(mats[0].shininess, None);
        assert_eq!(mats[1].diffuse, Some([0.1, 0.2, 0.3]), "extra values are ignored");
        assert_eq!(mats[1].diffuse_texture.as_deref(), Some("tex/wood grain.png"));
        assert_eq!(index.get("four"), Some(&1));
        let four = from_mtl(&mats[1]);
        assert_eq!(four.kt, Vec3::splat(0.25), "Tr without d");
        let both = mtl("newmtl x\nd 1\nTr 0.5\n");
        assert_eq!(both.kt, Vec3::ZERO, "Tr only when there is no d");
        // Not UTF-8: decoded lossily, not dropped.
        let (lossy, _) = parse_mtl(&String::from_utf8_lossy(b"newmtl caf\xe9\nKd 0.2 0.2 0.2\n"));
        assert_eq!(lossy[0].diffuse, Some([0.2; 3]));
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
