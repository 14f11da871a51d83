//! The pure reachability shortcut: `F goal` and `stay U goal` with
//! propositional `stay` and `goal`, without an automaton.
//!
//! Such a formula holds on a run exactly when some state satisfies `goal` and
//! every earlier state satisfies `stay` (`F goal` is `true U goal`). So the
//! model itself, with `goal` states as success states and the states where
//! neither holds made absorbing (they are failures), is the reachability
//! problem; the paper notes this "does not require a state space
//! augmentation". The exploration stops at success and failure states.
//!
//! Only state labels can be read this way: the letter of step `t` also
//! contains the state–action labels of the action taken (see
//! [`crate::product`]), which a state cannot decide alone. If one of the
//! formula's propositions is a state–action label,
//! [`build_reachability`] returns [`LettersError::StateActionProposition`](crate::letters::LettersError::StateActionProposition)
//! and the caller falls back to the automaton product.
//!
//! Product states are the reachable model states, named as in the model;
//! their origin is `(model state, 0)`. Cost: linear in the reachable model.

use web_time::Instant;

use super::build::{check_model, state_costs, Index, Product, States};
use super::problem::{assemble, Naming, Partial};
use super::{ProductConfig, ProductError, ReachabilityProblem};
use crate::automaton::Letter;
use crate::graph::MdpBuilder;
use crate::letters::{LabelKinds, Letters};
use crate::model::{Distribution, Pomdp};

/// The reachability problem of `stay U goal` (with `stay` always true for
/// `F goal`), where `stay` and `goal` are predicates on letters over `aps`
/// (bit `i` of a letter is `aps[i]`).
///
/// Fails with [`LettersError::StateActionProposition`](crate::letters::LettersError::StateActionProposition) when an atom of `aps`
/// is a state–action label of `pomdp` (use the automaton product then), and
/// with [`LettersError::UnknownProposition`](crate::letters::LettersError::UnknownProposition) when it is no label at all.
pub fn build_reachability(
    pomdp: &Pomdp,
    aps: &[String],
    stay: &dyn Fn(Letter) -> bool,
    goal: &dyn Fn(Letter) -> bool,
    config: &ProductConfig,
) -> Result<ReachabilityProblem, ProductError> {
    let start = Instant::now();
    let letters = Letters::new(pomdp, aps, LabelKinds::StateOnly)?;
    check_model(pomdp)?;
    let is_goal: Vec<bool> = letters.state.iter().map(|&l| goal(l)).collect();
    let stops: Vec<bool> = letters
        .state
        .iter()
        .zip(&is_goal)
        .map(|(&l, &g)| g || !stay(l))
        .collect();

    let costs = state_costs(pomdp);
    let mut states = States::new(Index::new(pomdp.n_states(), 1, config), &costs, config);
    let mut initial = Distribution::new();
    for &(s, p) in &pomdp.initial {
        initial.push((states.intern(s, 0)?, p));
    }
    let mut b = MdpBuilder::new();
    let mut buf: Vec<(u32, f64)> = Vec::new();
    let mut next = 0;
    while next < states.model_state.len() {
        let s = states.model_state[next];
        for a in 0..pomdp.n_actions() as u32 {
            buf.clear();
            if stops[s as usize] {
                // Success or failure: the rest of the run does not matter.
                buf.push((next as u32, 1.0));
            } else {
                for (t, prob) in pomdp.transitions[a as usize].row(s as usize).iter() {
                    buf.push((states.intern(t, 0)?, prob));
                }
            }
            b.push_choice(a, buf.iter().copied());
        }
        b.finish_state();
        next += 1;
    }
    let success: Vec<bool> = states
        .model_state
        .iter()
        .map(|&s| is_goal[s as usize])
        .collect();
    let raw = Product {
        mdp: b.build(),
        model_state: states.model_state,
        aut_state: states.aut_state,
        initial,
    };
    let partial = Partial {
        automaton_states: 0,
        mecs: 0,
        product_seconds: start.elapsed().as_secs_f64(),
        mec_seconds: 0.0,
        shortcut: true,
        proxy_exact: true,
        avoid_disabled: None,
    };
    Ok(assemble(
        pomdp,
        raw,
        success,
        Naming::ModelOnly,
        partial,
        config,
    ))
}
