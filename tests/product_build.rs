//! The product construction and the reachability problem on hand-built
//! models with values known in closed form.

use pomcheck::automaton::Letter;
use pomcheck::letters::LettersError;
use pomcheck::model::Pomdp;
use pomcheck::product::fixtures::{
    eventually_dra, fully_observable_gamble, globally_not_dra, sample_rock,
};
use pomcheck::product::{
    build, build_reachability, explore, ProductConfig, ProductError, ReachabilityProblem,
};

fn config() -> ProductConfig {
    ProductConfig::default()
}

/// Checks the structural promises of a reachability problem.
fn check_shape(p: &ReachabilityProblem) {
    let m = &p.pomdp;
    let n = m.n_states();
    assert!(
        pomcheck::model::validate(m).is_ok(),
        "{:?}",
        pomcheck::model::validate(m)
    );
    assert_eq!(m.discount, 1.0);
    assert_eq!(p.state_lower.len(), n);
    assert_eq!(p.state_upper.len(), n);
    assert_eq!(p.origin.len(), n);
    assert_eq!(p.success.len(), n);
    let done = p.done() as usize;
    assert_eq!(m.states[done], "done");
    assert_eq!(p.origin[done], None);
    assert_eq!(m.observations.last().map(String::as_str), Some("done"));
    let done_obs = m.n_observations() as u32 - 1;
    for a in 0..m.n_actions() {
        for s in 0..n {
            let row = m.transitions[a].row(s);
            assert!((row.sum() - 1.0).abs() < 1e-12, "row {s} of action {a}");
            let obs = m.observation_probs[a].row(s);
            assert!((obs.sum() - 1.0).abs() < 1e-12);
            // `done` is the only state emitting the `done` observation.
            assert_eq!(obs.get(done_obs) > 0.0, s == done);
            let expected = if p.success[s] { 1.0 } else { 0.0 };
            assert_eq!(m.rewards[a][s], expected);
            if p.success[s] {
                assert_eq!(row.cols, &[done as u32]);
            }
        }
        assert_eq!(m.transitions[a].row(done).cols, &[done as u32]);
    }
    for s in 0..n {
        assert!(p.state_lower[s] <= p.state_upper[s]);
        if p.success[s] {
            assert_eq!((p.state_lower[s], p.state_upper[s]), (1.0, 1.0));
        }
    }
    assert_eq!((p.state_lower[done], p.state_upper[done]), (0.0, 0.0));
    assert!(m.terminal.contains(&(done as u32)));
}

fn state(p: &ReachabilityProblem, name: &str) -> usize {
    p.pomdp
        .states
        .iter()
        .position(|s| s == name)
        .unwrap_or_else(|| panic!("no state {name} in {:?}", p.pomdp.states))
}

fn assert_value(p: &ReachabilityProblem, value: f64) {
    let (lo, hi) = p.mdp_value();
    assert!(lo <= value && value <= hi, "{value} not in [{lo}, {hi}]");
    assert!(hi - lo <= 1e-9, "[{lo}, {hi}] too wide");
}

#[test]
fn eventually_goal_on_the_gamble() {
    let p = build(
        &fully_observable_gamble(),
        &eventually_dra("goal"),
        &config(),
    )
    .unwrap();
    check_shape(&p);
    assert_value(&p, 0.6);
    let s = &p.stats;
    assert!(!s.shortcut);
    assert_eq!(s.automaton_states, 2);
    // start_q0, goal_q1, trap_q0, detour_q0: each state reads its own
    // label on entry, so `goal` is entered in q1 (as the shortcut's 4 states).
    assert_eq!(s.product_states, 4);
    // {start_q0, detour_q0}, {trap_q0}, {goal_q1}.
    assert_eq!(s.mecs, 3);
    assert_eq!(s.success_states, 1);
    assert_eq!(s.prob0, 1);
    assert_eq!(s.prob1, 1);
    assert!(s.mdp_converged);
    assert_eq!(p.pomdp.n_states(), 5);
    let goal = state(&p, "goal_q1");
    assert!(p.success[goal]);
    assert_eq!(p.origin[goal], Some((2, 1)));
    let trap = state(&p, "trap_q0");
    assert_eq!(p.state_upper[trap], 0.0);
    assert!(p.pomdp.terminal.contains(&(trap as u32)));
    // Prob0 states are absorbing.
    for a in 0..2 {
        assert_eq!(p.pomdp.transitions[a].row(trap).cols, &[trap as u32]);
    }
    let detour = state(&p, "detour_q0");
    assert!(p.state_lower[detour] <= 0.6 && 0.6 <= p.state_upper[detour]);
}

#[test]
fn the_shortcut_gives_the_same_value_without_automaton() {
    let gamble = fully_observable_gamble();
    let aps = ["goal".to_string()];
    let always = |_: Letter| true;
    let goal = |l: Letter| l & 1 != 0;
    let p = build_reachability(&gamble, &aps, &always, &goal, &config()).unwrap();
    check_shape(&p);
    assert_value(&p, 0.6);
    assert!(p.stats.shortcut);
    assert_eq!(p.stats.automaton_states, 0);
    assert_eq!(p.stats.product_states, 4);
    assert_eq!(p.stats.prob0, 1);
    assert_eq!(p.stats.prob1, 1);
    assert_eq!(
        p.pomdp.states,
        vec!["start", "goal", "trap", "detour", "done"]
    );
    assert_eq!(p.origin[0], Some((0, 0)));
}

#[test]
fn the_shortcut_stops_where_stay_fails() {
    // `false U goal`: the initial state is no goal, so the value is 0.
    let gamble = fully_observable_gamble();
    let aps = ["goal".to_string()];
    let never = |_: Letter| false;
    let goal = |l: Letter| l & 1 != 0;
    let p = build_reachability(&gamble, &aps, &never, &goal, &config()).unwrap();
    check_shape(&p);
    assert_eq!(p.mdp_value(), (0.0, 0.0));
    assert_eq!(p.pomdp.n_states(), 2);
}

#[test]
fn already_satisfied_safety_has_value_one() {
    // `G !bad` where `bad` is a state–action label: the initial product
    // state is a success state (never sample), so the value is 1.
    let p = build(&sample_rock(), &globally_not_dra("bad"), &config()).unwrap();
    check_shape(&p);
    let init = p.pomdp.initial[0].0 as usize;
    assert!(p.success[init]);
    assert_eq!(p.mdp_value(), (1.0, 1.0));
}

#[test]
fn state_action_labels_are_read_with_the_action_taken() {
    // `F bad`: sampling at the rock reads `bad` in the same step.
    let p = build(&sample_rock(), &eventually_dra("bad"), &config()).unwrap();
    check_shape(&p);
    assert_value(&p, 1.0);
    // rock_q0 -sample-> rock_q1 (success); moving never reads `bad`.
    let rock0 = state(&p, "rock_q0");
    let rock1 = state(&p, "rock_q1");
    assert!(!p.success[rock0]);
    assert!(p.success[rock1]);
    assert_eq!(
        p.pomdp.transitions[1].row(rock0).cols,
        &[rock1 as u32],
        "sample"
    );
    assert_eq!(
        p.pomdp.transitions[0].row(rock0).cols,
        &[state(&p, "home_q0") as u32]
    );
}

#[test]
fn the_shortcut_refuses_state_action_labels() {
    let aps = ["bad".to_string()];
    let always = |_: Letter| true;
    let goal = |l: Letter| l & 1 != 0;
    let err = build_reachability(&sample_rock(), &aps, &always, &goal, &config()).unwrap_err();
    assert_eq!(
        err,
        ProductError::Letters(LettersError::StateActionProposition {
            name: "bad".to_string()
        })
    );
}

#[test]
fn unknown_propositions_are_errors() {
    let err = build(&sample_rock(), &eventually_dra("gold"), &config()).unwrap_err();
    assert_eq!(
        err,
        ProductError::Letters(LettersError::UnknownProposition {
            name: "gold".to_string(),
            known: vec!["bad".to_string(), "home".to_string()],
        })
    );
    assert_eq!(
        err.to_string(),
        "proposition `gold` is not a label of the model (its labels: bad, home)"
    );
}

#[test]
fn limits_refuse_big_products() {
    let gamble = fully_observable_gamble();
    let small = ProductConfig {
        max_states: 3,
        ..config()
    };
    let err = build(&gamble, &eventually_dra("goal"), &small).unwrap_err();
    assert_eq!(err, ProductError::TooManyStates { limit: 3 });
    let tiny = ProductConfig {
        max_bytes: 1000,
        ..config()
    };
    let err = build(&gamble, &eventually_dra("goal"), &tiny).unwrap_err();
    assert!(matches!(
        err,
        ProductError::TooMuchMemory { limit: 1000, .. }
    ));
}

#[test]
fn malformed_inputs_are_errors() {
    let mut dra = eventually_dra("goal");
    dra.delta.pop();
    let err = build(&fully_observable_gamble(), &dra, &config()).unwrap_err();
    assert!(
        matches!(err, ProductError::MalformedAutomaton { .. }),
        "{err}"
    );

    let mut m: Pomdp = fully_observable_gamble();
    m.transitions[1] = pomcheck::model::SparseMatrix::from_rows(
        4,
        vec![vec![(1, 1.0)], vec![], vec![(2, 1.0)], vec![(3, 1.0)]],
    );
    let err = build(&m, &eventually_dra("goal"), &config()).unwrap_err();
    assert_eq!(
        err.to_string(),
        "state `detour` has no transition for action `wait`"
    );
}

#[test]
fn exploration_records_origins_in_breadth_first_order() {
    let p = explore(
        &fully_observable_gamble(),
        &eventually_dra("goal"),
        &config(),
    )
    .unwrap();
    assert_eq!(p.initial, vec![(0, 1.0)]);
    assert_eq!(p.model_state, vec![0, 2, 3, 1]);
    assert_eq!(p.aut_state, vec![0, 1, 0, 0]);
    assert_eq!(p.mdp.n_choices(), 4 * 2);
}
