//! Checkpoints: a saved and reloaded world continues bit-identically.

use dem_contact::law::CohesiveFrictional;
use dem_contact::Vec3;
use dem_core::checkpoint::Stamp;
use dem_core::World;
use dem_tests::*;
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// A settling heap with friction, rolling resistance, dashpots, a few bonds
/// and a clump, so that every kind of state is in the checkpoint.
fn heap() -> World<CohesiveFrictional> {
    let mut mat = material(0.3, 0.5);
    mat.rolling_friction = 0.1;
    mat.rolling_stiffness = 1.0;
    mat.restitution = Some(0.5);
    mat.normal_cohesion_pa = 1e4;
    mat.shear_cohesion_pa = 1e4;
    let dt = 0.2 * mat.p_wave_time_s(0.7 * RADIUS);
    let (mut world, mat) = cf_world(settings(gravity(), 0.1, dt), mat);
    let side = 0.1;
    add_box(&mut world, Vec3::zeros(), Vec3::new(side, side, 0.3), mat);
    let mut rng = ChaCha8Rng::seed_from_u64(3);
    for k in 0..120 {
        let x = Vec3::new(
            (0.5 + (k % 4) as f64) * 0.0175,
            (0.5 + (k / 4 % 4) as f64) * 0.0175,
            (0.5 + (k / 16) as f64) * 0.0175,
        ) + Vec3::from_fn(|_, _| rng.random_range(-0.0005..0.0005));
        let r = RADIUS * rng.random_range(0.7..0.9);
        let v = Vec3::from_fn(|_, _| rng.random_range(-0.2..0.2));
        add_free(&mut world, x, r, mat, v, Vec3::zeros());
    }
    let c = Vec3::new(0.05, 0.05, 0.26);
    world
        .add_clump(
            &[c, c + Vec3::new(0.012, 0.0, 0.0), c + Vec3::new(0.0, 0.01, 0.004)],
            &[0.01, 0.008, 0.007],
            mat,
            Vec3::zeros(),
            Vec3::new(1.0, 2.0, 3.0),
        )
        .unwrap();
    world
}

#[test]
fn reloaded_world_continues_bit_identically() {
    let mut world = heap();
    for _ in 0..3000 {
        world.step();
    }
    let bonds = world.cement(1.0, false);
    for _ in 0..500 {
        world.step();
    }
    let path = std::env::temp_dir().join(format!("dem-tests-checkpoint-{}.bin", std::process::id()));
    let stamp = Stamp { program_version: "test".into(), law: "cohesive_frictional".into(), input_digest: 1 };
    dem_core::checkpoint::save(&world, &stamp, &path).unwrap();
    let mut loaded: World<CohesiveFrictional> = dem_core::checkpoint::load(&path, &stamp).unwrap();
    std::fs::remove_file(&path).ok();
    assert_eq!(state_bits(&loaded), state_bits(&world));
    let (contacts, _) = world.contact_counts();
    for _ in 0..2000 {
        world.step();
        loaded.step();
    }
    println!(
        "checkpoint at step 3500 with {bonds} bonds made, {contacts} sphere contacts; {} bonds left after 2000 more steps",
        world.bond_count()
    );
    assert!(bonds > 20 && contacts > 20, "too little contact state to test");
    assert_eq!(loaded.step_count(), world.step_count());
    assert_eq!(loaded.time_s().to_bits(), world.time_s().to_bits());
    let (a, b) = (state_bits(&world), state_bits(&loaded));
    let differing = a.iter().zip(&b).filter(|(x, y)| x != y).count();
    assert_eq!(differing, 0, "{differing} of {} values differ", a.len());
    let c = (&world.clumps()[0], &loaded.clumps()[0]);
    assert_eq!(c.0.angular_momentum, c.1.angular_momentum);
    assert_eq!(c.0.orientation, c.1.orientation);
    assert_eq!(world.bond_count(), loaded.bond_count());
}

/// A clone of a world (one packing tested at several pressures) steps
/// exactly as the original, as a reloaded checkpoint does.
#[test]
fn cloned_world_continues_bit_identically() {
    let mut world = heap();
    for _ in 0..3000 {
        world.step();
    }
    world.cement(1.0, false);
    let mut copy = world.clone();
    for _ in 0..2000 {
        world.step();
        copy.step();
    }
    assert_eq!(copy.step_count(), world.step_count());
    let (a, b) = (state_bits(&world), state_bits(&copy));
    let differing = a.iter().zip(&b).filter(|(x, y)| x != y).count();
    assert_eq!(differing, 0, "{differing} of {} values differ", a.len());
    assert_eq!(world.bond_count(), copy.bond_count());
}
