//! The render command's arguments merged with the scene's settings into one checked
//! [`RenderJob`]: every check of how values combine happens here, once.

use super::args::RenderArgs;
use super::log::Log;
use super::paths::check_output;
use std::path::{Path, PathBuf};
use whitted::accel::{Backend, BuildConfig};
use whitted::render::output::{self, Format};
use whitted::render::{PixelBounds, RenderOptions};
use whitted::scene::Scene;
use whitted::settings::{RenderSettings, SceneEdits, SettingsLayer};
use whitted::{Error, Result};

/// Everything a render needs beyond the scene, checked.
#[derive(Clone, Debug)]
pub struct RenderJob {
    pub input: PathBuf,
    pub output: PathBuf,
    /// The resolved settings (also the scene's from [`RenderJob::new`] on).
    pub settings: RenderSettings,
    pub threads: Option<usize>,
    pub build: BuildConfig,
    /// The region to render; `None` is the whole image.
    pub bounds: Option<PixelBounds>,
    /// The frame of an animated scene.
    pub frame: u32,
}

/// Refuses an output path without `#`s for the frame number when there are several frames.
pub fn check_frame_pattern(path: &Path, frames: usize, what: &str) -> Result<()> {
    if frames > 1 && !path.to_string_lossy().contains('#') {
        return Err(Error::InvalidInput(format!(
            "{what} {}: {frames} frames need #### in the name for the frame number",
            path.display()
        )));
    }
    Ok(())
}

/// `path` with its run of `#`s replaced by `frame`, zero-padded to as many digits
/// (`out.####.png`, frame 7: `out.0007.png`); unchanged without `#`.
pub fn frame_path(path: &Path, frame: u32) -> PathBuf {
    let Some(name) = path.file_name().and_then(|n| n.to_str()) else {
        return path.to_path_buf();
    };
    let Some(start) = name.find('#') else {
        return path.to_path_buf();
    };
    let width = name[start..].chars().take_while(|&c| c == '#').count();
    let numbered = format!("{}{frame:0width$}{}", &name[..start], &name[start + width..]);
    path.with_file_name(numbered)
}

/// What can be checked before the scene is loaded: the output, the backend, the flags'
/// combinations. Returns the output path and its format.
pub fn check_arguments(input: &Path, a: &RenderArgs, log: &Log) -> Result<(PathBuf, Format)> {
    std::fs::metadata(input).map_err(|e| Error::io(input, e))?;
    // Next to the input, as Mitsuba does, unless told otherwise.
    let out = a.output.clone().unwrap_or_else(|| input.with_extension("png"));
    let out = frame_path(&out, a.frame.unwrap_or(0));
    check_output(&out, &["png", "exr"], "output")?;
    let format = output::format_of(&out)?;

    if !a.settings.aovs.is_empty() && format != Format::Exr {
        return Err(Error::InvalidInput(format!(
            "--aovs needs an .exr output, not {}",
            out.display()
        )));
    }
    let backend = backend_of(a);
    if !backend.is_available() {
        return Err(Error::BackendUnavailable(backend.to_string()));
    }
    if a.settings.half && format == Format::Png {
        log.warn("--half only changes EXR output; the PNG is 8-bit either way");
    }
    match backend {
        Backend::Native if a.build.sets_embree() => {
            log.warn("--embree-quality and --embree-compact do nothing with --backend native")
        }
        Backend::Embree if a.build.sets_native() => {
            log.warn("--native-isa and --native-leaf do nothing with --backend embree")
        }
        _ => {}
    }
    a.build.config()?;
    Ok((out, format))
}

fn backend_of(a: &RenderArgs) -> Backend {
    a.settings
        .backend
        .map(Backend::from)
        .unwrap_or_else(Backend::default_available)
}

impl RenderJob {
    /// Resolves the settings, defaults < the scene's < `recorded` (a job's manifest) < the
    /// command line's, applies `edits` to the scene, and checks the result.
    pub fn new(
        input: &Path,
        a: &RenderArgs,
        recorded: Option<&SettingsLayer>,
        edits: &SceneEdits,
        scene: &mut Scene,
        log: &Log,
    ) -> Result<RenderJob> {
        let (output, format) = check_arguments(input, a, &Log::new(true, false))?;
        let cli = a.settings.layer();
        let mut layers = vec![&scene.file_settings];
        layers.extend(recorded);
        layers.push(&cli);
        let settings = RenderSettings::resolve(&layers).map_err(Error::InvalidInput)?;
        if cli.adaptive.is_some() && cli.samples.is_none() && scene.settings.samples > 1 {
            log.warn(format!(
                "--adaptive replaces the scene's {} samples per pixel",
                scene.settings.samples
            ));
        }
        scene.settings = settings.clone();
        let bare = is_bare_mesh(input).then_some(input);
        for notice in scene.apply_edits(edits, bare)? {
            log.warn(notice);
        }
        scene.finish()?;
        if let (Some(f), None) = (a.frame, &scene.animation) {
            if f != 0 {
                log.warn(format!(
                    "--frame {f}: the scene does not animate; every frame is the same"
                ));
            }
        }
        for w in scene_warnings(scene) {
            log.warn(w);
        }
        if settings.aovs.any() && format != Format::Exr {
            return Err(Error::InvalidInput(format!(
                "AOVs ({}) need an .exr output, not {}",
                settings.aovs.iter().map(|x| x.name()).collect::<Vec<_>>().join(", "),
                output.display()
            )));
        }
        if !settings.backend.is_available() {
            return Err(Error::BackendUnavailable(settings.backend.to_string()));
        }
        let build = a.build.config()?;
        let bounds = region(a, settings.width, settings.height)?;
        whitted::render::memory::check_image(settings.width, settings.height, settings.aovs)?;
        Ok(RenderJob {
            input: input.to_path_buf(),
            output,
            settings,
            threads: a.threads.map(|t| t as usize),
            build,
            bounds,
            frame: a.frame.unwrap_or(0),
        })
    }

    /// The library's render options for this job (`cancel` stops it).
    pub fn render_options(&self, cancel: whitted::render::CancelToken) -> RenderOptions {
        RenderOptions {
            threads: self.threads,
            bounds: self.bounds,
            frame: self.frame,
            cancel,
        }
    }
}

/// Whether `input` is a bare mesh (OBJ or PLY) rather than a scene file.
pub fn is_bare_mesh(input: &Path) -> bool {
    matches!(
        whitted::scene::lowercase_extension(input).as_deref(),
        Some("obj") | Some("ply")
    )
}

/// The region `--pixel-bounds` or `--crop-window` asks for, checked against the image size.
pub fn region(a: &RenderArgs, width: u32, height: u32) -> Result<Option<PixelBounds>> {
    let full = PixelBounds::full(width, height);
    let b = match (a.pixel_bounds, a.crop_window) {
        (Some([x0, x1, y0, y1]), _) => PixelBounds { x0, x1, y0, y1 },
        // As in RenderMan and pbrt: ceil(resolution · fraction) on both sides.
        (None, Some([fx0, fx1, fy0, fy1])) => {
            let at = |res: u32, f: f32| ((res as f64 * f as f64).ceil() as u32).min(res);
            PixelBounds {
                x0: at(width, fx0),
                x1: at(width, fx1),
                y0: at(height, fy0),
                y1: at(height, fy1),
            }
        }
        (None, None) => return Ok(None),
    };
    if b.is_empty() {
        return Err(Error::InvalidInput(format!(
            "the region {b} of the {width}x{height} image has no pixels"
        )));
    }
    if !full.contains_bounds(&b) {
        return Err(Error::InvalidInput(format!(
            "--pixel-bounds {b} reach outside the {width}x{height} image"
        )));
    }
    Ok(Some(b))
}

/// Things that are legal but almost surely mistakes.
pub fn scene_warnings(scene: &Scene) -> Vec<String> {
    let mut w = Vec::new();
    if scene.objects.is_empty() {
        w.push("the scene has no objects: the image is the background".to_string());
    } else if scene.lights.is_empty() {
        w.push("the scene has no lights: only the ambient term lights it".to_string());
    }
    let used: std::collections::HashSet<u32> = scene.objects.iter().map(|o| o.material).collect();
    for (k, m) in scene.materials.iter().enumerate() {
        // Material 0 is the built-in default, there whether used or not.
        if k > 0 && !m.from_library && !used.contains(&(k as u32)) {
            w.push(format!("material '{}' is not used by any object", m.name));
        }
        for (name, c) in [("kr", m.kr), ("kt", m.kt)] {
            if c.max_element() > 1.0 {
                w.push(format!(
                    "material '{}': {name} above 1 adds energy at every bounce",
                    m.name
                ));
            }
        }
    }
    w
}
