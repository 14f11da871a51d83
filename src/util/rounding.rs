//! The one floating-point error model: proven bounds on the rounding of the sums every printed
//! bound is made of, so that bounds are outward-safe.
//!
//! WebAssembly has only round-to-nearest, so directed rounding is not available. Instead every
//! bound that is printed carries an *a priori* error bound from the standard model of
//! floating-point arithmetic (Higham, *Accuracy and Stability of Numerical Algorithms*, 2nd ed.,
//! §2.2 and §3.1): with `u = 2⁻⁵³` ([`UNIT`]), each `+ − × ÷` of doubles is exact up to a relative
//! error `u`, and a recursive sum of `n` terms (products included) is off by at most
//! `γₙ · Σ|terms|` with `γₙ = n·u / (1 − n·u)` ([`gamma`]).
//!
//! **Where it fits.** The solvers (through `solver::rounding`, which adds the problem-wide
//! magnitudes), the MDP's interval iteration (`graph::interval`) and the Markov chains'
//! evaluation (`chain`) all round with these functions, so one module is what to audit for the
//! soundness of rounding. Two ways to step outward: [`up`]/[`down`] (a relative `4u` plus the
//! smallest subnormal, cheap, for a value one operation made) and [`next_up`]/[`next_down`] (one
//! ulp, for a value whose error was already added, as in [`row_error`]).
//!
//! **Alternative rejected:** interval arithmetic on every operation, which would double the memory
//! of α-vectors and slow every backup for margins far below any precision a user asks for.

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

/// The next representable `f64` above `x` (for finite `x`; NaN and +∞ are returned as they are).
pub fn next_up(x: f64) -> f64 {
    if x.is_nan() || x == f64::INFINITY {
        return x;
    }
    if x == 0.0 {
        return f64::from_bits(1);
    }
    let bits = x.to_bits();
    if x > 0.0 {
        f64::from_bits(bits + 1)
    } else {
        f64::from_bits(bits - 1)
    }
}

/// The next representable `f64` below `x`.
pub fn next_down(x: f64) -> f64 {
    -next_up(-x)
}

/// The error of one backup `fl(Σ p_i v_i)` over a row of `k` probabilities whose computed sum is
/// `sum`, against the exact backup of the row normalised to sum 1, when every `v_i ∈ [0, 1]`:
/// `|S̃ − 1| + 3 γ_k max(1, S̃)`, rounded up.
pub fn row_error(k: usize, sum: f64) -> f64 {
    next_up((sum - 1.0).abs() + 3.0 * gamma(k) * sum.max(1.0))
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
        // difference to the exact sum.
        let b: Vec<(u32, f64)> = (0..10).map(|i| (i, 0.1)).collect();
        let x = vec![1.0; 10];
        let (s, e) = dot_with_error(&b, &x);
        assert!((s - 1.0).abs() <= e);
        assert!(up(1.0) > 1.0 && down(1.0) < 1.0 && down(0.0) < 0.0);
    }

    #[test]
    fn next_up_and_down_move_one_ulp() {
        assert!(next_up(1.0) > 1.0);
        assert_eq!(next_up(1.0), 1.0 + f64::EPSILON);
        assert!(next_down(1.0) < 1.0);
        assert!(next_up(0.0) > 0.0);
        assert!(next_down(0.0) < 0.0);
        assert_eq!(next_down(next_up(0.3)), 0.3);
    }

    #[test]
    fn a_row_that_sums_to_one_has_an_error_of_a_few_ulps_per_term() {
        let e = row_error(3, 1.0);
        assert!(e > 0.0 && e < 10.0 * UNIT, "{e}");
        // A row off one by 1e-9 carries that much more.
        assert!(row_error(3, 1.0 + 1e-9) >= 1e-9);
    }
}
