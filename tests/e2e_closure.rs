//! End-to-end run of the closure scenario (`scenes/mvr_synthetic_closure.msml.xml`) on a coarse synthetic valve: the
//! summary.json contract of issue 12 and the figures that hold whatever the contact model.

use std::path::Path;
use std::process::Command;

use serde_json::Value as Json;

const ROOT: &str = env!("CARGO_MANIFEST_DIR");

#[test]
fn synthetic_closure_scene_writes_the_contract() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("out");
    let scene = Path::new(ROOT).join("scenes/mvr_synthetic_closure.msml.xml");
    let o = Command::new(env!("CARGO_BIN_EXE_msml"))
        .current_dir(dir.path())
        .args(["run", scene.to_str().unwrap(), "-o", out.to_str().unwrap()])
        .args(["--set", "valve_resolution=2", "--set", "valve_radial_segments=6"])
        .output()
        .unwrap();
    let log = format!("{}\n{}", String::from_utf8_lossy(&o.stdout), String::from_utf8_lossy(&o.stderr));
    assert!(o.status.success(), "{log}");
    let s: Json = serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    let c = s["closure"].as_object().unwrap_or_else(|| panic!("no closure object: {s}"));
    let mut keys: Vec<&str> = c.keys().map(|k| k.as_str()).collect();
    keys.sort();
    let mut want = vec![
        "closed",
        "regurgitant_orifice_area_mm2",
        "max_free_edge_gap_mm",
        "coaptation_area_mm2",
        "coaptation_length_mm",
        "coaptation_depth_mm",
        "tenting_height_mm",
        "tenting_area_mm2",
        "tenting_volume_mm3",
        "prolapse_area_mm2",
        "peak_pressure_kpa",
        "converged",
        "max_penetration_mm",
        "balance_residual",
    ];
    want.sort();
    assert_eq!(keys, want);
    let mut cl: Vec<&str> = c["coaptation_length_mm"].as_object().unwrap().keys().map(|k| k.as_str()).collect();
    cl.sort();
    assert_eq!(cl, ["A1P1", "A2P2", "A3P3", "min"]);
    for leaflet in ["anterior", "posterior"] {
        for q in ["von_mises_kpa", "max_principal_kpa"] {
            let p = &s["stress"][leaflet][q];
            let (p50, p95, p99, max) = (
                p["p50"].as_f64().unwrap(),
                p["p95"].as_f64().unwrap(),
                p["p99"].as_f64().unwrap(),
                p["max"].as_f64().unwrap(),
            );
            assert!(p50 <= p95 && p95 <= p99 && p99 <= max, "{leaflet} {q}: {p}");
        }
    }
    assert_eq!(c["converged"], Json::Bool(true), "{log}");
    assert_eq!(c["peak_pressure_kpa"].as_f64(), Some(16.0));
    let balance = c["balance_residual"].as_f64().unwrap();
    assert!(balance <= 1e-6, "N8 balance {balance}");
    let forces = s["chordae"]["forces_n"].as_array().unwrap();
    assert_eq!(forces.len(), 18);
    let sum: f64 = forces.iter().map(|f| f.as_f64().unwrap()).sum();
    assert!(forces.iter().all(|f| (0.0..1.0).contains(&f.as_f64().unwrap())), "{forces:?}");
    assert!((s["chordae"]["total_n"].as_f64().unwrap() - sum).abs() < 1e-12);
    let html = std::fs::read_to_string(out.join("report.html")).unwrap();
    let q = html.find("Does the valve close?").expect("closure section");
    assert!(q < html.find("<h2>Pictures</h2>").unwrap_or(usize::MAX));
    assert!(log.contains("closure:"), "{log}");
    check_report(&out, &s, &html);
}

/// Decode a PNG: (width, height, RGB pixels).
fn decode(path: &Path) -> (usize, usize, Vec<[u8; 3]>) {
    let dec = png::Decoder::new(std::io::BufReader::new(std::fs::File::open(path).unwrap()));
    let mut r = dec.read_info().unwrap();
    let mut buf = vec![0; r.output_buffer_size().unwrap()];
    let info = r.next_frame(&mut buf).unwrap();
    assert_eq!(info.color_type, png::ColorType::Rgb, "{}", path.display());
    let px = buf[..info.buffer_size()].chunks_exact(3).map(|c| [c[0], c[1], c[2]]).collect();
    (info.width as usize, info.height as usize, px)
}

/// Fraction of non-white pixels in the box [x0, x1) × [y0, y1) (fractions of the picture).
fn ink(p: &(usize, usize, Vec<[u8; 3]>), x: (f64, f64), y: (f64, f64)) -> f64 {
    let (w, h, px) = p;
    let (x0, x1) = ((x.0 * *w as f64) as usize, (x.1 * *w as f64) as usize);
    let (y0, y1) = ((y.0 * *h as f64) as usize, (y.1 * *h as f64) as usize);
    let n =
        (y0..y1).flat_map(|j| (x0..x1).map(move |i| (i, j))).filter(|&(i, j)| px[j * w + i] != [255, 255, 255]).count();
    n as f64 / ((x1 - x0) * (y1 - y0)) as f64
}

/// The closure report: pictures are real PNGs with the valve where it belongs, the HTML's figures are
/// summary.json's, provenance and schema versions are there, the run log has the closure line.
fn check_report(out: &Path, s: &Json, html: &str) {
    // RenderClosure's five pictures, linked from the closure section, with the sizes of the defaults.
    for (port, size) in [
        ("atrialView", (1000, 800)),
        ("coaptationMap", (2000, 600)),
        ("cuts", (1000, 800)),
        ("chordae", (1000, 400)),
        ("curves", (1000, 800)),
    ] {
        let name = format!("aClosurePictures_{port}.png");
        let p = decode(&out.join(&name));
        assert_eq!((p.0, p.1), size, "{name}");
        assert!(html.contains(&format!("src=\"{name}\"")), "{name} not in the report");
        // The title line is drawn and the picture is not blank below it.
        assert!(ink(&p, (0.0, 0.5), (0.0, 0.05)) > 0.01, "{name}: no title");
        assert!(ink(&p, (0.1, 0.9), (0.15, 0.85)) > 0.02, "{name}: empty");
    }
    // The atrial view: the valve (leaflets or orifice) fills the middle of the drawing area, the corners stay white.
    let atrial = decode(&out.join("aClosurePictures_atrialView.png"));
    assert!(ink(&atrial, (0.4, 0.6), (0.4, 0.6)) > 0.9, "centre of the atrial view");
    assert!(ink(&atrial, (0.0, 0.02), (0.2, 0.3)) < 0.01, "left margin of the atrial view");
    let html_of_section = &html[html.find("Does the valve close?").unwrap()..];
    assert!(
        html_of_section.find("aClosurePictures_atrialView.png").unwrap() < html_of_section.find("<table>").unwrap()
    );
    // Numbers in the HTML are those of summary.json (as formatted: mm² to 2 decimals, N to 3).
    let c = &s["closure"];
    let two = |v: &Json| format!("{:.2}", v.as_f64().unwrap());
    assert!(html.contains(&format!(
        "<td>regurgitant orifice area [mm²]</td><td>{}</td>",
        two(&c["regurgitant_orifice_area_mm2"])
    )));
    let l = &c["coaptation_length_mm"];
    assert!(html.contains(&format!(
        "<td>{} / {} / {} / {}</td>",
        two(&l["A1P1"]),
        two(&l["A2P2"]),
        two(&l["A3P3"]),
        two(&l["min"])
    )));
    let tips = s["chordae"]["tip_index"].as_array().expect("tip_index");
    for (k, f) in s["chordae"]["forces_n"].as_array().unwrap().iter().enumerate() {
        let pm = if tips[k] == 0 { "anterolateral" } else { "posteromedial" };
        let row = format!("<tr><td>{}</td><td>{pm}</td><td>{:.3}</td></tr>", k + 1, f.as_f64().unwrap());
        assert!(html.contains(&row), "{row}");
    }
    let steps = s["closure_steps"].as_array().unwrap();
    let last = steps.last().unwrap();
    assert!((last["pressure_kpa"].as_f64().unwrap() - 16.0).abs() < 1e-9);
    assert!(last["regurgitant_orifice_area_mm2"].is_number() && last["coaptation_length_mm"]["A2P2"].is_number());
    // Ring implantation first: the valve is open at zero pressure (a positive orifice on the first load step).
    assert!(steps[0]["regurgitant_orifice_area_mm2"].as_f64().unwrap() > 1.0, "{}", steps[0]);
    // Provenance: version, command line, the set values; schema versions of every JSON output.
    let p = &s["provenance"];
    assert_eq!(p["msml_version"], env!("CARGO_PKG_VERSION"));
    assert!(p["sets"].as_array().unwrap().iter().any(|v| v["name"] == "valve_resolution" && v["value"] == "2"));
    assert!(html.contains("<h2>Provenance</h2>") && html.contains("<td>set valve_resolution</td><td>2</td>"));
    assert!(html.contains(&format!("<td>msml version</td><td>{}</td>", env!("CARGO_PKG_VERSION"))));
    assert_eq!(s["schema_version"], 1);
    for f in ["closure.series.json", "aClosure_metrics.json", "closure_metrics.json"] {
        if let Ok(t) = std::fs::read_to_string(out.join(f)) {
            let j: Json = serde_json::from_str(&t).unwrap();
            assert!(j["schema_version"].as_u64().is_some(), "{f} has no schema_version");
        }
    }
    let sidecar: Json =
        serde_json::from_str(&std::fs::read_to_string(out.join("closure.series.json")).unwrap()).unwrap();
    assert_eq!(sidecar["schema_version"], 1);
    let runlog = std::fs::read_to_string(out.join("msml.log")).unwrap();
    assert!(runlog.contains("aClosure: closure:") && runlog.contains("aClosurePictures"), "{runlog}");
}
