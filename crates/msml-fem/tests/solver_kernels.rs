//! The kernels behind the fast contact time loop, each checked against its plain reference: the 3×3 node-block
//! product against the scalar CSC product, the single-precision factor copy against the f64 solve, and the
//! grid facet locator against a brute-force closest-facet search.

use msml_fem::*;

/// K + c·M of a small box (the shape of a Newmark K_eff), n cells per axis.
fn box_system(n: usize) -> (FemMesh, SymCsc) {
    let g = generate::box_mesh([n; 3], [1.0, 0.8, 0.6]);
    let mesh = FemMesh::new_p1(&g.nodes, &g.tets, &[]).unwrap();
    let sys = assemble(&mesh, &Material::from_young_poisson(2350.0, 0.488, 1.0), false);
    let a = sys.stiffness.combine(&[(1.0, &sys.stiffness), (1600.0, &sys.mass)]);
    (mesh, a)
}

/// Deterministic pseudo-random vector in [−0.5, 0.5).
fn pseudo_random(n: usize, seed: u64) -> Vec<f64> {
    let mut s = seed.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
    (0..n)
        .map(|_| {
            s = s.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
            (s >> 11) as f64 / (1u64 << 53) as f64 - 0.5
        })
        .collect()
}

#[test]
fn block_product_equals_the_scalar_product() {
    let (_, a) = box_system(6);
    let b = BlockSym3::from_sym(&a).expect("an assembled matrix is made of node blocks");
    assert_eq!(b.dim(), a.n);
    let x = pseudo_random(a.n, 1);
    let (mut y1, mut y2) = (vec![0.0; a.n], vec![0.0; a.n]);
    a.mul_vec(&x, &mut y1);
    b.mul_vec(&x, &mut y2);
    let scale = y1.iter().map(|v| v.abs()).fold(0.0, f64::max);
    let err = y1.iter().zip(&y2).map(|(p, q)| (p - q).abs()).fold(0.0, f64::max);
    assert!(err <= 1e-13 * scale, "max difference {err:e} (scale {scale:e})");

    // The fused pair product of the Newmark history term, y = M x + K z.
    let g = generate::box_mesh([5; 3], [1.0; 3]);
    let mesh = FemMesh::new_p1(&g.nodes, &g.tets, &[]).unwrap();
    let sys = assemble(&mesh, &Material::from_young_poisson(2350.0, 0.488, 1.0), false);
    let (mb, kb) = (BlockSym3::from_sym(&sys.mass).unwrap(), BlockSym3::from_sym(&sys.stiffness).unwrap());
    assert!(mb.same_pattern(&kb));
    let (x, z) = (pseudo_random(sys.mass.n, 4), pseudo_random(sys.mass.n, 5));
    let (mut y1, mut y2) = (vec![0.0; sys.mass.n], vec![0.0; sys.mass.n]);
    sys.mass.mul_vec_pair(&x, &sys.stiffness, &z, &mut y1);
    mb.mul_vec_pair(&x, &kb, &z, &mut y2);
    let scale = y1.iter().map(|v| v.abs()).fold(0.0, f64::max);
    let err = y1.iter().zip(&y2).map(|(p, q)| (p - q).abs()).fold(0.0, f64::max);
    assert!(err <= 1e-13 * scale, "pair product: max difference {err:e} (scale {scale:e})");

    // Eliminating a single component breaks the node blocks: no block copy (the solver falls back).
    let mut keep: Vec<Option<usize>> = vec![None; a.n];
    let mut m = 0;
    for (d, k) in keep.iter_mut().enumerate() {
        if d != 4 {
            *k = Some(m);
            m += 1;
        }
    }
    assert!(BlockSym3::from_sym(&a.principal_submatrix(&keep, m)).is_none());
    // Eliminating whole nodes keeps them.
    let mut keep: Vec<Option<usize>> = vec![None; a.n];
    let mut m = 0;
    for (d, k) in keep.iter_mut().enumerate() {
        if d / 3 != 7 {
            *k = Some(m);
            m += 1;
        }
    }
    assert!(BlockSym3::from_sym(&a.principal_submatrix(&keep, m)).is_some());
}

#[test]
fn single_precision_factor_is_a_close_preconditioner() {
    let (_, a) = box_system(6);
    let f = CholeskyFactor::factor(&a).unwrap();
    assert!(f.stored_entries() > a.nnz() / 2 && f.supernodes() > 0);
    let b = pseudo_random(a.n, 2);
    let mut x64 = b.clone();
    f.solve_in_place(&mut x64);
    // The f64 solve is exact to rounding: ‖A x − b‖ ≤ 1e-10 ‖b‖.
    let mut ax = vec![0.0; a.n];
    a.mul_vec(&x64, &mut ax);
    let norm = |v: &[f64]| v.iter().map(|x| x * x).sum::<f64>().sqrt();
    let r: Vec<f64> = ax.iter().zip(&b).map(|(p, q)| p - q).collect();
    assert!(norm(&r) <= 1e-10 * norm(&b), "f64 residual {:e}", norm(&r) / norm(&b));
    // The f32 copy agrees to single precision (ν = 0.488: cond ~1e4 here).
    let f32 = f.to_f32();
    let mut x32 = vec![0.0; a.n];
    f32.apply(&b, &mut x32);
    let d: Vec<f64> = x64.iter().zip(&x32).map(|(p, q)| p - q).collect();
    let rel = norm(&d) / norm(&x64);
    assert!(rel < 1e-4 && rel > 0.0, "f32 relative difference {rel:e}");
    // Residuals far outside f32's range (late PCG iterations, or loads in other units) give the same relative
    // accuracy: the residual is scaled before rounding to f32, not flushed to zero or overflowed.
    for s in [1e-40, 1e40] {
        let bs: Vec<f64> = b.iter().map(|x| x * s).collect();
        let mut zs = vec![0.0; a.n];
        f32.apply(&bs, &mut zs);
        let d: Vec<f64> = x64.iter().zip(&zs).map(|(p, q)| p * s - q).collect();
        let rel = norm(&d) / (norm(&x64) * s);
        assert!(rel < 1e-4, "scale {s:e}: f32 relative difference {rel:e}");
    }
    let mut z0 = vec![1.0; a.n];
    f32.apply(&vec![0.0; a.n], &mut z0);
    assert!(z0.iter().all(|&x| x == 0.0));
}

#[test]
fn grid_facet_locator_matches_brute_force() {
    // Triangles of a wavy surface, queried at points around it.
    let n = 24;
    let z = |x: f64, y: f64| 0.3 * (3.0 * x).sin() * (2.0 * y).cos();
    let mut tris = Vec::new();
    for i in 0..n {
        for j in 0..n {
            let p = |a: usize, b: usize| {
                let (x, y) = (a as f64 / n as f64, b as f64 / n as f64);
                [x, y, z(x, y)]
            };
            tris.push([p(i, j), p(i + 1, j), p(i + 1, j + 1)]);
            tris.push([p(i, j), p(i + 1, j + 1), p(i, j + 1)]);
        }
    }
    let loc = FacetLocator::new(tris.clone());
    let q = pseudo_random(3 * 500, 3);
    let (mut found, mut none) = (0, 0);
    for c in q.chunks_exact(3) {
        let p = [c[0] * 1.4 + 0.5, c[1] * 1.4 + 0.5, c[2] * 0.8];
        let r = 0.12;
        // Brute force: closest point over all triangles, lowest index on ties.
        let mut best: Option<(f64, usize)> = None;
        for (i, t) in tris.iter().enumerate() {
            let d = FacetLocator::new(vec![*t]).closest(p).unwrap().distance;
            if best.map_or(true, |b| (d, i) < b) {
                best = Some((d, i));
            }
        }
        let (d, i) = best.unwrap();
        match loc.closest_within(p, r) {
            Some(hit) => {
                found += 1;
                assert!(d <= r);
                assert!((hit.distance - d).abs() < 1e-12, "{} vs {d}", hit.distance);
                assert_eq!(hit.facet, i);
            }
            None => {
                none += 1;
                assert!(d > r, "missed a facet at {d} < {r}");
            }
        }
        assert_eq!(loc.closest(p).unwrap().facet, i);
    }
    assert!(found > 50 && none > 50, "both cases covered: {found} found, {none} outside");
}
