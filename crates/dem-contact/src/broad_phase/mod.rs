//! Broad phase: candidate pairs of spheres whose gap is below a margin.
//!
//! Every implementation of [`BroadPhase`] returns exactly the list of
//! [`brute_force::find_pairs`], the O(N²) reference: pairs `[i, j]`, `i < j`,
//! of active spheres whose centre distance is below `r_i + r_j + margin_m`,
//! sorted ascending, without duplicates, independent of the number of rayon
//! threads.
//!
//! * [`CellGrid`]: uniform grid of cells at least one cut-off wide (the
//!   largest diameter plus the margin), dense when the occupied box is
//!   compact, sorted-and-searched when it is sparse. Parallel over spheres.
//! * `ParryBvh`: parry3d's bounding volume hierarchy of the spheres' boxes
//!   (only with the cargo feature `parry`, on by default; see
//!   [`BroadPhaseKind`] for what a build without it does).
//! * [`SkinTracker`]: Verlet-skin bookkeeping that says when the pair list
//!   must be rebuilt.
//!
//! # Verlet skin
//!
//! Call `find_pairs` with `margin_m = skin` and record the positions with
//! [`SkinTracker::record`]. Until [`SkinTracker::needs_rebuild`] says a
//! particle has moved more than `skin / 2`, any two spheres can have come
//! closer by at most `skin`, so every pair touching now was within
//! `r_i + r_j + skin` at the rebuild: the stored list is still a superset of
//! the touching pairs (provided radii did not grow).
//!
//! # Input handling
//!
//! Only the first `min(positions.len(), radii.len(), active.len())` spheres
//! are considered. A sphere with a non-finite position, or a non-finite or
//! negative radius, is treated as inactive. A NaN or negative margin is
//! treated as 0.

pub mod brute_force;
mod cell_grid;
mod grid_layout;
mod kind;
#[cfg(feature = "parry")]
mod parry_bvh;
mod reach;
mod skin;

pub use cell_grid::CellGrid;
pub use kind::{default_broad_phase, BroadPhaseKind, ParseBroadPhaseKindError};
#[cfg(feature = "parry")]
pub use parry_bvh::ParryBvh;
pub use skin::SkinTracker;

use crate::math::Vec3;

/// Finds candidate pairs of spheres.
pub trait BroadPhase: Send + Sync {
    /// Short name for logs and benchmarks ("cell_grid", "parry_bvh").
    fn name(&self) -> &'static str;

    /// Writes into `pairs` (cleared first) every pair `[i, j]`, `i < j`, of
    /// spheres with `active[i] && active[j]` whose centre distance is below
    /// `r_i + r_j + margin_m`, sorted ascending by `(i, j)` and without
    /// duplicates. Gives exactly the same list as [`brute_force::find_pairs`]
    /// whatever the number of rayon threads.
    ///
    /// `positions` are sphere centres (m), `radii` radii (m), `margin_m` the
    /// extra gap (m) below which a pair is reported (the Verlet skin). See the
    /// [module documentation](self) for how invalid input is treated.
    fn find_pairs(
        &mut self,
        positions: &[Vec3],
        radii: &[f64],
        active: &[bool],
        margin_m: f64,
        pairs: &mut Vec<[u32; 2]>,
    );
}

#[cfg(test)]
mod tests;
