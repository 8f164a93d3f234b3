//! The end of a run: merge per-task run times into `OUT/summary.json` (written by the `MvrReport` operator) and
//! print the figures a surgeon asks for; and the ring-sweep comparison table.

use std::path::Path;

use msml_core::cache::write_atomic;
use msml_core::exec::RunReport;
use serde_json::Value as Json;

fn num(v: &Json, path: &[&str]) -> Option<f64> {
    let mut cur = v;
    for p in path {
        cur = cur.get(p)?;
    }
    cur.as_f64()
}

/// The `provenance` object of summary.json: msml version, command line, workflow file, the `--set` / swept values
/// of this run, and every input file read from outside the output folder with its BLAKE3 digest (from the
/// manifest, sorted by path).
pub fn provenance(report: &RunReport, sets: &[(String, String)]) -> Json {
    let m = &report.manifest;
    let mut inputs = std::collections::BTreeMap::new();
    for t in &m.tasks {
        for d in t.inputs.values() {
            if let Some(p) = d.path.as_deref().filter(|p| Path::new(p).is_absolute()) {
                inputs.insert(p.to_string(), d.blake3.clone());
            }
        }
    }
    let sets: Vec<Json> = sets.iter().map(|(k, v)| serde_json::json!({"name": k, "value": v})).collect();
    serde_json::json!({
        "msml_version": m.msml_version, "command": m.command, "file": m.file, "sets": sets,
        "inputs": inputs.into_iter().map(|(p, b)| serde_json::json!({"path": p, "blake3": b})).collect::<Vec<_>>(),
    })
}

/// The provenance as an HTML section (`<section id="provenance">`).
fn provenance_html(p: &Json) -> String {
    let esc = |s: &str| s.replace('&', "&amp;").replace('<', "&lt;").replace('>', "&gt;").replace('"', "&quot;");
    let s = |v: &Json| v.as_str().map(String::from).unwrap_or_else(|| v.to_string());
    let command: Vec<String> = p["command"].as_array().map(|a| a.iter().map(s).collect()).unwrap_or_default();
    let mut h = String::from("<section id=\"provenance\">\n<h2>Provenance</h2>\n<table>\n");
    h.push_str(&format!("<tr><td>msml version</td><td>{}</td></tr>\n", esc(&s(&p["msml_version"]))));
    h.push_str(&format!("<tr><td>command</td><td><code>{}</code></td></tr>\n", esc(&command.join(" "))));
    h.push_str(&format!("<tr><td>workflow file</td><td>{}</td></tr>\n", esc(&s(&p["file"]))));
    for v in p["sets"].as_array().into_iter().flatten() {
        h.push_str(&format!("<tr><td>set {}</td><td>{}</td></tr>\n", esc(&s(&v["name"])), esc(&s(&v["value"]))));
    }
    h.push_str("</table>\n<table>\n<tr><th>input file</th><th>BLAKE3</th></tr>\n");
    for v in p["inputs"].as_array().into_iter().flatten() {
        h.push_str(&format!(
            "<tr><td>{}</td><td><code>{}</code></td></tr>\n",
            esc(&s(&v["path"])),
            esc(&s(&v["blake3"]))
        ));
    }
    h.push_str("</table>\n</section>\n");
    h
}

/// `html` with its provenance section replaced or inserted before `</body>` (idempotent: a rerun on a report
/// restored from the cache or already stamped gives the same page).
pub fn stamp_provenance(html: &str, p: &Json) -> String {
    let section = provenance_html(p);
    if let (Some(a), Some(b)) = (html.find("<section id=\"provenance\">"), html.find("</section>\n")) {
        if b > a {
            return format!("{}{}{}", &html[..a], section, &html[b + "</section>\n".len()..]);
        }
    }
    match html.rfind("</body>") {
        Some(i) => format!("{}{}{}", &html[..i], section, &html[i..]),
        None => format!("{html}{section}"),
    }
}

/// Add `run_times_s` (task id → seconds and status, from the manifest) and `provenance` (see [`provenance`];
/// `sets` are this run's `--set` / swept values) to `OUT/summary.json` when the run wrote one, stamp the same
/// provenance into `OUT/report.html`, and print the key figures. Written through a temporary + rename: the files
/// may be hard-linked into the cache.
pub fn finish(report: &RunReport, sets: &[(String, String)]) {
    let out = &report.manifest.out_dir;
    let path = out.join("summary.json");
    let Ok(text) = std::fs::read_to_string(&path) else { return };
    let Ok(mut doc) = serde_json::from_str::<Json>(&text) else { return };
    let times: serde_json::Map<String, Json> = report
        .manifest
        .tasks
        .iter()
        .map(|t| {
            (
                t.id.clone(),
                serde_json::json!({ "seconds": t.seconds, "status": format!("{:?}", t.status).to_lowercase() }),
            )
        })
        .collect();
    let prov = provenance(report, sets);
    if let Some(obj) = doc.as_object_mut() {
        obj.insert("run_times_s".into(), Json::Object(times));
        obj.insert("run_seconds".into(), Json::from(report.manifest.seconds));
        obj.insert("provenance".into(), prov.clone());
    }
    let html_path = out.join("report.html");
    if let Ok(html) = std::fs::read_to_string(&html_path) {
        if let Err(e) = write_atomic(&html_path, stamp_provenance(&html, &prov).as_bytes()) {
            eprintln!("msml run: {e}");
        }
    }
    let mut bytes = serde_json::to_vec_pretty(&doc).expect("json");
    bytes.push(b'\n');
    if let Err(e) = write_atomic(&path, &bytes) {
        eprintln!("msml run: {e}");
        return;
    }
    print_figures(&doc, &path);
}

fn print_figures(doc: &Json, path: &Path) {
    let f = |p: &[&str]| num(doc, p).map(|x| format!("{x:.1}")).unwrap_or_else(|| "–".into());
    println!("summary ({}):", path.display());
    println!(
        "  annulus perimeter {} → {} mm, projected area {} → {} mm², AP {} → {} mm, CW {} → {} mm",
        f(&["annulus", "before", "perimeter_mm"]),
        f(&["annulus", "after", "perimeter_mm"]),
        f(&["annulus", "before", "projected_area_mm2"]),
        f(&["annulus", "after", "projected_area_mm2"]),
        f(&["annulus", "before", "ap_diameter_mm"]),
        f(&["annulus", "after", "ap_diameter_mm"]),
        f(&["annulus", "before", "commissural_diameter_mm"]),
        f(&["annulus", "after", "commissural_diameter_mm"]),
    );
    println!(
        "  ring mismatch mean {} mm, max {} mm",
        f(&["ring", "mismatch_mean_mm"]),
        f(&["ring", "mismatch_max_mm"])
    );
    println!(
        "  last step von Mises: anterior max {} / p95 {} kPa, posterior max {} / p95 {} kPa",
        f(&["stress_last_step", "leaflets", "anterior", "max_von_mises_kpa"]),
        f(&["stress_last_step", "leaflets", "anterior", "p95_von_mises_kpa"]),
        f(&["stress_last_step", "leaflets", "posterior", "max_von_mises_kpa"]),
        f(&["stress_last_step", "leaflets", "posterior", "p95_von_mises_kpa"]),
    );
    if let Some(series) = doc.get("coaptation_area_over_time").and_then(|v| v.as_array()) {
        let areas: Vec<f64> = series.iter().filter_map(|s| s.get("area_mm2").and_then(|a| a.as_f64())).collect();
        if let Some(last) = areas.last() {
            let max = areas.iter().cloned().fold(0.0, f64::max);
            println!("  coaptation area: last {last:.1} mm², max {max:.1} mm² over {} output steps", areas.len());
        }
    }
    if let Some(c) = doc.get("closure") {
        println!(
            "  closure: closed {} — orifice {} mm², coaptation A2P2 {} mm (min {}), max penetration {} mm, balance {}",
            c.get("closed").map(|v| v.to_string()).unwrap_or_else(|| "–".into()),
            f(&["closure", "regurgitant_orifice_area_mm2"]),
            f(&["closure", "coaptation_length_mm", "A2P2"]),
            f(&["closure", "coaptation_length_mm", "min"]),
            num(doc, &["closure", "max_penetration_mm"]).map(|x| format!("{x:.3}")).unwrap_or_else(|| "–".into()),
            num(doc, &["closure", "balance_residual"]).map(|x| format!("{x:.1e}")).unwrap_or_else(|| "–".into()),
        );
    }
    if let Some(times) = doc.get("run_times_s").and_then(|v| v.as_object()) {
        let mut v: Vec<(&String, f64)> = times.iter().map(|(k, t)| (k, t["seconds"].as_f64().unwrap_or(0.0))).collect();
        v.sort_by(|a, b| b.1.total_cmp(&a.1).then(a.0.cmp(b.0)));
        let top: Vec<String> = v.iter().take(5).map(|(k, s)| format!("{k} {s:.1} s")).collect();
        println!("  slowest tasks: {}", top.join(", "));
    }
}

/// Columns of the sweep table: (header, path in summary.json).
const COLUMNS: [(&str, &[&str]); 16] = [
    ("ring_mismatch_mean_mm", &["ring", "mismatch_mean_mm"]),
    ("ring_mismatch_max_mm", &["ring", "mismatch_max_mm"]),
    ("annulus_perimeter_after_mm", &["annulus", "after", "perimeter_mm"]),
    ("annulus_area_after_mm2", &["annulus", "after", "projected_area_mm2"]),
    ("peak_von_mises_kpa", &["stress_last_step", "max_von_mises_kpa"]),
    ("p95_von_mises_kpa", &["stress_last_step", "p95_von_mises_kpa"]),
    ("anterior_p95_von_mises_kpa", &["stress_last_step", "leaflets", "anterior", "p95_von_mises_kpa"]),
    ("posterior_p95_von_mises_kpa", &["stress_last_step", "leaflets", "posterior", "p95_von_mises_kpa"]),
    ("coaptation_area_last_mm2", &[]),
    ("coaptation_area_max_mm2", &[]),
    // The closure scenario (issue 12): NaN for runs without it.
    ("regurgitant_orifice_area_mm2", &["closure", "regurgitant_orifice_area_mm2"]),
    ("coaptation_length_a1p1_mm", &["closure", "coaptation_length_mm", "A1P1"]),
    ("coaptation_length_a2p2_mm", &["closure", "coaptation_length_mm", "A2P2"]),
    ("coaptation_length_a3p3_mm", &["closure", "coaptation_length_mm", "A3P3"]),
    ("coaptation_length_min_mm", &["closure", "coaptation_length_mm", "min"]),
    ("chordae_total_n", &["chordae", "total_n"]),
];

/// One row of figures from a scenario's summary.json (NaN where absent).
fn row(doc: &Json) -> Vec<f64> {
    let areas: Vec<f64> = doc
        .get("coaptation_area_over_time")
        .and_then(|v| v.as_array())
        .map(|a| a.iter().filter_map(|s| s.get("area_mm2").and_then(|x| x.as_f64())).collect())
        .unwrap_or_default();
    COLUMNS
        .iter()
        .map(|(h, p)| match *h {
            "coaptation_area_last_mm2" => areas.last().copied().unwrap_or(f64::NAN),
            "coaptation_area_max_mm2" => areas.iter().cloned().fold(f64::NAN, f64::max),
            _ => num(doc, p).unwrap_or(f64::NAN),
        })
        .collect()
}

/// Position of a column of [`COLUMNS`].
fn column(name: &str) -> usize {
    COLUMNS.iter().position(|c| c.0 == name).expect("a known column")
}

/// The closure keys against the first swept variable whose values are all numbers (the ring size): coaptation
/// lengths (A1P1, A2P2, A3P3, min) and regurgitant orifice area, one point per finished scenario in order of the
/// value. `None` when no scenario has closure figures or no swept variable is numeric. Returns the variable and
/// the PNG bytes of `sweep_closure.png`.
fn closure_plot(set_names: &[String], rows: &[(String, Vec<String>, Vec<f64>)]) -> Option<(String, Vec<u8>)> {
    let var = (0..set_names.len()).find(|&k| rows.iter().all(|r| r.1[k].trim().parse::<f64>().is_ok()))?;
    let mut pts: Vec<(f64, &Vec<f64>)> =
        rows.iter().map(|r| (r.1[var].trim().parse::<f64>().unwrap_or(0.0), &r.2)).collect();
    pts.sort_by(|a, b| a.0.total_cmp(&b.0));
    let series = |col: &str| -> Vec<(f64, f64)> {
        let k = column(col);
        pts.iter().filter(|p| p.1[k].is_finite()).map(|p| (p.0, p.1[k])).collect()
    };
    let orifice = series("regurgitant_orifice_area_mm2");
    let lengths: Vec<(&str, [u8; 3], Vec<(f64, f64)>)> = vec![
        ("A1P1", [120, 170, 230], series("coaptation_length_a1p1_mm")),
        ("A2P2", [30, 90, 200], series("coaptation_length_a2p2_mm")),
        ("A3P3", [20, 40, 120], series("coaptation_length_a3p3_mm")),
        ("min", [240, 150, 20], series("coaptation_length_min_mm")),
    ];
    if orifice.is_empty() && lengths.iter().all(|l| l.2.is_empty()) {
        return None;
    }
    use msml_post::picture::{plot_panels, Curve, Panel};
    let panels = [
        Panel {
            y_label: "coaptation length [mm]",
            curves: lengths.iter().map(|(l, c, p)| Curve { label: l, colour: *c, points: p }).collect(),
        },
        Panel {
            y_label: "regurgitant orifice [mm²]",
            curves: vec![Curve { label: "orifice area", colour: [220, 20, 20], points: &orifice }],
        },
    ];
    let name = set_names[var].clone();
    let canvas = plot_panels(&format!("Closure against {name}"), &name, &panels, 900, 640);
    Some((name, canvas.to_png()))
}

/// Write `sweep.csv` (with a real CSV writer: values with commas or quotes stay in their column) and
/// `sweep.html` in `root`, one row per finished scenario, figures from its `summary.json` (empty cells when it
/// wrote none); print the table. `scenarios` = (folder name, swept (name, value) pairs).
pub fn write_sweep_table(root: &Path, set_names: &[String], scenarios: &[(String, Vec<(String, String)>)]) {
    let rows: Vec<(String, Vec<String>, Vec<f64>)> = scenarios
        .iter()
        .map(|(dir, sets)| {
            let doc = std::fs::read_to_string(root.join(dir).join("summary.json"))
                .ok()
                .and_then(|t| serde_json::from_str::<Json>(&t).ok());
            let values =
                set_names.iter().map(|n| sets.iter().find(|(k, _)| k == n).map(|(_, v)| v.clone()).unwrap_or_default());
            (dir.clone(), values.collect(), doc.map(|d| row(&d)).unwrap_or_else(|| vec![f64::NAN; COLUMNS.len()]))
        })
        .collect();
    if rows.is_empty() {
        return;
    }
    let cell = |v: f64| if v.is_finite() { format!("{v:.6}") } else { String::new() };
    let mut w = csv::Writer::from_writer(Vec::new());
    let header =
        std::iter::once("scenario").chain(set_names.iter().map(String::as_str)).chain(COLUMNS.iter().map(|c| c.0));
    let mut result = w.write_record(header);
    for (dir, values, figures) in &rows {
        if result.is_ok() {
            let rec =
                std::iter::once(dir.clone()).chain(values.iter().cloned()).chain(figures.iter().map(|&v| cell(v)));
            result = w.write_record(rec);
        }
    }
    let csv = match result.map_err(|e| e.to_string()).and_then(|_| w.into_inner().map_err(|e| e.to_string())) {
        Ok(bytes) => bytes,
        Err(e) => {
            eprintln!("msml sweep: sweep.csv: {e}");
            return;
        }
    };
    let esc = |s: &str| s.replace('&', "&amp;").replace('<', "&lt;").replace('>', "&gt;").replace('"', "&quot;");
    let mut html = String::from(
        "<!DOCTYPE html>\n<html><head><meta charset=\"utf-8\"><title>msml ring sweep</title><style>body{font-family:sans-serif;margin:2em}table{border-collapse:collapse}td,th{border:1px solid #bbb;padding:4px 8px;text-align:right}th{background:#eee}</style></head><body>\n<h1>Ring sweep</h1>\n<p>One scenario per value; figures from each scenario's <code>summary.json</code> (stress at the last step, kPa; lengths mm; areas mm²).</p>\n<table><tr><th>scenario</th>",
    );
    for n in set_names {
        html.push_str(&format!("<th>{}</th>", esc(n)));
    }
    for (h, _) in COLUMNS {
        html.push_str(&format!("<th>{h}</th>"));
    }
    html.push_str("</tr>\n");
    println!("ring sweep ({}):", root.join("sweep.csv").display());
    for (dir, values, vals) in &rows {
        let d = esc(dir);
        html.push_str(&format!("<tr><td><a href=\"{d}/report.html\">{d}</a></td>"));
        for v in values {
            html.push_str(&format!("<td>{}</td>", esc(v)));
        }
        for v in vals {
            html.push_str(&if v.is_finite() { format!("<td>{v:.2}</td>") } else { "<td></td>".to_string() });
        }
        html.push_str("</tr>\n");
        if vals.iter().all(|v| v.is_nan()) {
            println!("  {dir}: no summary.json (the workflow has no report)");
            continue;
        }
        println!(
            "  {dir}: mismatch {:.2} mm, peak {:.1} kPa, p95 {:.1} kPa, coaptation {:.1} mm²",
            vals[0], vals[4], vals[5], vals[8]
        );
        let (orifice, a2p2) = (vals[column("regurgitant_orifice_area_mm2")], vals[column("coaptation_length_a2p2_mm")]);
        if orifice.is_finite() || a2p2.is_finite() {
            println!("  {dir}: closure: orifice {orifice:.2} mm², coaptation length A2P2 {a2p2:.2} mm");
        }
    }
    html.push_str("</table>\n");
    let mut files = Vec::new();
    if let Some((name, png)) = closure_plot(set_names, &rows) {
        html.push_str(&format!(
            "<h2>Closure against {}</h2>\n<p><img src=\"sweep_closure.png\" alt=\"coaptation length and orifice area against {}\"></p>\n",
            esc(&name),
            esc(&name)
        ));
        files.push(("sweep_closure.png", png));
    }
    html.push_str("</body></html>\n");
    files.push(("sweep.csv", csv));
    files.push(("sweep.html", html.into_bytes()));
    for (name, bytes) in files {
        if let Err(e) = write_atomic(&root.join(name), &bytes) {
            eprintln!("msml sweep: {e}");
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn provenance_section_is_inserted_once_and_escaped() {
        let p = serde_json::json!({"msml_version": "0.1.0", "command": ["msml", "run", "a<b>.xml"], "file": "a.xml",
            "sets": [{"name": "ring_size", "value": "30"}], "inputs": [{"path": "/d/seg.vtp", "blake3": "ab12"}]});
        let page = "<html><body>\n<h1>R</h1>\n</body></html>\n";
        let once = stamp_provenance(page, &p);
        assert!(once.contains("<td>set ring_size</td><td>30</td>") && once.contains("a&lt;b&gt;.xml"));
        assert!(once.contains("<td>/d/seg.vtp</td><td><code>ab12</code></td>"));
        assert!(once.find("Provenance").unwrap() < once.find("</body>").unwrap());
        assert_eq!(stamp_provenance(&once, &p), once);
        let mut q = p.clone();
        q["sets"][0]["value"] = "32".into();
        let twice = stamp_provenance(&once, &q);
        assert_eq!(twice.matches("<h2>Provenance</h2>").count(), 1);
        assert!(twice.contains("<td>32</td>") && !twice.contains("<td>30</td>"));
    }

    #[test]
    fn sweep_plot_of_the_closure_keys() {
        let names = vec!["ring_size".to_string()];
        let row = |size: &str, a2p2: f64| {
            let mut v = vec![f64::NAN; COLUMNS.len()];
            v[column("coaptation_length_a2p2_mm")] = a2p2;
            v[column("regurgitant_orifice_area_mm2")] = 10.0 - a2p2;
            (format!("ring_size-{size}"), vec![size.to_string()], v)
        };
        let rows = vec![row("34", 1.0), row("26", 4.0), row("30", 2.5)];
        let (var, png) = closure_plot(&names, &rows).expect("a plot");
        assert_eq!(var, "ring_size");
        // PNG signature and IHDR size 900 × 640.
        assert_eq!(&png[1..4], b"PNG");
        assert_eq!(u32::from_be_bytes(png[16..20].try_into().unwrap()), 900);
        assert_eq!(u32::from_be_bytes(png[20..24].try_into().unwrap()), 640);
        // No closure figures (a small-strain sweep) or no numeric variable: no plot.
        let plain: Vec<_> =
            rows.iter().map(|(d, v, _)| (d.clone(), v.clone(), vec![f64::NAN; COLUMNS.len()])).collect();
        assert!(closure_plot(&names, &plain).is_none());
        let named: Vec<_> = rows.iter().map(|(d, _, f)| (d.clone(), vec!["P0067".to_string()], f.clone())).collect();
        assert!(closure_plot(&names, &named).is_none());
    }
}
