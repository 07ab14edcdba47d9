//! Unit quaternions over [`Real`]: one rotation, or one per lane.
//!
//! Each operation performs nalgebra 0.35's IEEE operations in nalgebra's
//! order (its `UnitQuaternion` product, vector rotation, normalisation and
//! `from_scaled_axis`), so a clump turned here, four at a time, ends with
//! the bits nalgebra would give it.

use dem_contact::lanes::{Real, V3};
use nalgebra::{Quaternion, UnitQuaternion};

/// A quaternion w + xi + yj + zk (a rotation when of unit length).
#[derive(Clone, Copy, Debug)]
pub struct QuatOf<R: Real> {
    /// Scalar part.
    pub w: R,
    /// Vector part (i, j, k).
    pub v: V3<R>,
}

impl<R: Real> QuatOf<R> {
    /// Lane `l` is `q(l)`.
    #[inline(always)]
    pub fn from_fn(mut q: impl FnMut(usize) -> UnitQuaternion<f64>) -> Self {
        let w = R::from_fn(|l| q(l).w);
        let v = V3::from_fn(|l| q(l).imag());
        QuatOf { w, v }
    }

    /// The rotation of lane `l` (taken as of unit length, as nalgebra's products are).
    #[inline(always)]
    pub fn lane(&self, l: usize) -> UnitQuaternion<f64> {
        let v = self.v.lane(l);
        UnitQuaternion::new_unchecked(Quaternion::new(self.w.lane(l), v.x, v.y, v.z))
    }

    /// The pure quaternion 0 + v.
    #[inline(always)]
    pub fn from_imag(v: V3<R>) -> Self {
        QuatOf { w: R::splat(0.0), v }
    }

    /// The inverse rotation (conjugate).
    #[inline(always)]
    pub fn conjugate(&self) -> Self {
        QuatOf { w: self.w, v: V3 { x: -self.v.x, y: -self.v.y, z: -self.v.z } }
    }

    /// Hamilton product `self · rhs`.
    #[inline(always)]
    pub fn mul(&self, rhs: &Self) -> Self {
        let (a, b) = (self, rhs);
        QuatOf {
            w: a.w * b.w - a.v.x * b.v.x - a.v.y * b.v.y - a.v.z * b.v.z,
            v: V3 {
                x: a.w * b.v.x + a.v.x * b.w + a.v.y * b.v.z - a.v.z * b.v.y,
                y: a.w * b.v.y - a.v.x * b.v.z + a.v.y * b.w + a.v.z * b.v.x,
                z: a.w * b.v.z + a.v.x * b.v.y - a.v.y * b.v.x + a.v.z * b.w,
            },
        }
    }

    /// Each component times `s`.
    #[inline(always)]
    pub fn scale(&self, s: R) -> Self {
        QuatOf { w: self.w * s, v: self.v.scale(s) }
    }

    /// Component-wise sum.
    #[inline(always)]
    pub fn add(&self, rhs: &Self) -> Self {
        QuatOf { w: self.w + rhs.w, v: self.v + rhs.v }
    }

    /// Divided by its length (the length summed as (x² + z²) + (y² + w²)).
    #[inline(always)]
    pub fn normalized(&self) -> Self {
        let v = &self.v;
        let norm = ((v.x * v.x + v.z * v.z) + (v.y * v.y + self.w * self.w)).sqrt();
        QuatOf { w: self.w / norm, v: v.unscale(norm) }
    }

    /// `r` turned by this rotation: t = 2 v × r, then r + w t + v × t.
    #[inline(always)]
    pub fn rotate(&self, r: &V3<R>) -> V3<R> {
        let t = self.v.cross(r).scale(R::splat(2.0));
        let cross = self.v.cross(&t);
        t.scale(self.w) + cross + *r
    }

    /// The rotation by angle |a| about a (rad), by the quaternion exponential
    /// of a/2; the identity when |a/2|² is at most ε².
    #[inline(always)]
    pub fn from_scaled_axis(a: &V3<R>) -> Self {
        // a·½ has the bits of nalgebra's a/2 (both are the exact half, rounded).
        let half = a.scale(R::splat(0.5));
        let nn = half.norm_squared();
        let n = nn.sqrt();
        let (sin, cos) = sin_cos(n);
        let turned = QuatOf { w: cos, v: half.scale(sin / n) };
        let eps = R::splat(f64::EPSILON);
        let small = nn.le(eps * eps);
        let identity = QuatOf { w: R::splat(1.0), v: V3::zeros() };
        QuatOf { w: R::select(small, identity.w, turned.w), v: V3::select(small, &identity.v, &turned.v) }
    }
}

/// Sine and cosine of each lane (the C library's, whose calls spill every
/// vector register: kept out of line so the code around them stays in SIMD registers).
#[inline(never)]
fn sin_cos<R: Real>(x: R) -> (R, R) {
    (R::from_fn(|l| x.lane(l).sin()), R::from_fn(|l| x.lane(l).cos()))
}
