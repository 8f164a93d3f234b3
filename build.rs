//! Embeds every `alphabet/*.xml` file into the binary (`EMBEDDED_ALPHABET` in `src/embedded.rs`). Operators defined
//! in one place (msml-example-op, msml-generic, …) carry their alphabet in their registration instead; the binary
//! adds those at run time (`msml_core::operator::registered_alphabet`).
use std::path::PathBuf;

fn main() {
    let root = PathBuf::from(std::env::var("CARGO_MANIFEST_DIR").expect("cargo sets CARGO_MANIFEST_DIR"));
    let mut files: Vec<PathBuf> = Vec::new();
    for dir in [root.join("alphabet")] {
        println!("cargo:rerun-if-changed={}", dir.display());
        if let Ok(rd) = std::fs::read_dir(&dir) {
            files.extend(
                rd.filter_map(|e| e.ok().map(|e| e.path())).filter(|p| p.extension().is_some_and(|e| e == "xml")),
            );
        }
    }
    files.sort_by(|a, b| a.file_name().cmp(&b.file_name()));
    let mut out = String::from("/// Every `alphabet/*.xml` file: (file name, contents), sorted by name.\npub static EMBEDDED_ALPHABET: &[(&str, &str)] = &[\n");
    for f in &files {
        println!("cargo:rerun-if-changed={}", f.display());
        let name = f.file_name().expect("file has a name").to_string_lossy();
        out.push_str(&format!("    ({:?}, include_str!({:?})),\n", name, f.display().to_string()));
    }
    out.push_str("];\n");
    let dest = PathBuf::from(std::env::var("OUT_DIR").expect("cargo sets OUT_DIR")).join("embedded_alphabet.rs");
    std::fs::write(dest, out).expect("write embedded_alphabet.rs");
}
