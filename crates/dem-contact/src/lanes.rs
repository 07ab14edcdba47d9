//! Arithmetic written once for one contact or for [`LANES`] contacts side by side.
//!
//! A contact law written over [`Real`] runs on `f64` (one contact) and on
//! [`Lanes`] (several contacts at once, which the compiler turns into SIMD
//! instructions). Every lane performs exactly the IEEE operations the `f64`
//! version performs, in the same order, so both give the same bits. Branches
//! become [`Real::select`]: both sides are computed and each lane keeps its
//! own; a side a lane does not keep may hold an infinity or a NaN, harmlessly.
//!
//! [`V3`] is a 3-vector over [`Real`] whose dot product, norm and cross
//! product associate like nalgebra's (`(x·x' + y·y') + z·z'`), so an `f64`
//! law built on it reproduces one built on [`crate::Vec3`].

use crate::math::Vec3;
use std::ops::{Add, BitAnd, BitOr, Div, Mul, Neg, Not, Sub};

/// Number of contacts a [`Lanes`] value holds.
pub const LANES: usize = 4;
const _: () = assert!(LANES == 4, "lanes_array lists the lanes one by one");

/// `[f(0), f(1), …]` for the [`LANES`] lanes, written out so that it always
/// inlines (`std::array::from_fn` may not, inside a SIMD kernel).
#[inline(always)]
pub fn lanes_array<T>(mut f: impl FnMut(usize) -> T) -> [T; LANES] {
    [f(0), f(1), f(2), f(3)]
}

/// A true/false value per lane (`bool` for one contact).
pub trait Mask: Copy + BitAnd<Output = Self> + BitOr<Output = Self> + Not<Output = Self> {
    /// The same value in every lane.
    fn splat(value: bool) -> Self;
    /// Lane `l` is `f(l)` (`bool` has the one lane 0).
    fn from_fn(f: impl FnMut(usize) -> bool) -> Self;
    /// The value of lane `l` (`bool` has one lane, whatever `l`).
    fn lane(self, l: usize) -> bool;
    /// True when some lane is true (a branch that skips work no lane needs).
    fn any(self) -> bool;
}

impl Mask for bool {
    #[inline(always)]
    fn splat(value: bool) -> Self {
        value
    }
    #[inline(always)]
    fn from_fn(mut f: impl FnMut(usize) -> bool) -> Self {
        f(0)
    }
    #[inline(always)]
    fn lane(self, _l: usize) -> bool {
        self
    }
    #[inline(always)]
    fn any(self) -> bool {
        self
    }
}

/// A floating-point number, or one per lane.
pub trait Real:
    Copy + Add<Output = Self> + Sub<Output = Self> + Mul<Output = Self> + Div<Output = Self> + Neg<Output = Self>
{
    /// Per-lane truth values of comparisons.
    type Mask: Mask;
    /// The same value in every lane.
    fn splat(value: f64) -> Self;
    /// Lane `l` is `f(l)` (`f64` has the one lane 0).
    fn from_fn(f: impl FnMut(usize) -> f64) -> Self;
    /// The value of lane `l` (`f64` has one lane, whatever `l`).
    fn lane(self, l: usize) -> f64;
    /// Square root.
    fn sqrt(self) -> Self;
    /// Absolute value.
    fn abs(self) -> Self;
    /// `f64::min` per lane.
    fn min(self, other: Self) -> Self;
    /// `f64::max` per lane.
    fn max(self, other: Self) -> Self;
    /// `self > other`.
    fn gt(self, other: Self) -> Self::Mask;
    /// `self <= other`.
    fn le(self, other: Self) -> Self::Mask;
    /// `self == other`.
    fn eq(self, other: Self) -> Self::Mask;
    /// `if_true` where `mask` holds, `if_false` elsewhere.
    fn select(mask: Self::Mask, if_true: Self, if_false: Self) -> Self;
}

impl Real for f64 {
    type Mask = bool;
    #[inline(always)]
    fn splat(value: f64) -> Self {
        value
    }
    #[inline(always)]
    fn from_fn(mut f: impl FnMut(usize) -> f64) -> Self {
        f(0)
    }
    #[inline(always)]
    fn lane(self, _l: usize) -> f64 {
        self
    }
    #[inline(always)]
    fn sqrt(self) -> Self {
        f64::sqrt(self)
    }
    #[inline(always)]
    fn abs(self) -> Self {
        f64::abs(self)
    }
    #[inline(always)]
    fn min(self, other: Self) -> Self {
        f64::min(self, other)
    }
    #[inline(always)]
    fn max(self, other: Self) -> Self {
        f64::max(self, other)
    }
    #[inline(always)]
    fn gt(self, other: Self) -> bool {
        self > other
    }
    #[inline(always)]
    fn le(self, other: Self) -> bool {
        self <= other
    }
    #[inline(always)]
    fn eq(self, other: Self) -> bool {
        self == other
    }
    #[inline(always)]
    fn select(mask: bool, if_true: Self, if_false: Self) -> Self {
        if mask {
            if_true
        } else {
            if_false
        }
    }
}

/// [`LANES`] numbers, one per contact.
#[derive(Clone, Copy, Debug, PartialEq)]
#[repr(align(32))]
pub struct Lanes(pub [f64; LANES]);

/// [`LANES`] truth values, one per contact: all bits set for true, none for
/// false (the form SIMD comparisons give, so a select is three bit operations).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[repr(align(32))]
pub struct LaneMask(pub [u64; LANES]);

/// The bits of a true lane.
const TRUE_BITS: u64 = u64::MAX;

#[inline(always)]
fn mask_bits(value: bool) -> u64 {
    if value {
        TRUE_BITS
    } else {
        0
    }
}

impl Lanes {
    #[inline(always)]
    fn map2(self, other: Self, f: impl Fn(f64, f64) -> f64) -> Self {
        Lanes(lanes_array(|l| f(self.0[l], other.0[l])))
    }
    #[inline(always)]
    fn compare(self, other: Self, f: impl Fn(f64, f64) -> bool) -> LaneMask {
        LaneMask(lanes_array(|l| mask_bits(f(self.0[l], other.0[l]))))
    }
}

macro_rules! lane_binary_op {
    ($trait:ident, $method:ident, $op:tt, $type:ty) => {
        impl $trait for $type {
            type Output = $type;
            #[inline(always)]
            fn $method(self, other: $type) -> $type {
                Self(lanes_array(|l| self.0[l] $op other.0[l]))
            }
        }
    };
}
lane_binary_op!(Add, add, +, Lanes);
lane_binary_op!(Sub, sub, -, Lanes);
lane_binary_op!(Mul, mul, *, Lanes);
lane_binary_op!(Div, div, /, Lanes);
lane_binary_op!(BitAnd, bitand, &, LaneMask);
lane_binary_op!(BitOr, bitor, |, LaneMask);

impl Neg for Lanes {
    type Output = Lanes;
    #[inline(always)]
    fn neg(self) -> Lanes {
        Lanes(lanes_array(|l| -self.0[l]))
    }
}

impl Not for LaneMask {
    type Output = LaneMask;
    #[inline(always)]
    fn not(self) -> LaneMask {
        LaneMask(lanes_array(|l| !self.0[l]))
    }
}

impl Mask for LaneMask {
    #[inline(always)]
    fn splat(value: bool) -> Self {
        LaneMask([mask_bits(value); LANES])
    }
    #[inline(always)]
    fn from_fn(mut f: impl FnMut(usize) -> bool) -> Self {
        LaneMask(lanes_array(|l| mask_bits(f(l))))
    }
    #[inline(always)]
    fn lane(self, l: usize) -> bool {
        self.0[l] != 0
    }
    #[inline(always)]
    fn any(self) -> bool {
        (self.0[0] | self.0[1] | self.0[2] | self.0[3]) != 0
    }
}

impl Real for Lanes {
    type Mask = LaneMask;
    #[inline(always)]
    fn splat(value: f64) -> Self {
        Lanes([value; LANES])
    }
    #[inline(always)]
    fn from_fn(f: impl FnMut(usize) -> f64) -> Self {
        Lanes(lanes_array(f))
    }
    #[inline(always)]
    fn lane(self, l: usize) -> f64 {
        self.0[l]
    }
    #[inline(always)]
    fn sqrt(self) -> Self {
        Lanes(lanes_array(|l| self.0[l].sqrt()))
    }
    #[inline(always)]
    fn abs(self) -> Self {
        Lanes(lanes_array(|l| self.0[l].abs()))
    }
    #[inline(always)]
    fn min(self, other: Self) -> Self {
        self.map2(other, f64::min)
    }
    #[inline(always)]
    fn max(self, other: Self) -> Self {
        self.map2(other, f64::max)
    }
    #[inline(always)]
    fn gt(self, other: Self) -> LaneMask {
        self.compare(other, |a, b| a > b)
    }
    #[inline(always)]
    fn le(self, other: Self) -> LaneMask {
        self.compare(other, |a, b| a <= b)
    }
    #[inline(always)]
    fn eq(self, other: Self) -> LaneMask {
        self.compare(other, |a, b| a == b)
    }
    #[inline(always)]
    fn select(mask: LaneMask, if_true: Self, if_false: Self) -> Self {
        let pick = |l: usize| (if_true.0[l].to_bits() & mask.0[l]) | (if_false.0[l].to_bits() & !mask.0[l]);
        Lanes(lanes_array(|l| f64::from_bits(pick(l))))
    }
}

/// A 3-vector over [`Real`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct V3<R> {
    /// x component.
    pub x: R,
    /// y component.
    pub y: R,
    /// z component.
    pub z: R,
}

impl<R: Real> V3<R> {
    /// The zero vector.
    #[inline(always)]
    pub fn zeros() -> Self {
        let zero = R::splat(0.0);
        V3 { x: zero, y: zero, z: zero }
    }
    /// Dot product, `(x·x' + y·y') + z·z'`.
    #[inline(always)]
    pub fn dot(&self, other: &Self) -> R {
        self.x * other.x + self.y * other.y + self.z * other.z
    }
    /// Squared length.
    #[inline(always)]
    pub fn norm_squared(&self) -> R {
        self.dot(self)
    }
    /// Length.
    #[inline(always)]
    pub fn norm(&self) -> R {
        self.norm_squared().sqrt()
    }
    /// Cross product.
    #[inline(always)]
    pub fn cross(&self, b: &Self) -> Self {
        V3 { x: self.y * b.z - self.z * b.y, y: self.z * b.x - self.x * b.z, z: self.x * b.y - self.y * b.x }
    }
    /// Each component divided by `s`.
    #[inline(always)]
    pub fn unscale(&self, s: R) -> Self {
        V3 { x: self.x / s, y: self.y / s, z: self.z / s }
    }
    /// Each component times `s`.
    #[inline(always)]
    pub fn scale(&self, s: R) -> Self {
        V3 { x: self.x * s, y: self.y * s, z: self.z * s }
    }
    /// `if_true` where `mask` holds, `if_false` elsewhere.
    #[inline(always)]
    pub fn select(mask: R::Mask, if_true: &Self, if_false: &Self) -> Self {
        V3 {
            x: R::select(mask, if_true.x, if_false.x),
            y: R::select(mask, if_true.y, if_false.y),
            z: R::select(mask, if_true.z, if_false.z),
        }
    }
}

impl<R: Real> Add for V3<R> {
    type Output = Self;
    #[inline(always)]
    fn add(self, b: Self) -> Self {
        V3 { x: self.x + b.x, y: self.y + b.y, z: self.z + b.z }
    }
}

impl<R: Real> Sub for V3<R> {
    type Output = Self;
    #[inline(always)]
    fn sub(self, b: Self) -> Self {
        V3 { x: self.x - b.x, y: self.y - b.y, z: self.z - b.z }
    }
}

impl From<Vec3> for V3<f64> {
    #[inline(always)]
    fn from(v: Vec3) -> Self {
        V3 { x: v.x, y: v.y, z: v.z }
    }
}

impl From<V3<f64>> for Vec3 {
    #[inline(always)]
    fn from(v: V3<f64>) -> Self {
        Vec3::new(v.x, v.y, v.z)
    }
}

impl<R: Real> V3<R> {
    /// Lane `l` is `f(l)`.
    #[inline(always)]
    pub fn from_fn(mut f: impl FnMut(usize) -> Vec3) -> Self {
        let x = R::from_fn(|l| f(l).x);
        let y = R::from_fn(|l| f(l).y);
        let z = R::from_fn(|l| f(l).z);
        V3 { x, y, z }
    }
    /// The vector of lane `l`.
    #[inline(always)]
    pub fn lane(&self, l: usize) -> Vec3 {
        Vec3::new(self.x.lane(l), self.y.lane(l), self.z.lane(l))
    }
    /// The part perpendicular to the unit vector `n`.
    #[inline(always)]
    pub fn tangential_part(&self, n: &Self) -> Self {
        *self - n.scale(self.dot(n))
    }
    /// Scaled down to length `max_len` where it is longer (unchanged where `max_len` ≥ its length).
    #[inline(always)]
    pub fn capped(&self, max_len: R) -> Self {
        let len2 = self.norm_squared();
        let zero = R::splat(0.0);
        let longer = len2.gt(max_len * max_len) & len2.gt(zero);
        V3::select(longer, &self.scale(max_len.max(zero) / len2.sqrt()), self)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn vector_operations_match_nalgebra_bit_for_bit() {
        let a = Vec3::new(0.1, -2.3e-3, 7.7);
        let b = Vec3::new(-1.9, 4.4e5, 1.0 / 3.0);
        let (va, vb) = (V3::from(a), V3::from(b));
        assert_eq!(va.dot(&vb).to_bits(), a.dot(&b).to_bits());
        assert_eq!(va.norm().to_bits(), a.norm().to_bits());
        assert_eq!(Vec3::from(va.cross(&vb)), a.cross(&b));
        assert_eq!(Vec3::from(va.scale(0.3) - vb), a * 0.3 - b);
    }

    #[test]
    fn lanes_compute_each_lane_as_f64_does() {
        let x = Lanes([1.0, -0.0, f64::NAN, 2.5]);
        let y = Lanes([3.0, 0.0, 1.0, -2.5]);
        let lanes = [x / y, x.min(y), x.max(y), (x * y).sqrt(), -x.abs()];
        for l in 0..LANES {
            let (a, b) = (x.0[l], y.0[l]);
            let scalar = [a / b, a.min(b), a.max(b), (a * b).sqrt(), -a.abs()];
            for (v, s) in lanes.iter().zip(scalar) {
                assert_eq!(v.0[l].to_bits(), s.to_bits());
            }
        }
        let keep = x.gt(y) | x.eq(y);
        assert_eq!(keep, LaneMask([0, u64::MAX, 0, u64::MAX]));
        assert_eq!(Lanes::select(keep, x, y).0[..2], [3.0, -0.0]);
    }
}
