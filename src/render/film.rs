//! The image being rendered, or a region of it: per pixel, the sum of the colour samples and
//! their weight (never an average, so films of disjoint or overlapping regions merge exactly),
//! and the same for each arbitrary output variable (AOV) asked for. Pixel coordinates are
//! always those of the full image, row 0 at the top. See docs/ARCHITECTURE.md, "Film".

use crate::error::{Error, Result};
use glam::Vec3;
use std::fmt;

pub use crate::settings::{Aov, AovSet};

/// A half-open rectangle of pixels `[x0, x1) × [y0, y1)` in full-image coordinates.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, serde::Serialize, serde::Deserialize)]
pub struct PixelBounds {
    /// First column.
    pub x0: u32,
    /// One past the last column.
    pub x1: u32,
    /// First row (row 0 is the top of the image).
    pub y0: u32,
    /// One past the last row.
    pub y1: u32,
}

impl PixelBounds {
    /// The whole of a `width × height` image.
    pub fn full(width: u32, height: u32) -> Self {
        PixelBounds {
            x0: 0,
            x1: width,
            y0: 0,
            y1: height,
        }
    }

    /// Columns.
    pub fn width(&self) -> u32 {
        self.x1.saturating_sub(self.x0)
    }

    /// Rows.
    pub fn height(&self) -> u32 {
        self.y1.saturating_sub(self.y0)
    }

    /// Pixels inside.
    pub fn pixel_count(&self) -> usize {
        self.width() as usize * self.height() as usize
    }

    /// Whether there are no pixels inside.
    pub fn is_empty(&self) -> bool {
        self.pixel_count() == 0
    }

    /// Whether pixel `(x, y)` is inside.
    pub fn contains(&self, x: u32, y: u32) -> bool {
        x >= self.x0 && x < self.x1 && y >= self.y0 && y < self.y1
    }

    /// Whether `other` lies wholly inside these bounds.
    pub fn contains_bounds(&self, other: &PixelBounds) -> bool {
        other.is_empty() || (other.x0 >= self.x0 && other.x1 <= self.x1 && other.y0 >= self.y0 && other.y1 <= self.y1)
    }

    /// The overlap of two rectangles (possibly empty).
    pub fn intersect(&self, other: &PixelBounds) -> PixelBounds {
        PixelBounds {
            x0: self.x0.max(other.x0),
            x1: self.x1.min(other.x1),
            y0: self.y0.max(other.y0),
            y1: self.y1.min(other.y1),
        }
    }

    /// The pixels, row by row.
    pub fn pixels(&self) -> impl Iterator<Item = (u32, u32)> + '_ {
        (self.y0..self.y1).flat_map(move |y| (self.x0..self.x1).map(move |x| (x, y)))
    }
}

impl fmt::Display for PixelBounds {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "[{}, {}) x [{}, {})", self.x0, self.x1, self.y0, self.y1)
    }
}

/// One pixel's AOV values.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct AovSample {
    /// See [`Aov::Depth`].
    pub depth: f32,
    /// See [`Aov::Normal`].
    pub normal: Vec3,
    /// See [`Aov::Albedo`].
    pub albedo: Vec3,
}

impl AovSample {
    /// What a primary ray that hits nothing records.
    pub const MISS: AovSample = AovSample {
        depth: f32::INFINITY,
        normal: Vec3::ZERO,
        albedo: Vec3::ZERO,
    };
}

/// Per-pixel sums of the AOVs that were asked for (empty vectors for the others) and their weight.
#[derive(Clone, Debug, PartialEq)]
struct AovSums {
    depth: Vec<f32>,
    normal: Vec<Vec3>,
    albedo: Vec<Vec3>,
    weight: Vec<f32>,
}

#[derive(Clone, Debug, PartialEq)]
/// The pixels of a region of an image: colour sums and weights, and the AOVs asked for.
pub struct Film {
    /// The full image's resolution.
    pub width: u32,
    /// The full image's height.
    pub height: u32,
    /// The pixels this film holds.
    pub bounds: PixelBounds,
    aov_set: AovSet,
    color: Vec<Vec3>,
    weight: Vec<f32>,
    /// Sums of coverage (1 where a sample met geometry, 0 where it left the scene), of the
    /// same weights as `color`; empty when the film records no alpha.
    alpha: Vec<f32>,
    aovs: AovSums,
}

impl Film {
    /// An empty film of region `bounds` of a `width × height` image, recording the AOVs in `aovs`.
    /// `bounds` must lie inside the image (the caller's `RenderJob` checks it).
    pub fn new(width: u32, height: u32, bounds: PixelBounds, aovs: AovSet) -> Self {
        debug_assert!(PixelBounds::full(width, height).contains_bounds(&bounds));
        let n = bounds.pixel_count();
        let sized = |on: bool| if on { n } else { 0 };
        // Sums start at -0.0, the identity of addition (+0.0 would turn a first sample of -0.0
        // into +0.0), so a pixel of one sample holds that sample's exact bits.
        Self {
            width,
            height,
            bounds,
            aov_set: aovs,
            color: vec![NEG_ZERO; n],
            weight: vec![0.0; n],
            alpha: Vec::new(),
            aovs: AovSums {
                depth: vec![-0.0; sized(aovs.depth)],
                normal: vec![NEG_ZERO; sized(aovs.normal)],
                albedo: vec![NEG_ZERO; sized(aovs.albedo)],
                weight: vec![0.0; sized(aovs.any())],
            },
        }
    }

    /// A film of the whole image.
    pub fn full(width: u32, height: u32, aovs: AovSet) -> Self {
        Self::new(width, height, PixelBounds::full(width, height), aovs)
    }

    /// The film, recording coverage (an alpha channel) if `on`.
    pub fn with_alpha(mut self, on: bool) -> Self {
        self.alpha = if on { vec![0.0; self.weight.len()] } else { Vec::new() };
        self
    }

    /// Whether it records coverage.
    pub fn has_alpha(&self) -> bool {
        !self.alpha.is_empty()
    }

    /// Adds `coverage`, the sum of the coverage of the samples of the last [`Film::add`] to
    /// pixel `(x, y)` (ignored when the film records none).
    pub fn add_coverage(&mut self, x: u32, y: u32, coverage: f32) {
        if self.alpha.is_empty() {
            return;
        }
        let i = self.index(x, y);
        self.alpha[i] += coverage;
    }

    /// The resolved coverage of the film's pixels, row by row (1 everywhere without alpha).
    pub fn alphas(&self) -> Vec<f32> {
        if self.alpha.is_empty() {
            return vec![1.0; self.weight.len()];
        }
        self.alpha
            .iter()
            .zip(&self.weight)
            .map(|(&a, &w)| if w > 0.0 { a / w } else { 0.0 })
            .collect()
    }

    /// The AOVs this film records.
    pub fn aov_set(&self) -> AovSet {
        self.aov_set
    }

    fn index(&self, x: u32, y: u32) -> usize {
        debug_assert!(self.bounds.contains(x, y), "pixel ({x}, {y}) outside {}", self.bounds);
        (y - self.bounds.y0) as usize * self.bounds.width() as usize + (x - self.bounds.x0) as usize
    }

    /// Adds `sum`, the sum of samples of total weight `weight`, to pixel `(x, y)`.
    pub fn add(&mut self, x: u32, y: u32, sum: Vec3, weight: f32) {
        let i = self.index(x, y);
        self.color[i] += sum;
        self.weight[i] += weight;
    }

    /// Adds one AOV sample of weight `weight` to pixel `(x, y)` (ignored when no AOV is recorded).
    pub fn add_aov(&mut self, x: u32, y: u32, a: AovSample, weight: f32) {
        if !self.aov_set.any() {
            return;
        }
        let i = self.index(x, y);
        let s = &mut self.aovs;
        if self.aov_set.depth {
            s.depth[i] += weight * a.depth;
        }
        if self.aov_set.normal {
            s.normal[i] += weight * a.normal;
        }
        if self.aov_set.albedo {
            s.albedo[i] += weight * a.albedo;
        }
        s.weight[i] += weight;
    }

    /// The colour of pixel `(x, y)`: the weighted mean of its samples, black when it has none.
    pub fn get(&self, x: u32, y: u32) -> Vec3 {
        let i = self.index(x, y);
        resolve(self.color[i], self.weight[i])
    }

    /// The colour sum and weight of pixel `(x, y)`.
    pub fn sum(&self, x: u32, y: u32) -> (Vec3, f32) {
        let i = self.index(x, y);
        (self.color[i], self.weight[i])
    }

    /// The AOVs of pixel `(x, y)` (those not recorded read as a miss).
    pub fn aov(&self, x: u32, y: u32) -> AovSample {
        if !self.aov_set.any() {
            return AovSample::MISS;
        }
        let i = self.index(x, y);
        let s = &self.aovs;
        let w = s.weight[i];
        let mut a = AovSample::MISS;
        if self.aov_set.depth {
            a.depth = if w > 0.0 { s.depth[i] / w } else { f32::INFINITY };
        }
        if self.aov_set.normal {
            a.normal = resolve(s.normal[i], w);
        }
        if self.aov_set.albedo {
            a.albedo = resolve(s.albedo[i], w);
        }
        a
    }

    /// Whether pixel `(x, y)` received any sample.
    pub fn is_covered(&self, x: u32, y: u32) -> bool {
        self.weight[self.index(x, y)] > 0.0
    }

    /// The resolved colours of the film's pixels, row by row.
    pub fn colors(&self) -> Vec<Vec3> {
        self.resolved_colors().collect()
    }

    /// The resolved colour of the `i`th pixel of the film's region, row by row.
    pub fn resolved_color(&self, i: usize) -> Vec3 {
        resolve(self.color[i], self.weight[i])
    }

    /// Pixels in the film's region.
    pub fn pixel_count(&self) -> usize {
        self.color.len()
    }

    /// [`Film::colors`], one at a time.
    pub fn resolved_colors(&self) -> impl Iterator<Item = Vec3> + '_ {
        self.color.iter().zip(&self.weight).map(|(&c, &w)| resolve(c, w))
    }

    /// Adds `other`'s sums and weights into this film. `other` must come from the same image
    /// (same resolution), lie inside these bounds and record at least these AOVs.
    pub fn merge(&mut self, other: &Film) -> Result<()> {
        if (other.width, other.height) != (self.width, self.height) {
            return Err(Error::InvalidInput(format!(
                "cannot merge a region of a {}x{} image into a {}x{} one",
                other.width, other.height, self.width, self.height
            )));
        }
        if !self.bounds.contains_bounds(&other.bounds) {
            return Err(Error::InvalidInput(format!(
                "region {} lies outside {}",
                other.bounds, self.bounds
            )));
        }
        if let Some(missing) = self.aov_set.iter().find(|a| !other.aov_set.contains(*a)) {
            return Err(Error::InvalidInput(format!(
                "region {} has no {} AOV",
                other.bounds,
                missing.name()
            )));
        }
        if self.has_alpha() && !other.has_alpha() {
            return Err(Error::InvalidInput(format!("region {} has no alpha", other.bounds)));
        }
        let w = other.bounds.width() as usize;
        for (row, y) in (other.bounds.y0..other.bounds.y1).enumerate() {
            let src = row * w;
            let dst = self.index(other.bounds.x0, y);
            for k in 0..w {
                self.color[dst + k] += other.color[src + k];
                self.weight[dst + k] += other.weight[src + k];
            }
            if self.has_alpha() {
                for k in 0..w {
                    self.alpha[dst + k] += other.alpha[src + k];
                }
            }
            if self.aov_set.any() {
                let (d, s) = (&mut self.aovs, &other.aovs);
                for k in 0..w {
                    if self.aov_set.depth {
                        d.depth[dst + k] += s.depth[src + k];
                    }
                    if self.aov_set.normal {
                        d.normal[dst + k] += s.normal[src + k];
                    }
                    if self.aov_set.albedo {
                        d.albedo[dst + k] += s.albedo[src + k];
                    }
                    d.weight[dst + k] += s.weight[src + k];
                }
            }
        }
        Ok(())
    }

    /// Peak signal-to-noise ratio in dB against another film of the same region, on the
    /// displayed (clamped to [0, 1]) values; infinite when identical.
    pub fn psnr(&self, other: &Film) -> Result<f64> {
        if self.bounds != other.bounds {
            return Err(Error::InvalidInput(format!(
                "PSNR needs films of one region, not {} and {}",
                self.bounds, other.bounds
            )));
        }
        let mut se = 0.0f64;
        for (a, b) in self.colors().iter().zip(&other.colors()) {
            let d = a.clamp(Vec3::ZERO, Vec3::ONE) - b.clamp(Vec3::ZERO, Vec3::ONE);
            se += d.length_squared() as f64;
        }
        let mse = se / (3.0 * self.bounds.pixel_count().max(1) as f64);
        Ok(if mse == 0.0 {
            f64::INFINITY
        } else {
            10.0 * (1.0 / mse).log10()
        })
    }
}

const NEG_ZERO: Vec3 = Vec3::splat(-0.0);

/// `sum / weight`, or zero without weight.
fn resolve(sum: Vec3, weight: f32) -> Vec3 {
    if weight > 0.0 {
        sum / weight
    } else {
        Vec3::ZERO
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn bounds(x0: u32, x1: u32, y0: u32, y1: u32) -> PixelBounds {
        PixelBounds { x0, x1, y0, y1 }
    }

    #[test]
    fn pixels_hold_sums_and_weights() {
        let mut f = Film::full(4, 3, AovSet::NONE);
        f.add(1, 2, Vec3::new(2.0, 4.0, 6.0), 2.0);
        f.add(1, 2, Vec3::new(1.0, 1.0, 1.0), 1.0);
        assert_eq!(f.get(1, 2), Vec3::new(1.0, 5.0 / 3.0, 7.0 / 3.0));
        assert_eq!(f.get(0, 0), Vec3::ZERO);
        assert!(!f.is_covered(0, 0) && f.is_covered(1, 2));
    }

    #[test]
    fn regions_merge_into_the_full_image_exactly() {
        let (w, h) = (7, 5);
        let value = |x: u32, y: u32| Vec3::new(x as f32, y as f32, (x * y) as f32 * 0.1);
        let mut whole = Film::full(w, h, AovSet::of(&[Aov::Depth]));
        let mut merged = Film::full(w, h, AovSet::of(&[Aov::Depth]));
        // Abutting regions of unequal sizes.
        for r in [bounds(0, 3, 0, 2), bounds(3, 7, 0, 2), bounds(0, 7, 2, 5)] {
            let mut part = Film::new(w, h, r, AovSet::ALL);
            for (x, y) in r.pixels() {
                part.add(x, y, value(x, y), 1.0);
                part.add_aov(
                    x,
                    y,
                    AovSample {
                        depth: x as f32,
                        ..AovSample::MISS
                    },
                    1.0,
                );
                whole.add(x, y, value(x, y), 1.0);
                whole.add_aov(
                    x,
                    y,
                    AovSample {
                        depth: x as f32,
                        ..AovSample::MISS
                    },
                    1.0,
                );
            }
            merged.merge(&part).unwrap();
        }
        assert_eq!(merged, whole);
        assert_eq!(merged.aov(4, 3).depth, 4.0);
    }

    #[test]
    fn merge_refuses_what_does_not_fit() {
        let mut f = Film::new(8, 8, bounds(0, 4, 0, 4), AovSet::of(&[Aov::Normal]));
        let outside = Film::new(8, 8, bounds(2, 6, 0, 4), AovSet::ALL);
        assert!(f.merge(&outside).is_err());
        let other_image = Film::new(9, 8, bounds(0, 4, 0, 4), AovSet::ALL);
        assert!(f.merge(&other_image).is_err());
        let no_normals = Film::new(8, 8, bounds(0, 2, 0, 2), AovSet::of(&[Aov::Depth]));
        assert!(f.merge(&no_normals).unwrap_err().to_string().contains("normal"));
    }

    #[test]
    fn only_the_aovs_asked_for_are_stored() {
        let f = Film::full(10, 10, AovSet::of(&[Aov::Depth]));
        assert_eq!(f.aovs.depth.len(), 100);
        assert!(f.aovs.normal.is_empty() && f.aovs.albedo.is_empty());
    }
}
