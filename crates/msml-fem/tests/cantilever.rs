//! Verification 3: end-loaded cantilever, exact 3-D variant with u_z ≡ 0 (plane strain):
//! L = 48, D = 12, t = 1, E = 3e7, ν = 0.3, P = 1000 parabolic shear, exact displacement at x = 0;
//! tip deflection 8.138e-3. Also CG (SGS/Jacobi) against Cholesky.

use msml_fem::quadrature::tri_rule;
use msml_fem::*;

const L: f64 = 48.0;
const D: f64 = 12.0;
const P: f64 = 1000.0;

/// Plane-strain constants E′ = E/(1−ν²), ν′ = ν/(1−ν) and I.
fn consts() -> (f64, f64, f64) {
    let (e, nu) = (3e7, 0.3);
    (e / (1.0 - nu * nu), nu / (1.0 - nu), D.powi(3) / 12.0)
}

/// Timoshenko's solution (clamped at x = 0, shear +P at x = L), y ∈ [−D/2, D/2].
fn exact(x: f64, y: f64) -> [f64; 2] {
    let (e, nu, i) = consts();
    let ux = -P * y / (6.0 * e * i) * ((6.0 * L - 3.0 * x) * x + (2.0 + nu) * (y * y - D * D / 4.0));
    let uy =
        P / (6.0 * e * i) * (3.0 * nu * y * y * (L - x) + (4.0 + 5.0 * nu) * D * D * x / 4.0 + (3.0 * L - x) * x * x);
    [ux, uy]
}

fn tip_exact() -> f64 {
    let (e, nu, i) = consts();
    P * L.powi(3) / (3.0 * e * i) + (4.0 + 5.0 * nu) * P * D * D * L / (24.0 * e * i)
}

fn cantilever_problem(order: ElementOrder, ny: usize) -> Problem {
    let nx = 4 * ny;
    let g = generate::mapped_box([nx, ny, 1], [L, D, 1.0], |p| [p[0], p[1] - D / 2.0, p[2]]);
    let facets = g.facets(|c, n| ((c[0] - L).abs() < 1e-9 && n[0] > 0.5).then_some(2));
    let mut mesh = FemMesh::new_p1(&g.nodes, &g.tets, &facets).unwrap();
    if order == ElementOrder::P2 {
        mesh = mesh.elevate_p2();
    }
    let mut problem = Problem::new(mesh, Material::from_young_poisson(3e7, 0.3, 1.0));
    for (i, p) in problem.mesh.nodes().iter().enumerate() {
        if p[0].abs() < 1e-9 {
            let e = exact(0.0, p[1]);
            problem.constraints.push(NodeConstraint::fixed_value(i, [e[0], e[1], 0.0]));
        } else {
            problem.constraints.push(NodeConstraint::component(i, 2, 0.0));
        }
    }
    // Consistent nodal loads of the parabolic shear τ = P/(2I)(D²/4 − y²) on the x = L facets.
    let (_, _, inertia) = consts();
    let mut nodal = vec![0.0; problem.mesh.n_nodes()];
    for f in problem.mesh.facets() {
        let x: Vec<[f64; 3]> = f.nodes.iter().map(|&v| problem.mesh.nodes()[v]).collect();
        for q in tri_rule(4) {
            let (nshape, dn): (Vec<f64>, Vec<[f64; 2]>) = match order {
                ElementOrder::P1 => {
                    (vec![1.0 - q.xi[0] - q.xi[1], q.xi[0], q.xi[1]], vec![[-1.0, -1.0], [1.0, 0.0], [0.0, 1.0]])
                }
                ElementOrder::P2 => {
                    let (n, d) = assembly::p2_tri_shape(q.xi);
                    (n.to_vec(), d.to_vec())
                }
            };
            let mut pos = [0.0; 3];
            let mut t1 = [0.0; 3];
            let mut t2 = [0.0; 3];
            for (j, xj) in x.iter().enumerate() {
                for k in 0..3 {
                    pos[k] += nshape[j] * xj[k];
                    t1[k] += dn[j][0] * xj[k];
                    t2[k] += dn[j][1] * xj[k];
                }
            }
            let c = [t1[1] * t2[2] - t1[2] * t2[1], t1[2] * t2[0] - t1[0] * t2[2], t1[0] * t2[1] - t1[1] * t2[0]];
            let da = (c[0] * c[0] + c[1] * c[1] + c[2] * c[2]).sqrt() * q.w;
            let tau = P / (2.0 * inertia) * (D * D / 4.0 - pos[1] * pos[1]);
            for (j, &v) in f.nodes.iter().enumerate() {
                nodal[v] += nshape[j] * tau * da;
            }
        }
    }
    let total: f64 = nodal.iter().sum();
    assert!((total - P).abs() < 1e-9 * P, "total shear {total}");
    for (v, fy) in nodal.iter().enumerate() {
        if *fy != 0.0 {
            problem.point_forces.push(PointForce {
                target: PointTarget::Node(v),
                force: [0.0, *fy, 0.0],
                profile: TimeProfile::constant(1.0),
            });
        }
    }
    problem
}

fn tip(problem: &Problem, u: &[[f64; 3]]) -> f64 {
    let (mut s, mut n) = (0.0, 0);
    for (i, p) in problem.mesh.nodes().iter().enumerate() {
        if (p[0] - L).abs() < 1e-9 && p[1].abs() < 1e-9 {
            s += u[i][1];
            n += 1;
        }
    }
    s / n as f64
}

#[test]
fn exact_tip_matches_the_document() {
    assert!((tip_exact() - 8.138e-3).abs() < 5e-7, "{}", tip_exact());
    let e = exact(L, 0.0);
    assert!((e[1] - tip_exact()).abs() < 1e-15);
}

#[test]
fn cantilever_p1_rate_and_p2_within_one_percent() {
    let exact_tip = tip_exact();
    let mut errs = Vec::new();
    for ny in [4, 8, 16] {
        let pr = cantilever_problem(ElementOrder::P1, ny);
        let u = solve_static(&pr, 1.0, &RunOptions::default()).unwrap();
        let t = tip(&pr, &u);
        let e = (t - exact_tip).abs() / exact_tip;
        println!("P1 cantilever {ny} elements through D: tip {t:.6e} (exact {exact_tip:.6e}, err {:.3}%)", 100.0 * e);
        errs.push(e);
    }
    let rate = (errs[1] / errs[2]).log2();
    println!("P1 cantilever rate {rate:.2}");
    assert!(errs[2] <= 0.05 && rate >= 1.8);
    let pr = cantilever_problem(ElementOrder::P2, 4);
    let u = solve_static(&pr, 1.0, &RunOptions::default()).unwrap();
    let t = tip(&pr, &u);
    let e = (t - exact_tip).abs() / exact_tip;
    println!("P2 cantilever 4 elements through D: tip {t:.6e} (err {:.4}%)", 100.0 * e);
    assert!(e <= 0.01);
}

#[test]
fn cg_preconditioners_agree_with_cholesky() {
    let pr = cantilever_problem(ElementOrder::P1, 4);
    let direct = solve_static(&pr, 1.0, &RunOptions::default()).unwrap();
    for name in ["SGAUSS_SEIDEL", "JACOBI", "NOPRECOND"] {
        let opts = RunOptions {
            linear_solver: LinearSolver::cg_from_names(name, 20000, 1e-14, 1e-13).unwrap(),
            ..Default::default()
        };
        let mut its = 0;
        let s = run(
            &pr,
            &Analysis::Static { time: 1.0 },
            &opts,
            |st: &StepState| {
                its = st.linear_iterations;
                Ok::<(), std::io::Error>(())
            },
            |_, _| {},
        )
        .unwrap();
        let err = s
            .displacement
            .iter()
            .zip(&direct)
            .map(|(a, b)| (0..3).map(|k| (a[k] - b[k]).abs()).fold(0.0, f64::max))
            .fold(0.0, f64::max);
        println!("CG + {name}: {its} iterations, max difference to Cholesky {err:e}");
        assert!(err <= 1e-8 * tip_exact(), "{name}: {err}");
    }
    // SGS needs fewer iterations than plain CG; a tiny iteration limit is an error naming the step.
    let opts = RunOptions {
        linear_solver: LinearSolver::cg_from_names("SGAUSS_SEIDEL", 3, 1e-14, 0.0).unwrap(),
        ..Default::default()
    };
    let err = solve_static(&pr, 1.0, &opts).unwrap_err();
    assert_eq!(err.code(), "FEM007");
    assert!(err.to_string().contains("step 0"), "{err}");
    assert!(Preconditioner::from_name("ILU2").is_none());
}
