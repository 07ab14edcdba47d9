//! O(N²) reference broad phase, for tests and systems of a few hundred
//! spheres.

use super::reach::{sanitize_margin, sphere, sphere_count, within_reach};
use crate::math::Vec3;

/// Reference implementation of [`super::BroadPhase::find_pairs`]: tests all
/// N(N-1)/2 pairs. Same contract and units (m); meant for tests and for
/// systems of a few hundred spheres.
pub fn find_pairs(positions: &[Vec3], radii: &[f64], active: &[bool], margin_m: f64, pairs: &mut Vec<[u32; 2]>) {
    pairs.clear();
    let margin = sanitize_margin(margin_m);
    let n = sphere_count(positions, radii, active);
    let spheres: Vec<(u32, [f64; 3], f64)> =
        (0..n).filter_map(|i| sphere(positions, radii, active, i).map(|(p, r)| (i as u32, p, r))).collect();
    for (a, &(i, pi, ri)) in spheres.iter().enumerate() {
        for &(j, pj, rj) in &spheres[a + 1..] {
            if within_reach(pi, ri, pj, rj, margin) {
                pairs.push([i, j]);
            }
        }
    }
}
