//! Verification 10 / defect 5: two blocks with a non-matching interface pressed together by a uniform
//! pressure; penalty contact must transmit the load with a gap ≈ p/ε_N.

mod common;
use msml_fem::*;

/// Lower block [0,1]²×[0,1] (n_low cells) and upper block [0,1]²×[1+gap, 2+gap] (n_up cells).
fn two_blocks(n_low: usize, n_up: usize, gap: f64) -> (Vec<[f64; 3]>, Vec<[usize; 4]>, Vec<([usize; 3], i32)>) {
    let lo = generate::box_mesh([n_low; 3], [1.0; 3]);
    let up = generate::mapped_box([n_up; 3], [1.0; 3], |p| [p[0], p[1], p[2] + 1.0 + gap]);
    let mut facets = lo.facets(|c, n| ((c[2] - 1.0).abs() < 1e-9 && n[2] > 0.5).then_some(17));
    let off = lo.nodes.len();
    let zt = 2.0 + gap;
    let zb = 1.0 + gap;
    facets.extend(
        up.facets(|c, n| {
            if (c[2] - zb).abs() < 1e-9 && n[2] < -0.5 {
                Some(18)
            } else if (c[2] - zt).abs() < 1e-9 && n[2] > 0.5 {
                Some(20)
            } else {
                None
            }
        })
        .into_iter()
        .map(|(f, m)| (f.map(|v| v + off), m)),
    );
    let mut nodes = lo.nodes.clone();
    nodes.extend_from_slice(&up.nodes);
    let mut tets = lo.tets.clone();
    tets.extend(up.tets.iter().map(|t| t.map(|v| v + off)));
    (nodes, tets, facets)
}

fn blocks_problem(penalty: f64, p: f64, gap: f64) -> Problem {
    blocks_problem_n(4, 5, penalty, p, gap)
}

fn blocks_problem_n(n_low: usize, n_up: usize, penalty: f64, p: f64, gap: f64) -> Problem {
    let (nodes, tets, facets) = two_blocks(n_low, n_up, gap);
    let mesh = FemMesh::new_p1(&nodes, &tets, &facets).unwrap();
    let mut problem = Problem::new(mesh, Material::from_young_poisson(1000.0, 0.3, 1.0));
    for (i, x) in problem.mesh.nodes().iter().enumerate() {
        // Rollers: symmetry planes x = 0 and y = 0 for both blocks, lower block on z = 0.
        if x[0].abs() < 1e-9 {
            problem.constraints.push(NodeConstraint::component(i, 0, 0.0));
        }
        if x[1].abs() < 1e-9 {
            problem.constraints.push(NodeConstraint::component(i, 1, 0.0));
        }
        if x[2].abs() < 1e-9 {
            problem.constraints.push(NodeConstraint::component(i, 2, 0.0));
        }
    }
    problem.pressures.push(PressureLoad { materials: vec![20], profile: TimeProfile::constant(p) });
    problem.contact = Some(ContactConfig::new(vec![17], vec![18], penalty, 0.2));
    problem
}

#[test]
fn pressed_blocks_transmit_the_load_with_penalty_gap() {
    let (p, eps) = (10.0, 1e5);
    let problem = blocks_problem(eps, p, 0.0);
    let mut report = ContactReport::default();
    let s = run(
        &problem,
        &Analysis::Static { time: 1.0 },
        &RunOptions::default(),
        |st: &StepState| {
            report = st.contact;
            Ok::<(), std::io::Error>(())
        },
        |_, _| {},
    )
    .unwrap();
    let u = &s.displacement;
    // Reaction at the lower block's base equals the applied force p·A = 10.
    let r = common::reactions(&problem, u, 1.0);
    let base: f64 =
        problem.mesh.nodes().iter().enumerate().filter(|(_, x)| x[2].abs() < 1e-9).map(|(i, _)| r[3 * i + 2]).sum();
    println!(
        "blocks: reaction {base:.9} (applied {p}), contact force {:.9}, area {:.6}, max penetration {:.6e} (p/ε = {:.1e}), {} active terms, {} active-set iterations",
        report.normal_force, report.area, report.max_penetration, p / eps, report.active_terms, report.iterations
    );
    assert!((base - p).abs() <= 1e-6 * p, "reaction {base}");
    assert!((report.normal_force - p).abs() <= 1e-6 * p, "contact force {}", report.normal_force);
    assert!((report.area - 1.0).abs() < 1e-9, "coaptation area {}", report.area);
    // Node-to-segment on a non-matching interface: the mean gap is p/ε_N, the local one varies.
    assert!((report.mean_penetration - p / eps).abs() <= 0.02 * p / eps, "mean gap {}", report.mean_penetration);
    assert!(report.max_penetration <= 1.5 * p / eps);
    // Uniform compression: σ_zz = −p, so the upper block top moves by the elastic shortening of both
    // blocks (2·p/E_oed with lateral rollers? no: lateral expansion is free → uniaxial: ΔL = p L/E) plus
    // the penalty gap.
    let top = problem
        .mesh
        .nodes()
        .iter()
        .enumerate()
        .filter(|(_, x)| (x[2] - 2.0).abs() < 1e-9)
        .map(|(i, _)| u[i][2])
        .fold(f64::INFINITY, f64::min);
    let elastic = 2.0 * p / 1000.0;
    println!("blocks: top displacement {top:.6e}, elastic part {elastic:.6e}");
    assert!((-top - elastic) >= 0.0 && (-top - elastic) <= 1.5 * p / eps);
}

#[test]
fn matching_interface_gap_is_exactly_p_over_eps() {
    let (p, eps) = (10.0, 1e5);
    let problem = blocks_problem_n(4, 4, eps, p, 0.0);
    let mut report = ContactReport::default();
    let s = run(
        &problem,
        &Analysis::Static { time: 1.0 },
        &RunOptions::default(),
        |st: &StepState| {
            report = st.contact;
            Ok::<(), std::io::Error>(())
        },
        |_, _| {},
    )
    .unwrap();
    println!(
        "matching blocks: max penetration {:.6e}, mean {:.6e} (p/ε = {:.1e}), force {:.9}",
        report.max_penetration,
        report.mean_penetration,
        p / eps,
        report.normal_force
    );
    assert!((report.max_penetration - p / eps).abs() <= 0.01 * p / eps);
    assert!((report.mean_penetration - p / eps).abs() <= 0.01 * p / eps);
    assert!((report.normal_force - p).abs() <= 1e-6 * p);
    // Uniform stress: σ_zz = −p in every element of both blocks.
    let flat: Vec<f64> = s.displacement.iter().flatten().copied().collect();
    let stress = centroid_stress(&problem.mesh, &problem.material, &flat);
    let worst = stress.iter().map(|s| (s[2] + p).abs()).fold(0.0, f64::max);
    println!("matching blocks: max |σ_zz + p| = {worst:e}");
    assert!(worst <= 0.01 * p);
}

#[test]
fn separated_blocks_do_not_interact_and_penalty_convergence() {
    // With an initial gap larger than the elastic motion, no contact term is active. The upper block is
    // then held only by its rollers in x and y, so pin it at the top instead of loading it.
    let mut problem = blocks_problem(1e5, 0.0, 0.5);
    let top: Vec<usize> =
        problem.mesh.nodes().iter().enumerate().filter(|(_, x)| (x[2] - 2.5).abs() < 1e-9).map(|(i, _)| i).collect();
    for &i in &top {
        problem.constraints.push(NodeConstraint::fixed_value(i, [0.0, 0.0, -0.1]));
    }
    let mut report = ContactReport::default();
    run(
        &problem,
        &Analysis::Static { time: 1.0 },
        &RunOptions::default(),
        |st: &StepState| {
            report = st.contact;
            Ok::<(), std::io::Error>(())
        },
        |_, _| {},
    )
    .unwrap();
    assert_eq!(report.active_terms, 0);
    assert_eq!(report.area, 0.0);
    // Penetration shrinks as 1/ε_N.
    let mut pens = Vec::new();
    for eps in [1e4, 1e5, 1e6] {
        let pr = blocks_problem(eps, 10.0, 0.0);
        let mut rep = ContactReport::default();
        run(
            &pr,
            &Analysis::Static { time: 1.0 },
            &RunOptions::default(),
            |st: &StepState| {
                rep = st.contact;
                Ok::<(), std::io::Error>(())
            },
            |_, _| {},
        )
        .unwrap();
        println!(
            "ε_N = {eps:e}: max penetration {:.4e}, mean {:.4e} (p/ε = {:.1e})",
            rep.max_penetration,
            rep.mean_penetration,
            10.0 / eps
        );
        pens.push(rep.mean_penetration * eps);
    }
    // The mean gap scales as 1/ε_N.
    for q in &pens {
        assert!((q - 10.0).abs() < 0.2, "{pens:?}");
    }
}

#[test]
fn dynamic_contact_reuses_the_factor() {
    // Quasi-static load stepping with contact: the factor is rebuilt only when PCG on the stored factor
    // needs too many iterations.
    let mut problem = blocks_problem(1e5, 10.0, 0.0);
    problem.pressures[0].profile = TimeProfile {
        shape: ProfileShape::PiecewiseLinear(vec![(0.0, 0.0), (1.0, 10.0)]),
        start: 0.0,
        end: 10.0,
        period: None,
        unit_to_kpa: 1.0,
    };
    let mut areas = Vec::new();
    let s = run(
        &problem,
        &Analysis::QuasiStatic { dt: 0.1, steps: 10 },
        &RunOptions::default(),
        |st: &StepState| {
            areas.push((st.step, st.contact.area, st.contact.normal_force));
            Ok::<(), std::io::Error>(())
        },
        |_, _| {},
    )
    .unwrap();
    println!(
        "quasi-static contact: {} factorisations, {} PCG iterations; last {:?}",
        s.factorisations,
        s.linear_iterations,
        areas.last()
    );
    assert_eq!(areas.len(), 11);
    let (_, area, force) = areas[10];
    assert!((area - 1.0).abs() < 1e-9 && (force - 10.0).abs() < 1e-6, "{area} {force}");
    assert!(s.factorisations <= 3, "{} factorisations", s.factorisations);
}

/// Dynamic impact of the upper block on the lower one (held at its base by whole-node constraints, so the PCG
/// product runs on the node-block matrix), solved twice: every active-set iteration to the full tolerance, and
/// with trial solves for the iterations that may not be final (the default). The accepted solution of every step
/// meets the same tolerance, so both runs agree to solver accuracy and report the same contact.
#[test]
fn trial_active_set_solves_keep_the_answer() {
    let (nodes, tets, facets) = two_blocks(4, 5, 0.02);
    let mesh = FemMesh::new_p1(&nodes, &tets, &facets).unwrap();
    let mut problem = Problem::new(mesh, Material::from_young_poisson(1000.0, 0.3, 1.0));
    for (i, x) in problem.mesh.nodes().iter().enumerate() {
        if x[2].abs() < 1e-9 {
            problem.constraints.push(NodeConstraint::fixed(i));
        }
    }
    problem.pressures.push(PressureLoad { materials: vec![20], profile: TimeProfile::constant(200.0) });
    problem.contact = Some(ContactConfig::new(vec![17], vec![18], 1e5, 0.2));
    let analysis = Analysis::Dynamic {
        dt: 0.01,
        steps: 12,
        damping: RayleighDamping { alpha: 0.0, beta: 0.01, factor: 1.0 },
        lumped_mass: false,
    };
    let go = |trial: f64| {
        let mut reports = Vec::new();
        let opts = RunOptions { active_set_trial_tolerance: trial, ..Default::default() };
        let s = run(
            &problem,
            &analysis,
            &opts,
            |st: &StepState| {
                reports.push(st.contact);
                Ok::<(), std::io::Error>(())
            },
            |_, _| {},
        )
        .unwrap();
        (s, reports)
    };
    let (full, rep_full) = go(0.0);
    let (trial, rep_trial) = go(1e-6);
    let scale = full.displacement.iter().flatten().map(|v| v.abs()).fold(0.0, f64::max);
    let diff = full
        .displacement
        .iter()
        .flatten()
        .zip(trial.displacement.iter().flatten())
        .map(|(a, b)| (a - b).abs())
        .fold(0.0, f64::max);
    println!(
        "impact: full {} PCG its, trial {} PCG its; max |Δu| {diff:e} of {scale:e}; active terms {:?}",
        full.linear_iterations,
        trial.linear_iterations,
        rep_trial.iter().map(|r| r.active_terms).collect::<Vec<_>>()
    );
    assert!(scale > 0.02, "the blocks close the gap: max |u| {scale}");
    assert!(rep_full.iter().map(|r| r.iterations).max().unwrap() >= 2, "several active-set iterations occur");
    assert!(rep_full.iter().any(|r| r.active_terms > 0));
    assert!(diff <= 1e-6 * scale, "max |Δu| {diff:e}");
    for (a, b) in rep_full.iter().zip(&rep_trial) {
        assert_eq!(a.active_terms, b.active_terms);
        assert!((a.normal_force - b.normal_force).abs() <= 1e-5 * a.normal_force.abs().max(1e-9));
    }
    assert!(trial.linear_iterations <= full.linear_iterations);
}
