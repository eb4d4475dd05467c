//! The scene: objects (meshes, spheres, planes), materials, lights, camera and render settings,
//! loaded from a TOML scene file or a bare OBJ. Geometry ids are indices into `objects`, the same
//! for both backends.

mod camera;
mod description;
mod fast_obj;
mod light;
mod material;
mod mesh;
mod mtl;
pub mod obj;

pub use camera::{Camera, CameraRays};
pub use light::Light;
pub use material::{Checker, Material};
pub use mesh::Mesh;

use crate::error::{Error, Result};
use crate::geometry::{Aabb, Plane, Sphere};
use description::{LightDesc, ObjectDesc, SceneDesc};
use glam::Vec3;
use std::collections::HashMap;
use std::path::Path;

/// Image settings; the CLI may override them. `Default` is the one table of render defaults:
/// the scene file's `[render]` keys fall back to it.
#[derive(Clone, Debug, PartialEq)]
pub struct RenderSettings {
    /// Image width in pixels.
    pub width: u32,
    /// Image height in pixels.
    pub height: u32,
    /// Samples per pixel.
    pub samples: u32,
    /// Specular bounces after the primary hit.
    pub max_depth: u32,
    /// Colour of rays that leave the scene.
    pub background: Vec3,
    /// Ambient light `Ia`.
    pub ambient: Vec3,
}

impl Default for RenderSettings {
    fn default() -> Self {
        Self {
            width: 640,
            height: 480,
            samples: 1,
            max_depth: 5,
            background: Vec3::ZERO,
            ambient: Vec3::splat(0.1),
        }
    }
}

impl RenderSettings {
    /// What a bare mesh (an `.obj` given as the input) renders with: a larger image.
    pub fn for_bare_mesh() -> Self {
        Self {
            width: 800,
            height: 600,
            ..Self::default()
        }
    }
}

/// One geometry: its shape and its material (an index into `Scene::materials`).
#[derive(Clone, Debug)]
pub struct Object {
    /// Its geometry.
    pub shape: Shape,
    /// An index into `Scene::materials`.
    pub material: u32,
}

#[derive(Clone, Debug)]
/// The kinds of geometry.
pub enum Shape {
    /// A triangle mesh.
    Mesh(Mesh),
    /// An analytic sphere.
    Sphere(Sphere),
    /// An infinite plane (clipped to the scene's reach).
    Plane(Plane),
}

#[derive(Clone, Debug, Default)]
/// Everything a render needs: geometry, materials, lights, camera and settings.
pub struct Scene {
    /// The geometry; an object's index is its geometry id in both backends.
    pub objects: Vec<Object>,
    /// The materials; index 0 is the default grey.
    pub materials: Vec<Material>,
    /// The lights.
    pub lights: Vec<Light>,
    /// The camera; `finish` frames one on the geometry when there is none.
    pub camera: Option<Camera>,
    /// Image size, samples, depth, background, ambient.
    pub settings: RenderSettings,
    /// Things the user should hear about that did not stop loading.
    pub warnings: Vec<String>,
}

/// Most samples per pixel accepted.
pub const MAX_SAMPLES: u32 = 65536;
/// Deepest recursion accepted (each level is a stack frame of the integrator).
pub const MAX_DEPTH: u32 = 64;
/// The longest image side accepted, in pixels.
pub const MAX_IMAGE_SIDE: u32 = 65535;

/// How far an infinite plane reaches, in multiples of the scene's size. Embree's user geometry
/// needs finite bounds; both backends clip planes to this box (`Plane::reach`), so they agree.
pub const PLANE_REACH_FACTOR: f32 = 1000.0;

/// A path's extension in lower case (how inputs and outputs pick their format).
pub fn lowercase_extension(path: &Path) -> Option<String> {
    path.extension().and_then(|e| e.to_str()).map(str::to_ascii_lowercase)
}

impl Scene {
    /// Loads a `.toml` scene or a bare `.obj` mesh (auto-framed camera, default lights).
    pub fn load(path: &Path) -> Result<Scene> {
        match lowercase_extension(path).as_deref() {
            Some("toml") => Self::from_toml_file(path),
            Some("obj") => Self::from_obj(path),
            _ => Err(Error::InvalidInput(format!(
                "{}: unknown input type (expected a .toml scene or an .obj mesh)",
                path.display()
            ))),
        }
    }

    /// Loads a `.toml` scene.
    pub fn from_toml_file(path: &Path) -> Result<Scene> {
        let text = std::fs::read_to_string(path).map_err(|e| Error::io(path, e))?;
        let dir = path.parent().unwrap_or(Path::new("."));
        Self::from_toml_str(&text, dir).map_err(|e| match e {
            Error::InvalidInput(message) => Error::SceneFile {
                path: path.into(),
                message,
            },
            other => other,
        })
    }

    /// Parses a scene; mesh paths are relative to `dir`.
    pub fn from_toml_str(text: &str, dir: &Path) -> Result<Scene> {
        let desc: SceneDesc = toml::from_str(text).map_err(|e| Error::InvalidInput(e.to_string().trim_end().into()))?;
        let mut scene = Scene {
            materials: vec![Material::default_grey()],
            ..Default::default()
        };

        let c = &desc.camera;
        scene.camera = Some(Camera {
            position: c.position.into(),
            look_at: c.look_at.into(),
            up: c.up.into(),
            fov: c.fov,
        });
        let (r, d) = (&desc.render, RenderSettings::default());
        scene.settings = RenderSettings {
            width: r.width.unwrap_or(d.width),
            height: r.height.unwrap_or(d.height),
            samples: r.samples.unwrap_or(d.samples),
            max_depth: r.max_depth.unwrap_or(d.max_depth),
            background: r.background.map_or(d.background, |c| c.rgb()),
            ambient: r.ambient.map_or(d.ambient, |c| c.rgb()),
        };
        for l in &desc.lights {
            scene.lights.push(match *l {
                LightDesc::Point {
                    position,
                    intensity,
                    falloff,
                } => Light::Point {
                    position: position.into(),
                    intensity: intensity.rgb(),
                    inverse_square: falloff == description::Falloff::InverseSquare,
                },
                LightDesc::Directional { direction, intensity } => {
                    let d = Vec3::from(direction);
                    if d.length_squared() == 0.0 || !d.is_finite() {
                        return Err(Error::InvalidInput("directional light with a zero direction".into()));
                    }
                    Light::Directional {
                        direction: d.normalize(),
                        intensity: intensity.rgb(),
                    }
                }
            });
        }

        let mut by_name: HashMap<String, u32> = HashMap::new();
        for (name, m) in &desc.materials {
            let d = Material::default_grey();
            let col = |c: Option<description::ColorDesc>, v: Vec3| c.map(|c| c.rgb()).unwrap_or(v);
            let kd = col(m.kd, d.kd);
            let mat = Material {
                name: name.clone(),
                ka: col(m.ka, kd),
                kd,
                ks: col(m.ks, Vec3::ZERO),
                ns: m.ns.unwrap_or(32.0),
                kr: col(m.kr, Vec3::ZERO),
                kt: col(m.kt, Vec3::ZERO),
                nt: m.nt.unwrap_or(m.ns.unwrap_or(32.0)),
                ior: m.ior.unwrap_or(1.5),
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
            };
            if let Some(c) = &mat.checker {
                if !(c.size > 0.0 && c.size.is_finite()) {
                    return Err(Error::InvalidInput(format!(
                        "material '{name}': checker size must be positive"
                    )));
                }
            }
            if !(mat.ior > 0.0 && mat.ior.is_finite()) {
                return Err(Error::InvalidInput(format!("material '{name}': ior must be positive")));
            }
            by_name.insert(name.clone(), scene.materials.len() as u32);
            scene.materials.push(mat);
        }
        let lookup = |name: &Option<String>| -> Result<Option<u32>> {
            match name {
                None => Ok(None),
                Some(n) => by_name
                    .get(n)
                    .copied()
                    .map(Some)
                    .ok_or_else(|| Error::InvalidInput(format!("unknown material '{n}'"))),
            }
        };

        for o in &desc.objects {
            match o {
                ObjectDesc::Sphere {
                    center,
                    radius,
                    material,
                } => {
                    let center = Vec3::from(*center);
                    if !(*radius > 0.0 && radius.is_finite() && center.is_finite()) {
                        return Err(Error::InvalidInput(format!(
                            "sphere at {center:?}: radius must be positive and finite, got {radius}"
                        )));
                    }
                    let material = lookup(material)?.unwrap_or(0);
                    scene.objects.push(Object {
                        shape: Shape::Sphere(Sphere::new(center, *radius)),
                        material,
                    });
                }
                ObjectDesc::Plane {
                    normal,
                    point,
                    material,
                } => {
                    let n = Vec3::from(*normal);
                    if n.length_squared() == 0.0 || !n.is_finite() || !Vec3::from(*point).is_finite() {
                        return Err(Error::InvalidInput(format!("plane with an unusable normal {n:?}")));
                    }
                    let material = lookup(material)?.unwrap_or(0);
                    scene.objects.push(Object {
                        shape: Shape::Plane(Plane::new(n, (*point).into())),
                        material,
                    });
                }
                ObjectDesc::Mesh {
                    path,
                    material,
                    scale,
                    translate,
                } => {
                    let over = lookup(material)?;
                    let file = dir.join(path);
                    let meshes = obj::load(&file, &mut scene.materials, &mut scene.warnings)?;
                    let s = scale.map(|s| s.vec()).unwrap_or(Vec3::ONE);
                    let t = translate.map(Vec3::from).unwrap_or(Vec3::ZERO);
                    if !s.is_finite() || s.cmpeq(Vec3::ZERO).any() || !t.is_finite() {
                        return Err(Error::InvalidInput(format!(
                            "mesh '{path}': scale must be non-zero and finite"
                        )));
                    }
                    for mut lm in meshes {
                        lm.mesh.transform(s, t);
                        let material = over.or(lm.material).unwrap_or(0);
                        scene.objects.push(Object {
                            shape: Shape::Mesh(lm.mesh),
                            material,
                        });
                    }
                }
            }
        }
        scene.finish()?;
        Ok(scene)
    }

    /// A bare OBJ: camera framed on its bounds, two directional lights, default settings.
    pub fn from_obj(path: &Path) -> Result<Scene> {
        let mut materials = vec![Material::default_grey()];
        let mut warnings = Vec::new();
        let objects = obj::load(path, &mut materials, &mut warnings)?
            .into_iter()
            .map(|lm| Object {
                shape: Shape::Mesh(lm.mesh),
                material: lm.material.unwrap_or(0),
            })
            .collect();
        let mut scene = Self::framed(objects, materials)?;
        scene.warnings = warnings;
        Ok(scene)
    }

    /// Objects with a camera framed on their bounds, two directional lights and default
    /// settings: what a bare mesh gets. `materials[0]` should be the default material.
    pub fn framed(objects: Vec<Object>, materials: Vec<Material>) -> Result<Scene> {
        let mut scene = Scene {
            objects,
            materials,
            ..Default::default()
        };
        scene.settings = RenderSettings::for_bare_mesh();
        scene.camera = Some(scene.framing_camera(40.0));
        let view = scene
            .camera
            .map(|c| (c.look_at - c.position).normalize())
            .unwrap_or(-Vec3::Z);
        let right = view.cross(Vec3::Y).normalize_or_zero();
        scene.lights = vec![
            // Key from the upper left behind the camera, a dimmer fill from the right.
            Light::Directional {
                direction: (view - 0.6 * right - 0.8 * Vec3::Y).normalize(),
                intensity: Vec3::splat(0.85),
            },
            Light::Directional {
                direction: (view + 0.8 * right - 0.2 * Vec3::Y).normalize(),
                intensity: Vec3::splat(0.3),
            },
        ];
        scene.finish()?;
        Ok(scene)
    }

    /// A camera that sees the whole of the finite geometry, from the front and a little above.
    pub fn framing_camera(&self, fov: f32) -> Camera {
        let b = self.geometry_bounds();
        let (center, radius) = if b.is_empty() {
            (Vec3::ZERO, 1.0)
        } else {
            (b.center(), (0.5 * b.diagonal()).max(1e-6))
        };
        let dist = radius / (0.5 * fov.to_radians()).sin() * 1.05;
        let dir = Vec3::new(0.35, 0.3, 1.0).normalize();
        Camera {
            position: center + dir * dist,
            look_at: center,
            up: Vec3::Y,
            fov,
        }
    }

    /// Bounds of the finite geometry (meshes and spheres).
    pub fn geometry_bounds(&self) -> Aabb {
        let mut b = Aabb::EMPTY;
        for o in &self.objects {
            match &o.shape {
                Shape::Mesh(m) => b = b.union(&m.bounds()),
                Shape::Sphere(s) => b = b.union(&s.bounds()),
                Shape::Plane(_) => {}
            }
        }
        b
    }

    /// Checks settings and camera, and gives planes their reach.
    pub fn finish(&mut self) -> Result<()> {
        let s = &self.settings;
        if s.width == 0 || s.height == 0 {
            return Err(Error::InvalidInput(format!(
                "image size {}x{} has no pixels",
                s.width, s.height
            )));
        }
        if s.samples == 0 {
            return Err(Error::InvalidInput("samples must be at least 1".into()));
        }
        if s.samples > MAX_SAMPLES {
            return Err(Error::InvalidInput(format!(
                "{} samples per pixel is more than the {MAX_SAMPLES} allowed",
                s.samples
            )));
        }
        if s.max_depth > MAX_DEPTH {
            return Err(Error::InvalidInput(format!(
                "max_depth {} is more than the {MAX_DEPTH} allowed",
                s.max_depth
            )));
        }
        if s.width > MAX_IMAGE_SIDE || s.height > MAX_IMAGE_SIDE {
            return Err(Error::InvalidInput(format!(
                "image size {}x{} is larger than the {MAX_IMAGE_SIDE} pixels a side allowed",
                s.width, s.height
            )));
        }
        for (what, c) in [("background", s.background), ("ambient", s.ambient)] {
            if !c.is_finite() || c.min_element() < 0.0 {
                return Err(Error::InvalidInput(format!(
                    "{what} must be finite and non-negative, got {c:?}"
                )));
            }
        }
        for l in &self.lights {
            let i = l.intensity();
            let p = match l {
                Light::Point { position, .. } => *position,
                Light::Directional { direction, .. } => *direction,
            };
            if !i.is_finite() || i.min_element() < 0.0 || !p.is_finite() {
                return Err(Error::InvalidInput(format!(
                    "light {l:?}: position/direction must be finite, intensity finite and non-negative"
                )));
            }
        }
        for m in &self.materials {
            let colors = [m.ka, m.kd, m.ks, m.kr, m.kt];
            if colors.iter().any(|c| !c.is_finite() || c.min_element() < 0.0)
                || !(m.ns.is_finite() && m.nt.is_finite() && m.ns >= 0.0 && m.nt >= 0.0)
                || !(m.ior.is_finite() && m.ior > 0.0)
            {
                return Err(Error::InvalidInput(format!(
                    "material '{}': coefficients must be finite and non-negative, ior positive",
                    m.name
                )));
            }
        }
        if self.camera.is_none() {
            self.camera = Some(self.framing_camera(45.0));
        }
        if let Some(c) = &self.camera {
            c.validate().map_err(Error::InvalidInput)?;
        }
        // Everything a ray can reach from: geometry, the eye, point lights.
        let mut b = self.geometry_bounds();
        if let Some(c) = &self.camera {
            b.grow(c.position);
            b.grow(c.look_at);
        }
        for l in &self.lights {
            if let Light::Point { position, .. } = l {
                b.grow(*position);
            }
        }
        for o in &self.objects {
            if let Shape::Plane(p) = &o.shape {
                // Include the foot of the plane so a plane far from everything is still seen.
                b.grow(-p.d * p.normal);
            }
        }
        let half = PLANE_REACH_FACTOR * b.diagonal().max(1.0);
        let reach = Aabb::new(b.center() - Vec3::splat(half), b.center() + Vec3::splat(half));
        for o in &mut self.objects {
            if let Shape::Plane(p) = &mut o.shape {
                p.reach = reach;
            }
        }
        Ok(())
    }

    /// The camera (the framing camera when the scene has none).
    pub fn camera(&self) -> Camera {
        self.camera.unwrap_or_else(|| self.framing_camera(45.0))
    }

    /// Triangles over all meshes.
    pub fn triangle_count(&self) -> usize {
        self.objects
            .iter()
            .map(|o| {
                if let Shape::Mesh(m) = &o.shape {
                    m.triangle_count()
                } else {
                    0
                }
            })
            .sum()
    }

    /// Objects whose shape satisfies `f`.
    pub fn count(&self, f: impl Fn(&Shape) -> bool) -> usize {
        self.objects.iter().filter(|o| f(&o.shape)).count()
    }

    /// The material of a geometry.
    pub fn material(&self, geom_id: u32) -> &Material {
        &self.materials[self.objects[geom_id as usize].material as usize]
    }
}
