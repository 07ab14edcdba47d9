//! `LinearBond`: a brittle linear bond, written as a researcher would write
//! a law in a crate of their own, on the traits of `dem-contact` alone.
//!
//! A bonded contact carries a normal spring of stiffness k_b (N/m,
//! [`LinearBond::bond_stiffness_n_m`]) in parallel with the frictional part
//! of [`CohesiveFrictional`] (cohesion off, as in the built-in parallel
//! bond). With δ the overlap (m, positive when the grains overlap) and δ_b
//! the overlap when the bond was made, the opening is u = δ_b − δ (m) and the
//! bond's tension is
//!
//! T = k_b·u (N; positive pulls the grains together, negative pushes).
//!
//! The bond is made unloaded (its rest state is the geometry at bonding,
//! whatever `stress_free` says; the frictional part keeps its force). It
//! breaks in tension ([`BreakMode::Tensile`]) in the first step where
//! T ≥ F_b, the break force: F_b = [`LinearBond::break_force_n`] (N), or
//! σ_b·min(R1, R2)² (N) when [`LinearBond::strength_pa`] σ_b (Pa) is given.
//! It carries no shear force and no moment. After the break the contact is
//! frictional and ends when the grains separate.
//!
//! In a file:
//!
//! ```toml
//! [law]
//! kind = "linear_bond"
//! [law.linear_bond]
//! bond_stiffness_n_m = 4.0e4
//! break_force_n = 2.0
//! ```

use dem_contact::law::delegate::frictional_part;
use dem_contact::law::{CohesiveFrictional, CohesiveState, InvalidLawParameter, NamedLaw};
use dem_contact::{BreakMode, ContactKinematics, ContactLaw, LawOutput, Material, PairInfo};
use serde::{Deserialize, Serialize};

/// The brittle linear bond in parallel with a frictional contact (crate documentation).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct LinearBond {
    /// Normal stiffness of the bond k_b, N/m (default 4.0e4).
    pub bond_stiffness_n_m: f64,
    /// Break force F_b, N (default 2.0); unused when `strength_pa` is given.
    pub break_force_n: f64,
    /// Strength σ_b, Pa: when given, F_b = σ_b·min(R1, R2)² (default: none).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub strength_pa: Option<f64>,
    /// The frictional contact (its cohesion is ignored). Default: friction
    /// and dashpots on, rolling and twisting off.
    pub contact: CohesiveFrictional,
}

impl Default for LinearBond {
    fn default() -> Self {
        LinearBond {
            bond_stiffness_n_m: 4.0e4,
            break_force_n: 2.0,
            strength_pa: None,
            contact: CohesiveFrictional { rolling: false, twisting: false, cohesion: false, ..Default::default() },
        }
    }
}

/// The bond of one contact, while intact.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Bond {
    /// Overlap δ_b at bonding (the rest state), m.
    pub rest_overlap_m: f64,
    /// Break force F_b, N.
    pub break_force_n: f64,
}

/// State of one contact: the frictional part and the bond, while intact.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct LinearBondState {
    /// The frictional contact.
    pub contact: CohesiveState,
    /// The bond.
    pub bond: Option<Bond>,
}

impl LinearBond {
    fn contact_law(&self) -> CohesiveFrictional {
        CohesiveFrictional { cohesion: false, ..self.contact }
    }
}

impl NamedLaw for LinearBond {
    const KIND: &'static str = "linear_bond";

    fn check(&self, _materials: &[Material]) -> Result<(), InvalidLawParameter> {
        InvalidLawParameter::positive("bond_stiffness_n_m", self.bond_stiffness_n_m)?;
        InvalidLawParameter::positive("break_force_n", self.break_force_n)?;
        self.strength_pa.map_or(Ok(()), |s| InvalidLawParameter::positive("strength_pa", s))
    }
}

impl ContactLaw for LinearBond {
    type State = LinearBondState;

    fn new_contact(&self, pair: &PairInfo, kin: &ContactKinematics) -> LinearBondState {
        LinearBondState { contact: self.contact_law().new_contact(pair, kin), bond: None }
    }

    fn bond(&self, pair: &PairInfo, kin: &ContactKinematics, state: &mut LinearBondState, _stress_free: bool) {
        let break_force_n = self.strength_pa.map_or(self.break_force_n, |s| s * pair.min_radius_m().powi(2));
        state.bond = Some(Bond { rest_overlap_m: kin.geometry.overlap_m, break_force_n });
    }

    fn is_bonded(&self, state: &LinearBondState) -> bool {
        state.bond.is_some()
    }

    fn set_shear_force(&self, state: &mut LinearBondState, force: dem_contact::Vec3) -> bool {
        self.contact_law().set_shear_force(&mut state.contact, force)
    }

    fn compute(&self, pair: &PairInfo, kin: &ContactKinematics, state: &mut LinearBondState, dt_s: f64) -> LawOutput {
        let overlap = kin.geometry.overlap_m;
        let mut out = frictional_part(&self.contact_law(), pair, kin, &mut state.contact, dt_s);
        if let Some(bond) = state.bond {
            let tension = self.bond_stiffness_n_m * (bond.rest_overlap_m - overlap);
            if tension >= bond.break_force_n {
                state.bond = None;
                out.broke = Some(BreakMode::Tensile);
            } else {
                out.force_on_1 += kin.geometry.normal * tension;
                out.normal_force_n -= tension;
            }
        }
        out.alive = state.bond.is_some() || overlap > 0.0;
        out
    }
}
