//! Fuzz target: the JSON model loader and the label sidecar parser never
//! panic, and a valid model survives write → parse unchanged.
#![no_main]

use libfuzzer_sys::fuzz_target;
use pomcheck::model::memory::MemoryLimit;
use pomcheck::model::{json, labels};

fuzz_target!(|data: &[u8]| {
    let Ok(text) = std::str::from_utf8(data) else {
        return;
    };
    let _ = labels::parse_sidecar(text);
    if let Ok(mut m) = json::parse_with(text, MemoryLimit { bytes: 64 << 20 }) {
        if pomcheck::model::validate(&m).is_ok() {
            let back = json::parse(&json::write(&m)).expect("written models parse");
            assert!(back == m, "write → parse changed a model");
            if let Ok(spec) = labels::parse_flag("fuzz=0") {
                let _ = labels::apply(&mut m, &spec);
            }
        }
    }
});
