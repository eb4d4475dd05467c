//! Shadow rays traced as packets (`Accel::occluded_coherent`, used for a row of primary hits
//! where every occluder is opaque) answer as single shadow rays do, in both backends, and the
//! renders they make are the pictures single shadow rays make.

use crate::common;

use common::{backends, load, packet_and_single_renders, scene_files};
use whitted::accel::{self, Accel};
use whitted::geometry::Ray;
use whitted::render::Whitted;
use whitted::scene::Scene;

/// The shadow rays of a scene's primary hits towards each of its lights, as the integrator
/// makes them (in rows, one light after another), with how far each may go.
fn shadow_rays(scene: &Scene, a: &dyn Accel, w: u32, h: u32) -> (Vec<Ray>, Vec<f32>) {
    let cam = scene.camera().rays(w, h);
    let (mut rays, mut dist) = (Vec::new(), Vec::new());
    for y in 0..h {
        let row: Vec<Ray> = (0..w).map(|x| cam.ray(x as f32 + 0.5, y as f32 + 0.5)).collect();
        let mut hits = Vec::new();
        a.intersect_coherent(&row, &mut hits);
        for light in &scene.lights {
            for (ray, hit) in row.iter().zip(&hits) {
                let Some(hit) = hit else { continue };
                let at = scene.hit_point(ray, hit);
                let n = hit.normal();
                let n = if n.dot(ray.dir) > 0.0 { -n } else { n };
                let (l, _) = light.towards(at.p);
                let (r, d) = light.shadow_ray(at.spawn(n, l));
                rays.push(r);
                dist.push(d);
            }
        }
    }
    (rays, dist)
}

#[test]
fn shadow_packets_answer_as_single_shadow_rays_on_every_scene() {
    for path in scene_files() {
        let scene = load(&path);
        for backend in backends() {
            let a = accel::build(&scene, backend).unwrap();
            let (rays, dist) = shadow_rays(&scene, a.as_ref(), 160, 120);
            let mut packets = Vec::new();
            a.occluded_coherent(&rays, &dist, &mut packets);
            assert_eq!(packets.len(), rays.len());
            let differ = (rays.iter().zip(&dist).zip(&packets))
                .filter(|((r, &d), &p)| a.occluded(r, 0.0, d) != p)
                .count();
            let blocked = packets.iter().filter(|&&b| b).count();
            println!(
                "{} {backend:?}: {} shadow rays, {blocked} blocked, {differ} differ",
                path.display(),
                rays.len()
            );
            assert_eq!(differ, 0, "{} {backend:?}", path.display());
        }
    }
}

#[test]
fn renders_with_shadow_packets_are_the_pictures_of_single_shadow_rays() {
    let (mut shadowed, mut deferred) = (0, 0);
    packet_and_single_renders(true, |path, scene, a, packets, single, stats| {
        let bits = |f: &whitted::render::Film| {
            f.colors()
                .iter()
                .flat_map(|c| c.to_array().map(f32::to_bits))
                .collect::<Vec<_>>()
        };
        let backend = a.backend();
        assert!(
            bits(packets) == bits(single),
            "{} {backend:?}: the pictures differ",
            path.display()
        );
        shadowed += (stats.rays.shadow > 0) as usize;
        deferred += Whitted::new(scene, a).shadows_ahead() as usize;
    });
    assert!(shadowed >= 4, "only {shadowed} renders traced shadow rays");
    assert!(deferred >= 4, "only {deferred} renders traced shadow packets");
}
