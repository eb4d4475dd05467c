//! Helpers shared by the integration tests.
#![allow(dead_code)]

use glam::Vec3;
use std::path::PathBuf;
use whitted::geometry::Ray;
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

/// A small deterministic generator (xorshift) for test rays.
pub struct Rng(u64);

impl Rng {
    pub fn new(seed: u64) -> Self {
        Rng(seed.wrapping_mul(0x9E3779B97F4A7C15) | 1)
    }
    pub fn next_f32(&mut self) -> f32 {
        self.0 ^= self.0 << 13;
        self.0 ^= self.0 >> 7;
        self.0 ^= self.0 << 17;
        (self.0 >> 40) as f32 / (1u64 << 24) as f32
    }
    pub fn range(&mut self, lo: f32, hi: f32) -> f32 {
        lo + (hi - lo) * self.next_f32()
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
