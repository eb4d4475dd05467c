//! The `bench` subcommand's logic: both backends on the same rays, in the same process.
//!
//! For each input: build time, closest-hit throughput for primary rays (the scene's camera)
//! and incoherent rays (cosine-distributed bounces from the primary hits), any-hit throughput
//! for shadow rays towards the lights, the structure's bytes per primitive, and the share of
//! rays on which both backends agree. Every figure is the median of `reps` repetitions, and
//! the backends' repetitions alternate, so that both see the same machine.

use crate::accel::{self, Accel, Backend};
use crate::error::Result;
use crate::geometry::Ray;
use crate::render::sampling::PixelRng;
use crate::scene::{Scene, Shape};
use crate::tools::validate;
use glam::Vec3;
use rayon::prelude::*;
use serde::Serialize;
use std::collections::BTreeMap;
use std::hint::black_box;
use std::time::Instant;

mod report;
pub use report::{to_json, to_svg, to_table};

/// A scene to benchmark, by name.
pub struct BenchInput {
    /// The name in the report.
    pub name: String,
    /// The scene.
    pub scene: Scene,
}

/// The rays every backend traces.
pub struct RaySets {
    /// The camera's rays through the pixel centres.
    pub primary: Vec<Ray>,
    /// Cosine-distributed bounces from the primary hits.
    pub incoherent: Vec<Ray>,
    /// Shadow rays with their segment length: those of one image row's hits towards one light
    /// after another, row by row, as the renderer traces them.
    pub shadow: Vec<(Ray, f32)>,
    /// Where each image row's shadow rays end in `shadow`.
    pub shadow_rows: Vec<usize>,
}

/// A backend's structure with its build times: the median, and the fastest and slowest.
type Built<'a> = (Backend, Box<dyn Accel + 'a>, f64, (f64, f64));

#[derive(Clone, Debug, Default, Serialize)]
/// One backend's figures on one input.
pub struct BackendFigures {
    /// Build time, milliseconds (the median of the repetitions).
    pub build_ms: f64,
    /// The fastest and slowest of the repetitions' builds, milliseconds.
    pub build_ms_range: (f64, f64),
    /// Closest-hit throughput of the primary rays, millions per second.
    pub primary_mrays: f64,
    /// Closest-hit throughput of the primary rays traced a row of the image at a time through
    /// `intersect_coherent` (packets where the backend has them), as the renderer traces them.
    pub coherent_primary_mrays: f64,
    /// Closest-hit throughput of the incoherent rays, millions per second.
    pub incoherent_mrays: f64,
    /// Any-hit throughput of the shadow rays, millions per second.
    pub shadow_mrays: f64,
    /// Any-hit throughput of the shadow rays traced a row's worth at a time through
    /// `occluded_coherent` (packets where the backend has them), as the renderer traces them.
    pub coherent_shadow_mrays: f64,
    /// The structure's bytes per primitive.
    pub bytes_per_prim: f64,
    /// Embree only: a bare `rtcIntersect1` loop over the same rays (no wrapper), and with the
    /// coherent-ray hint for the primary rays.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub raw_primary_mrays: Option<f64>,
    #[serde(skip_serializing_if = "Option::is_none")]
    /// Embree only: a bare `rtcIntersect1` loop over the incoherent rays.
    pub raw_incoherent_mrays: Option<f64>,
    #[serde(skip_serializing_if = "Option::is_none")]
    /// Embree only: the bare loop over the primary rays with the coherent-ray hint.
    pub raw_coherent_primary_mrays: Option<f64>,
    /// Embree only: primary rays as packets of eight (`rtcIntersect8`, coherent flag).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub packet8_primary_mrays: Option<f64>,
}

#[derive(Clone, Debug, Serialize)]
/// The figures of one input.
pub struct InputReport {
    /// The input's name.
    pub name: String,
    /// Its triangles.
    pub triangles: usize,
    /// Figures by backend name.
    pub backends: BTreeMap<String, BackendFigures>,
    /// Share of primary and incoherent rays with the same closest hit in both backends.
    pub agreement: f64,
    /// With both backends: native's time over Embree's for each kind of ray, repetition by
    /// repetition (the two measured back to back), as the median and the range of the
    /// repetitions. Steadier than the ratio of the medians on a shared machine, whose load
    /// drifts between repetitions.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub time_ratios: Option<TimeRatios>,
    /// How many rays of each kind were traced.
    pub rays: RayCounts,
}

#[derive(Clone, Copy, Debug, Default, Serialize)]
/// Native's time over Embree's per kind of ray (see [`InputReport::time_ratios`]).
pub struct TimeRatios {
    /// Primary rays one at a time.
    pub primary: RatioSpread,
    /// Primary rays a row at a time (`intersect_coherent`).
    pub coherent_primary: RatioSpread,
    /// Incoherent rays.
    pub incoherent: RatioSpread,
    /// Shadow rays.
    pub shadow: RatioSpread,
    /// Shadow rays a row at a time (`occluded_coherent`).
    pub coherent_shadow: RatioSpread,
}

#[derive(Clone, Copy, Debug, Default, Serialize)]
/// The median of per-repetition ratios, and the least and greatest of them.
pub struct RatioSpread {
    /// The median ratio.
    pub median: f64,
    /// The least.
    pub min: f64,
    /// The greatest.
    pub max: f64,
}

impl RatioSpread {
    /// The spread of `native[i] / embree[i]` over the repetitions.
    fn of(native: &[f64], embree: &[f64]) -> RatioSpread {
        let r: Vec<f64> = native.iter().zip(embree).map(|(n, e)| n / e).collect();
        RatioSpread {
            median: median(r.clone()),
            min: r.iter().copied().fold(f64::INFINITY, f64::min),
            max: r.iter().copied().fold(f64::NEG_INFINITY, f64::max),
        }
    }
}

#[derive(Clone, Copy, Debug, Default, Serialize)]
/// Rays per set.
pub struct RayCounts {
    /// Primary rays.
    pub primary: usize,
    /// Incoherent rays.
    pub incoherent: usize,
    /// Shadow rays.
    pub shadow: usize,
}

#[derive(Clone, Debug)]
/// How to benchmark.
pub struct BenchOptions {
    /// Threads for building and tracing.
    pub threads: usize,
    /// Repetitions of each measurement (the median is reported).
    pub reps: usize,
    /// Image size for the primary rays (the scene's own when `None`).
    pub resolution: Option<(u32, u32)>,
}

impl Default for BenchOptions {
    fn default() -> Self {
        Self {
            threads: 1,
            reps: 5,
            resolution: None,
        }
    }
}

/// The default inputs: the repository's scenes and generated meshes of about 10k, 100k and 1M
/// triangles, and a city of many small objects.
pub fn default_inputs(scene_dir: &std::path::Path) -> Result<Vec<BenchInput>> {
    let mut inputs = Vec::new();
    let mut files: Vec<_> = std::fs::read_dir(scene_dir)
        .map_err(|e| crate::Error::io(scene_dir, e))?
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.extension().is_some_and(|e| e == "toml"))
        .collect();
    files.sort();
    for f in files {
        let name = f
            .file_stem()
            .map(|s| s.to_string_lossy().into_owned())
            .unwrap_or_default();
        inputs.push(BenchInput {
            name,
            scene: Scene::load(&f)?,
        });
    }
    inputs.extend(generated_inputs());
    Ok(inputs)
}

/// The names of the generated inputs, smallest first.
pub const GENERATED: [&str; 4] = ["sphere-10k", "sphere-100k", "sphere-1m", "city-300k"];

/// Generated meshes: bumpy spheres of ~10k, ~100k and ~1M triangles and a ~300k-triangle city.
pub fn generated_inputs() -> Vec<BenchInput> {
    GENERATED.iter().filter_map(|n| generated_input(n)).collect()
}

/// One generated input by name (see [`GENERATED`]).
pub fn generated_input(name: &str) -> Option<BenchInput> {
    use crate::tools::generate;
    let sphere = |n: u32| generate::scene_of(vec![generate::bumpy_sphere("sphere", 1.0, n)]);
    let scene = match name {
        "sphere-10k" => sphere(50),
        "sphere-100k" => sphere(158),
        "sphere-1m" => sphere(500),
        "city-300k" => {
            // Inside the city, looking down a street: every pixel sees buildings or ground
            // (from the framing camera outside, nine pixels in ten saw only sky).
            let mut city = generate::scene_of(generate::city(40, 4));
            city.camera = Some(crate::scene::Camera {
                position: Vec3::new(1.0, 3.0, 24.0),
                look_at: Vec3::new(-3.0, 0.5, 0.0),
                up: Vec3::Y,
                fov: 50.0,
            });
            city
        }
        _ => return None,
    };
    Some(BenchInput {
        name: name.into(),
        scene,
    })
}

/// Builds the ray sets from the closest hits of `reference`.
pub fn ray_sets(scene: &Scene, reference: &dyn Accel, resolution: Option<(u32, u32)>) -> RaySets {
    let (w, h) = resolution.unwrap_or((scene.settings.width, scene.settings.height));
    let cam = scene.camera().rays(w, h);
    let primary: Vec<Ray> = (0..h)
        .flat_map(|y| (0..w).map(move |x| (x, y)))
        .map(|(x, y)| cam.ray(x as f32 + 0.5, y as f32 + 0.5))
        .collect();
    let mut incoherent = Vec::new();
    let (mut shadow, mut shadow_rows) = (Vec::new(), Vec::new());
    let mut from = Vec::new();
    for (k, ray) in primary.iter().enumerate() {
        if let Some(hit) = reference.intersect(ray, 0.0, f32::INFINITY) {
            let n = hit.normal();
            let n = if n.dot(ray.dir) < 0.0 { n } else { -n };
            let at = scene.hit_point(ray, &hit);
            let mut rng = PixelRng::new(k as u32, 0, 0x5eed);
            let d = cosine_direction(n, rng.next_f32(), rng.next_f32());
            incoherent.push(Ray::new(at.spawn(n, d), d));
            from.push(at.spawn(n, n));
        }
        if (k + 1) % w as usize == 0 {
            for light in &scene.lights {
                shadow.extend(from.iter().map(|&p| light.shadow_ray(p)));
            }
            shadow_rows.push(shadow.len());
            from.clear();
        }
    }
    RaySets {
        primary,
        incoherent,
        shadow,
        shadow_rows,
    }
}

/// A cosine-distributed direction about unit `n`.
fn cosine_direction(n: Vec3, u1: f32, u2: f32) -> Vec3 {
    let r = u1.sqrt();
    let phi = std::f32::consts::TAU * u2;
    let (t, b) = n.any_orthonormal_pair();
    (t * (r * phi.cos()) + b * (r * phi.sin()) + n * (1.0 - u1).max(0.0).sqrt()).normalize()
}

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(|a, b| a.total_cmp(b));
    v[v.len() / 2]
}

/// Seconds to answer every query once, on the pool's threads (on this thread when it has one,
/// exactly like the bare Embree loop it is compared with).
fn time_queries<Q: Sync>(
    acc: &dyn Accel,
    queries: &[Q],
    pool: &rayon::ThreadPool,
    per_task: usize,
    hit: impl Fn(&Q) -> bool + Sync,
) -> f64 {
    let t = Instant::now();
    let hits: usize = if pool.current_num_threads() == 1 {
        acc.prepare_thread();
        queries.iter().filter(|q| black_box(hit(q))).count()
    } else {
        pool.install(|| {
            queries
                .par_chunks(per_task)
                .map(|chunk| {
                    acc.prepare_thread();
                    chunk.iter().filter(|q| black_box(hit(q))).count()
                })
                .sum()
        })
    };
    black_box(hits);
    t.elapsed().as_secs_f64()
}

fn time_closest(acc: &dyn Accel, rays: &[Ray], pool: &rayon::ThreadPool) -> f64 {
    time_queries(acc, rays, pool, 4096, |r| {
        acc.intersect(r, 0.0, f32::INFINITY).is_some()
    })
}

/// Rays in rows of `row` (the image's width), each row one `intersect_coherent` call.
fn time_coherent(acc: &dyn Accel, rays: &[Ray], row: usize, pool: &rayon::ThreadPool) -> f64 {
    let rows: Vec<&[Ray]> = rays.chunks(row.max(1)).collect();
    time_queries(acc, &rows, pool, (4096 / row.max(1)).max(1), |row| {
        let mut hits = Vec::with_capacity(row.len());
        acc.intersect_coherent(row, &mut hits);
        hits.iter().any(Option::is_some)
    })
}

fn time_occluded(acc: &dyn Accel, rays: &[(Ray, f32)], pool: &rayon::ThreadPool) -> f64 {
    time_queries(acc, rays, pool, 4096, |(r, d)| acc.occluded(r, 0.0, *d))
}

/// Shadow rays a row at a time (each image row's, `RaySets::shadow_rows`), each row one
/// `occluded_coherent` call.
fn time_coherent_shadow(acc: &dyn Accel, rays: &RaySets, pool: &rayon::ThreadPool) -> f64 {
    let starts = std::iter::once(0).chain(rays.shadow_rows.iter().copied());
    let rows: Vec<(Vec<Ray>, Vec<f32>)> = starts
        .zip(&rays.shadow_rows)
        .map(|(a, &b)| rays.shadow[a..b].iter().copied().unzip())
        .collect();
    let per_task = (4096 * rows.len() / rays.shadow.len().max(1)).max(1);
    time_queries(acc, &rows, pool, per_task, |(row, t_max)| {
        let mut blocked = Vec::with_capacity(row.len());
        acc.occluded_coherent(row, t_max, &mut blocked);
        blocked.iter().any(|&b| b)
    })
}

/// Seconds one backend takes for one kind of ray.
type Measure<'a> = dyn Fn(&dyn Accel) -> f64 + 'a;

fn mrays(n: usize, seconds: f64) -> f64 {
    if seconds > 0.0 {
        n as f64 / seconds / 1e6
    } else {
        0.0
    }
}

/// Benchmarks every available backend on one input.
pub fn run_input(input: &BenchInput, opts: &BenchOptions) -> Result<InputReport> {
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(opts.threads.max(1))
        .build()
        .map_err(|e| crate::Error::Render(format!("cannot start bench threads: {e}")))?;
    let scene = &input.scene;
    let prims = scene.unique_triangle_count() + scene.count(|s| matches!(s, Shape::Sphere(_)));
    let reference = accel::build(scene, Backend::Native)?;
    let rays = ray_sets(scene, reference.as_ref(), opts.resolution);
    drop(reference);
    let built = timed_builds(scene, opts, &pool)?;
    let traced = timed_traces(scene, &built, &rays, opts, &pool)?;
    let position = |b: Backend| built.iter().position(|x| x.0 == b);
    let time_ratios = match (position(Backend::Native), position(Backend::Embree)) {
        (Some(n), Some(e)) => {
            let kind = |k: usize| RatioSpread::of(&traced.times[n][k], &traced.times[e][k]);
            Some(TimeRatios {
                primary: kind(0),
                coherent_primary: kind(1),
                incoherent: kind(2),
                shadow: kind(3),
                coherent_shadow: kind(4),
            })
        }
        _ => None,
    };
    let backends = backend_figures(&built, &traced, &rays, prims);
    let agreement = agreement(scene, &built, &rays);
    Ok(InputReport {
        name: input.name.clone(),
        triangles: scene.triangle_count(),
        backends,
        agreement,
        time_ratios,
        rays: RayCounts {
            primary: rays.primary.len(),
            incoherent: rays.incoherent.len(),
            shadow: rays.shadow.len(),
        },
    })
}

/// Each available backend built `opts.reps` times, the backends' repetitions alternating (the
/// machine's load drifts), native first in each round, each structure freed before the next
/// build is timed, and a pause before each for the other backend's worker threads to go idle.
/// The last build of each is kept, with the median and range of its times.
fn timed_builds<'s>(scene: &'s Scene, opts: &BenchOptions, pool: &rayon::ThreadPool) -> Result<Vec<Built<'s>>> {
    let mut order = Backend::available();
    order.sort_by_key(|b| *b != Backend::Native);
    let mut structures: Vec<Option<Box<dyn Accel>>> = order.iter().map(|_| None).collect();
    let mut build_times = vec![Vec::new(); order.len()];
    for _ in 0..opts.reps.max(1) {
        for (k, &backend) in order.iter().enumerate() {
            drop(structures[k].take());
            std::thread::sleep(std::time::Duration::from_millis(20));
            let t = Instant::now();
            let a = pool.install(|| accel::build_with_threads(scene, backend, Some(opts.threads)))?;
            build_times[k].push(t.elapsed().as_secs_f64());
            structures[k] = Some(a);
        }
    }
    Ok(order
        .into_iter()
        .zip(structures)
        .zip(build_times)
        .map(|((backend, acc), times)| {
            let spread = times
                .iter()
                .fold((f64::MAX, 0f64), |(lo, hi), &t| (lo.min(t), hi.max(t)));
            (backend, acc.expect("reps >= 1"), median(times), spread)
        })
        .collect())
}

/// Seconds of each repetition, per backend and kind of ray (primary, coherent primary,
/// incoherent, shadow, coherent shadow), and of raw Embree's loops (primary, incoherent, coherent primary,
/// 8-wide packets) when measured.
struct Traced {
    times: Vec<[Vec<f64>; 5]>,
    raw: Option<[Vec<f64>; 4]>,
}

/// The repetitions of the backends' traces interleaved, so that the load of this shared
/// machine, which drifts over seconds, weighs on both alike; with one thread and Embree built
/// in, Embree is also traced without the wrapper (the same scene built the same way).
fn timed_traces(
    scene: &Scene,
    built: &[Built],
    rays: &RaySets,
    opts: &BenchOptions,
    pool: &rayon::ThreadPool,
) -> Result<Traced> {
    #[cfg(feature = "embree")]
    let raw = if opts.threads == 1 && built.iter().any(|b| b.0 == Backend::Embree) {
        Some(crate::accel::embree::EmbreeAccel::build_with(
            scene,
            crate::accel::embree::BuildOptions {
                threads: Some(1),
                ..Default::default()
            },
        )?)
    } else {
        None
    };
    let mut times = vec![[Vec::new(), Vec::new(), Vec::new(), Vec::new(), Vec::new()]; built.len()];
    #[allow(unused_mut)] // only Embree's loops fill it
    let mut raw_times: [Vec<f64>; 4] = Default::default();
    let row = opts.resolution.map_or(scene.settings.width, |(w, _)| w) as usize;
    for rep in 0..opts.reps.max(1) {
        // Each kind of ray by both backends back to back: the pairs compared are measured
        // within a fraction of a second of each other, in turns first and second (whichever
        // goes second finds the rays they share in the caches).
        let kinds: [&Measure; 5] = [
            &|acc| time_closest(acc, &rays.primary, pool),
            &|acc| time_coherent(acc, &rays.primary, row, pool),
            &|acc| time_closest(acc, &rays.incoherent, pool),
            &|acc| time_occluded(acc, &rays.shadow, pool),
            &|acc| time_coherent_shadow(acc, rays, pool),
        ];
        for (kind, measure) in kinds.iter().enumerate() {
            let order: Vec<usize> = if rep % 2 == 0 {
                (0..built.len()).collect()
            } else {
                (0..built.len()).rev().collect()
            };
            for k in order {
                if opts.threads > 1 {
                    // Let the other backend's worker threads go idle first.
                    std::thread::sleep(std::time::Duration::from_millis(20));
                }
                times[k][kind].push(measure(built[k].1.as_ref()));
            }
        }
        #[cfg(feature = "embree")]
        if let Some(raw) = &raw {
            raw.prepare_thread();
            let mut time = |slot: usize, f: &dyn Fn() -> usize| {
                let t = Instant::now();
                black_box(f());
                raw_times[slot].push(t.elapsed().as_secs_f64());
            };
            time(0, &|| raw.raw_intersect_loop(&rays.primary, false));
            time(1, &|| raw.raw_intersect_loop(&rays.incoherent, false));
            time(2, &|| raw.raw_intersect_loop(&rays.primary, true));
            time(3, &|| raw.raw_intersect8_loop(&rays.primary));
        }
    }
    let measured_raw = !raw_times[0].is_empty();
    Ok(Traced {
        times,
        raw: measured_raw.then_some(raw_times),
    })
}

/// Each backend's medians as rates, by name.
fn backend_figures(built: &[Built], traced: &Traced, rays: &RaySets, prims: usize) -> BTreeMap<String, BackendFigures> {
    let mut backends = BTreeMap::new();
    for ((backend, acc, build_t, (fastest, slowest)), [prim, coherent, inco, shad, coherent_shad]) in
        built.iter().zip(&traced.times)
    {
        let rate = |n: usize, t: &Vec<f64>| mrays(n, median(t.clone()));
        let mut figures = BackendFigures {
            build_ms: build_t * 1e3,
            build_ms_range: (fastest * 1e3, slowest * 1e3),
            primary_mrays: rate(rays.primary.len(), prim),
            coherent_primary_mrays: rate(rays.primary.len(), coherent),
            incoherent_mrays: rate(rays.incoherent.len(), inco),
            shadow_mrays: rate(rays.shadow.len(), shad),
            coherent_shadow_mrays: rate(rays.shadow.len(), coherent_shad),
            bytes_per_prim: acc.memory_bytes() as f64 / prims.max(1) as f64,
            ..Default::default()
        };
        if let (Backend::Embree, Some([p, i, c, p8])) = (backend, &traced.raw) {
            figures.raw_primary_mrays = Some(rate(rays.primary.len(), p));
            figures.raw_incoherent_mrays = Some(rate(rays.incoherent.len(), i));
            figures.raw_coherent_primary_mrays = Some(rate(rays.primary.len(), c));
            figures.packet8_primary_mrays = Some(rate(rays.primary.len(), p8));
        }
        backends.insert(backend.name().to_string(), figures);
    }
    backends
}

/// The fraction of the primary and incoherent rays on which the two backends agree (1 with
/// one backend).
fn agreement(scene: &Scene, built: &[Built], rays: &RaySets) -> f64 {
    let all: Vec<Ray> = rays.primary.iter().chain(&rays.incoherent).copied().collect();
    let answers: Vec<Vec<Option<crate::geometry::Hit>>> = built
        .iter()
        .map(|(_, acc, _, _)| {
            acc.prepare_thread();
            all.iter().map(|r| acc.intersect(r, 0.0, f32::INFINITY)).collect()
        })
        .collect();
    if answers.len() != 2 {
        return 1.0;
    }
    let same = all
        .iter()
        .zip(answers[0].iter().zip(&answers[1]))
        .filter(|(r, (a, b))| validate::compare_hits(scene, r, a.as_ref(), b.as_ref()) == validate::Verdict::Agree)
        .count();
    same as f64 / all.len().max(1) as f64
}
