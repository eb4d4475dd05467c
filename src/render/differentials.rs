//! Ray differentials at a hit and beyond it (Igehy, "Tracing Ray Differentials", SIGGRAPH
//! 1999; pbrt-v4 §10.1): the neighbouring rays met on the surface's tangent plane give how the
//! point, the texture coordinates and the shading normal change from one pixel to the next;
//! mirror reflection and Snell refraction carry them on, so what a mirror or a glass shows is
//! filtered too (docs/ARCHITECTURE.md, "Texture filtering").

use crate::geometry::{Differential, Hit, Ray};
use crate::scene::{Mesh, Scene, Shape};
use glam::{Vec2, Vec3};

/// How a hit changes from one pixel to the next, across (`x`) and down (`y`) the image.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct SurfaceChange {
    /// Of the point.
    pub dpdx: Vec3,
    /// See `dpdx`.
    pub dpdy: Vec3,
    /// Of both texture coordinate sets.
    pub duvdx: [Vec2; 2],
    /// See `duvdx`.
    pub duvdy: [Vec2; 2],
    /// Of the unit outward shading normal (before any normal map).
    pub dndx: Vec3,
    /// See `dndx`.
    pub dndy: Vec3,
}

/// How `hit` (at `p`, unit geometric normal `ng`, unit outward shading normal `normal`) changes
/// between the rays of `d`; `None` where a neighbouring ray misses the tangent plane.
pub fn surface_change(
    scene: &Scene,
    hit: &Hit,
    p: Vec3,
    ng: Vec3,
    normal: Vec3,
    d: &Differential,
) -> Option<SurfaceChange> {
    let on_plane = |r: &Ray| {
        let t = ng.dot(p - r.origin) / ng.dot(r.dir);
        let q = r.at(t) - p;
        q.is_finite().then_some(q)
    };
    let (dpdx, dpdy) = (on_plane(&d.rx)?, on_plane(&d.ry)?);
    let mut c = SurfaceChange {
        dpdx,
        dpdy,
        ..Default::default()
    };
    match &scene.objects[hit.geom_id as usize].shape {
        Shape::Mesh(m) => mesh_change(m, hit, normal, &mut c, |v| v, |n| n),
        Shape::Instance(i) => {
            let mesh = &scene.prototype(i).mesh;
            let to_object = |v: Vec3| i.to_object.transform_vector3(v);
            let to_world = |n: Vec3| i.normal_to_world * n;
            mesh_change(mesh, hit, normal, &mut c, to_object, to_world)
        }
        Shape::Sphere(s) => {
            // n = (p − c)/r: the normal turns with the point.
            let turn = |dp: Vec3| (dp - normal * normal.dot(dp)) / s.radius;
            (c.dndx, c.dndy) = (turn(dpdx), turn(dpdy));
        }
        Shape::Plane(_) => {}
    }
    let finite = c.duvdx.iter().chain(&c.duvdy).all(|v| v.is_finite()) && c.dndx.is_finite() && c.dndy.is_finite();
    finite.then_some(c)
}

/// The texture and normal changes on a triangle of `m`, whose space world vectors reach by
/// `to_object` and whose normals leave by `to_world`: the displacements' barycentric
/// coordinates, then the vertices' values along them (both are linear on a triangle).
fn mesh_change(
    m: &Mesh,
    hit: &Hit,
    normal: Vec3,
    c: &mut SurfaceChange,
    to_object: impl Fn(Vec3) -> Vec3,
    to_world: impl Fn(Vec3) -> Vec3,
) {
    let [p0, p1, p2] = m.triangle(hit.prim_id);
    let (e1, e2) = (p1 - p0, p2 - p0);
    let (a, b, cc) = (e1.dot(e1), e1.dot(e2), e2.dot(e2));
    let det = a * cc - b * b;
    if det.is_nan() || det <= 0.0 {
        return;
    }
    // Least squares for dp = du e1 + dv e2 (exact for a dp in the triangle's plane).
    let barycentric = |dp: Vec3| {
        let dp = to_object(dp);
        let (r1, r2) = (e1.dot(dp), e2.dot(dp));
        Vec2::new(cc * r1 - b * r2, a * r2 - b * r1) / det
    };
    let (bx, by) = (barycentric(c.dpdx), barycentric(c.dpdy));
    // Set 1 is set 0 where the mesh has no second set: its changes are the same.
    let sets = if m.has_second_uvs() { 2 } else { 1 };
    for set in 0..sets {
        let origin = m.uv_set_at(set, hit.prim_id, 0.0, 0.0);
        let du = m.uv_set_at(set, hit.prim_id, 1.0, 0.0) - origin;
        let dv = m.uv_set_at(set, hit.prim_id, 0.0, 1.0) - origin;
        c.duvdx[set] = du * bx.x + dv * bx.y;
        c.duvdy[set] = du * by.x + dv * by.y;
    }
    if sets == 1 {
        (c.duvdx[1], c.duvdy[1]) = (c.duvdx[0], c.duvdy[0]);
    }
    if m.has_normals() {
        let [i0, i1, i2] = m.tri(hit.prim_id);
        let (n0, n1, n2) = (m.normal(i0), m.normal(i1), m.normal(i2));
        let w = [1.0 - hit.u - hit.v, hit.u, hit.v];
        let n = to_world(n0 * w[0] + n1 * w[1] + n2 * w[2]);
        let len = n.length();
        if len > 0.0 {
            // The change of the normalised normal: the interpolated one's, less its part
            // along the normal, over its length.
            let turn = |bary: Vec2| {
                let dn = to_world((n1 - n0) * bary.x + (n2 - n0) * bary.y);
                (dn - normal * normal.dot(dn)) / len
            };
            (c.dndx, c.dndy) = (turn(bx), turn(by));
        }
    }
}

/// The differential of the mirror reflection `r` of `ray` (unit `dir`) about the unit normal
/// `n` facing it, at `p` where the surface changes by `c` (`dn` along `n`'s orientation).
pub fn reflected(
    ray: &Ray,
    d: &Differential,
    c: &SurfaceChange,
    n: Vec3,
    dn: [Vec3; 2],
    p: Vec3,
    r: Vec3,
) -> Differential {
    let cos1 = -n.dot(ray.dir);
    // r = i + 2 cos1 n, so dr = di + 2 (dcos1 n + cos1 dn).
    carried(ray, d, c, n, dn, p, r, |di, dcos1, dn| {
        di + 2.0 * (dcos1 * n + cos1 * dn)
    })
}

/// The differential of the refraction `t` of `ray` through unit normal `n` facing it, with
/// relative index `eta = η₂/η₁`, at `p` where the surface changes by `c`.
#[allow(clippy::too_many_arguments)]
pub fn refracted(
    ray: &Ray,
    d: &Differential,
    c: &SurfaceChange,
    n: Vec3,
    dn: [Vec3; 2],
    p: Vec3,
    t: Vec3,
    eta: f32,
) -> Differential {
    let inv = 1.0 / eta;
    let (cos1, cos2) = (-n.dot(ray.dir), -n.dot(t));
    // t = η i + μ n with η = η₁/η₂, μ = η cos1 − cos2 and cos2² = 1 − η²(1 − cos1²), so
    // dμ = (η − η² cos1 / cos2) dcos1 and dt = η di + μ dn + dμ n.
    let mu = inv * cos1 - cos2;
    carried(ray, d, c, n, dn, p, t, |di, dcos1, dn| {
        let dmu = (inv - inv * inv * cos1 / cos2) * dcos1;
        inv * di + mu * dn + dmu * n
    })
}

/// The differential of a ray leaving `p` along `out` after meeting the unit normal `n` that
/// faces `ray`: for each neighbour, the change of the incoming direction `di`, of
/// `cos1 = −n·i` (`dcos1 = −(di·n + i·dn)`) and of the normal, which `change` turns into the
/// outgoing direction's change.
#[allow(clippy::too_many_arguments)]
fn carried(
    ray: &Ray,
    d: &Differential,
    c: &SurfaceChange,
    n: Vec3,
    dn: [Vec3; 2],
    p: Vec3,
    out: Vec3,
    change: impl Fn(Vec3, f32, Vec3) -> Vec3,
) -> Differential {
    let i = ray.dir;
    let one = |o: &Ray, dp: Vec3, dn: Vec3| {
        let di = o.dir - i;
        let dcos1 = -(di.dot(n) + i.dot(dn));
        Ray::new(p + dp, out + change(di, dcos1, dn))
    };
    Differential {
        rx: one(&d.rx, c.dpdx, dn[0]),
        ry: one(&d.ry, c.dpdy, dn[1]),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::render::integrator::{reflect, refract};

    /// The first-order change of `f` between a ray and its neighbour, next to the transferred
    /// differential: both should agree for a small step.
    fn neighbour(i: Vec3, di: Vec3, n: Vec3, dn: Vec3, f: impl Fn(Vec3, Vec3) -> Vec3) -> Vec3 {
        // Small enough for first order, large enough for f32: the step is h·|di| ≈ 1e-3.
        let h = 0.1;
        (f((i + h * di).normalize(), (n + h * dn).normalize()) - f(i, n)) / h
    }

    #[test]
    fn reflection_and_refraction_carry_the_change_of_direction() {
        let i = Vec3::new(0.3, -1.0, 0.2).normalize();
        let n = Vec3::new(0.1, 1.0, -0.05).normalize();
        let di = Vec3::new(0.01, 0.002, -0.004);
        let di = di - i * i.dot(di); // unit directions change across themselves
        let dn = Vec3::new(0.003, 0.0, 0.005);
        let dn = dn - n * n.dot(dn);
        let ray = Ray::new(Vec3::ZERO, i);
        let d = Differential {
            rx: Ray::new(Vec3::ZERO, i + di),
            ry: Ray::new(Vec3::ZERO, i),
        };
        let c = SurfaceChange::default();
        let r = reflect(i, n, -n.dot(i));
        let got = reflected(&ray, &d, &c, n, [dn, Vec3::ZERO], Vec3::ZERO, r).rx.dir - r;
        let want = neighbour(i, di, n, dn, |i, n| reflect(i, n, -n.dot(i))) * 1.0;
        assert!(
            (got - want).length() < 2e-3 * want.length().max(1e-3) + 1e-4,
            "{got} {want}"
        );
        for eta in [1.5, 1.0 / 1.33] {
            let t = refract(i, n, -n.dot(i), eta).unwrap();
            let got = refracted(&ray, &d, &c, n, [dn, Vec3::ZERO], Vec3::ZERO, t, eta).rx.dir - t;
            let want = neighbour(i, di, n, dn, |i, n| refract(i, n, -n.dot(i), eta).unwrap());
            assert!(
                (got - want).length() < 0.02 * want.length() + 1e-4,
                "eta {eta}: {got} {want}"
            );
        }
    }
}
