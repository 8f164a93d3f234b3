//! Normals and orientation: outward on closed surfaces, towards an axis on open ones, deterministic.

mod query_support;

use msml_geom::query::{component_mean_normals, orient_consistently, orient_towards, point_normals, triangle_normals};
use msml_geom::topology::surface_signed_volume;
use msml_geom::{TriSurface, V3};
use query_support::{icosphere, torus, Rng};

fn scramble(s: &mut TriSurface, rng: &mut Rng) -> usize {
    let mut n = 0;
    for t in &mut s.triangles {
        if rng.f() < 0.5 {
            t.swap(0, 1);
            n += 1;
        }
    }
    n
}

#[test]
fn icosphere_normals_outward_after_random_flips() {
    let mut rng = Rng(11);
    let reference = icosphere(3);
    for _ in 0..3 {
        let mut s = reference.clone();
        let flips = scramble(&mut s, &mut rng);
        let rep = orient_consistently(&mut s);
        assert_eq!(rep.num_components(), 1);
        assert_eq!(rep.closed, vec![true]);
        assert!(rep.conflicting_edges.is_empty());
        assert_eq!(rep.flipped.len(), flips, "exactly the scrambled triangles are flipped back");
        assert!(surface_signed_volume(&s) > 0.0);
        for (t, n) in triangle_normals(&s).iter().enumerate() {
            let c = s.triangles[t].iter().map(|&v| s.points[v as usize].coords).sum::<V3>() / 3.0;
            assert!(n.dot(&c.normalize()) > 0.99, "triangle {t}");
        }
        // Angle-weighted point normals of a sphere are radial.
        for (p, n) in s.points.iter().zip(point_normals(&s)) {
            assert!((n - p.coords).norm() < 1e-2, "{p} {n}");
        }
        // Same input → identical output (windings included).
        let mut again = reference.clone();
        again.triangles.clone_from(&s.triangles);
        let rep2 = orient_consistently(&mut again);
        assert!(rep2.flipped.is_empty());
        assert_eq!(again.triangles, s.triangles);
    }
}

#[test]
fn orientation_is_deterministic_and_inward_sphere_is_flipped() {
    let mut s = icosphere(2);
    for t in &mut s.triangles {
        t.swap(1, 2);
    }
    let mut a = s.clone();
    let mut b = s.clone();
    let ra = orient_consistently(&mut a);
    let rb = orient_consistently(&mut b);
    assert_eq!(ra, rb);
    assert_eq!(a, b);
    assert_eq!(ra.flipped.len(), s.triangles.len());
    assert!(surface_signed_volume(&a) > 0.0);
}

#[test]
fn torus_and_two_components() {
    let mut rng = Rng(5);
    let mut s = torus(2.0, 0.5, 40, 20);
    let mut sphere = icosphere(2);
    let off = s.points.len() as u32;
    s.points.extend(sphere.points.iter().map(|p| p + V3::new(10.0, 0.0, 0.0)));
    for t in &mut sphere.triangles {
        t.swap(1, 2); // inward sphere
    }
    s.triangles.extend(sphere.triangles.iter().map(|t| t.map(|v| v + off)));
    scramble(&mut s, &mut rng);
    let rep = orient_consistently(&mut s);
    assert_eq!(rep.num_components(), 2);
    assert_eq!(rep.closed, vec![true, true]);
    let vol = surface_signed_volume(&s);
    let expect = 2.0 * std::f64::consts::PI.powi(2) * 2.0 * 0.25 + 4.0 / 3.0 * std::f64::consts::PI;
    assert!(vol > 0.0 && (vol - expect).abs() / expect < 0.03, "{vol} vs {expect}");
}

/// A hemisphere cap (open): orientation towards +z and −z.
#[test]
fn open_hemisphere_oriented_towards_axis() {
    let full = icosphere(3);
    let mut cap = full.clone();
    cap.triangles.retain(|t| t.iter().all(|&v| full.points[v as usize].z > 0.05));
    let mut rng = Rng(9);
    scramble(&mut cap, &mut rng);
    for axis in [V3::z(), -V3::z()] {
        let mut s = cap.clone();
        let rep = orient_towards(&mut s, &axis);
        assert_eq!(rep.num_components(), 1);
        assert_eq!(rep.closed, vec![false]);
        let mean = component_mean_normals(&s, &rep.component, 1)[0].unwrap();
        assert!(mean.dot(&axis) > 0.9, "{mean}");
        // Consistent: every triangle agrees with the axis (cap normals are radial with z > 0.05).
        for n in triangle_normals(&s) {
            assert!(n.dot(&axis) > 0.0);
        }
    }
}

#[test]
fn mobius_strip_reports_conflict() {
    // 8 quads around a strip with a half twist: not orientable.
    let n = 8usize;
    let mut pts = Vec::new();
    for i in 0..n {
        let u = 2.0 * std::f64::consts::PI * i as f64 / n as f64;
        for w in [-0.3, 0.3] {
            let (c, s) = ((u / 2.0).cos(), (u / 2.0).sin());
            pts.push(msml_geom::P3::new((1.0 + w * c) * u.cos(), (1.0 + w * c) * u.sin(), w * s));
        }
    }
    let mut tris = Vec::new();
    for i in 0..n {
        let (a, b) = (2 * i as u32, 2 * i as u32 + 1);
        let (c, d) = if i + 1 < n { (2 * (i + 1) as u32, 2 * (i + 1) as u32 + 1) } else { (1, 0) };
        tris.push([a, c, d]);
        tris.push([a, d, b]);
    }
    let mut s = TriSurface { points: pts, triangles: tris, ..Default::default() };
    let rep = orient_consistently(&mut s);
    assert_eq!(rep.num_components(), 1);
    assert!(!rep.conflicting_edges.is_empty());
}
