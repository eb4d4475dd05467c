//! An owned, committed Embree scene built from a `scene::Scene`: triangle meshes share the
//! scene's buffers (no copies), spheres and planes are user geometry, and each prototype of
//! instanced meshes is a scene of its own, placed by instance geometries
//! (docs/ARCHITECTURE.md, "Instancing").

use super::alpha_filter::{alpha_filter, MaskedGeometry};
use super::device::Device;
use super::sys::{
    self, RTCBufferType, RTCBuildQuality, RTCFormat, RTCGeometry, RTCGeometryType, RTCScene, RTCSceneFlags,
};
use super::user_geometry::{self, AnalyticShape, FaultSink, UserGeometry};
use crate::error::{Error, Result};
use crate::scene::{Mesh, Scene, Shape};
use std::ffi::c_void;
use std::marker::PhantomData;
use std::sync::Arc;

/// How the scene is built. `ROBUST` makes Embree's triangle test watertight, like ours.
#[derive(Clone, Copy, Debug)]
pub struct BuildOptions {
    /// `RTC_BUILD_QUALITY_*`.
    pub quality: RTCBuildQuality,
    /// `RTC_SCENE_FLAG_*` (robust always; compact on request).
    pub flags: RTCSceneFlags,
    /// Embree's worker threads (`None`: every core).
    pub threads: Option<usize>,
}

impl Default for BuildOptions {
    fn default() -> Self {
        Self {
            quality: RTCBuildQuality::MEDIUM,
            flags: RTCSceneFlags::ROBUST,
            threads: None,
        }
    }
}

impl BuildOptions {
    /// The Embree part of a backend-neutral build configuration, for a scene of `triangles`
    /// stored triangles.
    pub fn from_config(c: &crate::accel::BuildConfig, triangles: usize) -> Self {
        use crate::accel::Quality;
        let quality = match c.quality {
            Quality::Low => RTCBuildQuality::LOW,
            Quality::Medium => RTCBuildQuality::MEDIUM,
            Quality::High => RTCBuildQuality::HIGH,
        };
        let flags = if c.compact.applies(triangles) {
            RTCSceneFlags(RTCSceneFlags::ROBUST.0 | RTCSceneFlags::COMPACT.0)
        } else {
            RTCSceneFlags::ROBUST
        };
        BuildOptions {
            quality,
            flags,
            threads: c.threads,
        }
    }
}

/// A committed scene. Borrows the `Scene` whose buffers it shares, so they cannot move or be
/// freed while Embree may read them.
pub struct CommittedScene<'s> {
    raw: RTCScene,
    // The user pointers Embree holds point into these boxes, so each needs its own stable
    // heap address (a Vec<UserGeometry> would move them when it grows). Dropped after `raw`.
    #[allow(clippy::vec_box)]
    _user: Vec<Box<UserGeometry>>,
    #[allow(clippy::vec_box)]
    _masked: Vec<Box<MaskedGeometry<'s>>>,
    /// The prototypes' committed scenes (released after `raw`, whose instances use them).
    prototypes: Vec<RTCScene>,
    _shared: PhantomData<&'s Scene>,
}

// SAFETY: a committed Embree scene is immutable and safe to query from many threads; the user
// geometry it points to is only read (its FaultSink is a Mutex).
unsafe impl Send for CommittedScene<'_> {}
// SAFETY: as above.
unsafe impl Sync for CommittedScene<'_> {}

/// A geometry handle released on drop (after being attached, the scene holds its own reference).
struct GeometryHandle(RTCGeometry);

impl Drop for GeometryHandle {
    fn drop(&mut self) {
        // SAFETY: we own one reference to this geometry.
        unsafe { sys::rtcReleaseGeometry(self.0) };
    }
}

impl<'s> CommittedScene<'s> {
    /// Attaches every object of `scene` (meshes shared, analytic shapes as user geometry) and commits.
    pub fn build(device: &Device, scene: &'s Scene, faults: &Arc<FaultSink>, opts: BuildOptions) -> Result<Self> {
        // SAFETY: `device` is live.
        let raw = unsafe { sys::rtcNewScene(device.raw()) };
        if raw.is_null() {
            device.check("rtcNewScene")?;
            return Err(Error::Embree("rtcNewScene returned null".into()));
        }
        let mut me = CommittedScene {
            raw,
            _user: Vec::new(),
            _masked: Vec::new(),
            prototypes: Vec::new(),
            _shared: PhantomData,
        };
        // SAFETY: `raw` is a live scene, not yet committed.
        unsafe {
            sys::rtcSetSceneFlags(raw, opts.flags);
            sys::rtcSetSceneBuildQuality(raw, opts.quality);
        }
        // A prototype takes the alpha test when any of its instances' materials has a mask.
        let mut masked = vec![false; scene.prototypes.len()];
        for (gid, object) in scene.objects.iter().enumerate() {
            if let Shape::Instance(i) = &object.shape {
                masked[i.prototype as usize] |= scene.is_masked(gid as u32);
            }
        }
        for (prototype, masked) in scene.prototypes.iter().zip(masked) {
            me.prototype_scene(device, &prototype.mesh, masked, scene, faults, opts)?;
        }
        for (gid, object) in scene.objects.iter().enumerate() {
            let geom_id = gid as u32;
            let geom = match &object.shape {
                Shape::Mesh(m) => {
                    let geom = me.triangle_mesh(device, m, opts)?;
                    if scene.is_masked(geom_id) {
                        me.mask(device, &geom, scene, Some(geom_id), faults)?;
                    }
                    // SAFETY: the geometry is live and not yet attached.
                    unsafe { sys::rtcCommitGeometry(geom.0) };
                    device.check("triangle mesh")?;
                    geom
                }
                Shape::Instance(i) => me.instance(device, me.prototypes[i.prototype as usize], &i.to_world)?,
                Shape::Sphere(s) => me.user_geometry(device, AnalyticShape::Sphere(*s), geom_id, faults)?,
                Shape::Plane(p) => me.user_geometry(device, AnalyticShape::Plane(*p), geom_id, faults)?,
            };
            me.attach(device, geom, geom_id)?;
        }
        // SAFETY: every attached geometry is committed and its buffers outlive `'s`.
        unsafe { sys::rtcCommitScene(raw) };
        device.check("rtcCommitScene")?;
        Ok(me)
    }

    /// A scene holding one user-geometry shape (used by tests to provoke callback faults).
    #[cfg(test)]
    pub fn from_shape(
        device: &Device,
        shape: AnalyticShape,
        faults: &Arc<FaultSink>,
    ) -> Result<CommittedScene<'static>> {
        // SAFETY: `device` is live.
        let raw = unsafe { sys::rtcNewScene(device.raw()) };
        device.check("rtcNewScene")?;
        let mut me = CommittedScene {
            raw,
            _user: Vec::new(),
            _masked: Vec::new(),
            prototypes: Vec::new(),
            _shared: PhantomData,
        };
        let geom = me.user_geometry(device, shape, 0, faults)?;
        me.attach(device, geom, 0)?;
        // SAFETY: the geometry is committed; its user data lives in `me`.
        unsafe { sys::rtcCommitScene(raw) };
        device.check("rtcCommitScene")?;
        Ok(me)
    }

    /// The raw handle, for the calls this folder makes.
    pub fn raw(&self) -> RTCScene {
        self.raw
    }

    fn attach(&mut self, device: &Device, geom: GeometryHandle, id: u32) -> Result<()> {
        // SAFETY: both handles are live; ids are unique (indices of scene objects).
        unsafe { sys::rtcAttachGeometryByID(self.raw, geom.0, id) };
        device.check("rtcAttachGeometryByID")
    }

    fn triangle_mesh(&mut self, device: &Device, mesh: &'s Mesh, opts: BuildOptions) -> Result<GeometryHandle> {
        // SAFETY: `device` is live.
        let geom = GeometryHandle(unsafe { sys::rtcNewGeometry(device.raw(), RTCGeometryType::TRIANGLE) });
        device.check("rtcNewGeometry(TRIANGLE)")?;
        let verts = mesh.positions_padded();
        let indices = mesh.indices_flat();
        // SAFETY: the buffers are borrowed for `'s`, which outlives this scene (PhantomData),
        // so they stay alive and unmoved while Embree reads them. The vertex array has one
        // float of padding after the last vertex for Embree's 16-byte loads; strides and
        // counts match the arrays' layouts ([f32; 3] and [u32; 3], 12 bytes each).
        unsafe {
            sys::rtcSetGeometryBuildQuality(geom.0, opts.quality);
            sys::rtcSetSharedGeometryBuffer(
                geom.0,
                RTCBufferType::VERTEX,
                0,
                RTCFormat::FLOAT3,
                verts.as_ptr() as *const c_void,
                0,
                12,
                mesh.vertex_count(),
            );
            sys::rtcSetSharedGeometryBuffer(
                geom.0,
                RTCBufferType::INDEX,
                0,
                RTCFormat::UINT3,
                indices.as_ptr() as *const c_void,
                0,
                12,
                mesh.triangle_count(),
            );
        }
        device.check("triangle mesh buffers")?;
        Ok(geom)
    }

    /// Commits a scene holding a prototype's mesh (geometry 0), for instances to place, and
    /// keeps it in `prototypes`.
    fn prototype_scene(
        &mut self,
        device: &Device,
        mesh: &'s Mesh,
        masked: bool,
        scene: &'s Scene,
        faults: &Arc<FaultSink>,
        opts: BuildOptions,
    ) -> Result<()> {
        // SAFETY: `device` is live.
        let raw = unsafe { sys::rtcNewScene(device.raw()) };
        if raw.is_null() {
            device.check("rtcNewScene")?;
            return Err(Error::Embree("rtcNewScene returned null".into()));
        }
        // Kept at once, so that it is released (in `drop`) whatever fails below.
        self.prototypes.push(raw);
        // SAFETY: `raw` is a live scene, not yet committed.
        unsafe {
            sys::rtcSetSceneFlags(raw, opts.flags);
            sys::rtcSetSceneBuildQuality(raw, opts.quality);
        }
        let geom = self.triangle_mesh(device, mesh, opts)?;
        if masked {
            self.mask(device, &geom, scene, None, faults)?;
        }
        // SAFETY: the geometry is live and not yet attached; `raw` is live.
        unsafe {
            sys::rtcCommitGeometry(geom.0);
            sys::rtcAttachGeometryByID(raw, geom.0, 0);
        }
        device.check("prototype mesh")?;
        // SAFETY: the one geometry is committed and its buffers outlive `'s`.
        unsafe { sys::rtcCommitScene(raw) };
        device.check("rtcCommitScene (prototype)")
    }

    /// An instance geometry placing a committed prototype scene by `to_world`.
    fn instance(&mut self, device: &Device, prototype: RTCScene, to_world: &glam::Affine3A) -> Result<GeometryHandle> {
        // SAFETY: `device` is live.
        let geom = GeometryHandle(unsafe { sys::rtcNewGeometry(device.raw(), RTCGeometryType::INSTANCE) });
        device.check("rtcNewGeometry(INSTANCE)")?;
        // Column-major 3x4: the three axes, then the translation.
        let m = to_world.matrix3;
        let xfm: [f32; 12] = [
            m.x_axis.x,
            m.x_axis.y,
            m.x_axis.z,
            m.y_axis.x,
            m.y_axis.y,
            m.y_axis.z,
            m.z_axis.x,
            m.z_axis.y,
            m.z_axis.z,
            to_world.translation.x,
            to_world.translation.y,
            to_world.translation.z,
        ];
        // SAFETY: the geometry and the prototype scene are live and the scene is committed
        // (it lives in `prototypes` until after this scene is released); Embree copies the
        // twelve floats of the transform, read from a live array of that size.
        unsafe {
            sys::rtcSetGeometryInstancedScene(geom.0, prototype);
            sys::rtcSetGeometryTransform(
                geom.0,
                0,
                RTCFormat::FLOAT3X4_COLUMN_MAJOR,
                xfm.as_ptr() as *const c_void,
            );
            sys::rtcCommitGeometry(geom.0);
        }
        device.check("instance")?;
        Ok(geom)
    }

    /// Gives a mesh geometry (not yet committed) the alpha test of its material's mask
    /// (`geom_id`: the object it is, `None` for a prototype's).
    fn mask(
        &mut self,
        device: &Device,
        geom: &GeometryHandle,
        scene: &'s Scene,
        geom_id: Option<u32>,
        faults: &Arc<FaultSink>,
    ) -> Result<()> {
        let data = Box::new(MaskedGeometry {
            scene,
            geom_id,
            faults: Arc::clone(faults),
        });
        let user = &*data as *const MaskedGeometry as *mut c_void;
        self._masked.push(data);
        // SAFETY: the geometry is live; `user` points into a Box owned by this scene, which
        // outlives every query; the filters only read it (and `scene`, borrowed for `'s`).
        unsafe {
            sys::rtcSetGeometryUserData(geom.0, user);
            sys::rtcSetGeometryIntersectFilterFunction(geom.0, Some(alpha_filter));
            sys::rtcSetGeometryOccludedFilterFunction(geom.0, Some(alpha_filter));
        }
        device.check("alpha filter")
    }

    fn user_geometry(
        &mut self,
        device: &Device,
        shape: AnalyticShape,
        geom_id: u32,
        faults: &Arc<FaultSink>,
    ) -> Result<GeometryHandle> {
        let data = Box::new(UserGeometry {
            shape,
            geom_id,
            faults: Arc::clone(faults),
        });
        let user = &*data as *const UserGeometry as *mut c_void;
        self._user.push(data);
        // SAFETY: `device` is live.
        let geom = GeometryHandle(unsafe { sys::rtcNewGeometry(device.raw(), RTCGeometryType::USER) });
        device.check("rtcNewGeometry(USER)")?;
        // SAFETY: `user` points into a Box owned by this scene, which outlives the geometry's
        // use; the callbacks only borrow it. One primitive per geometry.
        unsafe {
            sys::rtcSetGeometryUserPrimitiveCount(geom.0, 1);
            sys::rtcSetGeometryUserData(geom.0, user);
            sys::rtcSetGeometryBoundsFunction(geom.0, Some(user_geometry::bounds), user);
            sys::rtcSetGeometryIntersectFunction(geom.0, Some(user_geometry::intersect));
            sys::rtcSetGeometryOccludedFunction(geom.0, Some(user_geometry::occluded));
            sys::rtcCommitGeometry(geom.0);
        }
        device.check("user geometry")?;
        Ok(geom)
    }
}

impl Drop for CommittedScene<'_> {
    fn drop(&mut self) {
        // SAFETY: we own the scene's reference; it releases its geometries. Then the
        // prototypes' scenes, which its instances used, each ours to release once.
        unsafe {
            sys::rtcReleaseScene(self.raw);
            for &p in &self.prototypes {
                sys::rtcReleaseScene(p);
            }
        }
    }
}
