//! Fuzzes the PRISM reader and the property parser on the whole language
//! (several modules, synchronisation, formulas, constants, functions,
//! rewards, init…endinit, property files): any input gives a model or a
//! typed error, never a panic; accepted models pass validation-level
//! invariants (rows sum to one, indices in range, Storm's counts consistent).
//!
//! Input: an optional first line `//const N=1,M=2` (constants for the
//! program), then the text, read as a program and as a property file.
#![no_main]

use libfuzzer_sys::fuzz_target;
use pomcheck::model::prism::{self, PrismConfig};
use pomcheck::props::{self, QueryOptions, Variables};

fuzz_target!(|data: &[u8]| {
    let Ok(text) = std::str::from_utf8(data) else {
        return;
    };
    let constants = text
        .lines()
        .next()
        .and_then(|l| l.strip_prefix("//const "))
        .and_then(|spec| prism::parse_constants(spec).ok())
        .unwrap_or_default();
    let config = PrismConfig {
        max_states: 10_000,
        max_transitions: 100_000,
        memory: pomcheck::model::memory::MemoryLimit { bytes: 256 << 20 },
        constants: constants.clone(),
        ..PrismConfig::default()
    };
    let _ = prism::undefined_constants(text);
    let _ = props::undefined_constants(text);
    let _ = props::property_names(text);
    let _ = props::parse_props_file(text);
    if let Ok(m) = prism::parse_with(text, &config) {
        let p = &m.pomdp;
        for t in &p.transitions {
            for row in t.rows() {
                assert!((row.sum() - 1.0).abs() < 1e-6);
                assert!(row.cols.iter().all(|&c| (c as usize) < p.n_states()));
            }
        }
        let c = m.counts.expect("PRISM models have Storm's counts");
        assert_eq!(c.states + usize::from(m.sink.is_some()), p.n_states());
        assert!(c.choices >= c.states && c.transitions >= c.choices);
        let back = prism::explicit_program(p, Some(&m.enabled), &m.rewards, "fuzz");
        let b = prism::parse(&back).expect("the explicit program reads back");
        assert_eq!(b.counts, m.counts);
        let _ = props::parse_property(text, &m);
        let mut pomdp = p.clone();
        let options = QueryOptions {
            property: None,
            constants: &constants,
        };
        let _ = props::queries_with(
            text,
            &mut pomdp,
            Variables::of_prism(&m),
            Some(&m.scope),
            &options,
        );
    }
});
