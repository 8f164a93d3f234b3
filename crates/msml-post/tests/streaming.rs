//! Streaming: the simulation's results appear one by one (a producer thread writing with `SeriesWriter`), while
//! `vonMisesStressComputation_mvrPostProcessingAnalytics` runs through a `TaskContext`. After the producer writes
//! step k it waits for the post-processor's step-k output and records whether it appeared before step k+1 (and
//! the completion marker) exist. The stresses are exact: u = (k+1)·A·x gives von Mises of sym((k+1)·A).

mod common;

use std::path::PathBuf;
use std::time::{Duration, Instant};

use msml_core::stream::{completion_marker, read_pvd, SeriesWriter};
use msml_core::{OperatorError, Value};
use msml_geom::V3;
use msml_post::ops::VonMisesStressComputation;
use msml_post::stress::Lame;

const STEPS: usize = 5;

#[test]
fn each_step_is_post_processed_before_the_next_input_exists() {
    let dir = tempfile::tempdir().unwrap();
    let sim = dir.path().join("sim");
    let out = dir.path().join("out");
    std::fs::create_dir_all(&out).unwrap();
    let index = sim.join("hf3_elastsim__solution.pvd");
    let lame = Lame::from_young_poisson(2350.0, 0.488);
    // The solver writes the index and the sidecar (with the material) before its first step.
    let mut writer = SeriesWriter::create(&index).unwrap();
    common::write_sidecar(&index, lame, &[], false);

    let out_pvd = out.join("vonMises.pvd");
    let producer = {
        let (index, out_pvd) = (index.clone(), out_pvd.clone());
        std::thread::spawn(move || {
            let base = common::block();
            let a = common::gradient();
            let mut listed = Vec::new();
            // (step, output appeared while step+1 and the marker did not exist yet, wait time)
            let mut record: Vec<(usize, bool, Duration)> = Vec::new();
            for k in 0..STEPS {
                let name = format!("hf3_elastsim__solution_np1_RefLvl0_Tstep.{:04}.vtu", 5 * k);
                let grid = common::with_linear_displacement(&base, &a, (k + 1) as f64, V3::new(0.1, -0.2, 0.3));
                writer
                    .add_step(0.05 * (5 * k) as f64, &name, |p| {
                        msml_geom::io::write_grid(p, &grid, &Default::default()).map_err(|e| OperatorError::file(p, e))
                    })
                    .unwrap();
                listed.push((5 * k as u32, 0.05 * (5 * k) as f64, name, Some(k as f64 * 1.5)));
                common::write_sidecar(&index, lame, &listed, false);
                let t0 = Instant::now();
                let mut appeared = false;
                while t0.elapsed() < Duration::from_secs(60) {
                    if read_pvd(&out_pvd).map(|v| v.len() > k).unwrap_or(false) {
                        appeared = true;
                        break;
                    }
                    std::thread::sleep(Duration::from_millis(5));
                }
                let next =
                    index.with_file_name(format!("hf3_elastsim__solution_np1_RefLvl0_Tstep.{:04}.vtu", 5 * (k + 1)));
                let before_next = appeared && !next.exists() && !completion_marker(&index).exists();
                record.push((k, before_next, t0.elapsed()));
                std::thread::sleep(Duration::from_millis(50));
            }
            common::write_sidecar(&index, lame, &listed, true);
            writer.finish().unwrap();
            record
        })
    };

    let outputs = common::run_op(
        &VonMisesStressComputation,
        "vonMises",
        &out,
        &[("path_to_sim_results", Value::File(index.clone()))],
        &[],
        &[("mvMeshDeformedWithVonMisesStressData", "vonMises_last.vtu"), ("stressSeries", "vonMises.pvd")],
    )
    .unwrap();
    let record = producer.join().unwrap();
    assert_eq!(record.len(), STEPS);
    for (k, before_next, waited) in &record {
        assert!(before_next, "step {k}: output did not appear before the next input (waited {waited:?})");
    }
    assert_eq!(outputs.get("stressSeries"), Some(&Value::File(out_pvd.clone())));
    assert!(completion_marker(&out_pvd).exists());

    // Every output step holds the exact stress of its input; times and contact areas are carried over.
    let steps = read_pvd(&out_pvd).unwrap();
    assert_eq!(steps.len(), STEPS);
    let meta = msml_geom::series::SeriesIndex::read(&msml_geom::series::SeriesIndex::sidecar_path(&out_pvd)).unwrap();
    assert!(meta.complete);
    for (k, (time, file)) in steps.iter().enumerate() {
        assert_eq!(*time, Some(0.05 * (5 * k) as f64));
        let g = msml_geom::io::read_grid(file).unwrap();
        let vm = g.point_data.get("vonMises").unwrap().values.to_f64_vec();
        let expect = common::analytic_von_mises(&common::gradient(), (k + 1) as f64, lame);
        assert!(expect > 1.0, "{expect}");
        for (i, v) in vm.iter().enumerate() {
            assert!((v - expect).abs() <= 1e-9 * expect, "step {k} point {i}: {v} vs {expect}");
        }
        let s = &meta.steps[k];
        assert_eq!(s.step, 5 * k as u32);
        assert_eq!(s.contact_area_mm2, Some(k as f64 * 1.5));
        assert!((s.max_von_mises_kpa.unwrap() - expect).abs() <= 1e-9 * expect);
        assert_eq!(s.leaflets.len(), 2);
    }
    let last: PathBuf = out.join("vonMises_last.vtu");
    let g = msml_geom::io::read_grid(&last).unwrap();
    assert!(g.point_data.get("maxPrincipal").is_some() && g.cell_data.get("vonMises").is_some());
}
