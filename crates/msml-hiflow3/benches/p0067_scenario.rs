//! The P0067 scenario end to end through the `msml solve` code path (`solve_scene_file`): the shared CGAL mesh
//! labelled by the MVR producer (`vtuToHf3inpIncMVmatIDsProducer`: facets 17/18/20, tets 10), the reference BC
//! data, and the reference scene (400 Newmark steps, Δt = 0.05 s, contact on) with only `Mesh/Filename` and
//! `Mesh/BCdataFilename` replaced. Prints wall times, factorisations, PCG iterations, peak memory (VmHWM), the
//! contact (coaptation) area over time, the largest displacement, and checks the ring-suture hold after t = 1 s.
//!
//! Run: `cargo bench -p msml-hiflow3 --bench p0067_scenario` (optionally `-- Direct` to force the sparse
//! Cholesky solver, or `-- STEPS` to shorten the run). Results are recorded in `docs/benchmarks.md`.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::time::Instant;

use msml_core::operator::{find_operator, SilentReporter, TaskContext};
use msml_core::Value;
use msml_hiflow3::bcdata::BcData;
use msml_hiflow3::scene::Hf3Scene;
use msml_hiflow3::solve::{solve_scene_file, suture_nodes, SolveHooks};
use msml_mvr as _;

fn shared(rel: &str) -> PathBuf {
    Path::new(concat!(env!("CARGO_MANIFEST_DIR"), "/../../../shared/")).join(rel)
}

/// Peak resident set size of this process \[MiB\] (Linux `VmHWM`).
fn vm_hwm_mib() -> f64 {
    let s = std::fs::read_to_string("/proc/self/status").unwrap_or_default();
    s.lines()
        .find(|l| l.starts_with("VmHWM:"))
        .and_then(|l| l.split_whitespace().nth(1))
        .and_then(|kb| kb.parse::<f64>().ok())
        .map(|kb| kb / 1024.0)
        .unwrap_or(f64::NAN)
}

/// CPU time (user + system) of this process so far \[s\] (`/proc/self/stat`, clock ticks of 1/100 s).
fn cpu_seconds() -> f64 {
    let s = std::fs::read_to_string("/proc/self/stat").unwrap_or_default();
    // Fields after the command name `(…)`: utime and stime are the 12th and 13th.
    let rest = s.rsplit(')').next().unwrap_or("");
    let f: Vec<&str> = rest.split_whitespace().collect();
    let tick = |i: usize| f.get(i).and_then(|x| x.parse::<f64>().ok()).unwrap_or(f64::NAN) / 100.0;
    tick(11) + tick(12)
}

/// The labelled `.inp` of the shared CGAL mesh, written by the MVR producer operator.
fn labelled_inp(dir: &Path) -> PathBuf {
    let reg = find_operator("vtuToHf3inpIncMVmatIDsProducer").expect("msml-mvr registers the producer");
    let mut inputs = BTreeMap::new();
    inputs
        .insert("volume".to_string(), Value::File(shared("data/mitral/P0067/msml-reference/mvVolumeMesh3D_CGAL.vtk")));
    inputs.insert("surface".to_string(), Value::File(shared("data/mitral/P0067/segmentation.vtp")));
    let params = BTreeMap::new();
    let target = dir.join("mvVolumeMesh3D_CGAL_labelled.inp");
    let mut targets = BTreeMap::new();
    targets.insert("inpMeshFile".to_string(), target.clone());
    let mut ctx = TaskContext::new("producer", &inputs, &params, &targets, dir, &SilentReporter);
    (reg.make)().run(&mut ctx).expect("producer runs on the shared data");
    for (tmp, fin) in ctx.finish().1 {
        std::fs::rename(tmp, fin).unwrap();
    }
    target
}

fn main() {
    let args: Vec<String> = std::env::args().skip(1).filter(|a| !a.starts_with("--")).collect();
    let direct = args.iter().any(|a| a == "Direct");
    let steps: Option<u32> = args.iter().find_map(|a| a.parse().ok());
    let dir = tempfile::tempdir().unwrap();
    let t0 = Instant::now();
    let inp = labelled_inp(dir.path());
    let t_label = t0.elapsed().as_secs_f64();
    let ref_dir = shared("data/mitral/P0067/msml-reference");
    std::fs::copy(ref_dir.join("bcdata.xml"), dir.path().join("bcdata.xml")).unwrap();
    let (mut scene, _) = Hf3Scene::read(&ref_dir.join("hf3_scene.xml")).unwrap();
    scene.mesh_filename = inp.file_name().unwrap().to_string_lossy().into_owned();
    scene.bc_data_filename = "bcdata.xml".into();
    if direct {
        scene.solver_name = "Direct".into();
    }
    if args.iter().any(|a| a == "nochordae") {
        scene.chordae_pull_strength = 0.0;
    }
    if args.iter().any(|a| a == "nocontact") {
        scene.chance_of_contact = false;
    }
    if let Some(s) = steps {
        scene.max_time_step_its = s;
    }
    let scene_path = dir.path().join("p0067_hf3.xml");
    std::fs::write(&scene_path, scene.to_xml()).unwrap();
    let hwm_before = vm_hwm_mib();

    let mut last_print = Instant::now();
    let mut progress = |done: usize, total: usize| {
        if last_print.elapsed().as_secs_f64() > 5.0 || done == total {
            eprintln!("  step {done}/{total}");
            last_print = Instant::now();
        }
    };
    let mut log = |m: &str| eprintln!("  {m}");
    let cancelled = || false;
    let t1 = Instant::now();
    let cpu0 = cpu_seconds();
    let out = solve_scene_file(
        &scene_path,
        &mut SolveHooks { progress: &mut progress, log: &mut log, cancelled: &cancelled },
    )
    .unwrap_or_else(|e| panic!("solve failed: {e}"));
    let total = t1.elapsed().as_secs_f64();
    let hwm = vm_hwm_mib();
    let cpu = cpu_seconds() - cpu0;
    let load = std::fs::read_to_string("/proc/loadavg").unwrap_or_default();

    println!(
        "P0067 scenario ({} solver, {} steps, contact {}, ChordaePullStrength {})",
        scene.solver_name, out.steps, scene.chance_of_contact, scene.chordae_pull_strength
    );
    println!("  labelling (.inp producer)   {t_label:8.2} s, VmHWM before solve {hwm_before:.0} MiB");
    println!(
        "  solve total                 {total:8.2} s wall, {cpu:.2} s CPU (load average {})",
        load.split_whitespace().take(3).collect::<Vec<_>>().join(" ")
    );
    println!("  assembly                    {:8.2} s", out.assembly_seconds);
    println!(
        "  factorisations              {:8.2} s ({} factorisations, stored entries of L {:.2} M)",
        out.factorisation_seconds,
        out.factorisations,
        out.factor_entries as f64 * 1e-6
    );
    println!(
        "  time loop w/o factorisation {:8.2} s = {:.1} ms/step; {} PCG iterations ({:.1}/step)",
        out.stepping_seconds,
        1e3 * out.stepping_seconds / out.steps.max(1) as f64,
        out.linear_iterations,
        out.linear_iterations as f64 / out.steps.max(1) as f64
    );
    println!("  peak memory (VmHWM)         {hwm:8.0} MiB");

    // Series: contact area, largest displacement per output step.
    let side = msml_geom::series::SeriesIndex::read(&msml_geom::series::SeriesIndex::sidecar_path(&out.index)).unwrap();
    println!("  step   t[s]  max|u|[mm]  contact[mm²]  PCG its");
    for s in side.steps.iter().filter(|s| s.step % 20 == 0 || s.step == out.steps as u32) {
        println!(
            "  {:4} {:6.2} {:10.3} {:12.2} {:8}",
            s.step,
            s.time,
            s.max_displacement_mm.unwrap_or(f64::NAN),
            s.contact_area_mm2.unwrap_or(f64::NAN),
            s.solver_iterations.unwrap_or(0)
        );
    }

    // Fingerprint of the whole series, to compare runs (thread counts, repeated runs) digit for digit.
    let sum_u: f64 = side.steps.iter().filter_map(|s| s.max_displacement_mm).sum();
    let sum_a: f64 = side.steps.iter().filter_map(|s| s.contact_area_mm2).sum();
    println!("  series fingerprint: Σ max|u| = {sum_u:.15e} mm, Σ contact area = {sum_a:.15e} mm²");

    // Ring-suture hold: after the 1 s ramp the suture nodes carry exactly the BC displacements.
    let bc = BcData::read(&dir.path().join("bcdata.xml")).unwrap();
    // The result files hold the reference nodes and tets: rebuild the mapping the driver used.
    let g0 = msml_geom::io::read_grid(&out.files[0]).unwrap();
    let mesh = msml_hiflow3::solve::fem_mesh(&g0, "first result file").unwrap();
    let (sut, _) = suture_nodes(&mesh, &bc.displaced);
    let (mut worst_hold, mut worst_ramp) = (0.0f64, 0.0f64);
    for (s, file) in side.steps.iter().zip(&out.files) {
        let g = msml_geom::io::read_grid(file).unwrap();
        let u = [g.point_data.get("u0").unwrap(), g.point_data.get("u1").unwrap(), g.point_data.get("u2").unwrap()];
        let ramp = s.time.min(1.0);
        for &(n, d) in &sut {
            for k in 0..3 {
                let err = (u[k].values.get_f64(n) - ramp * d[k]).abs();
                if s.time >= 1.0 - 1e-9 {
                    worst_hold = worst_hold.max(err);
                } else {
                    worst_ramp = worst_ramp.max(err);
                }
            }
        }
    }
    println!(
        "  suture nodes {}: |u − t·d| max during ramp {worst_ramp:.3e} mm, |u − d| max for t ≥ 1 s {worst_hold:.3e} mm",
        sut.len()
    );
}
