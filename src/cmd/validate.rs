//! `whitted validate`: exit 0 only when both backends agree within the documented thresholds.

use super::args::ValidateArgs;
use super::log::Log;
use super::paths::check_output;
use super::Exit;
use whitted::accel::{self, Backend};
use whitted::render::output;
use whitted::scene::Scene;
use whitted::tools::validate;
use whitted::Error;

pub fn run(a: ValidateArgs, log: &Log) -> anyhow::Result<Exit> {
    if let Some(p) = &a.json {
        check_output(p, &["json"], "--json")?;
    }
    if Backend::available().len() < 2 {
        return Err(Error::BackendUnavailable("embree (validate compares it with native)".into()).into());
    }
    let scene = Scene::load(&a.input)?;
    for w in &scene.warnings {
        log.warn(w);
    }
    let embree = accel::build(&scene, Backend::Embree)?;
    let native = accel::build(&scene, Backend::Native)?;
    let name = a.input.display().to_string();
    let report = validate::validate(&name, &scene, embree.as_ref(), native.as_ref(), a.rays as usize);
    // The JSON first: the verdict printed last is the whole truth.
    if let Some(path) = &a.json {
        let text = serde_json::to_string_pretty(&report).map_err(|e| Error::Render(e.to_string()))?;
        output::atomic_write(path, |tmp| std::fs::write(tmp, text).map_err(|e| e.to_string()))?;
    }
    outln!("{name}: embree vs native");
    for (family, f) in &report.families {
        outln!(
            "  {family:<10} {:>8} rays  agree {:>9.5}  ties {:>5}  precision {:>5}  edges {:>5}  unexplained {:>5}",
            f.rays,
            f.agreement,
            f.ties,
            f.precision,
            f.edges,
            f.unexplained
        );
    }
    let px = &report.pixels;
    outln!(
        "  render PSNR {:.1} dB, agreement {:.5}, over all {} pixels; {} differ: {} at ties or edges, {} explained by their rays, {} unexplained{}",
        report.psnr_db,
        px.agreement,
        px.total,
        px.differing,
        px.ties,
        px.explained,
        px.unexplained,
        if px.unchecked > 0 {
            format!(", {} not looked into", px.unchecked)
        } else {
            String::new()
        }
    );
    for w in &report.worst {
        outln!(
            "  worst [{}] {}: origin {} dir {} t_max {} | embree {} | native {}",
            w.family,
            w.verdict,
            vec3(w.origin),
            vec3(w.dir),
            w.t_max,
            w.a,
            w.b
        );
    }
    outln!(
        "  {} (thresholds: agreement >= {} of the rays that are not ties or precision cases, and no unexplained\n     disagreement, per family; no unexplained pixel, and PSNR >= {} dB over all pixels\n     unless every differing pixel is explained)",
        if report.passed { "PASS" } else { "FAIL" },
        validate::MIN_AGREEMENT,
        validate::MIN_PSNR_DB
    );
    Ok(if report.passed { Exit::Success } else { Exit::Failure })
}

fn vec3(v: [f32; 3]) -> String {
    format!("[{}, {}, {}]", v[0], v[1], v[2])
}
