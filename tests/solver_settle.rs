//! Settled states (`pomcheck::solver::settle`): in the product, the `Prob0`
//! states, the success states and `done` are where the agent's actions no
//! longer matter; the solvers let them announce themselves with one
//! observation. That leaves the value unchanged and, on drone [5,5] with
//! `G !det & F b` (an automaton product), closes the gap faster at the same
//! work budget.

mod common;

use std::time::Duration;

use pomcheck::solver::{self, settle, Progress, SolverConfig, SolverKind};

/// Checks that the settled states of the problem of `formula` on `spec` are
/// exactly its `Prob0`, success and `done` states, and returns their count.
fn settled_are_prob0_success_and_done(spec: &str, formula: &str) -> usize {
    let model = pomcheck::model::load::load_model(spec).unwrap();
    let config = pomcheck::product::ProductConfig::default();
    let prepared = pomcheck::pipeline::prepare(&model, formula, &config).unwrap();
    let p = &prepared.problem;
    let settled = settle::settled_states(&p.pomdp);
    for (s, &d) in settled.iter().enumerate() {
        // `terminal` lists the Prob0 states and `done`.
        let expected = p.success[s] || p.pomdp.terminal.contains(&(s as u32));
        assert_eq!(d, expected, "{spec}: state {}", p.pomdp.states[s]);
    }
    settled.iter().filter(|&&d| d).count()
}

#[test]
fn the_products_settled_states_are_prob0_success_and_done() {
    // `C` entered (the automaton's rejecting state), `T` (never left, never
    // `A`), `A` entered after `B` and `B` after `A` (success), and `done`.
    assert_eq!(
        settled_are_prob0_success_and_done("gridworld:3", "!C U A & !C U B"),
        5
    );
    assert!(settled_are_prob0_success_and_done("drone:5", "G !det & F b") > 0);
}

const SPEC: &str = "drone:5";
const FORMULA: &str = "G !det & F b";

fn run(reveal_settled: bool) -> Progress {
    let (pomdp, bounds) = common::reachability_problem(SPEC, FORMULA);
    let config = SolverConfig {
        precision: 1e-5,
        max_backups: Some(3_000),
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
    // Measured: 1.58e-2 plain, 4.84e-3 revealed.
    assert!(
        revealed.gap() < 0.5 * plain.gap(),
        "plain gap {}, revealed gap {}",
        plain.gap(),
        revealed.gap()
    );
}
