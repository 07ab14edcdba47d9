//! An undamped, frictionless granular gas: the total energy (kinetic plus
//! the elastic energy ½·kn·δ² stored in the contacts) is conserved to the
//! integrator's error, and without walls the linear momentum is conserved
//! to rounding.

use dem_contact::law::CohesiveFrictional;
use dem_contact::Vec3;
use dem_core::World;
use dem_tests::*;
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;

const N: usize = 200;

fn gas_material() -> dem_contact::Material {
    // No friction, no rolling, no dashpots (restitution None: e = 1).
    material(0.3, 0.0)
}

/// Elastic energy of all contacts of the last step, J.
fn elastic_energy(world: &World<CohesiveFrictional>) -> f64 {
    let s = world.spheres();
    let mut energy = 0.0;
    for (p, r) in world.sphere_pairs().pairs().iter().zip(world.sphere_pairs().results()) {
        if r.alive && r.overlap_m > 0.0 {
            let (i, j) = (p[0] as usize, p[1] as usize);
            let kn = pair_kn(YOUNG, s.radius()[i], YOUNG, s.radius()[j]);
            energy += 0.5 * kn * r.overlap_m * r.overlap_m;
        }
    }
    for (p, r) in world.wall_pairs().pairs().iter().zip(world.wall_pairs().results()) {
        if r.alive && r.overlap_m > 0.0 {
            let kn = YOUNG * s.radius()[p[0] as usize];
            energy += 0.5 * kn * r.overlap_m * r.overlap_m;
        }
    }
    energy
}

/// Checks the stiffness the law actually uses against `pair_kn`.
fn check_stiffnesses(world: &World<CohesiveFrictional>) {
    let s = world.spheres();
    for (p, st) in world.sphere_pairs().pairs().iter().zip(world.sphere_pairs().states()) {
        if let Some(st) = st {
            let (i, j) = (p[0] as usize, p[1] as usize);
            let kn = pair_kn(YOUNG, s.radius()[i], YOUNG, s.radius()[j]);
            assert!(rel_err(st.stiffness.kn, kn) < 1e-14);
        }
    }
}

/// Random spheres (radii 0.8–1.2 R) on a jittered lattice inside [0, side]³,
/// velocities uniform in [−v, v]³.
fn random_gas(world: &mut World<CohesiveFrictional>, mat: u32, side: f64, v: f64, seed: u64) {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let per_side = (N as f64).cbrt().ceil() as usize;
    assert!(side / per_side as f64 > 2.4 * RADIUS, "lattice too tight");
    let pitch = side / per_side as f64;
    let mut count = 0;
    'fill: for a in 0..per_side {
        for b in 0..per_side {
            for c in 0..per_side {
                if count == N {
                    break 'fill;
                }
                let r = RADIUS * rng.random_range(0.8..1.2);
                let jitter = 0.9 * (0.5 * pitch - 1.2 * RADIUS);
                let x = Vec3::new(a as f64, b as f64, c as f64).map(|k| (k + 0.5) * pitch)
                    + Vec3::from_fn(|_, _| rng.random_range(-jitter..jitter));
                let vel = Vec3::from_fn(|_, _| rng.random_range(-v..v));
                add_free(world, x, r, mat, vel, Vec3::zeros());
                count += 1;
            }
        }
    }
    assert_eq!(world.spheres().len(), N);
}

#[test]
fn boxed_gas_conserves_energy() {
    let mat = gas_material();
    let dt = 0.1 * mat.p_wave_time_s(0.8 * RADIUS);
    let (mut world, mat) = cf_world(free_space(dt), mat);
    let side = 0.15;
    random_gas(&mut world, mat, side, 0.5, 7);
    add_box(&mut world, Vec3::zeros(), Vec3::repeat(side), mat);
    let e0 = world.kinetic_energy_j();
    let steps = 30_000;
    let (mut max_dev, mut sphere_contacts, mut wall_contacts) = (0.0f64, 0usize, 0usize);
    let mut in_contact = vec![false; world.sphere_pairs().len()];
    let mut collisions = 0usize;
    for k in 0..steps {
        world.step();
        let e = world.kinetic_energy_j() + elastic_energy(&world);
        max_dev = max_dev.max(rel_err(e, e0));
        let (cs, cw) = world.contact_counts();
        sphere_contacts += cs;
        wall_contacts += cw;
        if k % 1000 == 0 {
            check_stiffnesses(&world);
        }
        // Count sphere–sphere collisions (contacts that start) between rebuilds.
        if in_contact.len() != world.sphere_pairs().len() {
            in_contact = world.sphere_pairs().results().iter().map(|r| r.alive).collect();
        } else {
            for (flag, r) in in_contact.iter_mut().zip(world.sphere_pairs().results()) {
                if r.alive && !*flag {
                    collisions += 1;
                }
                *flag = r.alive;
            }
        }
    }
    let e_end = world.kinetic_energy_j() + elastic_energy(&world);
    println!(
        "boxed gas, {N} spheres, {steps} steps: ≥ {collisions} sphere collisions, {} contact-steps with spheres, \
         {} with walls; (E_kin + E_el) end/start − 1 = {:.2e}, largest deviation {max_dev:.2e}",
        sphere_contacts,
        wall_contacts,
        e_end / e0 - 1.0
    );
    assert!(collisions > 2 * N, "too few collisions: {collisions}");
    assert!(wall_contacts > 0);
    assert!(max_dev < 0.01, "energy deviation {max_dev}");
    // Nobody escaped through the walls.
    assert!(world.spheres().position().iter().all(|x| x.iter().all(|c| *c > 0.0 && *c < side)));
}

#[test]
fn free_gas_conserves_linear_momentum() {
    let mat = gas_material();
    let dt = 0.1 * mat.p_wave_time_s(0.8 * RADIUS);
    let (mut world, mat) = cf_world(free_space(dt), mat);
    let side = 0.18;
    random_gas(&mut world, mat, side, 0.2, 11);
    // Converge on the centre, so that the spheres collide, plus a drift.
    let centre = Vec3::repeat(0.5 * side);
    let drift = Vec3::new(0.3, -0.1, 0.2);
    for i in 0..N {
        let x = world.spheres().position()[i];
        world.spheres_mut().velocity_mut()[i] += (centre - x) * 5.0 + drift;
    }
    let p0 = world.linear_momentum();
    let scale: f64 = (0..N).map(|i| world.spheres().mass()[i] * world.spheres().velocity()[i].norm()).sum();
    let e0 = world.kinetic_energy_j();
    let mut contacts = 0;
    let mut max_dp: f64 = 0.0;
    for _ in 0..15_000 {
        world.step();
        contacts += world.contact_counts().0;
        max_dp = max_dp.max((world.linear_momentum() - p0).norm() / scale);
    }
    let e = world.kinetic_energy_j() + elastic_energy(&world);
    println!(
        "free gas: {contacts} contact-steps; largest |Δp| / Σ m|v| = {max_dp:.2e}; energy end/start − 1 = {:.2e}",
        e / e0 - 1.0
    );
    assert!(contacts > 10_000, "too few contacts: {contacts}");
    assert!(max_dp < 1e-13, "momentum drift {max_dp}");
    assert!(rel_err(e, e0) < 0.01);
}
