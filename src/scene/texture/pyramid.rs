//! Mip pyramids: each level half the one above along each axis (rounded down, at least one
//! texel), every texel the box-filtered average of the area it covers above, in linear space
//! for colour. Sizes that are not powers of two are filtered with fractional weights rather
//! than resampled, so the pyramid adds at most a third of the image's memory (of a strip one
//! texel high, whose levels halve one way only, up to as much again).

use super::level::{linear_to_srgb, linear_to_srgb8, Level, Texels};
use rayon::prelude::*;

/// Levels 1, 2, ... down to 1×1 below `base` (none for a single texel).
pub fn pyramid(base: &Level) -> Vec<Level> {
    let mut levels: Vec<Level> = Vec::new();
    loop {
        let above = levels.last().unwrap_or(base);
        if above.width == 1 && above.height == 1 {
            return levels;
        }
        let next = downsample(above);
        levels.push(next);
    }
}

/// Which source texels a texel of a level `m` wide covers, of a level `n` wide, and with what
/// weights (summing to 1): the box `[i n/m, (i+1) n/m)`.
fn box_weights(n: u32, m: u32) -> Vec<Vec<(usize, f32)>> {
    let ratio = n as f64 / m as f64;
    (0..m)
        .map(|i| {
            let (a, b) = (i as f64 * ratio, (i + 1) as f64 * ratio);
            let mut taps = Vec::with_capacity(3);
            let mut j = a.floor();
            while j < b {
                let w = (b.min(j + 1.0) - a.max(j)) / ratio;
                if w > 0.0 {
                    taps.push(((j as usize).min(n as usize - 1), w as f32));
                }
                j += 1.0;
            }
            taps
        })
        .collect()
}

/// The level below `src`.
fn downsample(src: &Level) -> Level {
    let (width, height) = ((src.width / 2).max(1), (src.height / 2).max(1));
    let c = src.channels as usize;
    // The last channel of grey+alpha and RGBA is alpha, stored linear; the others are colour.
    let alpha = matches!(c, 2 | 4).then_some(c - 1);
    let (xs, ys) = (box_weights(src.width, width), box_weights(src.height, height));
    let rows: Vec<Vec<f32>> = ys
        .par_iter()
        .map(|ytaps| {
            let mut row = vec![0.0f32; width as usize * c];
            for (x, xtaps) in xs.iter().enumerate() {
                for &(sy, wy) in ytaps {
                    for &(sx, wx) in xtaps {
                        let t = src.index(sx, sy);
                        for k in 0..c {
                            let v = if Some(k) == alpha {
                                src.raw(t * c + k)
                            } else {
                                src.linear(t * c + k)
                            };
                            row[x * c + k] += wx * wy * v;
                        }
                    }
                }
            }
            row
        })
        .collect();
    let values = rows.into_iter().flatten();
    // Back to the source's storage: colour re-encoded as sRGB where it was.
    let encode = |k: usize, v: f32| if Some(k) == alpha { v } else { linear_to_srgb(v) };
    let mut texels = match &src.texels {
        Texels::U8(_) => Texels::U8(
            values
                .enumerate()
                .map(|(i, v)| {
                    if Some(i % c) == alpha {
                        (v.clamp(0.0, 1.0) * 255.0).round() as u8
                    } else {
                        linear_to_srgb8(v)
                    }
                })
                .collect(),
        ),
        Texels::U16(_) => Texels::U16(
            values
                .enumerate()
                .map(|(i, v)| (encode(i % c, v).clamp(0.0, 1.0) * 65535.0).round() as u16)
                .collect(),
        ),
        Texels::F32(_) => Texels::F32(values.collect()),
    };
    texels.shrink_to_fit(); // a level holds what it needs and no more

    Level {
        width,
        height,
        channels: src.channels,
        texels,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn grey(width: u32, height: u32, f: impl Fn(u32, u32) -> f32) -> Level {
        let texels = (0..height)
            .flat_map(|y| (0..width).map(move |x| (x, y)))
            .map(|(x, y)| f(x, y));
        Level {
            width,
            height,
            channels: 1,
            texels: Texels::F32(texels.collect()),
        }
    }

    #[test]
    fn weights_cover_each_source_texel_once() {
        for (n, m) in [(8, 4), (5, 2), (7, 3), (3, 1), (1, 1)] {
            let w = box_weights(n, m);
            let mut per_source = vec![0.0f32; n as usize];
            for taps in &w {
                assert!((taps.iter().map(|t| t.1).sum::<f32>() - 1.0).abs() < 1e-6);
                for &(j, wj) in taps {
                    per_source[j] += wj;
                }
            }
            // Every source texel contributes m/n of a texel in all.
            for s in per_source {
                assert!((s - m as f32 / n as f32).abs() < 1e-6, "{n}->{m}");
            }
        }
    }

    #[test]
    fn levels_keep_the_mean_and_add_at_most_a_third() {
        for (w, h) in [(64, 64), (37, 13), (1, 9), (100, 3)] {
            let base = grey(w, h, |x, y| ((x * 7 + y * 3) % 5) as f32);
            let mean = |l: &Level| {
                (0..l.width as usize * l.height as usize).map(|i| l.raw(i)).sum::<f32>() / (l.width * l.height) as f32
            };
            let levels = pyramid(&base);
            let last = levels.last().unwrap();
            assert_eq!((last.width, last.height), (1, 1));
            // Fractional weights keep the average exactly (up to rounding).
            assert!((mean(last) - mean(&base)).abs() < 1e-4, "{w}x{h}");
            let extra: usize = levels.iter().map(|l| l.texels.memory_bytes()).sum();
            let bound = if w.min(h) == 1 { 1 } else { 3 };
            assert!(bound * extra <= base.texels.memory_bytes(), "{w}x{h}: {extra}");
        }
    }

    #[test]
    fn the_8_bit_encoding_rounds_as_the_power_does() {
        for k in 0..=4096 {
            let c = k as f32 / 4096.0;
            let exact = linear_to_srgb(c) * 255.0;
            let (want, got) = (exact.round() as u8, linear_to_srgb8(c));
            // Equal, but where c lies on a midpoint to within a float's rounding.
            let on_midpoint = (exact.fract() - 0.5).abs() < 1e-3;
            assert!(
                got == want || on_midpoint && got.abs_diff(want) == 1,
                "{c}: {got} {want}"
            );
        }
        assert_eq!(linear_to_srgb8(-1.0), 0);
        assert_eq!(linear_to_srgb8(2.0), 255);
    }

    #[test]
    fn colour_is_averaged_in_linear_space() {
        // Black and white 8-bit sRGB texels average to linear 0.5, sRGB 188, not 128.
        let base = Level {
            width: 2,
            height: 1,
            channels: 1,
            texels: Texels::U8(vec![0, 255]),
        };
        let one = &pyramid(&base)[0];
        assert_eq!(one.texels, Texels::U8(vec![188]));
    }
}
