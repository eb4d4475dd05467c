//! `whitted validate`: the backends compared on families of rays (primary, the integrator's
//! secondary and shadow rays, random rays, the render's packets) and on the PSNR between their
//! renders over every pixel, with the differing pixels classified beside it.

use super::*;

/// Thresholds `whitted validate` holds the backends to.
pub const MIN_AGREEMENT: f64 = 0.999;
/// Least PSNR between the backends' renders for `validate` to pass.
pub const MIN_PSNR_DB: f64 = 50.0;

/// Agreement on one family of rays.
#[derive(Clone, Debug, Default, serde::Serialize)]
pub struct FamilyReport {
    /// Rays compared.
    pub rays: usize,
    /// Rays with the same answer.
    pub agree: usize,
    /// Ties (same `t`, different primitives).
    pub ties: usize,
    /// The same primitive at `t`s within rounding error.
    pub precision: usize,
    /// Edge or vertex cases one backend counts and the other not.
    pub edges: usize,
    /// Disagreements nothing explains.
    pub unexplained: usize,
    /// Share of rays with the same answer, among those that are not ties or precision cases.
    pub agreement: f64,
}

impl FamilyReport {
    /// Both reports' rays counted as one family.
    pub fn merge(&self, o: &FamilyReport) -> FamilyReport {
        let mut f = FamilyReport {
            rays: self.rays + o.rays,
            agree: self.agree + o.agree,
            ties: self.ties + o.ties,
            precision: self.precision + o.precision,
            edges: self.edges + o.edges,
            unexplained: self.unexplained + o.unexplained,
            agreement: 0.0,
        };
        f.agreement = share(f.agree, f.rays - f.ties - f.precision);
        f
    }
}

/// A disagreement, with everything needed to replay it.
#[derive(Clone, Debug, serde::Serialize)]
pub struct Worst {
    /// The family of rays (primary, secondary, shadow, random).
    pub family: String,
    /// Ray origin.
    pub origin: [f32; 3],
    /// Ray direction.
    pub dir: [f32; 3],
    /// The query's far limit.
    pub t_max: f32,
    /// The verdict.
    pub verdict: String,
    /// `(geom_id, prim_id, t)` per backend, `None` for a miss; for any-hit queries the bool.
    pub a: String,
    /// Backend `b`'s answer (see `a`).
    pub b: String,
    /// How bad: the relative difference in `t` (1 for hit versus miss).
    pub severity: f32,
}

#[derive(Clone, Debug, serde::Serialize)]
/// The result of `whitted validate`.
pub struct ValidateReport {
    /// The input's name.
    pub input: String,
    /// Results by ray family.
    pub families: std::collections::BTreeMap<String, FamilyReport>,
    /// PSNR between the two backends' renders, dB, over every pixel.
    pub psnr_db: f64,
    /// The renders' pixels, and how those that differ are explained (beside the PSNR, never
    /// taken out of it).
    pub pixels: PixelReport,
    /// The worst disagreements (at most ten).
    pub worst: Vec<Worst>,
    /// Whether every threshold is met.
    pub passed: bool,
}

#[derive(Clone, Debug, Default, serde::Serialize)]
/// The two renders compared pixel by pixel.
pub struct PixelReport {
    /// Pixels in each render.
    pub total: usize,
    /// Pixels whose colours differ by more than half an 8-bit step in some channel.
    pub differing: usize,
    /// The share of all pixels that do not differ.
    pub agreement: f64,
    /// Of those, pixels whose primary ray ties or hits an edge.
    pub ties: usize,
    /// Of those, pixels whose shading's every query agrees or differs only by a tie, a
    /// precision case or an edge.
    pub explained: usize,
    /// Of those, pixels not looked into (past the first `MAX_PIXELS_EXPLAINED`).
    pub unchecked: usize,
    /// Of those, pixels nothing explains.
    pub unexplained: usize,
}

fn describe(h: &Option<Hit>) -> String {
    match h {
        Some(h) => format!("geom {} prim {} t {}", h.geom_id, h.prim_id, h.t),
        None => "miss".into(),
    }
}

/// Compares closest-hit answers for `(ray, t_max)` queries.
fn closest_family(
    scene: &Scene,
    a: &dyn Accel,
    b: &dyn Accel,
    name: &str,
    q: &[(Ray, f32)],
    worst: &mut Vec<Worst>,
) -> FamilyReport {
    let mut f = FamilyReport {
        rays: q.len(),
        ..Default::default()
    };
    let hits = q
        .iter()
        .map(|(ray, t_max)| (a.intersect(ray, 0.0, *t_max), b.intersect(ray, 0.0, *t_max)));
    classify_family(scene, name, q, hits, worst, &mut f, |_| {});
    f
}

/// Tallies the verdicts of pairs of closest hits into `f` (and the worst into `worst`),
/// telling `each` every verdict in order.
fn classify_family(
    scene: &Scene,
    name: &str,
    q: &[(Ray, f32)],
    hits: impl Iterator<Item = (Option<Hit>, Option<Hit>)>,
    worst: &mut Vec<Worst>,
    f: &mut FamilyReport,
    mut each: impl FnMut(Verdict),
) {
    for ((ray, t_max), (ha, hb)) in q.iter().zip(hits) {
        let verdict = compare_hits(scene, ray, ha.as_ref(), hb.as_ref());
        each(verdict);
        match verdict {
            Verdict::Agree => f.agree += 1,
            Verdict::Tie => f.ties += 1,
            Verdict::Precision => f.precision += 1,
            Verdict::Edge => f.edges += 1,
            Verdict::Mismatch => f.unexplained += 1,
        }
        if verdict != Verdict::Agree && verdict != Verdict::Precision {
            let severity = match (&ha, &hb) {
                (Some(x), Some(y)) => (x.t - y.t).abs() / x.t.abs().max(y.t.abs()).max(1e-6),
                _ => 1.0,
            };
            worst.push(Worst {
                family: name.into(),
                origin: ray.origin.to_array(),
                dir: ray.dir.to_array(),
                t_max: *t_max,
                verdict: format!("{verdict:?}"),
                a: describe(&ha),
                b: describe(&hb),
                severity,
            });
        }
    }
    f.agreement = share(f.agree, f.rays - f.ties - f.precision);
}

/// Compares any-hit answers; a disagreement is explained when the closest hit of either
/// backend is at the segment's end or on an edge.
fn any_family(scene: &Scene, a: &dyn Accel, b: &dyn Accel, q: &[(Ray, f32)], worst: &mut Vec<Worst>) -> FamilyReport {
    let mut f = FamilyReport {
        rays: q.len(),
        ..Default::default()
    };
    for (ray, t_max) in q {
        let (oa, ob) = (a.occluded(ray, 0.0, *t_max), b.occluded(ray, 0.0, *t_max));
        if oa == ob {
            f.agree += 1;
            continue;
        }
        let h = a
            .intersect(ray, 0.0, f32::INFINITY)
            .or_else(|| b.intersect(ray, 0.0, f32::INFINITY));
        let explained = h.is_some_and(|h| same_t(h.t, *t_max) || near_edge(ray, &h, scene));
        if explained {
            f.edges += 1;
        } else {
            f.unexplained += 1;
        }
        worst.push(Worst {
            family: "shadow".into(),
            origin: ray.origin.to_array(),
            dir: ray.dir.to_array(),
            t_max: *t_max,
            verdict: if explained { "Edge".into() } else { "Mismatch".into() },
            a: format!("occluded {oa}"),
            b: format!("occluded {ob}"),
            severity: if explained { 0.5 } else { 1.0 },
        });
    }
    f.agreement = share(f.agree, f.rays - f.ties - f.precision);
    f
}

/// `n` rays from random points in the scene's bounds in random directions (deterministic).
pub fn random_rays(scene: &Scene, n: usize) -> Vec<(Ray, f32)> {
    use crate::render::sampling::PixelRng;
    let b = scene.geometry_bounds();
    let b = if b.is_empty() {
        crate::geometry::Aabb::new(glam::Vec3::splat(-1.0), glam::Vec3::ONE)
    } else {
        b
    };
    let mut rng = PixelRng::new(17, 29, 0xa11);
    (0..n)
        .map(|_| {
            let mut r = || rng.next_f32();
            let o = b.min + (b.max - b.min) * glam::Vec3::new(r(), r(), r());
            let d = loop {
                let v = glam::Vec3::new(r(), r(), r()) * 2.0 - 1.0;
                if v.length_squared() > 1e-4 && v.length_squared() <= 1.0 {
                    break v.normalize();
                }
            };
            (Ray::new(o, d), f32::INFINITY)
        })
        .collect()
}

/// Validates backend `b` against `a` on a scene: primary rays (at most `max_rays`, on a grid
/// scaled down from the scene's resolution), the integrator's secondary rays, random rays,
/// and the PSNR between the two backends' renders.
pub fn validate(name: &str, scene: &Scene, a: &dyn Accel, b: &dyn Accel, max_rays: usize) -> ValidateReport {
    let small = scaled_down(scene, max_rays);
    a.prepare_thread();
    b.prepare_thread();
    let mut worst = Vec::new();
    let mut families = ray_families(scene, &small, a, b, max_rays, &mut worst);
    let (packets, tie_pixels) = packet_family(scene, &small, a, b, &mut worst);
    families.insert("packets".to_string(), packets);
    let (pixels, psnr_db) = compare_images(&small, a, b, &tie_pixels);
    worst.sort_by(|x, y| {
        (y.verdict == "Mismatch")
            .cmp(&(x.verdict == "Mismatch"))
            .then(y.severity.total_cmp(&x.severity))
    });
    worst.truncate(10);
    // The image passes at the PSNR threshold, or below it when every pixel that differs was
    // looked into and explained (coincident faces make whole pixels differ, rightly).
    let image_ok = pixels.unexplained == 0 && (psnr_db >= MIN_PSNR_DB || pixels.unchecked == 0);
    let passed = image_ok
        && families
            .values()
            .all(|f| f.unexplained == 0 && (f.rays == 0 || f.agreement >= MIN_AGREEMENT));
    ValidateReport {
        input: name.into(),
        families,
        psnr_db,
        pixels,
        worst,
        passed,
    }
}

/// The scene at about `max_rays` pixels (its aspect kept), one sample each.
fn scaled_down(scene: &Scene, max_rays: usize) -> Scene {
    let mut small = scene.clone();
    let s = &scene.settings;
    let scale = ((max_rays as f64) / (s.width as f64 * s.height as f64)).sqrt().min(1.0);
    small.settings.width = ((s.width as f64 * scale) as u32).max(1);
    small.settings.height = ((s.height as f64 * scale) as u32).max(1);
    small.settings.samples = 1;
    small
}

/// One render thread, as the comparisons want it.
fn one_thread() -> crate::render::RenderOptions {
    crate::render::RenderOptions {
        threads: Some(1),
        ..Default::default()
    }
}

/// The families of single rays: primary, the integrator's secondary and shadow rays (recorded
/// while `a` renders the small image), and random rays.
fn ray_families(
    scene: &Scene,
    small: &Scene,
    a: &dyn Accel,
    b: &dyn Accel,
    max_rays: usize,
    worst: &mut Vec<Worst>,
) -> std::collections::BTreeMap<String, FamilyReport> {
    let primary: Vec<(Ray, f32)> = primary_rays(small).into_iter().map(|r| (r, f32::INFINITY)).collect();
    let recorder = Recorder::new(a);
    let _ = crate::render::render(small, &recorder, &one_thread());
    let Queries { closest, any, shadow } = recorder.into_queries();
    // Primary rays start at the eye; everything else the integrator asked is secondary.
    let eye = small.camera().position;
    let secondary: Vec<(Ray, f32)> = closest.into_iter().filter(|(r, _)| r.origin != eye).collect();
    let mut families = std::collections::BTreeMap::new();
    families.insert(
        "primary".to_string(),
        closest_family(scene, a, b, "primary", &primary, worst),
    );
    families.insert(
        "secondary".to_string(),
        closest_family(scene, a, b, "secondary", &secondary, worst),
    );
    // Shadow rays are any-hit queries, or closest-hit ones where transparent occluders are.
    let shadow_any = any_family(scene, a, b, &any, worst);
    let shadow_closest = closest_family(scene, a, b, "shadow", &shadow, worst);
    families.insert("shadow".to_string(), shadow_any.merge(&shadow_closest));
    let random = random_rays(scene, max_rays.min(200_000));
    families.insert(
        "random".to_string(),
        closest_family(scene, a, b, "random", &random, worst),
    );
    families
}

/// The render traces its primary rays in rows of a tile at once (`intersect_coherent`:
/// Embree's packets), where a tie may fall the other way than for a single ray: compare those
/// rays as the render groups them. Also returns the pixels whose packet hits tie (or graze an
/// edge), which the image comparison leaves out, as the ray families leave ties out.
fn packet_family(
    scene: &Scene,
    small: &Scene,
    a: &dyn Accel,
    b: &dyn Accel,
    worst: &mut Vec<Worst>,
) -> (FamilyReport, std::collections::HashSet<(u32, u32)>) {
    let (w, h) = (small.settings.width, small.settings.height);
    let cam = small.camera().rays(w, h);
    let mut rows: Vec<(Ray, f32)> = Vec::with_capacity((w * h) as usize);
    let mut pixels = Vec::with_capacity((w * h) as usize);
    let (mut hits_a, mut hits_b) = (Vec::new(), Vec::new());
    for tile in crate::render::tiles(crate::render::PixelBounds::full(w, h)) {
        for y in tile.y0..tile.y1 {
            let row: Vec<Ray> = (tile.x0..tile.x1)
                .map(|x| cam.ray(x as f32 + 0.5, y as f32 + 0.5))
                .collect();
            a.intersect_coherent(&row, &mut hits_a);
            b.intersect_coherent(&row, &mut hits_b);
            rows.extend(row.into_iter().map(|r| (r, f32::INFINITY)));
            pixels.extend((tile.x0..tile.x1).map(|x| (x, y)));
        }
    }
    let mut packets = FamilyReport {
        rays: rows.len(),
        ..Default::default()
    };
    let mut explained = Vec::with_capacity(rows.len());
    classify_family(
        scene,
        "packets",
        &rows,
        hits_a.into_iter().zip(hits_b),
        worst,
        &mut packets,
        |v| explained.push(matches!(v, Verdict::Tie | Verdict::Edge)),
    );
    let tie_pixels = pixels
        .iter()
        .zip(&explained)
        .filter(|(_, e)| **e)
        .map(|(p, _)| *p)
        .collect();
    (packets, tie_pixels)
}

/// The two backends' renders of the small scene compared pixel by pixel: which differ, and
/// why, and the PSNR between them (0 if either fails).
fn compare_images(
    small: &Scene,
    a: &dyn Accel,
    b: &dyn Accel,
    tie_pixels: &std::collections::HashSet<(u32, u32)>,
) -> (PixelReport, f64) {
    let (w, h) = (small.settings.width, small.settings.height);
    let cam = small.camera().rays(w, h);
    let mut report = PixelReport {
        total: (w * h) as usize,
        ..Default::default()
    };
    let opts = one_thread();
    let (Ok((fa, _)), Ok((fb, _))) = (
        crate::render::render(small, a, &opts),
        crate::render::render(small, b, &opts),
    ) else {
        return (report, 0.0);
    };
    for y in 0..h {
        for x in 0..w {
            if (fa.get(x, y) - fb.get(x, y)).abs().max_element() <= 0.5 / 255.0 {
                continue;
            }
            report.differing += 1;
            if tie_pixels.contains(&(x, y)) {
                report.ties += 1;
            } else if report.explained + report.unexplained >= MAX_PIXELS_EXPLAINED {
                report.unchecked += 1;
            } else if pixel_explained(small, a, b, &cam.ray(x as f32 + 0.5, y as f32 + 0.5)) {
                // Every query its shading asks gets answers that agree or differ only by a
                // tie, a precision case or an edge (a shadow ray through coincident glass).
                report.explained += 1;
            } else {
                report.unexplained += 1;
            }
        }
    }
    report.agreement = 1.0 - report.differing as f64 / report.total.max(1) as f64;
    (report, fa.psnr(&fb).unwrap_or(0.0))
}

/// Most differing pixels `validate` re-traces to explain.
const MAX_PIXELS_EXPLAINED: usize = 20_000;

/// Whether the difference at a pixel (its centre ray `ray`) comes only from explained
/// disagreements: every query either backend's shading of it asks, answered by both backends,
/// agrees or is a tie, a precision case or an edge. (The colours of a pixel whose every query
/// agrees exactly cannot differ; where they do, the backends' hits differed within rounding,
/// and the rays their shading sent from those points, each answered alike by both, differ.)
fn pixel_explained(scene: &Scene, a: &dyn Accel, b: &dyn Accel, ray: &Ray) -> bool {
    [a, b].into_iter().all(|shader| {
        let recorder = Recorder::new(shader);
        let mut counts = crate::render::RayCounts::default();
        let _ = crate::render::Whitted::new(scene, &recorder).radiance(ray, None, 0, glam::Vec3::ONE, &mut counts);
        let q = recorder.into_queries();
        let mut scratch = Vec::new();
        closest_family(scene, a, b, "pixel", &q.closest, &mut scratch).unexplained == 0
            && closest_family(scene, a, b, "pixel", &q.shadow, &mut scratch).unexplained == 0
            && any_family(scene, a, b, &q.any, &mut scratch).unexplained == 0
    })
}
