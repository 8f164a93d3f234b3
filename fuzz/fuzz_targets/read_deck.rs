//! Abaqus/CalculiX deck reader (`msml solve DECK.inp`): parse the keyword subset, then map a deck that reads onto
//! the nonlinear problem (sets, surfaces, materials, steps resolved) — everything before the solve.
#![no_main]
use std::path::Path;

use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    // Errors are fine; panics, aborts and hangs are bugs. The path is only used in messages (the subset has no
    // *INCLUDE, so nothing is read from disk).
    let text = String::from_utf8_lossy(data);
    let file = Path::new("fuzz.inp");
    if let Ok((deck, _warnings)) = msml_abaqus::parse_deck(&text, file) {
        let _ = msml_abaqus::build_problem(&deck, file);
    }
});
