//! Checkpoints of a render: its image in bands of one tile row, each written to
//! `OUT.partial/` as soon as it is done (a linear EXR, renamed into place, tagged with the
//! render's key). `--resume` renders only the bands missing and assembles the same image, byte
//! for byte, as an uninterrupted render (films of disjoint regions merge exactly); a checkpoint
//! of another scene, other settings or changed files is refused. The folder is removed once
//! the image is written.

use super::job::RenderJob;
use super::progress::TileBar;
use std::path::{Path, PathBuf};
use whitted::accel::Accel;
use whitted::render::{self, output, Film, PixelBounds, Progress, RenderStats, TILE};
use whitted::scene::Scene;
use whitted::settings::ExrCompression;
use whitted::{Error, Result};

/// The header attribute holding a band's render key.
const KEY_ATTRIBUTE: &str = "whitted.checkpoint";

/// The checkpoint folder of an output image.
pub fn folder_of(output: &Path) -> PathBuf {
    let mut name = output.file_name().unwrap_or_default().to_os_string();
    name.push(".partial");
    output.with_file_name(name)
}

/// What makes two renders the same picture: the settings, the frame, the region, the scene's
/// lights and camera as edited, and every file it was loaded from by size and modification
/// time. A band made under another key is not this render's.
pub fn key(scene: &Scene, job: &RenderJob) -> String {
    let mut h = blake3::Hasher::new();
    h.update(serde_json::to_string(&job.settings).unwrap_or_default().as_bytes());
    h.update(
        format!(
            "{:?}|{:?}|{:?}|{:?}",
            job.frame,
            job.bounds,
            scene.camera_at(job.frame),
            scene.lights
        )
        .as_bytes(),
    );
    for s in &scene.sources {
        let stamp = std::fs::metadata(s)
            .map(|m| (m.len(), m.modified().ok()))
            .unwrap_or((0, None));
        h.update(format!("{}|{stamp:?}", s.display()).as_bytes());
    }
    h.finalize().to_hex().to_string()
}

/// The bands of a region: one tile row each, clipped to it.
fn bands(region: PixelBounds) -> Vec<PixelBounds> {
    let (first, last) = (region.y0 / TILE, region.y1.div_ceil(TILE));
    (first..last)
        .map(|row| PixelBounds {
            y0: (row * TILE).max(region.y0),
            y1: ((row + 1) * TILE).min(region.y1),
            ..region
        })
        .collect()
}

fn band_file(folder: &Path, b: PixelBounds) -> PathBuf {
    folder.join(format!("{}-{}_{}-{}.exr", b.x0, b.x1, b.y0, b.y1))
}

/// Progress over all the bands: the total set once, each band's own `start` ignored.
struct Bands<'a>(&'a TileBar);

impl Progress for Bands<'_> {
    fn tile_done(&self) {
        self.0.tile_done();
    }

    fn rays_traced(&self, rays: u64) {
        self.0.rays_traced(rays);
    }
}

/// Renders `job` band by band into its checkpoint, taking the bands a previous run left
/// (refusing them if they are another render's); without `resume` there are none
/// ([`check_before_loading`] refused a checkpoint already). Returns the whole film and the
/// statistics of what was rendered now.
pub fn render(scene: &Scene, accel: &dyn Accel, job: &RenderJob, bar: &TileBar) -> Result<(Film, RenderStats)> {
    let folder = folder_of(&job.output);
    let key = key(scene, job);
    let s = &job.settings;
    let region = job.bounds.unwrap_or(PixelBounds::full(s.width, s.height));
    std::fs::create_dir_all(&folder).map_err(|e| Error::Output {
        path: folder.clone(),
        message: e.to_string(),
    })?;
    let mut film = Film::new(s.width, s.height, region, s.aovs).with_alpha(s.alpha);
    let mut todo = Vec::new();
    for band in bands(region) {
        match read_band(&folder, band, &key)? {
            Some(done) => film.merge(&done)?,
            None => todo.push(band),
        }
    }
    bar.start(todo.iter().map(|b| render::tiles(*b).len() as u64).sum());
    let mut stats = RenderStats::default();
    let cancel = super::progress::cancel_on_ctrl_c();
    // Bands are written by a thread of their own while the next renders: a band's write ends
    // with a sync to disk, which the render need not wait for (on the end-to-end scene, 60
    // bands of 1 to 3 ms each, a third of the render phase on one thread).
    let (send, receive) = std::sync::mpsc::channel::<Film>();
    std::thread::scope(|scope| -> Result<()> {
        let writer = scope.spawn(|| -> Result<()> {
            for part in receive {
                let path = band_file(&folder, part.bounds);
                // Uncompressed: a band is read back once at most, and written while the next renders.
                let how = output::ExrEncoding {
                    compression: ExrCompression::None,
                    ..Default::default()
                };
                output::write_exr_tagged(&path, &part, &how, &[(KEY_ATTRIBUTE, &key)])?;
            }
            Ok(())
        });
        let rendered = (|| -> Result<()> {
            for band in todo {
                let opts = render::RenderOptions {
                    bounds: Some(band),
                    cancel: cancel.clone(),
                    ..job.render_options(cancel.clone())
                };
                let (part, st) = render::render_observed(scene, accel, &opts, &Bands(bar))?;
                film.merge(&part)?;
                stats.rays += st.rays;
                stats.seconds += st.seconds;
                stats.pixels += st.pixels;
                if send.send(part).is_err() {
                    break; // the writer stopped at an error, which it returns below
                }
            }
            Ok(())
        })();
        drop(send);
        let written = writer
            .join()
            .unwrap_or_else(|_| Err(Error::Render("the checkpoint writer panicked".into())));
        rendered.and(written)
    })?;
    Ok((film, stats))
}

/// A band the checkpoint holds, if it does; an error if it is another render's.
fn read_band(folder: &Path, band: PixelBounds, key: &str) -> Result<Option<Film>> {
    let path = band_file(folder, band);
    if !path.exists() {
        return Ok(None);
    }
    let (film, tags) = output::read_exr(&path)?;
    if tags.get(KEY_ATTRIBUTE).map(String::as_str) != Some(key) || film.bounds != band {
        return Err(Error::InvalidInput(format!(
            "{} is the checkpoint of another render (another scene, other settings, or files changed since): \
             remove {} to start again",
            path.display(),
            folder.display()
        )));
    }
    Ok(Some(film))
}

/// Refuses to start a render over an interrupted one's checkpoint without `--resume`, before
/// anything is loaded.
pub fn check_before_loading(output: &Path, resume: bool) -> Result<()> {
    let folder = folder_of(output);
    if folder.exists() && !resume {
        return Err(Error::InvalidInput(format!(
            "{} holds the checkpoint of an interrupted (or running) render of this image: add --resume to \
             finish it, or remove the folder",
            folder.display()
        )));
    }
    Ok(())
}

/// Removes a finished render's checkpoint.
pub fn remove(output: &Path) {
    let _ = std::fs::remove_dir_all(folder_of(output));
}
