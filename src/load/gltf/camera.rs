//! The glTF camera a render looks through: the first in the file unless `--camera-index` or
//! `--camera-name` picks another. A perspective camera looks down its node's −Z with +Y up;
//! its `yfov` is whitted's vertical field of view, its `aspectRatio` the image's shape.

use super::file::describe;
use super::graph::Placements;
use crate::scene::Camera;
use glam::{Affine3A, Vec3};

/// Which camera of the file to look through.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub enum CameraChoice {
    /// The first camera a node carries (in the walk's order).
    #[default]
    First,
    /// Camera `n` of the file's `cameras`.
    Index(usize),
    /// The camera, or the node carrying one, of this name.
    Name(String),
}

/// The camera chosen, and the image aspect ratio (width / height) it asks for.
pub struct Chosen {
    /// The camera.
    pub camera: Camera,
    /// Its `aspectRatio`, if it gives one.
    pub aspect: Option<f32>,
}

/// The camera `choice` picks among those the walk placed; `None` if the file has none (and
/// none was asked for).
pub fn choose(document: &gltf::Document, placed: &Placements, choice: &CameraChoice) -> Result<Option<Chosen>, String> {
    let nodes: Vec<gltf::Node> = document.nodes().collect();
    let found = match choice {
        CameraChoice::First => match placed.cameras.first() {
            Some(c) => *c,
            None => return Ok(None),
        },
        CameraChoice::Index(n) => {
            let count = document.cameras().len();
            if *n >= count {
                return Err(format!(
                    "has {count} camera{}; --camera-index takes 0 to {}, got {n}",
                    if count == 1 { "" } else { "s" },
                    count.max(1) - 1
                ));
            }
            *placed
                .cameras
                .iter()
                .find(|(c, ..)| c == n)
                .ok_or_else(|| format!("camera {n} hangs on no node of the scene rendered, so it has no place"))?
        }
        CameraChoice::Name(name) => {
            let named = |&&(c, node, _): &&(usize, usize, Affine3A)| {
                document.cameras().nth(c).and_then(|c| c.name()) == Some(name.as_str())
                    || nodes[node].name() == Some(name.as_str())
            };
            *placed.cameras.iter().find(named).ok_or_else(|| {
                let names: Vec<String> = placed
                    .cameras
                    .iter()
                    .map(|&(c, node, _)| {
                        let name = document.cameras().nth(c).and_then(|c| c.name()).or(nodes[node].name());
                        describe("camera", c, name)
                    })
                    .collect();
                format!("has no camera named '{name}' (its cameras: {})", names.join(", "))
            })?
        }
    };
    let (index, _, to_world) = found;
    let cam = document
        .cameras()
        .nth(index)
        .expect("the walk found this camera in the document");
    let what = describe("camera", index, cam.name());
    let p = match cam.projection() {
        gltf::camera::Projection::Perspective(p) => p,
        gltf::camera::Projection::Orthographic(_) => {
            return Err(format!(
                "{what} is orthographic; whitted's camera is a pinhole (perspective): pick another with --camera-index or --camera-name, or place one with --camera-position"
            ))
        }
    };
    let fov = p.yfov().to_degrees();
    let position = to_world.transform_point3(Vec3::ZERO);
    let forward = to_world.transform_vector3(-Vec3::Z).normalize_or_zero();
    let up = to_world.transform_vector3(Vec3::Y).normalize_or_zero();
    let camera = Camera {
        position,
        look_at: position + forward,
        up,
        fov,
    };
    camera.validate().map_err(|e| format!("{what}: {e}"))?;
    let aspect = p.aspect_ratio().filter(|a| a.is_finite() && *a > 0.0);
    Ok(Some(Chosen { camera, aspect }))
}
