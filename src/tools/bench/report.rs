//! The bench's output: the table printed to stdout, the JSON of `--json` and the SVG chart of
//! `--plot`, all from the same reports.

use super::{BackendFigures, InputReport};
use serde::Serialize;

/// The JSON document of `--json`.
pub fn to_json(reports: &[InputReport]) -> String {
    #[derive(Serialize)]
    struct Doc<'a> {
        inputs: &'a [InputReport],
    }
    serde_json::to_string_pretty(&Doc { inputs: reports }).expect("bench reports serialise")
}

fn ratio(native: f64, embree: f64) -> String {
    if embree > 0.0 && native > 0.0 {
        format!("{:.2}", native / embree)
    } else {
        "-".into()
    }
}

/// The stdout table. For throughput the ratio is Embree/native (how many times slower
/// native is: the median of the repetitions' time ratios, whose range the next line gives);
/// for build time and memory it is native/Embree (how many times more).
pub fn to_table(reports: &[InputReport]) -> String {
    let mut out = String::new();
    out += &format!(
        "{:<14} {:>9} {:>7} | {:>10} {:>10} {:>10} {:>10} {:>10} {:>9} | {:>8}\n",
        "input",
        "triangles",
        "backend",
        "primary",
        "coherent",
        "incoherent",
        "shadow",
        "coh shadow",
        "build ms",
        "B/prim"
    );
    out += &format!(
        "{:<14} {:>9} {:>7} | {:>10} {:>10} {:>10} {:>10} {:>10} {:>9} | {:>8}\n",
        "", "", "", "Mrays/s", "Mrays/s", "Mrays/s", "Mrays/s", "Mrays/s", "", ""
    );
    for r in reports {
        for (name, f) in &r.backends {
            out += &format!(
                "{:<14} {:>9} {:>7} | {:>10.2} {:>10.2} {:>10.2} {:>10.2} {:>10.2} {:>9.1} | {:>8.1}\n",
                r.name,
                r.triangles,
                name,
                f.primary_mrays,
                f.coherent_primary_mrays,
                f.incoherent_mrays,
                f.shadow_mrays,
                f.coherent_shadow_mrays,
                f.build_ms,
                f.bytes_per_prim
            );
        }
        // (The ratios exist exactly when both backends ran.)
        if let (Some(t), Some(e), Some(n)) = (&r.time_ratios, r.backends.get("embree"), r.backends.get("native")) {
            let build = (ratio(n.build_ms, e.build_ms), ratio(n.bytes_per_prim, e.bytes_per_prim));
            let kinds = [t.primary, t.coherent_primary, t.incoherent, t.shadow, t.coherent_shadow];
            let [p, c, i, s, cs] = kinds.map(|k| format!("{:.2}", k.median));
            out += &format!(
                "{:<14} {:>9} {:>7} | {p:>9}x {c:>9}x {i:>9}x {s:>9}x {cs:>9}x {:>8}x | {:>7}x   agreement {:.4}\n",
                "", "", "e/n", build.0, build.1, r.agreement
            );
            let [p, c, i, s, cs] = kinds.map(|k| format!("{:.2}-{:.2}", k.min, k.max));
            out += &format!(
                "{:<14} {:>9} {:>7} | {p:>10} {c:>10} {i:>10} {s:>10} {cs:>10}\n",
                "", "", "range"
            );
        }
        if let Some(e) = r.backends.get("embree") {
            if let (Some(rp), Some(ri), Some(rc)) = (
                e.raw_primary_mrays,
                e.raw_incoherent_mrays,
                e.raw_coherent_primary_mrays,
            ) {
                out += &format!(
                    "{:<14} {:>9} {:>7} | {:>10.2} {:>10.2} {:>10.2} {:>10} (bare rtcIntersect1; wrapper at {:.0}% / {:.0}%; coherent flag {:.2}; rtcIntersect8 {:.2})\n",
                    "", "", "raw",
                    rp,
                    e.packet8_primary_mrays.unwrap_or(0.0),
                    ri,
                    "",
                    100.0 * e.primary_mrays / rp,
                    100.0 * e.incoherent_mrays / ri,
                    rc,
                    e.packet8_primary_mrays.unwrap_or(0.0)
                );
            }
        }
    }
    out
}

/// A grouped bar chart per ray kind (SVG): one group per input, one bar per backend.
pub fn to_svg(reports: &[InputReport]) -> String {
    type Metric = fn(&BackendFigures) -> f64;
    let kinds: [(&str, Metric); 5] = [
        ("primary", |f| f.primary_mrays),
        ("coherent primary", |f| f.coherent_primary_mrays),
        ("incoherent", |f| f.incoherent_mrays),
        ("shadow", |f| f.shadow_mrays),
        ("coherent shadow", |f| f.coherent_shadow_mrays),
    ];
    let colors = [("embree", "#3b6fb6"), ("native", "#e08a2c")];
    let (panel_w, panel_h, margin) = (60.0 + 70.0 * reports.len() as f64, 260.0, 50.0);
    let width = margin + kinds.len() as f64 * (panel_w + margin);
    let height = panel_h + 2.5 * margin;
    let mut s = format!(
        "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"{width:.0}\" height=\"{height:.0}\" font-family=\"sans-serif\" font-size=\"11\">\n<rect width=\"100%\" height=\"100%\" fill=\"white\"/>\n"
    );
    for (k, (kind, get)) in kinds.iter().enumerate() {
        let x0 = margin + k as f64 * (panel_w + margin);
        let y0 = margin;
        let max = reports
            .iter()
            .flat_map(|r| r.backends.values().map(get))
            .fold(0.0f64, f64::max)
            .max(1e-9);
        s += &format!(
            "<text x=\"{:.1}\" y=\"{:.1}\" font-size=\"14\">{kind} (Mrays/s)</text>\n",
            x0,
            y0 - 15.0
        );
        s += &format!(
            "<line x1=\"{x0:.1}\" y1=\"{:.1}\" x2=\"{:.1}\" y2=\"{:.1}\" stroke=\"black\"/>\n",
            y0 + panel_h,
            x0 + panel_w,
            y0 + panel_h
        );
        for (i, r) in reports.iter().enumerate() {
            let gx = x0 + 10.0 + 70.0 * i as f64;
            for (j, (b, col)) in colors.iter().enumerate() {
                let Some(f) = r.backends.get(*b) else { continue };
                let v = get(f);
                let bh = panel_h * v / max;
                let bx = gx + 26.0 * j as f64;
                s += &format!(
                    "<rect x=\"{bx:.1}\" y=\"{:.1}\" width=\"24\" height=\"{bh:.1}\" fill=\"{col}\"><title>{} {b}: {v:.2}</title></rect>\n",
                    y0 + panel_h - bh,
                    r.name
                );
                s += &format!(
                    "<text x=\"{:.1}\" y=\"{:.1}\" font-size=\"9\" text-anchor=\"middle\">{v:.1}</text>\n",
                    bx + 12.0,
                    y0 + panel_h - bh - 3.0
                );
            }
            s +=
                &format!(
                "<text x=\"{:.1}\" y=\"{:.1}\" text-anchor=\"end\" transform=\"rotate(-35 {:.1} {:.1})\">{}</text>\n",
                gx + 40.0, y0 + panel_h + 14.0, gx + 40.0, y0 + panel_h + 14.0, r.name
            );
        }
    }
    for (j, (b, col)) in colors.iter().enumerate() {
        let lx = margin + 90.0 * j as f64;
        s += &format!("<rect x=\"{lx:.1}\" y=\"{:.1}\" width=\"12\" height=\"12\" fill=\"{col}\"/><text x=\"{:.1}\" y=\"{:.1}\">{b}</text>\n", height - 22.0, lx + 16.0, height - 12.0);
    }
    s += "</svg>\n";
    s
}
