//! The alpha test of cut-out surfaces as Embree filter functions: set (for both intersect and
//! occluded queries) only on triangle meshes whose material has an alpha mask, so opaque meshes
//! keep Embree's fast path. The callback calls `Scene::is_solid`, the function the native
//! backend's leaf test calls, and rejects a hit in a hole by clearing its `valid` lane. The
//! body runs under `catch_unwind`: a panic is recorded and the hit kept, never unwound into C.

use super::sys::RTCFilterFunctionNArguments;
use super::user_geometry::FaultSink;
use crate::scene::Scene;
use std::panic::{catch_unwind, AssertUnwindSafe};
use std::sync::Arc;

/// What a masked geometry's user pointer points to. Boxed by the owner so its address never
/// changes.
pub struct MaskedGeometry<'s> {
    pub scene: &'s Scene,
    /// The object the geometry is, or `None` for a prototype's geometry, whose hits name their
    /// object through the instance that was hit.
    pub geom_id: Option<u32>,
    pub faults: Arc<FaultSink>,
}

// Field k of hit i is the word `k * N + i` (`soa.rs`).
use super::soa::hit::{HIT_U, HIT_V, INST_ID, PRIM_ID};
use super::soa::ray_hit::TFAR;

/// The filter for both query kinds: the hit stays only where the surface is solid.
pub(super) unsafe extern "C" fn alpha_filter(args: *const RTCFilterFunctionNArguments) {
    // SAFETY: Embree passes valid arguments; the user pointer is our boxed MaskedGeometry,
    // which lives as long as the scene that holds this geometry.
    let (a, geom) = unsafe { (&*args, &*((*args).geometryUserPtr as *const MaskedGeometry)) };
    let r = catch_unwind(AssertUnwindSafe(|| {
        let n = a.N as usize;
        let hit = a.hit as *const u32;
        let ray = a.ray as *const u32;
        for i in 0..n {
            // SAFETY: `valid` has N entries and the hit and ray packets N hits and rays (the
            // ray fields lead `RTCRayHitN` as they make up `RTCRayN`), all readable; `valid`
            // is writable (Embree reads back which hits stay).
            unsafe {
                if *a.valid.add(i) == 0 {
                    continue;
                }
                let word = |field: usize| *hit.add(field * n + i);
                let (u, v) = (f32::from_bits(word(HIT_U)), f32::from_bits(word(HIT_V)));
                // Under an instance, Embree gives the hit the instance's id (the object's).
                let object = geom.geom_id.unwrap_or_else(|| word(INST_ID));
                // Embree puts the candidate hit's distance in the ray's `tfar` for the filter.
                let t = f32::from_bits(*ray.add(TFAR * n + i));
                if !geom.scene.is_solid(object, word(PRIM_ID), u, v, t) {
                    *a.valid.add(i) = 0;
                }
            }
        }
    }));
    if let Err(p) = r {
        geom.faults.record("alpha filter", p);
    }
}
