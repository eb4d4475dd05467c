//! Command-line arguments (clap derive), turned into checked settings by the library.

use crate::accel::Backend;
use clap::{Args, Parser, Subcommand, ValueEnum};
use std::path::PathBuf;

#[derive(Parser, Debug)]
#[command(
    name = "whitted",
    version,
    about = "A Whitted/Hall ray tracer with Embree 4 and native BVH backends"
)]
pub struct Cli {
    #[command(subcommand)]
    pub command: Command,
}

#[derive(Subcommand, Debug)]
pub enum Command {
    /// Render a .toml scene or a bare .obj mesh to PNG.
    Render(RenderArgs),
    /// Write a deterministic generated mesh as OBJ.
    Generate(GenerateArgs),
    /// Benchmark Embree against the native BVH on the same rays.
    Bench(BenchArgs),
    /// Trace the same rays through both backends and report where they disagree.
    Validate(ValidateArgs),
    /// Counts, bounds, materials and the memory a render would need.
    Info(InfoArgs),
}

#[derive(Args, Debug)]
pub struct InfoArgs {
    /// A .toml scene or an .obj mesh.
    pub input: PathBuf,
    /// For an .obj: also time the fast parser against tobj on it (MB/s each).
    #[arg(long)]
    pub compare_parsers: bool,
}

#[derive(Args, Debug)]
pub struct ValidateArgs {
    /// A .toml scene or an .obj mesh.
    pub input: PathBuf,
    /// Primary rays to trace (the image is scaled down to about this many pixels).
    #[arg(long, default_value_t = 100_000)]
    pub rays: usize,
    /// Write the report as JSON.
    #[arg(long)]
    pub json: Option<PathBuf>,
}

#[derive(Args, Debug)]
pub struct BenchArgs {
    /// Scenes (.toml), meshes (.obj) or generated inputs by name (sphere-10k, sphere-100k,
    /// sphere-1m, city-300k); default: the repository's scenes and all the generated inputs.
    pub inputs: Vec<PathBuf>,
    /// Threads for building and tracing (default 1, a fair per-core figure).
    #[arg(long, default_value_t = 1)]
    pub threads: usize,
    /// Repetitions of each measurement (the median is reported).
    #[arg(long, default_value_t = 5)]
    pub reps: usize,
    /// Image size of the primary rays, WxH (default: each scene's own).
    #[arg(long, value_parser = parse_resolution)]
    pub resolution: Option<(u32, u32)>,
    /// Write the figures as JSON.
    #[arg(long)]
    pub json: Option<PathBuf>,
    /// Draw the comparison as an SVG bar chart.
    #[arg(long)]
    pub plot: Option<PathBuf>,
}

fn parse_resolution(s: &str) -> Result<(u32, u32), String> {
    let (w, h) = s.split_once(['x', 'X']).ok_or_else(|| format!("'{s}' is not WxH"))?;
    let w: u32 = w.trim().parse().map_err(|_| format!("bad width in '{s}'"))?;
    let h: u32 = h.trim().parse().map_err(|_| format!("bad height in '{s}'"))?;
    if w == 0 || h == 0 || w > 16384 || h > 16384 {
        return Err(format!("resolution '{s}' must be between 1x1 and 16384x16384"));
    }
    Ok((w, h))
}

#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum BackendArg {
    Embree,
    Native,
}

impl From<BackendArg> for Backend {
    fn from(b: BackendArg) -> Backend {
        match b {
            BackendArg::Embree => Backend::Embree,
            BackendArg::Native => Backend::Native,
        }
    }
}

#[derive(Args, Debug)]
pub struct RenderArgs {
    /// A .toml scene or an .obj mesh.
    pub input: PathBuf,
    /// Output image (.png); defaults to the input's name with .png.
    #[arg(short, long)]
    pub output: Option<PathBuf>,
    /// Intersection backend (default: embree when built in).
    #[arg(long, value_enum)]
    pub backend: Option<BackendArg>,
    #[arg(long)]
    pub width: Option<u32>,
    #[arg(long)]
    pub height: Option<u32>,
    /// Samples per pixel (a stratified jittered grid; 1 = the pixel centre).
    #[arg(long)]
    pub samples: Option<u32>,
    /// Specular bounces after the primary hit (0 = local shading only).
    #[arg(long)]
    pub max_depth: Option<u32>,
    /// Render threads (default: all cores).
    #[arg(long)]
    pub threads: Option<usize>,
    /// Exposure in stops (the image is scaled by 2^STOPS before it is written).
    #[arg(long, default_value_t = 0.0, allow_negative_numbers = true)]
    pub exposure: f32,
    /// Extra EXR channels: depth (Z), normal (N.X N.Y N.Z), albedo (albedo.R/G/B).
    #[arg(long, value_enum, value_delimiter = ',')]
    pub aov: Vec<Aov>,
    /// Whitted's adaptive supersampling: refine pixels whose corners differ by more than this
    /// (e.g. 0.05); replaces --samples.
    #[arg(long)]
    pub adaptive: Option<f32>,
    /// Write EXR colour as half floats instead of 32-bit floats.
    #[arg(long)]
    pub half: bool,
    /// Seed of the sample jitter.
    #[arg(long, default_value_t = 0)]
    pub seed: u32,
    /// Embree's BVH build quality.
    #[arg(long, value_enum, default_value = "medium")]
    pub embree_quality: QualityArg,
    /// Embree's compact scene flag (smaller BVH, slightly slower rays); always on from 4M triangles.
    #[arg(long)]
    pub embree_compact: bool,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum QualityArg {
    Low,
    Medium,
    High,
}

impl From<QualityArg> for crate::accel::Quality {
    fn from(q: QualityArg) -> Self {
        match q {
            QualityArg::Low => Self::Low,
            QualityArg::Medium => Self::Medium,
            QualityArg::High => Self::High,
        }
    }
}

#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum Aov {
    Depth,
    Normal,
    Albedo,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum Shape {
    Torus,
    BumpySphere,
    /// A displaced terrain split into `--objects` tiles.
    Terrain,
}

#[derive(Args, Debug)]
pub struct GenerateArgs {
    /// What to generate.
    #[arg(value_enum)]
    pub shape: Shape,
    /// Output .obj file.
    #[arg(short, long)]
    pub output: PathBuf,
    /// Approximate triangle count.
    #[arg(long, default_value_t = 2048)]
    pub triangles: u64,
    /// Name an MTL library in the OBJ (`mtllib`).
    #[arg(long)]
    pub mtllib: Option<String>,
    /// Give the object this material (`usemtl`).
    #[arg(long)]
    pub material: Option<String>,
    /// Objects to split the mesh into (terrain).
    #[arg(long, default_value_t = 16)]
    pub objects: u32,
}
