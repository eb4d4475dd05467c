//! The one record of a ray's hit that shading, AOVs (and texture lookups and alpha tests)
//! read, built in one place from what the backend returned. See docs/ARCHITECTURE.md, "Hits".

use super::differentials::{surface_change, SurfaceChange};
use crate::geometry::{Differential, ErrorBoundedPoint, Hit, Ray};
use crate::scene::{Footprint, Material, Mesh, Scene, Shape};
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
    /// The second set of texture coordinates (glTF's `TEXCOORD_1`), `uv` where there is none.
    pub uv1: Vec2,
    /// Whether the ray arrived on the outside (the side the stored normal points to).
    pub front: bool,
    /// The object's material.
    pub material: &'a Material,
    /// What one pixel covers of the surface here, for the material's lookups (a point when
    /// the ray came without differentials).
    pub footprint: Footprint,
    /// How the point and the shading normal (oriented as `ns`) change from pixel to pixel,
    /// when the ray came with differentials.
    pub change: Option<SurfaceChange>,
}

impl<'a> SurfacePoint<'a> {
    /// The surface record of `hit`, which `ray` found in `scene`, with no footprint.
    pub fn new(scene: &'a Scene, ray: &Ray, hit: &Hit) -> Self {
        Self::with_differential(scene, ray, hit, None)
    }

    /// The surface record of `hit`, which `ray` (with differential `d`, if any) found.
    pub fn with_differential(scene: &'a Scene, ray: &Ray, hit: &Hit, d: Option<&Differential>) -> Self {
        let at = scene.hit_point(ray, hit);
        let p = at.p;
        let unit_ng = hit.normal();
        let material = scene.material(hit.geom_id);
        let Shading {
            mut normal,
            uv,
            uv1,
            tangent,
        } = outward_shading(scene, p, hit);
        // Only what is filtered, or carries differentials on, needs the footprint.
        let d = d.filter(|_| material.uses_footprint());
        let mut change = d.and_then(|d| surface_change(scene, hit, p, unit_ng, normal, d));
        let footprint = match &change {
            Some(c) => Footprint {
                p,
                dpdx: c.dpdx,
                dpdy: c.dpdy,
                uv: [uv, uv1],
                duvdx: c.duvdx,
                duvdy: c.duvdy,
                filter: scene.settings.texture_filter,
            },
            None => Footprint {
                filter: scene.settings.texture_filter,
                ..Footprint::point(p, [uv, uv1])
            },
        };
        let outward = normal;
        if let (Some(map), Some((t, sign))) = (&material.maps.normal, tangent) {
            normal = normal_mapped(map.at(&footprint, &scene.images), normal, t, sign, unit_ng);
        }
        if let Some(bump) = &material.maps.bump {
            if let Some((dpdu, dpdv)) = scene.uv_frame(hit.geom_id, hit.prim_id, bump.texture.set as usize) {
                let ng = if unit_ng.dot(normal) < 0.0 { -unit_ng } else { unit_ng };
                normal = keep_above(bump.bumped(normal, dpdu, dpdv, &footprint, &scene.images), ng);
            }
        }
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
        // The normal's change, turned as `ns` was (none where `ns` fell back to `ng`).
        if let Some(c) = change.as_mut() {
            let sign = if ns == ng && outward.dot(ng).abs() < 1.0 - 1e-6 {
                0.0
            } else {
                ns.dot(outward).signum()
            };
            (c.dndx, c.dndy) = (c.dndx * sign, c.dndy * sign);
        }
        SurfacePoint {
            p,
            at,
            ng,
            ns,
            normal,
            uv,
            uv1,
            front,
            material,
            footprint,
            change,
        }
    }

    /// The origin of a ray leaving the surface in direction `w` (a secondary ray's; shadow
    /// rays towards lights on the viewer's side start at [`Scene::shadow_point`] instead).
    #[inline]
    pub fn spawn(&self, w: Vec3) -> Vec3 {
        self.at.spawn(self.ng, w)
    }
}

/// What the geometry gives a hit for shading: its outward unit shading normal, its texture
/// coordinates, and (on meshes with tangents) its world tangent and bitangent sign.
struct Shading {
    normal: Vec3,
    uv: Vec2,
    uv1: Vec2,
    tangent: Option<(Vec3, f32)>,
}

/// The normal a tangent-space normal `n` (from a normal map) gives on a surface of unit
/// outward normal `normal`, tangent `t` and bitangent sign `sign` (glTF: `B = sign · N × T`).
/// It is kept a little above the geometric surface (`ng`, either side), so a strong map never
/// turns a shading normal away from the side it shades: no black facets.
fn normal_mapped(n: Vec3, normal: Vec3, t: Vec3, sign: f32, ng: Vec3) -> Vec3 {
    let t = (t - normal * normal.dot(t)).normalize_or_zero();
    if t == Vec3::ZERO || !n.is_finite() {
        return normal;
    }
    let b = normal.cross(t) * sign;
    let m = (t * n.x + b * n.y + normal * n.z).normalize_or_zero();
    if m == Vec3::ZERO {
        return normal;
    }
    let ng = if ng.dot(normal) < 0.0 { -ng } else { ng };
    keep_above(m, ng)
}

/// `m` tilted back just above the surface of geometric normal `ng` (on `m`'s side of it) if
/// it lies below or along it: a mapped normal never shades a facet black.
fn keep_above(mut m: Vec3, ng: Vec3) -> Vec3 {
    const MIN_COS: f32 = 0.05;
    let d = m.dot(ng);
    if d < MIN_COS {
        m = (m + (MIN_COS - d) * ng).normalize();
    }
    m
}

/// The outward unit shading normal at `p`, the texture coordinates and the tangent of the hit.
fn outward_shading(scene: &Scene, p: Vec3, hit: &Hit) -> Shading {
    let barycentric = Vec2::new(hit.u, hit.v);
    let interpolated = |m: &Mesh| {
        let uv = m.uv_at(hit.prim_id, hit.u, hit.v);
        let uv1 = m.uv_set_at(1, hit.prim_id, hit.u, hit.v);
        let tangent = m.has_tangents().then(|| m.tangent_at(hit.prim_id, hit.u, hit.v));
        if !m.has_normals() {
            return (None, uv, uv1, tangent);
        }
        let [a, b, c] = m.tri(hit.prim_id);
        let w = [1.0 - hit.u - hit.v, hit.u, hit.v];
        (
            Some(m.normal(a) * w[0] + m.normal(b) * w[1] + m.normal(c) * w[2]),
            uv,
            uv1,
            tangent,
        )
    };
    // The hit's `ng` is in world space already (the backends map instanced normals back).
    let or_geometric = |n: Option<Vec3>| match n.map(Vec3::normalize_or_zero) {
        Some(n) if n != Vec3::ZERO => n,
        _ => hit.normal(),
    };
    let plain = |normal: Vec3| Shading {
        normal,
        uv: barycentric,
        uv1: barycentric,
        tangent: None,
    };
    match &scene.objects[hit.geom_id as usize].shape {
        Shape::Mesh(m) => {
            let (n, uv, uv1, tangent) = interpolated(m);
            Shading {
                normal: or_geometric(n),
                uv,
                uv1,
                tangent,
            }
        }
        Shape::Instance(i) => {
            let (n, uv, uv1, tangent) = interpolated(&scene.prototype(i).mesh);
            // A mirroring placement turns the bitangent's handedness over (as `Mesh::transform`).
            let mirrors = i.to_world.matrix3.determinant() < 0.0;
            let tangent = tangent.map(|(t, s)| (i.to_world.transform_vector3(t), if mirrors { -s } else { s }));
            Shading {
                normal: or_geometric(n.map(|n| i.normal_to_world(n))),
                uv,
                uv1,
                tangent,
            }
        }
        Shape::Sphere(s) => plain(s.normal_at(p)),
        Shape::Plane(_) => plain(hit.normal()),
    }
}
