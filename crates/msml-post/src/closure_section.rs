//! The closure run in the report: `MitralClosure`'s metrics file merged into summary.json (`closure`, `stress`,
//! `chordae`, `closure_steps`, `closure_solver`) and a first report section answering "does the valve close?".

use std::fmt::Write;

use serde_json::Value as Json;

use crate::report::{escape, Figure};

/// MvrReport's picture ports shown in the closure section (in this order), when the run is a closure run.
pub const FIGURE_PORTS: [&str; 7] =
    ["closureAtrialView", "coaptationMap", "closureCuts", "chordaeChart", "atrialView", "sideView", "closureCurves"];

fn figure(h: &mut String, figures: &[(&str, Figure)], port: &str) {
    for (_, f) in figures.iter().filter(|(p, _)| *p == port) {
        let _ = writeln!(
            h,
            "<figure><img src=\"{}\" alt=\"{}\"><figcaption>{}</figcaption></figure>",
            escape(&f.href),
            escape(&f.caption),
            escape(&f.caption)
        );
    }
}

/// A force in N as the report prints it (3 decimals: the chordae carry 0.02–1 N).
pub fn newtons(v: Option<&Json>) -> String {
    match v.and_then(|x| x.as_f64()) {
        Some(x) => format!("{x:.3}"),
        None => "–".into(),
    }
}

/// Keys copied from the metrics file into summary.json.
pub const MERGED_KEYS: [&str; 5] = ["closure", "stress", "chordae", "closure_steps", "closure_solver"];

/// Copy the closure objects of `metrics` into the summary object.
pub fn merge(summary: &mut Json, metrics: &Json) {
    if let (Some(s), Some(m)) = (summary.as_object_mut(), metrics.as_object()) {
        for k in MERGED_KEYS {
            if let Some(v) = m.get(k) {
                s.insert(k.to_string(), v.clone());
            }
        }
    }
}

fn num(v: Option<&Json>) -> String {
    match v.and_then(|x| x.as_f64()) {
        Some(x) => format!("{x:.2}"),
        None => "–".into(),
    }
}

/// The HTML section (empty when the summary has no `closure` object): the verdict, the atrial view, the figures,
/// the coaptation map and the cuts, chordae forces per chorda, leaflet stress with the stress maps, and the curves
/// over the load steps. `figures`: (MvrReport port, picture) of [`FIGURE_PORTS`].
pub fn section(summary: &Json, figures: &[(&str, Figure)]) -> String {
    let Some(c) = summary.get("closure") else { return String::new() };
    let mut h = String::new();
    let closed = c.get("closed").and_then(|v| v.as_bool()).unwrap_or(false);
    let pen = c.get("max_penetration_mm").and_then(|v| v.as_f64()).unwrap_or(0.0);
    let converged = c.get("converged").and_then(|v| v.as_bool()).unwrap_or(false);
    let verdict = if !converged {
        "NOT ANSWERED: the solve did not reach the peak pressure".to_string()
    } else if pen > 0.01 {
        format!("NOT ANSWERED: the leaflets interpenetrate by {pen:.2} mm (contact ≤ 0.01 mm required); the projected orifice is not physical")
    } else if closed {
        "YES: the valve closes".to_string()
    } else {
        format!("NO: the valve leaks, regurgitant orifice {} mm²", num(c.get("regurgitant_orifice_area_mm2")))
    };
    let _ = writeln!(
        h,
        "<h2>Does the valve close?</h2>\n<p><b>{}</b> (at {} kPa).</p>",
        escape(&verdict),
        num(c.get("peak_pressure_kpa"))
    );
    figure(&mut h, figures, "closureAtrialView");
    let l = c.get("coaptation_length_mm");
    let rows = [
        ("regurgitant orifice area [mm²]", num(c.get("regurgitant_orifice_area_mm2"))),
        ("largest free-edge gap [mm]", num(c.get("max_free_edge_gap_mm"))),
        (
            "coaptation length A1P1 / A2P2 / A3P3 / min [mm]",
            format!(
                "{} / {} / {} / {}",
                num(l.and_then(|l| l.get("A1P1"))),
                num(l.and_then(|l| l.get("A2P2"))),
                num(l.and_then(|l| l.get("A3P3"))),
                num(l.and_then(|l| l.get("min")))
            ),
        ),
        ("coaptation area [mm²]", num(c.get("coaptation_area_mm2"))),
        ("coaptation depth [mm]", num(c.get("coaptation_depth_mm"))),
        (
            "tenting height [mm] / area [mm²] / volume [mm³]",
            format!(
                "{} / {} / {}",
                num(c.get("tenting_height_mm")),
                num(c.get("tenting_area_mm2")),
                num(c.get("tenting_volume_mm3"))
            ),
        ),
        ("prolapse area (> 2 mm atrial) [mm²]", num(c.get("prolapse_area_mm2"))),
        ("max penetration [mm]", format!("{pen:.3}")),
        (
            "force balance residual (N8)",
            c.get("balance_residual").and_then(|v| v.as_f64()).map(|x| format!("{x:.2e}")).unwrap_or("–".into()),
        ),
    ];
    h.push_str("<table>\n");
    for (k, v) in rows {
        let _ = writeln!(h, "<tr><td>{}</td><td>{}</td></tr>", escape(k), escape(&v));
    }
    h.push_str("</table>\n");
    figure(&mut h, figures, "coaptationMap");
    figure(&mut h, figures, "closureCuts");
    if let Some(f) = summary.get("chordae").and_then(|c| c.get("forces_n")).and_then(|v| v.as_array()) {
        let tips = summary.get("chordae").and_then(|g| g.get("tip_index")).and_then(|v| v.as_array());
        let _ = writeln!(
            h,
            "<h3>Chordae</h3>\n<p>{} chordae, total {} N.</p>\n<table>\n<tr><th>chorda</th><th>papillary muscle</th><th>force [N]</th></tr>",
            f.len(),
            newtons(summary.get("chordae").and_then(|c| c.get("total_n")))
        );
        for (k, x) in f.iter().enumerate() {
            let pm = match tips.and_then(|t| t.get(k)).and_then(|v| v.as_u64()) {
                Some(0) => "anterolateral",
                Some(1) => "posteromedial",
                _ => "–",
            };
            let _ = writeln!(h, "<tr><td>{}</td><td>{pm}</td><td>{}</td></tr>", k + 1, newtons(Some(x)));
        }
        h.push_str("</table>\n");
        figure(&mut h, figures, "chordaeChart");
    }
    if let Some(s) = summary.get("stress") {
        h.push_str("<table>\n<tr><th>leaflet stress [kPa]</th><th>p50</th><th>p95</th><th>p99</th><th>max</th></tr>\n");
        for leaflet in ["anterior", "posterior"] {
            for (q, label) in [("von_mises_kpa", "von Mises"), ("max_principal_kpa", "max in-plane principal")] {
                let p = s.get(leaflet).and_then(|x| x.get(q));
                let _ = writeln!(
                    h,
                    "<tr><td>{leaflet} {label}</td><td>{}</td><td>{}</td><td>{}</td><td>{}</td></tr>",
                    num(p.and_then(|p| p.get("p50"))),
                    num(p.and_then(|p| p.get("p95"))),
                    num(p.and_then(|p| p.get("p99"))),
                    num(p.and_then(|p| p.get("max")))
                );
            }
        }
        h.push_str("</table>\n<p class=\"note\">Area-weighted over the leaflet surfaces, 2 mm around sutures and chordal insertions excluded.</p>\n");
    }
    figure(&mut h, figures, "atrialView");
    figure(&mut h, figures, "sideView");
    if let Some(steps) = summary.get("closure_steps").and_then(|v| v.as_array()) {
        h.push_str("<h3>Over the load steps</h3>\n");
        figure(&mut h, figures, "closureCurves");
        h.push_str("<table>\n<tr><th>load step</th><th>time</th><th>pressure [kPa]</th><th>Newton iterations</th><th>orifice area [mm²]</th><th>coaptation length A2P2 / min [mm]</th><th>coaptation area [mm²]</th><th>chordae total [N]</th></tr>\n");
        for (k, s) in steps.iter().enumerate() {
            let cl = s.get("coaptation_length_mm");
            let _ = writeln!(
                h,
                "<tr><td>{}</td><td>{}</td><td>{}</td><td>{}</td><td>{}</td><td>{} / {}</td><td>{}</td><td>{}</td></tr>",
                k + 1,
                num(s.get("time")),
                num(s.get("pressure_kpa")),
                s.get("newton_iterations").and_then(|v| v.as_u64()).unwrap_or(0),
                num(s.get("regurgitant_orifice_area_mm2")),
                num(cl.and_then(|l| l.get("A2P2"))),
                num(cl.and_then(|l| l.get("min"))),
                num(s.get("coaptation_area_mm2")),
                newtons(s.get("chordae_total_n"))
            );
        }
        h.push_str("</table>\n");
    }
    h
}

/// Insert the section right after the page title.
pub fn insert(html: &str, summary: &Json, figures: &[(&str, Figure)]) -> String {
    let s = section(summary, figures);
    match html.find("</h1>\n") {
        Some(i) if !s.is_empty() => format!("{}{}{}", &html[..i + 6], s, &html[i + 6..]),
        _ => html.to_string(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn merged_summary_and_verdicts() {
        let mut summary = serde_json::json!({"stress_last_step": {}});
        let metrics = serde_json::json!({"closure": {"closed": true, "converged": true, "max_penetration_mm": 0.004,
            "regurgitant_orifice_area_mm2": 0.2, "peak_pressure_kpa": 16.0}, "chordae": {"forces_n": [0.2], "total_n": 0.2},
            "other": 1});
        merge(&mut summary, &metrics);
        assert!(summary.get("closure").is_some() && summary.get("chordae").is_some() && summary.get("other").is_none());
        let fig = |p: &str| Figure { caption: format!("{p} caption"), href: format!("{p}.png") };
        let figs =
            [("closureAtrialView", fig("atrial")), ("closureCuts", fig("cuts")), ("chordaeChart", fig("chordae"))];
        let html = insert("<h1>T</h1>\n<p>x</p>", &summary, &figs);
        // The verdict first, then the atrial view, the cuts, the chordae table and chart.
        let at = |s: &str| html.find(s).unwrap_or_else(|| panic!("{s} missing in {html}"));
        assert!(at("YES: the valve closes") < at("atrial.png") && at("atrial.png") < at("cuts.png"));
        assert!(at("cuts.png") < at("<td>0.200</td>") && at("<td>0.200</td>") < at("chordae.png"));
        assert!(
            html.contains("YES: the valve closes")
                && html.find("Does the valve close").unwrap() < html.find("<p>x").unwrap()
        );
        summary["closure"]["max_penetration_mm"] = serde_json::json!(0.5);
        assert!(section(&summary, &[]).contains("NOT ANSWERED"));
        summary["closure"]["max_penetration_mm"] = serde_json::json!(0.0);
        summary["closure"]["closed"] = serde_json::json!(false);
        assert!(section(&summary, &[]).contains("NO: the valve leaks"));
        assert_eq!(insert("<h1>T</h1>\n", &serde_json::json!({}), &figs), "<h1>T</h1>\n");
    }
}
