//! Real pictures from a real simulation: solve the shared P0067 reference mesh with the reference BC data for a
//! short run, post-process it with `vonMisesStressComputation_mvrPostProcessingAnalytics`, render it with
//! `RenderValve` and write the report with `MvrReport`.
//!
//! `cargo run --release -p msml-post --example p0067_pictures -- OUT_DIR [STEPS [CHORDAE_PULL_STRENGTH]]`
//! (reads `../shared/data/mitral/P0067/msml-reference`; nothing is copied into the repository).

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use msml_core::operator::SilentReporter;
use msml_core::{Operator, TaskContext, Value};

fn run_op(
    op: &dyn Operator,
    task: &str,
    out: &Path,
    inputs: BTreeMap<String, Value>,
    params: BTreeMap<String, Value>,
    targets: BTreeMap<String, PathBuf>,
) -> BTreeMap<String, Value> {
    let rep = SilentReporter;
    let mut ctx = TaskContext::new(task, &inputs, &params, &targets, out, &rep);
    op.run(&mut ctx).unwrap_or_else(|e| panic!("{task}: {e}"));
    let (outputs, staged) = ctx.finish();
    for (tmp, fin) in staged {
        std::fs::rename(&tmp, &fin).unwrap_or_else(|e| panic!("{}: {e}", tmp.display()));
    }
    outputs
}

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let out = PathBuf::from(args.get(1).cloned().unwrap_or_else(|| "p0067_pictures".into()));
    let steps: u32 = args.get(2).and_then(|s| s.parse().ok()).unwrap_or(20);
    let reference = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../../shared/data/mitral/P0067/msml-reference");
    std::fs::create_dir_all(out.join("sim")).unwrap();
    let sim = out.join("sim");
    for (link, target) in [("mesh.inp", "mvVolumeMesh3D_hf3inp_apr10.inp"), ("bc.xml", "bcdata.xml")] {
        let l = sim.join(link);
        let _ = std::fs::remove_file(&l);
        std::os::unix::fs::symlink(reference.join(target).canonicalize().unwrap(), &l).unwrap();
    }
    let (mut scene, _) = msml_hiflow3::scene::Hf3Scene::read(&reference.join("hf3_scene.xml")).unwrap();
    scene.mesh_filename = "mesh.inp".into();
    scene.bc_data_filename = "bc.xml".into();
    scene.output_path_and_prefix = "hf3_elastsim_".into();
    scene.max_time_step_its = steps;
    scene.vis_per_x_ts = (steps / 10).max(1);
    // Optional third argument: ChordaePullStrength. The reference 120 applies the chordae as point forces that
    // pull single nodes far out of the valve in a linear model; 0 shows the ring's effect alone.
    if let Some(c) = args.get(3).and_then(|s| s.parse().ok()) {
        scene.chordae_pull_strength = c;
    }
    let bc = msml_hiflow3::bcdata::BcData::read(&sim.join("bc.xml")).unwrap();
    let mut progress = |_: usize, _: usize| {};
    let mut log = |s: &str| eprintln!("solve: {s}");
    let cancelled = || false;
    let t0 = std::time::Instant::now();
    let outcome = msml_hiflow3::solve::solve(
        &scene,
        &bc,
        &sim,
        &mut msml_hiflow3::solve::SolveHooks { progress: &mut progress, log: &mut log, cancelled: &cancelled },
    )
    .unwrap();
    eprintln!(
        "solved {} steps in {:.1} s, final contact area {:.2} mm2",
        outcome.steps,
        t0.elapsed().as_secs_f64(),
        outcome.final_contact_area
    );

    let vm = msml_post::ops::VonMisesStressComputation;
    let mut inputs = BTreeMap::new();
    inputs.insert("path_to_sim_results".to_string(), Value::File(outcome.index.clone()));
    let targets: BTreeMap<String, PathBuf> = [
        ("mvMeshDeformedWithVonMisesStressData".to_string(), out.join("vonMises_last.vtu")),
        ("stressSeries".to_string(), out.join("vonMises.pvd")),
    ]
    .into_iter()
    .collect();
    run_op(&vm, "vonMises", &out, inputs, BTreeMap::new(), targets);

    let mut inputs = BTreeMap::new();
    inputs.insert("stressSeries".to_string(), Value::File(out.join("vonMises.pvd")));
    let targets: BTreeMap<String, PathBuf> = [
        ("atrialView".to_string(), out.join("render_atrial.png")),
        ("sideView".to_string(), out.join("render_side.png")),
        ("timePlot".to_string(), out.join("render_timeplot.png")),
    ]
    .into_iter()
    .collect();
    let mut params = BTreeMap::new();
    // The P0067 atrial axis (annulus LSQ-plane normal, docs/mvr.md) is ≈ +z.
    params.insert("valveAxis".to_string(), Value::ListF(vec![0.0, 0.0, 1.0]));
    run_op(&msml_post::ops::RenderValve, "render", &out, inputs, params, targets);

    // The report: landmarks from the annotated segmentation, no analytics record (that is mvGeometryAnalytics').
    let seg = reference.join("../segmentation.vtp");
    let mut inputs = BTreeMap::new();
    inputs.insert("stressSeries".to_string(), Value::File(out.join("vonMises.pvd")));
    for (port, f) in
        [("atrialView", "render_atrial.png"), ("sideView", "render_side.png"), ("timePlot", "render_timeplot.png")]
    {
        inputs.insert(port.to_string(), Value::File(out.join(f)));
    }
    let analytics = out.join("analytics.json");
    std::fs::write(&analytics, "{}").unwrap();
    inputs.insert("annulusMetrics".to_string(), Value::File(analytics));
    inputs.insert("segmentation".to_string(), Value::File(seg));
    run_op(&msml_post::ops::MvrReport, "report", &out, inputs, BTreeMap::new(), BTreeMap::new());
    eprintln!("pictures and report in {}", out.display());
}
