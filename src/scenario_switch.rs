//! `--set scenario=closure|legacy`: the documented switch (issue 12) that runs the valve-closure scenario on a
//! workflow file written for the small-strain HiFlow3 chain — the original
//! `mitralvalvePreprocessingPipeline.msml.xml` — without editing it.
//!
//! `scenario` is a reserved variable name: when the file does not declare a variable of that name, the value
//! selects what runs. `legacy` (the default, also when `--set scenario` is absent) is the file's own workflow,
//! unchanged: the same plan, so the same HiFlow3 export key for key. `closure` runs the closure chain of
//! `scenes/mvr_p0067_closure.msml.xml` (embedded at build time) on the file's own MVR inputs: its
//! `input_mv_surf_mesh` (the annotated segmentation) and `input_mv_ring` (the ring), with their values as
//! written in the file (relative paths resolve from the file's folder) or as `--set` gives them. The derived
//! workflow is checked as `<stem>.closure.msml.xml` beside the file (a name in messages and the default output
//! folder `out_<stem>.closure`; nothing is written there). A file that declares its own `scenario` variable keeps
//! it: the switch is off.

use std::path::{Path, PathBuf};

use msml_core::{CheckOptions, CheckOutcome};

/// The reserved variable.
pub const VAR: &str = "scenario";

/// The closure chain run by `scenario=closure`.
const CLOSURE_TEMPLATE: &str = include_str!("../scenes/mvr_p0067_closure.msml.xml");

/// The MVR input variables the closure chain takes from the file.
pub const INPUTS: [&str; 2] = ["input_mv_surf_mesh", "input_mv_ring"];

/// A checked workflow after the switch: the outcome and the file name it stands for (the original, or the derived
/// `<stem>.closure.msml.xml`).
#[derive(Debug)]
pub struct Switched {
    /// The check's outcome.
    pub outcome: CheckOutcome,
    /// The workflow file as named in messages and in the default output folder.
    pub file: PathBuf,
}

/// The derived file name `<stem>.closure.msml.xml` beside `file`.
pub fn closure_file(file: &Path) -> PathBuf {
    let name = file.file_name().map(|s| s.to_string_lossy().into_owned()).unwrap_or_default();
    let stem = name.strip_suffix(".msml.xml").or_else(|| name.strip_suffix(".xml")).unwrap_or(&name);
    file.with_file_name(format!("{stem}.closure.msml.xml"))
}

fn xml_escape(s: &str) -> String {
    s.replace('&', "&amp;").replace('<', "&lt;").replace('>', "&gt;").replace('"', "&quot;")
}

/// The closure workflow with the template's input values replaced by `values` (name → value).
pub fn closure_text(values: &[(&str, String)]) -> String {
    let mut text = CLOSURE_TEMPLATE.to_string();
    for (name, value) in values {
        let key = format!("<var name=\"{name}\" value=\"");
        if let Some(i) = text.find(&key) {
            let start = i + key.len();
            let end = start + text[start..].find('"').unwrap_or(0);
            text.replace_range(start..end, &xml_escape(value));
        }
    }
    text
}

/// [`msml_core::check`] with the switch applied. `Err(message)` for a `scenario` value that is not `legacy` or
/// `closure`, or `closure` on a file without the MVR inputs (a usage error: exit 64).
pub fn check(mut opts: CheckOptions) -> Result<Switched, String> {
    let Some(value) = opts.sets.iter().rev().find(|(k, _)| k == VAR).map(|(_, v)| v.clone()) else {
        let file = opts.file.clone();
        return Ok(Switched { outcome: msml_core::check(&opts), file });
    };
    let mut diags = Vec::new();
    let model = msml_core::model::read_file(&opts.file, &mut diags);
    // The file's own `scenario` variable, or a file that does not parse (the check says why): no switch.
    if model.as_ref().is_none_or(|m| m.variables.iter().any(|v| v.name == VAR)) {
        let file = opts.file.clone();
        return Ok(Switched { outcome: msml_core::check(&opts), file });
    }
    let model = model.expect("parsed");
    opts.sets.retain(|(k, _)| k != VAR);
    match value.as_str() {
        "legacy" => {
            let file = opts.file.clone();
            Ok(Switched { outcome: msml_core::check(&opts), file })
        }
        "closure" => {
            let mut values = Vec::new();
            for name in INPUTS {
                let v = model.variables.iter().find(|v| v.name == name).ok_or_else(|| {
                    format!(
                        "--set {VAR}=closure runs the closure chain on the file's MVR inputs, but {} declares no \
                         variable `{name}` (it needs {} and {})",
                        opts.file.display(),
                        INPUTS[0],
                        INPUTS[1]
                    )
                })?;
                values.push((name, v.value.as_ref().map(|a| a.value.clone()).unwrap_or_default()));
            }
            let (alphabet, mut alphabet_diags) = msml_core::load_alphabet(&opts.alphabet_dirs, &opts.embedded_alphabet);
            let file = closure_file(&opts.file);
            opts.file = file.clone();
            let mut outcome = msml_core::check_text(&alphabet, &opts, &closure_text(&values));
            alphabet_diags.append(&mut outcome.diagnostics);
            outcome.diagnostics = alphabet_diags;
            if outcome.diagnostics.iter().any(|d| d.is_error()) {
                outcome.plan = None;
            }
            Ok(Switched { outcome, file })
        }
        other => Err(format!(
            "--set {VAR}={other}: expected `legacy` (the file's own workflow) or `closure` (the valve-closure \
             chain on the file's {} and {})",
            INPUTS[0], INPUTS[1]
        )),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn derived_name_and_text() {
        assert_eq!(
            closure_file(Path::new("/d/mitralvalvePreprocessingPipeline.msml.xml")),
            PathBuf::from("/d/mitralvalvePreprocessingPipeline.closure.msml.xml")
        );
        let t = closure_text(&[("input_mv_surf_mesh", "../data/a&b.vtp".into()), ("input_mv_ring", "r.vtp".into())]);
        assert!(t.contains("<var name=\"input_mv_surf_mesh\" value=\"../data/a&amp;b.vtp\""), "{t}");
        assert!(t.contains("<var name=\"input_mv_ring\" value=\"r.vtp\""));
        assert!(t.contains("<MitralClosure ") && !t.contains("P0067/segmentation.vtp"));
    }
}
