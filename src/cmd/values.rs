//! The command line's value parsers: each turns a flag's text into its value or a sentence
//! saying why not. Settings flags go through the settings' own checks (`whitted::settings`).

use whitted::accel::BuildConfig;
use whitted::settings::{check, Rgb};

pub(super) fn parse_frames(s: &str) -> Result<(u32, u32), String> {
    let (a, b) = s.split_once('-').unwrap_or((s, s));
    let a: u32 = a
        .trim()
        .parse()
        .map_err(|_| format!("'{s}' is not a frame range A-B"))?;
    let b: u32 = b
        .trim()
        .parse()
        .map_err(|_| format!("'{s}' is not a frame range A-B"))?;
    if a > b {
        return Err(format!("frame range '{s}' runs backwards"));
    }
    if b - a >= 100_000 {
        return Err(format!("frame range '{s}' has more than 100000 frames"));
    }
    Ok((a, b))
}

pub(super) fn parse_grid(s: &str) -> Result<(u32, u32), String> {
    parse_pair(s, ["CxR", "column count", "row count", "tiles"], 4096)
}

/// `AxB` with both between 1 and `max`; `names` are the form, the two values' names and what
/// the pair is, for messages.
pub(super) fn parse_pair(s: &str, names: [&str; 4], max: u32) -> Result<(u32, u32), String> {
    let [form, first, second, what] = names;
    let (a, b) = s.split_once(['x', 'X']).ok_or_else(|| format!("'{s}' is not {form}"))?;
    let a: u32 = a.trim().parse().map_err(|_| format!("bad {first} in '{s}'"))?;
    let b: u32 = b.trim().parse().map_err(|_| format!("bad {second} in '{s}'"))?;
    if a == 0 || b == 0 || a > max || b > max {
        return Err(format!("{what} '{s}' must be between 1x1 and {max}x{max}"));
    }
    Ok((a, b))
}

pub(super) fn parse_resolution(s: &str) -> Result<(u32, u32), String> {
    parse_pair(s, ["WxH", "width", "height", "resolution"], 16384)
}

/// Four comma-separated values.
pub(super) fn four<T: std::str::FromStr>(s: &str, what: &str) -> Result<[T; 4], String> {
    let parts: Vec<&str> = s.split(',').map(str::trim).collect();
    if parts.len() != 4 {
        return Err(format!("'{s}' is not four comma-separated {what}"));
    }
    let mut out = Vec::with_capacity(4);
    for p in parts {
        out.push(
            p.parse::<T>()
                .map_err(|_| format!("'{p}' in '{s}' is not one of the {what}"))?,
        );
    }
    out.try_into().map_err(|_| format!("'{s}' is not four {what}"))
}

pub(super) fn parse_bounds(s: &str) -> Result<[u32; 4], String> {
    let b: [u32; 4] = four(s, "whole numbers of pixels (0 or more)")?;
    if b[0] >= b[1] || b[2] >= b[3] {
        return Err(format!("'{s}' is empty: it needs x0 < x1 and y0 < y1"));
    }
    Ok(b)
}

pub(super) fn parse_window(s: &str) -> Result<[f32; 4], String> {
    let w: [f32; 4] = four(s, "numbers")?;
    if w.iter().any(|f| !f.is_finite() || !(0.0..=1.0).contains(f)) {
        return Err(format!("'{s}': every fraction must be between 0 and 1"));
    }
    if w[0] >= w[1] || w[2] >= w[3] {
        return Err(format!("'{s}' is empty: it needs fx0 < fx1 and fy0 < fy1"));
    }
    Ok(w)
}

/// Three finite numbers, x,y,z.
pub(super) fn point3(s: &str) -> Result<[f32; 3], String> {
    let parts: Vec<&str> = s.split(',').map(str::trim).collect();
    let [x, y, z] = parts.as_slice() else {
        return Err(format!("'{s}' is not x,y,z"));
    };
    Ok([finite(x)?, finite(y)?, finite(z)?])
}

/// A field of view in degrees, strictly between 0 and 180.
pub(super) fn fov(s: &str) -> Result<f32, String> {
    let v = finite(s)?;
    if !(v > 0.0 && v < 180.0) {
        return Err(format!("{s} degrees is not between 0 and 180"));
    }
    Ok(v)
}

/// A finite number (NaN and infinities are refused by name).
pub(super) fn finite(s: &str) -> Result<f32, String> {
    let v: f32 = s.trim().parse().map_err(|_| format!("'{s}' is not a number"))?;
    if !v.is_finite() {
        return Err(format!("'{s}' is not a finite number"));
    }
    Ok(v)
}

/// A value parsed as `T` and put to the settings' own check for `key`.
pub(super) fn setting<T: std::str::FromStr + 'static>(
    key: &'static str,
    check: fn(&str, &T) -> Result<(), String>,
) -> impl Fn(&str) -> Result<T, String> + Clone + Send + Sync + 'static {
    move |s: &str| {
        let what = match std::any::type_name::<T>() {
            "u32" | "u64" | "usize" => "a whole number of at least 0",
            _ => "a number",
        };
        let v: T = s.trim().parse().map_err(|_| format!("'{s}' is not {what}"))?;
        check(key, &v)?;
        Ok(v)
    }
}

/// A colour, grey or R,G,B, put to the settings' check for `key`.
pub(super) fn colour(key: &'static str) -> impl Fn(&str) -> Result<Rgb, String> + Clone + Send + Sync + 'static {
    move |s: &str| {
        let c = Rgb::parse(s)?;
        check::colour(key, &c)?;
        Ok(c)
    }
}

/// An adaptive threshold, put to the settings' check.
pub(super) fn threshold(s: &str) -> Result<f32, String> {
    let v = finite(s)?;
    check::threshold("adaptive", &Some(v))?;
    Ok(v)
}

/// A `--light` value, checked (kept as written: a plan records it).
pub(super) fn light_spec(s: &str) -> Result<String, String> {
    whitted::load::light_spec::parse_light(s)?;
    Ok(s.to_string())
}

/// An `--up` axis, checked.
pub(super) fn up_axis(s: &str) -> Result<String, String> {
    Ok(whitted::scene::UpAxis::parse(s)?.name().to_string())
}

/// A native leaf size the layout has.
pub(super) fn native_leaf(s: &str) -> Result<usize, String> {
    let n: usize = s.trim().parse().map_err(|_| format!("'{s}' is not a number"))?;
    let config = BuildConfig {
        leaf_primitives: n,
        ..Default::default()
    };
    config.check().map_err(|e| e.to_string())?;
    Ok(n)
}

pub(super) fn parse_non_negative(s: &str) -> Result<f32, String> {
    match s.trim().parse::<f32>() {
        Ok(x) if x >= 0.0 && x.is_finite() => Ok(x),
        _ => Err(format!("'{s}' is not a non-negative finite number")),
    }
}

pub(super) fn parse_positive(s: &str) -> Result<f32, String> {
    match s.trim().parse::<f32>() {
        Ok(x) if x > 0.0 && x.is_finite() => Ok(x),
        _ => Err(format!("'{s}' is not a positive finite number")),
    }
}

pub(super) fn parse_scale_range(s: &str) -> Result<(f32, f32), String> {
    let (a, b) = s.split_once('-').unwrap_or((s, s));
    let (a, b) = (parse_positive(a)?, parse_positive(b)?);
    if a > b {
        return Err(format!("the range {s} runs backwards (MIN-MAX, MIN at most MAX)"));
    }
    Ok((a, b))
}
