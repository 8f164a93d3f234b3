//! CLI behaviour of `check`, `graph`, `alphabet`, `exporters`: the shared pipeline, DOT that Graphviz accepts,
//! exit codes (0 ok, 1 invalid input, 64 usage), JSON shapes, and no panic on garbage input.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

const PIPELINE: &str =
    concat!(env!("CARGO_MANIFEST_DIR"), "/../shared/msml-format/mitralvalvePreprocessingPipeline.msml.xml");
const SHARED_ALPHABET: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/../shared/msml-format/alphabet");

fn msml(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_msml"))
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .args(args)
        .output()
        .expect("run msml")
}

fn json_of(out: &Output) -> serde_json::Value {
    serde_json::from_slice(&out.stdout)
        .unwrap_or_else(|e| panic!("not JSON ({e}): {}", String::from_utf8_lossy(&out.stdout)))
}

/// The operators of the shared pipeline (and the VTK → VTU converter it needs).
const PIPELINE_OPERATORS: &[&str] = &[
    "SurfaceToVoxelDataOperator",
    "vtkMarchingCube",
    "CGALMeshVolumeFromSurface",
    "vtuToHf3inpIncMVmatIDsProducer",
    "mvGeometryAnalytics",
    "mvrBCdataProducer",
    "mvrBCdataExtender",
    "ConvertVTKToVTU",
];

#[test]
fn shared_pipeline_checks_clean_with_the_embedded_alphabet() {
    let out = msml(&["check", PIPELINE, "--format", "json"]);
    let j = json_of(&out);
    let errors: Vec<&serde_json::Value> =
        j["diagnostics"].as_array().unwrap().iter().filter(|d| d["severity"] == "error").collect();
    // While operator crates or the hiflow3 exporter are not linked yet, the only acceptable errors say so; once
    // everything is registered the check must be clean and exit 0.
    for d in &errors {
        let msg = d["message"].as_str().unwrap();
        let ok = match d["code"].as_str().unwrap() {
            "E060" => PIPELINE_OPERATORS.iter().any(|op| msg.contains(&format!("`{op}`"))),
            "E062" => msg.contains("`hiflow3`"),
            _ => false,
        };
        assert!(ok, "unexpected error on the shared pipeline: {d:#}");
    }
    assert_eq!(out.status.code(), Some(if errors.is_empty() { 0 } else { 1 }));
}

#[test]
fn shared_alphabet_reports_the_duplicate_naming_both_files() {
    let out = msml(&["check", PIPELINE, "--no-embedded-alphabet", "--alphabet", SHARED_ALPHABET, "--format", "json"]);
    assert_eq!(out.status.code(), Some(1));
    let j = json_of(&out);
    let dup: Vec<&serde_json::Value> =
        j["diagnostics"].as_array().unwrap().iter().filter(|d| d["code"] == "E016").collect();
    assert_eq!(dup.len(), 1, "{j:#}");
    let m = dup[0]["message"].as_str().unwrap();
    assert!(
        m.contains("linearElasticMaterial") && m.contains("linearElastic.xml") && m.contains("corotatedElastic.xml"),
        "{m}"
    );
    // Everything else of the original alphabet and file loads: no other error than the duplicate and this
    // build's registry (operators, exporter).
    for d in j["diagnostics"].as_array().unwrap().iter().filter(|d| d["severity"] == "error") {
        assert!(["E016", "E060", "E062", "E063"].contains(&d["code"].as_str().unwrap()), "{d:#}");
    }
}

/// A small valid workflow over the test operators of `tests/broken/alphabet` (never implemented in the binary,
/// which `graph` reports as warnings).
fn small_workflow(dir: &Path) -> PathBuf {
    let p = dir.join("small.msml.xml");
    std::fs::write(
        &p,
        r#"<msml:msml xmlns:msml="http://sfb125.de/msml">
  <variables><var name="seed" value="in.vtk" physical="vtk"/></variables>
  <workflow>
    <TestSource id="src" scale="2" outFile="a.vtk"/>
    <TestFilter id="f1" mesh="${src}"/>
    <TestFilter id="f2" mesh="${seed}" filteredFile="${f1}_copy.vtk"/>
  </workflow>
</msml:msml>"#,
    )
    .unwrap();
    p
}

fn graph(file: &Path, format: &str) -> Output {
    msml(&[
        "graph",
        file.to_str().unwrap(),
        "--format",
        format,
        "--no-embedded-alphabet",
        "--alphabet",
        "tests/broken/alphabet",
    ])
}

#[test]
fn graph_is_valid_dot() {
    let d = tempfile::tempdir().unwrap();
    let f = small_workflow(d.path());
    let out = graph(&f, "dot");
    assert_eq!(out.status.code(), Some(0), "{}", String::from_utf8_lossy(&out.stderr));
    let dot = String::from_utf8(out.stdout).unwrap();
    assert!(dot.starts_with("digraph msml {"));
    assert!(dot.contains("t0 -> t1 [label=\"mesh\"]"), "{dot}");
    assert_eq!(dot.matches("TestFilter\"]").count(), 2, "{dot}");
    assert!(dot.contains("f0 -> t2 [label=\"mesh\"]"), "{dot}");
    assert!(dot.contains("[shape=note, label=\"in.vtk\"]"), "{dot}");
    // Graphviz must accept it (CI installs the Debian package graphviz).
    let mut child = match Command::new("dot")
        .arg("-Tsvg")
        .stdin(std::process::Stdio::piped())
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped())
        .spawn()
    {
        Ok(c) => c,
        Err(e) => {
            panic!("`dot` (Graphviz) is needed for this test and was not found on PATH ({e}); apt-get install graphviz")
        }
    };
    use std::io::Write;
    child.stdin.take().unwrap().write_all(dot.as_bytes()).unwrap();
    let res = child.wait_with_output().unwrap();
    assert!(res.status.success(), "dot rejected the graph: {}", String::from_utf8_lossy(&res.stderr));
    assert!(String::from_utf8_lossy(&res.stdout).contains("<svg"));
}

#[test]
fn graph_mermaid_and_converters_visible() {
    let d = tempfile::tempdir().unwrap();
    let f = small_workflow(d.path());
    let out = graph(&f, "mermaid");
    assert_eq!(out.status.code(), Some(0));
    let m = String::from_utf8(out.stdout).unwrap();
    assert!(m.starts_with("flowchart LR\n"));
    assert!(m.contains("t0[\"src<br/>TestSource\"]"), "{m}");
    assert!(m.contains("t0 -->|\"mesh\"| t1"), "{m}");
}

#[test]
fn graph_of_an_invalid_file_exits_1() {
    let out = graph(Path::new("tests/broken/e040_cycle.msml.xml"), "dot");
    assert_eq!(out.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&out.stderr).contains("cycle in the workflow: a -> b -> a"));
}

#[test]
fn usage_errors_exit_64_and_help_exits_0() {
    assert_eq!(msml(&[]).status.code(), Some(64));
    assert_eq!(msml(&["check"]).status.code(), Some(64));
    assert_eq!(msml(&["frobnicate"]).status.code(), Some(64));
    assert_eq!(msml(&["check", "x.msml.xml", "--format", "yaml"]).status.code(), Some(64));
    assert_eq!(msml(&["check", "x.msml.xml", "--set", "novalue"]).status.code(), Some(64));
    assert_eq!(msml(&["--help"]).status.code(), Some(0));
    assert_eq!(msml(&["--version"]).status.code(), Some(0));
}

#[test]
fn json_diagnostics_have_the_documented_fields() {
    let out = msml(&[
        "check",
        "tests/broken/e021_unknown_reference.msml.xml",
        "--alphabet",
        "tests/broken/alphabet",
        "--format",
        "json",
    ]);
    assert_eq!(out.status.code(), Some(1));
    let j = json_of(&out);
    let d = j["diagnostics"].as_array().unwrap().iter().find(|d| d["code"] == "E021").unwrap();
    for k in ["severity", "code", "message", "file", "line", "column"] {
        assert!(d.get(k).is_some(), "missing {k} in {d}");
    }
    assert_eq!(d["help"], "did you mean `src`?");
}

#[test]
fn missing_file_and_garbage_exit_1_without_panic() {
    let d = tempfile::tempdir().unwrap();
    let missing = d.path().join("nope.msml.xml");
    let out = msml(&["check", missing.to_str().unwrap()]);
    assert_eq!(out.status.code(), Some(1));
    let text = std::fs::read(PIPELINE).unwrap();
    for (i, cut) in [0, 1, 50, 400, 1234, 3000, text.len() - 20].into_iter().enumerate() {
        let p = d.path().join(format!("g{i}.msml.xml"));
        std::fs::write(&p, &text[..cut.min(text.len())]).unwrap();
        let out = msml(&["check", p.to_str().unwrap()]);
        assert_eq!(out.status.code(), Some(1), "cut {cut}");
        assert!(!String::from_utf8_lossy(&out.stderr).contains("panicked"));
    }
    let p = d.path().join("bin.msml.xml");
    std::fs::write(&p, [0u8, 159, 146, 150, b'<', b'&', 255]).unwrap();
    let out = msml(&["check", p.to_str().unwrap()]);
    assert_eq!(out.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&out.stderr).contains("E001"));
}

#[test]
fn alphabet_list_and_show() {
    let out = msml(&[
        "alphabet",
        "list",
        "--format",
        "json",
        "--no-embedded-alphabet",
        "--alphabet",
        "tests/broken/alphabet",
    ]);
    assert_eq!(out.status.code(), Some(0));
    let j = json_of(&out);
    let names: Vec<&str> = j["entries"].as_array().unwrap().iter().map(|e| e["name"].as_str().unwrap()).collect();
    assert_eq!(names, ["TestFilter", "TestImageConsumer", "TestSource", "TestVtuConsumer"]);
    assert_eq!(j["entries"][2]["implemented"], false);
    let out = msml(&[
        "alphabet",
        "show",
        "TestSource",
        "--format",
        "json",
        "--no-embedded-alphabet",
        "--alphabet",
        "tests/broken/alphabet",
    ]);
    let j = json_of(&out);
    assert_eq!(j["outputs"][0]["physical"], "VTK");
    assert_eq!(j["parameters"][2]["default"], "3");
    // The embedded alphabet carries our element definitions, with the type defects fixed.
    let out = msml(&["alphabet", "show", "linearElasticMaterial", "--format", "json"]);
    let j = json_of(&out);
    assert_eq!(j["category"], "material");
    let ym = j["parameters"].as_array().unwrap().iter().find(|p| p["name"] == "youngModulus").unwrap();
    assert_eq!(ym["physical"], "float");
    assert_eq!(msml(&["alphabet", "show", "corotatedElasticMaterial"]).status.code().map(|c| c <= 1), Some(true));
    let out = msml(&["alphabet", "show", "TestSorce", "--no-embedded-alphabet", "--alphabet", "tests/broken/alphabet"]);
    assert_eq!(out.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&out.stderr).contains("did you mean `TestSource`"));
}

#[test]
fn exporters_lists_registrations() {
    let out = msml(&["exporters", "--format", "json"]);
    assert_eq!(out.status.code(), Some(0));
    let j = json_of(&out);
    assert!(j["exporters"].is_array());
}

#[test]
fn graph_of_the_shared_pipeline_shows_converter_and_exporter() {
    let out = msml(&["graph", PIPELINE]);
    assert_eq!(out.status.code(), Some(0), "{}", String::from_utf8_lossy(&out.stderr));
    let dot = String::from_utf8(out.stdout).unwrap();
    assert!(dot.contains("label=\"converter_1\\nConvertVTKToVTU (VTK → VTU)\""), "{dot}");
    assert!(dot.contains("shape=doubleoctagon"), "{dot}");
    // 13 data edges between tasks and input files, 7 scene references into the exporter.
    assert_eq!(dot.matches(" -> ").count(), 20, "{dot}");
    let mut child = Command::new("dot")
        .arg("-Tsvg")
        .stdin(std::process::Stdio::piped())
        .stdout(std::process::Stdio::null())
        .spawn()
        .expect("`dot` (Graphviz) is needed for this test; apt-get install graphviz");
    use std::io::Write;
    child.stdin.take().unwrap().write_all(dot.as_bytes()).unwrap();
    assert!(child.wait().unwrap().success(), "dot rejected the pipeline graph");
}
