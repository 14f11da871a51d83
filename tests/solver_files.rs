//! SARSOP on the classic `.pomdp` files the original SARSOP was measured on
//! (`/work/shared/reference/sarsop.md`): the fast, converging rows.

mod common;

use std::sync::Arc;

use pomcheck::model::load::load_model;
use pomcheck::solver::{self, policy_xml, SolverConfig, SolverKind, StateBounds, StopReason};

fn bench_path(name: &str) -> String {
    common::shared(&format!("benchmarks/{name}"))
        .display()
        .to_string()
}

fn solve(name: &str, precision: f64) -> solver::Solution {
    let path = bench_path(name);
    let pomdp = load_model(&path).expect("benchmark loads");
    // A budget of work, not time: the convergence asserted below must not
    // depend on the machine's speed or load.
    let config = SolverConfig {
        precision,
        max_backups: Some(200_000),
        ..SolverConfig::default()
    };
    solver::solve(
        SolverKind::Sarsop,
        Arc::new(pomdp),
        StateBounds::default(),
        config,
    )
    .expect("solves")
}

#[test]
fn tiger_file_contains_the_original_bounds() {
    let s = solve("Tiger.pomdp", 1e-3);
    let p = &s.progress;
    assert_eq!(p.stop, Some(StopReason::Converged), "{p:?}");
    // The original: [19.3711, 19.3721] (4 decimals).
    assert!(
        p.lower <= 19.37115 && p.upper >= 19.37105 && p.gap() <= 1e-3,
        "{p:?}"
    );
    let xml = policy_xml::write(&s.policy);
    assert!(xml.contains(&format!("numVectors=\"{}\"", s.policy.vectors.len())));
}

#[test]
fn rocksample_4_4_converges_to_the_original_value() {
    let s = solve("RockSample_4_4.pomdp", 1e-3);
    let p = &s.progress;
    assert_eq!(p.stop, Some(StopReason::Converged), "{p:?}");
    // The original converged at 17.9245 (both bounds, 4 decimals).
    assert!(p.lower <= 17.92455 && p.upper >= 17.92445, "{p:?}");
    // Its policy acts at b0 with the value it claims.
    let b0 = load_model(&bench_path("RockSample_4_4.pomdp"))
        .unwrap()
        .initial;
    assert!((s.policy.value(&b0) - p.lower).abs() < 1e-6);
}
