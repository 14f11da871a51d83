//! Breadth-first construction of the reachable product `P ⊗ R`, and the
//! entry point [`build`] from a model and an automaton to the reachability
//! problem.
//!
//! Product states are numbered in discovery order: the initial states
//! (`(s, δ(q0, L(s)))`, or `(s, q0)` where the automaton reads a
//! state–action label) first, in the order of the initial belief, then
//! breadth first.
//! Every product state has one choice per model action, in action order, so
//! choice `p · |A| + a` is action `a` of product state `p`. See the module
//! doc of [`crate::product`] for the label semantics.

use std::collections::HashMap;

use web_time::Instant;

use super::problem::{assemble, Naming, Partial};
use super::success::{closed_accepting, success_states};
use super::{ProductConfig, ProductError, ReachabilityProblem};
use crate::automaton::{Dra, MAX_APS};
use crate::graph::{Mdp, MdpBuilder};
use crate::letters::{LabelKinds, Letters, LettersError};
use crate::model::{DisabledActions, Distribution, Pomdp};
use crate::util::intern::{Budget, Exceeded, Meter};

/// The explored product, before the reduction to reachability: its MDP and
/// where each state comes from.
#[derive(Clone, Debug, PartialEq)]
pub struct Product {
    /// One choice per action and state, in action order.
    pub mdp: Mdp,
    /// The model state of each product state.
    pub model_state: Vec<u32>,
    /// The automaton state of each product state (0 without automaton).
    pub aut_state: Vec<u32>,
    /// The initial distribution over product states.
    pub initial: Distribution,
}

/// Builds the product of `pomdp` and `dra` and reduces `Pr^max(b0 ⊨ φ)` to
/// the reachability problem it defines.
///
/// Every proposition of `dra` must be a label (state or state–action) of
/// `pomdp`. Fails on a malformed automaton, a model with an empty transition
/// row, or a product over the limits of `config`.
pub fn build(
    pomdp: &Pomdp,
    dra: &Dra,
    config: &ProductConfig,
) -> Result<ReachabilityProblem, ProductError> {
    let start = Instant::now();
    let raw = explore(pomdp, dra, config)?;
    let product_seconds = start.elapsed().as_secs_f64();

    let start = Instant::now();
    let success = success_states(&raw.mdp, &raw.aut_state, dra);
    let (proxy_exact, avoid_disabled) = exactness(pomdp, &raw, dra, &success.success);
    let mec_seconds = start.elapsed().as_secs_f64();
    let partial = Partial {
        automaton_states: dra.n_states,
        mecs: success.mecs,
        product_seconds,
        mec_seconds,
        shortcut: false,
        proxy_exact,
        avoid_disabled,
    };
    Ok(assemble(
        pomdp,
        raw,
        success.success,
        Naming::WithAutomaton,
        partial,
        config,
    ))
}

/// Whether reaching success implies φ ("the proxy is exact"): when every
/// success state lies in a closed accepting set
/// ([`closed_accepting`]), for every continuation; failing that, when the
/// model has PRISM's sink for disabled actions, the agent sees them
/// ([`DisabledActions`]), no success state is the sink's, and every success
/// state lies in a set closed under the *enabled* actions, for every
/// continuation that avoids the disabled ones. Then the second value is the
/// disabled actions, which the plan's controller must replace
/// ([`crate::controller::avoid_disabled`]: it reaches success at least as
/// often and never enters the sink).
fn exactness(
    pomdp: &Pomdp,
    raw: &Product,
    dra: &Dra,
    success: &[bool],
) -> (bool, Option<DisabledActions>) {
    let covered = |closed: &[bool]| success.iter().zip(closed).all(|(&s, &c)| !s || c);
    if covered(&closed_accepting(&raw.mdp, &raw.aut_state, dra, &[])) {
        return (true, None);
    }
    let Some(disabled) = DisabledActions::of(pomdp) else {
        return (false, None);
    };
    let sink_succeeds = raw
        .model_state
        .iter()
        .zip(success)
        .any(|(&m, &s)| s && m == disabled.sink);
    if sink_succeeds {
        return (false, None);
    }
    // Choice `p · |A| + a` is action `a` of product state `p`.
    let skip: Vec<bool> = raw
        .model_state
        .iter()
        .flat_map(|&m| disabled.of_state[m as usize].iter().copied())
        .collect();
    if covered(&closed_accepting(&raw.mdp, &raw.aut_state, dra, &skip)) {
        (true, Some(disabled))
    } else {
        (false, None)
    }
}

/// Checks the automaton's table against its sizes.
fn check_automaton(dra: &Dra) -> Result<(), ProductError> {
    if dra.aps.len() > MAX_APS {
        return Err(LettersError::TooManyPropositions {
            given: dra.aps.len(),
            limit: MAX_APS,
        }
        .into());
    }
    let malformed = |reason: String| Err(ProductError::MalformedAutomaton { reason });
    if dra.n_states == 0 || dra.initial as usize >= dra.n_states {
        return malformed(format!(
            "initial state {} of {} states",
            dra.initial, dra.n_states
        ));
    }
    if dra.delta.len() != dra.n_states * dra.n_letters() {
        return malformed(format!(
            "table has {} entries, expected {} states × {} letters",
            dra.delta.len(),
            dra.n_states,
            dra.n_letters()
        ));
    }
    if let Some(&q) = dra.delta.iter().find(|&&q| q as usize >= dra.n_states) {
        return malformed(format!("successor {q} out of range"));
    }
    for pair in &dra.pairs {
        if let Some(&q) = pair
            .fin
            .iter()
            .chain(&pair.inf)
            .find(|&&q| q as usize >= dra.n_states)
        {
            return malformed(format!("acceptance state {q} out of range"));
        }
    }
    Ok(())
}

/// Checks that the model can be explored: actions, non-empty rows, an
/// initial belief.
pub(crate) fn check_model(pomdp: &Pomdp) -> Result<(), ProductError> {
    if pomdp.n_actions() == 0 {
        return Err(ProductError::NoActions);
    }
    if pomdp.initial.is_empty() {
        return Err(ProductError::EmptyInitialBelief);
    }
    for (a, t) in pomdp.transitions.iter().enumerate() {
        if let Some(s) = (0..t.n_rows()).find(|&s| t.row(s).is_empty()) {
            return Err(ProductError::EmptyTransitionRow {
                state: pomdp.states[s].clone(),
                action: pomdp.actions[a].clone(),
            });
        }
    }
    Ok(())
}

/// Bytes a product state of model state `s` will cost, conservatively: the
/// product MDP with its reverse edges, the reachability POMDP's transition
/// and observation rows and rewards, the MDP copy and the analyses' arrays.
pub(crate) fn state_costs(pomdp: &Pomdp) -> Vec<u64> {
    (0..pomdp.n_states())
        .map(|s| {
            let mut bytes = 128u64;
            for a in 0..pomdp.n_actions() {
                let t = pomdp.transitions[a].row(s).len() as u64;
                let o = pomdp.observation_probs[a].row(s).len() as u64;
                // Choice bookkeeping (~6 words), per-action rows and rewards.
                bytes += 64 + 48 * t + 12 * o;
            }
            bytes
        })
        .collect()
}

/// The map from `(model state, automaton state)` to product state.
pub(crate) enum Index {
    Dense { table: Vec<u32>, n_aut: usize },
    Sparse(HashMap<(u32, u32), u32>),
}

impl Index {
    /// Dense when the table has at most [`Index::MAX_DENSE`] cells and costs
    /// at most an eighth of the memory limit.
    pub(crate) fn new(n_model: usize, n_aut: usize, config: &ProductConfig) -> Index {
        let cells = (n_model as u64).saturating_mul(n_aut as u64);
        if cells <= Index::MAX_DENSE && cells.saturating_mul(4) <= config.max_bytes / 8 {
            Index::Dense {
                table: vec![u32::MAX; cells as usize],
                n_aut,
            }
        } else {
            Index::Sparse(HashMap::new())
        }
    }

    /// The most cells of a dense table (16 MiB of `u32`).
    const MAX_DENSE: u64 = 1 << 22;

    /// The bytes the index holds before any state is added.
    fn bytes(&self) -> u64 {
        match self {
            Index::Dense { table, .. } => 4 * table.len() as u64,
            Index::Sparse(_) => 0,
        }
    }

    fn get(&self, s: u32, q: u32) -> Option<u32> {
        match self {
            Index::Dense { table, n_aut } => {
                let v = table[s as usize * n_aut + q as usize];
                (v != u32::MAX).then_some(v)
            }
            Index::Sparse(m) => m.get(&(s, q)).copied(),
        }
    }

    fn insert(&mut self, s: u32, q: u32, p: u32) {
        match self {
            Index::Dense { table, n_aut } => table[s as usize * *n_aut + q as usize] = p,
            Index::Sparse(m) => {
                m.insert((s, q), p);
            }
        }
    }
}

/// The growing list of product states, with the limit checks.
pub(crate) struct States<'a> {
    pub index: Index,
    pub model_state: Vec<u32>,
    pub aut_state: Vec<u32>,
    costs: &'a [u64],
    meter: Meter,
}

impl<'a> States<'a> {
    pub(crate) fn new(index: Index, costs: &'a [u64], config: &'a ProductConfig) -> States<'a> {
        let budget = Budget {
            max_items: config.max_states,
            max_bytes: config.max_bytes,
        };
        States {
            meter: Meter::new(budget, index.bytes()),
            index,
            model_state: Vec::new(),
            aut_state: Vec::new(),
            costs,
        }
    }

    /// The product state `(s, q)`, added if new.
    pub(crate) fn intern(&mut self, s: u32, q: u32) -> Result<u32, ProductError> {
        if let Some(p) = self.index.get(s, q) {
            return Ok(p);
        }
        let p = self.model_state.len();
        self.meter
            .admit(self.costs[s as usize])
            .map_err(|e| match e {
                Exceeded::Items { limit } => ProductError::TooManyStates { limit },
                Exceeded::Bytes { estimated, limit } => {
                    ProductError::TooMuchMemory { estimated, limit }
                }
            })?;
        self.model_state.push(s);
        self.aut_state.push(q);
        self.index.insert(s, q, p as u32);
        Ok(p as u32)
    }
}

/// Explores the part of `pomdp ⊗ dra` reachable from the initial belief,
/// breadth first, within the limits of `config`.
pub fn explore(pomdp: &Pomdp, dra: &Dra, config: &ProductConfig) -> Result<Product, ProductError> {
    check_automaton(dra)?;
    let letters = Letters::new(pomdp, &dra.aps, LabelKinds::Both)?;
    check_model(pomdp)?;
    let costs = state_costs(pomdp);
    let index = Index::new(pomdp.n_states(), dra.n_states, config);
    let mut states = States::new(index, &costs, config);
    let mut initial = Distribution::new();
    for &(s, p) in &pomdp.initial {
        initial.push((states.intern(s, letters.start(dra, s))?, p));
    }
    let mut b = MdpBuilder::new();
    let mut buf: Vec<(u32, f64)> = Vec::new();
    let mut next = 0;
    while next < states.model_state.len() {
        let (s, q) = (states.model_state[next], states.aut_state[next]);
        for a in 0..pomdp.n_actions() as u32 {
            buf.clear();
            for (t, prob) in pomdp.transitions[a as usize].row(s as usize).iter() {
                buf.push((states.intern(t, letters.after(dra, q, s, a, t))?, prob));
            }
            b.push_choice(a, buf.iter().copied());
        }
        b.finish_state();
        next += 1;
    }
    Ok(Product {
        mdp: b.build(),
        model_state: states.model_state,
        aut_state: states.aut_state,
        initial,
    })
}
