//! Exact arithmetic on non-negative dyadic rationals `m · 2^e`: every finite
//! `f64` is one, and so is every sum and product of them.
//!
//! **Where it fits.** [`super::fixpoint`] must know whether a belief update
//! stored in the belief graph is *exact* (the true posterior is exactly
//! proportional to the stored child belief) before it may treat a loop of
//! the graph as a loop of the true belief MDP; floating point cannot tell.
//! The check needs exact beliefs carried along short paths (products of a
//! few dozen doubles), their sums, equality, and a float approximation for
//! the distance to the stored belief: this module, and nothing more (no
//! division, no sign).
//!
//! **Cost.** A number is a little-endian vector of 64-bit limbs and a binary
//! exponent; a sum aligns exponents by shifting, so it costs the spread of
//! the exponents in bits over 64 plus the lengths. Beliefs of the
//! benchmarks give numbers of a few limbs.
//!
//! *Alternative rejected*: a big-rational crate. It would add a dependency
//! for three operations, and rationals (with gcds) are slower than dyadics,
//! which never need a division here.

use num_bigint::BigUint;
use std::cmp::Ordering;

/// A non-negative dyadic rational `Σ limbs[i] · 2^(64 i) · 2^exp`.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub(crate) struct Dyadic {
    limbs: Vec<u64>,
    exp: i64,
}

/// `x = m · 2^e` with an integer `m < 2^53`, for a finite `x ≥ 0`.
fn split(x: f64) -> (u64, i64) {
    debug_assert!(x >= 0.0 && x.is_finite());
    let bits = x.to_bits();
    let biased = ((bits >> 52) & 0x7ff) as i64;
    let frac = bits & ((1u64 << 52) - 1);
    if biased == 0 {
        (frac, -1074)
    } else {
        (frac | (1u64 << 52), biased - 1075)
    }
}

impl Dyadic {
    /// Zero.
    pub fn zero() -> Dyadic {
        Dyadic::default()
    }

    /// The exact value of a finite `x ≥ 0`.
    pub fn of(x: f64) -> Dyadic {
        let (m, e) = split(x);
        let mut d = Dyadic {
            limbs: vec![m],
            exp: e,
        };
        d.trim();
        d
    }

    /// Whether the value is 0.
    pub fn is_zero(&self) -> bool {
        self.limbs.is_empty()
    }

    fn trim(&mut self) {
        while self.limbs.last() == Some(&0) {
            self.limbs.pop();
        }
        if self.limbs.is_empty() {
            self.exp = 0;
        }
    }

    /// The limbs of `self` shifted left by `bits` (the same value at an
    /// exponent `bits` lower).
    fn shifted(&self, bits: u64) -> Vec<u64> {
        let (words, rem) = ((bits / 64) as usize, (bits % 64) as u32);
        let mut out = vec![0u64; words + self.limbs.len() + 1];
        for (i, &l) in self.limbs.iter().enumerate() {
            out[words + i] |= l << rem;
            if rem > 0 {
                out[words + i + 1] |= l >> (64 - rem);
            }
        }
        out
    }

    /// `self · x` for a finite `x ≥ 0`.
    pub fn times(&self, x: f64) -> Dyadic {
        let (m, e) = split(x);
        if m == 0 || self.is_zero() {
            return Dyadic::zero();
        }
        let mut limbs = Vec::with_capacity(self.limbs.len() + 1);
        let mut carry = 0u128;
        for &l in &self.limbs {
            let p = l as u128 * m as u128 + carry;
            limbs.push(p as u64);
            carry = p >> 64;
        }
        limbs.push(carry as u64);
        let mut d = Dyadic {
            limbs,
            exp: self.exp + e,
        };
        d.trim();
        d
    }

    /// `self · other`.
    pub fn mul(&self, other: &Dyadic) -> Dyadic {
        if self.is_zero() || other.is_zero() {
            return Dyadic::zero();
        }
        let mut limbs = vec![0u64; self.limbs.len() + other.limbs.len()];
        for (i, &x) in self.limbs.iter().enumerate() {
            let mut carry = 0u128;
            for (j, &y) in other.limbs.iter().enumerate() {
                let t = limbs[i + j] as u128 + x as u128 * y as u128 + carry;
                limbs[i + j] = t as u64;
                carry = t >> 64;
            }
            let mut k = i + other.limbs.len();
            while carry > 0 {
                let t = limbs[k] as u128 + carry;
                limbs[k] = t as u64;
                carry = t >> 64;
                k += 1;
            }
        }
        let mut d = Dyadic {
            limbs,
            exp: self.exp + other.exp,
        };
        d.trim();
        d
    }

    /// `self += other`.
    pub fn add(&mut self, other: &Dyadic) {
        if other.is_zero() {
            return;
        }
        if self.is_zero() {
            *self = other.clone();
            return;
        }
        let exp = self.exp.min(other.exp);
        let mut a = self.shifted((self.exp - exp) as u64);
        let b = other.shifted((other.exp - exp) as u64);
        if a.len() < b.len() {
            a.resize(b.len(), 0);
        }
        let mut carry = 0u64;
        for (i, x) in a.iter_mut().enumerate() {
            let y = b.get(i).copied().unwrap_or(0);
            let (s1, c1) = x.overflowing_add(y);
            let (s2, c2) = s1.overflowing_add(carry);
            *x = s2;
            carry = (c1 as u64) + (c2 as u64);
        }
        if carry > 0 {
            a.push(carry);
        }
        self.limbs = a;
        self.exp = exp;
        self.trim();
    }

    /// The number of 64-bit limbs (the value's size, for cost caps).
    pub fn limbs(&self) -> usize {
        self.limbs.len()
    }

    /// A bound `t` with `self < 2^t` (for a non-zero value).
    pub fn top(&self) -> i64 {
        self.exp + 64 * self.limbs.len() as i64
    }

    /// `self · 2^-shift` to within a relative `2^-52` (the top 64 bits,
    /// truncated, then rounded once to `f64`): an approximation, never a
    /// bound by itself.
    pub fn approx_scaled(&self, shift: i64) -> f64 {
        let Some(&hi) = self.limbs.last() else {
            return 0.0;
        };
        let n = self.limbs.len();
        let lz = hi.leading_zeros();
        let mut top = hi << lz;
        if lz > 0 && n >= 2 {
            top |= self.limbs[n - 2] >> (64 - lz);
        }
        // top · 2^(exp + 64 (n - 1) - lz) is the value, truncated.
        let e = self.exp + 64 * (n as i64 - 1) - lz as i64 - shift;
        (top as f64) * 2f64.powi(e.clamp(-1100, 1100) as i32)
    }

    /// Compares two values exactly.
    pub fn compare(&self, other: &Dyadic) -> Ordering {
        match (self.is_zero(), other.is_zero()) {
            (true, true) => return Ordering::Equal,
            (true, false) => return Ordering::Less,
            (false, true) => return Ordering::Greater,
            _ => {}
        }
        let exp = self.exp.min(other.exp);
        let mut a = self.shifted((self.exp - exp) as u64);
        let mut b = other.shifted((other.exp - exp) as u64);
        for v in [&mut a, &mut b] {
            while v.last() == Some(&0) {
                v.pop();
            }
        }
        a.len()
            .cmp(&b.len())
            .then_with(|| a.iter().rev().cmp(b.iter().rev()))
    }
}

/// Divides every weight by the same positive rational so that the weights'
/// integer parts are coprime (their greatest common divisor, powers of two
/// included, taken out): the vector's *direction*, which is all a belief's
/// exact weights mean, stays the same, and a belief that comes back along
/// a loop comes back to the same small numbers (its weights had grown by
/// the product of the loop's probabilities). Exact: a GCD and exact
/// divisions on integers.
pub(crate) fn reduce_common(weights: &mut [(u32, Dyadic)]) {
    use num_integer::Integer;
    use num_traits::{One, Zero};
    let Some(exp) = weights
        .iter()
        .filter(|w| !w.1.is_zero())
        .map(|w| w.1.exp)
        .min()
    else {
        return;
    };
    let ints: Vec<BigUint> = weights
        .iter()
        .map(|w| {
            if w.1.is_zero() {
                BigUint::zero()
            } else {
                big_of(&w.1.shifted((w.1.exp - exp) as u64))
            }
        })
        .collect();
    let mut g = BigUint::zero();
    for v in &ints {
        // `gcd(g, v) = gcd(g, v mod g)`: once `g` is the common factor, each
        // further entry costs one division, not a GCD of full-size numbers.
        g = if g.is_zero() {
            v.clone()
        } else {
            let r = v % &g;
            if r.is_zero() {
                continue;
            }
            g.gcd(&r)
        };
        if g.is_one() {
            // Coprime: nothing divides out (most paths end here after a
            // few entries).
            break;
        }
    }
    if g.is_zero() {
        return;
    }
    let one = g.is_one();
    for (w, v) in weights.iter_mut().zip(ints) {
        let q = if one { v } else { v / &g };
        w.1 = Dyadic {
            limbs: q.to_u64_digits(),
            exp: 0,
        };
        w.1.trim();
    }
}

/// Little-endian 64-bit limbs as a `num_bigint` integer (its GCD and
/// division: the first, hand-written, shift-and-subtract versions were 89%
/// of rock [7,7]'s run).
fn big_of(limbs: &[u64]) -> BigUint {
    let digits: Vec<u32> = limbs
        .iter()
        .flat_map(|&l| [l as u32, (l >> 32) as u32])
        .collect();
    BigUint::new(digits)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sums_and_products_are_exact() {
        // 0.1 + 0.9 is not 1 in binary: the exact sum exceeds 1 by 2^-55.
        let mut s = Dyadic::of(0.1);
        s.add(&Dyadic::of(0.9));
        assert_eq!(s.compare(&Dyadic::of(1.0)), Ordering::Greater);
        // 0.5 + 0.25 + 0.25 is exactly 1.
        let mut t = Dyadic::of(0.5);
        t.add(&Dyadic::of(0.25));
        t.add(&Dyadic::of(0.25));
        assert_eq!(t.compare(&Dyadic::of(1.0)), Ordering::Equal);
        // 3 · 2^-1074 · 2^60 = 3 · 2^-1014, far apart exponents.
        let tiny = Dyadic::of(f64::from_bits(3));
        assert_eq!(
            tiny.times(2f64.powi(60))
                .compare(&Dyadic::of(3.0 * 2f64.powi(-1014))),
            Ordering::Equal
        );
        let p = Dyadic::of(0.1)
            .mul(&Dyadic::of(3.0))
            .mul(&Dyadic::of(2f64.powi(-900)));
        assert_eq!(
            p.compare(&Dyadic::of(0.1).times(3.0).times(2f64.powi(-900))),
            Ordering::Equal
        );
        let mut big = Dyadic::of(1e300);
        big.add(&tiny);
        assert_eq!(big.compare(&Dyadic::of(1e300)), Ordering::Greater);
        // (1/3 in f64) · 3 is not 1 exactly, though it rounds to 1.
        let third = Dyadic::of(1.0 / 3.0).times(3.0);
        assert_ne!(third.compare(&Dyadic::of(1.0)), Ordering::Equal);
        assert_eq!(Dyadic::zero().compare(&Dyadic::of(0.0)), Ordering::Equal);
    }

    #[test]
    fn a_common_factor_comes_out_and_the_direction_stays() {
        // (7, 3, 3) times a factor of many limbs, and a power of two.
        let mut f = Dyadic::of(0.3);
        for _ in 0..40 {
            f = f.mul(&Dyadic::of(0.7)).mul(&Dyadic::of(1.0 / 3.0));
        }
        assert!(f.limbs() > 20);
        let mut w: Vec<(u32, Dyadic)> = [7.0, 3.0, 3.0, 0.0]
            .iter()
            .enumerate()
            .map(|(s, &x)| (s as u32, f.times(x).times(2f64.powi(-30))))
            .collect();
        reduce_common(&mut w);
        for (k, want) in [7.0, 3.0, 3.0, 0.0].iter().enumerate() {
            assert_eq!(w[k].1.compare(&Dyadic::of(*want)), Ordering::Equal, "{k}");
        }
        // Coprime already: unchanged up to the exponent.
        let mut v = vec![(0, Dyadic::of(0.75)), (1, Dyadic::of(0.5))];
        reduce_common(&mut v);
        assert_eq!(v[0].1.compare(&Dyadic::of(3.0)), Ordering::Equal);
        assert_eq!(v[1].1.compare(&Dyadic::of(2.0)), Ordering::Equal);
        // A one-limb common factor (3^30) of coprime numbers of two limbs
        // (5^40 and 7^40): the limb-by-limb division.
        let power = |x: f64, k: usize| (0..k).fold(Dyadic::of(1.0), |p, _| p.mul(&Dyadic::of(x)));
        let g = power(3.0, 30);
        let (a, b) = (power(5.0, 40), power(7.0, 40));
        assert!(a.limbs() >= 2 && b.limbs() >= 2);
        let mut u = vec![(0, a.mul(&g)), (1, b.mul(&g))];
        reduce_common(&mut u);
        assert_eq!(u[0].1.compare(&a), Ordering::Equal);
        assert_eq!(u[1].1.compare(&b), Ordering::Equal);
    }
}
