//! Problem definition and the time loop (static, quasi-static load stepping, Newmark dynamics).
//!
//! Linear algebra strategy: Dirichlet dofs are eliminated symmetrically (the free-free block of K_eff is
//! factored, the prescribed values move to the right-hand side), so Cholesky and CG stay valid. K_eff is
//! factored once and reused every step; it is re-factored only when the set of constrained dofs changes
//! (release of the ring displacements). Contact terms are handled without re-factoring as long as
//! possible: the step is solved by PCG on K_eff + K_contact preconditioned with the stored factor; when
//! PCG needs more than `refactor_after_iterations` iterations the factor is rebuilt for
//! K_eff + K_contact (new sparsity pattern) and reused as preconditioner for the following steps.
//! Each step iterates detection → solve until the active set changes by at most
//! `ContactConfig::active_set_tolerance` (fraction) or `max_active_set_iterations` is reached.
//!
//! Cost per PCG iteration (the P0067 scenario is bound by it, see `docs/benchmarks.md`): the preconditioner
//! applies a single-precision copy of the factor (the triangular solves are memory bound, f32 halves the bytes;
//! the outer iteration is f64, so the converged solution is unchanged to the tolerance), and the product uses a
//! 3×3 node-block copy of the matrix. Active-set iterations whose solution only feeds the next detection are
//! solved to `RunOptions::active_set_trial_tolerance`; the iterate that is accepted is then continued to the
//! full tolerance [`PCG_TOLERANCE`] with the same contact terms, so every step's answer meets the same
//! tolerance as before.

use crate::assembly::{assemble, body_force_load, dot_slice, facet_normal_load, AssembledSystem, Material};
use crate::bc::{compile_constraints, CompiledConstraints, NodeConstraint, RampSchedule};
use crate::contact::{detect, ContactConfig, ContactSide, ContactTerm};
use crate::error::{FemError, RunError};
use crate::linsolve::{pcg, CholeskyFactor, CholeskyFactorF32, FactorError, LinearSolver, PreconditionerOp};
use crate::loads::{PointForce, PointTarget, PressureLoad};
use crate::mesh::FemMesh;
use crate::newmark::{NewmarkConstants, RayleighDamping};
use crate::sparse::{BlockSym3, SymCsc};
use std::time::Instant;

/// A contact term on the free dofs: stiffness k and the (free dof, coefficient) pairs of its gap vector b.
type ReducedTerm = (f64, Vec<(usize, f64)>);

/// Relative residual ‖b − A x‖ ≤ tol·‖b‖ of the PCG on the contact system preconditioned with the stored factor.
pub const PCG_TOLERANCE: f64 = 1e-9;

/// Everything that defines the boundary-value problem.
#[derive(Debug, Clone)]
pub struct Problem {
    /// Mesh (P1 or P2).
    pub mesh: FemMesh,
    /// Material.
    pub material: Material,
    /// Dirichlet constraints on nodes.
    pub constraints: Vec<NodeConstraint>,
    /// Ramp and release of the ramped constraints.
    pub ramp: RampSchedule,
    /// Facet pressures.
    pub pressures: Vec<PressureLoad>,
    /// Point forces.
    pub point_forces: Vec<PointForce>,
    /// Body force per volume [mN/mm³], e.g. ρ·g (constant in time).
    pub body_force: [f64; 3],
    /// Penalty contact between two facet sets.
    pub contact: Option<ContactConfig>,
}

impl Problem {
    /// A problem with no constraints or loads.
    pub fn new(mesh: FemMesh, material: Material) -> Problem {
        Problem {
            mesh,
            material,
            constraints: Vec::new(),
            ramp: RampSchedule::default(),
            pressures: Vec::new(),
            point_forces: Vec::new(),
            body_force: [0.0; 3],
            contact: None,
        }
    }
}

/// Kind of analysis.
#[derive(Debug, Clone, PartialEq)]
pub enum Analysis {
    /// One static solve K u = f with loads and ramp evaluated at `time`.
    Static {
        /// Evaluation time [s].
        time: f64,
    },
    /// Load stepping: K u(t) = f(t) at t = n·dt, n = 0..=steps.
    QuasiStatic {
        /// Step [s].
        dt: f64,
        /// Number of steps after t = 0.
        steps: usize,
    },
    /// Newmark average acceleration with Rayleigh damping, n = 0..=steps (step 0 is the initial state).
    Dynamic {
        /// Step [s] (`DeltaT`).
        dt: f64,
        /// Number of steps (`MaxTimeStepIts`).
        steps: usize,
        /// Rayleigh damping.
        damping: RayleighDamping,
        /// Use a lumped mass matrix.
        lumped_mass: bool,
    },
}

/// Solver and output options.
#[derive(Debug, Clone)]
pub struct RunOptions {
    /// Linear solver.
    pub linear_solver: LinearSolver,
    /// Call the output callback when step % output_every == 0 (`VisPerXTs`); 0 = only the last step.
    pub output_every: usize,
    /// Initial displacement per node (default zero).
    pub initial_displacement: Option<Vec<[f64; 3]>>,
    /// Initial velocity per node (default zero).
    pub initial_velocity: Option<Vec<[f64; 3]>>,
    /// With Cholesky and contact: re-factor when PCG needs more iterations than this.
    pub refactor_after_iterations: usize,
    /// With Cholesky and contact: relative tolerance of the active-set iterations that may not be the final
    /// one (their solution only feeds the next contact detection); the accepted iterate is always continued to
    /// [`PCG_TOLERANCE`]. Values ≤ [`PCG_TOLERANCE`] solve every iteration fully. Default 1e-6 (on P0067 the
    /// trial displacements then differ from the full solve by < 0.5 µm).
    pub active_set_trial_tolerance: f64,
}

impl Default for RunOptions {
    fn default() -> Self {
        RunOptions {
            linear_solver: LinearSolver::Cholesky,
            output_every: 1,
            initial_displacement: None,
            initial_velocity: None,
            refactor_after_iterations: 12,
            active_set_trial_tolerance: 1e-6,
        }
    }
}

/// Contact statistics of one step.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct ContactReport {
    /// Coaptation area [mm²]: mean of the nodal areas of A and of B within the search radius of the
    /// other surface.
    pub area: f64,
    /// Nodal area of set A in contact.
    pub area_a: f64,
    /// Nodal area of set B in contact.
    pub area_b: f64,
    /// Area with an active penalty term (penetrating nodes), mean of both passes [mm²].
    pub active_area: f64,
    /// Number of active (penetrating) penalty terms.
    pub active_terms: usize,
    /// Largest penetration [mm] after the solve (linearised gap of the active terms).
    pub max_penetration: f64,
    /// Penalty-weighted mean penetration [mm] (= mean contact pressure / ε_N).
    pub mean_penetration: f64,
    /// Active-set iterations used.
    pub iterations: usize,
    /// Sum of the penalty forces ε_N A_s (−g) over active terms (positive = pressing) [mN].
    pub normal_force: f64,
}

/// State passed to the output callback.
#[derive(Debug, Clone)]
pub struct StepState<'a> {
    /// Step index (0 = initial state).
    pub step: usize,
    /// Time t = step·dt [s].
    pub time: f64,
    /// Displacement per node (all nodes, vertices first) [mm].
    pub displacement: &'a [[f64; 3]],
    /// Velocity per node (dynamic analysis only).
    pub velocity: Option<&'a [[f64; 3]]>,
    /// Contact statistics (default when contact is off).
    pub contact: ContactReport,
    /// Linear-solver iterations in this step (0 for a direct solve).
    pub linear_iterations: usize,
    /// Factorisations so far.
    pub factorisations: usize,
}

/// Summary of a run.
#[derive(Debug, Clone)]
pub struct RunSummary {
    /// Steps taken (not counting step 0 of a dynamic run).
    pub steps: usize,
    /// Number of numeric factorisations of the system matrix.
    pub factorisations: usize,
    /// Total linear-solver iterations.
    pub linear_iterations: usize,
    /// Final displacement per node.
    pub displacement: Vec<[f64; 3]>,
    /// Final velocity per node (zero for static runs).
    pub velocity: Vec<[f64; 3]>,
    /// Wall time of K/M assembly [s].
    pub assembly_seconds: f64,
    /// Wall time spent in factorisations [s].
    pub factorisation_seconds: f64,
    /// Wall time of the time loop excluding factorisations [s].
    pub stepping_seconds: f64,
    /// Identical duplicate constraints that were merged.
    pub merged_duplicate_constraints: usize,
    /// Stored entries of the last system factor L (supernodal blocks; 0 without a factor).
    pub factor_entries: usize,
}

fn to_nodes(u: &[f64]) -> Vec<[f64; 3]> {
    u.chunks_exact(3).map(|c| [c[0], c[1], c[2]]).collect()
}

/// The eliminated linear system of the current constraint set.
struct ReducedSystem {
    free_map: Vec<Option<usize>>,
    free: Vec<usize>,
    a_ff: SymCsc,
    /// Block copy of `a_ff` for the PCG products (when its pattern is made of node blocks).
    a_ff_blocks: Option<BlockSym3>,
    factor: Option<CholeskyFactor>,
    /// Single-precision copy of `factor`, the PCG preconditioner (half the bytes per triangular solve).
    factor_f32: Option<CholeskyFactorF32>,
    factor_has_contact: bool,
    precond: Option<PreconditionerOp>,
}

struct Engine<'p> {
    problem: &'p Problem,
    options: &'p RunOptions,
    a_full: SymCsc,
    constraints: CompiledConstraints,
    sides: Option<[ContactSide; 2]>,
    reduced: Option<(Vec<bool>, ReducedSystem)>,
    factorisations: usize,
    factor_seconds: f64,
    factor_entries: usize,
    linear_iterations: usize,
    tol: f64,
}

impl<'p> Engine<'p> {
    fn factor(&mut self, a: &SymCsc, step: usize) -> Result<CholeskyFactor, FemError> {
        let t0 = Instant::now();
        let f = CholeskyFactor::factor(a).map_err(|e| match e {
            FactorError::NotPositiveDefinite(pivot) => FemError::NotPositiveDefinite { step, pivot },
            FactorError::Other(reason) => FemError::Factorisation { step, reason },
        });
        self.factor_seconds += t0.elapsed().as_secs_f64();
        self.factorisations += 1;
        f
    }

    /// Which constrained dofs are active at time t.
    fn active_mask(&self, t: f64) -> Vec<bool> {
        let released = self.problem.ramp.released(t, self.tol);
        self.constraints.ramped.iter().map(|&r| !(r && released)).collect()
    }

    fn ensure_reduced(&mut self, mask: Vec<bool>, step: usize) -> Result<(), FemError> {
        if let Some((m, _)) = &self.reduced {
            if *m == mask {
                return Ok(());
            }
        }
        let (free_map, free) = free_dofs(self.a_full.n, &self.constraints.dofs, &mask);
        let a_ff = self.a_full.principal_submatrix(&free_map, free.len());
        // The Cholesky factor is built lazily by the first solve, so that a body held only by contact
        // is factored together with its contact terms.
        let _ = step;
        let (factor, precond) = match &self.options.linear_solver {
            LinearSolver::Cholesky => (None, None),
            LinearSolver::Cg { preconditioner, .. } => (None, Some(PreconditionerOp::new(*preconditioner, &a_ff))),
        };
        self.reduced = Some((
            mask,
            ReducedSystem {
                free_map,
                free,
                a_ff_blocks: if self.problem.contact.is_some() { BlockSym3::from_sym(&a_ff) } else { None },
                a_ff,
                factor,
                factor_f32: None,
                factor_has_contact: false,
                precond,
            },
        ));
        Ok(())
    }

    /// Constrained values at time t (full dof vector, zeros elsewhere) for the active mask.
    fn prescribed(&self, t: f64, mask: &[bool]) -> Vec<f64> {
        let f = self.problem.ramp.factor(t, self.tol);
        let mut g = vec![0.0; self.a_full.n];
        for (i, &d) in self.constraints.dofs.iter().enumerate() {
            if mask[i] {
                let v = self.constraints.values[i];
                g[d] = if self.constraints.ramped[i] { f * v } else { v };
            }
        }
        g
    }

    /// Solves A u = rhs with the prescribed values `g` (full vector) and optional contact.
    fn solve(
        &mut self,
        rhs: &[f64],
        g: &[f64],
        guess: &[f64],
        step: usize,
    ) -> Result<(Vec<f64>, usize, ContactReport), FemError> {
        let n = self.a_full.n;
        // A·g touches only the constrained columns (symmetric storage: column d = row d).
        let mut y = vec![0.0; n];
        for &d in &self.constraints.dofs {
            let gd = g[d];
            if gd != 0.0 {
                for k in self.a_full.col_ptr[d]..self.a_full.col_ptr[d + 1] {
                    y[self.a_full.row_idx[k]] += self.a_full.val[k] * gd;
                }
            }
        }
        let (_, red) = self.reduced.as_ref().expect("reduced system");
        let free = red.free.clone();
        let b: Vec<f64> = free.iter().map(|&d| rhs[d] - y[d]).collect();
        let mut x: Vec<f64> = free.iter().map(|&d| guess[d]).collect();
        let assemble_full = |x: &[f64]| {
            let mut u = g.to_vec();
            for (i, &d) in free.iter().enumerate() {
                u[d] = x[i];
            }
            u
        };
        let mut iterations = 0;
        let mut report = ContactReport::default();
        let (Some(cfg), Some(sides)) = (self.problem.contact.clone(), self.sides.take()) else {
            iterations += self.solve_linear(&b, &mut x, &[], step, None)?;
            return Ok((assemble_full(&x), iterations, report));
        };
        let reference = self.problem.mesh.nodes();
        let mut prev_active: Option<Vec<(u8, usize)>> = None;
        let mut last_terms: Vec<ContactTerm> = Vec::new();
        let mut result = Ok(());
        // Trial tolerance of the active-set iterations that may not be final (factor-preconditioned PCG only:
        // the CG solver keeps the scene's tolerances).
        let trial = self.options.active_set_trial_tolerance;
        let loose_tol = match self.options.linear_solver {
            LinearSolver::Cholesky if trial > PCG_TOLERANCE => Some(trial),
            _ => None,
        };
        let mut last_loose: Option<(Vec<f64>, Vec<ReducedTerm>)> = None;
        for it in 0..cfg.max_active_set_iterations.max(1) {
            let u = assemble_full(&x);
            let cur: Vec<[f64; 3]> =
                (0..reference.len()).map(|i| [0, 1, 2].map(|k| reference[i][k] + u[3 * i + k])).collect();
            // Widening the search with the previous penetration was tried; with the legacy P0067 loads
            // (|u| > 50 mm) it picks up far-side facets and runs away, so the radius stays fixed.
            let det = detect(&sides, reference, &cur, &cfg, cfg.search_radius);
            report.area_a = det.area_a;
            report.area_b = det.area_b;
            report.area = 0.5 * (det.area_a + det.area_b);
            report.iterations = it + 1;
            report.active_terms = det.terms.len();
            let active: Vec<(u8, usize)> = det.terms.iter().map(|t| t.slave).collect();
            if it > 0 {
                if let Some(prev) = &prev_active {
                    let changed = symmetric_difference(prev, &active);
                    let allowed = (cfg.active_set_tolerance * active.len().max(prev.len()) as f64).floor() as usize
                        + usize::from(cfg.active_set_tolerance > 0.0);
                    if changed <= allowed {
                        break;
                    }
                }
            }
            last_terms = det.terms.clone();
            // Contact rhs: −k (g_x + B_c·u_c) B_f on the free dofs.
            let red = &self.reduced.as_ref().unwrap().1;
            let mut bc = b.clone();
            let mut reduced_terms = Vec::with_capacity(det.terms.len());
            for t in &det.terms {
                let mut gc = t.g_x;
                for j in 0..12 {
                    if red.free_map[t.dofs[j]].is_none() {
                        gc += t.b[j] * g[t.dofs[j]];
                    }
                }
                let mut rt = Vec::with_capacity(12);
                for j in 0..12 {
                    if let Some(fi) = red.free_map[t.dofs[j]] {
                        bc[fi] -= t.k * gc * t.b[j];
                        rt.push((fi, t.b[j]));
                    }
                }
                reduced_terms.push((t.k, rt));
            }
            // Only the last allowed iteration is known to be final beforehand; the others may be loose.
            let loose = loose_tol.filter(|_| it + 1 < cfg.max_active_set_iterations.max(1));
            match self.solve_linear(&bc, &mut x, &reduced_terms, step, loose) {
                Ok(k) => iterations += k,
                Err(e) => {
                    result = Err(e);
                    break;
                }
            }
            last_loose = if loose.is_some() { Some((bc, reduced_terms)) } else { None };
            prev_active = Some(active);
        }
        if let (Ok(()), Some((bc, terms))) = (&result, last_loose.take()) {
            match self.solve_linear(&bc, &mut x, &terms, step, None) {
                Ok(k) => iterations += k,
                Err(e) => result = Err(e),
            }
        }
        // Contact statistics with the terms of the last solve (the ones the equilibrium used).
        if result.is_ok() {
            let u = assemble_full(&x);
            let (mut force, mut ksum) = (0.0, 0.0);
            for t in &last_terms {
                let gap: f64 = t.g_x + (0..12).map(|j| t.b[j] * u[t.dofs[j]]).sum::<f64>();
                report.max_penetration = report.max_penetration.max(-gap);
                force += -t.k * gap;
                ksum += t.k;
            }
            report.normal_force = force;
            let (mut aa, mut ab) = (0.0, 0.0);
            for t in &last_terms {
                // k = ½ ε A_s ⇒ A_s = 2k/ε.
                let area = 2.0 * t.k / cfg.penalty;
                if t.slave.0 == 0 {
                    aa += area;
                } else {
                    ab += area;
                }
            }
            report.active_area = 0.5 * (aa + ab);
            report.mean_penetration = if ksum > 0.0 { force / ksum } else { 0.0 };
        }
        self.sides = Some(sides);
        result?;
        Ok((assemble_full(&x), iterations, report))
    }

    /// Solves (A_ff + Σ k b bᵀ) x = rhs on the free dofs; returns iterations.
    fn solve_linear(
        &mut self,
        rhs: &[f64],
        x: &mut [f64],
        terms: &[(f64, Vec<(usize, f64)>)],
        step: usize,
        loose: Option<f64>,
    ) -> Result<usize, FemError> {
        let solver = self.options.linear_solver.clone();
        let refactor_after = self.options.refactor_after_iterations;
        // The f32 preconditioner copy is only used by the PCG on contact systems.
        let has_contact_model = self.problem.contact.is_some();
        let red = &self.reduced.as_ref().unwrap().1;
        let op = |v: &[f64], out: &mut [f64]| {
            match &red.a_ff_blocks {
                Some(b) => b.mul_vec(v, out),
                None => red.a_ff.mul_vec(v, out),
            }
            for (k, t) in terms {
                let s: f64 = t.iter().map(|(i, b)| b * v[*i]).sum();
                for (i, b) in t {
                    out[*i] += k * s * b;
                }
            }
        };
        let scale = dot_slice(rhs, rhs).sqrt();
        match solver {
            LinearSolver::Cholesky => {
                let Some(f) = red.factor.as_ref() else {
                    let a = with_terms(&red.a_ff, terms);
                    let nf = self.factor(&a, step)?;
                    x.copy_from_slice(rhs);
                    nf.solve_in_place(x);
                    self.factor_entries = nf.stored_entries();
                    let red = &mut self.reduced.as_mut().unwrap().1;
                    red.factor_f32 = has_contact_model.then(|| nf.to_f32());
                    red.factor = Some(nf);
                    red.factor_has_contact = !terms.is_empty();
                    return Ok(0);
                };
                if terms.is_empty() && !red.factor_has_contact {
                    x.copy_from_slice(rhs);
                    f.solve_in_place(x);
                    return Ok(0);
                }
                let out = pcg(
                    &op,
                    |r: &[f64], z: &mut [f64]| match &red.factor_f32 {
                        Some(f32) => f32.apply(r, z),
                        None => {
                            z.copy_from_slice(r);
                            f.solve_in_place(z);
                        }
                    },
                    rhs,
                    x,
                    4 * refactor_after.max(1),
                    1e-300,
                    loose.unwrap_or(PCG_TOLERANCE),
                );
                self.linear_iterations += out.iterations;
                if out.converged && out.iterations <= refactor_after {
                    return Ok(out.iterations);
                }
                // The stored factor has drifted too far from the current matrix: re-factor with the
                // contact terms included (it serves as preconditioner for the following solves).
                let a = with_terms(&red.a_ff, terms);
                let has_contact = !terms.is_empty();
                let nf = self.factor(&a, step)?;
                if !out.converged {
                    x.copy_from_slice(rhs);
                    nf.solve_in_place(x);
                }
                self.factor_entries = nf.stored_entries();
                let red = &mut self.reduced.as_mut().unwrap().1;
                red.factor_f32 = has_contact_model.then(|| nf.to_f32());
                red.factor = Some(nf);
                red.factor_has_contact = has_contact;
                Ok(out.iterations)
            }
            LinearSolver::Cg { max_iterations, abs_tolerance, rel_tolerance, .. } => {
                let p = red.precond.as_ref().unwrap();
                let out = pcg(
                    &op,
                    |r: &[f64], z: &mut [f64]| p.apply(&red.a_ff, r, z),
                    rhs,
                    x,
                    max_iterations,
                    abs_tolerance,
                    rel_tolerance,
                );
                self.linear_iterations += out.iterations;
                if !out.converged {
                    return Err(FemError::NotConverged {
                        step,
                        solver: "CG".into(),
                        iterations: out.iterations,
                        residual: out.residual,
                        tolerance: abs_tolerance.max(rel_tolerance * scale),
                    });
                }
                Ok(out.iterations)
            }
        }
    }
}

/// The dofs not held by an active constraint (`mask[i]` for `constrained[i]`): dof → free index, and the free
/// dofs in order.
fn free_dofs(n: usize, constrained: &[usize], mask: &[bool]) -> (Vec<Option<usize>>, Vec<usize>) {
    let mut is_c = vec![false; n];
    for (&d, _) in constrained.iter().zip(mask).filter(|(_, &m)| m) {
        is_c[d] = true;
    }
    let mut map = vec![None; n];
    let mut free = Vec::new();
    for d in 0..n {
        if !is_c[d] {
            map[d] = Some(free.len());
            free.push(d);
        }
    }
    (map, free)
}

/// Size of the symmetric difference of two sorted lists.
fn symmetric_difference(a: &[(u8, usize)], b: &[(u8, usize)]) -> usize {
    let (mut i, mut j, mut n) = (0, 0, 0);
    while i < a.len() && j < b.len() {
        match a[i].cmp(&b[j]) {
            std::cmp::Ordering::Equal => {
                i += 1;
                j += 1;
            }
            std::cmp::Ordering::Less => {
                n += 1;
                i += 1;
            }
            std::cmp::Ordering::Greater => {
                n += 1;
                j += 1;
            }
        }
    }
    n + (a.len() - i) + (b.len() - j)
}

/// A + Σ k b bᵀ as a new sparse matrix.
fn with_terms(a: &SymCsc, terms: &[(f64, Vec<(usize, f64)>)]) -> SymCsc {
    if terms.is_empty() {
        return a.clone();
    }
    let mut entries = Vec::new();
    for (k, t) in terms {
        for (i, bi) in t {
            for (j, bj) in t {
                entries.push((*i, *j, k * bi * bj));
            }
        }
    }
    a.plus_entries(&entries)
}

/// Precomputed load vectors.
struct Loads {
    pressure_unit: Vec<Vec<f64>>,
    point_unit: Vec<Vec<f64>>,
    body: Vec<f64>,
}

impl Loads {
    fn new(problem: &Problem) -> Result<Loads, FemError> {
        let mesh = &problem.mesh;
        let n = mesh.n_dofs();
        let mut pressure_unit = Vec::new();
        for p in &problem.pressures {
            let mut f = vec![0.0; n];
            for fi in mesh.facets_with_material(&p.materials) {
                let nodal = facet_normal_load(mesh, fi);
                for (j, &v) in mesh.facets()[fi].nodes.iter().enumerate() {
                    for k in 0..3 {
                        f[3 * v + k] += nodal[j][k];
                    }
                }
            }
            pressure_unit.push(f);
        }
        let mut point_unit = Vec::new();
        for (i, pf) in problem.point_forces.iter().enumerate() {
            let mut f = vec![0.0; n];
            match &pf.target {
                PointTarget::Node(v) => {
                    if *v >= mesh.n_nodes() {
                        return Err(FemError::NodeIndexOutOfRange {
                            entity: "point force",
                            index: i,
                            node: *v,
                            n_nodes: mesh.n_nodes(),
                        });
                    }
                    for k in 0..3 {
                        f[3 * v + k] += pf.force[k];
                    }
                }
                PointTarget::Facet { facet, weights } => {
                    let Some(fc) = mesh.facets().get(*facet) else {
                        return Err(FemError::FacetIndexOutOfRange {
                            entity: "point force",
                            facet: *facet,
                            n_facets: mesh.facets().len(),
                        });
                    };
                    for m in 0..3 {
                        for k in 0..3 {
                            f[3 * fc.nodes[m] + k] += weights[m] * pf.force[k];
                        }
                    }
                }
            }
            point_unit.push(f);
        }
        let body =
            if problem.body_force != [0.0; 3] { body_force_load(mesh, problem.body_force) } else { vec![0.0; n] };
        Ok(Loads { pressure_unit, point_unit, body })
    }

    fn at(&self, problem: &Problem, t: f64) -> Vec<f64> {
        let mut f = self.body.clone();
        for (p, unit) in problem.pressures.iter().zip(&self.pressure_unit) {
            let v = p.profile.value(t);
            if v != 0.0 {
                for (fi, ui) in f.iter_mut().zip(unit) {
                    *fi -= v * ui;
                }
            }
        }
        for (p, unit) in problem.point_forces.iter().zip(&self.point_unit) {
            let v = p.profile.value(t);
            if v != 0.0 {
                for (fi, ui) in f.iter_mut().zip(unit) {
                    *fi += v * ui;
                }
            }
        }
        f
    }
}

/// Assembled external load vector f(t) (dof vector) of a problem, as used by the time loop.
pub fn external_load(problem: &Problem, t: f64) -> Result<Vec<f64>, FemError> {
    Ok(Loads::new(problem)?.at(problem, t))
}

fn check_finite(u: &[f64], step: usize, time: f64) -> Result<(), FemError> {
    if let Some(i) = u.iter().position(|v| !v.is_finite()) {
        return Err(FemError::NonFinite { step, time, node: i / 3 });
    }
    Ok(())
}

/// Runs an analysis. `on_output` is called at step 0 and every `output_every` steps (and always at the
/// last step); `on_progress(step, total)` after every step.
pub fn run<E: std::error::Error + 'static>(
    problem: &Problem,
    analysis: &Analysis,
    options: &RunOptions,
    mut on_output: impl FnMut(&StepState) -> Result<(), E>,
    mut on_progress: impl FnMut(usize, usize),
) -> Result<RunSummary, RunError<E>> {
    let mesh = &problem.mesh;
    let n = mesh.n_dofs();
    let (dt, steps) = match analysis {
        Analysis::Static { .. } => (1.0, 0),
        Analysis::QuasiStatic { dt, steps } | Analysis::Dynamic { dt, steps, .. } => (*dt, *steps),
    };
    if !(dt > 0.0 && dt.is_finite()) {
        return Err(FemError::InvalidConfig {
            key: "DeltaT",
            reason: format!("time step must be positive and finite, got {dt}"),
        }
        .into());
    }
    if !(problem.material.mu > 0.0 && problem.material.lambda > -2.0 / 3.0 * problem.material.mu) {
        return Err(FemError::InvalidConfig {
            key: "material",
            reason: format!(
                "need μ > 0 and λ > −2μ/3 (got λ = {}, μ = {})",
                problem.material.lambda, problem.material.mu
            ),
        }
        .into());
    }
    let dynamic = matches!(analysis, Analysis::Dynamic { .. });
    if dynamic && !(problem.material.density > 0.0) {
        return Err(FemError::InvalidConfig {
            key: "density",
            reason: format!("dynamic analysis needs a positive density, got {}", problem.material.density),
        }
        .into());
    }
    for (what, v) in
        [("initial_displacement", &options.initial_displacement), ("initial_velocity", &options.initial_velocity)]
    {
        if let Some(v) = v {
            if v.len() != mesh.n_nodes() {
                return Err(FemError::LengthMismatch { what, got: v.len(), expected: mesh.n_nodes() }.into());
            }
        }
    }
    let t_asm = Instant::now();
    let lumped = matches!(analysis, Analysis::Dynamic { lumped_mass: true, .. });
    let AssembledSystem { stiffness, mass, .. } = assemble(mesh, &problem.material, lumped);
    let loads = Loads::new(problem)?;
    let assembly_seconds = t_asm.elapsed().as_secs_f64();
    let constraints = compile_constraints(&problem.constraints, mesh.n_nodes())?;
    let merged = constraints.merged_duplicates;
    let (nm, damping) = match analysis {
        Analysis::Dynamic { dt, damping, .. } => (Some(NewmarkConstants::average_acceleration(*dt)), *damping),
        _ => (None, RayleighDamping::NONE),
    };
    let a_full = match nm {
        Some(c) => {
            let (df, al, be) = (damping.factor, damping.alpha, damping.beta);
            stiffness.combine(&[(1.0 + c.a1 * df * be, &stiffness), (c.a0 + c.a1 * df * al, &mass)])
        }
        None => stiffness.clone(),
    };
    let sides = problem
        .contact
        .as_ref()
        .map(|c| [ContactSide::new(mesh, &c.materials_a), ContactSide::new(mesh, &c.materials_b)]);
    let _ = sides.as_ref().map(|s| s[0].total_area());
    let mut eng = Engine {
        problem,
        options,
        a_full,
        constraints,
        sides,
        reduced: None,
        factorisations: 0,
        factor_seconds: 0.0,
        factor_entries: 0,
        linear_iterations: 0,
        tol: 1e-9 * dt,
    };
    let mut u = options
        .initial_displacement
        .as_ref()
        .map(|v| v.iter().flatten().copied().collect())
        .unwrap_or_else(|| vec![0.0; n]);
    let mut v: Vec<f64> = options
        .initial_velocity
        .as_ref()
        .map(|v| v.iter().flatten().copied().collect())
        .unwrap_or_else(|| vec![0.0; n]);
    let mut a = vec![0.0; n];
    let every = options.output_every;
    let t_loop = Instant::now();
    let emit = |on_output: &mut dyn FnMut(&StepState) -> Result<(), E>,
                step: usize,
                time: f64,
                u: &[f64],
                v: Option<&[f64]>,
                contact: ContactReport,
                its: usize,
                facts: usize|
     -> Result<(), RunError<E>> {
        let disp = to_nodes(u);
        let vel = v.map(to_nodes);
        let st = StepState {
            step,
            time,
            displacement: &disp,
            velocity: vel.as_deref(),
            contact,
            linear_iterations: its,
            factorisations: facts,
        };
        on_output(&st).map_err(|source| RunError::Output { step, source })
    };
    let is_output = |step: usize| (every > 0 && step % every == 0) || step == steps;

    match analysis {
        Analysis::Static { time } => {
            let t = *time;
            let mask = eng.active_mask(t);
            eng.ensure_reduced(mask.clone(), 0)?;
            let g = eng.prescribed(t, &mask);
            let f = loads.at(problem, t);
            let (un, its, rep) = eng.solve(&f, &g, &u, 0)?;
            check_finite(&un, 0, t)?;
            u = un;
            emit(&mut on_output, 0, t, &u, None, rep, its, eng.factorisations)?;
            on_progress(0, 0);
        }
        Analysis::QuasiStatic { dt, steps } => {
            for step in 0..=*steps {
                let t = step as f64 * dt;
                let mask = eng.active_mask(t);
                eng.ensure_reduced(mask.clone(), step)?;
                let g = eng.prescribed(t, &mask);
                let f = loads.at(problem, t);
                let (un, its, rep) = eng.solve(&f, &g, &u, step)?;
                check_finite(&un, step, t)?;
                u = un;
                if is_output(step) {
                    emit(&mut on_output, step, t, &u, None, rep, its, eng.factorisations)?;
                }
                on_progress(step, *steps);
            }
        }
        Analysis::Dynamic { dt, steps, .. } => {
            let c = nm.unwrap();
            let (df, al, be) = (damping.factor, damping.alpha, damping.beta);
            // Consistent initial acceleration: M a₀ = f(0) − K u₀ − C v₀ on the free dofs.
            {
                let mask = eng.active_mask(0.0);
                let (map, free) = free_dofs(n, &eng.constraints.dofs, &mask);
                if !free.is_empty() {
                    let f0 = loads.at(problem, 0.0);
                    let mut ku = vec![0.0; n];
                    stiffness.mul_vec(&u, &mut ku);
                    let mut kv = vec![0.0; n];
                    stiffness.mul_vec(&v, &mut kv);
                    let mut mv = vec![0.0; n];
                    mass.mul_vec(&v, &mut mv);
                    let mut r: Vec<f64> =
                        free.iter().map(|&d| f0[d] - ku[d] - df * (al * mv[d] + be * kv[d])).collect();
                    if r.iter().any(|x| *x != 0.0) {
                        let mff = mass.principal_submatrix(&map, free.len());
                        let fm = eng.factor(&mff, 0)?;
                        eng.factorisations -= 1; // mass factor is not a system factorisation
                        fm.solve_in_place(&mut r);
                        for (i, &d) in free.iter().enumerate() {
                            a[d] = r[i];
                        }
                    }
                }
            }
            if is_output(0) {
                emit(&mut on_output, 0, 0.0, &u, Some(&v), ContactReport::default(), 0, eng.factorisations)?;
            }
            on_progress(0, *steps);
            let mut tmp1 = vec![0.0; n];
            // Block copies of M and K for the history product (half the bytes of the scalar layout).
            let history_blocks = match (BlockSym3::from_sym(&mass), BlockSym3::from_sym(&stiffness)) {
                (Some(mb), Some(kb)) if mb.same_pattern(&kb) => Some((mb, kb)),
                _ => None,
            };
            for step in 1..=*steps {
                let t = step as f64 * dt;
                let mask = eng.active_mask(t);
                eng.ensure_reduced(mask.clone(), step)?;
                let g = eng.prescribed(t, &mask);
                let (hm, hc) = c.history(&u, &v, &a);
                // R = F + M(hm + df·α·hc) + df·β·K hc
                let mh: Vec<f64> = hm.iter().zip(&hc).map(|(m, c)| m + df * al * c).collect();
                let kh: Vec<f64> = hc.iter().map(|x| df * be * x).collect();
                match &history_blocks {
                    Some((mb, kb)) => mb.mul_vec_pair(&mh, kb, &kh, &mut tmp1),
                    None => mass.mul_vec_pair(&mh, &stiffness, &kh, &mut tmp1),
                }
                let f = loads.at(problem, t);
                let rhs: Vec<f64> = (0..n).map(|i| f[i] + tmp1[i]).collect();
                // Warm start from the previous displacement (a Newmark predictor u + Δt v + Δt²/2 a was
                // tried and needs more PCG iterations in these heavily damped runs).
                let (un, its, rep) = eng.solve(&rhs, &g, &u, step)?;
                check_finite(&un, step, t)?;
                c.finish_step(&mut u, &mut v, &mut a, &un);
                if is_output(step) {
                    emit(&mut on_output, step, t, &u, Some(&v), rep, its, eng.factorisations)?;
                }
                on_progress(step, *steps);
            }
        }
    }
    let stepping_seconds = t_loop.elapsed().as_secs_f64() - eng.factor_seconds;
    Ok(RunSummary {
        steps,
        factorisations: eng.factorisations,
        linear_iterations: eng.linear_iterations,
        displacement: to_nodes(&u),
        velocity: to_nodes(&v),
        assembly_seconds,
        factorisation_seconds: eng.factor_seconds,
        stepping_seconds,
        merged_duplicate_constraints: merged,
        factor_entries: eng.factor_entries,
    })
}

/// Convenience: a static solve at `time`, returning the displacement per node.
pub fn solve_static(problem: &Problem, time: f64, options: &RunOptions) -> Result<Vec<[f64; 3]>, FemError> {
    let r = run::<std::convert::Infallible>(problem, &Analysis::Static { time }, options, |_| Ok(()), |_, _| {});
    match r {
        Ok(s) => Ok(s.displacement),
        Err(RunError::Fem(e)) => Err(e),
        Err(RunError::Output { source, .. }) => match source {},
    }
}
