//! Environment maps and alpha: what rays that leave the scene see (directly, in a mirror, as
//! the ambient term), the files and flags that name them and their bad input, and coverage
//! written as alpha in PNG and EXR.

use crate::common;

use glam::Vec3;
use std::path::{Path, PathBuf};
use std::process::{Command, Output};
use whitted::accel::{self, Backend};
use whitted::render::{output, render, RenderOptions};
use whitted::scene::Scene;
use whitted::settings::TextureFilter;
use whitted::tools::sky::{sky_radiance, write_sky};

fn whitted(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_whitted"))
        .args(args)
        .output()
        .expect("run whitted")
}

/// A scratch folder holding `sky.exr`, the generated sky (written once for all the tests).
fn sky_dir() -> PathBuf {
    static WRITTEN: std::sync::OnceLock<PathBuf> = std::sync::OnceLock::new();
    WRITTEN
        .get_or_init(|| {
            let d = common::scratch("environment");
            write_sky(&d.join("sky.exr"), 256).unwrap();
            d
        })
        .clone()
}

/// Where the ray through pixel `(x, y)` of `s` goes after the mirror sphere of radius 1 at
/// the origin.
fn reflected(s: &Scene, x: u32, y: u32) -> Vec3 {
    let ray = s.camera().rays(64, 48).ray(x as f32 + 0.5, y as f32 + 0.5);
    let (o, d) = (ray.origin, ray.dir);
    let b = o.dot(d);
    let t = -b - (b * b - (o.dot(o) - 1.0)).sqrt();
    let n = (o + t * d).normalize();
    d - 2.0 * d.dot(n) * n
}

/// A 64 x 48 view down −Z of a mirror sphere (radius 1 at the origin), under `extra`.
fn scene(d: &Path, extra: &str) -> Scene {
    let text = format!(
        "[camera]\nposition = [0, 0, 5]\nlook_at = [0, 0, 0]\nfov = 60\n\n[render]\nwidth = 64\nheight = 48\nmax_depth = 2\n\n\
         [materials.mirror]\nkd = 0\nka = 0\nkr = 1\n\n[[objects]]\nkind = \"sphere\"\ncenter = [0, 0, 0]\nradius = 1\nmaterial = \"mirror\"\n\n{extra}"
    );
    Scene::from_toml_str(&text, d).unwrap()
}

fn pixel(s: &Scene, x: u32, y: u32) -> Vec3 {
    let a = accel::build(s, Backend::default_available()).unwrap();
    render(s, a.as_ref(), &RenderOptions::default()).unwrap().0.get(x, y)
}

#[test]
fn rays_leaving_the_scene_see_the_environment_directly_and_in_a_mirror() {
    let d = sky_dir();
    let mut s = scene(&d, "[environment]\npath = \"sky.exr\"\nintensity = 2\n");
    s.settings.texture_filter = TextureFilter::Bilinear;
    assert!(
        s.sources.iter().any(|p| p.ends_with("sky.exr")),
        "the map is one of the scene's files"
    );
    // The top-left corner looks up and left, past the sphere.
    let ray = s.camera().rays(64, 48).ray(0.5, 0.5);
    let want = 2.0 * sky_radiance(ray.dir);
    let got = pixel(&s, 0, 0);
    assert!((got - want).length() < 0.05 * want.length(), "{got} {want}");
    // The sphere reflects what lies around and behind the camera.
    for (x, y) in [(32, 20), (29, 23), (35, 27)] {
        let want = 2.0 * sky_radiance(reflected(&s, x, y));
        let got = pixel(&s, x, y);
        assert!((got - want).length() < 0.05 * want.length(), "({x}, {y}): {got} {want}");
    }
    // Turned half a turn, the environment shows at each direction what lay opposite.
    let mut turned = scene(&d, "[environment]\npath = \"sky.exr\"\nintensity = 2\nrotate = 180\n");
    turned.settings.texture_filter = TextureFilter::Bilinear;
    let r = reflected(&turned, 32, 20);
    let want = 2.0 * sky_radiance(Vec3::new(-r.x, r.y, -r.z));
    let got = pixel(&turned, 32, 20);
    assert!((got - want).length() < 0.05 * want.length(), "{got} {want}");
}

#[test]
fn ambient_takes_the_environments_mean_only_when_asked() {
    let d = sky_dir();
    let grey = "[materials.grey]\nkd = 0.5\n\n[[objects]]\nkind = \"sphere\"\ncenter = [0, 0, 0]\nradius = 1.5\nmaterial = \"grey\"\n";
    let with = scene(
        &d,
        &format!("[environment]\npath = \"sky.exr\"\nambient = true\n\n{grey}"),
    );
    let without = scene(&d, &format!("[environment]\npath = \"sky.exr\"\n\n{grey}"));
    let mean = with.environment.as_ref().unwrap().mean();
    // No lights: only the ambient term, ka (= kd) times Ia.
    let lit = pixel(&with, 32, 24);
    assert!((lit - 0.5 * mean).length() < 1e-4, "{lit} {mean}");
    assert!((pixel(&without, 32, 24) - Vec3::splat(0.5 * 0.1)).length() < 1e-5);
}

#[test]
fn the_command_line_names_bad_environment_files_and_writes_nothing() {
    let d = sky_dir();
    let scene_file = d.join("mirror.toml");
    std::fs::write(
        &scene_file,
        "[camera]\nposition = [0, 0, 5]\nlook_at = [0, 0, 0]\n[[objects]]\nkind = \"sphere\"\ncenter = [0, 0, 0]\nradius = 1\n",
    )
    .unwrap();
    let out = d.join("out.png");
    let bad = d.join("not-an-image.exr");
    std::fs::write(&bad, "this is text").unwrap();
    for (what, args) in [
        ("missing", vec!["--environment", "no-such-sky.exr"]),
        ("undecodable", vec!["--environment", bad.to_str().unwrap()]),
    ] {
        let mut all = vec!["render", scene_file.to_str().unwrap(), "-o", out.to_str().unwrap()];
        all.extend(args);
        let o = whitted(&all);
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "{what}: {err}");
        assert!(
            err.contains("environment map") && (err.contains("no-such-sky.exr") || err.contains("not-an-image.exr")),
            "{what}: {err}"
        );
        assert!(!out.exists(), "{what}: no image is written");
    }
    // In a scene file: the key's line and the file.
    let broken = d.join("broken.toml");
    std::fs::write(
        &broken,
        "[camera]\nposition = [0, 0, 5]\nlook_at = [0, 0, 0]\n[environment]\npath = \"nowhere.hdr\"\n",
    )
    .unwrap();
    let o = whitted(&["render", broken.to_str().unwrap(), "-o", out.to_str().unwrap()]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(err.contains("line 5") && err.contains("nowhere.hdr"), "{err}");
    // A good one renders, and changes what the background shows.
    let sky = d.join("sky.exr");
    let o = whitted(&[
        "render",
        scene_file.to_str().unwrap(),
        "-o",
        out.to_str().unwrap(),
        "--environment",
        sky.to_str().unwrap(),
        "-q",
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let img = image::open(&out).unwrap().to_rgb8();
    assert_ne!(img.get_pixel(0, 0).0, [0, 0, 0], "the sky, not the black background");
    // `whitted info` counts the map and its pyramid (256 x 128 RGB floats: 384 KiB, and a third).
    let with_sky = d.join("with-sky.toml");
    std::fs::write(&with_sky, "[camera]\nposition = [0, 0, 5]\nlook_at = [0, 0, 0]\n[environment]\npath = \"sky.exr\"\n[[objects]]\nkind = \"sphere\"\ncenter = [0, 0, 0]\nradius = 1\n").unwrap();
    let o = whitted(&["info", with_sky.to_str().unwrap()]);
    let text = String::from_utf8_lossy(&o.stdout);
    assert!(
        text.contains("environment") && text.contains("(256x128), 0.38 MiB + 0.13 MiB of mip pyramids (33% more; ewa)"),
        "{text}"
    );
}

#[test]
fn alpha_is_coverage_straight_in_png_and_premultiplied_in_exr() {
    let d = sky_dir();
    let mut s = scene(&d, "[environment]\npath = \"sky.exr\"\n");
    s.settings.alpha = true;
    s.settings.samples = 16;
    let a = accel::build(&s, Backend::default_available()).unwrap();
    let film = render(&s, a.as_ref(), &RenderOptions::default()).unwrap().0;
    let alphas = film.alphas();
    let at = |x: u32, y: u32| alphas[(y * 64 + x) as usize];
    assert_eq!(at(0, 0), 0.0, "the environment seen directly is transparent");
    assert_eq!(at(32, 24), 1.0, "the sphere is opaque");
    assert!(
        alphas.iter().any(|&a| a > 0.05 && a < 0.95),
        "its edge is partly covered"
    );
    // What the camera sees of the environment adds no colour; the mirror still reflects it.
    assert_eq!(film.get(0, 0), Vec3::ZERO);
    assert!(film.get(32, 24).max_element() > 0.1);
    let png = d.join("alpha.png");
    let exr = d.join("alpha.exr");
    output::write(&png, &film, &s.settings).unwrap();
    output::write(&exr, &film, &s.settings).unwrap();
    let rgba = image::open(&png).unwrap();
    assert_eq!(rgba.color(), image::ColorType::Rgba8);
    let rgba = rgba.to_rgba8();
    assert_eq!(rgba.get_pixel(0, 0).0[3], 0);
    assert_eq!(rgba.get_pixel(32, 24).0[3], 255);
    // EXR: an A channel, colour premultiplied; read back, the same film.
    let (back, _) = output::read_exr(&exr).unwrap();
    assert!(back.has_alpha());
    assert_eq!(back.alphas(), alphas);
    // Straight PNG colour is the premultiplied colour over alpha.
    let (x, y) = (0..64u32)
        .flat_map(|x| (0..48u32).map(move |y| (x, y)))
        .find(|&(x, y)| at(x, y) > 0.3 && at(x, y) < 0.7)
        .unwrap();
    let straight = film.get(x, y) / at(x, y);
    let p = rgba.get_pixel(x, y).0;
    assert_eq!(p[0], output::to_srgb8(straight.x));
    assert_eq!(p[3], (at(x, y) * 255.0).round() as u8);
}
