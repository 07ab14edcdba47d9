//! dem-contact on its own, without dem-core: a broad phase over plain
//! vectors of positions and radii, the narrow phase and the
//! cohesive-frictional law on a pair, checked against Fn = kn·δ.

use dem_contact::broad_phase::{brute_force, default_broad_phase};
use dem_contact::geometry::{sphere_plane, sphere_sphere, BodyMotion};
use dem_contact::law::CohesiveFrictional;
use dem_contact::{ContactKinematics, ContactLaw, Material, PairInfo, Vec3};
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;

const E: f64 = 1e7;

fn glass() -> Material {
    Material::frictional("glass", 2500.0, E, 0.3, 0.5)
}

#[test]
fn broad_phase_on_plain_vectors_matches_brute_force() {
    let mut rng = ChaCha8Rng::seed_from_u64(1);
    let positions: Vec<Vec3> = (0..2000).map(|_| Vec3::from_fn(|_, _| rng.random_range(0.0..0.3))).collect();
    let radii: Vec<f64> = (0..2000).map(|_| rng.random_range(0.004..0.01)).collect();
    let active = vec![true; positions.len()];
    let margin = 0.001;
    let mut broad_phase = default_broad_phase();
    let (mut pairs, mut reference) = (Vec::new(), Vec::new());
    broad_phase.find_pairs(&positions, &radii, &active, margin, &mut pairs);
    brute_force::find_pairs(&positions, &radii, &active, margin, &mut reference);
    println!("{}: {} candidate pairs", broad_phase.name(), pairs.len());
    assert!(pairs.len() > 100);
    assert_eq!(pairs, reference);
    // Every touching pair is a candidate.
    for i in 0..positions.len() {
        for j in i + 1..positions.len() {
            let g = sphere_sphere(&positions[i], radii[i], &positions[j], radii[j]).unwrap();
            if g.overlap_m > 0.0 {
                assert!(pairs.binary_search(&[i as u32, j as u32]).is_ok());
            }
        }
    }
}

fn pair<'a>(m: &'a Material, r1: f64, r2: f64, with_wall: bool) -> PairInfo<'a> {
    PairInfo { material_1: m, material_2: m, radius_1_m: r1, radius_2_m: r2, reduced_mass_kg: 1e-3, with_wall }
}

#[test]
fn static_overlap_gives_linear_normal_force() {
    let law = CohesiveFrictional::default();
    let m = glass();
    // Equal spheres: kn = E·R. Unequal: kn = 2E·R1R2/(R1 + R2).
    for (r1, r2) in [(0.01, 0.01), (0.01, 0.004)] {
        let delta = 1e-5;
        let x1 = Vec3::new(0.1, 0.2, 0.3);
        let x2 = x1 + Vec3::new(1.0, 2.0, 2.0).normalize() * (r1 + r2 - delta);
        let g = sphere_sphere(&x1, r1, &x2, r2).unwrap();
        assert!((g.overlap_m - delta).abs() < 1e-15);
        let kin = ContactKinematics::new(g, &BodyMotion::at_rest(x1), &BodyMotion::at_rest(x2));
        let info = pair(&m, r1, r2, false);
        let mut state = law.new_contact(&info, &kin);
        let out = law.compute(&info, &kin, &mut state, 1e-6);
        let kn = 2.0 * E * r1 * E * r2 / (E * r1 + E * r2);
        println!("R1 = {r1}, R2 = {r2}: Fn = {:.9e} N, kn δ = {:.9e} N", out.normal_force_n, kn * delta);
        assert!((out.normal_force_n - kn * delta).abs() < 1e-9 * kn * delta);
        // Repulsive: the force on body 1 points away from body 2.
        assert!((out.force_on_1 + g.normal * kn * delta).norm() < 1e-9 * kn * delta);
        assert_eq!(out.shear_force_n, 0.0);
        assert!(out.alive && out.broke.is_none());
    }
    // Sphere on a plane: kn = E·R.
    let (r, delta) = (0.01, 2e-5);
    let x = Vec3::new(0.0, 0.0, r - delta);
    let g = sphere_plane(&x, r, &Vec3::zeros(), &Vec3::z()).unwrap();
    let kin = ContactKinematics::new(g, &BodyMotion::at_rest(x), &BodyMotion::at_rest(g.point));
    let info = pair(&m, r, r, true);
    let mut state = law.new_contact(&info, &kin);
    let out = law.compute(&info, &kin, &mut state, 1e-6);
    assert!((out.force_on_1.z - E * r * delta).abs() < 1e-9 * E * r * delta);
    // Separated: the contact ends.
    let far = sphere_sphere(&Vec3::zeros(), r, &Vec3::new(2.1 * r, 0.0, 0.0), r).unwrap();
    let kin = ContactKinematics::new(far, &BodyMotion::at_rest(Vec3::zeros()), &BodyMotion::at_rest(Vec3::x()));
    assert!(!law.compute(&info, &kin, &mut state, 1e-6).alive);
}

#[test]
fn tangential_spring_and_coulomb_cap_on_a_pair() {
    let law = CohesiveFrictional::default();
    let m = glass();
    let r = 0.01;
    let delta = 1e-5;
    let kn = E * r;
    let ks = 0.3 * kn;
    let x1 = Vec3::zeros();
    let x2 = Vec3::new(2.0 * r - delta, 0.0, 0.0);
    let g = sphere_sphere(&x1, r, &x2, r).unwrap();
    let info = pair(&m, r, r, false);
    // Body 1 slides along +y at v for n steps of dt: Fs = ks·v·t until μ·Fn.
    let (v, dt) = (0.1, 1e-6);
    let moving = BodyMotion { center: x1, velocity: Vec3::new(0.0, v, 0.0), angular_velocity: Vec3::zeros() };
    let kin = ContactKinematics::new(g, &moving, &BodyMotion::at_rest(x2));
    let mut state = law.new_contact(&info, &kin);
    for step in 1..=200 {
        let out = law.compute(&info, &kin, &mut state, dt);
        let elastic = ks * v * dt * step as f64;
        let expected = elastic.min(0.5 * kn * delta);
        assert!((out.shear_force_n - expected).abs() < 1e-9 * expected, "step {step}");
        assert!(out.force_on_1.y < 0.0, "friction opposes the motion");
    }
}

/// With dashpots (restitution 0.5), spring plus dashpot stay within the
/// Coulomb limit μ·Fn, also in the first step of an impact where the
/// tangential dashpot alone would exceed it.
#[test]
fn tangential_dashpot_respects_coulomb_limit() {
    let law = CohesiveFrictional::default();
    let mut m = glass();
    m.restitution = Some(0.5);
    let r: f64 = 0.01;
    let mass = 2500.0 * 4.0 / 3.0 * std::f64::consts::PI * r.powi(3);
    let info = PairInfo { reduced_mass_kg: 0.5 * mass, ..pair(&m, r, r, false) };
    let delta = 1e-7;
    let x1 = Vec3::zeros();
    let x2 = Vec3::new(2.0 * r - delta, 0.0, 0.0);
    let g = sphere_sphere(&x1, r, &x2, r).unwrap();
    for vt in [1e-3, 1e-2, 0.1, 1.0] {
        let moving = BodyMotion { center: x1, velocity: Vec3::new(0.5, vt, 0.0), angular_velocity: Vec3::zeros() };
        let kin = ContactKinematics::new(g, &moving, &BodyMotion::at_rest(x2));
        let mut state = law.new_contact(&info, &kin);
        let out = law.compute(&info, &kin, &mut state, 1e-6);
        let limit = 0.5 * out.normal_force_n;
        println!("v_t = {vt}: Fs = {:.4e} N, μ Fn = {limit:.4e} N", out.shear_force_n);
        assert!(out.normal_force_n > 0.0);
        assert!(out.shear_force_n <= limit * (1.0 + 1e-12), "v_t = {vt}: {} > {limit}", out.shear_force_n);
        assert!(out.force_on_1.y < 0.0);
    }
}
