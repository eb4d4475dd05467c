//! Rendering: tiles traced in parallel with rayon through the Whitted integrator, each into a
//! [`Film`] of its own that is then merged into the film of the region asked for. Output is
//! deterministic: a pixel's samples depend only on the pixel and the jitter key, never on the thread
//! count, the tile order or the region, so a region is the same pixels as the full render.
//! The library draws nothing: progress goes to a [`Progress`] observer, and a [`CancelToken`]
//! stops a render early. See docs/ARCHITECTURE.md, "Rendering".

mod adaptive;
mod control;
mod differentials;
mod film;
mod integrator;
pub mod memory;
pub mod output;
pub(crate) mod sampling;
mod secondary_batch;
mod shadow_batch;
pub mod stats;
mod surface;

pub use control::{CancelToken, NoProgress, Progress};
pub use differentials::SurfaceChange;
pub use film::{Aov, AovSample, AovSet, Film, PixelBounds};
pub use integrator::{Leaving, Secondary, Shadows, Whitted};
pub use secondary_batch::SecondaryBatch;
use shadow_batch::ShadowBatch;
pub use stats::{RayCounts, RenderStats};
pub use surface::SurfacePoint;

use crate::accel::Accel;
use crate::error::{Error, Result};
use crate::geometry::{Differential, Hit, Ray};
use crate::scene::{CameraRays, Scene};
use glam::{Vec3, Vec4};
use rayon::prelude::*;
use std::time::Instant;

/// Tiles are squares of this many pixels a side, aligned to the full image.
pub const TILE: u32 = 16;

/// How a render runs: threads, region, frame and cancellation. What it looks like is the
/// scene's [`RenderSettings`](crate::settings::RenderSettings).
#[derive(Clone, Debug, Default)]
pub struct RenderOptions {
    /// Worker threads; `None` uses every core.
    pub threads: Option<usize>,
    /// The region to render; `None` is the whole image.
    pub bounds: Option<PixelBounds>,
    /// The frame of an animated scene (its camera, and part of every pixel's jitter key).
    pub frame: u32,
    /// Checked between tiles; once cancelled the render returns [`Error::Interrupted`].
    pub cancel: CancelToken,
}

/// The tiles of the full image that overlap `bounds`, each clipped to it.
pub fn tiles(bounds: PixelBounds) -> Vec<PixelBounds> {
    let (tx0, ty0) = (bounds.x0 / TILE, bounds.y0 / TILE);
    let (tx1, ty1) = (bounds.x1.div_ceil(TILE), bounds.y1.div_ceil(TILE));
    (ty0..ty1)
        .flat_map(|ty| (tx0..tx1).map(move |tx| (tx, ty)))
        .map(|(tx, ty)| {
            let tile = PixelBounds {
                x0: tx * TILE,
                x1: (tx + 1) * TILE,
                y0: ty * TILE,
                y1: (ty + 1) * TILE,
            };
            tile.intersect(&bounds)
        })
        .filter(|t| !t.is_empty())
        .collect()
}

/// Renders the scene's camera view with `accel` answering the rays, without observers.
pub fn render(scene: &Scene, accel: &dyn Accel, opts: &RenderOptions) -> Result<(Film, RenderStats)> {
    render_observed(scene, accel, opts, &NoProgress)
}

/// Renders, telling `progress` about each finished tile.
pub fn render_observed(
    scene: &Scene,
    accel: &dyn Accel,
    opts: &RenderOptions,
    progress: &dyn Progress,
) -> Result<(Film, RenderStats)> {
    let s = &scene.settings;
    crate::settings::SettingsLayer::complete(s)
        .check()
        .map_err(Error::InvalidInput)?;
    let full = PixelBounds::full(s.width, s.height);
    let bounds = opts.bounds.unwrap_or(full);
    if bounds.is_empty() || !full.contains_bounds(&bounds) {
        return Err(Error::InvalidInput(format!(
            "pixel bounds {bounds} are empty or outside the {}x{} image",
            s.width, s.height
        )));
    }
    memory::check_image(s.width, s.height, s.aovs)?;
    scene
        .camera_at(opts.frame)
        .validate()
        .map_err(|e| Error::InvalidInput(format!("frame {}: {e}", opts.frame)))?;
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(opts.threads.unwrap_or(0))
        .build()
        .map_err(|e| Error::Render(format!("cannot start render threads: {e}")))?;
    let start = Instant::now();
    let (film, rays) = pool.install(|| {
        // Each image's pyramid once, all at once, before any tile waits for one.
        scene.prepare_textures();
        render_tiles(scene, accel, opts, bounds, progress)
    })?;
    let stats = RenderStats {
        rays,
        seconds: start.elapsed().as_secs_f64(),
        pixels: bounds.pixel_count() as u64,
    };
    if let Some(fault) = accel.take_fault() {
        return Err(Error::Render(fault));
    }
    if opts.cancel.is_cancelled() {
        return Err(Error::Interrupted);
    }
    Ok((film, stats))
}

fn render_tiles(
    scene: &Scene,
    accel: &dyn Accel,
    opts: &RenderOptions,
    bounds: PixelBounds,
    progress: &dyn Progress,
) -> Result<(Film, RayCounts)> {
    let s = &scene.settings;
    let cam = scene.camera_at(opts.frame).rays(s.width, s.height);
    let whitted = Whitted::new(scene, accel);
    let tiles = tiles(bounds);
    progress.start(tiles.len() as u64);

    // Each tile is merged as soon as it is done: its pixels are its own, so the order of the
    // merges cannot change a bit of the result.
    let film = std::sync::Mutex::new((
        Film::new(s.width, s.height, bounds, s.aovs).with_alpha(s.alpha),
        RayCounts::default(),
    ));
    tiles.par_iter().try_for_each(|tile| -> Result<()> {
        if opts.cancel.is_cancelled() {
            return Ok(());
        }
        accel.prepare_thread();
        let (tile_film, counts) = render_tile(&whitted, &cam, opts, *tile);
        {
            let mut done = film
                .lock()
                .map_err(|_| Error::Render("a render thread panicked".into()))?;
            done.0.merge(&tile_film)?;
            done.1 += counts;
        }
        progress.rays_traced(counts.total());
        progress.tile_done();
        Ok(())
    })?;
    let (film, total) = film
        .into_inner()
        .map_err(|_| Error::Render("a render thread panicked".into()))?;
    Ok((film, total))
}

/// Renders one tile into a film of its own.
fn render_tile(w: &Whitted, cam: &CameraRays, opts: &RenderOptions, tile: PixelBounds) -> (Film, RayCounts) {
    let s = &w.scene.settings;
    let film = Film::new(s.width, s.height, tile, s.aovs).with_alpha(s.alpha);
    match s.adaptive {
        Some(threshold) => adaptive_tile(w, cam, tile, threshold, film),
        None => grid_tile(w, cam, opts, tile, film),
    }
}

/// What a camera ray sees, in the parts of [`Leaving`] (the background is local light): with
/// alpha recorded, what lies beyond the scene adds no colour, so the colour is premultiplied.
fn camera_sees(
    w: &Whitted,
    ray: &Ray,
    d: Option<&Differential>,
    hit: Option<&Hit>,
    shadows: &mut Shadows,
    secondary: &mut Secondary,
    counts: &mut RayCounts,
) -> Leaving {
    let local = match hit {
        Some(h) => return w.shade_parts(ray, d, h, 0, Vec3::ONE, shadows, secondary, counts),
        None if w.scene.settings.alpha => Vec3::ZERO,
        None => w.background(ray, d),
    };
    Leaving {
        local,
        ..Leaving::default()
    }
}

/// The camera ray through `(px, py)`, and its differential (scaled by `scale`) when anything
/// in the scene reads a footprint.
fn camera_ray(w: &Whitted, cam: &CameraRays, px: f32, py: f32, scale: f32) -> (Ray, Option<Differential>) {
    if w.footprints {
        let (ray, d) = cam.ray_with_differential(px, py, scale);
        (ray, Some(d))
    } else {
        (cam.ray(px, py), None)
    }
}

/// A tile by Whitted's adaptive supersampling: each sample a single ray that stands for its
/// whole pixel (its differential unscaled); coverage refines edges as colour does.
fn adaptive_tile(
    w: &Whitted,
    cam: &CameraRays,
    tile: PixelBounds,
    threshold: f32,
    mut film: Film,
) -> (Film, RayCounts) {
    let mut counts = RayCounts::default();
    let PixelBounds { x0, x1, y0, y1 } = tile;
    let alpha = w.scene.settings.alpha;
    let trace = |px: f32, py: f32, counts: &mut RayCounts| -> Vec4 {
        let (ray, d) = camera_ray(w, cam, px, py, 1.0);
        counts.primary += 1;
        let hit = w.accel.intersect(&ray, 0.0, f32::INFINITY);
        let seen = camera_sees(
            w,
            &ray,
            d.as_ref(),
            hit.as_ref(),
            &mut Shadows::Trace,
            &mut Secondary::Trace,
            counts,
        );
        let c = seen.total().extend(if hit.is_some() { 1.0 } else { 0.0 });
        // Without alpha, coverage must not make edges refine.
        if alpha {
            c
        } else {
            c.truncate().extend(0.0)
        }
    };
    let grid = adaptive::CornerGrid::trace(x0, y0, x1, y1, |x, y| trace(x, y, &mut counts));
    for (x, y) in tile.pixels() {
        let c = adaptive::pixel(&grid, x, y, threshold, &mut |px, py| trace(px, py, &mut counts));
        film.add(x, y, c.truncate(), 1.0);
        film.add_coverage(x, y, c.w);
    }
    if w.scene.settings.aovs.any() {
        for (x, y) in tile.pixels() {
            let (ray, d) = camera_ray(w, cam, x as f32 + 0.5, y as f32 + 0.5, 1.0);
            counts.primary += 1;
            let hit = w.accel.intersect(&ray, 0.0, f32::INFINITY);
            film.add_aov(x, y, w.aov(&ray, d.as_ref(), hit.as_ref()), 1.0);
        }
    }
    (film, counts)
}

/// A tile of `samples` jittered samples a pixel. A row of the tile's primary rays goes to the
/// backend at once (both backends trace them as packets); each hit is then shaded on its own,
/// and where occluders are opaque the row's shadow rays go out together afterwards, as packets
/// (`shadow_batch.rs`); then the row's reflected and refracted rays, as packets where they stay
/// coherent (`secondary_batch.rs`).
fn grid_tile(
    w: &Whitted,
    cam: &CameraRays,
    opts: &RenderOptions,
    tile: PixelBounds,
    mut film: Film,
) -> (Film, RayCounts) {
    let s = &w.scene.settings;
    let mut counts = RayCounts::default();
    let PixelBounds { x0, x1, y0, y1 } = tile;
    let (mut samples, mut rays, mut diffs, mut hits) = (Vec::new(), Vec::new(), Vec::new(), Vec::new());
    let per = s.samples as usize;
    let ahead = w.shadows_ahead();
    let (mut batch, mut parts) = (ShadowBatch::default(), Vec::new());
    let mut spawned = SecondaryBatch::default();
    // Each of a pixel's samples stands for 1/spp of it: its footprint is 1/√spp as wide.
    let scale = 1.0 / (s.samples as f32).sqrt();
    for y in y0..y1 {
        rays.clear();
        diffs.clear();
        hits.clear();
        for x in x0..x1 {
            sampling::pixel_samples(x, y, s.samples, sampling::jitter_key(s.seed, opts.frame), &mut samples);
            for &(u, v) in &samples {
                let (ray, d) = camera_ray(w, cam, x as f32 + u, y as f32 + v, scale);
                rays.push(ray);
                diffs.push(d);
            }
        }
        w.accel.intersect_coherent(&rays, &mut hits);
        counts.primary += rays.len() as u64;
        batch.clear();
        spawned.clear();
        parts.clear();
        for (i, ((ray, d), hit)) in rays.iter().zip(&diffs).zip(&hits).enumerate() {
            let mut shadows = if ahead {
                Shadows::Defer(&mut batch, i)
            } else {
                Shadows::Trace
            };
            let mut secondary = Secondary::Defer(&mut spawned, i);
            parts.push(camera_sees(
                w,
                ray,
                d.as_ref(),
                hit.as_ref(),
                &mut shadows,
                &mut secondary,
                &mut counts,
            ));
        }
        if ahead {
            batch.trace(w.accel, w.scene.lights.len(), &mut counts);
            batch.add_lights(&mut parts);
        }
        spawned.trace(w, &mut parts, &mut counts);
        for (k, x) in (x0..x1).enumerate() {
            let pixel = k * per..(k + 1) * per;
            let mut sum = Vec4::ZERO;
            for (part, hit) in parts[pixel.clone()].iter().zip(&hits[pixel]) {
                sum += part.total().extend(if hit.is_some() { 1.0 } else { 0.0 });
            }
            film.add(x, y, sum.truncate(), per as f32);
            film.add_coverage(x, y, sum.w);
            if s.aovs.any() {
                // With one sample it is the pixel centre; otherwise trace the centre ray.
                let (ray, d, hit) = if per == 1 {
                    (rays[k], diffs[k], hits[k])
                } else {
                    let (ray, d) = camera_ray(w, cam, x as f32 + 0.5, y as f32 + 0.5, 1.0);
                    counts.primary += 1;
                    (ray, d, w.accel.intersect(&ray, 0.0, f32::INFINITY))
                };
                film.add_aov(x, y, w.aov(&ray, d.as_ref(), hit.as_ref()), 1.0);
            }
        }
    }
    (film, counts)
}
