//! The boundary between shading and intersection: the [`Accel`] trait, and the factory that
//! builds either backend over a [`Scene`]. The integrator never knows which one answered.

mod config;
#[cfg(feature = "embree")]
#[allow(unsafe_code)] // the FFI: every block carries a SAFETY note
pub mod embree;
pub mod native;

pub use config::{BuildConfig, Compaction, Quality, COMPACT_FROM_TRIANGLES};

use crate::error::Result;
use crate::geometry::{Hit, Ray};
use crate::scene::Scene;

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
    /// Whether each of many coherent shadow rays is blocked (e.g. those of a row of primary
    /// hits towards one light), appended to `out`: `rays[k]` as `occluded(rays[k], 0,
    /// t_max[k])` would answer it. Backends with packet tracing use it.
    fn occluded_coherent(&self, rays: &[Ray], t_max: &[f32], out: &mut Vec<bool>) {
        debug_assert_eq!(rays.len(), t_max.len());
        out.extend(rays.iter().zip(t_max).map(|(r, &t)| self.occluded(r, 0.0, t)));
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

pub use crate::settings::Backend;

impl Backend {
    /// Peak bytes per triangle of building and holding this backend's structure over
    /// `triangles`, as measured on large meshes (`whitted bench`, docs/perf/): Embree's BVH
    /// about 66 (34 with its compact flag); the native BVH 114 at its build's peak, and from
    /// `native::LEAN_FROM` triangles, built lean, 64: its finished arrays and little more
    /// (docs/perf/2026-12-25-epyc-zen5-lean-build).
    pub fn peak_bytes_per_triangle(self, triangles: u64, compact: bool) -> u64 {
        match (self, compact) {
            (Backend::Embree, false) => 66,
            (Backend::Embree, true) => 34,
            (Backend::Native, _) if triangles >= native::LEAN_FROM as u64 => 64,
            (Backend::Native, _) => 114,
        }
    }
}

/// Builds the acceleration structure of `backend` over `scene`. The result borrows the scene:
/// Embree shares the meshes' buffers, so they must outlive it and stay where they are.
pub fn build<'s>(scene: &'s Scene, backend: Backend) -> Result<Box<dyn Accel + 's>> {
    build_with_threads(scene, backend, None)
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
    match backend {
        Backend::Native => Ok(Box::new(native::NativeAccel::build_with(scene, config)?)),
        #[cfg(feature = "embree")]
        Backend::Embree => Ok(Box::new(embree::EmbreeAccel::build_with(
            scene,
            embree::BuildOptions::from_config(config, scene.unique_triangle_count()),
        )?)),
        #[cfg(not(feature = "embree"))]
        Backend::Embree => Err(crate::error::Error::BackendUnavailable("embree".into())),
    }
}
