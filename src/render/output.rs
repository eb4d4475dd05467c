//! Writing images. Files are written beside their destination under a temporary name and
//! renamed into place, so a failed render never leaves a truncated image or destroys one.

use super::film::{Aov, AovSample, Film};
use crate::error::{Error, Result};
use std::path::Path;

/// Linear → sRGB-encoded 8-bit, after exposure (in stops) and clamping.
pub fn to_srgb8(c: f32) -> u8 {
    let c = if c.is_finite() { c.clamp(0.0, 1.0) } else { 0.0 };
    let s = if c <= 0.003_130_8 {
        12.92 * c
    } else {
        1.055 * c.powf(1.0 / 2.4) - 0.055
    };
    (s * 255.0 + 0.5) as u8
}

/// [`to_srgb8`] by table: the smallest linear value that encodes to each byte, found from
/// `to_srgb8` itself by bisection over the floats' bit patterns (which order non-negative
/// floats as their values), so a lookup gives the very byte `to_srgb8` does, without its
/// `powf` (a third of a PNG's write).
pub fn to_srgb8_table(c: f32) -> u8 {
    static THRESHOLDS: std::sync::OnceLock<[f32; 256]> = std::sync::OnceLock::new();
    let t = THRESHOLDS.get_or_init(|| {
        std::array::from_fn(|k| {
            // The first float of [0, 1] encoding to at least `k` (0 for k = 0).
            let (mut lo, mut hi) = (0u32, 1.0f32.to_bits());
            while lo < hi {
                let mid = lo + (hi - lo) / 2;
                if to_srgb8(f32::from_bits(mid)) as usize >= k {
                    hi = mid;
                } else {
                    lo = mid + 1;
                }
            }
            f32::from_bits(lo)
        })
    });
    let c = if c.is_finite() { c.clamp(0.0, 1.0) } else { 0.0 };
    (t.partition_point(|&x| x <= c) - 1) as u8
}

/// The image formats we write, chosen by file extension.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Format {
    /// 8-bit sRGB PNG.
    Png,
    /// Linear OpenEXR (float or half).
    Exr,
}

/// The format a file name asks for (by its extension, in any case).
pub fn format_of(path: &Path) -> Result<Format> {
    match crate::scene::lowercase_extension(path).as_deref() {
        Some("png") => Ok(Format::Png),
        Some("exr") => Ok(Format::Exr),
        _ => Err(Error::InvalidInput(format!(
            "{}: output must be a .png or .exr file",
            path.display()
        ))),
    }
}

/// Writes the film in the format its extension names.
pub fn write(path: &Path, film: &Film, settings: &crate::settings::RenderSettings) -> Result<()> {
    match format_of(path)? {
        Format::Png => write_png(path, film, settings.exposure, settings.png_compression),
        Format::Exr => {
            let how = ExrEncoding {
                exposure: settings.exposure,
                half: settings.half,
                compression: settings.exr_compression,
            };
            write_exr_tagged(path, film, &how, &[])
        }
    }
}

/// OpenEXR, linear RGB (half or float) scaled by `2^exposure`, `A` (coverage, the colour
/// premultiplied by it) when the film records it, plus the film's AOVs as float channels, each only when recorded: `Z` (depth; +inf on a miss), `N.X N.Y N.Z` (shading
/// normal) and `albedo.R albedo.G albedo.B`.
pub fn write_exr(path: &Path, film: &Film, exposure: f32, half: bool) -> Result<()> {
    let how = ExrEncoding {
        exposure,
        half,
        ..ExrEncoding::default()
    };
    write_exr_tagged(path, film, &how, &[])
}

/// How an EXR's samples are written.
#[derive(Clone, Copy, Debug, Default)]
pub struct ExrEncoding {
    /// Stops the linear values are scaled by (`2^exposure`).
    pub exposure: f32,
    /// Colour (and alpha) as half floats rather than 32-bit ones.
    pub half: bool,
    /// The lossless compression.
    pub compression: crate::settings::ExrCompression,
}

/// [`write_exr`] as `how` says, with text attributes `(name, value)` in the header (a job's
/// tiles carry their job's hash and task there).
pub fn write_exr_tagged(path: &Path, film: &Film, how: &ExrEncoding, tags: &[(&str, &str)]) -> Result<()> {
    use crate::settings::ExrCompression as Method;
    use exr::prelude::*;
    let (scale, half) = (how.exposure.exp2(), how.half);
    // The three planes in one pass over the film (no image of resolved colours in between).
    let n = film.bounds.pixel_count();
    let [r, g, b] = if half {
        let mut planes: [Vec<f16>; 3] = std::array::from_fn(|_| Vec::with_capacity(n));
        for c in film.resolved_colors() {
            let c = c * scale;
            (0..3).for_each(|k| planes[k].push(f16::from_f32(c[k])));
        }
        planes.map(FlatSamples::F16)
    } else {
        let mut planes: [Vec<f32>; 3] = std::array::from_fn(|_| Vec::with_capacity(n));
        for c in film.resolved_colors() {
            let c = c * scale;
            (0..3).for_each(|k| planes[k].push(c[k]));
        }
        planes.map(FlatSamples::F32)
    };
    let mut channels = vec![
        AnyChannel::new("R", r),
        AnyChannel::new("G", g),
        AnyChannel::new("B", b),
    ];
    // Coverage; the colour is premultiplied by it already (samples that left the scene added
    // nothing), as compositors expect of an EXR.
    if film.has_alpha() {
        let a = film.alphas().into_iter();
        let a = if half {
            FlatSamples::F16(a.map(f16::from_f32).collect())
        } else {
            FlatSamples::F32(a.collect())
        };
        channels.push(AnyChannel::new("A", a));
    }
    let set = film.aov_set();
    if set.any() {
        let aovs: Vec<AovSample> = film.bounds.pixels().map(|(x, y)| film.aov(x, y)).collect();
        let v3 = |f: fn(&AovSample) -> glam::Vec3, k: usize| FlatSamples::F32(aovs.iter().map(|a| f(a)[k]).collect());
        if set.contains(Aov::Depth) {
            channels.push(AnyChannel::new(
                "Z",
                FlatSamples::F32(aovs.iter().map(|a| a.depth).collect()),
            ));
        }
        if set.contains(Aov::Normal) {
            for (k, axis) in ["N.X", "N.Y", "N.Z"].iter().enumerate() {
                channels.push(AnyChannel::new(*axis, v3(|a| a.normal, k)));
            }
        }
        if set.contains(Aov::Albedo) {
            for (k, c) in ["albedo.R", "albedo.G", "albedo.B"].iter().enumerate() {
                channels.push(AnyChannel::new(*c, v3(|a| a.albedo, k)));
            }
        }
    }
    // The data window is the film's region; the display window is always the full image, so
    // any EXR tool can place (and assemble) regions.
    let b = film.bounds;
    let mut attributes = LayerAttributes::named("whitted").with_position(Vec2(b.x0 as i32, b.y0 as i32));
    for (name, value) in tags {
        let text = |s: &str| {
            Text::new_or_none(s).ok_or_else(|| crate::error::Error::Output {
                path: path.into(),
                message: format!("header attribute '{s}' is not plain text"),
            })
        };
        attributes.other.insert(text(name)?, AttributeValue::Text(text(value)?));
    }
    let layer = Layer::new(
        (b.width() as usize, b.height() as usize),
        attributes,
        // Blocks in increasing order: the same image is the same file, byte for byte (the
        // default lets parallel compression write blocks in whatever order they finish).
        Encoding {
            line_order: LineOrder::Increasing,
            compression: match how.compression {
                Method::None => Compression::Uncompressed,
                Method::Rle => Compression::RLE,
                Method::Zips => Compression::ZIP1,
                Method::Zip => Compression::ZIP16,
                Method::Piz => Compression::PIZ,
            },
            ..Encoding::FAST_LOSSLESS
        },
        AnyChannels::sort(SmallVec::from_vec(channels)),
    );
    let mut image = Image::from_layer(layer);
    image.attributes = ImageAttributes::new(IntegerBounds::new(
        Vec2(0, 0),
        Vec2(film.width as usize, film.height as usize),
    ));
    atomic_write(path, |tmp| image.write().to_file(tmp).map_err(|e| e.to_string()))
}

/// PNG, 8-bit sRGB, marked as such (an `sRGB` chunk, with the `gAMA` and `cHRM` fallbacks), so
/// viewers need not guess; `exposure` in stops scales the linear values by `2^exposure`;
/// `compression` trades the file's size against the time to write it.
pub fn write_png(path: &Path, film: &Film, exposure: f32, compression: crate::settings::PngCompression) -> Result<()> {
    use crate::settings::PngCompression as Level;
    use rayon::prelude::*;
    let scale = exposure.exp2();
    // With alpha, RGBA with straight (not premultiplied) colour, as PNG defines it.
    let (channels, alphas) = if film.has_alpha() {
        (4, film.alphas())
    } else {
        (3, Vec::new())
    };
    // Straight from the film's sums to bytes: no array of resolved colours in between
    // (12 bytes a pixel more to fault in and go through).
    let mut bytes = vec![0u8; film.pixel_count() * channels];
    bytes
        .par_chunks_mut(channels * 4096)
        .enumerate()
        .for_each(|(chunk, out)| {
            for (k, o) in out.chunks_exact_mut(channels).enumerate() {
                let i = chunk * 4096 + k;
                let mut c = film.resolved_color(i) * scale;
                if channels == 4 {
                    let a = alphas[i];
                    c = if a > 0.0 { c / a } else { glam::Vec3::ZERO };
                    o[3] = (a.clamp(0.0, 1.0) * 255.0).round() as u8;
                }
                o[..3].copy_from_slice(&[to_srgb8_table(c.x), to_srgb8_table(c.y), to_srgb8_table(c.z)]);
            }
        });
    let (w, h) = (film.bounds.width(), film.bounds.height());
    atomic_write(path, |tmp| {
        let file = std::fs::File::create(tmp).map_err(|e| e.to_string())?;
        let mut encoder = png::Encoder::new(std::io::BufWriter::new(file), w, h);
        encoder.set_color(if channels == 4 {
            png::ColorType::Rgba
        } else {
            png::ColorType::Rgb
        });
        encoder.set_depth(png::BitDepth::Eight);
        encoder.set_source_srgb(png::SrgbRenderingIntent::Perceptual);
        encoder.set_compression(match compression {
            Level::Fast => png::Compression::Fast,
            Level::Default => png::Compression::Balanced,
            Level::Best => png::Compression::High,
        });
        let mut writer = encoder.write_header().map_err(|e| e.to_string())?;
        writer.write_image_data(&bytes).map_err(|e| e.to_string())?;
        writer.finish().map_err(|e| e.to_string())
    })
}

pub use crate::util::atomic_file::atomic_write;

/// An EXR as whitted writes it: the film of its data window (each pixel one sample of its
/// stored value, so the film resolves to the same bits) and its text attributes.
pub fn read_exr(path: &Path) -> Result<(Film, std::collections::BTreeMap<String, String>)> {
    use exr::prelude::*;
    let bad = |message: String| crate::error::Error::Obj {
        path: path.into(),
        message,
    };
    let image = read_all_flat_layers_from_file(path).map_err(|e| bad(format!("not a readable EXR: {e}")))?;
    let layer = image.layer_data.first().ok_or_else(|| bad("has no layers".into()))?;
    let d = image.attributes.display_window;
    let (pos, size) = (layer.attributes.layer_position, layer.size);
    if d.position != Vec2(0, 0) || pos.0 < 0 || pos.1 < 0 {
        return Err(bad("its windows do not start inside the image".into()));
    }
    let (w, h) = (d.size.0 as u32, d.size.1 as u32);
    let bounds = crate::render::PixelBounds {
        x0: pos.0 as u32,
        x1: pos.0 as u32 + size.0 as u32,
        y0: pos.1 as u32,
        y1: pos.1 as u32 + size.1 as u32,
    };
    if !crate::render::PixelBounds::full(w, h).contains_bounds(&bounds) {
        return Err(bad(format!("data window {bounds} outside its {w}x{h} display window")));
    }
    let channel = |name: &str| -> Option<Vec<f32>> {
        layer
            .channel_data
            .list
            .iter()
            .find(|c| c.name.to_string() == name)
            .map(|c| c.sample_data.values_as_f32().collect())
    };
    let rgb = ["R", "G", "B"].map(channel);
    let [Some(r), Some(g), Some(b)] = rgb else {
        return Err(bad("has no R, G and B channels".into()));
    };
    let z = channel("Z");
    let n = ["N.X", "N.Y", "N.Z"].map(channel);
    let a = ["albedo.R", "albedo.G", "albedo.B"].map(channel);
    let mut aovs = Vec::new();
    if z.is_some() {
        aovs.push(Aov::Depth);
    }
    if n.iter().all(Option::is_some) {
        aovs.push(Aov::Normal);
    }
    if a.iter().all(Option::is_some) {
        aovs.push(Aov::Albedo);
    }
    let set = crate::render::AovSet::of(&aovs);
    let alpha = channel("A");
    let mut film = Film::new(w, h, bounds, set).with_alpha(alpha.is_some());
    let v3 = |c: &[Option<Vec<f32>>; 3], i: usize| match c {
        [Some(x), Some(y), Some(z)] => glam::Vec3::new(x[i], y[i], z[i]),
        _ => glam::Vec3::ZERO,
    };
    for (i, (x, y)) in bounds.pixels().enumerate() {
        film.add(x, y, glam::Vec3::new(r[i], g[i], b[i]), 1.0);
        if let Some(a) = &alpha {
            film.add_coverage(x, y, a[i]);
        }
        if set.any() {
            let sample = AovSample {
                depth: z.as_ref().map_or(f32::INFINITY, |z| z[i]),
                normal: v3(&n, i),
                albedo: v3(&a, i),
            };
            film.add_aov(x, y, sample, 1.0);
        }
    }
    let tags = layer
        .attributes
        .other
        .iter()
        .filter_map(|(k, v)| match v {
            AttributeValue::Text(t) => Some((k.to_string(), t.to_string())),
            _ => None,
        })
        .collect();
    Ok((film, tags))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn srgb_encoding_endpoints() {
        assert_eq!(to_srgb8(0.0), 0);
        assert_eq!(to_srgb8(1.0), 255);
        assert_eq!(to_srgb8(2.0), 255);
        assert_eq!(to_srgb8(f32::NAN), 0);
        assert_eq!(to_srgb8(0.5), 188);
    }

    #[test]
    fn the_srgb_table_gives_the_bytes_the_function_does() {
        use rayon::prelude::*;
        for v in [
            0.0,
            1.0,
            -0.0,
            -1.0,
            2.0,
            f32::NAN,
            f32::INFINITY,
            f32::NEG_INFINITY,
            1e-30,
            0.003_130_8,
        ] {
            assert_eq!(to_srgb8_table(v), to_srgb8(v), "{v:e}");
        }
        // Every 13th float of [0, 1], and every float within 64 of each step.
        let one = 1.0f32.to_bits();
        let sweep = (0..=one / 13).into_par_iter().map(|k| 13 * k).find_any(|&b| {
            let v = f32::from_bits(b);
            to_srgb8_table(v) != to_srgb8(v)
        });
        assert_eq!(sweep.map(f32::from_bits), None);
        let mut steps = vec![0u32];
        for b in (0..=one).step_by(1 << 12) {
            if to_srgb8(f32::from_bits(b)) != to_srgb8(f32::from_bits(*steps.last().unwrap())) {
                steps.push(b);
            }
        }
        for s in steps {
            for b in s.saturating_sub(1 << 12)..(s + 64).min(one) {
                let v = f32::from_bits(b);
                assert_eq!(to_srgb8_table(v), to_srgb8(v), "{v:e}");
            }
        }
    }

    #[test]
    fn every_exr_compression_writes_the_same_samples() {
        use crate::settings::ExrCompression;
        use glam::Vec3;
        let (w, h) = (67, 41);
        let mut film = Film::full(w, h, crate::render::AovSet::NONE).with_alpha(true);
        let bounds = film.bounds;
        for (x, y) in bounds.pixels() {
            // A flat half (what run lengths shorten) and a varied one.
            let c = if x < w / 2 {
                Vec3::splat(0.25)
            } else {
                Vec3::new(x as f32 / w as f32, y as f32 / h as f32, ((x * y) % 7) as f32 / 7.0)
            };
            film.add(x, y, c, 1.0);
            film.add_coverage(x, y, 1.0);
        }
        let bits = |f: &Film| {
            f.colors()
                .iter()
                .flat_map(|c| c.to_array().map(f32::to_bits))
                .collect::<Vec<_>>()
        };
        let mut sizes = Vec::new();
        for compression in ExrCompression::ALL {
            for half in [false, true] {
                let file = crate::load::temp_file::TempFile::new("exr-method", "exr", b"");
                let how = ExrEncoding {
                    exposure: 0.0,
                    half,
                    compression,
                };
                write_exr_tagged(file.path(), &film, &how, &[]).unwrap();
                let (back, _) = read_exr(file.path()).unwrap();
                if half {
                    let halved = |v: f32| exr::prelude::f16::from_f32(v).to_f32();
                    let want: Vec<_> = film.colors().iter().map(|c| c.to_array().map(halved)).collect();
                    let got: Vec<_> = back.colors().iter().map(|c| c.to_array()).collect();
                    assert!(want == got, "{} half", compression.name());
                } else {
                    assert!(bits(&back) == bits(&film), "{}", compression.name());
                    sizes.push(std::fs::metadata(file.path()).unwrap().len());
                }
                let alpha = |a: f32| {
                    if half {
                        exr::prelude::f16::from_f32(a).to_f32()
                    } else {
                        a
                    }
                };
                let want: Vec<_> = film.alphas().into_iter().map(alpha).collect();
                assert_eq!(back.alphas(), want, "{}", compression.name());
            }
        }
        // Uncompressed is the largest; run lengths shorten the flat half.
        assert!(sizes.iter().all(|&s| s <= sizes[0]) && sizes[1] < sizes[0], "{sizes:?}");
    }

    #[test]
    fn every_png_compression_level_writes_the_same_picture() {
        use crate::settings::PngCompression;
        use glam::Vec3;
        let (w, h) = (67, 41);
        let mut film = Film::full(w, h, crate::render::AovSet::NONE);
        let bounds = film.bounds;
        for (x, y) in bounds.pixels() {
            let c = Vec3::new(x as f32 / w as f32, y as f32 / h as f32, ((x * y) % 7) as f32 / 7.0);
            film.add(x, y, c, 1.0);
        }
        let mut decoded = Vec::new();
        for level in PngCompression::ALL {
            let file = crate::load::temp_file::TempFile::new("png-level", "png", b"");
            write_png(file.path(), &film, 0.0, level).unwrap();
            let size = std::fs::metadata(file.path()).unwrap().len();
            decoded.push((image::open(file.path()).unwrap().to_rgb8().into_raw(), size));
        }
        assert!(decoded.iter().all(|(d, _)| *d == decoded[0].0));
        assert!(decoded[0].0.iter().any(|&b| b != 0));
        // best is no larger than fast.
        assert!(
            decoded[2].1 <= decoded[0].1,
            "{:?}",
            decoded.iter().map(|d| d.1).collect::<Vec<_>>()
        );
    }
}
