//! Bond-break events.

use dem_contact::{BreakMode, Vec3};
use serde::{Deserialize, Serialize};

/// The second body of a bond: another sphere or a wall.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub enum BondPartner {
    /// A sphere, by its id.
    Sphere(u64),
    /// A wall, by its index in [`crate::World::walls`].
    Wall(u32),
}

/// One bond failure.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct BreakEvent {
    /// Simulated time, s.
    pub time_s: f64,
    /// Id of the sphere that is body 1 of the pair.
    pub id: u64,
    /// Body 2: the other sphere or the wall.
    pub partner: BondPartner,
    /// Contact point, m.
    pub position: Vec3,
    /// Contact normal, from body 1 to body 2.
    pub normal: Vec3,
    /// Tensile or shear.
    pub mode: BreakMode,
}

impl BreakEvent {
    /// The ids of the two spheres of a bond between spheres (`None` for a bond to a wall).
    pub fn sphere_ids(&self) -> Option<[u64; 2]> {
        match self.partner {
            BondPartner::Sphere(id) => Some([self.id, id]),
            BondPartner::Wall(_) => None,
        }
    }
}
