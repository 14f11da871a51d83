//! Success states: the states of the product's accepting end components.
//!
//! A run of the product is accepted when, for some Rabin pair
//! `(Fin L_i, Inf K_i)`, it visits automaton states in `L_i` finitely often
//! and states in `K_i` infinitely often. Almost surely a run ends up in an end
//! component and visits all of it infinitely often, so
//! `Pr^max(φ) = Pr^max(◇ success)` where `success` is the union of the
//! *accepting* end components: those that avoid `L_i` and meet `K_i` for some
//! `i` (Baier & Katoen, *Principles of Model Checking*, Theorem 10.127).
//!
//! Per pair we remove the product states whose automaton state is in `L_i`,
//! compute the MECs of what remains, and keep those with a state whose
//! automaton state is in `K_i`. An end component avoiding `L_i` lies inside a
//! MEC of the whole product, so the search is restricted to the states of
//! those MECs; a pair with empty `L_i` reuses the whole product's MECs. Cost:
//! one MEC decomposition, plus one per pair with non-empty `L_i`.
//!
//! *Alternative rejected* (the reference implementation's): accept a whole
//! MEC when its automaton states meet `K_i` and miss `L_i`. It misses the
//! accepting end components *inside* a MEC that meets `L_i`
//! (`tests/product_success.rs` has a model where it gives 0 instead of 1).

use crate::automaton::Dra;
use crate::graph::{maximal_end_components, Mdp, Mecs};

/// The success states and the number of MECs of the whole product.
#[derive(Clone, Debug, PartialEq)]
pub struct Success {
    /// Whether each product state is in an accepting end component.
    pub success: Vec<bool>,
    /// The number of MECs of the product's MDP.
    pub mecs: usize,
}

/// The success states of a product MDP whose state `p` carries automaton
/// state `aut_state[p]`.
pub fn success_states(mdp: &Mdp, aut_state: &[u32], dra: &Dra) -> Success {
    let n = mdp.n_states();
    let all = maximal_end_components(mdp, &vec![true; n]);
    let in_mec: Vec<bool> = all.component.iter().map(|&c| c != Mecs::NONE).collect();
    let mut success = vec![false; n];
    for pair in &dra.pairs {
        let fin = flags(dra.n_states, &pair.fin);
        let inf = flags(dra.n_states, &pair.inf);
        let restricted;
        let mecs = if pair.fin.is_empty() {
            &all
        } else {
            let allowed: Vec<bool> = (0..n)
                .map(|p| in_mec[p] && !fin[aut_state[p] as usize])
                .collect();
            restricted = maximal_end_components(mdp, &allowed);
            &restricted
        };
        let mut accepting = vec![false; mecs.count];
        for p in 0..n {
            let c = mecs.component[p];
            if c != Mecs::NONE && inf[aut_state[p] as usize] {
                accepting[c as usize] = true;
            }
        }
        for (flag, &c) in success.iter_mut().zip(&mecs.component) {
            if c != Mecs::NONE && accepting[c as usize] {
                *flag = true;
            }
        }
    }
    Success {
        success,
        mecs: all.count,
    }
}

/// The states from which *every* continuation is accepted, found
/// structurally: per Rabin pair `i`, the greatest set of product states whose
/// automaton state is in `K_i` and not in `L_i` and that every action keeps
/// inside the set (all successors of all choices). A run that enters such a
/// set stays there and visits only `K_i` states, so it is accepted, whatever
/// the agent does. When every success state lies in one, reaching success is
/// exactly satisfying φ for every strategy, so the reachability problem's
/// lower bound (the value of an executable plan) is a lower bound on
/// `Pr^max(φ)` too ("the proxy is exact"). Co-safety formulas, whose
/// accepting states are absorbing sinks, are the common instance; the
/// success states of the paper's three domains are of this kind.
///
/// Choices `c` with `skip[c]` (an empty `skip` skips none) are left out:
/// the sets are then closed under the other choices only, and every run
/// that enters one and never takes a skipped choice is accepted
/// ([`super::build()`] skips PRISM's disabled actions where the agent sees
/// them). Cost: one backward pass per pair.
pub fn closed_accepting(mdp: &Mdp, aut_state: &[u32], dra: &Dra, skip: &[bool]) -> Vec<bool> {
    let skipped = |c: usize| skip.get(c).copied().unwrap_or(false);
    let n = mdp.n_states();
    let mut any = vec![false; n];
    for pair in &dra.pairs {
        let fin = flags(dra.n_states, &pair.fin);
        let inf = flags(dra.n_states, &pair.inf);
        let mut inside: Vec<bool> = (0..n)
            .map(|p| {
                let q = aut_state[p] as usize;
                inf[q] && !fin[q]
            })
            .collect();
        // Remove states with a successor outside, and propagate backwards.
        let mut queue: Vec<u32> = (0..n)
            .filter(|&p| {
                inside[p]
                    && mdp.choices(p).any(|c| {
                        !skipped(c) && mdp.successors(c).iter().any(|&t| !inside[t as usize])
                    })
            })
            .map(|p| p as u32)
            .collect();
        for &p in &queue {
            inside[p as usize] = false;
        }
        while let Some(t) = queue.pop() {
            for &c in mdp.predecessors(t as usize) {
                if skipped(c as usize) {
                    continue;
                }
                let p = mdp.state_of(c as usize) as usize;
                if inside[p] {
                    inside[p] = false;
                    queue.push(p as u32);
                }
            }
        }
        for (a, b) in any.iter_mut().zip(&inside) {
            *a |= *b;
        }
    }
    any
}

fn flags(n: usize, members: &[u32]) -> Vec<bool> {
    let mut f = vec![false; n];
    for &q in members {
        f[q as usize] = true;
    }
    f
}
