//! Bond strength: a cemented pair of spheres moved by prescribed velocities
//! breaks in tension at a_n = C_n·R_min², in shear at a_s + μ·Fn with
//! a_s = C_s·R_min²; a broken contact never pulls and is deleted on
//! separation. The parallel bond breaks in pure tension at σ̄c·π(λ̄R)².

use dem_contact::law::{CohesiveFrictional, ParallelBond, ParallelBondParameters};
use dem_contact::{BreakMode, ContactLaw, Vec3};
use dem_core::World;
use dem_tests::*;

const CN: f64 = 1e5;
const CS: f64 = 1e5;
const MU: f64 = 0.5;
/// Rest overlap of the stress-free bonds, m.
const OVERLAP0: f64 = 1e-3 * RADIUS;
/// Steps of prescribed motion needed to reach the expected strength.
const STEPS_TO_FAILURE: f64 = 2000.0;

fn bonded_pair() -> World<CohesiveFrictional> {
    let mut mat = material(0.3, MU);
    mat.normal_cohesion_pa = CN;
    mat.shear_cohesion_pa = CS;
    let dt = 0.2 * mat.p_wave_time_s(RADIUS);
    let (mut world, mat) = cf_world(free_space(dt), mat);
    add_prescribed(&mut world, Vec3::zeros(), RADIUS, mat, Vec3::zeros());
    let x = Vec3::new(2.0 * RADIUS - OVERLAP0, 0.0, 0.0);
    add_prescribed(&mut world, x, RADIUS, mat, Vec3::zeros());
    assert_eq!(world.cement(1.0, true), 1);
    world
}

/// The pair's result of the last step, if its contact is alive.
fn contact<L: ContactLaw>(world: &World<L>) -> Option<dem_core::contacts::ContactResult> {
    world.sphere_pairs().results().iter().copied().find(|r| r.alive)
}

fn has_state<L: ContactLaw>(world: &World<L>) -> bool {
    world.sphere_pairs().states().iter().any(|s| s.is_some())
}

/// Moves sphere 1 radially (positive: away from sphere 0) at `speed` until
/// `done` says so; asserts that the contact never pulls. Returns the steps.
fn move_radially(
    world: &mut World<CohesiveFrictional>,
    speed: f64,
    done: impl Fn(&World<CohesiveFrictional>) -> bool,
) -> usize {
    let mut steps = 0;
    while !done(world) {
        let d = (world.spheres().position()[1] - world.spheres().position()[0]).normalize();
        world.spheres_mut().velocity_mut()[1] = d * speed;
        world.step();
        steps += 1;
        assert!(steps < 100_000, "prescribed motion never finished");
        if let Some(r) = contact(world) {
            assert!(r.normal_force_n >= 0.0, "a broken contact pulls: Fn = {}", r.normal_force_n);
        }
        assert!(world.take_break_events().is_empty());
    }
    world.spheres_mut().velocity_mut()[1] = Vec3::zeros();
    steps
}

fn overlap<L: ContactLaw>(world: &World<L>) -> f64 {
    2.0 * RADIUS - (world.spheres().position()[1] - world.spheres().position()[0]).norm()
}

/// Push–pull after a break: compress to 2× the rest overlap, separate, and
/// again; the contact never pulls, is deleted on separation, and no bond forms.
fn push_pull(world: &mut World<CohesiveFrictional>, speed: f64) {
    for _ in 0..2 {
        move_radially(world, -speed, |w| overlap(w) > 2.0 * OVERLAP0);
        assert!(has_state(world), "compressed contact exists");
        move_radially(world, speed, |w| overlap(w) < -0.1 * OVERLAP0);
        world.step();
        assert!(!has_state(world), "separated contact is deleted");
        assert_eq!(world.bond_count(), 0);
    }
}

/// Pulls sphere 1 away along x at `speed` (m/s) until the bond breaks;
/// returns the largest tension the bond carried (N) and the break events.
fn pull_until_break<L: ContactLaw>(world: &mut World<L>, speed: f64) -> (f64, Vec<dem_core::BreakEvent>) {
    world.spheres_mut().velocity_mut()[1] = Vec3::new(speed, 0.0, 0.0);
    let mut max_tension: f64 = 0.0;
    loop {
        world.step();
        let events = world.take_break_events();
        if !events.is_empty() {
            return (max_tension, events);
        }
        let r = contact(world).expect("the bond holds across the gap");
        max_tension = max_tension.max(-r.normal_force_n);
        assert!(world.step_count() < 2 * STEPS_TO_FAILURE as u64, "never broke");
    }
}

#[test]
fn bond_breaks_in_tension_at_cn_r2() {
    let mut world = bonded_pair();
    let strength = CN * RADIUS * RADIUS;
    let kn = YOUNG * RADIUS;
    let speed = strength / kn / (STEPS_TO_FAILURE * world.settings().dt_s);
    let (max_tension, events) = pull_until_break(&mut world, speed);
    let err = rel_err(max_tension, strength);
    println!(
        "tensile break after {} steps: largest tension {max_tension:.6} N, C_n R² = {strength:.6} N \
         (rel. err. {err:.2e}); mode {:?}",
        world.step_count(),
        events[0].mode
    );
    assert_eq!(events.len(), 1);
    assert_eq!(events[0].mode, BreakMode::Tensile);
    assert_eq!(events[0].sphere_ids(), Some([0, 1]));
    assert!(max_tension <= strength && err < 0.01);
    assert_eq!(world.bond_count(), 0);
    // Broken across a gap: the contact is gone at once.
    assert!(!has_state(&world));
    world.spheres_mut().velocity_mut()[1] = Vec3::zeros();
    push_pull(&mut world, speed);
}

#[test]
fn bond_breaks_in_shear_at_cs_r2_plus_mu_fn() {
    let mut world = bonded_pair();
    let kn = YOUNG * RADIUS;
    let ks = 0.3 * kn;
    let dt = world.settings().dt_s;
    // Press by a prescribed extra overlap: Fn = kn·Δ with μ·Fn = a_s.
    let adhesion = CS * RADIUS * RADIUS;
    let fn_target = adhesion / MU;
    let delta = fn_target / kn;
    move_radially(&mut world, -delta / (200.0 * dt), |w| overlap(w) - OVERLAP0 >= delta);
    // Correct the last step's overshoot exactly.
    let d = world.spheres().position()[1] - world.spheres().position()[0];
    world.spheres_mut().position_mut()[1] = d.normalize() * (2.0 * RADIUS - OVERLAP0 - delta);
    world.step();
    let fn_pressed = contact(&world).unwrap().normal_force_n;
    assert!(rel_err(fn_pressed, fn_target) < 1e-9, "Fn = {fn_pressed}");

    // Shear: sphere 1 orbits sphere 0 at a constant distance (no spin).
    let strength = adhesion + MU * fn_target;
    let speed = strength / ks / (STEPS_TO_FAILURE * dt);
    let (mut max_shear, mut fn_at_max) = (0.0f64, 0.0);
    let events = loop {
        let d = world.spheres().position()[1] - world.spheres().position()[0];
        world.spheres_mut().velocity_mut()[1] = Vec3::z().cross(&d).normalize() * speed;
        world.step();
        let events = world.take_break_events();
        if !events.is_empty() {
            break events;
        }
        let r = contact(&world).expect("bond intact");
        if r.shear_force_n > max_shear {
            max_shear = r.shear_force_n;
            fn_at_max = r.normal_force_n;
        }
        assert!(world.step_count() < 3 * STEPS_TO_FAILURE as u64, "never broke");
    };
    world.spheres_mut().velocity_mut()[1] = Vec3::zeros();
    let at_failure = adhesion + MU * fn_at_max;
    let err = rel_err(max_shear, strength);
    println!(
        "shear break: largest shear {max_shear:.6} N with Fn {fn_at_max:.6} N; C_s R² + μ Fn = {at_failure:.6} N, \
         with the pressed Fn = kn Δ: {strength:.6} N (rel. err. {err:.2e}); mode {:?}",
        events[0].mode
    );
    assert_eq!(events.len(), 1);
    assert_eq!(events[0].mode, BreakMode::Shear);
    assert!(max_shear <= at_failure && rel_err(max_shear, at_failure) < 0.01);
    assert!(err < 0.01);
    assert_eq!(world.bond_count(), 0);
    // Still compressed: a frictional contact at the Coulomb limit remains.
    let r = contact(&world).expect("compressed contact survives the break");
    assert!(r.shear_force_n <= MU * r.normal_force_n * (1.0 + 1e-12));
    assert!(r.normal_force_n > 0.0);
    // Pull apart: no tension, deleted on separation; then push-pull.
    move_radially(&mut world, speed, |w| overlap(w) < -0.1 * OVERLAP0);
    world.step();
    assert!(!has_state(&world));
    push_pull(&mut world, speed);
}

#[test]
fn parallel_bond_breaks_in_tension_at_sigma_c_area() {
    let params = ParallelBondParameters {
        radius_multiplier: 0.5,
        normal_stiffness_per_area_pa_m: 1e10,
        shear_stiffness_per_area_pa_m: 1e10,
        tensile_strength_pa: 1e6,
        shear_strength_pa: 1e6,
    };
    let mat = material(0.3, MU);
    let dt = 0.2 * mat.p_wave_time_s(RADIUS);
    let (mut world, mat) = world_with(ParallelBond::new(params), free_space(dt), mat);
    add_prescribed(&mut world, Vec3::zeros(), RADIUS, mat, Vec3::zeros());
    // A hair's breadth apart: only the cement acts.
    let x = Vec3::new(2.0 * RADIUS * (1.0 + 1e-6), 0.0, 0.0);
    add_prescribed(&mut world, x, RADIUS, mat, Vec3::zeros());
    assert_eq!(world.cement(1.01, true), 1);
    let bar_radius = params.radius_multiplier * RADIUS;
    let area = std::f64::consts::PI * bar_radius * bar_radius;
    let strength = params.tensile_strength_pa * area;
    let stiffness = params.normal_stiffness_per_area_pa_m * area;
    let speed = strength / stiffness / (STEPS_TO_FAILURE * dt);
    let (max_tension, events) = pull_until_break(&mut world, speed);
    let err = rel_err(max_tension, strength);
    println!(
        "parallel bond: largest tension {max_tension:.6} N, σc π (λR)² = {strength:.6} N (rel. err. {err:.2e}); \
         mode {:?}",
        events[0].mode
    );
    assert_eq!(events[0].mode, BreakMode::Tensile);
    assert!(max_tension <= strength && err < 0.01);
    assert_eq!(world.bond_count(), 0);
    world.step();
    assert!(!has_state(&world), "separated pair without cement is deleted");
}
