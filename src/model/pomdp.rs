//! The sparse POMDP that every later stage reads.
//!
//! Names live only at the edges (parsers, printers); every hot path works on
//! integer indices: states, actions and observations are `u32` positions in
//! [`Pomdp::states`], [`Pomdp::actions`] and [`Pomdp::observations`].
//!
//! **Invariant.** A `Pomdp` handed to a later stage has passed
//! [`crate::model::validate`](fn@crate::model::validate): every transition and observation row sums to
//! one, indices are in range, the initial belief is a distribution.

use std::collections::BTreeMap;

use super::sparse::SparseMatrix;

/// A sparse belief or distribution: `(index, probability)` pairs sorted by
/// index, no duplicates, no zeros.
pub type Distribution = Vec<(u32, f64)>;

/// A partially observable Markov decision process with labelled states.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Pomdp {
    /// State names; a state's index is its position.
    pub states: Vec<String>,
    /// Action names.
    pub actions: Vec<String>,
    /// Observation names.
    pub observations: Vec<String>,
    /// The discount factor γ ∈ (0, 1]. Reachability problems use exactly 1.
    pub discount: f64,
    /// `transitions[a]`: row `s` is the distribution `T(· | s, a)` over next
    /// states.
    pub transitions: Vec<SparseMatrix>,
    /// `observation_probs[a]`: row `s'` is the distribution `O(· | s', a)`
    /// over observations made after `a` led to `s'`.
    pub observation_probs: Vec<SparseMatrix>,
    /// `rewards[a][s] = R(s, a)`, the expected immediate reward (a `.pomdp`
    /// file's `R: a : s : s' : o` entries reduced to their expectation).
    pub rewards: Vec<Vec<f64>>,
    /// The initial belief `b0`.
    pub initial: Distribution,
    /// Atomic-proposition labels.
    pub labels: Labels,
    /// Terminal (absorbing, zero-reward) states, sorted; may be empty.
    pub terminal: Vec<u32>,
}

/// Atomic propositions and where they hold.
///
/// A proposition may hold in states, or on state–action pairs (read when the
/// action is taken in that state: RockSample's `good` and `bad` hold on
/// `sample`). The letter the automaton reads at step `t` is
/// `{p | s_t ∈ state[p]} ∪ {p | (s_t, a_t) ∈ state_action[p]}`.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Labels {
    /// Proposition → sorted state indices where it holds.
    pub state: BTreeMap<String, Vec<u32>>,
    /// Proposition → sorted `(state, action)` pairs where it holds.
    pub state_action: BTreeMap<String, Vec<(u32, u32)>>,
}

impl Labels {
    /// Every proposition name, state and state–action ones together, sorted.
    pub fn names(&self) -> Vec<&str> {
        let mut v: Vec<&str> = self
            .state
            .keys()
            .chain(self.state_action.keys())
            .map(String::as_str)
            .collect();
        v.sort_unstable();
        v.dedup();
        v
    }

    /// Whether `name` is a proposition of the model.
    pub fn contains(&self, name: &str) -> bool {
        self.state.contains_key(name) || self.state_action.contains_key(name)
    }
}

impl Pomdp {
    /// `|S|`.
    pub fn n_states(&self) -> usize {
        self.states.len()
    }

    /// `|A|`.
    pub fn n_actions(&self) -> usize {
        self.actions.len()
    }

    /// `|O|`.
    pub fn n_observations(&self) -> usize {
        self.observations.len()
    }

    /// Stored non-zero transition probabilities, over all actions.
    pub fn transitions_nonzero(&self) -> usize {
        self.transitions.iter().map(SparseMatrix::nnz).sum()
    }
}
