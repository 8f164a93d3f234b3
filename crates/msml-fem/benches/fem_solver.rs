//! Timing of the solver on P0067-sized meshes (~22k nodes, ~67k tets, ~66k dofs):
//! assembly, factorisation, per-step solve, and 400-step Newmark runs without and with contact.
//! Run: `cargo bench -p msml-fem --bench fem_solver` (prints a Markdown table).

use msml_fem::*;
use std::time::Instant;

fn peak_rss_mb() -> f64 {
    std::fs::read_to_string("/proc/self/status")
        .ok()
        .and_then(|s| {
            s.lines()
                .find(|l| l.starts_with("VmHWM:"))
                .and_then(|l| l.split_whitespace().nth(1).and_then(|v| v.parse::<f64>().ok()))
        })
        .map(|kb| kb / 1024.0)
        .unwrap_or(f64::NAN)
}

/// A leaflet-like curved shell, 0.5 mm thick, clamped along one curved edge (ramped displacement on
/// the opposite edge) with a pressure pulse on the lower surface.
fn shell_problem() -> Problem {
    let g = generate::curved_shell([140, 80, 1], 15.0, 2.5, 15.0, 0.5);
    let facets = g.facets(|c, n| {
        let r = (c[0] * c[0] + c[2] * c[2]).sqrt();
        let radial = (n[0] * c[0] + n[2] * c[2]) / r;
        if radial < -0.5 {
            Some(20)
        } else if radial > 0.5 {
            Some(17)
        } else {
            Some(10)
        }
    });
    let mesh = FemMesh::new_p1(&g.nodes, &g.tets, &facets).unwrap();
    let mut p = Problem::new(mesh, Material::from_young_poisson(2350.0, 0.488, 1.0));
    for (i, x) in p.mesh.nodes().iter().enumerate() {
        if x[1].abs() < 1e-9 {
            p.constraints.push(NodeConstraint::fixed(i));
        } else if (x[1] - 15.0).abs() < 1e-9 {
            p.constraints.push(NodeConstraint::ramped(i, [0.0, -1.0, 0.5]));
        }
    }
    p.pressures.push(PressureLoad { materials: vec![20], profile: TimeProfile::legacy_pulse_mmhg(0.25, 0.05, 0.0, 20.0) });
    p
}

/// Two curved plates (material 17 facing 18, gap 0.3 mm) pushed together by pressure; ~22k nodes.
fn contact_problem() -> Problem {
    let plate = |z0: f64| {
        generate::mapped_box([100, 55, 1], [20.0, 12.0, 0.5], move |p| [p[0], p[1], z0 + p[2] + 0.01 * (p[0] - 10.0).powi(2)])
    };
    let a = plate(0.0);
    let b = plate(0.8);
    let fa = a.facets(|c, n| {
        let _ = c;
        if n[2] > 0.5 { Some(17) } else if n[2] < -0.5 { Some(20) } else { Some(10) }
    });
    let fb = b.facets(|_, n| if n[2] < -0.5 { Some(18) } else if n[2] > 0.5 { Some(21) } else { Some(10) });
    let off = a.nodes.len();
    let mut nodes = a.nodes.clone();
    nodes.extend_from_slice(&b.nodes);
    let mut tets = a.tets.clone();
    tets.extend(b.tets.iter().map(|t| t.map(|v| v + off)));
    let mut facets = fa;
    facets.extend(fb.into_iter().map(|(f, m)| (f.map(|v| v + off), m)));
    let mesh = FemMesh::new_p1(&nodes, &tets, &facets).unwrap();
    let mut p = Problem::new(mesh, Material::from_young_poisson(2350.0, 0.488, 1.0));
    for (i, x) in p.mesh.nodes().iter().enumerate() {
        if x[0].abs() < 1e-9 || (x[0] - 20.0).abs() < 1e-9 {
            p.constraints.push(NodeConstraint::fixed(i));
        }
    }
    let pulse = TimeProfile {
        shape: ProfileShape::PiecewiseLinear(vec![(0.0, 0.0), (2.0, 40.0), (20.0, 40.0)]),
        start: 0.0,
        end: 20.0,
        period: None,
        unit_to_kpa: MMHG_TO_KPA,
    };
    p.pressures.push(PressureLoad { materials: vec![20, 21], profile: pulse });
    p.contact = Some(ContactConfig::new(vec![17], vec![18], 1700.0, 0.7));
    p
}

fn main() {
    let threads = rayon::current_num_threads();
    println!("threads: {threads}");
    let p = shell_problem();
    println!("shell mesh: {} nodes, {} tets, {} dofs", p.mesh.n_nodes(), p.mesh.n_tets(), p.mesh.n_dofs());
    let t = Instant::now();
    let sys = assemble(&p.mesh, &p.material, false);
    let t_asm = t.elapsed().as_secs_f64();
    println!("assembly K+M: {:.3} s (nnz {})", t_asm, sys.stiffness.nnz());
    let nm = NewmarkConstants::average_acceleration(0.05);
    let keff = sys.stiffness.combine(&[(1.0 + nm.a1 * 0.5, &sys.stiffness), (nm.a0 + nm.a1 * 0.5, &sys.mass)]);
    let t = Instant::now();
    let f = CholeskyFactor::factor(&keff).unwrap();
    let t_fac = t.elapsed().as_secs_f64();
    println!("Cholesky (symbolic + numeric) of K_eff: {:.3} s", t_fac);
    let t = Instant::now();
    let f2 = f.refactor(&keff).unwrap();
    println!("numeric refactorisation: {:.3} s", t.elapsed().as_secs_f64());
    let mut b = vec![1.0; keff.n];
    let t = Instant::now();
    for _ in 0..10 {
        f2.solve_in_place(&mut b);
    }
    println!("triangular solves: {:.2} ms each", t.elapsed().as_secs_f64() * 100.0);

    let an = Analysis::Dynamic { dt: 0.05, steps: 400, damping: RayleighDamping { alpha: 0.5, beta: 0.5, factor: 1.0 }, lumped_mass: false };
    let t = Instant::now();
    let s = run(&p, &an, &RunOptions { output_every: 5, ..Default::default() }, |_st: &StepState| Ok::<(), std::io::Error>(()), |_, _| {}).unwrap();
    let total = t.elapsed().as_secs_f64();
    println!(
        "400-step Newmark run (no contact): total {:.2} s, assembly {:.2} s, factorisation {:.2} s ({}×), stepping {:.2} s = {:.1} ms/step",
        total, s.assembly_seconds, s.factorisation_seconds, s.factorisations, s.stepping_seconds, 1e3 * s.stepping_seconds / 400.0
    );
    let opts_cg = RunOptions {
        output_every: 5,
        linear_solver: LinearSolver::cg_from_hiflow("SGAUSS_SEIDEL", 1500, 1e-8, 1e-20).unwrap(),
        ..Default::default()
    };
    let an40 = Analysis::Dynamic { dt: 0.05, steps: 40, damping: RayleighDamping { alpha: 0.5, beta: 0.5, factor: 1.0 }, lumped_mass: false };
    let t = Instant::now();
    let s = run(&p, &an40, &opts_cg, |_st: &StepState| Ok::<(), std::io::Error>(()), |_, _| {}).unwrap();
    println!(
        "40-step run with CG + SGAUSS_SEIDEL (abs tol 1e-8): total {:.2} s, {:.1} ms/step, {} CG iterations",
        t.elapsed().as_secs_f64(),
        1e3 * s.stepping_seconds / 40.0,
        s.linear_iterations
    );

    let pc = contact_problem();
    println!("contact mesh: {} nodes, {} tets, {} dofs", pc.mesh.n_nodes(), pc.mesh.n_tets(), pc.mesh.n_dofs());
    let t = Instant::now();
    let mut max_area: f64 = 0.0;
    let mut last = ContactReport::default();
    let s = run(&pc, &an, &RunOptions { output_every: 5, ..Default::default() }, |st: &StepState| {
        max_area = max_area.max(st.contact.area);
        last = st.contact;
        Ok::<(), std::io::Error>(())
    }, |_, _| {})
    .unwrap();
    let total = t.elapsed().as_secs_f64();
    println!(
        "400-step Newmark run with contact: total {:.2} s, factorisation {:.2} s ({}×), stepping {:.2} s = {:.1} ms/step, {} PCG iterations; final contact area {:.2} mm² (max {:.2}), {} active terms, max penetration {:.4} mm",
        total, s.factorisation_seconds, s.factorisations, s.stepping_seconds, 1e3 * s.stepping_seconds / 400.0, s.linear_iterations,
        last.area, max_area, last.active_terms, last.max_penetration
    );
    println!("peak RSS: {:.0} MB", peak_rss_mb());
}
