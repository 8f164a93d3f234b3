//! The parsed `.msml.xml` file (docs §1): variables, scene, workflow, environment, every item located.
//!
//! This layer checks structure only (allowed tags and attributes, required attributes); names, references, types
//! and values are checked when linking ([`crate::check`]).

use std::path::{Path, PathBuf};

use crate::alphabet::{check_attrs, required_attr, unexpected};
use crate::diag::Diagnostic;
use crate::plan::Span;
use crate::xml::{self, XmlAttr, XmlElement};

/// `<var name value physical logical role/>`.
#[derive(Debug, Clone, PartialEq)]
pub struct VarDecl {
    /// Variable name.
    pub name: String,
    /// `value` attribute.
    pub value: Option<XmlAttr>,
    /// `physical` attribute.
    pub physical: Option<XmlAttr>,
    /// `logical` attribute.
    pub logical: Option<XmlAttr>,
    /// `role` attribute.
    pub role: Option<String>,
    /// Location of `<var>`.
    pub span: Span,
}

/// A workflow task: `<Operator id=".." slot=".."/>`.
#[derive(Debug, Clone, PartialEq)]
pub struct TaskDecl {
    /// Operator tag.
    pub operator: String,
    /// Task id.
    pub id: String,
    /// Location of the `id` value.
    pub id_span: Span,
    /// Binding attributes (everything but `id`), in file order.
    pub attrs: Vec<XmlAttr>,
    /// Location of the tag.
    pub span: Span,
}

/// A scene element instance (material, constraint or output element).
#[derive(Debug, Clone, PartialEq)]
pub struct ElementDecl {
    /// Tag.
    pub tag: String,
    /// Explicit `id` attribute.
    pub id: Option<XmlAttr>,
    /// Parameter attributes (everything but `id`).
    pub attrs: Vec<XmlAttr>,
    /// Location.
    pub span: Span,
}

/// `<mesh><linearTet id mesh/></mesh>`.
#[derive(Debug, Clone, PartialEq)]
pub struct MeshDecl {
    /// Mesh kind tag.
    pub kind: String,
    /// Mesh id.
    pub id: String,
    /// `mesh` (or the paper's `meshId`) attribute.
    pub mesh: XmlAttr,
    /// Location.
    pub span: Span,
}

/// `<indexgroup id indices/>`.
#[derive(Debug, Clone, PartialEq)]
pub struct GroupDecl {
    /// `nodes`, `elements` or `surfaces`.
    pub set_kind: String,
    /// Group id.
    pub id: String,
    /// Indices.
    pub indices: XmlAttr,
    /// Location.
    pub span: Span,
}

/// `<region id indices>`.
#[derive(Debug, Clone, PartialEq)]
pub struct RegionDecl {
    /// Region id.
    pub id: String,
    /// `indices`.
    pub indices: Option<XmlAttr>,
    /// Material elements.
    pub elements: Vec<ElementDecl>,
    /// Location.
    pub span: Span,
}

/// `<constraint name forStep>`.
#[derive(Debug, Clone, PartialEq)]
pub struct ConstraintDecl {
    /// Group name.
    pub name: String,
    /// `forStep`.
    pub for_step: Option<XmlAttr>,
    /// Constraint elements.
    pub elements: Vec<ElementDecl>,
    /// Location.
    pub span: Span,
}

/// `<contactsurface id surface exportFile/>` (SOFA only; kept for the feature check).
#[derive(Debug, Clone, PartialEq)]
pub struct ContactDecl {
    /// Id.
    pub id: String,
    /// Location.
    pub span: Span,
}

/// `<object id>`.
#[derive(Debug, Clone, PartialEq)]
pub struct ObjectDecl {
    /// Object id.
    pub id: String,
    /// Mesh.
    pub mesh: Option<MeshDecl>,
    /// Index groups.
    pub sets: Vec<GroupDecl>,
    /// Material regions.
    pub regions: Vec<RegionDecl>,
    /// Constraint groups.
    pub constraints: Vec<ConstraintDecl>,
    /// Output requests.
    pub outputs: Vec<ElementDecl>,
    /// Contact surfaces.
    pub contacts: Vec<ContactDecl>,
    /// Location.
    pub span: Span,
}

/// `<environment>`: kept as located XML, interpreted by the check (typed defaults, numbers, enums).
#[derive(Debug, Clone, PartialEq)]
pub struct EnvDecl {
    /// `<solver>`.
    pub solver: Option<XmlElement>,
    /// `<step>` elements in file order.
    pub steps: Vec<XmlElement>,
    /// Location.
    pub span: Span,
}

/// A whole `.msml.xml` file.
#[derive(Debug, Clone, PartialEq)]
pub struct MsmlFile {
    /// The file.
    pub path: PathBuf,
    /// Its folder (absolute when the path was).
    pub base_dir: PathBuf,
    /// Variables.
    pub variables: Vec<VarDecl>,
    /// Scene objects (`None` when there is no `<scene>`).
    pub scene: Option<Vec<ObjectDecl>>,
    /// Tasks in file order.
    pub workflow: Vec<TaskDecl>,
    /// Environment.
    pub environment: Option<EnvDecl>,
    /// Location of the root.
    pub span: Span,
}

/// Read and parse a file; `None` when it cannot be read or is not well-formed XML (diagnostics say why).
pub fn read_file(path: &Path, diags: &mut Vec<Diagnostic>) -> Option<MsmlFile> {
    let text = match std::fs::read(path) {
        Ok(b) => match String::from_utf8(b) {
            Ok(s) => s,
            Err(e) => {
                let off = e.utf8_error().valid_up_to();
                let s = String::from_utf8_lossy(&e.into_bytes()[..off]).into_owned();
                let sp = xml::LineIndex::new(path, &s).span(off);
                diags.push(Diagnostic::error("E001", Some(sp), "file is not valid UTF-8"));
                return None;
            }
        },
        Err(e) => {
            diags.push(Diagnostic::error("E001", None, format!("cannot read `{}`: {e}", path.display())));
            return None;
        }
    };
    parse_text(path, &text, diags)
}

/// Parse the text of a `.msml.xml` file.
pub fn parse_text(path: &Path, text: &str, diags: &mut Vec<Diagnostic>) -> Option<MsmlFile> {
    let root = match xml::parse(path, text) {
        Ok(r) => r,
        Err(d) => {
            diags.push(d);
            return None;
        }
    };
    if root.local() != "msml" {
        diags.push(
            Diagnostic::error("E002", Some(root.span.clone()), format!("root element is `<{}>`", root.name))
                .with_help("an MSML file starts with `<msml:msml xmlns:msml=\"http://sfb125.de/msml\">`"),
        );
        return None;
    }
    check_attrs(&root, &[], diags);
    let base_dir = path.parent().map(Path::to_path_buf).unwrap_or_default();
    let mut f = MsmlFile {
        path: path.to_path_buf(),
        base_dir,
        variables: Vec::new(),
        scene: None,
        workflow: Vec::new(),
        environment: None,
        span: root.span.clone(),
    };
    let mut seen: Vec<(&str, &Span)> = Vec::new();
    for c in &root.children {
        let section = c.local();
        if let Some((_, prev)) = seen.iter().find(|(n, _)| *n == section) {
            diags.push(
                Diagnostic::error("E002", Some(c.span.clone()), format!("second `<{section}>` section"))
                    .with_help(format!("the first one is at {}:{}; merge them", prev.line, prev.column)),
            );
            continue;
        }
        match section {
            "variables" => f.variables = parse_variables(c, diags),
            "scene" => f.scene = Some(parse_scene(c, diags)),
            "workflow" => f.workflow = parse_workflow(c, diags),
            "environment" => f.environment = Some(parse_environment(c, diags)),
            _ => {
                diags.push(unexpected(c, "`<msml:msml>`", &["variables", "scene", "workflow", "environment"]));
                continue;
            }
        }
        seen.push((section, &c.span));
    }
    Some(f)
}

fn no_children(el: &XmlElement, diags: &mut Vec<Diagnostic>) {
    for c in &el.children {
        diags.push(unexpected(c, &format!("`<{}>`", el.name), &[]));
    }
}

fn parse_variables(el: &XmlElement, diags: &mut Vec<Diagnostic>) -> Vec<VarDecl> {
    check_attrs(el, &[], diags);
    let mut out = Vec::new();
    for v in &el.children {
        if v.name != "var" {
            let mut d = unexpected(v, "`<variables>`", &["var"]);
            if v.name == "file" {
                d = d.with_help("write a file variable as `<var name=\"..\" value=\"path\" physical=\"vtk\"/>`");
            }
            diags.push(d);
            continue;
        }
        check_attrs(v, &["name", "value", "physical", "logical", "role"], diags);
        no_children(v, diags);
        let Some(name) = required_attr(v, "name", diags) else { continue };
        if let Some(r) = v.attr("role") {
            if !["input", "output", "param", "fix"].contains(&r.value.as_str()) {
                diags.push(
                    Diagnostic::error(
                        "E031",
                        Some(r.value_span.clone()),
                        format!("unknown variable role `{}`", r.value),
                    )
                    .with_help("valid roles: `input`, `output`, `param`, `fix`"),
                );
            }
        }
        out.push(VarDecl {
            name: name.value.clone(),
            value: v.attr("value").cloned(),
            physical: v.attr("physical").cloned(),
            logical: v.attr("logical").cloned(),
            role: v.attr("role").map(|a| a.value.clone()),
            span: v.span.clone(),
        });
    }
    out
}

fn parse_workflow(el: &XmlElement, diags: &mut Vec<Diagnostic>) -> Vec<TaskDecl> {
    check_attrs(el, &[], diags);
    let mut out = Vec::new();
    for t in &el.children {
        for nested in &t.children {
            diags.push(
                Diagnostic::error(
                    "E002",
                    Some(nested.span.clone()),
                    format!("nested element `<{}>` inside task `<{}>`", nested.name, t.name),
                )
                .with_help("write every task directly under `<workflow>` and connect them with `${id}` references"),
            );
        }
        let Some(id) = required_attr(t, "id", diags) else { continue };
        out.push(TaskDecl {
            operator: t.name.clone(),
            id: id.value.clone(),
            id_span: id.value_span.clone(),
            attrs: t.attrs.iter().filter(|a| a.name != "id" && !xml::is_xml_machinery(&a.name)).cloned().collect(),
            span: t.span.clone(),
        });
    }
    out
}

fn element_decl(e: &XmlElement, diags: &mut Vec<Diagnostic>) -> ElementDecl {
    no_children(e, diags);
    ElementDecl {
        tag: e.name.clone(),
        id: e.attr("id").cloned(),
        attrs: e.attrs.iter().filter(|a| a.name != "id").cloned().collect(),
        span: e.span.clone(),
    }
}

fn parse_scene(el: &XmlElement, diags: &mut Vec<Diagnostic>) -> Vec<ObjectDecl> {
    check_attrs(el, &[], diags);
    let mut out = Vec::new();
    for o in &el.children {
        if o.name != "object" {
            diags.push(unexpected(o, "`<scene>`", &["object"]));
            continue;
        }
        check_attrs(o, &["id"], diags);
        let Some(id) = required_attr(o, "id", diags) else { continue };
        let mut obj = ObjectDecl {
            id: id.value.clone(),
            mesh: None,
            sets: Vec::new(),
            regions: Vec::new(),
            constraints: Vec::new(),
            outputs: Vec::new(),
            contacts: Vec::new(),
            span: o.span.clone(),
        };
        for c in &o.children {
            match c.name.as_str() {
                "mesh" => {
                    check_attrs(c, &[], diags);
                    for (i, m) in c.children.iter().enumerate() {
                        if !["linearTet", "quadraticTet", "triangularTet"].contains(&m.name.as_str()) {
                            diags.push(unexpected(m, "`<mesh>`", &["linearTet", "quadraticTet", "triangularTet"]));
                            continue;
                        }
                        if i > 0 || obj.mesh.is_some() {
                            diags.push(Diagnostic::error(
                                "E002",
                                Some(m.span.clone()),
                                "an object has exactly one mesh",
                            ));
                            continue;
                        }
                        check_attrs(m, &["id", "mesh", "meshId"], diags);
                        no_children(m, diags);
                        let mid = required_attr(m, "id", diags);
                        let mesh = m.attr("mesh").or_else(|| m.attr("meshId"));
                        if mesh.is_none() {
                            diags.push(Diagnostic::error(
                                "E004",
                                Some(m.span.clone()),
                                format!("`<{}>` lacks the required attribute `mesh`", m.name),
                            ));
                        }
                        if let (Some(mid), Some(mesh)) = (mid, mesh) {
                            obj.mesh = Some(MeshDecl {
                                kind: m.name.clone(),
                                id: mid.value.clone(),
                                mesh: mesh.clone(),
                                span: m.span.clone(),
                            });
                        }
                    }
                }
                "sets" => {
                    check_attrs(c, &[], diags);
                    for k in &c.children {
                        if !["nodes", "elements", "surfaces"].contains(&k.name.as_str()) {
                            diags.push(unexpected(k, "`<sets>`", &["nodes", "elements", "surfaces"]));
                            continue;
                        }
                        check_attrs(k, &[], diags);
                        for g in &k.children {
                            if g.name != "indexgroup" {
                                diags.push(unexpected(g, &format!("`<{}>`", k.name), &["indexgroup"]));
                                continue;
                            }
                            check_attrs(g, &["id", "indices"], diags);
                            no_children(g, diags);
                            let gid = required_attr(g, "id", diags);
                            let ind = required_attr(g, "indices", diags);
                            if let (Some(gid), Some(ind)) = (gid, ind) {
                                obj.sets.push(GroupDecl {
                                    set_kind: k.name.clone(),
                                    id: gid.value.clone(),
                                    indices: ind.clone(),
                                    span: g.span.clone(),
                                });
                            }
                        }
                    }
                }
                "material" => {
                    check_attrs(c, &[], diags);
                    for r in &c.children {
                        if r.name != "region" {
                            diags.push(unexpected(r, "`<material>`", &["region"]));
                            continue;
                        }
                        check_attrs(r, &["id", "indices"], diags);
                        let Some(rid) = required_attr(r, "id", diags) else { continue };
                        obj.regions.push(RegionDecl {
                            id: rid.value.clone(),
                            indices: r.attr("indices").cloned(),
                            elements: r.children.iter().map(|e| element_decl(e, diags)).collect(),
                            span: r.span.clone(),
                        });
                    }
                }
                "constraints" => {
                    check_attrs(c, &[], diags);
                    for g in &c.children {
                        if g.name != "constraint" {
                            diags.push(unexpected(g, "`<constraints>`", &["constraint"]));
                            continue;
                        }
                        check_attrs(g, &["name", "forStep"], diags);
                        let Some(name) = required_attr(g, "name", diags) else { continue };
                        let for_step = required_attr(g, "forStep", diags).cloned();
                        obj.constraints.push(ConstraintDecl {
                            name: name.value.clone(),
                            for_step,
                            elements: g.children.iter().map(|e| element_decl(e, diags)).collect(),
                            span: g.span.clone(),
                        });
                    }
                }
                "output" => {
                    check_attrs(c, &[], diags);
                    for e in &c.children {
                        let d = element_decl(e, diags);
                        if d.id.is_none() {
                            diags.push(
                                Diagnostic::error(
                                    "E004",
                                    Some(e.span.clone()),
                                    format!("output element `<{}>` lacks the required attribute `id`", e.name),
                                )
                                .with_help("the id names the result series other tasks reference as `${id}`"),
                            );
                            continue;
                        }
                        obj.outputs.push(d);
                    }
                }
                "contactsurface" => {
                    check_attrs(c, &["id", "surface", "exportFile"], diags);
                    no_children(c, diags);
                    if let Some(cid) = required_attr(c, "id", diags) {
                        obj.contacts.push(ContactDecl { id: cid.value.clone(), span: c.span.clone() });
                    }
                }
                _ => diags.push(unexpected(
                    c,
                    "`<object>`",
                    &["mesh", "sets", "material", "constraints", "output", "contactsurface"],
                )),
            }
        }
        out.push(obj);
    }
    out
}

fn parse_environment(el: &XmlElement, diags: &mut Vec<Diagnostic>) -> EnvDecl {
    check_attrs(el, &[], diags);
    let mut env = EnvDecl { solver: None, steps: Vec::new(), span: el.span.clone() };
    for c in &el.children {
        match c.name.as_str() {
            "solver" => {
                no_children(c, diags);
                if env.solver.is_some() {
                    diags.push(Diagnostic::error("E002", Some(c.span.clone()), "second `<solver>` in `<environment>`"));
                } else {
                    env.solver = Some(c.clone());
                }
            }
            "simulation" => {
                check_attrs(c, &[], diags);
                for s in &c.children {
                    if s.name != "step" {
                        diags.push(unexpected(s, "`<simulation>`", &["step"]));
                        continue;
                    }
                    check_attrs(
                        s,
                        &["name", "dt", "iterations", "gravity", "visualizeSimResultsEvery1inXtimesteps"],
                        diags,
                    );
                    no_children(s, diags);
                    env.steps.push(s.clone());
                }
            }
            _ => diags.push(unexpected(c, "`<environment>`", &["solver", "simulation"])),
        }
    }
    env
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn shared_pipeline_parses() {
        let p = PathBuf::from(concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/../../../shared/msml-format/mitralvalvePreprocessingPipeline.msml.xml"
        ));
        let mut d = Vec::new();
        let f = read_file(&p, &mut d).unwrap();
        assert!(d.is_empty(), "{d:#?}");
        assert_eq!(f.variables.len(), 2);
        assert_eq!(f.workflow.len(), 7);
        assert_eq!(f.workflow[1].id, "aVoxelToContourOperator");
        assert_eq!(f.workflow[1].span.line, 78);
        let scene = f.scene.unwrap();
        assert_eq!(scene[0].regions[0].elements.len(), 3);
        assert_eq!(scene[0].constraints[0].elements.len(), 4);
        assert_eq!(scene[0].outputs[0].id.as_ref().unwrap().value, "mitralvalve_disp");
        assert_eq!(f.environment.unwrap().steps.len(), 1);
    }

    #[test]
    fn structure_errors() {
        let src = "<msml:msml>\n<variables><file name=\"a\" location=\"b\"/></variables>\n<workflow><Op id=\"x\"><Sub/></Op></workflow>\n<bogus/>\n</msml:msml>";
        let mut d = Vec::new();
        parse_text(Path::new("t.msml.xml"), src, &mut d).unwrap();
        let c: Vec<_> = d.iter().map(|d| (d.code, d.span.as_ref().unwrap().line)).collect();
        assert_eq!(c, vec![("E002", 2), ("E002", 3), ("E002", 4)]);
    }
}
