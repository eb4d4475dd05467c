//! Helpers shared by the integration tests.
#![allow(dead_code)]

use glam::Vec3;
use std::path::{Path, PathBuf};
use whitted::accel::{Accel, Backend};
use whitted::geometry::{Hit, Ray};
use whitted::render::{render, Film, RenderOptions, RenderStats};
use whitted::scene::Scene;

pub fn repo() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

/// Every `.toml` scene in `scenes/`.
pub fn scene_files() -> Vec<PathBuf> {
    let mut v: Vec<PathBuf> = std::fs::read_dir(repo().join("scenes"))
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|e| e == "toml"))
        .collect();
    v.sort();
    assert!(!v.is_empty());
    v
}

pub fn load(path: &std::path::Path) -> Scene {
    Scene::load(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()))
}

/// The backends this build has.
pub fn backends() -> Vec<Backend> {
    let mut v = vec![Backend::Native];
    if cfg!(feature = "embree") {
        v.push(Backend::Embree);
    }
    v
}

/// A backend whose shadow rays are traced one by one (the trait's own `occluded_coherent`), and
/// its other rays too unless `primary_packets`; its other queries are the backend's.
pub struct OneByOne<'a> {
    pub inner: &'a dyn Accel,
    pub primary_packets: bool,
}

impl Accel for OneByOne<'_> {
    fn intersect(&self, ray: &Ray, t_min: f32, t_max: f32) -> Option<Hit> {
        self.inner.intersect(ray, t_min, t_max)
    }
    fn occluded(&self, ray: &Ray, t_min: f32, t_max: f32) -> bool {
        self.inner.occluded(ray, t_min, t_max)
    }
    fn intersect_coherent(&self, rays: &[Ray], out: &mut Vec<Option<Hit>>) {
        if self.primary_packets {
            self.inner.intersect_coherent(rays, out)
        } else {
            out.extend(rays.iter().map(|r| self.inner.intersect(r, 0.0, f32::INFINITY)));
        }
    }
    fn backend(&self) -> Backend {
        self.inner.backend()
    }
    fn memory_bytes(&self) -> usize {
        self.inner.memory_bytes()
    }
    fn prepare_thread(&self) {
        self.inner.prepare_thread()
    }
    fn take_fault(&self) -> Option<String> {
        self.inner.take_fault()
    }
}

/// Renders every scene at 96x72 with each backend, once as the renderer traces (packets) and
/// once through [`OneByOne`] (`primary_packets` as given), checks that both traced the same
/// rays, and hands `check` the scene, the backend, the structure, both films and the stats.
pub fn packet_and_single_renders(
    primary_packets: bool,
    mut check: impl FnMut(&Path, &Scene, &dyn Accel, &Film, &Film, &RenderStats),
) {
    for path in scene_files() {
        let mut scene = load(&path);
        (scene.settings.width, scene.settings.height) = (96, 72);
        for backend in backends() {
            let a = whitted::accel::build(&scene, backend).unwrap();
            let opts = RenderOptions::default();
            let (packets, stats) = render(&scene, a.as_ref(), &opts).unwrap();
            let one_by_one = OneByOne {
                inner: a.as_ref(),
                primary_packets,
            };
            let (single, single_stats) = render(&scene, &one_by_one, &opts).unwrap();
            assert_eq!(stats.rays, single_stats.rays, "{} {backend:?}", path.display());
            check(&path, &scene, a.as_ref(), &packets, &single, &stats);
        }
    }
}

/// The crate's generator (`util::random::SplitMix64`) with what the tests ask of it.
pub struct Rng(whitted::util::random::SplitMix64);

impl Rng {
    pub fn new(seed: u64) -> Self {
        Rng(whitted::util::random::SplitMix64::new(
            seed.wrapping_mul(0x9E3779B97F4A7C15) | 1,
        ))
    }
    pub fn next_f32(&mut self) -> f32 {
        self.0.f32()
    }
    pub fn range(&mut self, lo: f32, hi: f32) -> f32 {
        self.0.range(lo, hi)
    }
    pub fn unit_vector(&mut self) -> Vec3 {
        loop {
            let v = Vec3::new(self.range(-1.0, 1.0), self.range(-1.0, 1.0), self.range(-1.0, 1.0));
            let l = v.length();
            if l > 1e-3 && l <= 1.0 {
                return v / l;
            }
        }
    }
    pub fn ray_from(&mut self, origin: Vec3) -> Ray {
        Ray::new(origin, self.unit_vector())
    }
}

/// An EXR's channels by name, each sample as its bits (to compare images exactly).
pub fn exr_channel_bits(
    layer: &exr::image::Layer<exr::image::AnyChannels<exr::image::FlatSamples>>,
) -> Vec<(String, Vec<u32>)> {
    let mut v: Vec<(String, Vec<u32>)> = layer
        .channel_data
        .list
        .iter()
        .map(|c| {
            (
                c.name.to_string(),
                c.sample_data.values_as_f32().map(f32::to_bits).collect(),
            )
        })
        .collect();
    v.sort();
    v
}

/// This test run's scratch folder for `kind` (created once per process), under Cargo's
/// `target/tmp`. It is named by the process id and its start time, since ids recur and a folder
/// an earlier run left under the same id would hold that run's outputs (tests that check an
/// output was *not* written would then find one). Folders of this kind left by processes that
/// are no longer running are removed when it is made.
pub fn scratch(kind: &str) -> PathBuf {
    use std::collections::HashMap;
    use std::sync::{Mutex, OnceLock};
    static DIRS: OnceLock<Mutex<HashMap<String, PathBuf>>> = OnceLock::new();
    let mut dirs = DIRS.get_or_init(Default::default).lock().unwrap();
    dirs.entry(kind.to_string())
        .or_insert_with(|| {
            let root = PathBuf::from(env!("CARGO_TARGET_TMPDIR"));
            remove_abandoned(&root, kind);
            let started = std::time::SystemTime::now()
                .duration_since(std::time::UNIX_EPOCH)
                .map_or(0, |d| d.as_nanos());
            let dir = root.join(format!("{kind}-{}-{started}", std::process::id()));
            std::fs::create_dir_all(&dir).unwrap();
            dir
        })
        .clone()
}

/// Removes `root/kind-<pid>-<start>` folders whose process is gone.
fn remove_abandoned(root: &std::path::Path, kind: &str) {
    // Without /proc (not Linux) liveness is unknown: leave everything.
    let Ok(entries) = std::fs::read_dir(root) else {
        return;
    };
    if !std::path::Path::new("/proc/self").exists() {
        return;
    }
    let prefix = format!("{kind}-");
    for e in entries.flatten() {
        let name = e.file_name().to_string_lossy().into_owned();
        let Some(pid) = name
            .strip_prefix(&prefix)
            .and_then(|rest| rest.split_once('-'))
            .and_then(|(pid, _)| pid.parse::<u32>().ok())
        else {
            continue;
        };
        let alive = std::path::Path::new("/proc").join(pid.to_string()).exists();
        if pid != std::process::id() && !alive {
            let _ = std::fs::remove_dir_all(e.path());
        }
    }
}
