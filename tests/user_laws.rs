//! Two laws written as a researcher would write them outside this
//! repository: the built-in cohesive-frictional contact with one more number
//! per contact (a damage variable, left at zero here), once with `compute`
//! alone and once lending its frictional part to the built-in SIMD step
//! ([`dem_contact::law::delegate`]). Both give the built-in law's bits.

use dem_contact::law::delegate::cohesive_frictional_lanes;
use dem_contact::law::{CohesiveFrictional, CohesiveState};
use dem_contact::{ContactKinematics, ContactLanes, ContactLaw, LawOutput, LawOutputLanes, PairBodies, PairInfo};
use serde::{Deserialize, Serialize};

/// The state of both laws: the frictional part and a damage variable.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct DamageState {
    /// The built-in law's state.
    pub contact: CohesiveState,
    /// Damage in [0, 1] (not evolved by these laws).
    pub damage: f64,
}

/// Implements `compute` only: the engine calls it one contact at a time.
#[derive(Default)]
pub struct ComputeOnly(pub CohesiveFrictional);

/// `compute`, plus `compute_lanes` delegating to the built-in SIMD step.
#[derive(Default)]
pub struct Delegating(pub CohesiveFrictional);

macro_rules! damage_law_basics {
    () => {
        type State = DamageState;

        fn new_contact(&self, pair: &PairInfo, kinematics: &ContactKinematics) -> DamageState {
            DamageState { contact: self.0.new_contact(pair, kinematics), damage: 0.0 }
        }

        fn bond(&self, pair: &PairInfo, kinematics: &ContactKinematics, state: &mut DamageState, stress_free: bool) {
            self.0.bond(pair, kinematics, &mut state.contact, stress_free)
        }

        fn is_bonded(&self, state: &DamageState) -> bool {
            self.0.is_bonded(&state.contact)
        }

        fn compute(&self, pair: &PairInfo, kin: &ContactKinematics, state: &mut DamageState, dt_s: f64) -> LawOutput {
            self.0.compute(pair, kin, &mut state.contact, dt_s)
        }
    };
}

impl ContactLaw for ComputeOnly {
    damage_law_basics!();
}

impl ContactLaw for Delegating {
    damage_law_basics!();

    fn compute_lanes(&self, contacts: &mut ContactLanes<'_, '_, DamageState>, dt_s: f64) -> LawOutputLanes {
        cohesive_frictional_lanes(&self.0, contacts, |s| &mut s.contact, dt_s)
    }
}

/// Any law `L` stepped one contact at a time: the engine's default
/// `compute_lanes`, whatever `L`'s own is. It times a law's four-lane step
/// against its `compute` (the two must give the same bits).
pub struct OneAtATime<L>(pub L);

impl<L: ContactLaw> ContactLaw for OneAtATime<L> {
    type State = L::State;

    fn new_contact(&self, pair: &PairInfo, kinematics: &ContactKinematics) -> L::State {
        self.0.new_contact(pair, kinematics)
    }

    fn bond(&self, pair: &PairInfo, kinematics: &ContactKinematics, state: &mut L::State, stress_free: bool) {
        self.0.bond(pair, kinematics, state, stress_free)
    }

    fn new_contact_between(&self, pair: &PairInfo, bodies: &PairBodies, kinematics: &ContactKinematics) -> L::State {
        self.0.new_contact_between(pair, bodies, kinematics)
    }

    fn bond_between(
        &self,
        pair: &PairInfo,
        bodies: &PairBodies,
        kinematics: &ContactKinematics,
        state: &mut L::State,
        stress_free: bool,
    ) {
        self.0.bond_between(pair, bodies, kinematics, state, stress_free)
    }

    fn is_bonded(&self, state: &L::State) -> bool {
        self.0.is_bonded(state)
    }

    fn keeps_contact(&self, state: &L::State) -> bool {
        self.0.keeps_contact(state)
    }

    fn set_shear_force(&self, state: &mut L::State, force: dem_contact::Vec3) -> bool {
        self.0.set_shear_force(state, force)
    }

    fn compute(&self, pair: &PairInfo, kinematics: &ContactKinematics, state: &mut L::State, dt_s: f64) -> LawOutput {
        self.0.compute(pair, kinematics, state, dt_s)
    }
}
