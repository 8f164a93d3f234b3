//! Property tests: BVH closest point, ray casting and k-d tree queries equal brute force on random input.

mod query_support;

use msml_geom::query::{closest_point_brute_force, k_nearest_brute_force, ray_triangle, PointIndex, SurfaceLocator};
use msml_geom::{TriSurface, P3, V3};
use proptest::prelude::*;

fn p3() -> impl Strategy<Value = P3> {
    (-10.0f64..10.0, -10.0f64..10.0, -10.0f64..10.0).prop_map(|(x, y, z)| P3::new(x, y, z))
}

/// Random triangle soups, with some points snapped to a coarse grid so that exact ties (duplicate points,
/// shared vertices, coplanar triangles) actually occur.
fn soup() -> impl Strategy<Value = TriSurface> {
    (prop::collection::vec((p3(), any::<bool>()), 3..60), prop::collection::vec(any::<[u32; 3]>(), 1..80)).prop_map(
        |(pts, tris)| {
            let n = pts.len() as u32;
            let points = pts
                .into_iter()
                .map(|(p, snap)| if snap { P3::new(p.x.round(), p.y.round(), p.z.round()) } else { p })
                .collect();
            let triangles = tris.into_iter().map(|t| t.map(|v| v % n)).collect();
            TriSurface { points, triangles, ..Default::default() }
        },
    )
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(200))]

    #[test]
    fn closest_point_equals_brute_force(s in soup(), qs in prop::collection::vec(p3(), 1..30)) {
        let loc = SurfaceLocator::new(&s).unwrap();
        let hits = loc.closest_points(&qs);
        for (q, h) in qs.iter().zip(&hits) {
            let b = closest_point_brute_force(&s, q).unwrap();
            // Same triangle, same point: ties resolve to the lowest index in both.
            prop_assert_eq!(h.triangle, b.triangle);
            prop_assert_eq!(h.dist2, b.dist2);
            prop_assert_eq!(h.point, b.point);
            prop_assert_eq!(h.bary, b.bary);
            prop_assert!((h.bary.iter().sum::<f64>() - 1.0).abs() < 1e-12);
            prop_assert_eq!(*h, loc.closest_point(q));
        }
    }

    #[test]
    fn closest_point_within_matches(s in soup(), q in p3(), r in 0.0f64..8.0) {
        let loc = SurfaceLocator::new(&s).unwrap();
        let b = closest_point_brute_force(&s, &q).unwrap();
        let w = loc.closest_point_within(&q, r);
        if b.dist2 <= r * r {
            prop_assert_eq!(w, Some(b));
        } else {
            prop_assert_eq!(w, None);
        }
    }

    #[test]
    fn ray_cast_equals_brute_force(s in soup(), o in p3(), d in p3()) {
        prop_assume!(d.coords.norm() > 1e-3);
        let dir: V3 = d.coords;
        let loc = SurfaceLocator::new(&s).unwrap();
        let mut best: Option<(f64, u32)> = None;
        for (t, tri) in s.triangles.iter().enumerate() {
            let [a, b, c] = tri.map(|v| s.points[v as usize]);
            if let Some((tt, _)) = ray_triangle(&o, &dir, &a, &b, &c) {
                if best.is_none_or(|(bt, _)| tt < bt) {
                    best = Some((tt, t as u32));
                }
            }
        }
        let got = loc.ray_cast(&o, &dir, f64::INFINITY).map(|h| (h.t, h.triangle));
        prop_assert_eq!(got, best);
    }

    #[test]
    fn knn_equals_brute_force(
        pts in prop::collection::vec((p3(), any::<bool>()), 0..300),
        qs in prop::collection::vec(p3(), 1..20),
        k in 1usize..20,
        r in 0.0f64..6.0,
    ) {
        // Snapped points create exact distance ties and duplicates.
        let pts: Vec<P3> = pts.into_iter()
            .map(|(p, snap)| if snap { P3::new(p.x.round(), p.y.round(), p.z.round()) } else { p })
            .collect();
        let idx = PointIndex::new(&pts).unwrap();
        for q in &qs {
            let q = if pts.is_empty() { *q } else { P3::new(q.x.round(), q.y.round(), q.z.round()) };
            let bf = k_nearest_brute_force(&pts, &q, k);
            prop_assert_eq!(idx.k_nearest(&q, k), bf.clone());
            prop_assert_eq!(idx.nearest(&q), bf.first().copied());
            let mut within = k_nearest_brute_force(&pts, &q, pts.len());
            within.retain(|&(i, _)| (pts[i as usize] - q).norm_squared() <= r * r);
            prop_assert_eq!(idx.within_radius(&q, r), within);
        }
    }
}

#[test]
fn locator_rejects_bad_input() {
    let empty = TriSurface::default();
    assert_eq!(SurfaceLocator::new(&empty).unwrap_err().code(), "Q101");
    let mut s = query_support::icosphere(1);
    s.triangles[3][1] = 999;
    let e = SurfaceLocator::new(&s).unwrap_err();
    assert_eq!(e.code(), "Q103");
    assert!(e.to_string().contains("triangle 3"), "{e}");
    let mut s = query_support::icosphere(1);
    s.points[7].y = f64::NAN;
    assert_eq!(SurfaceLocator::new(&s).unwrap_err().code(), "Q102");
    assert_eq!(PointIndex::new(&s.points).unwrap_err().code(), "Q102");
}

#[test]
fn closest_point_on_sphere_is_radial_and_parallel_is_deterministic() {
    let s = query_support::icosphere(4);
    let loc = SurfaceLocator::new(&s).unwrap();
    let mut rng = query_support::Rng(7);
    let qs: Vec<P3> =
        (0..20_000).map(|_| P3::new(rng.range(-3.0, 3.0), rng.range(-3.0, 3.0), rng.range(-3.0, 3.0))).collect();
    let a = loc.closest_points(&qs);
    let b: Vec<_> = qs.iter().map(|q| loc.closest_point(q)).collect();
    assert_eq!(a, b);
    let pool = rayon::ThreadPoolBuilder::new().num_threads(1).build().unwrap();
    let c = pool.install(|| loc.closest_points(&qs));
    assert_eq!(a, c);
    // Level-4 icosphere: chordal deviation from the unit sphere < 1.3e-3 (max edge 0.082).
    for (q, h) in qs.iter().zip(&a) {
        let r = q.coords.norm();
        let d = h.dist2.sqrt();
        assert!((d - (r - 1.0).abs()).abs() < 2e-3, "q={q} d={d} r={r}");
        let hp = h.point.coords.norm();
        assert!(hp <= 1.0 + 1e-12 && hp > 0.998, "{hp}");
    }
}
