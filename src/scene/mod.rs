//! The scene model: objects (meshes, spheres, planes, instances), materials, lights, camera and
//! render settings. Geometry ids are indices into `objects`, the same for both backends. Files
//! become scenes in `load/`.

mod animation;
mod camera;
mod environment;
mod footprint;
mod hit_point;
mod instance;
mod light;
mod material;
pub(crate) mod mesh;
pub mod pbr;
pub mod smooth;
pub mod tangents;
mod texture;
mod up_axis;

pub use animation::{Animation, CameraKey};
pub use camera::{Camera, CameraRays};
pub use environment::Environment;
pub use footprint::Footprint;
pub use instance::{Instance, Prototype, INSTANCE_BYTES};
pub use light::Light;
pub use material::{
    highlight_scale, AlphaMap, BumpMap, Checker, Coefficients, Maps, Material, NormalMap, ALPHA_CUTOFF,
};
pub use mesh::Mesh;
pub use texture::{Channel, Image, Lookup, TextureRef, Wrap, MAX_ANISOTROPY, MAX_TEXTURE_SIDE};
pub use up_axis::UpAxis;

use crate::error::{Error, Result};
use crate::geometry::{Aabb, Plane, Sphere};
use glam::Vec3;
use std::path::Path;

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
    /// A placement of a mesh that several objects share (one of `Scene::prototypes`).
    Instance(Instance),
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
    /// The meshes that instance objects share, each loaded once.
    pub prototypes: Vec<Prototype>,
    /// The materials; index 0 is the default grey.
    pub materials: Vec<Material>,
    /// The images the materials' maps use.
    pub images: Vec<Image>,
    /// The lights.
    pub lights: Vec<Light>,
    /// What rays that leave the scene see, if not the background colour.
    pub environment: Option<Environment>,
    /// The camera; `finish` frames one on the geometry when there is none.
    pub camera: Option<Camera>,
    /// How it renders: the defaults under what its file says (`file_settings`). A command
    /// line's settings are resolved over `file_settings` into this.
    pub settings: RenderSettings,
    /// What its file says about the settings (a bare mesh: an 800x600 image).
    pub file_settings: SettingsLayer,
    /// How the camera moves over frames, if it does.
    pub animation: Option<Animation>,
    /// Things the user should hear about that did not stop loading.
    pub warnings: Vec<String>,
    /// Every file it was loaded from (the scene file, meshes, MTL libraries, images and
    /// placements files), sorted: what a job's fingerprints cover.
    pub sources: Vec<std::path::PathBuf>,
}

pub use crate::settings::{RenderSettings, SettingsLayer, MAX_DEPTH, MAX_IMAGE_SIDE, MAX_SAMPLES};

/// How far an infinite plane reaches, in multiples of the scene's size. Embree's user geometry
/// needs finite bounds; both backends clip planes to this box (`Plane::reach`), so they agree.
pub const PLANE_REACH_FACTOR: f32 = 1000.0;

/// A path's extension in lower case (how inputs and outputs pick their format).
pub fn lowercase_extension(path: &Path) -> Option<String> {
    path.extension().and_then(|e| e.to_str()).map(str::to_ascii_lowercase)
}

impl Scene {
    /// Objects with a camera framed on their bounds, two directional lights and default
    /// settings: what a bare mesh gets. `materials[0]` should be the default material.
    pub fn framed(objects: Vec<Object>, materials: Vec<Material>) -> Result<Scene> {
        Self::framed_with_images(objects, materials, Vec::new())
    }

    /// [`Scene::framed`] with the images its materials' maps use.
    pub fn framed_with_images(objects: Vec<Object>, materials: Vec<Material>, images: Vec<Image>) -> Result<Scene> {
        let mut scene = Scene {
            objects,
            materials,
            images,
            ..Default::default()
        };
        scene.frame_as_bare_mesh(None, true)?;
        scene.finish()?;
        Ok(scene)
    }

    /// What a file without its own scene description gets: an 800x600 image (or `aspect`'s
    /// shape at 800 wide), a camera framed on the geometry from the front and a little above,
    /// and, if `light` is set, a key light from the upper left behind the camera and a dimmer
    /// fill from the right.
    pub fn frame_as_bare_mesh(&mut self, aspect: Option<f32>, light: bool) -> Result<()> {
        let height = aspect.map_or(600, |a| ((800.0 / a).round() as u32).clamp(1, MAX_IMAGE_SIDE));
        self.file_settings = SettingsLayer {
            width: Some(800),
            height: Some(height),
            ..Default::default()
        };
        self.settings = RenderSettings::resolve(&[&self.file_settings]).map_err(Error::InvalidInput)?;
        self.camera = Some(self.framing_camera(40.0));
        if !light {
            return Ok(());
        }
        let view = self
            .camera
            .map(|c| (c.look_at - c.position).normalize())
            .unwrap_or(-Vec3::Z);
        let right = view.cross(Vec3::Y).normalize_or_zero();
        self.lights = vec![
            Light::Directional {
                direction: (view - 0.6 * right - 0.8 * Vec3::Y).normalize(),
                intensity: Vec3::splat(0.85),
            },
            Light::Directional {
                direction: (view + 0.8 * right - 0.2 * Vec3::Y).normalize(),
                intensity: Vec3::splat(0.3),
            },
        ];
        Ok(())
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
                Shape::Instance(i) => b = b.union(&self.instance_bounds(i)),
                Shape::Sphere(s) => b = b.union(&s.bounds()),
                Shape::Plane(_) => {}
            }
        }
        b
    }

    /// Checks settings and camera, and gives planes their reach.
    pub fn finish(&mut self) -> Result<()> {
        SettingsLayer::complete(&self.settings)
            .check()
            .map_err(Error::InvalidInput)?;
        for (k, l) in self.lights.iter().enumerate() {
            let i = l.intensity();
            if !i.is_finite() || i.min_element() < 0.0 {
                return Err(Error::InvalidInput(format!(
                    "light {}: intensity must be finite and non-negative",
                    k + 1
                )));
            }
            let (Light::Point { position: p, .. }
            | Light::Spot { position: p, .. }
            | Light::Directional { direction: p, .. }) = *l;
            if !p.is_finite() {
                return Err(Error::InvalidInput(format!(
                    "light {}: position and direction must be finite",
                    k + 1
                )));
            }
        }
        for m in &self.materials {
            m.check().map_err(Error::InvalidInput)?;
        }
        self.add_needed_tangents();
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
        for p in self.lights.iter().filter_map(Light::position) {
            b.grow(p);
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

    /// Gives MikkTSpace tangents to the meshes (and shared meshes) whose materials have a normal
    /// map and whose files gave none: the frame every exporter bakes normal maps in.
    fn add_needed_tangents(&mut self) {
        let needs = |m: u32| self.materials[m as usize].maps.normal.is_some();
        let mut prototypes = vec![false; self.prototypes.len()];
        let mut meshes = Vec::new();
        for (k, o) in self.objects.iter().enumerate() {
            match &o.shape {
                Shape::Mesh(m) if needs(o.material) && !m.has_tangents() => meshes.push(k),
                Shape::Instance(i) if needs(o.material) => prototypes[i.prototype as usize] = true,
                _ => {}
            }
        }
        let with_tangents = |m: &mut Mesh| {
            if m.has_tangents() {
                return;
            }
            // A mesh MikkTSpace gives up on keeps its unmapped normals.
            if let Some(t) = tangents::mikktspace_tangents(m) {
                let _ = m.set_tangents(t);
            }
        };
        for k in meshes {
            if let Shape::Mesh(m) = &mut self.objects[k].shape {
                with_tangents(m);
            }
        }
        for (p, needed) in self.prototypes.iter_mut().zip(prototypes) {
            if needed {
                with_tangents(&mut p.mesh);
            }
        }
    }

    /// The camera at `frame` (the still camera when the scene does not animate).
    pub fn camera_at(&self, frame: u32) -> Camera {
        match &self.animation {
            Some(a) => a.camera_at(frame),
            None => self.camera(),
        }
    }

    /// The still camera (the framing camera when the scene has none).
    pub fn camera(&self) -> Camera {
        self.camera.unwrap_or_else(|| self.framing_camera(45.0))
    }

    /// Triangles over all meshes, each instance's counted again (what the rays see).
    pub fn triangle_count(&self) -> usize {
        self.objects
            .iter()
            .map(|o| match &o.shape {
                Shape::Mesh(m) => m.triangle_count(),
                Shape::Instance(i) => self.prototype(i).mesh.triangle_count(),
                _ => 0,
            })
            .sum()
    }

    /// Triangles stored: plain meshes and each prototype once.
    pub fn unique_triangle_count(&self) -> usize {
        let plain: usize = self
            .objects
            .iter()
            .map(|o| match &o.shape {
                Shape::Mesh(m) => m.triangle_count(),
                _ => 0,
            })
            .sum();
        plain + self.prototypes.iter().map(|p| p.mesh.triangle_count()).sum::<usize>()
    }

    /// The prototype an instance places.
    #[inline]
    pub fn prototype(&self, instance: &Instance) -> &Prototype {
        &self.prototypes[instance.prototype as usize]
    }

    /// The world box of an instance.
    pub fn instance_bounds(&self, instance: &Instance) -> Aabb {
        instance.world_bounds(&self.prototype(instance).bounds)
    }

    /// The mesh whose triangles a geometry's `prim_id`s number: its own, or its prototype's.
    #[inline]
    pub fn mesh_of(&self, geom_id: u32) -> Option<&Mesh> {
        match &self.objects.get(geom_id as usize)?.shape {
            Shape::Mesh(m) => Some(m),
            Shape::Instance(i) => Some(&self.prototype(i).mesh),
            _ => None,
        }
    }

    /// Objects whose shape satisfies `f`.
    pub fn count(&self, f: impl Fn(&Shape) -> bool) -> usize {
        self.objects.iter().filter(|o| f(&o.shape)).count()
    }

    /// The material of a geometry.
    pub fn material(&self, geom_id: u32) -> &Material {
        &self.materials[self.objects[geom_id as usize].material as usize]
    }

    /// Whether a geometry's material has an alpha mask, so that its hits need the alpha test
    /// (both backends test only those; every other surface is solid everywhere).
    pub fn is_masked(&self, geom_id: u32) -> bool {
        let object = &self.objects[geom_id as usize];
        self.materials
            .get(object.material as usize)
            .is_some_and(Material::has_mask)
    }

    /// The alpha test both backends call for a hit on a masked geometry (barycentrics `u`,
    /// `v` of triangle `prim_id`, at distance `t` along a unit ray): whether the surface is
    /// there, not in a hole. Filters that read pyramids read the mask over the footprint a
    /// camera pixel has at that distance (docs/ARCHITECTURE.md, "Texture filtering").
    #[inline]
    pub fn is_solid(&self, geom_id: u32, prim_id: u32, u: f32, v: f32, t: f32) -> bool {
        let object = &self.objects[geom_id as usize];
        let material = &self.materials[object.material as usize];
        let Some(mask) = &material.maps.alpha else {
            return true;
        };
        let set = (mask.texture.set as usize).min(1);
        let uv = match self.mesh_of(geom_id) {
            Some(m) => m.uv_set_at(set, prim_id, u, v),
            None => glam::Vec2::new(u, v),
        };
        if !self.settings.texture_filter.uses_pyramid() {
            return material.is_solid_at(uv, &self.images);
        }
        let f = self.mask_footprint(geom_id, prim_id, set, uv, t);
        mask.scale * mask.texture.sample_value(&self.images, &f, true) >= mask.cutoff
    }
}
