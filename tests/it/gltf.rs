//! glTF 2.0: real files from the Khronos samples, the glTF Asset Generator, Blender's exporter
//! and assimp's corpus of broken files (tests/data/gltf/README.md), and files made here.

use crate::common;

use glam::Vec3;
use std::path::{Path, PathBuf};
use std::process::Command;
use whitted::accel::{self, Backend};
use whitted::geometry::Ray;
use whitted::load::gltf::{CameraChoice, GltfOptions};
use whitted::load::LoadOptions;
use whitted::render::{render, RenderOptions};
use whitted::scene::{Light, Scene, Shape};

fn data(name: &str) -> PathBuf {
    common::repo().join("tests/data/gltf").join(name)
}

fn load(name: &str) -> Scene {
    common::load(&data(name))
}

fn load_err(path: &Path) -> String {
    match Scene::load(path) {
        Ok(_) => panic!("{} loaded", path.display()),
        Err(e) => {
            assert!(e.is_bad_input(), "{}: {e}", path.display());
            e.to_string()
        }
    }
}

fn image_bytes(scene: &Scene, backend: Backend) -> Vec<u8> {
    let a = accel::build(scene, backend).unwrap();
    let (film, _) = render(scene, a.as_ref(), &RenderOptions::default()).unwrap();
    film.colors()
        .iter()
        .flat_map(|c| c.to_array().map(whitted::render::output::to_srgb8))
        .collect()
}

#[test]
fn the_three_forms_of_box_textured_render_the_same_image() {
    let forms = [
        "khronos/BoxTextured-glTF/BoxTextured.gltf",
        "khronos/BoxTextured-glTF-Binary/BoxTextured.glb",
        "khronos/BoxTextured-glTF-Embedded/BoxTextured.gltf",
    ];
    let images: Vec<Vec<u8>> = forms.iter().map(|f| image_bytes(&load(f), Backend::Native)).collect();
    assert!(images[0] == images[1] && images[1] == images[2]);
    let s = load(forms[0]);
    assert_eq!((s.triangle_count(), s.images.len()), (12, 1));
    let base = s.materials[1].metal_rough.unwrap().base_map.unwrap();
    assert_eq!((base.wrap, base.nearest), ([whitted::scene::Wrap::Repeat; 2], false));
    // The same box with a NEAREST magnification filter and mirrored, clamped wrapping.
    let dir = common::scratch("gltf").join("nearest");
    std::fs::create_dir_all(&dir).unwrap();
    let mut json: serde_json::Value = serde_json::from_slice(&std::fs::read(data(forms[2])).unwrap()).unwrap();
    json["samplers"][0] = serde_json::json!({"magFilter": 9728, "wrapS": 33648, "wrapT": 33071});
    std::fs::write(dir.join("box.gltf"), serde_json::to_vec(&json).unwrap()).unwrap();
    let n = common::load(&dir.join("box.gltf"));
    let t = n.materials[1].metal_rough.unwrap().base_map.unwrap();
    use whitted::scene::Wrap;
    assert_eq!((t.wrap, t.nearest), ([Wrap::Mirror, Wrap::Clamp], true));
    assert!(s.sources.iter().any(|p| p.ends_with("CesiumLogoFlat.png")));
    assert!(s.sources.iter().any(|p| p.ends_with("BoxTextured0.bin")));
    // The texture is there: the picture is not one colour besides the background.
    let distinct: std::collections::HashSet<&[u8]> = images[0].chunks(3).collect();
    assert!(distinct.len() > 100, "{}", distinct.len());
}

#[test]
fn box_as_gltf_and_glb_and_the_sparse_box() {
    let a = load("khronos/Box.gltf");
    let b = load("khronos/Box.glb");
    assert_eq!(a.triangle_count(), 12);
    assert_eq!(a.geometry_bounds(), b.geometry_bounds());
    // The node's matrix turns Z up into Y up: the unit box stays a unit box.
    let size = a.geometry_bounds().diagonal();
    assert!((size - 3f32.sqrt()).abs() < 1e-5, "{size}");
    // box_sparse moves vertices by sparse substitution: its bounds differ from its base data.
    let sparse = load("khronos/box_sparse.gltf");
    let sparse_glb = load("khronos/box_sparse.glb");
    assert_eq!(sparse.geometry_bounds(), sparse_glb.geometry_bounds());
    assert!(sparse.triangle_count() > 0);
}

#[test]
fn strips_and_fans_become_triangles_and_points_and_lines_are_skipped() {
    // glTF-Asset-Generator's Mesh_PrimitiveMode: 0 points, 1-3 lines, 4-6 triangles, strips
    // and fans, with and without indices (its README).
    let mut triangles = Vec::new();
    for k in 0..=15 {
        let s = load(&format!("primitive-modes/Mesh_PrimitiveMode_{k:02}.gltf"));
        let skipped = s.warnings.iter().any(|w| w.contains("points or lines are skipped"));
        triangles.push((s.triangle_count(), skipped));
    }
    for (k, &(n, skipped)) in triangles.iter().enumerate() {
        match k {
            0..=3 | 7..=10 => assert!(n == 0 && skipped, "mode file {k}: {n} triangles"),
            _ => assert!(n == 2 && !skipped, "mode file {k}: {n} triangles"),
        }
    }
}

#[test]
fn a_mesh_on_two_nodes_is_loaded_once_and_instanced() {
    let s = load("blender/02_shared_mesh/02_shared_mesh.gltf");
    assert_eq!(s.prototypes.len(), 1);
    let instances = s
        .objects
        .iter()
        .filter(|o| matches!(o.shape, Shape::Instance(_)))
        .count();
    assert_eq!((instances, s.triangle_count()), (2, 24));
}

#[test]
fn a_mirrored_node_keeps_its_faces_outward_in_both_backends() {
    // own/lights.gltf places one cube twice, once scaled by -1.5 in x (a negative determinant).
    let s = load("own/lights.gltf");
    for backend in Backend::available() {
        let a = accel::build(&s, backend).unwrap();
        for x in [-1.2f32, 1.2] {
            let ray = Ray::new(Vec3::new(x, 5.0, 0.0), -Vec3::Y);
            let hit = a.intersect(&ray, 0.0, f32::INFINITY).expect("the cube's top");
            assert!(hit.normal().y > 0.99, "{backend:?} x = {x}: {}", hit.normal());
            let top = if x < 0.0 { 1.0 } else { 1.5 };
            assert!((ray.at(hit.t).y - top).abs() < 1e-4, "{backend:?}: {}", ray.at(hit.t));
        }
    }
    let images: Vec<Vec<u8>> = Backend::available().into_iter().map(|b| image_bytes(&s, b)).collect();
    let (e, n) = (&images[0], images.last().unwrap());
    let differing = e.iter().zip(n).filter(|(a, b)| a.abs_diff(**b) > 2).count();
    assert!(differing * 1000 < e.len(), "{differing} of {} values differ", e.len());
}

#[test]
fn punctual_lights_and_the_camera_come_from_their_nodes() {
    let s = load("own/lights.gltf");
    let pi = std::f32::consts::PI;
    assert_eq!(s.lights.len(), 3);
    match s.lights[0] {
        Light::Point {
            position,
            intensity,
            inverse_square,
            range,
        } => {
            assert_eq!(position, Vec3::new(0.0, 3.0, 2.0));
            assert!((intensity - Vec3::new(1.0, 0.8, 0.6) * 20.0 / pi).abs().max_element() < 1e-5);
            assert!(inverse_square && range == 9.0);
        }
        l => panic!("{l:?}"),
    }
    match s.lights[1] {
        Light::Spot {
            cos_falloff, cos_cone, ..
        } => assert!((cos_falloff - 0.2f32.cos()).abs() < 1e-6 && (cos_cone - 0.4f32.cos()).abs() < 1e-6),
        l => panic!("{l:?}"),
    }
    match s.lights[2] {
        // Rotated -60 degrees about x, the sun shines down −Z turned towards −Y.
        Light::Directional { direction, intensity } => {
            assert!(
                (direction - Vec3::new(0.0, -(60f32.to_radians().sin()), -0.5)).length() < 1e-5,
                "{direction}"
            );
            assert!((intensity.x - 1.5 / pi).abs() < 1e-6);
        }
        l => panic!("{l:?}"),
    }
    let c = s.camera();
    assert!((c.position - Vec3::new(0.0, 3.0, 7.0)).length() < 1e-6);
    assert!((c.fov - 0.7f32.to_degrees()).abs() < 1e-4);
    // aspectRatio 1.5 at the bare-mesh width of 800.
    assert_eq!((s.settings.width, s.settings.height), (800, 533));
}

#[test]
fn cameras_are_chosen_by_index_or_name_and_orthographic_ones_are_refused() {
    let path = data("khronos/Cameras/Cameras.gltf");
    let with = |camera: CameraChoice| {
        Scene::load_with(
            &path,
            &LoadOptions {
                gltf: GltfOptions { scene: None, camera },
                ..Default::default()
            },
        )
    };
    let first = with(CameraChoice::First).unwrap();
    assert_eq!(with(CameraChoice::Index(0)).unwrap().camera, first.camera);
    let ortho = with(CameraChoice::Index(1)).unwrap_err().to_string();
    assert!(ortho.contains("camera 1 is orthographic"), "{ortho}");
    let past = with(CameraChoice::Index(5)).unwrap_err().to_string();
    assert!(past.contains("--camera-index takes 0 to 1, got 5"), "{past}");
    let own = data("own/lights.gltf");
    let named = Scene::load_with(
        &own,
        &LoadOptions {
            gltf: GltfOptions {
                scene: None,
                camera: CameraChoice::Name("camera".into()),
            },
            ..Default::default()
        },
    )
    .unwrap();
    assert_eq!(named.camera, load("own/lights.gltf").camera);
    let scene2 = Scene::load_with(
        &own,
        &LoadOptions {
            gltf: GltfOptions {
                scene: Some(2),
                camera: CameraChoice::First,
            },
            ..Default::default()
        },
    );
    assert!(scene2
        .unwrap_err()
        .to_string()
        .contains("has 1 scene; --gltf-scene takes 0 to 0, got 2"));
}

#[test]
fn texture_transform_test_arrows_point_at_the_green_marks() {
    // The Khronos sample's rotation quad: the arrow's tip lies on the "correct" mark when the
    // rotation is applied as the extension means it, on the red "error" mark when reversed.
    let s = load("khronos/TextureTransformTest/TextureTransformTest.gltf");
    assert_eq!((s.settings.width, s.settings.height), (800, 600));
    let a = accel::build(&s, Backend::Native).unwrap();
    let (film, _) = render(&s, a.as_ref(), &RenderOptions::default()).unwrap();
    let dark = |x, y| film.get(x, y).max_element() < 0.1;
    assert!(
        dark(248, 385),
        "the arrow's tip is not on the green mark: {}",
        film.get(248, 385)
    );
    assert!(!dark(300, 335), "the arrow points at the red mark");
}

#[test]
fn materials_follow_the_table_and_alpha_modes_cut_or_blend() {
    let mask = load("blender/01_alpha_mask/01_alpha_mask.gltf");
    let masked: Vec<_> = mask.materials.iter().filter_map(|m| m.maps.alpha).collect();
    assert_eq!(masked.len(), 1, "{:?}", mask.materials);
    let blend = load("blender/01_alpha_blend/01_alpha_blend.gltf");
    let plane = blend.materials.iter().find(|m| m.name == "Transparent_Plane").unwrap();
    assert!(plane.maps.alpha.is_some());
    // The same plane a quarter covered: three quarters of the light go straight through, and
    // its textured terms are a quarter as strong.
    let dir = common::scratch("gltf").join("blend");
    std::fs::create_dir_all(&dir).unwrap();
    let src = data("blender/01_alpha_blend");
    for f in ["01_alpha_blend.bin", "01_alpha_blend.png"] {
        std::fs::copy(src.join(f), dir.join(f)).unwrap();
    }
    let mut json: serde_json::Value =
        serde_json::from_slice(&std::fs::read(src.join("01_alpha_blend.gltf")).unwrap()).unwrap();
    json["materials"][1]["pbrMetallicRoughness"]["baseColorFactor"] = serde_json::json!([1, 0, 0, 0.25]);
    std::fs::write(dir.join("quarter.gltf"), serde_json::to_vec(&json).unwrap()).unwrap();
    let quarter = common::load(&dir.join("quarter.gltf"));
    let plane = quarter
        .materials
        .iter()
        .find(|m| m.name == "Transparent_Plane")
        .unwrap();
    assert_eq!((plane.kt, plane.ior), (Vec3::splat(0.75), 1.0));
    assert_eq!(plane.metal_rough.unwrap().coverage, 0.25);
    let ior = load("blender/17_ior/17_ior.gltf");
    let m = ior.materials.iter().find(|m| m.name == "ior_2").unwrap();
    assert!(m.ior == 2.0 && m.fresnel && m.kt.x > 0.0, "{m:?}");
    // A rough dielectric keeps its colour as diffuse and has no mirror to speak of.
    let pbr = ior.materials.iter().find(|m| m.name == "pbr").unwrap();
    assert!(
        (pbr.kd - Vec3::splat(0.8)).abs().max_element() < 1e-6 && pbr.kr.x < 0.04,
        "{pbr:?}"
    );
}

#[test]
fn a_scene_file_places_a_gltf_with_its_lights_and_a_material_override() {
    let dir = common::scratch("gltf");
    let toml = format!(
        "[camera]\nposition = [0, 4, 12]\nlook_at = [0, 0, 0]\n\
         [materials.gold]\nkd = [0.8, 0.6, 0.2]\n\
         [[objects]]\nkind = \"gltf\"\npath = \"{}\"\ntranslate = [10, 0, 0]\nmaterial = \"gold\"\n",
        data("own/lights.gltf").display()
    );
    let file = dir.join("placed.toml");
    std::fs::write(&file, toml).unwrap();
    let s = common::load(&file);
    assert_eq!(s.lights.len(), 3);
    let b = s.geometry_bounds();
    assert!((b.center().x - 10.0).abs() < 1e-4, "{b:?}");
    let gold = s.materials.iter().position(|m| m.name == "gold").unwrap() as u32;
    assert!(s.objects.iter().all(|o| o.material == gold));
    assert!(s.sources.iter().any(|p| p.ends_with("lights.gltf")));
}

/// A copy of `khronos/Box.glb` with `edit` applied to its bytes, in the scratch folder.
fn broken_glb(name: &str, edit: impl FnOnce(&mut Vec<u8>)) -> PathBuf {
    let mut bytes = std::fs::read(data("khronos/Box.glb")).unwrap();
    edit(&mut bytes);
    let path = common::scratch("gltf").join(name);
    std::fs::write(&path, bytes).unwrap();
    path
}

/// A copy of `khronos/Box.gltf` (and its buffer) with its JSON edited.
fn broken_gltf(name: &str, edit: impl FnOnce(&mut serde_json::Value)) -> PathBuf {
    let dir = common::scratch("gltf").join(name);
    std::fs::create_dir_all(&dir).unwrap();
    let mut json: serde_json::Value =
        serde_json::from_slice(&std::fs::read(data("khronos/Box.gltf")).unwrap()).unwrap();
    edit(&mut json);
    std::fs::copy(data("khronos/Box0.bin"), dir.join("Box0.bin")).unwrap();
    let path = dir.join("Box.gltf");
    std::fs::write(&path, serde_json::to_vec(&json).unwrap()).unwrap();
    path
}

#[test]
fn broken_files_are_refused_naming_the_file_and_the_object() {
    let cases = [
        (
            "broken/IndexOutOfRange/IndexOutOfRange.gltf",
            "vertex index 255 out of range",
        ),
        (
            "broken/MissingBin/BoxTextured.gltf",
            "buffer 0: 'BoxTextured0.bin' not found",
        ),
        ("broken/RecursiveNodes/RecursiveNodes.gltf", "is its own ancestor"),
        ("broken/SchemaFailures/sceneWrongType.gltf", "is not valid glTF JSON"),
        ("broken/TestNoRootNode/NoScene.gltf", "breaks the glTF schema"),
        ("broken/TestNoRootNode/SceneWithoutNodes.gltf", "missing field `nodes`"),
        (
            "broken/BoxWithInfinites-glTF-Binary/BoxWithInfinites.glb",
            "non-finite coordinate",
        ),
        ("broken/wrongTypes/badArray.gltf", "is not valid glTF JSON"),
        ("broken/wrongTypes/badNumber.gltf", "is not valid glTF JSON"),
        ("broken/wrongTypes/badObject.gltf", "is not valid glTF JSON"),
        ("broken/wrongTypes/badString.gltf", "is not valid glTF JSON"),
        ("broken/wrongTypes/badUint.gltf", "is not valid glTF JSON"),
    ];
    for (file, expect) in cases {
        let path = data(file);
        let e = load_err(&path);
        assert!(
            e.contains(expect) && e.contains(path.file_name().unwrap().to_str().unwrap()),
            "{file}: {e}"
        );
    }
    let truncated = broken_glb("truncated.glb", |b| b.truncate(b.len() / 2));
    assert!(load_err(&truncated).contains("is a truncated .glb"));
    let chunk = broken_glb("chunk.glb", |b| b[12..16].copy_from_slice(&u32::MAX.to_le_bytes()));
    assert!(load_err(&chunk).contains("claims 4294967295 bytes"));
    let version = broken_glb("version.glb", |b| b[4] = 1);
    assert!(load_err(&version).contains("version 1"));
    let huge = broken_gltf("huge", |j| j["buffers"][0]["byteLength"] = 4_294_967_296u64.into());
    assert!(load_err(&huge).contains("buffer 0 claims 4294967296 bytes, but its data has only 648"));
    let past = broken_gltf("past", |j| {
        for a in j["accessors"].as_array_mut().unwrap() {
            if a["type"] == "VEC3" {
                a["count"] = 1000.into();
            }
        }
    });
    let e = load_err(&past);
    assert!(
        e.contains("mesh 0 ('Mesh'), primitive 0") && e.contains("run past the end of buffer view"),
        "{e}"
    );
    // An accessor index past the file's (the gltf crate's own checks would index it first).
    let far = broken_gltf("far", |j| {
        j["meshes"][0]["primitives"][0]["attributes"]["POSITION"] = 99.into()
    });
    let e = load_err(&far);
    assert!(e.contains("its POSITION names accessor 99, past the file's"), "{e}");
    let draco = broken_gltf("draco", |j| {
        j["extensionsRequired"] = serde_json::json!(["KHR_draco_mesh_compression"])
    });
    assert!(load_err(&draco).contains("requires the extension KHR_draco_mesh_compression"));
    let sparse = broken_gltf("sparse", |j| {
        j["accessors"][1]["sparse"] = serde_json::json!({"count": 1,
            "indices": {"bufferView": 0, "componentType": 5125},
            "values": {"bufferView": 1}});
        j["accessors"][1]["count"] = 24.into();
    });
    let e = load_err(&sparse);
    assert!(e.contains("sparse"), "{e}");
    let optional = broken_gltf("optional", |j| {
        j["extensionsUsed"] = serde_json::json!(["EXT_meshopt_compression"])
    });
    let s = Scene::load(&optional).unwrap();
    assert!(s
        .warnings
        .iter()
        .any(|w| w.contains("uses EXT_meshopt_compression, which whitted ignores")));
}

#[test]
fn the_command_line_renders_gltf_and_refuses_bad_files_without_writing() {
    let dir = common::scratch("gltf");
    let out = dir.join("box.png");
    let run = |args: &[&str]| Command::new(env!("CARGO_BIN_EXE_whitted")).args(args).output().unwrap();
    let glb = data("khronos/BoxTextured-glTF-Binary/BoxTextured.glb");
    let o = run(&[
        "render",
        glb.to_str().unwrap(),
        "-o",
        out.to_str().unwrap(),
        "--width",
        "64",
        "--height",
        "48",
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert_eq!(image::open(&out).unwrap().width(), 64);
    let bad = dir.join("bad.png");
    let broken = data("broken/RecursiveNodes/RecursiveNodes.gltf");
    let o = run(&["render", broken.to_str().unwrap(), "-o", bad.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("its own ancestor"));
    assert!(!bad.exists());
    let cameras = data("khronos/Cameras/Cameras.gltf");
    let o = run(&[
        "render",
        cameras.to_str().unwrap(),
        "--camera-index",
        "1",
        "-o",
        bad.to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("orthographic"));
    let o = run(&["info", glb.to_str().unwrap()]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
}

/// A 2 x 2 quad in z = 0 facing +z (u along +x, glTF's v down the image, so whitted's v along
/// +y), with a 1 x 1 normal map of texel `rgb`, optionally given `tangent`s, written here.
fn normal_mapped_quad(name: &str, rgb: [u8; 3], tangent: Option<[f32; 4]>) -> Scene {
    use base64::Engine;
    let mut png = Vec::new();
    image::write_buffer_with_format(
        &mut std::io::Cursor::new(&mut png),
        &rgb,
        1,
        1,
        image::ExtendedColorType::Rgb8,
        image::ImageFormat::Png,
    )
    .unwrap();
    let mut bin: Vec<u8> = Vec::new();
    let pos = [[-1f32, -1.0, 0.0], [1.0, -1.0, 0.0], [1.0, 1.0, 0.0], [-1.0, 1.0, 0.0]];
    let uv = [[0f32, 1.0], [1.0, 1.0], [1.0, 0.0], [0.0, 0.0]];
    for p in pos {
        bin.extend(p.iter().flat_map(|x| x.to_le_bytes()));
    }
    for _ in 0..4 {
        bin.extend([0f32, 0.0, 1.0].iter().flat_map(|x| x.to_le_bytes()));
    }
    for t in uv {
        bin.extend(t.iter().flat_map(|x| x.to_le_bytes()));
    }
    for _ in 0..4 {
        bin.extend(
            tangent
                .unwrap_or([1.0, 0.0, 0.0, 1.0])
                .iter()
                .flat_map(|x| x.to_le_bytes()),
        );
    }
    bin.extend([0u16, 1, 2, 0, 2, 3].iter().flat_map(|x| x.to_le_bytes()));
    let b64 = |b: &[u8]| base64::engine::general_purpose::STANDARD.encode(b);
    let mut attributes = serde_json::json!({"POSITION": 0, "NORMAL": 1, "TEXCOORD_0": 2});
    if tangent.is_some() {
        attributes["TANGENT"] = 3.into();
    }
    let json = serde_json::json!({
        "asset": {"version": "2.0"},
        "scenes": [{"nodes": [0]}],
        "nodes": [{"mesh": 0}],
        "meshes": [{"primitives": [{"attributes": attributes, "indices": 4, "material": 0}]}],
        "materials": [{"normalTexture": {"index": 0}, "pbrMetallicRoughness": {"metallicFactor": 0.0}}],
        "textures": [{"source": 0}],
        "images": [{"uri": format!("data:image/png;base64,{}", b64(&png))}],
        "accessors": [
            {"bufferView": 0, "componentType": 5126, "count": 4, "type": "VEC3", "min": [-1, -1, 0], "max": [1, 1, 0]},
            {"bufferView": 1, "componentType": 5126, "count": 4, "type": "VEC3"},
            {"bufferView": 2, "componentType": 5126, "count": 4, "type": "VEC2"},
            {"bufferView": 3, "componentType": 5126, "count": 4, "type": "VEC4"},
            {"bufferView": 4, "componentType": 5123, "count": 6, "type": "SCALAR"}
        ],
        "bufferViews": [
            {"buffer": 0, "byteOffset": 0, "byteLength": 48},
            {"buffer": 0, "byteOffset": 48, "byteLength": 48},
            {"buffer": 0, "byteOffset": 96, "byteLength": 32},
            {"buffer": 0, "byteOffset": 128, "byteLength": 64},
            {"buffer": 0, "byteOffset": 192, "byteLength": 12}
        ],
        "buffers": [{"byteLength": bin.len(), "uri": format!("data:application/octet-stream;base64,{}", b64(&bin))}]
    });
    let path = common::scratch("gltf").join(format!("{name}.gltf"));
    std::fs::write(&path, serde_json::to_vec(&json).unwrap()).unwrap();
    common::load(&path)
}

/// The shading normal at the quad's centre seen from straight above, in both backends.
fn shading_normal(s: &Scene) -> Vec3 {
    let mut seen = Vec::new();
    for backend in Backend::available() {
        let a = accel::build(s, backend).unwrap();
        let ray = Ray::new(Vec3::new(0.1, 0.2, 3.0), -Vec3::Z);
        let hit = a.intersect(&ray, 0.0, f32::INFINITY).unwrap();
        seen.push(whitted::render::SurfacePoint::new(s, &ray, &hit).normal);
    }
    assert!((seen[0] - *seen.last().unwrap()).length() < 1e-6, "{seen:?}");
    seen[0]
}

#[test]
fn normal_maps_tilt_the_shading_normal_along_the_tangent_frame() {
    // Texel (0.85, 0.5, z): +X in tangent space, along u = world +x. MikkTSpace computes the
    // frame (no TANGENT given).
    let x = 2.0 * 217.0 / 255.0 - 1.0;
    let n = shading_normal(&normal_mapped_quad("tilt-u", [217, 128, 180], None));
    assert!(n.x > 0.5 && n.y.abs() < 0.02 && n.z > 0.3, "{n}");
    assert!((n.x / n.z - x / (2.0 * 180.0 / 255.0 - 1.0)).abs() < 0.05, "{n}");
    // Green above one half tilts up the image: whitted's +v, world +y.
    let n = shading_normal(&normal_mapped_quad("tilt-v", [128, 217, 180], None));
    assert!(n.y > 0.5 && n.x.abs() < 0.02, "{n}");
    // The file's own tangents, with the bitangent's sign turned over, tilt it the other way.
    let n = shading_normal(&normal_mapped_quad(
        "tilt-v-flipped",
        [128, 217, 180],
        Some([1.0, 0.0, 0.0, -1.0]),
    ));
    assert!(n.y < -0.5, "{n}");
    // A map pointing along the surface still leaves the normal above it (no black facets).
    let n = shading_normal(&normal_mapped_quad("flat-out", [255, 128, 0], None));
    assert!(n.z >= 0.04, "{n}");
}

#[test]
fn a_texture_reads_the_coordinate_set_it_names() {
    // Blender's export: the base colour reads TEXCOORD_0, the metallic-roughness TEXCOORD_1.
    let s = load("khronos/BoxTexcoords/boxTexcoords.gltf");
    let pbr = s
        .materials
        .iter()
        .find_map(|m| m.metal_rough)
        .expect("a textured PBR material");
    assert_eq!((pbr.base_map.unwrap().set, pbr.metal_rough_map.unwrap().set), (0, 1));
    assert!(s.warnings.is_empty(), "{:?}", s.warnings);
    let a = accel::build(&s, Backend::Native).unwrap();
    let c = s.geometry_bounds().center();
    let ray = Ray::new(c + Vec3::new(0.13, 0.21, 5.0), -Vec3::Z);
    let hit = a.intersect(&ray, 0.0, f32::INFINITY).unwrap();
    let p = whitted::render::SurfacePoint::new(&s, &ray, &hit);
    assert_ne!(p.uv, p.uv1, "the two sets differ on this box");
}

#[test]
fn quantized_attributes_are_read_as_khr_mesh_quantization_says() {
    use base64::Engine;
    // A quad whose positions are unsigned shorts (0 or 2, scaled by the node's 0.5), normals
    // normalized bytes and texture coordinates normalized unsigned bytes.
    let mut bin: Vec<u8> = Vec::new();
    for p in [[0u16, 0, 0], [2, 0, 0], [2, 2, 0], [0, 2, 0]] {
        bin.extend(p.iter().flat_map(|x| x.to_le_bytes()));
        bin.extend([0, 0]); // each element padded to 4 bytes
    }
    for _ in 0..4 {
        bin.extend([0u8, 0, 127, 0]);
    }
    for t in [[0u8, 255], [255, 255], [255, 0], [0, 0]] {
        bin.extend(t);
        bin.extend([0, 0]);
    }
    bin.extend([0u16, 1, 2, 0, 2, 3].iter().flat_map(|x| x.to_le_bytes()));
    let b64 = base64::engine::general_purpose::STANDARD.encode(&bin);
    let json = serde_json::json!({
        "asset": {"version": "2.0"},
        "extensionsUsed": ["KHR_mesh_quantization"],
        "extensionsRequired": ["KHR_mesh_quantization"],
        "scenes": [{"nodes": [0]}],
        "nodes": [{"mesh": 0, "scale": [0.5, 0.5, 0.5]}],
        "meshes": [{"primitives": [{"attributes": {"POSITION": 0, "NORMAL": 1, "TEXCOORD_0": 2}, "indices": 3}]}],
        "accessors": [
            {"bufferView": 0, "componentType": 5123, "count": 4, "type": "VEC3", "min": [0, 0, 0], "max": [2, 2, 0]},
            {"bufferView": 1, "componentType": 5120, "normalized": true, "count": 4, "type": "VEC3"},
            {"bufferView": 2, "componentType": 5121, "normalized": true, "count": 4, "type": "VEC2"},
            {"bufferView": 3, "componentType": 5123, "count": 6, "type": "SCALAR"}
        ],
        "bufferViews": [
            {"buffer": 0, "byteOffset": 0, "byteLength": 32, "byteStride": 8},
            {"buffer": 0, "byteOffset": 32, "byteLength": 16, "byteStride": 4},
            {"buffer": 0, "byteOffset": 48, "byteLength": 16, "byteStride": 4},
            {"buffer": 0, "byteOffset": 64, "byteLength": 12}
        ],
        "buffers": [{"byteLength": bin.len(), "uri": format!("data:application/octet-stream;base64,{b64}")}]
    });
    let path = common::scratch("gltf").join("quantized.gltf");
    std::fs::write(&path, serde_json::to_vec(&json).unwrap()).unwrap();
    let s = common::load(&path);
    let b = s.geometry_bounds();
    assert_eq!((b.min, b.max), (Vec3::ZERO, Vec3::new(1.0, 1.0, 0.0)));
    let a = accel::build(&s, Backend::Native).unwrap();
    let ray = Ray::new(Vec3::new(0.25, 0.75, 1.0), -Vec3::Z);
    let hit = a.intersect(&ray, 0.0, f32::INFINITY).unwrap();
    let p = whitted::render::SurfacePoint::new(&s, &ray, &hit);
    assert!((p.normal - Vec3::Z).length() < 1e-6, "{}", p.normal);
    // glTF's (0.25, 0.25) near the image's top left is whitted's (0.25, 0.75).
    assert!((p.uv - glam::Vec2::new(0.25, 0.75)).length() < 1e-2, "{}", p.uv);
}

#[test]
fn a_farm_job_of_a_gltf_fingerprints_its_buffers_and_images() {
    let dir = common::scratch("gltf").join("job");
    std::fs::create_dir_all(&dir).unwrap();
    for f in ["BoxTextured.gltf", "BoxTextured0.bin", "CesiumLogoFlat.png"] {
        std::fs::copy(data("khronos/BoxTextured-glTF").join(f), dir.join(f)).unwrap();
    }
    let run = |args: &[&str]| Command::new(env!("CARGO_BIN_EXE_whitted")).args(args).output().unwrap();
    let (scene, job) = (dir.join("BoxTextured.gltf"), dir.join("job"));
    let (scene, job) = (scene.to_str().unwrap(), job.to_str().unwrap());
    let o = run(&[
        "plan", scene, "-o", job, "--tiles", "2x1", "--width", "48", "--height", "32", "-q",
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let manifest = std::fs::read_to_string(dir.join("job/manifest.json")).unwrap();
    for f in ["BoxTextured0.bin", "CesiumLogoFlat.png", "BoxTextured.gltf"] {
        assert!(manifest.contains(f), "{f} is not fingerprinted");
    }
    let o = run(&["render", "--job", job, "--task", "0", "-q"]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    // The buffer changes after planning: the next task refuses, naming it.
    let mut bin = std::fs::read(dir.join("BoxTextured0.bin")).unwrap();
    bin[0] ^= 1;
    std::fs::write(dir.join("BoxTextured0.bin"), bin).unwrap();
    let o = run(&["render", "--job", job, "--task", "1", "-q"]);
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("BoxTextured0.bin has changed"));
}
