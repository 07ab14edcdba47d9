//! Determinism: the same system stepped with 1 and with 2 rayon threads,
//! and with the AVX2 and the SSE2 versions of the hot loops, gives
//! bit-identical positions, velocities and spins.

use dem_contact::law::CohesiveFrictional;
use dem_contact::Vec3;
use dem_core::World;
use dem_tests::*;
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// `n` spheres of random radii and velocities in a loose cloud above the
/// floor of a box, with friction, rolling resistance and dashpots.
pub fn falling_into_a_box(n: usize, seed: u64) -> World<CohesiveFrictional> {
    let mut mat = material(0.3, 0.5);
    mat.rolling_friction = 0.1;
    mat.rolling_stiffness = 1.0;
    mat.restitution = Some(0.5);
    let dt = 0.2 * mat.p_wave_time_s(0.7 * RADIUS);
    let (mut world, mat) = cf_world(settings(gravity(), 0.2, dt), mat);
    let side = 0.12;
    let per_layer = 25;
    let pitch = side / 5.0;
    let layers = n.div_ceil(per_layer);
    let height = (layers as f64 + 2.0) * pitch;
    add_box(&mut world, Vec3::zeros(), Vec3::new(side, side, height), mat);
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    for k in 0..n {
        let (layer, cell) = (k / per_layer, k % per_layer);
        let x = Vec3::new(
            (0.5 + (cell % 5) as f64) * pitch,
            (0.5 + (cell / 5) as f64) * pitch,
            (0.5 + layer as f64) * pitch,
        ) + Vec3::from_fn(|_, _| rng.random_range(-0.15 * pitch..0.15 * pitch));
        let r = RADIUS * rng.random_range(0.7..1.0);
        let v = Vec3::from_fn(|_, _| rng.random_range(-0.3..0.3));
        let w = Vec3::from_fn(|_, _| rng.random_range(-10.0..10.0));
        add_free(&mut world, x, r, mat, v, w);
    }
    world
}

fn run(threads: usize, spheres: usize, steps: usize) -> (Vec<u64>, usize) {
    let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().unwrap();
    pool.install(|| {
        let mut world = falling_into_a_box(spheres, 42);
        let mut contacts = 0;
        for _ in 0..steps {
            world.step();
            let (s, w) = world.contact_counts();
            contacts += s + w;
        }
        let mut bits = state_bits(&world);
        bits.extend(world.walls().iter().flat_map(|w| w.force.iter().map(|c| c.to_bits()).collect::<Vec<_>>()));
        (bits, contacts)
    })
}

#[test]
fn one_and_two_threads_give_identical_results() {
    // A few hundred spheres, and enough (> 1024) for the broad phase to split its work.
    for (spheres, steps) in [(300, 3000), (1500, 800)] {
        let (one, contacts) = run(1, spheres, steps);
        let (two, contacts_2) = run(2, spheres, steps);
        println!("{spheres} spheres, {steps} steps, {contacts} contact-steps; {} values compared", one.len());
        assert!(contacts > 10_000, "too few contacts to test anything: {contacts}");
        assert_eq!(contacts, contacts_2);
        let differing = one.iter().zip(&two).filter(|(a, b)| a != b).count();
        assert_eq!(differing, 0, "{differing} values differ between 1 and 2 threads");
    }
}

#[test]
fn avx2_and_sse2_loops_give_identical_results() {
    let run = |avx2: bool| {
        let mut world = falling_into_a_box(300, 7);
        let used = world.set_avx2(avx2);
        let mut contacts = 0;
        for _ in 0..600 {
            world.step();
            contacts += world.contact_counts().0;
        }
        (state_bits(&world), contacts, used)
    };
    let (sse2, sse2_contacts, _) = run(false);
    let (avx2, avx2_contacts, used) = run(true);
    if !used {
        eprintln!("this CPU has no AVX2: both runs used SSE2");
    }
    assert!(sse2_contacts > 1000, "the spheres touch: {sse2_contacts} contact-steps");
    assert_eq!(sse2_contacts, avx2_contacts);
    assert!(sse2 == avx2, "AVX2 and SSE2 results differ");
}
