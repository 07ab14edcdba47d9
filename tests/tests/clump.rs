//! A free, torque-free asymmetric clump (4 spheres of different radii, not
//! coplanar, two of them overlapping) spinning about a non-principal axis:
//! the angular momentum is conserved exactly, the rotational kinetic energy
//! to the integrator's O(dt²) error, and the members stay rigidly together.

use dem_contact::law::CohesiveFrictional;
use dem_contact::Vec3;
use dem_core::World;
use dem_tests::*;

fn spinning_clump(dt: f64) -> World<CohesiveFrictional> {
    let (mut world, mat) = cf_world(free_space(dt), material(0.3, 0.5));
    let centers = [
        Vec3::new(0.0, 0.0, 0.0),
        Vec3::new(0.015, 0.002, 0.001), // overlaps the first one
        Vec3::new(-0.004, 0.02, 0.003),
        Vec3::new(0.003, 0.006, 0.022),
    ];
    let radii = [0.01, 0.008, 0.006, 0.005];
    world.add_clump(&centers, &radii, mat, Vec3::new(0.01, -0.02, 0.005), Vec3::new(3.0, -7.0, 5.0)).unwrap();
    world
}

fn rotational_energy(world: &World<CohesiveFrictional>) -> f64 {
    let c = &world.clumps()[0];
    0.5 * c.angular_velocity.dot(&c.angular_momentum)
}

/// Member distances (all pairs).
fn distances(world: &World<CohesiveFrictional>) -> Vec<f64> {
    let x = world.spheres().position();
    let mut d = Vec::new();
    for i in 0..x.len() {
        for j in i + 1..x.len() {
            d.push((x[j] - x[i]).norm());
        }
    }
    d
}

/// Runs `duration` seconds; returns the largest relative deviation of the
/// rotational energy from its initial value.
fn energy_drift(dt: f64, duration: f64, check_rigidity: bool) -> f64 {
    let mut world = spinning_clump(dt);
    let l0 = world.clumps()[0].angular_momentum;
    let e0 = rotational_energy(&world);
    let d0 = distances(&world);
    let v0 = world.clumps()[0].velocity;
    let x0 = world.clumps()[0].position;
    let steps = (duration / dt).round() as u64;
    let mut max_dev: f64 = 0.0;
    for k in 0..steps {
        world.step();
        max_dev = max_dev.max(rel_err(rotational_energy(&world), e0));
        if check_rigidity && k % 97 == 0 {
            let c = &world.clumps()[0];
            let dl = (c.angular_momentum - l0).norm() / l0.norm();
            assert!(dl < 1e-12, "angular momentum drift {dl}");
            for (a, b) in distances(&world).iter().zip(&d0) {
                assert!(rel_err(*a, *b) < 1e-12, "members moved apart: {a} vs {b}");
            }
            assert!((c.orientation.quaternion().norm() - 1.0).abs() < 1e-12);
        }
    }
    let c = &world.clumps()[0];
    let dl = (c.angular_momentum - l0).norm() / l0.norm();
    assert!(dl < 1e-12, "angular momentum drift {dl}");
    assert_eq!(c.velocity, v0, "no force: the velocity is unchanged");
    let dx = (c.position - (x0 + v0 * world.time_s())).norm();
    assert!(dx < 1e-12, "centroid off its straight line by {dx} m");
    assert_eq!(world.contact_counts(), (0, 0), "members of a clump do not interact");
    if check_rigidity {
        println!(
            "dt = {dt:.1e} s, {steps} steps: |ΔL|/|L| = {dl:.1e}, largest |ΔE_rot|/E_rot = {max_dev:.3e}, \
             |ω|·dt = {:.1e} rad",
            c.angular_velocity.norm() * dt
        );
    }
    max_dev
}

#[test]
fn free_clump_conserves_angular_momentum_and_energy() {
    let world = spinning_clump(1e-5);
    let c = &world.clumps()[0];
    // The initial spin is not along a principal axis: L is not parallel to ω.
    let cos = c.angular_momentum.normalize().dot(&c.angular_velocity.normalize());
    assert!(cos < 0.999, "ω is (nearly) principal: cos = {cos}");
    let i = c.principal_inertia_kg_m2;
    assert!(i.x < i.y * 0.95 && i.y < i.z * 0.95, "not asymmetric enough: {i:?}");
    let dt = 1e-4;
    let duration = 10.0; // 1e5 steps, ~16 turns
    let drift = energy_drift(dt, duration, true);
    assert!(drift < 1e-4, "energy drift {drift}");
}

#[test]
fn clump_energy_error_is_second_order_in_dt() {
    let duration = 2.0;
    let coarse = energy_drift(4e-4, duration, false);
    let fine = energy_drift(2e-4, duration, false);
    let finer = energy_drift(1e-4, duration, false);
    let (o1, o2) = ((coarse / fine).log2(), (fine / finer).log2());
    println!(
        "largest |ΔE|/E over {duration} s: dt 4e-4 → {coarse:.3e}, 2e-4 → {fine:.3e}, 1e-4 → {finer:.3e}; \
         observed orders {o1:.2}, {o2:.2}"
    );
    assert!(o1 > 1.8 && o1 < 2.2 && o2 > 1.8 && o2 < 2.2);
}
