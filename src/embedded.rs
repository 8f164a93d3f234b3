//! The alphabet embedded at build time (every `alphabet/*.xml`, collected by `build.rs`).

include!(concat!(env!("OUT_DIR"), "/embedded_alphabet.rs"));

/// The embedded alphabet as owned `(file name, xml)` pairs, the form [`msml_core::CheckOptions`] takes.
pub fn embedded_alphabet() -> Vec<(String, String)> {
    EMBEDDED_ALPHABET.iter().map(|(n, x)| (n.to_string(), x.to_string())).collect()
}
