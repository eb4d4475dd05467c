#![allow(missing_docs)] // criterion_group! makes an undocumented public function
//! Criterion benches of both backends on the same generated meshes and the same rays:
//! build, primary (closest hit), incoherent (closest hit) and shadow (any hit) rays.
//! `cargo bench` tracks regressions; `whitted bench` prints the side-by-side comparison.

use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion, Throughput};
use std::hint::black_box;
use whitted::accel::{self, Backend};
use whitted::tools::bench::{generated_input, ray_sets, GENERATED};

/// The generated inputs of `whitted bench` (same meshes, same cameras).
fn meshes() -> Vec<(&'static str, whitted::scene::Scene)> {
    GENERATED
        .iter()
        .filter_map(|&name| generated_input(name).map(|input| (name, input.scene)))
        .collect()
}

fn build(c: &mut Criterion) {
    let mut g = c.benchmark_group("build");
    g.sample_size(10);
    for (name, scene) in meshes() {
        g.throughput(Throughput::Elements(scene.triangle_count() as u64));
        for backend in Backend::available() {
            g.bench_with_input(BenchmarkId::new(backend.name(), name), &scene, |b, s| {
                b.iter(|| black_box(accel::build(s, backend).unwrap().memory_bytes()))
            });
        }
    }
    g.finish();
}

fn traverse(c: &mut Criterion) {
    for (name, scene) in meshes() {
        let reference = accel::build(&scene, Backend::Native).unwrap();
        let rays = ray_sets(&scene, reference.as_ref(), Some((320, 240)));
        drop(reference);
        for backend in Backend::available() {
            let acc = accel::build(&scene, backend).unwrap();
            acc.prepare_thread();
            let mut g = c.benchmark_group(format!("trace/{name}"));
            g.sample_size(10);
            g.throughput(Throughput::Elements(rays.primary.len() as u64));
            g.bench_function(BenchmarkId::new("primary", backend.name()), |b| {
                b.iter(|| {
                    rays.primary
                        .iter()
                        .filter(|r| acc.intersect(r, 0.0, f32::INFINITY).is_some())
                        .count()
                })
            });
            g.throughput(Throughput::Elements(rays.incoherent.len() as u64));
            g.bench_function(BenchmarkId::new("incoherent", backend.name()), |b| {
                b.iter(|| {
                    rays.incoherent
                        .iter()
                        .filter(|r| acc.intersect(r, 0.0, f32::INFINITY).is_some())
                        .count()
                })
            });
            g.throughput(Throughput::Elements(rays.shadow.len() as u64));
            g.bench_function(BenchmarkId::new("shadow", backend.name()), |b| {
                b.iter(|| rays.shadow.iter().filter(|(r, d)| acc.occluded(r, 0.0, *d)).count())
            });
            g.finish();
        }
    }
}

criterion_group!(benches, build, traverse);
criterion_main!(benches);
