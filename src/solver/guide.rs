//! Search guidance for SARSOP at discount 1: the discounted fully
//! observable MDP action values of the problem, used only to rank actions
//! whose upper bounds tie.
//!
//! **Why.** At γ = 1 the initial upper bound (the product's sound MDP
//! values) is often flat: every action from a belief has the same upper
//! Q-value, the ceiling, so the upper-bound argmax names an arbitrary action
//! (the first, say `north` at the northern border) that leaves the belief
//! unchanged, and trials go nowhere. Ranking such ties by
//! `h(b, a) = Σ_s b(s) Q_h(s, a)`, where `Q_h` solves the MDP at a
//! heuristic discount `γ_h < 1`, prefers actions that reach success *soon*
//! (the QMDP heuristic of Littman, Cassandra and Kaelbling, 1995, at a
//! discount that makes distance count). HSVI-RP (Ho et al., UAI 2024) makes
//! the same point about discount-1 search needing guidance beyond the bounds.
//!
//! **Soundness.** None: these numbers are never bounds and are never
//! printed. They choose where trials go; the bounds stay whatever backups of
//! sound bounds make them.
//!
//! **Cost.** Gauss–Seidel value iteration, `O(nnz(T))` per sweep, until the
//! largest change is below a tolerance, an iteration cap or a deadline;
//! `|A| · |S|` numbers stored. The rejected alternative, a random tie-break,
//! needs exponentially many trials to walk a corridor.

use crate::model::Pomdp;

/// Heuristic action values `q[a][s]` at discount `gamma`.
#[derive(Clone, Debug, Default)]
pub(crate) struct Guide {
    q: Vec<Vec<f64>>,
}

/// Settings of the heuristic value iteration.
#[derive(Clone, Copy, Debug)]
pub(crate) struct GuideConfig {
    /// The heuristic discount `γ_h < 1`.
    pub gamma: f64,
    /// Stop when a sweep changes no value by more than this.
    pub tolerance: f64,
    /// The largest number of sweeps.
    pub max_sweeps: usize,
}

impl Guide {
    /// Runs value iteration from 0 on the rewards and transitions of
    /// `pomdp` at `config.gamma`, in place, until it settles or the sweep
    /// cap (a count, never the clock: see `run.rs`).
    pub fn new(pomdp: &Pomdp, config: GuideConfig) -> Guide {
        let n = pomdp.n_states();
        let n_a = pomdp.n_actions();
        let mut v = vec![0.0f64; n];
        for _ in 0..config.max_sweeps {
            let mut change = 0.0f64;
            for s in 0..n {
                let best = (0..n_a)
                    .map(|a| {
                        pomdp.rewards[a][s] + config.gamma * pomdp.transitions[a].row(s).dot(&v)
                    })
                    .fold(f64::NEG_INFINITY, f64::max);
                change = change.max((best - v[s]).abs());
                v[s] = best;
            }
            if change <= config.tolerance {
                break;
            }
        }
        let q = (0..n_a)
            .map(|a| {
                (0..n)
                    .map(|s| {
                        pomdp.rewards[a][s] + config.gamma * pomdp.transitions[a].row(s).dot(&v)
                    })
                    .collect()
            })
            .collect();
        Guide { q }
    }

    /// `Σ_s b(s) q[a][s]`.
    pub fn score(&self, b: &[(u32, f64)], a: usize) -> f64 {
        let q = &self.q[a];
        b.iter().map(|&(s, p)| p * q[s as usize]).sum()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::SparseMatrix;

    /// A corridor 0 → 1 → 2 (goal pays 1 on `east` from 1); `west` stays.
    #[test]
    fn nearer_goals_score_higher() {
        let east = SparseMatrix::from_rows(3, vec![vec![(1, 1.0)], vec![(2, 1.0)], vec![(2, 1.0)]]);
        let stay = SparseMatrix::identity(3);
        let obs = SparseMatrix::from_rows(1, vec![vec![(0, 1.0)]; 3]);
        let pomdp = Pomdp {
            states: vec!["a".into(), "b".into(), "c".into()],
            actions: vec!["west".into(), "east".into()],
            observations: vec!["o".into()],
            discount: 1.0,
            transitions: vec![stay, east],
            observation_probs: vec![obs.clone(), obs],
            rewards: vec![vec![0.0; 3], vec![0.0, 1.0, 0.0]],
            initial: vec![(0, 1.0)],
            ..Pomdp::default()
        };
        let config = GuideConfig {
            gamma: 0.9,
            tolerance: 1e-12,
            max_sweeps: 1000,
        };
        let g = Guide::new(&pomdp, config);
        assert!(g.score(&[(0, 1.0)], 1) > g.score(&[(0, 1.0)], 0));
        assert!(g.score(&[(1, 1.0)], 1) > g.score(&[(0, 1.0)], 1));
        assert!((g.score(&[(1, 1.0)], 1) - 1.0).abs() < 1e-12);
    }
}
