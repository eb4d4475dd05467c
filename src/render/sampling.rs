//! Sample positions inside a pixel: the centre for one sample, else a stratified jittered grid
//! whose jitter depends only on the pixel and the jitter key (never on threads or tile order).

/// A small, fast, well-mixed hash (PCG output permutation) for per-pixel random streams.
pub fn hash(mut x: u32) -> u32 {
    x = x.wrapping_mul(747796405).wrapping_add(2891336453);
    let w = ((x >> ((x >> 28) + 4)) ^ x).wrapping_mul(277803737);
    (w >> 22) ^ w
}

/// The key of a frame's jitter: the render's key for frame 0 (so a still is the same for any
/// scene), a different pattern for every other frame.
pub fn jitter_key(seed: u32, frame: u32) -> u32 {
    if frame == 0 {
        seed
    } else {
        seed ^ hash(frame.wrapping_mul(0x9E37_79B9))
    }
}

/// A deterministic random stream for one pixel.
pub struct PixelRng(u32);

impl PixelRng {
    pub fn new(x: u32, y: u32, seed: u32) -> Self {
        PixelRng(hash(x ^ hash(y ^ hash(seed))))
    }

    /// Uniform in [0, 1).
    pub fn next_f32(&mut self) -> f32 {
        self.0 = hash(self.0);
        (self.0 >> 8) as f32 * (1.0 / (1u32 << 24) as f32)
    }
}

/// The grid used for `n` samples: `cols × rows` with `cols·rows == n`, as square as possible.
pub fn grid(n: u32) -> (u32, u32) {
    let mut rows = (n as f64).sqrt() as u32;
    while rows > 1 && !n.is_multiple_of(rows) {
        rows -= 1;
    }
    (n / rows.max(1), rows.max(1))
}

/// Offsets in `[0, 1)²` of the `n` samples of pixel `(x, y)`.
pub fn pixel_samples(x: u32, y: u32, n: u32, seed: u32, out: &mut Vec<(f32, f32)>) {
    out.clear();
    if n <= 1 {
        out.push((0.5, 0.5));
        return;
    }
    let (cols, rows) = grid(n);
    let mut rng = PixelRng::new(x, y, seed);
    for j in 0..rows {
        for i in 0..cols {
            let u = (i as f32 + rng.next_f32()) / cols as f32;
            let v = (j as f32 + rng.next_f32()) / rows as f32;
            out.push((u, v));
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn one_sample_is_the_centre() {
        let mut s = Vec::new();
        pixel_samples(3, 4, 1, 0, &mut s);
        assert_eq!(s, vec![(0.5, 0.5)]);
    }

    #[test]
    fn samples_are_stratified_and_deterministic() {
        let (mut a, mut b) = (Vec::new(), Vec::new());
        pixel_samples(10, 20, 16, 7, &mut a);
        pixel_samples(10, 20, 16, 7, &mut b);
        assert_eq!(a, b);
        for (k, (u, v)) in a.iter().enumerate() {
            let (i, j) = ((k % 4) as f32, (k / 4) as f32);
            assert!(*u >= i / 4.0 && *u < (i + 1.0) / 4.0);
            assert!(*v >= j / 4.0 && *v < (j + 1.0) / 4.0);
        }
        assert_eq!(grid(6), (3, 2));
        assert_eq!(grid(7), (7, 1));
    }
}
