//! Where a ray hit, with a bound on the point's rounding error (docs/ARCHITECTURE.md, "Spawning
//! rays"). Computed from the scene by ids, not by the backend, so Embree's hits and the native
//! BVH's get the same points and their secondary rays start at the same origins.

use super::{Mesh, Scene, Shape};
use crate::geometry::{gamma, ErrorBoundedPoint, Hit, Ray};
use glam::Vec3;

impl Scene {
    /// The point `hit` found on `ray`, with its error bound: for a triangle the barycentric
    /// sum of its corners (mapped to the world for an instance), for a sphere or a plane the
    /// ray's point moved onto the surface. None of them depends on the error in `hit.t`, which
    /// grows with the ray's length rather than with the point's magnitude.
    pub fn hit_point(&self, ray: &Ray, hit: &Hit) -> ErrorBoundedPoint {
        match &self.objects[hit.geom_id as usize].shape {
            Shape::Mesh(m) => on_mesh(m, hit),
            Shape::Instance(i) => on_mesh(&self.prototype(i).mesh, hit).transformed(&i.to_world),
            Shape::Sphere(s) => s.surface_point(ray.at(hit.t)),
            Shape::Plane(p) => p.surface_point(ray.at(hit.t)),
        }
    }

    /// Where shadow rays from a smooth-shaded triangle's point start, so that a low-poly mesh's
    /// shading normals do not end its light in a jagged *shadow terminator*: the point raised
    /// onto the curved surface the vertex normals imply (Hanika, "Hacking the Shadow
    /// Terminator", Ray Tracing Gems II ch. 4). Each corner's tangent plane (its normal turned
    /// to the side `outside` says the ray is on) takes the point up to it where the point lies
    /// below it; the barycentric mean of those points is the origin. Flat triangles, concave
    /// spots and analytic shapes keep `at`. `outside`: whether the ray arrived on the side the
    /// triangle's winding faces.
    pub fn shadow_point(&self, hit: &Hit, at: ErrorBoundedPoint, outside: bool) -> ErrorBoundedPoint {
        let raised = match &self.objects[hit.geom_id as usize].shape {
            Shape::Mesh(m) => raised(m, hit, on_mesh(m, hit), outside),
            Shape::Instance(i) => {
                let mesh = &self.prototype(i).mesh;
                raised(mesh, hit, on_mesh(mesh, hit), outside).map(|p| p.transformed(&i.to_world))
            }
            _ => None,
        };
        raised.unwrap_or(at)
    }
}

fn barycentrics(hit: &Hit) -> [f32; 3] {
    [1.0 - hit.u - hit.v, hit.u, hit.v]
}

fn on_mesh(m: &Mesh, hit: &Hit) -> ErrorBoundedPoint {
    ErrorBoundedPoint::on_triangle(m.triangle(hit.prim_id), barycentrics(hit))
}

/// Hanika's raised point in the mesh's own space, or `None` where it would not move.
fn raised(m: &Mesh, hit: &Hit, at: ErrorBoundedPoint, outside: bool) -> Option<ErrorBoundedPoint> {
    if !m.has_normals() {
        return None;
    }
    let corners = m.triangle(hit.prim_id);
    let ids = m.tri(hit.prim_id);
    let b = barycentrics(hit);
    let winding = (corners[1] - corners[0]).cross(corners[2] - corners[0]);
    let side = if outside { winding } else { -winding };
    let mut lift = Vec3::ZERO;
    let mut reach = Vec3::ZERO;
    for k in 0..3 {
        let n = m.normal(ids[k]).normalize_or_zero();
        let n = if n.dot(side) < 0.0 { -n } else { n };
        let below = (at.p - corners[k]).dot(n).min(0.0);
        lift -= b[k] * below * n;
        reach += b[k].abs() * (at.p.abs() + corners[k].abs());
    }
    if lift == Vec3::ZERO || !lift.is_finite() {
        return None;
    }
    let p = at.p + lift;
    // The lift is a few products of differences of points: its rounding is a few ulps of the
    // points' magnitudes, which the barycentric sum of |p − corner| bounds.
    Some(ErrorBoundedPoint {
        p,
        error: at.error + gamma(8) * reach + gamma(2) * (lift.abs() + p.abs()),
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scene::Object;

    fn one_triangle(normals: Vec<f32>) -> Scene {
        let positions = vec![0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0, 0.0];
        let (mesh, _) = Mesh::new("t", positions, normals, vec![0, 1, 2]).unwrap();
        Scene {
            objects: vec![Object {
                shape: Shape::Mesh(mesh),
                material: 0,
            }],
            ..Default::default()
        }
    }

    fn hit_at_centroid() -> Hit {
        Hit {
            t: 1.0,
            geom_id: 0,
            prim_id: 0,
            u: 1.0 / 3.0,
            v: 1.0 / 3.0,
            ng: Vec3::Z,
        }
    }

    /// Normals bent outward (a low-poly sphere's) raise the shadow origin above the flat
    /// triangle, towards the curved surface they imply; from the other side it is concave.
    #[test]
    fn bent_normals_raise_the_shadow_origin_and_flat_ones_do_not() {
        let centre = Vec3::new(1.0 / 3.0, 1.0 / 3.0, -1.0);
        let bent: Vec<f32> = [Vec3::ZERO, Vec3::X, Vec3::Y]
            .iter()
            .flat_map(|&p| (p - centre).normalize().to_array())
            .collect();
        let scene = one_triangle(bent);
        let hit = hit_at_centroid();
        let ray = Ray::new(Vec3::new(1.0 / 3.0, 1.0 / 3.0, 1.0), -Vec3::Z);
        let at = scene.hit_point(&ray, &hit);
        assert!(at.p.z.abs() <= at.error.z, "on the triangle: {at:?}");
        let raised = scene.shadow_point(&hit, at, true);
        // Hanika's quadratic patch through these corners lies 0.298 above the centroid (each
        // corner's tangent-plane lift, 0.18, 0.36 and 0.36, averaged), still over the triangle.
        assert!((raised.p.z - 0.298).abs() < 1e-3, "{raised:?}");
        assert!(
            raised.p.x > 0.0 && raised.p.y > 0.0 && raised.p.x + raised.p.y < 1.0,
            "{raised:?}"
        );
        // Seen from below the same patch is concave: the point stays where it is.
        assert_eq!(scene.shadow_point(&hit, at, false), at);
        // Flat shading normals, or none: the hit point itself.
        let flat = one_triangle([Vec3::Z; 3].iter().flat_map(|n| n.to_array()).collect());
        assert_eq!(flat.shadow_point(&hit, at, true), at);
        let bare = one_triangle(Vec::new());
        assert_eq!(bare.shadow_point(&hit, at, true), at);
    }
}
