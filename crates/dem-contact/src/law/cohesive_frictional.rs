//! The cohesive-frictional law with rolling and twisting resistance
//! (paper eqs. 1–6; the semantics of YADE's `CohFrictMat` and
//! `Law2_ScGeom6D_CohFrictPhys_CohesionMoment`, fragile bonds).
//!
//! Pair parameters from the two materials (YADE's `Ip2_CohFrictMat_CohFrictMat_CohFrictPhys`):
//!
//! | quantity | rule |
//! | --- | --- |
//! | kn | 2·E1R1·E2R2/(E1R1 + E2R2) (= E·R for equal spheres) |
//! | ks | 2·E1R1ν1·E2R2ν2/(E1R1ν1 + E2R2ν2) (= ν·kn for equal spheres) |
//! | kr, ktw | harmonic mean of β (β_tw) times ks·R1·R2 |
//! | tan φ | min(μ1, μ2) |
//! | rolling (twisting) limit | min(η1·R1, η2·R2)·\|Fn\| |
//! | adhesions | a_n = min(C_n1, C_n2)·R_min², a_s = min(C_s1, C_s2)·R_min² |
//! | dashpots | c = 2ζ·sqrt(k·m_red), ζ from e = min(e1, e2) |
//!
//! A wall contact uses the sphere's radius for the wall (kn = E·R).
//!
//! The stiffnesses and dashpots are fixed when a contact forms (as in YADE);
//! the friction coefficient, the rolling and twisting limits and the
//! adhesions are taken from the materials and radii at every step, so a
//! change of a material's friction or cohesion applies to existing contacts.
//!
//! Per step: Fn = kn·(δ − δ0) + cn·δ̇ (δ0 is the bond's rest overlap, 0 for
//! unbonded contacts); an intact bond fails in tension when −Fn > a_n; the
//! shear force is incremental (rotated into the new contact plane, then
//! −ks·Δu_s), capped at a_s + Fn·tan φ for a bond (failing in shear when
//! exceeded) and at max(Fn, 0)·tan φ otherwise; rolling and twisting moments
//! are incremental from the relative rotation, capped at their limits. A
//! failed bond becomes a purely frictional contact, deleted on separation.
//! The dashpot may pull in the last instant of an impact (the contact ends
//! when the overlap returns to zero), so the restitution coefficient is
//! exactly the one the dashpot was set from.

use super::{BreakMode, ContactLaw, LawOutput, PairInfo};
use crate::geometry::{rotate_into_contact_plane, ContactKinematics};
use crate::material::{damping_ratio_from_restitution, harmonic_mean};
use crate::math::{cap_length, tangential_part, Vec3};
use serde::{Deserialize, Serialize};

/// The cohesive-frictional law; each part can be switched off.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct CohesiveFrictional {
    /// Coulomb friction (off: the shear force is capped at the bond adhesion, or zero).
    pub friction: bool,
    /// Rolling resistance moment.
    pub rolling: bool,
    /// Twisting resistance moment.
    pub twisting: bool,
    /// Bonds (cementation); off: `bond` does nothing.
    pub cohesion: bool,
    /// Viscous dashpots from the materials' restitution coefficients.
    pub viscous: bool,
}

impl Default for CohesiveFrictional {
    fn default() -> Self {
        CohesiveFrictional { friction: true, rolling: true, twisting: true, cohesion: true, viscous: true }
    }
}

/// Stiffnesses and limits of one contact.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct CohesivePairParameters {
    /// Normal stiffness, N/m.
    pub kn: f64,
    /// Shear stiffness, N/m.
    pub ks: f64,
    /// Rolling stiffness, N·m/rad.
    pub kr: f64,
    /// Twisting stiffness, N·m/rad.
    pub ktw: f64,
    /// Friction coefficient tan φ.
    pub tan_friction: f64,
    /// Rolling moment limit per unit normal force, m.
    pub rolling_limit_m: f64,
    /// Twisting moment limit per unit normal force, m.
    pub twisting_limit_m: f64,
    /// Normal (tensile) adhesion of a bond, N.
    pub normal_adhesion_n: f64,
    /// Shear adhesion of a bond, N.
    pub shear_adhesion_n: f64,
    /// Normal dashpot, N·s/m.
    pub normal_damping_n_s_m: f64,
    /// Shear dashpot, N·s/m.
    pub shear_damping_n_s_m: f64,
}

impl CohesivePairParameters {
    /// The mixing rules of the module documentation.
    pub fn new(pair: &PairInfo) -> Self {
        Self::from_stiffness(&CohesiveStiffness::new(pair), pair)
    }

    /// The parameters of a contact with these (stored) stiffnesses: the
    /// limits, which cost no division, come from the pair now.
    #[inline]
    pub fn from_stiffness(stiffness: &CohesiveStiffness, pair: &PairInfo) -> Self {
        let (m1, m2) = (pair.material_1, pair.material_2);
        let (r1, r2) = (pair.radius_1_m, pair.radius_2_m);
        let r_min = pair.min_radius_m();
        CohesivePairParameters {
            kn: stiffness.kn,
            ks: stiffness.ks,
            kr: stiffness.kr,
            ktw: stiffness.ktw,
            tan_friction: m1.friction.min(m2.friction),
            rolling_limit_m: (m1.rolling_friction * r1).min(m2.rolling_friction * r2),
            twisting_limit_m: (m1.twisting_friction * r1).min(m2.twisting_friction * r2),
            normal_adhesion_n: m1.normal_cohesion_pa.min(m2.normal_cohesion_pa) * r_min * r_min,
            shear_adhesion_n: m1.shear_cohesion_pa.min(m2.shear_cohesion_pa) * r_min * r_min,
            normal_damping_n_s_m: stiffness.normal_damping_n_s_m,
            shear_damping_n_s_m: stiffness.shear_damping_n_s_m,
        }
    }
}

/// The parameters of a contact that cost divisions or square roots, fixed
/// when it forms and kept in its state (the limits are recomputed each step,
/// which keeps the state at 120 bytes).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct CohesiveStiffness {
    /// Normal stiffness, N/m.
    pub kn: f64,
    /// Shear stiffness, N/m.
    pub ks: f64,
    /// Rolling stiffness, N·m/rad.
    pub kr: f64,
    /// Twisting stiffness, N·m/rad.
    pub ktw: f64,
    /// Normal dashpot, N·s/m.
    pub normal_damping_n_s_m: f64,
    /// Shear dashpot, N·s/m.
    pub shear_damping_n_s_m: f64,
}

impl CohesiveStiffness {
    /// The stiffness and dashpot rules of the module documentation.
    pub fn new(pair: &PairInfo) -> Self {
        let (m1, m2) = (pair.material_1, pair.material_2);
        let (r1, r2) = (pair.radius_1_m, pair.radius_2_m);
        let kn = harmonic_mean(m1.young_pa * r1, m2.young_pa * r2);
        let ks = harmonic_mean(m1.young_pa * r1 * m1.stiffness_ratio, m2.young_pa * r2 * m2.stiffness_ratio);
        let kr = harmonic_mean(m1.rolling_stiffness, m2.rolling_stiffness) * ks * r1 * r2;
        let ktw = harmonic_mean(m1.twisting_stiffness, m2.twisting_stiffness) * ks * r1 * r2;
        let restitution = match (m1.restitution, m2.restitution) {
            (Some(a), Some(b)) => Some(a.min(b)),
            (a, b) => a.or(b),
        };
        let zeta = restitution.map_or(0.0, damping_ratio_from_restitution);
        let m = pair.reduced_mass_kg;
        CohesiveStiffness {
            kn,
            ks,
            kr,
            ktw,
            normal_damping_n_s_m: 2.0 * zeta * (kn * m).sqrt(),
            shear_damping_n_s_m: 2.0 * zeta * (ks * m).sqrt(),
        }
    }
}

/// Whether a contact is cemented.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub enum BondStatus {
    /// Frictional contact, never bonded.
    Unbonded,
    /// Intact bond.
    Intact,
    /// The bond has failed; frictional contact from now on.
    Broken,
}

/// Persistent state of one contact.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct CohesiveState {
    /// Stiffnesses and dashpots of this contact (its limits come from the pair, each step).
    pub stiffness: CohesiveStiffness,
    /// Elastic shear force on body 1, N (in the contact plane).
    pub shear_force: Vec3,
    /// Rolling moment on body 1, N·m (in the contact plane).
    pub rolling_moment: Vec3,
    /// Twisting moment on body 1 about the normal, N·m.
    pub twisting_moment: f64,
    /// Overlap at which the normal force is zero, m (a stress-free bond's rest overlap).
    pub rest_overlap_m: f64,
    /// Bond status.
    pub bond: BondStatus,
}

impl CohesiveFrictional {
    fn fresh_state(&self, pair: &PairInfo) -> CohesiveState {
        CohesiveState {
            stiffness: CohesiveStiffness::new(pair),
            shear_force: Vec3::zeros(),
            rolling_moment: Vec3::zeros(),
            twisting_moment: 0.0,
            rest_overlap_m: 0.0,
            bond: BondStatus::Unbonded,
        }
    }
}

impl ContactLaw for CohesiveFrictional {
    type State = CohesiveState;

    fn name(&self) -> &'static str {
        "cohesive_frictional"
    }

    fn new_contact(&self, pair: &PairInfo, _kinematics: &ContactKinematics) -> CohesiveState {
        self.fresh_state(pair)
    }

    fn bond(&self, _pair: &PairInfo, kinematics: &ContactKinematics, state: &mut CohesiveState, stress_free: bool) {
        if !self.cohesion {
            return;
        }
        state.bond = BondStatus::Intact;
        let overlap = kinematics.geometry.overlap_m;
        if stress_free {
            state.rest_overlap_m = overlap;
            state.shear_force = Vec3::zeros();
            state.rolling_moment = Vec3::zeros();
            state.twisting_moment = 0.0;
        } else {
            // Keep the compression the contact carries; a pair bonded across a
            // gap (detection factor > 1) starts without tension.
            state.rest_overlap_m = overlap.min(0.0);
        }
    }

    fn is_bonded(&self, state: &CohesiveState) -> bool {
        state.bond == BondStatus::Intact
    }

    fn compute(&self, pair: &PairInfo, kin: &ContactKinematics, state: &mut CohesiveState, dt_s: f64) -> LawOutput {
        let p = CohesivePairParameters::from_stiffness(&state.stiffness, pair);
        let n = kin.geometry.normal;
        let overlap = kin.geometry.overlap_m;
        let intact = state.bond == BondStatus::Intact;
        if !intact && overlap <= 0.0 {
            return LawOutput::ended(None);
        }

        // Normal force (compression positive).
        let viscous_normal = if self.viscous { p.normal_damping_n_s_m * kin.normal_velocity() } else { 0.0 };
        let normal_force = p.kn * (overlap - state.rest_overlap_m) + viscous_normal;
        let mut broke = None;
        if intact && -normal_force > p.normal_adhesion_n {
            state.bond = BondStatus::Broken;
            broke = Some(BreakMode::Tensile);
            if overlap <= 0.0 {
                return LawOutput::ended(broke);
            }
        }
        let bonded = state.bond == BondStatus::Intact;
        // Without a bond the spring never pulls (the dashpot alone may).
        let normal_force =
            if bonded { normal_force } else { p.kn * (overlap - state.rest_overlap_m).max(0.0) + viscous_normal };

        // Shear force: carried into the new contact plane, then incremented.
        let spin_angle = kin.mean_normal_spin * dt_s;
        let tangential_velocity = kin.tangential_velocity();
        let mut shear =
            rotate_into_contact_plane(&state.shear_force, &n, spin_angle) - tangential_velocity * (p.ks * dt_s);
        let tan_phi = if self.friction { p.tan_friction } else { 0.0 };
        let mut shear_limit = if bonded {
            (p.shear_adhesion_n + normal_force * tan_phi).max(0.0)
        } else {
            normal_force.max(0.0) * tan_phi
        };
        let mut sliding = false;
        if shear.norm_squared() > shear_limit * shear_limit {
            if bonded {
                state.bond = BondStatus::Broken;
                broke = Some(BreakMode::Shear);
                shear_limit = normal_force.max(0.0) * tan_phi;
            }
            shear = cap_length(shear, shear_limit);
            sliding = true;
        }
        state.shear_force = shear;
        // The dashpot acts only while the contact sticks, and spring plus
        // dashpot never exceed the Coulomb (or bond) limit.
        let total_shear = if self.viscous && !sliding {
            cap_length(shear - tangential_velocity * p.shear_damping_n_s_m, shear_limit)
        } else {
            shear
        };

        // Rolling and twisting moments (on every contact, bonded or not).
        let mut moment = Vec3::zeros();
        let relative_spin = kin.relative_angular_velocity;
        if self.rolling && p.kr > 0.0 {
            let rolling_rate = tangential_part(&relative_spin, &n);
            let rolling =
                rotate_into_contact_plane(&state.rolling_moment, &n, spin_angle) - rolling_rate * (p.kr * dt_s);
            state.rolling_moment = cap_length(rolling, p.rolling_limit_m * normal_force.abs());
            moment += state.rolling_moment;
        }
        if self.twisting && p.ktw > 0.0 {
            let limit = p.twisting_limit_m * normal_force.abs();
            let twist = state.twisting_moment - p.ktw * relative_spin.dot(&n) * dt_s;
            state.twisting_moment = twist.clamp(-limit, limit);
            moment += n * state.twisting_moment;
        }

        LawOutput {
            force_on_1: total_shear - n * normal_force,
            moment_on_1: moment,
            normal_force_n: normal_force,
            shear_force_n: total_shear.norm(),
            broke,
            alive: true,
        }
    }
}
