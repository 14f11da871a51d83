//! Seeded random formulas for property tests: every operator of the
//! grammar, a given size, given atomic propositions.
//!
//! A formula of size `n` (number of syntax-tree nodes) is a constant or an
//! atom when `n = 1`, a prefix operator over a formula of size `n - 1`, or a
//! binary operator over sizes `k` and `n - 1 - k` with `k` uniform. Operators
//! are drawn uniformly, so temporal operators are as frequent as Boolean
//! ones (the interesting part of a translator's test). Cost: linear in `n`.

use super::Formula;
use rand::Rng;

/// What to generate.
#[derive(Clone, Debug)]
pub struct Config {
    /// The atomic propositions to draw from (at least one).
    pub aps: Vec<String>,
    /// The largest size; each formula's size is uniform in `1..=max_size`.
    pub max_size: usize,
}

/// A random formula of size uniform in `1..=config.max_size`.
pub fn formula(rng: &mut impl Rng, config: &Config) -> Formula {
    let size = rng.random_range(1..=config.max_size.max(1));
    of_size(rng, &config.aps, size)
}

/// A random formula of exactly `size` nodes (at least 1).
pub fn of_size(rng: &mut impl Rng, aps: &[String], size: usize) -> Formula {
    if size <= 1 {
        return match rng.random_range(0..10) {
            0 => Formula::True,
            1 => Formula::False,
            _ => Formula::Atom(aps[rng.random_range(0..aps.len())].clone()),
        };
    }
    // 4 prefix operators, 9 binary ones (binary need size 3 at least).
    let choices = if size >= 3 { 13 } else { 4 };
    let op = rng.random_range(0..choices);
    if op < 4 {
        let a = Box::new(of_size(rng, aps, size - 1));
        return match op {
            0 => Formula::Not(a),
            1 => Formula::Next(a),
            2 => Formula::Finally(a),
            _ => Formula::Globally(a),
        };
    }
    let left = rng.random_range(1..size - 1);
    let a = Box::new(of_size(rng, aps, left));
    let b = Box::new(of_size(rng, aps, size - 1 - left));
    match op {
        4 => Formula::And(a, b),
        5 => Formula::Or(a, b),
        6 => Formula::Xor(a, b),
        7 => Formula::Implies(a, b),
        8 => Formula::Equiv(a, b),
        9 => Formula::Until(a, b),
        10 => Formula::Release(a, b),
        11 => Formula::WeakUntil(a, b),
        _ => Formula::StrongRelease(a, b),
    }
}
