//! A law of one's own that lends its frictional part to the built-in SIMD
//! step, and one that implements `compute` alone, both follow the built-in
//! law bit for bit on a bed of spheres falling into a box, rolling and
//! twisting resistance included (so every lane of the step is exercised).

use dem_contact::law::CohesiveFrictional;
use dem_contact::{ContactLaw, Material, Vec3};
use dem_core::World;
use dem_tests::user_laws::{ComputeOnly, Delegating};
use dem_tests::*;

fn bed<L: ContactLaw>(law: L) -> World<L> {
    let mut mat = Material { rolling_friction: 0.05, rolling_stiffness: 2.0, ..material(0.3, 0.5) };
    mat.restitution = Some(0.5);
    let r = 0.002;
    let dt = 0.2 * mat.p_wave_time_s(r);
    let (mut world, mat) = world_with(law, settings(gravity(), 0.2, dt), mat);
    add_box(&mut world, Vec3::zeros(), Vec3::new(0.03, 0.03, 0.1), mat);
    for k in 0..150 {
        let (i, j, l) = (k % 5, (k / 5) % 5, k / 25);
        let jitter = 1e-4 * ((k * 7919 % 11) as f64 / 11.0 - 0.5);
        let x = Vec3::new(
            0.004 + 0.0055 * i as f64 + jitter,
            0.004 + 0.0055 * j as f64 - jitter,
            0.004 + 0.0055 * l as f64,
        );
        add_free(&mut world, x, r, mat, Vec3::zeros(), Vec3::zeros());
    }
    world
}

#[test]
fn delegating_and_compute_only_laws_give_the_built_in_bits() {
    let mut builtin = bed(CohesiveFrictional::default());
    let mut delegating = bed(Delegating::default());
    let mut compute_only = bed(ComputeOnly::default());
    for step in 0..20_000 {
        builtin.step();
        delegating.step();
        compute_only.step();
        if step % 2000 == 1999 {
            let bits = state_bits(&builtin);
            assert_eq!(bits, state_bits(&delegating), "delegating law, step {step}");
            assert_eq!(bits, state_bits(&compute_only), "compute-only law, step {step}");
        }
    }
    let contacts = builtin.sphere_pairs().results().iter().filter(|r| r.alive).count();
    assert!(contacts > 100, "the bed has settled into contact ({contacts} contacts)");
}
