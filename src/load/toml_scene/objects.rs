//! `[[objects]]` tables: spheres, planes and meshes (placed once, or instanced), with their
//! transforms.

use super::*;

/// Mesh files by resolved path: how many copies the scene places of each (a file placed more
/// than once is loaded once and instanced), and the prototypes of those loaded so far with
/// their file materials.
pub(super) struct SharedMeshes {
    pub(super) uses: HashMap<PathBuf, usize>,
    pub(super) loaded: HashMap<PathBuf, Vec<(u32, Option<u32>)>>,
}

/// The key two mesh objects share when they name one file (and ask for the same smoothing).
pub(super) fn mesh_key(file: &Path, smooth: bool) -> PathBuf {
    let mut key = std::fs::canonicalize(file).unwrap_or_else(|_| file.to_path_buf());
    if smooth {
        key.as_mut_os_string().push("\0smooth");
    }
    key
}

/// Counts every mesh file's placements, and refuses a scene whose instances would not fit in
/// memory before anything is loaded.
pub(super) fn mesh_uses(doc: &Doc, dir: &Path, objects: &[Spanned<ObjectDesc>]) -> Result<HashMap<PathBuf, usize>> {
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

/// Adds the `k`th `[[objects]]` entry to the scene, by its kind.
pub(super) fn add_object(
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
    let material = match &d.material {
        None => None,
        Some(n) => Some(
            by_name
                .get(n.get_ref())
                .copied()
                .ok_or_else(|| doc.at(n, format!("unknown material '{}'", n.get_ref())))?,
        ),
    };
    let entry = Entry {
        doc,
        o,
        what: format!("[[objects]] entry {k} ({kind})"),
        material,
    };
    match kind {
        "sphere" => entry.sphere(scene),
        "plane" => entry.plane(scene),
        "mesh" => entry.mesh(dir, meshes, scene),
        "gltf" => entry.gltf(dir, scene),
        other => Err(doc.at(
            &d.kind,
            format!("unknown object kind '{other}' (expected sphere, plane, mesh or gltf)"),
        )),
    }
}

/// One `[[objects]]` entry being read: its table, its name for messages, and its material.
struct Entry<'a> {
    doc: &'a Doc<'a>,
    o: &'a Spanned<ObjectDesc>,
    what: String,
    material: Option<u32>,
}

impl Entry<'_> {
    fn sphere(&self, scene: &mut Scene) -> Result<()> {
        let (doc, d, what) = (self.doc, self.o.get_ref(), &self.what);
        for (key, name) in [(&d.normal, "normal"), (&d.point, "point"), (&d.translate, "translate")] {
            unused(doc, key, name, what)?;
        }
        unused(doc, &d.path, "path", what)?;
        unused(doc, &d.scale, "scale", what)?;
        unused(doc, &d.instances, "instances", what)?;
        unused(doc, &d.smooth, "smooth", what)?;
        let center = doc.finite3(needed(doc, &d.center, "center", what, self.o)?, "sphere center")?;
        let r = needed(doc, &d.radius, "radius", what, self.o)?;
        let radius = *r.get_ref();
        if !(radius > 0.0 && radius.is_finite()) {
            return Err(doc.at(r, format!("sphere radius must be positive and finite, got {radius}")));
        }
        scene.objects.push(Object {
            shape: Shape::Sphere(Sphere::new(center, radius)),
            material: self.material.unwrap_or(0),
        });
        Ok(())
    }

    fn plane(&self, scene: &mut Scene) -> Result<()> {
        let (doc, d, what) = (self.doc, self.o.get_ref(), &self.what);
        for (key, name) in [(&d.center, "center"), (&d.translate, "translate")] {
            unused(doc, key, name, what)?;
        }
        unused(doc, &d.radius, "radius", what)?;
        unused(doc, &d.path, "path", what)?;
        unused(doc, &d.scale, "scale", what)?;
        unused(doc, &d.instances, "instances", what)?;
        unused(doc, &d.smooth, "smooth", what)?;
        let nk = needed(doc, &d.normal, "normal", what, self.o)?;
        let n = doc.finite3(nk, "plane normal")?;
        if n == Vec3::ZERO {
            return Err(doc.at(nk, "plane normal is [0, 0, 0]; it needs a direction"));
        }
        let point = doc.finite3(needed(doc, &d.point, "point", what, self.o)?, "plane point")?;
        scene.objects.push(Object {
            shape: Shape::Plane(Plane::new(n, point)),
            material: self.material.unwrap_or(0),
        });
        Ok(())
    }

    /// A glTF file's scene placed by the object's transform: its meshes, materials (unless
    /// the object gives one) and lights; the scene file's camera stays.
    fn gltf(&self, dir: &Path, scene: &mut Scene) -> Result<()> {
        let (doc, d, what) = (self.doc, self.o.get_ref(), &self.what);
        for (key, name) in [(&d.center, "center"), (&d.normal, "normal"), (&d.point, "point")] {
            unused(doc, key, name, what)?;
        }
        unused(doc, &d.radius, "radius", what)?;
        unused(doc, &d.instances, "instances", what)?;
        unused(doc, &d.smooth, "smooth", what)?;
        let path = needed(doc, &d.path, "path", what, self.o)?;
        let m = mesh_transform(doc, self.o)?;
        let file = dir.join(path.get_ref());
        crate::load::gltf::load_into(&file, scene, m, self.material, &Default::default())
            .map_err(|e| doc.at(path, format!("{what}: {e}")))?;
        Ok(())
    }

    /// A mesh file placed once (a plain mesh in world space) or several times (instances of
    /// prototypes loaded once, shared by every entry that names the same file).
    fn mesh(&self, dir: &Path, meshes: &mut SharedMeshes, scene: &mut Scene) -> Result<()> {
        let (doc, d, what) = (self.doc, self.o.get_ref(), &self.what);
        for (key, name) in [(&d.center, "center"), (&d.normal, "normal"), (&d.point, "point")] {
            unused(doc, key, name, what)?;
        }
        unused(doc, &d.radius, "radius", what)?;
        let path = needed(doc, &d.path, "path", what, self.o)?;
        let m = mesh_transform(doc, self.o)?;
        let file = dir.join(path.get_ref());
        let smooth = d.smooth.as_ref().is_some_and(|s| *s.get_ref());
        let key = mesh_key(&file, smooth);
        if let Some(csv) = &d.instances {
            scene.sources.push(dir.join(csv.get_ref()));
        }
        let to_world: Vec<_> = match &d.instances {
            Some(csv) => placements::read(&dir.join(csv.get_ref()))
                .map_err(|e| doc.at(csv, format!("{what}: {e}")))?
                .iter()
                .map(|p| p.to_world() * m)
                .collect(),
            None => vec![m],
        };
        let load = |scene: &mut Scene| {
            let library = obj::Library {
                materials: &mut scene.materials,
                images: &mut scene.images,
                warnings: &mut scene.warnings,
                sources: &mut scene.sources,
            };
            let meshes = crate::load::load_meshes(&file, library).map_err(|e| doc.at(path, format!("{what}: {e}")))?;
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
            for mut lm in load(scene)? {
                lm.mesh.transform(to_world[0]);
                scene.objects.push(Object {
                    shape: Shape::Mesh(lm.mesh),
                    material: self.material.or(lm.material).unwrap_or(0),
                });
            }
            return Ok(());
        }
        let parts = match meshes.loaded.get(&key) {
            Some(parts) => parts.clone(),
            None => {
                let mut parts = Vec::new();
                for lm in load(scene)? {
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
                    material: self.material.or(file_material).unwrap_or(0),
                });
            }
        }
        Ok(())
    }
}

/// A mesh object's placement: `scale`, `rotate` (degrees about X, then Y, then Z) and
/// `translate` in that order, or a `transform`; refused if singular or not finite.
pub(super) fn mesh_transform(doc: &Doc, o: &Spanned<ObjectDesc>) -> Result<Affine3A> {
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
