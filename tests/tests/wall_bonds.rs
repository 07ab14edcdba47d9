//! Bonds between a sphere and a wall follow the rules of bonds between
//! spheres: a fixed sphere cemented to a floor that moves away breaks in
//! tension when the spring pulls harder than a_n = C_n·R² (the wall takes
//! the sphere's radius), one that moves sideways breaks in shear at
//! a_s = C_s·R² (no normal force); each break is recorded once, naming the
//! wall; the bond holds across gaps wider than the skin and beyond a
//! bounded plane's edge.

use dem_contact::law::CohesiveFrictional;
use dem_contact::{BreakMode, Vec3};
use dem_core::{BondPartner, BreakEvent, Wall, WallShape, World};
use dem_tests::*;

const CN: f64 = 1e5;
const CS: f64 = 1e5;
/// The sphere's id in the outputs (not its index).
const SPHERE_ID: u64 = 7;
/// Steps of wall motion to the analytic strength (not a whole number, so
/// the step of the break is not on the edge of a rounding).
const STEPS_TO_FAILURE: f64 = 2000.5;

/// A fixed sphere resting on (touching) a floor of half size `half_size_m`
/// (`None`: infinite), wall 1, cemented to it; wall 0 is far away. The skin
/// is a tenth of the stretch at the tensile break, so the bonded pair must
/// outlive rebuilds with a gap beyond the skin.
fn bonded_to_floor(half_size_m: Option<f64>) -> World<CohesiveFrictional> {
    let mut mat = material(0.3, 0.5);
    mat.normal_cohesion_pa = CN;
    mat.shear_cohesion_pa = CS;
    let dt = 0.2 * mat.p_wave_time_s(RADIUS);
    let mut settings = free_space(dt);
    settings.skin_m = 0.1 * CN * RADIUS / YOUNG;
    let (mut world, mat) = cf_world(settings, mat);
    let i = add_prescribed(&mut world, Vec3::new(0.0, 0.0, RADIUS), RADIUS, mat, Vec3::zeros());
    world.set_sphere_id(i, SPHERE_ID);
    let far = WallShape::Plane { point: Vec3::new(1.0, 0.0, 0.0), normal: -Vec3::x(), bounds: None };
    world.add_wall(Wall::new("far", far, mat)).unwrap();
    let bounds =
        half_size_m.map(|h| dem_core::wall::Rectangle { axis_u: Vec3::x(), axis_v: Vec3::y(), half_size_m: [h, h] });
    let floor = WallShape::Plane { point: Vec3::zeros(), normal: Vec3::z(), bounds };
    world.add_wall(Wall::new("floor", floor, mat)).unwrap();
    assert_eq!(world.cement(1.0, false), 0, "one sphere: no pair of spheres");
    assert_eq!(world.cement_walls(1.0, false), 1, "the sphere touches the floor only");
    world
}

/// Moves the floor at `velocity` for up to twice `steps` steps; returns every
/// break event and the largest normal and shear forces the contact carried
/// before the break (N, tension positive).
fn drive_floor(world: &mut World<CohesiveFrictional>, velocity: Vec3, steps: f64) -> (Vec<BreakEvent>, f64, f64) {
    world.set_wall_velocity(1, velocity);
    let (mut events, mut tension, mut shear) = (Vec::new(), 0.0_f64, 0.0_f64);
    for _ in 0..(2.0 * steps) as usize {
        world.step();
        events.extend(world.take_break_events());
        if events.is_empty() {
            let r = world.wall_pairs().results().iter().find(|r| r.alive).expect("the bond holds");
            tension = tension.max(-r.normal_force_n);
            shear = shear.max(r.shear_force_n);
        }
    }
    (events, tension, shear)
}

/// The break happened in the step that started at `time_s` (the wall
/// moved at its speed from t = 0) within one step of `expected_s`, in
/// `mode`, naming the sphere and the floor; the contact is gone after it.
fn check_break(world: &World<CohesiveFrictional>, events: &[BreakEvent], expected_s: f64, mode: BreakMode) {
    let dt = world.settings().dt_s;
    assert_eq!(events.len(), 1, "one break, recorded once: {events:?}");
    let e = &events[0];
    println!("{mode:?} break at t = {:.6e} s, analytic {expected_s:.6e} s (dt = {dt:.3e} s)", e.time_s);
    assert!((e.time_s - expected_s).abs() <= dt, "break at {} s, expected {expected_s} s", e.time_s);
    assert_eq!(e.mode, mode);
    assert_eq!((e.id, e.partner), (SPHERE_ID, BondPartner::Wall(1)));
    assert_eq!(e.sphere_ids(), None);
    assert!((e.normal - (-Vec3::z())).norm() < 1e-12, "normal from the sphere to the floor: {:?}", e.normal);
    assert!(e.position.x.abs() < 1e-9 && e.position.y.abs() < 1e-9, "under the sphere: {:?}", e.position);
    assert!(world.wall_pairs().states().iter().all(|s| s.is_none()), "the broken contact has ended");
    assert_eq!(world.walls()[1].force, Vec3::zeros());
}

#[test]
fn wall_bond_breaks_in_tension_at_cn_r2_once_beyond_the_skin() {
    let mut world = bonded_to_floor(None);
    let strength = CN * RADIUS * RADIUS;
    let kn = YOUNG * RADIUS;
    let dt = world.settings().dt_s;
    let speed = strength / kn / (STEPS_TO_FAILURE * dt);
    let (events, tension, _) = drive_floor(&mut world, Vec3::new(0.0, 0.0, -speed), STEPS_TO_FAILURE);
    check_break(&world, &events, strength / (kn * speed), BreakMode::Tensile);
    let err = rel_err(tension, strength);
    println!("largest tension {tension:.6} N, C_n R² = {strength:.6} N (rel. err. {err:.2e})");
    assert!(tension <= strength && err < 1e-3);
    assert!(world.timings().rebuilds > 5, "the gap passed the skin: {} rebuilds", world.timings().rebuilds);
}

#[test]
fn wall_bond_breaks_in_shear_at_cs_r2_on_and_beyond_a_bounded_plane() {
    let strength = CS * RADIUS * RADIUS;
    let ks = 0.3 * YOUNG * RADIUS;
    let mut times = Vec::new();
    // The bounded floor's edge passes the sphere's centre a quarter of the
    // way to the break: the bond holds to the plane extended.
    for half_size in [None, Some(0.25 * strength / ks)] {
        let mut world = bonded_to_floor(half_size);
        let dt = world.settings().dt_s;
        let speed = strength / ks / (STEPS_TO_FAILURE * dt);
        let (events, tension, shear) = drive_floor(&mut world, Vec3::new(speed, 0.0, 0.0), STEPS_TO_FAILURE);
        check_break(&world, &events, strength / (ks * speed), BreakMode::Shear);
        assert_eq!(tension, 0.0, "no normal force");
        assert!(shear <= strength && rel_err(shear, strength) < 1e-3, "largest shear force {shear} N");
        times.push(events[0].time_s);
    }
    assert_eq!(times[0], times[1], "the same break beyond the bounded plane's edge");
}

#[test]
fn wall_cementation_reaches_the_detection_factor_times_the_radius() {
    // Centre 1.5 R above the floor: bonded with a factor of 1.6, not 1.4.
    for (factor, bonds) in [(1.4, 0), (1.6, 1)] {
        let (mut world, mat) = cf_world(free_space(1e-5), material(0.3, 0.5));
        add_prescribed(&mut world, Vec3::new(0.0, 0.0, 1.5 * RADIUS), RADIUS, mat, Vec3::zeros());
        add_floor(&mut world, 0.0, mat);
        assert_eq!(world.cement_walls(factor, false), bonds, "detection factor {factor}");
        world.step();
        assert_eq!(world.wall_pairs().active_count(), bonds, "a bond across the gap holds");
    }
}
