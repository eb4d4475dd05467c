//! Comparing two backends on the same rays: which answers agree, and whether each disagreement
//! is explained by a tie (two surfaces at the same distance), by precision (the same surface at
//! distances that differ by no more than rounding in the two intersection tests can make), or
//! by an edge (a hit on a triangle's edge or a grazing hit on a silhouette, where either answer
//! is right to rounding). Ties and precision cases are explained and left out of the agreement
//! share, which judges the rest. `check.rs` is `whitted validate` itself: the ray families, the
//! render comparison and the report.

mod check;

pub use check::{random_rays, validate, FamilyReport, ValidateReport, Worst, MIN_AGREEMENT, MIN_PSNR_DB};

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
/// How two backends' answers to one ray compare.
pub enum Verdict {
    /// The same geometry and primitive, `t` within tolerance.
    Agree,
    /// Both hit, different primitives, same distance.
    Tie,
    /// The same primitive at distances within the two tests' rounding error of each other.
    Precision,
    /// Near an edge or silhouette: rounding decides.
    Edge,
    /// A disagreement nothing explains.
    Mismatch,
}

/// Whether two hit distances agree within the relative tolerance.
pub fn same_t(a: f32, b: f32) -> bool {
    (a - b).abs() <= T_TOLERANCE * a.abs().max(b.abs()).max(1e-3)
}

/// The largest difference in `t` that rounding can make between two watertight triangle tests
/// (or two sphere tests) of the same surface at `t`: each computes `t` from coordinates as large as
/// the origin and the hit point, through a few dozen roundings (the ray shear, the edge
/// functions, their sums and the division, Woop et al. 2013), so a bound of 64 ulps of those
/// magnitudes, in units of the direction, covers both with room.
pub fn t_error_bound(ray: &Ray, t: f32) -> f32 {
    let p = ray.at(t);
    let scale = ray.origin.abs().max_element() + p.abs().max_element();
    64.0 * f32::EPSILON * scale / ray.dir.length().max(f32::MIN_POSITIVE)
}

/// Whether two hit distances are the same to tolerance or to rounding.
fn close(ray: &Ray, a: f32, b: f32) -> bool {
    same_t(a, b) || (a - b).abs() <= t_error_bound(ray, a.max(b))
}

/// As [`close`], for two hits on the same surface with normal `n`: a rounding error across the
/// surface moves the hit along the ray by that error over the cosine of the angle between them,
/// so the bound widens as the ray grazes it (to at most `1 / GRAZING_COS` times, below which
/// a hit is an edge case anyway). Shadow rays across one surface of a 3ds Max export
/// (`tests/data/assimp/regr01.obj`) differed by 1.3-1.4 times the plain bound.
fn close_on_surface(ray: &Ray, h: &Hit, a: f32, b: f32) -> bool {
    same_t(a, b) || (a - b).abs() <= t_error_bound(ray, a.max(b)) / cosine(ray, h).max(GRAZING_COS)
}

/// `|cos|` of the angle between the ray and the surface's normal at the hit.
fn cosine(ray: &Ray, h: &Hit) -> f32 {
    (h.normal().dot(ray.dir) / ray.dir.length()).abs()
}

fn near_edge(ray: &Ray, h: &Hit, scene: &Scene) -> bool {
    if cosine(ray, h) < GRAZING_COS {
        return true;
    }
    match &scene.objects.get(h.geom_id as usize).map(|o| &o.shape) {
        Some(crate::scene::Shape::Mesh(_) | crate::scene::Shape::Instance(_)) => {
            h.u.min(h.v).min(1.0 - h.u - h.v) < EDGE_TOLERANCE
        }
        _ => false,
    }
}

/// Classifies a pair of closest-hit answers to the same ray.
pub fn compare_hits(scene: &Scene, ray: &Ray, a: Option<&Hit>, b: Option<&Hit>) -> Verdict {
    match (a, b) {
        (None, None) => Verdict::Agree,
        (Some(x), Some(y)) if x.geom_id == y.geom_id && x.prim_id == y.prim_id && same_t(x.t, y.t) => Verdict::Agree,
        (Some(x), Some(y))
            if x.geom_id == y.geom_id && x.prim_id == y.prim_id && close_on_surface(ray, x, x.t, y.t) =>
        {
            Verdict::Precision
        }
        (Some(x), Some(y)) if close(ray, x.t, y.t) => {
            // Two primitives at one distance: two objects' coincident surfaces (coplanar faces,
            // duplicates, a seam between meshes) are a tie, either answer right; within one
            // mesh, the edge two triangles share, or overlapping triangles.
            if x.geom_id == y.geom_id && (near_edge(ray, x, scene) || near_edge(ray, y, scene)) {
                Verdict::Edge
            } else {
                Verdict::Tie
            }
        }
        (Some(x), Some(y)) => {
            // Different distances: one stopped at a surface the ray starts on (a hit within
            // rounding of the origin, which one backend counts and the other skips), or went
            // through a crack or past a silhouette the other hit.
            let nearer = x.t.min(y.t);
            if nearer <= t_error_bound(ray, nearer) {
                Verdict::Precision
            } else if near_edge(ray, x, scene) || near_edge(ray, y, scene) {
                Verdict::Edge
            } else {
                Verdict::Mismatch
            }
        }
        (Some(h), None) | (None, Some(h)) => {
            // A hit within rounding of the origin: the ray starts on the surface.
            if h.t <= t_error_bound(ray, h.t) {
                Verdict::Precision
            } else if near_edge(ray, h, scene) {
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
    /// The ray.
    pub ray: Ray,
    /// Backend `a`'s answer.
    pub a: Option<Hit>,
    /// Backend `b`'s answer.
    pub b: Option<Hit>,
    /// How they compare.
    pub verdict: Verdict,
}

#[derive(Clone, Debug, Default)]
/// How two backends compare on a set of rays.
pub struct ParityReport {
    /// Closest-hit rays compared.
    pub rays: usize,
    /// Rays with the same answer.
    pub agree: usize,
    /// Rays where both hit at the same `t` but different primitives (a tie).
    pub ties: usize,
    /// Rays where both hit the same primitive at `t`s within rounding error of each other.
    pub precision: usize,
    /// Rays through an edge or vertex that one backend counts and the other not.
    pub edges: usize,
    /// The disagreements.
    pub mismatches: Vec<Disagreement>,
    /// Occlusion queries that disagreed without an edge or tie to explain it.
    pub occlusion_mismatches: Vec<Disagreement>,
    /// Any-hit rays compared.
    pub occlusion_rays: usize,
    /// Any-hit rays with the same answer.
    pub occlusion_agree: usize,
}

impl ParityReport {
    /// Share of closest-hit rays on which the two backends gave the same answer, among those
    /// that are not ties or precision cases.
    pub fn agreement(&self) -> f64 {
        share(self.agree, self.rays - self.ties - self.precision)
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
            Verdict::Precision => r.precision += 1,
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

/// A recorded query: the ray and its `t_max`.
pub type Query = (Ray, f32);

/// An accelerator that records every query it answers (to replay the integrator's secondary
/// rays through another backend).
pub struct Recorder<'a> {
    inner: &'a dyn Accel,
    closest: std::sync::Mutex<Vec<(Ray, f32)>>,
    any: std::sync::Mutex<Vec<(Ray, f32)>>,
    shadow: std::sync::Mutex<Vec<(Ray, f32)>>,
}

/// The queries a [`Recorder`] saw, by kind.
pub struct Queries {
    /// Closest-hit queries of camera, reflected and refracted rays.
    pub closest: Vec<Query>,
    /// Any-hit queries (shadow rays in scenes without transparency).
    pub any: Vec<Query>,
    /// Closest-hit queries of shadow rays (through transparent occluders).
    pub shadow: Vec<Query>,
}

impl<'a> Recorder<'a> {
    /// A recorder passing queries on to `inner`.
    pub fn new(inner: &'a dyn Accel) -> Self {
        Self {
            inner,
            closest: Default::default(),
            any: Default::default(),
            shadow: Default::default(),
        }
    }

    /// The recorded queries.
    pub fn into_queries(self) -> Queries {
        Queries {
            closest: self.closest.into_inner().unwrap_or_default(),
            any: self.any.into_inner().unwrap_or_default(),
            shadow: self.shadow.into_inner().unwrap_or_default(),
        }
    }
}

impl Accel for Recorder<'_> {
    fn intersect(&self, ray: &Ray, t_min: f32, t_max: f32) -> Option<Hit> {
        if let Ok(mut v) = self.closest.lock() {
            v.push((*ray, t_max));
        }
        self.inner.intersect(ray, t_min, t_max)
    }
    fn intersect_shadow(&self, ray: &Ray, t_min: f32, t_max: f32) -> Option<Hit> {
        if let Ok(mut v) = self.shadow.lock() {
            v.push((*ray, t_max));
        }
        self.inner.intersect_shadow(ray, t_min, t_max)
    }
    fn occluded(&self, ray: &Ray, t_min: f32, t_max: f32) -> bool {
        if let Ok(mut v) = self.any.lock() {
            v.push((*ray, t_max));
        }
        self.inner.occluded(ray, t_min, t_max)
    }
    fn backend(&self) -> crate::accel::Backend {
        self.inner.backend()
    }
    fn memory_bytes(&self) -> usize {
        self.inner.memory_bytes()
    }
    fn prepare_thread(&self) {
        self.inner.prepare_thread()
    }
    fn take_fault(&self) -> Option<String> {
        self.inner.take_fault()
    }
}

/// `part / whole`, 1 for nothing.
fn share(part: usize, whole: usize) -> f64 {
    if whole == 0 {
        1.0
    } else {
        part as f64 / whole as f64
    }
}
