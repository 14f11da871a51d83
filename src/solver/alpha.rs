//! α-vectors and the lower-bound policy they define.
//!
//! An [`AlphaVector`] is the value vector of a conditional plan whose first
//! action is `action`: `values[s]` is the plan's expected total (discounted)
//! reward from state `s`, so `α · b` is the plan's value at belief `b` and
//! `max_α α · b` is a lower bound on the optimal value. The policy acts by
//! the best α at the current belief (the original SARSOP's policy file and
//! `pomdpsim --lookahead no` do the same).
//!
//! Vectors are dense (`|S|` entries): every backup touches all of them, and a
//! sparse layout would only pay off for vectors that are mostly zero, which
//! the reachability problems' are not once the lower bound grows. Export
//! lives elsewhere: [`crate::solver::policy_xml`] writes the original `.policy`
//! format; JSON belongs to the front ends.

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
}

impl AlphaPolicy {
    /// The index of the best vector at `b` (the first one on ties), or
    /// `None` for an empty policy.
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

    /// The action of the best vector at `b` (action 0 for an empty policy).
    pub fn action(&self, b: &[(u32, f64)]) -> u32 {
        self.best(b).map_or(0, |i| self.vectors[i].action)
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
        };
        assert_eq!(p.action(&[(0, 0.7), (1, 0.3)]), 1);
        assert_eq!(p.action(&[(0, 0.2), (1, 0.8)]), 2);
        assert!((p.value(&[(0, 0.2), (1, 0.8)]) - 0.8).abs() < 1e-15);
        assert_eq!(AlphaPolicy::default().action(&[(0, 1.0)]), 0);
    }
}
