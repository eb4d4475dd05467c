//! The reflected and refracted rays of a row of primary hits, traced together once the row is
//! shaded: off a mirror or through a glass, the rays of neighbouring pixels stay about as
//! coherent as the primary rays were, and `Accel::intersect_coherent` takes them as packets
//! (a packet that diverges goes on ray by ray within its node budget). Shading defers each
//! such ray with its weight and its share ([`Secondary::Defer`](super::integrator::Secondary));
//! the batch traces them, shades their hits as shading would have (their own rays one by one),
//! and puts each result in its sample's part: the picture is the same bit for bit
//! (docs/ARCHITECTURE.md, "Rendering").

use super::integrator::{Leaving, Whitted};
use super::stats::RayCounts;
use crate::geometry::{Differential, Hit, Ray};
use glam::Vec3;

/// Rays judged together: a packet's worth.
const GROUP: usize = 8;
/// A group is coherent when every ray's direction is within this cosine of its first ray's
/// (about 8 degrees): off a mirror sphere or plane the rays of neighbouring pixels are; off a
/// bumpy mirror or a rough glass they fan out, and a packet would visit the union of their
/// paths for little shared work.
const COHERENT_COS: f32 = 0.99;

/// Whether `rays` stay together enough to be traced as a packet.
fn coherent(rays: &[Ray]) -> bool {
    rays.len() > 1 && rays.iter().all(|r| r.dir.dot(rays[0].dir) >= COHERENT_COS)
}

/// Which part of a sample's radiance a deferred ray brings.
#[derive(Clone, Copy, PartialEq, Eq, Debug)]
pub enum Branch {
    Refracted,
    Reflected,
}

/// A reflected or refracted ray and what tracing it takes: its differential, depth and weight,
/// and its share (`kr` or `kt`) of the radiance it brings back.
pub struct Spawned {
    pub ray: Ray,
    pub d: Option<Differential>,
    pub depth: u32,
    pub weight: Vec3,
    pub share: Vec3,
}

/// A deferred ray: whose it is, what its radiance is weighted by, and what shading it needs.
struct Deferred {
    sample: u32,
    branch: Branch,
    /// `kr` or `kt`: the part is this times the ray's radiance.
    share: Vec3,
    /// The accumulated weight the ray's own branches are cut by.
    weight: Vec3,
    depth: u32,
    d: Option<Differential>,
}

/// The deferred rays of a row, buffers reused from row to row.
#[derive(Default)]
pub struct SecondaryBatch {
    deferred: Vec<Deferred>,
    rays: Vec<Ray>,
    hits: Vec<Option<Hit>>,
}

impl SecondaryBatch {
    /// Empties the batch for the next row.
    pub fn clear(&mut self) {
        self.deferred.clear();
        self.rays.clear();
    }

    /// Defers `spawned`, `sample`'s `branch`.
    pub fn defer(&mut self, sample: usize, branch: Branch, spawned: Spawned) {
        let Spawned {
            ray,
            d,
            depth,
            weight,
            share,
        } = spawned;
        self.deferred.push(Deferred {
            sample: sample as u32,
            branch,
            share,
            weight,
            depth,
            d,
        });
        self.rays.push(ray);
    }

    /// Traces the deferred rays together, shades what they hit and puts each share of radiance
    /// in its sample's part of `parts`.
    pub fn trace(&mut self, w: &Whitted, parts: &mut [Leaving], counts: &mut RayCounts) {
        if self.rays.is_empty() {
            return;
        }
        self.hits.clear();
        // Runs of coherent groups go to the backend at once; the other groups ray by ray.
        let groups: Vec<&[Ray]> = self.rays.chunks(GROUP).collect();
        let mut k = 0;
        while k < groups.len() {
            let run = groups[k..].iter().take_while(|g| coherent(g)).count();
            if run > 0 {
                let end = (k + run) * GROUP;
                w.accel
                    .intersect_coherent(&self.rays[k * GROUP..end.min(self.rays.len())], &mut self.hits);
                k += run;
            } else {
                let singles = groups[k].iter().map(|r| w.accel.intersect(r, 0.0, f32::INFINITY));
                self.hits.extend(singles);
                k += 1;
            }
        }
        for ((def, ray), hit) in self.deferred.iter().zip(&self.rays).zip(&self.hits) {
            let d = def.d.as_ref();
            let radiance = match hit {
                Some(hit) => w.shade(ray, d, hit, def.depth, def.weight, counts),
                None => w.background(ray, d),
            };
            let part = &mut parts[def.sample as usize];
            match def.branch {
                Branch::Refracted => part.refracted = def.share * radiance,
                Branch::Reflected => part.reflected = def.share * radiance,
            }
        }
    }
}
