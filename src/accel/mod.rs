//! The boundary between shading and intersection: the [`Accel`] trait, and the factory that
//! builds either backend over a [`Scene`]. The integrator never knows which one answered.

#[cfg(feature = "embree")]
#[allow(unsafe_code)] // the FFI: every block carries a SAFETY note
pub mod embree;
pub mod native;

use crate::error::Result;
use crate::geometry::{Hit, Ray};
use crate::scene::Scene;
use std::fmt;
use std::str::FromStr;

/// Closest-hit and any-hit queries over a scene's geometry.
pub trait Accel: Send + Sync {
    /// The closest hit with `t` in `(t_min, t_max)`.
    fn intersect(&self, ray: &Ray, t_min: f32, t_max: f32) -> Option<Hit>;
    /// Whether anything is hit with `t` in `(t_min, t_max)`.
    fn occluded(&self, ray: &Ray, t_min: f32, t_max: f32) -> bool;
    /// The closest hit of a shadow ray, which the integrator asks for to pass through
    /// transparent occluders one at a time. Backends answer it as [`Accel::intersect`]; it is
    /// its own method so that tools can tell shadow rays from the others.
    fn intersect_shadow(&self, ray: &Ray, t_min: f32, t_max: f32) -> Option<Hit> {
        self.intersect(ray, t_min, t_max)
    }
    /// Closest hits of many coherent rays (e.g. neighbouring primary rays), appended to `out`,
    /// each as `intersect(ray, 0, inf)` would answer it. Backends with packet tracing use it.
    fn intersect_coherent(&self, rays: &[Ray], out: &mut Vec<Option<Hit>>) {
        out.extend(rays.iter().map(|r| self.intersect(r, 0.0, f32::INFINITY)));
    }
    /// Which backend this is.
    fn backend(&self) -> Backend;
    /// Bytes held by the acceleration structure itself (not the scene's meshes).
    fn memory_bytes(&self) -> usize;
    /// The instruction set the backend's own queries chose at run time (the native backend's
    /// `Isa`; Embree chooses its own and does not say).
    fn instruction_set(&self) -> Option<&'static str> {
        None
    }
    /// Called once on each thread before it traces (Embree wants FTZ/DAZ set).
    fn prepare_thread(&self) {}
    /// A fault caught during tracing (e.g. a panic inside an FFI callback), reported once.
    fn take_fault(&self) -> Option<String> {
        None
    }
}

/// Which intersection backend answers the rays.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Backend {
    /// Intel Embree 4, through FFI.
    Embree,
    /// The project's own 8-wide BVH.
    Native,
}

impl Backend {
    /// Every backend, built in or not.
    pub const ALL: [Backend; 2] = [Backend::Embree, Backend::Native];

    /// The name used on the command line and in reports.
    pub fn name(self) -> &'static str {
        match self {
            Backend::Embree => "embree",
            Backend::Native => "native",
        }
    }

    /// Whether this build includes the backend.
    pub fn is_available(self) -> bool {
        match self {
            Backend::Embree => cfg!(feature = "embree"),
            Backend::Native => true,
        }
    }

    /// Embree when built in, else native.
    pub fn default_available() -> Backend {
        if Backend::Embree.is_available() {
            Backend::Embree
        } else {
            Backend::Native
        }
    }

    /// Peak bytes per triangle of building and holding this backend's structure, as measured
    /// on large meshes (`whitted bench`, README "Large meshes"): Embree's BVH about 66 (34 with
    /// its compact flag), the native BVH 63 plus 80 of build references.
    pub fn peak_bytes_per_triangle(self, compact: bool) -> u64 {
        match (self, compact) {
            (Backend::Embree, false) => 66,
            (Backend::Embree, true) => 34,
            (Backend::Native, _) => 143,
        }
    }

    /// The backends this build has.
    pub fn available() -> Vec<Backend> {
        Self::ALL.into_iter().filter(|b| b.is_available()).collect()
    }
}

impl fmt::Display for Backend {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

impl FromStr for Backend {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        match s.to_ascii_lowercase().as_str() {
            "embree" => Ok(Backend::Embree),
            "native" => Ok(Backend::Native),
            _ => Err(format!("unknown backend '{s}' (expected embree or native)")),
        }
    }
}

/// Builds the acceleration structure of `backend` over `scene`. The result borrows the scene:
/// Embree shares the meshes' buffers, so they must outlive it and stay where they are.
pub fn build<'s>(scene: &'s Scene, backend: Backend) -> Result<Box<dyn Accel + 's>> {
    build_with_threads(scene, backend, None)
}

/// Embree's BVH build quality (`RTC_BUILD_QUALITY_*`).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum Quality {
    /// `RTC_BUILD_QUALITY_LOW`: fastest build.
    Low,
    #[default]
    /// `RTC_BUILD_QUALITY_MEDIUM`: Embree's default.
    Medium,
    /// `RTC_BUILD_QUALITY_HIGH`: spatial splits, slowest build.
    High,
}

/// How to build an acceleration structure.
#[derive(Clone, Copy, Debug, Default)]
pub struct BuildConfig {
    /// Build threads (`None`: every core). The native build runs on the current rayon pool,
    /// so callers limit it with `ThreadPool::install`; Embree gets its own thread count.
    pub threads: Option<usize>,
    /// Embree only: build quality.
    pub quality: Quality,
    /// Embree only: `RTC_SCENE_FLAG_COMPACT` (smaller BVH, slightly slower traversal).
    pub compact: bool,
}

/// As [`build`], with at most `threads` build threads.
pub fn build_with_threads<'s>(
    scene: &'s Scene,
    backend: Backend,
    threads: Option<usize>,
) -> Result<Box<dyn Accel + 's>> {
    build_with(
        scene,
        backend,
        &BuildConfig {
            threads,
            ..Default::default()
        },
    )
}

/// As [`build`], configured.
pub fn build_with<'s>(scene: &'s Scene, backend: Backend, config: &BuildConfig) -> Result<Box<dyn Accel + 's>> {
    #[cfg(not(feature = "embree"))]
    let _ = config; // everything in it is Embree's
    match backend {
        Backend::Native => Ok(Box::new(native::NativeAccel::build(scene)?)),
        #[cfg(feature = "embree")]
        Backend::Embree => Ok(Box::new(embree::EmbreeAccel::build_with(
            scene,
            embree::BuildOptions::from_config(config),
        )?)),
        #[cfg(not(feature = "embree"))]
        Backend::Embree => Err(crate::error::Error::BackendUnavailable("embree".into())),
    }
}
