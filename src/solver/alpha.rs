//! α-vectors and the lower-bound policy they define.
//!
//! An [`AlphaVector`] is the value vector of a conditional plan whose first
//! action is `action`: `values[s]` is the plan's expected total (discounted)
//! reward from state `s`, so `α · b` is the plan's value at belief `b` and
//! `max_α α · b` is a lower bound on the optimal value.
//!
//! Two ways to act on them. *Greedy*: the best α at the current belief (the
//! original SARSOP's policy file and `pomdpsim --lookahead no` do this). At
//! γ < 1 greedy acting achieves at least the lower bound; at γ = 1 it need
//! not: near-ties can make it repeat zero-reward moves forever. *Plan*: each
//! vector made by a backup records, per observation, the vector its plan
//! continues with ([`AlphaPolicy::successors`]); following those links from
//! the best vector at `b0` executes exactly the plan whose value the vector
//! is, so the achieved value is `α · b0` at every discount. A vector without
//! links (a blind vector) continues with itself: "repeat the action".
//!
//! Vectors are dense (`|S|` entries): every backup touches all of them, and a
//! sparse layout would only pay off for vectors that are mostly zero, which
//! the reachability problems' are not once the lower bound grows. Export
//! lives elsewhere: [`crate::solver::policy_xml`] writes the original `.policy`
//! format; JSON belongs to the front ends.

/// Values within this of the best count as ties for greedy acting ([`AlphaPolicy::action`]),
/// broken toward the oldest vector. At discount 1 a newer vector that is a backup of an older
/// one can tie with it (up to rounding) at a belief that an action leaves unchanged; always
/// taking the marginally larger one can then repeat that action forever, collecting nothing.
/// Older vectors are backups of even older ones, so preferring them follows the plans toward
/// their ends.
pub const TIE_TOLERANCE: f64 = 1e-9;

/// The value vector of a conditional plan, with its first action.
#[derive(Clone, Debug, PartialEq)]
pub struct AlphaVector {
    /// The plan's first action.
    pub action: u32,
    /// `values[s]`: the plan's value from state `s`.
    pub values: Vec<f64>,
}

impl AlphaVector {
    /// `α · b` for a sparse belief.
    pub fn dot(&self, b: &[(u32, f64)]) -> f64 {
        b.iter().map(|&(s, p)| p * self.values[s as usize]).sum()
    }
}

/// A set of α-vectors: the lower-bound policy of a solver.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct AlphaPolicy {
    /// The vectors; never empty for a policy a solver returns.
    pub vectors: Vec<AlphaVector>,
    /// `successors[i][o]`: the index of the vector whose plan vector `i`'s
    /// plan follows after its action and observation `o`; `None` for a vector
    /// that continues with itself (blind). Empty when the solver records no
    /// plans (then only greedy acting is available).
    pub successors: Vec<Option<Vec<u32>>>,
}

impl AlphaPolicy {
    /// The index of the best vector at `b` (the first one on exact ties), or
    /// `None` for an empty policy: the plan whose value is the lower bound at
    /// `b`, where a plan is followed from.
    pub fn best(&self, b: &[(u32, f64)]) -> Option<usize> {
        let mut best: Option<(usize, f64)> = None;
        for (i, v) in self.vectors.iter().enumerate() {
            let x = v.dot(b);
            if best.is_none_or(|(_, y)| x > y) {
                best = Some((i, x));
            }
        }
        best.map(|(i, _)| i)
    }

    /// The greedy action at `b`, the one tie rule of every greedy α-vector policy (the page's
    /// rollouts and its action display, `simulate`, the controllers of greedy policies): the
    /// action of the oldest vector (lowest index) whose value at `b` is within
    /// [`TIE_TOLERANCE`] of the best; action 0 for an empty policy.
    pub fn action(&self, b: &[(u32, f64)]) -> u32 {
        let values: Vec<f64> = self.vectors.iter().map(|v| v.dot(b)).collect();
        let best = values.iter().copied().fold(f64::NEG_INFINITY, f64::max);
        values
            .iter()
            .position(|&x| x >= best - TIE_TOLERANCE)
            .map_or(0, |i| self.vectors[i].action)
    }

    /// Whether the vectors carry plan links (see the module doc).
    pub fn has_plans(&self) -> bool {
        !self.vectors.is_empty() && self.successors.len() == self.vectors.len()
    }

    /// The vector the plan of vector `i` continues with after observation
    /// `o`; `i` itself for a blind vector or when no plan is recorded.
    pub fn next(&self, i: usize, o: u32) -> usize {
        match self.successors.get(i) {
            Some(Some(next)) => next[o as usize] as usize,
            _ => i,
        }
    }

    /// `max_α α · b` (negative infinity for an empty policy).
    pub fn value(&self, b: &[(u32, f64)]) -> f64 {
        self.vectors
            .iter()
            .map(|v| v.dot(b))
            .fold(f64::NEG_INFINITY, f64::max)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_best_vector_acts() {
        let p = AlphaPolicy {
            vectors: vec![
                AlphaVector {
                    action: 1,
                    values: vec![1.0, 0.0],
                },
                AlphaVector {
                    action: 2,
                    values: vec![0.0, 1.0],
                },
            ],
            successors: Vec::new(),
        };
        assert_eq!(p.action(&[(0, 0.7), (1, 0.3)]), 1);
        assert_eq!(p.action(&[(0, 0.2), (1, 0.8)]), 2);
        assert!((p.value(&[(0, 0.2), (1, 0.8)]) - 0.8).abs() < 1e-15);
        assert_eq!(AlphaPolicy::default().action(&[(0, 1.0)]), 0);
    }
}
