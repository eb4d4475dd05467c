//! `whitted render --job JOB [--task I]`: one task of a planned job. Its tiles are linear float
//! EXRs carrying the job's hash and the task in their headers; a tile whose valid output is
//! already there is not rendered again, so a scheduler may rerun any task.

use super::args::{ImageSettings, RenderArgs};
use super::job::RenderJob;
use super::log::{count, Log};
use super::progress::{cancel_on_ctrl_c, TileBar};
use super::Exit;
use std::path::Path;
use whitted::accel;
use whitted::job::assets::{check_sources, combined, resolve, verify, Roots};
use whitted::job::{task_index_from, Manifest, Task, Tile};
use whitted::render::{self, output};
use whitted::scene::Scene;
use whitted::settings::SettingsLayer;
use whitted::Error;

/// The header attributes a job's tiles carry.
pub const JOB_ATTRIBUTE: &str = "whitted.job";
/// See [`JOB_ATTRIBUTE`].
pub const TASK_ATTRIBUTE: &str = "whitted.task";
/// See [`JOB_ATTRIBUTE`]: the fingerprint of the assets the tile was rendered from.
pub const ASSETS_ATTRIBUTE: &str = "whitted.assets";

pub fn run(job_dir: &Path, a: &RenderArgs, log: &Log) -> anyhow::Result<Exit> {
    // Absolute, through its real folders, as the plan recorded the paths relative to it.
    let job_dir = &std::fs::canonicalize(job_dir).map_err(|e| Error::io(job_dir, e))?;
    let roots = Roots(a.roots.clone());
    let overridden = a.settings.layer() != SettingsLayer::default() || !a.settings.edits().is_empty();
    if overridden {
        return Err(Error::InvalidInput(
            "a job renders with the settings of its manifest; plan it again to change them".into(),
        )
        .into());
    }
    let (manifest, hash) = Manifest::load(job_dir)?;
    let fingerprint = combined(&manifest.assets);
    let index = task_index(a.task)?;
    let Some(task) = manifest.tasks.get(index) else {
        return Err(Error::InvalidInput(format!(
            "task {index} is out of range: the job has tasks 0 to {}",
            manifest.tasks.len() - 1
        ))
        .into());
    };
    let todo: Vec<&Tile> = task
        .tiles
        .iter()
        .filter(|t| !tile_is_done(job_dir, t, (&hash, &fingerprint), index))
        .collect();
    if todo.is_empty() {
        log.stat(format!("task {index} is already done"));
        return Ok(Exit::Success);
    }
    let scene_path = resolve(&manifest.scene, job_dir, &roots);
    verify(&manifest.assets, job_dir, &roots)?;
    let mut edits = manifest.edits.clone();
    if let Some(path) = &edits.environment {
        edits.environment = Some(resolve(path, job_dir, &roots));
    }
    let options = whitted::load::edits::load_options(&edits)?;
    let mut scene = Scene::load_with(&scene_path, &options)?;
    check_sources(&scene.sources, &manifest.assets, job_dir, &roots)?;
    // The first tile's arguments are checked as a render's would be; the job they make
    // decides the structure, and the other tiles differ only in region and file.
    let first_tile = todo[0];
    let args = RenderArgs {
        input: Some(scene_path.clone()),
        output: Some(job_dir.join(&first_tile.output)),
        threads: a.threads,
        pixel_bounds: Some([
            first_tile.bounds.x0,
            first_tile.bounds.x1,
            first_tile.bounds.y0,
            first_tile.bounds.y1,
        ]),
        crop_window: None,
        frame: Some(task.frame),
        build: a.build.clone(),
        settings: ImageSettings::default(),
        resume: false,
        job: None,
        task: None,
        roots: Vec::new(),
    };
    let recorded = SettingsLayer::complete(&manifest.settings);
    let first = RenderJob::new(&scene_path, &args, Some(&recorded), &edits, &mut scene, log)?;
    let accel = accel::build_with(&scene, first.settings.backend, &first.build)?;
    let cancel = cancel_on_ctrl_c();
    for tile in &todo {
        // The manifest checked every tile's region and file.
        let job = RenderJob {
            bounds: Some(tile.bounds),
            output: job_dir.join(&tile.output),
            ..first.clone()
        };
        let (film, stats) = {
            let bar = TileBar::new(log.is_quiet());
            render::render_observed(&scene, accel.as_ref(), &job.render_options(cancel.clone()), &bar)?
        };
        let task_text = index.to_string();
        let how = output::ExrEncoding {
            compression: job.settings.exr_compression,
            ..Default::default()
        };
        output::write_exr_tagged(
            &job.output,
            &film,
            &how,
            &[
                (JOB_ATTRIBUTE, &hash),
                (TASK_ATTRIBUTE, &task_text),
                (ASSETS_ATTRIBUTE, &fingerprint),
            ],
        )?;
        log.stat(format!(
            "task {index}: tile {} in {:.3} s, wrote {}",
            tile.bounds,
            stats.seconds,
            job.output.display()
        ));
    }
    log.stat(format!(
        "task {index} done ({})",
        count(task.tiles.len() as u64, "tile", "tiles")
    ));
    Ok(Exit::Success)
}

/// The task to render: `--task`, or the first of the schedulers' array index variables set.
fn task_index(given: Option<usize>) -> Result<usize, Error> {
    if let Some(i) = given {
        return Ok(i);
    }
    let (var, value) = task_index_from(|k| std::env::var(k).ok()).ok_or_else(|| {
        Error::InvalidInput(format!(
            "no --task, and none of {} is set",
            whitted::job::TASK_INDEX_VARS.join(", ")
        ))
    })?;
    value
        .trim()
        .parse()
        .map_err(|_| Error::InvalidInput(format!("{var}={value} is not a task index")))
}

/// Whether a tile's output exists and belongs to this job, task and region.
pub fn tile_is_done(job_dir: &Path, tile: &Tile, job: (&str, &str), task: usize) -> bool {
    check_tile(job_dir, tile, job, task).is_ok()
}

/// Why a tile's output is not a finished tile of this job, if it is not.
/// `job` is the manifest's hash and the assets' fingerprint.
pub fn check_tile(
    job_dir: &Path,
    tile: &Tile,
    (hash, fingerprint): (&str, &str),
    task: usize,
) -> Result<render::Film, String> {
    let path = job_dir.join(&tile.output);
    if !path.exists() {
        return Err("missing".into());
    }
    let (film, tags) = output::read_exr(&path).map_err(|e| e.to_string())?;
    if tags.get(JOB_ATTRIBUTE).map(String::as_str) != Some(hash) {
        return Err(format!("{} belongs to another job", path.display()));
    }
    if tags.get(ASSETS_ATTRIBUTE).map(String::as_str) != Some(fingerprint) {
        return Err(format!(
            "{} was rendered from other versions of the scene's files",
            path.display()
        ));
    }
    if tags.get(TASK_ATTRIBUTE) != Some(&task.to_string()) {
        return Err(format!("{} belongs to another task", path.display()));
    }
    if film.bounds != tile.bounds {
        return Err(format!("{} holds {}, not {}", path.display(), film.bounds, tile.bounds));
    }
    Ok(film)
}

/// The tasks of a job none of whose tiles is missing or wrong, and the problems of the others.
pub fn survey(job_dir: &Path, tasks: &[Task], job: (&str, &str)) -> (Vec<usize>, Vec<(usize, String)>) {
    let mut done = Vec::new();
    let mut problems = Vec::new();
    for t in tasks {
        match t
            .tiles
            .iter()
            .map(|tile| check_tile(job_dir, tile, job, t.index))
            .find_map(Result::err)
        {
            None => done.push(t.index),
            Some(why) => problems.push((t.index, why)),
        }
    }
    (done, problems)
}
