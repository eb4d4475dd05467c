//! Packets (primary and shadow rays, every instruction set, over the node budget) answer as
//! single rays do.

use super::tests::{soup, SplitMix64};
use super::*;
use crate::geometry::Plane;
use crate::scene::Object;
use glam::Vec3;

fn hit_key(h: &Option<Hit>) -> Option<(u32, u32, u32, u32)> {
    h.map(|h| (h.geom_id, h.prim_id, h.t.to_bits(), h.u.to_bits()))
}

#[test]
fn packets_answer_as_single_rays() {
    let mut rng = SplitMix64(5);
    for (n, spheres, instanced) in [(2000, 0, false), (500, 20, false), (300, 5, true)] {
        let mut scene = soup(n, spheres, &mut rng);
        scene.objects.push(Object {
            shape: Shape::Plane(Plane::new(Vec3::Y, Vec3::new(0.0, -20.0, 0.0))),
            material: 0,
        });
        if instanced {
            let Shape::Mesh(mesh) = &scene.objects[0].shape else {
                unreachable!()
            };
            scene.prototypes.push(crate::scene::Prototype::new(mesh.clone()));
            // Moved, turned (directions' signs change, so some packets go on ray by ray) and
            // mirrored placements.
            for m in [
                glam::Affine3A::from_translation(Vec3::new(3.0, 1.0, 0.5)),
                glam::Affine3A::from_translation(Vec3::new(-6.0, 2.0, 1.0)) * glam::Affine3A::from_rotation_y(2.0),
                glam::Affine3A::from_translation(Vec3::new(1.0, -7.0, 4.0))
                    * glam::Affine3A::from_scale(Vec3::new(-1.0, 0.7, 1.3)),
            ] {
                scene.objects.push(Object {
                    shape: Shape::Instance(crate::scene::Instance::new(0, m)),
                    material: 0,
                });
            }
        }
        let bvh = NativeAccel::build(&scene).unwrap();
        let (mut hits, mut packets) = (0, 0);
        for _ in 0..300 {
            // A pinhole camera's row of pixels, a scattered packet, and mixed signs.
            let eye = rng.vec3(40.0);
            let centre = (rng.vec3(8.0) - eye).normalize();
            let (side, up) = centre.any_orthonormal_pair();
            let spread = 0.002 + 0.05 * rng.f32();
            let mut rays: Vec<Ray> = (0..19)
                .map(|k| Ray::new(eye, centre + side * (k as f32 * spread) + up * (rng.f32() * spread)))
                .collect();
            rays.extend((0..13).map(|_| Ray::new(rng.vec3(40.0), rng.vec3(1.0))));
            let mut got = Vec::new();
            bvh.intersect_coherent(&rays, &mut got);
            assert_eq!(got.len(), rays.len());
            packets += rays
                .chunks(packet::PACKET)
                .filter(|c| packet::Packet::<simd::Baseline>::new(c).is_some())
                .count();
            for (ray, got) in rays.iter().zip(&got) {
                let want = bvh.intersect(ray, 0.0, f32::INFINITY);
                assert_eq!(hit_key(got), hit_key(&want), "{ray:?}");
                hits += want.is_some() as usize;
            }
        }
        assert!(hits > 1000 && packets > 500, "{hits} hits, {packets} packets");
    }
}

#[test]
fn every_instruction_set_answers_alike() {
    let available = Isa::available();
    assert_eq!(available[0], Isa::baseline());
    let mut rng = SplitMix64(19);
    let mut scene = soup(3000, 30, &mut rng);
    scene.objects.push(Object {
        shape: Shape::Plane(Plane::new(Vec3::Y, Vec3::new(0.0, -20.0, 0.0))),
        material: 0,
    });
    let Shape::Mesh(mesh) = &scene.objects[0].shape else {
        unreachable!()
    };
    scene.prototypes.push(crate::scene::Prototype::new(mesh.clone()));
    scene.objects.push(Object {
        shape: Shape::Instance(crate::scene::Instance::new(
            0,
            glam::Affine3A::from_translation(Vec3::new(-6.0, 2.0, 1.0)) * glam::Affine3A::from_rotation_y(2.0),
        )),
        material: 0,
    });
    let eye = Vec3::new(0.0, 3.0, 40.0);
    let mut rays: Vec<Ray> = (0..4096)
        .map(|k| {
            let (x, y) = ((k % 64) as f32 / 64.0 - 0.5, (k / 64) as f32 / 64.0 - 0.5);
            Ray::new(eye, Vec3::new(x, y, -1.0))
        })
        .collect();
    rays.extend((0..4096).map(|_| Ray::new(rng.vec3(40.0), rng.vec3(1.0))));
    // Everything a query returns, bit for bit.
    let key =
        |h: &Option<Hit>| hit_key(h).map(|k| (k, h.unwrap().v.to_bits(), h.unwrap().ng.to_array().map(f32::to_bits)));
    let answers = |isa: Isa| {
        let bvh = NativeAccel::build(&scene).unwrap().with_isa(isa);
        assert_eq!(bvh.instruction_set(), Some(isa.description()));
        let single: Vec<_> = rays
            .iter()
            .map(|r| key(&bvh.intersect(r, 0.0, f32::INFINITY)))
            .collect();
        let mut coherent = Vec::new();
        bvh.intersect_coherent(&rays, &mut coherent);
        let coherent: Vec<_> = coherent.iter().map(key).collect();
        let occluded: Vec<_> = rays.iter().map(|r| bvh.occluded(r, 0.0, 60.0)).collect();
        // Shadow rays: from the primary rays' points at `t` = 30 to a light, so that packets
        // of neighbours converge, and some go past it (their `t_max`).
        let light = Vec3::new(5.0, 30.0, 10.0);
        let (towards, limits): (Vec<Ray>, Vec<f32>) = rays
            .iter()
            .map(|r| {
                let p = r.origin + r.dir * 30.0;
                (Ray::new(p, (light - p).normalize()), (light - p).length())
            })
            .unzip();
        let mut shadow = Vec::new();
        bvh.occluded_coherent(&towards, &limits, &mut shadow);
        let one_by_one: Vec<_> = towards
            .iter()
            .zip(&limits)
            .map(|(r, &t)| bvh.occluded(r, 0.0, t))
            .collect();
        assert!(
            shadow == one_by_one,
            "{}: shadow packets answer unlike single rays",
            isa.name()
        );
        (single, coherent, occluded, shadow)
    };
    let want = answers(Isa::baseline());
    // Packets (the planes in lanes, the leaves ray by ray or a triangle at a time) answer as
    // single rays.
    assert!(want.0 == want.1, "the packets answer unlike single rays");
    let hits = want.0.iter().filter(|h| h.is_some()).count();
    let occluded = want.2.iter().filter(|&&o| o).count();
    assert!(
        hits > 2000 && occluded > 1000 && occluded < rays.len() - 1000,
        "{hits} hits, {occluded} occluded"
    );
    for isa in available {
        assert!(answers(isa) == want, "{} answers unlike the baseline", isa.name());
    }
}

#[test]
fn packets_over_their_node_budget_finish_ray_by_ray_from_where_they_stopped() {
    let mut rng = SplitMix64(9);
    let scene = soup(20000, 0, &mut rng);
    let bvh = NativeAccel::build(&scene).unwrap();
    let (mut over, mut within) = (0, 0);
    for _ in 0..200 {
        // Eight rays from one eye, fanned out from a narrow beam to a wide one.
        let eye = rng.vec3(40.0);
        let centre = (rng.vec3(2.0) - eye).normalize();
        let (side, up) = centre.any_orthonormal_pair();
        let spread = 0.3 * rng.f32().powi(4);
        let rays: Vec<Ray> = (0..packet::PACKET)
            .map(|k| {
                Ray::new(
                    eye,
                    centre + side * ((k as f32 - 3.5) * spread) + up * (rng.f32() * spread),
                )
            })
            .collect();
        let Some(p) = packet::Packet::<simd::Baseline>::new(&rays) else {
            continue;
        };
        // Walked with each ray's closest hit known (as a walk that found them first would be).
        let mut t_max = [f32::INFINITY; packet::PACKET];
        for (t, ray) in t_max.iter_mut().zip(&rays) {
            if let Some(h) = bvh.intersect(ray, 0.0, f32::INFINITY) {
                *t = h.t;
            }
        }
        match bvh.triangles.walk_packet(
            &p,
            0.0,
            &mut t_max,
            packet_traverse::PACKET_NODE_BUDGET,
            &mut packet_traverse::PacketStack::new(),
            |_, _, _| {},
        ) {
            true => within += 1,
            false => over += 1,
        }
        let mut got = Vec::new();
        bvh.intersect_coherent(&rays, &mut got);
        for (ray, got) in rays.iter().zip(&got) {
            let want = bvh.intersect(ray, 0.0, f32::INFINITY);
            assert_eq!(hit_key(got), hit_key(&want), "{ray:?}");
        }
        // And as shadow rays, with no hit to stop them early: those over the budget finish
        // one by one.
        let limits = [f32::INFINITY; packet::PACKET];
        let mut blocked = Vec::new();
        bvh.occluded_coherent(&rays, &limits, &mut blocked);
        for (ray, &b) in rays.iter().zip(&blocked) {
            assert_eq!(b, bvh.occluded(ray, 0.0, f32::INFINITY), "{ray:?}");
        }
    }
    assert!(
        over > 20 && within > 20,
        "{over} packets over the budget, {within} within"
    );
}
