//! Rigid-body rotation of clumps over one leapfrog step, [`LANES`] clumps
//! at a time, with the bits of nalgebra's quaternion operations.

use super::quaternion::QuatOf;
use super::Clump;
use arrayvec::ArrayVec;
use dem_contact::lanes::{lanes_array, Lanes, Real, LANES, V3};
use dem_contact::Vec3;

/// Angular velocity (world frame, rad/s) of a body with principal moments
/// `principal_inertia` (kg·m²) turned by `orientation`, whose angular
/// momentum is `momentum` (world frame): R·I⁻¹·Rᵀ·L.
#[inline(always)]
fn spin_from_momentum<R: Real>(orientation: &QuatOf<R>, principal_inertia: &V3<R>, momentum: &V3<R>) -> V3<R> {
    let body = orientation.conjugate().rotate(momentum);
    let i = principal_inertia;
    orientation.rotate(&V3 { x: body.x / i.x, y: body.y / i.y, z: body.z / i.z })
}

/// What a step of rotation changes: orientation, angular momentum and angular velocity.
struct Rotation<R: Real> {
    orientation: QuatOf<R>,
    angular_momentum: V3<R>,
    angular_velocity: V3<R>,
}

/// One step of rotation under `torque` (N·m, world frame, about the centroid).
///
/// The angular momentum L lives at half steps, the orientation q at full
/// steps. The angular velocity at mid-step is found from q(t + dt/2), which
/// is predicted from ω(t) (L(t) = L(t − dt/2) + T·dt/2); the orientation
/// then turns by the exact rotation of angle |ω|·dt about ω, so q stays a
/// unit quaternion and a torque-free body keeps L exactly.
#[inline(always)]
fn rotate_one_step<R: Real>(
    orientation: &QuatOf<R>,
    principal_inertia: &V3<R>,
    angular_momentum: &V3<R>,
    torque: &V3<R>,
    dt_s: f64,
) -> Rotation<R> {
    let q = orientation;
    let momentum_now = *angular_momentum + torque.scale(R::splat(0.5 * dt_s));
    let momentum_next = *angular_momentum + torque.scale(R::splat(dt_s));
    let spin_now = spin_from_momentum(q, principal_inertia, &momentum_now);
    let spin_now_body = q.conjugate().rotate(&spin_now);
    let q_dot = q.mul(&QuatOf::from_imag(spin_now_body)).scale(R::splat(0.5));
    let q_half = q.add(&q_dot.scale(R::splat(0.5 * dt_s))).normalized();
    let spin_half = spin_from_momentum(&q_half, principal_inertia, &momentum_next);
    Rotation {
        orientation: QuatOf::from_scaled_axis(&spin_half.scale(R::splat(dt_s))).mul(q),
        angular_momentum: momentum_next,
        angular_velocity: spin_half,
    }
}

/// Advances the orientation and angular momentum of up to [`LANES`] clumps
/// at once (SIMD) by `dt_s`, `clumps[k]` under `torques[k]` (N·m, world
/// frame, about its centroid); see `rotate_one_step`.
#[inline(always)]
pub fn advance_rigid_rotations(clumps: &mut ArrayVec<&mut Clump, LANES>, torques: &[Vec3; LANES], dt_s: f64) {
    let real = clumps.len();
    let step = {
        // Missing lanes repeat the last clump; their results are dropped.
        let c: [&Clump; LANES] = lanes_array(|l| &*clumps[l.min(real - 1)]);
        let q = QuatOf::<Lanes>::from_fn(|l| c[l].orientation);
        let inertia = V3::from_fn(|l| c[l].principal_inertia_kg_m2);
        let momentum = V3::from_fn(|l| c[l].angular_momentum);
        let torque = V3::from_fn(|l| torques[l.min(real - 1)]);
        rotate_one_step(&q, &inertia, &momentum, &torque, dt_s)
    };
    for (l, clump) in clumps.iter_mut().enumerate() {
        clump.orientation = step.orientation.lane(l);
        clump.angular_momentum = step.angular_momentum.lane(l);
        clump.angular_velocity = step.angular_velocity.lane(l);
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::{Quaternion, UnitQuaternion};
    use rand::{RngExt, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    /// The step written with nalgebra's quaternions: the reference bits.
    fn nalgebra_step(clump: &mut Clump, torque: &Vec3, dt_s: f64) {
        let spin = |q: &UnitQuaternion<f64>, l: &Vec3| {
            let body = q.inverse_transform_vector(l);
            let i = &clump.principal_inertia_kg_m2;
            q.transform_vector(&Vec3::new(body.x / i.x, body.y / i.y, body.z / i.z))
        };
        let momentum_now = clump.angular_momentum + torque * (0.5 * dt_s);
        let momentum_next = clump.angular_momentum + torque * dt_s;
        let spin_now = spin(&clump.orientation, &momentum_now);
        let spin_now_body = clump.orientation.inverse_transform_vector(&spin_now);
        let q = clump.orientation.into_inner();
        let q_dot = q * Quaternion::from_imag(spin_now_body) * 0.5;
        let q_half = UnitQuaternion::from_quaternion(q + q_dot * (0.5 * dt_s));
        let spin_half = spin(&q_half, &momentum_next);
        clump.orientation = UnitQuaternion::from_scaled_axis(spin_half * dt_s) * clump.orientation;
        clump.angular_momentum = momentum_next;
        clump.angular_velocity = spin_half;
    }

    /// A clump turned at random, with random momentum (zero one time in
    /// five, which takes the identity branch of the small rotation).
    fn random_clump(rng: &mut ChaCha8Rng) -> Clump {
        let mut v = |scale: f64| {
            Vec3::new(rng.random_range(-1.0..1.0), rng.random_range(-1.0..1.0), rng.random_range(-1.0..1.0)) * scale
        };
        let axis = v(3.0);
        let momentum = v(1e-9);
        let inertia = v(1.0).abs() * 1e-10 + Vec3::repeat(1e-11);
        Clump {
            members: vec![],
            member_offsets_m: vec![],
            mass_kg: 1e-5,
            principal_inertia_kg_m2: inertia,
            position: Vec3::zeros(),
            velocity: Vec3::zeros(),
            orientation: UnitQuaternion::from_scaled_axis(axis),
            angular_momentum: if rng.random_range(0..5) == 0 { Vec3::zeros() } else { momentum },
            angular_velocity: Vec3::zeros(),
            force: Vec3::zeros(),
            torque: Vec3::zeros(),
            alive: true,
        }
    }

    fn bits(c: &Clump) -> String {
        format!("{:?} {:?} {:?}", c.orientation, c.angular_momentum, c.angular_velocity)
    }

    #[test]
    fn lanes_give_nalgebras_bits() {
        let mut rng = ChaCha8Rng::seed_from_u64(7);
        let dt = 1.7e-5;
        for round in 0..500 {
            let real = 1 + round % LANES;
            let mut clumps: Vec<Clump> = (0..real).map(|_| random_clump(&mut rng)).collect();
            let torques: [Vec3; LANES] = lanes_array(|_| Vec3::new(rng.random_range(-1.0..1.0), 0.3, -0.2) * 1e-7);
            let mut expected = clumps.clone();
            for (k, c) in expected.iter_mut().enumerate() {
                nalgebra_step(c, &torques[k], dt);
            }
            advance_rigid_rotations(&mut clumps.iter_mut().collect(), &torques, dt);
            for k in 0..real {
                assert_eq!(bits(&clumps[k]), bits(&expected[k]), "round {round}, clump {k} of {real}");
            }
        }
    }
}
