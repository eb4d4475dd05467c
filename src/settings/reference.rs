//! The settings' reference table, made from [`KEYS`] and the defaults: `docs/scene.md` carries
//! it, and a test keeps the two the same.

use super::{RenderSettings, KEYS};

/// A default as the scene file would write it.
fn written(key: &str, v: &serde_json::Value) -> String {
    use serde_json::Value;
    match v {
        _ if key == "backend" => "embree (native in a build without it)".into(),
        Value::Null => "none".into(),
        Value::Array(a) if a.is_empty() => "none".into(),
        // A colour of one grey is written as the number.
        Value::Array(a) if a.len() == 3 && a.iter().all(|x| *x == a[0]) => written("", &a[0]),
        Value::Array(a) => format!("[{}]", a.iter().map(|x| written("", x)).collect::<Vec<_>>().join(", ")),
        // Settings hold f32s: their shortest decimal.
        Value::Number(n) => match n.as_f64() {
            Some(f) if n.is_f64() => format!("{}", f as f32),
            _ => n.to_string(),
        },
        Value::String(s) => format!("\"{s}\""),
        other => other.to_string(),
    }
}

/// The Markdown table of every key: its name in `[render]` and manifests, its flag, its
/// default and what it does.
pub fn reference_table() -> String {
    let defaults = serde_json::to_value(RenderSettings::default()).unwrap_or_default();
    let mut out = String::from("| `[render]` key | flag | default | what it does |\n|---|---|---|---|\n");
    for k in KEYS {
        let default = written(k.name, &defaults[k.name]);
        out += &format!("| `{}` | `{}` | {default} | {} |\n", k.name, k.flag(), k.doc.trim());
    }
    out
}
