//! Verification 4a/4b: Lamé thick sphere (a = 1, b = 2, p = 1, E = 1) on an octant with symmetry BCs.

use msml_fem::*;

const A: f64 = 1.0;
const B: f64 = 2.0;

fn exact_ur(r: f64, nu: f64) -> f64 {
    A.powi(3) / (B.powi(3) - A.powi(3)) * ((1.0 - 2.0 * nu) * r + (1.0 + nu) * B.powi(3) / (2.0 * r * r))
}

/// Mean radial displacement at the inner and outer surface nodes.
fn lame(order: ElementOrder, n_surface: usize, n_radial: usize, nu: f64) -> (f64, f64, usize) {
    let g = generate::sphere_octant(A, B, n_surface, n_radial);
    let facets = g.facets(|c, n| {
        let r = (c[0] * c[0] + c[1] * c[1] + c[2] * c[2]).sqrt();
        let radial = (n[0] * c[0] + n[1] * c[1] + n[2] * c[2]) / r;
        (r < 0.5 * (A + B) && radial < -0.5).then_some(1)
    });
    let mut mesh = FemMesh::new_p1(&g.nodes, &g.tets, &facets).unwrap();
    if order == ElementOrder::P2 {
        // Isoparametric: edge nodes on the spheres (radius and direction averaged).
        mesh = mesh.elevate_p2_with(|p, q| {
            let rp = (p[0] * p[0] + p[1] * p[1] + p[2] * p[2]).sqrt();
            let rq = (q[0] * q[0] + q[1] * q[1] + q[2] * q[2]).sqrt();
            let d = [p[0] / rp + q[0] / rq, p[1] / rp + q[1] / rq, p[2] / rp + q[2] / rq];
            let l = (d[0] * d[0] + d[1] * d[1] + d[2] * d[2]).sqrt();
            let r = 0.5 * (rp + rq);
            [r * d[0] / l, r * d[1] / l, r * d[2] / l]
        });
    }
    let mut problem = Problem::new(mesh, Material::from_young_poisson(1.0, nu, 1.0));
    for (i, p) in problem.mesh.nodes().iter().enumerate() {
        for k in 0..3 {
            if p[k].abs() < 1e-12 {
                problem.constraints.push(NodeConstraint::component(i, k, 0.0));
            }
        }
    }
    problem.pressures.push(PressureLoad { materials: vec![1], profile: TimeProfile::constant(1.0) });
    let u = solve_static(&problem, 1.0, &RunOptions::default()).unwrap();
    let (mut ia, mut na, mut ib, mut nb) = (0.0, 0, 0.0, 0);
    for (i, p) in problem.mesh.nodes().iter().enumerate() {
        let r = (p[0] * p[0] + p[1] * p[1] + p[2] * p[2]).sqrt();
        let ur = (u[i][0] * p[0] + u[i][1] * p[1] + u[i][2] * p[2]) / r;
        if (r - A).abs() < 1e-9 {
            ia += ur;
            na += 1;
        } else if (r - B).abs() < 1e-9 {
            ib += ur;
            nb += 1;
        }
    }
    (ia / na as f64, ib / nb as f64, problem.mesh.n_dofs())
}

#[test]
fn exact_values_match_the_document() {
    assert!((exact_ur(A, 0.3) - 0.8).abs() < 1e-12);
    assert!((exact_ur(B, 0.3) - 0.3).abs() < 1e-12);
    assert!((exact_ur(A, 0.488) - 0.853714).abs() < 1e-6);
    assert!((exact_ur(B, 0.488) - 0.219429).abs() < 1e-6);
}

#[test]
fn lame_p1_converges_at_second_order() {
    let mut errs = Vec::new();
    for (ns, nr) in [(6, 3), (12, 6), (24, 12)] {
        let (ua, ub, ndof) = lame(ElementOrder::P1, ns, nr, 0.3);
        let ea = (ua - 0.8).abs() / 0.8;
        let eb = (ub - 0.3).abs() / 0.3;
        println!(
            "P1 Lamé ν=0.3 h≈{:.3} ({ndof} dofs): u_r(a) = {ua:.6} (err {:.3}%), u_r(b) = {ub:.6} (err {:.3}%)",
            (B - A) / nr as f64,
            100.0 * ea,
            100.0 * eb
        );
        errs.push(ea);
    }
    let rate1 = (errs[0] / errs[1]).log2();
    let rate2 = (errs[1] / errs[2]).log2();
    println!("P1 Lamé rates: {rate1:.2}, {rate2:.2}");
    assert!(rate2 >= 1.7, "P1 convergence rate {rate2}");
    assert!(errs[2] <= 0.02, "P1 error at the finest mesh {}", errs[2]);
}

#[test]
fn lame_p2_within_0_2_percent_at_h_0_2() {
    let (ua, ub, ndof) = lame(ElementOrder::P2, 8, 5, 0.3);
    let ea = (ua - 0.8).abs() / 0.8;
    let eb = (ub - 0.3).abs() / 0.3;
    println!(
        "P2 Lamé ν=0.3 h≈0.2 ({ndof} dofs): u_r(a) = {ua:.6} ({:.4}%), u_r(b) = {ub:.6} ({:.4}%)",
        100.0 * ea,
        100.0 * eb
    );
    assert!(ea <= 0.002 && eb <= 0.002);
}

#[test]
fn lame_p2_locking_regime_nu_0_488() {
    let (ua, ub, ndof) = lame(ElementOrder::P2, 8, 5, 0.488);
    let ea = (ua - 0.853714).abs() / 0.853714;
    let eb = (ub - 0.219429).abs() / 0.219429;
    println!(
        "P2 Lamé ν=0.488 ({ndof} dofs): u_r(a) = {ua:.6} ({:.4}%), u_r(b) = {ub:.6} ({:.4}%)",
        100.0 * ea,
        100.0 * eb
    );
    assert!(ea <= 0.005 && eb <= 0.005);
    // P1 on the same vertices locks visibly (recorded, must under-predict).
    let (ua1, _, _) = lame(ElementOrder::P1, 8, 5, 0.488);
    println!("P1 Lamé ν=0.488 same mesh: u_r(a) = {ua1:.6} ({:.2}%)", 100.0 * (ua1 - 0.853714) / 0.853714);
    assert!(ua1 < ua);
}
