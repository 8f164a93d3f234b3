//! The `hiflow3`/`mitral` exporter on the shared MVR pipeline (`mitralvalvePreprocessingPipeline.msml.xml`) with the
//! reference BC values: the written scene must be key-for-key the reference `hf3_scene.xml` with equal values where
//! the original is deterministic, and the BC file must re-read to the reference points and vectors.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use msml_core::exporter::{find_exporter, ExportContext};
use msml_core::operator::{SilentReporter, TaskContext};
use msml_core::plan::Span;
use msml_core::scene::{
    ConstraintGroup, Environment, MaterialRegion, MeshDecl, Scene, SceneElement, SceneObject, SolverSettings, Step,
};
use msml_core::{OperatorError, Value};
use msml_hiflow3::bcdata::BcData;
use msml_hiflow3::scene::Hf3Scene;

const NAMEBASE: &str = "mitralvalvePreprocessingPipeline.msml";
const MESH_NAME: &str = "aVtuToHf3inpIncMVmatIDsProducer_inpMeshFile.inp";

fn reference(name: &str) -> PathBuf {
    Path::new(concat!(env!("CARGO_MANIFEST_DIR"), "/../../../shared/data/mitral/P0067/msml-reference")).join(name)
}

fn span() -> Span {
    Span { file: PathBuf::from("mitralvalvePreprocessingPipeline.msml.xml"), line: 1, column: 1 }
}

fn element(tag: &str, params: &[(&str, Value)]) -> SceneElement<Value> {
    SceneElement {
        tag: tag.into(),
        id: format!("{tag}1"),
        params: params.iter().map(|(k, v)| (k.to_string(), v.clone())).collect(),
        span: span(),
    }
}

fn flat(v: &[([f64; 3], [f64; 3])], vector: bool) -> Value {
    Value::ListF(v.iter().flat_map(|pv| if vector { pv.1 } else { pv.0 }).collect())
}

/// The `mvGeometry` value: `midPtTop` and `annulusRadius` of `mvGeometryInfo.txt`.
fn mv_geometry() -> Vec<f64> {
    let text = std::fs::read_to_string(reference("mvGeometryInfo.txt")).unwrap();
    let nums: Vec<f64> = text
        .split(|c: char| !(c.is_ascii_digit() || c == '.' || c == '-' || c == 'e'))
        .filter(|t| !t.is_empty() && t.parse::<f64>().is_ok())
        .map(|t| t.parse().unwrap())
        .collect();
    assert_eq!(nums.len(), 4, "{text}");
    nums
}

/// The scene of the shared pipeline file, with the reference BC values and `mesh` as the producer's `.inp`.
fn pipeline_scene(mesh: &Path, bc: &BcData) -> Scene<Value> {
    let constraints = vec![
        element("mvGeometryConstraint", &[("mvGeometry", Value::ListF(mv_geometry()))]),
        element(
            "displacedPointsConstraint",
            &[("points", flat(&bc.displaced, false)), ("displacements", flat(&bc.displaced, true))],
        ),
        element("surfacePressure", &[("indices", Value::ListI(vec![0])), ("pressure", Value::Float(0.0))]),
        element("pointwiseForceConstraint", &[("points", flat(&bc.forces, false)), ("forces", flat(&bc.forces, true))]),
    ];
    Scene {
        objects: vec![SceneObject {
            id: "mitralvalve".into(),
            mesh: Some(MeshDecl {
                kind: "linearTet".into(),
                id: "mvVolMesh".into(),
                mesh: Value::File(mesh.to_path_buf()),
                span: span(),
            }),
            sets: Vec::new(),
            regions: vec![MaterialRegion {
                id: "mvMaterial".into(),
                indices: Some(Value::ListI(vec![10])),
                elements: vec![
                    element("materialID", &[("matID", Value::Int(10))]),
                    element(
                        "linearElasticMaterial",
                        &[("youngModulus", Value::Int(2350)), ("poissonRatio", Value::Float(0.488))],
                    ),
                    element("mass", &[("name", Value::Str("stdMass".into())), ("massDensity", Value::Float(1.0))]),
                ],
                span: span(),
            }],
            constraints: vec![ConstraintGroup {
                name: "bodyConstraint".into(),
                for_step: "initial_def_implantation_1".into(),
                elements: constraints,
                span: span(),
            }],
            outputs: vec![element("displacement", &[("timestep", Value::Int(1))])]
                .into_iter()
                .map(|mut e| {
                    e.id = "mitralvalve_disp".into();
                    e
                })
                .collect(),
            span: span(),
        }],
    }
}

fn pipeline_environment() -> Environment {
    let mut extra = BTreeMap::new();
    extra.insert("hf3_chanceOfContactBoolean".to_string(), "1".to_string());
    Environment {
        solver: SolverSettings {
            linear_solver: "CG".into(),
            preconditioner: "SGAUSS_SEIDEL".into(),
            processing_unit: "CPU".into(),
            time_integration: "Newmark".into(),
            damping_rayleigh_mass: 0.5,
            damping_rayleigh_stiffness: 0.5,
            mass: "lumped".into(),
            num_parallel_processes: Some(0),
            extra,
            span: span(),
        },
        steps: vec![Step {
            name: "initial_def_implantation_1".into(),
            dt: 0.05,
            iterations: 400,
            gravity: [0.0, 0.0, -9.81],
            output_every: 5,
            span: span(),
        }],
    }
}

struct Exported {
    dir: tempfile::TempDir,
    outputs: BTreeMap<String, Value>,
}

/// Run the exporter `name` through a task context, then rename the staged files as the scheduler does.
fn export(
    name: &str,
    scene: &Scene<Value>,
    env: &Environment,
    dir: tempfile::TempDir,
) -> Result<Exported, OperatorError> {
    let reg = find_exporter(name).unwrap_or_else(|| panic!("exporter `{name}` is registered"));
    let (inputs, params, targets) = (BTreeMap::new(), BTreeMap::new(), BTreeMap::new());
    let task = TaskContext::new("exporter", &inputs, &params, &targets, dir.path(), &SilentReporter);
    let mut ctx = ExportContext { scene, environment: env, namebase: NAMEBASE, task };
    (reg.make)().export(&mut ctx)?;
    let (outputs, staged) = ctx.task.finish();
    for (tmp, fin) in staged {
        std::fs::rename(&tmp, &fin).unwrap_or_else(|e| panic!("{} → {}: {e}", tmp.display(), fin.display()));
    }
    Ok(Exported { dir, outputs })
}

/// A fresh output folder holding the producer's `.inp` (here: the reference mesh) under its pipeline name.
fn out_dir_with_mesh() -> (tempfile::TempDir, PathBuf) {
    let dir = tempfile::tempdir().unwrap();
    let mesh = dir.path().join(MESH_NAME);
    std::fs::copy(reference("mvVolumeMesh3D_hf3inp_apr10.inp"), &mesh).unwrap();
    (dir, mesh)
}

fn reference_bc() -> BcData {
    BcData::read(&reference("bcdata.xml")).unwrap()
}

fn domain_code(e: OperatorError) -> &'static str {
    match e {
        OperatorError::Domain { code, .. } => code.as_str(),
        other => panic!("expected a coded domain error, got {other:?}"),
    }
}

#[test]
fn pipeline_scene_matches_the_reference_key_for_key() {
    let bc = reference_bc();
    let (dir, mesh) = out_dir_with_mesh();
    let ex = export("mitral", &pipeline_scene(&mesh, &bc), &pipeline_environment(), dir).unwrap();
    let scene_path = ex.dir.path().join(format!("{NAMEBASE}_mitralvalve_hf3.xml"));
    let written = std::fs::read_to_string(&scene_path).unwrap();
    let original = std::fs::read_to_string(reference("hf3_scene.xml")).unwrap();
    assert_eq!(Hf3Scene::key_paths(&written).unwrap(), Hf3Scene::key_paths(&original).unwrap());

    let (ours, warnings) = Hf3Scene::parse(&written, "written").unwrap();
    assert!(warnings.is_empty(), "{warnings:?}");
    let (theirs, _) = Hf3Scene::parse(&original, "reference").unwrap();
    assert!((ours.lambda - 32112.4551971).abs() < 1e-6, "{}", ours.lambda);
    assert!((ours.mu - 789.650537634).abs() < 1e-6, "{}", ours.mu);
    // Every value the original wrote deterministically is equal (λ, μ differ only in printed digits).
    let mut expected = theirs.clone();
    expected.lambda = ours.lambda;
    expected.mu = ours.mu;

    // The mesh path is the producer's output inside the output folder, as in the reference.
    assert_eq!(ours, expected);
    assert_eq!(ours.bc_data_filename, format!("{NAMEBASE}_mitralvalve_initial_def_implantation_1.bc.xml"));
    assert_eq!(ours.upper_mv_center_point, Some([82.0641822815, 83.8615455627, 119.616348267]));
    assert_eq!(ours.av_annulus_ring_radius, Some(15.7251167297));
    assert_eq!((ours.delta_t, ours.max_time_step_its, ours.vis_per_x_ts), (0.05, 400, 5));
    assert_eq!(
        (ours.solver_name.as_str(), ours.preconditioner_name.as_str(), ours.method.as_str()),
        ("CG", "SGAUSS_SEIDEL", "Newmark")
    );
    assert_eq!(ours.num_para_proc_cpu, 0);
    assert!(ours.chance_of_contact && !ours.disp_dir_bcs_release);

    // BC data re-reads to the reference 0/34/16 points and vectors.
    let bc_path = ex.dir.path().join(&ours.bc_data_filename);
    let again = BcData::read(&bc_path).unwrap();
    assert_eq!((again.fixed.len(), again.displaced.len(), again.forces.len()), (0, 34, 16));
    for (a, b) in again.displaced.iter().chain(&again.forces).zip(bc.displaced.iter().chain(&bc.forces)) {
        for k in 0..3 {
            assert!((a.0[k] - b.0[k]).abs() <= 1e-12 && (a.1[k] - b.1[k]).abs() <= 1e-12, "{a:?} vs {b:?}");
        }
    }
    // Open-solver compatible: fixed notation only (no exponent) in the number lists.
    let text = std::fs::read_to_string(&bc_path).unwrap();
    for tag in ["dDPoints", "dDisplacements", "nBCPoints", "nBCForce_ScaleAndDirection"] {
        let body = text.split(&format!("<{tag}>")).nth(1).unwrap().split('<').next().unwrap();
        assert!(body.chars().all(|c| c.is_ascii_digit() || "+-.,;".contains(c)), "{tag}: {body}");
    }

    // Prepare only: the command script, no results; the scene output is an empty series.
    let script = std::fs::read_to_string(ex.dir.path().join("Hf3Esim_Command_for_Exec.sh")).unwrap();
    assert!(script.contains(&format!("msml solve {NAMEBASE}_mitralvalve_hf3.xml")), "{script}");
    assert_eq!(ex.outputs.get("mitralvalve_disp"), Some(&Value::Series(Vec::new())));
    assert!(!ex.dir.path().join("SimResults").exists());

    // Deterministic: a second export writes byte-identical files.
    let (dir2, mesh2) = out_dir_with_mesh();
    let ex2 = export("hiflow3", &pipeline_scene(&mesh2, &bc), &pipeline_environment(), dir2).unwrap();
    for name in [format!("{NAMEBASE}_mitralvalve_hf3.xml"), ours.bc_data_filename.clone()] {
        assert_eq!(
            std::fs::read(ex.dir.path().join(&name)).unwrap(),
            std::fs::read(ex2.dir.path().join(&name)).unwrap(),
            "{name}"
        );
    }
}

#[test]
fn a_group_for_another_step_gets_its_own_bc_file() {
    let bc = reference_bc();
    let (dir, mesh) = out_dir_with_mesh();
    let mut scene = pipeline_scene(&mesh, &bc);
    let pulled = vec![([70.0, 80.0, 110.0], [0.0, 0.0, 1.5]), ([71.0, 81.0, 111.0], [0.25, 0.0, 0.0])];
    scene.objects[0].constraints.push(ConstraintGroup {
        name: "heartcycle".into(),
        for_step: "subsequent_def_heartcycle_2".into(),
        elements: vec![element(
            "pointwiseForceConstraint",
            &[("points", flat(&pulled, false)), ("forces", flat(&pulled, true))],
        )],
        span: span(),
    });
    let mut env = pipeline_environment();
    env.steps.push(Step {
        name: "subsequent_def_heartcycle_2".into(),
        dt: 0.01,
        iterations: 500,
        gravity: [0.0; 3],
        output_every: 1,
        span: span(),
    });
    let ex = export("mitral", &scene, &env, dir).unwrap();
    let first =
        BcData::read(&ex.dir.path().join(format!("{NAMEBASE}_mitralvalve_initial_def_implantation_1.bc.xml"))).unwrap();
    assert_eq!((first.displaced.len(), first.forces.len()), (34, 16));
    let second =
        BcData::read(&ex.dir.path().join(format!("{NAMEBASE}_mitralvalve_subsequent_def_heartcycle_2.bc.xml")))
            .unwrap();
    assert_eq!((second.fixed.len(), second.displaced.len()), (0, 0));
    assert_eq!(second.forces, pulled);
    // Δt, steps and output rate come from the first step only; the scene references the first BC file.
    let (s, _) = Hf3Scene::read(&ex.dir.path().join(format!("{NAMEBASE}_mitralvalve_hf3.xml"))).unwrap();
    assert_eq!((s.delta_t, s.max_time_step_its, s.vis_per_x_ts), (0.05, 400, 5));
    assert!(s.bc_data_filename.ends_with("initial_def_implantation_1.bc.xml"));
}

#[test]
fn invalid_scenes_give_coded_errors() {
    let bc = reference_bc();
    // No linear elastic material.
    let (dir, mesh) = out_dir_with_mesh();
    let mut scene = pipeline_scene(&mesh, &bc);
    scene.objects[0].regions[0].elements.retain(|e| e.tag != "linearElasticMaterial");
    assert_eq!(domain_code(export("mitral", &scene, &pipeline_environment(), dir).err().unwrap()), "E707");

    // 34 points, 33 displacement vectors.
    let (dir, mesh) = out_dir_with_mesh();
    let mut scene = pipeline_scene(&mesh, &bc);
    let e = &mut scene.objects[0].constraints[0].elements[1];
    let Some(Value::ListF(d)) = e.params.get_mut("displacements") else { panic!() };
    d.truncate(33 * 3);
    assert_eq!(domain_code(export("mitral", &scene, &pipeline_environment(), dir).err().unwrap()), "E704");

    // Components not a multiple of 3.
    let (dir, mesh) = out_dir_with_mesh();
    let mut scene = pipeline_scene(&mesh, &bc);
    let e = &mut scene.objects[0].constraints[0].elements[3];
    let Some(Value::ListF(d)) = e.params.get_mut("forces") else { panic!() };
    d.pop();
    assert_eq!(domain_code(export("mitral", &scene, &pipeline_environment(), dir).err().unwrap()), "E703");

    // A non-zero surfacePressure cannot be expressed in the HiFlow3 scene.
    let (dir, mesh) = out_dir_with_mesh();
    let mut scene = pipeline_scene(&mesh, &bc);
    scene.objects[0].constraints[0].elements[2].params.insert("pressure".into(), Value::Float(2.0));
    let err = export("mitral", &scene, &pipeline_environment(), dir).err().unwrap();
    assert!(err.to_string().contains("surfacePressure"), "{err}");
    assert_eq!(domain_code(err), "E534");

    // Poisson ratio out of range.
    let (dir, mesh) = out_dir_with_mesh();
    let mut scene = pipeline_scene(&mesh, &bc);
    scene.objects[0].regions[0].elements[1].params.insert("poissonRatio".into(), Value::Float(0.5));
    assert_eq!(domain_code(export("mitral", &scene, &pipeline_environment(), dir).err().unwrap()), "E706");

    // A linear solver the exporter does not offer.
    let (dir, mesh) = out_dir_with_mesh();
    let mut env = pipeline_environment();
    env.solver.linear_solver = "GMRES".into();
    assert_eq!(domain_code(export("mitral", &pipeline_scene(&mesh, &bc), &env, dir).err().unwrap()), "E541");
}

#[test]
fn declared_features_cover_the_shared_pipeline() {
    let path = Path::new(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../../shared/msml-format/mitralvalvePreprocessingPipeline.msml.xml"
    ));
    let mut diags = Vec::new();
    let file = msml_core::model::read_file(path, &mut diags).expect("the shared pipeline parses");
    let needed = msml_core::features::needed_features(&file, &pipeline_environment());
    let names: Vec<String> = needed.iter().map(|n| n.feature.describe()).collect();
    for tag in [
        "displacement",
        "materialID",
        "linearElasticMaterial",
        "mass",
        "mvGeometryConstraint",
        "displacedPointsConstraint",
        "surfacePressure",
        "pointwiseForceConstraint",
    ] {
        assert!(names.iter().any(|n| n.contains(&format!("`{tag}`"))), "needed features {names:?} lack {tag}");
    }
    let set = msml_hiflow3::exporter::hiflow3_features();
    let missing = msml_core::features::unsupported(&needed, &set);
    assert!(missing.is_empty(), "hiflow3 lacks {:?}", missing.iter().map(|n| n.feature.describe()).collect::<Vec<_>>());
    // The alias spellings of the file are normalised on both sides.
    use msml_core::features::{normalise, supports, EnumKind, Feature};
    for (k, v) in [
        (EnumKind::LinearSolver, "CG"),
        (EnumKind::Preconditioner, "SGAUSS_SEIDEL"),
        (EnumKind::TimeIntegration, "Newmark"),
        (EnumKind::ProcessingUnit, "CPU"),
    ] {
        assert!(supports(&set, &Feature::Enum(k, normalise(k, v))), "{v}");
    }
    assert!(!supports(
        &set,
        &Feature::Enum(EnumKind::TimeIntegration, normalise(EnumKind::TimeIntegration, "dynamicImplicitEuler"))
    ));
    assert!(!supports(&set, &Feature::Enum(EnumKind::ProcessingUnit, "GPU".into())));
}

/// `msml run --solve` lifts the pipeline's prepare-only request (`numParallelProcessesOnCPU="0"`) through
/// `SolverSettings::request_solve`: the same scene then runs the in-process solver and every output id becomes the
/// result series. Short run (4 steps, output every 2) on the reference mesh with the reference BC data.
#[test]
fn request_solve_runs_the_prepare_only_pipeline_in_process() {
    let bc = reference_bc();
    let mut env = pipeline_environment();
    env.steps[0].iterations = 4;
    env.steps[0].output_every = 2;

    // As written: prepare only, empty series, a run script.
    let (dir, mesh) = out_dir_with_mesh();
    let prepared = export("mitral", &pipeline_scene(&mesh, &bc), &env, dir).unwrap();
    assert_eq!(prepared.outputs.get("mitralvalve_disp"), Some(&Value::Series(Vec::new())));
    assert!(prepared.dir.path().join("Hf3Esim_Command_for_Exec.sh").exists());

    env.solver.request_solve();
    let (dir, mesh) = out_dir_with_mesh();
    let solved = export("mitral", &pipeline_scene(&mesh, &bc), &env, dir).unwrap();
    assert!(!solved.dir.path().join("Hf3Esim_Command_for_Exec.sh").exists());
    let Some(Value::File(index)) = solved.outputs.get("mitralvalve_disp") else {
        panic!("expected the series index as output, got {:?}", solved.outputs);
    };
    let side = msml_geom::series::SeriesIndex::read(&msml_geom::series::SeriesIndex::sidecar_path(index)).unwrap();
    assert!(side.complete);
    assert_eq!(side.steps.iter().map(|s| s.step).collect::<Vec<_>>(), vec![0, 2, 4]);
    let (hf, _) = Hf3Scene::read(&solved.dir.path().join(format!("{NAMEBASE}_mitralvalve_hf3.xml"))).unwrap();
    assert_eq!(hf.num_para_proc_cpu, 1, "the in-process solve runs as one process");

    // The ring sutures follow the 1 s ramp exactly: u = (t / 1 s)·d at t = 0.1 and 0.2 s.
    let grid =
        |s: &msml_geom::series::SeriesStep| msml_geom::io::read_grid(&index.parent().unwrap().join(&s.file)).unwrap();
    let g0 = grid(&side.steps[0]);
    let fem = msml_hiflow3::solve::fem_mesh(&g0, "first result file").unwrap();
    let (sutures, _) = msml_hiflow3::solve::suture_nodes(&fem, &bc.displaced);
    assert_eq!(sutures.len(), 34);
    for s in &side.steps[1..] {
        let g = grid(s);
        let u = ["u0", "u1", "u2"].map(|k| g.point_data.get(k).unwrap());
        for &(n, d) in &sutures {
            for k in 0..3 {
                let got = u[k].values.get_f64(n);
                assert!((got - s.time * d[k]).abs() < 1e-9, "step {} node {n}: {got} vs {}", s.step, s.time * d[k]);
            }
        }
        let umax = s.max_displacement_mm.unwrap();
        assert!(umax.is_finite() && umax > 0.0, "step {}: max |u| {umax}", s.step);
    }
}
