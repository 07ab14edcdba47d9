//! Both broad phases against the brute force, on random clouds and edge
//! cases.

use super::{brute_force, BroadPhase, BroadPhaseKind};
use crate::math::Vec3;
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// A cloud of spheres (m).
struct Cloud {
    positions: Vec<Vec3>,
    radii: Vec<f64>,
    active: Vec<bool>,
}

/// `n` spheres with radii uniform in `[r_min, r_max]` (m), centres uniform in
/// a cube of side `box_m` (m), a fraction `inactive` of them inactive.
fn random_cloud(seed: u64, n: usize, r_min: f64, r_max: f64, box_m: f64, inactive: f64) -> Cloud {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut c = Cloud { positions: Vec::with_capacity(n), radii: Vec::with_capacity(n), active: Vec::with_capacity(n) };
    for _ in 0..n {
        c.positions.push(Vec3::new(
            rng.random_range(0.0..box_m),
            rng.random_range(0.0..box_m),
            rng.random_range(0.0..box_m),
        ));
        c.radii.push(if r_max > r_min { rng.random_range(r_min..=r_max) } else { r_min });
        c.active.push(!rng.random_bool(inactive));
    }
    c
}

/// Asserts that every kind, at 1 and 3 rayon threads, gives the brute-force
/// list; returns that list.
fn check(cloud: &Cloud, margin: f64) -> Vec<[u32; 2]> {
    let mut expected = Vec::new();
    brute_force::find_pairs(&cloud.positions, &cloud.radii, &cloud.active, margin, &mut expected);
    assert!(expected.windows(2).all(|w| w[0] < w[1]), "brute force not sorted");
    assert!(expected.iter().all(|p| p[0] < p[1]));
    for threads in [1, 3] {
        let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().expect("thread pool");
        for kind in BroadPhaseKind::ALL {
            let mut bp: Box<dyn BroadPhase> = kind.build();
            // Pre-filled output and a second call check clearing and reuse.
            let mut got = vec![[7, 3]];
            for _ in 0..2 {
                pool.install(|| bp.find_pairs(&cloud.positions, &cloud.radii, &cloud.active, margin, &mut got));
                assert_eq!(got, expected, "{kind} with {threads} threads");
            }
        }
    }
    expected
}

#[test]
fn monodisperse_clouds() {
    for (seed, n) in [(1, 50), (2, 500), (3, 3000)] {
        // Box chosen so that a sphere has a few neighbours within reach.
        let box_m = 2e-3 * (n as f64).cbrt() * 1.2;
        let c = random_cloud(seed, n, 1e-3, 1e-3, box_m, 0.1);
        let pairs = check(&c, 1e-4);
        assert!(pairs.len() > n / 2, "too few pairs to be a test: {}", pairs.len());
    }
}

#[test]
fn polydisperse_clouds() {
    for (seed, n, ratio) in [(4, 400, 2.0), (5, 2000, 6.0), (6, 3000, 6.0)] {
        let box_m = 2e-3 * (n as f64).cbrt() * 1.3;
        let c = random_cloud(seed, n, 1e-3 / ratio, 1e-3, box_m, 0.2);
        check(&c, 5e-5);
        check(&c, 0.0);
    }
}

#[test]
fn large_margin_and_dense_overlaps() {
    let c = random_cloud(7, 800, 1e-3, 1e-3, 5e-3, 0.0);
    let pairs = check(&c, 2e-3);
    assert!(pairs.len() > 10_000);
}

#[test]
fn zero_and_one_sphere() {
    let none = Cloud { positions: vec![], radii: vec![], active: vec![] };
    assert!(check(&none, 1e-4).is_empty());
    let one = Cloud { positions: vec![Vec3::zeros()], radii: vec![1e-3], active: vec![true] };
    assert!(check(&one, 1e-4).is_empty());
}

#[test]
fn all_at_one_point() {
    let n = 60;
    let c = Cloud {
        positions: vec![Vec3::new(0.3, -0.2, 1.0); n],
        radii: vec![1e-3; n],
        active: (0..n).map(|i| i % 7 != 3).collect(),
    };
    let pairs = check(&c, 1e-4);
    let m = c.active.iter().filter(|a| **a).count();
    assert_eq!(pairs.len(), m * (m - 1) / 2);
    // Zero radius and zero margin: distance 0 is not below 0.
    let points = Cloud { radii: vec![0.0; n], ..c };
    assert!(check(&points, 0.0).is_empty());
}

#[test]
fn far_apart_in_a_huge_domain() {
    // Domain 1e6 times the radius, plus a few close pairs.
    let mut c = random_cloud(8, 2000, 1e-3, 1e-3, 1e3, 0.0);
    for k in 0..10 {
        let p = c.positions[k] + Vec3::new(2.05e-3, 0.0, 0.0);
        c.positions.push(p);
        c.radii.push(1e-3);
        c.active.push(true);
    }
    let pairs = check(&c, 1e-4);
    assert!(pairs.len() >= 10);
    // A dense cluster plus one far outlier (sparse grid path).
    let mut d = random_cloud(9, 1500, 1e-3, 1e-3, 3e-2, 0.0);
    d.positions.push(Vec3::new(1e9, -1e9, 1e9));
    d.radii.push(1e-3);
    d.active.push(true);
    check(&d, 1e-4);
}

#[test]
fn exact_touching_distance() {
    // Centre distance exactly r_i + r_j + margin is not below it.
    let c = Cloud {
        positions: vec![Vec3::zeros(), Vec3::new(2.5, 0.0, 0.0), Vec3::new(0.0, 2.25, 0.0)],
        radii: vec![1.0, 1.0, 1.0],
        active: vec![true; 3],
    };
    assert_eq!(check(&c, 0.5), vec![[0, 2]]);
}

#[test]
fn invalid_input_is_skipped() {
    let mut c = random_cloud(10, 300, 1e-3, 2e-3, 1.5e-2, 0.1);
    c.positions[3] = Vec3::new(f64::NAN, 0.0, 0.0);
    c.positions[4] = Vec3::new(0.0, f64::INFINITY, 0.0);
    c.positions[5] = Vec3::new(1e300, -1e300, 0.0);
    c.radii[6] = f64::NAN;
    c.radii[7] = -1.0;
    c.radii[8] = f64::INFINITY;
    let pairs = check(&c, 1e-4);
    let invalid = [3, 4, 6, 7, 8];
    assert!(pairs.iter().all(|p| !invalid.contains(&p[0]) && !invalid.contains(&p[1])));
    assert!(pairs.iter().all(|p| !p.contains(&5)), "sphere 5 is far from all");
    check(&c, f64::NAN);
    check(&c, -1.0);
    // Slices of different lengths: the shortest decides.
    c.active.truncate(200);
    let pairs = check(&c, 1e-4);
    assert!(pairs.iter().all(|p| p[1] < 200));
}

#[test]
fn infinite_margin_pairs_everything() {
    let c = random_cloud(11, 40, 1e-3, 1e-3, 1.0, 0.0);
    assert_eq!(check(&c, f64::INFINITY).len(), 40 * 39 / 2);
}

#[test]
fn jittered_lattice_like_the_benchmark() {
    let mut rng = ChaCha8Rng::seed_from_u64(12);
    let side = 16;
    let mut jitter = || rng.random_range(-2e-5..=2e-5);
    let positions: Vec<Vec3> = (0..side * side * side)
        .map(|k| {
            let (x, y, z) = (k % side, (k / side) % side, k / (side * side));
            Vec3::new(x as f64, y as f64, z as f64) * 2.05e-3 + Vec3::new(jitter(), jitter(), jitter())
        })
        .collect();
    let n = positions.len();
    let c = Cloud { positions, radii: vec![1e-3; n], active: vec![true; n] };
    let pairs = check(&c, 1e-4);
    // Exactly the 3 (side - 1) side² lattice bonds: diagonals are 2.9 mm apart.
    assert_eq!(pairs.len(), 3 * (side - 1) * side * side);
}
