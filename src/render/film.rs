//! The image being rendered: linear RGB per pixel, row 0 at the top, and optionally the
//! arbitrary output variables (AOVs) of the ray through each pixel's centre.

use glam::Vec3;

/// Per-pixel AOVs from the primary ray through the pixel centre.
#[derive(Clone, Debug, PartialEq)]
pub struct Aovs {
    /// Distance along the (unit) primary ray to the first hit; `+inf` on a miss.
    pub depth: Vec<f32>,
    /// World-space shading normal at the first hit, not flipped towards the viewer; 0 on a miss.
    pub normal: Vec<Vec3>,
    /// Diffuse reflectance `kd` at the first hit (after the checker); 0 on a miss.
    pub albedo: Vec<Vec3>,
}

impl Aovs {
    pub fn new(n: usize) -> Self {
        Self {
            depth: vec![f32::INFINITY; n],
            normal: vec![Vec3::ZERO; n],
            albedo: vec![Vec3::ZERO; n],
        }
    }
}

/// One pixel's AOV values.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct AovSample {
    pub depth: f32,
    pub normal: Vec3,
    pub albedo: Vec3,
}

impl AovSample {
    pub const MISS: AovSample = AovSample {
        depth: f32::INFINITY,
        normal: Vec3::ZERO,
        albedo: Vec3::ZERO,
    };
}

#[derive(Clone, Debug, PartialEq)]
pub struct Film {
    pub width: u32,
    pub height: u32,
    pub pixels: Vec<Vec3>,
    pub aovs: Option<Aovs>,
}

impl Film {
    pub fn new(width: u32, height: u32, with_aovs: bool) -> Self {
        let n = width as usize * height as usize;
        Self {
            width,
            height,
            pixels: vec![Vec3::ZERO; n],
            aovs: with_aovs.then(|| Aovs::new(n)),
        }
    }

    fn index(&self, x: u32, y: u32) -> usize {
        y as usize * self.width as usize + x as usize
    }

    pub fn get(&self, x: u32, y: u32) -> Vec3 {
        self.pixels[self.index(x, y)]
    }

    pub fn set(&mut self, x: u32, y: u32, c: Vec3) {
        let i = self.index(x, y);
        self.pixels[i] = c;
    }

    pub fn set_aov(&mut self, x: u32, y: u32, a: AovSample) {
        let i = self.index(x, y);
        if let Some(aovs) = &mut self.aovs {
            aovs.depth[i] = a.depth;
            aovs.normal[i] = a.normal;
            aovs.albedo[i] = a.albedo;
        }
    }

    /// Peak signal-to-noise ratio in dB against another film of the same size, on the
    /// displayed (clamped to [0, 1]) values; infinite when identical.
    pub fn psnr(&self, other: &Film) -> f64 {
        assert_eq!(
            (self.width, self.height),
            (other.width, other.height),
            "PSNR needs films of one size"
        );
        let mut se = 0.0f64;
        for (a, b) in self.pixels.iter().zip(&other.pixels) {
            let d = a.clamp(Vec3::ZERO, Vec3::ONE) - b.clamp(Vec3::ZERO, Vec3::ONE);
            se += d.length_squared() as f64;
        }
        let mse = se / (3.0 * self.pixels.len() as f64);
        if mse == 0.0 {
            f64::INFINITY
        } else {
            10.0 * (1.0 / mse).log10()
        }
    }
}
