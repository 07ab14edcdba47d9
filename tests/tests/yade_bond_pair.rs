//! Side by side with YADE 2023.02a: a bonded pair of spheres driven through
//! the motion programs of `bench/yade/bond_pair.py` (pull, push back, pull
//! again; or press, then orbit) gives, step by step, the normal force, the
//! shear force, the plastic normal displacement and the bond status that
//! YADE's `Law2_ScGeom6D_CohFrictPhys_CohesionMoment` gave (stored in
//! `bench/yade/results/bond_pair_<scenario>.csv`). Fragile and non-fragile
//! bonds, breaks in tension and in shear, sliding in tension, and both ways
//! of forming the relative velocity.

use dem_contact::law::{BondStatus, CohesiveFrictional};
use dem_contact::{RelativeVelocity, Vec3};
use dem_core::World;
use dem_tests::*;
use std::path::PathBuf;

// The parameters of bench/yade/bond_pair.py.
const R: f64 = 0.01;
const E: f64 = 1e7;
const COHESION: f64 = 1e5;
const DT: f64 = 2e-5;
const OVERLAP0: f64 = 1e-5;
const NORMAL_STEP: f64 = 1e-6;
const ORBIT_STEP: f64 = 2e-6;

#[derive(Clone, Copy)]
enum Move {
    Pull,
    Push,
    Orbit,
}

struct Scenario {
    name: &'static str,
    fragile: bool,
    max_plastic_opening_m: Option<f64>,
    relative_velocity: RelativeVelocity,
    phases: &'static [(Move, usize)],
}

const TENSION: &[(Move, usize)] = &[(Move::Pull, 150), (Move::Push, 60), (Move::Pull, 330)];
const SHEAR: &[(Move, usize)] = &[(Move::Push, 100), (Move::Orbit, 400)];
const SHEAR_IN_TENSION: &[(Move, usize)] = &[(Move::Pull, 60), (Move::Orbit, 300)];

/// One row of YADE's output: the state after a step.
#[derive(Debug)]
struct Row {
    overlap_m: f64,
    normal_force_n: f64,
    shear_force_n: f64,
    unp_m: f64,
    bonded: bool,
    exists: bool,
}

fn yade_rows(name: &str) -> Vec<Row> {
    let path = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join(format!("../bench/yade/results/bond_pair_{name}.csv"));
    let text = std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    text.lines()
        .skip(1)
        .map(|line| {
            let v: Vec<f64> = line.split(',').map(|x| x.parse().expect("a number")).collect();
            Row {
                overlap_m: v[1],
                normal_force_n: v[2],
                shear_force_n: v[3],
                unp_m: v[4],
                bonded: v[5] == 1.0,
                exists: v[6] == 1.0,
            }
        })
        .collect()
}

/// Our rows for the same program.
fn our_rows(s: &Scenario) -> Vec<Row> {
    let mut mat = material(0.3, 0.5);
    mat.young_pa = E;
    mat.normal_cohesion_pa = COHESION;
    mat.shear_cohesion_pa = COHESION;
    mat.fragile = s.fragile;
    mat.max_plastic_opening_m = s.max_plastic_opening_m;
    mat.rolling_friction = 0.05;
    mat.rolling_stiffness = 2.0;
    mat.twisting_friction = Some(0.05);
    mat.twisting_stiffness = Some(2.0);
    let settings = dem_core::Settings { relative_velocity: s.relative_velocity, ..free_space(DT) };
    let (mut world, mat) = cf_world(settings, mat);
    add_prescribed(&mut world, Vec3::zeros(), R, mat, Vec3::zeros());
    add_prescribed(&mut world, Vec3::new(2.0 * R - OVERLAP0, 0.0, 0.0), R, mat, Vec3::zeros());
    assert_eq!(world.cement(1.0, false), 1);
    let mut rows = Vec::new();
    for &(motion, steps) in s.phases {
        for _ in 0..steps {
            let d = (world.spheres().position()[1] - world.spheres().position()[0]).normalize();
            world.spheres_mut().velocity_mut()[1] = match motion {
                Move::Pull => d * (NORMAL_STEP / DT),
                Move::Push => -d * (NORMAL_STEP / DT),
                Move::Orbit => Vec3::z().cross(&d) * (ORBIT_STEP / DT),
            };
            world.step();
            rows.push(row(&world));
        }
    }
    rows
}

fn row(world: &World<CohesiveFrictional>) -> Row {
    let result = world.sphere_pairs().results().iter().find(|r| r.alive);
    let state = world.sphere_pairs().states().iter().flatten().next();
    match (result, state) {
        (Some(r), Some(s)) => Row {
            overlap_m: r.overlap_m,
            normal_force_n: r.normal_force_n,
            shear_force_n: r.shear_force_n,
            unp_m: s.rest_overlap_m,
            bonded: s.bond == BondStatus::Intact,
            exists: true,
        },
        _ => Row {
            overlap_m: f64::NAN,
            normal_force_n: 0.0,
            shear_force_n: 0.0,
            unp_m: 0.0,
            bonded: false,
            exists: false,
        },
    }
}

/// The largest differences of the forces (N) and of the plastic
/// displacement (m) over the program, and the steps where the bond status
/// or the contact's existence differ.
fn compare(s: &Scenario) -> (f64, f64, Vec<usize>) {
    let (yade, ours) = (yade_rows(s.name), our_rows(s));
    assert_eq!(yade.len(), ours.len(), "{}: program lengths", s.name);
    let (mut force, mut unp, mut status) = (0.0f64, 0.0f64, Vec::new());
    for (k, (y, o)) in yade.iter().zip(&ours).enumerate() {
        force = force.max((y.normal_force_n - o.normal_force_n).abs()).max((y.shear_force_n - o.shear_force_n).abs());
        if y.exists && o.exists {
            unp = unp.max((y.unp_m - o.unp_m).abs());
            assert!((y.overlap_m - o.overlap_m).abs() < 1e-15, "{}: step {}: overlaps {y:?} {o:?}", s.name, k + 1);
        }
        if y.bonded != o.bonded || y.exists != o.exists {
            status.push(k + 1);
        }
    }
    (force, unp, status)
}

/// Forces agree to 1e-6 of the 15.5 N shear strength. They agree exactly
/// along the line of centres; when the pair orbits, the contact plane turns
/// by θ = 1e-4 rad per step and YADE carries the shear force into it by
/// F − F × (n_old × n_new), which lengthens it by a factor sqrt(1 + θ²) per
/// step (1.3e-6 over 260 steps at the cap), where ours keeps its length.
const FORCE_TOLERANCE_N: f64 = 1.5e-5;

fn check(s: Scenario) {
    let (force, unp, status) = compare(&s);
    println!(
        "{}: largest force difference {force:.2e} N, unp difference {unp:.2e} m, status differs at {status:?}",
        s.name
    );
    assert!(force < FORCE_TOLERANCE_N, "{}: forces differ by {force:e} N", s.name);
    assert!(unp < 1e-15, "{}: plastic displacements differ by {unp:e} m", s.name);
    assert!(status.is_empty(), "{}: the bond status differs at steps {status:?}", s.name);
}

#[test]
fn fragile_bond_pulled_apart_breaks_where_yade_breaks() {
    let s = Scenario {
        name: "tension_fragile",
        fragile: true,
        max_plastic_opening_m: None,
        relative_velocity: RelativeVelocity::BranchVectors,
        phases: TENSION,
    };
    check(s);
}

#[test]
fn plastic_bond_yields_unloads_reloads_and_breaks_as_in_yade() {
    let s = Scenario {
        name: "tension_plastic",
        fragile: false,
        max_plastic_opening_m: Some(3e-4),
        relative_velocity: RelativeVelocity::BranchVectors,
        phases: TENSION,
    };
    check(s);
}

#[test]
fn fragile_bond_sheared_breaks_where_yade_breaks_with_both_velocity_rules() {
    let branch = Scenario {
        name: "shear_fragile",
        fragile: true,
        max_plastic_opening_m: None,
        relative_velocity: RelativeVelocity::BranchVectors,
        phases: SHEAR,
    };
    check(branch);
    let contact_points = Scenario {
        name: "shear_fragile_contact_points",
        fragile: true,
        max_plastic_opening_m: None,
        relative_velocity: RelativeVelocity::ContactPoints,
        phases: SHEAR,
    };
    check(contact_points);
}

#[test]
fn plastic_bond_slides_at_its_cap_as_in_yade() {
    let s = Scenario {
        name: "shear_plastic",
        fragile: false,
        max_plastic_opening_m: None,
        relative_velocity: RelativeVelocity::BranchVectors,
        phases: SHEAR,
    };
    check(s);
}

#[test]
fn bonds_sheared_in_tension_drop_their_normal_force_as_in_yade() {
    // Both keep the broken contact, without force, for the step of the
    // break, and end it (separated) in the next.
    let fragile = Scenario {
        name: "shear_in_tension_fragile",
        fragile: true,
        max_plastic_opening_m: None,
        relative_velocity: RelativeVelocity::BranchVectors,
        phases: SHEAR_IN_TENSION,
    };
    check(fragile);
    let plastic = Scenario {
        name: "shear_in_tension_plastic",
        fragile: false,
        max_plastic_opening_m: None,
        relative_velocity: RelativeVelocity::BranchVectors,
        phases: SHEAR_IN_TENSION,
    };
    check(plastic);
}
