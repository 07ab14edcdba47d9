//! Static equilibrium under gravity with Cundall damping: a sphere resting
//! on the floor, and a column of three, carry their weight exactly.

use dem_contact::law::CohesiveFrictional;
use dem_contact::Vec3;
use dem_core::World;
use dem_tests::*;

const G: f64 = 9.81;

/// A column of `n` equal spheres stacked on the floor z = 0, released just
/// touching, settled with damping 0.4.
fn settled_column(n: usize) -> World<CohesiveFrictional> {
    let mat = material(0.3, 0.5);
    let dt = 0.2 * mat.p_wave_time_s(RADIUS);
    let (mut world, mat) = cf_world(settings(gravity(), 0.4, dt), mat);
    add_floor(&mut world, 0.0, mat);
    for k in 0..n {
        let z = RADIUS * (1.0 + 2.0 * k as f64);
        add_free(&mut world, Vec3::new(0.0, 0.0, z), RADIUS, mat, Vec3::zeros(), Vec3::zeros());
    }
    for _ in 0..20_000 {
        world.step();
    }
    world
}

#[test]
fn sphere_resting_on_floor_carries_its_weight() {
    let world = settled_column(1);
    let weight = sphere_mass(RADIUS, DENSITY) * G;
    let wall = world.walls()[0].force;
    let contact = world.wall_pairs().results().iter().find(|r| r.alive).expect("resting contact");
    let (e_wall, e_contact) = (rel_err(-wall.z, weight), rel_err(contact.normal_force_n, weight));
    println!(
        "one sphere: wall force {:.9e} N, contact Fn {:.9e} N, m g = {weight:.9e} N (rel. err. {e_wall:.1e}, \
         {e_contact:.1e}); sphere force + weight = {:.1e} N; overlap {:.6e} m vs m g/kn = {:.6e} m",
        -wall.z,
        contact.normal_force_n,
        (world.spheres().force()[0] + gravity() * sphere_mass(RADIUS, DENSITY)).norm(),
        contact.overlap_m,
        weight / (YOUNG * RADIUS)
    );
    assert!(e_wall < 1e-6 && e_contact < 1e-6);
    assert!(wall.x.abs() + wall.y.abs() < 1e-9 * weight);
    assert!(rel_err(world.spheres().force()[0].z, weight) < 1e-6);
    assert!(world.unbalanced_force_ratio() < 1e-6);
}

#[test]
fn column_of_three_puts_three_weights_on_the_floor() {
    let world = settled_column(3);
    let weight = sphere_mass(RADIUS, DENSITY) * G;
    let floor = -world.walls()[0].force.z;
    // Sphere–sphere contacts: (0,1) carries 2 m g, (1,2) carries m g.
    let mut loads: Vec<([u32; 2], f64)> = world
        .sphere_pairs()
        .pairs()
        .iter()
        .zip(world.sphere_pairs().results())
        .filter(|(_, r)| r.alive)
        .map(|(p, r)| (*p, r.normal_force_n))
        .collect();
    loads.sort_by_key(|(p, _)| *p);
    println!(
        "column of 3: floor {floor:.9e} N = {:.9} m g; contacts {:?} (in m g: {:?})",
        floor / weight,
        loads,
        loads.iter().map(|(_, f)| f / weight).collect::<Vec<_>>()
    );
    assert!(rel_err(floor, 3.0 * weight) < 1e-6);
    assert_eq!(loads.len(), 2);
    assert_eq!(loads[0].0, [0, 1]);
    assert!(rel_err(loads[0].1, 2.0 * weight) < 1e-6);
    assert_eq!(loads[1].0, [1, 2]);
    assert!(rel_err(loads[1].1, weight) < 1e-6);
}
