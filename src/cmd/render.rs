//! `whitted render`: load, build, render, write, and say what it took.

use super::args::RenderArgs;
use super::job::{check_arguments, RenderJob};
use super::log::{count, Log};
use super::progress::{Phase, TileBar};
use super::Exit;
use anyhow::Context;
use std::time::Instant;
use whitted::accel;
use whitted::render::{self, output};
use whitted::scene::{Scene, Shape};
use whitted::Error;

pub fn run(a: RenderArgs, log: &Log) -> anyhow::Result<Exit> {
    if let Some(job) = &a.job {
        return super::task::run(job, &a, log);
    }
    let Some(input) = a.input.clone() else {
        return Err(Error::InvalidInput("render needs an INPUT scene or --job".into()).into());
    };
    let (output, _) = check_arguments(&input, &a, log)?;
    super::checkpoint::check_before_loading(&output, a.resume)?;
    let edits = a.settings.edits();
    let t0 = Instant::now();
    let loaded = {
        let _phase = Phase::start(format!("loading {}", input.display()), log.is_quiet());
        Scene::load_with(&input, &whitted::load::edits::load_options(&edits)?)
    };
    let mut scene = loaded?;
    let load_s = t0.elapsed().as_secs_f64();
    for w in &scene.warnings {
        log.warn(w);
    }
    let job = RenderJob::new(&input, &a, None, &edits, &mut scene, log)?;
    // The textures' pyramids belong to loading them, once the filter is known.
    let t_textures = Instant::now();
    scene.prepare_textures();
    let load_s = load_s + t_textures.elapsed().as_secs_f64();
    let s = &job.settings;
    log.detail(format!(
        "{} -> {}: {}x{}, {}, depth {}, {} backend",
        job.input.display(),
        job.output.display(),
        s.width,
        s.height,
        s.sampling(),
        s.max_depth,
        s.backend
    ));

    let t1 = Instant::now();
    let built = {
        let _phase = Phase::start(
            format!(
                "building the {} BVH over {}",
                s.backend,
                count(scene.triangle_count() as u64, "triangle", "triangles")
            ),
            log.is_quiet(),
        );
        accel::build_with(&scene, s.backend, &job.build)
    };
    let accel = built.with_context(|| format!("building the {} acceleration structure", s.backend))?;
    let build_s = t1.elapsed().as_secs_f64();

    let rendered = {
        let bar = TileBar::new(log.is_quiet());
        super::checkpoint::render(&scene, accel.as_ref(), &job, &bar)
    };
    let (film, stats) = rendered.map_err(|e| match e {
        Error::Interrupted => {
            log.warn(format!(
                "stopped: the finished tiles are in {}; run again with --resume to finish",
                super::checkpoint::folder_of(&job.output).display()
            ));
            e
        }
        other => other,
    })?;

    let t2 = Instant::now();
    output::write(&job.output, &film, s)?;
    super::checkpoint::remove(&job.output);
    let write_s = t2.elapsed().as_secs_f64();

    report(&scene, &job, accel.as_ref(), &stats, [load_s, build_s, write_s], log);
    log.stat(format!("wrote {}", job.output.display()));
    Ok(Exit::Success)
}

/// The statistics lines: counts and sampling, time per phase, rays by kind and memory.
fn report(
    scene: &Scene,
    job: &RenderJob,
    accel: &dyn accel::Accel,
    stats: &render::RenderStats,
    [load_s, build_s, write_s]: [f64; 3],
    log: &Log,
) {
    let s = &job.settings;
    let r = &stats.rays;
    let shapes = |f: fn(&Shape) -> bool| scene.count(f) as u64;
    let sampling = match s.adaptive {
        Some(t) => format!(
            "adaptive (threshold {t}): {:.2} primary rays per pixel",
            stats.primary_per_pixel()
        ),
        None => format!("{} spp", s.samples),
    };
    let instances = shapes(|s| matches!(s, Shape::Instance(_)));
    let triangles = match instances {
        0 => count(scene.triangle_count() as u64, "triangle", "triangles"),
        n => format!(
            "{} ({} stored, {})",
            count(scene.triangle_count() as u64, "triangle", "triangles"),
            scene.unique_triangle_count(),
            count(n, "instance", "instances")
        ),
    };
    log.stat(format!(
        "{triangles}, {}, {} | {}x{}, {sampling}",
        count(shapes(|s| matches!(s, Shape::Sphere(_))), "sphere", "spheres"),
        count(shapes(|s| matches!(s, Shape::Plane(_))), "plane", "planes"),
        s.width,
        s.height,
    ));
    log.stat(format!(
        "load {load_s:.3} s{} | {}{} build {:.1} ms ({:.1} MiB) | render {:.3} s | write {write_s:.3} s",
        load_rate(&job.input, load_s),
        s.backend,
        accel
            .instruction_set()
            .map(|isa| format!(" ({isa})"))
            .unwrap_or_default(),
        build_s * 1e3,
        accel.memory_bytes() as f64 / (1 << 20) as f64,
        stats.seconds,
    ));
    log.stat(format!(
        "rays {} primary, {} shadow, {} reflection, {} refraction | {:.2} Mrays/s | peak memory {}",
        r.primary,
        r.shadow,
        r.reflection,
        r.refraction,
        stats.mrays_per_second(),
        render::stats::peak_rss_bytes()
            .map(|b| format!("{:.1} MiB", b as f64 / (1 << 20) as f64))
            .unwrap_or("n/a".into()),
    ));
}

/// " (N MB/s)" for an OBJ that took long enough to measure, else nothing.
pub fn load_rate(input: &std::path::Path, seconds: f64) -> String {
    let is_obj = matches!(
        whitted::scene::lowercase_extension(input).as_deref(),
        Some("obj" | "ply")
    );
    match std::fs::metadata(input) {
        Ok(m) if is_obj && seconds >= 0.01 => format!(" ({:.0} MB/s)", m.len() as f64 / 1e6 / seconds),
        _ => String::new(),
    }
}
