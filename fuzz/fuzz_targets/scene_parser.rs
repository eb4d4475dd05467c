//! Any text given as a scene file: an error or a scene, never a panic.
#![no_main]

use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    if let Ok(text) = std::str::from_utf8(data) {
        if let Ok(scene) = whitted::scene::Scene::from_toml_str(text, std::path::Path::new("/nonexistent")) {
            // A scene that loads must also build and answer a ray.
            let acc = whitted::accel::build(&scene, whitted::accel::Backend::Native).unwrap();
            let cam = scene.camera().rays(4, 4);
            let _ = acc.intersect(&cam.ray(2.0, 2.0), 0.0, f32::INFINITY);
        }
    }
});
