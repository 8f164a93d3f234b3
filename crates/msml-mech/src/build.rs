//! Checked `Scene<Value>` + `Environment` → [`MechModel`]: the one place where scene elements are read,
//! converted, broadcast and validated. Exporters and solvers then only map typed items to their format.

use msml_core::scene::{Environment, Scene, SceneElement, SceneObject};
use msml_core::{codes, Code, Value};

use crate::error::MechError;
use crate::model::*;
use crate::mvr::CHORDAE_PULL_STRENGTH;

fn err(code: Code, e: &SceneElement<Value>, message: String) -> MechError {
    MechError { code, loc: Loc::from(&e.span), message: format!("<{}>: {message}", e.tag) }
}

fn param<'a>(e: &'a SceneElement<Value>, name: &str) -> Result<&'a Value, MechError> {
    e.params.get(name).ok_or_else(|| err(codes::E701, e, format!("has no `{name}`")))
}

/// Numbers of a value (a scalar is a list of one).
fn numbers(v: &Value) -> Option<Vec<f64>> {
    match v {
        Value::ListF(l) => Some(l.clone()),
        Value::ListI(l) => Some(l.iter().map(|&x| x as f64).collect()),
        Value::Float(x) => Some(vec![*x]),
        Value::Int(x) => Some(vec![*x as f64]),
        Value::UInt(x) => Some(vec![*x as f64]),
        _ => None,
    }
}

fn floats(e: &SceneElement<Value>, name: &str) -> Result<Vec<f64>, MechError> {
    let v = param(e, name)?;
    numbers(v).ok_or_else(|| err(codes::E702, e, format!("`{name}`: expected numbers, got {v:?}")))
}

fn scalar(e: &SceneElement<Value>, name: &str) -> Result<f64, MechError> {
    match floats(e, name)?.as_slice() {
        [x] => Ok(*x),
        other => Err(err(codes::E702, e, format!("`{name}`: expected one number, got {} values", other.len()))),
    }
}

fn triplets(e: &SceneElement<Value>, name: &str) -> Result<Vec<[f64; 3]>, MechError> {
    let v = floats(e, name)?;
    if v.len() % 3 != 0 {
        return Err(err(codes::E703, e, format!("`{name}`: {} values is not a multiple of 3", v.len())));
    }
    Ok(v.chunks(3).map(|c| [c[0], c[1], c[2]]).collect())
}

/// Whole, non-negative indices. Fractional values are refused rather than truncated.
fn indices(e: &SceneElement<Value>, name: &str) -> Result<Vec<usize>, MechError> {
    floats(e, name)?
        .into_iter()
        .map(|x| {
            if x >= 0.0 && x.fract() == 0.0 && x < usize::MAX as f64 {
                Ok(x as usize)
            } else {
                Err(err(codes::E705, e, format!("`{name}`: {x} is not a whole non-negative index")))
            }
        })
        .collect()
}

/// One value per item, or one value for all (broadcast).
fn broadcast<T: Clone>(e: &SceneElement<Value>, n: usize, values: Vec<T>, what: &str) -> Result<Vec<T>, MechError> {
    match values.len() {
        1 => Ok(vec![values[0].clone(); n]),
        m if m == n => Ok(values),
        m => Err(err(codes::E704, e, format!("{n} {what} but {m} values (give one, or one per item)"))),
    }
}

fn check_material(e: &SceneElement<Value>, young: f64, poisson: f64) -> Result<(), MechError> {
    if young > 0.0 && young.is_finite() && poisson > -1.0 && poisson < 0.5 {
        Ok(())
    } else {
        Err(err(codes::E706, e, format!("youngModulus {young} must be > 0 and poissonRatio {poisson} in (-1, 0.5)")))
    }
}

fn region(r: &msml_core::scene::MaterialRegion<Value>) -> Result<Region, MechError> {
    let mut material: Option<(Material, &SceneElement<Value>)> = None;
    let mut density = None;
    let mut material_ids = None;
    for e in &r.elements {
        let law = match e.tag.as_str() {
            "linearElasticMaterial" => {
                let (young, poisson) = (scalar(e, "youngModulus")?, scalar(e, "poissonRatio")?);
                check_material(e, young, poisson)?;
                Some(Material::LinearElastic { young, poisson })
            }
            "corotatedElasticMaterial" => {
                let (young, poisson) = (scalar(e, "youngModulus")?, scalar(e, "poissonRatio")?);
                check_material(e, young, poisson)?;
                Some(Material::Corotated { young, poisson })
            }
            "mass" => {
                let rho = scalar(e, "massDensity")?;
                if !(rho > 0.0 && rho.is_finite()) {
                    return Err(err(codes::E706, e, format!("massDensity {rho} must be > 0")));
                }
                density = Some(rho);
                None
            }
            "materialID" => {
                let v = param(e, "matID")?;
                let ids =
                    numbers(v).ok_or_else(|| err(codes::E702, e, format!("`matID`: expected integers, got {v:?}")))?;
                material_ids = Some(ids.into_iter().map(|x| x as i64).collect());
                None
            }
            other => {
                return Err(err(codes::E708, e, format!("`{other}` is not a material element of the mechanical model")))
            }
        };
        if let Some(law) = law {
            if let Some((_, first)) = &material {
                return Err(err(
                    codes::E707,
                    e,
                    format!(
                        "region `{}` already has a material law (<{}> at line {})",
                        r.id, first.tag, first.span.line
                    ),
                ));
            }
            material = Some((law, e));
        }
    }
    let Some((material, _)) = material else {
        return Err(MechError {
            code: codes::E707,
            loc: Loc::from(&r.span),
            message: format!(
                "region `{}` has no material law (linearElasticMaterial or corotatedElasticMaterial)",
                r.id
            ),
        });
    };
    let indices = match &r.indices {
        None => None,
        Some(v) => Some(
            numbers(v)
                .ok_or_else(|| MechError {
                    code: codes::E702,
                    loc: Loc::from(&r.span),
                    message: format!("region `{}`: indices: expected integers, got {v:?}", r.id),
                })?
                .into_iter()
                .map(|x| x as i64)
                .collect(),
        ),
    };
    Ok(Region { id: r.id.clone(), indices, material, density, material_ids, loc: Loc::from(&r.span) })
}

fn item<T>(e: &SceneElement<Value>, value: T) -> Item<T> {
    Item { id: e.id.clone(), tag: e.tag.clone(), value, loc: Loc::from(&e.span) }
}

fn group(g: &msml_core::scene::ConstraintGroup<Value>) -> Result<ConstraintGroup, MechError> {
    let mut out = ConstraintGroup {
        name: g.name.clone(),
        step: g.for_step.clone(),
        constraints: Vec::new(),
        loads: Vec::new(),
        contacts: Vec::new(),
        cables: Vec::new(),
        loc: Loc::from(&g.span),
    };
    for e in &g.elements {
        match e.tag.as_str() {
            "fixedConstraint" => out.constraints.push(item(e, Constraint::Fixed { nodes: indices(e, "indices")? })),
            "displacementConstraint" => {
                let nodes = indices(e, "indices")?;
                let values = broadcast(e, nodes.len(), triplets(e, "displacement")?, "nodes")?;
                out.constraints.push(item(e, Constraint::Displacement { nodes, values }));
            }
            "displacedPointsConstraint" => {
                let points = triplets(e, "points")?;
                let values = broadcast(e, points.len(), triplets(e, "displacements")?, "points")?;
                out.constraints.push(item(e, Constraint::DisplacedPoints { points, values }));
            }
            "surfacePressure" => {
                let facets = indices(e, "indices")?;
                let p = floats(e, "pressure")?;
                // A pressure without facets is the MVR placeholder (the valve's pressure acts on facet
                // materials): keep its value(s) as written.
                let pressure = if facets.is_empty() { p } else { broadcast(e, facets.len(), p, "facets")? };
                if let Some(bad) = pressure.iter().find(|x| !x.is_finite()) {
                    return Err(err(codes::E706, e, format!("pressure {bad} is not finite")));
                }
                out.loads.push(item(e, Load::SurfacePressure { facets, pressure }));
            }
            "forceConstraint" => {
                let nodes = indices(e, "indices")?;
                let values = broadcast(e, nodes.len(), triplets(e, "force")?, "nodes")?;
                out.loads.push(item(e, Load::NodalForce { nodes, values }));
            }
            "pointwiseForceConstraint" => {
                let points = triplets(e, "points")?;
                let vectors = broadcast(e, points.len(), triplets(e, "forces")?, "points")?;
                out.loads.push(item(e, Load::PointForces { points, vectors }));
            }
            "springMeshToFixed" => {
                let moving = triplets(e, "movingPoints")?;
                let fixed = broadcast(e, moving.len(), triplets(e, "fixedPoints")?, "moving points")?;
                let stiffness = scalar(e, "stiffness")?;
                let rayleigh_stiffness = match e.params.get("rayleighStiffnes") {
                    Some(_) => scalar(e, "rayleighStiffnes")?,
                    None => 0.0,
                };
                if !(stiffness > 0.0 && stiffness.is_finite()) {
                    return Err(err(codes::E706, e, format!("stiffness {stiffness} must be > 0")));
                }
                for (m, a) in moving.into_iter().zip(fixed) {
                    out.cables.push(item(
                        e,
                        Cable { moving: m, anchor: a, stiffness, rayleigh_stiffness, tension_only: false },
                    ));
                }
            }
            "mvGeometryConstraint" => {
                let g = floats(e, "mvGeometry")?;
                let [x, y, z, r] = g[..] else {
                    return Err(err(codes::E711, e, format!("expected [x, y, z, r], got {} values", g.len())));
                };
                out.contacts.push(item(e, Contact::MvGeometry { center: [x, y, z], radius: r }));
            }
            other => {
                return Err(err(codes::E708, e, format!("`{other}` is not a constraint of the mechanical model")));
            }
        }
    }
    Ok(out)
}

fn object(o: &SceneObject<Value>) -> Result<MechObject, MechError> {
    let here = Loc::from(&o.span);
    let decl = o.mesh.as_ref().ok_or_else(|| MechError {
        code: codes::E709,
        loc: here.clone(),
        message: format!("object `{}` has no <mesh>", o.id),
    })?;
    let mesh_err = |m: String| MechError { code: codes::E709, loc: Loc::from(&decl.span), message: m };
    let Value::File(file) = &decl.mesh else {
        return Err(mesh_err(format!("mesh `{}`: expected a mesh file, got {:?}", decl.id, decl.mesh)));
    };
    let kind = ElementKind::from_tag(&decl.kind)
        .ok_or_else(|| mesh_err(format!("mesh `{}`: unknown element kind <{}>", decl.id, decl.kind)))?;
    let mesh = MeshRef { id: decl.id.clone(), kind, file: file.clone(), loc: Loc::from(&decl.span) };
    let mut sets = Vec::new();
    for s in &o.sets {
        let kind = match s.set_kind.as_str() {
            "nodes" => SetKind::Nodes,
            "elements" => SetKind::Elements,
            _ => SetKind::Surfaces,
        };
        let loc = Loc::from(&s.span);
        let bad = |m: String| MechError { code: codes::E705, loc: loc.clone(), message: m };
        let values = numbers(&s.indices).ok_or_else(|| bad(format!("set `{}`: expected indices", s.id)))?;
        let indices = values
            .into_iter()
            .map(|x| {
                if x >= 0.0 && x.fract() == 0.0 {
                    Ok(x as usize)
                } else {
                    Err(bad(format!("set `{}`: {x} is not a whole non-negative index", s.id)))
                }
            })
            .collect::<Result<_, _>>()?;
        sets.push(IndexSet { id: s.id.clone(), kind, indices, loc: loc.clone() });
    }
    if o.regions.is_empty() {
        return Err(MechError {
            code: codes::E707,
            loc: here.clone(),
            message: format!("object `{}` has no material region", o.id),
        });
    }
    let regions = o.regions.iter().map(region).collect::<Result<_, _>>()?;
    let groups = o.constraints.iter().map(group).collect::<Result<_, _>>()?;
    let mut outputs = Vec::new();
    for e in &o.outputs {
        let kind = match e.tag.as_str() {
            "displacement" => OutputKind::Displacement,
            other => return Err(err(codes::E708, e, format!("`{other}` is not an output of the mechanical model"))),
        };
        let timestep = match e.params.get("timestep") {
            Some(_) => floats(e, "timestep")?,
            None => Vec::new(),
        };
        outputs.push(Output { id: e.id.clone(), kind, timestep, loc: Loc::from(&e.span) });
    }
    Ok(MechObject { id: o.id.clone(), mesh, sets, regions, groups, outputs, loc: here })
}

fn solver(env: &Environment) -> Result<SolverSettings, MechError> {
    use msml_core::features::{normalise, EnumKind};
    let s = &env.solver;
    let loc = Loc::from(&s.span);
    let time_integration = TimeIntegration::parse(&s.time_integration).ok_or_else(|| MechError {
        code: codes::E710,
        loc: loc.clone(),
        message: format!(
            "timeIntegration `{}` is not one the mechanical model solves (static, quasiStatic, dynamicImplicitEuler, Newmark)",
            s.time_integration
        ),
    })?;
    let mass = match normalise(EnumKind::Mass, &s.mass).as_str() {
        "full" => MassKind::Full,
        _ => MassKind::Lumped,
    };
    Ok(SolverSettings {
        linear_solver: normalise(EnumKind::LinearSolver, &s.linear_solver),
        preconditioner: normalise(EnumKind::Preconditioner, &s.preconditioner),
        processing_unit: s.processing_unit.clone(),
        time_integration,
        rayleigh_mass: s.damping_rayleigh_mass,
        rayleigh_stiffness: s.damping_rayleigh_stiffness,
        mass,
        num_parallel_processes: s.num_parallel_processes,
        chordae_pull_strength: CHORDAE_PULL_STRENGTH,
        extensions: s.extra.clone(),
        loc,
    })
}

impl MechModel {
    /// The typed model of a checked scene and its environment. Every element the model does not know, every
    /// missing or malformed value, is a [`MechError`] at the element's location (codes E701–E711).
    pub fn from_scene(scene: &Scene<Value>, env: &Environment) -> Result<MechModel, MechError> {
        let objects = scene.objects.iter().map(object).collect::<Result<_, _>>()?;
        let steps = env
            .steps
            .iter()
            .map(|st| MechStep {
                name: st.name.clone(),
                dt: st.dt,
                iterations: st.iterations,
                gravity: st.gravity,
                output_every: st.output_every,
                loc: Loc::from(&st.span),
            })
            .collect();
        Ok(MechModel { schema_version: SCHEMA_VERSION, objects, solver: solver(env)?, steps })
    }

    /// The model as pretty JSON (the `json` exporter's file).
    pub fn to_json(&self) -> String {
        let mut s = serde_json::to_string_pretty(self).expect("the model serialises");
        s.push('\n');
        s
    }
}

impl SolverSettings {
    /// A numeric extension attribute such as `hf3_ChordaePullStrength`; `Ok(None)` when absent.
    pub fn extension_f64(&self, key: &str) -> Result<Option<f64>, MechError> {
        match self.extensions.get(key) {
            None => Ok(None),
            Some(v) => v.trim().parse::<f64>().map(Some).map_err(|_| MechError {
                code: codes::E713,
                loc: self.loc.clone(),
                message: format!("solver attribute `{key}`: `{v}` is not a number"),
            }),
        }
    }
}

impl MechObject {
    /// Checks every node and facet index of the object against a mesh with `n_nodes` nodes and `n_facets`
    /// boundary facets (E712 at the element that holds the bad index).
    pub fn check_ranges(&self, n_nodes: usize, n_facets: usize) -> Result<(), MechError> {
        let out = |what: &str, i: usize, n: usize, loc: &Loc, tag: &str| MechError {
            code: codes::E712,
            loc: loc.clone(),
            message: format!("<{tag}>: {what} index {i} is out of range (mesh has {n} {what}s)"),
        };
        for g in &self.groups {
            for c in &g.constraints {
                if let Constraint::Fixed { nodes } | Constraint::Displacement { nodes, .. } = &c.value {
                    if let Some(&i) = nodes.iter().find(|&&i| i >= n_nodes) {
                        return Err(out("node", i, n_nodes, &c.loc, &c.tag));
                    }
                }
            }
            for l in &g.loads {
                match &l.value {
                    Load::NodalForce { nodes, .. } => {
                        if let Some(&i) = nodes.iter().find(|&&i| i >= n_nodes) {
                            return Err(out("node", i, n_nodes, &l.loc, &l.tag));
                        }
                    }
                    Load::SurfacePressure { facets, .. } => {
                        if let Some(&i) = facets.iter().find(|&&i| i >= n_facets) {
                            return Err(out("facet", i, n_facets, &l.loc, &l.tag));
                        }
                    }
                    Load::PointForces { .. } => {}
                }
            }
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use std::collections::BTreeMap;
    use std::path::PathBuf;

    use msml_core::scene::{ConstraintGroup as Group, MaterialRegion, MeshDecl, SolverSettings as Raw, Step};
    use msml_core::Span;

    use super::*;

    fn span(line: u32) -> Span {
        Span { file: PathBuf::from("beam.msml.xml"), line, column: 7 }
    }

    fn el(tag: &str, line: u32, params: &[(&str, Value)]) -> SceneElement<Value> {
        SceneElement {
            tag: tag.into(),
            id: format!("{tag}{line}"),
            params: params.iter().map(|(k, v)| (k.to_string(), v.clone())).collect(),
            span: span(line),
        }
    }

    fn scene(law: SceneElement<Value>, constraints: Vec<SceneElement<Value>>) -> Scene<Value> {
        Scene {
            objects: vec![SceneObject {
                id: "beam".into(),
                mesh: Some(MeshDecl {
                    kind: "linearTet".into(),
                    id: "m".into(),
                    mesh: Value::File("/data/beam.vtu".into()),
                    span: span(2),
                }),
                sets: vec![],
                regions: vec![MaterialRegion {
                    id: "r".into(),
                    indices: None,
                    elements: vec![law, el("mass", 5, &[("massDensity", Value::Float(1e-6))])],
                    span: span(3),
                }],
                constraints: vec![Group {
                    name: "c".into(),
                    for_step: "s".into(),
                    elements: constraints,
                    span: span(9),
                }],
                outputs: vec![el("displacement", 20, &[("timestep", Value::ListF(vec![1.0]))])],
                span: span(1),
            }],
        }
    }

    fn env(time_integration: &str) -> Environment {
        Environment {
            solver: Raw {
                linear_solver: "CG".into(),
                preconditioner: "SymmetricGaussSeidel".into(),
                processing_unit: "CPU".into(),
                time_integration: time_integration.into(),
                damping_rayleigh_mass: 0.0,
                damping_rayleigh_stiffness: 0.2,
                mass: "lumped".into(),
                num_parallel_processes: None,
                extra: BTreeMap::from([("hf3_ChordaePullStrength".to_string(), "x".to_string())]),
                span: span(30),
            },
            steps: vec![Step {
                name: "s".into(),
                dt: 0.1,
                iterations: 5,
                gravity: [0.0, 0.0, -9.81],
                output_every: 1,
                span: span(31),
            }],
        }
    }

    fn linear() -> SceneElement<Value> {
        el("linearElasticMaterial", 4, &[("youngModulus", Value::Float(3000.0)), ("poissonRatio", Value::Float(0.3))])
    }

    fn code(r: Result<MechModel, MechError>) -> (String, String) {
        let e = r.unwrap_err();
        (e.code.as_str().to_string(), e.to_string())
    }

    #[test]
    fn every_item_is_typed_broadcast_and_located() {
        let s = scene(
            linear(),
            vec![
                el("fixedConstraint", 10, &[("indices", Value::ListI(vec![0, 1, 2]))]),
                el(
                    "displacementConstraint",
                    11,
                    &[("indices", Value::ListI(vec![5, 6])), ("displacement", Value::ListF(vec![0.0, 0.0, 1.5]))],
                ),
                el("surfacePressure", 12, &[("indices", Value::ListI(vec![3, 4])), ("pressure", Value::Float(2.0))]),
                el(
                    "springMeshToFixed",
                    13,
                    &[
                        ("stiffness", Value::Float(10.0)),
                        ("movingPoints", Value::ListF(vec![1.0, 0.0, 0.0, 2.0, 0.0, 0.0])),
                        ("fixedPoints", Value::ListF(vec![1.0, 0.0, -1.0])),
                    ],
                ),
                el("mvGeometryConstraint", 14, &[("mvGeometry", Value::ListF(vec![1.0, 2.0, 3.0, 14.0]))]),
            ],
        );
        let m = MechModel::from_scene(&s, &env("Newmark")).unwrap();
        assert_eq!(m.schema_version, SCHEMA_VERSION);
        let o = &m.objects[0];
        assert_eq!(o.mesh.kind, ElementKind::LinearTet);
        assert_eq!(o.regions[0].material, Material::LinearElastic { young: 3000.0, poisson: 0.3 });
        assert_eq!(o.regions[0].density, Some(1e-6));
        let g = &o.groups[0];
        assert_eq!(g.constraints[0].value, Constraint::Fixed { nodes: vec![0, 1, 2] });
        assert_eq!(
            g.constraints[1].value,
            Constraint::Displacement { nodes: vec![5, 6], values: vec![[0.0, 0.0, 1.5]; 2] }
        );
        assert_eq!((g.constraints[1].loc.line, g.constraints[1].loc.column), (11, 7));
        assert_eq!(g.loads[0].value, Load::SurfacePressure { facets: vec![3, 4], pressure: vec![2.0, 2.0] });
        assert_eq!(g.cables.len(), 2);
        assert_eq!((g.cables[1].value.moving, g.cables[1].value.anchor), ([2.0, 0.0, 0.0], [1.0, 0.0, -1.0]));
        assert!(!g.cables[0].value.tension_only);
        assert_eq!(g.contacts[0].value, Contact::MvGeometry { center: [1.0, 2.0, 3.0], radius: 14.0 });
        assert_eq!(m.solver.time_integration, TimeIntegration::Newmark);
        assert_eq!(
            (m.solver.linear_solver.as_str(), m.solver.preconditioner.as_str()),
            ("iterativeCG", "SGAUSS_SEIDEL")
        );
        assert_eq!(m.solver.chordae_pull_strength, crate::mvr::CHORDAE_PULL_STRENGTH);
        assert_eq!(m.steps[0].gravity, [0.0, 0.0, -9.81]);
        assert!((m.steps[0].duration() - 0.5).abs() < 1e-15);
        assert_eq!(o.outputs[0].kind, OutputKind::Displacement);
        // Index ranges are checked against a mesh, at the element that holds the bad index.
        assert!(o.check_ranges(7, 5).is_ok());
        let e = o.check_ranges(6, 5).unwrap_err();
        assert_eq!((e.code.as_str(), e.loc.line), ("E712", 11));
        let e = o.check_ranges(7, 4).unwrap_err();
        assert_eq!((e.code.as_str(), e.loc.line), ("E712", 12));
        // The extension attribute is read when asked for, with a located error.
        let e = m.solver.extension_f64("hf3_ChordaePullStrength").unwrap_err();
        assert_eq!((e.code.as_str(), e.loc.line), ("E713", 30));
        assert_eq!(m.solver.extension_f64("absent"), Ok(None));
        // JSON: versioned, typed tags.
        let j: serde_json::Value = serde_json::from_str(&m.to_json()).unwrap();
        assert_eq!(j["schema_version"], 1);
        assert_eq!(j["objects"][0]["regions"][0]["material"]["law"], "linearElastic");
        assert_eq!(j["objects"][0]["groups"][0]["constraints"][1]["kind"], "displacement");
        assert_eq!(j["objects"][0]["groups"][0]["constraints"][1]["loc"]["line"], 11);
        assert_eq!(j["solver"]["time_integration"], "newmark");
    }

    #[test]
    fn bad_values_are_coded_errors_at_their_element() {
        let fixed = |v: Value| scene(linear(), vec![el("fixedConstraint", 10, &[("indices", v)])]);
        // A fractional index is refused, not truncated (the old HiFlow3 path wrote node 2 for 2.5).
        let (c, m) = code(MechModel::from_scene(&fixed(Value::ListF(vec![1.0, 2.5])), &env("Newmark")));
        assert_eq!(c, "E705");
        assert!(m.starts_with("beam.msml.xml:10:7: <fixedConstraint>"), "{m}");
        assert_eq!(code(MechModel::from_scene(&fixed(Value::ListI(vec![-1])), &env("Newmark"))).0, "E705");
        assert_eq!(code(MechModel::from_scene(&fixed(Value::Str("a".into())), &env("Newmark"))).0, "E702");
        let s = scene(linear(), vec![el("fixedConstraint", 10, &[])]);
        assert_eq!(code(MechModel::from_scene(&s, &env("Newmark"))).0, "E701");
        let disp = |d: Vec<f64>| {
            scene(
                linear(),
                vec![el(
                    "displacementConstraint",
                    10,
                    &[("indices", Value::ListI(vec![1, 2, 3])), ("displacement", Value::ListF(d))],
                )],
            )
        };
        assert_eq!(code(MechModel::from_scene(&disp(vec![1.0; 4]), &env("Newmark"))).0, "E703");
        assert_eq!(code(MechModel::from_scene(&disp(vec![1.0; 6]), &env("Newmark"))).0, "E704");
        assert!(MechModel::from_scene(&disp(vec![1.0; 9]), &env("Newmark")).is_ok());
        let bad_nu = el(
            "linearElasticMaterial",
            4,
            &[("youngModulus", Value::Float(3000.0)), ("poissonRatio", Value::Float(0.5))],
        );
        assert_eq!(code(MechModel::from_scene(&scene(bad_nu, vec![]), &env("Newmark"))).0, "E706");
        let mut two = scene(linear(), vec![]);
        two.objects[0].regions[0].elements.push(linear());
        assert_eq!(code(MechModel::from_scene(&two, &env("Newmark"))).0, "E707");
        let mut none = scene(linear(), vec![]);
        none.objects[0].regions[0].elements.remove(0);
        let (c, m) = code(MechModel::from_scene(&none, &env("Newmark")));
        assert_eq!(c, "E707");
        assert!(m.starts_with("beam.msml.xml:3:7"), "{m}");
        let s = scene(linear(), vec![el("shapeMatchingConstraint", 10, &[])]);
        assert_eq!(code(MechModel::from_scene(&s, &env("Newmark"))).0, "E708");
        let mut nomesh = scene(linear(), vec![]);
        nomesh.objects[0].mesh.as_mut().unwrap().mesh = Value::Str("x".into());
        assert_eq!(code(MechModel::from_scene(&nomesh, &env("Newmark"))).0, "E709");
        assert_eq!(code(MechModel::from_scene(&scene(linear(), vec![]), &env("NewmarkShapeMatching"))).0, "E710");
        let s = scene(linear(), vec![el("mvGeometryConstraint", 10, &[("mvGeometry", Value::ListF(vec![1.0; 3]))])]);
        assert_eq!(code(MechModel::from_scene(&s, &env("Newmark"))).0, "E711");
    }

    #[test]
    fn time_integrations_and_the_corotated_law() {
        for (v, t) in [
            ("static", TimeIntegration::Static),
            ("quasiStatic", TimeIntegration::QuasiStatic),
            ("ImplicitEuler", TimeIntegration::DynamicImplicitEuler),
            ("dynamicImplicitNewmark", TimeIntegration::Newmark),
        ] {
            assert_eq!(TimeIntegration::parse(v), Some(t), "{v}");
        }
        let law = el(
            "corotatedElasticMaterial",
            4,
            &[("youngModulus", Value::Float(2350.0)), ("poissonRatio", Value::Float(0.45))],
        );
        let m = MechModel::from_scene(&scene(law, vec![]), &env("dynamicImplicitEuler")).unwrap();
        let mat = m.objects[0].regions[0].material;
        assert!(m.objects[0].is_nonlinear() && m.solver.time_integration.is_dynamic());
        // Lamé: λ = Eν/((1+ν)(1−2ν)), μ = E/(2(1+ν)); neo-Hooke C10 = μ/2, D1 = 2/K, K = E/(3(1−2ν)).
        let (lambda, mu) = mat.lame();
        assert!((mu - 2350.0 / 2.9).abs() < 1e-9 && (lambda - 2350.0 * 0.45 / (1.45 * 0.1)).abs() < 1e-9);
        let (c10, d1) = mat.neo_hooke_c10_d1();
        assert!((c10 - mu / 2.0).abs() < 1e-12 && (d1 - 2.0 / (2350.0 / 0.3)).abs() < 1e-15, "{c10} {d1}");
    }
}
