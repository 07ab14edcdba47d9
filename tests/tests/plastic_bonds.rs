//! Non-fragile bonds (YADE's `fragile = false`) against the elastic–plastic
//! answers. Pulled apart, the normal force follows kn·(δ − δ0) down to −a_n
//! and stays there while the rest overlap follows, δ0 = δ + a_n/kn; unloaded
//! it rises with slope kn from the new δ0; reloaded it yields again where it
//! left off; and it breaks when the rest gap −δ0 passes the largest plastic
//! opening. In shear it slides at a_s + μ·Fn without breaking.

use dem_contact::law::{BondStatus, CohesiveFrictional};
use dem_contact::{BreakMode, Vec3};
use dem_core::World;
use dem_tests::*;

const CN: f64 = 1e5;
const CS: f64 = 1e5;
const MU: f64 = 0.5;
const KN: f64 = YOUNG * RADIUS;
const ADHESION: f64 = CN * RADIUS * RADIUS;
/// a_n/kn, m.
const STRETCH: f64 = ADHESION / KN;
/// Largest plastic opening, m.
const MAX_OPENING: f64 = 3.0 * STRETCH;
/// Displacement per step, m.
const PER_STEP: f64 = STRETCH / 400.0;

fn plastic_pair(max_opening: Option<f64>) -> World<CohesiveFrictional> {
    let mut mat = material(0.3, MU);
    mat.normal_cohesion_pa = CN;
    mat.shear_cohesion_pa = CS;
    mat.fragile = false;
    mat.max_plastic_opening_m = max_opening;
    let dt = 0.2 * mat.p_wave_time_s(RADIUS);
    let (mut world, mat) = cf_world(free_space(dt), mat);
    add_prescribed(&mut world, Vec3::zeros(), RADIUS, mat, Vec3::zeros());
    add_prescribed(&mut world, Vec3::new(2.0 * RADIUS, 0.0, 0.0), RADIUS, mat, Vec3::zeros());
    assert_eq!(world.cement(1.0, true), 1);
    world
}

/// One step of the law's view: the overlap it saw, the normal force, the rest overlap.
struct Sample {
    overlap_m: f64,
    normal_force_n: f64,
    rest_overlap_m: f64,
}

/// Moves sphere 1 by `per_step` along x for `steps` steps (or until the
/// bond breaks); returns the samples and the break, if any.
fn drive(world: &mut World<CohesiveFrictional>, per_step: f64, steps: usize) -> (Vec<Sample>, Option<BreakMode>) {
    let mut samples = Vec::new();
    for _ in 0..steps {
        world.spheres_mut().velocity_mut()[1] = Vec3::new(per_step / world.settings().dt_s, 0.0, 0.0);
        world.step();
        let broke = world.take_break_events().first().map(|e| e.mode);
        let k = world.sphere_pairs().results().iter().position(|r| r.alive);
        if let Some(k) = k {
            let r = &world.sphere_pairs().results()[k];
            let s = world.sphere_pairs().states()[k].as_ref().expect("state");
            samples.push(Sample {
                overlap_m: r.overlap_m,
                normal_force_n: r.normal_force_n,
                rest_overlap_m: s.rest_overlap_m,
            });
        }
        if broke.is_some() || k.is_none() {
            return (samples, broke);
        }
    }
    (samples, None)
}

fn assert_close(what: &str, got: f64, expected: f64, scale: f64) {
    assert!((got - expected).abs() <= 1e-9 * scale, "{what}: {got:e}, expected {expected:e}");
}

#[test]
fn plastic_bond_yields_in_tension_unloads_elastically_and_breaks_at_its_largest_opening() {
    let mut world = plastic_pair(Some(MAX_OPENING));
    // Pull to twice the elastic stretch: elastic to −a_n, then on the plateau.
    let (pull, broke) = drive(&mut world, PER_STEP, 800);
    assert_eq!(broke, None);
    for s in &pull {
        if s.overlap_m > -STRETCH {
            assert_close("elastic Fn", s.normal_force_n, KN * s.overlap_m, ADHESION);
            assert_eq!(s.rest_overlap_m, 0.0);
        } else {
            assert_close("plateau Fn", s.normal_force_n, -ADHESION, ADHESION);
            assert_close("rest overlap δ + a_n/kn", s.rest_overlap_m, s.overlap_m + STRETCH, STRETCH);
        }
    }
    // Push back by half a stretch: slope kn from the new rest overlap (the
    // first step still sees the last pull, on the plateau).
    let (unload, _) = drive(&mut world, -PER_STEP, 200);
    let (turned_at, yielded_rest) = (unload[0].overlap_m, unload[0].rest_overlap_m);
    assert_close("plateau Fn", unload[0].normal_force_n, -ADHESION, ADHESION);
    assert!(yielded_rest < -0.9 * STRETCH, "it yielded by about a_n/kn: δ0 = {yielded_rest:e}");
    for s in &unload[1..] {
        assert_close("unloading Fn", s.normal_force_n, KN * (s.overlap_m - yielded_rest), ADHESION);
        assert_eq!(s.rest_overlap_m, yielded_rest, "no plasticity while unloading");
    }
    // Pull again: elastic until the point where unloading began, then plastic.
    let (reload, broke) = drive(&mut world, PER_STEP, 10_000);
    let re_yield = reload.iter().find(|s| s.rest_overlap_m != yielded_rest).expect("yields again");
    assert!(
        (re_yield.overlap_m - turned_at).abs() <= 1.01 * PER_STEP,
        "re-yields at δ = {:e}, not {turned_at:e}",
        re_yield.overlap_m
    );
    // It breaks when −δ0 > the largest opening: at δ = −(opening + a_n/kn).
    assert_eq!(broke, Some(BreakMode::Tensile));
    let last = reload.last().unwrap();
    let break_at = -(MAX_OPENING + STRETCH);
    println!(
        "yielded at δ = {:.4e} m, re-yielded at {:.4e} (turned at {turned_at:.4e}), broke at {:.4e} (expected {break_at:.4e})",
        -STRETCH, re_yield.overlap_m, last.overlap_m
    );
    assert!((last.overlap_m - break_at).abs() <= 1.01 * PER_STEP, "broke at δ = {:e}", last.overlap_m);
    // Broken across a gap: the contact is gone.
    assert_eq!(world.bond_count(), 0);
    world.step();
    assert!(world.sphere_pairs().states().iter().all(|s| s.is_none()));
}

#[test]
fn plastic_bond_without_a_limit_never_breaks_in_tension() {
    let mut world = plastic_pair(None);
    let (samples, broke) = drive(&mut world, 10.0 * PER_STEP, 400);
    assert_eq!(broke, None);
    let last = samples.last().unwrap();
    assert_close("plateau Fn", last.normal_force_n, -ADHESION, ADHESION);
    assert!(last.overlap_m < -9.0 * STRETCH);
}

#[test]
fn plastic_bond_slides_at_its_shear_strength_without_breaking() {
    let mut world = plastic_pair(None);
    // Press to Fn = a_s/μ (strength a_s + μ·Fn = 2·a_s).
    let press = CS * RADIUS * RADIUS / MU / KN;
    drive(&mut world, -PER_STEP, (press / PER_STEP).round() as usize + 1);
    world.spheres_mut().velocity_mut()[1] = Vec3::zeros();
    let speed = STRETCH / (100.0 * world.settings().dt_s);
    let mut sliding_steps = 0;
    for _ in 0..3000 {
        let d = world.spheres().position()[1] - world.spheres().position()[0];
        world.spheres_mut().velocity_mut()[1] = Vec3::z().cross(&d).normalize() * speed;
        world.step();
        assert!(world.take_break_events().is_empty(), "a non-fragile bond never breaks in shear");
        let k = world.sphere_pairs().results().iter().position(|r| r.alive).expect("bonded");
        let r = &world.sphere_pairs().results()[k];
        let strength = CS * RADIUS * RADIUS + MU * r.normal_force_n;
        assert!(r.shear_force_n <= strength * (1.0 + 1e-12));
        if r.shear_force_n >= strength * (1.0 - 1e-12) {
            sliding_steps += 1;
        }
    }
    assert!(sliding_steps > 1000, "it slid at its strength for {sliding_steps} steps");
    let s = world.sphere_pairs().states().iter().flatten().next().unwrap();
    assert_eq!(s.bond, BondStatus::Intact);
}
