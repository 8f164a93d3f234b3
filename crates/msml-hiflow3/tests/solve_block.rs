//! The solver driver on a generated block: file names, arrays, sidecar, Dirichlet mapping and load linearity.

use std::path::Path;

use msml_geom::{CellKind, DataArray, UnstructuredGrid, P3};
use msml_hiflow3::bcdata::BcData;
use msml_hiflow3::scene::{Hf3Scene, NeumannMaterial};
use msml_hiflow3::solve::{solve_scene_file, SolveHooks};

/// A 6×1×1 mm block of tets with boundary facets: top (z = 1) 17 for x < 3 and 18 beyond, everything else 20.
fn write_block(dir: &Path) -> (Vec<[f64; 3]>, Vec<[usize; 4]>) {
    let g = msml_fem::generate::box_mesh([6, 2, 2], [6.0, 1.0, 1.0]);
    let faces = msml_fem::boundary_faces(&g.nodes, &g.tets);
    let mut grid =
        UnstructuredGrid { points: g.nodes.iter().map(|p| P3::new(p[0], p[1], p[2])).collect(), ..Default::default() };
    let mut mats = Vec::new();
    for f in &faces {
        let p = f.map(|i| g.nodes[i]);
        let top = p.iter().all(|q| (q[2] - 1.0).abs() < 1e-12);
        let cx = (p[0][0] + p[1][0] + p[2][0]) / 3.0;
        grid.push_cell(CellKind::Triangle, &f.map(|i| i as u32));
        mats.push(if top {
            if cx < 3.0 {
                17
            } else {
                18
            }
        } else {
            20
        });
    }
    for t in &g.tets {
        grid.push_cell(CellKind::Tetra, &t.map(|i| i as u32));
        mats.push(10);
    }
    grid.cell_data.set(DataArray::int32(msml_geom::io::inp::MATERIAL_ARRAY, mats));
    msml_geom::io::write_grid(&dir.join("mesh.inp"), &grid, &Default::default()).unwrap();
    (g.nodes, g.tets)
}

fn scene(dir: &Path, instationary: bool, pressure: f64, bc: &BcData) -> std::path::PathBuf {
    let mut s = Hf3Scene { mesh_filename: "mesh.inp".into(), bc_data_filename: "bc.xml".into(), ..Default::default() };
    let (e, nu) = (1000.0, 0.3);
    s.lambda = e * nu / ((1.0 + nu) * (1.0 - 2.0 * nu));
    s.mu = e / (2.0 * (1.0 + nu));
    s.density = 1e-6;
    s.solve_instationary = instationary;
    s.delta_t = 0.05;
    s.max_time_step_its = 30;
    s.vis_per_x_ts = 5;
    s.rayleigh_alpha = 0.5;
    s.rayleigh_beta = 0.5;
    s.solver_name = "Direct".into();
    s.neumann = [
        NeumannMaterial { material: 20, pressure },
        NeumannMaterial { material: 17, pressure: 0.0 },
        NeumannMaterial { material: 1234, pressure: 1234.5 },
        NeumannMaterial { material: 18, pressure: 0.0 },
    ];
    s.pressure_start_time = 0.0;
    s.pressure_end_time = 20.0;
    std::fs::write(dir.join("bc.xml"), bc.to_xml()).unwrap();
    let p = dir.join("scene_hf3.xml");
    std::fs::write(&p, s.to_xml()).unwrap();
    p
}

fn run(p: &Path) -> msml_hiflow3::solve::SolveOutcome {
    let mut progress = |_: usize, _: usize| {};
    let mut log = |_: &str| {};
    let cancelled = || false;
    solve_scene_file(p, &mut SolveHooks { progress: &mut progress, log: &mut log, cancelled: &cancelled }).unwrap()
}

fn displacement(file: &Path) -> Vec<[f64; 3]> {
    let g = msml_geom::io::read_grid(file).unwrap();
    let (a, b, c) = (g.point_data.get("u0").unwrap(), g.point_data.get("u1").unwrap(), g.point_data.get("u2").unwrap());
    (0..g.points.len()).map(|i| [a.values.get_f64(i), b.values.get_f64(i), c.values.get_f64(i)]).collect()
}

#[test]
fn static_run_prescribes_suture_displacements_on_nodes() {
    let dir = tempfile::tempdir().unwrap();
    let (nodes, _) = write_block(dir.path());
    let d = [0.06, 0.0, 0.03];
    let mut bc = BcData::default();
    for p in &nodes {
        if p[0] == 0.0 {
            bc.fixed.push((*p, [0.0; 3]));
        } else if (p[0] - 6.0).abs() < 1e-12 {
            bc.displaced.push((*p, d));
        }
    }
    let out = run(&scene(dir.path(), false, 0.0, &bc));
    assert_eq!(out.files.len(), 1);
    let name = out.files[0].file_name().unwrap().to_string_lossy().into_owned();
    assert!(name.starts_with("hf3_elastsim__solution_np1_RefLvl0_Tstep."), "{name}");
    let u = displacement(&out.files[0]);
    for (p, ui) in nodes.iter().zip(&u) {
        if p[0] == 0.0 {
            assert_eq!(*ui, [0.0; 3]);
        } else if (p[0] - 6.0).abs() < 1e-12 {
            for k in 0..3 {
                assert!((ui[k] - d[k]).abs() < 1e-12, "{ui:?}");
            }
        }
    }
    // Interior nodes move in between (monotone along the bar for u_x).
    let mid = nodes.iter().position(|p| (p[0] - 3.0).abs() < 1e-12 && p[1] == 0.5 && p[2] == 0.5).unwrap();
    assert!(u[mid][0] > 0.02 && u[mid][0] < 0.04, "{:?}", u[mid]);
    let side = msml_geom::series::SeriesIndex::read(&msml_geom::series::SeriesIndex::sidecar_path(&out.index)).unwrap();
    assert!(side.complete);
    assert!(msml_core::stream::completion_marker(&out.index).exists());
}

#[test]
fn dynamic_series_and_pressure_linearity() {
    let mut finals = Vec::new();
    for pressure in [3.0, 6.0] {
        let dir = tempfile::tempdir().unwrap();
        let (nodes, _) = write_block(dir.path());
        let mut bc = BcData::default();
        for p in &nodes {
            if p[0] == 0.0 {
                bc.fixed.push((*p, [0.0; 3]));
            }
        }
        let out = run(&scene(dir.path(), true, pressure, &bc));
        // ts = 0, 5, …, 30.
        assert_eq!(out.files.len(), 7);
        assert!(out.files[6].to_string_lossy().ends_with("Tstep.0030.vtu"));
        let g = msml_geom::io::read_grid(&out.files[6]).unwrap();
        for name in ["u0", "u1", "u2", "displacement", "LeafletId"] {
            assert!(g.point_data.get(name).is_some(), "missing {name}");
        }
        let lid = g.point_data.get("LeafletId").unwrap();
        assert!(
            (0..g.points.len()).any(|i| lid.values.get_i64(i) == 17)
                && (0..g.points.len()).any(|i| lid.values.get_i64(i) == 18)
        );
        assert_eq!(g.cell_data.get("Material Id").unwrap().values.get_i64(0), 10);
        let side =
            msml_geom::series::SeriesIndex::read(&msml_geom::series::SeriesIndex::sidecar_path(&out.index)).unwrap();
        assert_eq!(side.steps.len(), 7);
        assert!((side.material.unwrap().mu_kpa - 1000.0 / 2.6).abs() < 1e-9);
        finals.push(displacement(&out.files[6]));
    }
    // Doubling NeumannMaterial1Pressure doubles the response (linear model, same history).
    let (a, b) = (&finals[0], &finals[1]);
    let max = a.iter().map(|u| u[2].abs()).fold(0.0, f64::max);
    assert!(max > 1e-6, "pressure had no effect");
    for (x, y) in a.iter().zip(b) {
        for k in 0..3 {
            assert!((2.0 * x[k] - y[k]).abs() <= 1e-9 * max.max(1.0), "{x:?} {y:?}");
        }
    }
}

/// The VTKHDF result series (`msml solve`'s default) holds exactly what the `.pvd` series holds: the same times,
/// bit-identical displacements, `LeafletId` and `Material Id` once, the material as field data, the sidecar; the
/// real VTK library (`tests/python/vtk_series_check.py`) reads it as a time series with the same values.
#[test]
fn vtkhdf_series_equals_the_pvd_series() {
    use msml_hiflow3::solve::{solve_scene_file_as, ResultFormat};
    let dir = tempfile::tempdir().unwrap();
    let (nodes, _) = write_block(dir.path());
    let mut bc = BcData::default();
    for p in &nodes {
        if p[0] == 0.0 {
            bc.fixed.push((*p, [0.0; 3]));
        }
    }
    let path = scene(dir.path(), true, 3.0, &bc);
    let pvd = run(&path);
    let mut progress = |_: usize, _: usize| {};
    let mut log = |_: &str| {};
    let cancelled = || false;
    let mut hooks = SolveHooks { progress: &mut progress, log: &mut log, cancelled: &cancelled };
    let hdf = solve_scene_file_as(&path, &mut hooks, ResultFormat::VtkHdf { float32: false }).unwrap();
    assert_eq!(hdf.index, pvd.index.with_extension("vtkhdf"));
    assert_eq!(hdf.files, vec![hdf.index.clone()]);
    let side = msml_geom::series::SeriesIndex::read(&msml_geom::series::SeriesIndex::sidecar_path(&hdf.index)).unwrap();
    assert!(side.complete);
    assert!(side.steps.iter().all(|s| s.file == "hf3_elastsim__solution.vtkhdf"));
    let s = msml_geom::io::vtkhdf::read_vtkhdf_series(&hdf.index).unwrap();
    let times: Vec<f64> = msml_core::stream::read_pvd(&pvd.index).unwrap().iter().map(|(t, _)| t.unwrap()).collect();
    assert_eq!(s.times, times);
    assert_eq!(s.times, side.steps.iter().map(|st| st.time).collect::<Vec<_>>());
    assert!(s.field_data.iter().any(|(n, v)| n == "MaterialMu" && (v[0] - 1000.0 / 2.6).abs() < 1e-9));
    for (k, file) in pvd.files.iter().enumerate() {
        let g = msml_geom::io::read_grid(file).unwrap();
        let h = s.step(k).unwrap();
        assert_eq!(h.points, g.points);
        assert_eq!(h.connectivity, g.connectivity);
        assert_eq!(h.point_data.get("displacement").unwrap().values, g.point_data.get("displacement").unwrap().values);
        assert_eq!(h.point_data.get("LeafletId"), g.point_data.get("LeafletId"));
        assert_eq!(h.cell_data.get("Material Id"), g.cell_data.get("Material Id"));
        assert!(h.point_data.get("u0").is_none(), "the HiFlow3 names stay in the .pvd format");
    }
    // (Sizes are measured on P0067 in docs/benchmarks.md: on this 100-node block HDF5's own metadata dominates.)

    // The real VTK library reads the series with the same times and values.
    let script = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../tests/python/vtk_series_check.py");
    let o = std::process::Command::new("python3").arg(&script).arg("vtkhdf").arg(&hdf.index).output().unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(v["times"].as_array().unwrap().iter().map(|t| t.as_f64().unwrap()).collect::<Vec<_>>(), times);
    for (k, file) in pvd.files.iter().enumerate() {
        let g = msml_geom::io::read_grid(file).unwrap();
        let d = g.point_data.get("displacement").unwrap().values.to_f64_vec();
        let st = &v["steps"][k];
        assert_eq!(st["points"].as_u64().unwrap() as usize, g.points.len());
        assert_eq!(
            st["point_data"]["displacement"]["max"].as_f64().unwrap(),
            d.iter().cloned().fold(f64::MIN, f64::max)
        );
        let sum: f64 = st["point_data"]["displacement"]["sum"].as_f64().unwrap();
        assert!((sum - d.iter().sum::<f64>()).abs() <= 1e-12 * d.iter().map(|x| x.abs()).sum::<f64>().max(1e-300));
        assert_eq!(st["field_data"]["MaterialMu"][0].as_f64().unwrap(), 1000.0 / 2.6);
    }
}
