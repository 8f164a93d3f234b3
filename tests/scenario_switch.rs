//! The documented workflow switch `--set scenario=legacy|closure` (issue 12) on the original MVR workflow file,
//! and the closure chain on another patient by changing only `input_mv_surf_mesh` and `input_mv_ring`.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

use serde_json::Value as Json;

const ROOT: &str = env!("CARGO_MANIFEST_DIR");

fn original() -> PathBuf {
    Path::new(ROOT).join("../shared/msml-format/mitralvalvePreprocessingPipeline.msml.xml")
}

fn msml(dir: &Path, args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_msml")).current_dir(dir).args(args).output().unwrap()
}

fn text(o: &Output) -> String {
    format!("{}\n{}", String::from_utf8_lossy(&o.stdout), String::from_utf8_lossy(&o.stderr))
}

fn dry_run(dir: &Path, extra: &[&str]) -> (Output, Option<Json>) {
    let f = original();
    let mut args = vec!["run", f.to_str().unwrap(), "--dry-run", "--format", "json"];
    args.extend_from_slice(extra);
    let o = msml(dir, &args);
    let j = serde_json::from_slice(&o.stdout).ok();
    (o, j)
}

fn operators(j: &Json) -> Vec<(String, String)> {
    j["tasks"]
        .as_array()
        .unwrap()
        .iter()
        .map(|t| (t["id"].as_str().unwrap().to_string(), t["operator"].as_str().unwrap().to_string()))
        .collect()
}

#[test]
fn legacy_is_the_default_and_closure_switches_the_chain() {
    let dir = tempfile::tempdir().unwrap();
    let (o, plain) = dry_run(dir.path(), &[]);
    let plain = plain.unwrap_or_else(|| panic!("{}", text(&o)));
    let (o, legacy) = dry_run(dir.path(), &["--set", "scenario=legacy"]);
    let legacy = legacy.unwrap_or_else(|| panic!("{}", text(&o)));
    // The same plan task for task (same ids, operators, dependencies, cache status): the HiFlow3 export of the
    // legacy meaning is the one the original-file tests check key for key.
    assert_eq!(plain, legacy);
    let ops = operators(&plain);
    assert!(ops.iter().any(|(_, op)| op == "mvrBCdataProducer") && !ops.iter().any(|(_, op)| op == "MitralClosure"));

    let (o, closure) = dry_run(dir.path(), &["--set", "scenario=closure"]);
    assert!(o.status.success(), "{}", text(&o));
    let closure = closure.unwrap();
    let ops = operators(&closure);
    for want in
        ["ExtrudeLeafletShell", "mvrAnnulusRingBC", "mvrChordaeCables", "MitralClosure", "RenderClosure", "MvrReport"]
    {
        assert!(ops.iter().any(|(_, op)| op == want), "{want} missing: {ops:?}");
    }
    assert!(!ops.iter().any(|(_, op)| op == "mvrBCdataProducer"), "{ops:?}");
    assert!(closure["file"].as_str().unwrap().ends_with("mitralvalvePreprocessingPipeline.closure.msml.xml"));
    assert!(closure["out_dir"].as_str().unwrap().ends_with("out_mitralvalvePreprocessingPipeline.closure"));
    // `check` knows the switch too; an unknown scenario is a usage error naming the choices.
    let f = original();
    let o = msml(dir.path(), &["check", f.to_str().unwrap(), "--set", "scenario=closure"]);
    assert!(o.status.success(), "{}", text(&o));
    let o = msml(dir.path(), &["check", f.to_str().unwrap(), "--set", "scenario=systole"]);
    assert_eq!(o.status.code(), Some(64), "{}", text(&o));
    assert!(text(&o).contains("`legacy`") && text(&o).contains("`closure`"), "{}", text(&o));
    // A file without the MVR inputs cannot switch.
    let scene = Path::new(ROOT).join("scenes/mvr_synthetic.msml.xml");
    let o = msml(dir.path(), &["run", scene.to_str().unwrap(), "--dry-run", "--set", "scenario=closure"]);
    assert_eq!(o.status.code(), Some(64), "{}", text(&o));
    assert!(text(&o).contains("input_mv_surf_mesh"), "{}", text(&o));
}

/// The original workflow file, switched to the closure chain, on another valve (the embedded synthetic one) by
/// changing only the two inputs: it runs to the peak pressure and its provenance names the new inputs only.
#[test]
fn closure_on_another_patient_by_changing_only_the_inputs() {
    let dir = tempfile::tempdir().unwrap();
    let patient = dir.path().join("patient.msml.xml");
    std::fs::write(
        &patient,
        r#"<msml:msml xmlns:msml="http://sfb125.de/msml">
    <workflow>
        <SyntheticMitralValve id="aValve" surfaceFilename="valve.vtp" resolution="2" radialSegments="6"/>
        <SyntheticAnnuloplastyRing id="aRing" size="30" ringFilename="ring.vtp"/>
    </workflow>
</msml:msml>
"#,
    )
    .unwrap();
    let data = dir.path().join("data");
    let o = msml(dir.path(), &["run", patient.to_str().unwrap(), "-o", data.to_str().unwrap()]);
    assert!(o.status.success(), "{}", text(&o));
    let (seg, ring) = (data.join("valve.vtp"), data.join("ring.vtp"));
    let out = dir.path().join("out");
    let f = original();
    let o = msml(
        dir.path(),
        &[
            "run",
            f.to_str().unwrap(),
            "-o",
            out.to_str().unwrap(),
            "--set",
            "scenario=closure",
            "--set",
            &format!("input_mv_surf_mesh={}", seg.display()),
            "--set",
            &format!("input_mv_ring={}", ring.display()),
        ],
    );
    assert!(o.status.success(), "{}", text(&o));
    let s: Json = serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    assert_eq!(s["closure"]["converged"], Json::Bool(true), "{}", s["closure"]);
    assert_eq!(s["closure"]["peak_pressure_kpa"].as_f64(), Some(16.0));
    let inputs: Vec<&str> =
        s["provenance"]["inputs"].as_array().unwrap().iter().map(|i| i["path"].as_str().unwrap()).collect();
    assert!(
        inputs.iter().any(|p| p.ends_with("valve.vtp")) && inputs.iter().any(|p| p.ends_with("ring.vtp")),
        "{inputs:?}"
    );
    assert!(!inputs.iter().any(|p| p.contains("P0067")), "{inputs:?}");
}
