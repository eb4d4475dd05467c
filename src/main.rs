//! The `whitted` binary: parse the command line, call the library, map errors to exit codes
//! (0 success, 1 failure, 2 bad usage or bad input).

use anyhow::Context;
use clap::Parser;
use std::process::ExitCode;
use std::time::Instant;
use whitted::accel::{self, Backend};
use whitted::cli::{Cli, Command, GenerateArgs, RenderArgs, Shape};
use whitted::render::{self, output, RenderOptions};
use whitted::scene::Scene;
use whitted::{generate, Error};

fn main() -> ExitCode {
    let cli = Cli::parse();
    let result = match cli.command {
        Command::Render(args) => run_render(args),
        Command::Generate(args) => run_generate(args),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("whitted: error: {e:#}");
            let bad_input = e
                .chain()
                .any(|c| c.downcast_ref::<Error>().is_some_and(Error::is_bad_input));
            ExitCode::from(if bad_input { 2 } else { 1 })
        }
    }
}

fn run_render(a: RenderArgs) -> anyhow::Result<()> {
    let out = a.output.clone().unwrap_or_else(|| a.input.with_extension("png"));
    output::format_of(&out)?;
    let backend = a.backend.map(Backend::from).unwrap_or_else(Backend::default_available);
    if !backend.is_available() {
        return Err(Error::BackendUnavailable(backend.to_string()).into());
    }

    let t0 = Instant::now();
    let mut scene = Scene::load(&a.input)?;
    let load_s = t0.elapsed().as_secs_f64();
    for w in &scene.warnings {
        eprintln!("whitted: warning: {w}");
    }
    let s = &mut scene.settings;
    s.width = a.width.unwrap_or(s.width);
    s.height = a.height.unwrap_or(s.height);
    s.samples = a.samples.unwrap_or(s.samples);
    s.max_depth = a.max_depth.unwrap_or(s.max_depth);
    scene.finish()?;
    if a.threads == Some(0) {
        return Err(Error::InvalidInput("--threads must be at least 1".into()).into());
    }

    let t1 = Instant::now();
    let accel =
        accel::build(&scene, backend).with_context(|| format!("building the {backend} acceleration structure"))?;
    let build_s = t1.elapsed().as_secs_f64();
    let opts = RenderOptions {
        threads: a.threads,
        seed: 0,
    };
    let (film, stats) = render::render(&scene, accel.as_ref(), &opts)?;
    output::write_png(&out, &film, a.exposure)?;
    eprintln!(
        "whitted: {} triangles, {} spheres, {} planes | load {:.3} s | {backend} build {:.1} ms | render {:.3} s, {} rays, {:.2} Mrays/s | wrote {} ({}x{})",
        scene.triangle_count(),
        scene.count(|s| matches!(s, whitted::scene::Shape::Sphere(_))),
        scene.count(|s| matches!(s, whitted::scene::Shape::Plane(_))),
        load_s,
        build_s * 1e3,
        stats.seconds,
        stats.rays.total(),
        stats.mrays_per_second(),
        out.display(),
        film.width,
        film.height,
    );
    Ok(())
}

fn run_generate(a: GenerateArgs) -> anyhow::Result<()> {
    if !a.output.extension().is_some_and(|e| e.eq_ignore_ascii_case("obj")) {
        return Err(Error::InvalidInput(format!("{}: output must be an .obj file", a.output.display())).into());
    }
    let tris = a.triangles.clamp(32, 200_000_000) as f64;
    let object = match a.shape {
        Shape::Torus => {
            // rings·sides·2 = tris with rings = 2·sides.
            let sides = (tris / 4.0).sqrt().round().max(3.0) as u32;
            generate::torus("torus", 1.0, 0.35, 2 * sides, sides)
        }
        Shape::BumpySphere => generate::bumpy_sphere("sphere", 1.0, (tris / 4.0).sqrt().round() as u32),
    };
    generate::write_obj(&a.output, &[object], None)?;
    eprintln!("whitted: wrote {}", a.output.display());
    Ok(())
}
