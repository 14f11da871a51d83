//! Which actions an agent can see are disabled: the facts behind treating
//! the PRISM sink for disabled actions as a choice no one makes.
//!
//! A model read from PRISM or DRN sends every action a state does not enable
//! to one absorbing sink labelled [`DISABLED_LABEL`], and every formula is
//! checked with `G !"__disabled"` conjoined ([`crate::props`]). An action is
//! *disabled* in state `s` when it moves to that sink with probability 1 from
//! `s` (and `s` is not the sink). The agent *sees* which actions are
//! disabled when its knowledge always fixes the set:
//! - every state of the initial belief's support disables the same actions
//!   (the agent has no observation yet at step 0), and
//! - every state that can emit observation `z` (under any action) disables
//!   the same actions, so after observing `z` the set of the current state
//!   is known.
//!
//! PRISM's own rule, that states with one observation enable one action set
//! (checked when the model is read, as Storm does), gives the second
//! condition; this module checks both on the [`Pomdp`] itself, so it holds
//! for every model, however it was made.
//!
//! What it is for: when the agent sees the disabled actions, a controller
//! that replaces each disabled action by an enabled one never enters the
//! sink, so `G !"__disabled"` holds surely and only the rest of the formula
//! counts ([`crate::product`] then decides exactness of the proxy among the
//! enabled actions, and [`crate::controller::avoid_disabled`] makes the
//! replacement). Cost: one pass over the transition and observation rows.

use super::prism::DISABLED_LABEL;
use super::Pomdp;

/// The disabled actions of a model whose agent always sees them.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct DisabledActions {
    /// The sink state (labelled [`DISABLED_LABEL`]).
    pub sink: u32,
    /// `of_state[s][a]`: action `a` is disabled in state `s`.
    pub of_state: Vec<Vec<bool>>,
    /// `of_observation[z][a]`: action `a` is disabled in every state that
    /// can emit `z` (all `false` for an observation no state emits).
    pub of_observation: Vec<Vec<bool>>,
    /// The disabled actions of every state of the initial support.
    pub initial: Vec<bool>,
}

impl DisabledActions {
    /// The disabled actions of `pomdp`, when it has the sink and the agent
    /// always sees them; `None` otherwise (no sink, or the sets are hidden).
    pub fn of(pomdp: &Pomdp) -> Option<DisabledActions> {
        let sinks = pomdp.labels.state.get(DISABLED_LABEL)?;
        let &[sink] = sinks.as_slice() else {
            return None;
        };
        let (n, n_a) = (pomdp.n_states(), pomdp.n_actions());
        if sink as usize >= n {
            return None;
        }
        let of_state: Vec<Vec<bool>> = (0..n)
            .map(|s| {
                (0..n_a)
                    .map(|a| {
                        let row = pomdp.transitions[a].row(s);
                        s != sink as usize && row.cols == [sink] && row.vals == [1.0]
                    })
                    .collect()
            })
            .collect();
        if !of_state.iter().any(|d| d.contains(&true)) {
            return None;
        }
        let initial = one_set(pomdp.initial.iter().map(|&(s, _)| s), &of_state, n_a)?;
        // One state per observation that can emit it; every other emitter
        // must disable the same actions.
        let mut emitter: Vec<Option<usize>> = vec![None; pomdp.n_observations()];
        for obs in &pomdp.observation_probs {
            for s in 0..n {
                let row = obs.row(s);
                for (&z, &p) in row.cols.iter().zip(row.vals) {
                    if p <= 0.0 {
                        continue;
                    }
                    match emitter[z as usize] {
                        None => emitter[z as usize] = Some(s),
                        Some(e) if of_state[e] != of_state[s] => return None,
                        Some(_) => {}
                    }
                }
            }
        }
        let of_observation = emitter
            .iter()
            .map(|e| e.map_or_else(|| vec![false; n_a], |e| of_state[e].clone()))
            .collect();
        Some(DisabledActions {
            sink,
            of_state,
            of_observation,
            initial,
        })
    }
}

/// The one disabled set all of `states` share (all `false` for none), or
/// `None` when two differ.
fn one_set(
    mut states: impl Iterator<Item = u32>,
    of_state: &[Vec<bool>],
    n_a: usize,
) -> Option<Vec<bool>> {
    let Some(first) = states.next() else {
        return Some(vec![false; n_a]);
    };
    let set = &of_state[first as usize];
    states
        .all(|s| &of_state[s as usize] == set)
        .then(|| set.clone())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::SparseMatrix;

    /// States `a`, `b`, `sink`; actions `go`, `stay`; `stay` is disabled in
    /// `b`. Observations: `a` and `b` each emit their own, or (with
    /// `blind`) one shared observation.
    fn model(blind: bool) -> Pomdp {
        let t_go = SparseMatrix::from_rows(3, vec![vec![(1, 1.0)], vec![(0, 1.0)], vec![(2, 1.0)]]);
        let t_stay =
            SparseMatrix::from_rows(3, vec![vec![(0, 1.0)], vec![(2, 1.0)], vec![(2, 1.0)]]);
        let o = if blind {
            vec![vec![(0, 1.0)], vec![(0, 1.0)], vec![(2, 1.0)]]
        } else {
            vec![vec![(0, 1.0)], vec![(1, 1.0)], vec![(2, 1.0)]]
        };
        let obs = SparseMatrix::from_rows(3, o);
        let mut p = Pomdp {
            states: vec!["a".into(), "b".into(), "sink".into()],
            actions: vec!["go".into(), "stay".into()],
            observations: vec!["oa".into(), "ob".into(), "sink".into()],
            discount: 1.0,
            transitions: vec![t_go, t_stay],
            observation_probs: vec![obs.clone(), obs],
            rewards: vec![vec![0.0; 3]; 2],
            initial: vec![(0, 1.0)],
            labels: Default::default(),
            terminal: vec![2],
        };
        p.labels.state.insert(DISABLED_LABEL.to_string(), vec![2]);
        p
    }

    #[test]
    fn seen_disabled_actions_are_found_per_state_and_observation() {
        let d = DisabledActions::of(&model(false)).unwrap();
        assert_eq!(d.sink, 2);
        assert_eq!(
            d.of_state,
            vec![vec![false, false], vec![false, true], vec![false, false]]
        );
        assert_eq!(d.of_observation[1], vec![false, true]);
        assert_eq!(d.of_observation[0], vec![false, false]);
        assert_eq!(d.initial, vec![false, false]);
    }

    #[test]
    fn hidden_disabled_actions_are_refused() {
        // `a` and `b` share an observation but not their disabled actions.
        assert_eq!(DisabledActions::of(&model(true)), None);
        // An initial support over both hides them before any observation.
        let mut m = model(false);
        m.initial = vec![(0, 0.5), (1, 0.5)];
        assert_eq!(DisabledActions::of(&m), None);
        // No sink label: nothing to see.
        let mut m = model(false);
        m.labels.state.clear();
        assert_eq!(DisabledActions::of(&m), None);
    }
}
