//! Quadrature on the reference tetrahedron {ξ,η,ζ ≥ 0, ξ+η+ζ ≤ 1} and the reference triangle.
//!
//! The rules are collapsed (Duffy / Stroud conical) products of Gauss–Legendre rules, computed at run time
//! from the Legendre recurrence, so no tabulated constants can be mistyped. With `n` points per direction a
//! tetrahedron rule integrates polynomials of total degree `2n − 3` exactly (degree `2n − 2` for triangles),
//! and all weights are positive.

/// A quadrature point: reference coordinates and weight (weights sum to the reference volume/area).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct QuadPoint<const D: usize> {
    /// Reference coordinates.
    pub xi: [f64; D],
    /// Weight.
    pub w: f64,
}

/// Gauss–Legendre nodes and weights on [0, 1] with `n` points (exact to degree 2n − 1).
pub fn gauss_legendre_01(n: usize) -> Vec<(f64, f64)> {
    let mut out = Vec::with_capacity(n);
    for i in 0..n {
        // Chebyshev-like initial guess, then Newton on P_n.
        let mut x = (std::f64::consts::PI * (i as f64 + 0.75) / (n as f64 + 0.5)).cos();
        let mut dp = 1.0;
        for _ in 0..100 {
            let (mut p0, mut p1) = (1.0f64, x);
            for k in 2..=n {
                let k = k as f64;
                let p2 = ((2.0 * k - 1.0) * x * p1 - (k - 1.0) * p0) / k;
                p0 = p1;
                p1 = p2;
            }
            let pn = if n == 0 { 1.0 } else { p1 };
            let pnm1 = if n == 1 { 1.0 } else { p0 };
            dp = n as f64 * (x * pn - pnm1) / (x * x - 1.0);
            let dx = pn / dp;
            x -= dx;
            if dx.abs() < 1e-16 {
                break;
            }
        }
        let w = 2.0 / ((1.0 - x * x) * dp * dp);
        out.push(((1.0 - x) * 0.5, w * 0.5));
    }
    out.sort_by(|a, b| a.0.total_cmp(&b.0));
    out
}

/// Collapsed Gauss rule on the reference tetrahedron with `n` points per direction (`n³` points).
pub fn tet_rule(n: usize) -> Vec<QuadPoint<3>> {
    let g = gauss_legendre_01(n);
    let mut out = Vec::with_capacity(n * n * n);
    for &(u, wu) in &g {
        for &(v, wv) in &g {
            for &(s, ws) in &g {
                // x = u, y = v(1−u), z = s(1−u)(1−v); Jacobian (1−u)²(1−v).
                let xi = [u, v * (1.0 - u), s * (1.0 - u) * (1.0 - v)];
                let w = wu * wv * ws * (1.0 - u) * (1.0 - u) * (1.0 - v);
                out.push(QuadPoint { xi, w });
            }
        }
    }
    out
}

/// Collapsed Gauss rule on the reference triangle {ξ,η ≥ 0, ξ+η ≤ 1} with `n` points per direction.
pub fn tri_rule(n: usize) -> Vec<QuadPoint<2>> {
    let g = gauss_legendre_01(n);
    let mut out = Vec::with_capacity(n * n);
    for &(u, wu) in &g {
        for &(v, wv) in &g {
            out.push(QuadPoint { xi: [u, v * (1.0 - u)], w: wu * wv * (1.0 - u) });
        }
    }
    out
}
