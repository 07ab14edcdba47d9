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
//! ([`crate::clump::advance_rigid_rotations`], four clumps at a time).

use crate::clump::{advance_rigid_rotations, Clump};
use crate::spheres::{Motion, NO_CLUMP};
use crate::step::SPHERE_BATCH;
use crate::world::World;
use arrayvec::ArrayVec;
use dem_contact::lanes::LANES;
use dem_contact::{ContactLaw, Vec3};
use rayon::prelude::*;

/// Clumps per parallel task in the integration.
const CLUMP_BATCH: usize = 64;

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

/// What moving the spheres by one step reads.
struct SphereStep<'a> {
    force: &'a [Vec3],
    torque: &'a [Vec3],
    mass: &'a [f64],
    inertia: &'a [f64],
    motion: &'a [Motion],
    clump: &'a [u32],
    member_slot: &'a [u32],
    alive: &'a [bool],
    /// The clumps, already moved this step (their members follow them).
    clumps: &'a [Clump],
    gravity: Vec3,
    damping: f64,
    dt: f64,
}

impl SphereStep<'_> {
    /// [`SphereStep::advance`] compiled for AVX2, with the same bits (no
    /// fused multiply-add is written, so none is used).
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2")]
    fn advance_avx2(&self, first: usize, x: &mut [Vec3], v: &mut [Vec3], w: &mut [Vec3]) {
        self.advance(first, x, v, w);
    }

    /// Moves spheres `first..` (positions `x`, velocities `v`, angular
    /// velocities `w`); a clump's members go where it has moved.
    #[inline(always)]
    fn advance(&self, first: usize, x: &mut [Vec3], v: &mut [Vec3], w: &mut [Vec3]) {
        let (dt, damping) = (self.dt, self.damping);
        for (n, ((x, v), w)) in x.iter_mut().zip(v.iter_mut()).zip(w.iter_mut()).enumerate() {
            let i = first + n;
            if !self.alive[i] {
                continue;
            }
            if self.clump[i] != NO_CLUMP {
                let member = self.clumps[self.clump[i] as usize].member_motion(self.member_slot[i] as usize);
                (*x, *v, *w) = (member.position, member.velocity, member.angular_velocity);
                continue;
            }
            if self.motion[i] == Motion::Free {
                *v += damped_acceleration(&self.force[i], self.mass[i], v, &self.gravity, damping, dt) * dt;
                *w += damped_acceleration(&self.torque[i], self.inertia[i], w, &Vec3::zeros(), damping, dt) * dt;
            }
            *x += *v * dt;
        }
    }
}

/// What moving the clumps by one step reads.
struct ClumpStep {
    gravity: Vec3,
    damping: f64,
    dt: f64,
}

impl ClumpStep {
    /// [`ClumpStep::advance`] compiled for AVX2, with the same bits.
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2")]
    fn advance_avx2(&self, clumps: &mut [Clump]) {
        self.advance(clumps);
    }

    /// Moves and turns the live `clumps`, the live ones of every four side by side.
    #[inline(always)]
    fn advance(&self, clumps: &mut [Clump]) {
        let (dt, damping) = (self.dt, self.damping);
        for four in clumps.chunks_mut(LANES) {
            let mut group: ArrayVec<&mut Clump, LANES> = ArrayVec::new();
            // A loop, not `collect`: ArrayVec's `from_iter` is not inlined.
            for c in four.iter_mut().filter(|c| c.alive) {
                group.push(c);
            }
            if group.is_empty() {
                continue;
            }
            let mut torques = [Vec3::zeros(); LANES];
            for (c, torque) in group.iter_mut().zip(&mut torques) {
                c.velocity += damped_acceleration(&c.force, c.mass_kg, &c.velocity, &self.gravity, damping, dt) * dt;
                c.position += c.velocity * dt;
                *torque = cundall_damping(&c.torque, &c.angular_velocity, damping);
            }
            advance_rigid_rotations(&mut group, &torques, dt);
        }
    }
}

/// Moves every body by one step under the forces of [`World::step`]: the
/// clumps first, then the spheres (their members with them).
pub(crate) fn advance_bodies<L: ContactLaw>(world: &mut World<L>) {
    let dt = world.settings.dt_s;
    let g = world.settings.gravity;
    let damping = world.settings.damping;
    let avx2 = world.use_avx2;
    let clump_step = ClumpStep { gravity: g, damping, dt };
    world.clumps.par_chunks_mut(CLUMP_BATCH).for_each(|clumps| {
        #[cfg(target_arch = "x86_64")]
        if avx2 {
            // SAFETY: `use_avx2` is set only when the CPU has AVX2.
            return unsafe { clump_step.advance_avx2(clumps) };
        }
        clump_step.advance(clumps);
    });

    let s = &mut world.spheres;
    let step = SphereStep {
        force: &s.force,
        torque: &s.torque,
        mass: &s.mass,
        inertia: &s.inertia,
        motion: &s.motion,
        clump: &s.clump,
        member_slot: &s.member_slot,
        alive: &s.alive,
        clumps: &world.clumps,
        gravity: g,
        damping,
        dt,
    };
    let positions = s.position.par_chunks_mut(SPHERE_BATCH);
    let velocities = s.velocity.par_chunks_mut(SPHERE_BATCH);
    positions.zip(velocities).zip(s.angular_velocity.par_chunks_mut(SPHERE_BATCH)).enumerate().for_each(
        |(c, ((x, v), w))| {
            #[cfg(target_arch = "x86_64")]
            if avx2 {
                // SAFETY: `use_avx2` is set only when the CPU has AVX2.
                return unsafe { step.advance_avx2(c * SPHERE_BATCH, x, v, w) };
            }
            step.advance(c * SPHERE_BATCH, x, v, w);
        },
    );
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
