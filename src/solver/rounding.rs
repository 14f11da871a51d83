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
//! The error model itself (`UNIT`, [`gamma`], [`up`], the dot products) lives in
//! [`crate::util::rounding`], shared with the MDP's interval iteration and the chains, and is
//! re-exported here; this module adds [`Magnitudes`], the problem-wide quantities (largest value a plan can have,
//! longest sum, largest row sum) that turn a relative bound into an absolute
//! margin. Margins are a few units in the 10th–14th decimal on the classic
//! benchmarks: far below any precision a user asks for, so we pay for
//! certainty with nothing visible. The rejected alternative, interval
//! arithmetic on every operation, would double the memory of α-vectors and
//! slow every backup.

use crate::model::Pomdp;

pub use crate::util::rounding::{dot_with_error, dot_with_error_by, down, gamma, l1_up, up, UNIT};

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
