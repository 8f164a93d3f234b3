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
    p.pressures
        .push(PressureLoad { materials: vec![20], profile: TimeProfile::legacy_pulse_mmhg(0.25, 0.05, 0.0, 20.0) });
    p
}

/// Two curved plates (material 17 facing 18, gap 0.3 mm) pushed together by pressure; ~22k nodes.
fn contact_problem() -> Problem {
    let plate = |z0: f64| {
        generate::mapped_box([100, 55, 1], [20.0, 12.0, 0.5], move |p| {
            [p[0], p[1], z0 + p[2] + 0.01 * (p[0] - 10.0).powi(2)]
        })
    };
    let a = plate(0.0);
    let b = plate(0.8);
    let fa = a.facets(|c, n| {
        let _ = c;
        if n[2] > 0.5 {
            Some(17)
        } else if n[2] < -0.5 {
            Some(20)
        } else {
            Some(10)
        }
    });
    let fb = b.facets(|_, n| {
        if n[2] < -0.5 {
            Some(18)
        } else if n[2] > 0.5 {
            Some(21)
        } else {
            Some(10)
        }
    });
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
    // `cargo bench --bench fem_solver -- contact` runs only the contact case, `-- shell` only the shell.
    let args: Vec<String> = std::env::args().collect();
    let only = |name: &str| {
        !args.iter().any(|a| a == "contact" || a == "shell" || a == "p0067") || args.iter().any(|a| a == name)
    };
    if only("p0067") {
        p0067_bench();
    }
    if only("shell") {
        shell_bench();
    }
    if only("contact") {
        contact_bench();
    }
    println!("peak RSS: {:.0} MB", peak_rss_mb());
}

fn shell_bench() {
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

    let an = Analysis::Dynamic {
        dt: 0.05,
        steps: 400,
        damping: RayleighDamping { alpha: 0.5, beta: 0.5, factor: 1.0 },
        lumped_mass: false,
    };
    let t = Instant::now();
    let s = run(
        &p,
        &an,
        &RunOptions { output_every: 5, ..Default::default() },
        |_st: &StepState| Ok::<(), std::io::Error>(()),
        |_, _| {},
    )
    .unwrap();
    let total = t.elapsed().as_secs_f64();
    println!(
        "400-step Newmark run (no contact): total {:.2} s, assembly {:.2} s, factorisation {:.2} s ({}×), stepping {:.2} s = {:.1} ms/step",
        total, s.assembly_seconds, s.factorisation_seconds, s.factorisations, s.stepping_seconds, 1e3 * s.stepping_seconds / 400.0
    );
    let opts_cg = RunOptions {
        output_every: 5,
        linear_solver: LinearSolver::cg_from_names("SGAUSS_SEIDEL", 1500, 1e-8, 1e-20).unwrap(),
        ..Default::default()
    };
    let an40 = Analysis::Dynamic {
        dt: 0.05,
        steps: 3,
        damping: RayleighDamping { alpha: 0.5, beta: 0.5, factor: 1.0 },
        lumped_mass: false,
    };
    let t = Instant::now();
    let s = run(&p, &an40, &opts_cg, |_st: &StepState| Ok::<(), std::io::Error>(()), |_, _| {}).unwrap();
    println!(
        "3-step run with CG + SGAUSS_SEIDEL (abs tol 1e-8): total {:.2} s, {:.1} ms/step, {} CG iterations",
        t.elapsed().as_secs_f64(),
        1e3 * s.stepping_seconds / 3.0,
        s.linear_iterations
    );
}

fn contact_bench() {
    // 100 steps by default: the plates chatter (impact with ρ = 1), which makes this the slow case.
    let an = Analysis::Dynamic {
        dt: 0.05,
        steps: 100,
        damping: RayleighDamping { alpha: 0.5, beta: 0.5, factor: 1.0 },
        lumped_mass: false,
    };
    let pc = contact_problem();
    println!("contact mesh: {} nodes, {} tets, {} dofs", pc.mesh.n_nodes(), pc.mesh.n_tets(), pc.mesh.n_dofs());
    let t = Instant::now();
    let mut max_area: f64 = 0.0;
    let mut last = ContactReport::default();
    let steps: usize = std::env::var("FEM_BENCH_STEPS").ok().and_then(|v| v.parse().ok()).unwrap_or(100);
    let an = match an {
        Analysis::Dynamic { dt, damping, lumped_mass, .. } => Analysis::Dynamic { dt, steps, damping, lumped_mass },
        other => other,
    };
    let verbose = std::env::var("FEM_BENCH_VERBOSE").is_ok();
    let s = run(
        &pc,
        &an,
        &RunOptions { output_every: if verbose { 1 } else { 5 }, ..Default::default() },
        |st: &StepState| {
            max_area = max_area.max(st.contact.area);
            last = st.contact;
            if verbose {
                eprintln!(
                    "  step {} t={:.2}: its {} facts {} contact {:?}",
                    st.step, st.time, st.linear_iterations, st.factorisations, st.contact
                );
            }
            Ok::<(), std::io::Error>(())
        },
        |step, _| {
            if step % 50 == 0 {
                eprintln!("  step {step}: {:.1} s", t.elapsed().as_secs_f64());
            }
        },
    )
    .unwrap();
    let total = t.elapsed().as_secs_f64();
    println!(
        "plates Newmark run with contact: total {:.2} s, factorisation {:.2} s ({}×), stepping {:.2} s = {:.1} ms/step, {} PCG iterations; steps {}; final contact area {:.2} mm² (max {:.2}), {} active terms, max penetration {:.4} mm",
        total, s.factorisation_seconds, s.factorisations, s.stepping_seconds, 1e3 * s.stepping_seconds / steps as f64, s.linear_iterations, steps,
        last.area, max_area, last.active_terms, last.max_penetration
    );
}

const P0067: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/../../../shared/data/mitral/P0067/msml-reference/");

/// Reads the HiFlow3 UCD `.inp` (IncMV dialect): nodes, boundary triangles with materials, tets.
fn read_inp(path: &str) -> (Vec<[f64; 3]>, Vec<[usize; 4]>, Vec<([usize; 3], i32)>) {
    let text = std::fs::read_to_string(path).expect("P0067 mesh");
    let mut lines = text.lines().filter(|l| !l.trim().is_empty() && !l.starts_with('#'));
    let head: Vec<usize> = lines.next().unwrap().split_whitespace().map(|v| v.parse().unwrap()).collect();
    let mut ids = std::collections::BTreeMap::new();
    let mut nodes = Vec::new();
    for _ in 0..head[0] {
        let f: Vec<&str> = lines.next().unwrap().split_whitespace().collect();
        ids.insert(f[0].parse::<i64>().unwrap(), nodes.len());
        nodes.push([f[1].parse().unwrap(), f[2].parse().unwrap(), f[3].parse().unwrap()]);
    }
    let (mut tets, mut tris) = (Vec::new(), Vec::new());
    for _ in 0..head[1] {
        let f: Vec<&str> = lines.next().unwrap().split_whitespace().collect();
        let mat: i32 = f[1].parse().unwrap();
        let v: Vec<usize> = f[3..].iter().map(|x| ids[&x.parse::<i64>().unwrap()]).collect();
        match f[2] {
            "tet" => tets.push([v[0], v[1], v[2], v[3]]),
            "tri" => tris.push(([v[0], v[1], v[2]], mat)),
            _ => {}
        }
    }
    (nodes, tets, tris)
}

/// Triplets of a BC-data block, e.g. `dDPoints`.
fn bc_block(xml: &str, tag: &str) -> Vec<[f64; 3]> {
    let open = format!("<{tag}>");
    let close = format!("</{tag}>");
    let a = xml.find(&open).unwrap() + open.len();
    let b = xml[a..].find(&close).unwrap() + a;
    xml[a..b]
        .split(';')
        .filter(|t| !t.trim().is_empty())
        .map(|t| {
            let v: Vec<f64> = t.split(',').map(|x| x.trim().parse().unwrap()).collect();
            [v[0], v[1], v[2]]
        })
        .collect()
}

/// The P0067 scenario: shared IncMV mesh, the reference ring displacements and chordae forces, the
/// scene's material, Rayleigh damping, pressure pulse (probable intent) and 17/18 contact, 400 steps.
fn p0067_bench() {
    let (nodes, tets, tris) = read_inp(&format!("{P0067}mvVolumeMesh3D_hf3inp_apr10.inp"));
    let t = Instant::now();
    let mesh = FemMesh::new_p1(&nodes, &tets, &tris).unwrap();
    println!(
        "P0067 mesh: {} nodes, {} tets, {} facets, {} reoriented ({:.2} s)",
        mesh.n_nodes(),
        mesh.n_tets(),
        mesh.facets().len(),
        mesh.reoriented_tets(),
        t.elapsed().as_secs_f64()
    );
    let xml = std::fs::read_to_string(format!("{P0067}bcdata.xml")).unwrap();
    let pts = bc_block(&xml, "dDPoints");
    let disp = bc_block(&xml, "dDisplacements");
    let cpts = bc_block(&xml, "nBCPoints");
    let cforce = bc_block(&xml, "nBCForce_ScaleAndDirection");
    let mapped = map_points_to_nodes(&mesh, &pts);
    let maxd = mapped.iter().map(|m| m.distance).fold(0.0, f64::max);
    let cmapped = map_points_to_nodes(&mesh, &cpts);
    let material = Material { lambda: 32112.4551971, mu: 789.650537634, density: 1.0 };
    let mut p = Problem::new(mesh, material);
    let mut seen = std::collections::BTreeMap::new();
    for (m, d) in mapped.iter().zip(&disp) {
        // Two BC points may snap to one node; keep the first (the exporter will report these).
        if seen.insert(m.node, *d).is_none() {
            p.constraints.push(NodeConstraint::ramped(m.node, *d));
        }
    }
    println!(
        "ring BCs: {} points → {} nodes (max snap distance {:.3} mm); {} chordae",
        pts.len(),
        seen.len(),
        maxd,
        cpts.len()
    );
    for (m, f) in cmapped.iter().zip(&cforce) {
        p.point_forces.push(PointForce {
            target: PointTarget::Node(m.node),
            force: f.map(|c| 120.0 * c),
            profile: TimeProfile::constant(1.0),
        });
    }
    p.pressures
        .push(PressureLoad { materials: vec![20], profile: TimeProfile::legacy_pulse_mmhg(0.25, 3.0, 2.0, 20.0) });
    p.pressures
        .push(PressureLoad { materials: vec![17, 18], profile: TimeProfile::legacy_pulse_mmhg(0.75, 0.0, 2.0, 20.0) });
    p.contact = Some(ContactConfig::new(vec![17], vec![18], 1700.0, 0.7));
    {
        let sys = assemble(&p.mesh, &p.material, false);
        let nm = NewmarkConstants::average_acceleration(0.05);
        let keff = sys.stiffness.combine(&[(1.0 + nm.a1 * 0.5, &sys.stiffness), (nm.a0 + nm.a1 * 0.5, &sys.mass)]);
        let t = Instant::now();
        let f = CholeskyFactor::factor(&keff).unwrap();
        let tf = t.elapsed().as_secs_f64();
        let mut b = vec![1.0; keff.n];
        let t = Instant::now();
        for _ in 0..10 {
            f.solve_in_place(&mut b);
        }
        println!(
            "P0067 K_eff ({} dofs, nnz {}): factorisation {:.3} s, solve {:.2} ms",
            keff.n,
            keff.nnz(),
            tf,
            t.elapsed().as_secs_f64() * 100.0
        );
    }
    let steps: usize = std::env::var("FEM_BENCH_STEPS").ok().and_then(|v| v.parse().ok()).unwrap_or(400);
    let an = Analysis::Dynamic {
        dt: 0.05,
        steps,
        damping: RayleighDamping { alpha: 0.5, beta: 0.5, factor: 1.0 },
        lumped_mass: false,
    };
    let verbose = std::env::var("FEM_BENCH_VERBOSE").is_ok();
    let t = Instant::now();
    let mut max_area: f64 = 0.0;
    let mut max_active: f64 = 0.0;
    let mut last = ContactReport::default();
    let mut umax: f64 = 0.0;
    let s = run(
        &p,
        &an,
        &RunOptions { output_every: 5, ..Default::default() },
        |st: &StepState| {
            max_area = max_area.max(st.contact.area);
            max_active = max_active.max(st.contact.active_area);
            last = st.contact;
            umax = st.displacement.iter().map(|u| (u[0] * u[0] + u[1] * u[1] + u[2] * u[2]).sqrt()).fold(0.0, f64::max);
            if verbose {
                eprintln!(
                    "  step {} t={:.2}: its {} facts {} |u|max {:.3} contact {:?}",
                    st.step, st.time, st.linear_iterations, st.factorisations, umax, st.contact
                );
            }
            Ok::<(), std::io::Error>(())
        },
        |_, _| {},
    )
    .unwrap();
    let total = t.elapsed().as_secs_f64();
    println!(
        "P0067 {steps}-step Newmark run with contact: total {:.2} s, assembly {:.2} s, factorisation {:.2} s ({}×), stepping {:.2} s = {:.1} ms/step, {} PCG iterations",
        total, s.assembly_seconds, s.factorisation_seconds, s.factorisations, s.stepping_seconds, 1e3 * s.stepping_seconds / steps as f64, s.linear_iterations
    );
    println!(
        "P0067 final: |u|max {:.3} mm; coaptation area (gap ≤ 0.7 mm) {:.1} mm² (max {:.1}), penetrating area {:.1} mm² (max {:.1}), {} active terms, max penetration {:.4} mm",
        umax, last.area, max_area, last.active_area, max_active, last.active_terms, last.max_penetration
    );
}
