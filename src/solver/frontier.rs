//! Where the root's gap lies when trials stop finding it: the unexpanded
//! beliefs that the upper bound's optimal actions reach, weighted by how
//! likely they are reached and by their gap (discount 1).
//!
//! **Why.** A trial follows one upper-bound action at each belief, tied
//! actions ranked by their lower value. Around a loop of the belief graph
//! every action that stays in the loop ties with the one that leaves it
//! (the loop's value *is* the exit's), so trials can go round the loop for
//! ever while the beliefs that hold the root's upper bound up lie behind
//! the exit, unexpanded: refuel-08 stalled after 2 s at [0.446, 0.776] with
//! 177 active unexpanded beliefs of gap up to 0.6, none reached by a trial
//! in 100,000. Here every tied action is followed at once.
//!
//! **How.** Probability mass flows from the root along every action whose
//! upper value ties with the best (split evenly among them) and along each
//! action's observations; an expanded belief passes its mass on, an
//! unexpanded one keeps it. Mass going round a loop without exit is cut by
//! a work cap. A belief's score is its mass times its gap; the best few
//! become roots of trials ([`super::sarsop`]). Only a heuristic: it decides
//! where work goes, never a bound.
//!
//! **Cost.** Linear in the edges visited, capped by [`MAX_WORK`] per call.
//!
//! *Alternative rejected*: more random exploration in trials (what ran
//! before): a random walk through loops reaches an exit with the product of
//! many small probabilities.

use std::collections::VecDeque;

use super::fixpoint::View;

/// Edge visits one computation may make.
pub const MAX_WORK: u64 = 2_000_000;

/// Upper values within this (relative) of an action's best count as tied.
const TIE: f64 = 1e-9;

/// Mass below this is not passed on.
const NEGLIGIBLE: f64 = 1e-12;

/// The unexpanded beliefs reached from `root` by the upper bound's tied
/// actions, best score first (see the module doc), at most `count`, each
/// with a score above `min_score`.
pub fn frontier(view: &impl View, root: u32, count: usize, min_score: f64) -> Vec<(u32, f64)> {
    let n = view.n_nodes();
    let mut mass = vec![0.0f64; n];
    let mut kept = vec![0.0f64; n];
    let mut queued = vec![false; n];
    let mut queue: VecDeque<u32> = VecDeque::new();
    mass[root as usize] = 1.0;
    queue.push_back(root);
    queued[root as usize] = true;
    let mut work = 0u64;
    let mut q: Vec<f64> = Vec::new();
    while let Some(b) = queue.pop_front() {
        queued[b as usize] = false;
        let m = std::mem::take(&mut mass[b as usize]);
        if m <= NEGLIGIBLE {
            continue;
        }
        if work >= MAX_WORK {
            mass[b as usize] = m;
            break;
        }
        // A decided belief (no gap) holds no gap for the root either.
        if view.upper(b) - view.lower(b) <= 0.0 {
            continue;
        }
        let Some(edges) = view.edges(b) else {
            kept[b as usize] += m;
            continue;
        };
        q.clear();
        for e in edges {
            let hi: f64 = e
                .children
                .iter()
                .map(|c| c.probability * view.upper(c.node))
                .sum();
            q.push(e.reward + hi);
            work += e.children.len() as u64;
        }
        let best = q.iter().copied().fold(f64::NEG_INFINITY, f64::max);
        let tol = TIE * (1.0 + best.abs());
        let tied = q.iter().filter(|&&x| x >= best - tol).count().max(1);
        for (e, &x) in edges.iter().zip(&q) {
            if x < best - tol {
                continue;
            }
            for c in &e.children {
                let share = m * c.probability / tied as f64;
                if share <= NEGLIGIBLE {
                    continue;
                }
                mass[c.node as usize] += share;
                if !queued[c.node as usize] {
                    queued[c.node as usize] = true;
                    queue.push_back(c.node);
                }
            }
        }
    }
    let mut scored: Vec<(u32, f64)> = (0..n as u32)
        .filter(|&b| kept[b as usize] > 0.0)
        .map(|b| {
            let gap = (view.upper(b) - view.lower(b)).max(0.0);
            (b, kept[b as usize] * gap)
        })
        .filter(|&(_, s)| s > min_score)
        .collect();
    scored.sort_by(|x, y| y.1.total_cmp(&x.1).then(x.0.cmp(&y.0)));
    scored.truncate(count);
    scored
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::solver::fixpoint::{Child, Edge};

    /// A graph as plain data: edges per node (`None`: unexpanded) and
    /// bounds.
    struct Graph {
        edges: Vec<Option<Vec<Edge>>>,
        upper: Vec<f64>,
        lower: Vec<f64>,
    }

    impl View for Graph {
        fn n_nodes(&self) -> usize {
            self.edges.len()
        }
        fn edges(&self, n: u32) -> Option<&[Edge]> {
            self.edges[n as usize].as_deref()
        }
        fn upper(&self, n: u32) -> f64 {
            self.upper[n as usize]
        }
        fn lower(&self, n: u32) -> f64 {
            self.lower[n as usize]
        }
        fn belief(&self, _: u32) -> &[(u32, f64)] {
            &[]
        }
    }

    fn to(node: u32, probability: f64) -> Child {
        Child {
            observation: node,
            probability,
            node,
            slack: 0.0,
        }
    }

    #[test]
    fn mass_goes_round_the_tied_loop_and_out_to_the_unexpanded_exit() {
        // Node 0 and 1 loop into each other (`stay`), each ties with an
        // exit: node 0's to the unexpanded node 2 (gap 0.5), node 1's to the
        // decided node 3 (no gap). An upper-greedy trial that prefers
        // `stay` never leaves the loop; the frontier finds node 2.
        let edge = |children| Edge {
            reward: 0.0,
            children,
        };
        let g = Graph {
            edges: vec![
                Some(vec![edge(vec![to(1, 1.0)]), edge(vec![to(2, 1.0)])]),
                Some(vec![edge(vec![to(0, 1.0)]), edge(vec![to(3, 1.0)])]),
                None,
                Some(vec![edge(vec![to(3, 1.0)])]),
            ],
            upper: vec![0.8, 0.8, 0.8, 0.8],
            lower: vec![0.2, 0.2, 0.3, 0.8],
        };
        let f = frontier(&g, 0, 4, 0.0);
        assert_eq!(f.len(), 1, "{f:?}");
        assert_eq!(f[0].0, 2);
        // Half the mass leaves at node 0 at once, a quarter more after
        // one round (through node 1, whose exit is decided), and so on:
        // 1/2 + 1/8 + … = 2/3 of it reaches node 2, times its gap 0.5.
        assert!((f[0].1 - 2.0 / 3.0 * 0.5).abs() < 1e-9, "{f:?}");
        // An action below the best is not followed.
        let mut h = g;
        h.upper[2] = 0.5;
        assert!(frontier(&h, 0, 4, 0.0).is_empty());
    }
}
