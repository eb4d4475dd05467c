//! The render command's arguments merged with the scene's settings into one checked
//! [`RenderJob`]: every check of how values combine happens here, once.

use super::args::RenderArgs;
use super::log::Log;
use super::paths::check_output;
use glam::Vec3;
use std::path::{Path, PathBuf};
use whitted::accel::{Backend, BuildConfig};
use whitted::render::output::{self, Format};
use whitted::render::{AovSet, PixelBounds, RenderOptions};
use whitted::scene::Scene;
use whitted::{Error, Result};

/// From this many triangles Embree builds its compact BVH (about half the memory).
pub const COMPACT_FROM_TRIANGLES: usize = 4_000_000;

/// Everything a render needs beyond the scene, checked.
#[derive(Clone, Debug)]
pub struct RenderJob {
    pub input: PathBuf,
    pub output: PathBuf,
    pub width: u32,
    pub height: u32,
    pub samples: u32,
    pub max_depth: u32,
    pub threads: Option<usize>,
    pub backend: Backend,
    pub build: BuildConfig,
    pub exposure: f32,
    pub half: bool,
    pub aovs: AovSet,
    pub adaptive: Option<f32>,
    pub seed: u32,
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
    if !a.settings.aov.is_empty() && format != Format::Exr {
        return Err(Error::InvalidInput(format!(
            "--aov needs an .exr output, not {}",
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
    if backend == Backend::Native && (a.embree_compact || a.embree_quality != super::args::QualityArg::Medium) {
        log.warn("--embree-quality and --embree-compact do nothing with --backend native");
    }
    Ok((out, format))
}

fn backend_of(a: &RenderArgs) -> Backend {
    a.settings
        .backend
        .map(Backend::from)
        .unwrap_or_else(Backend::default_available)
}

impl RenderJob {
    /// Merges the arguments into the scene's settings and checks the result (the scene's
    /// `finish` checks sizes, samples and depth against their limits).
    pub fn new(input: &Path, a: &RenderArgs, scene: &mut Scene, log: &Log) -> Result<RenderJob> {
        let (output, _) = check_arguments(input, a, &Log::new(true, false))?;
        let s = &mut scene.settings;
        let (w0, h0) = (s.width.max(1) as f64, s.height.max(1) as f64);
        // One side given keeps the scene's aspect ratio.
        let keep = |side: u32, ratio: f64| ((side as f64 * ratio).round() as u32).clamp(1, 65535);
        (s.width, s.height) = match (a.settings.width, a.settings.height) {
            (Some(w), Some(h)) => (w, h),
            (Some(w), None) => (w, keep(w, h0 / w0)),
            (None, Some(h)) => (keep(h, w0 / h0), h),
            (None, None) => (s.width, s.height),
        };
        s.samples = a.settings.samples.unwrap_or(s.samples);
        s.max_depth = a.settings.max_depth.unwrap_or(s.max_depth);
        if a.settings.adaptive.is_some() && s.samples > 1 && a.settings.samples.is_none() {
            log.warn(format!(
                "--adaptive replaces the scene's {} samples per pixel",
                s.samples
            ));
        }
        let g = &a.settings;
        if g.camera_position.is_some() || g.look_at.is_some() || g.fov.is_some() {
            let mut c = scene.camera();
            c.position = g.camera_position.map(Vec3::from).unwrap_or(c.position);
            c.look_at = g.look_at.map(Vec3::from).unwrap_or(c.look_at);
            c.fov = g.fov.unwrap_or(c.fov);
            c.validate()
                .map_err(|e| Error::InvalidInput(format!("--camera-position/--look-at/--fov: {e}")))?;
            scene.camera = Some(c);
            if scene.animation.take().is_some() {
                log.warn("the camera given on the command line replaces the scene's animation");
            }
        }
        light_from_flags(input, g, scene, log)?;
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
        let s = &scene.settings;
        let backend = backend_of(a);
        let build = BuildConfig {
            threads: None,
            quality: a.embree_quality.into(),
            compact: a.embree_compact || scene.unique_triangle_count() >= COMPACT_FROM_TRIANGLES,
        };
        let aovs = AovSet::of(&a.settings.aov.iter().map(|&x| x.into()).collect::<Vec<_>>());
        let bounds = region(a, s.width, s.height)?;
        whitted::render::memory::check_image(s.width, s.height, aovs)?;
        Ok(RenderJob {
            input: input.to_path_buf(),
            output,
            width: s.width,
            height: s.height,
            samples: s.samples,
            max_depth: s.max_depth,
            threads: a.threads.map(|t| t as usize),
            backend,
            build,
            exposure: a.settings.exposure,
            half: a.settings.half,
            aovs,
            adaptive: a.settings.adaptive,
            seed: a.settings.seed,
            bounds,
            frame: a.frame.unwrap_or(0),
        })
    }

    /// The library's render options for this job (`cancel` stops it).
    pub fn render_options(&self, cancel: whitted::render::CancelToken) -> RenderOptions {
        RenderOptions {
            threads: self.threads,
            seed: self.seed,
            aovs: self.aovs,
            adaptive: self.adaptive,
            bounds: self.bounds,
            frame: self.frame,
            cancel,
        }
    }
}

/// The `--up` axis (+Y when not given).
pub fn up_of(g: &super::args::ImageSettings) -> Result<whitted::scene::UpAxis> {
    whitted::scene::UpAxis::parse(g.up.as_deref().unwrap_or("y")).map_err(Error::InvalidInput)
}

/// Whether `input` is a bare mesh (OBJ or PLY) rather than a scene file.
pub fn is_bare_mesh(input: &Path) -> bool {
    matches!(
        whitted::scene::lowercase_extension(input).as_deref(),
        Some("obj") | Some("ply")
    )
}

/// The scene's lights and ambient term after `--light`, `--ambient` and `--headlight`: a bare
/// mesh's default lights give way to `--light`s, and a bare mesh seen from inside its bounds
/// (an interior, which the default lights outside it cannot reach) gets a headlight.
fn light_from_flags(input: &Path, g: &super::args::ImageSettings, scene: &mut Scene, log: &Log) -> Result<()> {
    use whitted::{load::light_spec::parse_light, scene::Light};
    if let Some(a) = g.ambient {
        scene.settings.ambient = Vec3::splat(a);
    }
    let lights = g
        .lights
        .iter()
        .map(|l| parse_light(l))
        .collect::<std::result::Result<Vec<_>, _>>()
        .map_err(Error::InvalidInput)?;
    let bare = is_bare_mesh(input);
    if bare && !lights.is_empty() {
        scene.lights.clear();
    }
    scene.lights.extend(lights);
    let eye = scene.camera().position;
    let interior = bare && g.lights.is_empty() && !g.headlight && scene.geometry_bounds().contains(eye);
    if interior {
        log.warn(format!(
            "the camera is inside {}'s bounds (an interior): a headlight lights it; --light adds lights of your own",
            input.display()
        ));
    }
    if g.headlight || interior {
        scene.lights.push(Light::Point {
            position: eye,
            intensity: Vec3::ONE,
            inverse_square: false,
        });
    }
    Ok(())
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
