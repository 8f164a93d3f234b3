//! The run report: `summary.json` (numbers) and `report.html` (pictures and tables, opens offline).
//!
//! Annulus metrics "after" are those of the annulus landmark polygon moved with the simulated displacement: every
//! landmark is mapped to its nearest node of the *undeformed* result mesh and displaced by that node's
//! displacement at the last step. The metric formulas are deliberately small (see [`PolygonMetrics`]) and applied
//! to both the "before" and "after" polygons, so the two columns are comparable.

use std::collections::BTreeMap;
use std::fmt::Write as _;

use msml_geom::{P3, V3};
use serde_json::{json, Map, Value as Json};

/// Version of the `summary.json` layout (its `schema_version` key); raised when a key changes meaning.
pub const SUMMARY_SCHEMA_VERSION: u32 = 1;

/// Number of annulus landmarks (VertexIDs 0..15).
pub const N_LANDMARKS: usize = 16;

/// Metrics of a closed landmark polygon `p[0..16]`.
///
/// * `perimeter_mm` = Σ |p[i+1] − p[i]| (closed);
/// * `projected_area_mm2` = |a| with the vector area a = ½ Σ (p[i] − c) × (p[i+1] − c), c the centroid: the area
///   of the polygon projected onto the plane it faces most (normal â);
/// * `ap_diameter_mm` = |p4 − p12|, `commissural_diameter_mm` = |p0 − p8|, `sphericity_index` = AP / commissural;
/// * `saddle_height_mm` = range of (p[i] − c)·â.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PolygonMetrics {
    /// Perimeter \[mm\].
    pub perimeter_mm: f64,
    /// Projected area \[mm²\].
    pub projected_area_mm2: f64,
    /// Anteroposterior diameter \[mm\].
    pub ap_diameter_mm: f64,
    /// Commissural diameter \[mm\].
    pub commissural_diameter_mm: f64,
    /// AP / commissural.
    pub sphericity_index: f64,
    /// Saddle height \[mm\].
    pub saddle_height_mm: f64,
}

impl PolygonMetrics {
    /// Metrics of the 16 landmarks `p`.
    pub fn of(p: &[P3; N_LANDMARKS]) -> PolygonMetrics {
        let c = p.iter().fold(V3::zeros(), |s, q| s + q.coords) / N_LANDMARKS as f64;
        let mut perimeter = 0.0;
        let mut area = V3::zeros();
        for i in 0..N_LANDMARKS {
            let j = (i + 1) % N_LANDMARKS;
            perimeter += (p[j] - p[i]).norm();
            area += (p[i].coords - c).cross(&(p[j].coords - c)) * 0.5;
        }
        let n = if area.norm() > 0.0 { area.normalize() } else { V3::z() };
        let h: Vec<f64> = p.iter().map(|q| (q.coords - c).dot(&n)).collect();
        let hmax = h.iter().cloned().fold(f64::NEG_INFINITY, f64::max);
        let hmin = h.iter().cloned().fold(f64::INFINITY, f64::min);
        let ap = (p[4] - p[12]).norm();
        let cw = (p[0] - p[8]).norm();
        PolygonMetrics {
            perimeter_mm: perimeter,
            projected_area_mm2: area.norm(),
            ap_diameter_mm: ap,
            commissural_diameter_mm: cw,
            sphericity_index: ap / cw,
            saddle_height_mm: hmax - hmin,
        }
    }

    /// As a JSON object (sorted keys).
    pub fn to_json(&self) -> Json {
        json!({
            "perimeter_mm": self.perimeter_mm,
            "projected_area_mm2": self.projected_area_mm2,
            "ap_diameter_mm": self.ap_diameter_mm,
            "commissural_diameter_mm": self.commissural_diameter_mm,
            "sphericity_index": self.sphericity_index,
            "saddle_height_mm": self.saddle_height_mm,
        })
    }
}

/// Index of the point of `points` nearest to `q` (linear scan; called for 16 landmarks only).
pub fn nearest_point(points: &[P3], q: &P3) -> Option<usize> {
    let mut best: Option<(usize, f64)> = None;
    for (i, p) in points.iter().enumerate() {
        let d = (p - q).norm_squared();
        if best.is_none_or(|(_, b)| d < b) {
            best = Some((i, d));
        }
    }
    best.map(|(i, _)| i)
}

/// Landmarks moved with the displacement: `reference` are the undeformed mesh nodes, `u` their displacement.
/// Returns the moved landmarks and the largest landmark-to-node distance \[mm\] (how well the mesh resolves them).
pub fn displaced_landmarks(lm: &[P3; N_LANDMARKS], reference: &[P3], u: &[V3]) -> Option<([P3; N_LANDMARKS], f64)> {
    let mut out = *lm;
    let mut worst: f64 = 0.0;
    for (k, q) in lm.iter().enumerate() {
        let i = nearest_point(reference, q)?;
        worst = worst.max((reference[i] - q).norm());
        out[k] = q + u.get(i).copied()?;
    }
    Some((out, worst))
}

/// Landmark positions from a surface with a `VertexIDs` point array: landmark k is the mean of the points with
/// id k (the P0067 segmentation carries 0 and 8 once per leaflet component). `None` when an id is missing.
pub fn landmarks_from_vertex_ids(points: &[P3], ids: &[i64]) -> Option<[P3; N_LANDMARKS]> {
    let mut sum = [V3::zeros(); N_LANDMARKS];
    let mut n = [0usize; N_LANDMARKS];
    for (p, &id) in points.iter().zip(ids) {
        if (0..N_LANDMARKS as i64).contains(&id) {
            sum[id as usize] += p.coords;
            n[id as usize] += 1;
        }
    }
    if n.contains(&0) {
        return None;
    }
    let mut out = [P3::origin(); N_LANDMARKS];
    for k in 0..N_LANDMARKS {
        out[k] = P3::from(sum[k] / n[k] as f64);
    }
    Some(out)
}

/// Landmarks listed in an analytics JSON under `annulus_landmarks_mm` (16 × [x, y, z]), if present.
pub fn landmarks_from_json(v: &Json) -> Option<[P3; N_LANDMARKS]> {
    let arr = v.get("annulus_landmarks_mm")?.as_array()?;
    if arr.len() != N_LANDMARKS {
        return None;
    }
    let mut out = [P3::origin(); N_LANDMARKS];
    for (k, p) in arr.iter().enumerate() {
        let c = p.as_array()?;
        if c.len() != 3 {
            return None;
        }
        out[k] = P3::new(c[0].as_f64()?, c[1].as_f64()?, c[2].as_f64()?);
    }
    Some(out)
}

/// HTML-escape text.
pub fn escape(s: &str) -> String {
    s.replace('&', "&amp;").replace('<', "&lt;").replace('>', "&gt;").replace('"', "&quot;")
}

fn fmt_num(v: &Json) -> String {
    match v {
        Json::Number(n) => {
            let x = n.as_f64().unwrap_or(f64::NAN);
            if n.is_i64() || n.is_u64() {
                format!("{}", n)
            } else if x.abs() >= 1000.0 {
                format!("{x:.0}")
            } else if x.abs() >= 10.0 {
                format!("{x:.1}")
            } else {
                format!("{x:.3}")
            }
        }
        Json::Null => "–".into(),
        Json::String(s) => escape(s),
        other => escape(&other.to_string()),
    }
}

/// A parsed CSV table (first row = header), for the ring-size sweep.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Table {
    /// Column names.
    pub header: Vec<String>,
    /// Rows of cells.
    pub rows: Vec<Vec<String>>,
}

impl Table {
    /// Parse simple comma-separated text (no quoting: the sweep writes numbers and plain names).
    pub fn parse_csv(text: &str) -> Table {
        let mut lines = text.lines().filter(|l| !l.trim().is_empty());
        let split = |l: &str| l.split(',').map(|c| c.trim().to_string()).collect::<Vec<_>>();
        let header = lines.next().map(split).unwrap_or_default();
        Table { header, rows: lines.map(split).collect() }
    }
}

/// A picture shown in the report: caption and link relative to the report's folder.
#[derive(Debug, Clone, PartialEq)]
pub struct Figure {
    /// Caption.
    pub caption: String,
    /// Relative link.
    pub href: String,
}

fn html_table(out: &mut String, header: &[&str], rows: &[Vec<String>]) {
    out.push_str("<table>\n<tr>");
    for h in header {
        let _ = write!(out, "<th>{}</th>", escape(h));
    }
    out.push_str("</tr>\n");
    for r in rows {
        out.push_str("<tr>");
        for c in r {
            let _ = write!(out, "<td>{c}</td>");
        }
        out.push_str("</tr>\n");
    }
    out.push_str("</table>\n");
}

const CSS: &str = "body{font-family:sans-serif;max-width:1100px;margin:2em auto;color:#222}\
h1{font-size:1.6em}h2{font-size:1.25em;border-bottom:1px solid #ccc;padding-bottom:.2em;margin-top:1.6em}\
table{border-collapse:collapse;margin:.6em 0}td,th{border:1px solid #bbb;padding:.25em .6em;text-align:right}\
th{background:#eee}td:first-child,th:first-child{text-align:left}\
figure{display:inline-block;margin:.5em}img{max-width:100%;border:1px solid #ddd}figcaption{font-size:.9em;color:#555}\
.note{color:#666;font-size:.9em}";

/// Render the report page from the summary (as written to `summary.json`), the figures and an optional sweep table.
pub fn render_html(summary: &Json, figures: &[Figure], sweep: Option<&Table>) -> String {
    let mut h = String::new();
    h.push_str("<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n");
    h.push_str("<title>Mitral valve repair simulation report</title>\n");
    let _ = writeln!(h, "<style>{CSS}</style>\n</head>\n<body>");
    h.push_str("<h1>Mitral valve repair simulation report</h1>\n");
    if let Some(m) = summary.get("material") {
        let _ = writeln!(
            h,
            "<p class=\"note\">Linear elastic tissue: λ = {} kPa, μ = {} kPa. Stresses in kPa, lengths in mm.</p>",
            fmt_num(&m["lambda_kpa"]),
            fmt_num(&m["mu_kpa"])
        );
    }
    if !figures.is_empty() {
        h.push_str("<h2>Pictures</h2>\n");
        for f in figures {
            let _ = writeln!(
                h,
                "<figure><img src=\"{}\" alt=\"{}\"><figcaption>{}</figcaption></figure>",
                escape(&f.href),
                escape(&f.caption),
                escape(&f.caption)
            );
        }
    }
    if let Some(s) = summary.get("stress_last_step") {
        let _ = writeln!(
            h,
            "<h2>Von Mises stress at the last step (step {}, t = {} s)</h2>",
            fmt_num(&s["step"]),
            fmt_num(&s["time_s"])
        );
        let mut rows =
            vec![vec!["whole valve".to_string(), fmt_num(&s["max_von_mises_kpa"]), fmt_num(&s["p95_von_mises_kpa"])]];
        if let Some(Json::Object(l)) = s.get("leaflets") {
            for (name, v) in l {
                rows.push(vec![escape(name), fmt_num(&v["max_von_mises_kpa"]), fmt_num(&v["p95_von_mises_kpa"])]);
            }
        }
        html_table(&mut h, &["region", "max [kPa]", "95th percentile [kPa]"], &rows);
    }
    if let Some(a) = summary.get("annulus") {
        h.push_str("<h2>Annulus before and after the repair</h2>\n");
        let keys = [
            "perimeter_mm",
            "projected_area_mm2",
            "ap_diameter_mm",
            "commissural_diameter_mm",
            "sphericity_index",
            "saddle_height_mm",
        ];
        let rows: Vec<Vec<String>> = keys
            .iter()
            .map(|k| {
                vec![
                    escape(k),
                    fmt_num(
                        a.get("before").or_else(|| a.get("analytics")).and_then(|b| b.get(*k)).unwrap_or(&Json::Null),
                    ),
                    fmt_num(a.get("after").and_then(|b| b.get(*k)).unwrap_or(&Json::Null)),
                ]
            })
            .collect();
        html_table(&mut h, &["metric", "before", "after (last step)"], &rows);
        if let Some(d) = a.get("landmark_to_node_max_mm") {
            let _ = writeln!(
                h,
                "<p class=\"note\">Landmarks follow their nearest mesh node (largest distance {} mm).</p>",
                fmt_num(d)
            );
        }
    }
    if let Some(r) = summary.get("ring") {
        h.push_str("<h2>Ring</h2>\n");
        let mut rows = Vec::new();
        if let Json::Object(m) = r {
            for (k, v) in m {
                if v.is_number() || v.is_string() {
                    rows.push(vec![escape(k), fmt_num(v)]);
                }
            }
        }
        html_table(&mut h, &["quantity", "value"], &rows);
        if let Some(Json::Array(mm)) = r.get("mismatch_mm") {
            let cells: Vec<String> = mm.iter().map(fmt_num).collect();
            let header: Vec<String> = (0..cells.len()).map(|k| format!("P{k}")).collect();
            let hr: Vec<&str> = header.iter().map(String::as_str).collect();
            h.push_str("<p>Distance ring landmark ↔ annulus landmark [mm]:</p>\n");
            html_table(&mut h, &hr, &[cells]);
        }
    }
    if let Some(Json::Array(steps)) = summary.get("steps") {
        h.push_str("<h2>Over time</h2>\n");
        let rows: Vec<Vec<String>> = steps
            .iter()
            .map(|s| {
                vec![
                    fmt_num(&s["step"]),
                    fmt_num(&s["time_s"]),
                    fmt_num(s.get("coaptation_area_mm2").unwrap_or(&Json::Null)),
                    fmt_num(&s["max_von_mises_kpa"]),
                    fmt_num(&s["p95_von_mises_kpa"]),
                    fmt_num(s.get("max_displacement_mm").unwrap_or(&Json::Null)),
                ]
            })
            .collect();
        html_table(
            &mut h,
            &["step", "time [s]", "coaptation area [mm²]", "max vM [kPa]", "p95 vM [kPa]", "max |u| [mm]"],
            &rows,
        );
    }
    if let Some(t) = sweep {
        h.push_str("<h2>Ring-size sweep</h2>\n");
        let hr: Vec<&str> = t.header.iter().map(String::as_str).collect();
        let rows: Vec<Vec<String>> = t.rows.iter().map(|r| r.iter().map(|c| escape(c)).collect()).collect();
        html_table(&mut h, &hr, &rows);
    }
    h.push_str("</body>\n</html>\n");
    h
}

/// Leaflet name of a `LeafletId`.
pub fn leaflet_name(id: i64) -> String {
    match id {
        17 => "anterior".into(),
        18 => "posterior".into(),
        other => format!("leaflet_{other}"),
    }
}

/// Serialise a JSON value with sorted keys (serde_json's default map is a `BTreeMap`) and a final newline.
pub fn to_pretty(v: &Json) -> String {
    // Rebuild through BTreeMap so key order never depends on how the value was assembled.
    fn sorted(v: &Json) -> Json {
        match v {
            Json::Object(m) => {
                let b: BTreeMap<&String, Json> = m.iter().map(|(k, v)| (k, sorted(v))).collect();
                let mut out = Map::new();
                for (k, v) in b {
                    out.insert(k.clone(), v);
                }
                Json::Object(out)
            }
            Json::Array(a) => Json::Array(a.iter().map(sorted).collect()),
            other => other.clone(),
        }
    }
    serde_json::to_string_pretty(&sorted(v)).unwrap_or_default() + "\n"
}

#[cfg(test)]
mod tests {
    use super::*;

    fn circle(r: f64, h: f64) -> [P3; N_LANDMARKS] {
        let mut p = [P3::origin(); N_LANDMARKS];
        for (k, q) in p.iter_mut().enumerate() {
            let a = k as f64 * std::f64::consts::TAU / 16.0;
            *q = P3::new(r * a.cos(), r * a.sin(), h * (2.0 * a).cos());
        }
        p
    }

    #[test]
    fn polygon_metrics_of_a_regular_16_gon() {
        let m = PolygonMetrics::of(&circle(20.0, 0.0));
        let s = 2.0 * 20.0 * (std::f64::consts::PI / 16.0).sin();
        assert!((m.perimeter_mm - 16.0 * s).abs() < 1e-9);
        let area = 0.5 * 16.0 * 400.0 * (std::f64::consts::TAU / 16.0).sin();
        assert!((m.projected_area_mm2 - area).abs() < 1e-9);
        assert!((m.ap_diameter_mm - 40.0).abs() < 1e-12 && (m.commissural_diameter_mm - 40.0).abs() < 1e-12);
        assert!((m.sphericity_index - 1.0).abs() < 1e-12 && m.saddle_height_mm.abs() < 1e-12);
        // A saddle of amplitude 3 mm: height 6 mm, projected area unchanged.
        let s = PolygonMetrics::of(&circle(20.0, 3.0));
        assert!((s.saddle_height_mm - 6.0).abs() < 1e-9 && (s.projected_area_mm2 - area).abs() < 1e-9);
    }

    #[test]
    fn landmarks_follow_nearest_node() {
        let lm = circle(10.0, 0.0);
        // Nodes slightly off the landmarks, uniformly displaced by (0, 0, 2) and scaled radially by 0.9.
        let nodes: Vec<P3> = lm.iter().map(|p| p + V3::new(0.01, 0.0, 0.0)).chain([P3::origin()]).collect();
        let u: Vec<V3> = nodes.iter().map(|p| V3::new(-0.1 * p.x, -0.1 * p.y, 2.0)).collect();
        let (moved, worst) = displaced_landmarks(&lm, &nodes, &u).unwrap();
        assert!((worst - 0.01).abs() < 1e-12);
        let before = PolygonMetrics::of(&lm);
        let after = PolygonMetrics::of(&moved);
        assert!((after.ap_diameter_mm - 0.9 * before.ap_diameter_mm).abs() < 0.01);
        assert!((moved[3].z - 2.0).abs() < 1e-12);
    }

    #[test]
    fn vertex_ids_average_duplicates_and_require_all() {
        let mut pts: Vec<P3> = circle(5.0, 0.0).to_vec();
        let mut ids: Vec<i64> = (0..16).collect();
        pts.push(P3::new(1.0, 1.0, 1.0));
        ids.push(0);
        pts.push(P3::new(9.0, 9.0, 9.0));
        ids.push(17);
        let lm = landmarks_from_vertex_ids(&pts, &ids).unwrap();
        assert!((lm[0] - P3::new(3.0, 0.5, 0.5)).norm() < 1e-12);
        ids[5] = 18;
        assert!(landmarks_from_vertex_ids(&pts, &ids).is_none());
    }

    #[test]
    fn html_is_offline_and_escaped() {
        let s = json!({"stress_last_step": {"step": 3, "time_s": 0.15, "max_von_mises_kpa": 12.5, "p95_von_mises_kpa": 3.25,
            "leaflets": {"anterior": {"max_von_mises_kpa": 1.0, "p95_von_mises_kpa": 0.5}}}});
        let t = Table::parse_csv("ring_size,peak_kpa\n28,10.5\n30,<b>\n");
        let h = render_html(&s, &[Figure { caption: "atrial view".into(), href: "a b/atrial.png".into() }], Some(&t));
        assert!(h.contains("<img src=\"a b/atrial.png\""));
        assert!(h.contains("<td>12.5</td>") && h.contains("<td>3.250</td>") && h.contains("&lt;b&gt;"));
        assert!(!h.contains("http://") && !h.contains("https://") && !h.contains("<script"));
    }

    #[test]
    fn pretty_json_sorts_keys() {
        let v = json!({"b": 1, "a": {"d": 2, "c": 3}});
        assert_eq!(to_pretty(&v), "{\n  \"a\": {\n    \"c\": 3,\n    \"d\": 2\n  },\n  \"b\": 1\n}\n");
    }
}
