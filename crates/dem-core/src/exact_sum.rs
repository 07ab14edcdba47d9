//! Exact sums of `f64` values, rounded once: the same bits whatever the
//! order of the terms and however they are split into partial sums (on
//! threads or ranks, [`crate::domain`]).
//!
//! An [`ExactSum`] holds the sum as a fixed-point integer in units of
//! 2⁻¹⁰⁷⁴ (the smallest subnormal), 2 176 bits in two's complement: wide
//! enough for every finite `f64` and 2⁶³ additions of the largest. Integer
//! addition is exact and associative, so the state does not depend on the
//! order of the terms; [`ExactSum::value`] rounds it to the nearest `f64`
//! (ties to even), once. Infinities and NaN are carried beside it, as
//! floating-point addition would combine them.

use serde::{Deserialize, Serialize};

/// 64-bit limbs of the accumulator, least significant first.
const LIMBS: usize = 34;

/// An exact sum of `f64` values (see the module documentation).
#[derive(Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct ExactSum {
    limbs: Vec<u64>,
    /// The bits of the sum of the non-finite terms (of 0 when there is none).
    non_finite: u64,
}

impl Default for ExactSum {
    fn default() -> Self {
        ExactSum { limbs: vec![0; LIMBS], non_finite: 0.0f64.to_bits() }
    }
}

impl ExactSum {
    /// The empty sum (0).
    pub fn new() -> Self {
        Self::default()
    }

    /// Adds `x`, exactly.
    pub fn add(&mut self, x: f64) {
        if !x.is_finite() {
            self.non_finite = (f64::from_bits(self.non_finite) + x).to_bits();
            return;
        }
        let bits = x.to_bits();
        let exponent = ((bits >> 52) & 0x7ff) as u32;
        let fraction = bits & ((1 << 52) - 1);
        // |x| = magnitude × 2^(shift − 1074).
        let (magnitude, shift) = match exponent {
            0 => (fraction, 0),
            e => (fraction | (1 << 52), e - 1),
        };
        if magnitude == 0 {
            return;
        }
        let (limb, offset) = ((shift / 64) as usize, shift % 64);
        let low = magnitude << offset;
        let high = if offset == 0 { 0 } else { magnitude >> (64 - offset) };
        let op = if bits >> 63 == 0 { u64::overflowing_add } else { u64::overflowing_sub };
        self.apply_at(limb, low, high, op);
    }

    /// Adds every term of `other` (the sum of both, exactly).
    pub fn merge(&mut self, other: &ExactSum) {
        let mut carry = false;
        for (a, &b) in self.limbs.iter_mut().zip(&other.limbs) {
            let (sum, c1) = a.overflowing_add(b);
            let (sum, c2) = sum.overflowing_add(carry as u64);
            *a = sum;
            carry = c1 || c2;
        }
        self.non_finite = (f64::from_bits(self.non_finite) + f64::from_bits(other.non_finite)).to_bits();
    }

    /// The sum, rounded to the nearest `f64` (ties to even); ±∞ beyond the
    /// largest `f64`, and what the non-finite terms give when there are any.
    pub fn value(&self) -> f64 {
        let non_finite = f64::from_bits(self.non_finite);
        if non_finite != 0.0 {
            return non_finite;
        }
        let negative = self.limbs[LIMBS - 1] >> 63 == 1;
        let magnitude = if negative { negated(&self.limbs) } else { self.limbs.clone() };
        let Some(top) = highest_bit(&magnitude) else { return 0.0 };
        let bits = if top < 53 {
            // Below 2^-1021 every multiple of 2^-1074 is an f64: its bits are the integer.
            magnitude[0]
        } else {
            let low = top - 52;
            let mut mantissa = bits_at(&magnitude, low, 53);
            let round = bit_at(&magnitude, low - 1);
            let sticky = any_below(&magnitude, low - 1);
            let mut exponent = top as u64 - 51;
            if round && (sticky || mantissa & 1 == 1) {
                mantissa += 1;
                if mantissa == 1 << 53 {
                    mantissa >>= 1;
                    exponent += 1;
                }
            }
            if exponent >= 0x7ff {
                return if negative { f64::NEG_INFINITY } else { f64::INFINITY };
            }
            (exponent << 52) | (mantissa & ((1 << 52) - 1))
        };
        let value = f64::from_bits(bits);
        if negative {
            -value
        } else {
            value
        }
    }

    /// Adds (`op` = `u64::overflowing_add`) or subtracts
    /// (`u64::overflowing_sub`) `low` at `limb` and `high` at the limb
    /// above, carrying (or borrowing) on up.
    fn apply_at(&mut self, limb: usize, low: u64, high: u64, op: fn(u64, u64) -> (u64, bool)) {
        let (value, mut carry) = op(self.limbs[limb], low);
        self.limbs[limb] = value;
        let mut operand = high;
        for l in &mut self.limbs[limb + 1..] {
            if !carry && operand == 0 {
                break;
            }
            let (value, c1) = op(*l, operand);
            let (value, c2) = op(value, carry as u64);
            *l = value;
            carry = c1 || c2;
            operand = 0;
        }
    }
}

impl FromIterator<f64> for ExactSum {
    fn from_iter<I: IntoIterator<Item = f64>>(terms: I) -> Self {
        let mut sum = ExactSum::new();
        for x in terms {
            sum.add(x);
        }
        sum
    }
}

/// The two's complement negation of `limbs`.
fn negated(limbs: &[u64]) -> Vec<u64> {
    let mut out: Vec<u64> = limbs.iter().map(|l| !l).collect();
    for l in &mut out {
        let (sum, carry) = l.overflowing_add(1);
        *l = sum;
        if !carry {
            break;
        }
    }
    out
}

/// Position of the highest set bit, if any.
fn highest_bit(limbs: &[u64]) -> Option<u32> {
    let k = limbs.iter().rposition(|&l| l != 0)?;
    Some(k as u32 * 64 + 63 - limbs[k].leading_zeros())
}

fn bit_at(limbs: &[u64], position: u32) -> bool {
    (limbs[(position / 64) as usize] >> (position % 64)) & 1 == 1
}

/// The `count` (≤ 64) bits from `position` up, as an integer.
fn bits_at(limbs: &[u64], position: u32, count: u32) -> u64 {
    let (k, offset) = ((position / 64) as usize, position % 64);
    let mut bits = limbs[k] >> offset;
    if offset != 0 && k + 1 < limbs.len() {
        bits |= limbs[k + 1] << (64 - offset);
    }
    bits & (u64::MAX >> (64 - count))
}

/// True when a bit below `position` is set.
fn any_below(limbs: &[u64], position: u32) -> bool {
    let (k, offset) = ((position / 64) as usize, position % 64);
    limbs[..k].iter().any(|&l| l != 0) || limbs[k] & ((1u64 << offset) - 1) != 0
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{RngExt, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    fn exact(terms: &[f64]) -> f64 {
        terms.iter().copied().collect::<ExactSum>().value()
    }

    #[test]
    fn cancellation_that_naive_sums_lose_is_exact() {
        assert_eq!(exact(&[1e100, 1.0, -1e100]), 1.0);
        // The f64 nearest 0.1, plus that nearest 0.2, less that nearest 0.3, is 2^-55.
        assert_eq!(exact(&[0.1, 0.2, -0.3]), 2f64.powi(-55));
        assert_eq!(exact(&[]), 0.0);
        assert_eq!(exact(&[-2.5]), -2.5);
    }

    #[test]
    fn subnormals_and_the_largest_values_are_exact() {
        let tiny = f64::from_bits(1);
        assert_eq!(exact(&[tiny, tiny]).to_bits(), 2);
        assert_eq!(exact(&[f64::MIN_POSITIVE, -tiny]).to_bits(), f64::MIN_POSITIVE.to_bits() - 1);
        assert_eq!(exact(&[f64::MAX, f64::MAX]), f64::INFINITY);
        assert_eq!(exact(&[f64::MAX, f64::MAX, -f64::MAX]), f64::MAX);
        assert_eq!(exact(&[-f64::MAX, -f64::MAX]), f64::NEG_INFINITY);
    }

    #[test]
    fn non_finite_terms_combine_as_in_floating_point() {
        assert_eq!(exact(&[1.0, f64::INFINITY]), f64::INFINITY);
        assert!(exact(&[f64::INFINITY, f64::NEG_INFINITY]).is_nan());
        assert!(exact(&[2.0, f64::NAN]).is_nan());
    }

    #[test]
    fn rounds_to_nearest_with_ties_to_even() {
        // Integers times 2^-30, summed exactly in i128, then rounded by the
        // integer-to-float conversion (nearest, ties to even) and scaled.
        let mut rng = ChaCha8Rng::seed_from_u64(7);
        let scale = 2f64.powi(-30);
        for _ in 0..2000 {
            let n = rng.random_range(1..40);
            // Each fits in 53 bits, so each term is exactly i × 2^-30.
            let ints: Vec<i64> =
                (0..n).map(|_| rng.random_range(-(1i64 << 53)..(1i64 << 53)) >> rng.random_range(0..50)).collect();
            let total: i128 = ints.iter().map(|&i| i as i128).sum();
            let terms: Vec<f64> = ints.iter().map(|&i| i as f64 * scale).collect();
            assert_eq!(exact(&terms).to_bits(), (total as f64 * scale).to_bits(), "{ints:?}");
        }
        // An exact tie between two f64 neighbours goes to the even one.
        let one_ulp = f64::EPSILON;
        assert_eq!(exact(&[1.0, 0.5 * one_ulp]), 1.0);
        assert_eq!(exact(&[1.0 + one_ulp, 0.5 * one_ulp]), 1.0 + 2.0 * one_ulp);
    }

    #[test]
    fn any_order_and_any_split_give_the_same_bits() {
        let mut rng = ChaCha8Rng::seed_from_u64(11);
        let terms: Vec<f64> =
            (0..5000).map(|_| rng.random_range(-1.0..1.0) * 10f64.powi(rng.random_range(-30..30))).collect();
        let expected = exact(&terms);
        let mut shuffled = terms.clone();
        for i in (1..shuffled.len()).rev() {
            shuffled.swap(i, rng.random_range(0..=i));
        }
        assert_eq!(exact(&shuffled).to_bits(), expected.to_bits());
        let (a, b) = shuffled.split_at(1234);
        let mut merged: ExactSum = a.iter().copied().collect();
        merged.merge(&b.iter().copied().collect());
        assert_eq!(merged.value().to_bits(), expected.to_bits());
        let naive: f64 = terms.iter().sum();
        assert!((naive - expected).abs() <= 1e-12 * terms.iter().map(|t| t.abs()).sum::<f64>());
    }
}
