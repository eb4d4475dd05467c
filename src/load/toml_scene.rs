//! A TOML scene file made into a [`Scene`]: every value checked where it is read, and every
//! error naming its own key and line.

use super::description::{
    AnimationDesc, CameraDesc, ColorDesc, Falloff, LightDesc, MaterialDesc, ObjectDesc, SceneDesc, TransformDesc,
};
use super::{obj, placements};
use crate::error::{Error, Result};
use crate::geometry::{Plane, Sphere};
use crate::scene::{
    Animation, Camera, CameraKey, Checker, Instance, Light, Material, Object, Prototype, RenderSettings, Scene, Shape,
};
use glam::{Affine3A, Vec3};
use std::collections::HashMap;
use std::path::{Path, PathBuf};
use toml::Spanned;

/// Parses a scene; mesh paths are relative to `dir`.
pub(super) fn from_toml_str(text: &str, dir: &Path) -> Result<Scene> {
    let desc: SceneDesc = toml::from_str(text).map_err(|e| Error::InvalidInput(e.to_string().trim_end().into()))?;
    let doc = Doc { text };
    let mut scene = Scene {
        materials: vec![Material::default_grey()],
        ..Default::default()
    };
    scene.camera = Some(camera(&doc, &desc.camera)?);
    let (r, d) = (&desc.render, RenderSettings::default());
    // Each count in its range, checked where it is read so that the message has its line.
    let count = |v: &Option<Spanned<u32>>, default: u32, name: &str, range: std::ops::RangeInclusive<u32>| {
        let Some(v) = v else {
            return Ok(default);
        };
        let x = *v.get_ref();
        if range.contains(&x) {
            Ok(x)
        } else {
            Err(doc.at(
                v,
                format!("{name} must be from {} to {}, got {x}", range.start(), range.end()),
            ))
        }
    };
    scene.settings = RenderSettings {
        width: count(&r.width, d.width, "width", 1..=crate::scene::MAX_IMAGE_SIDE)?,
        height: count(&r.height, d.height, "height", 1..=crate::scene::MAX_IMAGE_SIDE)?,
        samples: count(&r.samples, d.samples, "samples", 1..=crate::scene::MAX_SAMPLES)?,
        max_depth: count(&r.max_depth, d.max_depth, "max_depth", 0..=crate::scene::MAX_DEPTH)?,
        background: r
            .background
            .as_ref()
            .map_or(Ok(d.background), |c| doc.colour(c, "background"))?,
        ambient: r.ambient.as_ref().map_or(Ok(d.ambient), |c| doc.colour(c, "ambient"))?,
    };
    for (k, l) in desc.lights.iter().enumerate() {
        scene.lights.push(light(&doc, k + 1, l)?);
    }
    let mut by_name: HashMap<String, u32> = HashMap::new();
    for (name, m) in &desc.materials {
        let mat = material(name, m.get_ref()).map_err(|e| doc.at(m, e))?;
        by_name.insert(name.clone(), scene.materials.len() as u32);
        scene.materials.push(mat);
    }
    let mut meshes = SharedMeshes {
        uses: mesh_uses(&doc, dir, &desc.objects)?,
        loaded: HashMap::new(),
    };
    for (k, o) in desc.objects.iter().enumerate() {
        add_object(&doc, dir, k + 1, o, &by_name, &mut meshes, &mut scene)?;
    }
    if let Some(a) = &desc.animation {
        scene.animation = Some(animation(&doc, a, &scene)?);
    }
    scene.finish()?;
    Ok(scene)
}

/// The file's text, for turning spans into line numbers.
struct Doc<'a> {
    text: &'a str,
}

impl Doc<'_> {
    fn line<T>(&self, s: &Spanned<T>) -> usize {
        let at = s.span().start.min(self.text.len());
        self.text[..at].matches('\n').count() + 1
    }

    /// An error at a value's line.
    fn at<T>(&self, s: &Spanned<T>, message: impl std::fmt::Display) -> Error {
        Error::InvalidInput(format!("line {}: {message}", self.line(s)))
    }

    fn finite3(&self, v: &Spanned<[f32; 3]>, what: &str) -> Result<Vec3> {
        let x = Vec3::from(*v.get_ref());
        if !x.is_finite() {
            return Err(self.at(v, format!("{what} must be finite, got {}", show(x))));
        }
        Ok(x)
    }

    fn colour(&self, c: &Spanned<ColorDesc>, what: &str) -> Result<Vec3> {
        let x = c.get_ref().rgb();
        if !x.is_finite() || x.min_element() < 0.0 {
            return Err(self.at(c, format!("{what} must be finite and non-negative, got {}", show(x))));
        }
        Ok(x)
    }

    fn number(&self, v: &Spanned<f32>, what: &str) -> Result<f32> {
        let x = *v.get_ref();
        if !x.is_finite() {
            return Err(self.at(v, format!("{what} must be finite, got {x}")));
        }
        Ok(x)
    }
}

/// A vector as the scene file writes it.
fn show(v: Vec3) -> String {
    format!("[{}, {}, {}]", v.x, v.y, v.z)
}

fn camera(doc: &Doc, c: &CameraDesc) -> Result<Camera> {
    let position = doc.finite3(&c.position, "camera position")?;
    let look_at = doc.finite3(&c.look_at, "camera look_at")?;
    if look_at == position {
        return Err(doc.at(&c.look_at, "camera look_at equals its position"));
    }
    let up = match &c.up {
        Some(u) => {
            let up = doc.finite3(u, "camera up")?;
            if up == Vec3::ZERO {
                return Err(doc.at(u, "camera up is [0, 0, 0]; it needs a direction"));
            }
            if (look_at - position).normalize().cross(up.normalize()).length() < 1e-6 {
                return Err(doc.at(u, "camera up is parallel to its view direction"));
            }
            up
        }
        None => Vec3::Y,
    };
    let fov = match &c.fov {
        Some(f) => {
            let fov = doc.number(f, "camera fov")?;
            if !(fov > 0.0 && fov < 180.0) {
                return Err(doc.at(f, format!("camera fov must be in (0, 180) degrees, got {fov}")));
            }
            fov
        }
        None => 45.0,
    };
    let camera = Camera {
        position,
        look_at,
        up,
        fov,
    };
    camera.validate().map_err(|e| doc.at(&c.position, e))?;
    Ok(camera)
}

/// Refuses a key that the table's kind does not take.
fn unused<T>(doc: &Doc, key: &Option<Spanned<T>>, name: &str, what: &str) -> Result<()> {
    match key {
        Some(k) => Err(doc.at(k, format!("{what} has no `{name}`"))),
        None => Ok(()),
    }
}

/// A key the table's kind needs.
fn needed<'k, T>(
    doc: &Doc,
    key: &'k Option<Spanned<T>>,
    name: &str,
    what: &str,
    table: &Spanned<impl Sized>,
) -> Result<&'k Spanned<T>> {
    key.as_ref()
        .ok_or_else(|| doc.at(table, format!("{what} needs `{name}`")))
}

fn light(doc: &Doc, k: usize, l: &Spanned<LightDesc>) -> Result<Light> {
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

fn material(name: &str, m: &MaterialDesc) -> std::result::Result<Material, String> {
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

/// Mesh files by resolved path: how many copies the scene places of each (a file placed more
/// than once is loaded once and instanced), and the prototypes of those loaded so far with
/// their file materials.
struct SharedMeshes {
    uses: HashMap<PathBuf, usize>,
    loaded: HashMap<PathBuf, Vec<(u32, Option<u32>)>>,
}

/// The key two mesh objects share when they name one file (and ask for the same smoothing).
fn mesh_key(file: &Path, smooth: bool) -> PathBuf {
    let mut key = std::fs::canonicalize(file).unwrap_or_else(|_| file.to_path_buf());
    if smooth {
        key.as_mut_os_string().push("\0smooth");
    }
    key
}

/// Counts every mesh file's placements, and refuses a scene whose instances would not fit in
/// memory before anything is loaded.
fn mesh_uses(doc: &Doc, dir: &Path, objects: &[Spanned<ObjectDesc>]) -> Result<HashMap<PathBuf, usize>> {
    let mut uses: HashMap<PathBuf, usize> = HashMap::new();
    for o in objects {
        let d = o.get_ref();
        let Some(path) = d.path.as_ref().filter(|_| d.kind.get_ref() == "mesh") else {
            continue;
        };
        let copies = match &d.instances {
            Some(csv) => placements::count_rows(&dir.join(csv.get_ref())).map_err(|e| doc.at(csv, e))?,
            None => 1,
        };
        let smooth = d.smooth.as_ref().is_some_and(|s| *s.get_ref());
        *uses.entry(mesh_key(&dir.join(path.get_ref()), smooth)).or_default() += copies;
    }
    let instances: usize = uses.values().filter(|&&n| n > 1).sum();
    let need = instances as u64 * crate::scene::INSTANCE_BYTES;
    if let Some(available) = crate::util::memory::available_bytes() {
        if need > available {
            let gib = |b: u64| b as f64 / (1u64 << 30) as f64;
            return Err(Error::InvalidInput(format!(
                "the scene places {instances} instances, which would need about {:.1} GiB of memory \
                 ({:.1} GiB available)",
                gib(need),
                gib(available)
            )));
        }
    }
    Ok(uses)
}

fn add_object(
    doc: &Doc,
    dir: &Path,
    k: usize,
    o: &Spanned<ObjectDesc>,
    by_name: &HashMap<String, u32>,
    meshes: &mut SharedMeshes,
    scene: &mut Scene,
) -> Result<()> {
    let d = o.get_ref();
    let kind = d.kind.get_ref().as_str();
    let what = format!("[[objects]] entry {k} ({kind})");
    let material = match &d.material {
        None => None,
        Some(n) => Some(
            by_name
                .get(n.get_ref())
                .copied()
                .ok_or_else(|| doc.at(n, format!("unknown material '{}'", n.get_ref())))?,
        ),
    };
    match kind {
        "sphere" => {
            for (key, name) in [(&d.normal, "normal"), (&d.point, "point"), (&d.translate, "translate")] {
                unused(doc, key, name, &what)?;
            }
            unused(doc, &d.path, "path", &what)?;
            unused(doc, &d.scale, "scale", &what)?;
            unused(doc, &d.instances, "instances", &what)?;
            unused(doc, &d.smooth, "smooth", &what)?;
            let center = doc.finite3(needed(doc, &d.center, "center", &what, o)?, "sphere center")?;
            let r = needed(doc, &d.radius, "radius", &what, o)?;
            let radius = *r.get_ref();
            if !(radius > 0.0 && radius.is_finite()) {
                return Err(doc.at(r, format!("sphere radius must be positive and finite, got {radius}")));
            }
            scene.objects.push(Object {
                shape: Shape::Sphere(Sphere::new(center, radius)),
                material: material.unwrap_or(0),
            });
        }
        "plane" => {
            for (key, name) in [(&d.center, "center"), (&d.translate, "translate")] {
                unused(doc, key, name, &what)?;
            }
            unused(doc, &d.radius, "radius", &what)?;
            unused(doc, &d.path, "path", &what)?;
            unused(doc, &d.scale, "scale", &what)?;
            unused(doc, &d.instances, "instances", &what)?;
            unused(doc, &d.smooth, "smooth", &what)?;
            let nk = needed(doc, &d.normal, "normal", &what, o)?;
            let n = doc.finite3(nk, "plane normal")?;
            if n == Vec3::ZERO {
                return Err(doc.at(nk, "plane normal is [0, 0, 0]; it needs a direction"));
            }
            let point = doc.finite3(needed(doc, &d.point, "point", &what, o)?, "plane point")?;
            scene.objects.push(Object {
                shape: Shape::Plane(Plane::new(n, point)),
                material: material.unwrap_or(0),
            });
        }
        "mesh" => {
            for (key, name) in [(&d.center, "center"), (&d.normal, "normal"), (&d.point, "point")] {
                unused(doc, key, name, &what)?;
            }
            unused(doc, &d.radius, "radius", &what)?;
            let path = needed(doc, &d.path, "path", &what, o)?;
            let m = mesh_transform(doc, o)?;
            let file = dir.join(path.get_ref());
            let smooth = d.smooth.as_ref().is_some_and(|s| *s.get_ref());
            let key = mesh_key(&file, smooth);
            let to_world: Vec<_> = match &d.instances {
                Some(csv) => placements::read(&dir.join(csv.get_ref()))
                    .map_err(|e| doc.at(csv, format!("{what}: {e}")))?
                    .iter()
                    .map(|p| p.to_world() * m)
                    .collect(),
                None => vec![m],
            };
            let library = obj::Library {
                materials: &mut scene.materials,
                images: &mut scene.images,
                warnings: &mut scene.warnings,
            };
            let load = |library| {
                let meshes = super::load_meshes(&file, library).map_err(|e| doc.at(path, format!("{what}: {e}")))?;
                Ok::<_, Error>(if smooth {
                    meshes
                        .into_iter()
                        .map(|lm| obj::LoadedMesh {
                            mesh: lm.mesh.smoothed(),
                            ..lm
                        })
                        .collect()
                } else {
                    meshes
                })
            };
            if meshes.uses.get(&key).copied().unwrap_or(1) <= 1 {
                // Placed once: a plain mesh in world space, with no instance overhead.
                for mut lm in load(library)? {
                    lm.mesh.transform(to_world[0]);
                    scene.objects.push(Object {
                        shape: Shape::Mesh(lm.mesh),
                        material: material.or(lm.material).unwrap_or(0),
                    });
                }
                return Ok(());
            }
            let parts = match meshes.loaded.get(&key) {
                Some(parts) => parts.clone(),
                None => {
                    let mut parts = Vec::new();
                    for lm in load(library)? {
                        parts.push((scene.prototypes.len() as u32, lm.material));
                        scene.prototypes.push(Prototype::new(lm.mesh));
                    }
                    meshes.loaded.insert(key, parts.clone());
                    parts
                }
            };
            scene.objects.reserve(to_world.len() * parts.len());
            for placement in to_world {
                for &(prototype, file_material) in &parts {
                    scene.objects.push(Object {
                        shape: Shape::Instance(Instance::new(prototype, placement)),
                        material: material.or(file_material).unwrap_or(0),
                    });
                }
            }
        }
        other => {
            return Err(doc.at(
                &d.kind,
                format!("unknown object kind '{other}' (expected sphere, plane or mesh)"),
            ))
        }
    }
    Ok(())
}

/// A mesh object's placement: `scale`, `rotate` (degrees about X, then Y, then Z) and
/// `translate` in that order, or a `transform`; refused if singular or not finite.
fn mesh_transform(doc: &Doc, o: &Spanned<ObjectDesc>) -> Result<Affine3A> {
    let d = o.get_ref();
    let srt = |scale: Vec3, rotate: Vec3, translate: Vec3| {
        let r = rotate * (std::f32::consts::PI / 180.0);
        Affine3A::from_translation(translate)
            * Affine3A::from_rotation_z(r.z)
            * Affine3A::from_rotation_y(r.y)
            * Affine3A::from_rotation_x(r.x)
            * Affine3A::from_scale(scale)
    };
    let m = match &d.transform {
        Some(t) => {
            for (key, name) in [
                (d.scale.is_some(), "scale"),
                (d.rotate.is_some(), "rotate"),
                (d.translate.is_some(), "translate"),
            ] {
                if key {
                    return Err(doc.at(t, format!("give either transform or {name}, not both")));
                }
            }
            match t.get_ref() {
                TransformDesc::Matrix(rows) => {
                    if rows[3] != [0.0, 0.0, 0.0, 1.0] {
                        return Err(doc.at(
                            t,
                            format!(
                                "transform's last row must be [0, 0, 0, 1] (an affine map), got {:?}",
                                rows[3]
                            ),
                        ));
                    }
                    let c = |j: usize| Vec3::new(rows[0][j], rows[1][j], rows[2][j]);
                    Affine3A::from_cols(c(0).into(), c(1).into(), c(2).into(), c(3).into())
                }
                TransformDesc::Steps(steps) => steps.iter().fold(Affine3A::IDENTITY, |m, s| {
                    let scale = s.scale.map(|s| s.vec()).unwrap_or(Vec3::ONE);
                    let rotate = s.rotate.map(Vec3::from).unwrap_or(Vec3::ZERO);
                    let translate = s.translate.map(Vec3::from).unwrap_or(Vec3::ZERO);
                    srt(scale, rotate, translate) * m
                }),
            }
        }
        None => {
            let scale = match &d.scale {
                Some(s) => {
                    let v = s.get_ref().vec();
                    if !v.is_finite() || v.cmpeq(Vec3::ZERO).any() {
                        return Err(doc.at(s, format!("mesh scale must be non-zero and finite, got {}", show(v))));
                    }
                    v
                }
                None => Vec3::ONE,
            };
            let rotate = match &d.rotate {
                Some(r) => doc.finite3(r, "mesh rotate")?,
                None => Vec3::ZERO,
            };
            let translate = match &d.translate {
                Some(t) => doc.finite3(t, "mesh translate")?,
                None => Vec3::ZERO,
            };
            srt(scale, rotate, translate)
        }
    };
    let det = m.matrix3.determinant();
    let finite = m.matrix3.is_finite() && m.translation.is_finite();
    if !finite || !det.is_normal() {
        let what = if !finite {
            "is not finite"
        } else {
            "is singular (it flattens the mesh)"
        };
        let message = format!("mesh transform {what}");
        return Err(match &d.transform {
            Some(t) => doc.at(t, message),
            None => doc.at(o, message),
        });
    }
    Ok(m)
}

fn animation(doc: &Doc, a: &AnimationDesc, scene: &Scene) -> Result<Animation> {
    let still = scene.camera();
    match (&a.turntable, a.camera.is_empty()) {
        (Some(t), true) => {
            let d = t.get_ref();
            if d.frames == 0 {
                return Err(doc.at(t, "a turntable needs at least 1 frame"));
            }
            let axis = Vec3::from(d.axis.unwrap_or([0.0, 1.0, 0.0]));
            if !axis.is_finite() || axis == Vec3::ZERO {
                return Err(doc.at(
                    t,
                    format!("turntable axis must be a finite direction, got {}", show(axis)),
                ));
            }
            let b = scene.geometry_bounds();
            let center = if b.is_empty() { still.look_at } else { b.center() };
            Ok(Animation::Turntable {
                frames: d.frames,
                axis: axis.normalize(),
                center,
                camera: still,
            })
        }
        (Some(t), false) => Err(doc.at(t, "[animation] has both keyframes and a turntable; choose one")),
        (None, true) => Err(Error::InvalidInput(
            "[animation] needs [[animation.camera]] keyframes or a turntable".into(),
        )),
        (None, false) => {
            let mut keys: Vec<CameraKey> = Vec::new();
            for k in &a.camera {
                let d = k.get_ref();
                let v3 = |v: &Option<Spanned<[f32; 3]>>, what: &str, or: Vec3| match v {
                    Some(v) => doc.finite3(v, what),
                    None => Ok(or),
                };
                let camera = Camera {
                    position: v3(&d.position, "keyframe position", still.position)?,
                    look_at: v3(&d.look_at, "keyframe look_at", still.look_at)?,
                    up: v3(&d.up, "keyframe up", still.up)?,
                    fov: match &d.fov {
                        Some(f) => doc.number(f, "keyframe fov")?,
                        None => still.fov,
                    },
                };
                camera
                    .validate()
                    .map_err(|e| doc.at(k, format!("keyframe at frame {}: {e}", d.frame)))?;
                if keys.iter().any(|x| x.frame == d.frame) {
                    return Err(doc.at(k, format!("two keyframes at frame {}", d.frame)));
                }
                keys.push(CameraKey { frame: d.frame, camera });
            }
            keys.sort_by_key(|k| k.frame);
            Ok(Animation::Keys(keys))
        }
    }
}
