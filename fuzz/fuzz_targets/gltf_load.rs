//! Any bytes given as a `.glb` (or, when they start with `{`, a `.gltf`), through loading to a
//! BVH build and a few rays: an error or a scene, never a panic or a huge allocation. Seed it
//! with `tests/data/gltf/**/*.glb` and `*.gltf`.
#![no_main]

use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let ext = if data.first() == Some(&b'{') { "gltf" } else { "glb" };
    let path = std::env::temp_dir().join(format!("whitted-fuzz-{}.{ext}", std::process::id()));
    if std::fs::write(&path, data).is_err() {
        return;
    }
    if let Ok(scene) = whitted::scene::Scene::load(&path) {
        let acc = whitted::accel::build(&scene, whitted::accel::Backend::Native).unwrap();
        let cam = scene.camera().rays(8, 8);
        for i in 0..16 {
            let ray = cam.ray((i % 4) as f32 * 2.0 + 0.5, (i / 4) as f32 * 2.0 + 0.5);
            let _ = acc.intersect(&ray, 0.0, f32::INFINITY);
        }
    }
});
