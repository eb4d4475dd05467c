//! MTL → the course notes' coefficients. The mapping (also in the README):
//!
//! | MTL      | whitted                                                                |
//! |----------|------------------------------------------------------------------------|
//! | `Ka`     | `ka = Ka × Kd` (absent: `Ka` = 1, so an MTL without `Ka` is not black)  |
//! | `Kd`     | `kd`                                                                   |
//! | `Ks`,`Ns`| `ks = Ks × highlight_scale(ns)`, `ns`; `Ks` is `kr` for reflective `illum`s |
//! | `Ke`     | `ke`, emitted colour                                                   |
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
//! Texture statements' options: `map_options.rs`.

use super::map_options::{parse_map_statement, MapOptions};
use crate::scene::Material;
use glam::Vec3;
use std::path::Path;

/// A texture statement's meaning.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum MapKey {
    /// `map_Ka`.
    Ka,
    /// `map_Kd`.
    Kd,
    /// `map_Ks`.
    Ks,
    /// `map_Ns`.
    Ns,
    /// `map_d`.
    D,
    /// `map_Ke`.
    Ke,
    /// `bump`, `map_bump`, `map_Bump`: a height map.
    Bump,
    /// `norm`, `map_norm`: a tangent-space normal map.
    Norm,
    /// Statements outside Whitted's model, skipped with a warning: the key as written.
    Unsupported(&'static str),
}

/// A texture statement: which map, the file as written (`\` made `/`), and its options.
#[derive(Clone, Debug, PartialEq)]
pub struct MapStatement {
    /// Which map.
    pub key: MapKey,
    /// The file name (may hold spaces).
    pub file: String,
    /// `-s`, `-o`, `-clamp`, `-mm`, `-imfchan`, `-bm`, and the options outside the model.
    pub options: MapOptions,
    /// The line it is on.
    pub line: usize,
}

/// A material as an MTL library writes it.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct MtlMaterial {
    /// `newmtl`.
    pub name: String,
    /// `Ka`.
    pub ka: Option<[f32; 3]>,
    /// `Kd`.
    pub kd: Option<[f32; 3]>,
    /// `Ks`.
    pub ks: Option<[f32; 3]>,
    /// `Ke`.
    pub ke: Option<[f32; 3]>,
    /// `Ns`.
    pub ns: Option<f32>,
    /// `Ni`.
    pub ni: Option<f32>,
    /// `d`.
    pub d: Option<f32>,
    /// `Tr` (= 1 − d).
    pub tr: Option<f32>,
    /// `Tf`.
    pub tf: Option<[f32; 3]>,
    /// `illum`.
    pub illum: Option<u8>,
    /// Texture statements, in file order.
    pub maps: Vec<MapStatement>,
}

impl MtlMaterial {
    /// The last statement for map `key`.
    #[cfg(test)]
    pub fn map(&self, key: MapKey) -> Option<&MapStatement> {
        self.maps.iter().rev().find(|m| m.key == key)
    }
}

/// Reads an MTL library with the project's own parser (tobj's panics on some lines that real
/// exporters write, such as a one-value `Kd 0.5`, keeps texture options in the file name and
/// keeps Windows backslashes). Lenient as MTL readers are: colours of one value are grey and
/// extra values are ignored, keys without values and unknown keys are skipped, text that is
/// not UTF-8 is decoded lossily, and a `newmtl` without a name gets one. Also returns what it
/// skipped, one line per kind of problem, each naming the file and line.
pub fn load_mtl(path: &Path) -> crate::error::Result<(Vec<MtlMaterial>, Vec<String>)> {
    let bytes = std::fs::read(path).map_err(|e| crate::error::Error::io(path, e))?;
    let (materials, problems) =
        parse_mtl(&String::from_utf8_lossy(&bytes)).map_err(|message| crate::error::Error::Obj {
            path: path.into(),
            message,
        })?;
    let shown = path.display();
    Ok((
        materials,
        problems.into_iter().map(|p| format!("{shown}: {p}")).collect(),
    ))
}

/// The materials of an MTL text, and what it had to skip: one line for each kind of problem, at
/// its first line. `Err`: a value out of its range (a negative or non-finite colour, `Ns`
/// below 0, `Ni` not above 0, `d` or `Tr` outside [0, 1]), with its line and key.
pub fn parse_mtl(text: &str) -> Result<(Vec<MtlMaterial>, Vec<String>), String> {
    let mut problems = Problems::default();
    let mut materials: Vec<MtlMaterial> = Vec::new();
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
                problems.add(
                    "name",
                    format!("line {}: newmtl without a name (called 'unnamed {unnamed}')", n + 1),
                );
                format!("unnamed {unnamed}")
            } else {
                rest.to_string()
            };
            materials.push(MtlMaterial {
                name,
                ..Default::default()
            });
            continue;
        }
        // A statement before any newmtl is ignored.
        if let Some(m) = materials.last_mut() {
            Statement { key, rest, line: n + 1 }.apply(m, &mut problems)?;
        }
    }
    Ok((materials, problems.0.into_iter().map(|(_, m)| m).collect()))
}

/// What a library had to skip: the first message of each kind.
#[derive(Default)]
struct Problems(Vec<(&'static str, String)>);

impl Problems {
    fn add(&mut self, kind: &'static str, message: String) {
        if !self.0.iter().any(|(k, _)| *k == kind) {
            self.0.push((kind, message));
        }
    }
}

/// One statement of a material: its keyword, the rest of its line, and the line's number.
struct Statement<'a> {
    key: &'a str,
    rest: &'a str,
    line: usize,
}

impl Statement<'_> {
    /// Sets what it says in `m`.
    fn apply(&self, m: &mut MtlMaterial, problems: &mut Problems) -> Result<(), String> {
        let (key, rest, line) = (self.key, self.rest, self.line);
        if let Some(map_key) = map_key(key) {
            match parse_map_statement(rest) {
                Ok((file, options)) => m.maps.push(MapStatement {
                    key: map_key,
                    file,
                    options,
                    line,
                }),
                Err(why) => problems.add(
                    "texture",
                    format!("line {line}: {}: {why} (skipped)", format!("{key} {rest}").trim_end()),
                ),
            }
            return Ok(());
        }
        match key {
            "Ka" => m.ka = self.rgb(problems)?.or(m.ka),
            "Kd" => m.kd = self.rgb(problems)?.or(m.kd),
            "Ks" => m.ks = self.rgb(problems)?.or(m.ks),
            "Ke" => m.ke = self.rgb(problems)?.or(m.ke),
            "Tf" => {
                m.tf = self.rgb(problems)?.or(m.tf);
                if m.tf.is_some_and(|c| c.iter().any(|&x| x > 1.0)) {
                    problems.add(
                        "Tf clamp",
                        format!("line {line}: Tf above 1 is used as 1 (a surface passes at most all the light)"),
                    );
                }
            }
            // `Ns` below 1 (3ds Max and MilkShape write 0) is the documented `max(Ns, 1)`, not
            // a surprise worth a warning on every such export.
            "Ns" => m.ns = self.number(problems)?.or(m.ns),
            "Ni" => m.ni = self.number(problems)?.or(m.ni),
            "d" => m.d = self.number(problems)?.or(m.d),
            "Tr" => m.tr = self.number(problems)?.or(m.tr),
            "illum" => match rest.split_whitespace().next().and_then(|w| w.parse::<u8>().ok()) {
                Some(i) => m.illum = Some(i),
                None => problems.add(
                    "illum",
                    format!("line {line}: illum needs a model number 0-10, got '{rest}' (skipped)"),
                ),
            },
            _ => {}
        }
        Ok(())
    }

    /// The statement's number, checked against its key's range; `None` (and a problem) when
    /// there is none.
    fn number(&self, problems: &mut Problems) -> Result<Option<f32>, String> {
        let (key, rest, line) = (self.key, self.rest, self.line);
        let v = rest.split_whitespace().next().and_then(|w| w.parse::<f32>().ok());
        let Some(x) = v else {
            problems.add(
                "number",
                format!("line {line}: {key} needs a number, got '{rest}' (skipped)"),
            );
            return Ok(None);
        };
        let (ok, range) = match key {
            "Ns" => (x.is_finite() && x >= 0.0, "finite and at least 0"),
            "Ni" => (x.is_finite() && x > 0.0, "finite and above 0"),
            _ => ((0.0..=1.0).contains(&x), "from 0 to 1"),
        };
        if !ok {
            return Err(format!("line {line}: {key} must be {range}, got {x}"));
        }
        Ok(v)
    }

    /// The statement's colour, checked finite and non-negative; `None` (and a problem) when it
    /// has none.
    fn rgb(&self, problems: &mut Problems) -> Result<Option<[f32; 3]>, String> {
        let (key, rest, line) = (self.key, self.rest, self.line);
        if let Some(bad) = rest
            .split_whitespace()
            .take(3)
            .filter_map(|w| w.parse::<f32>().ok())
            .find(|x| !x.is_finite() || *x < 0.0)
        {
            return Err(format!("line {line}: {key} must be finite and non-negative, got {bad}"));
        }
        let c = colour(rest);
        if c.is_none() {
            problems.add(
                "colour",
                format!("line {line}: {key} needs one or three numbers, got '{rest}' (skipped)"),
            );
        }
        Ok(c)
    }
}

/// The map a texture statement's keyword names, if it is one.
fn map_key(key: &str) -> Option<MapKey> {
    Some(match key {
        "map_Ka" => MapKey::Ka,
        "map_Kd" => MapKey::Kd,
        "map_Ks" => MapKey::Ks,
        "map_Ns" => MapKey::Ns,
        "map_d" => MapKey::D,
        "map_bump" | "map_Bump" | "bump" => MapKey::Bump,
        "norm" | "map_norm" => MapKey::Norm,
        "disp" | "map_disp" => MapKey::Unsupported("disp"),
        "refl" | "map_refl" => MapKey::Unsupported("refl"),
        "map_Ke" => MapKey::Ke,
        _ => return None,
    })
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

/// The first word of `s` and what follows it.
fn split_word(s: &str) -> (&str, &str) {
    let s = s.trim_start();
    let end = s.find(char::is_whitespace).unwrap_or(s.len());
    (&s[..end], &s[end..])
}

/// The course notes' coefficients of an MTL material (its maps are bound by the loader, once
/// the images are decoded). `masked`: the material has an alpha map, which takes `d` for the
/// illumination models without transparency.
pub fn from_mtl(m: &MtlMaterial, masked: bool) -> Material {
    let kd = m.kd.map(Vec3::from).unwrap_or(Vec3::splat(0.7)).max(Vec3::ZERO);
    let ns = m.ns.unwrap_or(1.0).max(1.0);
    // `Ks` as written is the mirror colour of the reflective models; the highlight's is scaled.
    let ks = m.ks.map(Vec3::from).unwrap_or(Vec3::ZERO).max(Vec3::ZERO);
    // `Ka` is the share of the diffuse colour that ambient light sees: Blender's `Ka 1 1 1`
    // is the diffuse colour itself, and no `Ka` means the same.
    let ka = m.ka.map(Vec3::from).unwrap_or(Vec3::ONE).max(Vec3::ZERO) * kd;
    // `Tr` only when there is no `d`.
    let opacity = m.d.or(m.tr.map(|tr| 1.0 - tr)).unwrap_or(1.0).clamp(0.0, 1.0);
    let tf = m.tf.map(|c| Vec3::from(c).clamp(Vec3::ZERO, Vec3::ONE));
    let ior = m.ni.filter(|n| *n > 0.0).unwrap_or(1.5);
    // Maya writes every material as `illum 4` with `Tf 1 1 1` and `Ni 1`, its `Tf` being one
    // minus its transparency: without a `d` below 1 that is an opaque surface, not clear glass.
    let maya_opaque = m.illum == Some(4) && tf == Some(Vec3::ONE) && m.ni.is_none_or(|n| n == 1.0) && opacity >= 1.0;
    let transmission = tf.unwrap_or(Vec3::splat(1.0 - opacity));

    let mut mat = Material {
        name: m.name.clone(),
        ka,
        kd,
        ks: ks * crate::scene::highlight_scale(ns),
        ns,
        kr: Vec3::ZERO,
        kt: Vec3::ZERO,
        nt: ns,
        ior: 1.0,
        ke: m.ke.map(Vec3::from).unwrap_or(Vec3::ZERO).max(Vec3::ZERO),
        checker: None,
        fresnel: false,
        unlit: false,
        from_library: true,
        maps: Default::default(),
        metal_rough: None,
    };
    if maya_opaque {
        return mat;
    }
    let illum = m.illum.unwrap_or(2);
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
    if illum <= 3 && opacity < 1.0 && !masked {
        mat.kt = Vec3::splat(1.0 - opacity);
    }
    if mat.kt.max_element() > 0.0 {
        // What is transmitted is not also reflected diffusely.
        mat.kd *= Vec3::ONE - mat.kt;
        mat.ka *= Vec3::ONE - mat.kt;
    }
    mat
}

/// The `d` that multiplies a material's alpha map: its opacity for the illumination models
/// without transparency (0–3), else 1.
pub fn alpha_scale(m: &MtlMaterial) -> f32 {
    if m.illum.unwrap_or(2) <= 3 {
        m.d.or(m.tr.map(|tr| 1.0 - tr)).unwrap_or(1.0).clamp(0.0, 1.0)
    } else {
        1.0
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn mtl(text: &str) -> Material {
        let (mats, _) = parse_mtl(text).unwrap();
        from_mtl(&mats[0], false)
    }

    #[test]
    fn agrees_with_tobj_where_tobj_is_right() {
        let text = "# exported\nnewmtl wood\nNs 96.0\nKa 1.0 1.0 1.0\nKd 0.64 0.5 0.3\nKs 0.5 0.5 0.5\n\
                    Ke 0 0 0\nNi 1.45\nd 1.0\nillum 2\nmap_Kd wood.png\nnewmtl glass\nKd 0 0 0\nNi 1.5\n\
                    d 0.2\nillum 4\nTf 0.9 0.9 1\n";
        let (ours, _) = parse_mtl(text).unwrap();
        let (theirs, _) = tobj::load_mtl_buf(&mut text.as_bytes()).unwrap();
        assert_eq!(ours.len(), theirs.len());
        for (a, b) in ours.iter().zip(&theirs) {
            assert_eq!(
                (&a.name, a.ka, a.kd, a.ks, a.ns, a.d),
                (&b.name, b.ambient, b.diffuse, b.specular, b.shininess, b.dissolve)
            );
            assert_eq!((a.ni, a.illum), (b.optical_density, b.illumination_model));
            assert_eq!(a.map(MapKey::Kd).map(|m| m.file.clone()), b.diffuse_texture);
            assert_eq!(a.tf.is_some(), b.unknown_param.contains_key("Tf"));
        }
    }

    #[test]
    fn lines_real_exporters_write_never_panic() {
        // Where tobj panics or keeps the wrong text, whitted is lenient and exact.
        let text = "Kd 1 1 1\nnewmtl\nKd 0.5\nKs\nKa 0.1 0.2\nNs abc\nnewmtl four\nKd 0.1 0.2 0.3 0.4\n\
                    map_Kd -s 1 1 1 -o 0.5 -bm 2 -clamp on tex\\wood grain.png\nTr 0.25\n\x01\x02 junk\n\
                    map_d\nbump -bm 0.5 n.png\nillum x\n";
        let (mats, problems) = parse_mtl(text).unwrap();
        assert_eq!(mats.len(), 2);
        assert_eq!(mats[0].name, "unnamed 1");
        assert_eq!(mats[0].kd, Some([0.5; 3]), "one value is grey");
        assert_eq!(mats[0].ks, None, "a key without a value is skipped");
        assert_eq!(mats[0].ka, None, "two values are no colour");
        assert_eq!(mats[0].ns, None);
        assert_eq!(mats[1].kd, Some([0.1, 0.2, 0.3]), "extra values are ignored");
        let map = mats[1].map(MapKey::Kd).unwrap();
        assert_eq!(
            (map.file.as_str(), map.options.lookup.wrap),
            ("tex/wood grain.png", [crate::scene::Wrap::Clamp; 2])
        );
        assert_eq!(mats[1].map(MapKey::Bump).unwrap().file, "n.png");
        assert_eq!(mats[1].map(MapKey::Bump).unwrap().options.bump, 0.5);
        assert_eq!(mats[1].map(MapKey::D), None);
        let four = from_mtl(&mats[1], false);
        assert_eq!(four.kt, Vec3::splat(0.25), "Tr without d");
        let both = mtl("newmtl x\nd 1\nTr 0.5\n");
        assert_eq!(both.kt, Vec3::ZERO, "Tr only when there is no d");
        for want in [
            "line 2: newmtl without",
            "line 4: Ks needs",
            "line 6: Ns needs",
            "line 12: map_d: no file name",
            "line 14: illum",
        ] {
            assert!(problems.iter().any(|p| p.starts_with(want)), "{want}: {problems:?}");
        }
        // Not UTF-8: decoded lossily, not dropped.
        let (lossy, _) = parse_mtl(&String::from_utf8_lossy(b"newmtl caf\xe9\nKd 0.2 0.2 0.2\n")).unwrap();
        assert_eq!(lossy[0].kd, Some([0.2; 3]));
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

    /// What exporters write, and what it renders as (docs in the README's MTL table).
    #[test]
    fn exporters_materials_look_as_their_tools_show_them() {
        // Blender: `Ka 1` is the diffuse colour itself, not a white ambient wash; `Ke` emits.
        let blender = mtl(
            "newmtl Material\nNs 323.999994\nKa 1.000000 1.000000 1.000000\nKd 0.800000 0.200000 0.100000\n\
             Ks 0.500000 0.500000 0.500000\nKe 0.100000 0.050000 0.000000\nNi 1.450000\nd 1.000000\nillum 2\n",
        );
        assert_eq!(blender.ka, blender.kd);
        assert_eq!(blender.ke, Vec3::new(0.1, 0.05, 0.0));
        assert_eq!(blender.ks, Vec3::splat(0.5), "a narrow highlight keeps Ks");
        // A dimmer Ka is that share of the diffuse colour.
        let dim = mtl("newmtl d\nKa 0.2 0.2 0.2\nKd 0.5 1 0.25\n");
        assert!((dim.ka - Vec3::new(0.1, 0.2, 0.05)).abs().max_element() < 1e-6);
        // 3ds Max: `Ns 0` with a strong `Ks` is a broad, weak highlight.
        let max = mtl("newmtl 01 - Default\nNs 0.0000\nNi 1.5000\nd 1.0000\nTr 0.0000\nTf 1.0000 1.0000 1.0000\n\
             illum 2\nKa 0.5882 0.5882 0.5882\nKd 0.5882 0.5882 0.5882\nKs 0.9000 0.9000 0.9000\nKe 0.0000 0.0000 0.0000\n");
        assert_eq!(max.ns, 1.0);
        assert!(max.ks.x < 0.9 * 0.4 && max.ks.x > 0.0, "{}", max.ks);
        assert_eq!(max.kt, Vec3::ZERO, "illum 2 ignores Tf");
        // Maya: `illum 4` with `Tf 1 1 1` and `Ni 1` is opaque.
        let maya =
            mtl("newmtl lambert2SG\nillum 4\nKd 0.40 0.60 0.20\nKa 0.00 0.00 0.00\nTf 1.00 1.00 1.00\nNi 1.00\n");
        assert_eq!((maya.kt, maya.kr, maya.ior), (Vec3::ZERO, Vec3::ZERO, 1.0));
        assert_eq!(maya.ka, Vec3::ZERO);
        // Real glass is still glass.
        let glass = mtl("newmtl glass\nillum 4\nKd 0 0 0\nKs 0.9 0.9 0.9\nTf 1 1 1\nNi 1.5\nd 0.1\n");
        assert_eq!((glass.kt, glass.kr, glass.ior), (Vec3::ONE, Vec3::splat(0.9), 1.5));
        // Mineways: textured blocks with `Ns 0` and no highlight.
        let mineways =
            mtl("newmtl Stone\nNs 0.000000\nKa 0.200000 0.200000 0.200000\nKd 1.000000 1.000000 1.000000\nKs 0 0 0\nillum 2\n");
        assert_eq!((mineways.ks, mineways.ka), (Vec3::ZERO, Vec3::splat(0.2)));
    }
}
