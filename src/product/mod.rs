//! The product POMDP `P ⊗ R` of a model and a deterministic Rabin automaton,
//! its success states and the reachability problem it reduces `Pr^max(φ)` to.
//!
//! In the pipeline (formula → automaton → **product → MEC** → solver) this is
//! the reduction of the paper's section "From LTL satisfaction to
//! reachability" (Bouton, Tumova, Kochenderfer, AAAI 2020), following Baier
//! & Katoen, *Principles of Model Checking* (2008), §10.6.4:
//!
//! 1. [`build()`] explores the part of `S × Q` reachable from the initial
//!    belief, breadth first, with integer indices (module [`mod@build`]).
//! 2. The maximal end components of its underlying MDP are computed
//!    ([`crate::graph::mec`]) and, per Rabin pair, the accepting ones give the
//!    success states ([`success`]).
//! 3. The result is a plain [`Pomdp`](crate::model::Pomdp) at discount exactly 1 whose value is
//!    `Pr^max(b0 ⊨ φ)`, with sound bounds on the fully observable value of
//!    every state ([`problem`]). The solvers read only this; they know
//!    nothing about automata.
//!
//! For `F goal` and `stay U goal` with propositional `stay` and `goal`,
//! [`build_reachability`] skips the automaton entirely ([`reachability`]),
//! as the paper notes such formulas need no state space augmentation.
//! [`reduce()`] is the one entry point from a formula: it tries the shortcut,
//! and translates to an automaton when the shortcut does not apply.
//! [`fixtures`] holds tiny hand-built models with known values for tests.
//!
//! ## Label semantics: a state reads its letter on entry
//!
//! The letter read at step `t` is `L(s_t) ∪ L(s_t, a_t)`: the state's labels
//! plus the state–action labels of the action taken (RockSample's `good` and
//! `bad` hold on `sample`). Where no proposition of the automaton is a
//! state–action label, a product state reads its own letter on entry, as in
//! the paper: the initial product states are `(s, δ(q0, L(s)))` for
//! `s ∈ supp(b0)`, and `(s, q) --a--> (s', δ(q, L(s')))` with probability
//! `T(s' | s, a)`; so a product state's automaton state has read the letters
//! up to and including its own, `q_t = δ*(q0, L(s_0) … L(s_t))`.
//!
//! A state–action label cannot be read on entry (the action is not chosen
//! yet), so where the automaton reads one the product reads each letter on
//! leaving: the initial states are `(s, q0)` and
//! `(s, q) --a--> (s', δ(q, L(s) ∪ L(s, a)))`, `q_t` having read the letters
//! before step `t`. That product has one more layer of states, and a
//! co-safety formula satisfied at step `t` reaches its success states one
//! step later.
//!
//! Either way the automaton components of a product path
//! `(s_0, q_0) (s_1, q_1) …` are the automaton's run on the word
//! `L(s_0, a_0) L(s_1, a_1) …` (shifted by one letter on entry), and the path
//! is accepted exactly when that run is: acceptance is on infinite runs, so
//! no run changes verdict and no value changes. Reading on entry is the
//! smaller product: `(s, q) ↦ (s, δ(q, L(s)))` maps the other one onto it,
//! and states it merges (the grid world's agent on `A`, whether or not it
//! had been there before) would otherwise be distinct states with one
//! future, which the solvers would see as distinct beliefs (`gridworld:3`
//! with `!C U A & !C U B`: 39 product states instead of 46, a reachability
//! problem of 25 states instead of 34). The other analyses that build their
//! own products of a model and the automaton (`crate::chain`,
//! `crate::support`) read on leaving; their values are the same.
//!
//! The automaton is complete (a dense table), so no automaton edge is
//! missing. A model state without a transition for some action (an action not
//! enabled there) is rejected ([`ProductError::EmptyTransitionRow`]): model
//! validation forbids empty rows, and front ends with partial action sets
//! (PRISM) send disabled actions to a rejecting sink state of their own.
//!
//! Observations are the model's: the product state `(s', q')` reached by `a`
//! emits `O(o | s', a)`, so the automaton state is hidden, as in the paper
//! (it is a function of the history of states, not of observations).
//!
//! ## Cost
//! Exploration is `O(|reachable S × Q| · |A| · successors)` time; the index
//! from `(s, q)` to the product state is a dense table when `|S| · |Q|` is
//! small enough and a hash map otherwise. Limits on states and estimated bytes
//! ([`ProductConfig`]) refuse a product before it outgrows the browser.
//!
//! *Alternative rejected*: building all of `S × Q` and pruning afterwards:
//! for RockSample\[7,7\] with `F good & F exit & G !bad` most of it is
//! unreachable.
//!
//! **Architecture invariant.** The only module that sees both a model and an
//! automaton.

pub mod build;
pub mod fixtures;
pub mod problem;
pub mod reachability;
pub mod reduce;
pub mod success;

pub use build::{build, explore, Product};
pub use problem::{ProductStats, ReachabilityProblem};
pub use reachability::build_reachability;
pub use reduce::{reduce, ReduceError};

use crate::graph::IntervalConfig;
use crate::letters::LettersError;

/// Options of the product construction.
#[derive(Clone, Debug, PartialEq)]
pub struct ProductConfig {
    /// Refuse products with more reachable states than this. Default
    /// 10,000,000.
    pub max_states: usize,
    /// Refuse products whose estimated memory exceeds this many bytes (the
    /// product, the reachability POMDP and the analyses). Default 2 GiB, what
    /// a browser tab can hold.
    pub max_bytes: u64,
    /// Options of the sound MDP value iteration.
    pub interval: IntervalConfig,
}

impl Default for ProductConfig {
    fn default() -> ProductConfig {
        ProductConfig {
            max_states: 10_000_000,
            max_bytes: 2 << 30,
            interval: IntervalConfig::default(),
        }
    }
}

/// Why a product or reachability problem could not be built.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum ProductError {
    /// The formula's propositions cannot be read on the model ([`crate::letters`]).
    #[error(transparent)]
    Letters(#[from] LettersError),
    /// The automaton's table does not match its sizes.
    #[error("malformed automaton: {reason}")]
    MalformedAutomaton {
        /// What is wrong.
        reason: String,
    },
    /// A model state has no transition for an action.
    #[error("state `{state}` has no transition for action `{action}`")]
    EmptyTransitionRow {
        /// The state's name.
        state: String,
        /// The action's name.
        action: String,
    },
    /// The model has no action.
    #[error("the model has no action")]
    NoActions,
    /// The initial belief is empty.
    #[error("the initial belief is empty")]
    EmptyInitialBelief,
    /// The reachable product has more states than allowed.
    #[error("the product exceeds the limit of {limit} states")]
    TooManyStates {
        /// The limit ([`ProductConfig::max_states`]).
        limit: usize,
    },
    /// The reachable product would need more memory than allowed.
    #[error("the product needs more than {estimated} bytes, the limit is {limit}")]
    TooMuchMemory {
        /// The estimate when exploration stopped (a lower bound on the need).
        estimated: u64,
        /// The limit ([`ProductConfig::max_bytes`]).
        limit: u64,
    },
}
