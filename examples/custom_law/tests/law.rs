//! The law alone: two spheres pulled apart step by step through
//! `ContactKinematics`, as the engine hands them to the law.

use custom_law::LinearBond;
use dem_contact::geometry::{sphere_sphere, BodyMotion};
use dem_contact::law::NamedLaw;
use dem_contact::{BreakMode, ContactKinematics, ContactLaw, Material, PairInfo, Vec3};

const R_M: f64 = 1e-3;
const DT_S: f64 = 1e-7;

fn sand() -> Material {
    Material::frictional("sand", 2650.0, 1e7, 0.4, 0.5)
}

fn pair(material: &Material) -> PairInfo<'_> {
    PairInfo {
        material_1: material,
        material_2: material,
        radius_1_m: R_M,
        radius_2_m: R_M,
        reduced_mass_kg: 1e-6,
        with_wall: false,
    }
}

/// Sphere 1 at the origin moving at −`v` along x, sphere 2 at rest on the x
/// axis, `overlap_m` deep (negative: a gap).
fn kinematics(overlap_m: f64, v: f64) -> ContactKinematics {
    let x2 = Vec3::new(2.0 * R_M - overlap_m, 0.0, 0.0);
    let g = sphere_sphere(&Vec3::zeros(), R_M, &x2, R_M).expect("distinct centres");
    let body_1 =
        BodyMotion { center: Vec3::zeros(), velocity: Vec3::new(-v, 0.0, 0.0), angular_velocity: Vec3::zeros() };
    ContactKinematics::new(g, &body_1, &BodyMotion::at_rest(x2))
}

/// Bonds a touching pair, then opens it by `du` (m) a step until the bond
/// breaks; checks T = k·u before the break and a frictional contact after.
/// Returns the opening in the step of the break, m.
fn pull_until_break(law: &LinearBond, du: f64) -> f64 {
    let material = sand();
    let pair = pair(&material);
    let mut state = law.new_contact(&pair, &kinematics(0.0, 0.0));
    law.bond(&pair, &kinematics(0.0, 0.0), &mut state, false);
    assert!(law.is_bonded(&state));
    let v = du / DT_S;
    for step in 1..=1_000_000 {
        let kin = kinematics(-(step as f64) * du, v);
        // The opening as the geometry gives it (2R − |x2 − x1| rounds at 1e-19 m).
        let u = -kin.geometry.overlap_m;
        let out = law.compute(&pair, &kin, &mut state, DT_S);
        match out.broke {
            None => {
                let tension = law.bond_stiffness_n_m * u;
                assert!((-out.normal_force_n - tension).abs() <= 1e-12 * tension, "step {step}: {out:?}");
                assert!((out.force_on_1 - Vec3::new(tension, 0.0, 0.0)).norm() <= 1e-12 * tension, "{out:?}");
                assert!(out.alive);
            }
            Some(mode) => {
                assert_eq!(mode, BreakMode::Tensile);
                assert!(!law.is_bonded(&state));
                assert_eq!(out.force_on_1, Vec3::zeros(), "no force in the step of the break");
                // One more step apart, then back into contact: frictional only.
                let out = law.compute(&pair, &kinematics(-u - du, v), &mut state, DT_S);
                assert_eq!((out.broke, out.alive, out.normal_force_n), (None, false, 0.0));
                let overlap = 1e-6;
                let out = law.compute(&pair, &kinematics(overlap, 0.0), &mut state, DT_S);
                let kn = state.contact.stiffness.kn;
                assert_eq!(out.broke, None, "a break is reported once");
                assert!((out.normal_force_n - kn * overlap).abs() <= 1e-12 * kn * overlap, "{out:?}");
                return u;
            }
        }
    }
    panic!("the bond never broke");
}

/// The break comes in the first step where k·u ≥ F_b: at u = F_b/k, to one
/// step of opening (the geometry's rounding may put it one step later).
fn assert_break_at(u: f64, expected: f64, du: f64) {
    println!("break at u = {u:e} m, analytic F_b/k = {expected:e} m, step {du:e} m");
    assert!(u >= expected * (1.0 - 1e-12) && u <= expected + 1.001 * du, "break at u = {u:e} m, expected {expected:e}");
}

#[test]
fn tension_is_k_u_up_to_the_break_force_then_the_contact_is_frictional() {
    let law = LinearBond { bond_stiffness_n_m: 2.0e4, break_force_n: 0.5, ..LinearBond::default() };
    let du = 1e-9;
    let u = pull_until_break(&law, du);
    let expected = 0.5 / 2.0e4; // 2.5e-5 m
    assert_break_at(u, expected, du);
}

/// With a strength, the break force is σ_b·min(R1, R2)².
#[test]
fn a_strength_gives_a_break_force_of_sigma_r_squared() {
    let law = LinearBond { bond_stiffness_n_m: 1.0e4, strength_pa: Some(3.0e5), ..LinearBond::default() };
    let du = 1e-9;
    let u = pull_until_break(&law, du);
    let expected = 3.0e5 * R_M * R_M / 1.0e4; // 0.3 N / 1e4 N/m = 3e-5 m
    assert_break_at(u, expected, du);
}

#[test]
fn non_positive_parameters_are_refused_naming_the_key() {
    let materials = [sand()];
    assert!(LinearBond::default().check(&materials).is_ok());
    let cases = [
        (LinearBond { bond_stiffness_n_m: 0.0, ..LinearBond::default() }, "bond_stiffness_n_m"),
        (LinearBond { break_force_n: -1.0, ..LinearBond::default() }, "break_force_n"),
        (LinearBond { strength_pa: Some(f64::NAN), ..LinearBond::default() }, "strength_pa"),
    ];
    for (law, key) in cases {
        let e = law.check(&materials).unwrap_err();
        assert_eq!(e.key, key, "{e}");
    }
    assert_eq!(LinearBond::KIND, "linear_bond");
}
