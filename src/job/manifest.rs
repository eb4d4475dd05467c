//! `JOB/manifest.json`: everything a task needs to render its tiles, and what `merge` checks
//! the tiles against. The job's hash is the SHA-256 of the manifest file: tiles carry it, so a
//! tile from another plan (or an edited manifest) is never merged.

use crate::error::{Error, Result};
use crate::render::PixelBounds;
use crate::settings::{RenderSettings, SceneEdits, SettingsLayer};
use serde::{Deserialize, Serialize};
use sha2::{Digest, Sha256};
use std::path::{Path, PathBuf};

/// The manifest format this build reads and writes.
pub const MANIFEST_FORMAT: u32 = 2;

/// A planned render: the scene, how to render it, and its tasks.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Manifest {
    /// [`MANIFEST_FORMAT`] of the writer.
    pub format: u32,
    /// The version of whitted that planned the job.
    pub whitted_version: String,
    /// The scene file: relative to the job folder where the two share a folder, else absolute
    /// (`--root OLD=NEW` maps it at task time).
    pub scene: PathBuf,
    /// Every file the scene reads, with its size and BLAKE3 hash when planned: each task checks
    /// them before it renders, so a file changed between tasks never mixes into one image.
    pub assets: Vec<super::assets::Asset>,
    /// How it renders: every key, resolved at planning time over the scene's own. Tiles are
    /// linear; `merge` applies `exposure` and `half`.
    pub settings: RenderSettings,
    /// The camera, lights and up axis given at planning time.
    #[serde(default)]
    pub edits: SceneEdits,
    /// The merged image `merge` writes by default, recorded as `scene` is.
    pub output: PathBuf,
    /// The tasks, indexed from 0 in order.
    pub tasks: Vec<Task>,
}

/// What one process of the job renders.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Task {
    /// Its index (the scheduler's array index).
    pub index: usize,
    /// The frame its tiles belong to.
    #[serde(default)]
    pub frame: u32,
    /// Its tiles, rendered one after the other over one acceleration structure.
    pub tiles: Vec<Tile>,
}

/// A region of the image and the file it is rendered to.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Tile {
    /// The pixels.
    pub bounds: PixelBounds,
    /// The EXR it is written to, relative to the job folder.
    pub output: String,
}

/// The path of a job folder's manifest.
pub fn manifest_path(job: &Path) -> PathBuf {
    job.join("manifest.json")
}

/// SHA-256 of some bytes, as lower-case hex.
pub fn sha256_hex(bytes: &[u8]) -> String {
    Sha256::digest(bytes).iter().map(|b| format!("{b:02x}")).collect()
}

impl Manifest {
    /// Splits a `width × height` image into `cols × rows` tiles (as even as whole pixels allow),
    /// `per_task` tiles to a task, in row order.
    pub fn tiles(width: u32, height: u32, cols: u32, rows: u32) -> Vec<PixelBounds> {
        let edge = |k: u32, n: u32, size: u32| (k as u64 * size as u64 / n as u64) as u32;
        let mut out = Vec::new();
        for r in 0..rows {
            for c in 0..cols {
                out.push(PixelBounds {
                    x0: edge(c, cols, width),
                    x1: edge(c + 1, cols, width),
                    y0: edge(r, rows, height),
                    y1: edge(r + 1, rows, height),
                });
            }
        }
        out.retain(|b| !b.is_empty());
        out
    }

    /// The tasks of every frame: each frame's tiles in groups of `per_task`, each tile's file
    /// named after its frame and bounds.
    pub fn tasks(tiles: &[PixelBounds], per_task: usize, frames: &[u32]) -> Vec<Task> {
        let mut tasks = Vec::new();
        for &frame in frames {
            for chunk in tiles.chunks(per_task.max(1)) {
                let tiles = chunk
                    .iter()
                    .map(|&b| Tile {
                        bounds: b,
                        output: format!("tiles/{frame}_{}-{}_{}-{}.exr", b.x0, b.x1, b.y0, b.y1),
                    })
                    .collect();
                tasks.push(Task {
                    index: tasks.len(),
                    frame,
                    tiles,
                });
            }
        }
        tasks
    }

    /// The frames the job renders, in order.
    pub fn frames(&self) -> Vec<u32> {
        let mut f: Vec<u32> = self.tasks.iter().map(|t| t.frame).collect();
        f.sort_unstable();
        f.dedup();
        f
    }

    /// Writes `JOB/manifest.json` (and `JOB/tiles/`), refusing to overwrite another job's.
    pub fn write(&self, job: &Path) -> Result<String> {
        let path = manifest_path(job);
        if path.exists() {
            return Err(Error::InvalidInput(format!(
                "{} already holds a job; plan into a new folder",
                job.display()
            )));
        }
        std::fs::create_dir_all(job.join("tiles")).map_err(|e| Error::Output {
            path: job.into(),
            message: e.to_string(),
        })?;
        let text = serde_json::to_string_pretty(self).map_err(|e| Error::Render(e.to_string()))? + "\n";
        crate::util::atomic_file::atomic_write(&path, |tmp| std::fs::write(tmp, &text).map_err(|e| e.to_string()))?;
        Ok(sha256_hex(text.as_bytes()))
    }

    /// Reads and checks `JOB/manifest.json`: the manifest and its hash.
    pub fn load(job: &Path) -> Result<(Manifest, String)> {
        let path = manifest_path(job);
        let bytes = std::fs::read(&path).map_err(|e| Error::io(&path, e))?;
        let bad = |message: String| Error::SceneFile {
            path: path.clone(),
            message,
        };
        // The format first, so that another version's manifest is named as such.
        #[derive(Deserialize)]
        struct Format {
            format: u32,
        }
        let f: Format = serde_json::from_slice(&bytes).map_err(|e| bad(format!("not a job manifest: {e}")))?;
        if f.format != MANIFEST_FORMAT {
            return Err(bad(format!(
                "manifest format {} (this whitted reads {MANIFEST_FORMAT}); plan the job again",
                f.format
            )));
        }
        let m: Manifest = serde_json::from_slice(&bytes).map_err(|e| bad(format!("not a job manifest: {e}")))?;
        m.check().map_err(bad)?;
        Ok((m, sha256_hex(&bytes)))
    }

    /// Checks that the tasks are numbered in order and their tiles cover the image exactly once.
    fn check(&self) -> std::result::Result<(), String> {
        SettingsLayer::complete(&self.settings).check()?;
        if self.tasks.is_empty() {
            return Err("no tasks".into());
        }
        for (k, t) in self.tasks.iter().enumerate() {
            if t.index != k {
                return Err(format!("task {k} is numbered {}", t.index));
            }
        }
        for frame in self.frames() {
            self.check_frame(frame)?;
        }
        Ok(())
    }

    /// Checks that one frame's tiles cover the image exactly once.
    fn check_frame(&self, frame: u32) -> std::result::Result<(), String> {
        let full = PixelBounds::full(self.settings.width, self.settings.height);
        let mut area = 0u64;
        let mut tiles: Vec<&Tile> = Vec::new();
        for (k, t) in self.tasks.iter().enumerate().filter(|(_, t)| t.frame == frame) {
            if t.index != k {
                return Err(format!("task {k} is numbered {}", t.index));
            }
            if t.tiles.is_empty() {
                return Err(format!("task {k} has no tiles"));
            }
            for tile in &t.tiles {
                let b = tile.bounds;
                if b.is_empty() || !full.contains_bounds(&b) {
                    return Err(format!("task {k}: tile {b} is empty or outside the image"));
                }
                if tile.output.is_empty() || Path::new(&tile.output).is_absolute() || tile.output.contains("..") {
                    return Err(format!(
                        "task {k}: tile output '{}' must be a path inside the job",
                        tile.output
                    ));
                }
                area += b.pixel_count() as u64;
                tiles.push(tile);
            }
        }
        if area != full.pixel_count() as u64 {
            return Err(format!(
                "the tiles of frame {frame} cover {area} pixels of the image's {}",
                full.pixel_count()
            ));
        }
        // Equal area and no overlap: every pixel exactly once.
        tiles.sort_by_key(|t| (t.bounds.y0, t.bounds.x0));
        for (i, a) in tiles.iter().enumerate() {
            for b in &tiles[i + 1..] {
                if b.bounds.y0 >= a.bounds.y1 {
                    break;
                }
                if !a.bounds.intersect(&b.bounds).is_empty() {
                    return Err(format!("tiles {} and {} overlap", a.bounds, b.bounds));
                }
            }
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn tiles_cover_the_image_exactly() {
        let tiles = Manifest::tiles(101, 37, 4, 3);
        assert_eq!(tiles.len(), 12);
        let area: usize = tiles.iter().map(|t| t.pixel_count()).sum();
        assert_eq!(area, 101 * 37);
        let tasks = Manifest::tasks(&tiles, 5, &[0]);
        assert_eq!(tasks.len(), 3);
        assert_eq!(tasks[2].tiles.len(), 2);
        let animated = Manifest::tasks(&tiles, 12, &[3, 4, 5]);
        assert_eq!(
            animated.iter().map(|t| (t.index, t.frame)).collect::<Vec<_>>(),
            [(0, 3), (1, 4), (2, 5)]
        );
    }
}
