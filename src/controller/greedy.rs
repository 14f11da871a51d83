//! The controller of a greedy α-vector policy: the beliefs it reaches,
//! explored up to a budget, each a node playing its best vector's action.
//!
//! A SARSOP `.policy` file (or a pruned α-vector set) has no plan links, only
//! vectors; the policy it stands for acts greedily on the Bayes belief. That
//! is an infinite-state controller in general; its finite part is explored
//! breadth first from `b0` on the reachability problem the vectors are over:
//! node = belief (interned, so a revisited belief closes a loop), action =
//! that of the best vector at it (ties within [`TIE_TOLERANCE`](crate::solver::alpha::TIE_TOLERANCE) go to the
//! oldest vector, as [`crate::policy`] acts), successor after observation `z`
//! = the node of the posterior.
//!
//! **Fallback** (documented in `docs/controller-format.md`): once
//! `max_beliefs` nodes exist, a posterior that is not among them goes to a
//! *blind* node that repeats the action the greedy policy plays at that
//! posterior forever; an observation impossible under the belief (which on
//! the model happens only after the run has reached the reachability
//! problem's success, where the belief stops tracking it) goes to the blind
//! node of the current action. Whatever the fallback does, the controller is
//! a well-defined observation-based strategy, so its exact value (from
//! [`crate::chain`]) is a valid lower bound; the fallback only decides how
//! good it is. Cost: `max_beliefs` splits, each `O(|supp b| · successors)`,
//! plus `|Γ| · |supp b|` per node for the best vector.

use super::{Controller, Node};
use crate::model::Pomdp;
use std::collections::HashMap;

use crate::solver::{AlphaPolicy, Splitter};

/// The greedy controller of `policy` on `problem` (whose states the vectors
/// are over), for a model with `n_observations` observations (the first ones
/// of `problem`'s). At most `max_beliefs` belief nodes, plus one blind node
/// per action.
pub fn greedy(
    problem: &Pomdp,
    policy: &AlphaPolicy,
    n_observations: usize,
    max_beliefs: usize,
) -> Controller {
    let n_a = problem.n_actions();
    let n_o = n_observations;
    let best_action = |b: &[(u32, f64)]| policy.action(b);
    let max_beliefs = max_beliefs.max(1);
    let mut beliefs: Vec<Vec<(u32, f64)>> = vec![problem.initial.clone()];
    let mut index: HashMap<Vec<(u32, i64)>, u32> = HashMap::new();
    index.insert(key(&problem.initial), 0);
    let mut splitter = Splitter::new(problem);
    let mut actions: Vec<u32> = vec![best_action(&problem.initial)];
    let mut nexts: Vec<Vec<u32>> = Vec::new();
    // Successors are first recorded as "belief id" or "blind action";
    // blind nodes are numbered after the belief nodes at the end.
    const BLIND: u32 = 1 << 31;
    let mut next = 0usize;
    while next < actions.len() {
        let b = beliefs[next].clone();
        let a = actions[next];
        let mut row = vec![BLIND | a; n_a * n_o];
        let outcomes = splitter.split(problem, &b, a).to_vec();
        for out in &outcomes {
            let z = out.observation as usize;
            if z >= n_o {
                continue;
            }
            let post = splitter.posterior(out).to_vec();
            let k = key(&post);
            let target = match index.get(&k) {
                Some(&id) => id,
                None if beliefs.len() < max_beliefs => {
                    let id = beliefs.len() as u32;
                    index.insert(k, id);
                    actions.push(best_action(&post));
                    beliefs.push(post);
                    id
                }
                None => BLIND | best_action(&post),
            };
            row[a as usize * n_o + z] = target;
        }
        nexts.push(row);
        next += 1;
    }
    let n_beliefs = actions.len() as u32;
    let resolve = |m: u32| {
        if m & BLIND != 0 {
            n_beliefs + (m & !BLIND)
        } else {
            m
        }
    };
    let mut nodes: Vec<Node> = actions
        .iter()
        .zip(&nexts)
        .map(|(&a, row)| Node {
            act: vec![(a, 1.0)],
            next: row.iter().map(|&m| resolve(m)).collect(),
        })
        .collect();
    for a in 0..n_a as u32 {
        let me = n_beliefs + a;
        nodes.push(Node {
            act: vec![(a, 1.0)],
            next: vec![me; n_a * n_o],
        });
    }
    let full = Controller {
        initial: 0,
        nodes,
        n_actions: n_a,
        n_observations: n_o,
    };
    let keep = full.reachable_nodes();
    full.restrict(&keep)
}

/// Beliefs equal after rounding every probability to a multiple of `1e-12`
/// share a node.
fn key(b: &[(u32, f64)]) -> Vec<(u32, i64)> {
    b.iter()
        .map(|&(s, p)| (s, (p * 1e12).round() as i64))
        .collect()
}
