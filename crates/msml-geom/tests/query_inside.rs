//! Winding-number inside test and signed distance against analytic shapes.

mod query_support;

use msml_geom::query::{SignedDistance, WindingNumber};
use msml_geom::P3;
use query_support::{icosphere, random_cube, torus, Rng};

fn rand_box(rng: &mut Rng, h: f64) -> P3 {
    P3::new(rng.range(-h, h), rng.range(-h, h), rng.range(-h, h))
}

#[test]
fn sphere_inside_matches_analytic() {
    let s = icosphere(4); // 5,120 triangles; inscribed polyhedron within 1.3e-3 of the sphere
    let w = WindingNumber::new(&s).unwrap();
    let mut rng = Rng(1);
    let mut tested = 0;
    let mut max_err: f64 = 0.0;
    for _ in 0..20_000 {
        let p = rand_box(&mut rng, 1.6);
        let r = p.coords.norm();
        if (r - 1.0).abs() < 2e-3 {
            continue;
        }
        tested += 1;
        let wn = w.winding_number(&p);
        let expect = if r < 1.0 { 1.0 } else { 0.0 };
        max_err = max_err.max((wn - expect).abs());
        assert!((wn - expect).abs() < 5e-3, "p={p} r={r} w={wn}");
        assert_eq!(w.inside(&p), r < 1.0);
    }
    eprintln!("sphere: max |w − w_analytic| = {max_err:.3e} over {tested} points");
    assert!(tested > 19_000);
}

#[test]
fn hierarchical_equals_exact_within_tolerance() {
    let s = torus(2.0, 0.7, 96, 48);
    let w = WindingNumber::new(&s).unwrap();
    let mut rng = Rng(2);
    let mut max_err: f64 = 0.0;
    for _ in 0..3_000 {
        let p = rand_box(&mut rng, 3.5);
        max_err = max_err.max((w.winding_number(&p) - w.winding_number_exact(&p)).abs());
    }
    eprintln!("torus: max |w_fast − w_exact| = {max_err:.3e} over 3,000 points");
    // Accuracy improves with β (the expansion is a real approximation, not a disguised exact sum).
    let w4 = WindingNumber::with_beta(&s, 4.0).unwrap();
    let mut rng = Rng(2);
    let mut err4: f64 = 0.0;
    for _ in 0..1_000 {
        let p = rand_box(&mut rng, 3.5);
        err4 = err4.max((w4.winding_number(&p) - w4.winding_number_exact(&p)).abs());
    }
    eprintln!("torus, beta 4: max error {err4:.3e}");
    assert!(err4 < 1e-3 && err4 < max_err);
    assert!(max_err < 5e-3, "max |w_fast − w_exact| = {max_err}");
}

#[test]
fn torus_inside_matches_analytic() {
    let (r0, r1) = (2.0, 0.7);
    let (nu, nv) = (128, 64);
    let s = torus(r0, r1, nu, nv);
    let w = WindingNumber::new(&s).unwrap();
    // Facets deviate from the true torus by at most the sagitta of the coarser direction (plus bilinear twist).
    let sag = (r0 + r1) * (1.0 - (std::f64::consts::PI / nu as f64).cos())
        + r1 * (1.0 - (std::f64::consts::PI / nv as f64).cos());
    let mut rng = Rng(3);
    let mut inside = 0;
    for _ in 0..20_000 {
        let p = P3::new(rng.range(-3.0, 3.0), rng.range(-3.0, 3.0), rng.range(-1.0, 1.0));
        let q = ((p.x * p.x + p.y * p.y).sqrt() - r0).hypot(p.z);
        if (q - r1).abs() < 2.0 * sag {
            continue;
        }
        let truth = q < r1;
        inside += truth as usize;
        assert_eq!(w.inside(&p), truth, "p={p} q={q} w={}", w.winding_number(&p));
    }
    assert!(inside > 1_000, "{inside}");
    // The hole is outside, the tube centre inside.
    assert!(w.winding_number_exact(&P3::origin()).abs() < 1e-9);
    assert!((w.winding_number_exact(&P3::new(0.0, r0, 0.0)) - 1.0).abs() < 1e-9);
    assert!(w.winding_number(&P3::origin()).abs() < 5e-3);
    assert!((w.winding_number(&P3::new(0.0, r0, 0.0)) - 1.0).abs() < 5e-3);
}

#[test]
fn random_cube_inside_and_signed_distance_near_surface() {
    let mut rng = Rng(4);
    for trial in 0..5 {
        let s = random_cube(6 + trial, &mut rng);
        let sd = SignedDistance::new(&s).unwrap();
        for _ in 0..4_000 {
            // Concentrate samples in a thin shell around the faces: robustness near the surface.
            let mut p = rand_box(&mut rng, 1.0);
            let k = (rng.next_u64() % 3) as usize;
            let sign = if rng.f() < 0.5 { -1.0 } else { 1.0 };
            p[k] = sign * (1.0 + rng.range(-1e-3, 1e-3));
            let inside = p.x.abs() < 1.0 && p.y.abs() < 1.0 && p.z.abs() < 1.0;
            let truth_d = {
                let q = p.coords.map(|c| c.abs() - 1.0);
                let out = q.map(|c| c.max(0.0)).norm();
                out + q.max().min(0.0)
            };
            assert_eq!(sd.inside(&p), inside, "trial {trial}: p={p} w={}", sd.winding_number(&p));
            let d = sd.signed_distance(&p);
            assert!((d - truth_d).abs() < 1e-12, "p={p} d={d} truth={truth_d}");
        }
    }
}

#[test]
fn inverted_surface_gives_negative_winding() {
    let mut s = icosphere(2);
    for t in &mut s.triangles {
        t.swap(1, 2);
    }
    let w = WindingNumber::new(&s).unwrap();
    assert!((w.winding_number_exact(&P3::new(0.1, 0.2, -0.3)) + 1.0).abs() < 1e-9);
    assert!((w.winding_number(&P3::new(0.1, 0.2, -0.3)) + 1.0).abs() < 5e-3);
    assert!(!w.inside(&P3::new(0.1, 0.2, -0.3)));
}
