//! Clumps: rigid bodies made of member spheres (the paper's triads).
//!
//! A clump keeps its centroid, orientation (a unit quaternion from its
//! principal frame to the world) and angular momentum; its members are
//! ordinary spheres whose positions and velocities follow the clump after
//! every step. Members of one clump never interact with each other.

pub mod mass_properties;
mod quaternion;
mod rotation;

pub use rotation::advance_rigid_rotations;

use dem_contact::Vec3;
use nalgebra::UnitQuaternion;
use serde::{Deserialize, Serialize};

/// Position (m), velocity (m/s) and angular velocity (rad/s) of a member
/// sphere, as its clump gives them.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct MemberMotion {
    /// Centre, m.
    pub position: Vec3,
    /// Velocity of the centre, m/s.
    pub velocity: Vec3,
    /// Angular velocity (the clump's), rad/s.
    pub angular_velocity: Vec3,
}

/// One rigid clump.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct Clump {
    /// Indices of the member spheres.
    pub members: Vec<u32>,
    /// Member centres in the clump's principal frame, relative to the centroid, m.
    pub member_offsets_m: Vec<Vec3>,
    /// Mass, kg.
    pub mass_kg: f64,
    /// Principal moments of inertia, kg·m².
    pub principal_inertia_kg_m2: Vec3,
    /// Centroid, m.
    pub position: Vec3,
    /// Velocity of the centroid, m/s (half step).
    pub velocity: Vec3,
    /// Rotation from the principal frame to the world frame.
    pub orientation: UnitQuaternion<f64>,
    /// Angular momentum about the centroid, world frame, kg·m²/s (half step).
    pub angular_momentum: Vec3,
    /// Angular velocity, world frame, rad/s (half step).
    pub angular_velocity: Vec3,
    /// Sum of the members' contact forces of the last step, N.
    pub force: Vec3,
    /// Sum of the members' contact torques about the centroid, N·m.
    pub torque: Vec3,
    /// False once deleted.
    pub alive: bool,
}

impl Clump {
    /// World position of member `k`, m.
    pub fn member_position(&self, k: usize) -> Vec3 {
        self.position + self.orientation.transform_vector(&self.member_offsets_m[k])
    }

    /// Where member `k` is and how it moves, following the clump.
    #[inline]
    pub fn member_motion(&self, k: usize) -> MemberMotion {
        let position = self.member_position(k);
        MemberMotion {
            position,
            velocity: self.velocity + self.angular_velocity.cross(&(position - self.position)),
            angular_velocity: self.angular_velocity,
        }
    }

    /// Kinetic energy, J: ½MV² + ½ω·L.
    pub fn kinetic_energy_j(&self) -> f64 {
        0.5 * self.mass_kg * self.velocity.norm_squared() + 0.5 * self.angular_velocity.dot(&self.angular_momentum)
    }
}
