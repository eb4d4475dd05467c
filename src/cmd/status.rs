//! `whitted status JOB`: which tasks are done and which are missing, in `--array` syntax.
//! Exits 0 when every task is done, 2 otherwise (so scripts can ask).

use super::args::StatusArgs;
use super::log::Log;
use super::task::survey;
use super::Exit;
use whitted::job::assets::{combined, verify, Roots};
use whitted::job::{array_syntax, Manifest};

pub fn run(a: StatusArgs, _log: &Log) -> anyhow::Result<Exit> {
    let (manifest, hash) = Manifest::load(&a.job)?;
    let fingerprint = combined(&manifest.assets);
    let (done, problems) = survey(&a.job, &manifest.tasks, (&hash, &fingerprint));
    // What a task would refuse: a file of the scene changed since the plan.
    let job_dir = std::fs::canonicalize(&a.job).unwrap_or_else(|_| a.job.clone());
    let assets = verify(&manifest.assets, &job_dir, &Roots(a.roots.clone()));
    let missing: Vec<usize> = problems.iter().map(|(k, _)| *k).collect();
    outln!(
        "{}: {} of {} tasks done",
        a.job.display(),
        done.len(),
        manifest.tasks.len()
    );
    outln!(
        "  done     {}",
        if done.is_empty() {
            "-".into()
        } else {
            array_syntax(&done)
        }
    );
    outln!(
        "  missing  {}",
        if missing.is_empty() {
            "-".into()
        } else {
            array_syntax(&missing)
        }
    );
    for (k, why) in problems.iter().filter(|(_, why)| why != "missing") {
        outln!("  task {k}: {why}");
    }
    match &assets {
        Ok(()) => outln!("  assets   {} unchanged since the plan", manifest.assets.len()),
        Err(e) => outln!("  assets   {e}"),
    }
    Ok(if missing.is_empty() && assets.is_ok() {
        Exit::Success
    } else {
        Exit::BadInput
    })
}
