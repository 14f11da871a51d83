//! Exact rational values of small chains.
//!
//! When a chain is small and its probabilities are the doubles nearest to
//! simple fractions (`0.5`, `0.1`, `1/3` written as `0.333…`), the value is a
//! fraction too, and it is the answer the modeller means: [`exact_value`]
//! reads every probability as the simplest fraction whose nearest double it
//! is (continued-fraction convergents, denominators up to `10^6`), checks
//! that every row then sums to exactly 1, and solves the linear system of
//! the transient states by Gaussian elimination over `i128` fractions with
//! checked arithmetic. Any overflow, a row that does not sum to 1, or more
//! than [`MAX_UNKNOWNS`] transient states gives `None`; the certified
//! floating-point interval of [`super::solve`] is always there as well.
//! Cost: `O(u³)` fraction operations for `u` transient states.

use super::Chain;
use crate::graph::Mdp;

/// The most transient states solved exactly.
pub const MAX_UNKNOWNS: usize = 120;

/// A fraction `num / den`, `den > 0`, in lowest terms.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Fraction {
    /// Numerator.
    pub num: i128,
    /// Denominator, positive.
    pub den: i128,
}

impl std::fmt::Display for Fraction {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        if self.den == 1 {
            write!(f, "{}", self.num)
        } else {
            write!(f, "{}/{}", self.num, self.den)
        }
    }
}

fn gcd(mut a: i128, mut b: i128) -> i128 {
    a = a.abs();
    b = b.abs();
    while b != 0 {
        (a, b) = (b, a % b);
    }
    a
}

impl Fraction {
    /// 0.
    pub const ZERO: Fraction = Fraction { num: 0, den: 1 };
    /// 1.
    pub const ONE: Fraction = Fraction { num: 1, den: 1 };

    /// `num / den` in lowest terms; `None` when `den` is 0.
    pub fn new(num: i128, den: i128) -> Option<Fraction> {
        if den == 0 {
            return None;
        }
        let g = gcd(num, den).max(1);
        let s = if den < 0 { -1 } else { 1 };
        Some(Fraction {
            num: s * num / g,
            den: s * den / g,
        })
    }

    /// `self + o`, `None` on overflow.
    pub fn checked_add(self, o: Fraction) -> Option<Fraction> {
        let g = gcd(self.den, o.den).max(1);
        let l = (self.den / g).checked_mul(o.den)?;
        let a = self.num.checked_mul(l / self.den)?;
        let b = o.num.checked_mul(l / o.den)?;
        Fraction::new(a.checked_add(b)?, l)
    }

    fn neg(self) -> Fraction {
        Fraction {
            num: -self.num,
            den: self.den,
        }
    }

    /// `self · o`, `None` on overflow.
    pub fn checked_mul(self, o: Fraction) -> Option<Fraction> {
        let g1 = gcd(self.num, o.den).max(1);
        let g2 = gcd(o.num, self.den).max(1);
        let n = (self.num / g1).checked_mul(o.num / g2)?;
        let d = (self.den / g2).checked_mul(o.den / g1)?;
        Fraction::new(n, d)
    }

    /// `self / o`, `None` on overflow or when `o` is 0.
    pub fn checked_div(self, o: Fraction) -> Option<Fraction> {
        if o.num == 0 {
            return None;
        }
        self.checked_mul(Fraction {
            num: o.den,
            den: o.num,
        })
    }

    /// The value as the nearest double.
    pub fn to_f64(self) -> f64 {
        self.num as f64 / self.den as f64
    }
}

/// The simplest fraction whose nearest double is `x` (`0 ≤ x ≤ 1`), with a
/// denominator up to `10^6`.
pub fn rationalize(x: f64) -> Option<Fraction> {
    if !(0.0..=1.0).contains(&x) {
        return None;
    }
    // Continued-fraction convergents h/k of x.
    let (mut h0, mut h1) = (0i128, 1i128);
    let (mut k0, mut k1) = (1i128, 0i128);
    let mut r = x;
    for _ in 0..64 {
        let a = r.floor();
        let ai = a as i128;
        let h2 = ai.checked_mul(h1)?.checked_add(h0)?;
        let k2 = ai.checked_mul(k1)?.checked_add(k0)?;
        if k2 > 1_000_000 {
            return None;
        }
        (h0, h1, k0, k1) = (h1, h2, k1, k2);
        if k1 > 0 && (h1 as f64 / k1 as f64) == x {
            return Fraction::new(h1, k1);
        }
        let frac = r - a;
        if frac == 0.0 {
            break;
        }
        r = 1.0 / frac;
    }
    None
}

/// The exact probability of reaching an accepting BSCC from the chain's
/// initial distribution, when the chain is small and its numbers are
/// fractions (see the module doc).
pub fn exact_value(chain: &Chain) -> Option<Fraction> {
    let values = exact_state_values(chain)?;
    let mut value = Fraction::ZERO;
    let mut mass = Fraction::ZERO;
    for &(s, p) in &chain.initial {
        let f = rationalize(p)?;
        mass = mass.checked_add(f)?;
        value = value.checked_add(f.checked_mul(values[s as usize])?)?;
    }
    (mass == Fraction::ONE).then_some(value)
}

/// The exact value of every chain state (the probability of reaching an
/// accepting BSCC from it), under the same conditions as [`exact_value`]:
/// `None` when the chain is too large or its numbers are not fractions.
pub fn exact_state_values(chain: &Chain) -> Option<Vec<Fraction>> {
    let mdp: &Mdp = &chain.mdp;
    let n = mdp.n_states();
    // Which states can reach an accepting state at all.
    let mut reach = chain.accepting.clone();
    let mut queue: Vec<u32> = (0..n as u32).filter(|&s| reach[s as usize]).collect();
    while let Some(t) = queue.pop() {
        for &c in mdp.predecessors(t as usize) {
            let s = mdp.state_of(c as usize) as usize;
            if !reach[s] {
                reach[s] = true;
                queue.push(s as u32);
            }
        }
    }
    let unknown: Vec<usize> = (0..n)
        .filter(|&s| reach[s] && !chain.accepting[s])
        .collect();
    if unknown.len() > MAX_UNKNOWNS {
        return None;
    }
    let mut col = vec![usize::MAX; n];
    for (i, &s) in unknown.iter().enumerate() {
        col[s] = i;
    }
    let u = unknown.len();
    // Rows [A | b] of (I − P_UU) x = P_U,acc.
    let mut m = vec![vec![Fraction::ZERO; u + 1]; u];
    for (i, &s) in unknown.iter().enumerate() {
        m[i][i] = Fraction::ONE;
        let mut sum = Fraction::ZERO;
        for c in mdp.choices(s) {
            for (&t, &p) in mdp.successors(c).iter().zip(mdp.probabilities(c)) {
                let f = rationalize(p)?;
                sum = sum.checked_add(f)?;
                let t = t as usize;
                if chain.accepting[t] {
                    m[i][u] = m[i][u].checked_add(f)?;
                } else if col[t] != usize::MAX {
                    m[i][col[t]] = m[i][col[t]].checked_add(f.neg())?;
                }
            }
        }
        if sum != Fraction::ONE {
            return None;
        }
    }
    // Gaussian elimination (the matrix is an M-matrix: pivots are non-zero).
    for k in 0..u {
        let p = (k..u).find(|&r| m[r][k].num != 0)?;
        m.swap(k, p);
        let pivot = m[k][k];
        for x in m[k][k..=u].iter_mut() {
            *x = x.checked_div(pivot)?;
        }
        let pivot_row = m[k].clone();
        for (r, row) in m.iter_mut().enumerate() {
            if r == k || row[k].num == 0 {
                continue;
            }
            let f = row[k];
            for (x, &y) in row[k..=u].iter_mut().zip(&pivot_row[k..=u]) {
                *x = x.checked_add(f.checked_mul(y)?.neg())?;
            }
        }
    }
    Some(
        (0..n)
            .map(|s| {
                if chain.accepting[s] {
                    Fraction::ONE
                } else if col[s] != usize::MAX {
                    m[col[s]][u]
                } else {
                    Fraction::ZERO
                }
            })
            .collect(),
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn decimals_read_as_the_fractions_they_denote() {
        assert_eq!(rationalize(0.5), Fraction::new(1, 2));
        assert_eq!(rationalize(0.1), Fraction::new(1, 10));
        assert_eq!(rationalize(1.0 / 3.0), Fraction::new(1, 3));
        assert_eq!(rationalize(0.7), Fraction::new(7, 10));
        assert_eq!(rationalize(1.0), Fraction::new(1, 1));
        assert_eq!(rationalize(0.0), Fraction::new(0, 1));
        assert_eq!(rationalize(std::f64::consts::PI / 4.0), None);
        let a = Fraction::new(1, 3).unwrap();
        assert_eq!(
            a.checked_add(a).unwrap().checked_add(a).unwrap(),
            Fraction::ONE
        );
        assert_eq!(format!("{}", Fraction::new(2, 4).unwrap()), "1/2");
    }
}
