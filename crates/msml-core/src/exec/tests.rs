//! Scheduler, cache and streaming tests on hand-built plans with test operators registered in this test binary.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::sync::atomic::Ordering;
use std::sync::Mutex;
use std::time::Duration;

use crate::exec::RunOutcome;

use crate::exec::{dry_run, run_plan, DryRunStatus, QuietObserver, RunObserver, RunOptions, RunReport};
use crate::exporter::{ExportContext, Exporter, FeatureSet};
use crate::manifest::{Manifest, TaskEntry, TaskStatus};
use crate::operator::{Operator, OperatorError, TaskContext};
use crate::plan::{Binding, Piece, Plan, PlannedTask, Span, TaskKind};
use crate::scene::{Environment, MeshDecl, Scene, SceneElement, SceneObject, SolverSettings};
use crate::stream::SeriesWriter;
use crate::value::Value;

fn sleep_param(ctx: &TaskContext<'_>) -> Result<(), OperatorError> {
    let ms = ctx.param_i64_or("sleep_ms", 0)?;
    let end = std::time::Instant::now() + Duration::from_millis(ms.max(0) as u64);
    while std::time::Instant::now() < end {
        ctx.check_cancelled()?;
        std::thread::sleep(Duration::from_millis(5));
    }
    Ok(())
}

/// Writes its `text` parameter (plus the content of an optional `src` input) to output `out`.
#[derive(Default)]
struct TestWrite;
impl Operator for TestWrite {
    fn run(&self, ctx: &mut TaskContext<'_>) -> Result<(), OperatorError> {
        sleep_param(ctx)?;
        let mut text = ctx.param_str("text")?.to_string();
        if let Some(Value::File(p)) = ctx.input_opt("src") {
            text = format!("{}{}", std::fs::read_to_string(p).map_err(|e| OperatorError::file(p, e))?, text);
        }
        let p = ctx.output_path("out")?;
        std::fs::write(&p, text).map_err(|e| OperatorError::file(&p, e))?;
        ctx.set_output("len", Value::Int(std::fs::metadata(&p).map(|m| m.len() as i64).unwrap_or(0)));
        Ok(())
    }
}
crate::register_operator!("TestWrite", "1", TestWrite);

/// Writes half of its output, then fails.
#[derive(Default)]
struct TestFail;
impl Operator for TestFail {
    fn run(&self, ctx: &mut TaskContext<'_>) -> Result<(), OperatorError> {
        let p = ctx.output_path("out")?;
        std::fs::write(&p, "partial").map_err(|e| OperatorError::file(&p, e))?;
        Err(OperatorError::domain(msml_diag::codes::E901, "deliberate failure"))
    }
}
crate::register_operator!("TestFail", "1", TestFail);

/// Streams `steps` step files into the `.pvd` of output `series`, sleeping `sleep_ms` between steps.
#[derive(Default)]
struct TestProducer;
impl Operator for TestProducer {
    fn run(&self, ctx: &mut TaskContext<'_>) -> Result<(), OperatorError> {
        let steps = ctx.param_i64("steps")?;
        let ms = ctx.param_i64_or("sleep_ms", 0)? as u64;
        let index = ctx.final_output_path("series").expect("series target").to_path_buf();
        let mut w = SeriesWriter::create(&index)?;
        ctx.announce_stream("series", Value::File(index.clone()));
        for k in 0..steps {
            ctx.check_cancelled()?;
            std::thread::sleep(Duration::from_millis(ms));
            w.add_step(k as f64, &format!("step_{k}.txt"), |p| {
                std::fs::write(p, format!("{k}\n")).map_err(|e| OperatorError::file(p, e))
            })?;
        }
        w.finish()?;
        Ok(())
    }
}
crate::register_operator!("TestProducer", "1", TestProducer);

/// Consumes a series as it appears: writes the step contents in order, plus the time of the first step seen.
#[derive(Default)]
struct TestConsumer;
impl Operator for TestConsumer {
    fn run(&self, ctx: &mut TaskContext<'_>) -> Result<(), OperatorError> {
        let mut acc = String::new();
        for step in ctx.watch_series("series")? {
            let step = step?;
            acc.push_str(&std::fs::read_to_string(&step).map_err(|e| OperatorError::file(&step, e))?);
        }
        let p = ctx.output_path("out")?;
        std::fs::write(&p, acc).map_err(|e| OperatorError::file(&p, e))?;
        Ok(())
    }
}
crate::register_operator!("TestConsumer", "1", TestConsumer, &["series"]);

/// Exporter writing the mesh path stem and a material parameter of its scene.
#[derive(Default)]
struct TestExporter;
impl Exporter for TestExporter {
    fn export(&self, ctx: &mut ExportContext<'_>) -> Result<(), OperatorError> {
        let o = &ctx.scene.objects[0];
        let mesh = match &o.mesh.as_ref().unwrap().mesh {
            Value::File(p) => std::fs::read_to_string(p).map_err(|e| OperatorError::file(p, e))?,
            v => return Err(OperatorError::domain(msml_diag::codes::E901, format!("mesh is {v:?}"))),
        };
        let e = &o.outputs[0].params["youngModulus"];
        let p = ctx.task.side_file(&format!("{}_scene.txt", ctx.namebase))?;
        std::fs::write(&p, format!("{mesh}|{e:?}|{}", ctx.environment.steps.len()))
            .map_err(|e| OperatorError::file(&p, e))?;
        let fin = ctx.task.out_dir().join(format!("{}_scene.txt", ctx.namebase));
        ctx.task.set_output("disp", Value::Series(vec![fin]));
        Ok(())
    }
}
inventory::submit! {
    crate::exporter::ExporterRegistration {
        name: "testexp",
        aliases: &[],
        version: "1",
        description: "test exporter",
        features: FeatureSet::default,
        make: || Box::new(TestExporter),
        default: false,
        extension_prefix: None,
    }
}

/// Panics, or (with `forget`) returns Ok without setting its value output.
#[derive(Default)]
struct TestBuggy;
impl Operator for TestBuggy {
    fn run(&self, ctx: &mut TaskContext<'_>) -> Result<(), OperatorError> {
        if ctx.param_bool_or("forget", false)? {
            return Ok(());
        }
        let p = ctx.output_path("out")?;
        std::fs::write(&p, "x").map_err(|e| OperatorError::file(&p, e))?;
        panic!("index out of bounds");
    }
}
crate::register_operator!("TestBuggy", "1", TestBuggy);

fn s(v: &str) -> Binding {
    Binding::Const(Value::Str(v.into()))
}
fn int(v: i64) -> Binding {
    Binding::Const(Value::Int(v))
}
fn r(task: usize, port: &str) -> Binding {
    Binding::Ref { task, port: port.into() }
}

fn task(
    id: &str,
    op: &str,
    inputs: Vec<(&str, Binding)>,
    params: Vec<(&str, Binding)>,
    out: Option<&str>,
) -> PlannedTask {
    let mut deps: Vec<usize> = inputs
        .iter()
        .chain(params.iter())
        .flat_map(|(_, b)| crate::exec::resolve::binding_refs(b).into_iter().map(|(d, _)| d))
        .collect();
    deps.sort();
    deps.dedup();
    let mut outputs = Vec::new();
    let mut file_outputs = BTreeMap::new();
    match op {
        "TestWrite" => {
            outputs = vec!["out".to_string(), "len".to_string()];
            file_outputs.insert("out".to_string(), PathBuf::from(out.unwrap()));
        }
        "TestBuggy" => {
            outputs = vec!["out".to_string(), "len".to_string()];
            file_outputs.insert("out".to_string(), PathBuf::from(out.unwrap()));
        }
        "TestFail" | "TestConsumer" => {
            outputs = vec!["out".to_string()];
            file_outputs.insert("out".to_string(), PathBuf::from(out.unwrap()));
        }
        "TestProducer" => {
            outputs = vec!["series".to_string()];
            file_outputs.insert("series".to_string(), PathBuf::from(out.unwrap()));
        }
        _ => {}
    }
    PlannedTask {
        id: id.into(),
        operator: op.into(),
        kind: TaskKind::Operator,
        inputs: inputs.into_iter().map(|(k, b)| (k.to_string(), b)).collect(),
        params: params.into_iter().map(|(k, b)| (k.to_string(), b)).collect(),
        file_outputs,
        outputs,
        deps,
        span: Span::default(),
    }
}

fn environment() -> Environment {
    Environment {
        solver: SolverSettings {
            linear_solver: "iterativeCG".into(),
            preconditioner: "SGAUSS_SEIDEL".into(),
            processing_unit: "CPU".into(),
            time_integration: "dynamicImplicitEuler".into(),
            damping_rayleigh_mass: 0.0,
            damping_rayleigh_stiffness: 0.2,
            mass: "lumped".into(),
            num_parallel_processes: None,
            extra: BTreeMap::new(),
            span: Span::default(),
        },
        steps: Vec::new(),
    }
}

fn plan(tasks: Vec<PlannedTask>) -> Plan {
    Plan {
        file: "test.msml.xml".into(),
        base_dir: ".".into(),
        namebase: "test".into(),
        tasks,
        scene: None,
        environment: environment(),
        exporter: None,
    }
}

/// a → b → c, and an independent d.
fn chain(text_a: &str, text_d: &str) -> Plan {
    plan(vec![
        task("a", "TestWrite", vec![], vec![("text", s(text_a))], Some("a.txt")),
        task("b", "TestWrite", vec![("src", r(0, "out"))], vec![("text", s("+b"))], Some("sub/b.txt")),
        task("c", "TestWrite", vec![("src", r(1, "out"))], vec![("text", s("+c"))], Some("c.txt")),
        task("d", "TestWrite", vec![], vec![("text", s(text_d))], Some("d.txt")),
    ])
}

fn run(plan: &Plan, out: &Path, jobs: usize) -> RunReport {
    let mut o = RunOptions::new(out);
    o.jobs = jobs;
    run_plan(plan, &o, &QuietObserver).unwrap()
}

fn statuses(m: &Manifest) -> Vec<(String, TaskStatus)> {
    m.tasks.iter().map(|t| (t.id.clone(), t.status)).collect()
}

fn st(v: &[(&str, TaskStatus)]) -> Vec<(String, TaskStatus)> {
    v.iter().map(|(a, b)| (a.to_string(), *b)).collect()
}

fn no_temporaries(dir: &Path) -> bool {
    walk(dir).iter().all(|p| !p.to_string_lossy().contains(".msml-tmp"))
}
fn walk(dir: &Path) -> Vec<PathBuf> {
    let mut v = Vec::new();
    for e in std::fs::read_dir(dir).unwrap().flatten() {
        let p = e.path();
        if p.is_dir() {
            v.extend(walk(&p));
        }
        v.push(p);
    }
    v
}

use TaskStatus::{Cached, Failed, Ran, Skipped};

#[test]
fn rerun_is_cached_and_a_change_reruns_exactly_downstream() {
    let out = tempfile::tempdir().unwrap();
    let r1 = run(&chain("A", "D"), out.path(), 2);
    assert_eq!(r1.outcome(), RunOutcome::Succeeded);
    assert_eq!(statuses(&r1.manifest), st(&[("a", Ran), ("b", Ran), ("c", Ran), ("d", Ran)]));
    assert_eq!(std::fs::read_to_string(out.path().join("c.txt")).unwrap(), "A+b+c");
    // The manifest on disk is the one returned.
    assert_eq!(Manifest::read(&out.path().join("manifest.json")).unwrap(), r1.manifest);

    let r2 = run(&chain("A", "D"), out.path(), 2);
    assert_eq!(statuses(&r2.manifest), st(&[("a", Cached), ("b", Cached), ("c", Cached), ("d", Cached)]));
    // Same keys and input digests as the first run.
    for (t1, t2) in r1.manifest.tasks.iter().zip(&r2.manifest.tasks) {
        assert_eq!(t1.cache_key, t2.cache_key);
        assert_eq!(t1.inputs, t2.inputs);
        assert_eq!(t1.outputs, t2.outputs);
    }

    let r3 = run(&chain("A2", "D"), out.path(), 2);
    assert_eq!(statuses(&r3.manifest), st(&[("a", Ran), ("b", Ran), ("c", Ran), ("d", Cached)]));
    assert_eq!(std::fs::read_to_string(out.path().join("c.txt")).unwrap(), "A2+b+c");
    assert_ne!(r3.manifest.task("b").unwrap().inputs["src"], r1.manifest.task("b").unwrap().inputs["src"]);

    // Back to the first parameter value: everything comes from the cache again, outputs restored byte-exactly.
    let r4 = run(&chain("A", "D"), out.path(), 1);
    assert_eq!(statuses(&r4.manifest), st(&[("a", Cached), ("b", Cached), ("c", Cached), ("d", Cached)]));
    assert_eq!(std::fs::read_to_string(out.path().join("c.txt")).unwrap(), "A+b+c");
    assert_eq!(std::fs::read_to_string(out.path().join("sub/b.txt")).unwrap(), "A+b");
    assert!(no_temporaries(out.path()));
}

#[test]
fn content_addressing_stops_at_identical_outputs() {
    let out = tempfile::tempdir().unwrap();
    let p = |ignored: i64| {
        plan(vec![
            task("a", "TestWrite", vec![], vec![("text", s("A")), ("sleep_ms", int(ignored))], Some("a.txt")),
            task("b", "TestWrite", vec![("src", r(0, "out"))], vec![("text", s("+b"))], Some("b.txt")),
        ])
    };
    run(&p(0), out.path(), 1);
    // sleep_ms changes a's key but not its bytes: a reruns, b stays cached.
    let r = run(&p(1), out.path(), 1);
    assert_eq!(statuses(&r.manifest), st(&[("a", Ran), ("b", Cached)]));
}

#[test]
fn a_modified_or_deleted_output_is_repaired() {
    let out = tempfile::tempdir().unwrap();
    run(&chain("A", "D"), out.path(), 1);
    std::fs::remove_file(out.path().join("c.txt")).unwrap();
    let r = run(&chain("A", "D"), out.path(), 1);
    // Restored from the object store: still a cache hit, file back.
    assert_eq!(r.count(Cached), 4);
    assert_eq!(std::fs::read_to_string(out.path().join("c.txt")).unwrap(), "A+b+c");
    // With the object store emptied, a deleted output means a rerun of that task only.
    std::fs::remove_dir_all(out.path().join(".msml-cache/objects")).unwrap();
    std::fs::create_dir(out.path().join(".msml-cache/objects")).unwrap();
    std::fs::remove_file(out.path().join("c.txt")).unwrap();
    let r = run(&chain("A", "D"), out.path(), 1);
    assert_eq!(statuses(&r.manifest), st(&[("a", Cached), ("b", Cached), ("c", Ran), ("d", Cached)]));
}

#[test]
fn force_reruns_everything() {
    let out = tempfile::tempdir().unwrap();
    run(&chain("A", "D"), out.path(), 2);
    let mut o = RunOptions::new(out.path());
    o.force = true;
    let r = run_plan(&chain("A", "D"), &o, &QuietObserver).unwrap();
    assert_eq!(r.count(Ran), 4);
    assert!(r.manifest.forced);
}

#[test]
fn independent_tasks_overlap_with_two_jobs_and_not_with_one() {
    let p = plan(vec![
        task("x", "TestWrite", vec![], vec![("text", s("x")), ("sleep_ms", int(300))], Some("x.txt")),
        task("y", "TestWrite", vec![], vec![("text", s("y")), ("sleep_ms", int(300))], Some("y.txt")),
    ]);
    let out = tempfile::tempdir().unwrap();
    let r = run(&p, out.path(), 2);
    let (x, y) = (r.manifest.task("x").unwrap(), r.manifest.task("y").unwrap());
    assert!(x.start.unwrap() < y.end.unwrap() && y.start.unwrap() < x.end.unwrap(), "{x:?} {y:?}");
    assert!(x.seconds >= 0.3 && y.seconds >= 0.3);
    let out1 = tempfile::tempdir().unwrap();
    let r = run(&p, out1.path(), 1);
    let (x, y) = (r.manifest.task("x").unwrap(), r.manifest.task("y").unwrap());
    assert!(x.end.unwrap() <= y.start.unwrap(), "jobs=1 must serialise: {x:?} {y:?}");
}

#[test]
fn failure_stops_downstream_only_and_leaves_no_partial_file() {
    let out = tempfile::tempdir().unwrap();
    let p = plan(vec![
        task("f", "TestFail", vec![], vec![], Some("f.txt")),
        task("g", "TestWrite", vec![("src", r(0, "out"))], vec![("text", s("g"))], Some("g.txt")),
        task("h", "TestWrite", vec![], vec![("text", s("h")), ("sleep_ms", int(50))], Some("h.txt")),
    ]);
    let rep = run(&p, out.path(), 2);
    assert_eq!(rep.outcome(), RunOutcome::TaskFailed);
    assert_eq!(statuses(&rep.manifest), st(&[("f", Failed), ("g", Skipped), ("h", Ran)]));
    assert_eq!(rep.failures(), vec![("f", "E901: deliberate failure")]);
    assert_eq!(rep.manifest.task("g").unwrap().error.as_deref(), Some("upstream task `f` failed"));
    assert_eq!(rep.manifest.status, "failed");
    assert!(!out.path().join("f.txt").exists());
    assert!(!out.path().join("g.txt").exists());
    assert!(no_temporaries(out.path()));
    // The finished result stays cached.
    let rep = run(&p, out.path(), 2);
    assert_eq!(rep.manifest.task("h").unwrap().status, Cached);
}

#[test]
fn unknown_operator_and_missing_input_fail_the_task() {
    let out = tempfile::tempdir().unwrap();
    let mut t = task("u", "NoSuchOperator", vec![], vec![], None);
    t.outputs = vec!["x".into()];
    let p = plan(vec![
        t,
        task(
            "m",
            "TestWrite",
            vec![("src", Binding::Const(Value::File(out.path().join("nope.txt"))))],
            vec![("text", s("m"))],
            Some("m.txt"),
        ),
    ]);
    let rep = run(&p, out.path(), 1);
    assert_eq!(statuses(&rep.manifest), st(&[("u", Failed), ("m", Failed)]));
    assert!(rep.manifest.tasks[0].error.as_ref().unwrap().contains("E341"));
    assert!(rep.manifest.tasks[1].error.as_ref().unwrap().contains("nope.txt"), "{:?}", rep.manifest.tasks[1].error);
}

#[test]
fn a_target_that_is_not_a_file_inside_the_output_folder_is_refused() {
    let out = tempfile::tempdir().unwrap();
    std::fs::write(out.path().join("keep.txt"), "precious").unwrap();
    for bad in ["", ".", "../x.txt", "/abs.txt"] {
        let p = plan(vec![task("a", "TestWrite", vec![], vec![("text", s("A"))], Some(bad))]);
        let rep = run(&p, out.path(), 1);
        assert_eq!(rep.outcome(), RunOutcome::TaskFailed, "{bad:?}");
        assert!(rep.manifest.tasks[0].error.as_ref().unwrap().starts_with("E343"), "{bad:?}");
        assert_eq!(std::fs::read_to_string(out.path().join("keep.txt")).unwrap(), "precious");
    }
}

#[test]
fn panics_and_missing_outputs_fail_the_task_cleanly() {
    let out = tempfile::tempdir().unwrap();
    let p = plan(vec![
        task("p", "TestBuggy", vec![], vec![], Some("p.txt")),
        task("m", "TestBuggy", vec![], vec![("forget", Binding::Const(Value::Bool(true)))], Some("m.txt")),
        task("w", "TestWrite", vec![], vec![("text", s("w"))], Some("w.txt")),
    ]);
    let rep = run(&p, out.path(), 2);
    assert_eq!(statuses(&rep.manifest), st(&[("p", Failed), ("m", Failed), ("w", Ran)]));
    assert_eq!(rep.manifest.tasks[0].error.as_deref(), Some("E349: operator panicked: index out of bounds"));
    assert!(rep.manifest.tasks[1].error.as_ref().unwrap().starts_with("E344: output `out` was not written"));
    assert!(!out.path().join("p.txt").exists());
    assert!(no_temporaries(out.path()));
    // Nothing of a failed task is cached.
    let rep = run(&p, out.path(), 2);
    assert_eq!(statuses(&rep.manifest), st(&[("p", Failed), ("m", Failed), ("w", Cached)]));
}

#[test]
fn converters_are_keyed_and_reported_as_converters() {
    let out = tempfile::tempdir().unwrap();
    let mut conv = task(
        "converter_1",
        "TestWrite",
        vec![("src", r(0, "out"))],
        vec![("text", s("!"))],
        Some("a_auto_converted.txt"),
    );
    conv.kind = TaskKind::Converter { from: "VTK".into(), to: "VTU".into() };
    let p = plan(vec![task("a", "TestWrite", vec![], vec![("text", s("A"))], Some("a.txt")), conv]);
    let rep = run(&p, out.path(), 1);
    let c = rep.manifest.task("converter_1").unwrap();
    assert_eq!((c.kind.as_str(), c.status), ("converter", Ran));
    assert_eq!(c.converter, Some(crate::manifest::ConverterTypes { from: "VTK".into(), to: "VTU".into() }));
    assert_eq!(std::fs::read_to_string(out.path().join("a_auto_converted.txt")).unwrap(), "A!");
    // Same operator as a plain task: a different key (the node kind and the types are part of it).
    let mut plain = p.clone();
    plain.tasks[1].kind = TaskKind::Operator;
    let out2 = tempfile::tempdir().unwrap();
    let rep2 = run(&plain, out2.path(), 1);
    assert_ne!(rep2.manifest.tasks[1].cache_key, c.cache_key);
}

#[test]
fn interpolation_renders_file_stems_and_numbers() {
    let out = tempfile::tempdir().unwrap();
    let p = plan(vec![
        task("a", "TestWrite", vec![], vec![("text", s("A"))], Some("mesh.vtk")),
        task(
            "b",
            "TestWrite",
            vec![],
            vec![(
                "text",
                Binding::Interp(vec![
                    Piece::Ref { task: 0, port: "out".into() },
                    Piece::Text("_".into()),
                    Piece::Ref { task: 0, port: "len".into() },
                ]),
            )],
            Some("b.txt"),
        ),
    ]);
    let rep = run(&p, out.path(), 1);
    assert_eq!(rep.outcome(), RunOutcome::Succeeded, "{:?}", rep.failures());
    assert_eq!(std::fs::read_to_string(out.path().join("b.txt")).unwrap(), "mesh_1");
}

#[derive(Default)]
struct Recorder(Mutex<Vec<String>>);
impl RunObserver for Recorder {
    fn task_finished(&self, _i: usize, e: &TaskEntry, _log: &[String]) {
        self.0.lock().unwrap().push(e.id.clone());
    }
}

#[test]
fn finished_reports_come_in_plan_order() {
    // The first task is the slowest; the others finish earlier but are reported after it.
    let p = plan(vec![
        task("slow", "TestWrite", vec![], vec![("text", s("1")), ("sleep_ms", int(200))], Some("1.txt")),
        task("fast1", "TestWrite", vec![], vec![("text", s("2"))], Some("2.txt")),
        task("fast2", "TestWrite", vec![], vec![("text", s("3"))], Some("3.txt")),
    ]);
    let out = tempfile::tempdir().unwrap();
    let rec = Recorder::default();
    let mut o = RunOptions::new(out.path());
    o.jobs = 3;
    let rep = run_plan(&p, &o, &rec).unwrap();
    assert!(rep.manifest.task("fast2").unwrap().end < rep.manifest.task("slow").unwrap().end);
    assert_eq!(*rec.0.lock().unwrap(), vec!["slow", "fast1", "fast2"]);
}

#[test]
fn cancellation_skips_pending_and_removes_staged_files() {
    let out = tempfile::tempdir().unwrap();
    let p = plan(vec![
        task("long", "TestWrite", vec![], vec![("text", s("L")), ("sleep_ms", int(5000))], Some("long.txt")),
        task("after", "TestWrite", vec![("src", r(0, "out"))], vec![("text", s("x"))], Some("after.txt")),
    ]);
    let o = RunOptions::new(out.path());
    let cancel = o.cancel.clone();
    let t = std::thread::spawn(move || {
        std::thread::sleep(Duration::from_millis(150));
        cancel.store(true, Ordering::SeqCst);
    });
    let t0 = std::time::Instant::now();
    let rep = run_plan(&p, &o, &QuietObserver).unwrap();
    t.join().unwrap();
    assert!(t0.elapsed() < Duration::from_secs(3), "the running task must notice the cancel flag");
    assert_eq!(rep.outcome(), RunOutcome::Cancelled);
    assert_eq!(rep.manifest.status, "cancelled");
    assert_eq!(statuses(&rep.manifest), st(&[("long", Failed), ("after", Skipped)]));
    assert_eq!(rep.manifest.tasks[0].error.as_deref(), Some("cancelled"));
    assert!(!out.path().join("long.txt").exists());
    assert!(no_temporaries(out.path()));
}

#[test]
fn streaming_consumer_starts_before_the_producer_ends() {
    let out = tempfile::tempdir().unwrap();
    let p = plan(vec![
        task("sim", "TestProducer", vec![], vec![("steps", int(5)), ("sleep_ms", int(60))], Some("sim/sim.pvd")),
        task("post", "TestConsumer", vec![("series", r(0, "series"))], vec![], Some("post.txt")),
    ]);
    let rep = run(&p, out.path(), 2);
    assert_eq!(rep.outcome(), RunOutcome::Succeeded, "{:?}", rep.failures());
    let (sim, post) = (rep.manifest.task("sim").unwrap(), rep.manifest.task("post").unwrap());
    assert!(post.start.unwrap() < sim.end.unwrap(), "consumer must start while the producer streams");
    assert!(post.streamed && !sim.streamed);
    assert!(post.end.unwrap() >= sim.end.unwrap());
    assert_eq!(std::fs::read_to_string(out.path().join("post.txt")).unwrap(), "0\n1\n2\n3\n4\n");
    assert!(out.path().join("sim/sim.pvd.complete").exists());
    // Rerun: both cached (the consumer's key was computed from the producer's final output).
    let rep2 = run(&p, out.path(), 2);
    assert_eq!(statuses(&rep2.manifest), st(&[("sim", Cached), ("post", Cached)]));
    assert_eq!(rep.manifest.task("post").unwrap().cache_key, rep2.manifest.task("post").unwrap().cache_key);
    // With one job there is no slot for the consumer: it runs after the producer, same result.
    let out1 = tempfile::tempdir().unwrap();
    let rep1 = run(&p, out1.path(), 1);
    assert_eq!(rep1.outcome(), RunOutcome::Succeeded);
    assert_eq!(std::fs::read_to_string(out1.path().join("post.txt")).unwrap(), "0\n1\n2\n3\n4\n");
    assert_eq!(rep1.manifest.task("post").unwrap().cache_key, rep.manifest.task("post").unwrap().cache_key);
}

#[test]
fn dry_run_predicts_cache_hits() {
    let out = tempfile::tempdir().unwrap();
    let o = RunOptions::new(out.path());
    let d = dry_run(&chain("A", "D"), &o);
    assert!(d.iter().all(|e| matches!(e.status, DryRunStatus::WouldRun | DryRunStatus::AfterUpstream)));
    assert_eq!(d[1].status, DryRunStatus::AfterUpstream);
    assert!(!out.path().join(".msml-cache").exists(), "a dry run writes nothing");
    run(&chain("A", "D"), out.path(), 2);
    let d = dry_run(&chain("A", "D"), &o);
    assert!(d.iter().all(|e| e.status == DryRunStatus::Cached), "{d:?}");
    let d = dry_run(&chain("A", "D2"), &o);
    let got: Vec<_> = d.iter().map(|e| e.status.clone()).collect();
    assert_eq!(got, vec![DryRunStatus::Cached, DryRunStatus::Cached, DryRunStatus::Cached, DryRunStatus::WouldRun]);
}

#[test]
fn exporter_receives_the_resolved_scene() {
    let out = tempfile::tempdir().unwrap();
    let mut p = plan(vec![task("m", "TestWrite", vec![], vec![("text", s("MESH"))], Some("mesh.vtu"))]);
    let elem = |e: i64| SceneElement {
        tag: "displacement".into(),
        id: "disp".into(),
        params: [("youngModulus".to_string(), int(e))].into(),
        span: Span::default(),
    };
    let scene = |e| Scene {
        objects: vec![SceneObject {
            id: "valve".into(),
            mesh: Some(MeshDecl {
                kind: "linearTet".into(),
                id: "vm".into(),
                mesh: r(0, "out"),
                span: Span::default(),
            }),
            sets: vec![],
            regions: vec![],
            constraints: vec![],
            outputs: vec![elem(e)],
            span: Span::default(),
        }],
    };
    p.scene = Some(scene(3000));
    p.exporter = Some("testexp".into());
    p.tasks.push(PlannedTask {
        id: "testexp".into(),
        operator: "testexp".into(),
        kind: TaskKind::Exporter,
        inputs: BTreeMap::new(),
        params: BTreeMap::new(),
        file_outputs: BTreeMap::new(),
        outputs: vec!["disp".into()],
        deps: vec![0],
        span: Span::default(),
    });
    let rep = run(&p, out.path(), 2);
    assert_eq!(rep.outcome(), RunOutcome::Succeeded, "{:?}", rep.failures());
    assert_eq!(std::fs::read_to_string(out.path().join("test_scene.txt")).unwrap(), "MESH|Int(3000)|0");
    assert_eq!(rep.manifest.task("testexp").unwrap().outputs["disp"], serde_json::json!(["test_scene.txt"]));
    assert_eq!(rep.manifest.task("testexp").unwrap().kind, "exporter");
    let rep = run(&p, out.path(), 2);
    assert_eq!(rep.count(Cached), 2);
    // A scene parameter is part of the exporter's key.
    p.scene = Some(scene(2350));
    let rep = run(&p, out.path(), 2);
    assert_eq!(statuses(&rep.manifest), st(&[("m", Cached), ("testexp", Ran)]));
}

#[test]
fn one_run_per_output_folder() {
    let out = tempfile::tempdir().unwrap();
    let lock = out.path().join(".msml-lock");
    std::fs::write(&lock, std::process::id().to_string()).unwrap();
    let err = run_plan(&chain("A", "D"), &RunOptions::new(out.path()), &QuietObserver).unwrap_err();
    assert!(matches!(err, crate::exec::ExecError::Busy { pid, .. } if pid == std::process::id()), "{err}");
    assert!(!out.path().join("manifest.json").exists());
    // A lock left by a process that no longer exists is taken over, and released after the run.
    std::fs::write(&lock, "4000000000").unwrap();
    let rep = run_plan(&chain("A", "D"), &RunOptions::new(out.path()), &QuietObserver).unwrap();
    assert_eq!(rep.outcome(), RunOutcome::Succeeded);
    assert!(!lock.exists());
}

#[test]
fn two_output_folders_share_one_cache() {
    let cache = tempfile::tempdir().unwrap();
    let (o1, o2) = (tempfile::tempdir().unwrap(), tempfile::tempdir().unwrap());
    let opts = |out: &Path| {
        let mut o = RunOptions::new(out);
        o.cache_dir = Some(cache.path().to_path_buf());
        o
    };
    let r1 = run_plan(&chain("A", "D"), &opts(o1.path()), &QuietObserver).unwrap();
    assert_eq!(r1.count(Ran), 4);
    // Same workflow into a second folder: nothing runs, files are materialised from the shared objects.
    let r2 = run_plan(&chain("A", "D2"), &opts(o2.path()), &QuietObserver).unwrap();
    assert_eq!(statuses(&r2.manifest), st(&[("a", Cached), ("b", Cached), ("c", Cached), ("d", Ran)]));
    assert_eq!(std::fs::read_to_string(o2.path().join("c.txt")).unwrap(), "A+b+c");
    assert_eq!(std::fs::read_to_string(o2.path().join("d.txt")).unwrap(), "D2");
}
