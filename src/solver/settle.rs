//! Settled states: where the agent's actions no longer matter, what it
//! observes does not matter either, so the solvers let those states announce
//! themselves with one observation of their own.
//!
//! **The fact.** Call a set `D` of states *settled* when it is closed (every
//! action keeps it inside) and the value of each of its states is the same
//! under every policy. We take the states where every action has the same
//! reward and successor row, closed (*blind*: the product's `Prob0` states,
//! its success states and `done`), and the states one step before them
//! whose every action has one reward and leads only to blind states of one
//! known value with the same exact mass (checked in dyadic arithmetic, so
//! no rounding decides it). From
//! `D` the future no longer depends on the agent, so the value of a belief
//! splits as `V*(b) = Σ_{s∈D} b(s)·v(s) + V*_U(b restricted to U)`, `U` the
//! other states: the reward a history-dependent policy collects while in `U`
//! depends only on its choices after histories that never left `U`, and those
//! histories are made of the observations of `U`'s states. So replacing
//! every observation made on entering `D` by one fresh observation,
//! `settled`, leaves the optimal value of every belief unchanged, and every
//! plan's value at every state unchanged too (a plan executed in the
//! original model receives other observations only once it is in `D`, where
//! nothing it does counts).
//!
//! **Why.** The product's `Prob0` states (φ already violated), its success
//! states (reward 1 next) and `done` are settled, but in the product they keep
//! the model's observations; a belief that carries mass on them after, say,
//! the grid world's agent may have stepped on `C` mixes a decided part into
//! the undecided one. With `settled` revealed, the posterior after any other
//! observation lies on `U` alone: two histories that differ only in how much
//! mass has already been decided reach the same belief, every sawtooth point
//! and α-vector serves both, and the settled child's value is exact (its
//! corners are the exact `v(s)`).
//!
//! **Cost.** Linear in the transition rows (the closed sets by backward
//! reachability on one action's graph, [`prob0_max`]), once when a solver
//! is created; the model is copied only when some state is settled.
//!
//! *Alternative rejected*: merging the settled states into one or two
//! absorbing states. That changes the state space (so the policy, the bounds
//! at a user's belief and the plans would have to be mapped back) and sums
//! transition probabilities in floating point, which perturbs the values by
//! rounding; revealing needs no arithmetic at all.

use std::cmp::Ordering;

use super::dyadic::Dyadic;
use crate::graph::{prob0_max, Mdp};
use crate::model::{Pomdp, SparseMatrix};

/// The settled states of `pomdp` (see the module doc): the greatest closed
/// set in whose states every action has the same reward and successor row
/// ([`blind_states`]), and the states one step before it whose value is the
/// same under every action (each action has one reward and leads only to
/// blind states of one known value, with the same exact mass).
pub fn settled_states(pomdp: &Pomdp) -> Vec<bool> {
    let first = first_action(pomdp);
    let blind = blind_in(pomdp, &first);
    let value = known_values(pomdp, &first, &blind);
    let mut settled = blind.clone();
    for (s, d) in settled.iter_mut().enumerate() {
        *d = *d || one_step_before(pomdp, &value, s);
    }
    settled
}

/// The greatest closed set in whose states every action has the same reward
/// and successor row: from there nothing the agent does matters.
pub fn blind_states(pomdp: &Pomdp) -> Vec<bool> {
    blind_in(pomdp, &first_action(pomdp))
}

/// [`blind_states`], with `first` the graph of action 0 (on blind states
/// every action's).
fn blind_in(pomdp: &Pomdp, first: &Mdp) -> Vec<bool> {
    closed_part(first, (0..pomdp.n_states()).map(|s| action_blind(pomdp, s)))
}

/// The graph of action 0 alone.
fn first_action(pomdp: &Pomdp) -> Mdp {
    Mdp::from_transitions(std::slice::from_ref(&pomdp.transitions[0]))
}

/// The greatest subset of `set` that `first` (one action's graph) never
/// leaves: the states with no path out of it, by backward reachability
/// ([`prob0_max`] of the states outside), in linear time.
fn closed_part(first: &Mdp, set: impl Iterator<Item = bool>) -> Vec<bool> {
    let outside: Vec<bool> = set.map(|x| !x).collect();
    prob0_max(first, &outside)
}

/// The exactly known values on the blind states: 0 on the greatest closed
/// set of zero-reward blind states, `r` on a blind state with reward `r`
/// whose successors are all there (the product's success states: 1);
/// `None` elsewhere (a value that would need a sum of probabilities, which
/// floating point cannot give exactly).
fn known_values(pomdp: &Pomdp, first: &Mdp, blind: &[bool]) -> Vec<Option<f64>> {
    // Blind states: action 0's row is every action's row.
    let zero = closed_part(
        first,
        (0..blind.len()).map(|s| blind[s] && pomdp.rewards[0][s] == 0.0),
    );
    (0..blind.len())
        .map(|s| {
            if zero[s] {
                Some(0.0)
            } else if blind[s]
                && pomdp.transitions[0]
                    .row(s)
                    .cols
                    .iter()
                    .all(|&t| zero[t as usize])
            {
                Some(pomdp.rewards[0][s])
            } else {
                None
            }
        })
        .collect()
}

/// Whether every action of `s` has one reward `r` and leads only to blind
/// states of one known value `c`, with the same exact (dyadic) sum of
/// probabilities `σ`: then every action is worth `r + γ·c·σ`, and nothing
/// done at `s` matters either (the automaton product's state that reads the
/// goal label one step before the success state).
fn one_step_before(pomdp: &Pomdp, value: &[Option<f64>], s: usize) -> bool {
    let reward = pomdp.rewards[0][s];
    let mut common: Option<f64> = None;
    let mut mass: Option<Dyadic> = None;
    for a in 0..pomdp.n_actions() {
        if pomdp.rewards[a][s] != reward {
            return false;
        }
        let row = pomdp.transitions[a].row(s);
        if row.is_empty() {
            return false;
        }
        let mut sum = Dyadic::zero();
        for (t, p) in row.iter() {
            let Some(c) = value[t as usize] else {
                return false;
            };
            if *common.get_or_insert(c) != c {
                return false;
            }
            sum.add(&Dyadic::of(p));
        }
        match &mass {
            Some(m) if m.compare(&sum) != Ordering::Equal => return false,
            Some(_) => {}
            None => mass = Some(sum),
        }
    }
    true
}

/// Whether every action of `s` has action 0's reward and successor row.
fn action_blind(pomdp: &Pomdp, s: usize) -> bool {
    let first = pomdp.transitions[0].row(s);
    let reward = pomdp.rewards[0][s];
    (1..pomdp.n_actions())
        .all(|a| pomdp.transitions[a].row(s) == first && pomdp.rewards[a][s] == reward)
}

/// `pomdp` with every observation made on entering a settled state replaced
/// by one new observation `settled`, or `None` when no state is settled.
/// Same states, actions, transitions, rewards and initial belief.
pub fn reveal(pomdp: &Pomdp) -> Option<Pomdp> {
    let settled = settled_states(pomdp);
    if !settled.iter().any(|&d| d) {
        return None;
    }
    let n_o = pomdp.n_observations();
    let new_obs = n_o as u32;
    let mut observation_probs = Vec::with_capacity(pomdp.n_actions());
    for o in &pomdp.observation_probs {
        let mut m = SparseMatrix::with_cols(n_o + 1);
        for (s, row) in o.rows().enumerate() {
            if settled[s] {
                m.push_row(&mut [(new_obs, 1.0)]);
            } else {
                let mut entries: Vec<(u32, f64)> = row.iter().collect();
                m.push_row(&mut entries);
            }
        }
        observation_probs.push(m);
    }
    let mut observations = pomdp.observations.clone();
    let mut name = String::from("settled");
    while observations.contains(&name) {
        name.push('\'');
    }
    observations.push(name);
    Some(Pomdp {
        observations,
        observation_probs,
        ..pomdp.clone()
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Two undecided states 0, 1; state 2 absorbing (reward 0), state 3
    /// pays 1 on every action and moves to 2; state 4 pays 1 on one action
    /// only (a real choice, so not settled).
    fn example() -> Pomdp {
        let rows = |r: Vec<Vec<(u32, f64)>>| SparseMatrix::from_rows(5, r);
        let t0 = rows(vec![
            vec![(1, 0.5), (3, 0.5)],
            vec![(0, 0.5), (2, 0.5)],
            vec![(2, 1.0)],
            vec![(2, 1.0)],
            vec![(2, 1.0)],
        ]);
        let t1 = rows(vec![
            vec![(0, 1.0)],
            vec![(4, 1.0)],
            vec![(2, 1.0)],
            vec![(2, 1.0)],
            vec![(2, 1.0)],
        ]);
        let obs = SparseMatrix::from_rows(2, vec![vec![(0, 0.5), (1, 0.5)]; 5]);
        Pomdp {
            states: (0..5).map(|s| format!("s{s}")).collect(),
            actions: vec!["a".into(), "b".into()],
            observations: vec!["x".into(), "settled".into()],
            discount: 1.0,
            transitions: vec![t0, t1],
            observation_probs: vec![obs.clone(), obs],
            rewards: vec![vec![0.0, 0.0, 0.0, 1.0, 1.0], vec![0.0, 0.0, 0.0, 1.0, 0.0]],
            initial: vec![(0, 1.0)],
            ..Pomdp::default()
        }
    }

    #[test]
    fn settled_states_are_closed_and_action_blind() {
        assert_eq!(
            settled_states(&example()),
            vec![false, false, true, true, false]
        );
    }

    #[test]
    fn a_blind_state_leading_out_of_the_set_is_not_settled() {
        let mut m = example();
        // State 3 now moves back to 0 on every action.
        let rows = |r: Vec<Vec<(u32, f64)>>| SparseMatrix::from_rows(5, r);
        for a in 0..2 {
            let mut r: Vec<Vec<(u32, f64)>> = m.transitions[a]
                .rows()
                .map(|row| row.iter().collect())
                .collect();
            r[3] = vec![(0, 1.0)];
            m.transitions[a] = rows(r);
        }
        assert_eq!(settled_states(&m), vec![false, false, true, false, false]);
    }

    /// State 0 has two actions, to two different states that pay 1 and
    /// stop; state 1 the same, but its rows sum to `0.1 + 0.2` and `0.3`,
    /// which differ as exact numbers.
    fn one_step_example() -> Pomdp {
        let rows = |r: Vec<Vec<(u32, f64)>>| SparseMatrix::from_rows(5, r);
        let t0 = rows(vec![
            vec![(2, 1.0)],
            vec![(2, 0.1), (3, 0.2), (4, 0.7)],
            vec![(4, 1.0)],
            vec![(4, 1.0)],
            vec![(4, 1.0)],
        ]);
        let t1 = rows(vec![
            vec![(3, 1.0)],
            vec![(2, 0.3), (4, 0.7)],
            vec![(4, 1.0)],
            vec![(4, 1.0)],
            vec![(4, 1.0)],
        ]);
        let obs = SparseMatrix::from_rows(1, vec![vec![(0, 1.0)]; 5]);
        let r = vec![0.0, 0.0, 1.0, 1.0, 0.0];
        Pomdp {
            states: (0..5).map(|s| format!("s{s}")).collect(),
            actions: vec!["a".into(), "b".into()],
            observations: vec!["o".into()],
            discount: 1.0,
            transitions: vec![t0, t1],
            observation_probs: vec![obs.clone(), obs],
            rewards: vec![r.clone(), r],
            initial: vec![(0, 0.5), (1, 0.5)],
            ..Pomdp::default()
        }
    }

    #[test]
    fn a_state_whose_every_action_leads_to_equal_known_values_is_settled() {
        let m = one_step_example();
        assert_eq!(blind_states(&m), vec![false, false, true, true, true]);
        // State 1's successors under action 0 include the zero-valued
        // state 4, so their values differ (1 and 0): not settled either way;
        // state 0 reaches value 1 with mass 1 under both actions.
        assert_eq!(settled_states(&m), vec![true, false, true, true, true]);
    }

    #[test]
    fn equal_values_need_equal_exact_masses() {
        let mut m = one_step_example();
        // State 1 now leads to value-1 states only, with masses
        // 0.1 + 0.2 under one action and 0.3 under the other.
        let rows = |r: Vec<Vec<(u32, f64)>>| SparseMatrix::from_rows(5, r);
        let mut r0: Vec<Vec<(u32, f64)>> = m.transitions[0]
            .rows()
            .map(|r| r.iter().collect())
            .collect();
        let mut r1: Vec<Vec<(u32, f64)>> = m.transitions[1]
            .rows()
            .map(|r| r.iter().collect())
            .collect();
        r0[1] = vec![(2, 0.1), (3, 0.2)];
        r1[1] = vec![(2, 0.3)];
        m.transitions = vec![rows(r0.clone()), rows(r1)];
        assert!(!settled_states(&m)[1], "0.1 + 0.2 is not 0.3");
        let r1 = r0.clone();
        r0[1] = vec![(2, 0.2), (3, 0.1)];
        m.transitions = vec![rows(r0), rows(r1)];
        assert!(settled_states(&m)[1], "the same masses, in another order");
    }

    #[test]
    fn reveal_gives_settled_states_a_fresh_observation_only() {
        let m = example();
        let r = reveal(&m).expect("two settled states");
        assert_eq!(r.observations, vec!["x", "settled", "settled'"]);
        for a in 0..2 {
            for s in 0..5 {
                let row: Vec<(u32, f64)> = r.observation_probs[a].row(s).iter().collect();
                if s == 2 || s == 3 {
                    assert_eq!(row, vec![(2, 1.0)]);
                } else {
                    assert_eq!(row, vec![(0, 0.5), (1, 0.5)]);
                }
            }
        }
        assert_eq!(r.transitions, m.transitions);
        assert_eq!(r.rewards, m.rewards);
        assert_eq!(r.initial, m.initial);
    }
}
