//! The alphabet embedded at build time (every `alphabet/*.xml`, collected by `build.rs`), plus the definitions the
//! linked operator crates carry in their registrations (operators defined in one place).

include!(concat!(env!("OUT_DIR"), "/embedded_alphabet.rs"));

/// The embedded alphabet as owned `(file name, xml)` pairs, the form [`msml_core::CheckOptions`] takes: the
/// `alphabet/` files and the registrations' own definitions (a name in both is `E016` when loaded).
pub fn embedded_alphabet() -> Vec<(String, String)> {
    let mut v: Vec<(String, String)> = EMBEDDED_ALPHABET.iter().map(|(n, x)| (n.to_string(), x.to_string())).collect();
    v.extend(msml_core::operator::registered_alphabet());
    v
}
