//! Render jobs for batch schedulers (Slurm, Kubernetes, AWS Batch, render-farm managers): a
//! manifest that splits an image into tasks of tiles, the task index a scheduler hands each
//! process, and the `--array` syntax for lists of tasks. See docs/farm.md.

pub mod assets;
mod manifest;

pub use manifest::{manifest_path, sha256_hex, Manifest, Task, Tile, MANIFEST_FORMAT};

/// The environment variables a task's index is read from, in order: whitted's own, Slurm job
/// arrays, Kubernetes Indexed Jobs, AWS Batch array jobs.
pub const TASK_INDEX_VARS: [&str; 4] = [
    "WHITTED_TASK_INDEX",
    "SLURM_ARRAY_TASK_ID",
    "JOB_COMPLETION_INDEX",
    "AWS_BATCH_JOB_ARRAY_INDEX",
];

/// The task index from the first of [`TASK_INDEX_VARS`] that is set, with the variable's name.
pub fn task_index_from(env: impl Fn(&str) -> Option<String>) -> Option<(&'static str, String)> {
    TASK_INDEX_VARS.iter().find_map(|&v| env(v).map(|value| (v, value)))
}

/// Task indices in Slurm's `--array` syntax: sorted, runs joined (`3,7,12-15`).
pub fn array_syntax(indices: &[usize]) -> String {
    let mut v = indices.to_vec();
    v.sort_unstable();
    v.dedup();
    let mut parts = Vec::new();
    let mut k = 0;
    while k < v.len() {
        let start = v[k];
        while k + 1 < v.len() && v[k + 1] == v[k] + 1 {
            k += 1;
        }
        parts.push(if v[k] == start {
            start.to_string()
        } else {
            format!("{start}-{}", v[k])
        });
        k += 1;
    }
    parts.join(",")
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn array_syntax_joins_runs() {
        assert_eq!(array_syntax(&[12, 3, 13, 7, 14, 15]), "3,7,12-15");
        assert_eq!(array_syntax(&[0]), "0");
        assert_eq!(array_syntax(&[]), "");
        assert_eq!(array_syntax(&[1, 2, 2, 3]), "1-3");
    }

    #[test]
    fn the_task_index_comes_from_the_first_variable_set() {
        let env = |set: &'static [(&'static str, &'static str)]| {
            move |k: &str| set.iter().find(|(n, _)| *n == k).map(|(_, v)| v.to_string())
        };
        assert_eq!(task_index_from(env(&[])), None);
        assert_eq!(
            task_index_from(env(&[("AWS_BATCH_JOB_ARRAY_INDEX", "4"), ("SLURM_ARRAY_TASK_ID", "2")])),
            Some(("SLURM_ARRAY_TASK_ID", "2".to_string()))
        );
        assert_eq!(
            task_index_from(env(&[("JOB_COMPLETION_INDEX", "1"), ("WHITTED_TASK_INDEX", "9")])),
            Some(("WHITTED_TASK_INDEX", "9".to_string()))
        );
        assert_eq!(
            task_index_from(env(&[("AWS_BATCH_JOB_ARRAY_INDEX", "5")])),
            Some(("AWS_BATCH_JOB_ARRAY_INDEX", "5".to_string()))
        );
    }
}
