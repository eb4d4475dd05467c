//! The `whitted` binary end to end: renders, and bad input that exits non-zero with a clear
//! message and leaves no output file.

use crate::common;

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn whitted(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_whitted"))
        .args(args)
        .output()
        .expect("run whitted")
}

fn tmp(name: &str) -> PathBuf {
    common::scratch("cli").join(name)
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
        "width must be from 1 to 65535, got 0",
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
    let bmp = tmp("x.bmp");
    assert_bad_input(&["render", &default_scene(), "-o", bmp.to_str().unwrap()], &bmp, ".png");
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
fn validate_holds_on_a_real_3ds_max_export_with_coincident_faces() {
    // regr01.obj (assimp's test models, written by 3ds Max) has duplicated coplanar faces and
    // walls the shadow rays start on: its ties and hits at the origin are explained, not faults.
    // At the default ray count, some shadow rays cross one of its surfaces at a low angle, where
    // the two tests' distances differ by more than the plain rounding bound (about 1.3 times it):
    // the bound widens with the angle for hits on the same surface.
    if whitted::accel::Backend::available().len() < 2 {
        return;
    }
    let o = whitted(&["validate", "tests/data/assimp/regr01.obj"]);
    let out = String::from_utf8_lossy(&o.stdout);
    assert!(o.status.success() && out.contains("PASS"), "{out}");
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
            "coherent_shadow_mrays",
            "bytes_per_prim",
        ] {
            assert!(
                input["backends"][b.name()][key].as_f64().is_some_and(|x| x > 0.0),
                "{b} {key}"
            );
        }
        let f = &input["backends"][b.name()];
        let (median, range) = (f["build_ms"].as_f64().unwrap(), &f["build_ms_range"]);
        let (fastest, slowest) = (range[0].as_f64().unwrap(), range[1].as_f64().unwrap());
        assert!(
            fastest <= median && median <= slowest,
            "{b} build {fastest} {median} {slowest}"
        );
    }
    if whitted::accel::Backend::available().len() == 2 {
        // Per-repetition time ratios of the two backends, with their range.
        for kind in ["primary", "coherent_primary", "incoherent", "shadow"] {
            let r = &input["time_ratios"][kind];
            let [min, median, max] = ["min", "median", "max"].map(|k| r[k].as_f64().unwrap_or(f64::NAN));
            assert!(0.0 < min && min <= median && median <= max, "{kind}: {r}");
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
        "whitted",
    ] {
        assert!(out.contains(want), "missing '{want}' in {out}");
    }
}

/// The README's scene example, with its mesh path made absolute.
fn readme_scene() -> String {
    let readme = std::fs::read_to_string(common::repo().join("README.md")).unwrap();
    let start = readme.find("## Scene files").expect("README has a scene section");
    let block = &readme[start..];
    let open = block.find("```toml\n").expect("a toml block") + "```toml\n".len();
    let close = block[open..].find("```").unwrap();
    let mesh = common::repo().join("scenes/assets/torus.obj");
    block[open..open + close].replace("\"assets/torus.obj\"", &format!("{:?}", mesh.display().to_string()))
}

#[test]
fn the_readmes_scene_example_renders_as_written() {
    let text = readme_scene();
    let scene = whitted::scene::Scene::from_toml_str(&text, Path::new(".")).unwrap();
    // The floor uses its checker material, and every light kind is there.
    let plane = scene
        .objects
        .iter()
        .find(|o| matches!(o.shape, whitted::scene::Shape::Plane(_)))
        .unwrap();
    assert_eq!(scene.materials[plane.material as usize].name, "floor");
    assert!(scene
        .lights
        .iter()
        .any(|l| matches!(l, whitted::scene::Light::Spot { .. })));
    let file = tmp("readme.toml");
    std::fs::write(&file, &text).unwrap();
    let out = tmp("readme.png");
    let o = whitted(&[
        "render",
        file.to_str().unwrap(),
        "-o",
        out.to_str().unwrap(),
        "--width",
        "96",
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    // --width alone keeps the scene's 4:3.
    let img = image::open(&out).unwrap().to_rgb8();
    assert_eq!(img.dimensions(), (96, 72));
    // Both checker colours show on the floor (the lower rows).
    let floor: Vec<_> = (60..72)
        .flat_map(|y| (0..96).map(move |x| (x, y)))
        .map(|(x, y)| *img.get_pixel(x, y))
        .collect();
    let yellowish = floor.iter().any(|p| p[0] > 60 && p[1] > 60 && p[2] < p[1] / 2);
    let reddish = floor
        .iter()
        .any(|p| p[0] > 80 && (p[1] as u32) * 10 < (p[0] as u32) * 6);
    assert!(yellowish && reddish, "the floor should show the checker");
}

/// A small scene file: one sphere over one plane, one light (or none), extra text appended.
fn small_scene(name: &str, lights: bool, extra: &str) -> PathBuf {
    let light = if lights {
        "[[lights]]\nkind = \"point\"\nposition = [2, 4, 4]\nintensity = 1\n"
    } else {
        ""
    };
    let text = format!(
        "[camera]\nposition = [0, 1, 5]\nlook_at = [0, 0, 0]\n[render]\nwidth = 32\nheight = 24\n{light}\
         [[objects]]\nkind = \"sphere\"\ncenter = [0, 0.5, 0]\nradius = 0.5\n\
         [[objects]]\nkind = \"plane\"\nnormal = [0, 1, 0]\npoint = [0, 0, 0]\n{extra}"
    );
    let p = tmp(name);
    std::fs::write(&p, text).unwrap();
    p
}

#[test]
fn aovs_written_are_exactly_those_asked_for() {
    use exr::prelude::*;
    let s = small_scene("aovs.toml", true, "");
    for (list, want) in [
        ("depth", vec!["B", "G", "R", "Z"]),
        (
            "normal,albedo",
            vec!["B", "G", "N.X", "N.Y", "N.Z", "R", "albedo.B", "albedo.G", "albedo.R"],
        ),
    ] {
        let out = tmp(&format!("aov-{list}.exr"));
        let o = whitted(&[
            "render",
            s.to_str().unwrap(),
            "-o",
            out.to_str().unwrap(),
            "--aov",
            list,
        ]);
        assert!(o.status.success(), "{}", stderr(&o));
        let image = read_all_flat_layers_from_file(&out).unwrap();
        let mut names: Vec<String> = image.layer_data[0]
            .channel_data
            .list
            .iter()
            .map(|c| c.name.to_string())
            .collect();
        names.sort();
        assert_eq!(names, want, "--aov {list}");
    }
}

#[test]
fn statistics_say_what_was_done_in_plain_words() {
    let s = small_scene("stats.toml", true, "");
    let out = tmp("stats-plain.png");
    let o = whitted(&["render", s.to_str().unwrap(), "-o", out.to_str().unwrap()]);
    let err = stderr(&o);
    assert!(o.status.success(), "{err}");
    assert!(err.contains("0 triangles, 1 sphere, 1 plane |"), "{err}");
    assert!(!err.contains("0 MB/s"), "{err}");
    // Adaptive sampling reports what it actually traced.
    let o = whitted(&[
        "render",
        s.to_str().unwrap(),
        "-o",
        out.to_str().unwrap(),
        "--adaptive",
        "0.01",
    ]);
    let err = stderr(&o);
    let per_pixel: f64 = err
        .split("adaptive (threshold 0.01): ")
        .nth(1)
        .and_then(|rest| rest.split(' ').next())
        .and_then(|n| n.parse().ok())
        .unwrap_or_else(|| panic!("no rays per pixel in: {err}"));
    assert!(per_pixel > 1.0, "{err}");
    assert!(!err.contains(" spp"), "{err}");
    // The PNG says it is sRGB.
    let bytes = std::fs::read(&out).unwrap();
    assert!(bytes.windows(4).any(|w| w == b"sRGB"), "no sRGB chunk");
    // --quiet: nothing; --verbose: the settings too.
    let o = whitted(&["render", s.to_str().unwrap(), "-o", out.to_str().unwrap(), "--quiet"]);
    assert!(o.status.success() && o.stderr.is_empty(), "{}", stderr(&o));
    let o = whitted(&["render", s.to_str().unwrap(), "-o", out.to_str().unwrap(), "--verbose"]);
    assert!(stderr(&o).contains("1 sample per pixel, depth 5"), "{}", stderr(&o));
}

#[test]
fn likely_mistakes_are_warned_about_once() {
    let out = tmp("warn.png");
    let o = out.to_str().unwrap();
    let cases: Vec<(PathBuf, Vec<&str>, &str)> = vec![
        (small_scene("nolights.toml", false, ""), vec![], "no lights"),
        (
            small_scene("unused.toml", true, "[materials.spare]\nkd = 0.5\n"),
            vec![],
            "material 'spare' is not used",
        ),
        (
            small_scene(
                "hot.toml",
                true,
                "[materials.hot]\nkr = 1.5\n[[objects]]\nkind = \"sphere\"\ncenter = [1, 0.5, 0]\nradius = 0.3\nmaterial = \"hot\"\n",
            ),
            vec![],
            "kr above 1",
        ),
        (small_scene("half.toml", true, ""), vec!["--half"], "--half only changes EXR"),
    ];
    for (scene, extra, want) in &cases {
        let mut args = vec!["render", scene.to_str().unwrap(), "-o", o];
        args.extend(extra);
        let r = whitted(&args);
        let err = stderr(&r);
        assert!(r.status.success(), "{err}");
        assert_eq!(err.matches(want).count(), 1, "expected '{want}' once in: {err}");
    }
    if whitted::accel::Backend::available().len() > 1 {
        let s = small_scene("native.toml", true, "");
        let r = whitted(&[
            "render",
            s.to_str().unwrap(),
            "-o",
            o,
            "--backend",
            "native",
            "--embree-compact",
        ]);
        assert!(
            stderr(&r).contains("do nothing with --backend native"),
            "{}",
            stderr(&r)
        );
    }
    let r = whitted(&["info", &default_scene(), "--compare-parsers"]);
    assert!(stderr(&r).contains("not an .obj"), "{}", stderr(&r));
    let obj = tmp("gen.obj");
    let r = whitted(&["generate", "torus", "-o", obj.to_str().unwrap(), "--objects", "4"]);
    assert!(
        stderr(&r).contains("--objects only splits the terrain"),
        "{}",
        stderr(&r)
    );
    let r = whitted(&["generate", "torus", "-o", obj.to_str().unwrap(), "--triangles", "0"]);
    assert!(
        r.status.success() && stderr(&r).contains("--triangles 0"),
        "{}",
        stderr(&r)
    );
}

#[test]
fn output_paths_are_checked_before_any_work() {
    for args in [
        vec!["bench", "sphere-10k", "--json", "/nonexistent-dir/x.json"],
        vec!["bench", "sphere-10k", "--plot", "chart.png"],
        vec!["validate", "scenes/default.toml", "--json", "/nonexistent-dir/v.json"],
        vec!["render", "scenes/default.toml", "-o", "/nonexistent-dir/x.png"],
        vec!["render", "scenes/default.toml", "-o", "x.bmp"],
        vec!["generate", "torus", "-o", "/nonexistent-dir/t.obj"],
    ] {
        let o = Command::new(env!("CARGO_BIN_EXE_whitted"))
            .args(&args)
            .current_dir(common::repo())
            .output()
            .unwrap();
        let err = stderr(&o);
        assert_eq!(o.status.code(), Some(2), "{args:?}: {err}");
        let path = args.last().unwrap();
        assert!(err.contains(path), "{args:?}: the message should name {path}: {err}");
        // Refused before the work: bench and validate print their results on stdout.
        assert!(
            o.stdout.is_empty(),
            "{args:?}: nothing should be done: {}",
            String::from_utf8_lossy(&o.stdout)
        );
        assert!(!err.contains("bench:"), "{args:?}: the bench started: {err}");
    }
}

#[test]
fn help_states_formats_defaults_and_units() {
    let o = whitted(&["render", "--help"]);
    let help = String::from_utf8_lossy(&o.stdout);
    for want in [
        "PNG",
        "EXR",
        "pixels",
        "comma-separated",
        "aspect ratio",
        "next to the input",
        "stops",
    ] {
        assert!(help.contains(want), "render --help lacks '{want}':\n{help}");
    }
    let o = whitted(&["--help"]);
    let help = String::from_utf8_lossy(&o.stdout);
    assert!(help.contains("PNG or EXR") && help.contains("--quiet"), "{help}");
}

#[test]
fn validate_counts_shadow_rays_in_scenes_with_glass() {
    if whitted::accel::Backend::available().len() < 2 {
        return;
    }
    // The showcase has a glass sphere: its shadow rays pass through transparent occluders.
    let json = tmp("validate-glass.json");
    let scene = common::repo().join("scenes/showcase.toml");
    let o = whitted(&[
        "validate",
        scene.to_str().unwrap(),
        "--rays",
        "3000",
        "--json",
        json.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stdout));
    let v: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(&json).unwrap()).unwrap();
    let shadow = v["families"]["shadow"]["rays"].as_u64().unwrap();
    let secondary = v["families"]["secondary"]["rays"].as_u64().unwrap();
    assert!(shadow > 1000, "shadow rays: {shadow}");
    // Shadow rays are not counted as secondary: fewer secondary rays than shadow rays here.
    assert!(secondary < shadow, "secondary {secondary}, shadow {shadow}");
}

#[test]
fn the_camera_can_be_set_from_the_command_line() {
    let s = small_scene("camera.toml", true, "");
    let (a, b, c) = (tmp("cam-a.png"), tmp("cam-b.png"), tmp("cam-c.png"));
    let o = s.to_str().unwrap();
    // The scene's own camera given again changes nothing; another one does.
    assert!(whitted(&["render", o, "-o", a.to_str().unwrap()]).status.success());
    let same = ["--camera-position", "0,1,5", "--look-at", "0,0,0", "--fov", "45"];
    assert!(
        whitted(&[&["render", o, "-o", b.to_str().unwrap()][..], &same[..]].concat())
            .status
            .success()
    );
    assert_eq!(std::fs::read(&a).unwrap(), std::fs::read(&b).unwrap());
    let moved = ["--camera-position", "-3,2,4", "--fov", "30"];
    assert!(
        whitted(&[&["render", o, "-o", c.to_str().unwrap()][..], &moved[..]].concat())
            .status
            .success()
    );
    assert_ne!(std::fs::read(&a).unwrap(), std::fs::read(&c).unwrap());
    // A bare mesh seen from inside-out is possible too; impossible cameras are refused.
    let knot = common::repo().join("scenes/assets/knot.obj");
    let k = knot.to_str().unwrap();
    let out = tmp("cam-knot.png");
    let ok = whitted(&[
        "render",
        k,
        "-o",
        out.to_str().unwrap(),
        "--width",
        "32",
        "--camera-position",
        "0,4,0.01",
    ]);
    assert!(ok.status.success(), "{}", stderr(&ok));
    for (args, want) in [
        (
            vec!["--camera-position", "0,0,0", "--look-at", "0,0,0"],
            "--camera-position/--look-at/--fov",
        ),
        (vec!["--fov", "200"], "not between 0 and 180"),
        (vec!["--look-at", "1,2"], "not x,y,z"),
        (vec!["--camera-position", "0,nan,1"], "not a finite number"),
    ] {
        let bad = tmp("cam-bad.png");
        let r = whitted(&[&["render", o, "-o", bad.to_str().unwrap()][..], &args[..]].concat());
        assert_eq!(r.status.code(), Some(2), "{args:?}: {}", stderr(&r));
        assert!(stderr(&r).contains(want), "{args:?}: {}", stderr(&r));
        assert!(!bad.exists());
    }
}

#[test]
fn a_closed_stdout_ends_the_command_quietly() {
    // The pipe's read end is closed before `info` writes its first line.
    let mut child = Command::new(env!("CARGO_BIN_EXE_whitted"))
        .args(["info", &default_scene()])
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    drop(child.stdout.take());
    let out = child.wait_with_output().unwrap();
    let err = stderr(&out);
    assert!(!err.contains("panicked"), "{err}");
    assert_eq!(out.status.code(), Some(141), "{err}");
}

/// A closed room (faces turned inward) with a block in it: an interior.
fn room(path: &Path) {
    let mut text = String::new();
    let mut base = 0;
    for ((x0, y0, z0, x1, y1, z1), inward) in [
        ((-5.0, 0.0, -4.0, 5.0, 3.0, 4.0), true),
        ((-1.0, 0.0, -1.0, 1.0, 0.8, 1.0), false),
    ] {
        for x in [x0, x1] {
            for y in [y0, y1] {
                for z in [z0, z1] {
                    text += &format!("v {x} {y} {z}\n");
                }
            }
        }
        for q in [
            [0, 1, 3, 2],
            [4, 6, 7, 5],
            [0, 4, 5, 1],
            [2, 3, 7, 6],
            [0, 2, 6, 4],
            [1, 5, 7, 3],
        ] {
            let q: Vec<usize> = if inward {
                q.iter().rev().copied().collect()
            } else {
                q.to_vec()
            };
            text += &format!(
                "f {} {} {} {}\n",
                q[0] + base + 1,
                q[1] + base + 1,
                q[2] + base + 1,
                q[3] + base + 1
            );
        }
        base += 8;
    }
    std::fs::write(path, text).unwrap();
}

fn mean_brightness(path: &Path) -> f64 {
    let img = image::open(path).unwrap().to_rgb8();
    img.pixels().map(|p| p[0] as f64).sum::<f64>() / (img.width() * img.height()) as f64
}

#[test]
fn an_interior_gets_a_headlight_and_lights_from_the_command_line() {
    let obj = tmp("room.obj");
    room(&obj);
    let size = ["--width", "64", "--height", "48"];
    let inside = ["--camera-position", "-4,1.6,3.5", "--look-at", "0,0.5,0"];
    let run = |out: &str, extra: &[&str]| {
        let out = tmp(out);
        let camera = if extra.contains(&"--camera-position") {
            &[][..]
        } else {
            &inside[..]
        };
        let o = whitted(
            &[
                &["render", obj.to_str().unwrap(), "-o", out.to_str().unwrap()][..],
                &size[..],
                camera,
                extra,
            ]
            .concat(),
        );
        assert!(o.status.success(), "{}", stderr(&o));
        (out, stderr(&o))
    };
    let (lit, err) = run("room-headlight.png", &[]);
    assert!(err.contains("an interior): a headlight lights it"), "{err}");
    // Without the headlight the directional lights outside cannot reach in: ambient only.
    let (dark, err) = run("room-dark.png", &["--ambient", "0.1", "--light", "dir:0,-1,0:0.5"]);
    assert!(!err.contains("headlight"), "{err}");
    let (lamp, _) = run(
        "room-lamp.png",
        &["--light", "point:0,2.8,0:0.8", "--light", "spot:4,2.5,3:0,0,0:0.5:40"],
    );
    let (b_lit, b_dark, b_lamp) = (mean_brightness(&lit), mean_brightness(&dark), mean_brightness(&lamp));
    assert!(
        b_lit > 2.0 * b_dark && b_lamp > 2.0 * b_dark,
        "{b_lit} {b_dark} {b_lamp}"
    );
    // The same room seen from outside its bounds has its default lights and no headlight notice.
    let (_, err) = run("room-outside.png", &["--camera-position", "0,20,30"]);
    assert!(!err.contains("headlight"), "{err}");
}

#[test]
fn bad_lights_ambient_and_up_axes_are_refused_by_name() {
    let out = tmp("refused.png");
    let obj = tmp("refused-room.obj");
    room(&obj);
    let o = obj.to_str().unwrap();
    for (flag, value, expect) in [
        ("--light", "lamp:0,0,0", "not a kind of light"),
        ("--light", "point:0,1", "needs three numbers"),
        ("--light", "point:0,1,0:-2", "negative"),
        ("--ambient", "-0.5", "negative"),
        ("--ambient", "nan", "must be finite and non-negative"),
        ("--up", "w", "not an axis"),
    ] {
        assert_bad_input(&["render", o, "-o", out.to_str().unwrap(), flag, value], &out, expect);
    }
    assert_bad_input(
        &["render", &default_scene(), "-o", out.to_str().unwrap(), "--up", "z"],
        &out,
        "turns a bare mesh",
    );
}

#[test]
fn a_z_up_mesh_stands_up_and_is_framed_from_its_front() {
    // A slab 1 wide, 0.2 deep and 4 tall along +Z, its front face (-Y) marked by a notch.
    let obj = tmp("tower.obj");
    std::fs::write(
        &obj,
        "v -0.5 -0.1 0\nv 0.5 -0.1 0\nv 0.5 0.1 0\nv -0.5 0.1 0\nv -0.5 -0.1 4\nv 0.5 -0.1 4\nv 0.5 0.1 4\nv -0.5 0.1 4\n\
         f 1 2 6 5\nf 2 3 7 6\nf 3 4 8 7\nf 4 1 5 8\nf 5 6 7 8\nf 4 3 2 1\n",
    )
    .unwrap();
    let s = whitted::scene::Scene::load_with_up(&obj, whitted::scene::UpAxis::Z).unwrap();
    let b = s.geometry_bounds();
    assert!((b.max.y - b.min.y - 4.0).abs() < 1e-5, "{b:?}");
    assert!((b.max.z - b.min.z - 0.2).abs() < 1e-5, "{b:?}");
    let c = s.camera();
    assert!(c.position.z > b.max.z + 1.0, "from the front (+Z): {c:?}");
    // Rendered, it is taller than wide.
    let out = tmp("tower.png");
    let o = whitted(&[
        "render",
        obj.to_str().unwrap(),
        "-o",
        out.to_str().unwrap(),
        "--up",
        "z",
        "--width",
        "60",
        "--height",
        "60",
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let img = image::open(&out).unwrap().to_rgb8();
    let bg = *img.get_pixel(0, 0);
    let (mut xs, mut ys) = (Vec::new(), Vec::new());
    for (x, y, p) in img.enumerate_pixels() {
        if *p != bg {
            xs.push(x);
            ys.push(y);
        }
    }
    let span = |v: &[u32]| v.iter().max().unwrap() - v.iter().min().unwrap();
    assert!(span(&ys) > 2 * span(&xs), "{} tall, {} wide", span(&ys), span(&xs));
}

/// docs/scene.md's settings table is the one `whitted::settings` makes, and the README's
/// command-line summary names every settings flag.
#[test]
fn the_settings_reference_is_the_settings_type() {
    let scene_md = std::fs::read_to_string(common::repo().join("docs/scene.md")).unwrap();
    let table = whitted::settings::reference_table();
    assert!(
        scene_md.contains(&table),
        "docs/scene.md's settings table has drifted from whitted::settings; it should read:\n{table}"
    );
    let readme = std::fs::read_to_string(common::repo().join("README.md")).unwrap();
    for key in whitted::settings::KEYS {
        assert!(
            readme.contains(&key.flag()),
            "README.md does not mention {}",
            key.flag()
        );
    }
}

/// A key in the scene's `[render]` and its flag are one setting: the same image either way,
/// and the flag wins over the key.
#[test]
fn render_keys_and_their_flags_are_one_setting() {
    // Copies of the default scene elsewhere: its meshes' paths made absolute.
    let assets = common::repo().join("scenes/assets/");
    let base = std::fs::read_to_string(default_scene())
        .unwrap()
        .replace("path = \"assets/", &format!("path = \"{}", assets.display()));
    let keyed = tmp("keyed.toml");
    let with_keys = base.replace("[render]", "[render]\nexposure = 1\nseed = 3\nbackend = \"native\"");
    assert_ne!(with_keys, base, "the default scene has a [render] table");
    std::fs::write(&keyed, with_keys).unwrap();
    let size = ["--width", "64", "--height", "48", "--samples", "4"];
    let (a, b, c) = (tmp("keyed.png"), tmp("flagged.png"), tmp("overridden.png"));
    let run = |scene: &str, out: &Path, extra: &[&str]| {
        let mut args = vec!["render", "-q", scene, "-o", out.to_str().unwrap()];
        args.extend_from_slice(&size);
        args.extend_from_slice(extra);
        let o = whitted(&args);
        assert!(o.status.success(), "{args:?}: {}", stderr(&o));
    };
    run(keyed.to_str().unwrap(), &a, &[]);
    let flags = ["--exposure", "1", "--seed", "3", "--backend", "native"];
    run(&default_scene(), &b, &flags);
    assert_eq!(std::fs::read(&a).unwrap(), std::fs::read(&b).unwrap());
    run(keyed.to_str().unwrap(), &c, &["--exposure", "0"]);
    assert_ne!(
        std::fs::read(&a).unwrap(),
        std::fs::read(&c).unwrap(),
        "--exposure 0 overrides the key"
    );
    // AOVs the scene asks for need an EXR, as the flag's do.
    let aov_scene = tmp("aov-key.toml");
    std::fs::write(&aov_scene, base.replace("[render]", "[render]\naovs = [\"depth\"]")).unwrap();
    assert_bad_input(
        &[
            "render",
            aov_scene.to_str().unwrap(),
            "-o",
            tmp("aov-key.png").to_str().unwrap(),
        ],
        &tmp("aov-key.png"),
        "AOVs (depth) need an .exr output",
    );
}

/// The command line's rough edges, each with a sentence that says what went wrong (and a
/// suggestion where there is one), exit 2 and nothing written; and every subcommand's help
/// shows an example.
#[test]
fn rough_edges_each_get_a_sentence() {
    let dir = tmp("rough");
    std::fs::create_dir_all(&dir).unwrap();
    let file = |name: &str, body: &str| {
        let p = dir.join(name);
        std::fs::write(&p, body).unwrap();
        p.to_str().unwrap().to_string()
    };
    let cases = [
        (file("empty.obj", ""), "is empty"),
        (file("empty.toml", ""), "is empty"),
        (file("lib.mtl", "newmtl a\nKd 1 0 0\n"), "is a material library"),
        (file("tex.png", "not really a png"), "is an image"),
        (file("rows.csv", "0,0,0,0,0,0,1\n"), "placements file"),
        (file("scene.gltf", "{}"), "glTF"),
        (dir.to_str().unwrap().to_string(), "is a directory"),
        (
            file(
                "typo.toml",
                "[camera]\nposition = [0, 0, 5]\nlook_at = [0, 0, 0]\n[render]\nsampels = 4\n",
            ),
            "did you mean `samples`?",
        ),
        (
            file(
                "typo-camera.toml",
                "[camera]\npositon = [0, 0, 5]\nlook_at = [0, 0, 0]\n",
            ),
            "did you mean `position`?",
        ),
    ];
    let out = tmp("rough.png");
    for (input, want) in &cases {
        assert_bad_input(&["render", input, "-o", out.to_str().unwrap()], &out, want);
    }
    // clap's own: an unknown flag names the closest one.
    assert_bad_input(
        &["render", &default_scene(), "-o", out.to_str().unwrap(), "--sample", "4"],
        &out,
        "--samples",
    );
    for sub in [
        "render", "generate", "bench", "validate", "info", "plan", "merge", "status",
    ] {
        let o = whitted(&[sub, "--help"]);
        assert!(o.status.success());
        let help = String::from_utf8_lossy(&o.stdout);
        assert!(help.contains("Example"), "`whitted {sub} --help` shows no example");
    }
}

/// `--exr-compression` picks the method: the same samples in every file, the compressed ones
/// smaller; an unknown method is refused before anything is loaded.
#[test]
fn exr_compression_methods_write_the_same_samples() {
    let scene = default_scene();
    let mut files = Vec::new();
    for method in ["none", "rle", "zip", "piz"] {
        let out = tmp(&format!("exr-method-{method}.exr"));
        let o = whitted(&[
            "render",
            &scene,
            "-o",
            out.to_str().unwrap(),
            "--width",
            "64",
            "--height",
            "48",
            "-q",
            "--exr-compression",
            method,
        ]);
        assert!(o.status.success(), "{method}: {}", stderr(&o));
        let (film, _) = whitted::render::output::read_exr(&out).unwrap();
        let bits: Vec<u32> = film
            .colors()
            .iter()
            .flat_map(|c| c.to_array().map(f32::to_bits))
            .collect();
        files.push((std::fs::metadata(&out).unwrap().len(), bits));
    }
    assert!(files.iter().all(|f| f.1 == files[0].1), "the methods' samples differ");
    assert!(files[2].0 < files[0].0, "zip is no smaller than none");
    let out = tmp("exr-method-bad.exr");
    let o = whitted(&[
        "render",
        &scene,
        "-o",
        out.to_str().unwrap(),
        "--exr-compression",
        "lzw",
    ]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(stderr(&o).contains("exr-compression"), "{}", stderr(&o));
    assert!(!out.exists());
}
