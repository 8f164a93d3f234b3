//! Exporter compatibility as data (docs §4): the features a file needs, computed from the model, compared with the
//! [`FeatureSet`] an exporter declares. Enum values are normalised through one alias table on both sides
//! (`CG` ≡ `iterativeCG`, `SGAUSS_SEIDEL` ≡ `SymmetricGaussSeidel`, `Newmark` ≡ `dynamicImplicitNewmark`, …).

use crate::exporter::FeatureSet;
use crate::model::MsmlFile;
use crate::plan::Span;
use crate::scene::Environment;

/// Which environment enum a value belongs to.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord)]
pub enum EnumKind {
    /// `linearSolver`.
    LinearSolver,
    /// `preconditioner`.
    Preconditioner,
    /// `processingUnit`.
    ProcessingUnit,
    /// `timeIntegration`.
    TimeIntegration,
    /// `mass`.
    Mass,
}

impl EnumKind {
    /// The `<solver>` attribute name.
    pub fn attribute(self) -> &'static str {
        match self {
            EnumKind::LinearSolver => "linearSolver",
            EnumKind::Preconditioner => "preconditioner",
            EnumKind::ProcessingUnit => "processingUnit",
            EnumKind::TimeIntegration => "timeIntegration",
            EnumKind::Mass => "mass",
        }
    }
    /// `(canonical, aliases)` of every known value.
    pub fn values(self) -> &'static [(&'static str, &'static [&'static str])] {
        match self {
            EnumKind::LinearSolver => &[("iterativeCG", &["CG"]), ("GMRES", &[]), ("direct", &[])],
            EnumKind::Preconditioner => &[
                ("NOPRECOND", &["None", "none"]),
                ("JACOBI", &["Jacobi"]),
                ("GAUSS_SEIDEL", &["GaussSeidel"]),
                ("SGAUSS_SEIDEL", &["SymmetricGaussSeidel", "SGAUSS_SEIDL"]),
                ("SOR", &[]),
                ("SSOR", &[]),
                ("ILU", &[]),
                ("ILU2", &[]),
                ("ILU_P", &[]),
            ],
            EnumKind::ProcessingUnit => &[("CPU", &[]), ("GPU", &[]), ("CPUDouble", &[])],
            EnumKind::TimeIntegration => &[
                ("dynamicImplicitEuler", &["ImplicitEuler"]),
                ("Newmark", &["dynamicImplicitNewmark"]),
                ("NewmarkShapeMatching", &[]),
            ],
            EnumKind::Mass => &[("lumped", &[]), ("full", &[])],
        }
    }
    /// Every accepted spelling.
    pub fn spellings(self) -> Vec<&'static str> {
        self.values().iter().flat_map(|(c, a)| std::iter::once(*c).chain(a.iter().copied())).collect()
    }
}

/// The canonical spelling of an enum value (case-insensitive), or `None` when unknown.
pub fn canonical(kind: EnumKind, value: &str) -> Option<&'static str> {
    kind.values()
        .iter()
        .find(|(c, a)| c.eq_ignore_ascii_case(value) || a.iter().any(|x| x.eq_ignore_ascii_case(value)))
        .map(|(c, _)| *c)
}

/// Canonical spelling if known, else the raw value (so unknown values can still be compared literally).
pub fn normalise(kind: EnumKind, value: &str) -> String {
    canonical(kind, value).map(str::to_string).unwrap_or_else(|| value.to_string())
}

/// One feature a file needs.
#[derive(Debug, Clone, PartialEq, Eq, PartialOrd, Ord)]
pub enum Feature {
    /// A scene element tag (material, constraint or output element).
    ElementTag(String),
    /// An environment enum value (canonical).
    Enum(EnumKind, String),
    /// A structural feature: `multiple_scene_objects`, `multiple_material_regions`, `multiple_constraint_groups`,
    /// `multiple_simulation_steps`, `sets_nodes`, `sets_elements`, `sets_surfaces`, `contact_surfaces`.
    Structural(&'static str),
}

impl Feature {
    /// Human-readable name, e.g. `scene element `mass``.
    pub fn describe(&self) -> String {
        match self {
            Feature::ElementTag(t) => format!("scene element `{t}`"),
            Feature::Enum(k, v) => format!("{} `{v}`", k.attribute()),
            Feature::Structural(s) => format!("`{s}`"),
        }
    }
}

/// A needed feature with the place that needs it (first occurrence).
#[derive(Debug, Clone, PartialEq)]
pub struct NeededFeature {
    /// The feature.
    pub feature: Feature,
    /// Element or attribute causing it.
    pub span: Option<Span>,
}

/// The features `file` needs from its exporter (empty without a scene). Enum features come from the effective
/// settings (`env`, defaults applied), located at the attribute when written and at `<solver>` otherwise.
pub fn needed_features(file: &MsmlFile, env: &Environment) -> Vec<NeededFeature> {
    let Some(objects) = &file.scene else { return Vec::new() };
    let mut out: Vec<NeededFeature> = Vec::new();
    let mut add = |f: Feature, span: Option<Span>| {
        if !out.iter().any(|n| n.feature == f) {
            out.push(NeededFeature { feature: f, span });
        }
    };
    if objects.len() > 1 {
        add(Feature::Structural("multiple_scene_objects"), Some(objects[1].span.clone()));
    }
    for o in objects {
        for g in &o.sets {
            let s = match g.set_kind.as_str() {
                "nodes" => "sets_nodes",
                "elements" => "sets_elements",
                _ => "sets_surfaces",
            };
            add(Feature::Structural(s), Some(g.span.clone()));
        }
        if o.regions.len() > 1 {
            add(Feature::Structural("multiple_material_regions"), Some(o.regions[1].span.clone()));
        }
        if o.constraints.len() > 1 {
            add(Feature::Structural("multiple_constraint_groups"), Some(o.constraints[1].span.clone()));
        }
        if let Some(c) = o.contacts.first() {
            add(Feature::Structural("contact_surfaces"), Some(c.span.clone()));
        }
        for e in o
            .regions
            .iter()
            .flat_map(|r| &r.elements)
            .chain(o.constraints.iter().flat_map(|c| &c.elements))
            .chain(&o.outputs)
        {
            add(Feature::ElementTag(e.tag.clone()), Some(e.span.clone()));
        }
    }
    if env.steps.len() > 1 {
        add(Feature::Structural("multiple_simulation_steps"), Some(env.steps[1].span.clone()));
    }
    let solver = file.environment.as_ref().and_then(|e| e.solver.as_ref());
    let s = &env.solver;
    for (kind, value) in [
        (EnumKind::LinearSolver, &s.linear_solver),
        (EnumKind::Preconditioner, &s.preconditioner),
        (EnumKind::ProcessingUnit, &s.processing_unit),
        (EnumKind::TimeIntegration, &s.time_integration),
    ] {
        let span =
            solver.map(|el| el.attr(kind.attribute()).map(|a| a.span.clone()).unwrap_or_else(|| el.span.clone()));
        add(Feature::Enum(kind, normalise(kind, value)), span);
    }
    out
}

/// Whether an exporter's declared set contains a feature (enum values normalised on both sides).
pub fn supports(set: &FeatureSet, f: &Feature) -> bool {
    match f {
        Feature::ElementTag(t) => set.element_tags.contains(&t.as_str()),
        Feature::Structural(s) => set.structural.contains(s),
        Feature::Enum(kind, v) => {
            let list: &[&str] = match kind {
                EnumKind::LinearSolver => set.linear_solvers,
                EnumKind::Preconditioner => set.preconditioners,
                EnumKind::ProcessingUnit => set.processing_units,
                EnumKind::TimeIntegration => set.time_integrations,
                EnumKind::Mass => return true,
            };
            list.iter().any(|x| normalise(*kind, x) == *v)
        }
    }
}

/// The needed features the set lacks, in the order they were found.
pub fn unsupported<'a>(needed: &'a [NeededFeature], set: &FeatureSet) -> Vec<&'a NeededFeature> {
    needed.iter().filter(|n| !supports(set, &n.feature)).collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn aliases_normalise() {
        assert_eq!(normalise(EnumKind::LinearSolver, "CG"), "iterativeCG");
        assert_eq!(normalise(EnumKind::Preconditioner, "SymmetricGaussSeidel"), "SGAUSS_SEIDEL");
        assert_eq!(normalise(EnumKind::Preconditioner, "SGAUSS_SEIDL"), "SGAUSS_SEIDEL");
        assert_eq!(normalise(EnumKind::TimeIntegration, "dynamicImplicitNewmark"), "Newmark");
        assert_eq!(normalise(EnumKind::ProcessingUnit, "TPU"), "TPU");
        assert_eq!(canonical(EnumKind::ProcessingUnit, "TPU"), None);
    }

    #[test]
    fn declared_spelling_does_not_matter() {
        let set = FeatureSet {
            linear_solvers: &["iterativeCG"],
            time_integrations: &["dynamicImplicitNewmark"],
            ..Default::default()
        };
        assert!(supports(&set, &Feature::Enum(EnumKind::LinearSolver, normalise(EnumKind::LinearSolver, "CG"))));
        assert!(supports(&set, &Feature::Enum(EnumKind::TimeIntegration, "Newmark".into())));
        assert!(!supports(&set, &Feature::Enum(EnumKind::LinearSolver, "GMRES".into())));
        assert!(!supports(&set, &Feature::ElementTag("mass".into())));
    }
}
