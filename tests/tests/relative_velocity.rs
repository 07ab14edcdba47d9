//! The two ways of forming the relative velocity of touching spheres, on the
//! elastic cycle that defines granular ratcheting: press by dx, turn one
//! sphere by a, release by dx, turn it back by a. With YADE's branch vectors
//! (R·n, the default) the cycle leaves no shear force; with the contact
//! points' velocities the two turns act on lever arms R − δ/2 that differ by
//! dx/2, and the cycle leaves ks·a·dx/2.

use dem_contact::law::CohesiveFrictional;
use dem_contact::{RelativeVelocity, Vec3};
use dem_core::World;
use dem_tests::*;

const KS: f64 = 0.3 * YOUNG * RADIUS;
/// Starting overlap, m.
const OVERLAP: f64 = 2e-5;
/// Extra overlap of the press, m.
const DX: f64 = 2e-5;
/// Angle of each turn, rad.
const ANGLE: f64 = 2e-3;
/// Steps per leg of the cycle.
const STEPS: usize = 1000;

fn pair(rule: RelativeVelocity) -> World<CohesiveFrictional> {
    let mat = material(0.3, 0.5);
    let dt = 0.1 * mat.p_wave_time_s(RADIUS);
    let settings = dem_core::Settings { relative_velocity: rule, ..free_space(dt) };
    let (mut world, mat) = cf_world(settings, mat);
    add_prescribed(&mut world, Vec3::zeros(), RADIUS, mat, Vec3::zeros());
    add_prescribed(&mut world, Vec3::new(2.0 * RADIUS - OVERLAP, 0.0, 0.0), RADIUS, mat, Vec3::zeros());
    world
}

fn shear_force(world: &World<CohesiveFrictional>) -> Vec3 {
    world.sphere_pairs().states().iter().flatten().next().expect("in contact").shear_force
}

/// Runs one leg: sphere 1 at `velocity` and `spin` for [`STEPS`] steps.
/// Returns the shear force after the first step of the leg.
fn leg(world: &mut World<CohesiveFrictional>, velocity: Vec3, spin: Vec3) -> Vec3 {
    world.spheres_mut().velocity_mut()[1] = velocity;
    world.spheres_mut().angular_velocity_mut()[1] = spin;
    let before = shear_force(world);
    world.step();
    let first = shear_force(world) - before;
    for _ in 1..STEPS {
        world.step();
        let r = world.sphere_pairs().results().iter().find(|r| r.alive).expect("in contact");
        assert!(r.shear_force_n < 0.5 * r.normal_force_n, "the cycle stays elastic");
    }
    first
}

/// The shear force the cycle leaves, and the shear increment of the first step of the first turn.
fn cycle(rule: RelativeVelocity) -> (f64, f64) {
    let mut world = pair(rule);
    world.step();
    let dt = world.settings().dt_s;
    let speed = DX / (STEPS as f64 * dt);
    let spin = ANGLE / (STEPS as f64 * dt);
    leg(&mut world, Vec3::new(-speed, 0.0, 0.0), Vec3::zeros());
    let first_turn = leg(&mut world, Vec3::zeros(), Vec3::new(0.0, spin, 0.0)).norm();
    leg(&mut world, Vec3::new(speed, 0.0, 0.0), Vec3::zeros());
    leg(&mut world, Vec3::zeros(), Vec3::new(0.0, -spin, 0.0));
    (shear_force(&world).norm(), first_turn)
}

#[test]
fn branch_vectors_leave_no_shear_force_after_a_closed_cycle() {
    let (left, first_turn) = cycle(RelativeVelocity::BranchVectors);
    let dt = pair(RelativeVelocity::BranchVectors).settings().dt_s;
    let spin = ANGLE / (STEPS as f64 * dt);
    let peak = KS * ANGLE * RADIUS;
    println!("branch vectors: {left:.3e} N left after the cycle (peak {peak:.3e} N)");
    assert!(left < 1e-9 * peak);
    // The turn's shear increment uses the lever arm R.
    assert!(rel_err(first_turn, KS * spin * RADIUS * dt) < 1e-9, "increment {first_turn:e}");
}

#[test]
fn contact_points_leave_ks_a_dx_over_2_after_a_closed_cycle() {
    let (left, first_turn) = cycle(RelativeVelocity::ContactPoints);
    let dt = pair(RelativeVelocity::ContactPoints).settings().dt_s;
    let spin = ANGLE / (STEPS as f64 * dt);
    let expected = KS * ANGLE * DX / 2.0;
    println!("contact points: {left:.6e} N left after the cycle, ks·a·dx/2 = {expected:.6e} N");
    assert!(rel_err(left, expected) < 1e-3);
    // The turn's shear increment uses the lever arm R − δ/2, δ = OVERLAP + DX
    // (the first step of the turn sees the press's last step).
    let arm = RADIUS - 0.5 * (OVERLAP + DX);
    assert!(rel_err(first_turn, KS * spin * arm * dt) < 1e-6, "increment {first_turn:e}");
}
