//! The scene (objects, meshes, sets, material regions, constraints per step, outputs) and the environment
//! (solver settings, simulation steps), generic over how element parameters are bound: `Scene<Binding>` in a plan,
//! `Scene<Value>` when handed to an exporter.

use std::collections::BTreeMap;

use crate::plan::Span;

/// A scene element instance such as `<linearElasticMaterial youngModulus="2350" …/>`.
#[derive(Debug, Clone, PartialEq)]
pub struct SceneElement<B> {
    /// Element tag (alphabet element name).
    pub tag: String,
    /// `id` attribute or an automatic `id1`, `id2`, ….
    pub id: String,
    /// Parameters (explicit values and declared defaults).
    pub params: BTreeMap<String, B>,
    /// Declaration site.
    pub span: Span,
}

/// `<mesh><linearTet id mesh/></mesh>`.
#[derive(Debug, Clone, PartialEq)]
pub struct MeshDecl<B> {
    /// `linearTet`, `quadraticTet` or `triangularTet`.
    pub kind: String,
    /// Mesh id.
    pub id: String,
    /// The mesh file.
    pub mesh: B,
    /// Declaration site.
    pub span: Span,
}

/// `<indexgroup id indices/>` inside `<sets><nodes|elements|surfaces>`.
#[derive(Debug, Clone, PartialEq)]
pub struct IndexGroup<B> {
    /// `nodes`, `elements` or `surfaces`.
    pub set_kind: String,
    /// Group id.
    pub id: String,
    /// Indices.
    pub indices: B,
    /// Declaration site.
    pub span: Span,
}

/// `<region id indices>` with material elements.
#[derive(Debug, Clone, PartialEq)]
pub struct MaterialRegion<B> {
    /// Region id.
    pub id: String,
    /// Element set (or, in the MVR sample, material ids).
    pub indices: Option<B>,
    /// Material elements.
    pub elements: Vec<SceneElement<B>>,
    /// Declaration site.
    pub span: Span,
}

/// `<constraint name forStep>` with constraint elements.
#[derive(Debug, Clone, PartialEq)]
pub struct ConstraintGroup<B> {
    /// Group name.
    pub name: String,
    /// The step it applies to (resolved step name, without `${}`).
    pub for_step: String,
    /// Constraint elements.
    pub elements: Vec<SceneElement<B>>,
    /// Declaration site.
    pub span: Span,
}

/// One `<object>`.
#[derive(Debug, Clone, PartialEq)]
pub struct SceneObject<B> {
    /// Object id.
    pub id: String,
    /// The mesh declaration.
    pub mesh: Option<MeshDecl<B>>,
    /// Index sets.
    pub sets: Vec<IndexGroup<B>>,
    /// Material regions.
    pub regions: Vec<MaterialRegion<B>>,
    /// Constraint groups.
    pub constraints: Vec<ConstraintGroup<B>>,
    /// Output requests (`<displacement id timestep/>`); each id is a referable output of the exporter node.
    pub outputs: Vec<SceneElement<B>>,
    /// Declaration site.
    pub span: Span,
}

/// The whole `<scene>`.
#[derive(Debug, Clone, PartialEq)]
pub struct Scene<B> {
    /// Objects in file order.
    pub objects: Vec<SceneObject<B>>,
}

/// `<solver …/>` with typed defaults (docs §1.4); enum values are normalised (`CG` → `iterativeCG` etc. is done by
/// the exporter feature check, the raw spelling is kept here).
#[derive(Debug, Clone, PartialEq)]
pub struct SolverSettings {
    /// `linearSolver` (default `iterativeCG`).
    pub linear_solver: String,
    /// `preconditioner` (default `SGAUSS_SEIDEL`).
    pub preconditioner: String,
    /// `processingUnit` (default `CPU`).
    pub processing_unit: String,
    /// `timeIntegration` (default `dynamicImplicitEuler`).
    pub time_integration: String,
    /// `dampingRayleighRatioMass` (default 0.0).
    pub damping_rayleigh_mass: f64,
    /// `dampingRayleighRatioStiffness` (default 0.2).
    pub damping_rayleigh_stiffness: f64,
    /// `mass` (default `lumped`).
    pub mass: String,
    /// `numParallelProcessesOnCPU`; `Some(0)` = prepare only.
    pub num_parallel_processes: Option<u32>,
    /// Exporter extension attributes (each exporter's registered prefix) and other unknown attributes, raw.
    pub extra: BTreeMap<String, String>,
    /// Declaration site (default span when absent).
    pub span: Span,
}

/// One `<step>`.
#[derive(Debug, Clone, PartialEq)]
pub struct Step {
    /// Step name.
    pub name: String,
    /// Time step \[s\].
    pub dt: f64,
    /// Number of time steps.
    pub iterations: u32,
    /// Gravity vector \[mm/s²\] as written (the original wrote m/s² values).
    pub gravity: [f64; 3],
    /// `visualizeSimResultsEvery1inXtimesteps` (default 1).
    pub output_every: u32,
    /// Declaration site.
    pub span: Span,
}

/// The `<environment>`.
#[derive(Debug, Clone, PartialEq)]
pub struct Environment {
    /// Solver settings.
    pub solver: SolverSettings,
    /// Simulation steps in file order.
    pub steps: Vec<Step>,
}

impl SolverSettings {
    /// Whether the environment asks for the solver input only (`numParallelProcessesOnCPU="0"`): an exporter
    /// then writes its files (and a run script) without running a solver.
    pub fn prepare_only(&self) -> bool {
        self.num_parallel_processes == Some(0)
    }

    /// Overrides a prepare-only request (`msml run --solve`): afterwards the environment reads as if
    /// `numParallelProcessesOnCPU` were absent, so an exporter that can solve in-process does. The change is part
    /// of the environment and hence of the exporter's cache key (a cached prepare-only result is not reused).
    pub fn request_solve(&mut self) {
        if self.prepare_only() {
            self.num_parallel_processes = None;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn settings(n: Option<u32>) -> SolverSettings {
        SolverSettings {
            linear_solver: "CG".into(),
            preconditioner: "SGAUSS_SEIDEL".into(),
            processing_unit: "CPU".into(),
            time_integration: "Newmark".into(),
            damping_rayleigh_mass: 0.5,
            damping_rayleigh_stiffness: 0.5,
            mass: "lumped".into(),
            num_parallel_processes: n,
            extra: BTreeMap::new(),
            span: Span::default(),
        }
    }

    #[test]
    fn request_solve_lifts_only_the_prepare_only_request() {
        let mut s = settings(Some(0));
        assert!(s.prepare_only());
        let before = crate::exec::resolve::canonical_environment(&Environment { solver: s.clone(), steps: vec![] });
        s.request_solve();
        assert!(!s.prepare_only());
        assert_eq!(s.num_parallel_processes, None);
        let after = crate::exec::resolve::canonical_environment(&Environment { solver: s.clone(), steps: vec![] });
        assert_ne!(before, after, "the override must change the exporter's cache key");
        // An explicit process count is kept as written.
        let mut s = settings(Some(4));
        s.request_solve();
        assert_eq!(s.num_parallel_processes, Some(4));
    }
}
