//! The course notes' illumination model against analytic answers, with both backends.

use crate::common;

use glam::{DVec3, Vec3};
use std::path::Path;
use whitted::accel::{self, Backend};
use whitted::render::{render, Film, RenderOptions, RenderStats};
use whitted::scene::Scene;

fn scene(toml: &str) -> Scene {
    Scene::from_toml_str(toml, Path::new(".")).unwrap_or_else(|e| panic!("{e}\n{toml}"))
}

fn render_with(scene: &Scene, backend: Backend, opts: &RenderOptions) -> (Film, RenderStats) {
    let acc = accel::build(scene, backend).unwrap();
    render(scene, acc.as_ref(), opts).unwrap()
}

/// Renders with every backend this build has.
fn each_backend(scene: &Scene, mut check: impl FnMut(Backend, &Film, &RenderStats)) {
    for b in Backend::available() {
        let (film, stats) = render_with(scene, b, &RenderOptions::default());
        check(b, &film, &stats);
    }
}

fn brightest(film: &Film) -> (u32, u32) {
    let mut best = (0, 0, f32::MIN);
    for y in 0..film.height {
        for x in 0..film.width {
            let v = film.get(x, y).element_sum();
            if v > best.2 {
                best = (x, y, v);
            }
        }
    }
    (best.0, best.1)
}

/// Where a world point lands in the image of a camera at `eye` looking down −z (pixel units).
fn project(eye: Vec3, fov: f32, w: u32, h: u32, p: Vec3) -> (f32, f32) {
    let d = p - eye;
    let t = (0.5 * fov.to_radians()).tan();
    let sx = (d.x / -d.z) / (t * w as f32 / h as f32);
    let sy = (d.y / -d.z) / t;
    ((sx + 1.0) * 0.5 * w as f32, (1.0 - sy) * 0.5 * h as f32)
}

#[test]
fn diffuse_sphere_lit_head_on_is_ambient_plus_diffuse() {
    let s = scene(
        r#"
        [camera]
        position = [0, 0, 5]
        look_at = [0, 0, 0]
        fov = 30
        [render]
        width = 11
        height = 11
        max_depth = 0
        ambient = 0.25
        background = 0
        [[lights]]
        kind = "point"
        position = [0, 0, 5]
        intensity = 0.8
        [materials.m]
        ka = 0.5
        kd = [0.6, 0.3, 0.9]
        [[objects]]
        kind = "sphere"
        center = [0, 0, 0]
        radius = 1
        material = "m"
        "#,
    );
    let want = 0.25 * 0.5 + 0.8 * Vec3::new(0.6, 0.3, 0.9);
    each_backend(&s, |b, film, _| {
        let got = film.get(5, 5);
        assert!((got - want).abs().max_element() < 1e-4, "{b}: {got:?} vs {want:?}");
    });
}

#[test]
fn blinn_highlight_lands_where_the_half_vector_meets_the_normal() {
    let (eye, light) = (Vec3::new(0.0, 0.0, 6.0), Vec3::new(4.0, 3.0, 6.0));
    let s = scene(&format!(
        r#"
        [camera]
        position = [{}, {}, {}]
        look_at = [0, 0, 0]
        fov = 30
        [render]
        width = 201
        height = 201
        max_depth = 0
        ambient = 0
        [[lights]]
        kind = "point"
        position = [{}, {}, {}]
        intensity = 1
        [materials.shiny]
        kd = 0
        ks = 1
        ns = 3000
        [[objects]]
        kind = "sphere"
        center = [0, 0, 0]
        radius = 1
        material = "shiny"
        "#,
        eye.x, eye.y, eye.z, light.x, light.y, light.z
    ));
    // On the unit sphere the highlight is where N = H: iterate p ← normalize(H(p)).
    let mut p = Vec3::Z;
    for _ in 0..200 {
        p = ((light - p).normalize() + (eye - p).normalize()).normalize();
    }
    let (px, py) = project(eye, 30.0, 201, 201, p);
    each_backend(&s, |b, film, _| {
        let (bx, by) = brightest(film);
        let (cx, cy) = (bx as f32 + 0.5, by as f32 + 0.5);
        assert!(
            (cx - px).abs() <= 1.0 && (cy - py).abs() <= 1.0,
            "{b}: peak at ({cx}, {cy}), predicted ({px}, {py})"
        );
    });
}

/// Distance along a unit ray to a sphere (f64), for analytic answers.
fn ray_sphere(o: DVec3, d: DVec3, c: DVec3, r: f64) -> Option<f64> {
    let f = o - c;
    let b = f.dot(d);
    let disc = b * b - (f.dot(f) - r * r);
    if disc < 0.0 {
        return None;
    }
    let t = -b - disc.sqrt();
    (t > 0.0).then_some(t)
}

#[test]
fn mirror_sphere_reflects_the_plane_where_geometry_says() {
    let s = scene(
        r#"
        [camera]
        position = [0, 0, 5]
        look_at = [0, 0, 0]
        fov = 40
        [render]
        width = 96
        height = 96
        max_depth = 1
        ambient = 1
        background = [0, 0, 1]
        [materials.mirror]
        ka = 0
        kd = 0
        kr = 1
        [materials.red]
        ka = [1, 0, 0]
        kd = 0
        [[objects]]
        kind = "sphere"
        center = [0, 0, 0]
        radius = 1
        material = "mirror"
        [[objects]]
        kind = "plane"
        normal = [0, 1, 0]
        point = [0, -2, 0]
        material = "red"
        "#,
    );
    let cam = s.camera().rays(96, 96);
    let eye = DVec3::new(0.0, 0.0, 5.0);
    each_backend(&s, |b, film, _| {
        let (mut checked, mut reflected_red) = (0, 0);
        for y in 0..96 {
            for x in 0..96 {
                let d = cam.ray(x as f32 + 0.5, y as f32 + 0.5).dir.as_dvec3().normalize();
                let Some(t) = ray_sphere(eye, d, DVec3::ZERO, 1.0) else {
                    continue;
                };
                let p = eye + t * d;
                let n = p.normalize();
                if n.dot(-d) < 0.05 {
                    continue; // silhouette: rounding decides
                }
                let r = d - 2.0 * d.dot(n) * n;
                if r.y.abs() < 0.05 {
                    continue; // reflected horizon: rounding decides
                }
                let want = if r.y < 0.0 { Vec3::X } else { Vec3::Z };
                let got = film.get(x, y);
                assert!(
                    (got - want).abs().max_element() < 1e-4,
                    "{b}: pixel ({x}, {y}) is {got:?}, geometry says {want:?}"
                );
                checked += 1;
                reflected_red += (r.y < 0.0) as u32;
            }
        }
        assert!(
            checked > 1000 && reflected_red > 300,
            "{checked} pixels checked, {reflected_red} red"
        );
    });
}

/// A box mesh (OBJ text): half sizes `h`, rotated by `angle` about y; outward winding.
fn box_obj(h: Vec3, angle: f32) -> String {
    let (c, s) = (angle.cos(), angle.sin());
    let rot = |p: Vec3| Vec3::new(c * p.x + s * p.z, p.y, -s * p.x + c * p.z);
    let mut out = String::new();
    for i in 0..8 {
        let p = Vec3::new(
            if i & 1 == 0 { -h.x } else { h.x },
            if i & 2 == 0 { -h.y } else { h.y },
            if i & 4 == 0 { -h.z } else { h.z },
        );
        let q = rot(p);
        out += &format!("v {} {} {}\n", q.x, q.y, q.z);
    }
    // Faces as quads (1-based), counter-clockwise seen from outside.
    for f in ["1 3 4 2", "5 6 8 7", "1 2 6 5", "3 7 8 4", "1 5 7 3", "2 4 8 6"] {
        out += &format!("f {f}\n");
    }
    out
}

fn refract64(i: DVec3, n: DVec3, eta: f64) -> Option<DVec3> {
    // n faces the incoming side; eta = η2/η1.
    let cos1 = -n.dot(i);
    let inv = 1.0 / eta;
    let k = 1.0 - inv * inv * (1.0 - cos1 * cos1);
    (k >= 0.0).then(|| (inv * i + (inv * cos1 - k.sqrt()) * n).normalize())
}

#[test]
fn glass_slab_displaces_a_line_by_snells_offset() {
    let dir = common::scratch("shading");
    let angle = 30f32.to_radians();
    let thickness = 2.0f32;
    std::fs::write(
        dir.join("slab.obj"),
        box_obj(Vec3::new(4.0, 4.0, 0.5 * thickness), angle),
    )
    .unwrap();
    let toml = |with_slab: bool| {
        format!(
            r#"
            [camera]
            position = [0, 0, 10]
            look_at = [0, 0, 0]
            fov = 4
            [render]
            width = 301
            height = 11
            max_depth = 3
            ambient = 1
            background = 0
            [materials.glass]
            ka = 0
            kd = 0
            kt = 1
            ior = 1.5
            [materials.wall]
            kd = [1, 0, 0]
            checker = {{ kd = [0, 1, 0], size = 100 }}
            [[objects]]
            kind = "plane"
            normal = [0, 0, 1]
            point = [0, 0, -3]
            material = "wall"
            {}
            "#,
            if with_slab {
                "[[objects]]\nkind = \"mesh\"\npath = \"slab.obj\"\nmaterial = \"glass\""
            } else {
                ""
            }
        )
    };
    // The checker's cell boundary: floor(x/100 + 1e-3) changes at x = −0.1.
    let boundary = -0.1f64;
    let slab = Scene::from_toml_str(&toml(true), &dir).unwrap();
    let bare = Scene::from_toml_str(&toml(false), &dir).unwrap();
    let cam = slab.camera().rays(301, 11);
    let eye = DVec3::new(0.0, 0.0, 10.0);
    let n_front = DVec3::new(angle.sin() as f64, 0.0, angle.cos() as f64); // outward, towards the camera
    let half = 0.5 * thickness as f64;

    // Analytic: through the slab's two faces by Snell's law, then to the wall.
    let wall_x = |x: u32, through: bool| -> f64 {
        let mut o = eye;
        let mut d = cam.ray(x as f32 + 0.5, 5.5).dir.as_dvec3().normalize();
        if through {
            let t = (half - n_front.dot(o)) / n_front.dot(d);
            o += t * d;
            d = refract64(d, n_front, 1.5).unwrap();
            let t = (-half - n_front.dot(o)) / n_front.dot(d);
            o += t * d;
            d = refract64(d, n_front, 1.0 / 1.5).unwrap();
        }
        let t = (-3.0 - o.z) / d.z;
        o.x + t * d.x
    };
    let transition =
        |through: bool| (0..300u32).find(|&x| (wall_x(x, through) > boundary) != (wall_x(x + 1, through) > boundary));
    let (t_slab, t_bare) = (transition(true).unwrap(), transition(false).unwrap());
    // Snell's lateral offset of a ray through a tilted slab, d = t·sin(θ1 − θ2) / cos θ2, with
    // θ1 the incidence angle of that pixel's ray; on the wall it shows as d / cos φ along x.
    let d0 = cam.ray(t_bare as f32 + 0.5, 5.5).dir.as_dvec3().normalize();
    let th1 = (-d0).dot(n_front).acos();
    let th2 = (th1.sin() / 1.5).asin();
    let offset = thickness as f64 * (th1 - th2).sin() / th2.cos() / (-d0.z);
    let moved = wall_x(t_bare, false) - wall_x(t_bare, true);
    assert!(
        (moved - offset).abs() < 1e-3 * offset,
        "offset {moved} vs Snell {offset}"
    );
    assert!(
        t_slab.abs_diff(t_bare) >= 5,
        "the slab should visibly displace the line"
    );

    for b in Backend::available() {
        for (sc, through, tr) in [(&slab, true, t_slab), (&bare, false, t_bare)] {
            let (film, _) = render_with(sc, b, &RenderOptions::default());
            // Near the centre every ray crosses the front and back faces (not the sides).
            for x in 110..191u32 {
                if x.abs_diff(tr) <= 1 {
                    continue;
                }
                // Cells: x in (−0.1, 99.9) and z = −3 sum to an odd parity, the checker colour.
                let want = if wall_x(x, through) > boundary {
                    Vec3::Y
                } else {
                    Vec3::X
                };
                let got = film.get(x, 5);
                assert!(
                    (got - want).abs().max_element() < 1e-3,
                    "{b} slab={through}: x={x} got {got:?} want {want:?}"
                );
            }
        }
    }
}

#[test]
fn total_internal_reflection_transmits_nothing() {
    // A camera inside a glass sphere, looking along +x. From z = 0.8 the rays meet the surface
    // at about 53° (> the critical 41.8°): total internal reflection, and the reflected ray
    // ends on the dark inside (depth 1). From z = 0.2 they leave at 11.5° into the white.
    let sc = |z: f32| {
        scene(&format!(
            r#"
            [camera]
            position = [0, 0, {z}]
            look_at = [1, 0, {z}]
            fov = 5
            [render]
            width = 9
            height = 9
            max_depth = 1
            ambient = 0
            background = 1
            [materials.glass]
            ka = 0
            kd = 0
            kt = 1
            ior = 1.5
            [[objects]]
            kind = "sphere"
            center = [0, 0, 0]
            radius = 1
            material = "glass"
            "#
        ))
    };
    for b in Backend::available() {
        let (tir, stats) = render_with(&sc(0.8), b, &RenderOptions::default());
        assert_eq!(
            stats.rays.refraction, 0,
            "{b}: no ray may be transmitted past the critical angle"
        );
        assert!(
            stats.rays.reflection >= 81,
            "{b}: the transmitted share goes to reflection"
        );
        assert!(tir.colors().iter().all(|p| *p == Vec3::ZERO), "{b}: energy leaked out");
        let (through, _) = render_with(&sc(0.2), b, &RenderOptions::default());
        assert!(
            through
                .colors()
                .iter()
                .all(|p| (*p - Vec3::ONE).abs().max_element() < 1e-5),
            "{b}"
        );
    }
}

#[test]
fn transmitted_highlight_peaks_where_light_surface_and_eye_are_collinear() {
    // A transparent surface z = 0 with the light behind it; eye and light on one normal line
    // through the point (1, 0.5, 0), which is off the image centre.
    let s = scene(
        r#"
        [camera]
        position = [1, 0.5, 5]
        look_at = [0, 0, 0]
        fov = 50
        [render]
        width = 161
        height = 161
        max_depth = 0
        ambient = 0
        background = 0
        [[lights]]
        kind = "point"
        position = [1, 0.5, -5]
        intensity = 1
        [materials.glass]
        ka = 0
        kd = 0
        ks = 1
        kt = 1
        nt = 400
        ior = 1.5
        [[objects]]
        kind = "plane"
        normal = [0, 0, 1]
        point = [0, 0, 0]
        material = "glass"
        "#,
    );
    // Project the collinear point through the camera (the camera looks at the origin, so
    // find the pixel whose centre ray passes closest to it).
    let cam = s.camera().rays(161, 161);
    let target = Vec3::new(1.0, 0.5, 0.0);
    let eye = Vec3::new(1.0, 0.5, 5.0);
    let mut want = (0u32, 0u32, f32::MAX);
    for y in 0..161 {
        for x in 0..161 {
            let d = cam.ray(x as f32 + 0.5, y as f32 + 0.5).dir;
            let miss = (target - eye).cross(d).length();
            if miss < want.2 {
                want = (x, y, miss);
            }
        }
    }
    each_backend(&s, |b, film, _| {
        let (bx, by) = brightest(film);
        assert!(
            bx.abs_diff(want.0) <= 1 && by.abs_diff(want.1) <= 1,
            "{b}: peak ({bx}, {by}), collinear ({}, {})",
            want.0,
            want.1
        );
        // The nearest pixel centre is a fraction of a pixel off the line: nearly the full kt·I.
        assert!(film.get(bx, by).x > 0.95, "{b}: peak {:?}", film.get(bx, by));
        assert!(
            film.get(0, 0).x < 0.01 && film.get(160, 160).x < 0.01,
            "{b}: the highlight should be local"
        );
    });
}

#[test]
fn without_lights_nothing_is_brighter_than_the_background() {
    let mut s = common::load(&common::repo().join("scenes/showcase.toml"));
    s.lights.clear();
    s.settings.ambient = Vec3::ZERO.into();
    s.settings.width = 200;
    s.settings.height = 125;
    s.settings.samples = 1;
    for m in &s.materials {
        assert!((m.kr + m.kt).max_element() <= 1.0, "{}: kr + kt > 1", m.name);
    }
    let bg = s.settings.background.0;
    each_backend(&s, |b, film, _| {
        for p in &film.colors() {
            assert!(p.is_finite(), "{b}: non-finite pixel");
            assert!(
                p.cmple(bg + 1e-6).all(),
                "{b}: {p:?} brighter than the background {bg:?}"
            );
        }
    });
}

#[test]
fn no_nan_or_infinity_in_any_scene() {
    for path in common::scene_files() {
        let mut s = common::load(&path);
        s.settings.width = 160;
        s.settings.height = 100;
        each_backend(&s, |b, film, _| {
            assert!(
                film.colors().iter().all(|p| p.is_finite() && p.cmpge(Vec3::ZERO).all()),
                "{b}: {}",
                path.display()
            );
        });
    }
}

#[test]
fn one_and_two_threads_give_the_same_image_bit_for_bit() {
    let mut s = common::load(&common::repo().join("scenes/showcase.toml"));
    s.settings.width = 160;
    s.settings.height = 100;
    let mut adaptive = s.clone();
    adaptive.settings.adaptive = Some(0.05);
    for b in Backend::available() {
        let on = |scene: &whitted::scene::Scene, threads: usize| {
            let opts = RenderOptions {
                threads: Some(threads),
                ..Default::default()
            };
            render_with(scene, b, &opts).0
        };
        let (one, two) = (on(&s, 1), on(&s, 2));
        assert!(
            one.colors()
                .iter()
                .zip(&two.colors())
                .all(|(a, c)| a.to_array().map(f32::to_bits) == c.to_array().map(f32::to_bits)),
            "{b}"
        );
        assert_eq!(on(&adaptive, 1), on(&adaptive, 2), "{b}: adaptive");
    }
}

#[test]
fn exr_depth_and_normal_channels_match_the_analytic_sphere() {
    let s = scene(
        r#"
        [camera]
        position = [0.3, 0.2, 4]
        look_at = [0, 0, 0]
        fov = 40
        [render]
        width = 64
        height = 48
        aovs = ["depth", "normal", "albedo"]
        [[lights]]
        kind = "directional"
        direction = [0, 0, -1]
        intensity = 1
        [[objects]]
        kind = "sphere"
        center = [0, 0, 0]
        radius = 1
        "#,
    );
    let cam = s.camera().rays(64, 48);
    let eye = DVec3::new(0.3, 0.2, 4.0);
    for b in Backend::available() {
        let (film, _) = render_with(&s, b, &RenderOptions::default());
        let path = common::scratch("shading").join(format!("aov-{b}.exr"));
        whitted::render::output::write_exr(&path, &film, 0.0, false).unwrap();
        let img = exr::prelude::read_all_flat_layers_from_file(&path).unwrap();
        let layer = &img.layer_data[0];
        let chan = |name: &str| -> Vec<f32> {
            let c = layer
                .channel_data
                .list
                .iter()
                .find(|c| c.name.to_string() == name)
                .unwrap_or_else(|| panic!("no channel {name}"));
            c.sample_data.values_as_f32().collect()
        };
        let (z, nx, ny, nz) = (chan("Z"), chan("N.X"), chan("N.Y"), chan("N.Z"));
        assert_eq!(chan("R").len(), 64 * 48);
        let mut hits = 0;
        for y in 0..48u32 {
            for x in 0..64u32 {
                let i = (y * 64 + x) as usize;
                let d = cam.ray(x as f32 + 0.5, y as f32 + 0.5).dir.as_dvec3().normalize();
                match ray_sphere(eye, d, DVec3::ZERO, 1.0) {
                    Some(t) => {
                        let n = (eye + t * d).normalize();
                        if n.dot(-d) < 0.05 {
                            continue;
                        }
                        hits += 1;
                        assert!((z[i] as f64 - t).abs() < 1e-4 * t, "{b}: Z {} vs {t}", z[i]);
                        let got = DVec3::new(nx[i] as f64, ny[i] as f64, nz[i] as f64);
                        assert!((got - n).length() < 1e-4, "{b}: N {got:?} vs {n:?}");
                    }
                    None => assert_eq!(z[i], f32::INFINITY, "{b}: a miss has infinite depth"),
                }
            }
        }
        assert!(hits > 500);
        let _ = std::fs::remove_file(&path);
    }
}

#[test]
fn a_spot_light_falls_off_smoothly_between_its_angles() {
    // A spot light 4 above a white diffuse floor, pointing straight down, seen from above.
    let (cone, falloff) = (30.0f64, 15.0f64);
    let s = scene(&format!(
        r#"
        [camera]
        position = [0, 10, 0]
        look_at = [0, 0, 0]
        up = [0, 0, -1]
        fov = 40
        [render]
        width = 64
        height = 64
        max_depth = 0
        ambient = 0
        [[lights]]
        kind = "spot"
        position = [0, 4, 0]
        direction = [0, -1, 0]
        cone_angle = {cone}
        falloff_angle = {falloff}
        intensity = 1
        [materials.white]
        kd = 1
        ka = 0
        [[objects]]
        kind = "plane"
        normal = [0, 1, 0]
        point = [0, 0, 0]
        material = "white"
        "#
    ));
    let cam = s.camera().rays(64, 64);
    let light = DVec3::new(0.0, 4.0, 0.0);
    let (cos_cone, cos_falloff) = (cone.to_radians().cos(), falloff.to_radians().cos());
    each_backend(&s, |b, film, _| {
        let (mut inside, mut between, mut outside) = (0, 0, 0);
        for y in 0..64 {
            for x in 0..64 {
                let r = cam.ray(x as f32 + 0.5, y as f32 + 0.5);
                let (o, d) = (r.origin.as_dvec3(), r.dir.as_dvec3());
                let p = o + d * (-o.y / d.y);
                let l = (light - p).normalize();
                let cos = l.y; // the angle from the spot's axis, which points down
                let share = if cos >= cos_falloff {
                    inside += 1;
                    1.0
                } else if cos <= cos_cone {
                    outside += 1;
                    0.0
                } else {
                    between += 1;
                    let t = (cos - cos_cone) / (cos_falloff - cos_cone);
                    t * t * (3.0 - 2.0 * t)
                };
                let want = (share * l.y) as f32; // kd (N·L) with N = +y
                let got = film.get(x, y);
                assert!(
                    (got - Vec3::splat(want)).abs().max_element() < 1e-3,
                    "{b}: pixel ({x}, {y}) at {cos}: {got:?} vs {want}"
                );
            }
        }
        assert!(
            inside > 50 && between > 50 && outside > 50,
            "{inside} {between} {outside}"
        );
    });
}

/// The floor-and-sphere scene of docs/ARCHITECTURE.md, "Spawning rays", at `scale` and moved
/// `shift` along x: a two-triangle floor (an OBJ scaled in its coordinates when `baked`, else
/// placed twice by the scene's transform, so instanced) under a sphere, lit by two
/// directional lights, nothing but direct light.
fn acne_scene(dir: &Path, scale: f64, shift: f64, baked: bool) -> Scene {
    let p = |x: f64, y: f64, z: f64| [x * scale + shift, y * scale, z * scale];
    let file = dir.join(format!("floor-{scale}-{shift}-{baked}.obj"));
    let corners = [[-4.0, 0.0, -4.0], [4.0, 0.0, -4.0], [4.0, 0.0, 4.0], [-4.0, 0.0, 4.0]];
    let mut obj = String::new();
    for c in corners {
        let v = if baked { p(c[0], c[1], c[2]) } else { c };
        obj += &format!("v {} {} {}\n", v[0], v[1], v[2]);
    }
    obj += "f 1 3 2\nf 1 4 3\n";
    std::fs::write(&file, obj).unwrap();
    let path = file.file_name().unwrap().to_str().unwrap();
    let floors = if baked {
        format!("[[objects]]\nkind = \"mesh\"\npath = \"{path}\"\nmaterial = \"m\"\n")
    } else {
        // The second copy is far out of view: it makes both placements instances.
        [0.0, 1000.0]
            .map(|away| {
                format!(
                    "[[objects]]\nkind = \"mesh\"\npath = \"{path}\"\nmaterial = \"m\"\nscale = {scale:?}\n\
                     translate = [{:?}, 0.0, 0.0]\n",
                    shift + away * scale
                )
            })
            .concat()
    };
    let (eye, at, c) = (p(0.0, 2.5, 6.0), p(0.0, 0.5, 0.0), p(0.0, 1.0, 0.0));
    let text = format!(
        "[camera]\nposition = {eye:?}\nlook_at = {at:?}\nfov = 40.0\n\
         [render]\nwidth = 160\nheight = 120\nmax_depth = 0\nambient = 0.0\nbackground = 0.0\n\
         [[lights]]\nkind = \"directional\"\ndirection = [0.5, -1.0, -0.3]\nintensity = 0.7\n\
         [[lights]]\nkind = \"directional\"\ndirection = [-0.6, -0.8, 0.2]\nintensity = 0.3\n\
         [materials.m]\nkd = 0.8\n{floors}\
         [[objects]]\nkind = \"sphere\"\ncenter = {c:?}\nradius = {scale:?}\nmaterial = \"m\"\n"
    );
    Scene::from_toml_str(&text, dir).unwrap_or_else(|e| panic!("{e}\n{text}"))
}

/// The share of pixels lit by a different set of lights than in `reference`: each light
/// contributes at least 0.8 × 0.3 × cos θ, far more than rounding, so a difference of 0.02 is
/// a shadow ray answered differently.
fn shadow_difference(film: &Film, reference: &Film) -> f64 {
    let mut differ = 0;
    for y in 0..film.height {
        for x in 0..film.width {
            if (film.get(x, y) - reference.get(x, y)).abs().max_element() > 0.02 {
                differ += 1;
            }
        }
    }
    differ as f64 / (film.width * film.height) as f64
}

/// No acne and no leaks at any scale: the same scene in millimetres, metres, centimetres,
/// 10⁴ and 10⁵ units, and 10⁴ units from the origin, differs from the metre render in at most
/// 0.05% of its pixels, in both backends, for meshes, instances and spheres.
#[test]
fn shadows_are_the_same_at_every_scale_and_distance_from_the_origin() {
    let dir = common::scratch("acne");
    for b in Backend::available() {
        let opts = RenderOptions::default();
        let (reference, _) = render_with(&acne_scene(&dir, 1.0, 0.0, true), b, &opts);
        // The floor is lit: this is not a comparison of two black images.
        assert!(reference.get(80, 110).x > 0.5, "{b:?}: {}", reference.get(80, 110));
        for (scale, shift, baked) in [
            (1e-3, 0.0, true),
            (1e2, 0.0, true),
            (1e2, 0.0, false),
            (1e4, 0.0, false),
            (1e5, 0.0, true),
            (1.0, 1e4, true),
            (1.0, 1e4, false),
        ] {
            let (film, _) = render_with(&acne_scene(&dir, scale, shift, baked), b, &opts);
            let d = shadow_difference(&film, &reference);
            assert!(
                d <= 5e-4,
                "{b:?} scale {scale} shift {shift} baked {baked}: {:.3}% differ",
                d * 100.0
            );
        }
    }
}

/// `ke` is added to the shaded result and lights nothing else: an emissive sphere in the dark
/// shows its emitted colour, and the floor under it stays black.
#[test]
fn emitted_colour_is_added_and_lights_nothing_else() {
    let s = scene(
        r#"
        [camera]
        position = [0, 1, 6]
        look_at = [0, 0.5, 0]
        fov = 40
        [render]
        width = 32
        height = 24
        ambient = 0
        background = 0
        [materials.glow]
        kd = 0.5
        ke = [0.6, 0.3, 0.1]
        [materials.floor]
        kd = 0.8
        [[objects]]
        kind = "sphere"
        center = [0, 1, 0]
        radius = 1
        material = "glow"
        [[objects]]
        kind = "plane"
        normal = [0, 1, 0]
        point = [0, 0, 0]
        material = "floor"
        "#,
    );
    each_backend(&s, |b, film, _| {
        let centre = film.get(16, 10);
        assert!(
            (centre - Vec3::new(0.6, 0.3, 0.1)).abs().max_element() < 1e-6,
            "{b}: {centre}"
        );
        assert_eq!(film.get(16, 23), Vec3::ZERO, "{b}: the floor is not lit by the sphere");
    });
}
