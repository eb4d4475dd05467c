//! The image being rendered: linear RGB per pixel, row 0 at the top.

use glam::Vec3;

#[derive(Clone, Debug, PartialEq)]
pub struct Film {
    pub width: u32,
    pub height: u32,
    pub pixels: Vec<Vec3>,
}

impl Film {
    pub fn new(width: u32, height: u32) -> Self {
        Self {
            width,
            height,
            pixels: vec![Vec3::ZERO; width as usize * height as usize],
        }
    }

    pub fn get(&self, x: u32, y: u32) -> Vec3 {
        self.pixels[y as usize * self.width as usize + x as usize]
    }

    pub fn set(&mut self, x: u32, y: u32, c: Vec3) {
        self.pixels[y as usize * self.width as usize + x as usize] = c;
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
