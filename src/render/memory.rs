//! What a render holds in memory, as the renderer allocates it: the one place both the image
//! size check and `whitted info`'s estimate take their numbers from.

use super::film::AovSet;
use std::path::Path;

/// Film bytes per pixel: the colour sum (3 floats) and its weight.
pub const FILM_BYTES_PER_PIXEL: u64 = 16;
/// Film bytes per pixel for the AOVs: depth, normal and albedo sums (7 floats) and a weight.
pub const AOV_FILM_BYTES_PER_PIXEL: u64 = 32;
/// Bytes per pixel while the image is written: the resolved colours (3 floats), the encoder's
/// samples (3 floats) and the encoded pixel.
pub const OUTPUT_BYTES_PER_PIXEL: u64 = 28;
/// The same for the AOV channels: resolved values (7 floats) and the encoder's copy.
pub const AOV_OUTPUT_BYTES_PER_PIXEL: u64 = 56;

/// Bytes a render of `pixels` pixels holds at its peak, beyond the scene and its acceleration
/// structure.
pub fn image_bytes(pixels: u64, aovs: AovSet) -> u64 {
    let per = FILM_BYTES_PER_PIXEL
        + OUTPUT_BYTES_PER_PIXEL
        + if aovs.any() {
            AOV_FILM_BYTES_PER_PIXEL + AOV_OUTPUT_BYTES_PER_PIXEL
        } else {
            0
        };
    pixels * per
}

/// The environment variable that sets a memory budget below what the machine has (bytes, or
/// with a `K`, `M` or `G` suffix): for a node shared with other jobs.
pub const MEMORY_LIMIT_VAR: &str = "WHITTED_MEMORY_LIMIT";

/// Memory a render may use: the least of what the system says is available (Linux
/// `MemAvailable`), what the process's cgroup has left (a batch scheduler's limit), and
/// [`MEMORY_LIMIT_VAR`]; `None` when none of them tells.
pub fn available_bytes() -> Option<u64> {
    let meminfo = || {
        let info = std::fs::read_to_string("/proc/meminfo").ok()?;
        let line = info.lines().find(|l| l.starts_with("MemAvailable:"))?;
        let kib: u64 = line.split_whitespace().nth(1)?.parse().ok()?;
        Some(kib * 1024)
    };
    let cgroup = || {
        let read = |f: &str| std::fs::read_to_string(Path::new("/sys/fs/cgroup").join(f)).ok();
        let max: u64 = read("memory.max")?.trim().parse().ok()?; // "max" when unlimited
        let current: u64 = read("memory.current")?.trim().parse().ok()?;
        Some(max.saturating_sub(current))
    };
    let budget = || parse_bytes(&std::env::var(MEMORY_LIMIT_VAR).ok()?);
    [meminfo(), cgroup(), budget()].into_iter().flatten().min()
}

/// `123`, `64K`, `512M`, `2G` (binary units) as bytes.
pub fn parse_bytes(s: &str) -> Option<u64> {
    let s = s.trim();
    let (digits, unit) = match s.char_indices().last()? {
        (i, c) if c.is_ascii_alphabetic() => (&s[..i], c.to_ascii_uppercase()),
        _ => (s, 'B'),
    };
    let shift = match unit {
        'B' => 0,
        'K' => 10,
        'M' => 20,
        'G' => 30,
        'T' => 40,
        _ => return None,
    };
    digits.trim().parse::<u64>().ok()?.checked_mul(1 << shift)
}

/// Refuses an image whose buffers would not fit in the memory available, saying how much it
/// would need.
pub fn check_image(width: u32, height: u32, aovs: AovSet) -> crate::Result<()> {
    let need = image_bytes(width as u64 * height as u64, aovs);
    let available = available_bytes().unwrap_or(u64::MAX);
    if need > available {
        let gib = |b: u64| b as f64 / (1u64 << 30) as f64;
        return Err(crate::Error::InvalidInput(format!(
            "a {width}x{height} image would need {:.1} GiB of memory to render ({:.1} GiB available)",
            gib(need),
            gib(available)
        )));
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    #[test]
    fn byte_sizes_parse() {
        assert_eq!(super::parse_bytes("123"), Some(123));
        assert_eq!(super::parse_bytes("64k"), Some(64 << 10));
        assert_eq!(super::parse_bytes(" 2G "), Some(2 << 30));
        assert_eq!(super::parse_bytes("2X"), None);
        assert_eq!(super::parse_bytes(""), None);
    }
}
