//! Fuzz target: the LTL parser on arbitrary bytes must return a formula or
//! an error, never panic; a parsed formula must print and parse back to
//! itself.
#![no_main]

use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    if let Ok(text) = std::str::from_utf8(data) {
        if let Ok(f) = pomcheck::ltl::parse(text) {
            let printed = f.to_string();
            let again = pomcheck::ltl::parse(&printed).expect("printed formula parses");
            assert_eq!(again, f, "round trip of {printed}");
        } else if let Err(e) = pomcheck::ltl::parse(text) {
            let _ = e.render(text);
        }
    } else {
        assert!(pomcheck::ltl::parse_bytes(data).is_err());
    }
});
