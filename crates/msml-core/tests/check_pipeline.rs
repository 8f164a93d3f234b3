//! The front end on the shared MVR pipeline: linking, converters, target naming, scene, environment, exporter
//! features, implemented-ness (injected and from the registry), strict mode, `--set`, cycles, robustness.

use std::path::{Path, PathBuf};

use msml_core::check::{check, CheckOptions};
use msml_core::exporter::{ExportContext, Exporter, ExporterRegistration, FeatureSet};
use msml_core::plan::{Binding, TaskKind};
use msml_core::{OperatorError, Value};

const SHARED: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/../../../shared/msml-format");

struct NoExport;
impl Exporter for NoExport {
    fn export(&self, _: &mut ExportContext<'_>) -> Result<(), OperatorError> {
        Ok(())
    }
}

// Supports everything the pipeline needs.
msml_core::inventory::submit! {
    ExporterRegistration {
        name: "testexp",
        aliases: &["testexp-alias"],
        version: "0",
        description: "test exporter supporting the MVR pipeline",
        features: || FeatureSet {
            element_tags: &["displacement", "materialID", "linearElasticMaterial", "mass", "mvGeometryConstraint",
                "displacedPointsConstraint", "surfacePressure", "pointwiseForceConstraint"],
            linear_solvers: &["iterativeCG"],
            preconditioners: &["SymmetricGaussSeidel"],
            processing_units: &["CPU"],
            time_integrations: &["dynamicImplicitNewmark"],
            structural: &[],
        },
        make: || Box::new(NoExport),
        default: false,
        extension_prefix: None,
    }
}

// The evolved HiFlow3 declaration of the original tool (docs §4), in its own vocabulary.
msml_core::inventory::submit! {
    ExporterRegistration {
        name: "evolved",
        aliases: &[],
        version: "0",
        description: "the original evolved HiFlow3 feature set",
        features: || FeatureSet {
            element_tags: &["displacement", "fixedConstraint", "linearElasticMaterial", "mass"],
            linear_solvers: &["iterativeCG", "GMRES"],
            preconditioners: &["None", "Jacobi", "GaussSeidel", "SymmetricGaussSeidel"],
            processing_units: &["CPU", "GPU"],
            time_integrations: &["dynamicImplicitNewmark"],
            structural: &["sets_nodes", "sets_elements", "sets_surfaces"],
        },
        make: || Box::new(NoExport),
        default: false,
        extension_prefix: None,
    }
}

msml_core::register_converter!("VTK", "VTU", "ConvertVTKToVTU");

#[derive(Default)]
struct Dummy;
impl msml_core::Operator for Dummy {
    fn run(&self, _: &mut msml_core::TaskContext<'_>) -> Result<(), OperatorError> {
        Ok(())
    }
}
msml_core::register_operator!("TestOnlyOperatorWithoutAlphabet", "1", Dummy);

/// The shared alphabet without the duplicate `corotatedElastic.xml`.
fn alphabet() -> Vec<(String, String)> {
    let mut v = Vec::new();
    for e in std::fs::read_dir(format!("{SHARED}/alphabet")).unwrap() {
        let p = e.unwrap().path();
        let name = p.file_name().unwrap().to_string_lossy().into_owned();
        if name != "corotatedElastic.xml" {
            v.push((name, std::fs::read_to_string(&p).unwrap()));
        }
    }
    v
}

fn pipeline() -> PathBuf {
    PathBuf::from(format!("{SHARED}/mitralvalvePreprocessingPipeline.msml.xml"))
}

fn opts(file: &Path) -> CheckOptions {
    CheckOptions {
        file: file.to_path_buf(),
        embedded_alphabet: alphabet(),
        exporter: Some("testexp".into()),
        is_implemented: Some(Box::new(|_| true)),
        ..Default::default()
    }
}

fn errors(o: &msml_core::CheckOutcome) -> Vec<(&'static str, u32, u32)> {
    o.diagnostics
        .iter()
        .filter(|d| d.is_error())
        .map(|d| (d.code, d.span.as_ref().map_or(0, |s| s.line), d.span.as_ref().map_or(0, |s| s.column)))
        .collect()
}

#[test]
fn shared_pipeline_links_into_a_plan() {
    let out = check(&opts(&pipeline()));
    assert_eq!(errors(&out), vec![], "{:#?}", out.diagnostics);
    let plan = out.plan.unwrap();
    let ids: Vec<&str> = plan.tasks.iter().map(|t| t.id.as_str()).collect();
    assert_eq!(
        ids,
        [
            "aSurfaceToVoxelsOperator",
            "aVoxelToContourOperator",
            "aVolumeMesher",
            "aVtuToHf3inpIncMVmatIDsProducer",
            "anMvGeometryAnalyzer",
            "converter_1",
            "aBCdataForMVRsimProducer",
            "aBCdataForMVRsimExtender",
            "testexp",
        ]
    );
    // Every reference points backwards (the plan invariant).
    for (i, t) in plan.tasks.iter().enumerate() {
        assert!(t.deps.iter().all(|&d| d < i), "{} depends forward", t.id);
    }
    // One converter VTK → VTU shared by both consumers of the CGAL mesh.
    let conv = &plan.tasks[5];
    assert_eq!(conv.kind, TaskKind::Converter { from: "VTK".into(), to: "VTU".into() });
    assert_eq!(conv.inputs["VTKMesh"], Binding::Ref { task: 2, port: "mesh".into() });
    assert_eq!(conv.file_outputs["VTKMeshAscii"], PathBuf::from("mvVolumeMesh3D_CGAL_auto_converted.vtu"));
    assert_eq!(plan.tasks[6].inputs["volumeMesh"], Binding::Ref { task: 5, port: "VTKMeshAscii".into() });
    assert_eq!(plan.tasks[7].inputs["volumeMesh"], Binding::Ref { task: 5, port: "VTKMeshAscii".into() });
    // The vtu-to-inp producer accepts the .vtk directly (declared `vtk`).
    assert_eq!(plan.tasks[3].inputs["volume"], Binding::Ref { task: 2, port: "mesh".into() });
    // Target naming: explicit value, declared default, generated.
    assert_eq!(plan.tasks[0].file_outputs["image"], PathBuf::from("mvImage.vti"));
    assert_eq!(plan.tasks[1].file_outputs["targetsurface"], PathBuf::from("mvVolumeSurface.vtk"));
    assert_eq!(plan.tasks[3].file_outputs["inpMeshFile"], PathBuf::from("hf3inpMeshFile.inp"));
    assert_eq!(plan.tasks[3].params["outputFilename"], Binding::Const(Value::Str("hf3inpMeshFile.inp".into())));
    // BC producers: the target names a side file (no file output to pair with) and keeps its default.
    assert_eq!(plan.tasks[6].params["outputFilename"], Binding::Const(Value::Str("dbcdata.xml".into())));
    assert!(plan.tasks[6].file_outputs.is_empty());
    // Constants converted strictly, defaults applied.
    assert_eq!(plan.tasks[0].params["accuracy_level"], Binding::Const(Value::Float(10.0)));
    assert_eq!(plan.tasks[2].params["preserveFeatures"], Binding::Const(Value::Bool(false)));
    assert_eq!(plan.tasks[1].params["isoValue"], Binding::Const(Value::Float(90.0)));
    // Variables are absolute, relative to the file's folder.
    let Binding::Const(Value::File(seg)) = &plan.tasks[0].inputs["surfaceMesh"] else { panic!() };
    assert!(seg.is_absolute() && seg.ends_with("msml-format/../data/mitral/P0067/segmentation.vtp"), "{seg:?}");
    // The exporter depends on everything the scene references.
    let exp = &plan.tasks[8];
    assert_eq!(exp.kind, TaskKind::Exporter);
    assert_eq!(exp.deps, vec![3, 4, 6, 7]);
    assert_eq!(exp.outputs, vec!["mitralvalve_disp".to_string()]);
    assert_eq!(plan.exporter.as_deref(), Some("testexp"));
    // Scene and environment.
    let scene = plan.scene.unwrap();
    let obj = &scene.objects[0];
    assert_eq!(obj.mesh.as_ref().unwrap().mesh, Binding::Ref { task: 3, port: "inpMeshFile".into() });
    assert_eq!(obj.constraints[0].for_step, "initial_def_implantation_1");
    let mat = &obj.regions[0].elements;
    assert_eq!((mat[0].id.as_str(), mat[1].id.as_str(), mat[2].id.as_str()), ("id1", "id2", "id3"));
    assert_eq!(mat[1].params["youngModulus"], Binding::Const(Value::Int(2350)));
    assert_eq!(mat[1].params["poissonRatio"], Binding::Const(Value::Float(0.488)));
    assert_eq!(obj.constraints[0].elements[0].params["mvGeometry"], Binding::Ref { task: 4, port: "geometry".into() });
    let env = &plan.environment;
    assert_eq!(env.solver.linear_solver, "CG");
    assert_eq!(env.solver.num_parallel_processes, Some(0));
    assert_eq!(env.solver.damping_rayleigh_mass, 0.5);
    assert_eq!(env.solver.extra["hf3_chanceOfContactBoolean"], "1");
    assert_eq!(env.steps[0].dt, 0.05);
    assert_eq!(env.steps[0].iterations, 400);
    assert_eq!(env.steps[0].output_every, 5);
    assert_eq!(plan.namebase, "mitralvalvePreprocessingPipeline.msml");
    // Advisory warnings the docs ask for: region indices bound to material ids, `mass@name`, image → mesh.
    let w: Vec<(&str, u32)> = out.diagnostics.iter().map(|d| (d.code, d.span.as_ref().unwrap().line)).collect();
    assert!(w.contains(&("W030", 23)) && w.contains(&("W035", 28)) && w.contains(&("W030", 78)), "{w:?}");
}

#[test]
fn output_deterministic() {
    let a = format!("{:?}", check(&opts(&pipeline())).plan.unwrap());
    let b = format!("{:?}", check(&opts(&pipeline())).plan.unwrap());
    assert_eq!(a, b);
}

#[test]
fn evolved_hiflow3_features_lack_exactly_five_elements() {
    let mut o = opts(&pipeline());
    o.exporter = Some("evolved".into());
    let out = check(&o);
    assert!(out.plan.is_none());
    let e: Vec<(&str, u32, String)> = out
        .diagnostics
        .iter()
        .filter(|d| d.is_error())
        .map(|d| (d.code, d.span.as_ref().unwrap().line, d.message.clone()))
        .collect();
    // CG, SGAUSS_SEIDEL and Newmark are supported once aliases are normalised; five element tags are not.
    assert_eq!(e.len(), 5, "{e:#?}");
    let lines: Vec<u32> = e.iter().map(|x| x.1).collect();
    assert_eq!(lines, vec![24, 34, 38, 44, 47]);
    assert!(e.iter().all(|x| x.0 == "E063"));
    assert!(e[0].2.contains("materialID") && e[1].2.contains("mvGeometryConstraint"));
}

#[test]
fn exporter_alias_and_unknown_exporter() {
    let mut o = opts(&pipeline());
    o.exporter = Some("testexp-alias".into());
    assert_eq!(check(&o).plan.unwrap().exporter.as_deref(), Some("testexp"));
    o.exporter = Some("sofa".into());
    let out = check(&o);
    assert_eq!(errors(&out), vec![("E062", 1, 1)]);
    assert!(out.diagnostics.iter().any(|d| d.help.as_deref().is_some_and(|h| h.contains("testexp"))));
}

#[test]
fn implemented_check_is_injectable() {
    let mut o = opts(&pipeline());
    o.is_implemented = Some(Box::new(|n| n != "vtkMarchingCube"));
    let out = check(&o);
    assert_eq!(errors(&out), vec![("E060", 78, 9)]);
    // With the registry: only the test operator is registered, so every pipeline operator (and the converter)
    // is reported, and the registered operator without an alphabet entry is a warning.
    o.is_implemented = None;
    let out = check(&o);
    let e60 = out.diagnostics.iter().filter(|d| d.code == "E060").count();
    assert_eq!(e60, 8, "7 tasks + the converter");
    assert!(out.diagnostics.iter().any(|d| d.code == "W061" && d.message.contains("TestOnlyOperatorWithoutAlphabet")));
}

#[test]
fn strict_promotes_logical_mismatches() {
    let mut o = opts(&pipeline());
    o.strict = true;
    let out = check(&o);
    assert!(out.plan.is_none());
    let e = errors(&out);
    assert!(e.contains(&("E033", 78, 62)), "{e:?}");
    assert!(e.contains(&("E035", 28, 27)), "{e:?}");
    assert!(!out.diagnostics.iter().any(|d| d.code == "W030"));
}

#[test]
fn set_overrides_variables_and_task_parameters() {
    let mut o = opts(&pipeline());
    // Input files are checked before anything runs: the override names another real surface (the ring's).
    let other = pipeline().parent().unwrap().join("../data/mitral/P0067/ring_physio2_34.vtp");
    o.sets = vec![
        ("input_mv_surf_mesh".into(), other.display().to_string()),
        ("aVoxelToContourOperator.isoValue".into(), "300".into()),
    ];
    let plan = check(&o).plan.unwrap();
    assert_eq!(plan.tasks[0].inputs["surfaceMesh"], Binding::Const(Value::File(other)));
    assert_eq!(plan.tasks[1].params["isoValue"], Binding::Const(Value::Float(300.0)));
    o.sets = vec![("input_mv_surf_mesj".into(), "x".into()), ("nosuchtask.x".into(), "1".into())];
    let out = check(&o);
    let e: Vec<_> = out.diagnostics.iter().filter(|d| d.is_error()).collect();
    assert_eq!(e.len(), 2);
    assert!(e.iter().all(|d| d.code == "E080"));
    assert!(e.iter().any(|d| d.help.as_deref().is_some_and(|h| h.contains("input_mv_surf_mesh"))));
    o.sets = vec![("aVoxelToContourOperator.isoValue".into(), "high".into())];
    let out = check(&o);
    assert_eq!(out.diagnostics.iter().filter(|d| d.is_error()).map(|d| d.code).collect::<Vec<_>>(), vec!["E031"]);
}

fn write(dir: &Path, name: &str, body: &str) -> PathBuf {
    let p = dir.join(name);
    std::fs::write(&p, body).unwrap();
    p
}

#[test]
fn cycles_are_printed() {
    let d = tempfile::tempdir().unwrap();
    let f = write(
        d.path(),
        "c.msml.xml",
        r#"<msml:msml xmlns:msml="http://sfb125.de/msml"><workflow>
<vtkMarchingCube id="a" image="${c}" isoValue="1"/>
<vtkMarchingCube id="b" image="${a}" isoValue="1"/>
<vtkMarchingCube id="c" image="${b}" isoValue="1"/>
<vtkMarchingCube id="free" image="${free}" isoValue="1"/>
</workflow></msml:msml>"#,
    );
    let out = check(&opts(&f));
    let cyc: Vec<_> = out.diagnostics.iter().filter(|d| d.code == "E040").map(|d| d.message.clone()).collect();
    assert_eq!(cyc.len(), 2, "{cyc:?}");
    assert!(cyc.contains(&"cycle in the workflow: a -> b -> c -> a".to_string()), "{cyc:?}");
    assert!(cyc.contains(&"cycle in the workflow: free -> free".to_string()), "{cyc:?}");
}

#[test]
fn post_processing_consumes_scene_output_after_the_exporter() {
    let src = std::fs::read_to_string(pipeline()).unwrap().replace(
        "</workflow>",
        r#"<vonMisesStressComputation_mvrPostProcessingAnalytics id="vm" path_to_sim_results="${mitralvalve_disp}"/></workflow>"#,
    );
    // The copy lives elsewhere: its input files are named absolutely (they are checked before anything runs).
    let data = pipeline().parent().unwrap().join("../data/");
    let src = src.replace("\"../data/", &format!("\"{}", data.display()));
    let d = tempfile::tempdir().unwrap();
    let f = write(d.path(), "p.msml.xml", &src);
    let out = check(&opts(&f));
    assert_eq!(errors(&out), vec![], "{:#?}", out.diagnostics);
    let plan = out.plan.unwrap();
    let x = plan.tasks.iter().position(|t| t.kind == TaskKind::Exporter).unwrap();
    let vm = plan.tasks.iter().position(|t| t.id == "vm").unwrap();
    assert!(x < vm);
    assert_eq!(plan.tasks[vm].inputs["path_to_sim_results"], Binding::Ref { task: x, port: "mitralvalve_disp".into() });
}

#[test]
fn no_panic_on_truncated_or_garbage_input() {
    let src = std::fs::read(pipeline()).unwrap();
    let d = tempfile::tempdir().unwrap();
    let mut failures = 0;
    for cut in (0..src.len()).step_by(97) {
        let p = d.path().join("t.msml.xml");
        std::fs::write(&p, &src[..cut]).unwrap();
        let out = check(&opts(&p));
        if out.plan.is_none() {
            failures += 1;
            assert!(out.diagnostics.iter().any(|d| d.is_error()));
        }
    }
    assert!(failures > 0);
    // Pseudo-random bytes (deterministic LCG), and bytes spliced into the middle of the file.
    let mut x: u64 = 0x9E3779B97F4A7C15;
    for round in 0..40 {
        let mut bytes = src.clone();
        for _ in 0..(round + 1) * 3 {
            x = x.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
            let i = (x >> 33) as usize % bytes.len();
            bytes[i] = b"<>\"'&${}./= \xff"[(x >> 20) as usize % 13];
        }
        let p = d.path().join("g.msml.xml");
        std::fs::write(&p, &bytes).unwrap();
        let _ = check(&opts(&p));
    }
    let out = check(&opts(Path::new("/nonexistent/file.msml.xml")));
    assert_eq!(out.diagnostics[0].code, "E001");
}
