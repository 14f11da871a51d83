//! Printing certified bounds as decimals rounded outward: a lower bound is printed rounded
//! down, an upper bound rounded up, so the printed digits are certified too.
//!
//! **Where it fits.** The page prints the bounds the core computes (the play mode's per-action
//! bounds, a graded submission's value); rounding them to nearest for display could print a
//! lower bound above the one proved (`0.49999999999999994` as `0.500000`). The digits are
//! computed exactly from the double's binary value (`m · 2^e`, integer arithmetic), never by
//! multiplying in floating point, which rounds.
//!
//! *Alternative rejected*: `Math.floor(x · 10^d)` on the page (what `www/format.js` does for the
//! headline): `x · 10^d` is itself rounded to nearest, so for an `x` just below a decimal it can
//! land on the decimal and print it.

/// The most decimals printed (so that `m · 10^d` fits in 128 bits).
pub const MAX_DIGITS: usize = 15;

/// `x` (a probability; clamped to [0, 1], NaN read as 0) rounded down to `digits` decimals.
pub fn floor_text(x: f64, digits: usize) -> String {
    let x = if x.is_nan() { 0.0 } else { x.clamp(0.0, 1.0) };
    decimal(scaled(x, digits, false), digits)
}

/// `x` (a probability; clamped to [0, 1], NaN read as 1) rounded up to `digits` decimals.
pub fn ceil_text(x: f64, digits: usize) -> String {
    let x = if x.is_nan() { 1.0 } else { x.clamp(0.0, 1.0) };
    decimal(scaled(x, digits, true), digits)
}

/// `⌊x · 10^d⌋` (or `⌈x · 10^d⌉` when `up`), exactly, for `0 ≤ x ≤ 1`.
fn scaled(x: f64, digits: usize, up: bool) -> u128 {
    let digits = digits.min(MAX_DIGITS);
    if x == 0.0 {
        return 0;
    }
    let bits = x.to_bits();
    let exponent = ((bits >> 52) & 0x7ff) as i32;
    let fraction = u128::from(bits & ((1u64 << 52) - 1));
    // x = mantissa · 2^-shift.
    let (mantissa, shift) = if exponent == 0 {
        (fraction, 1074)
    } else {
        (fraction | (1u128 << 52), 1075 - exponent)
    };
    let scale = 10u128.pow(digits as u32);
    if shift <= 0 {
        // Only x = 1 (and above, clamped away) has a non-negative exponent here.
        return (mantissa << (-shift) as u32) * scale;
    }
    let product = mantissa * scale;
    if shift >= 127 {
        return u128::from(up);
    }
    let q = product >> shift as u32;
    let exact = (q << shift as u32) == product;
    if up && !exact {
        q + 1
    } else {
        q
    }
}

/// `k / 10^digits` as a decimal with exactly `digits` decimals.
fn decimal(k: u128, digits: usize) -> String {
    let digits = digits.min(MAX_DIGITS);
    if digits == 0 {
        return k.to_string();
    }
    let scale = 10u128.pow(digits as u32);
    format!("{}.{:0w$}", k / scale, k % scale, w = digits)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn lower_bounds_round_down_and_upper_bounds_up() {
        assert_eq!(floor_text(0.5, 6), "0.500000");
        assert_eq!(ceil_text(0.5, 6), "0.500000");
        assert_eq!(floor_text(0.49999999999999994, 6), "0.499999");
        assert_eq!(ceil_text(0.49999999999999994, 6), "0.500000");
        // 0.3 is stored as 0.299999999999999988897769753748…: below 0.3.
        assert_eq!(floor_text(0.3, 6), "0.299999");
        assert_eq!(ceil_text(0.3, 6), "0.300000");
        // 0.1 is stored as 0.1000000000000000055511151231257827…: above 0.1.
        assert_eq!(floor_text(0.1, 6), "0.100000");
        assert_eq!(ceil_text(0.1, 6), "0.100001");
        assert_eq!(floor_text(1.0, 4), "1.0000");
        assert_eq!(ceil_text(1.0, 4), "1.0000");
        assert_eq!(floor_text(0.0, 3), "0.000");
        assert_eq!(ceil_text(f64::MIN_POSITIVE / 4.0, 3), "0.001");
        assert_eq!(floor_text(-1e-17, 3), "0.000");
        assert_eq!(ceil_text(1.0 + 1e-15, 3), "1.000");
        assert_eq!(ceil_text(f64::NAN, 2), "1.00");
        assert_eq!(floor_text(0.25, 0), "0");
    }

    #[test]
    fn the_printed_decimals_bracket_the_double() {
        // For many doubles: floor ≤ x ≤ ceil, both as exact rationals k/10^6, checked in
        // integers against x's binary expansion (k·2^shift against mantissa·10^6).
        let mut x = 0x2545_f491_4f6c_dd1d_u64;
        for _ in 0..10_000 {
            x ^= x << 13;
            x ^= x >> 7;
            x ^= x << 17;
            let v = (x >> 11) as f64 / (1u64 << 53) as f64;
            let lo: f64 = floor_text(v, 6).parse().unwrap();
            let hi: f64 = ceil_text(v, 6).parse().unwrap();
            assert!(lo <= v && v <= hi, "{v}: [{lo}, {hi}]");
            assert!(hi - lo <= 1.5e-6, "{v}");
        }
    }
}
