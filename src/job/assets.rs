//! A job's fingerprints of the files its scene reads, and the paths it keeps relative to the
//! job folder so that a job moved with its scene still renders. BLAKE3 (the `blake3` crate) hashes
//! a file on every core from a memory map, so checking a task's assets costs a fraction of
//! loading them (docs/farm.md, "Fingerprints").

use crate::error::{Error, Result};
use serde::{Deserialize, Serialize};
use std::path::{Component, Path, PathBuf};

/// A file the scene reads, as the job recorded it when planned.
#[derive(Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Asset {
    /// Relative to the job folder where the two share a folder below the root, else absolute.
    pub path: PathBuf,
    /// Its size in bytes.
    pub bytes: u64,
    /// BLAKE3 of its contents, in hex.
    pub blake3: String,
}

/// Path mappings given at task time (`--root OLD=NEW`), as farm managers map paths between
/// machines that mount the same storage in different places. The first match applies.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Roots(pub Vec<(PathBuf, PathBuf)>);

impl Roots {
    /// `path` with its first matching root rewritten.
    pub fn map(&self, path: &Path) -> PathBuf {
        for (old, new) in &self.0 {
            if let Ok(rest) = path.strip_prefix(old) {
                return new.join(rest);
            }
        }
        path.to_path_buf()
    }

    /// Parses `OLD=NEW`.
    pub fn parse_one(text: &str) -> std::result::Result<(PathBuf, PathBuf), String> {
        match text.split_once('=') {
            Some((old, new)) if !old.is_empty() && !new.is_empty() => Ok((old.into(), new.into())),
            _ => Err(format!("'{text}' is not OLD=NEW (two paths, e.g. /mnt/projects=/data)")),
        }
    }
}

/// `path` (absolute) as the job at `job` (absolute) records it: relative when the two share a
/// folder below the file system's root, else as it is.
pub fn recorded(path: &Path, job: &Path) -> PathBuf {
    let (p, j): (Vec<Component>, Vec<Component>) = (path.components().collect(), job.components().collect());
    let common = p.iter().zip(&j).take_while(|(a, b)| a == b).count();
    // The root (and on Windows a prefix) alone is no common folder.
    let roots = p
        .iter()
        .take_while(|c| matches!(c, Component::RootDir | Component::Prefix(_)))
        .count();
    if common <= roots {
        return path.to_path_buf();
    }
    let mut out = PathBuf::new();
    for _ in common..j.len() {
        out.push("..");
    }
    for c in &p[common..] {
        out.push(c);
    }
    out
}

/// Where a recorded path is now: relative ones under the job folder, absolute ones through
/// `roots`.
pub fn resolve(recorded: &Path, job: &Path, roots: &Roots) -> PathBuf {
    if recorded.is_relative() {
        // The job folder is canonical and the path was made relative between canonical
        // paths, so folding `..` lexically is exact.
        normal(&job.join(recorded))
    } else {
        roots.map(recorded)
    }
}

/// The size and BLAKE3 hash of a file's contents.
pub fn hash_file(path: &Path) -> Result<(u64, String)> {
    let mut hasher = blake3::Hasher::new();
    hasher.update_mmap_rayon(path).map_err(|e| Error::io(path, e))?;
    let bytes = std::fs::metadata(path).map_err(|e| Error::io(path, e))?.len();
    Ok((bytes, hasher.finalize().to_hex().to_string()))
}

/// The fingerprints of `sources` (absolute paths) for a job planned at `job`.
pub fn fingerprints(sources: &[PathBuf], job: &Path) -> Result<Vec<Asset>> {
    sources
        .iter()
        .map(|s| {
            let (bytes, blake3) = hash_file(s)?;
            Ok(Asset {
                path: recorded(s, job),
                bytes,
                blake3,
            })
        })
        .collect()
}

/// Checks every asset against its file now: the first that changed, or cannot be read, is an
/// error naming it.
pub fn verify(assets: &[Asset], job: &Path, roots: &Roots) -> Result<()> {
    for a in assets {
        let path = resolve(&a.path, job, roots);
        let (bytes, blake3) = hash_file(&path)?;
        if bytes != a.bytes || blake3 != a.blake3 {
            return Err(Error::InvalidInput(format!(
                "{} has changed since the job was planned ({} bytes then, {bytes} now; content differs); \
                 plan the job again, or restore the file",
                path.display(),
                a.bytes
            )));
        }
    }
    Ok(())
}

/// Checks that a scene loaded at task time read only the files the job fingerprinted.
pub fn check_sources(sources: &[PathBuf], assets: &[Asset], job: &Path, roots: &Roots) -> Result<()> {
    let known: Vec<PathBuf> = assets.iter().map(|a| normal(&resolve(&a.path, job, roots))).collect();
    for s in sources {
        if !known.contains(&normal(s)) {
            return Err(Error::InvalidInput(format!(
                "the scene now reads {}, which the job did not fingerprint when planned; plan the job again",
                s.display()
            )));
        }
    }
    Ok(())
}

/// A path with `.` and `..` folded (without touching the file system), for comparisons.
fn normal(p: &Path) -> PathBuf {
    let mut out = PathBuf::new();
    for c in p.components() {
        match c {
            Component::CurDir => {}
            Component::ParentDir => {
                out.pop();
            }
            other => out.push(other),
        }
    }
    out
}

/// One hash over all the fingerprints: what a job's tiles carry.
pub fn combined(assets: &[Asset]) -> String {
    let mut h = blake3::Hasher::new();
    for a in assets {
        h.update(a.blake3.as_bytes());
        h.update(&a.bytes.to_le_bytes());
    }
    h.finalize().to_hex().to_string()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn paths_under_a_common_folder_are_relative_to_the_job() {
        let rec = recorded(Path::new("/projects/shot/scene.toml"), Path::new("/projects/jobs/j1"));
        assert_eq!(rec, Path::new("../../shot/scene.toml"));
        assert_eq!(
            resolve(&rec, Path::new("/mnt/p/jobs/j1"), &Roots::default()),
            Path::new("/mnt/p/shot/scene.toml")
        );
        // Only the root in common: absolute, and mapped by --root.
        let rec = recorded(Path::new("/data/scene.toml"), Path::new("/scratch/j1"));
        assert_eq!(rec, Path::new("/data/scene.toml"));
        let roots = Roots(vec![(PathBuf::from("/data"), PathBuf::from("/mnt/data"))]);
        assert_eq!(
            resolve(&rec, Path::new("/x"), &roots),
            Path::new("/mnt/data/scene.toml")
        );
        assert_eq!(
            recorded(Path::new("/p/j/tiles/a.exr"), Path::new("/p/j")),
            Path::new("tiles/a.exr")
        );
        assert!(Roots::parse_one("nothing").is_err());
    }
}
