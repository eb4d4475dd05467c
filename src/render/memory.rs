//! What a render holds in memory, as the renderer allocates it: the one place both the image
//! size check and `whitted info`'s estimate take their numbers from.

use super::film::AovSet;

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

pub use crate::util::memory::{available_bytes, parse_bytes, MEMORY_LIMIT_VAR};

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
