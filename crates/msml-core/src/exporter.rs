//! Exporters: the node that turns the scene and environment into solver input (and, for some, runs the
//! solver). What is specific to one exporter — whether it is the default, the prefix of its `<solver>`
//! extension attributes — is data on its [`ExporterRegistration`]; msml-core names no exporter. Each exporter declares what it supports **as data** ([`FeatureSet`]); `msml check --exporter NAME`
//! compares that with the features a file needs.

use crate::operator::{OperatorError, TaskContext};
use crate::scene::{Environment, Scene};
use crate::value::Value;

/// What an exporter supports. Enum values are compared after alias normalisation (`CG` ≡ `iterativeCG`).
#[derive(Debug, Clone, Default)]
pub struct FeatureSet {
    /// Scene element tags (materials, constraints, outputs).
    pub element_tags: &'static [&'static str],
    /// `linearSolver` values.
    pub linear_solvers: &'static [&'static str],
    /// `preconditioner` values.
    pub preconditioners: &'static [&'static str],
    /// `processingUnit` values.
    pub processing_units: &'static [&'static str],
    /// `timeIntegration` values.
    pub time_integrations: &'static [&'static str],
    /// Structural features: `multiple_scene_objects`, `multiple_material_regions`, `multiple_constraint_groups`,
    /// `multiple_simulation_steps`, `sets_nodes`, `sets_elements`, `sets_surfaces`, `contact_surfaces`.
    pub structural: &'static [&'static str],
}

/// What the exporter task receives: the scene with every reference resolved, the environment and the usual task
/// context (output folder, staged files, outputs). For every scene output id the exporter sets an output
/// (a [`Value::Series`] of result files, or the prepared files when it does not run a solver).
pub struct ExportContext<'a> {
    /// The scene, values resolved.
    pub scene: &'a Scene<Value>,
    /// Solver settings and steps.
    pub environment: &'a Environment,
    /// File name base of the files the exporter writes (`<namebase>_<object>_…`).
    pub namebase: &'a str,
    /// Output folder, staging and outputs.
    pub task: TaskContext<'a>,
}

/// A registered exporter implementation.
pub trait Exporter: Send + Sync + 'static {
    /// Write the solver input (and possibly run the solver).
    fn export(&self, ctx: &mut ExportContext<'_>) -> Result<(), OperatorError>;
}

/// Link-time registration of an exporter.
pub struct ExporterRegistration {
    /// Canonical name.
    pub name: &'static str,
    /// Other accepted names, e.g. `mitral`.
    pub aliases: &'static [&'static str],
    /// Implementation version (part of the cache key).
    pub version: &'static str,
    /// One-line description for `msml exporters`.
    pub description: &'static str,
    /// Supported features.
    pub features: fn() -> FeatureSet,
    /// Constructor.
    pub make: fn() -> Box<dyn Exporter>,
    /// Whether this is the exporter used when a file or the command line names none (one registration sets it;
    /// if several did, the first by name wins).
    pub default: bool,
    /// Prefix of the `<solver>` extension attributes the exporter reads (e.g. `xy_`): such attributes are kept in
    /// [`crate::scene::SolverSettings::extra`] without the unknown-attribute warning.
    pub extension_prefix: Option<&'static str>,
}

inventory::collect!(ExporterRegistration);

/// Find an exporter by name or alias.
pub fn find_exporter(name: &str) -> Option<&'static ExporterRegistration> {
    inventory::iter::<ExporterRegistration>.into_iter().find(|r| r.name == name || r.aliases.contains(&name))
}

/// The exporter used when none is named: the registration marked `default` (first by name).
pub fn default_exporter() -> Option<&'static ExporterRegistration> {
    registered_exporters().into_iter().find(|r| r.default)
}

/// The extension-attribute prefixes of every registered exporter, sorted, each once.
pub fn extension_prefixes() -> Vec<&'static str> {
    let mut v: Vec<&'static str> = registered_exporters().iter().filter_map(|r| r.extension_prefix).collect();
    v.sort_unstable();
    v.dedup();
    v
}

/// Every registered exporter, sorted by name.
pub fn registered_exporters() -> Vec<&'static ExporterRegistration> {
    let mut v: Vec<_> = inventory::iter::<ExporterRegistration>.into_iter().collect();
    v.sort_by_key(|r| r.name);
    v
}
