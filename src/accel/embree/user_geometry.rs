//! The course notes' sphere and plane as Embree user geometry: bounds, intersect and occluded
//! callbacks that call the same `geometry::Sphere::intersect` / `Plane::intersect` the native
//! backend uses. Every callback body runs under `catch_unwind`: a panic is recorded in the
//! accelerator's [`FaultSink`] and the ray is left untouched, never unwound into C.

use super::sys::{self, RTCBoundsFunctionArguments, RTCIntersectFunctionNArguments, RTCOccludedFunctionNArguments};
use crate::geometry::{Aabb, Plane, Ray, Sphere};
use glam::Vec3;
use std::panic::{catch_unwind, AssertUnwindSafe};
use std::sync::{Arc, Mutex};

/// The first panic caught inside a callback, reported after tracing.
#[derive(Default)]
pub struct FaultSink(Mutex<Option<String>>);

impl FaultSink {
    pub(super) fn record(&self, what: &str, payload: Box<dyn std::any::Any + Send>) {
        let msg = format!("panic in Embree {what} callback: {}", sys::panic_message(&*payload));
        if let Ok(mut slot) = self.0.lock() {
            slot.get_or_insert(msg);
        }
    }

    /// The first fault recorded since the last call, if any.
    pub fn take(&self) -> Option<String> {
        self.0.lock().ok().and_then(|mut s| s.take())
    }
}

/// An analytic shape with the geometry id the scene gave it.
#[derive(Clone, Copy, Debug)]
pub enum AnalyticShape {
    /// A sphere, through `Sphere::intersect`.
    Sphere(Sphere),
    /// A plane, through `Plane::intersect`, bounded by its reach.
    Plane(Plane),
    /// Panics when hit: lets tests prove that a panic never crosses the FFI boundary.
    #[cfg(test)]
    PanicForTest(Sphere),
}

impl AnalyticShape {
    fn bounds(&self) -> Aabb {
        match self {
            AnalyticShape::Sphere(s) => s.bounds(),
            AnalyticShape::Plane(p) => p.bounds(),
            #[cfg(test)]
            AnalyticShape::PanicForTest(s) => s.bounds(),
        }
    }

    /// `(t, unit geometric normal)`.
    fn intersect(&self, ray: &Ray, t_min: f32, t_max: f32) -> Option<(f32, Vec3)> {
        match self {
            AnalyticShape::Sphere(s) => s.intersect(ray, t_min, t_max).map(|t| (t, s.normal_at(ray.at(t)))),
            AnalyticShape::Plane(p) => p.intersect(ray, t_min, t_max).map(|t| (t, p.normal)),
            #[cfg(test)]
            AnalyticShape::PanicForTest(s) => {
                if s.intersect(ray, t_min, t_max).is_some() {
                    panic!("deliberate test panic");
                }
                None
            }
        }
    }
}

/// What Embree's user pointer points to. Boxed by the owner so its address never changes.
pub struct UserGeometry {
    pub shape: AnalyticShape,
    pub geom_id: u32,
    pub faults: Arc<FaultSink>,
}

// Field k of ray i is the word `k * N + i` (`soa.rs`).
use super::soa::ray_hit::{DIR_X, GEOM_ID, HIT_U, HIT_V, INST_ID, NG_X, ORG_X, PRIM_ID, TFAR, TNEAR};

/// A view of an SOA packet of `n` rays.
struct Packet {
    base: *mut u32,
    n: usize,
}

impl Packet {
    /// # Safety
    /// `base` must point to a live RTCRayN/RTCRayHitN of `n` rays (hit fields only if written).
    unsafe fn f32(&self, field: usize, i: usize) -> f32 {
        // SAFETY: the caller guarantees the packet holds this field for ray `i`.
        f32::from_bits(unsafe { *self.base.add(field * self.n + i) })
    }
    /// # Safety
    /// As for [`Packet::f32`], and the memory must be writable.
    unsafe fn set(&self, field: usize, i: usize, bits: u32) {
        // SAFETY: the caller guarantees the packet holds this field for ray `i`.
        unsafe { *self.base.add(field * self.n + i) = bits };
    }
    /// # Safety
    /// As for [`Packet::f32`].
    unsafe fn ray(&self, i: usize) -> (Ray, f32, f32) {
        // SAFETY: forwarded from the caller.
        unsafe {
            let o = Vec3::new(self.f32(ORG_X, i), self.f32(ORG_X + 1, i), self.f32(ORG_X + 2, i));
            let d = Vec3::new(self.f32(DIR_X, i), self.f32(DIR_X + 1, i), self.f32(DIR_X + 2, i));
            (Ray::new(o, d), self.f32(TNEAR, i), self.f32(TFAR, i))
        }
    }
}

pub(super) unsafe extern "C" fn bounds(args: *const RTCBoundsFunctionArguments) {
    let r = catch_unwind(AssertUnwindSafe(|| {
        // SAFETY: Embree passes valid arguments; the user pointer is our boxed UserGeometry.
        let (geom, out) = unsafe {
            let a = &*args;
            (&*(a.geometryUserPtr as *const UserGeometry), &mut *a.bounds_o)
        };
        let b = geom.shape.bounds();
        out.lower_x = b.min.x;
        out.lower_y = b.min.y;
        out.lower_z = b.min.z;
        out.upper_x = b.max.x;
        out.upper_y = b.max.y;
        out.upper_z = b.max.z;
    }));
    if let Err(p) = r {
        // SAFETY: as above; only the user pointer is read.
        let geom = unsafe { &*((*args).geometryUserPtr as *const UserGeometry) };
        geom.faults.record("bounds", p);
    }
}

pub(super) unsafe extern "C" fn intersect(args: *const RTCIntersectFunctionNArguments) {
    // SAFETY: Embree passes valid arguments; the user pointer is our boxed UserGeometry,
    // which lives as long as the scene that holds this geometry.
    let (a, geom) = unsafe { (&*args, &*((*args).geometryUserPtr as *const UserGeometry)) };
    let r = catch_unwind(AssertUnwindSafe(|| {
        let n = a.N as usize;
        let packet = Packet {
            base: a.rayhit as *mut u32,
            n,
        };
        for i in 0..n {
            // SAFETY: `valid` has N entries; the packet holds N rays with hits.
            unsafe {
                if *a.valid.add(i) == 0 {
                    continue;
                }
                let (ray, t_min, t_max) = packet.ray(i);
                if let Some((t, ng)) = geom.shape.intersect(&ray, t_min, t_max) {
                    packet.set(TFAR, i, t.to_bits());
                    packet.set(NG_X, i, ng.x.to_bits());
                    packet.set(NG_X + 1, i, ng.y.to_bits());
                    packet.set(NG_X + 2, i, ng.z.to_bits());
                    packet.set(HIT_U, i, 0f32.to_bits());
                    packet.set(HIT_V, i, 0f32.to_bits());
                    packet.set(PRIM_ID, i, a.primID);
                    packet.set(GEOM_ID, i, geom.geom_id);
                    packet.set(INST_ID, i, (*a.context).instID[0]);
                }
            }
        }
    }));
    if let Err(p) = r {
        geom.faults.record("intersect", p);
    }
}

pub(super) unsafe extern "C" fn occluded(args: *const RTCOccludedFunctionNArguments) {
    // SAFETY: as in `intersect`.
    let (a, geom) = unsafe { (&*args, &*((*args).geometryUserPtr as *const UserGeometry)) };
    let r = catch_unwind(AssertUnwindSafe(|| {
        let n = a.N as usize;
        let packet = Packet {
            base: a.ray as *mut u32,
            n,
        };
        for i in 0..n {
            // SAFETY: `valid` has N entries; the packet holds N rays.
            unsafe {
                if *a.valid.add(i) == 0 {
                    continue;
                }
                let (ray, t_min, t_max) = packet.ray(i);
                if geom.shape.intersect(&ray, t_min, t_max).is_some() {
                    // Embree's signal for "occluded".
                    packet.set(TFAR, i, f32::NEG_INFINITY.to_bits());
                }
            }
        }
    }));
    if let Err(p) = r {
        geom.faults.record("occluded", p);
    }
}
