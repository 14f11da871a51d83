//! Settled states (`pomcheck::solver::settle`): in the product, the `Prob0`
//! states, the success states and `done` are where the agent's actions no
//! longer matter; the solvers let them announce themselves with one
//! observation. On the 3×3 grid world that leaves the value unchanged and
//! closes the gap faster at the same work budget.

mod common;

use std::time::Duration;

use pomcheck::solver::{self, settle, Progress, SolverConfig, SolverKind};

#[test]
fn the_products_settled_states_are_prob0_success_and_done() {
    let model = pomcheck::model::load::load_model("gridworld:3").unwrap();
    let config = pomcheck::product::ProductConfig::default();
    let prepared = pomcheck::pipeline::prepare(&model, "!C U A & !C U B", &config).unwrap();
    let p = &prepared.problem;
    let settled = settle::settled_states(&p.pomdp);
    for (s, &d) in settled.iter().enumerate() {
        // `terminal` lists the Prob0 states and `done`.
        let expected = p.success[s] || p.pomdp.terminal.contains(&(s as u32));
        assert_eq!(d, expected, "state {}", p.pomdp.states[s]);
    }
    assert!(settled.iter().filter(|&&d| d).count() >= 10);
}

fn run(reveal_settled: bool) -> Progress {
    let (pomdp, bounds) = common::reachability_problem("gridworld:3", "!C U A & !C U B");
    let config = SolverConfig {
        precision: 1e-5,
        max_backups: Some(20_000),
        reveal_settled,
        ..SolverConfig::default()
    };
    let mut s = solver::create(SolverKind::Sarsop, pomdp, bounds, config).unwrap();
    loop {
        let p = s.step(Duration::from_secs(3600));
        if p.stop.is_some() {
            return p;
        }
    }
}

#[test]
fn revealing_settled_states_keeps_the_value_and_narrows_the_gap() {
    let (plain, revealed) = (run(false), run(true));
    // Both are certified bounds on the same value, so they overlap.
    assert!(
        revealed.lower <= plain.upper && plain.lower <= revealed.upper,
        "plain {plain:?}, revealed {revealed:?}"
    );
    assert!(
        revealed.gap() < 0.95 * plain.gap(),
        "plain gap {}, revealed gap {}",
        plain.gap(),
        revealed.gap()
    );
}
