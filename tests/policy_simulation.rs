//! The α-vector policy simulated: its Monte Carlo estimate against the
//! certified bounds.

use pomcheck::model::load::load_model;
use pomcheck::pipeline::{check_full, CheckConfig};
use pomcheck::policy::{monte_carlo, simulate, Ending, SimulationConfig};
use pomcheck::product::fixtures::fully_observable_gamble;

/// Settings that stop on a budget of backups, never on the clock (no
/// timeout): the policy simulated, hence every estimate below (the
/// simulations are seeded), is the same on every machine.
fn budget(precision: f64, max_backups: u64) -> CheckConfig {
    CheckConfig {
        precision,
        max_backups: Some(max_backups),
        ..CheckConfig::default()
    }
}

fn sim(seed: u64) -> SimulationConfig {
    SimulationConfig {
        max_steps: 100_000,
        seed,
        record: false,
    }
}

#[test]
fn fully_observable_policy_reaches_the_mdp_value() {
    let m = fully_observable_gamble();
    // Converges after 2 backups.
    let c = check_full(&m, "F goal", &budget(1e-6, 1_000)).unwrap();
    let mc = monte_carlo(&c.prepared.problem, &c.policy, 4000, 0, &sim(7));
    assert!(mc.ci_low <= 0.6 && 0.6 <= mc.ci_high, "{mc:?}");
    assert_eq!(mc.truncated, 0, "the policy loops: {mc:?}");
}

#[test]
fn a_recorded_episode_is_consistent() {
    let m = load_model("gridworld:3").unwrap();
    // Any policy will do: 2,000 backups (convergence to 1e-2 takes 5,812,
    // about 8 s in the dev profile, and is not what is checked here).
    let c = check_full(&m, "!C U A & !C U B", &budget(1e-2, 2_000)).unwrap();
    let p = &c.prepared.problem;
    let cfg = SimulationConfig {
        max_steps: 50,
        seed: 3,
        record: true,
    };
    let e = simulate(p, &c.policy, &cfg);
    assert_eq!(e.states.len(), e.steps + 1);
    assert_eq!(e.beliefs.len(), e.steps + 1);
    assert_eq!(e.automaton_states.len(), e.steps + 1);
    assert_eq!(e.actions.len(), e.steps);
    assert_eq!(e.observations.len(), e.steps);
    // The true state is always in the belief's support.
    for (s, b) in e.states.iter().zip(&e.beliefs) {
        assert!(
            b.iter().any(|&(t, q)| t == *s && q > 0.0),
            "{s} not in {b:?}"
        );
    }
    let last = *e.states.last().unwrap() as usize;
    assert_eq!(e.satisfied, p.success[last]);
    assert_eq!(e.satisfied, e.ending == Ending::Success);
    // Same seed, same episode.
    assert_eq!(simulate(p, &c.policy, &cfg), e);
}

/// At discount 1 the greedy α-vector policy can cycle between beliefs where
/// several vectors nearly tie (about 17% of episodes ran to the step cap on
/// this model before plans were recorded); the simulation follows the plan of
/// the best vector at b0, whose value is the certified lower bound.
#[test]
fn grid_phi1_estimate_overlaps_the_bounds() {
    let m = load_model("gridworld:10").unwrap();
    // Converges to 5e-2 after 130 backups.
    let c = check_full(&m, "!C U A & !C U B", &budget(5e-2, 1_000)).unwrap();
    let r = &c.report;
    let mc = monte_carlo(&c.prepared.problem, &c.policy, 1000, 0, &sim(1));
    assert!(
        mc.ci_high >= r.lower && mc.ci_low <= r.upper,
        "{mc:?} vs [{}, {}]",
        r.lower,
        r.upper
    );
}

#[test]
fn rocksample_5_phi3_estimate_overlaps_the_bounds() {
    let m = load_model("rocksample:5:3").unwrap();
    // Converges to 1e-3 after 78 backups.
    let c = check_full(&m, "F good & F exit & G !bad", &budget(1e-3, 1_000)).unwrap();
    let r = &c.report;
    let mc = monte_carlo(&c.prepared.problem, &c.policy, 400, 0, &sim(2));
    assert!(
        mc.ci_high >= r.lower && mc.ci_low <= r.upper,
        "{mc:?} vs [{}, {}]",
        r.lower,
        r.upper
    );
}
