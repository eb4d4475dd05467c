//! `whitted bench`: both backends on the same rays, as a table (and JSON, and an SVG chart).

use super::args::BenchArgs;
use super::log::{count, Log};
use super::paths::check_output;
use super::Exit;
use whitted::render::output;
use whitted::scene::Scene;
use whitted::tools::bench;
use whitted::Result;

pub fn run(a: BenchArgs, log: &Log) -> anyhow::Result<Exit> {
    if let Some(p) = &a.json {
        check_output(p, &["json"], "--json")?;
    }
    if let Some(p) = &a.plot {
        check_output(p, &["svg"], "--plot")?;
    }
    let inputs = if a.inputs.is_empty() {
        bench::default_inputs(&std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes"))?
    } else {
        a.inputs
            .iter()
            .map(|p| {
                // A name of a generated input, unless a file of that name exists.
                if !p.exists() {
                    if let Some(generated) = p.to_str().and_then(bench::generated_input) {
                        return Ok(generated);
                    }
                }
                let scene = Scene::load(p)?;
                for w in &scene.warnings {
                    log.warn(w);
                }
                Ok(bench::BenchInput {
                    name: p
                        .file_stem()
                        .map(|s| s.to_string_lossy().into_owned())
                        .unwrap_or_default(),
                    scene,
                })
            })
            .collect::<Result<Vec<_>>>()?
    };
    let opts = bench::BenchOptions {
        threads: a.threads as usize,
        reps: a.reps as usize,
        resolution: a.resolution,
    };
    log.stat(format!(
        "bench: {}, {}, median of {}; native queries in {}",
        count(inputs.len() as u64, "input", "inputs"),
        count(opts.threads as u64, "thread", "threads"),
        count(opts.reps as u64, "run", "runs"),
        whitted::accel::native::Isa::best().description()
    ));
    let mut reports = Vec::new();
    for input in &inputs {
        log.stat(format!(
            "bench: {} ({})",
            input.name,
            count(input.scene.triangle_count() as u64, "triangle", "triangles")
        ));
        reports.push(bench::run_input(input, &opts)?);
    }
    print!("{}", bench::to_table(&reports));
    if let Some(path) = &a.json {
        output::atomic_write(path, |tmp| {
            std::fs::write(tmp, bench::to_json(&reports)).map_err(|e| e.to_string())
        })?;
    }
    if let Some(path) = &a.plot {
        output::atomic_write(path, |tmp| {
            std::fs::write(tmp, bench::to_svg(&reports)).map_err(|e| e.to_string())
        })?;
    }
    Ok(Exit::Success)
}
