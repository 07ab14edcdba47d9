//! Bond-break events.

use dem_contact::{BreakMode, Vec3};
use serde::{Deserialize, Serialize};

/// One bond failure.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct BreakEvent {
    /// Simulated time, s.
    pub time_s: f64,
    /// Ids of the two spheres.
    pub ids: [u64; 2],
    /// Contact point, m.
    pub position: Vec3,
    /// Contact normal.
    pub normal: Vec3,
    /// Tensile or shear.
    pub mode: BreakMode,
}
