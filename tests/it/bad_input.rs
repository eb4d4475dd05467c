//! Bad input never hurts: a clear message, exit code 2, no panic, and no output file (an
//! existing one is left as it was). Also: interrupted renders leave nothing behind.

use crate::common;

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn whitted(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_whitted"))
        .args(args)
        .output()
        .expect("run whitted")
}

fn dir() -> PathBuf {
    common::scratch("bad-input")
}

fn write(name: &str, bytes: &[u8]) -> PathBuf {
    let p = dir().join(name);
    std::fs::write(&p, bytes).unwrap();
    p
}

/// Renders `input` and expects exit code 2, `expect` in the message, and no output file.
fn refused(input: &Path, extra: &[&str], expect: &str) {
    let out = dir().join(format!("{}.png", input.file_name().unwrap().to_string_lossy()));
    let _ = std::fs::remove_file(&out);
    let mut args = vec!["render", input.to_str().unwrap(), "-o", out.to_str().unwrap()];
    if !extra.iter().any(|a| *a == "--width" || *a == "--height") {
        args.extend(["--width", "16", "--height", "16"]);
    }
    args.extend_from_slice(extra);
    let o = whitted(&args);
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{}: {err}", input.display());
    assert!(
        err.to_lowercase().contains(&expect.to_lowercase()),
        "{}: expected '{expect}' in: {err}",
        input.display()
    );
    assert!(!err.contains("panicked"), "{err}");
    assert!(!out.exists(), "{}: an output file was written", input.display());
    assert_eq!(
        err.lines().filter(|l| l.contains("error")).count(),
        1,
        "one clear line: {err}"
    );
}

/// Renders `input` and expects success with `warning` on stderr.
fn accepted(input: &Path, warning: Option<&str>) {
    let out = dir().join(format!("{}.png", input.file_name().unwrap().to_string_lossy()));
    let o = whitted(&[
        "render",
        input.to_str().unwrap(),
        "-o",
        out.to_str().unwrap(),
        "--width",
        "16",
        "--height",
        "16",
    ]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(o.status.success(), "{}: {err}", input.display());
    if let Some(w) = warning {
        assert!(err.contains(w), "{}: expected warning '{w}' in: {err}", input.display());
    }
    assert!(out.exists());
}

const TRI: &str = "v 0 0 0\nv 1 0 0\nv 0 1 0\n";

#[test]
fn broken_obj_files_are_refused_clearly() {
    refused(&write("empty.obj", b""), &[], "empty.obj is empty");
    refused(
        &write("truncated.obj", b"v 0 0 0\nv 1 0 0\nv 0 1"),
        &[],
        "line 3: v needs three numbers",
    );
    refused(
        &write("oob.obj", format!("{TRI}f 1 2 9\n").as_bytes()),
        &[],
        "face refers to vertex 9",
    );
    refused(
        &write("negoob.obj", format!("{TRI}f -1 -2 -7\n").as_bytes()),
        &[],
        "face refers to vertex -7",
    );
    refused(
        &write("nan.obj", b"v 0 0 nan\nv 1 0 0\nv 0 1 0\nf 1 2 3\n"),
        &[],
        "non-finite",
    );
    refused(
        &write("inf.obj", b"v 0 0 inf\nv 1 0 0\nv 0 1 0\nf 1 2 3\n"),
        &[],
        "non-finite",
    );
    refused(
        &write("points.obj", format!("{TRI}p 1\nl 1 2\n").as_bytes()),
        &[],
        "only points and lines",
    );
    refused(
        &write("badface.obj", format!("{TRI}f 1 2 3\nf 1 2 x\n").as_bytes()),
        &[],
        "line 5: face corner 'x' is not an index",
    );
    let utf16: Vec<u8> = std::iter::once(0xFEFFu16)
        .chain(format!("{TRI}f 1 2 3\n").encode_utf16())
        .flat_map(|c| c.to_le_bytes())
        .collect();
    refused(&write("utf16.obj", &utf16), &[], "UTF-16");
    refused(
        &write("binary.obj", &[0u8, 159, 146, 150, 0, 1, 2, 255, 10]),
        &[],
        "binary.obj",
    );
    let d = dir().join("adir.obj");
    std::fs::create_dir_all(&d).unwrap();
    refused(&d, &[], "directory");
    refused(Path::new("/nonexistent/mesh.obj"), &[], "no such file");
}

#[test]
fn odd_but_valid_obj_files_render() {
    accepted(&write("bom.obj", format!("\u{feff}{TRI}f 1 2 3\n").as_bytes()), None);
    accepted(&write("nonewline.obj", format!("{TRI}f 1 2 3").as_bytes()), None);
    accepted(&write("negative.obj", format!("{TRI}f -3 -2 -1\n").as_bytes()), None);
    let long = format!("{TRI}# {}\nf 1 2 3\n", "x".repeat(4_000_000));
    accepted(&write("long.obj", long.as_bytes()), None);
    accepted(
        &write(
            "degenerate.obj",
            b"v 0 0 0\nv 1 0 0\nv 2 0 0\nv 0 1 0\nf 1 2 3\nf 1 2 4\n",
        ),
        Some("skipped 1 degenerate"),
    );
    accepted(
        &write(
            "nomtl.obj",
            format!("mtllib missing.mtl\n{TRI}usemtl x\nf 1 2 3\n").as_bytes(),
        ),
        Some("default material"),
    );
    write("broken.mtl", b"newmtl\nKd a b c\n");
    accepted(
        &write(
            "brokenmtl.obj",
            format!("mtllib broken.mtl\n{TRI}usemtl x\nf 1 2 3\n").as_bytes(),
        ),
        Some("line 2: Kd needs one or three numbers, got 'a b c' (skipped)"),
    );
}

fn scene(body: &str) -> String {
    format!("[camera]\nposition = [0, 0, 5]\nlook_at = [0, 0, 0]\n{body}")
}

#[test]
fn broken_scene_files_are_refused_clearly() {
    refused(&write("empty.toml", b""), &[], "empty.toml is empty");
    refused(&write("syntax.toml", b"[camera]\nposition = [0, 0, 5\n"), &[], "line 2");
    refused(&write("unknown.toml", scene("colour = 1\n").as_bytes()), &[], "colour");
    refused(
        &write("type.toml", b"[camera]\nposition = \"here\"\nlook_at = [0, 0, 0]\n"),
        &[],
        "position",
    );
    refused(
        &write("kind.toml", scene("[[objects]]\nkind = \"cube\"\n").as_bytes()),
        &[],
        "cube",
    );
    let sphere = |r: &str| {
        scene(&format!(
            "[[objects]]\nkind = \"sphere\"\ncenter = [0, 0, 0]\nradius = {r}\n"
        ))
    };
    refused(&write("negr.toml", sphere("-1").as_bytes()), &[], "radius");
    refused(&write("nanr.toml", sphere("nan").as_bytes()), &[], "radius");
    let plane = scene("[[objects]]\nkind = \"plane\"\nnormal = [0, 0, 0]\npoint = [0, 0, 0]\n");
    refused(&write("plane.toml", plane.as_bytes()), &[], "normal");
    let up = "[camera]\nposition = [0, 0, 5]\nlook_at = [0, 0, 0]\nup = [0, 0, 1]\n";
    refused(&write("up.toml", up.as_bytes()), &[], "parallel");
    refused(
        &write("eye.toml", b"[camera]\nposition = [0, 0, 0]\nlook_at = [0, 0, 0]\n"),
        &[],
        "look_at",
    );
    let light = scene("[[lights]]\nkind = \"point\"\nposition = [0, 1, 0]\nintensity = -1\n");
    refused(&write("light.toml", light.as_bytes()), &[], "intensity");
    let mat = scene("[materials.m]\nkd = [0.5, nan, 0.5]\n");
    refused(&write("mat.toml", mat.as_bytes()), &[], "material 'm'");
    let mesh = scene("[[objects]]\nkind = \"mesh\"\npath = \"nowhere.obj\"\n");
    refused(&write("mesh.toml", mesh.as_bytes()), &[], "nowhere.obj");
    refused(&write("unknownext.txt", b"hello"), &[], "unknown input type");
    let d = dir().join("adir.toml");
    std::fs::create_dir_all(&d).unwrap();
    refused(&d, &[], "directory");
    refused(&write("notutf8.toml", &[0xff, 0xfe, 0x00, 0x5b]), &[], "notutf8.toml");
}

#[test]
fn absurd_settings_are_refused_with_a_reason() {
    let s = common::repo().join("scenes/default.toml");
    refused(&s, &["--width", "0"], "--width");
    refused(&s, &["--width", "-5"], "'-5' is not a whole number");
    refused(&s, &["--width", "70000"], "65535");
    refused(&s, &["--width", "40000", "--height", "40000"], "GiB of memory");
    refused(&s, &["--samples", "0"], "samples");
    refused(&s, &["--samples", "1000000"], "samples");
    refused(&s, &["--max-depth", "100000"], "max-depth");
    refused(&s, &["--threads", "0"], "threads");
    refused(&s, &["--exposure", "nan"], "--exposure");
    refused(&s, &["--exposure", "inf"], "not a finite number");
    refused(&s, &["--adaptive", "-1"], "negative");
    refused(&s, &["--adaptive", "0.1", "--samples", "4"], "cannot be used with");
    refused(&s, &["--aov", "depth"], "--aovs needs an .exr output");
    refused(&s, &["--seed", "-1"], "-1 is not in 0..=4294967295");
    for args in [
        ["bench", "--threads", "-2"],
        ["validate", "scenes/default.toml", "--rays"],
    ] {
        let mut cmd = std::process::Command::new(env!("CARGO_BIN_EXE_whitted"));
        let mut args = args.to_vec();
        if args[0] == "validate" {
            args.push("-7");
        }
        let o = cmd.args(&args).current_dir(common::repo()).output().unwrap();
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "{args:?}: {err}");
        assert!(err.contains("is not in") && !err.contains("-- -"), "{args:?}: {err}");
    }
}

#[test]
fn a_failed_render_leaves_an_existing_image_untouched() {
    let out = dir().join("keep.png");
    std::fs::write(&out, b"precious").unwrap();
    let bad = write("fails.toml", b"[camera]\nposition = [0, 0, 5\n");
    let o = whitted(&["render", bad.to_str().unwrap(), "-o", out.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(2));
    assert_eq!(std::fs::read(&out).unwrap(), b"precious");
    // Writing into a folder that does not exist is refused before any work, naming the path.
    let nowhere = dir().join("missing-dir").join("x.png");
    let s = common::repo().join("scenes/default.toml");
    let o = whitted(&[
        "render",
        s.to_str().unwrap(),
        "-o",
        nowhere.to_str().unwrap(),
        "--width",
        "8",
        "--height",
        "8",
    ]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(err.contains("x.png") && err.contains("does not exist"), "{err}");
}

#[test]
fn ctrl_c_stops_cleanly_and_writes_nothing() {
    let out = dir().join("interrupted.png");
    let s = common::repo().join("scenes/showcase.toml");
    let child = Command::new(env!("CARGO_BIN_EXE_whitted"))
        .args([
            "render",
            s.to_str().unwrap(),
            "-o",
            out.to_str().unwrap(),
            "--width",
            "4000",
            "--height",
            "3000",
            "--samples",
            "16",
        ])
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    std::thread::sleep(std::time::Duration::from_millis(1200));
    let killed = Command::new("kill")
        .args(["-INT", &child.id().to_string()])
        .status()
        .unwrap();
    assert!(killed.success());
    let o = child.wait_with_output().unwrap();
    assert_eq!(o.status.code(), Some(130), "{}", String::from_utf8_lossy(&o.stderr));
    assert!(String::from_utf8_lossy(&o.stderr).contains("interrupted"));
    assert!(!out.exists());
    let leftovers: Vec<_> = std::fs::read_dir(dir())
        .unwrap()
        .filter_map(|e| e.ok())
        .filter(|e| e.file_name().to_string_lossy().contains("interrupted.png."))
        .filter(|e| !e.file_name().to_string_lossy().ends_with(".partial"))
        .collect();
    assert!(leftovers.is_empty(), "temporary files left: {leftovers:?}");
    // The checkpoint holds finished bands only, for `--resume`.
    let partial = dir().join("interrupted.png.partial");
    for e in std::fs::read_dir(&partial).unwrap() {
        let name = e.unwrap().file_name().to_string_lossy().into_owned();
        assert!(
            name.ends_with(".exr") && !name.contains(".tmp"),
            "{name} in the checkpoint"
        );
    }
}

#[test]
fn each_message_names_its_own_cause_and_line() {
    // Each case: the scene body after the camera, and what the one error line must say.
    let cases: &[(&str, &str, &[&str])] = &[
        (
            "center.toml",
            "[[objects]]\nkind = \"sphere\"\ncenter = [0, inf, 0]\nradius = 1\n",
            &["line 6", "center", "[0, inf, 0]"],
        ),
        (
            "key.toml",
            "\n[[objects]]\nkind = \"sphere\"\ncenter = [0, 0, 0]\ncolour = 1\nradius = 1\n",
            &["line 8", "colour"],
        ),
        (
            "colour.toml",
            "[[lights]]\nkind = \"point\"\nposition = [0, 1, 0]\nintensity = \"bright\"\n",
            &["line 7", "expected a number or [r, g, b]"],
        ),
        (
            "umat.toml",
            "[[objects]]\nkind = \"sphere\"\ncenter = [0, 0, 0]\nradius = 1\nmaterial = \"glas\"\n",
            &["line 8", "unknown material 'glas'"],
        ),
        (
            "nomesh.toml",
            "[[objects]]\nkind = \"sphere\"\ncenter = [0, 0, 0]\nradius = 1\n[[objects]]\nkind = \"mesh\"\npath = \"nowhere.obj\"\n",
            &["line 10", "[[objects]] entry 2", "nowhere.obj: No such file or directory"],
        ),
        (
            "radius.toml",
            "[[objects]]\nkind = \"sphere\"\ncenter = [0, 0, 0]\nradius = -2\n",
            &["line 7", "radius", "-2"],
        ),
        (
            "lightkey.toml",
            "[[lights]]\nkind = \"directional\"\ndirection = [0, -1, 0]\nposition = [0, 1, 0]\nintensity = 1\n",
            &["line 7", "has no `position`"],
        ),
        (
            "spot.toml",
            "[[lights]]\nkind = \"spot\"\nposition = [0, 1, 0]\ndirection = [0, -1, 0]\ncone_angle = 20\nfalloff_angle = 30\nintensity = 1\n",
            &["line 9", "falloff_angle"],
        ),
        (
            "mat.toml",
            "[materials.m]\nkd = [0.5, 0.5, 0.5]\nior = -1\n",
            &["material 'm'", "ior"],
        ),
    ];
    for (name, body, wants) in cases {
        let f = write(name, scene(body).as_bytes());
        let out = dir().join(format!("{name}.png"));
        let o = whitted(&["render", f.to_str().unwrap(), "-o", out.to_str().unwrap()]);
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "{name}: {err}");
        for want in *wants {
            assert!(err.contains(want), "{name}: expected '{want}' in: {err}");
        }
        assert!(!err.contains("os error"), "{name}: {err}");
        assert!(
            !err.contains("Vec3(") && !err.contains(" { "),
            "{name}: a Debug dump: {err}"
        );
        assert!(!out.exists());
    }
    // The up vector and the image size limit, each blamed for itself.
    let up = write(
        "upzero.toml",
        b"[camera]\nposition = [0, 0, 5]\nlook_at = [0, 0, 0]\nup = [0, 0, 0]\n",
    );
    let o = whitted(&[
        "render",
        up.to_str().unwrap(),
        "-o",
        dir().join("up.png").to_str().unwrap(),
    ]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(err.contains("line 4") && err.contains("up is [0, 0, 0]"), "{err}");
    assert!(!err.contains("parallel"), "{err}");
    let wide = write("wide.toml", scene("[render]\nwidth = 70000\n").as_bytes());
    let o = whitted(&[
        "render",
        wide.to_str().unwrap(),
        "-o",
        dir().join("wide.png").to_str().unwrap(),
    ]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(err.contains("65535") && !err.contains("GiB"), "{err}");
    // A missing input is said once.
    let o = whitted(&["render", "/nonexistent/whitted.obj"]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(err.matches("No such file or directory").count(), 1, "{err}");
}

#[test]
fn obj_index_errors_say_the_line() {
    let obj = write("badindex.obj", b"v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\nf 1 2 -9\n");
    refused(
        &obj,
        &[],
        "line 5: face refers to vertex -9, but 3 vertices are defined",
    );
    let obj = write("badvt.obj", b"v 0 0 0\nv 1 0 0\nv 0 1 0\nvt 0 0\nf 1/1 2/1 3/4\n");
    refused(
        &obj,
        &[],
        "line 5: face refers to texture coordinate 4, but 1 texture coordinate is defined",
    );
}

#[test]
fn mtl_lines_that_once_panicked_render_with_their_values() {
    let d = dir().join("mtl-lenient");
    std::fs::create_dir_all(&d).unwrap();
    std::fs::write(
        d.join("m.mtl"),
        b"newmtl a\nKd 0.5\nKs\nKa 0.1 0.2\nmap_Kd -s 1 1 1 tex\\wood grain.png\nnewmtl\n\x01\x02\n",
    )
    .unwrap();
    std::fs::write(
        d.join("m.obj"),
        b"mtllib m.mtl\nv 0 0 0\nv 1 0 0\nv 0 1 0\nusemtl a\nf 1 2 3\n",
    )
    .unwrap();
    accepted(
        &d.join("m.obj"),
        Some("line 3: Ks needs one or three numbers, got '' (skipped)"),
    );
    accepted(&d.join("m.obj"), Some("newmtl without a name"));
    accepted(
        &d.join("m.obj"),
        Some("material 'a': texture 'tex/wood grain.png' not found"),
    );
}

/// A PNG whose header claims `w` x `h` (a valid signature and IHDR, no image data).
fn png_header(w: u32, h: u32) -> Vec<u8> {
    fn crc32(bytes: &[u8]) -> u32 {
        let mut c = !0u32;
        for &b in bytes {
            c ^= b as u32;
            for _ in 0..8 {
                c = if c & 1 != 0 { 0xEDB8_8320 ^ (c >> 1) } else { c >> 1 };
            }
        }
        !c
    }
    let mut ihdr = b"IHDR".to_vec();
    ihdr.extend(w.to_be_bytes());
    ihdr.extend(h.to_be_bytes());
    ihdr.extend([8, 6, 0, 0, 0]); // 8-bit RGBA
    let mut png = b"\x89PNG\r\n\x1a\n".to_vec();
    png.extend(13u32.to_be_bytes());
    png.extend(&ihdr);
    png.extend(crc32(&ihdr).to_be_bytes());
    png
}

#[test]
fn broken_textures_render_with_one_warning_naming_the_file() {
    let d = dir().join("textures");
    std::fs::create_dir_all(d.join("folder.png")).unwrap();
    let good = {
        let mut v = Vec::new();
        image::DynamicImage::ImageRgb8(image::RgbImage::from_pixel(2, 2, image::Rgb([200, 10, 10])))
            .write_to(&mut std::io::Cursor::new(&mut v), image::ImageFormat::Png)
            .unwrap();
        v
    };
    let cases: Vec<(&str, Vec<u8>, Option<&str>)> = vec![
        ("empty.png", Vec::new(), Some("texture ")),
        ("truncated.png", good[..good.len() / 2].to_vec(), Some("truncated.png")),
        (
            "junk.png",
            vec![0x13, 0x37, 0, 1, 2, 3, 255, 254],
            Some("Invalid PNG signature"),
        ),
        (
            "huge.png",
            png_header(100_000, 100_000),
            Some("beyond the limit of 16384x16384"),
        ),
        ("mislabelled.jpg", good.clone(), None),
        ("folder.png", Vec::new(), Some("is a folder")),
        ("missing.png", Vec::new(), Some("texture 'missing.png' not found")),
    ];
    for (name, bytes, warning) in cases {
        if !matches!(name, "folder.png" | "missing.png") {
            std::fs::write(d.join(name), bytes).unwrap();
        }
        std::fs::write(d.join("t.mtl"), format!("newmtl m\nKd 1 1 1\nmap_Kd {name}\n")).unwrap();
        let obj = d.join(format!("{name}.obj"));
        std::fs::write(
            &obj,
            "mtllib t.mtl\nusemtl m\nv 0 0 0\nv 1 0 0\nv 0 1 0\nvt 0 0\nvt 1 0\nvt 0 1\nf 1/1 2/2 3/3\n",
        )
        .unwrap();
        accepted(&obj, warning);
        let o = whitted(&["info", obj.to_str().unwrap()]);
        let err = String::from_utf8_lossy(&o.stderr);
        match warning {
            Some(w) => assert_eq!(err.matches(w).count(), 1, "{name}: one warning: {err}"),
            None => assert!(!err.contains("warning"), "{name}: {err}"),
        }
    }
}

/// Faces of tens of thousands of corners on one line (a disc exported as one n-gon, a star of
/// concave corners) render, rather than stalling in a triangulation that is cubic in the corners.
#[test]
fn polygons_of_many_corners_render() {
    for (name, n, inner) in [("disc.obj", 100_000, 1.0), ("star.obj", 60_000, 0.999)] {
        let mut text = String::new();
        for k in 0..n {
            let a = k as f64 * std::f64::consts::TAU / n as f64;
            let r = if k % 2 == 0 { 1.0 } else { inner };
            text += &format!("v {:.7} {:.7} 0\n", r * a.cos(), r * a.sin());
        }
        text += "f";
        for k in 1..=n {
            text += &format!(" {k}");
        }
        text += "\n";
        accepted(&write(name, text.as_bytes()), None);
    }
}

/// Every value a scene file, an MTL file or a flag gives is range-checked where it is read:
/// exit 2 with the key and the line. This is the list of the checked keys; each is refused with
/// a value out of its range.
#[test]
fn every_checked_key_is_refused_out_of_range_with_its_line() {
    const CAMERA: &str = "[camera]\nposition = [0, 1, 5]\nlook_at = [0, 0, 0]\n";
    const RENDER: &str = "[render]\nwidth = 16\nheight = 16\n";
    const LIGHT: &str = "[[lights]]\nkind = \"point\"\nposition = [0, 5, 0]\nintensity = 1\n";
    const MATERIAL: &str = "[materials.m]\nkd = 0.5\n";
    const OBJECT: &str = "[[objects]]\nkind = \"sphere\"\ncenter = [0, 0, 0]\nradius = 1\nmaterial = \"m\"\n";
    let spot = |extra: &str| {
        format!("[[lights]]\nkind = \"spot\"\nposition = [0, 5, 0]\ndirection = [0, -1, 0]\nintensity = 1\n{extra}")
    };
    let mesh = |extra: &str| format!("[[objects]]\nkind = \"mesh\"\npath = \"tri.obj\"\n{extra}");
    write("tri.obj", TRI.as_bytes());
    // (key, the section that replaces its default, the line the message names)
    let cases: Vec<(&str, usize, String, usize)> = vec![
        ("camera position", 0, CAMERA.replace("[0, 1, 5]", "[0, nan, 5]"), 2),
        ("camera look_at", 0, CAMERA.replace("[0, 0, 0]", "[inf, 0, 0]"), 3),
        ("camera up", 0, format!("{CAMERA}up = [0, 0, 0]\n"), 4),
        ("camera fov", 0, format!("{CAMERA}fov = 0\n"), 4),
        ("camera fov", 0, format!("{CAMERA}fov = 180\n"), 4),
        ("camera fov", 0, format!("{CAMERA}fov = nan\n"), 4),
        ("width", 1, RENDER.replace("width = 16", "width = 0"), 5),
        ("height", 1, RENDER.replace("height = 16", "height = -3"), 6),
        ("samples", 1, format!("{RENDER}samples = 0\n"), 7),
        ("max_depth", 1, format!("{RENDER}max_depth = 1000\n"), 7),
        ("background", 1, format!("{RENDER}background = -1\n"), 7),
        ("ambient", 1, format!("{RENDER}ambient = [0.1, nan, 0]\n"), 7),
        ("position", 2, LIGHT.replace("[0, 5, 0]", "[0, nan, 0]"), 9),
        ("intensity", 2, LIGHT.replace("intensity = 1", "intensity = -1"), 10),
        ("intensity", 2, LIGHT.replace("intensity = 1", "intensity = nan"), 10),
        (
            "direction",
            2,
            "[[lights]]\nkind = \"directional\"\ndirection = [0, 0, 0]\nintensity = 1\n".into(),
            9,
        ),
        ("cone_angle", 2, spot("cone_angle = 200\n"), 12),
        ("falloff_angle", 2, spot("cone_angle = 30\nfalloff_angle = -5\n"), 13),
        ("ka", 3, "[materials.m]\nka = -0.5\n".into(), 11),
        ("kd", 3, "[materials.m]\nkd = nan\n".into(), 11),
        ("ks", 3, "[materials.m]\nks = [1, -1, 1]\n".into(), 11),
        ("kr", 3, "[materials.m]\nkr = inf\n".into(), 11),
        ("kt", 3, "[materials.m]\nkt = -0.1\n".into(), 11),
        ("ke", 3, "[materials.m]\nke = nan\n".into(), 11),
        ("ns", 3, "[materials.m]\nns = -3\n".into(), 11),
        ("nt", 3, "[materials.m]\nnt = nan\n".into(), 11),
        ("ior", 3, "[materials.m]\nior = 0\n".into(), 11),
        (
            "checker kd",
            3,
            "[materials.m]\nkd = 0.5\nchecker = { kd = nan }\n".into(),
            11,
        ),
        (
            "checker kd",
            3,
            "[materials.m]\nkd = 0.5\nchecker = { kd = -1 }\n".into(),
            11,
        ),
        (
            "checker size",
            3,
            "[materials.m]\nkd = 0.5\nchecker = { kd = 0.1, size = 0 }\n".into(),
            11,
        ),
        ("sphere center", 4, OBJECT.replace("[0, 0, 0]", "[0, nan, 0]"), 15),
        ("sphere radius", 4, OBJECT.replace("radius = 1", "radius = 0"), 16),
        ("sphere radius", 4, OBJECT.replace("radius = 1", "radius = nan"), 16),
        (
            "plane normal",
            4,
            "[[objects]]\nkind = \"plane\"\nnormal = [0, 0, 0]\npoint = [0, 0, 0]\n".into(),
            15,
        ),
        ("mesh scale", 4, mesh("scale = 0\n"), 16),
        ("mesh scale", 4, mesh("scale = nan\n"), 16),
        ("mesh rotate", 4, mesh("rotate = [0, nan, 0]\n"), 16),
        ("mesh translate", 4, mesh("translate = [0, 0, inf]\n"), 16),
    ];
    for (key, section, text, line) in cases {
        let mut parts = [CAMERA, RENDER, LIGHT, MATERIAL, OBJECT].map(String::from);
        parts[section] = text;
        let scene = write("checked.toml", parts.concat().as_bytes());
        let o = whitted(&[
            "render",
            scene.to_str().unwrap(),
            "-o",
            dir().join("checked.png").to_str().unwrap(),
        ]);
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "{key}: {err}");
        assert!(
            err.contains(key) || err.contains("invalid value"),
            "{key}: the message names it: {err}"
        );
        assert!(err.contains(&format!("line {line}")), "{key}: line {line}: {err}");
        assert!(err.contains("checked.toml"), "{key}: the file: {err}");
        assert!(!dir().join("checked.png").exists());
    }
    // MTL values: the key, the file and the line.
    for (key, statement) in [
        ("Kd", "Kd 0.5 -0.2 0.5"),
        ("Ka", "Ka nan 0 0"),
        ("Ks", "Ks inf"),
        ("Ke", "Ke -1"),
        ("Tf", "Tf 1 1 -1"),
        ("Ns", "Ns -10"),
        ("Ni", "Ni 0"),
        ("d", "d 1.5"),
        ("Tr", "Tr -0.5"),
    ] {
        write(
            "checked.mtl",
            format!("newmtl m\nKd 0.5 0.5 0.5\n{statement}\n").as_bytes(),
        );
        let obj = write(
            "checked.obj",
            format!("mtllib checked.mtl\nusemtl m\n{TRI}f 1 2 3\n").as_bytes(),
        );
        let o = whitted(&[
            "render",
            obj.to_str().unwrap(),
            "-o",
            dir().join("checked.png").to_str().unwrap(),
        ]);
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "{key}: {err}");
        assert!(
            err.contains("checked.mtl") && err.contains("line 3") && err.contains(key),
            "{key}: {err}"
        );
    }
    // Flags.
    let scene = write(
        "flags.toml",
        [CAMERA, RENDER, LIGHT, MATERIAL, OBJECT].concat().as_bytes(),
    );
    for (flag, value, expect) in [
        ("--exposure", "1000", "outside -64 to 64"),
        ("--exposure", "nan", "not a finite number"),
        ("--fov", "180", "not between 0 and 180"),
        ("--fov", "0", "not between 0 and 180"),
        ("--width", "0", "0"),
        ("--samples", "0", "0"),
        ("--ambient", "-1", "negative"),
        ("--adaptive", "-0.1", "negative"),
        ("--light", "point:0,1,0:inf", "not a finite number"),
        ("--camera-position", "0,nan,1", "not a finite number"),
    ] {
        let o = whitted(&[
            "render",
            scene.to_str().unwrap(),
            "-o",
            dir().join("flags.png").to_str().unwrap(),
            flag,
            value,
        ]);
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "{flag} {value}: {err}");
        assert!(err.contains(flag) && err.contains(expect), "{flag} {value}: {err}");
    }
}

/// What an MTL file asks beyond a value's range is used at the range's end, with a warning.
#[test]
fn mtl_values_used_at_their_limits_are_warned_about() {
    let obj = write(
        "clamped.obj",
        b"mtllib clamped.mtl\nv 0 0 0\nv 1 0 0\nv 0 1 0\nusemtl m\nf 1 2 3\n",
    );
    write("clamped.mtl", b"newmtl m\nKd 0.5 0.5 0.5\nTf 1.5 1 1\nNs 0.5\n");
    let o = whitted(&[
        "render",
        obj.to_str().unwrap(),
        "-o",
        dir().join("clamped.png").to_str().unwrap(),
    ]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(o.status.success(), "{err}");
    assert!(err.contains("Tf above 1 is used as 1"), "{err}");
    assert!(!err.contains("Ns"), "Ns 0.5 is the documented max(Ns, 1): {err}");
}
