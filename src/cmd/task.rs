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
use whitted::job::{sha256_hex, task_index_from, Manifest, Task, Tile};
use whitted::render::{self, output};
use whitted::scene::Scene;
use whitted::settings::SettingsLayer;
use whitted::Error;

/// The header attributes a job's tiles carry.
pub const JOB_ATTRIBUTE: &str = "whitted.job";
/// See [`JOB_ATTRIBUTE`].
pub const TASK_ATTRIBUTE: &str = "whitted.task";

pub fn run(job_dir: &Path, a: &RenderArgs, log: &Log) -> anyhow::Result<Exit> {
    let overridden = a.settings.layer() != SettingsLayer::default() || !a.settings.edits().is_empty();
    if overridden {
        return Err(Error::InvalidInput(
            "a job renders with the settings of its manifest; plan it again to change them".into(),
        )
        .into());
    }
    let (manifest, hash) = Manifest::load(job_dir)?;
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
        .filter(|t| !tile_is_done(job_dir, t, &hash, index))
        .collect();
    if todo.is_empty() {
        log.stat(format!("task {index} is already done"));
        return Ok(Exit::Success);
    }
    check_scene_unchanged(&manifest)?;
    let up = whitted::load::edits::up_axis(&manifest.edits)?;
    let mut scene = Scene::load_with_up(&manifest.scene, up)?;
    // The first tile's arguments are checked as a render's would be; the job they make
    // decides the structure, and the other tiles differ only in region and file.
    let first_tile = todo[0];
    let args = RenderArgs {
        input: Some(manifest.scene.clone()),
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
        job: None,
        task: None,
    };
    let recorded = SettingsLayer::complete(&manifest.settings);
    let first = RenderJob::new(
        &manifest.scene,
        &args,
        Some(&recorded),
        &manifest.edits,
        &mut scene,
        log,
    )?;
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
        output::write_exr_tagged(
            &job.output,
            &film,
            0.0,
            false,
            &[(JOB_ATTRIBUTE, &hash), (TASK_ATTRIBUTE, &task_text)],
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

/// Refuses a scene file that changed since the job was planned.
fn check_scene_unchanged(manifest: &Manifest) -> Result<(), Error> {
    let bytes = std::fs::read(&manifest.scene).map_err(|e| Error::io(&manifest.scene, e))?;
    if sha256_hex(&bytes) != manifest.scene_sha256 {
        return Err(Error::InvalidInput(format!(
            "{} has changed since the job was planned; plan it again",
            manifest.scene.display()
        )));
    }
    Ok(())
}

/// Whether a tile's output exists and belongs to this job, task and region.
pub fn tile_is_done(job_dir: &Path, tile: &Tile, hash: &str, task: usize) -> bool {
    check_tile(job_dir, tile, hash, task).is_ok()
}

/// Why a tile's output is not a finished tile of this job, if it is not.
pub fn check_tile(job_dir: &Path, tile: &Tile, hash: &str, task: usize) -> Result<render::Film, String> {
    let path = job_dir.join(&tile.output);
    if !path.exists() {
        return Err("missing".into());
    }
    let (film, tags) = output::read_exr(&path).map_err(|e| e.to_string())?;
    if tags.get(JOB_ATTRIBUTE).map(String::as_str) != Some(hash) {
        return Err(format!("{} belongs to another job", path.display()));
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
pub fn survey(job_dir: &Path, tasks: &[Task], hash: &str) -> (Vec<usize>, Vec<(usize, String)>) {
    let mut done = Vec::new();
    let mut problems = Vec::new();
    for t in tasks {
        match t
            .tiles
            .iter()
            .map(|tile| check_tile(job_dir, tile, hash, t.index))
            .find_map(Result::err)
        {
            None => done.push(t.index),
            Some(why) => problems.push((t.index, why)),
        }
    }
    (done, problems)
}
