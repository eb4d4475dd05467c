//! Filtered textures: ray differentials give each hit its footprint (exactly, on a textured
//! quad seen head-on, instanced or not), and filtering over it halves the aliasing of point
//! sampling at one sample a pixel on the grazing scenes, in both backends.

use crate::common;

use glam::{Vec2, Vec3};
use whitted::accel::{self, Backend};
use whitted::render::{output::to_srgb8, render, Film, RenderOptions, SurfacePoint};
use whitted::scene::Scene;
use whitted::settings::TextureFilter;

/// `scene` at 160 x 90 with `samples` a pixel and `filter`.
fn render_with(scene: &Scene, backend: Backend, samples: u32, filter: TextureFilter) -> Film {
    let mut s = scene.clone();
    (s.settings.width, s.settings.height) = (160, 90);
    s.settings.samples = samples;
    s.settings.texture_filter = filter;
    let a = accel::build(&s, backend).unwrap();
    render(&s, a.as_ref(), &RenderOptions::default()).unwrap().0
}

/// The root-mean-square difference of two films' 8-bit sRGB values, in [0, 1].
fn rmse(a: &Film, b: &Film) -> f64 {
    let (a, b) = (a.colors(), b.colors());
    let sum: f64 = a
        .iter()
        .zip(&b)
        .flat_map(|(x, y)| (0..3).map(move |k| (to_srgb8(x[k]) as f64 - to_srgb8(y[k]) as f64) / 255.0))
        .map(|d| d * d)
        .sum();
    (sum / (3 * a.len()) as f64).sqrt()
}

#[test]
fn filtering_halves_the_aliasing_of_one_sample_a_pixel() {
    for name in ["grazing.toml", "tiled.toml"] {
        let scene = common::load(&common::repo().join("scenes").join(name));
        let backend = Backend::default_available();
        let reference = render_with(&scene, backend, 64, TextureFilter::Bilinear);
        let point = rmse(&render_with(&scene, backend, 1, TextureFilter::Bilinear), &reference);
        let ewa = rmse(&render_with(&scene, backend, 1, TextureFilter::Ewa), &reference);
        assert!(
            ewa <= 0.5 * point,
            "{name}: EWA RMSE {ewa:.4} against bilinear's {point:.4}"
        );
        // Trilinear is isotropic: it blurs a grazing view, but still aliases less.
        let trilinear = rmse(&render_with(&scene, backend, 1, TextureFilter::Trilinear), &reference);
        assert!(
            trilinear < point,
            "{name}: trilinear RMSE {trilinear:.4} against {point:.4}"
        );
        // More samples shrink the footprint: filtered renders converge to the same picture.
        let many = rmse(&render_with(&scene, backend, 16, TextureFilter::Ewa), &reference);
        assert!(many < 0.5 * point, "{name}: 16 spp EWA RMSE {many:.4}");
    }
}

#[test]
fn both_backends_filter_alike() {
    if Backend::available().len() < 2 {
        return;
    }
    let scene = common::load(&common::repo().join("scenes/tiled.toml"));
    let [a, b] = [Backend::Embree, Backend::Native].map(|k| render_with(&scene, k, 1, TextureFilter::Ewa));
    // Both backends' barycentrics agree to rounding; so do their footprints.
    assert!(rmse(&a, &b) < 0.002, "{}", rmse(&a, &b));
}

/// A 2 x 1 quad in z = 0 with uv over it, seen head-on from z = 5 through a 90-degree
/// camera 100 pixels tall: a pixel is 0.1 units there, 0.05 of u and 0.1 of v.
#[test]
fn a_quad_seen_head_on_has_the_footprint_of_its_texel_density() {
    let d = common::scratch("filtering");
    std::fs::write(
        d.join("quad.obj"),
        "v -1 -0.5 0\nv 1 -0.5 0\nv 1 0.5 0\nv -1 0.5 0\nvt 0 0\nvt 1 0\nvt 1 1\nvt 0 1\nf 1/1 2/2 3/3 4/4\n",
    )
    .unwrap();
    // The same quad placed twice (so instanced), once moved away along x.
    std::fs::write(
        d.join("twice.toml"),
        "[camera]\nposition = [0, 0, 5]\nlook_at = [0, 0, 0]\n[[objects]]\nkind = \"mesh\"\npath = \"quad.obj\"\n\n[[objects]]\nkind = \"mesh\"\npath = \"quad.obj\"\ntranslate = [10, 0, 0]\n",
    )
    .unwrap();
    let camera = |x: f32| whitted::scene::Camera {
        position: Vec3::new(x, 0.0, 5.0),
        look_at: Vec3::new(x, 0.0, 0.0),
        up: Vec3::Y,
        fov: 90.0,
    };
    let mut plain = Scene::load(&d.join("quad.obj")).unwrap();
    let mut placed = Scene::load(&d.join("twice.toml")).unwrap();
    assert!(!placed.prototypes.is_empty(), "the quad placed twice is instanced");
    for (scene, x) in [(&mut plain, 0.0), (&mut placed, 10.0)] {
        // Something that reads the footprint (plain grey needs none, and gets none).
        for m in &mut scene.materials {
            m.kr = Vec3::splat(0.5);
        }
        scene.camera = Some(camera(x));
        (scene.settings.width, scene.settings.height) = (100, 100);
        let a = accel::build(scene, Backend::Native).unwrap();
        let cam = scene.camera().rays(100, 100);
        let (ray, diff) = cam.ray_with_differential(50.3, 50.6, 1.0);
        let hit = a.intersect(&ray, 0.0, f32::INFINITY).unwrap();
        let s = SurfacePoint::with_differential(scene, &ray, &hit, Some(&diff));
        let f = s.footprint;
        assert!((f.dpdx - Vec3::new(0.1, 0.0, 0.0)).length() < 1e-4, "{}", f.dpdx);
        assert!((f.dpdy - Vec3::new(0.0, -0.1, 0.0)).length() < 1e-4, "{}", f.dpdy);
        assert!((f.duvdx[0] - Vec2::new(0.05, 0.0)).length() < 1e-5, "{}", f.duvdx[0]);
        assert!((f.duvdy[0] - Vec2::new(0.0, -0.1)).length() < 1e-5, "{}", f.duvdy[0]);
        // Flat: the normal does not turn.
        assert_eq!(s.change.unwrap().dndx, Vec3::ZERO);
        // Halving the differentials (four samples a pixel) halves the footprint.
        let (_, half) = cam.ray_with_differential(50.3, 50.6, 0.5);
        let h = SurfacePoint::with_differential(scene, &ray, &hit, Some(&half)).footprint;
        assert!((h.duvdx[0] - f.duvdx[0] * 0.5).length() < 1e-5);
    }
}

/// On a sphere the normal turns with the point, by 1/r of its move.
#[test]
fn a_sphere_turns_its_normal_by_its_curvature() {
    let scene = Scene::from_toml_str(
        "[camera]\nposition = [0, 0, 5]\nlook_at = [0, 0, 0]\nfov = 90\n[render]\nwidth = 100\nheight = 100\n[materials.mirror]\nkr = 0.5\n[[objects]]\nkind = \"sphere\"\ncenter = [0, 0, 0]\nradius = 2\nmaterial = \"mirror\"\n",
        &common::repo(),
    )
    .unwrap();
    let a = accel::build(&scene, Backend::Native).unwrap();
    let (ray, diff) = scene.camera().rays(100, 100).ray_with_differential(50.0, 50.0, 1.0);
    let hit = a.intersect(&ray, 0.0, f32::INFINITY).unwrap();
    let s = SurfacePoint::with_differential(&scene, &ray, &hit, Some(&diff));
    let c = s.change.unwrap();
    // Head-on at z = 2, three units from the eye: a pixel is 0.06 units; the normal turns 0.03.
    assert!((c.dpdx.length() - 0.06).abs() < 1e-4, "{}", c.dpdx);
    assert!((c.dndx - c.dpdx / 2.0).length() < 1e-5, "{} {}", c.dndx, c.dpdx);
}
