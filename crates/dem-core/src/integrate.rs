//! Leapfrog integration with gravity and Cundall's local non-viscous damping.
//!
//! Velocities live at half steps: v(t + dt/2) = v(t − dt/2) + a(t)·dt, then
//! x(t + dt) = x(t) + v(t + dt/2)·dt. Damping scales each component of the
//! net force (gravity included, as in YADE) by 1 − λ·sign(F_i·v_i), where
//! v_i is the estimate at time t, v(t − dt/2) + a_i·dt/2 (YADE's
//! `cundallDamp2nd`); the same for a sphere's torque and angular velocity.
//! A clump's torque is damped against its current angular velocity (YADE's
//! `cundallDamp1st`, as for aspherical bodies).
//! Spheres rotate with ω̇ = T/I; clumps rotate as rigid bodies
//! ([`crate::clump::advance_rigid_rotation`]).

use crate::clump::advance_rigid_rotation;
use crate::spheres::{Motion, NO_CLUMP};
use crate::world::World;
use dem_contact::{ContactLaw, Vec3};
use rayon::prelude::*;

/// Cundall's local damping of a force (or acceleration) `f` against velocity `v`.
#[inline]
pub fn cundall_damping(f: &Vec3, v: &Vec3, damping: f64) -> Vec3 {
    if damping == 0.0 {
        return *f;
    }
    Vec3::from_fn(|k, _| f[k] * (1.0 - damping * sign(f[k] * v[k])))
}

/// 1, −1 or 0 (also for NaN), without branches: the sign of F·v is random
/// from sphere to sphere, so a branch would be mispredicted half the time.
#[inline]
fn sign(x: f64) -> f64 {
    f64::from(i8::from(x > 0.0) - i8::from(x < 0.0))
}

/// Acceleration (m/s², or rad/s² with an inertia and no gravity) after damping.
#[inline]
fn damped_acceleration(force: &Vec3, mass: f64, velocity: &Vec3, gravity: &Vec3, damping: f64, dt: f64) -> Vec3 {
    let a = force / mass + gravity;
    if damping == 0.0 {
        return a;
    }
    let v_now = velocity + a * (0.5 * dt);
    Vec3::from_fn(|k, _| a[k] * (1.0 - damping * sign(a[k] * v_now[k])))
}

/// Moves every body by one step under the forces of [`World::step`].
pub(crate) fn advance_bodies<L: ContactLaw>(world: &mut World<L>) {
    let dt = world.settings.dt_s;
    let g = world.settings.gravity;
    let damping = world.settings.damping;
    let s = &mut world.spheres;
    let (force, torque, mass, inertia) = (&s.force, &s.torque, &s.mass, &s.inertia);
    let (motion, clump, alive) = (&s.motion, &s.clump, &s.alive);
    s.position
        .par_iter_mut()
        .zip(s.velocity.par_iter_mut())
        .zip(s.angular_velocity.par_iter_mut())
        .enumerate()
        .for_each(|(i, ((x, v), w))| {
            if !alive[i] || clump[i] != NO_CLUMP {
                return;
            }
            if motion[i] == Motion::Free {
                *v += damped_acceleration(&force[i], mass[i], v, &g, damping, dt) * dt;
                *w += damped_acceleration(&torque[i], inertia[i], w, &Vec3::zeros(), damping, dt) * dt;
            }
            *x += *v * dt;
        });

    world.clumps.par_iter_mut().filter(|c| c.alive).for_each(|c| {
        c.velocity += damped_acceleration(&c.force, c.mass_kg, &c.velocity, &g, damping, dt) * dt;
        c.position += c.velocity * dt;
        let torque = cundall_damping(&c.torque, &c.angular_velocity, damping);
        advance_rigid_rotation(c, &torque, dt);
    });
    for k in 0..world.clumps.len() {
        if world.clumps[k].alive {
            world.sync_clump_members(k);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn damping_opposes_motion_only() {
        let f = Vec3::new(1.0, -1.0, 1.0);
        let v = Vec3::new(1.0, 1.0, 0.0);
        let d = cundall_damping(&f, &v, 0.4);
        assert_eq!(d, Vec3::new(0.6, -1.4, 1.0));
    }
}
