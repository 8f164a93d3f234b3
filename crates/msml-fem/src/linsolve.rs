//! Linear solvers: sparse Cholesky (faer, symbolic analysis reusable) and preconditioned conjugate
//! gradients with the HiFlow3 preconditioner names.

use crate::sparse::SymCsc;
use faer::dyn_stack::{MemBuffer, MemStack};
use faer::sparse::linalg::cholesky::{
    factorize_symbolic_cholesky, CholeskySymbolicParams, LltRef, SymbolicCholesky, SymbolicCholeskyRaw,
    SymmetricOrdering,
};
use faer::sparse::{SparseColMatRef, SymbolicSparseColMatRef};
use faer::{Conj, Par, Side};
use std::sync::Arc;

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
    pub fn from_name(name: &str) -> Option<Preconditioner> {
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
    pub fn cg_from_names(precond: &str, max_iterations: usize, abs_tol: f64, rel_tol: f64) -> Option<LinearSolver> {
        Some(LinearSolver::Cg {
            preconditioner: Preconditioner::from_name(precond)?,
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
///
/// The symbolic analysis (faer's AMD ordering, supernodal structure) is shared by re-factorisations of the same
/// pattern. Solves run sequentially (see `solve_par`).
pub struct CholeskyFactor {
    symbolic: Arc<SymbolicCholesky<usize>>,
    values: Vec<f64>,
    n: usize,
}

impl std::fmt::Debug for CholeskyFactor {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "CholeskyFactor(n = {}, stored L entries = {})", self.n, self.values.len())
    }
}

fn faer_ref(a: &SymCsc) -> SparseColMatRef<'_, usize, f64> {
    let sym = SymbolicSparseColMatRef::new_checked(a.n, a.n, &a.col_ptr, None, &a.row_idx);
    SparseColMatRef::new(sym, &a.val)
}

/// Parallelism of the numeric factorisation: faer's global setting (rayon). The dense supernode kernels
/// split the output blocks between threads, not the sums, so the factor is the same for any thread count.
fn factor_par() -> Par {
    faer::get_global_parallelism()
}

/// Parallelism of the triangular solves: sequential. faer's rayon variant was 1.6× slower here (the supernodes
/// are small and the solve is memory bound), and a fixed operation order keeps the result thread-count independent.
fn solve_par() -> Par {
    Par::Seq
}

/// Solves `L Lᵀ x = b` in place with the stored values (f64 or the f32 copy).
fn llt_solve<T: faer::traits::ComplexField>(symbolic: &SymbolicCholesky<usize>, values: &[T], b: &mut [T]) {
    let n = b.len();
    let par = solve_par();
    let mut buf = MemBuffer::new(symbolic.solve_in_place_scratch::<T>(1, par));
    let mat = faer::MatMut::from_column_major_slice_mut(b, n, 1);
    LltRef::<usize, T>::new(symbolic, values).solve_in_place_with_conj(Conj::No, mat, par, MemStack::new(&mut buf));
}

impl CholeskyFactor {
    /// Symbolic analysis (fill-reducing ordering) and numeric factorisation.
    pub fn factor(a: &SymCsc) -> Result<CholeskyFactor, FactorError> {
        let m = faer_ref(a);
        // faer offers AMD, identity or a custom permutation. A level-structure nested dissection on the node
        // graph (leaves ordered by AMD) was tried on P0067: 13.7–14.2 M stored entries against AMD's 12.3 M.
        let symbolic = factorize_symbolic_cholesky(
            m.symbolic(),
            Side::Lower,
            SymmetricOrdering::Amd,
            CholeskySymbolicParams::default(),
        )
        .map_err(|e| FactorError::Other(format!("{e:?}")))?;
        Self::refactor_with(Arc::new(symbolic), a)
    }

    /// Numeric factorisation of a matrix with the same pattern as the one analysed before.
    pub fn refactor(&self, a: &SymCsc) -> Result<CholeskyFactor, FactorError> {
        Self::refactor_with(self.symbolic.clone(), a)
    }

    fn refactor_with(symbolic: Arc<SymbolicCholesky<usize>>, a: &SymCsc) -> Result<CholeskyFactor, FactorError> {
        let m = faer_ref(a);
        let mut values = Vec::new();
        values.try_reserve_exact(symbolic.len_val()).map_err(|_| FactorError::Other("out of memory".into()))?;
        values.resize(symbolic.len_val(), 0.0);
        let par = factor_par();
        let mut buf = MemBuffer::try_new(symbolic.factorize_numeric_llt_scratch::<f64>(par, Default::default()))
            .map_err(|_| FactorError::Other("out of memory".into()))?;
        symbolic
            .factorize_numeric_llt(
                &mut values,
                m,
                Side::Lower,
                Default::default(),
                par,
                MemStack::new(&mut buf),
                Default::default(),
            )
            .map_err(|e| match e {
                faer::linalg::cholesky::llt::factor::LltError::NonPositivePivot { index } => {
                    FactorError::NotPositiveDefinite(index)
                }
            })?;
        Ok(CholeskyFactor { symbolic, values, n: a.n })
    }

    /// Solves A x = b in place.
    pub fn solve_in_place(&self, b: &mut [f64]) {
        llt_solve(&self.symbolic, &self.values, b);
    }

    /// Dimension.
    pub fn dim(&self) -> usize {
        self.n
    }

    /// Stored entries of L (supernodal storage: dense supernode blocks, so slightly more than nnz(L)).
    pub fn stored_entries(&self) -> usize {
        self.values.len()
    }

    /// Number of supernodes (0 for a simplicial factor).
    pub fn supernodes(&self) -> usize {
        match self.symbolic.raw() {
            SymbolicCholeskyRaw::Supernodal(s) => s.n_supernodes(),
            SymbolicCholeskyRaw::Simplicial(_) => 0,
        }
    }

    /// A single-precision copy of the factor, for use as a preconditioner only (the solve reads half
    /// the bytes; the outer f64 iteration restores full accuracy).
    pub fn to_f32(&self) -> CholeskyFactorF32 {
        CholeskyFactorF32 { symbolic: self.symbolic.clone(), values: self.values.iter().map(|&v| v as f32).collect() }
    }
}

/// Single-precision copy of a [`CholeskyFactor`] (same symbolic structure), applied as z ≈ A⁻¹ r.
pub struct CholeskyFactorF32 {
    symbolic: Arc<SymbolicCholesky<usize>>,
    values: Vec<f32>,
}

impl std::fmt::Debug for CholeskyFactorF32 {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "CholeskyFactorF32(n = {}, stored L entries = {})", self.symbolic.nrows(), self.values.len())
    }
}

impl CholeskyFactorF32 {
    /// z = (L Lᵀ)⁻¹ r computed in f32 (r scaled by a power of two to max norm ≈ 1 and rounded to f32, result
    /// widened and scaled back: the solve is linear, and the scaling keeps tiny or huge residuals in f32's range).
    pub fn apply(&self, r: &[f64], z: &mut [f64]) {
        let max = r.iter().fold(0.0f64, |m, v| m.max(v.abs()));
        if !(max > 0.0 && max.is_finite()) {
            // Zero residual: zero correction (a non-finite one is left for the caller's finiteness check).
            z.iter_mut().zip(r).for_each(|(zi, ri)| *zi = if max == 0.0 { 0.0 } else { *ri });
            return;
        }
        // A power of two: scaling is exact, so in f32's normal range the result is bit-identical to no scaling.
        let scale = 2f64.powi(max.log2().floor() as i32);
        let mut b: Vec<f32> = r.iter().map(|&v| (v / scale) as f32).collect();
        llt_solve(&self.symbolic, &self.values, &mut b);
        for (zi, bi) in z.iter_mut().zip(&b) {
            *zi = f64::from(*bi) * scale;
        }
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
