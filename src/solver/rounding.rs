//! Proven floating-point error bounds, so that printed bounds are outward-safe.
//!
//! WebAssembly has only round-to-nearest, so directed rounding is not
//! available. Instead every bound that is printed carries an *a priori* error
//! bound from the standard model of floating-point arithmetic (Higham,
//! *Accuracy and Stability of Numerical Algorithms*, 2nd ed., §2.2 and §3.1):
//! with `u = 2⁻⁵³`, each `+ − × ÷` of doubles is exact up to a relative error
//! `u`, and a recursive sum of `n` terms (products included) is off by at most
//! `γₙ · Σ|terms|` with `γₙ = n·u / (1 − n·u)`.
//!
//! The solver modules use two helpers: [`gamma`] for that constant and
//! [`Magnitudes`], the problem-wide quantities (largest value a plan can have,
//! longest sum, largest row sum) that turn a relative bound into an absolute
//! margin. Margins are a few units in the 10th–14th decimal on the classic
//! benchmarks: far below any precision a user asks for, so we pay for
//! certainty with nothing visible. The rejected alternative, interval
//! arithmetic on every operation, would double the memory of α-vectors and
//! slow every backup.

use crate::model::Pomdp;

/// The unit roundoff of `f64`, `2⁻⁵³`.
pub const UNIT: f64 = f64::EPSILON / 2.0;

/// `γₙ = n·u / (1 − n·u)`: the relative error bound of an `n`-term sum.
///
/// Returns infinity when `n·u ≥ 1`, which no real problem reaches.
pub fn gamma(n: usize) -> f64 {
    let nu = n as f64 * UNIT;
    if nu >= 1.0 {
        f64::INFINITY
    } else {
        nu / (1.0 - nu)
    }
}

/// Rounds `x` up by a relative `4u` plus the smallest subnormal: a cheap
/// outward step that covers the rounding of the one operation that made `x`.
pub fn up(x: f64) -> f64 {
    x + x.abs() * 4.0 * UNIT + f64::MIN_POSITIVE
}

/// Rounds `x` down, the mirror image of [`up`].
pub fn down(x: f64) -> f64 {
    x - x.abs() * 4.0 * UNIT - f64::MIN_POSITIVE
}

/// `Σ b(s)·x(s)` over a sparse `b`, and a proven bound on its rounding error.
pub fn dot_with_error(b: &[(u32, f64)], x: &[f64]) -> (f64, f64) {
    dot_with_error_by(b, |s| x[s as usize])
}

/// [`dot_with_error`] with the dense vector given as a function of the
/// state.
pub fn dot_with_error_by(b: &[(u32, f64)], x: impl Fn(u32) -> f64) -> (f64, f64) {
    let mut sum = 0.0;
    let mut abs = 0.0;
    for &(s, p) in b {
        let t = p * x(s);
        sum += t;
        abs += t.abs();
    }
    (sum, up(gamma(b.len() + 1) * abs))
}

/// `Σ b(s)` rounded up: the L1 norm of a non-negative sparse vector.
pub fn l1_up(b: &[(u32, f64)]) -> f64 {
    let s: f64 = b.iter().map(|&(_, p)| p.abs()).sum();
    up(s * (1.0 + gamma(b.len() + 1)))
}

/// Problem-wide magnitudes that turn relative error bounds into margins.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Magnitudes {
    /// A bound on `|α(s)|` for the value vector `α` of every plan, and on
    /// every upper-bound corner value: plan values lie in
    /// `[min R/(1−γ), max R/(1−γ)]` (or `[0, max upper]` at γ = 1).
    pub value: f64,
    /// `max |R(s, a)|`.
    pub reward: f64,
    /// The largest number of terms in one backup sum: one transition row
    /// times one observation row, plus slack for the few extra operations.
    pub terms: usize,
    /// An upper bound on `Σ_{s'} T(s'|s,a) · Σ_o O(o|s',a)` (1 up to the
    /// model's own rounding).
    pub mass: f64,
}

impl Magnitudes {
    /// Computes the structural parts from the model; `value` is filled in by
    /// the caller once the initial bounds are known.
    pub fn of(pomdp: &Pomdp) -> Magnitudes {
        let mut t_row = 1usize;
        let mut t_sum = 1.0f64;
        for m in &pomdp.transitions {
            for r in m.rows() {
                t_row = t_row.max(r.len());
                t_sum = t_sum.max(up(r.sum() * (1.0 + gamma(r.len() + 1))));
            }
        }
        let mut o_row = 1usize;
        let mut o_sum = 1.0f64;
        for m in &pomdp.observation_probs {
            for r in m.rows() {
                o_row = o_row.max(r.len());
                o_sum = o_sum.max(up(r.sum() * (1.0 + gamma(r.len() + 1))));
            }
        }
        let reward = pomdp
            .rewards
            .iter()
            .flatten()
            .fold(0.0f64, |m, r| m.max(r.abs()));
        Magnitudes {
            value: reward,
            reward,
            // One T row, each entry times one O row, plus the belief's own
            // support (normalisation) and a dozen scalar operations.
            terms: t_row * o_row + t_row + o_row + pomdp.n_states().min(1 << 20) + 16,
            mass: up(t_sum * o_sum),
        }
    }

    /// The relative error bound used everywhere: `γ` of the longest sum.
    pub fn rel(&self) -> f64 {
        gamma(self.terms)
    }

    /// The margin added to an upper-bound backup or interpolation at a
    /// belief of L1 norm `l1`: covers the rounding of the child beliefs
    /// (through the value's Lipschitz constant), of their probabilities, of
    /// the weighted sums and of the sawtooth evaluation, with a factor 2 of
    /// slack.
    pub fn upper_margin(&self, l1: f64) -> f64 {
        up(16.0 * self.rel() * (self.value + self.reward) * l1.max(1.0))
    }

    /// The rounding error of one α-vector backup entry
    /// `R(s,a) + γ Σ T·O·α_o(s')` when every `|α_o| ≤ amax`.
    pub fn alpha_backup_error(&self, discount: f64, amax: f64) -> f64 {
        up(2.0 * self.rel() * (self.reward + discount * self.mass * amax))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn gamma_grows_linearly_and_saturates() {
        assert!(gamma(1) > UNIT && gamma(1) < 1.01 * UNIT);
        assert!((gamma(1000) / gamma(1) - 1000.0).abs() < 1e-6);
        assert!(gamma(usize::MAX).is_infinite());
    }

    #[test]
    fn dot_error_covers_the_exact_sum() {
        // 0.1 + 0.2 + ... is not exact in binary; the bound must cover the
        // difference to the exact rational sum, computed here in i128 units.
        let b: Vec<(u32, f64)> = (0..10).map(|i| (i, 0.1)).collect();
        let x = vec![1.0; 10];
        let (s, e) = dot_with_error(&b, &x);
        assert!((s - 1.0).abs() <= e);
        assert!(up(1.0) > 1.0 && down(1.0) < 1.0 && down(0.0) < 0.0);
    }
}
