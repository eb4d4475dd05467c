#![allow(missing_docs)] // criterion_group! makes an undocumented public function
//! Criterion benches of whole OBJ loads (parse, checks, the meshes' arrays) with the project's
//! parser and with tobj, on generated 1M-triangle files with and without texture coordinates
//! (`v//vn` and `v/vt/vn` faces), of binary PLY loads (a generated 10M-triangle file, and a
//! 1M-triangle one with the `ply-rs` crate for reference), and of `.glb` loads of the same
//! meshes. `whitted info FILE --compare-parsers` times any OBJ file.

use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion, Throughput};
use std::hint::black_box;
use whitted::load::obj::{load_with, Library, Parser};
use whitted::tools::generate::{bumpy_sphere, write_obj_with};

fn load(c: &mut Criterion) {
    let dir = std::env::temp_dir().join(format!("whitted-bench-obj-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let mesh = [bumpy_sphere("sphere", 1.0, 500)];
    let mut g = c.benchmark_group("obj_load");
    g.sample_size(10);
    for (name, uvs) in [("v//vn", false), ("v/vt/vn", true)] {
        let path = dir.join(format!("sphere-{}.obj", if uvs { "uv" } else { "plain" }));
        write_obj_with(&path, &mesh, None, uvs).unwrap();
        g.throughput(Throughput::Bytes(std::fs::metadata(&path).unwrap().len()));
        for (parser, label) in [(Parser::Fast, "whitted"), (Parser::Tobj, "tobj")] {
            g.bench_with_input(BenchmarkId::new(label, name), &path, |b, p| {
                b.iter(|| {
                    let (mut materials, mut images, mut warnings, mut sources) =
                        (Vec::new(), Vec::new(), Vec::new(), Vec::new());
                    let library = Library {
                        materials: &mut materials,
                        images: &mut images,
                        warnings: &mut warnings,
                        sources: &mut sources,
                    };
                    black_box(load_with(p, library, parser).unwrap().len())
                })
            });
        }
    }
    g.finish();
    let _ = std::fs::remove_dir_all(dir);
}

fn ply(c: &mut Criterion) {
    let dir = std::env::temp_dir().join(format!("whitted-bench-ply-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let mut g = c.benchmark_group("ply_load");
    g.sample_size(10);
    for (label, n) in [("10M", 1581), ("1M", 500)] {
        let o = bumpy_sphere("sphere", 1.0, n);
        let path = dir.join(format!("sphere-{label}.ply"));
        let p: Vec<[f32; 3]> = o.positions.iter().map(|v| v.to_array()).collect();
        let nrm: Vec<[f32; 3]> = o.normals.iter().map(|v| v.to_array()).collect();
        whitted::load::ply::write(&path, &p, &nrm, &o.triangles).unwrap();
        g.throughput(Throughput::Bytes(std::fs::metadata(&path).unwrap().len()));
        g.bench_with_input(BenchmarkId::new("whitted", label), &path, |b, p| {
            b.iter(|| black_box(whitted::load::ply::load(p, &mut Vec::new()).unwrap().triangle_count()))
        });
        // Positions and faces only, as scanned meshes come.
        let bare = dir.join(format!("sphere-{label}-no-normals.ply"));
        whitted::load::ply::write(&bare, &p, &[], &o.triangles).unwrap();
        g.throughput(Throughput::Bytes(std::fs::metadata(&bare).unwrap().len()));
        g.bench_with_input(BenchmarkId::new("whitted-no-normals", label), &bare, |b, p| {
            b.iter(|| black_box(whitted::load::ply::load(p, &mut Vec::new()).unwrap().triangle_count()))
        });
        g.throughput(Throughput::Bytes(std::fs::metadata(&path).unwrap().len()));
        if label == "1M" {
            g.bench_with_input(BenchmarkId::new("ply-rs", label), &path, |b, p| {
                b.iter(|| {
                    let mut f = std::io::BufReader::new(std::fs::File::open(p).unwrap());
                    let parser = ply_rs::parser::Parser::<ply_rs::ply::DefaultElement>::new();
                    black_box(parser.read_ply(&mut f).unwrap().payload.len())
                })
            });
        }
    }
    g.finish();
    let _ = std::fs::remove_dir_all(dir);
}

/// A generated 10M-triangle `.glb` (positions and u32 indices only, as `whitted generate -o
/// X.glb` writes it) loaded as a scene, beside the OBJ and PLY loaders.
fn glb(c: &mut Criterion) {
    let dir = std::env::temp_dir().join(format!("whitted-bench-glb-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let mut g = c.benchmark_group("glb_load");
    g.sample_size(10);
    for (label, n) in [("10M", 1581), ("1M", 500)] {
        let o = bumpy_sphere("sphere", 1.0, n);
        let path = dir.join(format!("sphere-{label}.glb"));
        let p: Vec<[f32; 3]> = o.positions.iter().map(|v| v.to_array()).collect();
        whitted::load::gltf::write_glb(&path, &p, &o.triangles).unwrap();
        g.throughput(Throughput::Bytes(std::fs::metadata(&path).unwrap().len()));
        g.bench_with_input(BenchmarkId::new("whitted", label), &path, |b, p| {
            b.iter(|| black_box(whitted::scene::Scene::load(p).unwrap().triangle_count()))
        });
    }
    g.finish();
    let _ = std::fs::remove_dir_all(dir);
}

criterion_group!(benches, load, ply, glb);
criterion_main!(benches);
