//! Shared test helpers: a small tet block with a linear displacement field, and running an operator through a
//! `TaskContext` the way the scheduler does (staged files renamed into place on success).
#![allow(dead_code)]

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use msml_core::operator::SilentReporter;
use msml_core::{Operator, OperatorError, TaskContext, Value};
use msml_geom::{CellKind, DataArray, UnstructuredGrid, P3, V3};
use nalgebra::Matrix3;

/// The displacement gradient used by the tests (a general, non-symmetric matrix).
pub fn gradient() -> Matrix3<f64> {
    Matrix3::new(1e-3, 2e-3, -0.5e-3, 0.3e-3, -1e-3, 0.7e-3, 0.2e-3, 0.4e-3, 2e-3)
}

/// A 4×2×2 mm block of P1 tets (3×2×2 cells), `LeafletId` 17 for x < 2 and 18 beyond.
pub fn block() -> UnstructuredGrid {
    let g = msml_fem::generate::box_mesh([3, 2, 2], [4.0, 2.0, 2.0]);
    let mut grid =
        UnstructuredGrid { points: g.nodes.iter().map(|p| P3::new(p[0], p[1], p[2])).collect(), ..Default::default() };
    for t in &g.tets {
        grid.push_cell(CellKind::Tetra, &t.map(|i| i as u32));
    }
    let lid: Vec<i32> = grid.points.iter().map(|p| if p.x < 2.0 { 17 } else { 18 }).collect();
    grid.point_data.set(DataArray::int32("LeafletId", lid));
    grid
}

/// `grid` with the HiFlow3 result arrays of u(x) = scale·A·x + t.
pub fn with_linear_displacement(grid: &UnstructuredGrid, a: &Matrix3<f64>, scale: f64, t: V3) -> UnstructuredGrid {
    let mut g = grid.clone();
    let u: Vec<V3> = g.points.iter().map(|p| a * p.coords * scale + t).collect();
    for k in 0..3 {
        g.point_data.set(DataArray::float64(format!("u{k}"), u.iter().map(|d| d[k]).collect()));
    }
    g.point_data.set(DataArray::vectors("displacement", &u));
    g
}

/// Von Mises stress of sym(scale·A) under (λ, μ).
pub fn analytic_von_mises(a: &Matrix3<f64>, scale: f64, lame: msml_post::stress::Lame) -> f64 {
    let e = (a + a.transpose()) * (0.5 * scale);
    msml_post::stress::von_mises(&lame.stress(&e))
}

/// Run `op` as task `task` with the given bindings; returns its outputs. Staged files are renamed on success.
pub fn run_op(
    op: &dyn Operator,
    task: &str,
    out: &Path,
    inputs: &[(&str, Value)],
    params: &[(&str, Value)],
    targets: &[(&str, &str)],
) -> Result<BTreeMap<String, Value>, OperatorError> {
    let inputs: BTreeMap<String, Value> = inputs.iter().map(|(k, v)| (k.to_string(), v.clone())).collect();
    let params: BTreeMap<String, Value> = params.iter().map(|(k, v)| (k.to_string(), v.clone())).collect();
    let targets: BTreeMap<String, PathBuf> = targets.iter().map(|(k, f)| (k.to_string(), out.join(f))).collect();
    let rep = SilentReporter;
    let mut ctx = TaskContext::new(task, &inputs, &params, &targets, out, &rep);
    let r = op.run(&mut ctx);
    let (outputs, staged) = ctx.finish();
    match r {
        Ok(()) => {
            for (tmp, fin) in staged {
                std::fs::rename(&tmp, &fin).unwrap_or_else(|e| panic!("{}: {e}", tmp.display()));
            }
            Ok(outputs)
        }
        Err(e) => {
            for (tmp, _) in staged {
                let _ = std::fs::remove_file(tmp);
            }
            Err(e)
        }
    }
}

/// Write a one-material sidecar for the series at `pvd` listing `files` at times `times`.
pub fn write_sidecar(
    pvd: &Path,
    lame: msml_post::stress::Lame,
    steps: &[(u32, f64, String, Option<f64>)],
    complete: bool,
) {
    let idx = msml_geom::series::SeriesIndex {
        material: Some(msml_geom::series::SeriesMaterial { lambda_kpa: lame.lambda, mu_kpa: lame.mu }),
        steps: steps
            .iter()
            .map(|(step, time, file, area)| msml_geom::series::SeriesStep {
                step: *step,
                time: *time,
                file: file.clone(),
                contact_area_mm2: *area,
                max_displacement_mm: None,
                solver_iterations: Some(0),
                max_von_mises_kpa: None,
                p95_von_mises_kpa: None,
                leaflets: Vec::new(),
            })
            .collect(),
        complete,
    };
    idx.write_sidecar(pvd).unwrap();
}
