//! The one record of a ray's hit that shading, AOVs (and texture lookups and alpha tests)
//! read, built in one place from what the backend returned. See docs/ARCHITECTURE.md, "Hits".

use crate::geometry::{ErrorBoundedPoint, Hit, Ray};
use crate::scene::{Material, Mesh, Scene, Shape};
use glam::{Vec2, Vec3};

/// A hit point with its shading frame.
#[derive(Clone, Copy, Debug)]
pub struct SurfacePoint<'a> {
    /// The hit point.
    pub p: Vec3,
    /// The hit point with its rounding-error bound, from which secondary rays leave.
    pub at: ErrorBoundedPoint,
    /// Unit geometric normal, facing the side the ray came from.
    pub ng: Vec3,
    /// Unit shading normal (interpolated `vn` where the mesh has them), facing the side the ray
    /// came from and never facing away from the viewer.
    pub ns: Vec3,
    /// The outward shading normal as the geometry gives it, before it is turned towards the
    /// ray (what the normal AOV records).
    pub normal: Vec3,
    /// Texture coordinates: interpolated `vt` where the mesh has them, else the barycentric
    /// `(u, v)` of the hit (zero on analytic shapes).
    pub uv: Vec2,
    /// Whether the ray arrived on the outside (the side the stored normal points to).
    pub front: bool,
    /// The object's material.
    pub material: &'a Material,
}

impl<'a> SurfacePoint<'a> {
    /// The surface record of `hit`, which `ray` found in `scene`.
    pub fn new(scene: &'a Scene, ray: &Ray, hit: &Hit) -> Self {
        let at = scene.hit_point(ray, hit);
        let p = at.p;
        let unit_ng = hit.normal();
        let (normal, uv) = outward_shading_normal_and_uv(scene, p, hit);
        let front = unit_ng.dot(ray.dir) < 0.0;
        let ng = if front { unit_ng } else { -unit_ng };
        let mut ns = normal;
        if ns.dot(unit_ng) < 0.0 {
            ns = -ns; // a `vn` pointing against the winding: trust the winding
        }
        if !front {
            ns = -ns;
        }
        // A shading normal that faces away from the viewer would send rays through the surface.
        if ns.dot(-ray.dir) <= 0.0 {
            ns = ng;
        }
        SurfacePoint {
            p,
            at,
            ng,
            ns,
            normal,
            uv,
            front,
            material: scene.material(hit.geom_id),
        }
    }

    /// The origin of a ray leaving the surface in direction `w` (a secondary ray's; shadow
    /// rays towards lights on the viewer's side start at [`Scene::shadow_point`] instead).
    #[inline]
    pub fn spawn(&self, w: Vec3) -> Vec3 {
        self.at.spawn(self.ng, w)
    }
}

/// The outward unit shading normal at `p` and the texture coordinates of the hit.
fn outward_shading_normal_and_uv(scene: &Scene, p: Vec3, hit: &Hit) -> (Vec3, Vec2) {
    let barycentric = Vec2::new(hit.u, hit.v);
    let interpolated = |m: &Mesh| {
        let uv = m.uv_at(hit.prim_id, hit.u, hit.v);
        if !m.has_normals() {
            return (None, uv);
        }
        let [a, b, c] = m.tri(hit.prim_id);
        let w = [1.0 - hit.u - hit.v, hit.u, hit.v];
        (Some(m.normal(a) * w[0] + m.normal(b) * w[1] + m.normal(c) * w[2]), uv)
    };
    // The hit's `ng` is in world space already (the backends map instanced normals back).
    let or_geometric = |n: Option<Vec3>| match n.map(Vec3::normalize_or_zero) {
        Some(n) if n != Vec3::ZERO => n,
        _ => hit.normal(),
    };
    match &scene.objects[hit.geom_id as usize].shape {
        Shape::Mesh(m) => {
            let (n, uv) = interpolated(m);
            (or_geometric(n), uv)
        }
        Shape::Instance(i) => {
            let (n, uv) = interpolated(&scene.prototype(i).mesh);
            (or_geometric(n.map(|n| i.normal_to_world(n))), uv)
        }
        Shape::Sphere(s) => (s.normal_at(p), barycentric),
        Shape::Plane(_) => (hit.normal(), barycentric),
    }
}
