//! Loads and boundary conditions: pressure scaling and units (defects 3, 4), the pulse and table
//! profiles, Dirichlet on nodes (defect 8), conflicts, ramp/release and no exact float equality
//! (defect 9), output cadence, error reporting, determinism across thread counts.

mod common;
use msml_fem::*;

#[test]
fn pressure_units_and_scaling() {
    let one = TimeProfile {
        shape: ProfileShape::Constant(1.0),
        start: 0.0,
        end: 10.0,
        period: None,
        unit_to_kpa: MMHG_TO_KPA,
    };
    assert!((one.value(0.5) - 0.133322).abs() < 1e-15, "1 mmHg → {} kPa", one.value(0.5));
    // Pulse: doubling the scale doubles the peak, zero gives zero everywhere (the original gave 120).
    let p1 = TimeProfile::legacy_pulse_mmhg(0.25, 3.0, 0.0, 10.0);
    let p2 = TimeProfile::legacy_pulse_mmhg(0.25, 6.0, 0.0, 10.0);
    let p0 = TimeProfile::legacy_pulse_mmhg(0.25, 0.0, 0.0, 10.0);
    for k in 0..200 {
        let t = k as f64 * 0.05;
        assert!((p2.value(t) - 2.0 * p1.value(t)).abs() < 1e-12);
        assert_eq!(p0.value(t), 0.0);
    }
    assert!((p1.value(0.25) - 3.0 * 120.0 * MMHG_TO_KPA).abs() < 1e-12);
    assert!((p1.value(3.25) - p1.value(0.25)).abs() < 1e-9, "1 s period");
    assert_eq!(p1.value(0.5), 0.0, "parabola spans centre ± 0.25 s");
    assert!(p1.value(0.49) > 0.0);
    assert_eq!(p1.value(10.5), 0.0, "after the window");
    // The window starts the cycle: with start = 2 the pulse peaks at t = 2.25.
    let w = TimeProfile::legacy_pulse_mmhg(0.25, 1.0, 2.0, 20.0);
    assert_eq!(w.value(1.25), 0.0);
    assert!((w.value(2.25) - 120.0 * MMHG_TO_KPA).abs() < 1e-12);
    // Piecewise-linear LV curve with a 0.8 s period.
    let lv = TimeProfile {
        shape: ProfileShape::PiecewiseLinear(vec![
            (0.0, 0.0),
            (0.02, 0.0),
            (0.06, 2.0),
            (0.40, 6.0),
            (0.53, 14.0),
            (0.58, 120.0),
            (0.75, 130.0),
            (0.80, 8.0),
        ]),
        start: 0.0,
        end: f64::INFINITY,
        period: Some(0.8),
        unit_to_kpa: MMHG_TO_KPA,
    };
    assert!((lv.value(0.665) - 125.0 * MMHG_TO_KPA).abs() < 1e-9);
    assert!((lv.value(0.8 + 0.665) - 125.0 * MMHG_TO_KPA).abs() < 1e-9);
}

#[test]
fn pressure_resultant_is_p_times_area_p1_and_p2() {
    for order in [ElementOrder::P1, ElementOrder::P2] {
        let g = generate::box_mesh([3, 2, 2], [3.0, 2.0, 1.0]);
        let facets = g.facets(|c, n| ((c[2] - 1.0).abs() < 1e-9 && n[2] > 0.5).then_some(20));
        let mut mesh = FemMesh::new_p1(&g.nodes, &g.tets, &facets).unwrap();
        if order == ElementOrder::P2 {
            mesh = mesh.elevate_p2();
        }
        let mut problem = Problem::new(mesh, Material::from_young_poisson(1.0, 0.3, 1.0));
        for scale in [1.0, 2.0, 0.0] {
            problem.pressures = vec![PressureLoad { materials: vec![20], profile: TimeProfile::constant(5.0 * scale) }];
            let f = external_load(&problem, 0.0).unwrap();
            let fz: f64 = f.chunks(3).map(|c| c[2]).sum();
            let fx: f64 = f.chunks(3).map(|c| c[0].abs() + c[1].abs()).sum();
            assert!((fz + 5.0 * scale * 6.0).abs() < 1e-12, "{order:?}: resultant {fz}");
            assert!(fx < 1e-12);
        }
    }
}

#[test]
fn dirichlet_on_nodes_maps_points_and_reports_conflicts() {
    let g = generate::box_mesh([4, 4, 4], [1.0, 1.0, 1.0]);
    let mesh = FemMesh::new_p1(&g.nodes, &g.tets, &[]).unwrap();
    // A point on a vertex maps to it with distance 0; an off-vertex point reports its distance.
    let m = map_points_to_nodes(&mesh, &[[0.25, 0.5, 0.75], [0.26, 0.5, 0.75]]);
    assert_eq!(m[0].node, m[1].node);
    assert_eq!(mesh.nodes()[m[0].node], [0.25, 0.5, 0.75]);
    assert_eq!(m[0].distance, 0.0);
    assert!((m[1].distance - 0.01).abs() < 1e-12);
    // Identical duplicates merge; conflicting ones are an error naming the node.
    let dup = [NodeConstraint::ramped(7, [1.0, 2.0, 3.0]), NodeConstraint::ramped(7, [1.0, 2.0, 3.0])];
    assert_eq!(compile_constraints(&dup, mesh.n_nodes()).unwrap().merged_duplicates, 3);
    let bad = [NodeConstraint::ramped(7, [1.0, 2.0, 3.0]), NodeConstraint::ramped(7, [1.0, 2.5, 3.0])];
    let e = compile_constraints(&bad, mesh.n_nodes()).unwrap_err();
    assert_eq!(e.code(), "FEM004");
    assert!(e.to_string().contains("node 7 component 1"), "{e}");
    let oob = [NodeConstraint::fixed(10_000)];
    assert_eq!(compile_constraints(&oob, mesh.n_nodes()).unwrap_err().code(), "FEM001");
    // Only the constrained vertex moves by exactly d (no facet-wide smearing).
    let mut problem = Problem::new(mesh, Material::from_young_poisson(10.0, 0.3, 1.0));
    for (i, p) in problem.mesh.nodes().iter().enumerate() {
        if p[2].abs() < 1e-12 {
            problem.constraints.push(NodeConstraint::fixed(i));
        }
    }
    let top = m[0].node;
    problem.constraints.push(NodeConstraint::ramped(top, [0.1, -0.2, 0.3]));
    let u = solve_static(&problem, 1.0, &RunOptions::default()).unwrap();
    assert_eq!(u[top], [0.1, -0.2, 0.3]);
    // Facet mapping: barycentric weights reproduce the point.
    let facets = generate::box_mesh([2, 2, 2], [1.0, 1.0, 1.0]);
    let fl = facets.facets(|_, _| Some(1));
    let mesh2 = FemMesh::new_p1(&facets.nodes, &facets.tets, &fl).unwrap();
    let all: Vec<usize> = (0..mesh2.facets().len()).collect();
    let hits = map_points_to_facets(&mesh2, &all, &[[0.3, 0.2, 1.1]]);
    let (target, dist) = hits[0].clone().unwrap();
    assert!((dist - 0.1).abs() < 1e-12);
    if let PointTarget::Facet { facet, weights } = target {
        let nodes = &mesh2.facets()[facet].nodes;
        let p: Vec<f64> = (0..3).map(|k| (0..3).map(|m| weights[m] * mesh2.nodes()[nodes[m]][k]).sum()).collect();
        assert!((p[0] - 0.3).abs() < 1e-12 && (p[1] - 0.2).abs() < 1e-12 && (p[2] - 1.0).abs() < 1e-12);
    } else {
        panic!("expected a facet target");
    }
}

fn ramp_problem(release: bool) -> Problem {
    let g = generate::box_mesh([4, 2, 2], [2.0, 1.0, 1.0]);
    let mesh = FemMesh::new_p1(&g.nodes, &g.tets, &[]).unwrap();
    let mut problem = Problem::new(mesh, Material::from_young_poisson(100.0, 0.3, 1.0));
    for (i, p) in problem.mesh.nodes().iter().enumerate() {
        if p[0].abs() < 1e-12 {
            problem.constraints.push(NodeConstraint::fixed(i));
        }
        if (p[0] - 2.0).abs() < 1e-12 {
            problem.constraints.push(NodeConstraint::ramped(i, [0.2, 0.0, 0.0]));
        }
    }
    problem.ramp = RampSchedule { duration: 1.0, release_after: release };
    problem
}

fn end_displacement(problem: &Problem, dt: f64, steps: usize) -> Vec<(usize, f64, f64, usize)> {
    let mut out = Vec::new();
    let end = problem.mesh.nodes().iter().position(|p| (p[0] - 2.0).abs() < 1e-12).unwrap();
    run(
        problem,
        &Analysis::QuasiStatic { dt, steps },
        &RunOptions { output_every: 1, ..Default::default() },
        |st: &StepState| {
            out.push((st.step, st.time, st.displacement[end][0], st.factorisations));
            Ok::<(), std::io::Error>(())
        },
        |_, _| {},
    )
    .unwrap();
    out
}

#[test]
fn ramp_hold_release_and_no_exact_float_equality() {
    let hold = end_displacement(&ramp_problem(false), 0.1, 15);
    for (step, t, u, _) in &hold {
        let want = 0.2 * t.min(1.0);
        assert!((u - want).abs() < 1e-12, "step {step}: {u} vs {want}");
    }
    let rel = end_displacement(&ramp_problem(true), 0.1, 15);
    // Released after t = 1.0: no load remains, the body springs back; fixed constraints stay.
    assert!((rel[10].2 - 0.2).abs() < 1e-12, "still held at t = 1.0");
    assert!(rel[11].2.abs() < 1e-12, "released at t = 1.1");
    assert_eq!(rel[15].3, 2, "one factorisation before and one after the release");
    // Δt = 0.1 and 0.1000000000000001 take identical step decisions.
    let rel2 = end_displacement(&ramp_problem(true), 0.1000000000000001, 15);
    for (a, b) in rel.iter().zip(&rel2) {
        assert_eq!(a.0, b.0);
        assert_eq!(a.3, b.3);
        assert!((a.2 - b.2).abs() <= 1e-12, "{a:?} vs {b:?}");
    }
    // A step that lands a hair above 1.0 by rounding still counts as the end of the ramp.
    let r = RampSchedule { duration: 1.0, release_after: true };
    assert!(!r.released(10.0 * 0.1000000000000001, 1e-10));
    assert_eq!(r.factor(0.9999999999999999, 1e-10), 1.0);
}

#[test]
fn output_every_x_steps_including_step_zero() {
    let problem = ramp_problem(false);
    let mut steps = Vec::new();
    let mut progress = 0;
    run(
        &problem,
        &Analysis::Dynamic {
            dt: 0.05,
            steps: 20,
            damping: RayleighDamping { alpha: 0.5, beta: 0.5, factor: 1.0 },
            lumped_mass: false,
        },
        &RunOptions { output_every: 5, ..Default::default() },
        |st: &StepState| {
            steps.push(st.step);
            assert!(st.velocity.is_some());
            Ok::<(), std::io::Error>(())
        },
        |_, _| progress += 1,
    )
    .unwrap();
    assert_eq!(steps, vec![0, 5, 10, 15, 20]);
    assert_eq!(progress, 21);
    // A failing callback stops the run and names the step.
    let r = run(
        &problem,
        &Analysis::QuasiStatic { dt: 0.1, steps: 5 },
        &RunOptions { output_every: 1, ..Default::default() },
        |st: &StepState| {
            if st.step == 3 {
                Err(std::io::Error::other("disk full"))
            } else {
                Ok(())
            }
        },
        |_, _| {},
    );
    match r {
        Err(RunError::Output { step, .. }) => assert_eq!(step, 3),
        other => panic!("expected an output error, got {other:?}"),
    }
}

#[test]
fn non_finite_load_is_an_error_naming_the_step() {
    let mut problem = ramp_problem(false);
    problem.pressures.clear();
    problem.point_forces.push(PointForce {
        target: PointTarget::Node(5),
        force: [1.0, 0.0, 0.0],
        profile: TimeProfile {
            shape: ProfileShape::PiecewiseLinear(vec![(0.0, 0.0), (0.25, 0.0), (0.3, f64::NAN)]),
            start: 0.0,
            end: 10.0,
            period: None,
            unit_to_kpa: 1.0,
        },
    });
    let e = run(
        &problem,
        &Analysis::QuasiStatic { dt: 0.1, steps: 5 },
        &RunOptions::default(),
        common::no_output,
        |_, _| {},
    )
    .unwrap_err();
    match e {
        RunError::Fem(FemError::NonFinite { step, .. }) => assert_eq!(step, 3),
        other => panic!("{other:?}"),
    }
    // Unconstrained static problem: not positive definite, reported with its code.
    let g = generate::box_mesh([1, 1, 1], [1.0; 3]);
    let free =
        Problem::new(FemMesh::new_p1(&g.nodes, &g.tets, &[]).unwrap(), Material::from_young_poisson(1.0, 0.3, 1.0));
    let e = solve_static(&free, 0.0, &RunOptions::default()).unwrap_err();
    assert!(matches!(e.code(), "FEM006" | "FEM008"), "{e}");
    // Bad mesh input.
    assert_eq!(FemMesh::new_p1(&g.nodes, &[[0, 1, 2, 99]], &[]).unwrap_err().code(), "FEM001");
    let t0 = g.tets[0];
    let other = (0..8).find(|v| !t0.contains(v)).unwrap();
    assert_eq!(FemMesh::new_p1(&g.nodes, &[t0], &[([t0[0], t0[1], other], 3)]).unwrap_err().code(), "FEM003");
    assert_eq!(
        FemMesh::new_p1(&[[0.0; 3], [1.0, 0.0, 0.0], [2.0, 0.0, 0.0], [0.0, 1.0, 0.0]], &[[0, 1, 2, 3]], &[])
            .unwrap_err()
            .code(),
        "FEM002"
    );
}

#[test]
fn results_identical_for_any_thread_count() {
    let mut problem = ramp_problem(false);
    let g = generate::box_mesh([6, 3, 3], [2.0, 1.0, 1.0]);
    let facets = g.facets(|c, n| ((c[2] - 1.0).abs() < 1e-9 && n[2] > 0.5).then_some(20));
    problem.mesh = FemMesh::new_p1(&g.nodes, &g.tets, &facets).unwrap().elevate_p2();
    problem.constraints = problem
        .mesh
        .nodes()
        .iter()
        .enumerate()
        .filter(|(_, p)| p[0].abs() < 1e-12)
        .map(|(i, _)| NodeConstraint::fixed(i))
        .collect();
    problem
        .pressures
        .push(PressureLoad { materials: vec![20], profile: TimeProfile::legacy_pulse_mmhg(0.25, 3.0, 0.0, 10.0) });
    let an = Analysis::Dynamic {
        dt: 0.05,
        steps: 10,
        damping: RayleighDamping { alpha: 0.5, beta: 0.5, factor: 1.0 },
        lumped_mass: false,
    };
    let go = |threads: usize| {
        let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().unwrap();
        pool.install(|| run(&problem, &an, &RunOptions::default(), common::no_output, |_, _| {}).unwrap().displacement)
    };
    let a = go(1);
    let b = go(2);
    assert!(a.iter().zip(&b).all(|(x, y)| x == y), "bitwise identical results");
    assert!(a.iter().any(|u| u[2] != 0.0));
}

#[test]
fn p2_elevation_is_deterministic_and_counts_match() {
    let g = generate::box_mesh([2, 2, 2], [1.0; 3]);
    let m = FemMesh::new_p1(&g.nodes, &g.tets, &g.facets(|_, _| Some(1))).unwrap().elevate_p2();
    // Edges of a Kuhn box: V + E nodes.
    assert_eq!(m.n_vertices(), 27);
    assert_eq!(m.n_nodes(), 27 + m.edges().len());
    assert!(m.edges().windows(2).all(|w| w[0] < w[1]));
    for t in 0..m.n_tets() {
        let v = m.tet(t);
        for (e, [a, b]) in msml_fem::mesh::TET_EDGES.iter().enumerate() {
            let mid = m.nodes()[v[4 + e]];
            for k in 0..3 {
                assert!((mid[k] - 0.5 * (m.nodes()[v[*a]][k] + m.nodes()[v[*b]][k])).abs() < 1e-15);
            }
        }
    }
    assert!(m.facets().iter().all(|f| f.nodes.len() == 6));
}

#[test]
fn quadrature_rules_are_exact() {
    use msml_fem::quadrature::{tet_rule, tri_rule};
    let fact = |n: u32| (1..=n).map(|k| k as f64).product::<f64>();
    for n in 2..=5usize {
        let deg = 2 * n - 3;
        let rule = tet_rule(n);
        for a in 0..=deg as u32 {
            for b in 0..=(deg as u32 - a) {
                for c in 0..=(deg as u32 - a - b) {
                    let q: f64 = rule
                        .iter()
                        .map(|p| p.w * p.xi[0].powi(a as i32) * p.xi[1].powi(b as i32) * p.xi[2].powi(c as i32))
                        .sum();
                    let exact = fact(a) * fact(b) * fact(c) / fact(a + b + c + 3);
                    assert!((q - exact).abs() < 1e-14, "tet n={n} x^{a}y^{b}z^{c}");
                }
            }
        }
        let rule = tri_rule(n);
        let deg = 2 * n - 2;
        for a in 0..=deg as u32 {
            for b in 0..=(deg as u32 - a) {
                let q: f64 = rule.iter().map(|p| p.w * p.xi[0].powi(a as i32) * p.xi[1].powi(b as i32)).sum();
                let exact = fact(a) * fact(b) / fact(a + b + 2);
                assert!((q - exact).abs() < 1e-14, "tri n={n} x^{a}y^{b}");
            }
        }
    }
}
