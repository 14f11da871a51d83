//! Fuzz target: the `.pomdp` parser and writer never panic, and a parsed
//! model that validates survives write → parse unchanged.
#![no_main]

use libfuzzer_sys::fuzz_target;
use pomcheck::model::cassandra::{self, ParseConfig};
use pomcheck::model::memory::MemoryLimit;

fuzz_target!(|data: &[u8]| {
    let Ok(text) = std::str::from_utf8(data) else {
        return;
    };
    // A small limit keeps `states: 100000` + `T: * uniform` inputs fast.
    let config = ParseConfig {
        memory_limit: MemoryLimit { bytes: 64 << 20 },
    };
    if let Ok(m) = cassandra::parse_with(text, &config) {
        if pomcheck::model::validate(&m).is_ok() {
            let back = cassandra::parse_with(&cassandra::write(&m), &ParseConfig::default())
                .expect("written models parse");
            assert!(back == m, "write → parse changed a model");
        }
    }
});
