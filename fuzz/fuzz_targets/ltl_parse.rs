//! Fuzz target: the LTL parser on arbitrary bytes must return a formula or
//! an error, never panic; a parsed formula must print and parse back to
//! itself, and an error must render.
#![no_main]

use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let Ok(text) = std::str::from_utf8(data) else {
        assert!(pomcheck::ltl::parse_bytes(data).is_err());
        return;
    };
    match pomcheck::ltl::parse(text) {
        Ok(f) => {
            let printed = f.to_string();
            let again = pomcheck::ltl::parse(&printed).expect("printed formula parses");
            assert_eq!(again, f, "round trip of {printed}");
        }
        Err(e) => {
            let _ = e.render(text);
        }
    }
});
