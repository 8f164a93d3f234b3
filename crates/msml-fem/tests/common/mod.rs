//! Shared helpers for the verification tests.
#![allow(dead_code)]

use msml_fem::*;

pub fn no_output(_: &StepState) -> Result<(), std::io::Error> {
    Ok(())
}

pub fn run_static(problem: &Problem) -> Vec<[f64; 3]> {
    solve_static(problem, 1.0, &RunOptions::default()).expect("static solve")
}

/// Free-dof residual ‖K u − f‖/‖f‖ over unconstrained dofs.
pub fn free_residual(problem: &Problem, u: &[[f64; 3]], t: f64) -> f64 {
    let sys = assemble(&problem.mesh, &problem.material, false);
    let uf: Vec<f64> = u.iter().flatten().copied().collect();
    let mut ku = vec![0.0; uf.len()];
    sys.stiffness.mul_vec(&uf, &mut ku);
    let f = external_load(problem, t).unwrap();
    let c = compile_constraints(&problem.constraints, problem.mesh.n_nodes()).unwrap();
    let mut constrained = vec![false; uf.len()];
    for d in c.dofs {
        constrained[d] = true;
    }
    let (mut r2, mut f2) = (0.0, 0.0);
    for i in 0..uf.len() {
        if !constrained[i] {
            r2 += (ku[i] - f[i]).powi(2);
            f2 += f[i].powi(2);
        }
    }
    (r2 / f2).sqrt()
}

/// Reaction forces K u − f at all dofs.
pub fn reactions(problem: &Problem, u: &[[f64; 3]], t: f64) -> Vec<f64> {
    let sys = assemble(&problem.mesh, &problem.material, false);
    let uf: Vec<f64> = u.iter().flatten().copied().collect();
    let mut ku = vec![0.0; uf.len()];
    sys.stiffness.mul_vec(&uf, &mut ku);
    let f = external_load(problem, t).unwrap();
    ku.iter().zip(&f).map(|(a, b)| a - b).collect()
}
