//! The pair criterion and the validity of a sphere, shared by every broad
//! phase so that all of them agree bit for bit with the brute force.

use crate::math::Vec3;

/// Number of spheres to consider: the shortest input slice, capped so that
/// every index fits in a `u32`.
#[inline]
pub(super) fn sphere_count(positions: &[Vec3], radii: &[f64], active: &[bool]) -> usize {
    positions.len().min(radii.len()).min(active.len()).min(u32::MAX as usize)
}

/// The margin (m) actually used: NaN and negative values become 0.
#[inline]
pub(super) fn sanitize_margin(margin_m: f64) -> f64 {
    if margin_m > 0.0 {
        margin_m
    } else {
        0.0
    }
}

/// Centre (m) and radius (m) of sphere `i` if it takes part in the broad
/// phase: active, finite centre, finite non-negative radius. `i` must be
/// below [`sphere_count`].
#[inline]
pub(super) fn sphere(positions: &[Vec3], radii: &[f64], active: &[bool], i: usize) -> Option<([f64; 3], f64)> {
    let p = &positions[i];
    let r = radii[i];
    let valid = active[i] && r.is_finite() && r >= 0.0 && p.x.is_finite() && p.y.is_finite() && p.z.is_finite();
    valid.then_some(([p.x, p.y, p.z], r))
}

/// True when the centres `pi`, `pj` (m) are closer than `ri + rj + margin`
/// (m). Always call it with the lower index first so that every
/// implementation performs the same floating-point operations.
#[inline(always)]
pub(super) fn within_reach(pi: [f64; 3], ri: f64, pj: [f64; 3], rj: f64, margin: f64) -> bool {
    let dx = pj[0] - pi[0];
    let dy = pj[1] - pi[1];
    let dz = pj[2] - pi[2];
    let s = ri + rj + margin;
    dx * dx + dy * dy + dz * dz < s * s
}
