//! Graph-based qualitative reachability: `Prob0` and `Prob1` for the maximal
//! probability of reaching a target set.
//!
//! These need no numbers, only which transitions have positive probability,
//! so their answers are exact: states in `Prob0` have maximal reachability
//! probability exactly 0, states in `Prob1` exactly 1. The product makes
//! `Prob0` states absorbing, and the interval iteration fixes both sets
//! before iterating on the rest.
//!
//! Algorithms: Baier & Katoen, *Principles of Model Checking* (2008),
//! Section 10.6.1 — `Prob0` (max) is the complement of backward reachability
//! from the target; `Prob1` (max) is the greatest fixed point of "can reach
//! the target while only using choices that stay in the current set" (de
//! Alfaro's nested fixed point). `Prob0` costs one pass; `Prob1` one pass per
//! outer round.

use super::Mdp;

/// The states from which `target` is reached with probability 0 under every
/// policy: those with no path to a target state.
pub fn prob0_max(mdp: &Mdp, target: &[bool]) -> Vec<bool> {
    let reach = backward_reachable(mdp, target, |_| true);
    reach.iter().map(|&r| !r).collect()
}

/// The states from which some policy reaches `target` with probability 1.
pub fn prob1_max(mdp: &Mdp, target: &[bool]) -> Vec<bool> {
    let n = mdp.n_states();
    let mut candidate = vec![true; n];
    let mut safe = vec![false; mdp.n_choices()];
    loop {
        for (c, ok) in safe.iter_mut().enumerate() {
            *ok = candidate[mdp.state_of(c) as usize]
                && mdp.successors(c).iter().all(|&t| candidate[t as usize]);
        }
        let next = backward_reachable(mdp, target, |c| safe[c]);
        if next == candidate {
            return candidate;
        }
        candidate = next;
    }
}

/// The states with a path to `target` through choices accepted by `usable`.
fn backward_reachable(mdp: &Mdp, target: &[bool], usable: impl Fn(usize) -> bool) -> Vec<bool> {
    let n = mdp.n_states();
    assert_eq!(target.len(), n, "one flag per state");
    let mut reached = target.to_vec();
    let mut queue: Vec<u32> = (0..n as u32).filter(|&s| target[s as usize]).collect();
    while let Some(s) = queue.pop() {
        for &c in mdp.predecessors(s as usize) {
            let c = c as usize;
            let t = mdp.state_of(c) as usize;
            if !reached[t] && usable(c) {
                reached[t] = true;
                queue.push(t as u32);
            }
        }
    }
    reached
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::graph::tests::mdp;

    /// 0: a -> {1: 1/2, 2: 1/2}, b -> {0: 1/2, 1: 1/2}; 1 target; 2 sink;
    /// 3 -> {3} unreachable-from and cannot reach; 4 -> {4: 1/2, 2: 1/2}.
    fn example() -> Mdp {
        mdp(
            5,
            &[
                (0, 0, &[(1, 0.5), (2, 0.5)]),
                (0, 1, &[(0, 0.5), (1, 0.5)]),
                (1, 0, &[(1, 1.0)]),
                (2, 0, &[(2, 1.0)]),
                (3, 0, &[(3, 1.0)]),
                (4, 0, &[(4, 0.5), (1, 0.5)]),
                (4, 1, &[(2, 1.0)]),
            ],
        )
    }

    #[test]
    fn prob0_is_no_path() {
        let t = [false, true, false, false, false];
        assert_eq!(
            prob0_max(&example(), &t),
            vec![false, false, true, true, false]
        );
    }

    #[test]
    fn prob1_needs_a_choice_that_never_risks_the_sink() {
        let t = [false, true, false, false, false];
        // 0 reaches 1 almost surely with b; 4 with a.
        assert_eq!(
            prob1_max(&example(), &t),
            vec![true, true, false, false, true]
        );
    }

    #[test]
    fn prob1_excludes_states_whose_only_safe_path_risks_prob0() {
        // 0 -a-> {1: 1/2, 2: 1/2}: 1 target, 2 sink. Max probability 1/2.
        let m = mdp(
            3,
            &[
                (0, 0, &[(1, 0.5), (2, 0.5)]),
                (1, 0, &[(1, 1.0)]),
                (2, 0, &[(2, 1.0)]),
            ],
        );
        let t = [false, true, false];
        assert_eq!(prob1_max(&m, &t), vec![false, true, false]);
        assert_eq!(prob0_max(&m, &t), vec![false, false, true]);
    }
}
