//! The command line (clap derive). Values are only parsed here; `job.rs` checks how they combine.

use super::choices::*;
use super::values::*;
use clap::{Args, Parser, Subcommand, ValueEnum};
use std::path::PathBuf;
use whitted::accel::native::Isa;
use whitted::accel::{Backend, BuildConfig, Compaction};
use whitted::job::assets::Roots;
use whitted::settings::{check, AovSet, ExrCompression, PngCompression, Rgb, SceneEdits, SettingsLayer, TextureFilter};

#[derive(Parser, Debug)]
#[command(
    name = "whitted",
    version,
    about = "A Whitted/Hall ray tracer with Embree 4 and native BVH backends: renders .toml scenes, \
             glTF 2.0 files and .obj and .ply meshes to PNG or EXR"
)]
pub struct Cli {
    #[command(subcommand)]
    pub command: Command,
    /// Print only errors (no statistics, no warnings).
    #[arg(long, short, global = true, conflicts_with = "verbose")]
    pub quiet: bool,
    /// Also print what each phase did (inputs, settings, structure sizes).
    #[arg(long, short, global = true)]
    pub verbose: bool,
}

#[derive(Subcommand, Debug)]
pub enum Command {
    /// Render a .toml scene, a glTF file or a bare .obj or .ply mesh to PNG or EXR.
    #[command(after_help = "Examples:\n  whitted render scenes/showcase.toml -o showcase.png\n  \
        whitted render model.obj --up z --light dir:-1,-1,-1 --samples 4 -o model.png\n  \
        whitted render scene.toml -o out.exr --aovs depth,normal --resume")]
    Render(RenderArgs),
    /// Write a deterministic generated mesh as OBJ, PLY or .glb.
    #[command(
        after_help = "Examples:\n  whitted generate torus --triangles 1000000 -o torus.obj\n  \
        whitted generate scatter --count 2500 --extent 40 -o forest.csv"
    )]
    Generate(GenerateArgs),
    /// Benchmark Embree against the native BVH on the same rays.
    #[command(
        after_help = "Examples:\n  whitted bench sphere-100k city-300k --reps 5 --json bench.json\n  \
        whitted bench scenes/showcase.toml --threads 2 --plot bench.svg"
    )]
    Bench(BenchArgs),
    /// Trace the same rays through both backends and report where they disagree.
    #[command(after_help = "Example:\n  whitted validate scenes/showcase.toml --rays 200000 --json report.json")]
    Validate(ValidateArgs),
    /// Counts, bounds, materials and the memory a render would need.
    #[command(after_help = "Examples:\n  whitted info scan.ply\n  whitted info model.obj --compare-parsers")]
    Info(InfoArgs),
    /// Split a render into tasks of tiles for a batch scheduler: writes JOB/manifest.json.
    #[command(
        after_help = "Examples:\n  whitted plan shot.toml -o jobs/shot --tiles 8x8 --samples 16\n  \
        sbatch --array=0-63 --wrap 'whitted render --job jobs/shot'   (then: whitted merge jobs/shot)"
    )]
    Plan(PlanArgs),
    /// Assemble a planned job's tiles into the image, once every task is done.
    #[command(
        after_help = "Examples:\n  whitted merge jobs/shot\n  whitted merge jobs/shot -o poster.exr --root /mnt/projects=/data"
    )]
    Merge(MergeArgs),
    /// Which of a planned job's tasks are done and which are missing.
    #[command(after_help = "Example:\n  whitted status jobs/shot   (exit 0 once every task is done)")]
    Status(StatusArgs),
}

#[derive(Args, Debug)]
pub struct PlanArgs {
    /// A .toml scene, a .gltf or .glb file, or an .obj or .ply mesh.
    pub input: PathBuf,
    /// The job folder to create (it must not hold a job already).
    #[arg(short, long, value_name = "JOB")]
    pub output: PathBuf,
    /// Tiles across and down, CxR [default: 4x4].
    #[arg(long, value_name = "CxR", value_parser = parse_grid, conflicts_with = "tile_size")]
    pub tiles: Option<(u32, u32)>,
    /// Square tiles of this many pixels a side instead of --tiles.
    #[arg(long, value_name = "PIXELS", allow_negative_numbers = true, value_parser = clap::value_parser!(u32).range(1..=65535))]
    pub tile_size: Option<u32>,
    /// Tiles each task renders (Slurm's default array limit is 1001 tasks).
    #[arg(long, default_value_t = 1, allow_negative_numbers = true, value_parser = clap::builder::RangedI64ValueParser::<usize>::new().range(1..=1_000_000))]
    pub tiles_per_task: usize,
    /// The frames to render, A-B or F [default: an animated scene's frames, else 0].
    #[arg(long, value_name = "A-B", value_parser = parse_frames)]
    pub frames: Option<(u32, u32)>,
    /// The image `merge` writes, PNG or EXR, with #### for the frame number when there are
    /// several [default: JOB/<input name>.png, or JOB/<input name>.####.png].
    #[arg(long, value_name = "FILE")]
    pub image: Option<PathBuf>,
    /// How the image is rendered.
    #[command(flatten)]
    pub settings: ImageSettings,
}

#[derive(Args, Debug)]
pub struct MergeArgs {
    /// The job folder.
    pub job: PathBuf,
    /// The image to write, PNG or EXR [default: the one the plan named].
    #[arg(short, long, value_name = "FILE")]
    pub output: Option<PathBuf>,
    /// Map a path the plan recorded as absolute (repeatable): OLD=NEW.
    #[arg(long = "root", value_name = "OLD=NEW", value_parser = Roots::parse_one)]
    pub roots: Vec<(PathBuf, PathBuf)>,
}

#[derive(Args, Debug)]
pub struct StatusArgs {
    /// The job folder.
    pub job: PathBuf,
    /// Map a path the plan recorded as absolute (repeatable): OLD=NEW.
    #[arg(long = "root", value_name = "OLD=NEW", value_parser = Roots::parse_one)]
    pub roots: Vec<(PathBuf, PathBuf)>,
}

#[derive(Args, Debug)]
pub struct InfoArgs {
    /// A .toml scene, a .gltf or .glb file, or an .obj or .ply mesh.
    pub input: PathBuf,
    /// For an .obj: also time the fast parser against tobj on it (MB/s each).
    #[arg(long)]
    pub compare_parsers: bool,
    /// How the acceleration structures would be built.
    #[command(flatten)]
    pub build: BuildArgs,
}

#[derive(Args, Debug)]
pub struct ValidateArgs {
    /// A .toml scene, a .gltf or .glb file, or an .obj or .ply mesh.
    pub input: PathBuf,
    /// Primary rays to trace (the image is scaled down to about this many pixels).
    #[arg(long, default_value_t = 100_000, allow_negative_numbers = true, value_parser = clap::builder::RangedI64ValueParser::<u64>::new().range(1..=100_000_000))]
    pub rays: u64,
    /// Also write the report as JSON to this file (.json).
    #[arg(long)]
    pub json: Option<PathBuf>,
}

#[derive(Args, Debug)]
pub struct BenchArgs {
    /// Scenes (.toml), meshes (.obj, .ply) or generated inputs by name (sphere-10k, sphere-100k,
    /// sphere-1m, city-300k); default: the repository's scenes and all the generated inputs.
    pub inputs: Vec<PathBuf>,
    /// Threads for building and tracing (a fair per-core figure with 1).
    #[arg(long, default_value_t = 1, allow_negative_numbers = true, value_parser = clap::builder::RangedI64ValueParser::<u64>::new().range(1..=1024))]
    pub threads: u64,
    /// Repetitions of each measurement (the median is reported).
    #[arg(long, default_value_t = 5, allow_negative_numbers = true, value_parser = clap::builder::RangedI64ValueParser::<u64>::new().range(1..=1000))]
    pub reps: u64,
    /// Image size of the primary rays, WxH in pixels (default: each scene's own).
    #[arg(long, allow_negative_numbers = true, value_parser = parse_resolution)]
    pub resolution: Option<(u32, u32)>,
    /// Also write the figures as JSON to this file (.json).
    #[arg(long)]
    pub json: Option<PathBuf>,
    /// Also draw the comparison as an SVG bar chart in this file (.svg).
    #[arg(long)]
    pub plot: Option<PathBuf>,
}

#[derive(Args, Debug)]
pub struct RenderArgs {
    /// A .toml scene, a .gltf or .glb file, or an .obj or .ply mesh.(not with --job).
    #[arg(required_unless_present = "job", conflicts_with = "job")]
    pub input: Option<PathBuf>,
    /// Output image, PNG (8-bit sRGB) or EXR (linear float) by its extension [default: the
    /// input's name with .png, next to the input].
    #[arg(short, long, value_name = "FILE")]
    pub output: Option<PathBuf>,
    /// Render threads [default: all cores].
    #[arg(long, allow_negative_numbers = true, value_parser = clap::builder::RangedI64ValueParser::<u64>::new().range(1..=4096))]
    pub threads: Option<u64>,
    /// Render only this region, in pixels: x0,x1,y0,y1 with the upper bounds exclusive and row 0
    /// at the top [default: the whole image]. An EXR keeps the full image's display window.
    #[arg(long, value_name = "X0,X1,Y0,Y1", allow_hyphen_values = true, value_parser = parse_bounds, conflicts_with = "crop_window")]
    pub pixel_bounds: Option<[u32; 4]>,
    /// Render only this region, as fractions of the image: fx0,fx1,fy0,fy1; the pixel bounds are
    /// ceil(size x fraction), so abutting windows tile the image exactly.
    #[arg(long, value_name = "FX0,FX1,FY0,FY1", allow_hyphen_values = true, value_parser = parse_window)]
    pub crop_window: Option<[f32; 4]>,
    /// The frame of an animated scene; `#`s in -o become the zero-padded frame number
    /// (out.####.png) [default: 0].
    #[arg(long, allow_negative_numbers = true, value_parser = clap::value_parser!(u32))]
    pub frame: Option<u32>,
    /// How the acceleration structure is built.
    #[command(flatten)]
    pub build: BuildArgs,
    /// How the image is rendered.
    #[command(flatten)]
    pub settings: ImageSettings,
    /// Finish an interrupted render from its checkpoint (OUT.partial/, next to the output):
    /// only the missing tiles are rendered, and the image is the uninterrupted render's.
    #[arg(long, conflicts_with = "job")]
    pub resume: bool,
    /// Render a task of a planned job (`whitted plan`) instead of a scene.
    #[arg(long, value_name = "JOB", conflicts_with_all = ["output", "pixel_bounds", "crop_window", "frame"])]
    pub job: Option<PathBuf>,
    /// The task of --job to render [default: from WHITTED_TASK_INDEX, SLURM_ARRAY_TASK_ID,
    /// JOB_COMPLETION_INDEX or AWS_BATCH_JOB_ARRAY_INDEX, the first set].
    #[arg(long, requires = "job", allow_negative_numbers = true, value_parser = clap::builder::RangedI64ValueParser::<usize>::new().range(0..))]
    pub task: Option<usize>,
    /// With --job: map a path the plan recorded as absolute (repeatable), OLD=NEW, as farm
    /// managers map paths between machines (e.g. --root /mnt/projects=/data). Paths the plan
    /// recorded relative to the job folder need none.
    #[arg(long = "root", value_name = "OLD=NEW", requires = "job", value_parser = Roots::parse_one)]
    pub roots: Vec<(PathBuf, PathBuf)>,
}

/// What a render is, beyond the scene: shared by `render` and `plan` (a plan records them).
/// The settings flags are the keys of `whitted::settings` with `-` for `_`, checked by the same
/// functions as the scene file's `[render]` table.
#[derive(Args, Debug, Clone, Default)]
pub struct ImageSettings {
    /// Intersection backend [default: embree when built in, else native].
    #[arg(long, value_enum)]
    pub backend: Option<BackendArg>,
    /// Image width in pixels, 1 to 65535 [default: the scene's; given alone, the height follows
    /// the scene's aspect ratio].
    #[arg(long, allow_negative_numbers = true, value_parser = setting("width", check::side))]
    pub width: Option<u32>,
    /// Image height in pixels, 1 to 65535 [default: the scene's; given alone, the width follows
    /// the scene's aspect ratio].
    #[arg(long, allow_negative_numbers = true, value_parser = setting("height", check::side))]
    pub height: Option<u32>,
    /// Samples per pixel: a stratified jittered grid, 1 = the pixel centre [default: the scene's].
    #[arg(long, allow_negative_numbers = true, value_parser = setting("samples", check::samples))]
    pub samples: Option<u32>,
    /// Specular bounces after the primary hit, 0 = local shading only [default: the scene's].
    #[arg(long, allow_negative_numbers = true, value_parser = setting("max_depth", check::depth))]
    pub max_depth: Option<u32>,
    /// Exposure in stops, -64 to 64: the image is scaled by 2^STOPS before it is written
    /// (negative darkens) [default: the scene's, else 0].
    #[arg(long, value_name = "STOPS", allow_negative_numbers = true, value_parser = setting("exposure", check::stops))]
    pub exposure: Option<f32>,
    /// Extra EXR channels, a comma-separated list: depth (Z), normal (N.X N.Y N.Z), albedo
    /// (albedo.R/G/B) [default: the scene's, else none].
    #[arg(long, visible_alias = "aov", value_name = "LIST", value_enum, value_delimiter = ',')]
    pub aovs: Vec<AovArg>,
    /// Whitted's adaptive supersampling instead of --samples: refine pixels whose corners differ
    /// by more than this in any channel, e.g. 0.05 [default: off].
    #[arg(long, value_name = "THRESHOLD", allow_negative_numbers = true, value_parser = threshold, conflicts_with = "samples")]
    pub adaptive: Option<f32>,
    /// How hard a PNG is compressed: the same picture, smaller and slower to write from fast
    /// to best [default: the scene's, else fast].
    #[arg(long, value_name = "LEVEL")]
    pub png_compression: Option<PngCompressionArg>,
    /// How an EXR is compressed (all lossless): none, rle, zips, zip or piz, smaller and slower
    /// to write in that order [default: the scene's, else rle].
    #[arg(long, value_name = "METHOD")]
    pub exr_compression: Option<ExrCompressionArg>,
    /// How image textures and the checker are filtered over each pixel's footprint: ewa
    /// (anisotropic), trilinear (mipmapped), bilinear (no footprint: aliases at a distance) or
    /// nearest [default: the scene's, else ewa].
    #[arg(long, value_name = "FILTER")]
    pub texture_filter: Option<TextureFilterArg>,
    /// Write EXR colour as half floats instead of 32-bit floats [default: 32-bit].
    #[arg(long)]
    pub half: bool,
    /// Write coverage as alpha: RGBA PNG, an A channel in EXR (premultiplied); what the camera
    /// sees of the background or environment becomes transparent [default: the scene's, else off].
    #[arg(long)]
    pub alpha: bool,
    /// The colour of rays that leave the scene, grey or R,G,B [default: the scene's, else 0].
    #[arg(long, value_name = "COLOUR", allow_negative_numbers = true, value_parser = colour("background"))]
    pub background: Option<Rgb>,
    /// The ambient light, grey or R,G,B, at least 0 [default: the scene's, else 0.1].
    #[arg(long, value_name = "COLOUR", allow_negative_numbers = true, value_parser = colour("ambient"))]
    pub ambient: Option<Rgb>,
    /// Picks the jitter pattern: any number gives a different, equally good one [default: the
    /// scene's, else 0].
    #[arg(long, allow_negative_numbers = true)]
    pub seed: Option<u32>,
    /// Put the camera here (the scene's or the framed camera otherwise) [default: the scene's].
    #[arg(long, value_name = "X,Y,Z", allow_hyphen_values = true, value_parser = point3)]
    pub camera_position: Option<[f32; 3]>,
    /// Point the camera at this point [default: the scene's].
    #[arg(long, value_name = "X,Y,Z", allow_hyphen_values = true, value_parser = point3)]
    pub look_at: Option<[f32; 3]>,
    /// The camera's vertical field of view in degrees [default: the scene's].
    #[arg(long, value_name = "DEGREES", allow_negative_numbers = true, value_parser = fov)]
    pub fov: Option<f32>,
    /// Add a light (repeatable): point:X,Y,Z[:I], dir:DX,DY,DZ[:I] (the way it shines) or
    /// spot:X,Y,Z:TX,TY,TZ[:I[:CONE[:FALLOFF]]] (aimed at T, half-angles in degrees); I is grey
    /// or R,G,B, 1 by default. A bare mesh's default lights give way to these.
    #[arg(long = "light", value_name = "SPEC", allow_hyphen_values = true, value_parser = light_spec)]
    pub lights: Vec<String>,
    /// A point light of intensity 1 at the camera [default: on for a bare mesh whose bounds hold
    /// the camera (an interior) when no --light is given].
    #[arg(long)]
    pub headlight: bool,
    /// A bare mesh's up axis, turned to +Y before the camera frames it from the front:
    /// y, -y, z (3ds Max, CAD, scans), -z, x or -x [default: y, OBJ's convention].
    #[arg(long, value_name = "AXIS", allow_hyphen_values = true, value_parser = up_axis)]
    pub up: Option<String>,
    /// A glTF file's scene to render, from 0 [default: the file's `scene`, else its first].
    #[arg(long, value_name = "N")]
    pub gltf_scene: Option<usize>,
    /// A glTF file's camera to look through, by its index in the file's cameras, from 0
    /// [default: the first camera a node carries].
    #[arg(long, value_name = "N", conflicts_with = "camera_name")]
    pub camera_index: Option<usize>,
    /// A glTF file's camera to look through, by its name or its node's.
    #[arg(long, value_name = "NAME")]
    pub camera_name: Option<String>,
    /// An environment map (latitude-longitude OpenEXR or Radiance HDR) that rays leaving the
    /// scene see, instead of the background colour [default: the scene's [environment]].
    #[arg(long, value_name = "FILE")]
    pub environment: Option<PathBuf>,
}

impl ImageSettings {
    /// The settings these flags give: the command line's layer.
    pub fn layer(&self) -> SettingsLayer {
        SettingsLayer {
            width: self.width,
            height: self.height,
            samples: self.samples,
            max_depth: self.max_depth,
            background: self.background,
            ambient: self.ambient,
            adaptive: self.adaptive.map(Some),
            seed: self.seed,
            exposure: self.exposure,
            aovs: (!self.aovs.is_empty()).then(|| AovSet::of(&self.aovs.iter().map(|&a| a.into()).collect::<Vec<_>>())),
            half: self.half.then_some(true),
            alpha: self.alpha.then_some(true),
            png_compression: self.png_compression.map(PngCompression::from),
            exr_compression: self.exr_compression.map(ExrCompression::from),
            texture_filter: self.texture_filter.map(TextureFilter::from),
            backend: self.backend.map(Backend::from),
        }
    }

    /// The edits of the scene these flags give.
    pub fn edits(&self) -> SceneEdits {
        SceneEdits {
            camera_position: self.camera_position,
            look_at: self.look_at,
            fov: self.fov,
            lights: self.lights.clone(),
            headlight: self.headlight,
            up: self.up.clone(),
            gltf_scene: self.gltf_scene,
            camera_index: self.camera_index,
            camera_name: self.camera_name.clone(),
            environment: self
                .environment
                .as_ref()
                .map(|p| std::path::absolute(p).unwrap_or_else(|_| p.clone())),
        }
    }
}

/// How the acceleration structures are built: `whitted::accel::BuildConfig`'s flags.
#[derive(Args, Debug, Clone)]
pub struct BuildArgs {
    /// Embree's BVH build quality.
    #[arg(long, value_enum, default_value = "medium")]
    pub embree_quality: QualityArg,
    /// Embree's compact scene flag (smaller BVH, slightly slower rays); alone it means on
    /// [default: auto, on from 4M stored triangles].
    #[arg(long, value_enum, value_name = "WHEN", num_args = 0..=1, default_missing_value = "on")]
    pub embree_compact: Option<CompactArg>,
    /// The instruction set of the native backend's queries: baseline, avx2 or avx512, if the
    /// CPU runs it [default: the best it runs].
    #[arg(long, value_name = "ISA", env = "WHITTED_NATIVE_ISA")]
    pub native_isa: Option<String>,
    /// The most triangles a native BVH leaf holds, 4 or 8.
    #[arg(long, value_name = "N", default_value_t = 8, value_parser = native_leaf)]
    pub native_leaf: usize,
}

impl Default for BuildArgs {
    fn default() -> Self {
        BuildArgs {
            embree_quality: QualityArg::Medium,
            embree_compact: None,
            native_isa: None,
            native_leaf: BuildConfig::default().leaf_primitives,
        }
    }
}

impl BuildArgs {
    /// The build configuration these flags ask for.
    pub fn config(&self) -> Result<BuildConfig, whitted::Error> {
        let isa = match &self.native_isa {
            None => None,
            Some(name) => Some(Isa::named(name).ok_or_else(|| {
                whitted::Error::InvalidInput(format!(
                    "--native-isa {name}: this CPU runs {}",
                    Isa::available().iter().map(|i| i.name()).collect::<Vec<_>>().join(", ")
                ))
            })?),
        };
        let config = BuildConfig {
            threads: None,
            quality: self.embree_quality.into(),
            compact: match self.embree_compact {
                None | Some(CompactArg::Auto) => Compaction::Auto,
                Some(CompactArg::On) => Compaction::On,
                Some(CompactArg::Off) => Compaction::Off,
            },
            isa,
            leaf_primitives: self.native_leaf,
        };
        config.check()?;
        Ok(config)
    }

    /// Whether any Embree flag differs from its default.
    pub fn sets_embree(&self) -> bool {
        self.embree_quality != QualityArg::Medium || self.embree_compact.is_some()
    }

    /// Whether any native flag differs from its default.
    pub fn sets_native(&self) -> bool {
        self.native_isa.is_some() || self.native_leaf != BuildConfig::default().leaf_primitives
    }
}

#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum Shape {
    Torus,
    BumpySphere,
    /// A displaced terrain split into `--objects` tiles.
    Terrain,
    /// A textured, cut-out scene's assets: a picket fence, a bush of leaves and a brick crate
    /// (`cutout.mtl` and PNG textures are written beside the OBJ; `--triangles` does not apply).
    Cutout,
    /// A small tree for instancing: a trunk and a crown, two materials (its MTL is written
    /// beside the OBJ; `--triangles` does not apply).
    Tree,
    /// A placements file (.csv) for `instances = "..."`: `--count` copies over a square of
    /// the ground plane, at random turns and scales (`--seed`, `--extent`, `--scale`).
    Scatter,
    /// A latitude-longitude sky for `[environment]` (.exr or .hdr, linear): a blue gradient,
    /// a sun and a grey ground with a grid, 1024 texels around (`--triangles` does not apply).
    Sky,
}

#[derive(Args, Debug)]
pub struct GenerateArgs {
    /// What to generate.
    #[arg(value_enum)]
    pub shape: Shape,
    /// Output .obj, .ply or .glb file (PLY: binary, positions, normals and triangles; .glb:
    /// positions and u32 indices); .csv for scatter.
    #[arg(short, long)]
    pub output: PathBuf,
    /// Approximate triangle count (at least 32 are made), up to 200000000.
    #[arg(long, default_value_t = 2048, allow_negative_numbers = true, value_parser = clap::builder::RangedI64ValueParser::<u64>::new().range(0..=200_000_000))]
    pub triangles: u64,
    /// Name an MTL library in the OBJ (`mtllib`) [default: none].
    #[arg(long)]
    pub mtllib: Option<String>,
    /// Give the object this material (`usemtl`) [default: none].
    #[arg(long)]
    pub material: Option<String>,
    /// Also write texture coordinates (`vt`, a planar projection) and `v/vt/vn` faces.
    #[arg(long)]
    pub uvs: bool,
    /// Leave the vertex normals out, as scanned meshes come (OBJ: no `vn`; PLY: no `nx ny nz`).
    #[arg(long)]
    pub no_normals: bool,
    /// Objects to split the mesh into (terrain only), 1 to 1024 [default: 16].
    #[arg(long, allow_negative_numbers = true, value_parser = clap::value_parser!(u32).range(1..=1024))]
    pub objects: Option<u32>,
    /// Scatter: how many placements, 1 to 100000000.
    #[arg(long, default_value_t = 1000, allow_negative_numbers = true, value_parser = clap::builder::RangedI64ValueParser::<usize>::new().range(1..=100_000_000))]
    pub count: usize,
    /// Scatter: the seed of the placements.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Scatter: half the side of the square of the plane y = 0 (about the origin) covered.
    #[arg(long, default_value_t = 50.0, allow_negative_numbers = true, value_parser = parse_positive)]
    pub extent: f32,
    /// Scatter: the range of uniform scales, MIN-MAX (or one value).
    #[arg(long, value_name = "MIN-MAX", default_value = "0.7-1.3", value_parser = parse_scale_range)]
    pub scale: (f32, f32),
    /// Scatter: leave a circle of this radius about the origin empty (at most 0.9 of --extent).
    #[arg(long, default_value_t = 0.0, allow_negative_numbers = true, value_parser = parse_non_negative)]
    pub clearing: f32,
}

#[cfg(test)]
mod tests {
    use super::*;
    use clap::CommandFactory;
    use whitted::settings::KEYS;

    /// Every settings key is a flag of the same name on `render` and `plan`.
    #[test]
    fn every_settings_key_is_a_flag() {
        let cli = Cli::command();
        for sub in ["render", "plan"] {
            let cmd = cli.find_subcommand(sub).unwrap();
            for key in KEYS {
                let flag = key.flag();
                assert!(
                    cmd.get_arguments()
                        .any(|a| a.get_long().map(|l| format!("--{l}")) == Some(flag.clone())),
                    "`whitted {sub}` has no {flag} for the settings key {}",
                    key.name
                );
            }
        }
    }

    /// A command line that gives every settings flag sets every key of its layer.
    #[test]
    fn every_settings_flag_reaches_the_layer() {
        let parse = |extra: &[&str]| {
            let mut argv = vec!["whitted", "render", "scene.toml"];
            argv.extend_from_slice(extra);
            let Command::Render(r) = Cli::try_parse_from(argv).unwrap().command else {
                panic!("not a render");
            };
            r.settings.layer()
        };
        // --samples and --adaptive exclude each other: two command lines cover them.
        let common = [
            "--width",
            "10",
            "--height",
            "20",
            "--max-depth",
            "3",
            "--background",
            "0.5",
            "--ambient",
            "0,0.1,0.2",
            "--seed",
            "7",
            "--exposure",
            "-1",
            "--aovs",
            "depth",
            "--half",
            "--alpha",
            "--png-compression",
            "best",
            "--exr-compression",
            "zip",
            "--texture-filter",
            "trilinear",
            "--backend",
            "native",
        ];
        let grid = parse(&[&common[..], &["--samples", "4"]].concat());
        let adaptive = parse(&[&common[..], &["--adaptive", "0.1"]].concat());
        let both = grid.with(&adaptive);
        let set = serde_json::to_value(&both).unwrap();
        assert_eq!(set.as_object().unwrap().len(), KEYS.len(), "{set}");
        assert_eq!(grid.samples, Some(4));
        assert_eq!(adaptive.adaptive, Some(Some(0.1)));
    }

    /// The command line refuses a value with the words the scene file uses.
    #[test]
    fn flags_and_keys_share_their_checks() {
        let e = Cli::try_parse_from(["whitted", "render", "s.toml", "--samples", "0"]).unwrap_err();
        assert!(e.to_string().contains("samples must be from 1 to 65536, got 0"), "{e}");
        let e = Cli::try_parse_from(["whitted", "render", "s.toml", "--ambient", "-1"]).unwrap_err();
        assert!(e.to_string().contains("ambient must be finite and non-negative"), "{e}");
    }
}
