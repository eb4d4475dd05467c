//! Rendering: tiles traced in parallel with rayon through the Whitted integrator into a
//! [`Film`], then written out. Output is deterministic: a pixel's samples depend only on the
//! pixel and the seed, never on the thread count or tile order.

pub mod film;
pub mod integrator;
pub mod output;
pub mod sampling;
pub mod stats;

pub use film::Film;
pub use integrator::Whitted;
pub use stats::{RayCounts, RenderStats};

use crate::accel::Accel;
use crate::error::{Error, Result};
use crate::scene::Scene;
use glam::Vec3;
use rayon::prelude::*;
use std::time::Instant;

const TILE: u32 = 16;

/// How to render (beyond what the scene says).
#[derive(Clone, Debug, Default)]
pub struct RenderOptions {
    /// Worker threads; `None` uses every core.
    pub threads: Option<usize>,
    /// Seed of the per-pixel sample jitter.
    pub seed: u32,
}

/// Renders the scene's camera view with `accel` answering the rays.
pub fn render(scene: &Scene, accel: &dyn Accel, opts: &RenderOptions) -> Result<(Film, RenderStats)> {
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(opts.threads.unwrap_or(0))
        .build()
        .map_err(|e| Error::Render(format!("cannot start render threads: {e}")))?;
    let start = Instant::now();
    let (film, rays) = pool.install(|| render_tiles(scene, accel, opts));
    let stats = RenderStats {
        rays,
        seconds: start.elapsed().as_secs_f64(),
    };
    if let Some(fault) = accel.take_fault() {
        return Err(Error::Render(fault));
    }
    Ok((film, stats))
}

fn render_tiles(scene: &Scene, accel: &dyn Accel, opts: &RenderOptions) -> (Film, RayCounts) {
    let s = &scene.settings;
    let (w, h) = (s.width, s.height);
    let cam = scene.camera().rays(w, h);
    let whitted = Whitted::new(scene, accel);
    let tiles: Vec<(u32, u32)> = (0..h.div_ceil(TILE))
        .flat_map(|ty| (0..w.div_ceil(TILE)).map(move |tx| (tx * TILE, ty * TILE)))
        .collect();

    let done: Vec<((u32, u32), Vec<Vec3>, RayCounts)> = tiles
        .par_iter()
        .map(|&(x0, y0)| {
            accel.prepare_thread();
            let mut counts = RayCounts::default();
            let mut px = Vec::with_capacity((TILE * TILE) as usize);
            let mut samples = Vec::new();
            for y in y0..(y0 + TILE).min(h) {
                for x in x0..(x0 + TILE).min(w) {
                    sampling::pixel_samples(x, y, s.samples, opts.seed, &mut samples);
                    let mut sum = Vec3::ZERO;
                    for &(u, v) in &samples {
                        let ray = cam.ray(x as f32 + u, y as f32 + v);
                        counts.primary += 1;
                        sum += whitted.radiance(&ray, 0, Vec3::ONE, &mut counts);
                    }
                    px.push(sum / samples.len() as f32);
                }
            }
            ((x0, y0), px, counts)
        })
        .collect();

    let mut film = Film::new(w, h);
    let mut total = RayCounts::default();
    for ((x0, y0), px, counts) in done {
        total += counts;
        let tw = (x0 + TILE).min(w) - x0;
        for (k, c) in px.into_iter().enumerate() {
            film.set(x0 + k as u32 % tw, y0 + k as u32 / tw, c);
        }
    }
    (film, total)
}
