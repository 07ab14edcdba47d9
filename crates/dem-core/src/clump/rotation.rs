//! Rigid-body rotation of a clump over one leapfrog step.

use super::{spin_from_momentum, Clump};
use dem_contact::Vec3;
use nalgebra::{Quaternion, UnitQuaternion};

/// Advances the orientation and angular momentum of `clump` by `dt_s` under
/// `torque` (N·m, world frame, about the centroid).
///
/// The angular momentum L lives at half steps, the orientation q at full
/// steps. The angular velocity at mid-step is found from q(t + dt/2), which
/// is predicted from ω(t) (L(t) = L(t − dt/2) + T·dt/2); the orientation
/// then turns by the exact rotation of angle |ω|·dt about ω, so q stays a
/// unit quaternion and a torque-free body keeps L exactly.
pub fn advance_rigid_rotation(clump: &mut Clump, torque: &Vec3, dt_s: f64) {
    let momentum_now = clump.angular_momentum + torque * (0.5 * dt_s);
    let momentum_next = clump.angular_momentum + torque * dt_s;
    let spin_now = clump.angular_velocity_from_momentum(&momentum_now);
    let spin_now_body = clump.orientation.inverse_transform_vector(&spin_now);
    let q = clump.orientation.into_inner();
    let q_dot = q * Quaternion::from_imag(spin_now_body) * 0.5;
    let q_half = UnitQuaternion::from_quaternion(q + q_dot * (0.5 * dt_s));
    let spin_half = spin_from_momentum(&q_half, &clump.principal_inertia_kg_m2, &momentum_next);
    clump.orientation = UnitQuaternion::from_scaled_axis(spin_half * dt_s) * clump.orientation;
    clump.angular_momentum = momentum_next;
    clump.angular_velocity = spin_half;
}
