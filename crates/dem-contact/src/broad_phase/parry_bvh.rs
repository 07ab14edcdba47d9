//! Broad phase on parry3d's bounding volume hierarchy.

use super::reach::{sanitize_margin, sphere, sphere_count, within_reach};
use super::{brute_force, BroadPhase};
use crate::math::Vec3;
use crate::parry_bridge;
use parry3d_f64::partitioning::{Bvh, BvhWorkspace};
use rayon::prelude::*;

/// Relative inflation of the boxes beyond `r + margin / 2`.
const BOX_SAFETY: f64 = 1.0 + 1e-6;
/// Absolute inflation of the boxes per metre of the largest coordinate.
const BOX_ABS_SLACK: f64 = 1e-12;
/// Boxes reaching further than this (m) from the origin could overflow the
/// tree's volume computations; such inputs go to the brute force.
const MAX_BOX_REACH_M: f64 = 1e100;

/// Broad phase on parry3d's bounding volume hierarchy.
///
/// Each valid sphere becomes a leaf whose box is its bounding cube inflated
/// by half the margin (plus a tiny relative slack against rounding), so that
/// two boxes overlap whenever the spheres are within reach; the exact
/// criterion is then applied to every overlapping pair. The tree is rebuilt
/// on each call (binned SAH build). Inputs with coordinates or a margin
/// beyond 1e100 m, which the tree cannot bound safely, fall back to the
/// brute force.
#[derive(Clone, Default)]
pub struct ParryBvh {
    workspace: BvhWorkspace,
}

impl std::fmt::Debug for ParryBvh {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("ParryBvh").finish_non_exhaustive()
    }
}

impl ParryBvh {
    /// A broad phase with empty buffers.
    pub fn new() -> Self {
        Self::default()
    }
}

/// Sequential self-traversal of the tree (parry 0.31 is built without its
/// `parallel` feature here), exact test of each overlapping pair, then a
/// parallel sort. (One parallel box query per sphere measured 2-3x slower.)
fn pairs_by_traversal(
    bvh: &Bvh,
    workspace: &mut BvhWorkspace,
    positions: &[Vec3],
    radii: &[f64],
    margin: f64,
    pairs: &mut Vec<[u32; 2]>,
) {
    let at = |i: u32| {
        let p = &positions[i as usize];
        ([p.x, p.y, p.z], radii[i as usize])
    };
    bvh.traverse_bvtt_single_tree::<false>(workspace, &mut |a, b| {
        let (i, j) = (a.min(b), a.max(b));
        let ((pi, ri), (pj, rj)) = (at(i), at(j));
        if i != j && within_reach(pi, ri, pj, rj, margin) {
            pairs.push([i, j]);
        }
    });
    pairs.par_sort_unstable();
    pairs.dedup();
}

impl BroadPhase for ParryBvh {
    fn name(&self) -> &'static str {
        "parry_bvh"
    }

    fn find_pairs(
        &mut self,
        positions: &[Vec3],
        radii: &[f64],
        active: &[bool],
        margin_m: f64,
        pairs: &mut Vec<[u32; 2]>,
    ) {
        pairs.clear();
        let margin = sanitize_margin(margin_m);
        let n = sphere_count(positions, radii, active);
        let (mut max_abs, mut r_max, mut count) = (0.0f64, 0.0f64, 0usize);
        for i in 0..n {
            if let Some((p, r)) = sphere(positions, radii, active, i) {
                max_abs = max_abs.max(p[0].abs()).max(p[1].abs()).max(p[2].abs());
                r_max = r_max.max(r);
                count += 1;
            }
        }
        if count < 2 {
            return;
        }
        let slack = BOX_ABS_SLACK * max_abs;
        // Never NaN: finite coordinates and radii, sanitized margin.
        if max_abs + (r_max + margin / 2.0) * BOX_SAFETY + slack > MAX_BOX_REACH_M {
            brute_force::find_pairs(positions, radii, active, margin, pairs);
            return;
        }
        let bvh = parry_bridge::cube_bvh((0..n).filter_map(|i| {
            sphere(positions, radii, active, i).map(|(p, r)| (i as u32, p, (r + margin / 2.0) * BOX_SAFETY + slack))
        }));
        pairs_by_traversal(&bvh, &mut self.workspace, positions, radii, margin, pairs);
    }
}
