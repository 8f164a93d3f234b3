//! Newton solver variants on the Abaqus-deck cantilever (docs/benchmarks.md, "nonlinear Newton"): the model of
//! `cargo bench -p msml-abaqus --bench cantilever_ccx` (Kuhn-split box 10 × 1.5 × 2.5 mm clamped at x = 0,
//! neo-Hooke C10 = 50 kPa, D1 = 0.002 /kPa, follower pressure 0.6 kPa on the top face, one step with initial
//! increment 0.05, minimum 1e-6, maximum 0.25) built directly, solved with several linear-solver and increment
//! strategies. Prints, per variant, increments, Newton iterations per increment, factorisations, GMRES
//! iterations, process CPU time (user + system, from /proc/self/stat: the machine is shared) and the mean tip
//! deflection, so that iteration counts can be compared independently of the machine load.
//!
//! `cargo bench -p msml-fem --bench nl_newton` with env `N=nx,ny,nz` (default 40,6,10 = 14,400 tets; the
//! Abaqus bench's 80,12,20 is 115,200), `P` (pressure, default 0.6), `V` (comma-separated variant names, default
//! all: lu, chol, krylov, krylov-x, lu-x).

use msml_fem::generate::box_mesh;
use msml_fem::nonlinear::*;
use msml_fem::FemMesh;
use std::time::Instant;

fn cpu_seconds() -> f64 {
    let s = std::fs::read_to_string("/proc/self/stat").unwrap_or_default();
    // Fields after the parenthesised command: utime is the 14th, stime the 15th field (clock ticks, 100 Hz).
    let rest = s.rsplit_once(')').map_or("", |x| x.1);
    let f: Vec<&str> = rest.split_whitespace().collect();
    let field = |i: usize| f.get(i).and_then(|x| x.parse::<f64>().ok()).unwrap_or(f64::NAN);
    if f.len() > 13 {
        // rest starts at field 3 (state): utime = field 14, stime = field 15.
        (field(11) + field(12)) / 100.0
    } else {
        f64::NAN
    }
}

fn main() {
    let n: Vec<usize> =
        std::env::var("N").map_or(vec![40, 6, 10], |v| v.split(',').map(|x| x.parse().unwrap()).collect());
    let pressure: f64 = std::env::var("P").ok().and_then(|v| v.parse().ok()).unwrap_or(0.6);
    let (l, b, h) = (10.0, 1.5, 2.5);
    let g = box_mesh([n[0], n[1], n[2]], [l, b, h]);
    let facets = g.facets(|c, nrm| ((c[2] - h).abs() < 1e-9 && nrm[2] > 0.5).then_some(1));
    let mesh = FemMesh::new_p1(&g.nodes, &g.tets, &facets).unwrap();
    let nodes = mesh.nodes().to_vec();
    let top = mesh.facets_with_material(&[1]);
    let tip: Vec<usize> = (0..nodes.len()).filter(|&i| (nodes[i][0] - l).abs() < 1e-9).collect();
    let mut p = NlProblem::new(mesh.clone(), NlMaterial::NeoHooke { c10: 50.0, d1: 0.002 }, 0.0);
    for (i, x) in nodes.iter().enumerate() {
        if x[0].abs() < 1e-12 {
            for c in 0..3 {
                p.prescribed.push(PrescribedDof { node: i, component: c });
            }
        }
    }
    p.pressures.push(PressureSet { facets: top, follower: true });
    let mut st = NlStep::static_step(&p, 0.05);
    st.min_increment = 1e-6;
    st.max_increment = 0.25;
    st.max_increments = 1000;
    st.pressures = vec![pressure];
    println!(
        "cantilever {n:?}: {} tets, {} dofs, pressure {pressure} kPa, load {:?}",
        mesh.n_tets(),
        mesh.n_dofs(),
        std::fs::read_to_string("/proc/loadavg").unwrap_or_default().trim()
    );
    let all = "lu,chol,krylov,krylov-x,lu-x".to_string();
    let wanted = std::env::var("V").unwrap_or(all);
    println!("\n| variant | increments | Newton its (per increment) | factorisations | GMRES its | assembly [s] | factor+solve [s] | CPU [s] | wall [s] | mean tip u_z [mm] |");
    println!("|---|---|---|---|---|---|---|---|---|---|");
    for v in wanted.split(',') {
        let base = NlOptions::default();
        let (tangent, sym, extrapolate) = match v {
            "lu" => (TangentUpdate::Full, false, false),
            "lu-x" => (TangentUpdate::Full, false, true),
            "chol" => (TangentUpdate::Full, true, false),
            "krylov" => (TangentUpdate::Krylov { refactor_after: 20 }, false, false),
            "krylov-x" => (TangentUpdate::Krylov { refactor_after: 20 }, false, true),
            other => {
                let r: usize = other.strip_prefix("krylov").and_then(|x| x.parse().ok()).expect("variant name");
                (TangentUpdate::Krylov { refactor_after: r }, false, true)
            }
        };
        let o = NlOptions { tangent, symmetric_pressure_stiffness: sym, extrapolate, ..base };
        let mut per = Vec::new();
        let (c0, t0) = (cpu_seconds(), Instant::now());
        let s = solve_nonlinear::<std::io::Error, _>(&p, std::slice::from_ref(&st), &o, |inc| {
            per.push(inc.iterations);
            Ok(())
        });
        let (cpu, wall) = (cpu_seconds() - c0, t0.elapsed().as_secs_f64());
        match s {
            Ok(s) => {
                let tip_z = tip.iter().map(|&i| s.displacement[3 * i + 2]).sum::<f64>() / tip.len() as f64;
                println!(
                    "| {v} | {} | {} ({per:?}) | {} | {} | {:.2} | {:.2} | {cpu:.2} | {wall:.2} | {tip_z:.7} |",
                    s.iterations.len(),
                    per.iter().sum::<usize>(),
                    s.factorisations,
                    s.krylov_iterations,
                    s.assembly_seconds,
                    s.solve_seconds,
                );
            }
            Err(e) => println!("| {v} | failed: {e} | | | | | | {cpu:.2} | {wall:.2} | |"),
        }
    }
}
