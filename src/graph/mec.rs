//! Maximal end components of an MDP, optionally restricted to a set of
//! states.
//!
//! An *end component* is a set of states `T` with, for each state, a non-empty
//! set of choices whose successors all lie in `T`, such that the graph of
//! those choices on `T` is strongly connected. A policy can keep the run in
//! `T` forever and visit every state of it infinitely often, which is why the
//! product's success states are the accepting end components, and why the
//! interval iteration of [`super::interval`] collapses them.
//!
//! The algorithm is Baier & Katoen, *Principles of Model Checking* (2008),
//! Algorithm 47, run on all candidate states at once: repeat { SCC
//! decomposition of the alive states over the enabled choices; disable every
//! choice that can leave its SCC; remove every state left without a choice,
//! disabling the choices that can reach it } until a round changes nothing.
//! The SCCs of the last round are the MECs. Each round costs
//! `O(choices + edges)` (iterative Tarjan, [`crate::util::scc`]); the number of
//! rounds is small in practice (it is bounded by the number of states).
//!
//! *Alternative rejected*: the `O(m·√m)` algorithms of Chatterjee and
//! Henzinger, which pay off only on adversarial inputs and are much harder to
//! get right.

use super::Mdp;
use crate::util::scc::{strongly_connected_components, Digraph};

/// A MEC decomposition.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Mecs {
    /// The MEC of each state, [`Mecs::NONE`] for a state in no MEC.
    pub component: Vec<u32>,
    /// The number of MECs.
    pub count: usize,
    /// For each choice: whether it belongs to its MEC (its state is in a MEC
    /// and all its successors are in the same MEC).
    pub stays: Vec<bool>,
}

impl Mecs {
    /// The component of a state in no MEC.
    pub const NONE: u32 = u32::MAX;

    /// The states of each MEC, each list sorted.
    pub fn members(&self) -> Vec<Vec<u32>> {
        let mut m = vec![Vec::new(); self.count];
        for (s, &c) in self.component.iter().enumerate() {
            if c != Mecs::NONE {
                m[c as usize].push(s as u32);
            }
        }
        m
    }
}

/// The maximal end components of the sub-MDP of `mdp` on the states with
/// `allowed[s]`: a choice of an allowed state is kept only when all its
/// successors are allowed.
pub fn maximal_end_components(mdp: &Mdp, allowed: &[bool]) -> Mecs {
    let n = mdp.n_states();
    assert_eq!(allowed.len(), n, "one flag per state");
    let mut alive = allowed.to_vec();
    let mut enabled = vec![false; mdp.n_choices()];
    let mut n_enabled = vec![0u32; n];
    let mut doomed: Vec<u32> = Vec::new();
    for s in 0..n {
        if !alive[s] {
            continue;
        }
        for c in mdp.choices(s) {
            if mdp.successors(c).iter().all(|&t| allowed[t as usize]) {
                enabled[c] = true;
                n_enabled[s] += 1;
            }
        }
        if n_enabled[s] == 0 {
            doomed.push(s as u32);
        }
    }
    let mut removal = Removal {
        alive: &mut alive,
        enabled: &mut enabled,
        n_enabled: &mut n_enabled,
    };
    removal.remove_all(mdp, &mut doomed);

    let mut graph = Digraph {
        offsets: Vec::with_capacity(n + 1),
        targets: Vec::with_capacity(mdp.n_edges()),
    };
    loop {
        fill_graph(mdp, removal.alive, removal.enabled, &mut graph);
        let sccs = strongly_connected_components(&graph, removal.alive);
        let mut changed = false;
        for s in 0..n {
            if !removal.alive[s] {
                continue;
            }
            let own = sccs.component[s];
            for c in mdp.choices(s) {
                if removal.enabled[c]
                    && mdp
                        .successors(c)
                        .iter()
                        .any(|&t| sccs.component[t as usize] != own)
                {
                    removal.enabled[c] = false;
                    removal.n_enabled[s] -= 1;
                    changed = true;
                }
            }
            if removal.n_enabled[s] == 0 {
                doomed.push(s as u32);
            }
        }
        changed |= !doomed.is_empty();
        removal.remove_all(mdp, &mut doomed);
        if !changed {
            return finish(mdp, removal.alive, removal.enabled, &sccs.component);
        }
    }
}

/// The mutable state of the decomposition that state removal touches.
struct Removal<'a> {
    alive: &'a mut [bool],
    enabled: &'a mut [bool],
    n_enabled: &'a mut [u32],
}

impl Removal<'_> {
    /// Removes the states in `queue` and, transitively, every state whose
    /// last enabled choice could reach a removed state.
    fn remove_all(&mut self, mdp: &Mdp, queue: &mut Vec<u32>) {
        while let Some(s) = queue.pop() {
            let s = s as usize;
            if !self.alive[s] {
                continue;
            }
            self.alive[s] = false;
            for &c in mdp.predecessors(s) {
                let c = c as usize;
                if !self.enabled[c] {
                    continue;
                }
                self.enabled[c] = false;
                let t = mdp.state_of(c) as usize;
                self.n_enabled[t] -= 1;
                if self.n_enabled[t] == 0 && self.alive[t] {
                    queue.push(t as u32);
                }
            }
        }
    }
}

/// The graph of the enabled choices of alive states.
fn fill_graph(mdp: &Mdp, alive: &[bool], enabled: &[bool], graph: &mut Digraph) {
    graph.offsets.clear();
    graph.targets.clear();
    graph.offsets.push(0);
    for (s, &is_alive) in alive.iter().enumerate() {
        if is_alive {
            for c in mdp.choices(s) {
                if enabled[c] {
                    graph.targets.extend_from_slice(mdp.successors(c));
                }
            }
        }
        graph.offsets.push(graph.targets.len());
    }
}

/// Numbers the surviving SCCs densely, in order of their smallest state.
fn finish(mdp: &Mdp, alive: &[bool], enabled: &[bool], scc: &[u32]) -> Mecs {
    let n = mdp.n_states();
    let mut renumber = std::collections::HashMap::new();
    let mut component = vec![Mecs::NONE; n];
    for s in 0..n {
        if alive[s] {
            let next = renumber.len() as u32;
            component[s] = *renumber.entry(scc[s]).or_insert(next);
        }
    }
    Mecs {
        component,
        count: renumber.len(),
        stays: enabled.to_vec(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::graph::tests::mdp;

    fn sets(m: &Mecs) -> Vec<Vec<u32>> {
        let mut v = m.members();
        v.sort();
        v
    }

    #[test]
    fn textbook_example() {
        // 0 -a-> {1, 2} (1/2 each), 0 -b-> 0 ; 1 -a-> 0 ; 2 -a-> 3 ; 3 -a-> 2,
        // 3 -b-> 4 ; 4 -a-> 4. MECs: {0} (b only, since a can reach 2 which
        // never returns), {2, 3} (a only), {4}.
        let m = mdp(
            5,
            &[
                (0, 0, &[(1, 0.5), (2, 0.5)]),
                (0, 1, &[(0, 1.0)]),
                (1, 0, &[(0, 1.0)]),
                (2, 0, &[(3, 1.0)]),
                (3, 0, &[(2, 1.0)]),
                (3, 1, &[(4, 1.0)]),
                (4, 0, &[(4, 1.0)]),
            ],
        );
        let mecs = maximal_end_components(&m, &[true; 5]);
        assert_eq!(sets(&mecs), vec![vec![0], vec![2, 3], vec![4]]);
        assert_eq!(mecs.component[1], Mecs::NONE);
        // Choice 0 (0 -a->) leaves, choice 1 (0 -b-> 0) stays.
        assert_eq!(mecs.stays[..2], [false, true]);
        // 3 -b-> 4 leaves {2, 3}.
        assert!(!mecs.stays[5]);
    }

    #[test]
    fn probabilistic_cycle_is_one_mec_and_transient_states_none() {
        // 0 -a-> {0: 1/2, 1: 1/2}; 1 -a-> {0}. One MEC {0, 1}.
        // 2 -a-> {0} transient.
        let m = mdp(
            3,
            &[
                (0, 0, &[(0, 0.5), (1, 0.5)]),
                (1, 0, &[(0, 1.0)]),
                (2, 0, &[(0, 1.0)]),
            ],
        );
        let mecs = maximal_end_components(&m, &[true; 3]);
        assert_eq!(sets(&mecs), vec![vec![0, 1]]);
    }

    #[test]
    fn removal_propagates_through_rounds() {
        // A chain 0 -> 1 -> 2 -> 3 where 3 is a deadlock, and 1 also has
        // b: {0, 2}. Both choices of 1 can reach 2, which only leads to the
        // deadlock, so the removal of 3 propagates back to 0: no MEC.
        let m = mdp(
            4,
            &[
                (0, 0, &[(1, 1.0)]),
                (1, 0, &[(2, 1.0)]),
                (1, 1, &[(0, 0.5), (2, 0.5)]),
                (2, 0, &[(3, 1.0)]),
            ],
        );
        let mecs = maximal_end_components(&m, &[true; 4]);
        assert_eq!(mecs.count, 0);
        assert!(mecs.stays.iter().all(|&s| !s));
    }

    #[test]
    fn restriction_removes_states_and_choices_into_them() {
        // {0, 1} is a MEC through 0 -a-> 1 -a-> 0; with 1 forbidden, 0 keeps
        // only its self loop b.
        let m = mdp(
            2,
            &[
                (0, 0, &[(1, 1.0)]),
                (0, 1, &[(0, 1.0)]),
                (1, 0, &[(0, 1.0)]),
            ],
        );
        let all = maximal_end_components(&m, &[true, true]);
        assert_eq!(sets(&all), vec![vec![0, 1]]);
        let some = maximal_end_components(&m, &[true, false]);
        assert_eq!(sets(&some), vec![vec![0]]);
        assert_eq!(some.stays, vec![false, true, false]);
    }

    #[test]
    fn nested_refinement_needs_several_rounds() {
        // Ring 0 -> 1 -> 2 -> 0 (action a), where 2 also has b: {0: 1/2, 3: 1/2}
        // and 3 -a-> 3. Round 1: SCCs {0,1,2}, {3}; b of 2 leaves, so it is
        // disabled; MECs {0, 1, 2} with a, and {3}.
        let m = mdp(
            4,
            &[
                (0, 0, &[(1, 1.0)]),
                (1, 0, &[(2, 1.0)]),
                (2, 0, &[(0, 1.0)]),
                (2, 1, &[(0, 0.5), (3, 0.5)]),
                (3, 0, &[(3, 1.0)]),
            ],
        );
        let mecs = maximal_end_components(&m, &[true; 4]);
        assert_eq!(sets(&mecs), vec![vec![0, 1, 2], vec![3]]);
        assert!(!mecs.stays[3]);
    }
}
