//! Six servo walls bring a loose cloud of 343 spheres to an isotropic 50 kPa
//! and hold it: at rest, every wall's stress stays within 1 % of the target,
//! and the Love–Weber mean stress of the sample inside them matches it within
//! 2 % (issue 15's two checks of the servo and of the stress measure). The
//! walls are frictionless, as in YADE's triaxial cell.

use dem_contact::law::CohesiveFrictional;
use dem_contact::Vec3;
use dem_core::wall::{Servo, ServoArea, WallShape};
use dem_core::World;
use dem_tests::*;

const TARGET_PA: f64 = 50e3;
const PER_SIDE: usize = 7;

/// The box's walls in `box_faces` order (x min, x max, y min, ...): the
/// stress on each and its position along its axis.
fn wall_stresses(world: &World<CohesiveFrictional>, walls: &[usize]) -> Vec<f64> {
    walls
        .iter()
        .map(|&w| {
            let servo = world.walls()[w].servo.expect("a servo wall");
            let area = world.servo_area_m2(&servo.area).unwrap();
            world.wall_normal_stress_pa(w, area).unwrap()
        })
        .collect()
}

fn corners(world: &World<CohesiveFrictional>, walls: &[usize]) -> (Vec3, Vec3) {
    let at = |w: usize| match world.walls()[walls[w]].shape {
        WallShape::Plane { point, .. } => point,
        WallShape::Cylinder { .. } => unreachable!("box faces are planes"),
    };
    (Vec3::new(at(0).x, at(2).y, at(4).z), Vec3::new(at(1).x, at(3).y, at(5).z))
}

#[test]
fn six_servo_walls_hold_an_isotropic_stress_and_the_love_stress_agrees() {
    let mat = material(0.3, 0.3);
    let dt = 0.5 * mat.p_wave_time_s(0.8 * RADIUS);
    let (mut world, mat) = cf_world(settings(Vec3::zeros(), 0.4, dt), mat);
    let spacing = 2.6 * RADIUS;
    let side = PER_SIDE as f64 * spacing;
    for k in 0..PER_SIDE.pow(3) {
        let (i, j, l) = (k % PER_SIDE, (k / PER_SIDE) % PER_SIDE, k / (PER_SIDE * PER_SIDE));
        let r = RADIUS * (0.8 + 0.4 * ((k as f64 * 0.618_034).fract()));
        let x = Vec3::new((i as f64 + 0.5) * spacing, (j as f64 + 0.5) * spacing, (l as f64 + 0.5) * spacing);
        add_free(&mut world, x, r, mat, Vec3::zeros(), Vec3::zeros());
    }
    // Frictionless walls, as in YADE's triaxial cell: with friction the side
    // walls carry part of the load in shear, and the sample's stress is no
    // longer the walls' normal stress (at μ = 0.3 the Love mean stress came
    // out 18 % below it).
    let smooth = world.add_material(material(0.3, 0.0)).unwrap();
    let walls = add_box(&mut world, Vec3::zeros(), Vec3::repeat(side), smooth);
    for (face, &w) in walls.iter().enumerate() {
        let others: Vec<usize> = (0..3).filter(|&a| a != face / 2).collect();
        let pair = |a: usize| [walls[2 * a], walls[2 * a + 1]];
        let area = ServoArea::BetweenWalls { first: pair(others[0]), second: pair(others[1]) };
        world.set_servo(w, Some(Servo::new(TARGET_PA, area, 0.8 * RADIUS, dt))).unwrap();
    }
    // Consolidate until every wall is within 0.2 % and the sample is at rest.
    let settled = |w: &World<CohesiveFrictional>| {
        wall_stresses(w, &walls).iter().all(|s| (s / TARGET_PA - 1.0).abs() < 0.002)
            && w.unbalanced_force_ratio() < 1e-3
    };
    let mut steps = 0;
    while !settled(&world) {
        (0..100).for_each(|_| world.step());
        steps += 100;
        assert!(steps < 300_000, "not at rest at 50 kPa after {steps} steps: {:?}", wall_stresses(&world, &walls));
    }
    // Held at rest: every check of the next 5000 steps within 1 %.
    for _ in 0..50 {
        (0..100).for_each(|_| world.step());
        for (face, s) in wall_stresses(&world, &walls).iter().enumerate() {
            assert!((s / TARGET_PA - 1.0).abs() < 0.01, "wall {face}: {s} Pa at step {}", world.step_count());
        }
    }
    let (min, max) = corners(&world, &walls);
    let sample = world.sample_measures(min, max).unwrap();
    let p = sample.mean_stress_pa();
    assert!((p / TARGET_PA - 1.0).abs() < 0.02, "Love–Weber mean stress {p} Pa");
    assert_eq!(sample.spheres, PER_SIDE.pow(3));
    assert!(sample.porosity > 0.3 && sample.porosity < 0.5, "porosity {}", sample.porosity);
    assert!(sample.mechanical_coordination > 4.0, "Z_m = {}", sample.mechanical_coordination);
    eprintln!(
        "settled after {steps} steps: walls {:?} Pa, Love mean {p:.1} Pa, porosity {:.4}, Z_m {:.3}, fabric trace {:.6}",
        wall_stresses(&world, &walls),
        sample.porosity,
        sample.mechanical_coordination,
        sample.fabric.trace()
    );
}

#[test]
fn bad_servo_values_are_refused_with_the_field() {
    let (mut world, mat) = cf_world(free_space(1e-5), material(0.3, 0.0));
    let walls = add_box(&mut world, Vec3::zeros(), Vec3::repeat(0.1), mat);
    let area = ServoArea::BetweenWalls { first: [walls[2], walls[3]], second: [walls[4], walls[5]] };
    let good = Servo::new(TARGET_PA, area, RADIUS, 1e-5);
    let mut refusal = |servo: Servo| world.set_servo(walls[0], Some(servo)).unwrap_err().to_string();
    assert!(refusal(Servo { target_stress_pa: -1.0, ..good }).contains("target_stress_pa"));
    assert!(refusal(Servo { gain: 1.5, ..good }).contains("gain"));
    assert!(refusal(Servo { max_speed_m_s: 0.0, ..good }).contains("max_speed_m_s"));
    assert!(refusal(Servo { area: ServoArea::Fixed { area_m2: 0.0 }, ..good }).contains("area"));
    assert!(
        refusal(Servo { area: ServoArea::BetweenWalls { first: [0, 99], second: [2, 3] }, ..good }).contains("area")
    );
}
