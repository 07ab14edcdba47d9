//! The parallel bond of Potyondy & Cundall (2004), "A bonded-particle model
//! for rock", Int. J. Rock Mech. Min. Sci. 41, 1329–1364, built only on the
//! [`ContactLaw`] trait.
//!
//! A cement disc of radius R̄ = λ̄·min(R1, R2) (area A = πR̄², I = πR̄⁴/4,
//! J = πR̄⁴/2) acts in parallel with a frictional contact. Its force and
//! moment grow incrementally from the relative motion:
//! ΔF̄n = k̄n·A·Δδ, ΔF̄s = −k̄s·A·Δu_s, ΔM̄tw = −k̄s·J·Δθ_n, ΔM̄b = −k̄n·I·Δθ_s,
//! with k̄n, k̄s the stiffnesses per unit area (Pa/m). The largest stresses
//! at the rim of the disc are σ = −F̄n/A + |M̄b|·R̄/I (tension positive) and
//! τ = |F̄s|/A + |M̄tw|·R̄/J; the bond fails in tension when σ ≥ σ̄c and in
//! shear when τ ≥ τ̄c, and is then removed. Between touching grains the
//! frictional part of [`CohesiveFrictional`] (cohesion off) carries the
//! contact force, before and after the bond fails.
//!
//! The cement parameters may differ by material ([`PerMaterial`]): a bond
//! between two materials takes the smaller radius multiplier and strengths
//! (the weaker cement fails first) and the harmonic mean 2ab/(a+b) of the
//! stiffnesses (the two halves act in series). They are fixed when the bond
//! is made.
//!
//! In a file:
//!
//! ```toml
//! [law]
//! kind = "parallel_bond"
//! [law.parallel_bond.cement.default]
//! normal_stiffness_per_area_pa_m = 1.0e12
//! shear_stiffness_per_area_pa_m = 4.0e11
//! tensile_strength_pa = 1.0e6
//! shear_strength_pa = 1.0e6
//! [law.parallel_bond.contact]      # the frictional part; default: no rolling or twisting resistance
//! rolling = false
//! ```

use super::delegate::frictional_part;
use super::{
    BreakMode, CohesiveFrictional, CohesiveState, ContactLaw, InvalidLawParameter, LawOutput, Mix, NamedLaw, PairInfo,
    PerMaterial,
};
use crate::geometry::{rotate_into_contact_plane, ContactKinematics};
use crate::material::{harmonic_mean, Material};
use crate::math::{tangential_part, Vec3};
use serde::{Deserialize, Serialize};
use std::f64::consts::PI;

/// Parameters of the parallel bond cement.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ParallelBondParameters {
    /// Bond radius multiplier λ̄: R̄ = λ̄·min(R1, R2). Default 1.
    #[serde(default = "one")]
    pub radius_multiplier: f64,
    /// Normal stiffness per unit area k̄n, Pa/m.
    pub normal_stiffness_per_area_pa_m: f64,
    /// Shear stiffness per unit area k̄s, Pa/m.
    pub shear_stiffness_per_area_pa_m: f64,
    /// Tensile strength σ̄c, Pa.
    pub tensile_strength_pa: f64,
    /// Shear strength τ̄c, Pa.
    pub shear_strength_pa: f64,
}

fn one() -> f64 {
    1.0
}

impl ParallelBondParameters {
    /// Checks every value, naming the key under `table`.
    fn check(&self, table: &str) -> Result<(), InvalidLawParameter> {
        for (key, value) in [
            ("radius_multiplier", self.radius_multiplier),
            ("normal_stiffness_per_area_pa_m", self.normal_stiffness_per_area_pa_m),
            ("shear_stiffness_per_area_pa_m", self.shear_stiffness_per_area_pa_m),
            ("tensile_strength_pa", self.tensile_strength_pa),
            ("shear_strength_pa", self.shear_strength_pa),
        ] {
            InvalidLawParameter::positive(&format!("{table}.{key}"), value)?;
        }
        Ok(())
    }
}

impl Mix for ParallelBondParameters {
    /// Smaller radius multiplier and strengths, harmonic mean of the stiffnesses.
    fn mix(&self, other: &Self) -> Self {
        ParallelBondParameters {
            radius_multiplier: self.radius_multiplier.min(other.radius_multiplier),
            normal_stiffness_per_area_pa_m: harmonic_mean(
                self.normal_stiffness_per_area_pa_m,
                other.normal_stiffness_per_area_pa_m,
            ),
            shear_stiffness_per_area_pa_m: harmonic_mean(
                self.shear_stiffness_per_area_pa_m,
                other.shear_stiffness_per_area_pa_m,
            ),
            tensile_strength_pa: self.tensile_strength_pa.min(other.tensile_strength_pa),
            shear_strength_pa: self.shear_strength_pa.min(other.shear_strength_pa),
        }
    }
}

/// The parallel-bond law: a cement disc in parallel with a frictional contact.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ParallelBond {
    /// The cement's parameters, by material.
    pub cement: PerMaterial<ParallelBondParameters>,
    /// The frictional contact between touching grains (its cohesion is
    /// ignored). Default: friction and dashpots, no rolling or twisting
    /// resistance.
    #[serde(default = "frictional_contact")]
    pub contact: CohesiveFrictional,
}

fn frictional_contact() -> CohesiveFrictional {
    CohesiveFrictional { rolling: false, twisting: false, cohesion: false, ..Default::default() }
}

impl ParallelBond {
    /// A parallel bond of one cement over a frictional contact without rolling resistance.
    pub fn new(parameters: ParallelBondParameters) -> Self {
        ParallelBond { cement: PerMaterial::uniform(parameters), contact: frictional_contact() }
    }

    fn contact_law(&self) -> CohesiveFrictional {
        CohesiveFrictional { cohesion: false, ..self.contact }
    }
}

/// Forces and moments carried by an intact cement disc (on body 1).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Cement {
    /// The cement's parameters, those of the pair's materials mixed when the bond was made.
    pub parameters: ParallelBondParameters,
    /// Disc radius R̄, m.
    pub radius_m: f64,
    /// Normal force, N, positive in compression.
    pub normal_force_n: f64,
    /// Shear force on body 1, N.
    pub shear_force: Vec3,
    /// Twisting moment on body 1 about the normal, N·m.
    pub twisting_moment_n_m: f64,
    /// Bending moment on body 1, N·m.
    pub bending_moment: Vec3,
}

impl Cement {
    fn area_m2(&self) -> f64 {
        PI * self.radius_m.powi(2)
    }
    fn second_moment_m4(&self) -> f64 {
        0.25 * PI * self.radius_m.powi(4)
    }
    /// Largest tensile stress at the rim, Pa.
    pub fn max_tensile_stress_pa(&self) -> f64 {
        -self.normal_force_n / self.area_m2() + self.bending_moment.norm() * self.radius_m / self.second_moment_m4()
    }
    /// Largest shear stress at the rim, Pa.
    pub fn max_shear_stress_pa(&self) -> f64 {
        self.shear_force.norm() / self.area_m2()
            + self.twisting_moment_n_m.abs() * self.radius_m / (2.0 * self.second_moment_m4())
    }
}

/// State of one contact under the parallel-bond law.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ParallelBondState {
    /// The frictional contact.
    pub contact: CohesiveState,
    /// The cement disc, while intact.
    pub cement: Option<Cement>,
}

impl NamedLaw for ParallelBond {
    const KIND: &'static str = "parallel_bond";

    fn check(&self, materials: &[Material]) -> Result<(), InvalidLawParameter> {
        self.cement.default.check("cement.default")?;
        for (name, p) in &self.cement.materials {
            p.check(&format!("cement.materials.{name}"))?;
        }
        self.cement.check_names("cement.materials", materials)
    }
}

impl ContactLaw for ParallelBond {
    type State = ParallelBondState;

    fn new_contact(&self, pair: &PairInfo, kinematics: &ContactKinematics) -> ParallelBondState {
        ParallelBondState { contact: self.contact_law().new_contact(pair, kinematics), cement: None }
    }

    fn bond(
        &self,
        pair: &PairInfo,
        _kinematics: &ContactKinematics,
        state: &mut ParallelBondState,
        _stress_free: bool,
    ) {
        // The cement is always created stress-free (P&C 2004).
        let parameters = self.cement.for_pair(pair.material_1, pair.material_2);
        state.cement = Some(Cement {
            parameters,
            radius_m: parameters.radius_multiplier * pair.min_radius_m(),
            normal_force_n: 0.0,
            shear_force: Vec3::zeros(),
            twisting_moment_n_m: 0.0,
            bending_moment: Vec3::zeros(),
        });
    }

    fn is_bonded(&self, state: &ParallelBondState) -> bool {
        state.cement.is_some()
    }

    fn set_shear_force(&self, state: &mut ParallelBondState, force: Vec3) -> bool {
        self.contact_law().set_shear_force(&mut state.contact, force)
    }

    fn compute(&self, pair: &PairInfo, kin: &ContactKinematics, state: &mut ParallelBondState, dt_s: f64) -> LawOutput {
        let mut out = frictional_part(&self.contact_law(), pair, kin, &mut state.contact, dt_s);
        if let Some(cement) = state.cement.as_mut() {
            let p = cement.parameters;
            let n = kin.geometry.normal;
            let area = cement.area_m2();
            let inertia = cement.second_moment_m4();
            let spin_angle = kin.mean_normal_spin * dt_s;
            let rotation = kin.relative_angular_velocity * dt_s;
            cement.normal_force_n += p.normal_stiffness_per_area_pa_m * area * kin.normal_velocity() * dt_s;
            cement.shear_force = rotate_into_contact_plane(&cement.shear_force, &n, spin_angle)
                - kin.tangential_velocity() * (p.shear_stiffness_per_area_pa_m * area * dt_s);
            cement.twisting_moment_n_m -= p.shear_stiffness_per_area_pa_m * 2.0 * inertia * rotation.dot(&n);
            cement.bending_moment = rotate_into_contact_plane(&cement.bending_moment, &n, spin_angle)
                - tangential_part(&rotation, &n) * (p.normal_stiffness_per_area_pa_m * inertia);
            let failure = if cement.max_tensile_stress_pa() >= p.tensile_strength_pa {
                Some(BreakMode::Tensile)
            } else if cement.max_shear_stress_pa() >= p.shear_strength_pa {
                Some(BreakMode::Shear)
            } else {
                None
            };
            match failure {
                Some(mode) => {
                    state.cement = None;
                    out.broke = Some(mode);
                }
                None => {
                    out.force_on_1 += cement.shear_force - n * cement.normal_force_n;
                    out.moment_on_1 += cement.bending_moment + n * cement.twisting_moment_n_m;
                    out.normal_force_n += cement.normal_force_n;
                    out.shear_force_n = (out.force_on_1 - n * out.force_on_1.dot(&n)).norm();
                }
            }
        }
        out.alive = state.cement.is_some() || kin.geometry.overlap_m > 0.0;
        out
    }
}
