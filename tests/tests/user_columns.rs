//! Laws see who the bodies are and their user columns: a law whose bond
//! strength follows the calcite of its two grains (a per-sphere user column)
//! breaks at the analytic force (C_n·f)·R², f = mean calcite / reference,
//! and its hooks get the spheres' ids. The wrapper is what a researcher
//! writes outside this repository: the built-in law with scaled materials.

use dem_contact::law::{CohesiveFrictional, CohesiveState};
use dem_contact::{ContactKinematics, ContactLaw, LawOutput, Material, PairBodies, PairInfo, Vec3};
use dem_core::World;
use dem_tests::*;
use serde::{Deserialize, Serialize};

const CN: f64 = 1e5;
const KN: f64 = YOUNG * RADIUS;
/// Calcite fraction at which the bond has the material's own strength.
const REFERENCE_CALCITE: f64 = 0.1;

/// The cohesive-frictional law with the tensile cohesion of each bond
/// scaled by the mean calcite of its two grains over [`REFERENCE_CALCITE`].
struct CalciteScaled(CohesiveFrictional);

#[derive(Clone, Debug, Serialize, Deserialize)]
struct CalciteState {
    inner: CohesiveState,
    strength_factor: f64,
    ids: [u64; 2],
    calcite_seen_at_contact: Option<(f64, Option<f64>)>,
}

impl ContactLaw for CalciteScaled {
    type State = CalciteState;

    fn new_contact(&self, pair: &PairInfo, kinematics: &ContactKinematics) -> CalciteState {
        let inner = self.0.new_contact(pair, kinematics);
        CalciteState { inner, strength_factor: 1.0, ids: [0; 2], calcite_seen_at_contact: None }
    }

    fn new_contact_between(&self, pair: &PairInfo, bodies: &PairBodies, kin: &ContactKinematics) -> CalciteState {
        let state = self.new_contact(pair, kin);
        CalciteState { ids: [bodies.id_1, bodies.id_2], calcite_seen_at_contact: bodies.column("calcite"), ..state }
    }

    fn bond(&self, pair: &PairInfo, kin: &ContactKinematics, state: &mut CalciteState, stress_free: bool) {
        self.0.bond(pair, kin, &mut state.inner, stress_free);
    }

    fn bond_between(
        &self,
        pair: &PairInfo,
        bodies: &PairBodies,
        kin: &ContactKinematics,
        state: &mut CalciteState,
        stress_free: bool,
    ) {
        self.bond(pair, kin, state, stress_free);
        let (c1, c2) = bodies.column("calcite").expect("the world has a calcite column");
        state.strength_factor = 0.5 * (c1 + c2.unwrap_or(c1)) / REFERENCE_CALCITE;
        state.ids = [bodies.id_1, bodies.id_2];
    }

    fn is_bonded(&self, state: &CalciteState) -> bool {
        self.0.is_bonded(&state.inner)
    }

    fn compute(&self, pair: &PairInfo, kin: &ContactKinematics, state: &mut CalciteState, dt_s: f64) -> LawOutput {
        let scaled =
            |m: &Material| Material { normal_cohesion_pa: m.normal_cohesion_pa * state.strength_factor, ..m.clone() };
        let (m1, m2) = (scaled(pair.material_1), scaled(pair.material_2));
        let pair = PairInfo { material_1: &m1, material_2: &m2, ..*pair };
        self.0.compute(&pair, kin, &mut state.inner, dt_s)
    }
}

/// Two prescribed touching spheres with calcite `c1`, `c2` (ids 7 and 9),
/// bonded, then pulled apart along x until the bond breaks; returns the
/// world and the gap (−overlap) in the step of the break, m.
fn pull_apart(c1: f64, c2: f64) -> (World<CalciteScaled>, f64) {
    let mut mat = material(0.3, 0.5);
    mat.normal_cohesion_pa = CN;
    mat.shear_cohesion_pa = CN;
    let dt = 0.2 * mat.p_wave_time_s(RADIUS);
    let (mut world, mat) = world_with(CalciteScaled(CohesiveFrictional::default()), free_space(dt), mat);
    let a = add_prescribed(&mut world, Vec3::zeros(), RADIUS, mat, Vec3::zeros());
    let b = add_prescribed(&mut world, Vec3::new(2.0 * RADIUS, 0.0, 0.0), RADIUS, mat, Vec3::zeros());
    world.set_sphere_id(a, 7);
    world.set_sphere_id(b, 9);
    let calcite = world.add_user_column("calcite").unwrap();
    world.set_user_value(a, calcite, c1).unwrap();
    world.set_user_value(b, calcite, c2).unwrap();
    assert_eq!(world.cement(1.0, false), 1);
    let per_step = 1e-4 * CN * RADIUS * RADIUS / KN;
    world.spheres_mut().velocity_mut()[b] = Vec3::new(per_step / dt, 0.0, 0.0);
    for _ in 0..100_000 {
        let gap = (world.spheres().position()[b] - world.spheres().position()[a]).norm() - 2.0 * RADIUS;
        world.step();
        if !world.take_break_events().is_empty() {
            return (world, gap);
        }
    }
    panic!("the bond never broke");
}

#[test]
fn a_bond_whose_strength_follows_calcite_breaks_at_the_scaled_analytic_force() {
    for (c1, c2) in [(0.1, 0.1), (0.1, 0.3), (0.05, 0.0)] {
        let factor = 0.5 * (c1 + c2) / REFERENCE_CALCITE;
        let expected_gap = factor * CN * RADIUS * RADIUS / KN;
        let (_, gap) = pull_apart(c1, c2);
        // The break comes in the first step whose stretch exceeds a_n/kn.
        let step = 1e-4 * CN * RADIUS * RADIUS / KN;
        let within_a_step = gap > expected_gap * (1.0 - 1e-9) && gap <= expected_gap + 1.01 * step;
        assert!(within_a_step, "calcite {c1}, {c2}: gap {gap:e}, expected {expected_gap:e}");
    }
}

#[test]
fn the_hooks_see_the_ids_and_the_columns_of_both_spheres() {
    let mut mat = material(0.3, 0.5);
    mat.normal_cohesion_pa = CN;
    let dt = 0.2 * mat.p_wave_time_s(RADIUS);
    let (mut world, mat) = world_with(CalciteScaled(CohesiveFrictional::default()), free_space(dt), mat);
    let calcite = world.add_user_column("calcite").unwrap();
    // Sphere 1 approaches sphere 0: the contact forms during a step.
    let a = add_prescribed(&mut world, Vec3::zeros(), RADIUS, mat, Vec3::zeros());
    let b =
        add_prescribed(&mut world, Vec3::new(2.0 * RADIUS + 1e-5, 0.0, 0.0), RADIUS, mat, Vec3::new(-0.01, 0.0, 0.0));
    world.set_sphere_id(a, 40);
    world.set_sphere_id(b, 41);
    world.set_user_value(a, calcite, 0.2).unwrap();
    for _ in 0..10_000 {
        world.step();
        if let Some(state) = world.sphere_pairs().states().iter().flatten().next() {
            assert_eq!(state.ids, [40, 41]);
            let (c_a, c_b) = state.calcite_seen_at_contact.expect("the column is there");
            assert_eq!(c_a, 0.2);
            assert!(c_b.expect("a sphere, not a wall").is_nan(), "sphere 41 was given no calcite");
            return;
        }
    }
    panic!("the spheres never touched");
}

#[test]
fn user_columns_refuse_duplicates_and_non_finite_values() {
    let (mut world, mat) = cf_world(free_space(1e-6), material(0.3, 0.5));
    let a = add_prescribed(&mut world, Vec3::zeros(), RADIUS, mat, Vec3::zeros());
    let k = world.add_user_column("calcite").unwrap();
    assert!(world.add_user_column("calcite").is_err());
    assert!(world.set_user_value(a, k, f64::INFINITY).unwrap_err().to_string().contains("finite"));
    assert!(world.set_user_value(a + 1, k, 0.1).is_err());
    world.set_user_value(a, k, 0.1).unwrap();
    assert_eq!(world.spheres().columns().get(a, "calcite"), Some(0.1));
}
