//! The numbers of an OBJ line: floats exactly as `str::parse::<f32>` reads them (correctly
//! rounded), fast for the plain decimals exporters write, and face indices.

/// ASCII whitespace including the vertical tab (what `char::is_whitespace` says for ASCII).
#[inline(always)]
pub fn is_space(b: u8) -> bool {
    b == b' ' || (b'\t'..=b'\r').contains(&b)
}

/// 10^-k in f64, each correctly rounded (from the exact decimal literal).
const NEG_POW10: [f64; 23] = [
    1e0, 1e-1, 1e-2, 1e-3, 1e-4, 1e-5, 1e-6, 1e-7, 1e-8, 1e-9, 1e-10, 1e-11, 1e-12, 1e-13, 1e-14, 1e-15, 1e-16, 1e-17,
    1e-18, 1e-19, 1e-20, 1e-21, 1e-22,
];

/// A float, bit for bit what `str::parse::<f32>` gives. See [`float_at`].
#[cfg(test)]
fn float(tok: &[u8]) -> Option<f32> {
    let read = |s: &[u8]| {
        let mut i = 0;
        let x = float_at(s, &mut i)?;
        (i == tok.len()).then_some(x)
    };
    // At the text's end, and followed by a line (where the eight-byte steps can read).
    let padded = [tok, b" \n v 1 2 3\n"].concat();
    let (x, y) = (read(tok), read(&padded));
    assert_eq!(
        x.map(f32::to_bits),
        y.map(f32::to_bits),
        "{}",
        String::from_utf8_lossy(tok)
    );
    x
}

/// The float starting at `s[*i]` and running to the next whitespace (or the end), advancing
/// `*i` past it. Plain decimals (`-12.345678`) whose digits fit 2^53 take a fast path in one
/// pass: the mantissa is exact in f64 and its product with 10^-k (rounded) is within two f64
/// units in the last place of the exact quotient, so rounding the product to f32 is correct
/// unless it lands within those two units of a halfway point between two f32s (then, and for
/// anything else, the full parser decides). A product, not Clinger's quotient, which put a
/// division's latency on every number.
#[inline(always)]
pub fn float_at(s: &[u8], i: &mut usize) -> Option<f32> {
    let start = *i;
    let mut j = start;
    let neg = s.get(j) == Some(&b'-');
    j += neg as usize;
    let mut m: u64 = 0;
    let n_digits = digits(s, &mut j, &mut m);
    let mut frac = 0;
    if s.get(j) == Some(&b'.') {
        j += 1;
        frac = digits(s, &mut j, &mut m);
    }
    let ends = s.get(j).is_none_or(|&b| is_space(b));
    if ends && n_digits + frac > 0 && n_digits + frac <= 15 && frac < NEG_POW10.len() {
        // (m < 2^50 here: the signed conversion is one instruction, the unsigned one several.)
        let q = m as i64 as f64 * NEG_POW10[frac];
        // The 29 bits below an f32's mantissa: 1 and then zeros is halfway between two f32s.
        let below = q.to_bits() & ((1u64 << 29) - 1);
        if below.abs_diff(1 << 28) > 2 {
            *i = j;
            let f = q as f32;
            return Some(if neg { -f } else { f });
        }
    }
    while s.get(j).is_some_and(|&b| !is_space(b)) {
        j += 1;
    }
    *i = j;
    slow(&s[start..j])
}

/// Appends the decimal digits at `s[*j]` to `m` (wrapping: callers check the count), advancing
/// `*j` past them; how many there were. Eight bytes at a time where eight are left (most
/// numbers in an OBJ file are one word's worth of digits: a branch per number, not per digit).
#[inline(always)]
fn digits(s: &[u8], j: &mut usize, m: &mut u64) -> usize {
    let start = *j;
    while let Some(word) = s.get(*j..).and_then(|r| r.first_chunk::<8>()) {
        let (n, value) = leading_digits(u64::from_le_bytes(*word));
        *m = m.wrapping_mul(POW10_U64[n]).wrapping_add(value);
        *j += n;
        if n < 8 {
            return *j - start;
        }
    }
    while let Some(&b) = s.get(*j) {
        let d = b.wrapping_sub(b'0');
        if d > 9 {
            break;
        }
        *m = m.wrapping_mul(10).wrapping_add(d as u64);
        *j += 1;
    }
    *j - start
}

/// 10^n for the eight-digit steps.
const POW10_U64: [u64; 9] = [1, 10, 100, 1_000, 10_000, 100_000, 1_000_000, 10_000_000, 100_000_000];

/// How many of the eight bytes of `word` (the first in its lowest byte) are decimal digits
/// before the first that is not, and their value (SWAR: Lemire's eight-digit conversion,
/// as in fast_float). A byte's test and conversion borrow and carry only into the bytes after
/// it, so the first non-digit and the digits before it are read correctly whatever follows.
#[inline(always)]
fn leading_digits(word: u64) -> (usize, u64) {
    const ONES: u64 = 0x0101_0101_0101_0101;
    let d = word.wrapping_sub(b'0' as u64 * ONES);
    // A byte's high bit: the byte is not a digit (d >= 10, or it borrowed: d >= 0x80).
    let not_digit = (d.wrapping_add(0x76 * ONES) | d) & (0x80 * ONES);
    let n = (not_digit.trailing_zeros() / 8) as usize;
    if n == 0 {
        return (0, 0);
    }
    // The digits to the top bytes (what follows falls off), leading zeros below them.
    let v = d << (8 * (8 - n));
    let v = v.wrapping_mul(10).wrapping_add(v >> 8);
    let mask = 0x0000_00FF_0000_00FF;
    let v = ((v & mask).wrapping_mul(100 + (1_000_000 << 32)))
        .wrapping_add(((v >> 16) & mask).wrapping_mul(1 + (10_000 << 32)))
        >> 32;
    (n, v)
}

#[cold]
fn slow(tok: &[u8]) -> Option<f32> {
    std::str::from_utf8(tok).ok()?.parse::<f32>().ok()
}

/// Relative (negative) indices are stored as this bit plus the index counted from
/// `RELATIVE_BIAS` below the chunk's own count, and resolved once the chunks are merged.
pub const RELATIVE: u32 = 1 << 31;
/// See [`RELATIVE`].
pub const RELATIVE_BIAS: i64 = 1 << 30;
/// A corner without this attribute.
pub const MISSING: u32 = u32::MAX;

/// A face index (`1`-based, or negative: counted back from the last element read, where
/// `count` elements of its kind precede it in the chunk) as a stored index.
#[cfg(test)]
fn index(tok: &[u8], count: usize) -> Result<u32, &'static str> {
    let mut i = 0;
    let x = index_at(tok, &mut i, count)?;
    if i != tok.len() {
        return Err("is not an index");
    }
    Ok(x)
}

/// The common face index: one to seven digits without a sign, not 0, with eight bytes to read
/// at `s[*i]`, as a 0-based index, advancing `*i` past it; `None` (`*i` unchanged) for anything
/// else, which [`index_at`] reads (or refuses) instead.
#[inline(always)]
pub fn plain_index_at(s: &[u8], i: &mut usize) -> Option<u32> {
    let word = s.get(*i..)?.first_chunk::<8>()?;
    let (n, x) = leading_digits(u64::from_le_bytes(*word));
    if n == 0 || n == 8 || x == 0 {
        return None;
    }
    *i += n;
    Some(x as u32 - 1)
}

/// The index starting at `s[*i]` (digits with an optional sign), advancing `*i` past it.
#[inline(always)]
pub fn index_at(s: &[u8], i: &mut usize, count: usize) -> Result<u32, &'static str> {
    let mut j = *i;
    let neg = match s.get(j) {
        Some(b'-') => true,
        Some(b'+') => false,
        _ => {
            j = j.wrapping_sub(1);
            false
        }
    };
    j = j.wrapping_add(1);
    let first = j;
    let mut x: u64 = 0;
    if digits(s, &mut j, &mut x) > 10 {
        return Err("is out of range");
    }
    if j == first {
        return Err("is not an index");
    }
    *i = j;
    if x == 0 {
        return Err("is 0 (OBJ indices start at 1)");
    }
    if neg {
        let local = count as i64 - x as i64 + RELATIVE_BIAS;
        if !(0..RELATIVE_BIAS * 2 - 1).contains(&local) {
            return Err("is out of range");
        }
        Ok(RELATIVE | local as u32)
    } else if x > RELATIVE as u64 {
        Err("is out of range")
    } else {
        Ok((x - 1) as u32)
    }
}

/// A stored index as a 0-based one, given the elements of its kind before the chunk (`base`)
/// and in the whole file (`total`); `None` when out of range.
#[inline(always)]
pub fn resolve(i: u32, base: usize, total: usize) -> Option<u32> {
    let abs = if i & RELATIVE == 0 {
        i as i64
    } else {
        base as i64 + (i & !RELATIVE) as i64 - RELATIVE_BIAS
    };
    (0..total as i64).contains(&abs).then_some(abs as u32)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn float_is_std_parse_bit_for_bit() {
        let mut cases: Vec<String> = [
            "0",
            "-0",
            "1",
            "-1.5",
            ".5",
            "5.",
            "0.1",
            "3.14159",
            "-1.02095",
            "16777216",
            "16777217",
            "1234567.8",
            "0.0000001",
            "1e5",
            "1E-3",
            "nan",
            "inf",
            "-inf",
            "+2",
            "12345678901",
            "-12.345678",
            "0.000000000000001",
            "1.00000005960464477539",
            "16777217.0",
            "33554434.0",
            "0.30000001192092896",
        ]
        .iter()
        .map(|s| s.to_string())
        .collect();
        let mut rng = crate::util::random::SplitMix64::new(1);
        for _ in 0..200_000 {
            let x = rng.next_u64();
            let digits = (x >> 20) % 10u64.pow(1 + ((x >> 8) % 16) as u32);
            let dot = ((x >> 4) % 17) as usize;
            let mut s = digits.to_string();
            if dot < s.len() {
                s.insert(s.len() - dot, '.');
            }
            if x & 1 == 0 {
                s.insert(0, '-');
            }
            cases.push(s);
        }
        // Halfway cases: f32 midpoints written out exactly.
        for m in [1u32, 3, 12345, 8388607] {
            let mid = (f32::from_bits(0x3f80_0000 + m) as f64 + f32::from_bits(0x3f80_0001 + m) as f64) / 2.0;
            cases.push(format!("{mid:.15}"));
        }
        // Decimals of fifteen digits (the fast path's most) next to f32 midpoints, where any
        // shortcut in the quotient rounds wrongly (a product with a rounded reciprocal does, unless
        // it stays clear of the midpoints by its error).
        for _ in 0..200_000 {
            let x = rng.next_u64();
            let f = f32::from_bits(0x3a80_0000 + ((x >> 33) as u32 % 0x0e00_0000));
            let mid = (f as f64 + f32::from_bits(f.to_bits() + 1) as f64) / 2.0;
            let int_digits = (mid.abs().log10().floor() as i32 + 1).max(1);
            cases.push(format!("{mid:.*}", (15 - int_digits).max(0) as usize));
        }
        for c in cases {
            let want = c.parse::<f32>().ok().map(f32::to_bits);
            assert_eq!(float(c.as_bytes()).map(f32::to_bits), want, "{c}");
        }
    }

    #[test]
    fn eight_digit_steps_read_what_a_byte_loop_reads() {
        let mut rng = crate::util::random::SplitMix64::new(7);
        let alphabet = b"0123456789/ .-\n\r\t+e\xff\x00:";
        for round in 0..300_000 {
            let x = rng.next_u64();
            // Mostly digits, with a non-digit somewhere (or none).
            let mut word = [0u8; 8];
            for (k, b) in word.iter_mut().enumerate() {
                let r = (x >> (8 * k)) as u8;
                *b = if round % 3 == 0 || !r.is_multiple_of(4) {
                    b'0' + r % 10
                } else {
                    alphabet[(r / 4) as usize % alphabet.len()]
                };
            }
            let n = word.iter().position(|b| !b.is_ascii_digit()).unwrap_or(8);
            let value = word[..n].iter().fold(0u64, |v, &b| v * 10 + (b - b'0') as u64);
            assert_eq!(leading_digits(u64::from_le_bytes(word)), (n, value), "{word:?}");
        }
    }

    #[test]
    fn indices_absolute_and_relative() {
        assert_eq!(index(b"1", 0), Ok(0));
        assert_eq!(resolve(index(b"-1", 5).unwrap(), 10, 100), Some(14));
        assert_eq!(resolve(index(b"-6", 5).unwrap(), 0, 100), None);
        assert_eq!(resolve(index(b"-6", 5).unwrap(), 1, 100), Some(0));
        assert!(index(b"0", 0).is_err());
        assert!(index(b"12a", 0).is_err());
        assert!(index(b"99999999999", 0).is_err());
        assert_eq!(resolve(index(b"7", 0).unwrap(), 0, 6), None);
    }
}
