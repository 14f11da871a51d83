//! One loader for files and texts: a model file read by path (`pomcheck`), by its name and text
//! (a file dropped on the page), or as pasted text without a name (its format told by the
//! content) is the same model, with the same program variables; an error keeps its position.

mod common;

use pomcheck::model::load::{load_format, load_model_with, load_text, Format, LoadConfig};

fn cases() -> Vec<(&'static str, Format, LoadConfig)> {
    let with = |c: &[(&str, &str)]| LoadConfig {
        constants: c
            .iter()
            .map(|(n, v)| (n.to_string(), v.to_string()))
            .collect(),
        ..LoadConfig::default()
    };
    vec![
        (
            "benchmarks/Tiger.pomdp",
            Format::Pomdp,
            LoadConfig::default(),
        ),
        // TagAvoid's rows sum to 1.000001: renormalised the same way on both paths.
        (
            "benchmarks/TagAvoid.pomdp",
            Format::Pomdp,
            LoadConfig::default(),
        ),
        (
            "benchmarks/peer/refuel-06.prism",
            Format::Prism,
            LoadConfig::default(),
        ),
        (
            "benchmarks/prism-src/refuel/refuel.prism",
            Format::Prism,
            with(&[("N", "6")]),
        ),
        (
            "benchmarks/prism-src/crypt/crypt4.prism",
            Format::Prism,
            LoadConfig::default(),
        ),
    ]
}

#[test]
fn a_file_by_path_by_name_and_pasted_is_the_same_model() {
    for (relative, format, config) in cases() {
        let path = common::shared(relative);
        let path = path.to_str().unwrap();
        let text = std::fs::read_to_string(path).unwrap();
        let name = path.rsplit('/').next().unwrap();
        let by_path = load_model_with(path, &config).unwrap();
        let by_name = load_text(name, &text, &config).unwrap();
        let pasted = load_text("", &text, &config).unwrap();
        assert_eq!(Format::of("", &text), format, "{relative} sniffed");
        for (how, other) in [("by name", &by_name), ("pasted", &pasted)] {
            assert!(by_path.pomdp == other.pomdp, "{relative}: {how} differs");
            assert_eq!(
                by_path.renormalised_rows, other.renormalised_rows,
                "{relative}"
            );
            assert_eq!(
                by_path
                    .program
                    .as_ref()
                    .map(|p| (&p.variables, &p.valuations, &p.deadlocks)),
                other
                    .program
                    .as_ref()
                    .map(|p| (&p.variables, &p.valuations, &p.deadlocks)),
                "{relative}: {how}"
            );
        }
        assert_eq!(
            by_path.program.is_some(),
            format == Format::Prism,
            "{relative}: a program's variables are kept"
        );
    }
}

#[test]
fn errors_keep_their_position_and_a_missing_constant_names_const() {
    let text =
        "pomdp\nconst int N;\nmodule m\n  s : [0..N] init 0;\n  [a] true -> (s'=s);\nendmodule\n";
    let e = load_text("m.prism", text, &LoadConfig::default()).unwrap_err();
    assert_eq!(e.position().map(|p| p.0), Some(2), "{e}");
    assert!(e.detail().contains("--const N="), "{}", e.detail());
    assert!(e.to_string().starts_with("`m.prism`: line 2"), "{e}");
    let bad = load_format(
        "x.pomdp",
        Format::Pomdp,
        "states: 2\nactions: a\nT: a : 0 : 3 1.0\n",
        &LoadConfig::default(),
    )
    .unwrap_err();
    assert!(bad.position().is_some(), "{bad}");
    let json = load_text("", "{ \"states\": [1, }", &LoadConfig::default()).unwrap_err();
    assert_eq!(json.position().map(|p| p.0), Some(1), "{json}");
}
