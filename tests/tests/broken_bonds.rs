//! What a bond leaves when it breaks, for both signs of its rest overlap δ0,
//! against the hand-computed force: a frictional contact that pushes with
//! kn·max(δ − max(δ0, 0), 0) and ends when the spheres separate. A bond
//! made across a gap (δ0 < 0) leaves the plain contact kn·max(δ, 0), without
//! the extra kn·|δ0| that then vanished abruptly at δ = 0; a stress-free
//! bond (δ0 > 0) keeps δ0 as its rest state, so the break creates no
//! elastic energy. Also: the tensile break compares the spring force alone
//! with the adhesion (not spring plus dashpot), and a bond that breaks in
//! shear under tension carries no normal force in that step (YADE's law).

use dem_contact::law::{BondStatus, CohesiveFrictional, CohesiveState};
use dem_contact::{BreakMode, Vec3};
use dem_core::contacts::ContactResult;
use dem_core::World;
use dem_tests::*;

const CN: f64 = 1e5;
const CS: f64 = 1e5;
const MU: f64 = 0.5;
const KN: f64 = YOUNG * RADIUS;
/// a_n/kn = a_s/kn, m: the stretch at which a bond fails in pure tension.
const STRETCH: f64 = CN * RADIUS * RADIUS / KN;

/// Two prescribed spheres `overlap` apart (negative: a gap), bonded with
/// `detection_factor` and `stress_free`.
fn bonded_pair(
    overlap: f64,
    detection_factor: f64,
    stress_free: bool,
    restitution: Option<f64>,
) -> World<CohesiveFrictional> {
    let mut mat = material(0.3, MU);
    mat.normal_cohesion_pa = CN;
    mat.shear_cohesion_pa = CS;
    mat.restitution = restitution;
    let dt = 0.2 * mat.p_wave_time_s(RADIUS);
    let (mut world, mat) = cf_world(free_space(dt), mat);
    add_prescribed(&mut world, Vec3::zeros(), RADIUS, mat, Vec3::zeros());
    add_prescribed(&mut world, Vec3::new(2.0 * RADIUS - overlap, 0.0, 0.0), RADIUS, mat, Vec3::zeros());
    assert_eq!(world.cement(detection_factor, stress_free), 1);
    world
}

fn overlap(world: &World<CohesiveFrictional>) -> f64 {
    2.0 * RADIUS - (world.spheres().position()[1] - world.spheres().position()[0]).norm()
}

/// The rest overlap δ0 of the pair's (only) contact, m.
fn rest_overlap(world: &World<CohesiveFrictional>) -> f64 {
    world.sphere_pairs().states().iter().flatten().next().expect("a contact").rest_overlap_m
}

fn contact(world: &World<CohesiveFrictional>) -> Option<(ContactResult, CohesiveState)> {
    let k = world.sphere_pairs().results().iter().position(|r| r.alive)?;
    Some((
        world.sphere_pairs().results()[k],
        world.sphere_pairs().states()[k].clone().expect("an alive contact has state"),
    ))
}

/// Steps with sphere 1 at `velocity` until the bond breaks; returns the mode
/// and the overlap the law saw in the step of the break.
fn run_until_break(
    world: &mut World<CohesiveFrictional>,
    velocity: impl Fn(&World<CohesiveFrictional>) -> Vec3,
) -> (BreakMode, f64) {
    for _ in 0..100_000 {
        world.spheres_mut().velocity_mut()[1] = velocity(world);
        let before = overlap(world);
        world.step();
        if let Some(event) = world.take_break_events().first() {
            world.spheres_mut().velocity_mut()[1] = Vec3::zeros();
            return (event.mode, before);
        }
    }
    panic!("the bond never broke");
}

/// Moves sphere 1 along the line of centres by `per_step` each step until
/// `done`, checking after every step that the contact force is
/// kn·max(δ − rest, 0) (or that the contact has ended once separated).
fn check_frictional_along(world: &mut World<CohesiveFrictional>, rest: f64, per_step: f64, done: impl Fn(f64) -> bool) {
    let speed = per_step / world.settings().dt_s;
    while !done(overlap(world)) {
        let d = (world.spheres().position()[1] - world.spheres().position()[0]).normalize();
        world.spheres_mut().velocity_mut()[1] = d * speed;
        let delta = overlap(world);
        world.step();
        match contact(world) {
            Some((r, s)) => {
                assert!(delta > 0.0, "a broken contact outlives its separation (δ = {delta:e})");
                assert_eq!(s.rest_overlap_m, rest);
                let expected = KN * (delta - rest).max(0.0);
                assert!(
                    (r.normal_force_n - expected).abs() <= 1e-9 * KN * delta,
                    "Fn = {} at δ = {delta:e}, kn·max(δ − {rest:e}, 0) = {expected}",
                    r.normal_force_n
                );
            }
            None => assert!(delta <= 0.0, "the contact ended while the spheres overlap by {delta:e}"),
        }
    }
    world.spheres_mut().velocity_mut()[1] = Vec3::zeros();
}

#[test]
fn a_stress_free_bond_broken_in_tension_keeps_its_rest_overlap_and_creates_no_energy() {
    // δ0 = 3·a_n/kn > 0: the bond fails at δ = δ0 − a_n/kn = 2·a_n/kn, still overlapping.
    let mut world = bonded_pair(3.0 * STRETCH, 1.0, true, None);
    let rest = rest_overlap(&world);
    let per_step = STRETCH / 500.0;
    let speed = per_step / world.settings().dt_s;
    let (mode, at_break) = run_until_break(&mut world, |_| Vec3::new(speed, 0.0, 0.0));
    assert_eq!(mode, BreakMode::Tensile);
    assert!((at_break - (rest - STRETCH)).abs() <= 1.01 * per_step, "broke at δ = {at_break:e}");
    // The broken contact is at rest below δ0: no push of kn·δ, whose
    // ½·kn·δ² of elastic energy the stress-free bond never stored.
    let (r, s) = contact(&world).expect("the broken contact lives while the spheres overlap");
    assert_eq!((s.bond, s.rest_overlap_m), (BondStatus::Broken, rest));
    assert_eq!(r.normal_force_n, 0.0);
    println!(
        "broke at δ = {at_break:.4e} m (δ0 = {rest:.1e}); Fn = {} N after the break, not kn·δ = {:.3} N",
        r.normal_force_n,
        KN * at_break
    );
    // Compressed past δ0 it pushes with kn·(δ − δ0); it carries nothing
    // below δ0 and is deleted when the spheres separate.
    check_frictional_along(&mut world, rest, -per_step, |d| d > 2.0 * rest);
    check_frictional_along(&mut world, rest, per_step, |d| d < -STRETCH);
    assert!(contact(&world).is_none());
    assert_eq!(world.bond_count(), 0);
}

#[test]
fn a_bond_formed_across_a_gap_and_broken_in_shear_pushes_with_kn_delta_only() {
    // δ0 = −gap < 0 (bonded across the gap, without tension), then pressed
    // to δ = gap: the bond carries kn·(δ − δ0) = 2·kn·gap.
    let gap = 0.5 * STRETCH;
    let mut world = bonded_pair(-gap, 1.0 + gap / RADIUS, false, None);
    let per_step = STRETCH / 500.0;
    let speed = per_step / world.settings().dt_s;
    while overlap(&world) < gap - 0.5 * per_step {
        world.spheres_mut().velocity_mut()[1] = Vec3::new(-speed, 0.0, 0.0);
        world.step();
    }
    world.spheres_mut().velocity_mut()[1] = Vec3::zeros();
    world.step();
    let (r, s) = contact(&world).expect("bonded");
    assert!((s.rest_overlap_m + gap).abs() < 1e-12 * gap, "δ0 = {:e}", s.rest_overlap_m);
    let delta = overlap(&world);
    assert!((r.normal_force_n - KN * (delta + gap)).abs() < 1e-9 * KN * gap, "bonded Fn = {}", r.normal_force_n);
    // Orbit until the bond fails in shear (a_s + μ·Fn).
    let orbit = |w: &World<CohesiveFrictional>| {
        let d = w.spheres().position()[1] - w.spheres().position()[0];
        Vec3::z().cross(&d).normalize() * speed
    };
    let (mode, _) = run_until_break(&mut world, orbit);
    assert_eq!(mode, BreakMode::Shear);
    world.step();
    let (r, s) = contact(&world).expect("still pressed");
    let delta = overlap(&world);
    assert_eq!((s.bond, s.rest_overlap_m), (BondStatus::Broken, 0.0));
    // kn·δ, not kn·(δ + gap) (the extra kn·gap that dropped abruptly at δ = 0).
    assert!(
        (r.normal_force_n - KN * delta).abs() <= 1e-9 * KN * delta,
        "Fn = {}, kn·δ = {}",
        r.normal_force_n,
        KN * delta
    );
    assert!(r.shear_force_n <= MU * r.normal_force_n * (1.0 + 1e-12));
    check_frictional_along(&mut world, 0.0, per_step, |d| d < -STRETCH);
    assert!(contact(&world).is_none());
}

#[test]
fn the_tensile_break_compares_the_spring_force_without_the_dashpot() {
    // With e = 0.3 and this speed the dashpot force c·v is half the
    // adhesion: counted, the bond would break at half its strength.
    let mut world = bonded_pair(0.0, 1.0, true, Some(0.3));
    world.set_time_step(world.settings().dt_s / 50.0);
    let m = sphere_mass(RADIUS, DENSITY);
    let c = 2.0 * zeta(0.3) * (KN * 0.5 * m).sqrt();
    let adhesion = CN * RADIUS * RADIUS;
    let speed = 0.5 * adhesion / c;
    let per_step = speed * world.settings().dt_s;
    assert!(per_step < 0.01 * STRETCH, "the pull resolves the break to 1 %");
    let (mode, at_break) = run_until_break(&mut world, |_| Vec3::new(speed, 0.0, 0.0));
    assert_eq!(mode, BreakMode::Tensile);
    let spring_at_break = KN * (-at_break);
    println!(
        "dashpot force {:.3} N, adhesion {adhesion:.3} N: broke with the spring at {spring_at_break:.4} N",
        c * speed
    );
    assert!(spring_at_break > adhesion && spring_at_break - KN * per_step <= adhesion);
}

#[test]
fn a_bond_broken_in_shear_under_tension_carries_no_normal_force_in_that_step() {
    // Stress-free at δ0 = 3·a_n/kn, pulled to half its tensile strength
    // (still overlapping), then orbited until it fails in shear.
    let mut world = bonded_pair(3.0 * STRETCH, 1.0, true, None);
    let rest = rest_overlap(&world);
    let dt = world.settings().dt_s;
    world.spheres_mut().velocity_mut()[1] = Vec3::new(0.5 * STRETCH / (100.0 * dt), 0.0, 0.0);
    for _ in 0..100 {
        world.step();
    }
    let (r, _) = contact(&world).expect("bonded");
    // (The last result saw 99 of the 100 moves.)
    assert!(rel_err(-r.normal_force_n, 0.495 * CN * RADIUS * RADIUS) < 1e-9, "Fn = {}", r.normal_force_n);
    let speed = STRETCH / (500.0 * dt);
    let orbit = |w: &World<CohesiveFrictional>| {
        let d = w.spheres().position()[1] - w.spheres().position()[0];
        Vec3::z().cross(&d).normalize() * speed
    };
    let (mode, at_break) = run_until_break(&mut world, orbit);
    assert_eq!(mode, BreakMode::Shear);
    let (r, _) = contact(&world).expect("the contact lives through the step of its break");
    assert_eq!((r.normal_force_n, r.shear_force_n), (0.0, 0.0));
    // Then a frictional contact at rest below its rest overlap δ0.
    world.step();
    let (r, s) = contact(&world).expect("still overlapping");
    assert!(at_break > 0.0 && at_break < rest);
    assert_eq!((r.normal_force_n, s.rest_overlap_m), (0.0, rest));
}
