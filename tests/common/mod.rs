//! Helpers shared by the integration tests.
#![allow(dead_code)]

use std::path::PathBuf;

/// A file of the workplace's shared folder (`../shared` beside the repository): the classic
/// benchmarks and the reference material. Falls back to `/work/shared` for worktrees elsewhere.
pub fn shared(relative: &str) -> PathBuf {
    let beside = PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("../shared")
        .join(relative);
    if beside.exists() {
        beside
    } else {
        PathBuf::from("/work/shared").join(relative)
    }
}

/// The contents of [`shared`]`(relative)`, panicking with the path when it cannot be read.
pub fn read_shared(relative: &str) -> String {
    let path = shared(relative);
    std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("cannot read {}: {e}", path.display()))
}

/// The reachability POMDP of `formula` on the built-in model `spec`, with its sound state upper
/// bounds and the MDP's lower ones (what `check` hands the solver).
pub fn reachability_problem(
    spec: &str,
    formula: &str,
) -> (
    std::sync::Arc<pomcheck::model::Pomdp>,
    pomcheck::solver::StateBounds,
) {
    let model = pomcheck::model::load::load_model(spec).expect("built-in model");
    let config = pomcheck::product::ProductConfig::default();
    let prepared = pomcheck::pipeline::prepare(&model, formula, &config).expect("product");
    let p = prepared.problem;
    let bounds = pomcheck::solver::StateBounds {
        upper: Some(p.state_upper.clone()),
        lower: Some(p.state_lower.clone()),
    };
    (std::sync::Arc::new(p.pomdp), bounds)
}

/// Kaelbling, Littman and Cassandra's Tiger (discount 0.95), built in code.
pub fn tiger() -> pomcheck::model::Pomdp {
    let stay = pomcheck::model::SparseMatrix::identity(2);
    let reset = pomcheck::model::SparseMatrix::from_rows(2, vec![vec![(0, 0.5), (1, 0.5)]; 2]);
    let hear = pomcheck::model::SparseMatrix::from_rows(
        2,
        vec![vec![(0, 0.85), (1, 0.15)], vec![(0, 0.15), (1, 0.85)]],
    );
    let blank = pomcheck::model::SparseMatrix::from_rows(2, vec![vec![(0, 0.5), (1, 0.5)]; 2]);
    pomcheck::model::Pomdp {
        states: vec!["tiger-left".into(), "tiger-right".into()],
        actions: vec!["listen".into(), "open-left".into(), "open-right".into()],
        observations: vec!["obs-left".into(), "obs-right".into()],
        discount: 0.95,
        transitions: vec![stay, reset.clone(), reset],
        observation_probs: vec![hear, blank.clone(), blank],
        rewards: vec![vec![-1.0, -1.0], vec![-100.0, 10.0], vec![10.0, -100.0]],
        initial: vec![(0, 0.5), (1, 0.5)],
        ..pomcheck::model::Pomdp::default()
    }
}
