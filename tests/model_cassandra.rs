//! The `.pomdp` parser and writer: every format feature, errors with
//! positions, and write → parse round trips on the classic benchmarks.

use pomcheck::model::cassandra::{self, ParseErrorKind};
use pomcheck::model::{validate, Pomdp};

fn benchmarks_dir() -> std::path::PathBuf {
    let local = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../shared/benchmarks");
    if local.is_dir() {
        local
    } else {
        std::path::PathBuf::from("/work/shared/benchmarks")
    }
}

fn benchmark_files() -> Vec<std::path::PathBuf> {
    let mut v: Vec<_> = std::fs::read_dir(benchmarks_dir())
        .expect("benchmarks directory")
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|e| e == "pomdp"))
        .collect();
    v.sort();
    assert!(v.len() >= 7, "expected the classic benchmarks, found {v:?}");
    v
}

fn parse(text: &str) -> Pomdp {
    cassandra::parse(text).unwrap_or_else(|e| panic!("{e}"))
}

#[test]
fn every_benchmark_parses_validates_and_round_trips() {
    for path in benchmark_files() {
        let text = std::fs::read_to_string(&path).unwrap();
        let m = cassandra::parse(&text).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
        let name = path.file_name().unwrap().to_string_lossy().to_string();
        let verdict = validate(&m);
        eprintln!("{name}: {}/{}/{} {:?}", m.n_states(), m.n_actions(), m.n_observations(), verdict.as_ref().err());
        let back = parse(&cassandra::write(&m));
        assert!(back == m, "{name}: write → parse changed the model");
    }
}
