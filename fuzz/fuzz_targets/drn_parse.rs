//! Fuzzes the DRN reader: any input gives a model or a typed error, never a
//! panic; accepted models have distributions as rows.
#![no_main]

use libfuzzer_sys::fuzz_target;
use pomcheck::model::drn;
use pomcheck::model::prism::PrismConfig;

fuzz_target!(|data: &[u8]| {
    let Ok(text) = std::str::from_utf8(data) else {
        return;
    };
    let config = PrismConfig {
        max_states: 10_000,
        max_transitions: 100_000,
        ..PrismConfig::default()
    };
    if let Ok(m) = drn::parse_with(text, &config) {
        let p = &m.pomdp;
        for t in &p.transitions {
            for row in t.rows() {
                assert!((row.sum() - 1.0).abs() < 1e-6);
                assert!(row.cols.iter().all(|&c| (c as usize) < p.n_states()));
            }
        }
    }
});
