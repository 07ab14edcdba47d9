//! The built-in law's SIMD step, lent to a law of your own.
//!
//! A new law that implements only [`ContactLaw::compute`] gets the engine's
//! default [`ContactLaw::compute_lanes`], one contact at a time: on a bed of
//! spheres that is about twice as slow as the built-in law, whose step runs
//! four contacts per instruction. A law whose state holds a
//! [`CohesiveState`] for its frictional (or cohesive-frictional) part can
//! hand that part to [`CohesiveFrictional::compute_lanes`] with
//! [`cohesive_frictional_lanes`] and add its own forces lane by lane:
//!
//! ```
//! use dem_contact::law::delegate::cohesive_frictional_lanes;
//! use dem_contact::law::{CohesiveFrictional, CohesiveState};
//! use dem_contact::{ContactLanes, LawOutputLanes};
//!
//! struct DamageState {
//!     contact: CohesiveState,
//!     damage: f64,
//! }
//!
//! fn my_compute_lanes(
//!     frictional: &CohesiveFrictional,
//!     contacts: &mut ContactLanes<'_, '_, DamageState>,
//!     dt_s: f64,
//! ) -> LawOutputLanes {
//!     let out = cohesive_frictional_lanes(frictional, contacts, |s| &mut s.contact, dt_s);
//!     // ... add this law's own force to each lane of `out`, update `damage` ...
//!     out
//! }
//! ```
//!
//! `dem-core`'s example `user_law_speed` measures the three ways side by
//! side on a settled bed (docs/laws.md gives the figures).

use super::{CohesiveFrictional, CohesiveState, ContactLanes, ContactLaw, LawOutput, LawOutputLanes, PairInfo};
use crate::geometry::ContactKinematics;
use crate::lanes::LANES;
use arrayvec::ArrayVec;

/// [`CohesiveFrictional::compute_lanes`] on the [`CohesiveState`] that
/// `part` picks out of each lane's state: the same pairs, kinematics and
/// time step `dt_s` (s), the same bits as the built-in law on those states.
#[inline(always)]
pub fn cohesive_frictional_lanes<S>(
    law: &CohesiveFrictional,
    contacts: &mut ContactLanes<'_, '_, S>,
    part: fn(&mut S) -> &mut CohesiveState,
    dt_s: f64,
) -> LawOutputLanes {
    let states: ArrayVec<&mut CohesiveState, LANES> = contacts.states.iter_mut().map(|s| part(s)).collect();
    let mut inner = ContactLanes { pairs: contacts.pairs, kinematics: contacts.kinematics, states };
    law.compute_lanes(&mut inner, dt_s)
}

/// [`frictional_part`] on the lanes of `contacts`, for a law whose state
/// holds the part that `part` picks: the built-in SIMD step on the lanes
/// whose bodies overlap, a fresh contact without force on the others.
/// Lane `l` of the result is what `frictional_part` gives lane `l`.
pub fn frictional_part_lanes<S>(
    frictional: &CohesiveFrictional,
    contacts: &mut ContactLanes<'_, '_, S>,
    part: fn(&mut S) -> &mut CohesiveState,
    dt_s: f64,
) -> [LawOutput; LANES] {
    let lanes = cohesive_frictional_lanes(frictional, contacts, part, dt_s);
    let mut outputs = [LawOutput::default(); LANES];
    for (l, state) in contacts.states.iter_mut().enumerate() {
        let kinematics = contacts.kinematics.lane(l);
        if kinematics.geometry.overlap_m > 0.0 {
            outputs[l] = lanes.lane(l);
        } else {
            *part(state) = frictional.new_contact(&contacts.pairs[l], &kinematics);
        }
    }
    outputs
}

/// The frictional part of a bond in parallel with a frictional contact, one
/// contact: `frictional` (give it `cohesion: false`) while the bodies
/// overlap; apart, `state` becomes a fresh contact's and the part carries
/// no force (its springs start again from zero at the next touch), as
/// [`crate::law::ParallelBond`] and [`crate::law::CalciteBond`] use it.
pub fn frictional_part(
    frictional: &CohesiveFrictional,
    pair: &PairInfo,
    kinematics: &ContactKinematics,
    state: &mut CohesiveState,
    dt_s: f64,
) -> LawOutput {
    if kinematics.geometry.overlap_m > 0.0 {
        frictional.compute(pair, kinematics, state, dt_s)
    } else {
        *state = frictional.new_contact(pair, kinematics);
        LawOutput::default()
    }
}
