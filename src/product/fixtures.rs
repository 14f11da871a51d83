//! Small hand-built models and automata with values known in closed form,
//! for tests of the product and of the solvers.
//!
//! These stand in for the translator and the model loaders in unit and
//! integration tests; each documents its value so a test can assert it.
//! They are tiny (at most a handful of states) and cost nothing to build.

use std::collections::BTreeMap;

use crate::automaton::{Dra, RabinPair};
use crate::model::{Labels, Pomdp, SparseMatrix};

/// One transition entry of a fixture: `(action, from, to, probability)`.
type Entry = (u32, u32, u32, f64);

/// A POMDP from names, transitions and one observation row per state (the
/// same for every action).
fn pomdp(
    states: &[&str],
    actions: &[&str],
    observations: &[&str],
    transitions: &[Entry],
    observe: &[&[(u32, f64)]],
    initial: &[(u32, f64)],
    labels: Labels,
) -> Pomdp {
    let n = states.len();
    let t = (0..actions.len() as u32)
        .map(|a| {
            SparseMatrix::from_rows(
                n,
                (0..n as u32).map(|s| {
                    transitions
                        .iter()
                        .filter(move |e| e.0 == a && e.1 == s)
                        .map(|e| (e.2, e.3))
                        .collect::<Vec<_>>()
                }),
            )
        })
        .collect();
    let o = (0..actions.len())
        .map(|_| SparseMatrix::from_rows(observations.len(), observe.iter().map(|r| r.to_vec())))
        .collect();
    Pomdp {
        states: states.iter().map(|s| s.to_string()).collect(),
        actions: actions.iter().map(|s| s.to_string()).collect(),
        observations: observations.iter().map(|s| s.to_string()).collect(),
        discount: 1.0,
        transitions: t,
        observation_probs: o,
        rewards: vec![vec![0.0; n]; actions.len()],
        initial: initial.to_vec(),
        labels,
        terminal: Vec::new(),
    }
}

fn state_labels(pairs: &[(&str, &[u32])]) -> Labels {
    Labels {
        state: pairs
            .iter()
            .map(|(k, v)| (k.to_string(), v.to_vec()))
            .collect::<BTreeMap<_, _>>(),
        state_action: BTreeMap::new(),
    }
}

/// A fully observable model (observation = state) with `Pr^max(F goal) = 0.6`
/// from `start`, where POMDP and MDP values coincide.
///
/// States `start`, `detour`, `goal`, `trap`; actions `risk`, `wait`.
/// `start`: `risk` → goal 0.3 / trap 0.7, `wait` → detour. `detour`: `risk`
/// → goal 0.6 / trap 0.4, `wait` → start. `goal`, `trap`: self loops.
/// `{start, detour}` is an end component outside the target (so value
/// iteration from above stays at 1 there). Label `goal` on `goal`; initial
/// belief: `start` with probability 1. Values: start 0.6, detour 0.6.
pub fn fully_observable_gamble() -> Pomdp {
    pomdp(
        &["start", "detour", "goal", "trap"],
        &["risk", "wait"],
        &["start", "detour", "goal", "trap"],
        &[
            (0, 0, 2, 0.3),
            (0, 0, 3, 0.7),
            (1, 0, 1, 1.0),
            (0, 1, 2, 0.6),
            (0, 1, 3, 0.4),
            (1, 1, 0, 1.0),
            (0, 2, 2, 1.0),
            (1, 2, 2, 1.0),
            (0, 3, 3, 1.0),
            (1, 3, 3, 1.0),
        ],
        &[&[(0, 1.0)], &[(1, 1.0)], &[(2, 1.0)], &[(3, 1.0)]],
        &[(0, 1.0)],
        state_labels(&[("goal", &[2])]),
    )
}

/// A blind two-state model where the whole-MEC shortcut is wrong for `F G p`.
///
/// States `x` (label `p`) and `y`; actions `stay`, `go`; one observation.
/// `x`: `stay` → x, `go` → y. `y`: both actions → x. Initial: `x`.
/// With [`fg_dra`]`("p")` the product has one MEC containing automaton
/// states in both `Fin` and `Inf`; the accepting end component inside it is
/// `{(x, q1)}` with `stay`. `Pr^max(F G p) = 1` (stay forever); the
/// reference's whole-MEC rule finds no success state and gives 0.
pub fn stay_or_go() -> Pomdp {
    pomdp(
        &["x", "y"],
        &["stay", "go"],
        &["blind"],
        &[
            (0, 0, 0, 1.0),
            (1, 0, 1, 1.0),
            (0, 1, 0, 1.0),
            (1, 1, 0, 1.0),
        ],
        &[&[(0, 1.0)], &[(0, 1.0)]],
        &[(0, 1.0)],
        state_labels(&[("p", &[0])]),
    )
}

/// A model with a state–action label, RockSample style.
///
/// States `rock`, `home`; actions `move`, `sample`; one observation.
/// `move` toggles between the two states, `sample` stays. The state–action
/// label `bad` holds on `(rock, sample)`; the state label `home` on `home`.
/// Initial belief: `rock`. `Pr^max(G !bad) = 1` (never sample), and the
/// initial product state is already a success state; `Pr^max(F bad) = 1`.
pub fn sample_rock() -> Pomdp {
    let mut labels = state_labels(&[("home", &[1])]);
    labels.state_action.insert("bad".to_string(), vec![(0, 1)]);
    pomdp(
        &["rock", "home"],
        &["move", "sample"],
        &["blind"],
        &[
            (0, 0, 1, 1.0),
            (1, 0, 0, 1.0),
            (0, 1, 0, 1.0),
            (1, 1, 1, 1.0),
        ],
        &[&[(0, 1.0)], &[(0, 1.0)]],
        &[(0, 1.0)],
        labels,
    )
}

/// The two-state automaton of `F ap`: `q0` until `ap` is read, then `q1`
/// forever; accepting pair `(Fin ∅, Inf {q1})`.
pub fn eventually_dra(ap: &str) -> Dra {
    Dra {
        aps: vec![ap.to_string()],
        n_states: 2,
        initial: 0,
        delta: vec![0, 1, 1, 1],
        pairs: vec![RabinPair {
            fin: vec![],
            inf: vec![1],
        }],
    }
}

/// The two-state automaton of `G !ap`: `q0` until `ap` is read, then the
/// rejecting sink `q1`; accepting pair `(Fin {q1}, Inf {q0})`.
pub fn globally_not_dra(ap: &str) -> Dra {
    Dra {
        aps: vec![ap.to_string()],
        n_states: 2,
        initial: 0,
        delta: vec![0, 1, 1, 1],
        pairs: vec![RabinPair {
            fin: vec![1],
            inf: vec![0],
        }],
    }
}

/// The automaton of `F G ap`: the state records the last letter (`q0`: `ap`
/// false, `q1`: `ap` true); accepting pair `(Fin {q0}, Inf {q1})`.
pub fn fg_dra(ap: &str) -> Dra {
    Dra {
        aps: vec![ap.to_string()],
        n_states: 2,
        initial: 0,
        delta: vec![0, 1, 0, 1],
        pairs: vec![RabinPair {
            fin: vec![0],
            inf: vec![1],
        }],
    }
}
