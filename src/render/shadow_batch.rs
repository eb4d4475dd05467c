//! The shadow rays of a row of primary hits, traced as packets once the row is shaded: half of
//! a Whitted render's rays are shadow rays, and those of neighbouring hits towards one light
//! are as coherent as the primary rays were. Shading defers each light's term with its shadow
//! ray ([`Shadows::Defer`](super::integrator::Shadows)); the batch traces the rays light by
//! light through `Accel::occluded_coherent` and adds the unblocked terms in the order shading
//! would have, so the picture is the same bit for bit (docs/ARCHITECTURE.md, "Rendering").

use super::integrator::Leaving;
use super::stats::RayCounts;
use crate::accel::Accel;
use crate::geometry::Ray;
use glam::Vec3;

/// A deferred light term: whose it is, and what it adds unless its shadow ray is blocked.
struct Deferred {
    sample: u32,
    light: u32,
    term: Vec3,
}

/// The deferred terms of a row and their shadow rays, buffers reused from row to row.
#[derive(Default)]
pub struct ShadowBatch {
    deferred: Vec<Deferred>,
    /// The shadow rays and how far each may go, in the order of `deferred`.
    rays: Vec<Ray>,
    dist: Vec<f32>,
    /// The same, light by light (with several lights), and where each came from.
    by_light: (Vec<Ray>, Vec<f32>, Vec<u32>),
    /// Whether each ray (in the order of `deferred`) is blocked.
    blocked: Vec<bool>,
    answers: Vec<bool>,
}

impl ShadowBatch {
    /// Empties the batch for the next row.
    pub fn clear(&mut self) {
        self.deferred.clear();
        self.rays.clear();
        self.dist.clear();
    }

    /// Defers light `light`'s `term` at `sample` until `ray` (segment `(0, dist)`) is traced.
    pub fn defer(&mut self, sample: usize, light: usize, ray: Ray, dist: f32, term: Vec3) {
        self.deferred.push(Deferred {
            sample: sample as u32,
            light: light as u32,
            term,
        });
        self.rays.push(ray);
        self.dist.push(dist);
    }

    /// Traces the deferred shadow rays as packets: light by light, so that consecutive rays
    /// (eight to a packet) go to one light from neighbouring points.
    pub fn trace(&mut self, accel: &dyn Accel, lights: usize, counts: &mut RayCounts) {
        counts.shadow += self.rays.len() as u64;
        self.blocked.clear();
        if lights <= 1 {
            accel.occluded_coherent(&self.rays, &self.dist, &mut self.blocked);
            return;
        }
        let (rays, dist, from) = &mut self.by_light;
        rays.clear();
        dist.clear();
        from.clear();
        for light in 0..lights as u32 {
            for (k, d) in self.deferred.iter().enumerate() {
                if d.light == light {
                    rays.push(self.rays[k]);
                    dist.push(self.dist[k]);
                    from.push(k as u32);
                }
            }
        }
        self.answers.clear();
        accel.occluded_coherent(rays, dist, &mut self.answers);
        self.blocked.resize(self.deferred.len(), false);
        for (&k, &blocked) in from.iter().zip(&self.answers) {
            self.blocked[k as usize] = blocked;
        }
    }

    /// Adds each unblocked term to its sample's lights, in the order they were deferred (each
    /// sample's in the order of its lights, as shading sums them).
    pub fn add_lights(&self, parts: &mut [Leaving]) {
        for (d, &blocked) in self.deferred.iter().zip(&self.blocked) {
            if !blocked {
                parts[d.sample as usize].lights += d.term;
            }
        }
    }
}
