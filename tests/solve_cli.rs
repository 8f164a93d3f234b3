//! `msml solve` on the P0067 reference scenario, from the CLI: the shared CGAL mesh labelled by our
//! `vtuToHf3inpIncMVmatIDsProducer` (itself run through `msml run`), the reference `bcdata.xml`, and the reference
//! `hf3_scene.xml` with only its mesh and BC file names replaced — 400 Newmark steps, Δt = 0.05 s, contact 17/18 on.
#![cfg(not(debug_assertions))]

mod common;

use std::path::{Path, PathBuf};
use std::process::Command;

const ROOT: &str = env!("CARGO_MANIFEST_DIR");

fn shared(rel: &str) -> PathBuf {
    Path::new(ROOT).join("../shared").join(rel)
}

#[test]
fn msml_solve_runs_the_p0067_reference_scenario() {
    let dir = tempfile::tempdir().unwrap();
    let workflow = dir.path().join("label.msml.xml");
    std::fs::write(
        &workflow,
        format!(
            r#"<msml:msml xmlns:msml="http://sfb125.de/msml">
    <workflow>
        <vtuToHf3inpIncMVmatIDsProducer id="label" volume="{}" surface="{}" outputFilename="p0067.inp"/>
    </workflow>
</msml:msml>"#,
            shared("data/mitral/P0067/msml-reference/mvVolumeMesh3D_CGAL.vtk").display(),
            shared("data/mitral/P0067/segmentation.vtp").display()
        ),
    )
    .unwrap();
    let out = dir.path().join("scenario");
    let o = Command::new(env!("CARGO_BIN_EXE_msml"))
        .args(["run", workflow.to_str().unwrap(), "-o", out.to_str().unwrap()])
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert!(out.join("p0067.inp").exists());
    let reference = shared("data/mitral/P0067/msml-reference");
    std::fs::copy(reference.join("bcdata.xml"), out.join("bcdata.xml")).unwrap();
    let (mut scene, warnings) = msml_hiflow3::scene::Hf3Scene::read(&reference.join("hf3_scene.xml")).unwrap();
    eprintln!("reference scene warnings: {warnings:?}");
    assert_eq!((scene.max_time_step_its, scene.vis_per_x_ts), (400, 5));
    assert!(scene.chance_of_contact);
    scene.mesh_filename = "p0067.inp".into();
    scene.bc_data_filename = "bcdata.xml".into();
    let scene_path = out.join("p0067_hf3.xml");
    std::fs::write(&scene_path, scene.to_xml()).unwrap();

    let o = Command::new(env!("CARGO_BIN_EXE_msml")).arg("solve").arg(&scene_path).output().unwrap();
    let (stdout, stderr) = (String::from_utf8_lossy(&o.stdout), String::from_utf8_lossy(&o.stderr));
    assert!(o.status.success(), "{stderr}");
    // The summary line names the step count and a single factorisation (K_eff reused for all 400 steps).
    let summary =
        stdout.lines().find(|l| l.contains("steps in")).unwrap_or_else(|| panic!("no summary line:\n{stdout}{stderr}"));
    assert!(summary.contains("400 steps") && summary.contains("(1 factorisations"), "{summary}");
    let bcdata = msml_hiflow3::bcdata::BcData::read(&out.join("bcdata.xml")).unwrap();
    common::check_solved_series(&scene_path, &bcdata);
}
