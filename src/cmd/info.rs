//! `whitted info`: counts, bounds, materials, and an estimate of a render's memory.

use super::args::InfoArgs;
use super::job::scene_warnings;
use super::log::{count, Log};
use super::Exit;
use std::time::Instant;
use whitted::accel::Backend;
use whitted::load::obj::{load_with, Library, Parser};
use whitted::render::{memory, AovSet};
use whitted::scene::{Scene, Shape};

pub fn run(a: InfoArgs, log: &Log) -> anyhow::Result<Exit> {
    let is_obj = whitted::scene::lowercase_extension(&a.input).as_deref() == Some("obj");
    if a.compare_parsers && !is_obj {
        log.warn("--compare-parsers times OBJ parsers; the input is not an .obj");
    }
    let t = Instant::now();
    let scene = Scene::load(&a.input)?;
    let load_s = t.elapsed().as_secs_f64();
    for w in &scene.warnings {
        log.warn(w);
    }
    for w in scene_warnings(&scene) {
        log.warn(w);
    }
    let file_bytes = std::fs::metadata(&a.input).map(|m| m.len()).unwrap_or(0);
    // What the load read: every file the scene came from (a TOML scene's meshes and maps too).
    let sources: std::collections::BTreeSet<_> = scene.sources.iter().collect();
    let read_bytes: u64 = sources
        .iter()
        .map(|p| std::fs::metadata(p).map(|m| m.len()).unwrap_or(0))
        .sum::<u64>()
        .max(file_bytes);
    let (mut vertices, mut mesh_bytes, mut meshes) = (0u64, 0u64, 0u64);
    let stored = scene
        .objects
        .iter()
        .filter_map(|o| match &o.shape {
            Shape::Mesh(m) => Some(m),
            _ => None,
        })
        .chain(scene.prototypes.iter().map(|p| &p.mesh));
    for m in stored {
        vertices += m.vertex_count() as u64;
        mesh_bytes += m.memory_bytes() as u64;
    }
    for o in &scene.objects {
        meshes += matches!(o.shape, Shape::Mesh(_) | Shape::Instance(_)) as u64;
    }
    let instances = scene.count(|s| matches!(s, Shape::Instance(_))) as u64;
    let tris = scene.unique_triangle_count() as u64;
    let instance_bytes = instances * whitted::scene::INSTANCE_BYTES;
    let shapes = |f: fn(&Shape) -> bool| scene.count(f) as u64;
    outln!("{}", a.input.display());
    outln!(
        "  objects    {} ({}, {}, {})",
        scene.objects.len(),
        count(meshes, "mesh", "meshes"),
        count(shapes(|s| matches!(s, Shape::Sphere(_))), "sphere", "spheres"),
        count(shapes(|s| matches!(s, Shape::Plane(_))), "plane", "planes")
    );
    if instances > 0 {
        outln!(
            "  triangles  {} instanced, {tris} stored ({} of {})",
            scene.triangle_count(),
            count(instances, "instance", "instances"),
            count(scene.prototypes.len() as u64, "shared mesh", "shared meshes"),
        );
    } else {
        outln!("  triangles  {tris}");
    }
    outln!("  vertices   {vertices}");
    let b = scene.geometry_bounds();
    if !b.is_empty() {
        let extent = b.extent().max_element();
        outln!(
            "  bounds     {} .. {}",
            point(b.min.to_array(), extent),
            point(b.max.to_array(), extent)
        );
    }
    let used: std::collections::HashSet<u32> = scene.objects.iter().map(|o| o.material).collect();
    let names: Vec<String> = scene
        .materials
        .iter()
        .enumerate()
        .map(|(k, m)| {
            if used.contains(&(k as u32)) {
                m.name.clone()
            } else {
                format!("{} (unused)", m.name)
            }
        })
        .collect();
    outln!("  materials  {}", names.join(", "));
    let texture_bytes = texture_bytes(&scene);
    let rate = if load_s >= 0.01 {
        format!(" ({:.0} MB/s)", read_bytes as f64 / 1e6 / load_s)
    } else {
        String::new()
    };
    outln!("  loaded in  {load_s:.3} s{rate}");
    print_plan(&scene, &a.build, mesh_bytes + instance_bytes + texture_bytes, tris)?;
    if a.compare_parsers && is_obj {
        compare_parsers(&a.input, file_bytes)?;
    }
    Ok(Exit::Success)
}

/// Prints the textures' and environment's lines and returns the bytes they hold while
/// rendering: each image, and its mip pyramid when the texture filter reads one.
fn texture_bytes(scene: &Scene) -> u64 {
    let filter = scene.settings.texture_filter;
    let mib = |b: u64| b as f64 / (1u64 << 20) as f64;
    let held = |i: &whitted::scene::Image| {
        let pyramid = if filter.uses_pyramid() {
            i.pyramid_bytes() as u64
        } else {
            0
        };
        (i.memory_bytes() as u64, pyramid)
    };
    let (images, pyramids) = scene
        .images
        .iter()
        .map(held)
        .fold((0, 0), |(a, b), (x, y)| (a + x, b + y));
    let with = |images: u64, pyramids: u64| {
        if filter.uses_pyramid() {
            format!(
                "{:.2} MiB + {:.2} MiB of mip pyramids ({:.0}% more; {})",
                mib(images),
                mib(pyramids),
                100.0 * pyramids as f64 / images.max(1) as f64,
                filter.name()
            )
        } else {
            format!("{:.2} MiB ({}, no pyramids)", mib(images), filter.name())
        }
    };
    if !scene.images.is_empty() {
        outln!(
            "  textures   {}, {}",
            count(scene.images.len() as u64, "image", "images"),
            with(images, pyramids)
        );
    }
    let mut environment = 0;
    if let Some(e) = &scene.environment {
        let (bytes, pyramid) = held(&e.image);
        outln!(
            "  environment {} ({}x{}), {}",
            e.image.path.display(),
            e.image.width(),
            e.image.height(),
            with(bytes, pyramid)
        );
        environment = bytes + pyramid;
    }
    images + pyramids + environment
}

/// The settings, what the accelerators' builds would be, and the memory a render needs with
/// each backend (the scene's `scene_bytes`, the structure's peak over `tris` stored triangles,
/// the image).
fn print_plan(scene: &Scene, build: &super::args::BuildArgs, scene_bytes: u64, tris: u64) -> anyhow::Result<()> {
    let s = &scene.settings;
    outln!(
        "  settings   {}x{}, {}, depth {}, {} backend",
        s.width,
        s.height,
        s.sampling(),
        s.max_depth,
        s.backend
    );
    let build = build.config()?;
    let compact = build.compact.applies(tris as usize);
    for (k, line) in build.describe(tris as usize).iter().enumerate() {
        outln!("  {}  {line}", if k == 0 { "build    " } else { "         " });
    }
    let mib = |b: u64| b as f64 / (1u64 << 20) as f64;
    let image = memory::image_bytes(s.width as u64 * s.height as u64, AovSet::NONE);
    let need = |backend: Backend| scene_bytes + backend.peak_bytes_per_triangle(tris, compact) * tris + image;
    let estimates: Vec<String> = Backend::available()
        .into_iter()
        .map(|backend| format!("{:.1} MiB with {backend}", mib(need(backend))))
        .collect();
    outln!(
        "  memory     scene {:.1} MiB; a {}x{} render needs about {}",
        mib(scene_bytes),
        s.width,
        s.height,
        estimates.join(", ")
    );
    Ok(())
}

/// A point to four significant digits of the box's size `extent` (so a box 6 units wide prints
/// millimetres, not micrometres).
fn point(p: [f32; 3], extent: f32) -> String {
    let digits = if extent > 0.0 && extent.is_finite() {
        (3.0 - extent.log10().floor()).clamp(0.0, 9.0) as usize
    } else {
        3
    };
    format!("[{:.digits$}, {:.digits$}, {:.digits$}]", p[0], p[1], p[2])
}

/// The median of five whole loads (parse, checks, the meshes' arrays) with each parser,
/// alternating, the file in the page cache.
fn compare_parsers(input: &std::path::Path, file_bytes: u64) -> anyhow::Result<()> {
    let mb = file_bytes as f64 / 1e6;
    let once = |p: Parser| -> anyhow::Result<f64> {
        let t = Instant::now();
        let (mut materials, mut images, mut warnings, mut sources) = (Vec::new(), Vec::new(), Vec::new(), Vec::new());
        let library = Library {
            materials: &mut materials,
            images: &mut images,
            warnings: &mut warnings,
            sources: &mut sources,
        };
        let r = load_with(input, library, p)?;
        let secs = t.elapsed().as_secs_f64();
        drop(r);
        Ok(secs)
    };
    let (mut tobj, mut fast) = (Vec::new(), Vec::new());
    for _ in 0..5 {
        tobj.push(once(Parser::Tobj)?);
        fast.push(once(Parser::Fast)?);
    }
    let median = |mut v: Vec<f64>| {
        v.sort_by(|a, b| a.total_cmp(b));
        v[v.len() / 2]
    };
    let spread = |v: &[f64]| {
        let (lo, hi) = v.iter().fold((f64::MAX, 0f64), |(lo, hi), &x| (lo.min(x), hi.max(x)));
        format!("{:.0}-{:.0}", mb / hi, mb / lo)
    };
    let (ts, fs) = (spread(&tobj), spread(&fast));
    let (tobj_s, fast_s) = (median(tobj), median(fast));
    outln!(
        "  parsers    whole load, median of 5: tobj {:.0} MB/s ({ts}), whitted {:.0} MB/s ({fs}): {:.1}x",
        mb / tobj_s,
        mb / fast_s,
        tobj_s / fast_s
    );
    Ok(())
}
