//! `whitted plan`: a job folder with a manifest splitting the render into tasks of tiles.

use super::args::{PlanArgs, RenderArgs};
use super::job::{check_frame_pattern, RenderJob};
use super::log::{count, Log};
use super::paths::check_output;
use super::Exit;
use whitted::job::assets::{fingerprints, recorded};
use whitted::job::{Manifest, MANIFEST_FORMAT};
use whitted::scene::Scene;
use whitted::Error;

pub fn run(a: PlanArgs, log: &Log) -> anyhow::Result<Exit> {
    let input = std::fs::canonicalize(&a.input).map_err(|e| Error::io(&a.input, e))?;
    let stem = input
        .file_stem()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or("image".into());
    check_job_folder(&a.output)?;
    let edits = a.settings.edits();
    let mut scene = Scene::load_with(&input, &whitted::load::edits::load_options(&edits)?)?;
    for w in &scene.warnings {
        log.warn(w);
    }
    let (first, last) = match (a.frames, &scene.animation) {
        (Some(range), _) => range,
        (None, Some(anim)) => anim.frames(),
        (None, None) => (0, 0),
    };
    let frames: Vec<u32> = (first..=last).collect();
    let image = merged_image(&a, &stem, frames.len())?;
    // The checks of a render of the whole image. Its output stands in for the merged image
    // (same format) next to the input, since the job folder does not exist yet.
    let whole = RenderArgs {
        input: Some(input.clone()),
        output: Some(input.with_extension(ext(&image))),
        threads: None,
        pixel_bounds: None,
        crop_window: None,
        frame: None,
        build: super::args::BuildArgs::default(),
        settings: a.settings.clone(),
        resume: false,
        job: None,
        task: None,
        roots: Vec::new(),
    };
    let job = RenderJob::new(&input, &whole, None, &edits, &mut scene, log)?;
    let (width, height) = (job.settings.width, job.settings.height);
    let (cols, rows) = match (a.tiles, a.tile_size) {
        (Some(grid), _) => grid,
        (None, Some(n)) => (width.div_ceil(n), height.div_ceil(n)),
        (None, None) => (4, 4),
    };
    if cols > width || rows > height {
        log.warn(format!(
            "{cols}x{rows} tiles on a {width}x{height} image: {}x{} used (a tile needs a pixel)",
            cols.min(width),
            rows.min(height)
        ));
    }
    let tiles = Manifest::tiles(width, height, cols.min(width), rows.min(height));
    let job_dir = settled(&a.output);
    let t = std::time::Instant::now();
    let assets = fingerprints(&scene.sources, &job_dir)?;
    log.detail(format!(
        "fingerprinted {} ({:.1} MB) in {:.3} s",
        count(assets.len() as u64, "file", "files"),
        assets.iter().map(|a| a.bytes).sum::<u64>() as f64 / 1e6,
        t.elapsed().as_secs_f64()
    ));
    // The environment map named on the command line is recorded as the scene's files are:
    // relative to the job where they share a folder, so that the job moves with it.
    let mut edits = edits;
    if let Some(path) = &edits.environment {
        let absolute = std::fs::canonicalize(path).map_err(|e| Error::io(path, e))?;
        edits.environment = Some(recorded(&absolute, &job_dir));
    }
    let manifest = Manifest {
        format: MANIFEST_FORMAT,
        whitted_version: env!("CARGO_PKG_VERSION").into(),
        scene: recorded(&input, &job_dir),
        assets,
        settings: job.settings.clone(),
        edits,
        output: recorded(&settled(&image), &job_dir),
        tasks: Manifest::tasks(&tiles, a.tiles_per_task, &frames),
    };
    let hash = manifest.write(&a.output)?;
    for &f in &frames {
        scene
            .camera_at(f)
            .validate()
            .map_err(|e| Error::InvalidInput(format!("frame {f}: {e}")))?;
    }
    log.stat(format!(
        "planned {}: {} of at most {} over {}x{} pixels, {}; job {}",
        a.output.display(),
        count(manifest.tasks.len() as u64, "task", "tasks"),
        count(a.tiles_per_task as u64, "tile", "tiles"),
        width,
        height,
        count(frames.len() as u64, "frame", "frames"),
        &hash[..12]
    ));
    outln!("{}", manifest.tasks.len());
    Ok(Exit::Success)
}

/// Refuses a job folder that holds a job or cannot be written, before anything loads.
fn check_job_folder(job: &std::path::Path) -> Result<(), Error> {
    if job.join("manifest.json").exists() {
        return Err(Error::InvalidInput(format!(
            "{} already holds a job; plan into a new folder",
            job.display()
        )));
    }
    super::paths::check_folder_writable(job, "the job folder")
}

/// The image `merge` will write (`--image`, or `JOB/<stem>.png` with `####` for several
/// frames), checked.
fn merged_image(a: &PlanArgs, stem: &str, frames: usize) -> Result<std::path::PathBuf, Error> {
    let numbered = if frames > 1 { ".####" } else { "" };
    let image = a
        .image
        .clone()
        .unwrap_or_else(|| a.output.join(format!("{stem}{numbered}.png")));
    check_frame_pattern(&image, frames, "--image")?;
    if image.starts_with(&a.output) {
        whitted::render::output::format_of(&image)?;
    } else {
        check_output(&image, &["png", "exr"], "--image")?;
    }
    Ok(image)
}

/// `path` absolute, through the real folders of the part of it that exists (symbolic links
/// resolved, as the canonical scene path is), so that relative paths between them hold.
fn settled(path: &std::path::Path) -> std::path::PathBuf {
    let absolute = std::path::absolute(path).unwrap_or_else(|_| path.to_path_buf());
    let mut existing = absolute.as_path();
    let mut rest = Vec::new();
    while !existing.exists() {
        match (existing.parent(), existing.file_name()) {
            (Some(parent), Some(name)) => {
                rest.push(name.to_owned());
                existing = parent;
            }
            _ => return absolute,
        }
    }
    let mut out = std::fs::canonicalize(existing).unwrap_or_else(|_| existing.to_path_buf());
    out.extend(rest.iter().rev());
    out
}

fn ext(p: &std::path::Path) -> String {
    whitted::scene::lowercase_extension(p).unwrap_or_else(|| "png".into())
}
