//! A TOML scene file made into a [`Scene`]: every value checked where it is read, and every
//! error naming its own key and line. This file reads the file, its camera and its settings;
//! `lights.rs`, `materials.rs`, `objects.rs` and `animation.rs` each read their tables.

mod animation;
mod lights;
mod materials;
mod objects;

use self::animation::animation;
use self::lights::light;
use self::materials::material;
use self::objects::{add_object, mesh_uses, SharedMeshes};
use super::description::{
    AnimationDesc, CameraDesc, ColorDesc, EnvironmentDesc, Falloff, LightDesc, MaterialDesc, ObjectDesc, SceneDesc,
    TransformDesc,
};
use super::{obj, placements};
use crate::error::{Error, Result};
use crate::geometry::{Plane, Sphere};
use crate::scene::{
    Animation, Camera, CameraKey, Checker, Environment, Instance, Light, Material, Object, Prototype, RenderSettings,
    Scene, SettingsLayer, Shape,
};
use glam::{Affine3A, Vec3};
use std::collections::{BTreeMap, HashMap};
use std::path::{Path, PathBuf};
use toml::Spanned;

/// Parses a scene; mesh paths are relative to `dir`.
pub(super) fn from_toml_str(text: &str, dir: &Path) -> Result<Scene> {
    let desc: SceneDesc = toml::from_str(text)
        .map_err(|e| Error::InvalidInput(super::suggest::with_suggestion(e.to_string().trim_end())))?;
    let doc = Doc { text };
    let mut scene = Scene {
        materials: vec![Material::default_grey()],
        ..Default::default()
    };
    scene.camera = Some(camera(&doc, &desc.camera)?);
    scene.file_settings = render_settings(&doc, &desc.render)?;
    scene.settings = RenderSettings::resolve(&[&scene.file_settings]).map_err(Error::InvalidInput)?;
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
    if let Some(e) = &desc.environment {
        let path = dir.join(e.get_ref().path.get_ref());
        scene.environment = Some(environment(&doc, e, &path)?);
        scene.sources.push(path);
    }
    scene.finish()?;
    Ok(scene)
}

/// The `[environment]` table, its image read from `path`.
fn environment(doc: &Doc, e: &Spanned<EnvironmentDesc>, path: &Path) -> Result<Environment> {
    let d = e.get_ref();
    let intensity = match &d.intensity {
        Some(c) => doc.colour(c, "environment intensity")?,
        None => Vec3::ONE,
    };
    let rotate = match &d.rotate {
        Some(r) => doc.number(r, "environment rotate")?,
        None => 0.0,
    };
    let up = match &d.up {
        Some(u) => doc.finite3(u, "environment up")?,
        None => Vec3::Y,
    };
    let image = crate::scene::Image::load(path)
        .map_err(|why| doc.at(&d.path, format!("environment map {}: {why}", path.display())))?;
    Environment::new(image, intensity, rotate, up, d.ambient.unwrap_or(false)).map_err(|why| doc.at(e, why))
}

/// The file's text, for turning spans into line numbers.
pub(super) struct Doc<'a> {
    text: &'a str,
}

impl Doc<'_> {
    pub(super) fn line<T>(&self, s: &Spanned<T>) -> usize {
        let at = s.span().start.min(self.text.len());
        self.text[..at].matches('\n').count() + 1
    }

    /// An error at a value's line.
    pub(super) fn at<T>(&self, s: &Spanned<T>, message: impl std::fmt::Display) -> Error {
        Error::InvalidInput(format!("line {}: {message}", self.line(s)))
    }

    pub(super) fn finite3(&self, v: &Spanned<[f32; 3]>, what: &str) -> Result<Vec3> {
        let x = Vec3::from(*v.get_ref());
        if !x.is_finite() {
            return Err(self.at(v, format!("{what} must be finite, got {}", show(x))));
        }
        Ok(x)
    }

    pub(super) fn colour(&self, c: &Spanned<ColorDesc>, what: &str) -> Result<Vec3> {
        let x = c.get_ref().rgb();
        if !x.is_finite() || x.min_element() < 0.0 {
            return Err(self.at(c, format!("{what} must be finite and non-negative, got {}", show(x))));
        }
        Ok(x)
    }

    pub(super) fn number(&self, v: &Spanned<f32>, what: &str) -> Result<f32> {
        let x = *v.get_ref();
        if !x.is_finite() {
            return Err(self.at(v, format!("{what} must be finite, got {x}")));
        }
        Ok(x)
    }
}

/// The `[render]` table, key by key so that an error names its key's line: each value is
/// read as the settings' own type and passes their check.
fn render_settings(doc: &Doc, table: &BTreeMap<String, Spanned<toml::Value>>) -> Result<SettingsLayer> {
    let mut layer = SettingsLayer::default();
    for (key, value) in table {
        let mut one = toml::Table::new();
        one.insert(key.clone(), value.get_ref().clone());
        let read: SettingsLayer = toml::Value::Table(one).try_into().map_err(|e: toml::de::Error| {
            doc.at(
                value,
                format!("[render] {}", super::suggest::with_suggestion(e.message())),
            )
        })?;
        read.check().map_err(|e| doc.at(value, e))?;
        layer = layer.with(&read);
    }
    Ok(layer)
}

/// A vector as the scene file writes it.
pub(super) fn show(v: Vec3) -> String {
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
pub(super) fn unused<T>(doc: &Doc, key: &Option<Spanned<T>>, name: &str, what: &str) -> Result<()> {
    match key {
        Some(k) => Err(doc.at(k, format!("{what} has no `{name}`"))),
        None => Ok(()),
    }
}

/// A key the table's kind needs.
pub(super) fn needed<'k, T>(
    doc: &Doc,
    key: &'k Option<Spanned<T>>,
    name: &str,
    what: &str,
    table: &Spanned<impl Sized>,
) -> Result<&'k Spanned<T>> {
    key.as_ref()
        .ok_or_else(|| doc.at(table, format!("{what} needs `{name}`")))
}
