//! The one pseudo-random generator of the project's tests, benchmarks and generators: SplitMix64
//! (Steele, Lea & Flood, "Fast splittable pseudorandom number generators", OOPSLA 2014): small,
//! seeded, and the same on every machine, so generated assets are reproducible. Pixel sampling
//! has its own hash, which must depend only on the pixel (`render/sampling.rs`).

use glam::Vec3;

/// SplitMix64: a Weyl sequence of step `0x9E3779B97F4A7C15`, each state mixed by two
/// multiply-xorshifts.
#[derive(Clone, Debug)]
pub struct SplitMix64(pub u64);

impl SplitMix64 {
    /// A generator starting from `seed`.
    pub fn new(seed: u64) -> Self {
        SplitMix64(seed)
    }

    /// The next 64 random bits.
    #[inline]
    pub fn next_u64(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }

    /// Uniform in [0, 1), from the state's top 24 bits.
    #[inline]
    pub fn f32(&mut self) -> f32 {
        (self.next_u64() >> 40) as f32 / (1u64 << 24) as f32
    }

    /// Uniform in [-1, 1).
    #[inline]
    pub fn signed(&mut self) -> f32 {
        self.f32() * 2.0 - 1.0
    }

    /// Uniform in [lo, hi).
    #[inline]
    pub fn range(&mut self, lo: f32, hi: f32) -> f32 {
        lo + (hi - lo) * self.f32()
    }

    /// A point with coordinates uniform in [-s/2, s/2).
    pub fn vec3(&mut self, s: f32) -> Vec3 {
        Vec3::new(self.f32() - 0.5, self.f32() - 0.5, self.f32() - 0.5) * s
    }
}
