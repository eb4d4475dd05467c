//! Instancing: a mesh loaded once (a [`Prototype`]) and placed many times, each placement an
//! object of its own with its own transform and material. Both backends trace rays into the
//! prototype's space and bring the hit back (docs/ARCHITECTURE.md, "Instancing").

use super::Mesh;
use crate::geometry::{Aabb, Ray};
use glam::{Affine3A, Mat3A, Vec3, Vec3A};

/// Bytes one instance costs at its peak over the scene and either backend's structure (its
/// object, its top-level build reference and node share, Embree's instance geometry): peak RSS
/// grew by 622 bytes an instance with Embree and 582 with the native backend over 200 000
/// instances (docs/scene.md, "Instancing"), and the estimate adds a margin to the larger.
pub const INSTANCE_BYTES: u64 = 768;

/// A mesh that instances share: loaded once, its acceleration structure built once.
#[derive(Clone, Debug)]
pub struct Prototype {
    /// The mesh, in its own (object) space.
    pub mesh: Mesh,
    /// The box around its vertices, kept so that placing it costs no pass over them.
    pub bounds: Aabb,
}

impl Prototype {
    /// A prototype of `mesh`.
    pub fn new(mesh: Mesh) -> Self {
        let bounds = mesh.bounds();
        Prototype { mesh, bounds }
    }
}

/// One placement of a prototype.
#[derive(Clone, Copy, Debug)]
pub struct Instance {
    /// An index into `Scene::prototypes`.
    pub prototype: u32,
    /// Object space to world space.
    pub to_world: Affine3A,
    /// World space to object space (the inverse of `to_world`).
    pub to_object: Affine3A,
    /// The inverse transpose of `to_world`'s linear part: normals from object to world space.
    /// It keeps an outward normal outward even under a mirroring map.
    pub normal_to_world: Mat3A,
}

impl Instance {
    /// A placement of prototype `prototype` by `to_world`, which must be invertible (the scene
    /// file refuses singular maps before they get here).
    pub fn new(prototype: u32, to_world: Affine3A) -> Self {
        Instance {
            prototype,
            to_world,
            to_object: to_world.inverse(),
            normal_to_world: to_world.matrix3.inverse().transpose(),
        }
    }

    /// The world ray in object space. The direction is mapped, not normalised, so a hit's `t`
    /// is the same in both spaces.
    #[inline]
    pub fn ray_to_object(&self, ray: &Ray) -> Ray {
        Ray::new(
            self.to_object.transform_point3(ray.origin),
            self.to_object.transform_vector3(ray.dir),
        )
    }

    /// An object-space normal (of any length) in world space.
    #[inline]
    pub fn normal_to_world(&self, n: Vec3) -> Vec3 {
        self.normal_to_world * n
    }

    /// The world box around the object box `b`: the box of its eight corners mapped, but
    /// computed as Arvo's sum of per-axis extremes ("Transforming Axis-Aligned Bounding Boxes",
    /// Graphics Gems, 1990), a third of the work. It is the corners' box bit for bit: the
    /// corner with the least (greatest) coordinate takes the least (greatest) product in each
    /// column, rounded sums are monotone in their terms, and the sums are formed in
    /// `transform_point3`'s order (`corner_bounds` in the tests).
    pub fn world_bounds(&self, b: &Aabb) -> Aabb {
        if b.is_empty() {
            return Aabb::EMPTY;
        }
        let m = &self.to_world.matrix3;
        let (lo, hi) = (b.min, b.max);
        let column = |axis: Vec3A, l: f32, h: f32| {
            let (a, c) = (axis * l, axis * h);
            (a.min(c), a.max(c))
        };
        let (x0, x1) = column(m.x_axis, lo.x, hi.x);
        let (y0, y1) = column(m.y_axis, lo.y, hi.y);
        let (z0, z1) = column(m.z_axis, lo.z, hi.z);
        let t = self.to_world.translation;
        Aabb::new((x0 + y0 + z0 + t).into(), (x1 + y1 + z1 + t).into())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rays_keep_their_parameter_and_normals_stay_outward_under_a_mirror() {
        let m = Affine3A::from_translation(Vec3::new(1.0, 2.0, 3.0))
            * Affine3A::from_rotation_y(0.7)
            * Affine3A::from_scale(Vec3::new(-2.0, 1.0, 0.5));
        let inst = Instance::new(0, m);
        let ray = Ray::new(Vec3::new(0.3, -1.0, 4.0), Vec3::new(0.2, 0.9, -0.4));
        let local = inst.ray_to_object(&ray);
        for t in [0.0, 1.0, 7.5] {
            let back = inst.to_world.transform_point3(local.at(t));
            assert!((back - ray.at(t)).length() < 1e-5);
        }
        // An outward normal n at p: p + εn maps to the side the world normal points to.
        let (p, n) = (Vec3::new(0.5, 0.1, -0.2), Vec3::new(0.3, -0.4, 0.8));
        let outside = m.transform_point3(p + 1e-3 * n) - m.transform_point3(p);
        assert!(inst.normal_to_world(n).dot(outside) > 0.0);
    }

    /// The box of `b`'s eight corners mapped by `i`.
    fn corner_bounds(i: &Instance, b: &Aabb) -> Aabb {
        let mut out = Aabb::EMPTY;
        for k in 0..8 {
            let corner = Vec3::new(
                if k & 1 == 0 { b.min.x } else { b.max.x },
                if k & 2 == 0 { b.min.y } else { b.max.y },
                if k & 4 == 0 { b.min.z } else { b.max.z },
            );
            out.grow(i.to_world.transform_point3(corner));
        }
        out
    }

    #[test]
    fn world_bounds_are_the_mapped_corners_box_bit_for_bit() {
        let mut rng = crate::util::random::SplitMix64::new(5);
        let mut f = |lo: f32, hi: f32| rng.range(lo, hi);
        for round in 0..20_000 {
            let m = Affine3A::from_translation(Vec3::new(f(-50.0, 50.0), f(-50.0, 50.0), f(-5e3, 5e3)))
                * Affine3A::from_axis_angle(Vec3::new(f(-1.0, 1.0), f(-1.0, 1.0), 0.5).normalize(), f(-7.0, 7.0))
                * Affine3A::from_scale(Vec3::new(f(-3.0, 3.0), f(0.1, 2.0), f(-1.0, 1.0)))
                * if round % 3 == 0 {
                    Affine3A::from_rotation_x(f(-3.0, 3.0))
                } else {
                    Affine3A::IDENTITY
                };
            // Maps with zero entries too (products of ±0), and boxes about the origin.
            let m = match round % 7 {
                0 => Affine3A::IDENTITY,
                1 => Affine3A::from_scale(Vec3::new(-2.0, 1.0, 0.5)),
                2 => Affine3A::from_translation(Vec3::new(0.0, -1.0, 2.0)) * Affine3A::from_rotation_z(1.0),
                _ => m,
            };
            let inst = Instance::new(0, m);
            let (a, c) = (
                Vec3::new(f(-9.0, 9.0), f(-9.0, 9.0), f(-9.0, 9.0)),
                Vec3::new(f(-9.0, 9.0), f(-9.0, 9.0), f(-9.0, 9.0)),
            );
            // Flat boxes too (a zero extent along an axis).
            let hi = if round % 5 == 0 { Vec3::new(a.x, c.y, c.z) } else { c };
            let b = Aabb::new(a.min(hi), a.max(hi));
            let (got, want) = (inst.world_bounds(&b), corner_bounds(&inst, &b));
            let bits = |v: Vec3| v.to_array().map(f32::to_bits);
            assert_eq!(
                (bits(got.min), bits(got.max)),
                (bits(want.min), bits(want.max)),
                "round {round}"
            );
        }
    }

    #[test]
    fn world_bounds_hold_every_mapped_corner() {
        let inst = Instance::new(
            0,
            Affine3A::from_rotation_z(0.5) * Affine3A::from_scale(Vec3::splat(3.0)),
        );
        let b = Aabb::new(Vec3::splat(-1.0), Vec3::ONE);
        let w = inst.world_bounds(&b);
        let p = inst.to_world.transform_point3(Vec3::new(1.0, 1.0, -1.0));
        assert!(p.cmpge(w.min).all() && p.cmple(w.max).all());
        assert!(Instance::new(0, Affine3A::IDENTITY)
            .world_bounds(&Aabb::EMPTY)
            .is_empty());
    }
}
