//! Textures and alpha cut-outs: what a map does to shading and AOVs, holes that rays and
//! shadow rays pass through in both backends (single rays and packets), where alpha comes
//! from, and the generated cut-out assets staying what the generator makes.

use crate::common;

use glam::Vec3;
use std::path::{Path, PathBuf};
use std::process::Command;
use whitted::accel::{self, Backend};
use whitted::geometry::Ray;
use whitted::render::{render, AovSet, RenderOptions};
use whitted::scene::{Scene, Shape};

fn dir(name: &str) -> PathBuf {
    let d = common::scratch("textures").join(name);
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn png(path: &Path, w: u32, h: u32, channels: u8, texels: &[u8]) {
    let colour = match channels {
        1 => image::ExtendedColorType::L8,
        2 => image::ExtendedColorType::La8,
        3 => image::ExtendedColorType::Rgb8,
        _ => image::ExtendedColorType::Rgba8,
    };
    image::save_buffer(path, texels, w, h, colour).unwrap();
}

/// A 2 x 1 quad in z = 0 (facing +z, uv across it) with material `m`, in front of an opaque
/// 4 x 3 backdrop at z = -1.
fn quad_scene(d: &Path, mtl: &str) -> Scene {
    let s = quad_scene_with_warnings(d, mtl);
    assert!(s.warnings.is_empty(), "{:?}", s.warnings);
    s
}

/// What the ray straight down -z at (x, y) hits first: the quad (object 0) or the backdrop (1).
fn first_hit(accel: &dyn accel::Accel, x: f32, y: f32) -> Option<u32> {
    let ray = Ray::new(Vec3::new(x, y, 5.0), -Vec3::Z);
    accel.intersect(&ray, 0.0, f32::INFINITY).map(|h| h.geom_id)
}

#[test]
fn rays_and_shadow_rays_pass_through_holes_in_both_backends() {
    let d = dir("holes");
    // Left half transparent, right half opaque (a grey map_d: its first channel is alpha).
    png(&d.join("mask.png"), 2, 1, 1, &[0, 255]);
    let scene = quad_scene(
        &d,
        "newmtl m\nKd 1 1 1\nmap_d -clamp on mask.png\nnewmtl back\nKd 0.5 0.5 0.5\n",
    );
    assert!(scene.is_masked(0) && !scene.is_masked(1));
    for b in Backend::available() {
        let accel = accel::build(&scene, b).unwrap();
        assert_eq!(first_hit(accel.as_ref(), 0.3, 0.5), Some(1), "{b}: through the hole");
        assert_eq!(first_hit(accel.as_ref(), 1.7, 0.5), Some(0), "{b}: on the solid half");
        // Shadow rays: from the backdrop towards +z, through the hole or into the solid half.
        let up = |x: f32| Ray::new(Vec3::new(x, 0.5, -0.99), Vec3::Z);
        assert!(
            !accel.occluded(&up(0.3), 0.0, 10.0),
            "{b}: a shadow ray through the hole"
        );
        assert!(
            accel.occluded(&up(1.7), 0.0, 10.0),
            "{b}: a shadow ray into the solid half"
        );
        assert!(accel.intersect_shadow(&up(0.3), 0.0, 10.0).is_none(), "{b}");
        // Packets (Embree's rtcIntersect8 calls the filter with eight lanes).
        let rays: Vec<Ray> = (0..16)
            .map(|k| Ray::new(Vec3::new(0.06 + 0.125 * k as f32, 0.5, 5.0), -Vec3::Z))
            .collect();
        let mut hits = Vec::new();
        accel.intersect_coherent(&rays, &mut hits);
        let ids: Vec<u32> = hits.iter().map(|h| h.as_ref().unwrap().geom_id).collect();
        let want: Vec<u32> = rays.iter().map(|r| if r.origin.x < 1.0 { 1 } else { 0 }).collect();
        assert_eq!(ids, want, "{b}: packets");
    }
}

#[test]
fn alpha_comes_from_map_d_or_a_translucent_map_kd_times_d() {
    let d = dir("sources");
    png(&d.join("rgba.png"), 2, 1, 4, &[255, 0, 0, 0, 0, 255, 0, 255]);
    png(&d.join("opaque_rgba.png"), 2, 1, 4, &[255, 0, 0, 255, 0, 255, 0, 255]);
    let back = "newmtl back\nKd 0.5 0.5 0.5\n";
    // map_Kd's alpha channel cuts when it is not fully opaque...
    let s = quad_scene(&d, &format!("newmtl m\nmap_Kd -clamp on rgba.png\n{back}"));
    assert!(s.is_masked(0));
    // ...and an alpha channel that is opaque everywhere makes no mask (Embree's fast path).
    let s = quad_scene(&d, &format!("newmtl m\nmap_Kd opaque_rgba.png\n{back}"));
    assert!(!s.is_masked(0));
    // d multiplies the mask for illum models without transparency: 0.4 leaves nothing solid.
    let s = quad_scene(
        &d,
        &format!("newmtl m\nd 0.4\nillum 2\nmap_d -clamp on rgba.png\n{back}"),
    );
    for b in Backend::available() {
        let accel = accel::build(&s, b).unwrap();
        assert_eq!(first_hit(accel.as_ref(), 1.7, 0.5), Some(1), "{b}");
    }
    // Without a mask, d < 1 stays see-through glass-like transparency (kt), not a cut-out.
    let s = quad_scene(&d, &format!("newmtl m\nd 0.4\nillum 2\n{back}"));
    assert!(!s.is_masked(0));
    assert!((s.material(0).kt - Vec3::splat(0.6)).abs().max_element() < 1e-6);
}

#[test]
fn map_kd_colours_the_render_and_the_albedo_aov() {
    let d = dir("albedo");
    // sRGB 188 is linear 0.5 (to 3 digits); the map multiplies Kd 0.5 0.5 1.
    png(&d.join("tex.png"), 2, 1, 3, &[188, 188, 188, 0, 0, 0]);
    let mut scene = quad_scene(
        &d,
        "newmtl m\nKd 0.5 0.5 1\nmap_Kd -clamp on tex.png\nnewmtl back\nKd 0.5 0.5 0.5\n",
    );
    scene.settings.width = 64;
    scene.settings.height = 32;
    scene.settings.samples = 1;
    scene.settings.aovs = AovSet::of(&[whitted::render::Aov::Albedo]);
    scene.camera = Some(whitted::scene::Camera {
        position: Vec3::new(1.0, 0.5, 4.0),
        look_at: Vec3::new(1.0, 0.5, 0.0),
        up: Vec3::Y,
        fov: 20.0,
    });
    let opts = RenderOptions::default();
    let want = 0.5 * ((188.0f32 / 255.0 + 0.055) / 1.055).powf(2.4);
    for b in Backend::available() {
        let accel = accel::build(&scene, b).unwrap();
        let (film, _) = render(&scene, accel.as_ref(), &opts).unwrap();
        // Pixels at the centres of the quad's two texels (u = 1/4 and 3/4): grey and black.
        let left = film.aov(20, 16).albedo;
        let right = film.aov(43, 16).albedo;
        assert!(
            (left - Vec3::new(want, want, 2.0 * want)).abs().max_element() < 2e-3,
            "{b}: {left}"
        );
        assert!(right.max_element() < 2e-3, "{b}: {right}");
        assert!(film.get(43, 16).max_element() < film.get(20, 16).max_element(), "{b}");
    }
}

#[test]
fn the_committed_cutout_assets_are_what_the_generator_makes() {
    let d = dir("generated");
    whitted::tools::cutout::write_cutout(&d.join("cutout.obj")).unwrap();
    let assets = common::repo().join("scenes/assets");
    for f in [
        "cutout.obj",
        "cutout.mtl",
        "planks.png",
        "planks_mask.png",
        "leaf.png",
        "bricks.png",
    ] {
        let made = std::fs::read(d.join(f)).unwrap();
        let committed = std::fs::read(assets.join(f)).unwrap();
        assert!(
            made == committed,
            "{f} differs from the generator's: run `whitted generate cutout -o scenes/assets/cutout.obj`"
        );
    }
}

#[test]
fn real_exports_load_their_textures_and_materials() {
    let data = common::repo().join("tests/data/assimp");
    // MilkShape 3D: five JPEG maps named with Windows paths (`.\wal67ar_small.jpg`).
    let spider = Scene::load(&data.join("spider.obj")).unwrap();
    assert_eq!(spider.images.len(), 5, "{:?}", spider.warnings);
    assert!(
        spider.warnings.iter().all(|w| w.contains("degenerate")),
        "{:?}",
        spider.warnings
    );
    assert!(spider
        .objects
        .iter()
        .all(|o| spider.materials[o.material as usize].maps.kd.is_some()));
    // LightWave and a hand-made file: material names with spaces reach their materials.
    for f in ["space_in_material_name.obj", "box_mat_with_spaces.obj", "regr01.obj"] {
        let s = Scene::load(&data.join(f)).unwrap();
        assert!(s.objects.iter().all(|o| o.material != 0), "{f}: {:?}", s.warnings);
        assert!(
            !s.warnings.iter().any(|w| w.contains("usemtl")),
            "{f}: {:?}",
            s.warnings
        );
    }
}

/// A model folder as Windows exporters leave it: `mtllib` and `map_Kd` written with `\` and in
/// another case than the files on disk.
fn windows_export(d: &Path) {
    std::fs::create_dir_all(d.join("materials")).unwrap();
    std::fs::create_dir_all(d.join("Maps")).unwrap();
    std::fs::write(
        d.join("model.obj"),
        "mtllib Materials\\Model.MTL\nusemtl red\nv -1 -1 0\nv 1 -1 0\nv 1 1 0\nv -1 1 0\n\
         vt 0 0\nvt 1 0\nvt 1 1\nvt 0 1\nf 1/1 2/2 3/3 4/4\n",
    )
    .unwrap();
    std::fs::write(
        d.join("materials/model.mtl"),
        "newmtl red\nKd 1 1 1\nmap_Kd ..\\maps\\ALBEDO.PNG\n",
    )
    .unwrap();
    png(&d.join("Maps/Albedo.png"), 1, 1, 3, &[230, 20, 10]);
}

#[test]
fn maps_and_libraries_are_found_from_the_models_folder_ignoring_case_and_backslashes() {
    let d = dir("windows-export");
    windows_export(&d);
    // Run from inside the folder, naming the file alone: the folder of `model.obj` is `.`.
    let out = Command::new(env!("CARGO_BIN_EXE_whitted"))
        .args([
            "render",
            "model.obj",
            "-o",
            "out.png",
            "--width",
            "32",
            "--height",
            "32",
        ])
        .current_dir(&d)
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "{err}");
    assert!(
        err.contains("material library 'Materials\\Model.MTL' read from"),
        "{err}"
    );
    assert!(err.contains("texture '../maps/ALBEDO.PNG' read from"), "{err}");
    assert!(!err.contains("not found"), "{err}");
    let img = image::open(d.join("out.png")).unwrap().to_rgb8();
    let centre = img.get_pixel(16, 16);
    assert!(centre[0] > 4 * centre[1].max(1), "the red texture: {centre:?}");
    // Named by a longer path, the same scene.
    let s = Scene::load(&d.join("model.obj")).unwrap();
    assert_eq!(s.images.len(), 1, "{:?}", s.warnings);
}

#[test]
fn a_missing_texture_is_one_warning_naming_every_path_tried() {
    let d = dir("missing-map");
    std::fs::write(d.join("m.mtl"), "newmtl m\nKd 0.3 0.6 0.9\nmap_Kd tex\\gone.png\n").unwrap();
    std::fs::write(
        d.join("m.obj"),
        "mtllib m.mtl\nusemtl m\nv 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n",
    )
    .unwrap();
    let s = Scene::load(&d.join("m.obj")).unwrap();
    let missing: Vec<&String> = s.warnings.iter().filter(|w| w.contains("not found")).collect();
    assert_eq!(missing.len(), 1, "{:?}", s.warnings);
    let w = missing[0];
    assert!(
        w.contains("tex/gone.png") && w.contains(&d.join("gone.png").display().to_string()),
        "{w}"
    );
    // The base colour renders.
    assert_eq!(s.material(0).kd, Vec3::new(0.3, 0.6, 0.9));
    assert!(s.material(0).maps.kd.is_none());
}

/// A 48 x 24 view of the 2 x 1 quad in z = 0 from in front, filling the image.
fn frame_quad(s: &mut Scene) {
    s.settings.width = 48;
    s.settings.height = 24;
    s.camera = Some(whitted::scene::Camera {
        position: Vec3::new(1.0, 0.5, 4.0),
        look_at: Vec3::new(1.0, 0.5, 0.0),
        up: Vec3::Y,
        fov: 16.0,
    });
}

/// The quad of [`quad_scene`] with its texture coordinates `vt` and map statement given.
fn uv_quad(d: &Path, vt: [[f32; 2]; 4], map: &str) -> Scene {
    std::fs::write(d.join("uv.mtl"), format!("newmtl m\nKd 1 1 1\nmap_Kd {map}\n")).unwrap();
    let vt: String = vt.iter().map(|[u, v]| format!("vt {u} {v}\n")).collect();
    std::fs::write(
        d.join("uv.obj"),
        format!("mtllib uv.mtl\nusemtl m\nv 0 0 0\nv 2 0 0\nv 2 1 0\nv 0 1 0\n{vt}f 1/1 2/2 3/3 4/4\n"),
    )
    .unwrap();
    let mut s = Scene::load(&d.join("uv.obj")).unwrap();
    frame_quad(&mut s);
    s
}

#[test]
fn map_scale_and_offset_render_as_the_same_change_made_to_the_uvs() {
    let d = dir("scale-offset");
    // 4 x 2 texels of distinct colours, repeated.
    let texels: Vec<u8> = (0..8u8).flat_map(|k| [k * 30, 255 - k * 30, (k * 77) % 255]).collect();
    png(&d.join("t.png"), 4, 2, 3, &texels);
    let corners = [[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 1.0]];
    let (s, o) = ([2.0, 3.0], [0.3, -0.2]);
    let optioned = uv_quad(&d, corners, "-s 2 3 1 -o 0.3 -0.2 0 t.png");
    let changed = corners.map(|[u, v]| [u * s[0] + o[0], v * s[1] + o[1]]);
    let plain = uv_quad(&d, changed, "t.png");
    let opts = RenderOptions::default();
    for b in Backend::available() {
        let render_of = |scene: &Scene| {
            let accel = accel::build(scene, b).unwrap();
            render(scene, accel.as_ref(), &opts).unwrap().0
        };
        let (a, c) = (render_of(&optioned), render_of(&plain));
        let mut largest = 0.0f32;
        for y in 0..a.height {
            for x in 0..a.width {
                largest = largest.max((a.get(x, y) - c.get(x, y)).abs().max_element());
            }
        }
        assert!(largest < 1e-4, "{b}: {largest}");
        // And the options did something: the map read without them differs.
        let unscaled = render_of(&uv_quad(&d, corners, "t.png"));
        assert!(
            (unscaled.get(10, 12) - a.get(10, 12)).abs().max_element() > 0.01
                || (unscaled.get(30, 12) - a.get(30, 12)).abs().max_element() > 0.01
        );
    }
}

#[test]
fn map_options_mm_clamp_and_imfchan_change_the_values_read() {
    let d = dir("mm-clamp");
    png(&d.join("g.png"), 2, 1, 3, &[255, 0, 0, 0, 255, 0]);
    let mtl = "newmtl m\nKd 1 1 1\nmap_Kd -mm 0.1 0.5 -clamp on g.png\nmap_Ns -imfchan g g.png\n\
               map_Ks -imfchan r -blendu off g.png\nnewmtl back\nKd 0.5 0.5 0.5\n";
    let s = quad_scene_with_warnings(&d, mtl);
    let m = s.material(0);
    let kd = m.maps.kd.unwrap();
    // -mm: 0.1 + 0.5 x; -clamp: u = 1.5 reads the right edge texel (green), not u = 0.5.
    let right = kd.colour(&s.images, glam::Vec2::new(1.5, 0.5));
    assert!((right - Vec3::new(0.1, 0.6, 0.1)).abs().max_element() < 1e-6, "{right}");
    // -imfchan g: the left texel has no green.
    let ns = m.maps.ns.unwrap();
    assert_eq!(ns.value(&s.images, glam::Vec2::new(0.25, 0.5), false), 0.0);
    assert_eq!(ns.value(&s.images, glam::Vec2::new(0.75, 0.5), false), 1.0);
    // The options outside the model are named, once each, with the file and line.
    for want in ["line 5: texture option -imfchan", "line 5: texture option -blendu"] {
        assert!(s.warnings.iter().any(|w| w.contains(want)), "{want}: {:?}", s.warnings);
    }
}

/// [`quad_scene`], whatever the loader warns about.
fn quad_scene_with_warnings(d: &Path, mtl: &str) -> Scene {
    std::fs::write(d.join("q.mtl"), mtl).unwrap();
    std::fs::write(
        d.join("q.obj"),
        "mtllib q.mtl\no quad\nusemtl m\nv 0 0 0\nv 2 0 0\nv 2 1 0\nv 0 1 0\nvt 0 0\nvt 1 0\nvt 1 1\nvt 0 1\n\
         f 1/1 2/2 3/3 4/4\no back\nusemtl back\nv -1 -1 -1\nv 3 -1 -1\nv 3 2 -1\nv -1 2 -1\nf 5 6 7 8\n",
    )
    .unwrap();
    Scene::load(&d.join("q.obj")).unwrap()
}

#[test]
fn sixteen_bit_and_float_maps_keep_their_precision_and_float_maps_are_linear() {
    let d = dir("precision");
    // 16-bit grey: 0x8123 is between two 8-bit values.
    let v16: u16 = 0x8123;
    // image takes 16-bit samples as native-endian bytes.
    image::save_buffer(
        d.join("g16.png"),
        &v16.to_ne_bytes(),
        1,
        1,
        image::ExtendedColorType::L16,
    )
    .unwrap();
    // EXR: linear values, one of them above 1.
    let exr = [0.5f32, 2.5, 0.001];
    let bytes: Vec<u8> = exr.iter().flat_map(|x| x.to_le_bytes()).collect();
    image::save_buffer(d.join("f.exr"), &bytes, 1, 1, image::ExtendedColorType::Rgb32F).unwrap();
    let s = quad_scene_with_warnings(
        &d,
        "newmtl m\nKd 1 1 1\nmap_Kd g16.png\nmap_Ks f.exr\nnewmtl back\nKd 0.5 0.5 0.5\n",
    );
    assert!(s.warnings.is_empty(), "{:?}", s.warnings);
    let m = s.material(0);
    let uv = glam::Vec2::new(0.5, 0.5);
    let c = v16 as f32 / 65535.0;
    let want = ((c + 0.055) / 1.055).powf(2.4);
    let got = m.maps.kd.unwrap().colour(&s.images, uv);
    assert!((got.x - want).abs() < 1e-6, "{got} vs {want}");
    let f = m.maps.ks.unwrap().colour(&s.images, uv);
    assert_eq!(f, Vec3::from(exr));
}

/// A 2 x 1 quad with normals facing the camera, lit from the right (+x), with `map`.
fn lit_quad(d: &Path, map: &str) -> Scene {
    std::fs::write(d.join("lit.mtl"), format!("newmtl m\nKd 0.8 0.8 0.8\n{map}\n")).unwrap();
    std::fs::write(
        d.join("lit.obj"),
        "mtllib lit.mtl\nusemtl m\nv 0 0 0\nv 2 0 0\nv 2 1 0\nv 0 1 0\nvt 0 0\nvt 1 0\nvt 1 1\nvt 0 1\nvn 0 0 1\n\
         f 1/1/1 2/2/1 3/3/1 4/4/1\n",
    )
    .unwrap();
    let mut s = Scene::load(&d.join("lit.obj")).unwrap();
    assert!(s.warnings.is_empty(), "{:?}", s.warnings);
    frame_quad(&mut s);
    s.lights = vec![whitted::scene::Light::Directional {
        direction: Vec3::new(-1.0, 0.0, -1.0).normalize(),
        intensity: Vec3::ONE,
    }];
    s
}

#[test]
fn mtl_normal_and_bump_maps_tilt_the_shading_normal() {
    let d = dir("normal-bump");
    // A normal map tilted towards +x (tangent space: x 0.6, z 0.8) everywhere.
    png(&d.join("n.png"), 1, 1, 3, &[204, 128, 230]);
    // Heights in vertical stripes: dark, bright, dark, bright.
    png(&d.join("h.png"), 4, 1, 1, &[0, 255, 0, 255]);
    let flat = lit_quad(&d, "");
    let mapped = lit_quad(&d, "norm n.png");
    let bumped = lit_quad(&d, "bump -bm 0.2 h.png");
    let Shape::Mesh(m) = &mapped.objects[0].shape else {
        panic!("a mesh")
    };
    assert!(m.has_tangents(), "a mesh with a normal map gets MikkTSpace tangents");
    let mat = mapped.material(0);
    assert!(mat.maps.normal.is_some());
    let b = bumped.material(0).maps.bump.unwrap();
    assert_eq!(b.scale, 0.2);
    for backend in Backend::available() {
        let render_of = |scene: &Scene| {
            let accel = accel::build(scene, backend).unwrap();
            render(scene, accel.as_ref(), &RenderOptions::default()).unwrap().0
        };
        let (f, n, h) = (render_of(&flat), render_of(&mapped), render_of(&bumped));
        // Turned towards the light, the normal-mapped quad is brighter everywhere.
        let (lit, plain) = (n.get(24, 12).x, f.get(24, 12).x);
        assert!(lit > plain * 1.1, "{backend}: {lit} vs {plain}");
        // Bumps: the slopes facing the light are brighter and those facing away darker.
        let row: Vec<f32> = (4..44).map(|x| h.get(x, 12).x).collect();
        let (lo, hi) = row.iter().fold((f32::MAX, f32::MIN), |(a, b), &v| (a.min(v), b.max(v)));
        assert!(
            hi > plain * 1.05 && lo < plain * 0.95,
            "{backend}: {lo}..{hi} around {plain}"
        );
    }
}

/// A 2 x 1 quad in z = 0 whose mask has one hole in every four texels (alpha 1, 1, 1, 0 along
/// u, 64 texels across): up close rays find the holes; from far away, where a camera pixel
/// covers many texels, filters that read pyramids see the mask's average (3/4, solid), where
/// point sampling still finds holes at random.
#[test]
fn masks_are_read_over_the_footprint_of_the_hits_distance() {
    let d = dir("mask-distance");
    let texels: Vec<u8> = (0..64)
        .flat_map(|x| [255, 255, 255, if x % 4 == 3 { 0 } else { 255 }])
        .collect();
    png(&d.join("holes.png"), 64, 1, 4, &texels);
    let mut near = Vec::new();
    for filter in [
        whitted::settings::TextureFilter::Ewa,
        whitted::settings::TextureFilter::Bilinear,
    ] {
        let mut s = quad_scene(
            &d,
            "newmtl m\nKd 1 1 1\nmap_Kd holes.png\nnewmtl back\nKd 0.5 0.5 0.5\n",
        );
        s.settings.texture_filter = filter;
        for b in Backend::available() {
            let accel = accel::build(&s, b).unwrap();
            // Rays across the quad, from 2 and from 2000 units away.
            let through = |z: f32| {
                (0..400)
                    .filter(|k| {
                        let x = 0.01 + 1.98 * (*k as f32 + 0.5) / 400.0;
                        let ray = Ray::new(Vec3::new(x, 0.5, z), -Vec3::Z);
                        accel.intersect(&ray, 0.0, f32::INFINITY).map(|h| h.geom_id) != Some(0)
                    })
                    .count()
            };
            let (close, far) = (through(2.0), through(2000.0));
            near.push(close);
            assert!(
                (80..=120).contains(&close),
                "{b} {filter:?}: {close} of 400 pass up close"
            );
            match filter {
                whitted::settings::TextureFilter::Ewa => assert_eq!(far, 0, "{b}: the far mask is its average"),
                _ => assert_eq!(far, close, "{b}: point sampling ignores distance"),
            }
        }
    }
    assert!(near.windows(2).all(|w| w[0] == w[1]), "{near:?}");
}

/// Blender's OBJ exporter writes a normal map as `map_Bump -bm STRENGTH`: told by its colours,
/// it is read as the normal map it is, with tangents made for the mesh.
#[test]
fn blenders_map_bump_normal_maps_are_read_as_normal_maps() {
    let s = common::load(&common::repo().join("tests/data/blender_obj/plane.obj"));
    let m = s.material(0);
    assert_eq!(m.maps.bump, None);
    let n = m.maps.normal.expect("a normal map");
    assert_eq!(n.scale, 0.8);
    let Shape::Mesh(mesh) = &s.objects[0].shape else {
        panic!("a mesh")
    };
    assert!(mesh.has_tangents());
}
