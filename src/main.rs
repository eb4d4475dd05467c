//! The `whitted` binary: parse the command line, call the library, map errors to exit codes
//! (0 success, 1 failure, 2 bad usage or bad input).

use anyhow::Context;
use clap::Parser;
use std::process::ExitCode;
use std::time::Instant;
use whitted::accel::{self, Backend};
use whitted::cli::{BenchArgs, Cli, Command, GenerateArgs, InfoArgs, RenderArgs, Shape, ValidateArgs};
use whitted::render::{self, output, RenderOptions};
use whitted::scene::Scene;
use whitted::{bench, generate, Error};

fn main() -> ExitCode {
    let cli = Cli::parse();
    let result = match cli.command {
        Command::Render(args) => run_render(args),
        Command::Generate(args) => run_generate(args),
        Command::Bench(args) => run_bench(args),
        Command::Validate(args) => run_validate(args),
        Command::Info(args) => run_info(args),
    };
    match result {
        Ok(true) => ExitCode::SUCCESS,
        Ok(false) => ExitCode::FAILURE,
        Err(e) => {
            eprintln!("whitted: error: {e:#}");
            let ours = || e.chain().filter_map(|c| c.downcast_ref::<Error>());
            if ours().any(|e| matches!(e, Error::Interrupted)) {
                return ExitCode::from(130); // the shell's code for SIGINT
            }
            let bad_input = ours().any(Error::is_bad_input);
            ExitCode::from(if bad_input { 2 } else { 1 })
        }
    }
}

/// From this many triangles Embree builds its compact BVH.
const COMPACT_FROM_TRIANGLES: usize = 4_000_000;

fn run_render(a: RenderArgs) -> anyhow::Result<bool> {
    let out = a.output.clone().unwrap_or_else(|| a.input.with_extension("png"));
    let format = output::format_of(&out)?;
    if !a.aov.is_empty() && format != output::Format::Exr {
        return Err(Error::InvalidInput(format!("--aov needs an .exr output, not {}", out.display())).into());
    }
    let backend = a.backend.map(Backend::from).unwrap_or_else(Backend::default_available);
    if !backend.is_available() {
        return Err(Error::BackendUnavailable(backend.to_string()).into());
    }
    if a.threads == Some(0) {
        return Err(Error::InvalidInput("--threads must be at least 1".into()).into());
    }

    let t0 = Instant::now();
    let spinner = phase(format!("loading {}", a.input.display()));
    let loaded = Scene::load(&a.input);
    spinner.finish_and_clear();
    let mut scene = loaded?;
    let load_s = t0.elapsed().as_secs_f64();
    let is_obj = a.input.extension().is_some_and(|e| e.eq_ignore_ascii_case("obj"));
    let load_rate = match std::fs::metadata(&a.input) {
        Ok(m) if is_obj => format!(" ({:.0} MB/s)", m.len() as f64 / 1e6 / load_s.max(1e-9)),
        _ => String::new(),
    };
    for w in &scene.warnings {
        eprintln!("whitted: warning: {w}");
    }
    let s = &mut scene.settings;
    s.width = a.width.unwrap_or(s.width);
    s.height = a.height.unwrap_or(s.height);
    s.samples = a.samples.unwrap_or(s.samples);
    s.max_depth = a.max_depth.unwrap_or(s.max_depth);
    scene.finish()?;

    let t1 = Instant::now();
    let spinner = phase(format!(
        "building the {backend} BVH over {} triangles",
        scene.triangle_count()
    ));
    // Big meshes get Embree's compact BVH: measured on 10M triangles it halves the structure
    // (64 -> 34 B/triangle) and keeps the whole render under 100 B/triangle.
    let compact = a.embree_compact || scene.triangle_count() >= COMPACT_FROM_TRIANGLES;
    let config = accel::BuildConfig {
        threads: None,
        quality: a.embree_quality.into(),
        compact,
    };
    let accel = accel::build_with(&scene, backend, &config)
        .with_context(|| format!("building the {backend} acceleration structure"))?;
    spinner.finish_and_clear();
    let build_s = t1.elapsed().as_secs_f64();

    let _ = ctrlc::set_handler(|| render::CANCEL.store(true, std::sync::atomic::Ordering::Relaxed));
    let progress = progress_bar(render::tile_count(scene.settings.width, scene.settings.height));
    let opts = RenderOptions {
        threads: a.threads,
        seed: a.seed,
        aovs: !a.aov.is_empty(),
        adaptive: a.adaptive,
        progress: Some(progress.clone()),
    };
    let rendered = render::render(&scene, accel.as_ref(), &opts);
    progress.finish_and_clear();
    let (film, stats) = rendered?;

    let t2 = Instant::now();
    output::write(&out, &film, a.exposure, a.half)?;
    let write_s = t2.elapsed().as_secs_f64();

    let r = &stats.rays;
    let count = |f: fn(&whitted::scene::Shape) -> bool| scene.count(f);
    eprintln!(
        "whitted: {} triangles, {} spheres, {} planes | {}x{}, {} spp{}",
        scene.triangle_count(),
        count(|s| matches!(s, whitted::scene::Shape::Sphere(_))),
        count(|s| matches!(s, whitted::scene::Shape::Plane(_))),
        film.width,
        film.height,
        scene.settings.samples,
        a.adaptive
            .map(|t| format!(" (adaptive, threshold {t})"))
            .unwrap_or_default(),
    );
    eprintln!(
        "whitted: load {load_s:.3} s{load_rate} | {backend} build {:.1} ms ({:.1} MiB) | render {:.3} s | write {write_s:.3} s",
        build_s * 1e3,
        accel.memory_bytes() as f64 / (1 << 20) as f64,
        stats.seconds,
    );
    eprintln!(
        "whitted: rays {} primary, {} shadow, {} reflection, {} refraction | {:.2} Mrays/s | peak memory {}",
        r.primary,
        r.shadow,
        r.reflection,
        r.refraction,
        stats.mrays_per_second(),
        render::stats::peak_rss_bytes()
            .map(|b| format!("{:.1} MiB", b as f64 / (1 << 20) as f64))
            .unwrap_or("n/a".into()),
    );
    eprintln!("whitted: wrote {}", out.display());
    Ok(true)
}

/// A spinner naming a phase (loading, building) on stderr, drawn only when stderr is a terminal.
fn phase(message: String) -> indicatif::ProgressBar {
    use std::io::IsTerminal;
    if !std::io::stderr().is_terminal() {
        return indicatif::ProgressBar::hidden();
    }
    let spinner = indicatif::ProgressBar::new_spinner().with_message(message);
    spinner.enable_steady_tick(std::time::Duration::from_millis(120));
    spinner
}

/// A tile progress bar on stderr, drawn only when stderr is a terminal.
fn progress_bar(tiles: u64) -> indicatif::ProgressBar {
    use std::io::IsTerminal;
    if !std::io::stderr().is_terminal() {
        return indicatif::ProgressBar::hidden();
    }
    let bar = indicatif::ProgressBar::new(tiles);
    if let Ok(style) =
        indicatif::ProgressStyle::with_template("rendering [{bar:40}] {percent:>3}% {elapsed} (eta {eta})")
    {
        bar.set_style(style.progress_chars("=> "));
    }
    bar
}

fn run_generate(a: GenerateArgs) -> anyhow::Result<bool> {
    if !a.output.extension().is_some_and(|e| e.eq_ignore_ascii_case("obj")) {
        return Err(Error::InvalidInput(format!("{}: output must be an .obj file", a.output.display())).into());
    }
    let tris = a.triangles.clamp(32, 200_000_000) as f64;
    let mut object = match a.shape {
        Shape::Torus => {
            // rings·sides·2 = tris with rings = 2·sides.
            let sides = (tris / 4.0).sqrt().round().max(3.0) as u32;
            generate::torus("torus", 1.0, 0.35, 2 * sides, sides)
        }
        Shape::BumpySphere => generate::bumpy_sphere("sphere", 1.0, (tris / 4.0).sqrt().round() as u32),
        Shape::Terrain => {
            let mut tiles = generate::terrain(tris as u64, a.objects.clamp(1, 1024));
            for t in &mut tiles {
                t.material = a.material.clone();
            }
            generate::write_obj(&a.output, &tiles, a.mtllib.as_deref())?;
            eprintln!("whitted: wrote {}", a.output.display());
            return Ok(true);
        }
    };
    object.material = a.material.clone();
    generate::write_obj(&a.output, &[object], a.mtllib.as_deref())?;
    eprintln!("whitted: wrote {}", a.output.display());
    Ok(true)
}

fn run_bench(a: BenchArgs) -> anyhow::Result<bool> {
    if a.threads == 0 || a.reps == 0 {
        return Err(Error::InvalidInput("--threads and --reps must be at least 1".into()).into());
    }
    let inputs = if a.inputs.is_empty() {
        bench::default_inputs(
            std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
                .join("scenes")
                .as_path(),
        )?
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
                Ok(bench::BenchInput {
                    name: p
                        .file_stem()
                        .map(|s| s.to_string_lossy().into_owned())
                        .unwrap_or_default(),
                    scene: Scene::load(p)?,
                })
            })
            .collect::<whitted::Result<Vec<_>>>()?
    };
    let opts = bench::BenchOptions {
        threads: a.threads,
        reps: a.reps,
        resolution: a.resolution,
    };
    eprintln!(
        "whitted bench: {} inputs, {} thread(s), median of {} runs",
        inputs.len(),
        opts.threads,
        opts.reps
    );
    let mut reports = Vec::new();
    for input in &inputs {
        eprintln!(
            "whitted bench: {} ({} triangles)",
            input.name,
            input.scene.triangle_count()
        );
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
    Ok(true)
}

/// Exit 0 only when both backends agree within the documented thresholds.
fn run_validate(a: ValidateArgs) -> anyhow::Result<bool> {
    use whitted::validate;
    if a.rays == 0 {
        return Err(Error::InvalidInput("--rays must be at least 1".into()).into());
    }
    if Backend::available().len() < 2 {
        return Err(Error::BackendUnavailable("embree (validate compares it with native)".into()).into());
    }
    let scene = Scene::load(&a.input)?;
    for w in &scene.warnings {
        eprintln!("whitted: warning: {w}");
    }
    let embree = accel::build(&scene, Backend::Embree)?;
    let native = accel::build(&scene, Backend::Native)?;
    let name = a.input.display().to_string();
    let report = validate::validate(&name, &scene, embree.as_ref(), native.as_ref(), a.rays);
    println!("{name}: embree vs native");
    for (family, f) in &report.families {
        println!(
            "  {family:<10} {:>8} rays  agree {:>9.5}  ties {:>5}  edges {:>5}  unexplained {:>5}",
            f.rays, f.agreement, f.ties, f.edges, f.unexplained
        );
    }
    println!("  render PSNR {:.1} dB", report.psnr_db);
    for w in &report.worst {
        println!(
            "  worst [{}] {}: origin {:?} dir {:?} t_max {} | embree {} | native {}",
            w.family, w.verdict, w.origin, w.dir, w.t_max, w.a, w.b
        );
    }
    println!(
        "  {} (thresholds: agreement >= {} and no unexplained disagreement per family, PSNR >= {} dB)",
        if report.passed { "PASS" } else { "FAIL" },
        validate::MIN_AGREEMENT,
        validate::MIN_PSNR_DB
    );
    if let Some(path) = &a.json {
        let text = serde_json::to_string_pretty(&report).expect("reports serialise");
        output::atomic_write(path, |tmp| std::fs::write(tmp, text).map_err(|e| e.to_string()))?;
    }
    Ok(report.passed)
}

/// Counts, bounds, materials, and an estimate of a render's memory.
fn run_info(a: InfoArgs) -> anyhow::Result<bool> {
    use whitted::scene::Shape as S;
    let t = Instant::now();
    let scene = Scene::load(&a.input)?;
    let load_s = t.elapsed().as_secs_f64();
    for w in &scene.warnings {
        eprintln!("whitted: warning: {w}");
    }
    let file_bytes = std::fs::metadata(&a.input).map(|m| m.len()).unwrap_or(0);
    let (mut vertices, mut mesh_bytes, mut meshes) = (0usize, 0usize, 0usize);
    for o in &scene.objects {
        if let S::Mesh(m) = &o.shape {
            vertices += m.vertex_count();
            mesh_bytes += m.memory_bytes();
            meshes += 1;
        }
    }
    let tris = scene.triangle_count();
    let b = scene.geometry_bounds();
    println!("{}", a.input.display());
    println!(
        "  objects    {} ({meshes} meshes, {} spheres, {} planes)",
        scene.objects.len(),
        scene.count(|s| matches!(s, S::Sphere(_))),
        scene.count(|s| matches!(s, S::Plane(_)))
    );
    println!("  triangles  {tris}");
    println!("  vertices   {vertices}");
    if !b.is_empty() {
        println!("  bounds     {:?} .. {:?}", b.min.to_array(), b.max.to_array());
    }
    println!(
        "  materials  {}",
        scene
            .materials
            .iter()
            .map(|m| m.name.as_str())
            .collect::<Vec<_>>()
            .join(", ")
    );
    println!(
        "  loaded in  {load_s:.3} s ({:.0} MB/s)",
        file_bytes as f64 / 1e6 / load_s.max(1e-9)
    );
    let s = &scene.settings;
    let film = s.width as u64 * s.height as u64 * 40;
    let mib = |b: f64| b / (1u64 << 20) as f64;
    // Per primitive: Embree's BVH measures ~65 B, the native BVH ~63 B plus ~80 B while building.
    println!(
        "  memory     scene {:.1} MiB; a {}x{} render needs about {:.1} MiB with embree, {:.1} MiB with native",
        mib(mesh_bytes as f64),
        s.width,
        s.height,
        mib(mesh_bytes as f64 + 66.0 * tris as f64 + film as f64),
        mib(mesh_bytes as f64 + 145.0 * tris as f64 + film as f64)
    );
    if a.compare_parsers && a.input.extension().is_some_and(|e| e.eq_ignore_ascii_case("obj")) {
        use whitted::scene::obj::{parse_models, Parser};
        let mb = file_bytes as f64 / 1e6;
        // The median of five parses each, alternating, the file in the page cache.
        let once = |p: Parser| -> anyhow::Result<f64> {
            let t = Instant::now();
            let r = parse_models(&a.input, p)?;
            let secs = t.elapsed().as_secs_f64();
            drop(r);
            Ok(secs)
        };
        let (mut tobj, mut auto) = (Vec::new(), Vec::new());
        for _ in 0..5 {
            tobj.push(once(Parser::Tobj)?);
            auto.push(once(Parser::Auto)?);
        }
        let median = |mut v: Vec<f64>| {
            v.sort_by(|a, b| a.total_cmp(b));
            v[v.len() / 2]
        };
        let time = |p: Parser| -> anyhow::Result<f64> {
            Ok(median(if p == Parser::Tobj { tobj.clone() } else { auto.clone() }))
        };
        let fast = whitted::scene::obj::parse_fast(&a.input)?.is_some();
        let tobj_s = time(Parser::Tobj)?;
        let auto_s = time(Parser::Auto)?;
        println!(
            "  parsers    tobj {:.0} MB/s, {} {:.0} MB/s: {:.1}x",
            mb / tobj_s,
            if fast { "fast" } else { "fast (declined: tobj)" },
            mb / auto_s,
            tobj_s / auto_s
        );
    }
    Ok(true)
}
