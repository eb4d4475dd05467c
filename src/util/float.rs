//! Float helpers the hot paths need without a libm call.

/// `x.floor()`, inline: on the baseline x86-64 target (no SSE4.1 `roundss`) `f32::floor` is a
/// call into libm, which the filtered checker makes seven times a lookup (docs/perf/
/// 2026-12-25-epyc-zen5-peers). The same value for every float but the sign of a zero: `-0.0`
/// gives `+0.0`, which sums and parities do not tell apart.
#[inline(always)]
pub fn floor(x: f32) -> f32 {
    // Beyond 2^23 every float is an integer (and NaN and the infinities are their own floor).
    if x.abs() >= 8_388_608.0 || x.is_nan() {
        return x;
    }
    let t = x as i32 as f32;
    if t > x {
        t - 1.0
    } else {
        t
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn floor_is_f32_floor() {
        let mut rng = crate::util::random::SplitMix64::new(7);
        let specials = [
            0.0,
            -0.5,
            0.5,
            -1.0,
            1.0,
            -1.5,
            8_388_607.5,
            -8_388_607.5,
            8_388_608.0,
            1e30,
            -1e30,
        ];
        let randoms = (0..100_000).map(|k| {
            let scale = [1e-3, 1.0, 1e3, 1e7][k % 4];
            (rng.f32() - 0.5) * scale
        });
        for x in specials.into_iter().chain(randoms) {
            assert_eq!(floor(x), x.floor(), "{x}");
        }
        assert!(floor(f32::NAN).is_nan());
        assert_eq!(floor(f32::INFINITY), f32::INFINITY);
        assert_eq!(floor(f32::NEG_INFINITY), f32::NEG_INFINITY);
        // The sign of a zero is the one difference.
        assert_eq!(floor(-0.0), 0.0);
    }
}
