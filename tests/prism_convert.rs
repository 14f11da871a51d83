//! PRISM and DRN models through the model layer: `load_model` dispatch,
//! validation, and conversion to `.pomdp` (with the labels sidecar) and JSON
//! that reads back to the same POMDP.

use pomcheck::model::load::load_model;
use pomcheck::model::prism::{self, labels_sidecar};
use pomcheck::model::{cassandra, drn, json, labels, validate, Pomdp};

fn path(name: &str) -> String {
    concat!(env!("CARGO_MANIFEST_DIR"), "/tests/data/prism/").to_string() + name
}

fn read(name: &str) -> String {
    std::fs::read_to_string(path(name)).unwrap()
}

/// Same transitions, observations, initial belief and labels, by index.
fn assert_same_by_index(a: &Pomdp, b: &Pomdp) {
    assert_eq!(a.n_states(), b.n_states());
    assert_eq!(a.actions, b.actions);
    assert_eq!(a.n_observations(), b.n_observations());
    for k in 0..a.n_actions() {
        for s in 0..a.n_states() {
            let (ra, rb) = (a.transitions[k].row(s), b.transitions[k].row(s));
            assert_eq!(ra.cols, rb.cols, "action {k} state {s}");
            for (x, y) in ra.vals.iter().zip(rb.vals) {
                assert!((x - y).abs() < 1e-12);
            }
            assert_eq!(a.observation_probs[k].row(s), b.observation_probs[k].row(s));
        }
    }
    assert_eq!(a.initial, b.initial);
    assert_eq!(a.labels, b.labels);
}

#[test]
fn load_model_dispatches_and_models_validate() {
    for (file, direct) in [
        (
            "tiger.prism",
            prism::parse(&read("tiger.prism")).unwrap().pomdp,
        ),
        (
            "grid.prism",
            prism::parse(&read("grid.prism")).unwrap().pomdp,
        ),
        ("tiger.drn", drn::parse(&read("tiger.drn")).unwrap().pomdp),
        ("grid.drn", drn::parse(&read("grid.drn")).unwrap().pomdp),
    ] {
        let loaded = load_model(&path(file)).unwrap();
        assert_eq!(loaded, direct, "{file}");
        validate(&loaded).unwrap_or_else(|e| panic!("{file}: {e}"));
    }
    // Errors keep their position.
    let dir = std::env::temp_dir().join(format!("pomcheck-prism-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let bad = dir.join("bad.pm");
    std::fs::write(&bad, "pomdp\nobservables o endobservables\nmodule m\n o : [0..1];\n [a] o=0 -> (q'=1);\nendmodule\n").unwrap();
    let e = load_model(bad.to_str().unwrap()).unwrap_err().to_string();
    assert!(
        e.contains("line 5, column 14") && e.contains("unknown variable"),
        "{e}"
    );
}

#[test]
fn pomdp_with_sidecar_and_json_read_back() {
    for file in ["tiger.prism", "grid.prism"] {
        let m = prism::parse(&read(file)).unwrap().pomdp;
        let mut back = cassandra::parse(&cassandra::write(&m)).unwrap();
        let spec = labels::parse_sidecar(&labels_sidecar(&m)).unwrap();
        labels::apply(&mut back, &spec).unwrap();
        assert_same_by_index(&m, &back);
        let from_json = json::parse(&json::write(&m)).unwrap();
        assert_same_by_index(&m, &from_json);
    }
}

#[test]
fn convert_and_info_on_the_command_line() {
    let dir = std::env::temp_dir().join(format!("pomcheck-prism-cli-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let out = dir.join("tiger.pomdp");
    let status = std::process::Command::new(env!("CARGO_BIN_EXE_pomcheck"))
        .args(["convert", &path("tiger.prism"), "-o", out.to_str().unwrap()])
        .status()
        .unwrap();
    assert!(status.success());
    let sidecar = dir.join("tiger.labels.json");
    let spec = labels::parse_sidecar(&std::fs::read_to_string(&sidecar).unwrap()).unwrap();
    assert!(spec.state.contains_key("won") && spec.state.contains_key(prism::DISABLED_LABEL));
    let info = std::process::Command::new(env!("CARGO_BIN_EXE_pomcheck"))
        .args(["info", &path("tiger.drn")])
        .output()
        .unwrap();
    assert!(
        info.status.success(),
        "{}",
        String::from_utf8_lossy(&info.stderr)
    );
    let text = String::from_utf8_lossy(&info.stdout);
    assert!(text.contains("12"), "{text}");
    std::fs::remove_dir_all(&dir).ok();
}
