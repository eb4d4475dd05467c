//! The Embree 4 backend: safe RAII wrappers over `embree4-sys`. This folder holds all of the
//! project's `unsafe`, each block with a `SAFETY` note.

mod alpha_filter;
mod device;
mod scene;
mod soa;
mod sys;
#[cfg(test)]
mod tests;
mod user_geometry;

pub use device::Device;
pub use scene::{BuildOptions, CommittedScene};
pub use user_geometry::{AnalyticShape, FaultSink};

use crate::accel::{Accel, Backend};
use crate::error::Result;
use crate::geometry::{Hit, Ray};
use crate::scene::{Scene, Shape};
use glam::Vec3;
use std::sync::Arc;
use sys::{RTCHit, RTCRay, RTCRayHit, INVALID_ID};

/// Embree over a scene. Field order is drop order: the scene before its device.
pub struct EmbreeAccel<'s> {
    scene: CommittedScene<'s>,
    /// The scene, whose instances' transforms bring instanced hits' normals to world space.
    source: &'s Scene,
    device: Device,
    faults: Arc<FaultSink>,
}

fn rtc_ray(ray: &Ray, t_min: f32, t_max: f32) -> RTCRay {
    RTCRay {
        org_x: ray.origin.x,
        org_y: ray.origin.y,
        org_z: ray.origin.z,
        tnear: t_min,
        dir_x: ray.dir.x,
        dir_y: ray.dir.y,
        dir_z: ray.dir.z,
        time: 0.0,
        tfar: t_max,
        // Embree 4's default geometry mask is 0x1; all bits set here so every geometry counts.
        mask: u32::MAX,
        id: 0,
        flags: 0,
    }
}

/// A ray-and-hit record with room after it for `hit.instPrimID`. `embree4-sys` carries
/// Embree 4.2's headers, where the hit ends with `instID`; Embree 4.3 and later (the library
/// `scripts/setup.sh` installs is 4.4) built with instance arrays append `instPrimID` (one
/// word per instance level and lane) and write it on every hit, which without this room would
/// land on whatever the stack holds next.
#[repr(C)]
struct WithInstPrimId<T, const N: usize> {
    value: T,
    inst_prim_id: [u32; N],
}

impl<T, const N: usize> WithInstPrimId<T, N> {
    fn new(value: T) -> Self {
        WithInstPrimId {
            value,
            inst_prim_id: [INVALID_ID; N],
        }
    }
}

/// A ray with an empty hit record, ready for `rtcIntersect1`.
fn rtc_rayhit(ray: &Ray, t_min: f32, t_max: f32) -> WithInstPrimId<RTCRayHit, 1> {
    WithInstPrimId::new(RTCRayHit {
        ray: rtc_ray(ray, t_min, t_max),
        hit: RTCHit {
            Ng_x: 0.0,
            Ng_y: 0.0,
            Ng_z: 0.0,
            u: 0.0,
            v: 0.0,
            primID: INVALID_ID,
            geomID: INVALID_ID,
            instID: [INVALID_ID],
        },
    })
}

impl<'s> EmbreeAccel<'s> {
    /// Builds with the default options.
    pub fn build(scene: &'s Scene) -> Result<Self> {
        Self::build_with(scene, BuildOptions::default())
    }

    /// Builds a device and a committed scene over `scene`, sharing its mesh buffers.
    pub fn build_with(scene: &'s Scene, opts: BuildOptions) -> Result<Self> {
        let config = match opts.threads {
            Some(n) => format!("verbose=0,threads={n}"),
            None => "verbose=0".to_string(),
        };
        let device = Device::new(&config)?;
        let faults = Arc::new(FaultSink::default());
        let committed = CommittedScene::build(&device, scene, &faults, opts)?;
        Ok(EmbreeAccel {
            scene: committed,
            source: scene,
            device,
            faults,
        })
    }

    /// A scene of one sphere whose callbacks panic when hit (tests of the FFI boundary).
    #[cfg(test)]
    pub fn panicking_sphere_for_test(sphere: crate::geometry::Sphere) -> Result<EmbreeAccel<'static>> {
        let device = Device::new("verbose=0")?;
        let faults = Arc::new(FaultSink::default());
        let committed = CommittedScene::from_shape(&device, AnalyticShape::PanicForTest(sphere), &faults)?;
        static EMPTY: std::sync::OnceLock<Scene> = std::sync::OnceLock::new();
        Ok(EmbreeAccel {
            scene: committed,
            source: EMPTY.get_or_init(Scene::default),
            device,
            faults,
        })
    }

    /// The device the scene lives on.
    pub fn device(&self) -> &Device {
        &self.device
    }

    /// Traces every ray by a bare `rtcIntersect1` loop (no wrapper, no `Hit` built): the
    /// reference the wrapper's overhead is measured against. `coherent` passes Embree's
    /// `RTC_RAY_QUERY_FLAG_COHERENT` hint. Returns the number of hits.
    pub fn raw_intersect_loop(&self, rays: &[Ray], coherent: bool) -> usize {
        let mut args = sys::RTCIntersectArguments {
            flags: if coherent {
                sys::RTCRayQueryFlags::COHERENT
            } else {
                sys::RTCRayQueryFlags::INCOHERENT
            },
            feature_mask: sys::RTCFeatureFlags::RTC_FEATURE_FLAG_ALL,
            context: std::ptr::null_mut(),
            filter: None,
            intersect: None,
        };
        let mut hits = 0;
        for ray in rays {
            let mut slot = rtc_rayhit(ray, 0.0, f32::INFINITY);
            // SAFETY: the scene is committed and alive; `slot` and `args` are valid for the call
            // (args as rtcInitIntersectArguments would set them, with the chosen flag), and
            // `slot` has room for the fields later Embrees append.
            unsafe { sys::rtcIntersect1(self.scene.raw(), &mut slot.value, &mut args) };
            hits += (slot.value.hit.geomID != INVALID_ID) as usize;
        }
        hits
    }
}

/// An `rtcIntersect8` validity mask (Embree wants it 32-byte aligned).
#[repr(C, align(32))]
struct Valid8([i32; 8]);

impl EmbreeAccel<'_> {
    /// A hit as the native backend reports it. Under an instance (`inst_id` set), Embree names
    /// the instance (the object) in `instID` and gives `Ng` in the prototype's space: the hit
    /// takes the object's id and a world-space normal.
    #[inline]
    fn in_world(&self, hit: Hit, inst_id: u32) -> Hit {
        if inst_id == INVALID_ID {
            return hit;
        }
        let ng = match &self.source.objects[inst_id as usize].shape {
            Shape::Instance(i) => i.normal_to_world(hit.ng),
            _ => hit.ng,
        };
        Hit {
            geom_id: inst_id,
            ng,
            ..hit
        }
    }

    /// Traces up to eight rays as one `rtcIntersect8` packet; lanes past `rays.len()` are off.
    fn packet8(&self, rays: &[Ray], args: &mut sys::RTCIntersectArguments) -> sys::RTCRayHit8 {
        let mut valid = Valid8([0; 8]);
        // SAFETY: RTCRayHit8 is plain old data (floats and integers); all zeroes is a valid value.
        let mut slot: WithInstPrimId<sys::RTCRayHit8, 8> = WithInstPrimId::new(unsafe { std::mem::zeroed() });
        let rh = &mut slot.value;
        for (i, ray) in rays.iter().enumerate().take(8) {
            valid.0[i] = -1;
            let r = &mut rh.ray;
            (r.org_x[i], r.org_y[i], r.org_z[i]) = (ray.origin.x, ray.origin.y, ray.origin.z);
            (r.dir_x[i], r.dir_y[i], r.dir_z[i]) = (ray.dir.x, ray.dir.y, ray.dir.z);
            r.tnear[i] = 0.0;
            r.tfar[i] = f32::INFINITY;
            r.mask[i] = u32::MAX;
            rh.hit.geomID[i] = INVALID_ID;
            rh.hit.instID[0][i] = INVALID_ID;
        }
        // SAFETY: the scene is committed and alive; `valid` and `rh` are live, 32-byte aligned
        // and hold eight lanes (with room after them for `instPrimID`); lanes without a ray are
        // masked out.
        unsafe { sys::rtcIntersect8(valid.0.as_ptr(), self.scene.raw(), rh, args) };
        slot.value
    }

    fn coherent_args() -> sys::RTCIntersectArguments {
        sys::RTCIntersectArguments {
            flags: sys::RTCRayQueryFlags::COHERENT,
            feature_mask: sys::RTCFeatureFlags::RTC_FEATURE_FLAG_ALL,
            context: std::ptr::null_mut(),
            filter: None,
            intersect: None,
        }
    }

    /// Traces the rays eight at a time with `rtcIntersect8` and the coherent flag (consecutive
    /// rays form a packet, so for primary rays in pixel order a packet is a strip of a row).
    /// Returns the hit count.
    pub fn raw_intersect8_loop(&self, rays: &[Ray]) -> usize {
        let mut args = Self::coherent_args();
        rays.chunks(8)
            .map(|p| {
                let rh = self.packet8(p, &mut args);
                (0..p.len()).filter(|&i| rh.hit.geomID[i] != INVALID_ID).count()
            })
            .sum()
    }
}

impl Accel for EmbreeAccel<'_> {
    fn intersect(&self, ray: &Ray, t_min: f32, t_max: f32) -> Option<Hit> {
        let mut slot = rtc_rayhit(ray, t_min, t_max);
        // SAFETY: the scene is committed and alive; `slot` holds a properly aligned RTCRayHit
        // with room after it for the fields later Embrees append; null arguments select
        // Embree's defaults.
        unsafe { sys::rtcIntersect1(self.scene.raw(), &mut slot.value, std::ptr::null_mut()) };
        let rh = &slot.value;
        if rh.hit.geomID == INVALID_ID {
            return None;
        }
        let h = &rh.hit;
        let hit = Hit {
            t: rh.ray.tfar,
            geom_id: h.geomID,
            prim_id: h.primID,
            u: h.u,
            v: h.v,
            ng: Vec3::new(h.Ng_x, h.Ng_y, h.Ng_z),
        };
        Some(self.in_world(hit, h.instID[0]))
    }

    /// Packets of eight (`rtcIntersect8` with the coherent flag): Embree traces neighbouring
    /// primary rays faster together than one by one.
    fn intersect_coherent(&self, rays: &[Ray], out: &mut Vec<Option<Hit>>) {
        let mut args = Self::coherent_args();
        for p in rays.chunks(8) {
            let rh = self.packet8(p, &mut args);
            let h = &rh.hit;
            out.extend((0..p.len()).map(|i| {
                (h.geomID[i] != INVALID_ID).then(|| {
                    let hit = Hit {
                        t: rh.ray.tfar[i],
                        geom_id: h.geomID[i],
                        prim_id: h.primID[i],
                        u: h.u[i],
                        v: h.v[i],
                        ng: Vec3::new(h.Ng_x[i], h.Ng_y[i], h.Ng_z[i]),
                    };
                    self.in_world(hit, h.instID[0][i])
                })
            }));
        }
    }

    fn occluded(&self, ray: &Ray, t_min: f32, t_max: f32) -> bool {
        let mut r = rtc_ray(ray, t_min, t_max);
        // SAFETY: as in `intersect`; `r` is a properly aligned RTCRay.
        unsafe { sys::rtcOccluded1(self.scene.raw(), &mut r, std::ptr::null_mut()) };
        r.tfar == f32::NEG_INFINITY
    }

    /// Packets of eight (`rtcOccluded8` with the coherent flag), as primary rays go: the
    /// shadow rays of neighbouring hits towards one light travel together.
    fn occluded_coherent(&self, rays: &[Ray], t_max: &[f32], out: &mut Vec<bool>) {
        debug_assert_eq!(rays.len(), t_max.len());
        let mut args = sys::RTCOccludedArguments {
            flags: sys::RTCRayQueryFlags::COHERENT,
            feature_mask: sys::RTCFeatureFlags::RTC_FEATURE_FLAG_ALL,
            context: std::ptr::null_mut(),
            filter: None,
            occluded: None,
        };
        for (p, limits) in rays.chunks(8).zip(t_max.chunks(8)) {
            let mut valid = Valid8([0; 8]);
            // SAFETY: RTCRay8 is plain old data (floats and integers); all zeroes is a valid value.
            let mut r: sys::RTCRay8 = unsafe { std::mem::zeroed() };
            for (i, (ray, &t)) in p.iter().zip(limits).enumerate() {
                valid.0[i] = -1;
                (r.org_x[i], r.org_y[i], r.org_z[i]) = (ray.origin.x, ray.origin.y, ray.origin.z);
                (r.dir_x[i], r.dir_y[i], r.dir_z[i]) = (ray.dir.x, ray.dir.y, ray.dir.z);
                r.tfar[i] = t;
                r.mask[i] = u32::MAX;
            }
            // SAFETY: the scene is committed and alive; `valid` and `r` are live and 32-byte
            // aligned (their types say so) and hold eight lanes; lanes without a ray are masked
            // out; `args` is as rtcInitOccludedArguments would set it, with the coherent flag.
            unsafe { sys::rtcOccluded8(valid.0.as_ptr(), self.scene.raw(), &mut r, &mut args) };
            out.extend((0..p.len()).map(|i| r.tfar[i] == f32::NEG_INFINITY));
        }
    }

    fn backend(&self) -> Backend {
        Backend::Embree
    }

    fn memory_bytes(&self) -> usize {
        self.device.allocated_bytes()
    }

    fn prepare_thread(&self) {
        sys::set_flush_denormals();
    }

    fn take_fault(&self) -> Option<String> {
        self.faults.take()
    }
}
