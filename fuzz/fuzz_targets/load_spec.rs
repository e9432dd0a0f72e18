//! Fuzzes the spec loader and the mechanics phases: any input gives a model or an error, never
//! a panic.
#![no_main]

use libfuzzer_sys::fuzz_target;
use ridegen::mechanics::Derivation;

fuzz_target!(|data: &[u8]| {
    let Ok(text) = std::str::from_utf8(data) else { return };
    if let Ok(spec) = ridegen::spec::from_str(std::path::Path::new("fuzz.toml"), text) {
        let _ = Derivation::from_spec(&spec);
    }
});
