//! AVS UCD .inp reader (strict counts).
#![no_main]
use libfuzzer_sys::fuzz_target;
use msml_geom::io::{read_from_bytes, Format};

fuzz_target!(|data: &[u8]| {
    // Errors are fine; panics, aborts and hangs are bugs.
    let _ = read_from_bytes(data, Format::Inp);
});
