//! Comparing two backends on the same rays: which answers agree, and whether each disagreement
//! is explained by a tie (two surfaces at the same distance) or an edge (a hit on a triangle's
//! edge or a grazing hit on a silhouette, where either answer is right to rounding).

use crate::accel::Accel;
use crate::geometry::{Hit, Ray};
use crate::scene::Scene;

/// Relative tolerance on `t` for two hits to count as the same.
pub const T_TOLERANCE: f32 = 1e-4;
/// A triangle hit with a barycentric coordinate below this is on an edge.
pub const EDGE_TOLERANCE: f32 = 1e-3;
/// A hit whose direction makes `|cos| <` this with the normal is grazing.
pub const GRAZING_COS: f32 = 2e-2;

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Verdict {
    Agree,
    /// Both hit, different primitives, same distance.
    Tie,
    /// Near an edge or silhouette: rounding decides.
    Edge,
    Mismatch,
}

pub fn same_t(a: f32, b: f32) -> bool {
    (a - b).abs() <= T_TOLERANCE * a.abs().max(b.abs()).max(1e-3)
}

fn near_edge(ray: &Ray, h: &Hit, scene: &Scene) -> bool {
    let cos = (h.ng.dot(ray.dir) / ray.dir.length()).abs();
    if cos < GRAZING_COS {
        return true;
    }
    match &scene.objects.get(h.geom_id as usize).map(|o| &o.shape) {
        Some(crate::scene::Shape::Mesh(_)) => h.u.min(h.v).min(1.0 - h.u - h.v) < EDGE_TOLERANCE,
        _ => false,
    }
}

/// Classifies a pair of closest-hit answers to the same ray.
pub fn compare_hits(scene: &Scene, ray: &Ray, a: Option<&Hit>, b: Option<&Hit>) -> Verdict {
    match (a, b) {
        (None, None) => Verdict::Agree,
        (Some(x), Some(y)) if x.geom_id == y.geom_id && x.prim_id == y.prim_id && same_t(x.t, y.t) => Verdict::Agree,
        (Some(x), Some(y)) if same_t(x.t, y.t) => {
            if x.geom_id == y.geom_id || near_edge(ray, x, scene) || near_edge(ray, y, scene) {
                Verdict::Edge
            } else {
                Verdict::Tie
            }
        }
        (Some(x), Some(y)) => {
            // Different distances: one went through a crack or past a silhouette the other hit.
            if near_edge(ray, x, scene) || near_edge(ray, y, scene) {
                Verdict::Edge
            } else {
                Verdict::Mismatch
            }
        }
        (Some(h), None) | (None, Some(h)) => {
            if near_edge(ray, h, scene) {
                Verdict::Edge
            } else {
                Verdict::Mismatch
            }
        }
    }
}

/// A disagreement worth showing: the ray and both answers, to replay it.
#[derive(Clone, Debug)]
pub struct Disagreement {
    pub ray: Ray,
    pub a: Option<Hit>,
    pub b: Option<Hit>,
    pub verdict: Verdict,
}

#[derive(Clone, Debug, Default)]
pub struct ParityReport {
    pub rays: usize,
    pub agree: usize,
    pub ties: usize,
    pub edges: usize,
    pub mismatches: Vec<Disagreement>,
    /// Occlusion queries that disagreed without an edge or tie to explain it.
    pub occlusion_mismatches: Vec<Disagreement>,
    pub occlusion_rays: usize,
    pub occlusion_agree: usize,
}

impl ParityReport {
    /// Share of closest-hit rays on which the two backends gave the same answer.
    pub fn agreement(&self) -> f64 {
        if self.rays == 0 {
            1.0
        } else {
            self.agree as f64 / self.rays as f64
        }
    }
}

/// Traces `rays` through both backends, closest-hit and any-hit, and classifies each answer.
pub fn compare_backends(scene: &Scene, a: &dyn Accel, b: &dyn Accel, rays: &[Ray]) -> ParityReport {
    a.prepare_thread();
    b.prepare_thread();
    let mut r = ParityReport::default();
    for ray in rays {
        let ha = a.intersect(ray, 0.0, f32::INFINITY);
        let hb = b.intersect(ray, 0.0, f32::INFINITY);
        r.rays += 1;
        let verdict = compare_hits(scene, ray, ha.as_ref(), hb.as_ref());
        match verdict {
            Verdict::Agree => r.agree += 1,
            Verdict::Tie => r.ties += 1,
            Verdict::Edge => r.edges += 1,
            Verdict::Mismatch => r.mismatches.push(Disagreement {
                ray: *ray,
                a: ha,
                b: hb,
                verdict,
            }),
        }
        // Occlusion up to a finite distance: both ends of the segment matter.
        let t_max = ha.or(hb).map(|h| h.t * 1.5).unwrap_or(1e3);
        let oa = a.occluded(ray, 0.0, t_max);
        let ob = b.occluded(ray, 0.0, t_max);
        r.occlusion_rays += 1;
        if oa == ob {
            r.occlusion_agree += 1;
        } else if verdict == Verdict::Agree && ha.is_some_and(|h| !near_edge(ray, &h, scene)) {
            r.occlusion_mismatches.push(Disagreement {
                ray: *ray,
                a: ha,
                b: hb,
                verdict: Verdict::Mismatch,
            });
        }
    }
    r
}

/// One ray through the centre of every pixel of the scene's camera.
pub fn primary_rays(scene: &Scene) -> Vec<Ray> {
    let s = &scene.settings;
    let cam = scene.camera().rays(s.width, s.height);
    (0..s.height)
        .flat_map(|y| (0..s.width).map(move |x| (x, y)))
        .map(|(x, y)| cam.ray(x as f32 + 0.5, y as f32 + 0.5))
        .collect()
}
