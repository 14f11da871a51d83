//! Certified reachability probabilities of a Markov chain, one strongly
//! connected component at a time.
//!
//! [`super::solve`]'s engine. A controller's chain is mostly a long transient
//! part (the plan's progress) in front of its bottom SCCs, with a few slowly
//! mixing cycles (waiting, patrolling). Sweeping every state until the
//! slowest cycle has converged, as [`crate::graph::interval_iteration`] does
//! for an MDP, pays for that cycle on every state: on drone [5,5]
//! `GF b & FG !det` the plan's chain of 286,552 states took 42 s. Here the
//! components are solved in reverse topological order
//! ([`crate::graph::scc`] numbers them so): a component's successors outside
//! it are final before it starts, a state on no cycle takes a single backup,
//! and a cycle iterates only its own states.
//!
//! **Soundness.** The states in an accepting BSCC are fixed at 1, and the
//! states that cannot reach one ([`crate::graph::prob0_max`]) at 0, exactly. Every other
//! state keeps an interval `[lo, hi]`, from `[0, 1]`, updated only by the
//! outward-rounded backup of [`crate::graph::interval`] (`next_down(x − e)`,
//! `next_up(x + e)` with the same error bound `e` of the row's length and
//! computed sum), never moving backwards. By the same induction every stored
//! `lo` is `≤` and every `hi` `≥` the value of the chain whose rows are the
//! stored numbers normalised to sum 1, at every step, whatever the order of
//! the backups: so stopping a component early (its iteration cap, the work
//! budget) widens the interval and never makes it wrong.
//!
//! **Convergence.** A non-bottom SCC of a chain is left with positive
//! probability from each of its states (the chain's only closed sets are its
//! BSCCs), so with its successors fixed both sequences converge to the one
//! solution, geometrically. A component stops when its width is at most the
//! precision or the largest width outside it that it reads (no sweep can
//! narrow it below that), or when a sweep changes nothing.
//!
//! Cost: one SCC decomposition (`O(states + edges)`), then per component its
//! sweeps times its edges, within [`super::ChainConfig::max_work`] edge
//! visits in all; past the budget each remaining component gets one sweep.

use crate::graph::interval::tighten;
use crate::graph::{prob0_max, strongly_connected_components, Mdp};
use crate::util::rounding::{next_down, next_up, row_error};

/// Per-state bounds on the probability of reaching an accepting state.
#[derive(Clone, Debug, PartialEq)]
pub(crate) struct ChainBounds {
    /// Lower bounds.
    pub lower: Vec<f64>,
    /// Upper bounds.
    pub upper: Vec<f64>,
    /// Whether every state's width reached the precision.
    pub converged: bool,
}

/// Bounds on the probability of reaching a state with `accepting[s]` from
/// every state of the chain `mdp`, with `accepting` closed (a union of
/// BSCCs). `epsilon` is the width to reach, `max_iterations` the most sweeps
/// of one component and `max_work` the most edge visits in all.
pub(crate) fn reach_bounds(
    mdp: &Mdp,
    accepting: &[bool],
    epsilon: f64,
    max_iterations: usize,
    max_work: u64,
) -> ChainBounds {
    let n = mdp.n_states();
    let prob0 = prob0_max(mdp, accepting);
    // Accepting states are fixed at 1, those that cannot reach one at 0.
    let mut lo: Vec<f64> = (0..n).map(|s| f64::from(u8::from(accepting[s]))).collect();
    let mut hi: Vec<f64> = (0..n).map(|s| f64::from(u8::from(!prob0[s]))).collect();
    // The states still to solve, grouped by component, lowest first.
    let open: Vec<bool> = (0..n).map(|s| !prob0[s] && !accepting[s]).collect();
    let sccs = strongly_connected_components(&mdp.digraph(), &open);
    let mut members: Vec<u32> = (0..n as u32).filter(|&s| open[s as usize]).collect();
    members.sort_by_key(|&s| sccs.component[s as usize]);
    let error: Vec<f64> = (0..n)
        .map(|s| {
            let c = mdp.choices(s).start;
            let sum: f64 = mdp.probabilities(c).iter().sum();
            row_error(mdp.successors(c).len(), sum)
        })
        .collect();
    let mut work = 0u64;
    let mut converged = true;
    for states in
        members.chunk_by(|&s, &t| sccs.component[s as usize] == sccs.component[t as usize])
    {
        let c = sccs.component[states[0] as usize];
        let cyclic = states.len() > 1 || {
            let s = states[0] as usize;
            mdp.successors(mdp.choices(s).start).contains(&(s as u32))
        };
        // No sweep narrows a state below the widest interval it reads from
        // outside its component.
        let mut floor: f64 = 0.0;
        if cyclic {
            for &s in states {
                for &t in mdp.successors(mdp.choices(s as usize).start) {
                    if sccs.component[t as usize] != c {
                        floor = floor.max(hi[t as usize] - lo[t as usize]);
                    }
                }
            }
        }
        let target = epsilon.max(floor);
        let edges: u64 = states
            .iter()
            .map(|&s| mdp.successors(mdp.choices(s as usize).start).len() as u64)
            .sum();
        let mut sweeps = 0;
        loop {
            let (changed, width) = sweep(mdp, states, &error, &mut lo, &mut hi);
            sweeps += 1;
            work += edges;
            if !cyclic || width <= target {
                break;
            }
            if !changed || sweeps >= max_iterations || work >= max_work {
                converged = false;
                break;
            }
        }
    }
    let width = (0..n).map(|s| hi[s] - lo[s]).fold(0.0, f64::max);
    ChainBounds {
        lower: lo,
        upper: hi,
        converged: converged && width <= epsilon,
    }
}

/// One Gauss–Seidel sweep of the outward-rounded backup over `states`:
/// whether some bound moved, and the widest interval after it.
fn sweep(mdp: &Mdp, states: &[u32], error: &[f64], lo: &mut [f64], hi: &mut [f64]) -> (bool, f64) {
    let mut changed = false;
    let mut width: f64 = 0.0;
    for &s in states {
        let s = s as usize;
        let c = mdp.choices(s).start;
        let (mut sl, mut sh) = (0.0, 0.0);
        for (&t, &p) in mdp.successors(c).iter().zip(mdp.probabilities(c)) {
            sl += p * lo[t as usize];
            sh += p * hi[t as usize];
        }
        let (new_lo, new_hi) = (next_down(sl - error[s]), next_up(sh + error[s]));
        changed |= tighten(&mut lo[s], &mut hi[s], new_lo, new_hi);
        width = width.max(hi[s] - lo[s]);
    }
    (changed, width)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::graph::{interval_iteration, IntervalConfig, MdpBuilder};

    /// A chain from rows of `(target, probability)`.
    fn chain(rows: &[&[(u32, f64)]]) -> Mdp {
        let mut b = MdpBuilder::new();
        for row in rows {
            b.push_choice(0, row.iter().copied());
            b.finish_state();
        }
        b.build()
    }

    #[test]
    fn gamblers_ruin_brackets_the_exact_value() {
        // 0 loses, 4 wins; from 1..3 up with 0.4, down with 0.6. From 1 the
        // value is (1 − 1.5) / (1 − 1.5⁴) = 0.5 / 4.0625 = 8/65.
        let m = chain(&[
            &[(0, 1.0)],
            &[(0, 0.6), (2, 0.4)],
            &[(1, 0.6), (3, 0.4)],
            &[(2, 0.6), (4, 0.4)],
            &[(4, 1.0)],
        ]);
        let acc = [false, false, false, false, true];
        let b = reach_bounds(&m, &acc, 1e-12, 1_000_000, u64::MAX);
        assert!(b.converged);
        let exact = 8.0 / 65.0;
        assert!(
            b.lower[1] <= exact && exact <= b.upper[1],
            "{:?}",
            (b.lower[1], b.upper[1])
        );
        assert!(b.upper[1] - b.lower[1] <= 1e-12);
        assert_eq!((b.lower[0], b.upper[0]), (0.0, 0.0));
        assert_eq!((b.lower[4], b.upper[4]), (1.0, 1.0));
    }

    #[test]
    fn a_stopped_iteration_still_brackets() {
        // A self-loop of 0.999 before a fair coin: value ½, far from
        // converged after 10 sweeps, and still bracketed.
        let m = chain(&[
            &[(0, 0.999), (1, 0.001)],
            &[(2, 0.5), (3, 0.5)],
            &[(2, 1.0)],
            &[(3, 1.0)],
        ]);
        let acc = [false, false, true, false];
        let b = reach_bounds(&m, &acc, 1e-12, 10, u64::MAX);
        assert!(!b.converged);
        assert!(b.lower[0] <= 0.5 && 0.5 <= b.upper[0]);
        assert!(b.upper[0] - b.lower[0] > 0.1);
        // The coin itself is one backup: ½ up to the outward rounding.
        assert!(b.lower[1] <= 0.5 && 0.5 <= b.upper[1]);
        assert!(b.upper[1] - b.lower[1] <= 1e-14);
    }

    #[test]
    fn agrees_with_interval_iteration_on_a_random_chain() {
        // A deterministic pseudo-random chain of 300 states over two
        // absorbing ones, with back edges (cycles) and forward edges.
        let n = 302u32;
        let mut x = 12345u64;
        let mut next = || {
            x ^= x << 13;
            x ^= x >> 7;
            x ^= x << 17;
            x
        };
        let mut rows: Vec<Vec<(u32, f64)>> = Vec::new();
        for s in 0..n - 2 {
            let k = 1 + (next() % 3) as u32;
            let mut row: Vec<(u32, f64)> = (0..k)
                .map(|_| ((next() % n as u64) as u32, 1.0 / (k + 1) as f64))
                .collect();
            row.push((s + 1, 1.0 / (k + 1) as f64));
            row.sort_unstable_by_key(|e| e.0);
            let mut merged: Vec<(u32, f64)> = Vec::new();
            for (t, p) in row {
                match merged.last_mut() {
                    Some(l) if l.0 == t => l.1 += p,
                    _ => merged.push((t, p)),
                }
            }
            rows.push(merged);
        }
        rows.push(vec![(n - 2, 1.0)]);
        rows.push(vec![(n - 1, 1.0)]);
        let refs: Vec<&[(u32, f64)]> = rows.iter().map(Vec::as_slice).collect();
        let m = chain(&refs);
        let mut acc = vec![false; n as usize];
        acc[n as usize - 2] = true;
        let ours = reach_bounds(&m, &acc, 1e-12, 1_000_000, u64::MAX);
        let theirs = interval_iteration(
            &m,
            &acc,
            &IntervalConfig {
                epsilon: 1e-12,
                max_iterations: 1_000_000,
            },
        );
        assert!(ours.converged && theirs.converged);
        for s in 0..n as usize {
            // Both bracket the one value: the intervals overlap.
            assert!(
                ours.lower[s] <= theirs.upper[s] && theirs.lower[s] <= ours.upper[s],
                "{s}"
            );
            assert!(ours.upper[s] - ours.lower[s] <= 1e-12, "{s}");
        }
    }
}
