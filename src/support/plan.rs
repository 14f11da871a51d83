//! Planning towards winning supports: the product with the support attached,
//! as a reachability problem the ordinary solvers maximise.
//!
//! The proxy's plan aims at the accepting end components of the product's
//! underlying MDP, which the agent may reach without knowing it is there
//! ("guess"). What the agent *can* exploit is a winning support: once its
//! support is in some `W_i`, the support strategy wins surely. The support is
//! observable, so "reach a support in `∪ W_i`" is an ordinary reachability
//! objective on the POMDP whose states are `(s, q, B, z)`: product state
//! `(s, q)`, the support `B` it lies in, and the last observation `z`, with
//!
//! `(s, q, B, ·) --a--> (s', δ(q, L(s) ∪ L(s, a)), succ(B, a, z), z)` with probability
//! `T(s'|s,a) · O(z|s',a)`
//!
//! and the deterministic observation `z`. Keeping `z` in the state makes the
//! observation a function of the state, and the belief of this POMDP after a
//! history is exactly the model's belief (the support is a function of the
//! same history). Successors beyond the support cap go to a rejecting sink
//! (value 0: sound). The target is every state whose support is winning.
//!
//! A plan for this problem reads only the model's observations, so it is a
//! controller on the model; [`super::Supports::combine`] then switches it to
//! the support strategy on entering `W_i`. Its value is proved by
//! [`crate::chain`], like every other candidate: nothing here needs to be
//! trusted. Cost: the augmented states (at most `Σ_B |B| · |Z|`, capped by
//! `max_states`) plus the solver's run.

use std::collections::HashMap;

use super::{Supports, EMPTY, OVER};
use crate::automaton::Dra;
use crate::graph::MdpBuilder;
use crate::letters::{LabelKinds, Letters};
use crate::model::{Distribution, Labels, Pomdp, SparseMatrix};
use crate::product::build::{check_model, Product};
use crate::product::problem::{assemble, Naming, Partial};
use crate::product::{ProductConfig, ProductError, ReachabilityProblem};

/// The reachability problem "reach a winning support" (see the module doc),
/// or `None` when no support is winning or the augmented model would exceed
/// `max_states`.
pub fn winning_support_problem(
    model: &Pomdp,
    dra: &Dra,
    supports: &Supports,
    max_states: usize,
) -> Result<Option<ReachabilityProblem>, ProductError> {
    let n_pairs = supports.allow.len();
    if (0..n_pairs).all(|i| supports.winning_count(i) == 0) {
        return Ok(None);
    }
    let letters = Letters::new(model, &dra.aps, LabelKinds::Both)?;
    check_model(model)?;
    let (n_a, n_o) = (model.n_actions(), model.n_observations());
    // Augmented states (product state id, support, last observation); the
    // last one is the rejecting sink.
    let mut index: HashMap<(u32, u32, u32), u32> = HashMap::new();
    let mut states: Vec<(u32, u32, u32)> = Vec::new();
    let mut target: Vec<bool> = Vec::new();
    let wins = |b: u32| supports.winning_pair(b).is_some();
    let mut intern = |key: (u32, u32, u32),
                      states: &mut Vec<(u32, u32, u32)>,
                      target: &mut Vec<bool>|
     -> Option<u32> {
        if let Some(&i) = index.get(&key) {
            return Some(i);
        }
        if states.len() >= max_states {
            return None;
        }
        index.insert(key, states.len() as u32);
        states.push(key);
        target.push(wins(key.1));
        Some(states.len() as u32 - 1)
    };
    let mut initial: Distribution = Vec::new();
    for &(s, p) in &model.initial {
        let id = supports
            .states_index(s, letters.start(dra, s))
            .expect("initial state in support 0");
        match intern((id, 0, 0), &mut states, &mut target) {
            Some(i) => initial.push((i, p)),
            None => return Ok(None),
        }
    }
    initial.sort_unstable_by_key(|e| e.0);
    let mut rows: Vec<Vec<Vec<(u32, f64)>>> = Vec::new();
    let mut next = 0;
    let sink = u32::MAX;
    while next < states.len() {
        let (p, b, _) = states[next];
        next += 1;
        let (s, q) = supports.states[p as usize];
        let mut per_action = Vec::with_capacity(n_a);
        for a in 0..n_a {
            let mut row: Vec<(u32, f64)> = Vec::new();
            if target[next - 1] {
                row.push((next as u32 - 1, 1.0));
                per_action.push(row);
                continue;
            }
            for (s2, pt) in model.transitions[a].row(s as usize).iter() {
                let q2 = letters.after(dra, q, s, a as u32, s2);
                for (z, po) in model.observation_probs[a].row(s2 as usize).iter() {
                    let b2 = supports.succ[b as usize][a * n_o + z as usize];
                    let t = if b2 == OVER || b2 == EMPTY {
                        sink
                    } else {
                        let p2 = supports
                            .states_index(s2, q2)
                            .expect("successor state in its support");
                        match intern((p2, b2, z), &mut states, &mut target) {
                            Some(t) => t,
                            None => return Ok(None),
                        }
                    };
                    row.push((t, pt * po));
                }
            }
            per_action.push(row);
        }
        rows.push(per_action);
    }
    // The sink is the last state.
    let n = states.len() + 1;
    let sink_id = states.len() as u32;
    let mut transitions = vec![SparseMatrix::with_cols(n); n_a];
    let mut observation_probs = vec![SparseMatrix::with_cols(n_o); n_a];
    let mut b = MdpBuilder::new();
    for (x, per_action) in rows.iter().enumerate() {
        for (a, row) in per_action.iter().enumerate() {
            let mut r: Vec<(u32, f64)> = row
                .iter()
                .map(|&(t, p)| (if t == sink { sink_id } else { t }, p))
                .collect();
            transitions[a].push_row(&mut r);
            let z = states[x].2;
            observation_probs[a].push_row(&mut [(z, 1.0)]);
            let built = transitions[a].row(x);
            b.push_choice(a as u32, built.iter());
        }
        b.finish_state();
    }
    for a in 0..n_a {
        transitions[a].push_row(&mut [(sink_id, 1.0)]);
        observation_probs[a].push_row(&mut [(0, 1.0)]);
        b.push_choice(a as u32, [(sink_id, 1.0)]);
    }
    b.finish_state();
    target.push(false);
    let aug = Pomdp {
        states: (0..n).map(|i| format!("x{i}")).collect(),
        actions: model.actions.clone(),
        observations: model.observations.clone(),
        discount: 1.0,
        transitions,
        observation_probs,
        rewards: vec![vec![0.0; n]; n_a],
        initial: initial.clone(),
        labels: Labels::default(),
        terminal: vec![sink_id],
    };
    let raw = Product {
        mdp: b.build(),
        model_state: (0..n as u32).collect(),
        aut_state: vec![0; n],
        initial,
    };
    let partial = Partial {
        automaton_states: dra.n_states,
        mecs: 0,
        product_seconds: 0.0,
        mec_seconds: 0.0,
        shortcut: false,
        proxy_exact: false,
        avoid_disabled: None,
    };
    Ok(Some(assemble(
        &aug,
        raw,
        target,
        Naming::ModelOnly,
        partial,
        &ProductConfig::default(),
    )))
}
