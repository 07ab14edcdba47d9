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
///
/// The arrays are of equal length, the number of spheres: only the world
/// adds a sphere (to every array at once). Outside dem-core they are read
/// as slices, and the per-sphere state a user may set (position, velocity,
/// angular velocity) is written through slices too, which cannot change
/// their length.
#[derive(Clone, Debug, Default, Serialize, Deserialize)]
pub struct Spheres {
    /// User-facing identifier (from the input), unique.
    pub(crate) id: Vec<u64>,
    /// Centre, m.
    pub(crate) position: Vec<Vec3>,
    /// Velocity of the centre, m/s (at the half step, leapfrog).
    pub(crate) velocity: Vec<Vec3>,
    /// Angular velocity, rad/s.
    pub(crate) angular_velocity: Vec<Vec3>,
    /// Sum of contact forces of the last step, N.
    pub(crate) force: Vec<Vec3>,
    /// Sum of contact torques about the centre of the last step, N·m.
    pub(crate) torque: Vec<Vec3>,
    /// Radius, m.
    pub(crate) radius: Vec<f64>,
    /// Mass of the sphere itself, kg.
    pub(crate) mass: Vec<f64>,
    /// Mass of the rigid body it belongs to (its clump's for a member), kg.
    pub(crate) body_mass: Vec<f64>,
    /// Moment of inertia (2/5·m·r²), kg·m².
    pub(crate) inertia: Vec<f64>,
    /// Index into the world's materials.
    pub(crate) material: Vec<u32>,
    /// Index of its clump, or [`NO_CLUMP`].
    pub(crate) clump: Vec<u32>,
    /// Its place among its clump's members (0 for a sphere of no clump).
    pub(crate) member_slot: Vec<u32>,
    /// How it moves.
    pub(crate) motion: Vec<Motion>,
    /// False once deleted (left the domain).
    pub(crate) alive: Vec<bool>,
    /// Named user data, one value per sphere and column (e.g. `calcite`).
    pub(crate) columns: UserColumns,
}

impl Spheres {
    /// No spheres, with `columns`' names and room for `capacity` spheres.
    pub(crate) fn with_capacity(columns: &UserColumns, capacity: usize) -> Self {
        let mut columns = columns.without_rows();
        columns.reserve(capacity);
        Spheres {
            id: Vec::with_capacity(capacity),
            position: Vec::with_capacity(capacity),
            velocity: Vec::with_capacity(capacity),
            angular_velocity: Vec::with_capacity(capacity),
            force: Vec::with_capacity(capacity),
            torque: Vec::with_capacity(capacity),
            radius: Vec::with_capacity(capacity),
            mass: Vec::with_capacity(capacity),
            body_mass: Vec::with_capacity(capacity),
            inertia: Vec::with_capacity(capacity),
            material: Vec::with_capacity(capacity),
            clump: Vec::with_capacity(capacity),
            member_slot: Vec::with_capacity(capacity),
            motion: Vec::with_capacity(capacity),
            alive: Vec::with_capacity(capacity),
            columns,
        }
    }

    /// Number of spheres, deleted ones included.
    pub fn len(&self) -> usize {
        self.position.len()
    }

    /// True when there are no spheres.
    pub fn is_empty(&self) -> bool {
        self.position.is_empty()
    }

    /// Each sphere's user-facing identifier (from the input), unique.
    pub fn id(&self) -> &[u64] {
        &self.id
    }

    /// Each sphere's centre, m.
    pub fn position(&self) -> &[Vec3] {
        &self.position
    }

    /// Each sphere's centre, m, to set (a jump: the broad phase's skin test
    /// sees it). A clump member goes back where its clump puts it at the
    /// next step.
    pub fn position_mut(&mut self) -> &mut [Vec3] {
        &mut self.position
    }

    /// Each sphere's velocity of the centre, m/s (at the half step, leapfrog).
    pub fn velocity(&self) -> &[Vec3] {
        &self.velocity
    }

    /// Each sphere's velocity of the centre, m/s, to set (for a prescribed
    /// sphere, the velocity it moves at). A clump member takes its clump's
    /// at the next step.
    pub fn velocity_mut(&mut self) -> &mut [Vec3] {
        &mut self.velocity
    }

    /// Each sphere's angular velocity, rad/s.
    pub fn angular_velocity(&self) -> &[Vec3] {
        &self.angular_velocity
    }

    /// Each sphere's angular velocity, rad/s, to set. A clump member takes
    /// its clump's at the next step.
    pub fn angular_velocity_mut(&mut self) -> &mut [Vec3] {
        &mut self.angular_velocity
    }

    /// Each sphere's sum of contact forces of the last step, N.
    pub fn force(&self) -> &[Vec3] {
        &self.force
    }

    /// Each sphere's sum of contact torques about its centre of the last step, N·m.
    pub fn torque(&self) -> &[Vec3] {
        &self.torque
    }

    /// Each sphere's radius, m.
    pub fn radius(&self) -> &[f64] {
        &self.radius
    }

    /// Each sphere's own mass, kg.
    pub fn mass(&self) -> &[f64] {
        &self.mass
    }

    /// Mass of the rigid body each sphere belongs to (its clump's for a member), kg.
    pub fn body_mass(&self) -> &[f64] {
        &self.body_mass
    }

    /// Each sphere's moment of inertia (2/5·m·r²), kg·m².
    pub fn inertia(&self) -> &[f64] {
        &self.inertia
    }

    /// Each sphere's index into the world's materials.
    pub fn material(&self) -> &[u32] {
        &self.material
    }

    /// Each sphere's clump index, or [`NO_CLUMP`].
    pub fn clump(&self) -> &[u32] {
        &self.clump
    }

    /// Each sphere's place among its clump's members (0 for a sphere of no clump).
    pub fn member_slot(&self) -> &[u32] {
        &self.member_slot
    }

    /// How each sphere moves.
    pub fn motion(&self) -> &[Motion] {
        &self.motion
    }

    /// False for each sphere deleted (left the domain).
    pub fn alive(&self) -> &[bool] {
        &self.alive
    }

    /// Named user data, one value per sphere and column (e.g. `calcite`).
    pub fn columns(&self) -> &UserColumns {
        &self.columns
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
