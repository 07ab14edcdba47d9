//! Storage of the spheres: one array per quantity (structure of arrays), so
//! the hot loops stream through memory and nothing is allocated per step.

use crate::user_columns::UserColumns;
use dem_contact::Vec3;
use serde::{Deserialize, Serialize};

/// Marks a sphere that belongs to no clump.
pub const NO_CLUMP: u32 = u32::MAX;

/// How a sphere moves.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub enum Motion {
    /// Newton's laws (or its clump's, for a member).
    Free,
    /// Moves at its prescribed velocity, does not rotate, ignores forces.
    Prescribed,
}

/// All spheres of a world; index i of every array is sphere i.
#[derive(Clone, Debug, Default, Serialize, Deserialize)]
pub struct Spheres {
    /// User-facing identifier (from the input), unique.
    pub id: Vec<u64>,
    /// Centre, m.
    pub position: Vec<Vec3>,
    /// Velocity of the centre, m/s (at the half step, leapfrog).
    pub velocity: Vec<Vec3>,
    /// Angular velocity, rad/s.
    pub angular_velocity: Vec<Vec3>,
    /// Sum of contact forces of the last step, N.
    pub force: Vec<Vec3>,
    /// Sum of contact torques about the centre of the last step, N·m.
    pub torque: Vec<Vec3>,
    /// Radius, m.
    pub radius: Vec<f64>,
    /// Mass of the sphere itself, kg.
    pub mass: Vec<f64>,
    /// Mass of the rigid body it belongs to (its clump's for a member), kg.
    pub body_mass: Vec<f64>,
    /// Moment of inertia (2/5·m·r²), kg·m².
    pub inertia: Vec<f64>,
    /// Index into the world's materials.
    pub material: Vec<u32>,
    /// Index of its clump, or [`NO_CLUMP`].
    pub clump: Vec<u32>,
    /// Its place among its clump's members (0 for a sphere of no clump).
    pub member_slot: Vec<u32>,
    /// How it moves.
    pub motion: Vec<Motion>,
    /// False once deleted (left the domain).
    pub alive: Vec<bool>,
    /// Named user data, one value per sphere and column (e.g. `calcite`).
    pub columns: UserColumns,
}

impl Spheres {
    /// Number of spheres, deleted ones included.
    pub fn len(&self) -> usize {
        self.position.len()
    }

    /// True when there are no spheres.
    pub fn is_empty(&self) -> bool {
        self.position.is_empty()
    }

    /// Number of spheres not deleted.
    pub fn alive_count(&self) -> usize {
        self.alive.iter().filter(|a| **a).count()
    }

    /// True if sphere `i` moves by Newton's laws on its own (not fixed, not a clump member, not deleted).
    #[inline]
    pub fn is_free_standalone(&self, i: usize) -> bool {
        self.alive[i] && self.motion[i] == Motion::Free && self.clump[i] == NO_CLUMP
    }

    #[allow(clippy::too_many_arguments)]
    pub(crate) fn push(
        &mut self,
        id: u64,
        position: Vec3,
        radius: f64,
        density: f64,
        material: u32,
        velocity: Vec3,
        angular_velocity: Vec3,
        motion: Motion,
    ) -> usize {
        let mass = 4.0 / 3.0 * std::f64::consts::PI * radius.powi(3) * density;
        self.id.push(id);
        self.position.push(position);
        self.velocity.push(velocity);
        self.angular_velocity.push(if motion == Motion::Prescribed { Vec3::zeros() } else { angular_velocity });
        self.force.push(Vec3::zeros());
        self.torque.push(Vec3::zeros());
        self.radius.push(radius);
        self.mass.push(mass);
        self.body_mass.push(mass);
        self.inertia.push(0.4 * mass * radius * radius);
        self.material.push(material);
        self.clump.push(NO_CLUMP);
        self.member_slot.push(0);
        self.motion.push(motion);
        self.alive.push(true);
        self.columns.push_row();
        self.len() - 1
    }
}
