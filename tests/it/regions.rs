//! Regions of an image (`--pixel-bounds`, `--crop-window`) are the same pixels as the full
//! render, bit for bit, in EXR (with the full display window) and in PNG (as crops).

use crate::common;

use exr::prelude::*;
use std::path::{Path, PathBuf};
use std::process::Command;

fn whitted(args: &[&str]) -> std::process::Output {
    let o = Command::new(env!("CARGO_BIN_EXE_whitted"))
        .args(args)
        .current_dir(common::repo())
        .output()
        .expect("run whitted");
    assert!(o.status.success(), "{args:?}: {}", String::from_utf8_lossy(&o.stderr));
    o
}

fn tmp(name: &str) -> PathBuf {
    common::scratch("regions").join(name)
}

/// An EXR's display size, data window origin and size, and its channels by name.
struct Exr {
    display: (usize, usize),
    origin: (i32, i32),
    size: (usize, usize),
    channels: Vec<(String, Vec<u32>)>,
}

fn read_exr(path: &Path) -> Exr {
    let image = read_all_flat_layers_from_file(path).unwrap();
    let layer = &image.layer_data[0];
    let d = image.attributes.display_window;
    Exr {
        display: (d.size.0, d.size.1),
        origin: (layer.attributes.layer_position.0, layer.attributes.layer_position.1),
        size: (layer.size.0, layer.size.1),
        channels: common::exr_channel_bits(layer),
    }
}

fn png(path: &Path) -> image::RgbImage {
    image::open(path).unwrap().to_rgb8()
}

const SCENE: &str = "scenes/showcase.toml";
const SIZE: [&str; 4] = ["--width", "90", "--height", "56"];

/// Renders the full image and the regions, and checks every region against the full render.
fn regions_match(extra: &[&str], label: &str) {
    let full_exr = tmp(&format!("{label}-full.exr"));
    let full_png = tmp(&format!("{label}-full.png"));
    let mut args = vec!["render", SCENE, "--aov", "depth,normal"];
    args.extend(SIZE);
    args.extend(extra);
    whitted(&[&args[..], &["-o", full_exr.to_str().unwrap()]].concat());
    let png_args: Vec<&str> = args
        .iter()
        .copied()
        .filter(|a| *a != "--aov" && *a != "depth,normal")
        .collect();
    whitted(&[&png_args[..], &["-o", full_png.to_str().unwrap()]].concat());
    let full = read_exr(&full_exr);
    let full_img = png(&full_png);
    assert_eq!((full.display, full.origin, full.size), ((90, 56), (0, 0), (90, 56)));

    // Abutting crop windows that do not fall on tile or pixel boundaries, and pixel bounds.
    let regions: Vec<(&str, String)> = vec![
        ("--crop-window", "0,0.37,0,0.61".into()),
        ("--crop-window", "0.37,1,0,0.61".into()),
        ("--crop-window", "0,1,0.61,1".into()),
        ("--pixel-bounds", "17,18,5,40".into()),
    ];
    let mut covered = vec![0u32; 90 * 56];
    for (k, (flag, value)) in regions.iter().enumerate() {
        let exr_out = tmp(&format!("{label}-{k}.exr"));
        let png_out = tmp(&format!("{label}-{k}.png"));
        whitted(&[&args[..], &[flag, value.as_str(), "-o", exr_out.to_str().unwrap()]].concat());
        whitted(&[&png_args[..], &[flag, value.as_str(), "-o", png_out.to_str().unwrap()]].concat());
        let r = read_exr(&exr_out);
        assert_eq!(
            r.display,
            (90, 56),
            "{flag} {value}: the display window is the full image"
        );
        let (x0, y0) = (r.origin.0 as usize, r.origin.1 as usize);
        let (w, h) = r.size;
        let crop = png(&png_out);
        assert_eq!(crop.dimensions(), (w as u32, h as u32), "{flag} {value}");
        for (name, data) in &r.channels {
            let (_, whole) = full.channels.iter().find(|(n, _)| n == name).unwrap();
            for y in 0..h {
                for x in 0..w {
                    let got = data[y * w + x];
                    let want = whole[(y0 + y) * 90 + x0 + x];
                    assert_eq!(
                        got,
                        want,
                        "{label} {flag} {value}: channel {name} at ({}, {})",
                        x0 + x,
                        y0 + y
                    );
                }
            }
        }
        for y in 0..h {
            for x in 0..w {
                assert_eq!(
                    crop.get_pixel(x as u32, y as u32),
                    full_img.get_pixel((x0 + x) as u32, (y0 + y) as u32),
                    "{label} {flag} {value}: PNG pixel ({}, {})",
                    x0 + x,
                    y0 + y
                );
                if k < 3 {
                    covered[(y0 + y) * 90 + x0 + x] += 1;
                }
            }
        }
    }
    assert!(
        covered.iter().all(|&c| c == 1),
        "the three crop windows tile the image exactly"
    );
}

#[test]
fn regions_are_the_full_renders_pixels_with_supersampling() {
    regions_match(&["--samples", "4"], "spp4");
}

#[test]
fn regions_are_the_full_renders_pixels_with_adaptive_sampling() {
    regions_match(&["--adaptive", "0.05"], "adaptive");
}

#[test]
fn bad_regions_are_refused() {
    for (flag, value, want) in [
        ("--pixel-bounds", "0,100,0,10", "outside"),
        ("--pixel-bounds", "5,5,0,10", "empty"),
        ("--pixel-bounds", "1,2,3", "four"),
        ("--crop-window", "0,1.5,0,1", "between 0 and 1"),
        ("--crop-window", "0.5,0.5,0,1", "empty"),
    ] {
        let out = tmp("bad-region.png");
        let o = Command::new(env!("CARGO_BIN_EXE_whitted"))
            .args([
                "render",
                SCENE,
                "-o",
                out.to_str().unwrap(),
                "--width",
                "90",
                "--height",
                "56",
                flag,
                value,
            ])
            .current_dir(common::repo())
            .output()
            .unwrap();
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "{flag} {value}: {err}");
        assert!(err.contains(want), "{flag} {value}: expected '{want}' in {err}");
        assert!(!out.exists());
    }
}

/// OpenImageIO assembles region EXRs into the full image, when it is installed.
#[test]
fn oiiotool_assembles_regions_into_the_full_image() {
    if Command::new("oiiotool").arg("--version").output().is_err() {
        eprintln!("oiiotool not installed (Debian: openimageio-tools); skipped");
        return;
    }
    let full = tmp("oiio-full.exr");
    whitted(&[&["render", SCENE, "-o", full.to_str().unwrap()][..], &SIZE[..]].concat());
    let mut parts = Vec::new();
    for (k, w) in ["0,0.5,0,0.5", "0.5,1,0,0.5", "0,0.5,0.5,1", "0.5,1,0.5,1"]
        .iter()
        .enumerate()
    {
        let p = tmp(&format!("oiio-{k}.exr"));
        whitted(
            &[
                &["render", SCENE, "--crop-window", w, "-o", p.to_str().unwrap()][..],
                &SIZE[..],
            ]
            .concat(),
        );
        parts.push(p);
    }
    let merged = tmp("oiio-merged.exr");
    let mut args: Vec<String> = parts.iter().map(|p| p.display().to_string()).collect();
    args.extend([
        "-paste:mergeroi=1:all=1".into(),
        "+0+0".into(),
        "-o".into(),
        merged.display().to_string(),
    ]);
    let o = Command::new("oiiotool").args(&args).output().unwrap();
    assert!(o.status.success(), "oiiotool: {}", String::from_utf8_lossy(&o.stderr));
    let (a, b) = (read_exr(&full), read_exr(&merged));
    assert_eq!((a.display, a.size), (b.display, b.size));
    for (name, data) in &a.channels {
        let (_, other) = b.channels.iter().find(|(n, _)| n == name).unwrap();
        assert_eq!(data, other, "channel {name}");
    }
}
