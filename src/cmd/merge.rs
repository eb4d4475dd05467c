//! `whitted merge JOB`: the job's tiles assembled into the image, exposed and encoded once,
//! after every tile is checked against the manifest. Nothing is written unless all are there.

use super::args::MergeArgs;
use super::job::{check_frame_pattern, frame_path};
use super::log::{count, Log};
use super::paths::check_output;
use super::task::check_tile;
use super::Exit;
use whitted::job::assets::{combined, resolve, Roots};
use whitted::job::{array_syntax, Manifest};
use whitted::render::{output, Film};
use whitted::Error;

pub fn run(a: MergeArgs, log: &Log) -> anyhow::Result<Exit> {
    let (manifest, hash) = Manifest::load(&a.job)?;
    let job_dir = &std::fs::canonicalize(&a.job).map_err(|e| Error::io(&a.job, e))?;
    let fingerprint = combined(&manifest.assets);
    let recorded_output = resolve(&manifest.output, job_dir, &Roots(a.roots.clone()));
    let out = a.output.clone().unwrap_or(recorded_output);
    check_output(&out, &["png", "exr"], "output")?;
    let frames = manifest.frames();
    check_frame_pattern(&out, frames.len(), "output")?;
    let s = &manifest.settings;
    let mut films: Vec<(u32, Film)> = frames
        .iter()
        .map(|&f| (f, Film::full(s.width, s.height, s.aovs).with_alpha(s.alpha)))
        .collect();
    let mut missing = Vec::new();
    for task in &manifest.tasks {
        let Some((_, film)) = films.iter_mut().find(|(f, _)| *f == task.frame) else {
            continue;
        };
        for tile in &task.tiles {
            match check_tile(job_dir, tile, (&hash, &fingerprint), task.index) {
                Ok(part) => film.merge(&part)?,
                Err(why) => {
                    if why != "missing" {
                        log.warn(format!("task {}: {why}", task.index));
                    }
                    missing.push(task.index);
                }
            }
        }
    }
    if !missing.is_empty() {
        missing.dedup();
        return Err(Error::InvalidInput(format!(
            "{} of {} not done, nothing written; rerun: --array={}",
            count(missing.len() as u64, "task", "tasks"),
            manifest.tasks.len(),
            array_syntax(&missing)
        ))
        .into());
    }
    for (frame, film) in &films {
        let path = frame_path(&out, *frame);
        output::write(&path, film, s)?;
        log.stat(format!("wrote {}", path.display()));
    }
    log.stat(format!(
        "merged {} into {}",
        count(manifest.tasks.len() as u64, "task", "tasks"),
        count(films.len() as u64, "image", "images")
    ));
    Ok(Exit::Success)
}
