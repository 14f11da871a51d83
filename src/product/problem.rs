//! The reachability problem a product reduces to: a plain [`Pomdp`] at
//! discount exactly 1 whose optimal expected total reward from `b0` is
//! `Pr^max(b0 ⊨ φ)`, with sound bounds on its fully observable values.
//!
//! Construction from the explored product and its success states:
//!
//! - one extra absorbing state `done` (zero reward, a self loop on every
//!   action, and the one extra observation `done`, emitted only there);
//! - each success state gets reward 1 on every action and moves to `done`
//!   with probability 1, so reward 1 is collected exactly once, on being in
//!   success. An initial state that is already a success state therefore has
//!   value 1: `G !bad` on RockSample is 1 (the reference gets 0);
//! - graph `Prob0` states (success unreachable under every policy) become
//!   absorbing with reward 0;
//! - states no longer reachable from `b0` after these changes are dropped.
//!
//! The `done` observation only tells the agent that the reward was already
//! collected, so it cannot change the value. The bounds come from
//! [`crate::graph::interval_iteration`] on this POMDP's transitions with the
//! success states as target. Cost: linear in the product, plus the interval
//! iteration's sweeps.

use web_time::Instant;

use super::build::Product;
use super::ProductConfig;
use crate::graph::{interval_iteration, prob0_max, prob1_max, sound_expectation, Mdp};
use crate::model::{DisabledActions, Distribution, Labels, Pomdp, SparseMatrix};

/// The reachability problem: what the solvers read.
#[derive(Clone, Debug, PartialEq)]
pub struct ReachabilityProblem {
    /// The POMDP at discount 1: the reachable product states, then `done`
    /// (the last state). Its value from `initial` is `Pr^max(b0 ⊨ φ)`.
    pub pomdp: Pomdp,
    /// A sound upper bound on each state's fully observable MDP value
    /// (1 on success, 0 on `done` and `Prob0`).
    pub state_upper: Vec<f64>,
    /// A sound lower bound on each state's fully observable MDP value.
    pub state_lower: Vec<f64>,
    /// `(model state, automaton state)` of each product state, `None` for
    /// `done`. Without automaton (the shortcut) the automaton state is 0.
    pub origin: Vec<Option<(u32, u32)>>,
    /// Whether each state of `pomdp` is a success state.
    pub success: Vec<bool>,
    /// Whether reaching success implies φ whatever the agent does next
    /// (every success state lies in a set that every action keeps inside
    /// and that satisfies a Rabin pair: [`super::success::closed_accepting`];
    /// always true for the pure reachability shortcut). Then the
    /// reachability problem's lower bound is a lower bound on `Pr^max(φ)`;
    /// otherwise it bounds nothing about φ, only the upper bound does.
    pub proxy_exact: bool,
    /// The disabled actions, when `proxy_exact` holds only for controllers
    /// that never play them (PRISM's sink, seen by the agent: the module
    /// doc of [`crate::model::disabled`]); the plan's controller is then
    /// made to replace them ([`crate::controller::avoid_disabled`]).
    pub avoid_disabled: Option<DisabledActions>,
    /// Sizes and timings.
    pub stats: ProductStats,
}

impl ReachabilityProblem {
    /// Sound bounds `(lower, upper)` on the fully observable MDP value at the
    /// initial belief, `Σ_s b0(s) · V_MDP(s)`: an upper bound on the POMDP
    /// value `Pr^max(b0 ⊨ φ)`.
    pub fn mdp_value(&self) -> (f64, f64) {
        sound_expectation(&self.pomdp.initial, &self.state_lower, &self.state_upper)
    }

    /// The index of the `done` state.
    pub fn done(&self) -> u32 {
        self.pomdp.n_states() as u32 - 1
    }
}

/// Sizes and timings of a product construction.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct ProductStats {
    /// States of the automaton (0 for the pure reachability shortcut).
    pub automaton_states: usize,
    /// States of the explored product (before dropping the states that the
    /// absorbing success and `Prob0` states cut off; `done` not counted).
    pub product_states: usize,
    /// Maximal end components of the product's MDP (0 for the shortcut,
    /// which computes none).
    pub mecs: usize,
    /// Success states among the explored product states.
    pub success_states: usize,
    /// Explored product states with maximal success probability 0.
    pub prob0: usize,
    /// Explored product states with maximal success probability 1.
    pub prob1: usize,
    /// Seconds spent translating the formula (set by
    /// [`super::reduce()`]; 0 otherwise).
    pub automaton_seconds: f64,
    /// Seconds spent exploring the product.
    pub product_seconds: f64,
    /// Seconds spent on MECs, success states, `Prob0` and `Prob1` (the
    /// paper's "MEC" column).
    pub mec_seconds: f64,
    /// Seconds spent on the sound MDP values.
    pub mdp_seconds: f64,
    /// Gauss–Seidel sweeps of the interval iteration.
    pub mdp_iterations: usize,
    /// Whether the interval iteration reached its precision everywhere.
    pub mdp_converged: bool,
    /// Whether the pure reachability shortcut applied (no automaton).
    pub shortcut: bool,
}

/// How product states are named.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum Naming {
    /// `"<model state>_q<k>"`.
    WithAutomaton,
    /// The model state's name.
    ModelOnly,
}

/// The statistics known before assembly.
pub(crate) struct Partial {
    pub automaton_states: usize,
    pub mecs: usize,
    pub product_seconds: f64,
    pub mec_seconds: f64,
    pub shortcut: bool,
    pub proxy_exact: bool,
    pub avoid_disabled: Option<DisabledActions>,
}

/// Builds the reachability problem from an explored product.
pub(crate) fn assemble(
    model: &Pomdp,
    raw: Product,
    success: Vec<bool>,
    naming: Naming,
    partial: Partial,
    config: &ProductConfig,
) -> ReachabilityProblem {
    let start = Instant::now();
    let n_raw = raw.mdp.n_states();
    let n_actions = model.n_actions();
    let prob0 = prob0_max(&raw.mdp, &success);
    let prob1 = prob1_max(&raw.mdp, &success);
    let mec_seconds = partial.mec_seconds + start.elapsed().as_secs_f64();

    // Keep what stays reachable once success and Prob0 states are absorbing.
    let mut new_index = vec![u32::MAX; n_raw];
    let mut kept: Vec<u32> = Vec::new();
    for &(p, _) in &raw.initial {
        if new_index[p as usize] == u32::MAX {
            new_index[p as usize] = kept.len() as u32;
            kept.push(p);
        }
    }
    let mut next = 0;
    while next < kept.len() {
        let p = kept[next] as usize;
        next += 1;
        if success[p] || prob0[p] {
            continue;
        }
        for c in raw.mdp.choices(p) {
            for &t in raw.mdp.successors(c) {
                if new_index[t as usize] == u32::MAX {
                    new_index[t as usize] = kept.len() as u32;
                    kept.push(t);
                }
            }
        }
    }
    let n = kept.len() + 1;
    let done = kept.len() as u32;

    let mut transitions = vec![SparseMatrix::with_cols(n); n_actions];
    let mut observation_probs =
        vec![SparseMatrix::with_cols(model.n_observations() + 1); n_actions];
    let mut rewards = vec![vec![0.0; n]; n_actions];
    let done_obs = model.n_observations() as u32;
    let mut buf: Vec<(u32, f64)> = Vec::new();
    for (i, &p) in kept.iter().enumerate() {
        let p = p as usize;
        let s = raw.model_state[p] as usize;
        for a in 0..n_actions {
            buf.clear();
            if success[p] {
                buf.push((done, 1.0));
                rewards[a][i] = 1.0;
            } else if prob0[p] {
                buf.push((i as u32, 1.0));
            } else {
                let c = raw.mdp.choices(p).start + a;
                let probs = raw.mdp.probabilities(c);
                for (&t, &prob) in raw.mdp.successors(c).iter().zip(probs) {
                    buf.push((new_index[t as usize], prob));
                }
            }
            transitions[a].push_row(&mut buf);
            buf.clear();
            buf.extend(model.observation_probs[a].row(s).iter());
            observation_probs[a].push_row(&mut buf);
        }
    }
    for a in 0..n_actions {
        transitions[a].push_row(&mut [(done, 1.0)]);
        observation_probs[a].push_row(&mut [(done_obs, 1.0)]);
    }

    let initial: Distribution = raw
        .initial
        .iter()
        .map(|&(p, prob)| (new_index[p as usize], prob))
        .collect();
    let mut terminal: Vec<u32> = kept
        .iter()
        .enumerate()
        .filter(|&(_, &p)| prob0[p as usize])
        .map(|(i, _)| i as u32)
        .collect();
    terminal.push(done);

    let mut states: Vec<String> = kept
        .iter()
        .map(|&p| {
            let p = p as usize;
            let name = &model.states[raw.model_state[p] as usize];
            match naming {
                Naming::WithAutomaton => format!("{name}_q{}", raw.aut_state[p]),
                Naming::ModelOnly => name.clone(),
            }
        })
        .collect();
    let done_name = unique("done", &states);
    states.push(done_name);
    let mut observations = model.observations.clone();
    observations.push(unique("done", &observations));

    let labels = lift_labels(&model.labels, &kept, &raw.model_state, model.n_states());
    let new_success: Vec<bool> = kept
        .iter()
        .map(|&p| success[p as usize])
        .chain([false])
        .collect();
    let origin: Vec<Option<(u32, u32)>> = kept
        .iter()
        .map(|&p| Some((raw.model_state[p as usize], raw.aut_state[p as usize])))
        .chain([None])
        .collect();

    let pomdp = Pomdp {
        states,
        actions: model.actions.clone(),
        observations,
        discount: 1.0,
        transitions,
        observation_probs,
        rewards,
        initial,
        labels,
        terminal,
    };

    let start = Instant::now();
    let bounds = interval_iteration(
        &Mdp::from_transitions(&pomdp.transitions),
        &new_success,
        &config.interval,
    );
    let mdp_seconds = start.elapsed().as_secs_f64();
    let count = |v: &[bool]| v.iter().filter(|&&b| b).count();
    let stats = ProductStats {
        automaton_states: partial.automaton_states,
        product_states: n_raw,
        mecs: partial.mecs,
        success_states: count(&success),
        prob0: count(&prob0),
        prob1: count(&prob1),
        automaton_seconds: 0.0,
        product_seconds: partial.product_seconds,
        mec_seconds,
        mdp_seconds,
        mdp_iterations: bounds.iterations,
        mdp_converged: bounds.converged,
        shortcut: partial.shortcut,
    };
    ReachabilityProblem {
        pomdp,
        state_upper: bounds.upper,
        state_lower: bounds.lower,
        origin,
        success: new_success,
        proxy_exact: partial.proxy_exact,
        avoid_disabled: partial.avoid_disabled,
        stats,
    }
}

/// `base`, or `base` followed by underscores until no name in `taken` has it.
fn unique(base: &str, taken: &[String]) -> String {
    let mut name = base.to_string();
    while taken.contains(&name) {
        name.push('_');
    }
    name
}

/// The model's labels on the kept product states (`done` has none).
fn lift_labels(labels: &Labels, kept: &[u32], model_state: &[u32], n_model: usize) -> Labels {
    // Model state → kept product states, in CSR form.
    let mut offsets = vec![0usize; n_model + 1];
    for &p in kept {
        offsets[model_state[p as usize] as usize + 1] += 1;
    }
    for i in 0..n_model {
        offsets[i + 1] += offsets[i];
    }
    let mut fill = offsets.clone();
    let mut copies = vec![0u32; kept.len()];
    for (i, &p) in kept.iter().enumerate() {
        let s = model_state[p as usize] as usize;
        copies[fill[s]] = i as u32;
        fill[s] += 1;
    }
    let of = |s: u32| &copies[offsets[s as usize]..offsets[s as usize + 1]];
    let mut out = Labels::default();
    for (name, states) in &labels.state {
        let mut v: Vec<u32> = states.iter().flat_map(|&s| of(s).iter().copied()).collect();
        v.sort_unstable();
        out.state.insert(name.clone(), v);
    }
    for (name, pairs) in &labels.state_action {
        let mut v: Vec<(u32, u32)> = pairs
            .iter()
            .flat_map(|&(s, a)| of(s).iter().map(move |&p| (p, a)))
            .collect();
        v.sort_unstable();
        out.state_action.insert(name.clone(), v);
    }
    out
}
