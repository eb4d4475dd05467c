//! Faults at the FFI boundary (unit tests: the hooks that provoke them exist only in test builds) surface as Rust errors: Embree's own errors with its message,
//! and panics inside user-geometry callbacks caught and reported, never unwound into C.

use super::{Device, EmbreeAccel};
use crate::accel::Accel;
use crate::geometry::{Ray, Sphere};
use glam::Vec3;

#[test]
fn embree_errors_carry_embrees_message() {
    let err = match Device::new("verbose=0,threads=notanumber") {
        Err(e) => e.to_string(),
        Ok(d) => d.check("device").err().map(|e| e.to_string()).unwrap_or_default(),
    };
    assert!(err.starts_with("Embree"), "{err}");
    // Once a device exists, Embree's own message comes through its error callback.
    let dev = Device::new("verbose=0").unwrap();
    let err = dev.provoke_error_for_test().unwrap_err().to_string();
    println!("{err}");
    assert!(err.starts_with("Embree: rtcSetDeviceProperty"), "{err}");
    assert!(
        err.contains('(') && err.len() > 40,
        "the message should say what went wrong: {err}"
    );
    assert!(dev.check("after").is_ok(), "an error is reported once");
}

#[test]
fn a_panic_in_a_user_geometry_callback_is_caught_and_reported() {
    let acc = EmbreeAccel::panicking_sphere_for_test(Sphere::new(Vec3::ZERO, 1.0)).unwrap();
    let hit_ray = Ray::new(Vec3::new(0.0, 0.0, 5.0), -Vec3::Z);
    // The process survives; the ray reports no hit and the fault is kept for the caller.
    assert!(acc.intersect(&hit_ray, 0.0, f32::INFINITY).is_none());
    let fault = acc.take_fault().expect("the panic must be reported");
    assert!(
        fault.contains("deliberate test panic") && fault.contains("intersect"),
        "{fault}"
    );
    assert!(!acc.occluded(&hit_ray, 0.0, f32::INFINITY));
    assert!(acc.take_fault().unwrap().contains("occluded"));
    // A ray that misses never calls into the panicking code.
    let miss = Ray::new(Vec3::new(5.0, 5.0, 5.0), Vec3::X);
    assert!(acc.intersect(&miss, 0.0, f32::INFINITY).is_none());
    assert!(acc.take_fault().is_none());
}

#[test]
fn a_render_over_a_faulting_callback_fails_with_the_message() {
    let acc = EmbreeAccel::panicking_sphere_for_test(Sphere::new(Vec3::ZERO, 1.0)).unwrap();
    let toml = "[camera]\nposition = [0, 0, 5]\nlook_at = [0, 0, 0]\n[render]\nwidth = 8\nheight = 8\n\
                [[objects]]\nkind = \"sphere\"\ncenter = [0, 0, 0]\nradius = 1\n";
    let scene = crate::scene::Scene::from_toml_str(toml, std::path::Path::new(".")).unwrap();
    let err = crate::render::render(&scene, &acc, &Default::default()).unwrap_err();
    assert!(err.to_string().contains("panic in Embree"), "{err}");
}
