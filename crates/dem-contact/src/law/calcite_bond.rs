//! A calcite bridge between two grains (bacterial calcite, as in
//! microbially induced calcite precipitation), in parallel with the
//! frictional part of [`CohesiveFrictional`] (cohesion off, as in
//! [`super::ParallelBond`]), built only on the [`ContactLaw`] trait. The
//! bridge's size follows the calcite content at the contact, and the bridge
//! softens with damage before it breaks.
//!
//! # Calcite at the contact
//!
//! c (dimensionless: calcite volume per grain volume, typically 0.01–0.15)
//! is the mean of the two grains' finite values of the user column
//! [`CalciteBond::calcite_column`] (a wall contact takes the sphere's
//! value); where neither value is finite, or the world has no such column,
//! and in [`ContactLaw::bond`], which sees no bodies, it is the parameter
//! [`CalciteBond::calcite`]. A contact with c ≤ 0 gets no bridge and stays
//! frictional. Bonding a contact again deposits a fresh bridge in place of
//! the old one (with c ≤ 0, the old one stays).
//!
//! # Size of the bridge
//!
//! Each grain shares its calcite among its Z contacts
//! ([`CalciteBond::contacts_per_grain`]), and a contact takes from both of
//! its grains, so the bridge's volume is (m³)
//!
//! V = c · (4/3)·π·R_min³ · 2/Z,  R_min = min(R1, R2).
//!
//! The calcite fills the narrow gap around the contact point: at a
//! distance r (m) from the axis through the two centres, two touching
//! spheres are h(r) ≈ r²/(2·R_h) apart, R_h = R1·R2/(R1 + R2) (m), so a
//! bridge of radius a (m) holds V = ∫₀^a h(r)·2πr dr = π·a⁴/(4·R_h), and
//!
//! a = (4·R_h·V/π)^(1/4), capped at R_min;  A = π·a² (m²).
//!
//! For equal spheres and Z = 6, a = R·(8c/9)^(1/4) (a ≈ 0.46·R at c = 0.05).
//! The cap binds only where c > 3Z/32 (never for Z ≥ 11 and c ≤ 1; for
//! equal spheres only where c > 3Z/16, never for Z = 6), far outside the
//! range of the lens formula anyway, which assumes a ≪ R_min. A wall counts
//! as a second sphere of the same radius R, as [`PairInfo::radius_2_m`]
//! gives it (R_h = R/2, R1 + R2 = 2R, the wall's calcite is the sphere's).
//! The gap or overlap at the moment of bonding does not change V or a.
//!
//! # Stiffness
//!
//! As for the cement of Potyondy & Cundall (2004, Int. J. Rock Mech. Min.
//! Sci. 41, 1329–1364), whose stiffness per unit area is k̄n = Ē/(R1 + R2),
//! with E_c the calcite's Young's modulus
//! ([`CalciteBond::calcite_young_pa`], Pa):
//!
//! Kn = E_c·A/(R1 + R2) (N/m),  Ks = [`CalciteBond::stiffness_ratio`]·Kn (N/m).
//!
//! # Normal force: a bilinear cohesive law
//!
//! The bridge is deposited unloaded: its rest state is the geometry when it
//! is bonded, whatever `stress_free` says (the frictional contact keeps the
//! force it carries). With δ the overlap (m, positive when the grains
//! overlap) and δ_b the overlap at bonding, the opening is u = δ_b − δ (m,
//! positive when opening), and κ = max u over the bridge's life (m, never
//! below 0). The bridge's tension T (N, positive pulling the grains together) is
//!
//! - T = (1 − D(κ))·Kn·u for u > 0: loading, and unloading or reloading
//!   below κ along the secant through the origin;
//! - T = Kn·u ≤ 0 for u ≤ 0: a closed crack carries compression with the
//!   undamaged stiffness.
//!
//! The bridge adds T·n to the force on body 1 (n from body 1 to body 2)
//! and −T to [`LawOutput::normal_force_n`] (compression positive).
//!
//! With the peak force F_peak = σ_t·A (N, σ_t the tensile strength
//! [`CalciteBond::tensile_strength_pa`], Pa), the opening at the peak
//! u0 = F_peak/Kn = σ_t·(R1 + R2)/E_c (m) and the failure opening
//! u_f = 2·G_f/σ_t (m, G_f the fracture energy
//! [`CalciteBond::fracture_energy_j_m2`], J/m²), the damage is
//!
//! - D = 0 for κ ≤ u0,
//! - D = 1 − u0·(u_f − κ)/(κ·(u_f − u0)) for u0 < κ < u_f, so that the
//!   envelope falls linearly, T = F_peak·(u_f − κ)/(u_f − u0),
//! - D = 1 at κ ≥ u_f: the bridge breaks in tension ([`BreakMode::Tensile`]).
//!
//! The work of separation is ∫T du = ½·F_peak·u_f = G_f·A (J). When
//! u_f ≤ u0 there is no softening branch: the bridge is brittle and breaks
//! in tension when the opening reaches u0, at the peak force (this happens
//! for coarse grains, since u_f/u0 = 2·G_f·E_c/(σ_t²·(R1 + R2))).
//!
//! # Shear force
//!
//! An incremental shear force Fs on body 1 (N, in the contact plane),
//! carried into the new contact plane each step as the frictional shear
//! force is, then ΔFs = −(1 − D)·Ks·Δu_s, with Δu_s the tangential relative
//! displacement over the step (m) and D the damage after this step's
//! opening. The bridge breaks in shear ([`BreakMode::Shear`]) when
//! |Fs| ≥ (1 − D)·τ·A, τ the shear strength
//! ([`CalciteBond::shear_strength_pa`], Pa). A tensile failure in the same
//! step is reported first. Damage growing at a fixed slip does not scale
//! down the shear force already carried: it softens the later increments
//! and lowers the strength.
//!
//! # What the bridge does not carry
//!
//! No bending or twisting moment: the bridge's force acts at the contact
//! point, and only the frictional part's rolling and twisting resistance
//! (when switched on in [`CalciteBond::contact`]) resists relative rotation.
//!
//! # After the break
//!
//! The bridge is removed and the contact is frictional from then on: it
//! pulls no more and ends (`alive` false) once the grains separate.
//!
//! The bridge's parameters (a, Kn, Ks, F_peak, u0, u_f, τ·A) are fixed when
//! it is bonded and kept in [`Bridge`]; a later change of the law's
//! parameters applies to bridges bonded after it.

use super::delegate::{frictional_part, frictional_part_lanes};
use super::{
    BreakMode, CohesiveFrictional, CohesiveState, ContactLanes, ContactLaw, InvalidLawParameter, LawOutput,
    LawOutputLanes, NamedLaw, PairBodies, PairInfo,
};
use crate::geometry::{rotate_into_contact_plane, ContactKinematics};
use crate::material::Material;
use crate::math::{tangential_part, Vec3};
use serde::{Deserialize, Serialize};
use std::f64::consts::PI;

/// The calcite-bridge law: a bridge sized by the calcite at the contact, in
/// parallel with a frictional contact (module documentation).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct CalciteBond {
    /// Young's modulus of the calcite E_c, Pa (default 5.0e7).
    pub calcite_young_pa: f64,
    /// Ks/Kn of the bridge, dimensionless (default 0.4).
    pub stiffness_ratio: f64,
    /// Tensile strength of the bridge σ_t, Pa (default 5.0e5).
    pub tensile_strength_pa: f64,
    /// Shear strength of the bridge τ, Pa (default 1.0e6).
    pub shear_strength_pa: f64,
    /// Fracture energy G_f, J/m² (default 20).
    pub fracture_energy_j_m2: f64,
    /// Calcite content c where the bodies give none, calcite volume per
    /// grain volume, dimensionless, in [0, 1] (default 0.05).
    pub calcite: f64,
    /// Contacts Z among which a grain's calcite is shared, ≥ 1 (default 6).
    pub contacts_per_grain: f64,
    /// The user column holding each grain's calcite content (default "calcite").
    pub calcite_column: String,
    /// The frictional contact (its cohesion is ignored; default: friction,
    /// rolling, twisting and dashpots on, cohesion off).
    pub contact: CohesiveFrictional,
}

impl Default for CalciteBond {
    fn default() -> Self {
        CalciteBond {
            calcite_young_pa: 5.0e7,
            stiffness_ratio: 0.4,
            tensile_strength_pa: 5.0e5,
            shear_strength_pa: 1.0e6,
            fracture_energy_j_m2: 20.0,
            calcite: 0.05,
            contacts_per_grain: 6.0,
            calcite_column: "calcite".to_string(),
            contact: CohesiveFrictional { cohesion: false, ..Default::default() },
        }
    }
}

/// The calcite bridge of one contact, while intact.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Bridge {
    /// Calcite content c the bridge was sized from, dimensionless.
    pub calcite: f64,
    /// Bridge radius a, m.
    pub radius_m: f64,
    /// Undamaged normal stiffness Kn, N/m.
    pub kn_n_m: f64,
    /// Undamaged shear stiffness Ks, N/m.
    pub ks_n_m: f64,
    /// Peak tensile force F_peak = σ_t·A, N.
    pub peak_force_n: f64,
    /// Opening at the peak u0 = F_peak/Kn, m.
    pub peak_opening_m: f64,
    /// Failure opening u_f = 2·G_f/σ_t, m: the softened bridge carries nothing there.
    pub failure_opening_m: f64,
    /// Undamaged shear strength τ·A, N.
    pub shear_strength_n: f64,
    /// Overlap δ_b when the bridge was bonded (its rest state), m.
    pub bond_overlap_m: f64,
    /// Largest opening κ reached so far, m (≥ 0).
    pub max_opening_m: f64,
    /// Shear force on body 1, N (in the contact plane).
    pub shear_force: Vec3,
}

impl Bridge {
    /// Damage D(κ), dimensionless in [0, 1] (module documentation); 1 once
    /// κ reaches the failure opening, or the peak opening of a brittle bridge.
    pub fn damage(&self) -> f64 {
        let (u0, uf, kappa) = (self.peak_opening_m, self.failure_opening_m, self.max_opening_m);
        if kappa <= u0 {
            0.0
        } else if kappa >= uf {
            1.0
        } else {
            1.0 - u0 * (uf - kappa) / (kappa * (uf - u0))
        }
    }

    /// The opening at which the bridge breaks in tension, m: u_f, or u0 for
    /// a brittle bridge (u_f ≤ u0).
    pub fn breaking_opening_m(&self) -> f64 {
        self.failure_opening_m.max(self.peak_opening_m)
    }

    /// Tension T at opening `opening_m` (m, positive opening) with the
    /// current damage, N (positive pulling the grains together; negative,
    /// undamaged, in compression).
    pub fn tension_n(&self, opening_m: f64) -> f64 {
        if opening_m > 0.0 {
            (1.0 - self.damage()) * self.kn_n_m * opening_m
        } else {
            self.kn_n_m * opening_m
        }
    }
}

/// State of one contact under the calcite-bridge law.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct CalciteBondState {
    /// The frictional contact.
    pub contact: CohesiveState,
    /// The calcite bridge, while intact.
    pub bridge: Option<Bridge>,
}

impl NamedLaw for CalciteBond {
    const KIND: &'static str = "calcite_bond";

    fn check(&self, _materials: &[Material]) -> Result<(), InvalidLawParameter> {
        self.validate()
    }

    fn user_columns(&self) -> Vec<String> {
        vec![self.calcite_column.clone()]
    }
}

impl CalciteBond {
    /// `Err` names the first parameter outside its range: the stiffnesses,
    /// strengths and fracture energy positive and finite, `calcite` in
    /// [0, 1], `contacts_per_grain` ≥ 1 and finite.
    pub fn validate(&self) -> Result<(), InvalidLawParameter> {
        let fail = |key: &str, value: f64, expected: &str| {
            Err(InvalidLawParameter { key: key.into(), value: format!("{value:?}"), expected: expected.into() })
        };
        for (field, v) in [
            ("calcite_young_pa", self.calcite_young_pa),
            ("stiffness_ratio", self.stiffness_ratio),
            ("tensile_strength_pa", self.tensile_strength_pa),
            ("shear_strength_pa", self.shear_strength_pa),
            ("fracture_energy_j_m2", self.fracture_energy_j_m2),
        ] {
            InvalidLawParameter::positive(field, v)?;
        }
        if !(0.0..=1.0).contains(&self.calcite) {
            return fail("calcite", self.calcite, "must be a number in [0, 1]");
        }
        if !(self.contacts_per_grain.is_finite() && self.contacts_per_grain >= 1.0) {
            return fail("contacts_per_grain", self.contacts_per_grain, "must be a number ≥ 1");
        }
        Ok(())
    }

    /// The bridge that calcite content `calcite` (dimensionless) makes
    /// between spheres of radii `r1`, `r2` (m), unloaded at zero overlap
    /// ([`ContactLaw::bond`] sets the bonding overlap); `None` for
    /// `calcite` ≤ 0 (or NaN).
    pub fn bridge_for(&self, calcite: f64, r1: f64, r2: f64) -> Option<Bridge> {
        if calcite.is_nan() || calcite <= 0.0 {
            return None;
        }
        let r_min = r1.min(r2);
        let r_h = r1 * r2 / (r1 + r2);
        let volume = calcite * (4.0 / 3.0) * PI * r_min * r_min * r_min * 2.0 / self.contacts_per_grain;
        let radius_m = (4.0 * r_h * volume / PI).sqrt().sqrt().min(r_min);
        let area = PI * radius_m * radius_m;
        let kn_n_m = self.calcite_young_pa * area / (r1 + r2);
        let peak_force_n = self.tensile_strength_pa * area;
        Some(Bridge {
            calcite,
            radius_m,
            kn_n_m,
            ks_n_m: self.stiffness_ratio * kn_n_m,
            peak_force_n,
            peak_opening_m: peak_force_n / kn_n_m,
            failure_opening_m: 2.0 * self.fracture_energy_j_m2 / self.tensile_strength_pa,
            shear_strength_n: self.shear_strength_pa * area,
            bond_overlap_m: 0.0,
            max_opening_m: 0.0,
            shear_force: Vec3::zeros(),
        })
    }

    /// The calcite content at a contact between `bodies`: the mean of the
    /// finite values of the calcite column, else the parameter.
    fn calcite_between(&self, bodies: &PairBodies) -> f64 {
        let Some((c1, c2)) = bodies.column(&self.calcite_column) else {
            return self.calcite;
        };
        let (sum, count) = [Some(c1), c2]
            .into_iter()
            .flatten()
            .filter(|c| c.is_finite())
            .fold((0.0, 0.0), |(s, n), c| (s + c, n + 1.0));
        if count > 0.0 {
            sum / count
        } else {
            self.calcite
        }
    }

    /// Deposits the bridge of calcite content `calcite`, unloaded in the
    /// present geometry (an existing bridge stays if `calcite` ≤ 0).
    fn deposit(&self, calcite: f64, pair: &PairInfo, kinematics: &ContactKinematics, state: &mut CalciteBondState) {
        if let Some(bridge) = self.bridge_for(calcite, pair.radius_1_m, pair.radius_2_m) {
            state.bridge = Some(Bridge { bond_overlap_m: kinematics.geometry.overlap_m, ..bridge });
        }
    }

    fn contact_law(&self) -> CohesiveFrictional {
        CohesiveFrictional { cohesion: false, ..self.contact }
    }
}

impl ContactLaw for CalciteBond {
    type State = CalciteBondState;

    fn new_contact(&self, pair: &PairInfo, kinematics: &ContactKinematics) -> CalciteBondState {
        CalciteBondState { contact: self.contact_law().new_contact(pair, kinematics), bridge: None }
    }

    /// Deposits a bridge of the parameter `calcite`; the bridge is always
    /// unloaded, whatever `stress_free` says.
    fn bond(&self, pair: &PairInfo, kinematics: &ContactKinematics, state: &mut CalciteBondState, _stress_free: bool) {
        self.deposit(self.calcite, pair, kinematics, state);
    }

    /// Deposits a bridge of the calcite content of the two bodies' calcite
    /// column (module documentation); the bridge is always unloaded.
    fn bond_between(
        &self,
        pair: &PairInfo,
        bodies: &PairBodies,
        kinematics: &ContactKinematics,
        state: &mut CalciteBondState,
        _stress_free: bool,
    ) {
        self.deposit(self.calcite_between(bodies), pair, kinematics, state);
    }

    fn set_shear_force(&self, state: &mut CalciteBondState, force: Vec3) -> bool {
        self.contact_law().set_shear_force(&mut state.contact, force)
    }

    fn is_bonded(&self, state: &CalciteBondState) -> bool {
        state.bridge.is_some()
    }

    fn compute(&self, pair: &PairInfo, kin: &ContactKinematics, state: &mut CalciteBondState, dt_s: f64) -> LawOutput {
        let mut out = frictional_part(&self.contact_law(), pair, kin, &mut state.contact, dt_s);
        self.add_bridge(kin, state, dt_s, &mut out);
        out
    }

    /// [`ContactLaw::compute`] on four lanes: the frictional part is the
    /// built-in SIMD step ([`frictional_part_lanes`]), the bridge is added
    /// lane by lane. Each lane gets the same bits as `compute`.
    fn compute_lanes(&self, contacts: &mut ContactLanes<'_, '_, CalciteBondState>, dt_s: f64) -> LawOutputLanes {
        let mut outputs = frictional_part_lanes(&self.contact_law(), contacts, |s| &mut s.contact, dt_s);
        for (l, state) in contacts.states.iter_mut().enumerate() {
            self.add_bridge(&contacts.kinematics.lane(l), state, dt_s, &mut outputs[l]);
        }
        LawOutputLanes::from_outputs(&outputs)
    }
}

impl CalciteBond {
    /// Advances the bridge of `state` by `dt_s` (s) and adds its force to
    /// `out`, the frictional part's output; breaks it (and says so in `out`)
    /// when it fails. The contact lives on while bonded or touching.
    fn add_bridge(&self, kin: &ContactKinematics, state: &mut CalciteBondState, dt_s: f64, out: &mut LawOutput) {
        let overlap = kin.geometry.overlap_m;
        if let Some(bridge) = state.bridge.as_mut() {
            let n = kin.geometry.normal;
            let opening = bridge.bond_overlap_m - overlap;
            bridge.max_opening_m = bridge.max_opening_m.max(opening);
            let intact = 1.0 - bridge.damage();
            bridge.shear_force = rotate_into_contact_plane(&bridge.shear_force, &n, kin.mean_normal_spin * dt_s)
                - kin.tangential_velocity() * (intact * bridge.ks_n_m * dt_s);
            let failure = if bridge.max_opening_m >= bridge.breaking_opening_m() {
                Some(BreakMode::Tensile)
            } else if bridge.shear_force.norm() >= intact * bridge.shear_strength_n {
                Some(BreakMode::Shear)
            } else {
                None
            };
            match failure {
                Some(mode) => {
                    state.bridge = None;
                    out.broke = Some(mode);
                }
                None => {
                    let tension = bridge.tension_n(opening);
                    out.force_on_1 += bridge.shear_force + n * tension;
                    out.normal_force_n -= tension;
                    out.shear_force_n = tangential_part(&out.force_on_1, &n).norm();
                }
            }
        }
        out.alive = state.bridge.is_some() || overlap > 0.0;
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::{sphere_sphere, BodyMotion};
    use crate::material::Material;

    const R1_M: f64 = 1e-3;
    const R2_M: f64 = 0.7e-3;
    const DT_S: f64 = 1e-6;

    fn sand() -> Material {
        Material::frictional("sand", 2650.0, 1e8, 0.3, 0.5)
    }

    /// Spheres of radii `r1`, `r2` of `material`.
    fn pair(material: &Material, r1: f64, r2: f64) -> PairInfo<'_> {
        PairInfo {
            material_1: material,
            material_2: material,
            radius_1_m: r1,
            radius_2_m: r2,
            reduced_mass_kg: 1e-6,
            with_wall: false,
        }
    }

    /// Sphere 1 (radius R1) at the origin moving at `velocity`, sphere 2
    /// (R2) at rest on the x axis, `overlap_m` deep (negative: a gap).
    fn kinematics(overlap_m: f64, velocity: Vec3) -> ContactKinematics {
        let x2 = Vec3::new(R1_M + R2_M - overlap_m, 0.0, 0.0);
        let g = sphere_sphere(&Vec3::zeros(), R1_M, &x2, R2_M).expect("distinct centres");
        let body_1 = BodyMotion { center: Vec3::zeros(), velocity, angular_velocity: Vec3::zeros() };
        ContactKinematics::new(g, &body_1, &BodyMotion::at_rest(x2))
    }

    /// A contact of `law` bonded at overlap `overlap_m`.
    fn bonded(law: &CalciteBond, pair: &PairInfo, overlap_m: f64) -> CalciteBondState {
        let kin = kinematics(overlap_m, Vec3::zeros());
        let mut state = law.new_contact(pair, &kin);
        law.bond(pair, &kin, &mut state, true);
        state
    }

    /// One step at overlap `overlap_m`, the spheres at rest: the output and
    /// the bridge's tension, kn·max(δ, 0) − Fn (the frictional contact,
    /// without dashpot, pushes with kn·max(δ, 0)).
    fn step(law: &CalciteBond, pair: &PairInfo, state: &mut CalciteBondState, overlap_m: f64) -> (LawOutput, f64) {
        let kin = kinematics(overlap_m, Vec3::zeros());
        let out = law.compute(pair, &kin, state, DT_S);
        (out, state.contact.stiffness.kn * kin.geometry.overlap_m.max(0.0) - out.normal_force_n)
    }

    fn assert_close(got: f64, want: f64, relative: f64, what: &str) {
        assert!((got - want).abs() <= relative * want.abs(), "{what}: got {got:e}, want {want:e}");
    }

    #[test]
    fn defaults_and_name() {
        let law = CalciteBond::default();
        assert_eq!(CalciteBond::KIND, "calcite_bond");
        assert_eq!(
            (law.calcite_young_pa, law.stiffness_ratio, law.tensile_strength_pa, law.shear_strength_pa),
            (5.0e7, 0.4, 5.0e5, 1.0e6)
        );
        assert_eq!((law.fracture_energy_j_m2, law.calcite, law.contacts_per_grain), (20.0, 0.05, 6.0));
        assert_eq!(law.calcite_column, "calcite");
        assert_eq!(law.contact, CohesiveFrictional { cohesion: false, ..Default::default() });
    }

    #[test]
    fn bridge_radius_holds_the_calcite_shared_by_the_contacts() {
        let law = CalciteBond::default();
        let c = 0.05;
        // Equal spheres, Z = 6: a = R·(8c/9)^(1/4).
        let a = law.bridge_for(c, R1_M, R1_M).unwrap().radius_m;
        assert_close(a, R1_M * (8.0 * c / 9.0).powf(0.25), 1e-12, "a, equal spheres");
        // Unequal spheres and other Z: the lens πa⁴/(4R_h) holds c·(4/3)πR_min³·2/Z.
        for z in [3.0, 6.0, 10.5] {
            let law = CalciteBond { contacts_per_grain: z, ..CalciteBond::default() };
            let a = law.bridge_for(c, R1_M, R2_M).unwrap().radius_m;
            let r_h = R1_M * R2_M / (R1_M + R2_M);
            let lens = PI * a.powi(4) / (4.0 * r_h);
            assert_close(lens, c * 4.0 / 3.0 * PI * R2_M.powi(3) * 2.0 / z, 1e-12, "bridge volume");
        }
        // All the calcite of a grain with one contact: the radius is capped at R_min.
        let one_contact = CalciteBond { contacts_per_grain: 1.0, ..CalciteBond::default() };
        assert_eq!(one_contact.bridge_for(1.0, R1_M, R2_M).unwrap().radius_m, R2_M);
        assert_eq!(law.bridge_for(0.0, R1_M, R2_M), None);
    }

    #[test]
    fn below_the_peak_the_bridge_pulls_with_kn_times_the_opening() {
        let law = CalciteBond::default();
        let sand = sand();
        let pair = pair(&sand, R1_M, R2_M);
        // Bonded while overlapping: the bridge is deposited unloaded, whatever stress_free says.
        let bond_overlap = 2e-7;
        let mut state = bonded(&law, &pair, bond_overlap);
        let kin = kinematics(bond_overlap, Vec3::zeros());
        let mut loaded = law.new_contact(&pair, &kin);
        law.bond(&pair, &kin, &mut loaded, false);
        assert_eq!(loaded, state);
        let bridge = state.bridge.unwrap();
        let kn = law.calcite_young_pa * PI * bridge.radius_m.powi(2) / (R1_M + R2_M);
        let (out, tension) = step(&law, &pair, &mut state, bond_overlap);
        assert_close(out.normal_force_n, state.contact.stiffness.kn * bond_overlap, 1e-12, "frictional part only");
        assert!(tension.abs() < 1e-12 * bridge.peak_force_n);
        // Pulled to half the peak opening, through the end of the overlap.
        let u0 = bridge.peak_opening_m;
        for k in 1..=100 {
            let opening = 0.005 * u0 * k as f64;
            let (out, tension) = step(&law, &pair, &mut state, bond_overlap - opening);
            assert_close(tension, kn * opening, 1e-9, "elastic tension");
            // The tension pulls sphere 1 towards sphere 2 (+x).
            assert_close(out.force_on_1.x, -out.normal_force_n, 1e-12, "force along the normal");
            assert!(out.alive && out.broke.is_none());
        }
        assert_eq!(state.bridge.unwrap().damage(), 0.0);
    }

    #[test]
    fn the_largest_tension_is_the_tensile_strength_times_the_area() {
        let law = CalciteBond::default();
        let sand = sand();
        let pair = pair(&sand, R1_M, R2_M);
        let mut state = bonded(&law, &pair, 0.0);
        let bridge = state.bridge.unwrap();
        let peak = law.tensile_strength_pa * PI * bridge.radius_m.powi(2);
        assert_close(bridge.peak_force_n, peak, 1e-12, "F_peak");
        let u0 = bridge.peak_opening_m;
        // Monotonic pull past the peak, in steps that miss u0.
        let largest = (1..=1000).map(|k| step(&law, &pair, &mut state, -0.00173 * u0 * k as f64).1).fold(0.0, f64::max);
        assert_close(largest, peak, 1e-3, "largest tension");
        // Exactly at u0, on a fresh bridge.
        let mut state = bonded(&law, &pair, 0.0);
        assert_close(step(&law, &pair, &mut state, -u0).1, peak, 1e-9, "tension at u0");
    }

    #[test]
    fn softening_follows_the_envelope_and_unloads_along_the_secant() {
        let law = CalciteBond::default();
        let sand = sand();
        let pair = pair(&sand, R1_M, R2_M);
        let mut state = bonded(&law, &pair, 0.0);
        let bridge = state.bridge.unwrap();
        let (kn, peak, u0, uf) = (bridge.kn_n_m, bridge.peak_force_n, bridge.peak_opening_m, bridge.failure_opening_m);
        assert!(uf > u0, "the default bridge softens");
        let envelope = |u: f64| peak * (uf - u) / (uf - u0);
        let u1 = u0 + 0.4 * (uf - u0);
        for k in 1..=50 {
            let opening = u1 * k as f64 / 50.0;
            let want = if opening <= u0 { kn * opening } else { envelope(opening) };
            assert_close(step(&law, &pair, &mut state, -opening).1, want, 1e-9, "loading");
        }
        let damage = state.bridge.unwrap().damage();
        assert_close(damage, 1.0 - u0 * (uf - u1) / (u1 * (uf - u0)), 1e-12, "damage at u1");
        // Unloading: the secant back to the origin; closed, the undamaged stiffness.
        let t1 = envelope(u1);
        for fraction in [0.75, 0.5, 0.25] {
            assert_close(step(&law, &pair, &mut state, -fraction * u1).1, fraction * t1, 1e-9, "unloading");
        }
        assert!(step(&law, &pair, &mut state, 0.0).1.abs() < 1e-12 * peak, "no tension at zero opening");
        assert_close(step(&law, &pair, &mut state, 1e-7).1, -kn * 1e-7, 1e-9, "compression");
        assert_eq!(state.bridge.unwrap().damage(), damage, "unloading does not damage");
        // Reloading: the secant up to u1, then the envelope again.
        assert_close(step(&law, &pair, &mut state, -0.5 * u1).1, 0.5 * t1, 1e-9, "reloading");
        assert_close(step(&law, &pair, &mut state, -u1).1, t1, 1e-9, "back on the envelope");
        let u2 = u0 + 0.7 * (uf - u0);
        assert_close(step(&law, &pair, &mut state, -u2).1, envelope(u2), 1e-9, "further along the envelope");
        assert!(state.bridge.is_some());
    }

    #[test]
    fn the_work_of_separation_is_the_fracture_energy_times_the_area() {
        let law = CalciteBond::default();
        let sand = sand();
        let pair = pair(&sand, R1_M, R2_M);
        let mut state = bonded(&law, &pair, 0.0);
        let bridge = state.bridge.unwrap();
        let uf = bridge.failure_opening_m;
        let steps = 20_000;
        let (mut work, mut last, mut breaks) = (0.0, (0.0, 0.0), Vec::new());
        for k in 1..=steps {
            let opening = 1.2 * uf * k as f64 / steps as f64;
            let (out, tension) = step(&law, &pair, &mut state, -opening);
            work += 0.5 * (tension + last.1) * (opening - last.0);
            if let Some(mode) = out.broke {
                breaks.push((mode, opening, last.0));
            }
            assert_eq!(out.alive, state.bridge.is_some());
            last = (opening, tension);
        }
        assert_close(work, law.fracture_energy_j_m2 * PI * bridge.radius_m.powi(2), 1e-3, "work of separation");
        // One tensile break, at the first step past u_f.
        assert_eq!(breaks.len(), 1, "{breaks:?}");
        let (mode, at, before) = breaks[0];
        assert_eq!(mode, BreakMode::Tensile);
        assert!(before < uf && uf <= at, "broke at {at:e}, u_f = {uf:e}");
        // Frictional from then on: pushes when overlapping, never pulls.
        assert!(!law.is_bonded(&state));
        let (out, _) = step(&law, &pair, &mut state, 1e-7);
        assert!(out.alive && out.broke.is_none());
        assert_close(out.normal_force_n, state.contact.stiffness.kn * 1e-7, 1e-12, "frictional push");
        let (out, _) = step(&law, &pair, &mut state, -1e-7);
        assert_eq!((out.alive, out.normal_force_n, out.broke), (false, 0.0, None));
    }

    #[test]
    fn a_brittle_bridge_breaks_at_the_peak() {
        // u_f = 2·G_f/σ_t = 4 µm < u0 = σ_t·(R1 + R2)/E_c = 17 µm.
        let law = CalciteBond { fracture_energy_j_m2: 1.0, ..CalciteBond::default() };
        let sand = sand();
        let pair = pair(&sand, R1_M, R2_M);
        let mut state = bonded(&law, &pair, 0.0);
        let bridge = state.bridge.unwrap();
        let (kn, u0) = (bridge.kn_n_m, bridge.peak_opening_m);
        assert!(bridge.failure_opening_m < u0);
        let du = u0 / 1000.0;
        let mut largest: f64 = 0.0;
        for k in 1.. {
            let opening = du * k as f64;
            let (out, tension) = step(&law, &pair, &mut state, -opening);
            if let Some(mode) = out.broke {
                assert_eq!(mode, BreakMode::Tensile);
                assert!(opening >= u0 * (1.0 - 1e-9) && opening - du < u0, "broke at {opening:e}, u0 = {u0:e}");
                assert_eq!(tension, 0.0);
                break;
            }
            // No softening before the break.
            assert_close(tension, kn * opening, 1e-9, "elastic up to the peak");
            largest = largest.max(tension);
        }
        assert!(largest < bridge.peak_force_n && largest > (1.0 - 2e-3) * bridge.peak_force_n);
        assert!(!law.is_bonded(&state));
    }

    #[test]
    fn shear_is_elastic_with_ks_until_the_shear_strength() {
        let law = CalciteBond::default();
        let sand = sand();
        let pair = pair(&sand, R1_M, R2_M);
        // Undamaged, then softened to D at opening u1: (1 − D)·Ks, breaking at (1 − D)·τ·A.
        let probe = law.bridge_for(law.calcite, R1_M, R2_M).unwrap();
        let u1 = 0.5 * (probe.peak_opening_m + probe.failure_opening_m);
        for opening in [0.0, u1] {
            // Bonded across a gap of 0.1 µm, as with a detection factor above 1.
            let bond_overlap = -1e-7;
            let overlap = bond_overlap - opening;
            let mut state = bonded(&law, &pair, bond_overlap);
            step(&law, &pair, &mut state, overlap);
            let bridge = state.bridge.unwrap();
            let intact = 1.0 - bridge.damage();
            assert_eq!(intact == 1.0, opening == 0.0);
            let (ks, strength) =
                (intact * bridge.ks_n_m, intact * law.shear_strength_pa * PI * bridge.radius_m.powi(2));
            assert_close(bridge.ks_n_m, law.stiffness_ratio * bridge.kn_n_m, 1e-12, "Ks");
            // Sphere 1 slides along +y by 13 nm a step.
            let velocity = Vec3::new(0.0, 1.3e-2, 0.0);
            let du = velocity.y * DT_S;
            for k in 1.. {
                let slip = du * k as f64;
                let out = law.compute(&pair, &kinematics(overlap, velocity), &mut state, DT_S);
                if let Some(mode) = out.broke {
                    assert_eq!(mode, BreakMode::Shear);
                    let (at, before) = (ks * slip, ks * (slip - du));
                    assert!(at >= strength * (1.0 - 1e-9) && before < strength * (1.0 + 1e-9), "{before:e}, {at:e}");
                    assert_eq!((out.alive, out.shear_force_n), (false, 0.0));
                    break;
                }
                assert_close(out.shear_force_n, ks * slip, 1e-9, "shear force");
                assert_close(out.force_on_1.y, -ks * slip, 1e-9, "against the slip");
            }
            assert!(!law.is_bonded(&state));
        }
    }

    #[test]
    fn the_calcite_comes_from_the_column_else_the_parameter() {
        let law = CalciteBond { calcite: 0.1, ..CalciteBond::default() };
        let sand = sand();
        let spheres = pair(&sand, R1_M, R2_M);
        let names = ["calcite".to_string()];
        let bodies = |values_1, values_2| PairBodies { id_1: 1, id_2: 2, column_names: &names, values_1, values_2 };
        let kin = kinematics(0.0, Vec3::zeros());
        let bridge_between = |law: &CalciteBond, pair: &PairInfo, bodies: &PairBodies| {
            let mut state = law.new_contact(pair, &kin);
            law.bond_between(pair, bodies, &kin, &mut state, true);
            assert_eq!(law.is_bonded(&state), state.bridge.is_some());
            state.bridge
        };
        let made_of = |law: &CalciteBond, c: f64, r2: f64| {
            law.bridge_for(c, R1_M, r2).map(|b| Bridge { bond_overlap_m: kin.geometry.overlap_m, ..b })
        };
        // The mean of the two grains: the bridge of c = 0.05.
        let mean = bridge_between(&law, &spheres, &bodies(&[0.02], &[0.08])).unwrap();
        assert!((mean.calcite - 0.05).abs() < 1e-15);
        let want = made_of(&law, 0.05, R2_M).unwrap();
        assert_close(mean.radius_m, want.radius_m, 1e-12, "radius at the mean calcite");
        assert_close(mean.kn_n_m, want.kn_n_m, 1e-12, "Kn at the mean calcite");
        // NaN on one side: the other side's value.
        assert_eq!(bridge_between(&law, &spheres, &bodies(&[f64::NAN], &[0.08])), made_of(&law, 0.08, R2_M));
        // A wall: the sphere's value, the wall counted as a sphere of the same radius.
        let wall = PairInfo { radius_2_m: R1_M, with_wall: true, ..spheres };
        assert_eq!(bridge_between(&law, &wall, &bodies(&[0.03], &[])), made_of(&law, 0.03, R1_M));
        // Neither finite, or no column: the parameter.
        let parameter = made_of(&law, 0.1, R2_M);
        assert_eq!(bridge_between(&law, &spheres, &bodies(&[f64::NAN], &[f64::INFINITY])), parameter);
        assert_eq!(bridge_between(&law, &spheres, &PairBodies::NONE), parameter);
        let mut state = law.new_contact(&spheres, &kin);
        law.bond(&spheres, &kin, &mut state, true);
        assert_eq!(state.bridge, parameter, "bond uses the parameter");
        // The column the law names, among others.
        let cement = CalciteBond { calcite_column: "cement".to_string(), ..law.clone() };
        let two = ["calcite".to_string(), "cement".to_string()];
        let both =
            PairBodies { column_names: &two, values_1: &[0.9, 0.04], values_2: &[0.9, 0.04], ..PairBodies::NONE };
        assert_eq!(bridge_between(&cement, &spheres, &both), made_of(&cement, 0.04, R2_M));
        // No calcite: no bridge, the contact stays frictional.
        assert_eq!(bridge_between(&law, &spheres, &bodies(&[0.0], &[0.0])), None);
        let none = CalciteBond { calcite: 0.0, ..law.clone() };
        assert_eq!(bridge_between(&none, &spheres, &PairBodies::NONE), None);
    }

    #[test]
    fn validate_names_the_bad_field() {
        assert_eq!(CalciteBond::default().validate(), Ok(()));
        let d = CalciteBond::default;
        let bad = [
            ("calcite_young_pa", CalciteBond { calcite_young_pa: 0.0, ..d() }),
            ("calcite_young_pa", CalciteBond { calcite_young_pa: f64::NAN, ..d() }),
            ("stiffness_ratio", CalciteBond { stiffness_ratio: -0.4, ..d() }),
            ("tensile_strength_pa", CalciteBond { tensile_strength_pa: 0.0, ..d() }),
            ("shear_strength_pa", CalciteBond { shear_strength_pa: f64::INFINITY, ..d() }),
            ("fracture_energy_j_m2", CalciteBond { fracture_energy_j_m2: -1.0, ..d() }),
            ("calcite", CalciteBond { calcite: 1.5, ..d() }),
            ("calcite", CalciteBond { calcite: -0.01, ..d() }),
            ("calcite", CalciteBond { calcite: f64::NAN, ..d() }),
            ("contacts_per_grain", CalciteBond { contacts_per_grain: 0.5, ..d() }),
            ("contacts_per_grain", CalciteBond { contacts_per_grain: f64::INFINITY, ..d() }),
        ];
        for (field, law) in bad {
            let e = law.validate().unwrap_err();
            assert_eq!(e.key, field, "{e}");
            assert!(e.to_string().starts_with(field), "{e}");
        }
        let e = CalciteBond { calcite: 1.5, ..CalciteBond::default() }.validate().unwrap_err();
        assert_eq!(e.to_string(), "calcite = 1.5: must be a number in [0, 1]");
        // The bounds themselves are accepted.
        let edges = CalciteBond { calcite: 1.0, contacts_per_grain: 1.0, ..CalciteBond::default() };
        assert_eq!(edges.validate(), Ok(()));
        assert_eq!(CalciteBond { calcite: 0.0, ..CalciteBond::default() }.validate(), Ok(()));
    }

    /// The four-lane step (the built-in law's SIMD frictional part, the
    /// bridge lane by lane) gives each lane the bits of `compute`, for
    /// random contacts that touch or gap, bonded or not, whose bridges hold,
    /// soften, or break in tension or in shear.
    #[test]
    fn lanes_give_the_bits_of_compute() {
        use crate::geometry::{BodyMotionOf, KinematicsOf, RelativeVelocity};
        use crate::lanes::{Lanes, Real, LANES};
        use arrayvec::ArrayVec;
        use rand::{RngExt, SeedableRng};

        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(11);
        let law = CalciteBond::default();
        let material = sand();
        let pair = pair(&material, R1_M, R2_M);
        let mut seen = std::collections::BTreeSet::new();
        for _ in 0..2000 {
            let real = rng.random_range(1..=LANES);
            let mut contacts = Vec::new();
            let mut states = Vec::new();
            for _ in 0..real {
                let (overlap_m, bonded_at_m) = (rng.random_range(-1.2e-4..3e-5), rng.random_range(0.0..2e-5));
                let bond_it = rng.random_range(0..3) > 0;
                let mut v = |scale: f64| Vec3::from_fn(|_, _| rng.random_range(-1.0..1.0)) * scale;
                let direction = v(1.0).normalize();
                let body_1 = BodyMotion { center: v(1e-2), velocity: v(0.5), angular_velocity: v(50.0) };
                let place = |overlap_m: f64| body_1.center + direction * (R1_M + R2_M - overlap_m);
                let body_2 = BodyMotion { center: place(overlap_m), velocity: v(0.5), angular_velocity: v(50.0) };
                let (bridge_shear, contact_shear) = (v(0.3), v(1e-3));
                let at_bond = BodyMotion { center: place(bonded_at_m), ..body_2 };
                let g = sphere_sphere(&body_1.center, R1_M, &at_bond.center, R2_M).unwrap();
                let kin = ContactKinematics::new(g, &body_1, &at_bond);
                let mut state = law.new_contact(&pair, &kin);
                if bond_it {
                    law.bond(&pair, &kin, &mut state, true);
                    if let Some(bridge) = state.bridge.as_mut() {
                        bridge.shear_force = tangential_part(&bridge_shear, &g.normal);
                    }
                }
                law.set_shear_force(&mut state, tangential_part(&contact_shear, &g.normal));
                contacts.push((body_1, body_2));
                states.push(state);
            }
            let mut scalar_states = states.clone();
            let last = |l: usize| contacts[l.min(real - 1)];
            let body = |side: usize| BodyMotionOf::<Lanes>::from_fn(|l| if side == 0 { last(l).0 } else { last(l).1 });
            let kinematics = KinematicsOf::sphere_pair(
                &body(0),
                Lanes::splat(R1_M),
                &body(1),
                Lanes::splat(R2_M),
                RelativeVelocity::ContactPoints,
            );
            // Three steps at the same geometry: springs and damage build up.
            for _ in 0..3 {
                let scalar: Vec<LawOutput> = (0..real)
                    .map(|l| {
                        let (b1, b2) = contacts[l];
                        let g = sphere_sphere(&b1.center, R1_M, &b2.center, R2_M).unwrap();
                        let was_bonded = scalar_states[l].bridge.is_some();
                        let out = law.compute(&pair, &ContactKinematics::new(g, &b1, &b2), &mut scalar_states[l], DT_S);
                        seen.insert(match (out.broke, was_bonded, g.overlap_m > 0.0) {
                            (Some(BreakMode::Tensile), ..) => "tensile break",
                            (Some(BreakMode::Shear), ..) => "shear break",
                            (None, true, _) if out.normal_force_n < 0.0 => "bridge in tension",
                            (None, true, _) => "bridge in compression",
                            (None, false, true) => "touching",
                            (None, false, false) => "apart",
                        });
                        out
                    })
                    .collect();
                let lanes: ArrayVec<_, LANES> = states.iter_mut().collect();
                let out = law.compute_lanes(
                    &mut ContactLanes { pairs: [pair; LANES], kinematics: &kinematics, states: lanes },
                    DT_S,
                );
                let outputs: Vec<LawOutput> = (0..real).map(|l| out.lane(l)).collect();
                assert_eq!(format!("{outputs:?}"), format!("{scalar:?}"));
                assert_eq!(format!("{states:?}"), format!("{scalar_states:?}"));
            }
        }
        assert_eq!(seen.len(), 6, "outcomes seen: {seen:?}");
    }
}
