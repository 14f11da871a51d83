//! Graph analyses of the product's underlying MDP: strongly connected
//! components, maximal end components, `Prob0`/`Prob1` and sound
//! reachability values.
//!
//! In the pipeline (formula → automaton → product → **MEC** → solver) this
//! module answers the purely combinatorial and fully observable questions the
//! product needs: which states form end components ([`mec`]), from which
//! states a target is reachable with probability zero or one ([`reach`]), and
//! certified bounds on the maximal reachability probability ([`interval`]),
//! which are both an upper bound on the POMDP value and the solvers' upper
//! bound initialisation.
//!
//! Everything works on one compact type, [`Mdp`]: the *choices* of each state
//! (an action together with its successor distribution) in compressed sparse
//! rows, plus the reverse edges (for each state, the choices that can reach
//! it). Building it costs one pass over the transitions; every analysis is
//! then `O(choices + edges)` per round, with explicit stacks and queues, so a
//! product of 100,000 states cannot overflow the call stack.
//!
//! *Alternative rejected*: running the analyses on `petgraph` graphs. Its
//! `tarjan_scc` is recursive (`petgraph` 0.8 documents it as such), and a
//! graph per MEC round would copy the edges each time; the hand-written
//! iterative Tarjan in [`crate::util::scc`] reads the CSR arrays directly. The tests check
//! it against `petgraph::algo::kosaraju_scc`.
//!
//! **Architecture invariant.** Sees transition structure only, never labels,
//! automata or observations.

pub mod interval;
pub mod mec;
pub mod reach;

pub use crate::util::scc::{strongly_connected_components, Digraph, Sccs};
pub use interval::{interval_iteration, sound_expectation, IntervalConfig, MdpBounds};
pub use mec::{maximal_end_components, Mecs};
pub use reach::{prob0_max, prob1_max};

use std::ops::Range;

use crate::model::SparseMatrix;

/// A finite MDP as the graph analyses see it: for each state a list of
/// choices, each an action index with a distribution over successors.
///
/// Choices are numbered consecutively: state `s` owns the choices
/// [`Mdp::choices`]`(s)`. A state with no choice is a deadlock: it is in no
/// end component and reaches no other state.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Mdp {
    n_states: usize,
    /// `choice_offsets[s]..choice_offsets[s + 1]` are the choices of `s`.
    choice_offsets: Vec<usize>,
    /// The action of each choice.
    choice_action: Vec<u32>,
    /// The state owning each choice.
    choice_state: Vec<u32>,
    /// `succ_offsets[c]..succ_offsets[c + 1]` are the entries of choice `c`.
    succ_offsets: Vec<usize>,
    succ: Vec<u32>,
    prob: Vec<f64>,
    /// `pred_offsets[s]..pred_offsets[s + 1]` index `pred_choice`: the
    /// choices with `s` among their successors (each once).
    pred_offsets: Vec<usize>,
    pred_choice: Vec<u32>,
}

/// Builds an [`Mdp`] state by state, choice by choice.
#[derive(Clone, Debug, Default)]
pub struct MdpBuilder {
    mdp: Mdp,
}

impl MdpBuilder {
    /// An empty builder.
    pub fn new() -> MdpBuilder {
        MdpBuilder {
            mdp: Mdp {
                choice_offsets: vec![0],
                succ_offsets: vec![0],
                ..Mdp::default()
            },
        }
    }

    /// Adds a choice with `action` to the state being built. Entries must
    /// have distinct successors and positive probabilities (callers pass
    /// sparse rows, which have both properties).
    pub fn push_choice(&mut self, action: u32, entries: impl IntoIterator<Item = (u32, f64)>) {
        let m = &mut self.mdp;
        m.choice_action.push(action);
        m.choice_state.push(m.n_states as u32);
        for (t, p) in entries {
            m.succ.push(t);
            m.prob.push(p);
        }
        m.succ_offsets.push(m.succ.len());
    }

    /// Closes the current state: the choices pushed since the last call
    /// belong to it.
    pub fn finish_state(&mut self) {
        let m = &mut self.mdp;
        m.n_states += 1;
        m.choice_offsets.push(m.choice_action.len());
    }

    /// The number of states finished so far.
    pub fn n_states(&self) -> usize {
        self.mdp.n_states
    }

    /// Finishes the MDP and builds its reverse edges.
    ///
    /// # Panics
    /// When a successor index is not a finished state (a bug in the caller).
    pub fn build(mut self) -> Mdp {
        self.mdp.build_predecessors();
        self.mdp
    }
}

impl Mdp {
    /// The MDP whose choices at `s` are the non-empty rows `s` of
    /// `transitions[a]`, in action order.
    pub fn from_transitions(transitions: &[SparseMatrix]) -> Mdp {
        let n = transitions.first().map_or(0, SparseMatrix::n_rows);
        let mut b = MdpBuilder::new();
        for s in 0..n {
            for (a, t) in transitions.iter().enumerate() {
                let row = t.row(s);
                if !row.is_empty() {
                    b.push_choice(a as u32, row.iter());
                }
            }
            b.finish_state();
        }
        b.build()
    }

    fn build_predecessors(&mut self) {
        let n = self.n_states;
        let mut count = vec![0usize; n + 1];
        for c in 0..self.n_choices() {
            for &t in self.successors(c) {
                assert!((t as usize) < n, "successor {t} out of range");
                count[t as usize + 1] += 1;
            }
        }
        for i in 0..n {
            count[i + 1] += count[i];
        }
        let mut fill = count.clone();
        let mut pred = vec![0u32; count[n]];
        for c in 0..self.n_choices() {
            let (a, b) = (self.succ_offsets[c], self.succ_offsets[c + 1]);
            for &t in &self.succ[a..b] {
                pred[fill[t as usize]] = c as u32;
                fill[t as usize] += 1;
            }
        }
        self.pred_offsets = count;
        self.pred_choice = pred;
    }

    /// The number of states.
    pub fn n_states(&self) -> usize {
        self.n_states
    }

    /// The number of choices, over all states.
    pub fn n_choices(&self) -> usize {
        self.choice_action.len()
    }

    /// The number of stored transition entries, over all choices.
    pub fn n_edges(&self) -> usize {
        self.succ.len()
    }

    /// The choices of state `s`.
    pub fn choices(&self, s: usize) -> Range<usize> {
        self.choice_offsets[s]..self.choice_offsets[s + 1]
    }

    /// The action index of choice `c`.
    pub fn action(&self, c: usize) -> u32 {
        self.choice_action[c]
    }

    /// The state that owns choice `c`.
    pub fn state_of(&self, c: usize) -> u32 {
        self.choice_state[c]
    }

    /// The successors of choice `c`.
    pub fn successors(&self, c: usize) -> &[u32] {
        &self.succ[self.succ_offsets[c]..self.succ_offsets[c + 1]]
    }

    /// The probabilities of choice `c`, parallel to [`Mdp::successors`].
    pub fn probabilities(&self, c: usize) -> &[f64] {
        &self.prob[self.succ_offsets[c]..self.succ_offsets[c + 1]]
    }

    /// The choices that have `s` among their successors.
    pub fn predecessors(&self, s: usize) -> &[u32] {
        &self.pred_choice[self.pred_offsets[s]..self.pred_offsets[s + 1]]
    }

    /// The graph of every edge, over all choices of each state.
    pub fn digraph(&self) -> Digraph {
        let n = self.n_states();
        let mut offsets = Vec::with_capacity(n + 1);
        let mut targets = Vec::with_capacity(self.n_edges());
        offsets.push(0);
        for s in 0..n {
            for c in self.choices(s) {
                targets.extend_from_slice(self.successors(c));
            }
            offsets.push(targets.len());
        }
        Digraph { offsets, targets }
    }
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;

    /// A choice of a test MDP: `(state, action, [(successor, probability)])`.
    pub(crate) type Choice<'a> = (u32, u32, &'a [(u32, f64)]);

    /// An MDP from its choices.
    pub(crate) fn mdp(n: usize, choices: &[Choice]) -> Mdp {
        let mut b = MdpBuilder::new();
        for s in 0..n as u32 {
            for (_, a, e) in choices.iter().filter(|c| c.0 == s) {
                b.push_choice(*a, e.iter().copied());
            }
            b.finish_state();
        }
        b.build()
    }

    #[test]
    fn predecessors_list_each_choice_reaching_a_state() {
        let m = mdp(
            3,
            &[
                (0, 0, &[(1, 0.5), (2, 0.5)]),
                (0, 1, &[(0, 1.0)]),
                (1, 0, &[(2, 1.0)]),
                (2, 0, &[(2, 1.0)]),
            ],
        );
        assert_eq!(m.n_choices(), 4);
        assert_eq!(m.choices(0), 0..2);
        assert_eq!(m.predecessors(2), &[0, 2, 3]);
        assert_eq!(m.predecessors(0), &[1]);
        assert_eq!(m.state_of(2), 1);
    }

    #[test]
    fn from_transitions_skips_empty_rows() {
        let t0 = SparseMatrix::from_rows(2, vec![vec![(1, 1.0)], vec![]]);
        let t1 = SparseMatrix::from_rows(2, vec![vec![(0, 1.0)], vec![(1, 1.0)]]);
        let m = Mdp::from_transitions(&[t0, t1]);
        assert_eq!(m.choices(0).len(), 2);
        assert_eq!(m.choices(1).len(), 1);
        assert_eq!(m.action(m.choices(1).start), 1);
    }
}
