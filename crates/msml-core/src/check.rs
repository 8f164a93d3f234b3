//! Linking and checking: `.msml.xml` + alphabet → a checked [`Plan`], or diagnostics.
//!
//! Every check runs before anything executes and all problems are reported at once. The steps:
//! 1. load the alphabet and the file (structure: tags, attributes);
//! 2. apply `--set` overrides (variables, or `task.param`);
//! 3. build variables (typed; file values absolute relative to the file's folder);
//! 4. per task: operator known and implemented, attributes are slots, output files named (§3.5), references
//!    resolved (task > variable > scene output; ambiguity is an error), types checked, converters inserted;
//! 5. the scene (elements validated against the alphabet, `forStep` against the steps) and the environment;
//! 6. the DAG: deterministic topological order (file order breaks ties), cycles printed;
//! 7. output paths (unique, inside the output folder) and the exporter's features.
//!
//! Target naming (§3.5): an output file's name is the explicit value of its target parameter, else the
//! parameter's declared default, else `{task_id}_{output}.{ext}` with the extension of the output's physical type.
//! Target parameters are paired with file outputs like this: one target and one file output pair up; otherwise each
//! target (in declaration order) takes the not yet paired file output with the most similar name (edit distance,
//! ties by declaration order). A target parameter left without a file output is an ordinary string parameter
//! (e.g. the BC producers' `outputFilename`, which names a side file). When a target's extension denotes a subtype
//! of the declared output type (`mvImage.vti` for `file.vtk`), the output carries that subtype.

use std::cmp::Reverse;
use std::collections::{BTreeMap, BTreeSet, BinaryHeap};
use std::path::{Component, Path, PathBuf};

use petgraph::graph::{DiGraph, NodeIndex};

use crate::alphabet::{load_alphabet as load_alphabet_impl, Alphabet, ArgDef, Category, OperatorDef};
use crate::diag::{apply_strict, did_you_mean, list_names, Diagnostic};
use crate::exporter::{default_exporter, extension_prefixes, find_exporter, registered_exporters};
use crate::features::{self, EnumKind};
use crate::model::{self, ElementDecl, MsmlFile, TaskDecl};
use crate::operator::registered_operators;
use crate::plan::{Binding, Piece, Plan, PlannedTask, Span, TaskKind};
use crate::refs::{self, Part, RefExpr, RefName};
use crate::scene::{
    ConstraintGroup, Environment, IndexGroup, MaterialRegion, MeshDecl, Scene, SceneElement, SceneObject,
    SolverSettings, Step,
};
use crate::types::{self, ConverterRegistration};
use crate::value::Value;
use crate::xml::XmlAttr;

pub mod inputs;

/// What to check.
#[derive(Default)]
pub struct CheckOptions {
    /// The `.msml.xml` file.
    pub file: PathBuf,
    /// `--alphabet DIR` search paths (layered over the embedded alphabet).
    pub alphabet_dirs: Vec<PathBuf>,
    /// The embedded alphabet: `(file name, xml text)`.
    pub embedded_alphabet: Vec<(String, String)>,
    /// Promote advisory warnings (logical types, unknown element parameters, …) to errors.
    pub strict: bool,
    /// Exporter name (default: the registered exporter marked `default`, see
    /// [`crate::exporter::default_exporter`]).
    pub exporter: Option<String>,
    /// `--set NAME=VALUE` and `--set task.param=VALUE`, in command-line order.
    pub sets: Vec<(String, String)>,
    /// Whether an operator is implemented in this build; `None` asks the operator registry
    /// ([`crate::operator::find_operator`]) and also reports registered operators missing from the alphabet.
    pub is_implemented: Option<Box<dyn Fn(&str) -> bool + Send + Sync>>,
}

/// Result of [`check`].
#[derive(Debug)]
pub struct CheckOutcome {
    /// The plan; `None` when any error was found.
    pub plan: Option<Plan>,
    /// Every diagnostic, errors and warnings, in a stable order (by location, then code).
    pub diagnostics: Vec<Diagnostic>,
}

impl CheckOutcome {
    /// Number of errors.
    pub fn error_count(&self) -> usize {
        self.diagnostics.iter().filter(|d| d.is_error()).count()
    }
}

/// Load the alphabet (embedded definitions, overridden by definitions found under `dirs`).
pub fn load_alphabet(dirs: &[PathBuf], embedded: &[(String, String)]) -> (Alphabet, Vec<Diagnostic>) {
    load_alphabet_impl(dirs, embedded)
}

/// Check a file and build its plan.
pub fn check(opts: &CheckOptions) -> CheckOutcome {
    check_impl(opts, false)
}

/// Codes that describe what this build lacks rather than what the file gets wrong.
pub const REGISTRY_CODES: &[&str] = &["E060", "E062", "E063"];

/// Codes about the input data rather than the workflow (missing, unreadable or wrong-kind input files): like
/// [`REGISTRY_CODES`], warnings in [`check_lenient`], so a graph can be drawn without the data.
pub const INPUT_CODES: &[&str] = &["E070", "E071", "E072"];

fn lenient_code(code: &str) -> bool {
    REGISTRY_CODES.contains(&code) || INPUT_CODES.contains(&code)
}

/// Like [`check`], but problems of this build ([`REGISTRY_CODES`]: operator not implemented, exporter missing or
/// lacking features) and of the input data ([`INPUT_CODES`]) are downgraded to warnings, so `msml graph` can show the plan of a file this build cannot run.
pub fn check_lenient(opts: &CheckOptions) -> CheckOutcome {
    check_impl(opts, true)
}

fn check_impl(opts: &CheckOptions, lenient: bool) -> CheckOutcome {
    let (alphabet, mut diags) = load_alphabet(&opts.alphabet_dirs, &opts.embedded_alphabet);
    let file = model::read_file(&opts.file, &mut diags);
    link_file(&alphabet, opts, file, diags, lenient)
}

/// Check MSML source text as if it were the content of `opts.file`, against an already loaded alphabet
/// (`opts.alphabet_dirs` and `opts.embedded_alphabet` are not read). For callers that check many texts against one
/// alphabet: the fuzz target of the parser and checker, editors.
pub fn check_text(alphabet: &Alphabet, opts: &CheckOptions, text: &str) -> CheckOutcome {
    let mut diags = Vec::new();
    let file = model::parse_text(&opts.file, text, &mut diags);
    link_file(alphabet, opts, file, diags, false)
}

fn link_file(
    alphabet: &Alphabet,
    opts: &CheckOptions,
    file: Option<MsmlFile>,
    mut diags: Vec<Diagnostic>,
    lenient: bool,
) -> CheckOutcome {
    let mut plan = None;
    if let Some(mut file) = file {
        if file.base_dir.as_os_str().is_empty() {
            file.base_dir = PathBuf::from(".");
        }
        if file.base_dir.is_relative() {
            if let Ok(cwd) = std::env::current_dir() {
                file.base_dir = cwd.join(&file.base_dir);
            }
        }
        let mut l = Linker::new(alphabet, opts, &mut diags);
        l.lenient = lenient;
        plan = l.link(&mut file);
    }
    if opts.strict {
        apply_strict(&mut diags);
    }
    if lenient {
        for d in diags.iter_mut().filter(|d| lenient_code(d.code)) {
            d.severity = crate::diag::Severity::Warning;
        }
    }
    sort_diagnostics(&mut diags);
    if diags.iter().any(|d| d.is_error()) {
        plan = None;
    }
    CheckOutcome { plan, diagnostics: diags }
}

fn sort_diagnostics(d: &mut Vec<Diagnostic>) {
    d.sort_by(|a, b| {
        let ka = a.span.as_ref().map(|s| (s.file.clone(), s.line, s.column));
        let kb = b.span.as_ref().map(|s| (s.file.clone(), s.line, s.column));
        ka.cmp(&kb).then(a.code.cmp(b.code)).then(a.message.cmp(&b.message))
    });
    d.dedup();
}

/// A typed variable.
#[derive(Debug, Clone)]
struct Var {
    value: Value,
    physical: &'static str,
    logical: Option<String>,
    /// Where the value is written (the `--set` option when it came from one).
    span: Span,
}

/// Who names an input file, for messages: the variable, or the `--set` option that gave its value.
fn var_what(name: &str, span: &Span) -> String {
    if span.file == Path::new(SET_FILE) {
        format!("variable `{name}` (--set {name}=…)")
    } else {
        format!("variable `{name}`")
    }
}

/// An output port of a node as seen by consumers.
#[derive(Debug, Clone)]
struct OutPort {
    name: String,
    physical: &'static str,
    logical: Option<String>,
    /// Planned path (file outputs).
    path: Option<PathBuf>,
}

/// A DAG node under construction (indices are internal until the topological sort).
#[derive(Debug, Clone)]
struct Node {
    id: String,
    operator: String,
    kind: TaskKind,
    inputs: BTreeMap<String, Binding>,
    params: BTreeMap<String, Binding>,
    outputs: Vec<OutPort>,
    span: Span,
    /// Location to report an output path problem at, per output port.
    out_spans: BTreeMap<String, Span>,
    /// Tie-break key for the topological order (file order).
    order: u64,
    /// The operator is unknown (already reported): references to this task are not reported again.
    unknown: bool,
    /// Side files named by target parameters without a file output (path, location), for the path checks.
    side_files: Vec<(PathBuf, Span)>,
}

/// What a reference resolved to.
enum Source {
    Task { node: usize, port: usize },
    Var(String),
    SceneOut(String),
}

struct Slot<'a> {
    physical: &'static str,
    logical: Option<&'a str>,
    owner: String,
    /// Declared range and unit (alphabet grammar extension).
    range: &'a crate::alphabet::Range,
}

struct Linker<'a> {
    alphabet: &'a Alphabet,
    opts: &'a CheckOptions,
    diags: &'a mut Vec<Diagnostic>,
    base_dir: PathBuf,
    vars: BTreeMap<String, Var>,
    nodes: Vec<Node>,
    task_ids: BTreeMap<String, usize>,
    scene_outputs: BTreeMap<String, Span>,
    exporter_node: Option<usize>,
    converters: Vec<ConverterRegistration>,
    /// (source binding key, converter operator) → converter node, to share one converter among consumers.
    conv_cache: BTreeMap<(String, String), usize>,
    /// Operators for which "not implemented" was reported (once per operator).
    reported_unimplemented: BTreeSet<String>,
    /// Registry problems do not block the plan ([`check_lenient`]).
    lenient: bool,
    /// Input files named by variables and constant attributes, checked before the plan is returned.
    input_files: Vec<inputs::InputFile>,
    /// Variables whose value was already reported invalid: references to them stay silent.
    bad_vars: BTreeSet<String>,
}

/// The range of slots the alphabet does not declare (meshes, index groups).
static NO_RANGE: crate::alphabet::Range = crate::alphabet::Range {
    min: None,
    max: None,
    exclusive_min: None,
    exclusive_max: None,
    unit: None,
    typical_min: None,
    typical_max: None,
};

fn slot_of<'b>(a: &'b ArgDef, owner: &str) -> Option<Slot<'b>> {
    Some(Slot { physical: a.physical?, logical: a.logical.as_deref(), owner: owner.to_string(), range: &a.range })
}

/// The pseudo file name of diagnostics about `--set` values.
const SET_FILE: &str = "<command line --set>";

fn set_span(i: usize) -> Span {
    Span { file: PathBuf::from(SET_FILE), line: 1, column: i as u32 + 1 }
}

impl<'a> Linker<'a> {
    fn new(alphabet: &'a Alphabet, opts: &'a CheckOptions, diags: &'a mut Vec<Diagnostic>) -> Self {
        Linker {
            alphabet,
            opts,
            diags,
            base_dir: PathBuf::new(),
            vars: BTreeMap::new(),
            nodes: Vec::new(),
            task_ids: BTreeMap::new(),
            scene_outputs: BTreeMap::new(),
            exporter_node: None,
            converters: types::registered_converters(),
            conv_cache: BTreeMap::new(),
            reported_unimplemented: BTreeSet::new(),
            lenient: false,
            input_files: Vec::new(),
            bad_vars: BTreeSet::new(),
        }
    }

    fn err(&mut self, code: &'static str, span: &Span, msg: impl Into<String>) -> &mut Diagnostic {
        self.diags.push(Diagnostic::error(code, Some(span.clone()), msg));
        self.diags.last_mut().expect("just pushed")
    }
    fn warn(&mut self, code: &'static str, span: &Span, msg: impl Into<String>) -> &mut Diagnostic {
        self.diags.push(Diagnostic::warning(code, Some(span.clone()), msg));
        self.diags.last_mut().expect("just pushed")
    }

    fn implemented(&self, op: &str) -> bool {
        match &self.opts.is_implemented {
            Some(f) => f(op),
            None => crate::operator::find_operator(op).is_some(),
        }
    }

    fn link(&mut self, file: &mut MsmlFile) -> Option<Plan> {
        self.base_dir = file.base_dir.clone();
        self.apply_sets(file);
        self.build_variables(file);
        let environment = self.build_environment(file);

        // Tasks: ids first (references may point forward), then outputs, then bindings.
        let mut ops: Vec<Option<OperatorDef>> = Vec::new();
        for (i, t) in file.workflow.iter().enumerate() {
            if let Some(&prev) = self.task_ids.get(&t.id) {
                let ps = self.nodes[prev].span.clone();
                self.err("E015", &t.id_span, format!("duplicate task id `{}`", t.id)).help =
                    Some(format!("first declared at {}:{}:{}", ps.file.display(), ps.line, ps.column));
            } else {
                self.task_ids.insert(t.id.clone(), i);
            }
            let op = self.alphabet.operator(&t.operator).cloned();
            if op.is_none() {
                let msg = if self.alphabet.element(&t.operator).is_some() {
                    format!("`{}` is a scene element, not an operator", t.operator)
                } else {
                    format!("unknown operator `{}`", t.operator)
                };
                let help = did_you_mean(&t.operator, self.alphabet.operator_names());
                self.err("E010", &t.span, msg).help = help;
            } else if !self.implemented(&t.operator) {
                let name = t.operator.clone();
                self.reported_unimplemented.insert(name.clone());
                self.err(
                    "E060",
                    &t.span,
                    format!("operator `{name}` is in the alphabet but not implemented in this build"),
                )
                .help = Some("link the crate that registers it, or remove the task".into());
            }
            let unknown = op.is_none();
            ops.push(op);
            self.nodes.push(Node {
                id: t.id.clone(),
                operator: t.operator.clone(),
                kind: TaskKind::Operator,
                inputs: BTreeMap::new(),
                params: BTreeMap::new(),
                outputs: Vec::new(),
                span: t.span.clone(),
                out_spans: BTreeMap::new(),
                order: (i as u64 + 1) * 16,
                unknown,
                side_files: Vec::new(),
            });
        }
        // Scene output ids become outputs of the exporter node.
        if let Some(objects) = &file.scene {
            for o in objects {
                for e in &o.outputs {
                    let Some(id) = &e.id else { continue };
                    if let Some(prev) = self.scene_outputs.get(&id.value) {
                        let h = format!("first declared at {}:{}", prev.line, prev.column);
                        self.err("E005", &id.value_span, format!("duplicate scene output id `{}`", id.value)).help =
                            Some(h);
                    } else {
                        self.scene_outputs.insert(id.value.clone(), id.value_span.clone());
                    }
                }
            }
        }
        for (i, t) in file.workflow.iter().enumerate() {
            if let Some(op) = &ops[i] {
                self.plan_outputs(i, t, op);
            }
        }
        let exporter_name = self
            .opts
            .exporter
            .clone()
            .or_else(|| default_exporter().map(|r| r.name.to_string()))
            .unwrap_or_else(|| "(default)".to_string());
        let exporter_reg = find_exporter(&exporter_name);
        if (self.opts.exporter.is_some() || file.scene.is_some()) && exporter_reg.is_none() {
            let names: Vec<&str> = registered_exporters().iter().map(|r| r.name).collect();
            let span = file.span.clone();
            self.err("E062", &span, format!("exporter `{exporter_name}` is not available in this build")).help =
                Some(format!("registered exporters: {}", list_names(names)));
        }
        if file.scene.is_some() {
            let canon = exporter_reg.map(|r| r.name.to_string()).unwrap_or(exporter_name.clone());
            self.exporter_node = Some(self.nodes.len());
            self.nodes.push(Node {
                id: canon.clone(),
                operator: canon,
                kind: TaskKind::Exporter,
                inputs: BTreeMap::new(),
                params: BTreeMap::new(),
                outputs: self
                    .scene_outputs
                    .keys()
                    .map(|k| OutPort { name: k.clone(), physical: "VTK", logical: None, path: None })
                    .collect(),
                span: file.scene.as_ref().and_then(|s| s.first().map(|o| o.span.clone())).unwrap_or(file.span.clone()),
                out_spans: BTreeMap::new(),
                order: u64::MAX / 2,
                unknown: false,
                side_files: Vec::new(),
            });
        }
        for (i, t) in file.workflow.iter().enumerate() {
            if let Some(op) = &ops[i] {
                self.bind_task(i, t, op);
            }
        }
        let scene = file.scene.as_ref().map(|objs| self.build_scene(objs, &environment));
        if let (Some(x), Some(scene)) = (self.exporter_node, &scene) {
            let mut inputs = BTreeMap::new();
            collect_scene_bindings(scene, &mut inputs);
            self.nodes[x].inputs = inputs;
        }
        self.check_registry_reverse();
        if let (Some(reg), true) = (exporter_reg, file.scene.is_some()) {
            let needed = features::needed_features(file, &environment);
            let set = (reg.features)();
            for n in features::unsupported(&needed, &set) {
                let span = n.span.clone().unwrap_or(file.span.clone());
                let help = match &n.feature {
                    features::Feature::ElementTag(_) => {
                        format!("supported elements: {}", list_names(set.element_tags.iter().copied()))
                    }
                    features::Feature::Enum(k, _) => {
                        let l: &[&str] = match k {
                            EnumKind::LinearSolver => set.linear_solvers,
                            EnumKind::Preconditioner => set.preconditioners,
                            EnumKind::ProcessingUnit => set.processing_units,
                            EnumKind::TimeIntegration => set.time_integrations,
                            EnumKind::Mass => &[],
                        };
                        format!("supported {}: {}", k.attribute(), list_names(l.iter().copied()))
                    }
                    features::Feature::Structural(_) => {
                        format!("supported structural features: {}", list_names(set.structural.iter().copied()))
                    }
                };
                self.err("E063", &span, format!("exporter `{}` does not support {}", reg.name, n.feature.describe()))
                    .help = Some(help);
            }
        }
        let files = std::mem::take(&mut self.input_files);
        inputs::check_inputs(&files, self.diags);
        let order = self.toposort()?;
        self.check_output_paths();
        if self.diags.iter().any(|d| d.is_error() && !(self.lenient && lenient_code(d.code))) {
            return None;
        }
        let namebase = file.path.file_name().map(|n| n.to_string_lossy().into_owned()).unwrap_or_default();
        let namebase = namebase.strip_suffix(".xml").unwrap_or(&namebase).to_string();
        let mut pos = vec![0usize; self.nodes.len()];
        for (p, &n) in order.iter().enumerate() {
            pos[n] = p;
        }
        let remap = |b: &Binding| remap_binding(b, &pos);
        let tasks: Vec<PlannedTask> = order
            .iter()
            .map(|&n| {
                let node = &self.nodes[n];
                let mut deps: Vec<usize> = node_deps(node).into_iter().map(|d| pos[d]).collect();
                deps.sort();
                deps.dedup();
                PlannedTask {
                    id: node.id.clone(),
                    operator: node.operator.clone(),
                    kind: node.kind.clone(),
                    inputs: node.inputs.iter().map(|(k, b)| (k.clone(), remap(b))).collect(),
                    params: node.params.iter().map(|(k, b)| (k.clone(), remap(b))).collect(),
                    file_outputs: node.outputs.iter().filter_map(|o| Some((o.name.clone(), o.path.clone()?))).collect(),
                    outputs: node.outputs.iter().map(|o| o.name.clone()).collect(),
                    deps,
                    span: node.span.clone(),
                }
            })
            .collect();
        let scene = scene.map(|s| map_scene(s, &|b: &Binding| remap(b)));
        Some(Plan {
            file: file.path.clone(),
            base_dir: file.base_dir.clone(),
            namebase,
            tasks,
            exporter: scene.as_ref().map(|_| exporter_reg.map(|r| r.name.to_string()).unwrap_or(exporter_name)),
            scene,
            environment,
        })
    }

    // ---- --set ---------------------------------------------------------------------------------------------

    fn apply_sets(&mut self, file: &mut MsmlFile) {
        for (i, (name, value)) in self.opts.sets.iter().enumerate() {
            let sp = set_span(i);
            let fake = |n: &str| XmlAttr {
                name: n.to_string(),
                value: value.clone(),
                span: sp.clone(),
                value_span: sp.clone(),
            };
            if let Some((task, param)) = name.split_once('.') {
                let Some(t) = file.workflow.iter_mut().find(|t| t.id == task) else {
                    let ids: Vec<String> = file.workflow.iter().map(|t| t.id.clone()).collect();
                    let help = did_you_mean(task, ids.iter().map(String::as_str));
                    self.diags.push(
                        Diagnostic::error("E080", None, format!("--set {name}={value}: no task `{task}`"))
                            .with_opt_help(help),
                    );
                    continue;
                };
                match t.attrs.iter_mut().find(|a| a.name == param) {
                    Some(a) => {
                        a.value = value.clone();
                        a.span = sp.clone();
                        a.value_span = sp.clone();
                    }
                    None => t.attrs.push(fake(param)),
                }
                continue;
            }
            if let Some(v) = file.variables.iter_mut().find(|v| v.name == *name) {
                v.value = Some(fake("value"));
                continue;
            }
            // A name the file references but never declares may be supplied on the command line.
            if file_mentions(file, name) {
                file.variables.push(model::VarDecl {
                    name: name.clone(),
                    value: Some(fake("value")),
                    physical: None,
                    logical: None,
                    role: None,
                    span: sp.clone(),
                });
                continue;
            }
            let names: Vec<String> = file.variables.iter().map(|v| v.name.clone()).collect();
            let help = did_you_mean(name, names.iter().map(String::as_str)).unwrap_or_else(|| {
                format!("variables: {}; or use `--set TASK.PARAM=VALUE`", list_names(names.iter().map(String::as_str)))
            });
            self.diags.push(
                Diagnostic::error("E080", None, format!("--set {name}={value}: no variable `{name}`")).with_help(help),
            );
        }
    }

    // ---- variables -----------------------------------------------------------------------------------------

    fn build_variables(&mut self, file: &MsmlFile) {
        let mut spans: BTreeMap<String, Span> = BTreeMap::new();
        for v in &file.variables {
            if let Some(prev) = spans.get(&v.name) {
                let h = format!("first declared at {}:{}", prev.line, prev.column);
                self.err("E005", &v.span, format!("duplicate variable `{}`", v.name)).help = Some(h);
                continue;
            }
            spans.insert(v.name.clone(), v.span.clone());
            let physical = match &v.physical {
                None => "str",
                Some(p) => match types::physical_name(&p.value) {
                    Some(c) => c,
                    None => {
                        let h = did_you_mean(&p.value, types::physical().spellings());
                        self.err("E032", &p.value_span, format!("unknown physical type `{}`", p.value)).help = h;
                        self.bad_vars.insert(v.name.clone());
                        continue;
                    }
                },
            };
            let logical = v.logical.as_ref().and_then(|l| self.logical_name(l));
            let Some(val) = &v.value else {
                self.err("E004", &v.span, format!("variable `{}` has no `value`", v.name));
                self.bad_vars.insert(v.name.clone());
                continue;
            };
            if let Ok(RefExpr::Ref(_) | RefExpr::Interp(_)) = refs::parse_value(&val.value) {
                self.err("E025", &val.value_span, format!("variable `{}`: a variable value cannot reference", v.name));
                self.bad_vars.insert(v.name.clone());
                continue;
            }
            match types::convert_str(&val.value, physical, &self.base_dir) {
                Ok(value) => {
                    if let Value::File(p) = &value {
                        // A variable with role `output` names a file the workflow writes.
                        if types::is_file_type(physical) && v.role.as_deref() != Some("output") {
                            self.input_files.push(inputs::InputFile {
                                path: p.clone(),
                                what: var_what(&v.name, &val.value_span),
                                physical,
                                span: val.value_span.clone(),
                            });
                        }
                    }
                    self.vars.insert(v.name.clone(), Var { value, physical, logical, span: val.value_span.clone() });
                }
                Err(m) => {
                    // Reported once, here; references to the variable are not reported again (no E021).
                    self.bad_vars.insert(v.name.clone());
                    let what = var_what(&v.name, &val.value_span);
                    self.err("E031", &val.value_span, format!("{what}: {m}"));
                }
            }
        }
    }

    fn logical_name(&mut self, l: &XmlAttr) -> Option<String> {
        if l.value.is_empty() {
            return None;
        }
        match types::logical().get(&l.value) {
            Some(d) => Some(d.name.to_string()),
            None => {
                let h = did_you_mean(&l.value, types::logical().spellings());
                self.warn("W031", &l.value_span, format!("unknown logical type `{}`", l.value)).help = h;
                Some(l.value.clone())
            }
        }
    }

    // ---- outputs and target naming -------------------------------------------------------------------------

    fn plan_outputs(&mut self, i: usize, t: &TaskDecl, op: &OperatorDef) {
        let file_outs: Vec<&ArgDef> =
            op.outputs.iter().filter(|o| o.physical.is_some_and(types::is_file_type)).collect();
        let targets: Vec<&ArgDef> = op.parameters.iter().filter(|p| p.target).collect();
        let pairs = pair_targets(&targets, &file_outs);
        let mut outs = Vec::new();
        for o in &op.outputs {
            let Some(phys) = o.physical else {
                outs.push(OutPort { name: o.name.clone(), physical: "str", logical: None, path: None });
                continue;
            };
            if !types::is_file_type(phys) {
                outs.push(OutPort { name: o.name.clone(), physical: phys, logical: o.logical.clone(), path: None });
                continue;
            }
            let target = pairs.iter().find(|(_, out)| *out == o.name).map(|(p, _)| *p);
            let mut span = t.span.clone();
            let name: Option<String> = match target {
                Some(p) => match t.attrs.iter().find(|a| a.name == p) {
                    Some(a) => {
                        span = a.value_span.clone();
                        self.render_target(a, i)
                    }
                    None => Some(
                        op.parameters
                            .iter()
                            .find(|x| x.name == p)
                            .and_then(|x| x.default.clone())
                            .unwrap_or_else(|| format!("{}_{}.{}", t.id, o.name, types::extension(phys))),
                    ),
                },
                None => Some(format!("{}_{}.{}", t.id, o.name, types::extension(phys))),
            };
            let Some(name) = name else {
                outs.push(OutPort { name: o.name.clone(), physical: phys, logical: o.logical.clone(), path: None });
                continue;
            };
            let path = PathBuf::from(&name);
            if name.trim().is_empty() {
                self.err("E031", &span, format!("output `{}` of task `{}` has an empty file name", o.name, t.id));
            } else if path.is_absolute()
                || path
                    .components()
                    .any(|c| matches!(c, Component::ParentDir | Component::RootDir | Component::Prefix(_)))
            {
                self.err("E051", &span, format!("output file `{name}` of task `{}` escapes the output folder", t.id))
                    .help = Some("use a plain relative name; outputs always go to the output folder (-o DIR)".into());
            }
            // A more specific extension refines the port type (`.vti` for a `file.vtk` output).
            let physical = match types::type_of_extension(&name) {
                Some(e) if types::physical_le(e, phys) => e,
                _ => phys,
            };
            if let Some(p) = target {
                self.nodes[i].params.insert(p.to_string(), Binding::Const(Value::Str(name.clone())));
            }
            self.nodes[i].out_spans.insert(o.name.clone(), span);
            outs.push(OutPort { name: o.name.clone(), physical, logical: o.logical.clone(), path: Some(path) });
        }
        self.nodes[i].outputs = outs;
        // Target parameters without a file output name side files the task writes (the BC producers'
        // `dbcdata.xml`): they take part in the path checks, with their constant value or default.
        for p in targets.iter().filter(|p| !pairs.iter().any(|(x, _)| *x == p.name)) {
            let (name, span) = match t.attrs.iter().find(|a| a.name == p.name) {
                Some(a) => match refs::parse_value(&a.value) {
                    Ok(RefExpr::Const(v)) => (v, a.value_span.clone()),
                    _ => continue,
                },
                None => match &p.default {
                    Some(d) => (d.clone(), t.span.clone()),
                    None => continue,
                },
            };
            let path = PathBuf::from(&name);
            if path.is_absolute()
                || path
                    .components()
                    .any(|c| matches!(c, Component::ParentDir | Component::RootDir | Component::Prefix(_)))
            {
                self.err("E051", &span, format!("file `{name}` of task `{}` escapes the output folder", t.id)).help =
                    Some("use a plain relative name; outputs always go to the output folder (-o DIR)".into());
            }
            self.nodes[i].side_files.push((path, span));
        }
    }

    /// A target parameter's file name at plan time: constants, or interpolations of earlier tasks' file outputs
    /// (rendered as their file stem) and variables.
    fn render_target(&mut self, a: &XmlAttr, me: usize) -> Option<String> {
        let parts = match refs::parse_value(&a.value) {
            Ok(RefExpr::Const(s)) => return Some(s),
            Ok(RefExpr::Ref(r)) => vec![Part::Ref(r)],
            Ok(RefExpr::Interp(p)) => p,
            Err(e) => {
                self.err("E020", &a.value_span_at(e.at), format!("malformed reference in `{}`: {}", a.name, e.message));
                return None;
            }
        };
        let mut s = String::new();
        for p in parts {
            match p {
                Part::Text(t) => s.push_str(&t),
                Part::Ref(r) => {
                    let earlier = self.task_ids.get(&r.id).copied().filter(|&n| n < me);
                    let stem = if let Some(n) = earlier {
                        let port = r.port.clone().or_else(|| self.nodes[n].outputs.first().map(|o| o.name.clone()));
                        self.nodes[n]
                            .outputs
                            .iter()
                            .find(|o| Some(&o.name) == port.as_ref())
                            .and_then(|o| o.path.as_ref())
                            .and_then(|p| p.file_stem())
                            .map(|s| s.to_string_lossy().into_owned())
                    } else if let (Some(v), None) = (self.vars.get(&r.id), &r.port) {
                        Some(render_value_text(&v.value))
                    } else {
                        None
                    };
                    match stem {
                        Some(st) => s.push_str(&st),
                        None => {
                            self.err(
                                "E052",
                                &a.value_span_at(r.at),
                                format!("output file name `{}` cannot be determined before running", a.value),
                            )
                            .help = Some(
                                "a file name may interpolate variables and file outputs of earlier tasks only".into(),
                            );
                            return None;
                        }
                    }
                }
            }
        }
        Some(s)
    }

    // ---- task bindings -------------------------------------------------------------------------------------

    fn bind_task(&mut self, i: usize, t: &TaskDecl, op: &OperatorDef) {
        let owner = format!("`{}` of task `{}`", "{}", t.id);
        for a in &t.attrs {
            let Some((arg, is_input)) = op.slot(&a.name) else {
                let mut valid: Vec<&str> = op.inputs.iter().chain(&op.parameters).map(|x| x.name.as_str()).collect();
                valid.sort();
                let near = did_you_mean(&a.name, valid.iter().copied());
                let help = match near {
                    Some(n) => format!("{n} valid: {}", list_names(valid.iter().copied())),
                    None => {
                        format!("valid inputs and parameters of `{}`: {}", op.name, list_names(valid.iter().copied()))
                    }
                };
                let msg = if op.output(&a.name).is_some() {
                    format!("`{}` is an output of `{}`; outputs cannot be bound", a.name, op.name)
                } else {
                    format!("unknown attribute `{}` for operator `{}`", a.name, op.name)
                };
                self.err("E012", &a.span, msg).help = Some(help);
                continue;
            };
            if !is_input && arg.target && self.nodes[i].params.contains_key(&arg.name) {
                // Already bound (to its final file name) by plan_outputs.
                continue;
            }
            let Some(slot) = slot_of(arg, &owner.replace("{}", &arg.name)) else { continue };
            if let Some(b) = self.bind_value(&slot, a, i) {
                if is_input {
                    self.nodes[i].inputs.insert(arg.name.clone(), b);
                } else {
                    self.nodes[i].params.insert(arg.name.clone(), b);
                }
            }
        }
        // Defaults for every slot; required ones must be bound.
        for (arg, is_input) in op.inputs.iter().map(|a| (a, true)).chain(op.parameters.iter().map(|a| (a, false))) {
            let bound = if is_input {
                self.nodes[i].inputs.contains_key(&arg.name)
            } else {
                self.nodes[i].params.contains_key(&arg.name)
            };
            if bound || t.attrs.iter().any(|a| a.name == arg.name) {
                continue;
            }
            if let (Some(d), Some(p)) = (&arg.default, arg.physical) {
                match types::convert_str(d, p, &self.base_dir) {
                    Ok(v) => {
                        let map = if is_input { &mut self.nodes[i].inputs } else { &mut self.nodes[i].params };
                        map.insert(arg.name.clone(), Binding::Const(v));
                    }
                    Err(m) => {
                        self.err("E031", &t.span, format!("default of `{}`: {m}", arg.name));
                    }
                }
            } else if !arg.optional {
                let kind = if is_input { "input" } else { "parameter" };
                self.err("E013", &t.span, format!("task `{}` lacks the required {kind} `{}`", t.id, arg.name)).help =
                    Some(format!("add `{}=\"…\"` ({}) to `<{}>`", arg.name, arg.physical_raw, op.name));
            }
        }
    }

    /// Bind one written value to a slot: constant (converted), reference (resolved, type checked, converters
    /// inserted) or interpolation (string slots only).
    fn bind_value(&mut self, slot: &Slot<'_>, a: &XmlAttr, consumer: usize) -> Option<Binding> {
        let expr = match refs::parse_value(&a.value) {
            Ok(e) => e,
            Err(e) => {
                self.err(
                    "E020",
                    &a.value_span_at(e.at),
                    format!("malformed reference in `{}`: {}", a.name, e.message),
                )
                .help = Some(
                    "write `${id}` or `${id.port}`; text around references is only allowed in string values".into(),
                );
                return None;
            }
        };
        match expr {
            RefExpr::Const(s) => match types::convert_str(&s, slot.physical, &self.base_dir) {
                Ok(v) => {
                    if let (Value::File(p), true) = (&v, types::is_file_type(slot.physical)) {
                        self.input_files.push(inputs::InputFile {
                            path: p.clone(),
                            what: slot.owner.clone(),
                            physical: slot.physical,
                            span: a.value_span.clone(),
                        });
                    }
                    self.check_range(slot, &v, &a.value_span, None);
                    Some(Binding::Const(v))
                }
                Err(m) => {
                    self.err("E031", &a.value_span, format!("{}: {m}", slot.owner));
                    None
                }
            },
            RefExpr::Ref(r) => {
                let src = self.resolve(&r, a)?;
                self.connect(src, slot, a, &r, consumer)
            }
            RefExpr::Interp(parts) => {
                if slot.physical != "str" {
                    self.err(
                        "E025",
                        &a.value_span,
                        format!(
                            "{} is `{}`: text around a reference is only allowed in string values",
                            slot.owner, slot.physical
                        ),
                    )
                    .help = Some("bind the whole value: `${id}` or `${id.port}`".into());
                    return None;
                }
                let mut pieces = Vec::new();
                for p in parts {
                    match p {
                        Part::Text(t) => pieces.push(Piece::Text(t)),
                        Part::Ref(r) => match self.resolve(&r, a)? {
                            Source::Task { node, port } => pieces
                                .push(Piece::Ref { task: node, port: self.nodes[node].outputs[port].name.clone() }),
                            Source::Var(v) => pieces.push(Piece::Text(render_value_text(&self.vars[&v].value))),
                            Source::SceneOut(id) => {
                                self.err(
                                    "E025",
                                    &a.value_span_at(r.at),
                                    format!("scene output `{id}` cannot be interpolated into text"),
                                );
                                return None;
                            }
                        },
                    }
                }
                if pieces.iter().all(|p| matches!(p, Piece::Text(_))) {
                    let s: String =
                        pieces.iter().map(|p| if let Piece::Text(t) = p { t.as_str() } else { "" }).collect();
                    return Some(Binding::Const(Value::Str(s)));
                }
                Some(Binding::Interp(pieces))
            }
        }
    }

    fn resolve(&mut self, r: &RefName, a: &XmlAttr) -> Option<Source> {
        let span = a.value_span_at(r.at);
        let task = self.task_ids.get(&r.id).copied();
        let var = self.vars.contains_key(&r.id);
        let out = self.scene_outputs.contains_key(&r.id);
        let kinds: Vec<&str> = [(task.is_some(), "task"), (var, "variable"), (out, "scene output")]
            .iter()
            .filter_map(|(b, k)| b.then_some(*k))
            .collect();
        if kinds.len() > 1 {
            self.err(
                "E022",
                &span,
                format!("ambiguous reference `${{{}}}`: it names a {}", r.id, kinds.join(" and a ")),
            )
            .help = Some("rename one of them so every id is unique".into());
            return None;
        }
        if task.is_none() && !out && self.bad_vars.contains(&r.id) {
            return None;
        }
        if let Some(n) = task {
            if self.nodes[n].unknown {
                return None;
            }
            let ports: Vec<String> = self.nodes[n].outputs.iter().map(|o| o.name.clone()).collect();
            let idx = match &r.port {
                None if ports.is_empty() => {
                    self.err("E023", &span, format!("task `{}` has no outputs to reference", r.id));
                    return None;
                }
                None => 0,
                Some(p) => match ports.iter().position(|x| x == p) {
                    Some(i) => i,
                    None => {
                        let near = did_you_mean(p, ports.iter().map(String::as_str));
                        let list = format!("outputs of `{}`: {}", r.id, list_names(ports.iter().map(String::as_str)));
                        self.err("E023", &span, format!("task `{}` has no output `{p}`", r.id)).help =
                            Some(match near {
                                Some(n) => format!("{n} {list}"),
                                None => list,
                            });
                        return None;
                    }
                },
            };
            return Some(Source::Task { node: n, port: idx });
        }
        if var || out {
            if let Some(p) = &r.port {
                let what = if var { "variable" } else { "scene output" };
                self.err("E024", &span, format!("`{}` is a {what}; it has no port `{p}`", r.id)).help =
                    Some(format!("write `${{{}}}`", r.id));
                return None;
            }
            return Some(if var { Source::Var(r.id.clone()) } else { Source::SceneOut(r.id.clone()) });
        }
        let mut ids: Vec<&str> = self.task_ids.keys().map(String::as_str).collect();
        ids.extend(self.vars.keys().map(String::as_str));
        ids.extend(self.scene_outputs.keys().map(String::as_str));
        let help = did_you_mean(&r.id, ids.iter().copied())
            .unwrap_or_else(|| format!("known ids: {}", list_names(ids.iter().copied())));
        self.err("E021", &span, format!("unknown reference `${{{}}}`", r.id)).help = Some(help);
        None
    }

    /// A constant against its slot's declared range (`E073`) and typical range (`W073`); `via` names the variable
    /// the value came from (the diagnostic is then located at the variable's value or `--set` option).
    fn check_range(&mut self, slot: &Slot<'_>, v: &Value, span: &Span, via: Option<&str>) {
        if !slot.range.is_checked() {
            return;
        }
        let from = via.map(|w| format!(" (from {w})")).unwrap_or_default();
        let unit = slot.range.unit.as_deref().filter(|u| *u != "1").map(|u| format!(" {u}")).unwrap_or_default();
        let nums = crate::alphabet::numbers(v);
        if let Some((x, m)) = nums.iter().find_map(|&x| slot.range.check(x).err().map(|m| (x, m))) {
            self.err("E073", span, format!("{} = {x}{unit}{from}: {m}", slot.owner));
            return;
        }
        if let Some(m) = nums.iter().find_map(|&x| slot.range.plausibility(x).map(|m| (x, m))) {
            let (x, m) = m;
            self.warn("W073", span, format!("{} = {x}{unit}{from} {m}", slot.owner)).help =
                Some("msml works in mm, s, kPa (force mN, density kg/mm³): check the value's unit".into());
        }
    }

    fn logical_check(&mut self, from_desc: &str, from: Option<&str>, slot: &Slot<'_>, span: &Span) {
        if !types::logical_le(from, slot.logical) {
            let from = from.map(|f| if f == "Top" { "object" } else { f });
            self.warn(
                "W030",
                span,
                format!(
                    "logical type mismatch: {from_desc} is `{}` but {} expects `{}`",
                    from.unwrap_or("?"),
                    slot.owner,
                    slot.logical.unwrap_or("?")
                ),
            );
        }
    }

    fn connect(&mut self, src: Source, slot: &Slot<'_>, a: &XmlAttr, r: &RefName, consumer: usize) -> Option<Binding> {
        let span = a.value_span_at(r.at);
        let desc = match &r.port {
            Some(p) => format!("`${{{}.{p}}}`", r.id),
            None => format!("`${{{}}}`", r.id),
        };
        match src {
            Source::Var(name) => {
                let v = self.vars[&name].clone();
                self.logical_check(&desc, v.logical.as_deref(), slot, &span);
                if types::is_file_type(slot.physical)
                    && types::is_file_type(v.physical)
                    && !types::physical_le(v.physical, slot.physical)
                {
                    return self.convert_edge(
                        Binding::Const(v.value.clone()),
                        &format!("var:{name}"),
                        v.physical,
                        slot,
                        &span,
                        &desc,
                        consumer,
                        file_stem_of(&v.value),
                    );
                }
                match types::convert_value(&v.value, slot.physical, &self.base_dir) {
                    Ok(val) => {
                        self.check_range(slot, &val, &v.span, Some(&var_what(&name, &v.span)));
                        Some(Binding::Const(val))
                    }
                    Err(m) => {
                        self.err("E031", &span, format!("variable {desc} for {}: {m}", slot.owner));
                        None
                    }
                }
            }
            Source::SceneOut(id) => {
                let x = self.exporter_node?;
                if !types::physical_le("VTK", slot.physical) && slot.physical != "str" {
                    self.err(
                        "E030",
                        &span,
                        format!(
                            "type mismatch: scene output {desc} is a `VTK` series but {} is `{}`",
                            slot.owner, slot.physical
                        ),
                    );
                    return None;
                }
                Some(Binding::Ref { task: x, port: id })
            }
            Source::Task { node, port } => {
                let out = self.nodes[node].outputs[port].clone();
                self.logical_check(&desc, out.logical.as_deref(), slot, &span);
                let b = Binding::Ref { task: node, port: out.name.clone() };
                if types::physical_le(out.physical, slot.physical) || value_widens(out.physical, slot.physical) {
                    return Some(b);
                }
                let stem = out.path.as_ref().and_then(|p| p.file_stem()).map(|s| s.to_string_lossy().into_owned());
                self.convert_edge(
                    b,
                    &format!("task:{node}:{}", out.name),
                    out.physical,
                    slot,
                    &span,
                    &desc,
                    consumer,
                    stem,
                )
            }
        }
    }

    /// Insert (or reuse) converter tasks from `from` to the slot's type, or report `E030`.
    #[allow(clippy::too_many_arguments)]
    fn convert_edge(
        &mut self,
        source: Binding,
        key: &str,
        from: &'static str,
        slot: &Slot<'_>,
        span: &Span,
        desc: &str,
        consumer: usize,
        stem: Option<String>,
    ) -> Option<Binding> {
        let usable: Vec<ConverterRegistration> =
            self.converters.iter().filter(|c| self.alphabet.operator(c.operator).is_some()).copied().collect();
        let Some(chain) = types::find_conversion(from, slot.physical, &usable) else {
            let cands: Vec<String> = self
                .converters
                .iter()
                .filter(|c| types::physical_name(c.to).is_some_and(|t| types::physical_le(t, slot.physical)))
                .map(|c| format!("{} ({} → {})", c.operator, c.from, c.to))
                .collect();
            let help = if cands.is_empty() {
                format!("no registered converter produces `{}`", slot.physical)
            } else {
                format!("converters producing `{}` (none accepts `{from}`): {}", slot.physical, cands.join(", "))
            };
            self.err(
                "E030",
                span,
                format!("type mismatch: {desc} is `{from}` but {} expects `{}`", slot.owner, slot.physical),
            )
            .help = Some(help);
            return None;
        };
        let mut cur = source;
        let mut cur_key = key.to_string();
        let mut cur_stem = stem.unwrap_or_else(|| "converted".into());
        for c in chain {
            let ck = (cur_key.clone(), c.operator.to_string());
            let n = match self.conv_cache.get(&ck) {
                Some(&n) => n,
                None => {
                    let op = self.alphabet.operator(c.operator).expect("filtered above").clone();
                    let n = self.nodes.len();
                    let id = format!("converter_{}", self.conv_cache.len() + 1);
                    let to = types::physical_name(c.to).unwrap_or(c.to);
                    let from = types::physical_name(c.from).unwrap_or(c.from);
                    if !self.implemented(c.operator) && self.reported_unimplemented.insert(c.operator.to_string()) {
                        self.err(
                            "E060",
                            span,
                            format!("converter operator `{}` is not implemented in this build", c.operator),
                        );
                    }
                    let Some(input) = op.inputs.first() else {
                        self.err("E030", span, format!("converter operator `{}` declares no input", c.operator));
                        return None;
                    };
                    let Some(output) = op.outputs.iter().find(|o| o.physical.is_some_and(types::is_file_type)) else {
                        self.err("E030", span, format!("converter operator `{}` declares no file output", c.operator));
                        return None;
                    };
                    let name = format!("{cur_stem}_auto_converted.{}", types::extension(to));
                    let mut params = BTreeMap::new();
                    if let Some(t) = op.parameters.iter().find(|p| p.target) {
                        params.insert(t.name.clone(), Binding::Const(Value::Str(name.clone())));
                    }
                    let mut out_spans = BTreeMap::new();
                    out_spans.insert(output.name.clone(), span.clone());
                    let order = self.nodes[consumer].order - 1;
                    self.nodes.push(Node {
                        id,
                        operator: c.operator.to_string(),
                        kind: TaskKind::Converter { from: from.to_string(), to: to.to_string() },
                        inputs: [(input.name.clone(), cur.clone())].into_iter().collect(),
                        params,
                        outputs: op
                            .outputs
                            .iter()
                            .map(|o| OutPort {
                                name: o.name.clone(),
                                physical: if o.name == output.name { to } else { o.physical.unwrap_or("str") },
                                logical: o.logical.clone(),
                                path: (o.name == output.name).then(|| PathBuf::from(&name)),
                            })
                            .collect(),
                        span: span.clone(),
                        out_spans,
                        order,
                        unknown: false,
                        side_files: Vec::new(),
                    });
                    self.conv_cache.insert(ck, n);
                    n
                }
            };
            let out_name =
                self.nodes[n].outputs.iter().find(|o| o.path.is_some()).map(|o| o.name.clone()).unwrap_or_default();
            cur = Binding::Ref { task: n, port: out_name.clone() };
            cur_key = format!("task:{n}:{out_name}");
            cur_stem = format!("{cur_stem}_auto_converted");
        }
        Some(cur)
    }

    // ---- scene ---------------------------------------------------------------------------------------------

    fn build_scene(&mut self, objects: &[model::ObjectDecl], env: &Environment) -> Scene<Binding> {
        let mut out = Vec::new();
        let consumer = self.exporter_node.unwrap_or(0);
        let mut ids: BTreeMap<String, Span> = BTreeMap::new();
        for o in objects {
            if let Some(prev) = ids.insert(o.id.clone(), o.span.clone()) {
                let h = format!("first declared at {}:{}", prev.line, prev.column);
                self.err("E005", &o.span, format!("duplicate scene object id `{}`", o.id)).help = Some(h);
            }
            let mesh = o.mesh.as_ref().and_then(|m| {
                let slot =
                    Slot { physical: "InFile", logical: None, owner: format!("mesh `{}`", m.id), range: &NO_RANGE };
                let b = self.bind_scene_value(&slot, &m.mesh, consumer)?;
                Some(MeshDecl { kind: m.kind.clone(), id: m.id.clone(), mesh: b, span: m.span.clone() })
            });
            let sets = o
                .sets
                .iter()
                .filter_map(|g| {
                    let slot = Slot {
                        physical: "ListI",
                        logical: Some("IndexSet"),
                        owner: format!("index group `{}`", g.id),
                        range: &NO_RANGE,
                    };
                    let b = self.bind_scene_value(&slot, &g.indices, consumer)?;
                    Some(IndexGroup {
                        set_kind: g.set_kind.clone(),
                        id: g.id.clone(),
                        indices: b,
                        span: g.span.clone(),
                    })
                })
                .collect();
            let mut auto = 0usize;
            let regions = o
                .regions
                .iter()
                .map(|r| {
                    let indices = r.indices.as_ref().and_then(|a| {
                        let slot = Slot {
                            physical: "ListI",
                            logical: Some("IndexSet"),
                            owner: format!("region `{}`", r.id),
                            range: &NO_RANGE,
                        };
                        self.bind_scene_value(&slot, a, consumer)
                    });
                    let elements = r
                        .elements
                        .iter()
                        .filter_map(|e| self.scene_element(e, Category::Material, &mut auto, consumer))
                        .collect();
                    MaterialRegion { id: r.id.clone(), indices, elements, span: r.span.clone() }
                })
                .collect();
            let constraints = o
                .constraints
                .iter()
                .map(|c| {
                    let for_step = match &c.for_step {
                        Some(a) => self.resolve_step(a, env),
                        None => String::new(),
                    };
                    let elements = c
                        .elements
                        .iter()
                        .filter_map(|e| self.scene_element(e, Category::Constraint, &mut auto, consumer))
                        .collect();
                    ConstraintGroup { name: c.name.clone(), for_step, elements, span: c.span.clone() }
                })
                .collect();
            let outputs =
                o.outputs.iter().filter_map(|e| self.scene_element(e, Category::Output, &mut auto, consumer)).collect();
            out.push(SceneObject { id: o.id.clone(), mesh, sets, regions, constraints, outputs, span: o.span.clone() });
        }
        Scene { objects: out }
    }

    fn bind_scene_value(&mut self, slot: &Slot<'_>, a: &XmlAttr, consumer: usize) -> Option<Binding> {
        if let Ok(RefExpr::Ref(r)) = refs::parse_value(&a.value) {
            if self.scene_outputs.contains_key(&r.id)
                && !self.task_ids.contains_key(&r.id)
                && !self.vars.contains_key(&r.id)
            {
                self.err(
                    "E025",
                    &a.value_span_at(r.at),
                    format!("scene output `{}` cannot feed the scene itself", r.id),
                );
                return None;
            }
        }
        self.bind_value(slot, a, consumer)
    }

    fn resolve_step(&mut self, a: &XmlAttr, env: &Environment) -> String {
        let names: Vec<&str> = env.steps.iter().map(|s| s.name.as_str()).collect();
        match refs::parse_step_name(&a.value) {
            Ok(n) if names.contains(&n.as_str()) => n,
            Ok(n) => {
                let help = did_you_mean(&n, names.iter().copied())
                    .unwrap_or_else(|| format!("steps: {}", list_names(names.iter().copied())));
                self.err("E042", &a.value_span, format!("forStep `{}` names no simulation step", a.value)).help =
                    Some(help);
                n
            }
            Err(e) => {
                self.err("E042", &a.value_span_at(e.at), format!("forStep `{}`: {}", a.value, e.message)).help =
                    Some(format!("steps: {}", list_names(names.iter().copied())));
                String::new()
            }
        }
    }

    fn scene_element(
        &mut self,
        e: &ElementDecl,
        cat: Category,
        auto: &mut usize,
        consumer: usize,
    ) -> Option<SceneElement<Binding>> {
        let Some(def) = self.alphabet.element(&e.tag).cloned() else {
            let names = self.alphabet.element_names(Some(cat));
            let help = did_you_mean(&e.tag, names.iter().copied())
                .unwrap_or_else(|| format!("{} elements: {}", cat.as_str(), list_names(names.iter().copied())));
            let msg = if self.alphabet.operator(&e.tag).is_some() {
                format!("`{}` is an operator, not a scene element", e.tag)
            } else {
                format!("unknown scene element `{}`", e.tag)
            };
            self.err("E011", &e.span, msg).help = Some(help);
            return None;
        };
        if def.category != cat {
            let names = self.alphabet.element_names(Some(cat));
            self.err(
                "E011",
                &e.span,
                format!(
                    "`{}` is a {} element, not allowed where {} elements go",
                    e.tag,
                    def.category.as_str(),
                    cat.as_str()
                ),
            )
            .help = Some(format!("{} elements: {}", cat.as_str(), list_names(names.iter().copied())));
            return None;
        }
        *auto += 1;
        let id = e.id.as_ref().map(|a| a.value.clone()).unwrap_or_else(|| format!("id{auto}"));
        let mut params = BTreeMap::new();
        for a in &e.attrs {
            let Some(arg) = def.parameters.iter().find(|p| p.name == a.name) else {
                let valid: Vec<&str> = def.parameters.iter().map(|p| p.name.as_str()).collect();
                let near = did_you_mean(&a.name, valid.iter().copied());
                let list = format!("parameters of `{}`: {}", def.name, list_names(valid.iter().copied()));
                self.warn(
                    "W035",
                    &a.span,
                    format!("`{}` is not a parameter of `{}`; it is ignored", a.name, def.name),
                )
                .help = Some(match near {
                    Some(n) => format!("{n} {list}"),
                    None => list,
                });
                continue;
            };
            let Some(slot) = slot_of(arg, &format!("`{}` of `<{}>`", arg.name, def.name)) else { continue };
            if let Some(b) = self.bind_scene_value(&slot, a, consumer) {
                params.insert(arg.name.clone(), b);
            }
        }
        for arg in &def.parameters {
            if params.contains_key(&arg.name) || e.attrs.iter().any(|a| a.name == arg.name) {
                continue;
            }
            match (&arg.default, arg.physical) {
                (Some(d), Some(p)) => match types::convert_str(d, p, &self.base_dir) {
                    Ok(v) => {
                        params.insert(arg.name.clone(), Binding::Const(v));
                    }
                    Err(m) => {
                        self.err("E031", &e.span, format!("default of `{}`: {m}", arg.name));
                    }
                },
                _ if !arg.optional => {
                    self.err(
                        "E014",
                        &e.span,
                        format!("`<{}>` lacks the required parameter `{}`", def.name, arg.name),
                    )
                    .help = Some(format!("add `{}=\"…\"` ({})", arg.name, arg.physical_raw));
                }
                _ => {}
            }
        }
        Some(SceneElement { tag: e.tag.clone(), id, params, span: e.span.clone() })
    }

    // ---- environment ---------------------------------------------------------------------------------------

    /// A copy of the environment with whole-value `${variable}` attribute values replaced by the variable's text.
    fn env_with_variables(&self, env: &model::EnvDecl) -> model::EnvDecl {
        let subst = |el: &crate::xml::XmlElement| {
            let mut el = el.clone();
            for a in &mut el.attrs {
                let t = a.value.trim();
                if let Some(name) = t.strip_prefix("${").and_then(|r| r.strip_suffix('}')) {
                    if let Some(v) = self.vars.get(name) {
                        a.value = render_value_text(&v.value);
                    }
                }
            }
            el
        };
        model::EnvDecl {
            solver: env.solver.as_ref().map(subst),
            steps: env.steps.iter().map(subst).collect(),
            span: env.span.clone(),
        }
    }

    fn build_environment(&mut self, file: &MsmlFile) -> Environment {
        let mut s = SolverSettings {
            linear_solver: "iterativeCG".into(),
            preconditioner: "SGAUSS_SEIDEL".into(),
            processing_unit: "CPU".into(),
            time_integration: "dynamicImplicitEuler".into(),
            damping_rayleigh_mass: 0.0,
            damping_rayleigh_stiffness: 0.2,
            mass: "lumped".into(),
            num_parallel_processes: None,
            extra: BTreeMap::new(),
            span: Span::default(),
        };
        let mut steps = Vec::new();
        let Some(env) = &file.environment else { return Environment { solver: s, steps } };
        // An environment attribute may be a whole-value variable reference (`iterations="${n_steps}"`), so
        // `--set` can change solver settings and steps; other references are not allowed here.
        let env = &self.env_with_variables(env);
        if let Some(el) = &env.solver {
            s.span = el.span.clone();
            for a in &el.attrs {
                if crate::xml::is_xml_machinery(&a.name) {
                    continue;
                }
                let kind = match a.name.as_str() {
                    "linearSolver" => Some(EnumKind::LinearSolver),
                    "preconditioner" => Some(EnumKind::Preconditioner),
                    "processingUnit" => Some(EnumKind::ProcessingUnit),
                    "timeIntegration" => Some(EnumKind::TimeIntegration),
                    "mass" => Some(EnumKind::Mass),
                    _ => None,
                };
                if let Some(k) = kind {
                    if features::canonical(k, &a.value).is_none() {
                        let h = did_you_mean(&a.value, k.spellings())
                            .unwrap_or_else(|| format!("known values: {}", list_names(k.spellings())));
                        self.warn("W037", &a.value_span, format!("unknown {} `{}`", a.name, a.value)).help = Some(h);
                    }
                    let v = a.value.clone();
                    match k {
                        EnumKind::LinearSolver => s.linear_solver = v,
                        EnumKind::Preconditioner => s.preconditioner = v,
                        EnumKind::ProcessingUnit => s.processing_unit = v,
                        EnumKind::TimeIntegration => s.time_integration = v,
                        EnumKind::Mass => s.mass = v,
                    }
                    continue;
                }
                match a.name.as_str() {
                    "dampingRayleighRatioMass" | "dampingRayleighRatioStiffness" => {
                        match types::convert_str(&a.value, "float", &self.base_dir) {
                            Ok(Value::Float(x)) if x >= 0.0 => {
                                if a.name == "dampingRayleighRatioMass" {
                                    s.damping_rayleigh_mass = x
                                } else {
                                    s.damping_rayleigh_stiffness = x
                                }
                            }
                            Ok(_) => {
                                self.err("E031", &a.value_span, format!("`{}` = `{}` must be ≥ 0", a.name, a.value));
                            }
                            Err(m) => {
                                self.err("E031", &a.value_span, format!("`{}`: {m}", a.name));
                            }
                        }
                    }
                    "numParallelProcessesOnCPU" => match a.value.trim().parse::<u32>() {
                        Ok(n) => s.num_parallel_processes = Some(n),
                        Err(_) => {
                            self.err(
                                "E031",
                                &a.value_span,
                                format!("`numParallelProcessesOnCPU`: `{}` is not a valid `uint`", a.value),
                            )
                            .help =
                                Some("0 = prepare the solver input only, 1 = sequential, n = n MPI processes".into());
                        }
                    },
                    n if extension_prefixes().iter().any(|p| n.starts_with(p)) => {
                        s.extra.insert(a.name.clone(), a.value.clone());
                    }
                    _ => {
                        let known = [
                            "linearSolver",
                            "preconditioner",
                            "processingUnit",
                            "timeIntegration",
                            "dampingRayleighRatioMass",
                            "dampingRayleighRatioStiffness",
                            "mass",
                            "numParallelProcessesOnCPU",
                        ];
                        let h = did_you_mean(&a.name, known.iter().copied()).unwrap_or_else(|| {
                            format!(
                                "known attributes: {} (and exporter extensions {})",
                                list_names(known.iter().copied()),
                                extension_prefixes().iter().map(|p| format!("`{p}*`")).collect::<Vec<_>>().join(", ")
                            )
                        });
                        self.warn("W003", &a.span, format!("unknown solver attribute `{}`", a.name)).help = Some(h);
                        s.extra.insert(a.name.clone(), a.value.clone());
                    }
                }
            }
        }
        let mut names: BTreeMap<String, Span> = BTreeMap::new();
        for st in &env.steps {
            let Some(name) = st.attr("name") else {
                self.err("E004", &st.span, "`<step>` lacks the required attribute `name`");
                continue;
            };
            if let Some(prev) = names.insert(name.value.clone(), st.span.clone()) {
                let h = format!("first declared at {}:{}", prev.line, prev.column);
                self.err("E005", &name.value_span, format!("duplicate step name `{}`", name.value)).help = Some(h);
            }
            let mut step = Step {
                name: name.value.clone(),
                dt: 0.0,
                iterations: 0,
                gravity: [0.0; 3],
                output_every: 1,
                span: st.span.clone(),
            };
            match st.attr("dt") {
                None => {
                    self.err("E004", &st.span, "`<step>` lacks the required attribute `dt`");
                }
                Some(a) => match types::convert_str(&a.value, "float", &self.base_dir) {
                    Ok(Value::Float(x)) if x > 0.0 => step.dt = x,
                    _ => {
                        self.err("E031", &a.value_span, format!("`dt`: `{}` is not a positive float", a.value));
                    }
                },
            }
            let count = |attr: &str, required: bool, this: &mut Self| -> Option<u32> {
                match st.attr(attr) {
                    None => {
                        if required {
                            this.err("E004", &st.span, format!("`<step>` lacks the required attribute `{attr}`"));
                        }
                        None
                    }
                    Some(a) => match a.value.trim().parse::<u32>() {
                        Ok(n) if n >= 1 => Some(n),
                        _ => {
                            this.err(
                                "E031",
                                &a.value_span,
                                format!("`{attr}`: `{}` is not a positive integer", a.value),
                            );
                            None
                        }
                    },
                }
            };
            if let Some(n) = count("iterations", true, self) {
                step.iterations = n;
            }
            if let Some(n) = count("visualizeSimResultsEvery1inXtimesteps", false, self) {
                step.output_every = n;
            }
            if let Some(a) = st.attr("gravity") {
                match types::convert_str(&a.value, "ListF", &self.base_dir) {
                    Ok(Value::ListF(g)) if g.len() == 3 => step.gravity = [g[0], g[1], g[2]],
                    _ => {
                        self.err("E031", &a.value_span, format!("`gravity`: `{}` is not three floats", a.value));
                    }
                }
            }
            steps.push(step);
        }
        Environment { solver: s, steps }
    }

    // ---- registry ------------------------------------------------------------------------------------------

    fn check_registry_reverse(&mut self) {
        if self.opts.is_implemented.is_some() {
            return;
        }
        for r in registered_operators() {
            if self.alphabet.operator(r.name).is_none() {
                self.diags.push(
                    Diagnostic::warning(
                        "W061",
                        None,
                        format!("operator `{}` is implemented in this build but missing from the alphabet", r.name),
                    )
                    .with_help("add an alphabet file for it (alphabet/NAME.xml) so workflows can use it"),
                );
            }
        }
    }

    // ---- DAG -----------------------------------------------------------------------------------------------

    fn toposort(&mut self) -> Option<Vec<usize>> {
        let n = self.nodes.len();
        let mut g: DiGraph<usize, ()> = DiGraph::new();
        let idx: Vec<NodeIndex> = (0..n).map(|i| g.add_node(i)).collect();
        for (i, node) in self.nodes.iter().enumerate() {
            for d in node_deps(node) {
                g.update_edge(idx[d], idx[i], ());
            }
        }
        // Kahn's algorithm with a min-heap on file order: deterministic, file order breaks ties.
        let mut indeg: Vec<usize> =
            (0..n).map(|i| g.neighbors_directed(idx[i], petgraph::Direction::Incoming).count()).collect();
        let mut heap: BinaryHeap<Reverse<(u64, usize)>> =
            (0..n).filter(|&i| indeg[i] == 0).map(|i| Reverse((self.nodes[i].order, i))).collect();
        let mut order = Vec::with_capacity(n);
        while let Some(Reverse((_, i))) = heap.pop() {
            order.push(i);
            for m in g.neighbors_directed(idx[i], petgraph::Direction::Outgoing) {
                let j = g[m];
                indeg[j] -= 1;
                if indeg[j] == 0 {
                    heap.push(Reverse((self.nodes[j].order, j)));
                }
            }
        }
        if order.len() == n {
            return Some(order);
        }
        // Report every cycle (one per strongly connected component), printed in dependency order.
        for scc in petgraph::algo::tarjan_scc(&g) {
            let self_loop = scc.len() == 1 && g.contains_edge(scc[0], scc[0]);
            if scc.len() < 2 && !self_loop {
                continue;
            }
            let members: BTreeSet<usize> = scc.iter().map(|&x| g[x]).collect();
            let start = *members.iter().min_by_key(|&&m| self.nodes[m].order).expect("non-empty");
            let mut path = vec![start];
            let mut cur = start;
            loop {
                let next = g
                    .neighbors_directed(idx[cur], petgraph::Direction::Outgoing)
                    .map(|x| g[x])
                    .filter(|x| members.contains(x))
                    .min_by_key(|&x| (x != start, self.nodes[x].order));
                let Some(nx) = next else { break };
                if nx == start || path.contains(&nx) {
                    path.push(nx);
                    break;
                }
                path.push(nx);
                cur = nx;
            }
            let text: Vec<&str> = path.iter().map(|&p| self.nodes[p].id.as_str()).collect();
            let span = self.nodes[start].span.clone();
            self.err("E040", &span, format!("cycle in the workflow: {}", text.join(" -> "))).help =
                Some("a task cannot depend on its own results; break one of these references".into());
        }
        None
    }

    fn check_output_paths(&mut self) {
        let mut seen: BTreeMap<PathBuf, (String, Span)> = BTreeMap::new();
        let mut errs = Vec::new();
        let mut nodes: Vec<&Node> = self.nodes.iter().collect();
        nodes.sort_by_key(|n| n.order);
        for node in nodes {
            let files = node
                .outputs
                .iter()
                .filter_map(|o| {
                    Some((o.path.as_ref()?, node.out_spans.get(&o.name).cloned().unwrap_or(node.span.clone())))
                })
                .chain(node.side_files.iter().map(|(p, s)| (p, s.clone())));
            for (p, span) in files {
                let norm: PathBuf = p.components().filter(|c| !matches!(c, Component::CurDir)).collect();
                match seen.get(&norm) {
                    Some((other, ospan)) if *other != node.id => errs.push(
                        Diagnostic::error(
                            "E050",
                            Some(span),
                            format!("tasks `{other}` and `{}` both write `{}`", node.id, norm.display()),
                        )
                        .with_help(format!(
                            "`{other}` declared at {}:{}:{}; give one of them another file name",
                            ospan.file.display(),
                            ospan.line,
                            ospan.column
                        )),
                    ),
                    Some(_) => errs.push(Diagnostic::error(
                        "E050",
                        Some(span),
                        format!("task `{}` writes `{}` twice", node.id, norm.display()),
                    )),
                    None => {
                        seen.insert(norm, (node.id.clone(), span));
                    }
                }
            }
        }
        self.diags.extend(errs);
    }
}

/// Whether a file mentions `${name}` or `${name.` anywhere.
fn file_mentions(file: &MsmlFile, name: &str) -> bool {
    let whole = format!("${{{name}}}");
    let port = format!("${{{name}.");
    let hit = |a: &XmlAttr| a.value.contains(&whole) || a.value.contains(&port);
    file.workflow.iter().any(|t| t.attrs.iter().any(hit))
        || file.scene.iter().flatten().any(|o| {
            o.mesh.as_ref().is_some_and(|m| hit(&m.mesh))
                || o.sets.iter().any(|g| hit(&g.indices))
                || o.regions
                    .iter()
                    .any(|r| r.indices.as_ref().is_some_and(hit) || r.elements.iter().any(|e| e.attrs.iter().any(hit)))
                || o.constraints.iter().any(|c| c.elements.iter().any(|e| e.attrs.iter().any(hit)))
        })
}

/// Pair target parameters with file outputs (see the module docs). Returns `(parameter, output)` pairs.
fn pair_targets<'x>(targets: &[&'x ArgDef], outputs: &[&'x ArgDef]) -> Vec<(&'x str, &'x str)> {
    if targets.len() == 1 && outputs.len() == 1 {
        return vec![(targets[0].name.as_str(), outputs[0].name.as_str())];
    }
    let mut free: Vec<&ArgDef> = outputs.to_vec();
    let mut pairs = Vec::new();
    for t in targets {
        if free.is_empty() {
            break;
        }
        let tl = t.name.to_lowercase();
        let best = free
            .iter()
            .enumerate()
            .min_by_key(|(i, o)| (crate::diag::edit_distance(&tl, &o.name.to_lowercase()), *i))
            .map(|(i, _)| i)
            .expect("non-empty");
        let o = free.remove(best);
        pairs.push((t.name.as_str(), o.name.as_str()));
    }
    pairs
}

/// Text rendering of a value inside an interpolation: files render as their file stem, lists space-separated.
pub fn render_value_text(v: &Value) -> String {
    match v {
        Value::Bool(b) => b.to_string(),
        Value::Int(x) => x.to_string(),
        Value::UInt(x) => x.to_string(),
        Value::Float(x) => x.to_string(),
        Value::Str(s) => s.clone(),
        Value::ListF(l) => l.iter().map(|x| x.to_string()).collect::<Vec<_>>().join(" "),
        Value::ListI(l) => l.iter().map(|x| x.to_string()).collect::<Vec<_>>().join(" "),
        Value::File(p) => p.file_stem().map(|s| s.to_string_lossy().into_owned()).unwrap_or_default(),
        Value::Series(s) => {
            s.first().and_then(|p| p.file_stem()).map(|s| s.to_string_lossy().into_owned()).unwrap_or_default()
        }
    }
}

fn file_stem_of(v: &Value) -> Option<String> {
    match v {
        Value::File(p) => p.file_stem().map(|s| s.to_string_lossy().into_owned()),
        _ => None,
    }
}

/// Value-level widenings accepted on an edge without a converter.
fn value_widens(from: &str, to: &str) -> bool {
    matches!(
        (from, to),
        ("int", "float")
            | ("uint", "float")
            | ("uint", "int")
            | ("ListI", "ListF")
            | ("ListUI", "ListF")
            | ("ListUI", "ListI")
    ) || (types::is_file_type(from) && to == "str")
}

fn binding_deps(b: &Binding, out: &mut Vec<usize>) {
    match b {
        Binding::Const(_) => {}
        Binding::Ref { task, .. } => out.push(*task),
        Binding::Interp(ps) => {
            out.extend(ps.iter().filter_map(|p| if let Piece::Ref { task, .. } = p { Some(*task) } else { None }))
        }
    }
}

fn node_deps(n: &Node) -> Vec<usize> {
    let mut v = Vec::new();
    for b in n.inputs.values().chain(n.params.values()) {
        binding_deps(b, &mut v);
    }
    v.sort();
    v.dedup();
    v
}

fn remap_binding(b: &Binding, pos: &[usize]) -> Binding {
    match b {
        Binding::Const(v) => Binding::Const(v.clone()),
        Binding::Ref { task, port } => Binding::Ref { task: pos[*task], port: port.clone() },
        Binding::Interp(ps) => Binding::Interp(
            ps.iter()
                .map(|p| match p {
                    Piece::Text(t) => Piece::Text(t.clone()),
                    Piece::Ref { task, port } => Piece::Ref { task: pos[*task], port: port.clone() },
                })
                .collect(),
        ),
    }
}

/// Every reference-carrying binding of the scene, keyed `object/part/element.param` (the exporter node's inputs).
fn collect_scene_bindings(scene: &Scene<Binding>, out: &mut BTreeMap<String, Binding>) {
    let mut put = |k: String, b: &Binding| {
        if !matches!(b, Binding::Const(_)) {
            out.insert(k, b.clone());
        }
    };
    for o in &scene.objects {
        if let Some(m) = &o.mesh {
            put(format!("{}/mesh/{}", o.id, m.id), &m.mesh);
        }
        for g in &o.sets {
            put(format!("{}/sets/{}/{}", o.id, g.set_kind, g.id), &g.indices);
        }
        for r in &o.regions {
            if let Some(i) = &r.indices {
                put(format!("{}/region/{}/indices", o.id, r.id), i);
            }
            for e in &r.elements {
                for (k, b) in &e.params {
                    put(format!("{}/region/{}/{}.{k}", o.id, r.id, e.id), b);
                }
            }
        }
        for c in &o.constraints {
            for e in &c.elements {
                for (k, b) in &e.params {
                    put(format!("{}/constraint/{}/{}.{k}", o.id, c.name, e.id), b);
                }
            }
        }
    }
}

fn map_elements(v: Vec<SceneElement<Binding>>, f: &dyn Fn(&Binding) -> Binding) -> Vec<SceneElement<Binding>> {
    v.into_iter()
        .map(|e| SceneElement { params: e.params.iter().map(|(k, b)| (k.clone(), f(b))).collect(), ..e })
        .collect()
}

fn map_scene(s: Scene<Binding>, f: &dyn Fn(&Binding) -> Binding) -> Scene<Binding> {
    Scene {
        objects: s
            .objects
            .into_iter()
            .map(|o| SceneObject {
                mesh: o.mesh.map(|m| MeshDecl { mesh: f(&m.mesh), ..m }),
                sets: o.sets.into_iter().map(|g| IndexGroup { indices: f(&g.indices), ..g }).collect(),
                regions: o
                    .regions
                    .into_iter()
                    .map(|r| MaterialRegion {
                        indices: r.indices.as_ref().map(f),
                        elements: map_elements(r.elements, f),
                        ..r
                    })
                    .collect(),
                constraints: o
                    .constraints
                    .into_iter()
                    .map(|c| ConstraintGroup { elements: map_elements(c.elements, f), ..c })
                    .collect(),
                outputs: map_elements(o.outputs, f),
                ..o
            })
            .collect(),
    }
}

/// Check with `base` as the directory of an in-memory file (tests and tools).
pub fn check_path(path: &Path, embedded: &[(String, String)]) -> CheckOutcome {
    check(&CheckOptions { file: path.to_path_buf(), embedded_alphabet: embedded.to_vec(), ..Default::default() })
}

#[cfg(test)]
mod tests {
    use super::*;

    const OPS: &[(&str, &str)] = &[
        (
            "Two.xml",
            r#"<msml:operator name="Two"><input><arg name="in" physical="vtk"/></input>
<output><arg name="mesh" physical="vtk"/><arg name="surface" physical="vtp"/><arg name="values" physical="vector.float"/></output>
<parameters><arg name="surfaceFilename" physical="str" target="true" optional="true"/>
<arg name="meshFilename" physical="str" target="true" optional="true"/>
<arg name="label" physical="str" optional="true"/></parameters></msml:operator>"#,
        ),
        (
            "Side.xml",
            r#"<msml:operator name="Side"><output><arg name="points" physical="vector.float"/></output>
<parameters><arg name="outputFilename" physical="str" target="true" optional="true" default="bc.xml"/></parameters></msml:operator>"#,
        ),
    ];

    fn run(body: &str) -> CheckOutcome {
        let d = tempfile::tempdir().unwrap();
        let f = d.path().join("t.msml.xml");
        // The seed input exists and is a VTK file (inputs are checked before anything runs).
        std::fs::write(d.path().join("s.vtk"), "# vtk DataFile Version 3.0\nseed\nASCII\nDATASET POLYDATA\n").unwrap();
        std::fs::write(&f, format!("<msml:msml>\n<variables><var name=\"seed\" value=\"s.vtk\" physical=\"vtk\"/></variables>\n<workflow>\n{body}</workflow>\n</msml:msml>")).unwrap();
        check(&CheckOptions {
            file: f,
            embedded_alphabet: OPS.iter().map(|(a, b)| (a.to_string(), b.to_string())).collect(),
            is_implemented: Some(Box::new(|_| true)),
            ..Default::default()
        })
    }

    #[test]
    fn targets_pair_by_name_similarity_and_interpolate() {
        let out = run(r#"<Two id="a" in="${seed}" meshFilename="m.vtu" surfaceFilename="s.vtp"/>
<Two id="b" in="${a}" meshFilename="${a.surface}_next.vtk" label="${a.values}_x"/>
"#);
        assert!(out.diagnostics.iter().all(|d| !d.is_error()), "{:#?}", out.diagnostics);
        let plan = out.plan.unwrap();
        let a = &plan.tasks[0];
        assert_eq!(a.file_outputs["mesh"], PathBuf::from("m.vtu"));
        assert_eq!(a.file_outputs["surface"], PathBuf::from("s.vtp"));
        let b = &plan.tasks[1];
        // A file output interpolates as its stem; a value output stays a runtime piece.
        assert_eq!(b.file_outputs["mesh"], PathBuf::from("s_next.vtk"));
        assert_eq!(b.file_outputs["surface"], PathBuf::from("b_surface.vtp"));
        assert_eq!(
            b.params["label"],
            Binding::Interp(vec![Piece::Ref { task: 0, port: "values".into() }, Piece::Text("_x".into())])
        );
        assert_eq!(b.deps, vec![0]);
    }

    #[test]
    fn side_files_take_part_in_the_path_checks() {
        let out = run("<Side id=\"p\"/>\n<Side id=\"q\"/>\n<Side id=\"r\" outputFilename=\"../x.xml\"/>\n");
        let codes: Vec<(&str, u32)> = out.diagnostics.iter().map(|d| (d.code, d.span.as_ref().unwrap().line)).collect();
        assert_eq!(codes, vec![("E050", 5), ("E051", 6)]);
    }

    #[test]
    fn generated_names_follow_the_physical_type() {
        let out = run("<Two id=\"g\" in=\"${seed}\"/>\n");
        let plan = out.plan.unwrap();
        assert_eq!(plan.tasks[0].file_outputs["mesh"], PathBuf::from("g_mesh.vtk"));
        assert_eq!(plan.tasks[0].file_outputs["surface"], PathBuf::from("g_surface.vtp"));
        assert_eq!(plan.tasks[0].params["meshFilename"], Binding::Const(Value::Str("g_mesh.vtk".into())));
    }
}
