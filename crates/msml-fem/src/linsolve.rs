//! Linear solvers: sparse Cholesky (faer, symbolic analysis reusable) and preconditioned conjugate
//! gradients with the HiFlow3 preconditioner names.

use crate::sparse::SymCsc;
use faer::linalg::solvers::Solve;
use faer::sparse::linalg::solvers::{Llt, SymbolicLlt};
use faer::sparse::{SparseColMatRef, SymbolicSparseColMatRef};
use faer::Side;

/// Preconditioner for CG, named as in the HiFlow3 scene (`LinearSolver/PreconditionerName`).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Preconditioner {
    /// `NOPRECOND`.
    None,
    /// `JACOBI`: diagonal scaling.
    Jacobi,
    /// `SGAUSS_SEIDEL`: one symmetric Gauss–Seidel sweep, M = (D+L) D⁻¹ (D+U).
    SymmetricGaussSeidel,
}

impl Preconditioner {
    /// Parses a HiFlow3 preconditioner name (case-insensitive); `None` for unsupported names.
    pub fn from_hiflow_name(name: &str) -> Option<Preconditioner> {
        match name.trim().to_ascii_uppercase().as_str() {
            "NOPRECOND" | "NONE" => Some(Preconditioner::None),
            "JACOBI" => Some(Preconditioner::Jacobi),
            "SGAUSS_SEIDEL" | "SYMMETRIC_GAUSS_SEIDEL" => Some(Preconditioner::SymmetricGaussSeidel),
            _ => None,
        }
    }
}

/// Which linear solver the time loop uses.
#[derive(Debug, Clone, PartialEq)]
pub enum LinearSolver {
    /// Sparse Cholesky of K_eff, factored once and reused (default).
    Cholesky,
    /// Conjugate gradients warm-started from the previous step.
    Cg {
        /// Preconditioner.
        preconditioner: Preconditioner,
        /// Iteration limit (`MaximumIterations`).
        max_iterations: usize,
        /// Absolute residual tolerance ‖r‖₂ (`AbsoluteTolerance`).
        abs_tolerance: f64,
        /// Relative tolerance ‖r‖₂/‖b‖₂ (`RelativeTolerance`); converged when either is met.
        rel_tolerance: f64,
    },
}

impl LinearSolver {
    /// From HiFlow3 names: `SolverName` (`CG`; anything else with Cholesky semantics is rejected by the
    /// caller) and `PreconditionerName`.
    pub fn cg_from_hiflow(precond: &str, max_iterations: usize, abs_tol: f64, rel_tol: f64) -> Option<LinearSolver> {
        Some(LinearSolver::Cg {
            preconditioner: Preconditioner::from_hiflow_name(precond)?,
            max_iterations,
            abs_tolerance: abs_tol,
            rel_tolerance: rel_tol,
        })
    }
}

/// Cholesky factorisation failure.
#[derive(Debug, Clone, PartialEq)]
pub enum FactorError {
    /// Non-positive pivot at the given (permuted) index.
    NotPositiveDefinite(usize),
    /// Other failure (memory).
    Other(String),
}

/// Sparse Cholesky factor L Lᵀ of a [`SymCsc`] (only its lower triangle is read).
pub struct CholeskyFactor {
    symbolic: SymbolicLlt<usize>,
    llt: Llt<usize, f64>,
    n: usize,
}

impl std::fmt::Debug for CholeskyFactor {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "CholeskyFactor(n = {})", self.n)
    }
}

fn faer_ref(a: &SymCsc) -> SparseColMatRef<'_, usize, f64> {
    let sym = SymbolicSparseColMatRef::new_checked(a.n, a.n, &a.col_ptr, None, &a.row_idx);
    SparseColMatRef::new(sym, &a.val)
}

impl CholeskyFactor {
    /// Symbolic analysis (fill-reducing ordering) and numeric factorisation.
    pub fn factor(a: &SymCsc) -> Result<CholeskyFactor, FactorError> {
        let m = faer_ref(a);
        let symbolic =
            SymbolicLlt::try_new(m.symbolic(), Side::Lower).map_err(|e| FactorError::Other(format!("{e:?}")))?;
        Self::refactor_with(symbolic, a)
    }

    /// Numeric factorisation of a matrix with the same pattern as the one analysed before.
    pub fn refactor(&self, a: &SymCsc) -> Result<CholeskyFactor, FactorError> {
        Self::refactor_with(self.symbolic.clone(), a)
    }

    fn refactor_with(symbolic: SymbolicLlt<usize>, a: &SymCsc) -> Result<CholeskyFactor, FactorError> {
        let m = faer_ref(a);
        let llt = Llt::try_new_with_symbolic(symbolic.clone(), m, Side::Lower).map_err(|e| match e {
            faer::sparse::linalg::LltError::Numeric(
                faer::linalg::cholesky::llt::factor::LltError::NonPositivePivot { index },
            ) => FactorError::NotPositiveDefinite(index),
            other => FactorError::Other(format!("{other:?}")),
        })?;
        Ok(CholeskyFactor { symbolic, llt, n: a.n })
    }

    /// Solves A x = b in place.
    pub fn solve_in_place(&self, b: &mut [f64]) {
        let mat = faer::MatMut::from_column_major_slice_mut(b, self.n, 1);
        self.llt.solve_in_place(mat);
    }

    /// Dimension.
    pub fn dim(&self) -> usize {
        self.n
    }
}

/// Applies a preconditioner z = P⁻¹ r for a matrix `a`.
#[derive(Debug, Clone)]
pub struct PreconditionerOp {
    kind: Preconditioner,
    inv_diag: Vec<f64>,
    diag: Vec<f64>,
}

impl PreconditionerOp {
    /// Builds the preconditioner data for `a`.
    pub fn new(kind: Preconditioner, a: &SymCsc) -> PreconditionerOp {
        let diag = a.diag();
        PreconditionerOp { kind, inv_diag: diag.iter().map(|d| if *d != 0.0 { 1.0 / d } else { 1.0 }).collect(), diag }
    }

    /// z = P⁻¹ r.
    pub fn apply(&self, a: &SymCsc, r: &[f64], z: &mut [f64]) {
        match self.kind {
            Preconditioner::None => z.copy_from_slice(r),
            Preconditioner::Jacobi => {
                for i in 0..r.len() {
                    z[i] = r[i] * self.inv_diag[i];
                }
            }
            Preconditioner::SymmetricGaussSeidel => {
                // Forward: (D + L) y = r (column i holds row i by symmetry).
                for i in 0..a.n {
                    let mut s = r[i];
                    for k in a.col_ptr[i]..a.col_ptr[i + 1] {
                        let j = a.row_idx[k];
                        if j >= i {
                            break;
                        }
                        s -= a.val[k] * z[j];
                    }
                    z[i] = s * self.inv_diag[i];
                }
                // Backward: (D + U) z = D y.
                for i in (0..a.n).rev() {
                    let mut s = self.diag[i] * z[i];
                    for k in (a.col_ptr[i]..a.col_ptr[i + 1]).rev() {
                        let j = a.row_idx[k];
                        if j <= i {
                            break;
                        }
                        s -= a.val[k] * z[j];
                    }
                    z[i] = s * self.inv_diag[i];
                }
            }
        }
    }
}

/// Outcome of a CG solve.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CgOutcome {
    /// Iterations used.
    pub iterations: usize,
    /// Final residual norm ‖b − A x‖₂ (recursive estimate).
    pub residual: f64,
    /// Whether the tolerance was met.
    pub converged: bool,
}

/// Preconditioned CG for `op(x) = A x`, starting from the given `x` (warm start).
/// Converged when ‖r‖ ≤ max(abs_tol, rel_tol·‖b‖).
pub fn pcg(
    op: impl Fn(&[f64], &mut [f64]),
    precond: impl Fn(&[f64], &mut [f64]),
    b: &[f64],
    x: &mut [f64],
    max_iterations: usize,
    abs_tol: f64,
    rel_tol: f64,
) -> CgOutcome {
    let n = b.len();
    let dot = crate::assembly::dot_slice;
    let mut r = vec![0.0; n];
    op(x, &mut r);
    for i in 0..n {
        r[i] = b[i] - r[i];
    }
    let tol = abs_tol.max(rel_tol * dot(b, b).sqrt());
    let mut rn = dot(&r, &r).sqrt();
    if rn <= tol {
        return CgOutcome { iterations: 0, residual: rn, converged: true };
    }
    let mut z = vec![0.0; n];
    precond(&r, &mut z);
    let mut p = z.clone();
    let mut rz = dot(&r, &z);
    let mut ap = vec![0.0; n];
    for it in 1..=max_iterations {
        op(&p, &mut ap);
        let pap = dot(&p, &ap);
        if !(pap > 0.0) {
            return CgOutcome { iterations: it, residual: rn, converged: false };
        }
        let alpha = rz / pap;
        for i in 0..n {
            x[i] += alpha * p[i];
            r[i] -= alpha * ap[i];
        }
        rn = dot(&r, &r).sqrt();
        if rn <= tol {
            return CgOutcome { iterations: it, residual: rn, converged: true };
        }
        precond(&r, &mut z);
        let rz_new = dot(&r, &z);
        let beta = rz_new / rz;
        rz = rz_new;
        for i in 0..n {
            p[i] = z[i] + beta * p[i];
        }
    }
    CgOutcome { iterations: max_iterations, residual: rn, converged: false }
}
