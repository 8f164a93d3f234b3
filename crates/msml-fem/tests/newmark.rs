//! Verification 6–8: Newmark energy conservation and period elongation, Rayleigh SDOF decay, and the
//! static limit of Rayleigh damping (defect 1 of the original solver).

mod common;
use msml_fem::*;

/// SDOF m ü + c u̇ + k u = 0 with the library's Newmark constants; returns the displacement history.
fn sdof(m: f64, c: f64, k: f64, dt: f64, steps: usize, u0: f64) -> (Vec<f64>, Vec<f64>) {
    let nm = NewmarkConstants::average_acceleration(dt);
    let (mut u, mut v, mut a) = (vec![u0], vec![0.0], vec![-k * u0 / m]);
    let keff = k + nm.a0 * m + nm.a1 * c;
    let mut hist = vec![u0];
    let mut vel = vec![0.0];
    for _ in 0..steps {
        let (hm, hc) = nm.history(&u, &v, &a);
        let r = m * hm[0] + c * hc[0];
        let un = [r / keff];
        nm.finish_step(&mut u, &mut v, &mut a, &un);
        hist.push(u[0]);
        vel.push(v[0]);
    }
    (hist, vel)
}

#[test]
fn newmark_constants_match_hiflow() {
    let c = NewmarkConstants::average_acceleration(0.05);
    let want = [1600.0, 40.0, 80.0, 1.0, 1.0, 0.0, 0.025, 0.025];
    let got = [c.a0, c.a1, c.a2, c.a3, c.a4, c.a5, c.a6, c.a7];
    for (g, w) in got.iter().zip(want) {
        assert!((g - w).abs() < 1e-12, "{got:?}");
    }
}

#[test]
fn sdof_energy_conserved_and_period_elongation_matches_formula() {
    for (wdt, want) in [(0.1, 1.000833), (0.5, 1.020497), (1.0, 1.078405)] {
        let (u, v) = sdof(1.0, 0.0, 1.0, wdt, 1000, 1.0);
        let e0 = 0.5;
        let drift = u.iter().zip(&v).map(|(u, v)| ((0.5 * v * v + 0.5 * u * u) - e0).abs() / e0).fold(0.0, f64::max);
        // u_n = A cos(θ n + φ) exactly ⇒ u_{n+1} + u_{n−1} = 2 cos θ u_n; least-squares estimate of cos θ.
        let (mut num, mut den) = (0.0, 0.0);
        for n in 1..u.len() - 1 {
            num += (u[n + 1] + u[n - 1]) * u[n];
            den += 2.0 * u[n] * u[n];
        }
        let theta = (num / den).acos();
        let ratio = wdt / theta;
        let formula = wdt / (2.0 * (wdt / 2.0).atan());
        println!("ωΔt = {wdt}: energy drift {drift:e}, T̄/T = {ratio:.7} (formula {formula:.7}, doc {want})");
        assert!(drift <= 1e-10);
        assert!((ratio - formula).abs() <= 1e-4 && (formula - want).abs() < 1e-6);
    }
}

#[test]
fn rayleigh_sdof_amplitude_ratio() {
    let damping = RayleighDamping { alpha: 0.5, beta: 0.5, factor: 1.0 };
    let zeta = damping.damping_ratio(1.0);
    assert!((zeta - 0.5).abs() < 1e-15);
    let wd = (1.0 - zeta * zeta).sqrt();
    assert!((wd - 0.866025).abs() < 1e-6);
    let td = 2.0 * std::f64::consts::PI / wd;
    let dt = 0.01;
    let (u, v) = sdof(1.0, damping.factor * (damping.alpha + damping.beta), 1.0, dt, 2000, 1.0);
    // Exact free decay u(t) = e^{−ζt}(cos ω_d t + ζ/ω_d sin ω_d t): u(T_d)/u(0) = e^{−2πζ/√(1−ζ²)}.
    // Cubic Hermite interpolation of the discrete solution at T_d.
    let n = (td / dt).floor() as usize;
    let s = td / dt - n as f64;
    let h00 = 2.0 * s.powi(3) - 3.0 * s * s + 1.0;
    let h10 = s.powi(3) - 2.0 * s * s + s;
    let h01 = -2.0 * s.powi(3) + 3.0 * s * s;
    let h11 = s.powi(3) - s * s;
    let ut = h00 * u[n] + h10 * dt * v[n] + h01 * u[n + 1] + h11 * dt * v[n + 1];
    let ratio = ut / u[0];
    let want = (-2.0 * std::f64::consts::PI * zeta / wd).exp();
    println!("Rayleigh SDOF: amplitude ratio {ratio:.6} (exact {want:.6}, doc 0.026580)");
    assert!((want - 0.026580).abs() < 1e-6);
    assert!(((ratio - want) / want).abs() <= 1e-3);
}

fn block_problem(order: ElementOrder) -> Problem {
    let g = generate::box_mesh([8, 2, 2], [4.0, 1.0, 1.0]);
    let facets = g.facets(|c, n| ((c[2] - 1.0).abs() < 1e-9 && n[2] > 0.5).then_some(20));
    let mut mesh = FemMesh::new_p1(&g.nodes, &g.tets, &facets).unwrap();
    if order == ElementOrder::P2 {
        mesh = mesh.elevate_p2();
    }
    Problem::new(mesh, Material::from_young_poisson(1000.0, 0.3, 1.0))
}

#[test]
fn mesh_energy_conserved_undamped_over_1000_steps() {
    for order in [ElementOrder::P1, ElementOrder::P2] {
        let problem = block_problem(order);
        let sys = assemble(&problem.mesh, &problem.material, false);
        // Smooth initial displacement (bending-like), free vibration without constraints.
        let u0: Vec<[f64; 3]> =
            problem.mesh.nodes().iter().map(|p| [0.0, 0.0, 0.01 * (p[0] / 4.0).powi(2) + 0.003 * p[1]]).collect();
        let opts = RunOptions { initial_displacement: Some(u0), ..Default::default() };
        let mut energies = Vec::new();
        let an = Analysis::Dynamic { dt: 0.02, steps: 1000, damping: RayleighDamping::NONE, lumped_mass: false };
        run(
            &problem,
            &an,
            &opts,
            |st: &StepState| {
                let u: Vec<f64> = st.displacement.iter().flatten().copied().collect();
                let v: Vec<f64> = st.velocity.unwrap().iter().flatten().copied().collect();
                let mut mv = vec![0.0; v.len()];
                sys.mass.mul_vec(&v, &mut mv);
                let kin: f64 = 0.5 * v.iter().zip(&mv).map(|(a, b)| a * b).sum::<f64>();
                energies.push(kin + strain_energy(&sys.stiffness, &u));
                Ok::<(), std::io::Error>(())
            },
            |_, _| {},
        )
        .unwrap();
        let e0 = energies[0];
        let drift = energies.iter().map(|e| (e - e0).abs() / e0).fold(0.0, f64::max);
        println!("{order:?} mesh free vibration: {} states, energy {e0:.6e}, max rel drift {drift:e}", energies.len());
        assert_eq!(energies.len(), 1001);
        assert!(drift <= 1e-10);
    }
}

#[test]
fn damped_constant_load_converges_to_static_solution() {
    let mut problem = block_problem(ElementOrder::P1);
    // Soft material: keeps ω_max small so the undissipated high modes decay within a few thousand steps.
    problem.material = Material::from_young_poisson(100.0, 0.3, 1.0);
    for (i, p) in problem.mesh.nodes().iter().enumerate() {
        if p[0].abs() < 1e-9 {
            problem.constraints.push(NodeConstraint::fixed(i));
        }
    }
    problem.pressures.push(PressureLoad { materials: vec![20], profile: TimeProfile::constant(1.0) });
    let u_static = common::run_static(&problem);
    let tip_static = u_static.iter().map(|u| u[2]).fold(0.0, f64::min);
    // Average acceleration has no numerical dissipation at high frequency: stiffness-proportional
    // damping of a mode with β ω² Δt ≫ 1 decays only like |1 − 4/(βω²Δt)| per step, so the runs are
    // long (the mesh is small, so this is cheap).
    for (alpha, beta, dt, steps) in
        [(0.5, 0.5, 0.05, 3000), (2.0, 0.1, 0.1, 1500), (0.1, 1.0, 0.02, 5000), (0.5, 0.5, 0.1, 2500)]
    {
        let an =
            Analysis::Dynamic { dt, steps, damping: RayleighDamping { alpha, beta, factor: 1.0 }, lumped_mass: false };
        let s = run(&problem, &an, &RunOptions { output_every: 0, ..Default::default() }, common::no_output, |_, _| {})
            .unwrap();
        let res = common::free_residual(&problem, &s.displacement, 1.0);
        let tip = s.displacement.iter().map(|u| u[2]).fold(0.0, f64::min);
        println!("α={alpha} β={beta} Δt={dt}: ‖Ku∞ − f‖/‖f‖ = {res:e}, tip {tip:.6e} vs static {tip_static:.6e}; {} factorisation(s)", s.factorisations);
        assert!(res <= 1e-8, "static limit violated: {res}");
        assert!(((tip - tip_static) / tip_static).abs() < 1e-7);
        assert_eq!(s.factorisations, 1, "K_eff must be factored once");
    }
}
