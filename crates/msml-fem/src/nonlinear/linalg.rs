//! The Newton linear systems: Dirichlet dofs eliminated, the free–free block stored with a pattern fixed per
//! mesh (elements + cable couplings), one symbolic factorisation (AMD, supernodal) reused by every numeric
//! refactorisation. The tangent is symmetric (follower-pressure stiffness symmetrised) and positive definite
//! away from limit points: LLᵀ first, and if a pivot is not positive (past a limit point, under displacement
//! control) LDLᵀ with the same symbolic structure.

use crate::sparse::{BlockPattern, SymCsc};
use faer::dyn_stack::{MemBuffer, MemStack};
use faer::linalg::cholesky::ldlt::factor::LdltRegularization;
use faer::sparse::linalg::cholesky::{
    factorize_symbolic_cholesky, CholeskySymbolicParams, LdltRef, LltRef, SymbolicCholesky, SymmetricOrdering,
};
use faer::sparse::linalg::lu::{factorize_symbolic_lu, LuRef, LuSymbolicParams, NumericLu, SymbolicLu};
use faer::sparse::{SparseColMatRef, SymbolicSparseColMatRef};
use faer::{Conj, Par, Side};

/// Which factorisation is stored.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum FactorKind {
    /// Cholesky (positive definite).
    Llt,
    /// LDLᵀ without pivoting (indefinite).
    Ldlt,
    /// LU with partial pivoting (unsymmetric tangent: the full follower-pressure stiffness).
    Lu,
}

/// Reduced (free–free) system with a fixed pattern.
pub struct ReducedSystem {
    /// Full-dof node-block pattern.
    pub pattern: BlockPattern,
    /// Dof → free index.
    pub free_map: Vec<Option<usize>>,
    /// Free dofs in increasing order.
    pub free: Vec<usize>,
    /// Free–free matrix (values overwritten each assembly).
    pub matrix: SymCsc,
    /// For each full-pattern entry, its position in `matrix.val` (usize::MAX if constrained).
    pos: Vec<usize>,
    symbolic: Option<SymbolicCholesky<usize>>,
    values: Vec<f64>,
    kind: FactorKind,
    lu: Option<(SymbolicLu<usize>, NumericLu<usize, f64>)>,
    /// For each reduced entry (i, j), the position of (j, i) (the pattern is structurally symmetric); built on
    /// the first [`ReducedSystem::factor_symmetric_part`].
    transpose: Vec<usize>,
    /// Scratch for the symmetric part's values.
    sym_val: Vec<f64>,
    /// Set by the Krylov solve when the stored factor has become a poor preconditioner (see
    /// [`ReducedSystem::solve_krylov`]); the next iteration refactorises.
    pub refactor_due: bool,
}

impl ReducedSystem {
    /// Builds the pattern for the element node lists and extra couplings (each a node list), with the
    /// constrained dofs `constrained` eliminated.
    pub fn new<'a>(n_nodes: usize, groups: impl Iterator<Item = &'a [usize]>, constrained: &[usize]) -> ReducedSystem {
        let pattern = BlockPattern::from_elements(n_nodes, groups);
        let n = 3 * n_nodes;
        let mut is_c = vec![false; n];
        for &d in constrained {
            is_c[d] = true;
        }
        let mut free_map = vec![None; n];
        let mut free = Vec::new();
        for d in 0..n {
            if !is_c[d] {
                free_map[d] = Some(free.len());
                free.push(d);
            }
        }
        let t = &pattern.template;
        let mut pos = vec![usize::MAX; t.nnz()];
        let mut col_ptr = vec![0usize];
        let mut row_idx = Vec::new();
        for j in 0..n {
            if free_map[j].is_none() {
                continue;
            }
            for k in t.col_ptr[j]..t.col_ptr[j + 1] {
                if let Some(ni) = free_map[t.row_idx[k]] {
                    pos[k] = row_idx.len();
                    row_idx.push(ni);
                }
            }
            col_ptr.push(row_idx.len());
        }
        let nnz = row_idx.len();
        let matrix = SymCsc { n: free.len(), col_ptr, row_idx, val: vec![0.0; nnz] };
        ReducedSystem {
            pattern,
            free_map,
            free,
            matrix,
            pos,
            symbolic: None,
            values: Vec::new(),
            kind: FactorKind::Llt,
            lu: None,
            transpose: Vec::new(),
            sym_val: Vec::new(),
            refactor_due: true,
        }
    }

    /// Copies full-pattern values into the reduced matrix.
    pub fn load(&mut self, full_val: &[f64]) {
        for (k, &p) in self.pos.iter().enumerate() {
            if p != usize::MAX {
                self.matrix.val[p] = full_val[k];
            }
        }
    }

    /// Numeric factorisation of the current matrix (symbolic analysis on the first call). Only the lower
    /// triangle is read: the matrix must be symmetric.
    pub fn factor(&mut self) -> Result<FactorKind, String> {
        let val = std::mem::take(&mut self.matrix.val);
        let r = self.factor_values(&val);
        self.matrix.val = val;
        r
    }

    /// Cholesky (LDLᵀ if indefinite) of the symmetric part ½(A + Aᵀ) of the current, possibly unsymmetric,
    /// matrix: the preconditioner of [`ReducedSystem::solve_krylov`].
    pub fn factor_symmetric_part(&mut self) -> Result<FactorKind, String> {
        let a = &self.matrix;
        if self.transpose.is_empty() {
            let mut t = vec![0usize; a.row_idx.len()];
            for j in 0..a.n {
                for (k, &i) in a.row_idx[a.col_ptr[j]..a.col_ptr[j + 1]].iter().enumerate() {
                    let col = &a.row_idx[a.col_ptr[i]..a.col_ptr[i + 1]];
                    let q = col.binary_search(&j).map_err(|_| "pattern not structurally symmetric".to_string())?;
                    t[a.col_ptr[j] + k] = a.col_ptr[i] + q;
                }
            }
            self.transpose = t;
        }
        let mut sv = std::mem::take(&mut self.sym_val);
        sv.clear();
        sv.extend(self.transpose.iter().enumerate().map(|(k, &t)| 0.5 * (a.val[k] + a.val[t])));
        let r = self.factor_values(&sv);
        self.sym_val = sv;
        self.refactor_due = false;
        r
    }

    /// Whether a Cholesky/LDLᵀ factor is stored.
    pub fn has_symmetric_factor(&self) -> bool {
        self.symbolic.is_some() && !self.values.is_empty() && self.kind != FactorKind::Lu
    }

    fn factor_values(&mut self, val: &[f64]) -> Result<FactorKind, String> {
        let a = &self.matrix;
        let sym = SymbolicSparseColMatRef::new_checked(a.n, a.n, &a.col_ptr, None, &a.row_idx);
        let m = SparseColMatRef::new(sym, val);
        if self.symbolic.is_none() {
            let s = factorize_symbolic_cholesky(
                m.symbolic(),
                Side::Lower,
                SymmetricOrdering::Amd,
                CholeskySymbolicParams::default(),
            )
            .map_err(|e| format!("{e:?}"))?;
            self.symbolic = Some(s);
        }
        let symbolic = self.symbolic.as_ref().expect("symbolic");
        self.values.resize(symbolic.len_val(), 0.0);
        let par = faer::get_global_parallelism();
        let mut buf = MemBuffer::try_new(
            symbolic
                .factorize_numeric_llt_scratch::<f64>(par, Default::default())
                .or(symbolic.factorize_numeric_ldlt_scratch::<f64>(par, Default::default())),
        )
        .map_err(|_| "out of memory".to_string())?;
        let llt = symbolic.factorize_numeric_llt(
            &mut self.values,
            m,
            Side::Lower,
            Default::default(),
            par,
            MemStack::new(&mut buf),
            Default::default(),
        );
        if llt.is_ok() {
            self.kind = FactorKind::Llt;
            return Ok(FactorKind::Llt);
        }
        symbolic
            .factorize_numeric_ldlt(
                &mut self.values,
                m,
                Side::Lower,
                LdltRegularization::default(),
                par,
                MemStack::new(&mut buf),
                Default::default(),
            )
            .map_err(|e| format!("{e:?}"))?;
        self.kind = FactorKind::Ldlt;
        Ok(FactorKind::Ldlt)
    }

    /// `y = A x` for the stored (possibly unsymmetric) reduced matrix: column-oriented scatter in a fixed order,
    /// so the result does not depend on the thread count. ([`SymCsc::mul_vec`] reads columns as rows, i.e.
    /// computes Aᵀx, which equals Ax only for a symmetric matrix.)
    pub fn mul_unsym(&self, x: &[f64], y: &mut [f64]) {
        let a = &self.matrix;
        y.iter_mut().for_each(|v| *v = 0.0);
        for (j, &xj) in x.iter().enumerate() {
            if xj == 0.0 {
                continue;
            }
            for k in a.col_ptr[j]..a.col_ptr[j + 1] {
                y[a.row_idx[k]] += a.val[k] * xj;
            }
        }
    }

    /// Solves A x = b (b in `b`, x returned in `b`) for the stored, possibly unsymmetric matrix by restarted
    /// GMRES (Saad & Schultz 1986), right-preconditioned with the stored symmetric factor (which may belong to an
    /// earlier matrix: the Newton step stays exact to the tolerance while the factor is reused). Stops when
    /// ‖b − A x‖ ≤ `abs_tol` or after `max_iterations`; returns (iterations, converged). Every operation is
    /// sequential and in a fixed order (deterministic).
    pub fn solve_krylov(&self, b: &mut [f64], abs_tol: f64, restart: usize, max_iterations: usize) -> (usize, bool) {
        let n = b.len();
        let dot = |x: &[f64], y: &[f64]| x.iter().zip(y).map(|(a, b)| a * b).sum::<f64>();
        let rhs = b.to_vec();
        let mut x = vec![0.0; n];
        let mut r = rhs.clone();
        let mut total = 0;
        let m = restart.max(1);
        let mut w = vec![0.0; n];
        loop {
            let beta = dot(&r, &r).sqrt();
            if beta <= abs_tol || total >= max_iterations {
                b.copy_from_slice(&x);
                return (total, beta <= abs_tol);
            }
            let mut v: Vec<Vec<f64>> = vec![r.iter().map(|x| x / beta).collect()];
            let mut z: Vec<Vec<f64>> = Vec::new();
            let mut h = vec![vec![0.0; m]; m + 1];
            let (mut cs, mut sn) = (vec![0.0; m], vec![0.0; m]);
            let mut g = vec![0.0; m + 1];
            g[0] = beta;
            let mut k = 0;
            while k < m && total < max_iterations {
                let mut zk = v[k].clone();
                self.solve(&mut zk);
                self.mul_unsym(&zk, &mut w);
                z.push(zk);
                for (i, vi) in v.iter().enumerate() {
                    let hik = dot(&w, vi);
                    h[i][k] = hik;
                    w.iter_mut().zip(vi).for_each(|(a, b)| *a -= hik * b);
                }
                let hn = dot(&w, &w).sqrt();
                h[k + 1][k] = hn;
                for i in 0..k {
                    let t = cs[i] * h[i][k] + sn[i] * h[i + 1][k];
                    h[i + 1][k] = -sn[i] * h[i][k] + cs[i] * h[i + 1][k];
                    h[i][k] = t;
                }
                let d = h[k][k].hypot(hn);
                (cs[k], sn[k]) = if d > 0.0 { (h[k][k] / d, hn / d) } else { (1.0, 0.0) };
                h[k][k] = d;
                h[k + 1][k] = 0.0;
                g[k + 1] = -sn[k] * g[k];
                g[k] *= cs[k];
                total += 1;
                k += 1;
                if g[k].abs() <= abs_tol || hn == 0.0 {
                    break;
                }
                v.push(w.iter().map(|x| x / hn).collect());
            }
            // x += Z y with H y = g (upper triangular k × k).
            let mut y = vec![0.0; k];
            for i in (0..k).rev() {
                let s: f64 = (i + 1..k).map(|j| h[i][j] * y[j]).sum();
                y[i] = (g[i] - s) / h[i][i];
            }
            for (zi, yi) in z.iter().zip(&y) {
                x.iter_mut().zip(zi).for_each(|(a, b)| *a += yi * b);
            }
            // True residual (the recurrence's estimate drifts in floating point).
            self.mul_unsym(&x, &mut w);
            r.iter_mut().zip(rhs.iter().zip(&w)).for_each(|(ri, (bi, wi))| *ri = bi - wi);
        }
    }

    /// Numeric LU factorisation of the current (possibly unsymmetric) matrix, symbolic analysis (COLAMD) once.
    pub fn factor_lu(&mut self) -> Result<FactorKind, String> {
        let a = &self.matrix;
        let sym = SymbolicSparseColMatRef::new_checked(a.n, a.n, &a.col_ptr, None, &a.row_idx);
        let m = SparseColMatRef::new(sym, &a.val);
        if self.lu.is_none() {
            let s = factorize_symbolic_lu(m.symbolic(), LuSymbolicParams::default()).map_err(|e| format!("{e:?}"))?;
            self.lu = Some((s, NumericLu::new()));
        }
        let (symbolic, numeric) = self.lu.as_mut().expect("lu");
        let par = faer::get_global_parallelism();
        let mut buf = MemBuffer::try_new(symbolic.factorize_numeric_lu_scratch::<f64>(par, Default::default()))
            .map_err(|_| "out of memory".to_string())?;
        symbolic
            .factorize_numeric_lu(numeric, m, par, MemStack::new(&mut buf), Default::default())
            .map_err(|e| format!("{e:?}"))?;
        self.kind = FactorKind::Lu;
        Ok(FactorKind::Lu)
    }

    /// Solves with the stored factor, in place (free-dof vector).
    pub fn solve(&self, b: &mut [f64]) {
        let n = b.len();
        let par = Par::Seq;
        if self.kind == FactorKind::Lu {
            let (symbolic, numeric) = self.lu.as_ref().expect("factor first");
            let mut buf = MemBuffer::new(symbolic.solve_in_place_scratch::<f64>(1, par));
            let mat = faer::MatMut::from_column_major_slice_mut(b, n, 1);
            LuRef::new_unchecked(symbolic, numeric).solve_in_place_with_conj(
                Conj::No,
                mat,
                par,
                MemStack::new(&mut buf),
            );
            return;
        }
        let symbolic = self.symbolic.as_ref().expect("factor first");
        let mut buf = MemBuffer::new(symbolic.solve_in_place_scratch::<f64>(1, par));
        let mat = faer::MatMut::from_column_major_slice_mut(b, n, 1);
        match self.kind {
            FactorKind::Llt => LltRef::<usize, f64>::new(symbolic, &self.values).solve_in_place_with_conj(
                Conj::No,
                mat,
                par,
                MemStack::new(&mut buf),
            ),
            FactorKind::Ldlt => LdltRef::<usize, f64>::new(symbolic, &self.values).solve_in_place_with_conj(
                Conj::No,
                mat,
                par,
                MemStack::new(&mut buf),
            ),
            FactorKind::Lu => unreachable!("handled above"),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A chain of 6 nodes (elements = consecutive node pairs), node 0 fixed in x: an unsymmetric, diagonally
    /// dominant matrix on the pattern, values from a fixed formula.
    fn system(skew: f64) -> ReducedSystem {
        let elems: Vec<[usize; 2]> = (0..5).map(|i| [i, i + 1]).collect();
        let mut s = ReducedSystem::new(6, elems.iter().map(|e| e.as_slice()), &[0]);
        let a = &mut s.matrix;
        for j in 0..a.n {
            for k in a.col_ptr[j]..a.col_ptr[j + 1] {
                let i = a.row_idx[k];
                let sym = if i == j { 10.0 + j as f64 } else { -1.0 / (1.0 + (i + j) as f64) };
                let anti = if i == j { 0.0 } else { skew * (i as f64 - j as f64) / (1.0 + (i * j) as f64) };
                a.val[k] = sym + anti;
            }
        }
        s
    }

    fn dense(s: &ReducedSystem) -> Vec<Vec<f64>> {
        let a = &s.matrix;
        let mut d = vec![vec![0.0; a.n]; a.n];
        for j in 0..a.n {
            for k in a.col_ptr[j]..a.col_ptr[j + 1] {
                d[a.row_idx[k]][j] = a.val[k];
            }
        }
        d
    }

    /// `mul_unsym` is A x (not Aᵀ x) for an unsymmetric matrix.
    #[test]
    fn unsymmetric_product() {
        let s = system(0.7);
        let d = dense(&s);
        let n = s.matrix.n;
        let x: Vec<f64> = (0..n).map(|i| (i as f64 * 0.37).cos()).collect();
        let mut y = vec![0.0; n];
        s.mul_unsym(&x, &mut y);
        for i in 0..n {
            let e: f64 = (0..n).map(|j| d[i][j] * x[j]).sum();
            assert!((y[i] - e).abs() < 1e-13, "row {i}: {} vs {e}", y[i]);
        }
        // The matrix is genuinely unsymmetric.
        assert!((d[1][2] - d[2][1]).abs() > 0.1);
    }

    /// GMRES with the factor of the symmetric part of a *different* (stale) matrix reaches the requested
    /// residual, and with the symmetric part of the same symmetric matrix it is exact in one iteration.
    #[test]
    fn krylov_with_stale_factor() {
        let mut s = system(0.0);
        s.factor_symmetric_part().unwrap();
        let n = s.matrix.n;
        let b: Vec<f64> = (0..n).map(|i| 1.0 + i as f64).collect();
        let mut x = b.clone();
        let (its, ok) = s.solve_krylov(&mut x, 1e-12, 40, 100);
        assert!(ok && its == 1, "symmetric: {its} iterations");
        // Now the matrix changes (skew part and a scaled diagonal) but the factor stays.
        let stale = s.values.clone();
        let t = system(1.5);
        s.matrix.val = t.matrix.val.iter().map(|v| 1.3 * v).collect();
        assert_eq!(s.values, stale);
        let mut x = b.clone();
        let (its, ok) = s.solve_krylov(&mut x, 1e-10, 3, 100);
        assert!(ok && its > 1, "{its} iterations");
        let mut ax = vec![0.0; n];
        s.mul_unsym(&x, &mut ax);
        let r = ax.iter().zip(&b).map(|(p, q)| (p - q) * (p - q)).sum::<f64>().sqrt();
        assert!(r <= 1e-10, "residual {r:e}");
        // Too few iterations allowed: reported as not converged.
        let mut x = b.clone();
        let (its, ok) = s.solve_krylov(&mut x, 1e-14, 40, 1);
        assert!(!ok && its == 1);
    }
}
