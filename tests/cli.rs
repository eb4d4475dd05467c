//! The `whitted` binary end to end: renders, and bad input that exits non-zero with a clear
//! message and leaves no output file.

mod common;

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn whitted(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_whitted"))
        .args(args)
        .output()
        .expect("run whitted")
}

fn tmp(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("whitted-cli-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    dir.join(name)
}

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

fn default_scene() -> String {
    common::repo().join("scenes/default.toml").display().to_string()
}

/// Decodes a PNG and checks its size and that it is not one flat colour.
fn check_png(path: &Path, w: u32, h: u32) -> image::RgbImage {
    let img = image::open(path)
        .unwrap_or_else(|e| panic!("{}: {e}", path.display()))
        .to_rgb8();
    assert_eq!(img.dimensions(), (w, h));
    let first = img.get_pixel(0, 0);
    let distinct = img.pixels().filter(|p| *p != first).count();
    assert!(distinct > (w * h / 10) as usize, "image is (nearly) blank");
    img
}

#[test]
fn renders_the_default_scene_with_each_backend() {
    let mut images = Vec::new();
    for backend in whitted::accel::Backend::available() {
        let out = tmp(&format!("default-{backend}.png"));
        let o = whitted(&[
            "render",
            &default_scene(),
            "-o",
            out.to_str().unwrap(),
            "--backend",
            backend.name(),
            "--width",
            "160",
            "--height",
            "100",
        ]);
        assert!(o.status.success(), "{backend}: {}", stderr(&o));
        assert!(stderr(&o).contains("Mrays/s"), "summary line missing: {}", stderr(&o));
        images.push(check_png(&out, 160, 100));
    }
    if images.len() == 2 {
        let differing = images[0]
            .pixels()
            .zip(images[1].pixels())
            .filter(|(a, b)| a != b)
            .count();
        assert!(differing < 160 * 100 / 1000, "backends differ on {differing} pixels");
    }
}

#[test]
fn renders_a_bare_obj_with_an_auto_framed_camera() {
    let out = tmp("torus.png");
    let obj = common::repo().join("scenes/assets/torus.obj");
    let o = whitted(&[
        "render",
        obj.to_str().unwrap(),
        "-o",
        out.to_str().unwrap(),
        "--width",
        "120",
        "--height",
        "90",
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let img = check_png(&out, 120, 90);
    // Framed: the mesh covers the centre and does not touch the corners.
    let bg = *img.get_pixel(0, 0);
    assert_ne!(
        *img.get_pixel(60, 45),
        bg,
        "the centre should show the torus' near side or its hole edge"
    );
    assert_eq!(*img.get_pixel(119, 89), bg);
}

#[test]
fn generate_writes_a_loadable_obj() {
    let out = tmp("gen.obj");
    let o = whitted(&[
        "generate",
        "bumpy-sphere",
        "-o",
        out.to_str().unwrap(),
        "--triangles",
        "5000",
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let scene = whitted::scene::Scene::load(&out).unwrap();
    let n = scene.triangle_count();
    assert!((4000..6500).contains(&n), "{n} triangles");
}

fn assert_bad_input(args: &[&str], out: &Path, expect: &str) {
    let _ = std::fs::remove_file(out);
    let o = whitted(args);
    assert_eq!(o.status.code(), Some(2), "args {args:?}: {}", stderr(&o));
    let err = stderr(&o);
    assert!(
        err.to_lowercase().contains(&expect.to_lowercase()),
        "args {args:?}: expected '{expect}' in: {err}"
    );
    assert!(!err.contains("panicked"), "{err}");
    assert!(!out.exists(), "an output file was left behind");
}

#[test]
fn missing_input_is_a_clear_error() {
    let out = tmp("missing.png");
    assert_bad_input(
        &["render", "/nonexistent/scene.toml", "-o", out.to_str().unwrap()],
        &out,
        "no such file",
    );
}

#[test]
fn malformed_toml_reports_the_line() {
    let bad = tmp("bad.toml");
    std::fs::write(&bad, "[camera]\nposition = [0, 0, 5]\nlook_at = [0, 0\n").unwrap();
    let out = tmp("bad.png");
    assert_bad_input(
        &["render", bad.to_str().unwrap(), "-o", out.to_str().unwrap()],
        &out,
        "line 3",
    );
}

#[test]
fn unknown_keys_and_materials_are_errors() {
    let bad = tmp("typo.toml");
    std::fs::write(&bad, "[camera]\nposition = [0, 0, 5]\nlook_at = [0, 0, 0]\nfvo = 30\n").unwrap();
    let out = tmp("typo.png");
    assert_bad_input(
        &["render", bad.to_str().unwrap(), "-o", out.to_str().unwrap()],
        &out,
        "fvo",
    );
    let bad = tmp("nomat.toml");
    std::fs::write(
        &bad,
        "[camera]\nposition = [0, 0, 5]\nlook_at = [0, 0, 0]\n[[objects]]\nkind = \"sphere\"\ncenter = [0,0,0]\nradius = 1\nmaterial = \"nope\"\n",
    )
    .unwrap();
    assert_bad_input(
        &["render", bad.to_str().unwrap(), "-o", out.to_str().unwrap()],
        &out,
        "unknown material 'nope'",
    );
}

#[test]
fn unknown_backend_is_a_usage_error() {
    let out = tmp("backend.png");
    assert_bad_input(
        &[
            "render",
            &default_scene(),
            "-o",
            out.to_str().unwrap(),
            "--backend",
            "optix",
        ],
        &out,
        "invalid value 'optix'",
    );
}

#[test]
fn absurd_settings_are_refused() {
    let out = tmp("absurd.png");
    let o = out.to_str().unwrap();
    assert_bad_input(
        &["render", &default_scene(), "-o", o, "--width", "0"],
        &out,
        "0 is not in 1..=65535",
    );
    assert_bad_input(
        &["render", &default_scene(), "-o", o, "--samples", "0"],
        &out,
        "samples",
    );
    assert_bad_input(
        &["render", &default_scene(), "-o", o, "--threads", "0"],
        &out,
        "threads",
    );
    assert_bad_input(
        &["render", &default_scene(), "-o", "/tmp/x.bmp"],
        Path::new("/tmp/x.bmp"),
        ".png",
    );
}

#[test]
fn negative_radius_is_refused() {
    let bad = tmp("neg.toml");
    std::fs::write(
        &bad,
        "[camera]\nposition = [0, 0, 5]\nlook_at = [0, 0, 0]\n[[objects]]\nkind = \"sphere\"\ncenter = [0,0,0]\nradius = -1\n",
    )
    .unwrap();
    let out = tmp("neg.png");
    assert_bad_input(
        &["render", bad.to_str().unwrap(), "-o", out.to_str().unwrap()],
        &out,
        "radius",
    );
}

#[test]
fn exr_with_aovs_and_png_refuses_them() {
    let out = tmp("aov.exr");
    let o = whitted(&[
        "render",
        &default_scene(),
        "-o",
        out.to_str().unwrap(),
        "--aov",
        "depth,normal,albedo",
        "--width",
        "40",
        "--height",
        "30",
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let img = exr::prelude::read_all_flat_layers_from_file(&out).unwrap();
    let names: Vec<String> = img.layer_data[0]
        .channel_data
        .list
        .iter()
        .map(|c| c.name.to_string())
        .collect();
    for want in [
        "R", "G", "B", "Z", "N.X", "N.Y", "N.Z", "albedo.R", "albedo.G", "albedo.B",
    ] {
        assert!(names.iter().any(|n| n == want), "missing channel {want} in {names:?}");
    }
    let png = tmp("aov.png");
    assert_bad_input(
        &[
            "render",
            &default_scene(),
            "-o",
            png.to_str().unwrap(),
            "--aov",
            "depth",
        ],
        &png,
        ".exr",
    );
}

#[test]
fn statistics_report_rays_by_kind() {
    let out = tmp("stats.png");
    let showcase = common::repo().join("scenes/showcase.toml");
    let o = whitted(&[
        "render",
        showcase.to_str().unwrap(),
        "-o",
        out.to_str().unwrap(),
        "--width",
        "80",
        "--height",
        "50",
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let err = stderr(&o);
    for want in [
        "primary",
        "shadow",
        "reflection",
        "refraction",
        "Mrays/s",
        "peak memory",
        "build",
        "render",
    ] {
        assert!(err.contains(want), "missing '{want}' in: {err}");
    }
}

#[test]
fn validate_passes_on_the_default_scene_and_writes_json() {
    if whitted::accel::Backend::available().len() < 2 {
        return;
    }
    let json = tmp("validate.json");
    let o = whitted(&[
        "validate",
        &default_scene(),
        "--rays",
        "5000",
        "--json",
        json.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stdout));
    let out = String::from_utf8_lossy(&o.stdout);
    assert!(out.contains("PASS") && out.contains("PSNR"), "{out}");
    let v: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(&json).unwrap()).unwrap();
    for family in ["primary", "secondary", "shadow", "random"] {
        assert!(
            v["families"][family]["agreement"].as_f64().unwrap() >= 0.999,
            "{family}"
        );
    }
    assert_eq!(v["passed"], true);
}

#[test]
fn bench_writes_the_documented_json_and_svg() {
    let (json, svg) = (tmp("bench.json"), tmp("bench.svg"));
    let o = whitted(&[
        "bench",
        &default_scene(),
        "--reps",
        "1",
        "--resolution",
        "64x40",
        "--json",
        json.to_str().unwrap(),
        "--plot",
        svg.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let v: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(&json).unwrap()).unwrap();
    let input = &v["inputs"][0];
    assert_eq!(input["triangles"], 1600);
    assert!(input["agreement"].as_f64().is_some());
    for b in whitted::accel::Backend::available() {
        for key in [
            "build_ms",
            "primary_mrays",
            "incoherent_mrays",
            "shadow_mrays",
            "bytes_per_prim",
        ] {
            assert!(
                input["backends"][b.name()][key].as_f64().is_some_and(|x| x > 0.0),
                "{b} {key}"
            );
        }
    }
    assert!(std::fs::read_to_string(&svg).unwrap().starts_with("<svg"));
}

#[test]
fn info_reports_counts_and_parser_speeds() {
    let obj = common::repo().join("scenes/assets/knot.obj");
    let o = whitted(&["info", obj.to_str().unwrap(), "--compare-parsers"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let out = String::from_utf8_lossy(&o.stdout);
    for want in [
        "triangles  1156",
        "vertices   578",
        "bounds",
        "copper",
        "memory",
        "tobj",
        "fast",
    ] {
        assert!(out.contains(want), "missing '{want}' in {out}");
    }
}
