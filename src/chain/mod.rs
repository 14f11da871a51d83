//! Exact evaluation of a finite-state controller: the probability that it
//! satisfies φ, certified.
//!
//! This is what makes Pomcheck's lower bound a bound on `Pr^max(b0 ⊨ φ)`
//! itself, for every formula. The paper's reduction (reach the accepting end
//! components of the product's underlying MDP) bounds φ only from above on a
//! POMDP: inside such a component the agent may not know how to stay
//! (`ltl-semantics.md` §1). A controller `C` never reads hidden states, so
//! `Pr^C(φ) ≤ Pr^max(φ)`, and `Pr^C(φ)` can be computed on a finite Markov
//! chain (Junges et al., UAI 2018; Carr, Jansen & Topcu, JAIR 2021):
//!
//! 1. [`build`] explores the chain on reachable triples `(s, q, n)` — model
//!    state, automaton state, controller node — from `(s, q0, n0)`,
//!    `s ∈ supp b0`, with
//!    `P((s,q,n) → (s',q',n')) = Σ_a act(n)(a) · T(s'|s,a) · Σ_{z: η(n,a,z)=n'} O(z|s',a)`
//!    and `q0`, `q'` by the product's labelling convention ([`crate::product`]:
//!    `q' = δ(q, L(s'))` where states read their letter on entry, and
//!    `δ(q, L(s) ∪ L(s, a))` where a proposition is a state–action label).
//! 2. Its bottom SCCs ([`crate::util::scc`]); a BSCC is accepting iff for
//!    some Rabin pair it meets `K_i` and misses `L_i`. Almost every run ends
//!    in a BSCC and visits all of it infinitely often, so `Pr^C(φ)` is the
//!    probability of reaching accepting BSCCs.
//! 3. [`solve`] computes it by interval iteration, one SCC at a time in
//!    reverse topological order (`topological.rs`: the states that cannot
//!    reach an accepting BSCC fixed at 0 by graph search, then two monotone
//!    sequences with the outward rounding of [`crate::graph::interval`]). A
//!    chain has no end components besides its BSCCs, which are fixed at 0 or
//!    1, so the two sequences converge to the one solution; the bracket is
//!    sound at every sweep, so a capped run still gives a certified (wider)
//!    interval.
//!
//! Cost: `O(states · |act| · successors · observations)` to build; to solve,
//! one SCC decomposition and per component its sweeps times its edges. Sizes are checked while exploring
//! ([`ChainConfig::max_states`], [`ChainConfig::max_bytes`]): a chain over
//! the limit is an error, and the caller prints the best bound it *did*
//! certify, never an uncertified one.
//!
//! Small chains whose probabilities are simple fractions also get their
//! exact value as a fraction ([`exact`]: `1/2`, not `0.4999999999999989`).
//!
//! *Alternative rejected*: exact rational elimination for every chain.
//! Exact, but cubic; interval iteration to `1e-12` with proven rounding meets
//! the same standard as the rest of the solver at a fraction of the cost.
//!
//! **Architecture invariant.** With [`crate::product`], the only module that
//! sees a model and an automaton together.

pub mod exact;
mod topological;

pub use exact::{exact_state_values, exact_value, Fraction};

use std::collections::HashMap;

use web_time::Instant;

use crate::automaton::Dra;
use crate::controller::{Controller, ControllerError};
use crate::graph::{
    sound_expectation, strongly_connected_components, IntervalConfig, Mdp, MdpBuilder,
};
use crate::letters::{LabelKinds, Letters};
use crate::model::Pomdp;
use crate::product::build::check_model;
use crate::product::ProductError;
use crate::util::intern::{Budget, Exceeded, Interner};

/// Limits and precision of an evaluation.
#[derive(Clone, Debug, PartialEq)]
pub struct ChainConfig {
    /// Refuse chains with more states (default 5,000,000).
    pub max_states: usize,
    /// Refuse chains whose estimated memory exceeds this (default 1 GiB).
    pub max_bytes: u64,
    /// Interval iteration options (default precision `1e-12`).
    pub interval: IntervalConfig,
    /// The most edge visits of the interval iteration (default `2·10⁹`, a few
    /// seconds): sweeps are capped at this over the chain's edges (at least
    /// 100). A capped iteration still brackets the value soundly, only wider;
    /// slowly mixing chains (long patrol loops) would otherwise sweep for
    /// minutes towards `1e-12`.
    pub max_work: u64,
}

impl Default for ChainConfig {
    fn default() -> ChainConfig {
        ChainConfig {
            max_states: 5_000_000,
            max_bytes: 1 << 30,
            interval: IntervalConfig {
                epsilon: 1e-12,
                max_iterations: 1_000_000,
            },
            max_work: 2_000_000_000,
        }
    }
}

/// Why a controller could not be evaluated.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum ChainError {
    /// The controller is malformed.
    #[error("controller: {0}")]
    Controller(#[from] ControllerError),
    /// The model and automaton do not fit together.
    #[error(transparent)]
    Product(#[from] ProductError),
    /// The chain has more states than allowed.
    #[error("the controller's Markov chain exceeds the limit of {limit} states")]
    TooManyStates {
        /// The limit.
        limit: usize,
    },
    /// The chain would need more memory than allowed.
    #[error(
        "the controller's Markov chain needs more than {estimated} bytes, the limit is {limit}"
    )]
    TooMuchMemory {
        /// The estimate when exploration stopped.
        estimated: u64,
        /// The limit.
        limit: u64,
    },
}

/// The explored chain.
#[derive(Clone, Debug)]
pub struct Chain {
    /// One choice per state: the chain's transition rows.
    pub mdp: Mdp,
    /// `(model state, automaton state, node)` of each chain state.
    pub triple: Vec<(u32, u32, u32)>,
    /// The initial distribution over chain states.
    pub initial: Vec<(u32, f64)>,
    /// Whether each state lies in an accepting BSCC.
    pub accepting: Vec<bool>,
    /// Whether each state lies in a BSCC (accepting or not).
    pub bottom: Vec<bool>,
    /// Bottom SCCs, and how many of them are accepting.
    pub bsccs: usize,
    /// Accepting bottom SCCs.
    pub accepting_bsccs: usize,
    /// The `(node, action, observation)` moves with positive probability.
    pub used: Vec<(u32, u32, u32)>,
    index: HashMap<(u32, u32, u32), u32>,
}

impl Chain {
    /// The chain state of `(s, q, n)`, if reachable.
    pub fn state(&self, s: u32, q: u32, n: u32) -> Option<u32> {
        self.index.get(&(s, q, n)).copied()
    }

    /// The controller nodes that occur in the chain, sorted.
    pub fn nodes(&self) -> Vec<u32> {
        let mut v: Vec<u32> = self.triple.iter().map(|t| t.2).collect();
        v.sort_unstable();
        v.dedup();
        v
    }
}

/// The certified probability that a controller satisfies φ.
#[derive(Clone, Debug, PartialEq)]
pub struct Evaluation {
    /// A certified lower bound on `Pr^C(b0 ⊨ φ)`.
    pub lower: f64,
    /// A certified upper bound on `Pr^C(b0 ⊨ φ)`.
    pub upper: f64,
    /// Chain states.
    pub states: usize,
    /// Chain transitions.
    pub transitions: usize,
    /// Bottom SCCs.
    pub bsccs: usize,
    /// Accepting bottom SCCs.
    pub accepting_bsccs: usize,
    /// Whether the interval iteration reached its precision.
    pub converged: bool,
    /// The exact value as a fraction, for small chains whose probabilities
    /// are simple fractions ([`exact`]).
    pub exact: Option<Fraction>,
    /// Seconds to build and solve.
    pub seconds: f64,
}

/// Bytes one chain state costs, conservatively: the index entry, the triple,
/// the MDP's per-state and per-choice arrays and the analyses' flags.
const BYTES_PER_STATE: u64 = 160;
/// Bytes one chain transition costs (successor, probability, reverse edge).
const BYTES_PER_EDGE: u64 = 32;

/// Explores the Markov chain of `controller` on `model ⊗ dra`.
pub fn build(
    model: &Pomdp,
    dra: &Dra,
    controller: &Controller,
    config: &ChainConfig,
) -> Result<Chain, ChainError> {
    controller.validate()?;
    if controller.n_actions != model.n_actions()
        || controller.n_observations != model.n_observations()
    {
        return Err(ControllerError::WrongShape {
            what: "the controller's actions × observations".into(),
            given: controller.n_actions * controller.n_observations,
            expected: model.n_actions() * model.n_observations(),
        }
        .into());
    }
    let letters = Letters::new(model, &dra.aps, LabelKinds::Both).map_err(ProductError::from)?;
    check_model(model)?;
    let mut states: Interner<(u32, u32, u32)> = Interner::new(
        Budget {
            max_items: config.max_states,
            max_bytes: config.max_bytes,
        },
        BYTES_PER_STATE,
    );
    let mut initial: Vec<(u32, f64)> = Vec::new();
    for &(s, p) in &model.initial {
        let i = states.intern((s, letters.start(dra, s), controller.initial))?;
        initial.push((i, p));
    }
    let n_o = controller.n_observations;
    let mut used: std::collections::HashSet<(u32, u32, u32)> = Default::default();
    let mut b = MdpBuilder::new();
    let mut row: Vec<(u32, f64)> = Vec::new();
    let mut next = 0;
    while next < states.len() {
        let (s, q, n) = states.keys()[next];
        row.clear();
        let node = &controller.nodes[n as usize];
        for &(a, pa) in &node.act {
            let obs = &model.observation_probs[a as usize];
            for (s2, pt) in model.transitions[a as usize].row(s as usize).iter() {
                let q2 = letters.after(dra, q, s, a, s2);
                for (z, po) in obs.row(s2 as usize).iter() {
                    let n2 = node.next[a as usize * n_o + z as usize];
                    used.insert((n, a, z));
                    let t = states.intern((s2, q2, n2))?;
                    row.push((t, pa * pt * po));
                }
            }
        }
        row.sort_unstable_by_key(|e| e.0);
        let mut merged: Vec<(u32, f64)> = Vec::with_capacity(row.len());
        for &(t, p) in &row {
            match merged.last_mut() {
                Some(last) if last.0 == t => last.1 += p,
                _ => merged.push((t, p)),
            }
        }
        states.charge(BYTES_PER_EDGE * merged.len() as u64)?;
        b.push_choice(0, merged);
        b.finish_state();
        next += 1;
    }
    let mdp = b.build();
    let (index, triple) = states.into_parts();
    let (bottom, accepting, bsccs, accepting_bsccs) = classify(&mdp, &triple, dra);
    let mut used: Vec<(u32, u32, u32)> = used.into_iter().collect();
    used.sort_unstable();
    Ok(Chain {
        mdp,
        triple,
        initial,
        accepting,
        bottom,
        bsccs,
        accepting_bsccs,
        used,
        index,
    })
}

impl From<Exceeded> for ChainError {
    fn from(e: Exceeded) -> ChainError {
        match e {
            Exceeded::Items { limit } => ChainError::TooManyStates { limit },
            Exceeded::Bytes { estimated, limit } => ChainError::TooMuchMemory { estimated, limit },
        }
    }
}

/// Bottom SCCs and the accepting ones: `(in a BSCC, in an accepting BSCC,
/// BSCC count, accepting count)`.
fn classify(
    mdp: &Mdp,
    triple: &[(u32, u32, u32)],
    dra: &Dra,
) -> (Vec<bool>, Vec<bool>, usize, usize) {
    let n = mdp.n_states();
    let graph = mdp.digraph();
    let sccs = strongly_connected_components(&graph, &vec![true; n]);
    let k = sccs.count;
    let mut leaves = vec![false; k];
    for s in 0..n {
        let c = sccs.component[s];
        if graph
            .successors(s)
            .iter()
            .any(|&t| sccs.component[t as usize] != c)
        {
            leaves[c as usize] = true;
        }
    }
    // Per component and pair: meets K, meets L.
    let pairs = dra.pairs.len();
    let mut meets_k = vec![false; k * pairs];
    let mut meets_l = vec![false; k * pairs];
    let mut fin = vec![vec![false; dra.n_states]; pairs];
    let mut inf = vec![vec![false; dra.n_states]; pairs];
    for (i, pair) in dra.pairs.iter().enumerate() {
        for &q in &pair.fin {
            fin[i][q as usize] = true;
        }
        for &q in &pair.inf {
            inf[i][q as usize] = true;
        }
    }
    for (s, &(_, q, _)) in triple.iter().enumerate() {
        let c = sccs.component[s] as usize;
        let q = q as usize;
        for i in 0..pairs {
            meets_k[c * pairs + i] |= inf[i][q];
            meets_l[c * pairs + i] |= fin[i][q];
        }
    }
    let good: Vec<bool> = (0..k)
        .map(|c| {
            !leaves[c] && (0..pairs).any(|i| meets_k[c * pairs + i] && !meets_l[c * pairs + i])
        })
        .collect();
    let bottom: Vec<bool> = (0..n)
        .map(|s| !leaves[sccs.component[s] as usize])
        .collect();
    let accepting: Vec<bool> = (0..n).map(|s| good[sccs.component[s] as usize]).collect();
    let bsccs = leaves.iter().filter(|&&l| !l).count();
    let accepting_bsccs = good.iter().filter(|&&g| g).count();
    (bottom, accepting, bsccs, accepting_bsccs)
}

/// The certified probability of reaching an accepting BSCC from the chain's
/// initial distribution.
pub fn solve(chain: &Chain, config: &ChainConfig) -> Evaluation {
    let start = Instant::now();
    let bounds = topological::reach_bounds(
        &chain.mdp,
        &chain.accepting,
        config.interval.epsilon,
        config.interval.max_iterations,
        config.max_work,
    );
    let (lower, upper) = sound_expectation(&chain.initial, &bounds.lower, &bounds.upper);
    Evaluation {
        lower: lower.max(0.0),
        upper: upper.min(1.0),
        states: chain.mdp.n_states(),
        transitions: chain.mdp.n_edges(),
        bsccs: chain.bsccs,
        accepting_bsccs: chain.accepting_bsccs,
        converged: bounds.converged,
        exact: exact_value(chain),
        seconds: start.elapsed().as_secs_f64(),
    }
}

/// Certified brackets on every chain state's own value: the probability of
/// reaching an accepting BSCC from that state (the same interval iteration
/// as [`solve`], whose answer is their expectation under the initial
/// distribution). A read-only view for callers that start the controller
/// elsewhere than at `b0` (the page's Play mode: "play `a`, then run the
/// controller from node `n`").
#[derive(Clone, Debug, PartialEq)]
pub struct StateValues {
    /// Per chain state, a certified lower bound on its value.
    pub lower: Vec<f64>,
    /// Per chain state, a certified upper bound on its value.
    pub upper: Vec<f64>,
    /// Whether every bracket reached the precision.
    pub converged: bool,
}

/// The per-state brackets of `chain` (see [`StateValues`]).
pub fn state_values(chain: &Chain, config: &ChainConfig) -> StateValues {
    let b = topological::reach_bounds(
        &chain.mdp,
        &chain.accepting,
        config.interval.epsilon,
        config.interval.max_iterations,
        config.max_work,
    );
    StateValues {
        lower: b.lower,
        upper: b.upper,
        converged: b.converged,
    }
}

/// Builds and solves: the certified `Pr^C(b0 ⊨ φ)` and the chain.
pub fn evaluate(
    model: &Pomdp,
    dra: &Dra,
    controller: &Controller,
    config: &ChainConfig,
) -> Result<(Evaluation, Chain), ChainError> {
    let start = Instant::now();
    let chain = build(model, dra, controller, config)?;
    let mut e = solve(&chain, config);
    e.seconds = start.elapsed().as_secs_f64();
    Ok((e, chain))
}
