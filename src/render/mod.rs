//! Rendering: tiles traced in parallel with rayon through the Whitted integrator into a
//! [`Film`], then written out. Output is deterministic: a pixel's samples depend only on the
//! pixel and the seed, never on the thread count or tile order.

mod adaptive;
pub mod film;
pub mod integrator;
pub mod output;
pub mod sampling;
pub mod stats;

pub use film::{AovSample, Film};
pub use integrator::Whitted;
pub use stats::{RayCounts, RenderStats};

use crate::accel::Accel;
use crate::error::{Error, Result};
use crate::scene::{CameraRays, Scene};
use glam::Vec3;
use rayon::prelude::*;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Instant;

pub(crate) const TILE: u32 = 16;

/// How to render (beyond what the scene says).
#[derive(Clone, Debug, Default)]
pub struct RenderOptions {
    /// Worker threads; `None` uses every core.
    pub threads: Option<usize>,
    /// Seed of the per-pixel sample jitter.
    pub seed: u32,
    /// Record depth, normal and albedo of each pixel's centre ray.
    pub aovs: bool,
    /// Whitted's adaptive supersampling: subdivide a pixel (up to 4 levels) while the colours
    /// at its corners differ by more than this. Replaces the `samples` grid.
    pub adaptive: Option<f32>,
    /// Advanced by one per finished tile.
    pub progress: Option<indicatif::ProgressBar>,
}

/// Set by a Ctrl-C handler to stop a render early (it then returns an error, not an image).
pub static CANCEL: AtomicBool = AtomicBool::new(false);

/// The number of tiles a render of this size has (for progress bars).
pub fn tile_count(width: u32, height: u32) -> u64 {
    width.div_ceil(TILE) as u64 * height.div_ceil(TILE) as u64
}

/// Renders the scene's camera view with `accel` answering the rays.
pub fn render(scene: &Scene, accel: &dyn Accel, opts: &RenderOptions) -> Result<(Film, RenderStats)> {
    if let Some(t) = opts.adaptive {
        if !(t >= 0.0 && t.is_finite()) {
            return Err(Error::InvalidInput(format!(
                "adaptive threshold must be a non-negative number, got {t}"
            )));
        }
    }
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
    if CANCEL.load(Ordering::Relaxed) {
        return Err(Error::Interrupted);
    }
    Ok((film, stats))
}

/// What one tile produced.
struct TileResult {
    x0: u32,
    y0: u32,
    pixels: Vec<Vec3>,
    aovs: Vec<AovSample>,
    counts: RayCounts,
}

fn render_tiles(scene: &Scene, accel: &dyn Accel, opts: &RenderOptions) -> (Film, RayCounts) {
    let s = &scene.settings;
    let (w, h) = (s.width, s.height);
    let cam = scene.camera().rays(w, h);
    let whitted = Whitted::new(scene, accel);
    let tiles: Vec<(u32, u32)> = (0..h.div_ceil(TILE))
        .flat_map(|ty| (0..w.div_ceil(TILE)).map(move |tx| (tx * TILE, ty * TILE)))
        .collect();

    let done: Vec<TileResult> = tiles
        .par_iter()
        .map(|&(x0, y0)| {
            accel.prepare_thread();
            let r = if CANCEL.load(Ordering::Relaxed) {
                TileResult {
                    x0,
                    y0,
                    pixels: Vec::new(),
                    aovs: Vec::new(),
                    counts: RayCounts::default(),
                }
            } else {
                render_tile(&whitted, &cam, opts, x0, y0, (x0 + TILE).min(w), (y0 + TILE).min(h))
            };
            if let Some(p) = &opts.progress {
                p.inc(1);
            }
            r
        })
        .collect();

    let mut film = Film::new(w, h, opts.aovs);
    let mut total = RayCounts::default();
    for t in done {
        total += t.counts;
        let tw = (t.x0 + TILE).min(w) - t.x0;
        for (k, c) in t.pixels.into_iter().enumerate() {
            film.set(t.x0 + k as u32 % tw, t.y0 + k as u32 / tw, c);
        }
        for (k, a) in t.aovs.into_iter().enumerate() {
            film.set_aov(t.x0 + k as u32 % tw, t.y0 + k as u32 / tw, a);
        }
    }
    (film, total)
}

fn render_tile(w: &Whitted, cam: &CameraRays, opts: &RenderOptions, x0: u32, y0: u32, x1: u32, y1: u32) -> TileResult {
    let mut counts = RayCounts::default();
    let n = ((x1 - x0) * (y1 - y0)) as usize;
    let mut pixels = Vec::with_capacity(n);
    let mut aovs = Vec::with_capacity(if opts.aovs { n } else { 0 });
    let spp = w.scene.settings.samples;

    let trace = |px: f32, py: f32, counts: &mut RayCounts| -> (Vec3, Option<AovSample>) {
        let ray = cam.ray(px, py);
        counts.primary += 1;
        let hit = w.accel.intersect(&ray, 0.0, f32::INFINITY);
        let c = match &hit {
            Some(h) => w.shade(&ray, h, 0, Vec3::ONE, counts),
            None => w.scene.settings.background,
        };
        (c, opts.aovs.then(|| w.aov(&ray, hit.as_ref())))
    };

    if let Some(threshold) = opts.adaptive {
        let grid = adaptive::CornerGrid::trace(x0, y0, x1, y1, |x, y| trace(x, y, &mut counts).0);
        for y in y0..y1 {
            for x in x0..x1 {
                pixels.push(adaptive::pixel(&grid, x, y, threshold, &mut |px, py| {
                    trace(px, py, &mut counts).0
                }));
            }
        }
        if opts.aovs {
            for y in y0..y1 {
                for x in x0..x1 {
                    aovs.push(
                        trace(x as f32 + 0.5, y as f32 + 0.5, &mut counts)
                            .1
                            .unwrap_or(AovSample::MISS),
                    );
                }
            }
        }
        return TileResult {
            x0,
            y0,
            pixels,
            aovs,
            counts,
        };
    }

    // A row of the tile's primary rays goes to the backend at once (Embree traces them as
    // packets); each hit is then shaded on its own.
    let mut samples = Vec::new();
    let mut rays = Vec::new();
    let mut hits = Vec::new();
    for y in y0..y1 {
        rays.clear();
        hits.clear();
        for x in x0..x1 {
            sampling::pixel_samples(x, y, spp, opts.seed, &mut samples);
            rays.extend(samples.iter().map(|&(u, v)| cam.ray(x as f32 + u, y as f32 + v)));
        }
        w.accel.intersect_coherent(&rays, &mut hits);
        counts.primary += rays.len() as u64;
        for (k, x) in (x0..x1).enumerate() {
            let per = spp as usize;
            let mut sum = Vec3::ZERO;
            for (ray, hit) in rays[k * per..(k + 1) * per].iter().zip(&hits[k * per..(k + 1) * per]) {
                sum += match hit {
                    Some(h) => w.shade(ray, h, 0, Vec3::ONE, &mut counts),
                    None => w.scene.settings.background,
                };
            }
            pixels.push(sum / per as f32);
            if opts.aovs {
                // With one sample it is the pixel centre; otherwise trace the centre ray.
                let a = if per == 1 {
                    w.aov(&rays[k], hits[k].as_ref())
                } else {
                    trace(x as f32 + 0.5, y as f32 + 0.5, &mut counts)
                        .1
                        .unwrap_or(AovSample::MISS)
                };
                aovs.push(a);
            }
        }
    }
    TileResult {
        x0,
        y0,
        pixels,
        aovs,
        counts,
    }
}
