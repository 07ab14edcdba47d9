//! The merge against a plain one, and the store with the cohesive-frictional
//! law: states survive rebuilds, a bond holds beyond the skin and breaks at
//! its analytic strength, an unbonded pair beyond the skin goes.

use super::*;
use crate::broad_phase::{BroadPhase, CellGrid, SkinTracker};
use crate::geometry::{sphere_sphere, BodyMotion};
use crate::law::{BondStatus, CohesiveFrictional, CohesiveState};
use crate::{BreakMode, ContactKinematics, LawOutput, Material, PairInfo, Vec3};

/// A store of `pairs` and `states` (repaired by `from_parts`).
fn store_of(pairs: &[[u32; 2]], states: &[Option<u32>]) -> ContactStore<u32> {
    ContactStore::from_parts(pairs.to_vec(), states.to_vec())
}

#[test]
fn rebuild_keeps_listed_and_accepted_pairs() {
    let mut store = store_of(&[[0, 1], [0, 2], [1, 3]], &[Some(7), None, Some(9)]);
    store.rebuild_with(&[[0, 1], [2, 3]], |_, _| true);
    assert_eq!(store.pairs(), [[0, 1], [1, 3], [2, 3]]);
    assert_eq!(store.states(), [Some(7), Some(9), None]);
    store.rebuild_with(&[[2, 3]], |p, _| p[1] != 3);
    assert_eq!(store.pairs(), [[0, 1], [2, 3]]);
    assert_eq!(store.states(), [Some(7), None]);
    assert_eq!((store.get([0, 1]), store.get([2, 3]), store.get([5, 6])), (Some(&7), None, None));
    assert_eq!(store.state_count(), 1);
}

#[test]
fn rebuild_is_the_sorted_union_whatever_the_overlap() {
    // Against a plain merge, on random lists (a fixed LCG).
    let mut seed = 12345u64;
    let mut next = move || {
        seed = seed.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
        (seed >> 33) as u32
    };
    for _ in 0..200 {
        let mut random_pairs = |n: usize| {
            let mut v: Vec<[u32; 2]> = (0..n).map(|_| [next() % 8, next() % 8]).collect();
            v.sort();
            v.dedup();
            v
        };
        let (old_pairs, new_pairs) = (random_pairs(12), random_pairs(12));
        let states = (0..old_pairs.len()).map(|k| (k % 3 != 0).then_some(100 + k as u32)).collect();
        let mut store = ContactStore::from_parts(old_pairs, states);
        let before = store.clone();
        let keep = |p: &[u32; 2], _: &u32| p[0] != 5;
        store.rebuild_with(&new_pairs, keep);
        let mut expected: Vec<([u32; 2], Option<u32>)> = Vec::new();
        for (p, s) in before.pairs().iter().zip(before.states()) {
            if new_pairs.contains(p) || s.as_ref().is_some_and(|s| keep(p, s)) {
                expected.push((*p, *s));
            }
        }
        for p in &new_pairs {
            if !before.pairs().contains(p) {
                expected.push((*p, None));
            }
        }
        expected.sort();
        let (pairs, states) = store.into_parts();
        let got: Vec<([u32; 2], Option<u32>)> = pairs.into_iter().zip(states).collect();
        assert_eq!(got, expected);
    }
}

#[test]
fn bad_parts_and_candidates_are_repaired() {
    // Unsorted, a repeated pair, one state missing.
    let store = store_of(&[[3, 4], [0, 1], [3, 4], [2, 0]], &[Some(1), Some(2), Some(3)]);
    assert_eq!(store.pairs(), [[0, 1], [2, 0], [3, 4]]);
    assert_eq!(store.states(), [Some(2), None, Some(1)]);
    // Extra states are dropped.
    assert_eq!(store_of(&[[0, 1]], &[Some(1), Some(2)]).states(), [Some(1)]);
    // Unsorted candidates with a repeat give the list of sorted ones.
    let mut a = store.clone();
    let mut b = store;
    a.rebuild_with(&[[5, 6], [0, 1], [5, 6]], |_, _| false);
    b.rebuild_with(&[[0, 1], [5, 6]], |_, _| false);
    assert_eq!(a, b);
    assert_eq!(a.pairs(), [[0, 1], [5, 6]]);
    assert!(ContactStore::<u8>::new().is_empty());
}

/// Two glass spheres of radii 1 mm and 0.5 mm, no dashpots, and what the
/// law needs to run them.
struct TwoSpheres {
    law: CohesiveFrictional,
    material: Material,
    positions: Vec<Vec3>,
    radii: Vec<f64>,
    store: ContactStore<CohesiveState>,
    broad_phase: CellGrid,
    skin: SkinTracker,
    rebuilds: usize,
}

/// The pair of spheres of `material`.
fn pair_info(material: &Material) -> PairInfo<'_> {
    PairInfo {
        material_1: material,
        material_2: material,
        radius_1_m: R1_M,
        radius_2_m: R2_M,
        reduced_mass_kg: 1e-6,
        with_wall: false,
    }
}

/// Young's modulus (Pa) and normal cohesion (Pa) of the material.
const E_PA: f64 = 1e8;
const C_N_PA: f64 = 1e5;
const R1_M: f64 = 1e-3;
const R2_M: f64 = 0.5e-3;

impl TwoSpheres {
    /// The spheres `gap_m` apart (negative: overlapping) along x, with a
    /// Verlet skin of `skin_m`.
    fn new(gap_m: f64, skin_m: f64) -> Self {
        let mut material = Material::frictional("glass", 2500.0, E_PA, 0.3, 0.5);
        material.normal_cohesion_pa = C_N_PA;
        material.shear_cohesion_pa = C_N_PA;
        let mut s = TwoSpheres {
            law: CohesiveFrictional::default(),
            material,
            positions: vec![Vec3::zeros(), Vec3::new(R1_M + R2_M + gap_m, 0.0, 0.0)],
            radii: vec![R1_M, R2_M],
            store: ContactStore::new(),
            broad_phase: CellGrid::new(),
            skin: SkinTracker::new(skin_m),
            rebuilds: 0,
        };
        s.rebuild_if_needed();
        s
    }

    /// Kinematics of the pair at rest (sphere 1 moving at `velocity`).
    fn kinematics(&self, velocity: Vec3) -> ContactKinematics {
        let (x1, x2) = (self.positions[0], self.positions[1]);
        let g = sphere_sphere(&x1, R1_M, &x2, R2_M).expect("distinct centres");
        let body_1 = BodyMotion { center: x1, velocity, angular_velocity: Vec3::zeros() };
        ContactKinematics::new(g, &body_1, &BodyMotion::at_rest(x2))
    }

    /// The candidates of the broad phase now.
    fn candidates(&mut self) -> Vec<[u32; 2]> {
        let mut pairs = Vec::new();
        self.broad_phase.find_pairs(&self.positions, &self.radii, &[true, true], self.skin.skin_m(), &mut pairs);
        pairs
    }

    fn rebuild_if_needed(&mut self) {
        if self.skin.needs_rebuild(&self.positions, &[true, true]) {
            let candidates = self.candidates();
            self.store.rebuild(&candidates, &self.law);
            self.skin.record(&self.positions);
            self.rebuilds += 1;
        }
    }

    /// One step of `dt_s` with sphere 1 moving at `velocity` (the positions
    /// are set by the caller): the law on each stored pair that touches or
    /// holds a state, which ends when the law says so.
    fn step(&mut self, velocity: Vec3, dt_s: f64) -> Option<LawOutput> {
        self.rebuild_if_needed();
        let kinematics = self.kinematics(velocity);
        let (law, info) = (&self.law, pair_info(&self.material));
        let (_, states) = self.store.slots_mut();
        let mut output = None;
        for state in states.iter_mut() {
            if state.is_none() && kinematics.geometry.overlap_m > 0.0 {
                *state = Some(law.new_contact(&info, &kinematics));
            }
            if let Some(s) = state {
                let out = law.compute(&info, &kinematics, s, dt_s);
                if !out.alive {
                    *state = None;
                }
                output = Some(out);
            }
        }
        output
    }

    /// Cements the pair (which must be stored) as it is now, stress-free.
    fn bond(&mut self) {
        let kinematics = self.kinematics(Vec3::zeros());
        let (law, info) = (&self.law, pair_info(&self.material));
        let k = self.store.pairs().binary_search(&[0, 1]).expect("the pair is a candidate");
        let (_, states) = self.store.slots_mut();
        let state = states[k].get_or_insert_with(|| law.new_contact(&info, &kinematics));
        law.bond(&info, &kinematics, state, true);
    }
}

#[test]
fn state_survives_a_rebuild() {
    // Overlap 1 µm; sphere 1 slides along y so the shear spring is loaded.
    let mut s = TwoSpheres::new(-1e-6, 1e-5);
    let slide = Vec3::new(0.0, 1e-3, 0.0);
    for _ in 0..10 {
        s.step(slide, 1e-6);
    }
    let before = s.store.get([0, 1]).expect("touching").clone();
    assert!(before.shear_force.norm() > 0.0);
    let candidates = s.candidates();
    assert_eq!(candidates, [[0, 1]]);
    s.store.rebuild(&candidates, &s.law);
    assert_eq!(s.store.get([0, 1]), Some(&before), "the same state after the rebuild");
}

#[test]
fn a_bond_pulled_beyond_the_skin_holds_then_breaks_at_its_strength() {
    let kn = 2.0 * E_PA * R1_M * E_PA * R2_M / (E_PA * R1_M + E_PA * R2_M);
    let strength_n = C_N_PA * R2_M * R2_M; // C_n·R_min²
    let breaking_gap_m = strength_n / kn; // 0.375 µm
    let skin_m = 0.1 * breaking_gap_m;
    let mut s = TwoSpheres::new(0.0, skin_m);
    s.bond();
    let rest_overlap_m = s.store.get([0, 1]).expect("bonded").rest_overlap_m;
    // Sphere 2 moves away by 1 nm a step (at rest: the law sees no velocity).
    let increment_m = 1e-9;
    let mut largest_tension_n: f64 = 0.0;
    let mut beyond_skin_steps = 0;
    let mut broke_at_gap = None;
    for _ in 0..1000 {
        s.positions[1].x += increment_m;
        let gap_m = s.positions[1].x - R1_M - R2_M;
        let out = s.step(Vec3::zeros(), 1e-6).expect("the pair is stored");
        if gap_m > 1.5 * skin_m && s.store.state_count() == 1 {
            // Beyond the skin: no longer a candidate, still stored.
            assert!(!s.candidates().contains(&[0, 1]));
            beyond_skin_steps += 1;
        }
        if let Some(mode) = out.broke {
            assert_eq!(mode, BreakMode::Tensile);
            broke_at_gap = Some(gap_m);
            break;
        }
        // Spring force kn·(δ − δ0), δ = −gap.
        let tension_n = -out.normal_force_n;
        let expected_n = kn * (gap_m + rest_overlap_m);
        assert!((tension_n - expected_n).abs() <= 1e-6 * expected_n, "{tension_n} N vs {expected_n} N");
        largest_tension_n = largest_tension_n.max(tension_n);
    }
    let broke_at_gap = broke_at_gap.expect("the bond broke");
    println!(
        "kn = {kn:.6e} N/m, C_n R_min² = {strength_n:.6e} N, largest tension {largest_tension_n:.6e} N, \
         break at gap {broke_at_gap:.4e} m (analytic {breaking_gap_m:.4e} m), {} rebuilds",
        s.rebuilds
    );
    assert!(beyond_skin_steps > 200, "held beyond the skin for {beyond_skin_steps} steps");
    // The largest tension is the strength, to within one increment.
    assert!(largest_tension_n <= strength_n * (1.0 + 1e-9));
    assert!(largest_tension_n >= strength_n - kn * increment_m * 1.01);
    assert!((broke_at_gap - breaking_gap_m).abs() <= 1.01 * increment_m);
    // The broken, separated contact has ended, and the next rebuild drops it.
    assert_eq!(s.store.state_count(), 0);
    s.positions[1].x += skin_m;
    s.rebuild_if_needed();
    assert!(s.store.is_empty());
}

#[test]
fn an_unbonded_pair_beyond_the_skin_is_dropped_a_bonded_one_kept() {
    for bond in [BondStatus::Unbonded, BondStatus::Broken, BondStatus::Intact] {
        let mut s = TwoSpheres::new(-1e-6, 1e-5);
        s.step(Vec3::zeros(), 1e-6);
        let (_, states) = s.store.slots_mut();
        states[0].as_mut().expect("touching").bond = bond;
        // Moved 20 µm apart, beyond the skin of 10 µm, without a step between.
        s.positions[1].x += 2e-5;
        s.rebuild_if_needed();
        assert!(s.candidates().is_empty());
        let kept = s.store.get([0, 1]).is_some();
        assert_eq!(kept, bond == BondStatus::Intact, "{bond:?}");
        assert_eq!(s.store.len(), usize::from(kept));
    }
}
