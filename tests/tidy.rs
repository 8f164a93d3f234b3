//! Crate-graph rules as tests (reads the manifests only): operator crates do not depend on each other, msml-fem
//! depends on no MSML crate but the dependency-free code registry, and no workspace dependency is unused.

use std::collections::BTreeSet;
use std::path::Path;

const ROOT: &str = env!("CARGO_MANIFEST_DIR");

/// The operator crates: they exchange data only through the DAG (docs/ARCHITECTURE.md).
const OPERATOR_CRATES: &[&str] =
    &["msml-meshing", "msml-mvr", "msml-hiflow3", "msml-post", "msml-example-op", "msml-generic"];

/// The dependency names of one `[section]` of a Cargo.toml (`name.workspace = true` or `name = …` lines).
fn section_deps(toml: &str, section: &str) -> BTreeSet<String> {
    let mut out = BTreeSet::new();
    let mut inside = false;
    for line in toml.lines() {
        let l = line.trim();
        if l.starts_with('[') {
            inside = l == format!("[{section}]");
            continue;
        }
        if inside && !l.is_empty() && !l.starts_with('#') {
            let name = l.split(['=', '.', ' ']).next().unwrap_or("").trim();
            if !name.is_empty() {
                out.insert(name.to_string());
            }
        }
    }
    out
}

fn manifest(krate: &str) -> String {
    std::fs::read_to_string(Path::new(ROOT).join("crates").join(krate).join("Cargo.toml")).unwrap()
}

fn members() -> Vec<String> {
    let mut v: Vec<String> = std::fs::read_dir(Path::new(ROOT).join("crates"))
        .unwrap()
        .flatten()
        .filter(|e| e.path().join("Cargo.toml").is_file())
        .map(|e| e.file_name().to_string_lossy().into_owned())
        .collect();
    v.sort();
    v
}

#[test]
fn operator_crates_do_not_depend_on_each_other() {
    for c in OPERATOR_CRATES {
        let toml = manifest(c);
        // [dev-dependencies] may (msml-hiflow3's tests build inputs with msml-mvr, msml-post's run the solver).
        let deps = section_deps(&toml, "dependencies");
        for other in OPERATOR_CRATES.iter().filter(|o| *o != c) {
            assert!(!deps.contains(*other), "{c} depends on operator crate {other}");
        }
    }
}

#[test]
fn msml_fem_knows_no_msml_crate_but_the_code_registry() {
    let deps = section_deps(&manifest("msml-fem"), "dependencies");
    let msml: Vec<_> = deps.iter().filter(|d| d.starts_with("msml-") && *d != "msml-diag").collect();
    assert!(msml.is_empty(), "msml-fem depends on {msml:?}");
    assert!(section_deps(&manifest("msml-diag"), "dependencies").is_empty(), "msml-diag must stay dependency-free");
}

#[test]
fn every_workspace_dependency_is_used() {
    let root = std::fs::read_to_string(Path::new(ROOT).join("Cargo.toml")).unwrap();
    let mut used = BTreeSet::new();
    for s in ["dependencies", "dev-dependencies", "build-dependencies"] {
        used.extend(section_deps(&root, s));
        for m in members() {
            used.extend(section_deps(&manifest(&m), s));
        }
    }
    let unused: Vec<_> =
        section_deps(&root, "workspace.dependencies").into_iter().filter(|d| !used.contains(d)).collect();
    assert!(unused.is_empty(), "[workspace.dependencies] nobody uses: {unused:?}");
}

#[test]
fn the_binary_uses_every_msml_crate_it_depends_on() {
    let root = std::fs::read_to_string(Path::new(ROOT).join("Cargo.toml")).unwrap();
    let mut src = String::new();
    for e in std::fs::read_dir(Path::new(ROOT).join("src")).unwrap().flatten() {
        let p = e.path();
        let files: Vec<_> =
            if p.is_dir() { std::fs::read_dir(&p).unwrap().flatten().map(|e| e.path()).collect() } else { vec![p] };
        for f in files.into_iter().filter(|f| f.extension().is_some_and(|x| x == "rs")) {
            src.push_str(&std::fs::read_to_string(f).unwrap());
        }
    }
    for d in section_deps(&root, "dependencies").into_iter().filter(|d| d.starts_with("msml-")) {
        let ident = d.replace('-', "_");
        assert!(src.contains(&format!("{ident}::")) || src.contains(&format!("use {ident}")), "src/ never uses {d}");
    }
}
