//! `whitted generate`: deterministic meshes of any size, written as OBJ, PLY or glTF, and a sky.

use super::args::{GenerateArgs, Shape};
use super::log::Log;
use super::paths::check_output;
use super::Exit;
use whitted::tools::{forest, generate};

/// Texels around a generated sky.
const SKY_WIDTH: u32 = 1024;
/// Fewest triangles a generated mesh has.
const MIN_TRIANGLES: u64 = 32;

/// `whitted generate scatter`: a placements file.
fn scatter(a: &GenerateArgs, log: &Log) -> anyhow::Result<Exit> {
    check_output(&a.output, &["csv"], "output")?;
    let placements = forest::scatter(&forest::Scatter {
        count: a.count,
        seed: a.seed,
        extent: a.extent,
        scale: a.scale,
        clearing: a.clearing,
    });
    forest::write_placements(&a.output, &placements)?;
    log.stat(format!(
        "wrote {} placements to {}",
        placements.len(),
        a.output.display()
    ));
    Ok(Exit::Success)
}

/// `whitted generate sky`: a latitude-longitude sky for `[environment]`.
fn sky(a: &GenerateArgs, log: &Log) -> anyhow::Result<Exit> {
    check_output(&a.output, &["exr", "hdr"], "output")?;
    whitted::tools::sky::write_sky(&a.output, SKY_WIDTH)?;
    log.stat(format!(
        "wrote a {SKY_WIDTH}x{} sky to {}",
        SKY_WIDTH / 2,
        a.output.display()
    ));
    Ok(Exit::Success)
}

pub fn run(a: GenerateArgs, log: &Log) -> anyhow::Result<Exit> {
    if a.shape == Shape::Scatter {
        return scatter(&a, log);
    }
    if a.shape == Shape::Sky {
        return sky(&a, log);
    }
    check_output(&a.output, &["obj", "ply", "glb"], "output")?;
    let extension = whitted::scene::lowercase_extension(&a.output);
    let glb = extension.as_deref() == Some("glb");
    let ply = extension.as_deref() == Some("ply") || glb;
    if a.triangles < MIN_TRIANGLES {
        log.warn(format!(
            "--triangles {} is below the smallest mesh; generating {MIN_TRIANGLES}",
            a.triangles
        ));
    }
    if a.objects.is_some() && a.shape != Shape::Terrain {
        log.warn("--objects only splits the terrain; this shape is one object");
    }
    let tris = a.triangles.max(MIN_TRIANGLES) as f64;
    let mut objects = match a.shape {
        Shape::Torus => {
            // rings·sides·2 = tris with rings = 2·sides.
            let sides = (tris / 4.0).sqrt().round().max(3.0) as u32;
            vec![generate::torus("torus", 1.0, 0.35, 2 * sides, sides)]
        }
        Shape::BumpySphere => vec![generate::bumpy_sphere(
            "sphere",
            1.0,
            (tris / 4.0).sqrt().round() as u32,
        )],
        Shape::Terrain => generate::terrain(tris as u64, a.objects.unwrap_or(16)),
        Shape::Scatter | Shape::Sky => unreachable!("handled above"),
        Shape::Cutout | Shape::Tree if ply => {
            return Err(whitted::error::Error::InvalidInput(
                "the cutout and tree assets are OBJ with an MTL; give -o a .obj path".into(),
            )
            .into());
        }
        Shape::Cutout => {
            if a.mtllib.is_some() || a.material.is_some() {
                log.warn("--mtllib and --material do not apply to the cutout assets (they have their own cutout.mtl)");
            }
            whitted::tools::cutout::write_cutout(&a.output)?;
            log.stat(format!(
                "wrote {} with cutout.mtl and its textures beside it",
                a.output.display()
            ));
            return Ok(Exit::Success);
        }
        Shape::Tree => {
            if a.mtllib.is_some() || a.material.is_some() || a.uvs {
                log.warn("--mtllib, --material and --uvs do not apply to the tree (it has its own MTL)");
            }
            forest::write_tree(&a.output)?;
            log.stat(format!("wrote {} with its MTL beside it", a.output.display()));
            return Ok(Exit::Success);
        }
    };
    for o in &mut objects {
        o.material = a.material.clone();
        if a.no_normals {
            o.normals.clear();
        }
    }
    if ply {
        if a.mtllib.is_some() || a.material.is_some() || a.uvs {
            log.warn("--mtllib, --material and --uvs are OBJ's; a PLY has positions, normals and faces, a .glb positions and indices");
        }
        // One PLY mesh: the objects' vertices and triangles in sequence.
        let (mut p, mut n, mut t) = (Vec::new(), Vec::new(), Vec::new());
        for o in &objects {
            let base = p.len() as u32;
            p.extend(o.positions.iter().map(|v| v.to_array()));
            if o.normals.len() == o.positions.len() {
                n.extend(o.normals.iter().map(|v| v.to_array()));
            }
            t.extend(o.triangles.iter().map(|tri| tri.map(|i| i + base)));
        }
        if glb {
            whitted::load::gltf::write_glb(&a.output, &p, &t)?;
        } else {
            whitted::load::ply::write(&a.output, &p, &n, &t)?;
        }
    } else {
        generate::write_obj_with(&a.output, &objects, a.mtllib.as_deref(), a.uvs)?;
    }
    log.stat(format!("wrote {}", a.output.display()));
    Ok(Exit::Success)
}
