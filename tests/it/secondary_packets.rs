//! The reflected and refracted rays of a row of primary hits, deferred and traced together
//! (`SecondaryBatch`, as packets where they stay coherent), bring what tracing each as it is
//! spawned brings, bit for bit; and the renders made with packets are the pictures of single
//! rays. The native backend's packets answer as its single rays do by construction; Embree's
//! may break a tie the other way (as `whitted validate` allows), so they are held to the same
//! pictures only where no tie falls.

use crate::common;

use common::{backends, load, packet_and_single_renders, scene_files};
use glam::Vec3;
use whitted::accel::{self, Backend};
use whitted::geometry::Ray;
use whitted::render::{RayCounts, Secondary, SecondaryBatch, Shadows, Whitted};

/// Whether a difference between packets and single rays must fail the test.
fn exact(backend: Backend) -> bool {
    backend == Backend::Native
}

fn bits(c: Vec3) -> [u32; 3] {
    c.to_array().map(f32::to_bits)
}

#[test]
fn deferred_secondary_rays_bring_what_rays_traced_at_once_bring() {
    let mut spawned = 0;
    for path in scene_files() {
        let scene = load(&path);
        let (w, h) = (96, 72);
        let cam = scene.camera().rays(w, h);
        for backend in backends() {
            let a = accel::build(&scene, backend).unwrap();
            let wh = Whitted::new(&scene, a.as_ref());
            let mut counts = RayCounts::default();
            let mut batch = SecondaryBatch::default();
            for y in 0..h {
                let row: Vec<Ray> = (0..w).map(|x| cam.ray(x as f32 + 0.5, y as f32 + 0.5)).collect();
                let mut hits = Vec::new();
                a.intersect_coherent(&row, &mut hits);
                batch.clear();
                let (mut at_once, mut parts) = (Vec::new(), Vec::new());
                for (i, (ray, hit)) in row.iter().zip(&hits).enumerate() {
                    let Some(hit) = hit else { continue };
                    at_once.push((i, wh.shade(ray, None, hit, 0, Vec3::ONE, &mut counts)));
                    let mut secondary = Secondary::Defer(&mut batch, parts.len());
                    let mut shadows = Shadows::Trace;
                    parts.push(wh.shade_parts(ray, None, hit, 0, Vec3::ONE, &mut shadows, &mut secondary, &mut counts));
                }
                let before = counts.reflection + counts.refraction;
                batch.trace(&wh, &mut parts, &mut counts);
                spawned += (counts.reflection + counts.refraction > before) as usize;
                for ((i, once), part) in at_once.iter().zip(&parts).filter(|_| exact(backend)) {
                    assert_eq!(
                        bits(*once),
                        bits(part.total()),
                        "{} {backend:?}: pixel ({i}, {y})",
                        path.display()
                    );
                }
            }
        }
    }
    assert!(spawned > 0);
}

#[test]
fn renders_with_secondary_packets_are_the_pictures_of_single_rays() {
    let mut spawned = 0;
    packet_and_single_renders(false, |path, _, a, packets, single, stats| {
        let backend = a.backend();
        let (p, s) = (packets.colors(), single.colors());
        let differ = p.iter().zip(&s).filter(|(a, b)| bits(**a) != bits(**b)).count();
        let worst = p
            .iter()
            .zip(&s)
            .map(|(a, b)| (*a - *b).abs().max_element())
            .fold(0.0, f32::max);
        println!(
            "{} {backend:?}: {differ} pixels differ, by at most {worst}",
            path.display()
        );
        if exact(backend) {
            assert_eq!(differ, 0, "{} {backend:?}: the pictures differ", path.display());
        } else {
            assert!(
                differ * 100 <= p.len(),
                "{} {backend:?}: {differ} pixels differ",
                path.display()
            );
        }
        spawned += (stats.rays.reflection + stats.rays.refraction > 0) as usize;
    });
    assert!(
        spawned >= 4,
        "only {spawned} renders traced reflected or refracted rays"
    );
}
