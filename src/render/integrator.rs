//! The recursive Whitted/Hall integrator (docs/ARCHITECTURE.md, "The illumination model"):
//!
//! `I = Ia·ka + Σ_i Ii·[kd (N·L) + ks (N·H)^ns | kt (N·H')^nt] + kr·Ir + kt·It`
//!
//! The bracket is chosen a priori per light: the Blinn highlight when the light is on the
//! viewer's side of the surface, Hall's transmitted highlight when it shines through a
//! transparent surface towards the viewer. Only specular-to-specular transport is global.

use super::differentials::{reflected, refracted};
use super::film::AovSample;
use super::secondary_batch::{Branch, SecondaryBatch, Spawned};
use super::shadow_batch::ShadowBatch;
use super::stats::RayCounts;
use super::surface::SurfacePoint;
use crate::accel::Accel;
use crate::geometry::{Differential, ErrorBoundedPoint, Hit, Ray};
use crate::scene::{Coefficients, Light, Scene};
use glam::Vec3;

/// A branch whose accumulated weight falls below this contributes nothing visible.
pub const MIN_WEIGHT: f32 = 1e-3;
/// Transparent occluders a shadow ray may pass through before it counts as blocked.
const MAX_SHADOW_LAYERS: u32 = 16;

/// Radiance leaving a hit in the parts [`Whitted::shade`] sums, in the order it sums them
/// (each absent part zero), so that the lights' part can be filled in later, bit for bit.
#[derive(Clone, Copy, Debug, Default)]
pub struct Leaving {
    /// Emitted and ambient light (or, for an unlit material, its colour).
    pub local: Vec3,
    /// The lights' diffuse, Blinn and transmitted-highlight terms, with shadows.
    pub lights: Vec3,
    /// The refracted ray's share.
    pub refracted: Vec3,
    /// The reflected ray's share.
    pub reflected: Vec3,
}

impl Leaving {
    /// The radiance: the parts summed in [`Whitted::shade`]'s order.
    pub fn total(&self) -> Vec3 {
        self.local + self.lights + self.refracted + self.reflected
    }
}

/// Where the local model's shadow rays get their answers.
pub enum Shadows<'b> {
    /// Traced as they are needed.
    Trace,
    /// Deferred to a batch, for sample `.1`: each light's term goes to it with its shadow ray,
    /// to be added once the batch has been traced as packets (`shadow_batch.rs`). Only where
    /// every occluder is opaque ([`Whitted::shadows_ahead`]), so that an answer is one any-hit
    /// query.
    Defer(&'b mut ShadowBatch, usize),
}

/// Where a hit's reflected and refracted rays get their radiance.
pub enum Secondary<'b> {
    /// Traced (and their hits shaded) as they are spawned.
    Trace,
    /// Deferred to a batch, for sample `.1`, to be traced together once the row is shaded
    /// (`secondary_batch.rs`).
    Defer(&'b mut SecondaryBatch, usize),
}

/// The recursive Whitted/Hall integrator over a scene and the backend answering its rays.
pub struct Whitted<'a> {
    /// What is shaded.
    pub scene: &'a Scene,
    /// Who answers the rays.
    pub accel: &'a dyn Accel,
    /// Specular bounces after the primary hit.
    pub max_depth: u32,
    transparent_scene: bool,
    /// The ambient light `Ia`: the setting, or the environment's mean where it says so.
    ambient: Vec3,
    /// Whether anything reads a footprint (a filter that uses one, and a checker, an image map
    /// or an environment to use it on): if not, camera rays need no differentials.
    pub footprints: bool,
}

impl<'a> Whitted<'a> {
    /// An integrator over `scene`, tracing with `accel`.
    pub fn new(scene: &'a Scene, accel: &'a dyn Accel) -> Self {
        let transparent_scene = scene.materials.iter().any(|m| m.kt.max_element() > 0.0);
        let ambient = match &scene.environment {
            Some(e) if e.ambient => e.mean(),
            _ => scene.settings.ambient.0,
        };
        let filtered = scene
            .materials
            .iter()
            .any(|m| m.checker.is_some() || m.maps != Default::default() || m.metal_rough.is_some());
        let footprints = scene.settings.texture_filter.uses_pyramid() && (filtered || scene.environment.is_some());
        Self {
            scene,
            accel,
            max_depth: scene.settings.max_depth,
            transparent_scene,
            ambient,
            footprints,
        }
    }

    /// What a ray that leaves the scene sees: the environment (over the footprint of `d`), or
    /// the background colour.
    pub fn background(&self, ray: &Ray, d: Option<&Differential>) -> Vec3 {
        match &self.scene.environment {
            Some(e) => e.radiance(ray.dir, d, self.scene.settings.texture_filter),
            None => self.scene.settings.background.0,
        }
    }

    /// The AOVs of a primary ray's first hit (its texture lookups over the footprint of `d`).
    pub fn aov(&self, ray: &Ray, d: Option<&Differential>, hit: Option<&Hit>) -> AovSample {
        match hit {
            None => AovSample::MISS,
            Some(h) => {
                let s = SurfacePoint::with_differential(self.scene, ray, h, d);
                AovSample {
                    depth: h.t * ray.dir.length(),
                    normal: s.normal,
                    albedo: s.material.at(&s.footprint, &self.scene.images).kd,
                }
            }
        }
    }

    /// Radiance arriving along `ray` (`dir` unit length), whose neighbours one pixel away are
    /// `d` where known. `weight` is the product of the coefficients that led here, for the
    /// contribution cut-off.
    pub fn radiance(
        &self,
        ray: &Ray,
        d: Option<&Differential>,
        depth: u32,
        weight: Vec3,
        counts: &mut RayCounts,
    ) -> Vec3 {
        match self.accel.intersect(ray, 0.0, f32::INFINITY) {
            Some(hit) => self.shade(ray, d, &hit, depth, weight, counts),
            None => self.background(ray, d),
        }
    }

    /// Radiance leaving `hit` back along `ray`: local terms, shadows, and the reflected and refracted rays below `max_depth`.
    pub fn shade(
        &self,
        ray: &Ray,
        d: Option<&Differential>,
        hit: &Hit,
        depth: u32,
        weight: Vec3,
        counts: &mut RayCounts,
    ) -> Vec3 {
        self.shade_parts(
            ray,
            d,
            hit,
            depth,
            weight,
            &mut Shadows::Trace,
            &mut Secondary::Trace,
            counts,
        )
        .total()
    }

    /// Whether the shadow rays of primary hits may be deferred and traced as packets
    /// ([`Shadows::Defer`]): where every occluder is opaque and there are lights.
    pub fn shadows_ahead(&self) -> bool {
        !self.transparent_scene && !self.scene.lights.is_empty()
    }

    /// [`Whitted::shade`] in its parts, its lights' shadow rays and its reflected and
    /// refracted rays traced now or deferred.
    #[allow(clippy::too_many_arguments)] // `shade`'s, and where the shadow and other rays go
    pub fn shade_parts(
        &self,
        ray: &Ray,
        d: Option<&Differential>,
        hit: &Hit,
        depth: u32,
        weight: Vec3,
        shadows: &mut Shadows,
        secondary: &mut Secondary,
        counts: &mut RayCounts,
    ) -> Leaving {
        let s = SurfacePoint::with_differential(self.scene, ray, hit, d);
        let m = s.material;
        let c = m.at(&s.footprint, &self.scene.images);
        if m.unlit {
            return Leaving {
                local: c.kd + c.ke,
                ..Leaving::default()
            };
        }
        let i = ray.dir;
        let v = -i;
        let mut out = Leaving {
            local: c.ke + self.ambient * c.ka,
            lights: self.direct(&s, hit, &c, v, shadows, counts),
            ..Leaving::default()
        };
        if depth >= self.max_depth {
            return out;
        }
        let cos1 = s.ns.dot(v).max(0.0);
        // Relative index across the surface: entering goes from 1 to ior, leaving back.
        let eta = if s.front { m.ior } else { 1.0 / m.ior };
        let (mut kr, kt) = m.reflect_transmit(c.kr, cos1, eta);
        if kt.max_element() > 0.0 && (weight * kt).max_element() >= MIN_WEIGHT {
            match refract(i, s.ns, cos1, eta) {
                Some(t) if t.dot(s.ng) < 0.0 => {
                    let origin = s.spawn(t);
                    counts.refraction += 1;
                    let dt = d
                        .zip(s.change.as_ref())
                        .map(|(d, c)| refracted(ray, d, c, s.ns, [c.dndx, c.dndy], s.p, t, eta));
                    let dt = dt.filter(Differential::is_finite);
                    let ray = Ray::new(origin, t);
                    let spawned = Spawned {
                        ray,
                        d: dt,
                        depth: depth + 1,
                        weight: weight * kt,
                        share: kt,
                    };
                    out.refracted = self.follow(spawned, Branch::Refracted, secondary, counts);
                }
                // Total internal reflection: the transmitted share goes to the reflected ray.
                _ => kr += kt,
            }
        }
        if kr.max_element() > 0.0 && (weight * kr).max_element() >= MIN_WEIGHT {
            let (mut r, mut n, mut dn) = (reflect(i, s.ns, cos1), s.ns, s.change.map(|c| [c.dndx, c.dndy]));
            if r.dot(s.ng) <= 0.0 {
                // The shading normal would reflect into the surface.
                (r, n, dn) = (reflect(i, s.ng, s.ng.dot(v)), s.ng, Some([Vec3::ZERO; 2]));
            }
            let origin = s.spawn(r);
            counts.reflection += 1;
            let dr = d
                .zip(s.change.as_ref())
                .map(|(d, c)| reflected(ray, d, c, n, dn.unwrap_or_default(), s.p, r));
            let dr = dr.filter(Differential::is_finite);
            let ray = Ray::new(origin, r);
            let spawned = Spawned {
                ray,
                d: dr,
                depth: depth + 1,
                weight: weight * kr,
                share: kr,
            };
            out.reflected = self.follow(spawned, Branch::Reflected, secondary, counts);
        }
        out
    }

    /// `spawned`'s share of radiance, traced now; or deferred to the batch (zero until it is
    /// traced there).
    fn follow(&self, spawned: Spawned, branch: Branch, secondary: &mut Secondary, counts: &mut RayCounts) -> Vec3 {
        match secondary {
            Secondary::Trace => {
                let s = &spawned;
                s.share * self.radiance(&s.ray, s.d.as_ref(), s.depth, s.weight, counts)
            }
            Secondary::Defer(batch, sample) => {
                batch.defer(*sample, branch, spawned);
                Vec3::ZERO
            }
        }
    }

    /// The local model's light terms, with shadows (the terms of lights on the viewer's side
    /// deferred with their shadow rays where `shadows` says so: the sum is then zero).
    fn direct(
        &self,
        s: &SurfacePoint,
        hit: &Hit,
        c: &Coefficients,
        v: Vec3,
        shadows: &mut Shadows,
        counts: &mut RayCounts,
    ) -> Vec3 {
        let m = s.material;
        let mut sum = Vec3::ZERO;
        // Where shadow rays to lights on the viewer's side leave from, found at the first such light.
        let mut lifted: Option<ErrorBoundedPoint> = None;
        for (k, light) in self.scene.lights.iter().enumerate() {
            let (l, dist) = light.towards(s.p);
            let ndl = s.ns.dot(l);
            let viewer_side = s.ng.dot(l) > 0.0;
            if viewer_side && ndl > 0.0 {
                if (c.kd + c.ks).max_element() <= 0.0 {
                    continue;
                }
                let from = *lifted.get_or_insert_with(|| self.scene.shadow_point(hit, s.at, s.front));
                let origin = from.spawn(s.ng, l);
                let vis = match shadows {
                    Shadows::Trace => self.transmittance(light, origin, counts),
                    // Unblocked, the term is the one below with `vis` one: `x * 1` is `x`.
                    Shadows::Defer(..) => Vec3::ONE,
                };
                if vis == Vec3::ZERO {
                    continue;
                }
                let h = (l + v).normalize();
                let spec = s.ns.dot(h).max(0.0).powf(c.ns);
                let term = light.intensity_towards(l, dist) * vis * (c.kd * ndl + c.ks * spec);
                match shadows {
                    Shadows::Trace => sum += term,
                    Shadows::Defer(batch, sample) => {
                        let (ray, dist) = light.shadow_ray(origin);
                        batch.defer(*sample, k, ray, dist, term);
                    }
                }
            } else if !viewer_side && m.kt.max_element() > 0.0 {
                // Hall's transmitted highlight: the light is on the far side of a transparent
                // surface. eta = (index on the viewer's side) / (index on the light's side).
                let eta = if s.front { 1.0 / m.ior } else { m.ior };
                let Some(h) = transmitted_half_vector(l, v, eta) else {
                    continue;
                };
                let vis = self.transmittance(light, s.spawn(l), counts);
                if vis == Vec3::ZERO {
                    continue;
                }
                let spec = s.ns.dot(h).max(0.0).powf(m.nt);
                sum += light.intensity_towards(l, dist) * vis * m.kt * spec;
            }
        }
        sum
    }

    /// How much light gets from `origin` (a spawned point) to `light`: 1 if unblocked, 0
    /// behind an opaque object, the product of the `kt` of transparent occluders otherwise.
    fn transmittance(&self, light: &Light, origin: Vec3, counts: &mut RayCounts) -> Vec3 {
        counts.shadow += 1;
        let (mut ray, dist) = light.shadow_ray(origin);
        let l = ray.dir;
        if !self.transparent_scene {
            return if self.accel.occluded(&ray, 0.0, dist) {
                Vec3::ZERO
            } else {
                Vec3::ONE
            };
        }
        let mut through = Vec3::ONE;
        let mut remaining = dist;
        for _ in 0..MAX_SHADOW_LAYERS {
            let Some(hit) = self.accel.intersect_shadow(&ray, 0.0, remaining) else {
                return through;
            };
            let kt = self.scene.material(hit.geom_id).kt;
            through *= kt;
            if through.max_element() < MIN_WEIGHT {
                return Vec3::ZERO;
            }
            let next = self.scene.hit_point(&ray, &hit).spawn(hit.normal(), l);
            remaining -= (next - ray.origin).dot(l);
            if remaining <= 0.0 {
                return through;
            }
            ray = Ray::new(next, l);
            counts.shadow += 1;
        }
        Vec3::ZERO
    }
}

/// `R = I + 2 N cosθ`, `cosθ = −N·I`.
pub fn reflect(i: Vec3, n: Vec3, cos: f32) -> Vec3 {
    (i + 2.0 * cos * n).normalize()
}

/// Snell refraction of unit `i` through a surface with unit normal `n` facing the incoming
/// side, `cos1 = −N·I`, relative index `eta = η2/η1`:
/// `T = (1/η) I − (cos θ2 − (1/η) cos θ1) N`. `None` on total internal reflection.
pub fn refract(i: Vec3, n: Vec3, cos1: f32, eta: f32) -> Option<Vec3> {
    let inv = 1.0 / eta;
    let radicand = 1.0 - inv * inv * (1.0 - cos1 * cos1);
    if radicand < 0.0 {
        return None;
    }
    let cos2 = radicand.sqrt();
    Some((inv * i - (cos2 - inv * cos1) * n).normalize())
}

/// Hall's transmitted-highlight half vector `H' = −(L_in − ηV)/(η − 1)`, normalised, where
/// `L_in = −l` is the light's direction of travel, `l` and `v` point from the surface to the
/// light and the viewer, and `eta` = (index on the viewer's side) / (index on the light's
/// side). It equals the surface normal exactly when `l` refracts into `v` by Snell's law
/// (so the highlight peaks when light, point and eye are collinear through a flat surface),
/// and the division by `η − 1` turns it to the viewer's side for η above and below 1.
/// `None` when both sides have the same index (no refraction, no highlight).
pub fn transmitted_half_vector(l: Vec3, v: Vec3, eta: f32) -> Option<Vec3> {
    if (eta - 1.0).abs() < 1e-6 {
        return None;
    }
    let h = -(-l - eta * v) / (eta - 1.0);
    let h = h.normalize_or_zero();
    (h != Vec3::ZERO).then_some(h)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn reflection_mirrors_about_the_normal() {
        let i = Vec3::new(1.0, -1.0, 0.0).normalize();
        let r = reflect(i, Vec3::Y, -Vec3::Y.dot(i));
        assert!((r - Vec3::new(1.0, 1.0, 0.0).normalize()).length() < 1e-6);
    }

    #[test]
    fn refraction_obeys_snell() {
        let i = Vec3::new(0.5f32.sqrt(), -(0.5f32.sqrt()), 0.0);
        let n = Vec3::Y;
        let t = refract(i, n, -n.dot(i), 1.5).unwrap();
        let sin1 = i.x;
        let sin2 = t.x;
        assert!((sin1 - 1.5 * sin2).abs() < 1e-6);
        assert!(t.y < 0.0);
        // Leaving glass past the critical angle (41.8°): total internal reflection.
        assert!(refract(i, n, -n.dot(i), 1.0 / 1.5).is_none());
        // Head-on: straight through.
        assert!((refract(-Vec3::Y, n, 1.0, 1.5).unwrap() - -Vec3::Y).length() < 1e-6);
    }

    #[test]
    fn transmitted_half_vector_is_the_normal_for_a_snell_pair() {
        // Light below a glass surface (index 1.5), viewer above in air; the refracted light ray.
        let n = Vec3::Y;
        let l_in = Vec3::new(0.3, 1.0, 0.0).normalize(); // travelling up, inside the glass
        let v = refract(l_in, -n, n.dot(l_in), 1.0 / 1.5).unwrap(); // out into the air
        let h = transmitted_half_vector(-l_in, v, 1.0 / 1.5).unwrap();
        assert!((h - n).length() < 1e-5, "{h:?}");
        // And with the media swapped (viewer in the denser medium).
        let l_in = Vec3::new(0.3, 1.0, 0.0).normalize();
        let v = refract(l_in, -n, n.dot(l_in), 1.5).unwrap();
        let h = transmitted_half_vector(-l_in, v, 1.5).unwrap();
        assert!((h - n).length() < 1e-5, "{h:?}");
        assert!(transmitted_half_vector(-Vec3::Y, Vec3::Y, 1.0).is_none());
    }
}
