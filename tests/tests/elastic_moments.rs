//! A negative rolling or twisting friction means an elastic moment without a
//! cap (YADE's `etaRoll < 0`, `etaTwist < 0`). A sphere spinning about the
//! normal of the floor then oscillates on its twisting spring with
//! Ω² = ktw/I; one rolling on the floor oscillates on its rolling spring in
//! series with the shear spring (the slower mode of the 2-DOF system
//! m·ẍ = −ks·u, I·θ̈ = −kr·θ + R·ks·u with u = x − R·θ). A positive friction
//! of the same size caps the moment at η·R·|Fn| instead.

use dem_contact::law::CohesiveFrictional;
use dem_contact::Vec3;
use dem_core::World;
use dem_tests::*;

const BETA: f64 = 0.02;
const NU: f64 = 0.3;

/// A sphere resting on the floor at its static overlap, with rolling and
/// twisting friction `eta` and stiffness coefficient [`BETA`].
fn sphere_on_floor(eta: f64, velocity: Vec3, spin: Vec3) -> World<CohesiveFrictional> {
    let mut mat = material(NU, 0.5);
    mat.rolling_friction = eta;
    mat.twisting_friction = Some(eta);
    mat.rolling_stiffness = BETA;
    mat.twisting_stiffness = Some(BETA);
    let dt = 0.1 * mat.p_wave_time_s(RADIUS);
    let (mut world, mat) = cf_world(settings(gravity(), 0.0, dt), mat);
    add_floor(&mut world, 0.0, mat);
    let m = sphere_mass(RADIUS, DENSITY);
    let z0 = RADIUS - m * 9.81 / (YOUNG * RADIUS);
    add_free(&mut world, Vec3::new(0.0, 0.0, z0), RADIUS, mat, velocity, spin);
    world
}

/// Times at which `signal` (sampled each step) changes sign, interpolated.
fn sign_changes(samples: &[(f64, f64)]) -> Vec<f64> {
    samples
        .windows(2)
        .filter(|w| (w[0].1 > 0.0) != (w[1].1 > 0.0))
        .map(|w| w[0].0 + (w[1].0 - w[0].0) * w[0].1 / (w[0].1 - w[1].1))
        .collect()
}

/// The floor contact's (normal force, rolling moment, twisting moment).
fn floor_contact(world: &World<CohesiveFrictional>) -> (f64, f64, f64) {
    let k = world.wall_pairs().results().iter().position(|r| r.alive).expect("on the floor");
    let s = world.wall_pairs().states()[k].as_ref().expect("state");
    (world.wall_pairs().results()[k].normal_force_n, s.rolling_moment.norm(), s.twisting_moment.abs())
}

#[test]
fn negative_twisting_friction_gives_an_elastic_twisting_spring() {
    let w0 = 100.0;
    let mut world = sphere_on_floor(-0.1, Vec3::zeros(), Vec3::new(0.0, 0.0, w0));
    let m = sphere_mass(RADIUS, DENSITY);
    let inertia = 0.4 * m * RADIUS * RADIUS;
    let ktw = BETA * NU * YOUNG * RADIUS * RADIUS * RADIUS;
    let period = 2.0 * std::f64::consts::PI * (inertia / ktw).sqrt();
    let (mut spin, mut largest_moment, mut normal_force) = (Vec::new(), 0.0f64, 0.0);
    while world.time_s() < 2.5 * period {
        world.step();
        let (fn_, _, twist) = floor_contact(&world);
        largest_moment = largest_moment.max(twist);
        normal_force = fn_;
        // Angular velocities are at half steps.
        spin.push((world.time_s() - 0.5 * world.settings().dt_s, world.spheres().angular_velocity()[0].z));
    }
    let crossings = sign_changes(&spin);
    assert!(crossings.len() >= 4, "the spin oscillates: {} sign changes", crossings.len());
    let measured = crossings[3] - crossings[1];
    let cap = 0.1 * RADIUS * normal_force;
    println!(
        "twisting: period {measured:.6e} s, 2π·sqrt(I/ktw) = {period:.6e} s (rel. err. {:.2e}); largest moment \
         {largest_moment:.3e} N·m, a cap of 0.1·R·Fn would be {cap:.3e}",
        rel_err(measured, period)
    );
    assert!(rel_err(measured, period) < 1e-3);
    assert!(largest_moment > 10.0 * cap, "the moment is not capped");
}

#[test]
fn negative_rolling_friction_gives_an_elastic_rolling_spring() {
    let v0 = 0.01;
    let mut world = sphere_on_floor(-0.1, Vec3::new(v0, 0.0, 0.0), Vec3::new(0.0, v0 / RADIUS, 0.0));
    let m = sphere_mass(RADIUS, DENSITY);
    let kn = YOUNG * RADIUS;
    // The contact point is R − δ/2 below the centre.
    let arm = RADIUS - 0.5 * m * 9.81 / kn;
    let inertia = 0.4 * m * RADIUS * RADIUS;
    let (ks, kr) = (NU * kn, BETA * NU * kn * RADIUS * RADIUS);
    // Slower root of m·I·λ² − (ks·I + m·(kr + ks·R²))·λ + ks·kr = 0.
    let b = ks * inertia + m * (kr + ks * arm * arm);
    let lambda = (b - (b * b - 4.0 * m * inertia * ks * kr).sqrt()) / (2.0 * m * inertia);
    let period = 2.0 * std::f64::consts::PI / lambda.sqrt();
    let (mut velocity, mut largest_moment, mut normal_force) = (Vec::new(), 0.0f64, 0.0);
    while world.time_s() < 2.5 * period {
        world.step();
        let (fn_, rolling, _) = floor_contact(&world);
        largest_moment = largest_moment.max(rolling);
        normal_force = fn_;
        velocity.push((world.time_s() - 0.5 * world.settings().dt_s, world.spheres().velocity()[0].x));
    }
    let crossings = sign_changes(&velocity);
    assert!(crossings.len() >= 4, "the sphere rocks: {} sign changes", crossings.len());
    let measured = crossings[3] - crossings[1];
    let cap = 0.1 * RADIUS * normal_force;
    println!(
        "rolling: period {measured:.6e} s, 2-DOF answer {period:.6e} s (rel. err. {:.2e}; rigid contact would give \
         {:.6e}); largest moment {largest_moment:.3e} N·m, a cap of 0.1·R·Fn would be {cap:.3e}",
        rel_err(measured, period),
        2.0 * std::f64::consts::PI * ((inertia + m * RADIUS * RADIUS) / kr).sqrt()
    );
    // Tight enough to tell the 2-DOF answer from the rigid contact's (0.5 % apart).
    assert!(rel_err(measured, period) < 2e-3);
    assert!(largest_moment > 2.0 * cap, "the moment is not capped");
}

#[test]
fn positive_twisting_friction_of_the_same_size_caps_the_moment_at_eta_r_fn() {
    let w0 = 100.0;
    let mut world = sphere_on_floor(0.1, Vec3::zeros(), Vec3::new(0.0, 0.0, w0));
    let mut largest_ratio = 0.0f64;
    for _ in 0..20_000 {
        world.step();
        let (fn_, _, twist) = floor_contact(&world);
        largest_ratio = largest_ratio.max(twist / (0.1 * RADIUS * fn_.abs()));
    }
    println!("largest twisting moment / (η·R·Fn) = {largest_ratio:.12}");
    assert!(largest_ratio <= 1.0 + 1e-12 && largest_ratio > 1.0 - 1e-9);
}
