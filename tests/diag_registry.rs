//! The diagnostic code registry (`msml-diag`) against the sources: every code literal any crate (or test, or doc)
//! names is registered, every registered code is emitted somewhere, no error text repeats its code, and
//! `msml explain` prints the registry.

use std::collections::{BTreeMap, BTreeSet};
use std::path::{Path, PathBuf};
use std::process::Command;

const ROOT: &str = env!("CARGO_MANIFEST_DIR");

/// Files to scan: Rust sources and tests of every crate and of the binary, the docs, and the `tests/broken` names.
fn files() -> Vec<PathBuf> {
    fn walk(dir: &Path, out: &mut Vec<PathBuf>) {
        let Ok(rd) = std::fs::read_dir(dir) else { return };
        let mut entries: Vec<_> = rd.flatten().map(|e| e.path()).collect();
        entries.sort();
        for p in entries {
            if p.is_dir() {
                walk(&p, out);
            } else if p.extension().is_some_and(|e| e == "rs" || e == "md") {
                out.push(p);
            }
        }
    }
    let root = Path::new(ROOT);
    let mut out = Vec::new();
    for d in ["src", "tests", "docs", "crates"] {
        walk(&root.join(d), &mut out);
    }
    // The registry crate defines the codes (and its tests name unregistered ones on purpose), as does this file.
    out.retain(|p| !p.starts_with(root.join("crates/msml-diag")) && !p.ends_with("tests/diag_registry.rs"));
    out
}

/// Code-shaped tokens (`E063`, `W030`, `FEM007`, `Q101`) with word boundaries, and their line numbers.
fn tokens(text: &str) -> Vec<(String, usize)> {
    let b = text.as_bytes();
    let mut out = Vec::new();
    let mut line = 1;
    let mut i = 0;
    while i < b.len() {
        if b[i] == b'\n' {
            line += 1;
        }
        let boundary = i == 0 || !(b[i - 1].is_ascii_alphanumeric() || b[i - 1] == b'_');
        if boundary {
            for prefix in ["FEM", "E", "W", "Q"] {
                let p = prefix.as_bytes();
                let n = p.len();
                if b[i..].starts_with(p)
                    && i + n + 3 <= b.len()
                    && b[i + n..i + n + 3].iter().all(u8::is_ascii_digit)
                    && b.get(i + n + 3).is_none_or(|c| !(c.is_ascii_alphanumeric() || *c == b'_'))
                {
                    out.push((String::from_utf8_lossy(&b[i..i + n + 3]).into_owned(), line));
                    break;
                }
            }
        }
        i += 1;
    }
    out
}

fn registered() -> BTreeSet<&'static str> {
    msml_diag::REGISTRY.iter().map(|e| e.code.as_str()).collect()
}

#[test]
fn every_code_in_the_sources_is_registered_and_every_registered_code_is_used() {
    let reg = registered();
    let mut unknown = Vec::new();
    let mut used_in_code: BTreeSet<String> = BTreeSet::new();
    for f in files() {
        let text = std::fs::read_to_string(&f).unwrap();
        let rel = f.strip_prefix(ROOT).unwrap().display().to_string();
        let is_src = rel.ends_with(".rs") && rel.contains("src/") && !rel.ends_with("tests.rs");
        for (t, line) in tokens(&text) {
            if !reg.contains(t.as_str()) {
                unknown.push(format!("{rel}:{line}: {t}"));
            } else if is_src {
                used_in_code.insert(t);
            }
        }
    }
    // `tests/broken/eNNN_*.msml.xml`: the file name states the code the check must report.
    for e in std::fs::read_dir(Path::new(ROOT).join("tests/broken")).unwrap().flatten() {
        let name = e.file_name().to_string_lossy().to_uppercase();
        if let Some((t, _)) = tokens(&name).first() {
            if !reg.contains(t.as_str()) {
                unknown.push(format!("tests/broken/{}: {t}", e.file_name().to_string_lossy()));
            }
        }
    }
    assert!(unknown.is_empty(), "codes not in crates/msml-diag/src/registry.rs:\n{}", unknown.join("\n"));
    let unused: Vec<_> = reg.iter().filter(|c| !used_in_code.contains(**c)).collect();
    assert!(unused.is_empty(), "registered codes no source emits: {unused:?}");
}

#[test]
fn the_scan_finds_codes_and_nothing_else() {
    let t: Vec<String> =
        tokens("E063 xE064 E0651 \"W030\" FEM007: Q101 codes::E534,").into_iter().map(|t| t.0).collect();
    assert_eq!(t, ["E063", "W030", "FEM007", "Q101", "E534"]);
}

#[test]
fn error_texts_do_not_repeat_their_code() {
    // The code is data (`Coded::code`, `OperatorError::Domain { code }`); renderers put it in front of the text.
    // msml-fem keeps its `FEM0xx` prefixes for now (branch fem-nl edits that file; see docs/ARCHITECTURE.md).
    let mut bad = Vec::new();
    for f in files() {
        let rel = f.strip_prefix(ROOT).unwrap().display().to_string();
        if !rel.ends_with(".rs") || rel.starts_with("crates/msml-fem/") {
            continue;
        }
        let text = std::fs::read_to_string(&f).unwrap();
        for (n, l) in text.lines().enumerate() {
            let l = l.trim_start();
            if l.starts_with("#[error(\"") && !tokens(l).is_empty() {
                bad.push(format!("{rel}:{}: {l}", n + 1));
            }
        }
    }
    assert!(bad.is_empty(), "error texts that repeat a code:\n{}", bad.join("\n"));
}

#[test]
fn explain_list_json_lists_every_code_once() {
    let out =
        Command::new(env!("CARGO_BIN_EXE_msml")).args(["explain", "--list", "--format", "json"]).output().unwrap();
    assert!(out.status.success());
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    let mut seen = BTreeMap::new();
    for c in v["codes"].as_array().unwrap() {
        let code = c["code"].as_str().unwrap().to_string();
        assert!(!c["summary"].as_str().unwrap().is_empty(), "{code}");
        *seen.entry(code).or_insert(0) += 1;
    }
    assert!(seen.values().all(|&n| n == 1), "listed twice: {seen:?}");
    let listed: BTreeSet<&str> = seen.keys().map(String::as_str).collect();
    assert_eq!(listed, registered());
    // The formerly clashing blocks now each belong to one crate.
    for (code, owner) in
        [("E401", "msml-meshing"), ("E431", "msml-meshing"), ("E451", "msml-post"), ("E501", "msml-mvr")]
    {
        assert_eq!(msml_diag::Code::lookup(code).unwrap().info().owner, owner);
    }
    assert_eq!(msml_diag::Code::lookup("E571").unwrap().info().owner, "msml-hiflow3");
}

#[test]
fn explain_prints_the_explanation_and_refuses_unknown_codes() {
    let out = Command::new(env!("CARGO_BIN_EXE_msml")).args(["explain", "e051"]).output().unwrap();
    assert!(out.status.success());
    let text = String::from_utf8(out.stdout).unwrap();
    assert!(text.starts_with("E051: output path escapes the output folder\n"), "{text}");
    assert!(text.contains("relative") && text.contains("msml-core"), "{text}");
    let out = Command::new(env!("CARGO_BIN_EXE_msml")).args(["explain", "E000"]).output().unwrap();
    assert_eq!(out.status.code(), Some(64));
    assert!(String::from_utf8_lossy(&out.stderr).contains("not a registered code"));
}
