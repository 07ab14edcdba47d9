//! The cohesive-frictional law with rolling and twisting resistance
//! (paper eqs. 1–6; the semantics of YADE's `CohFrictMat` and
//! `Law2_ScGeom6D_CohFrictPhys_CohesionMoment`, fragile or plastic bonds).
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
//! | fragile bond | if either material is fragile |
//! | largest plastic opening | min of the two (non-fragile bonds) |
//!
//! A wall contact uses the sphere's radius for the wall (kn = E·R).
//!
//! The stiffnesses and dashpots are fixed when a contact forms (as in YADE);
//! the friction coefficient, the rolling and twisting limits and the
//! adhesions are taken from the materials and radii at every step, so a
//! change of a material's friction or cohesion applies to existing contacts
//! (YADE fixes them when the contact forms or is bonded, and a script
//! changes existing contacts with `setContactFriction`).
//!
//! Per step, with δ the overlap and δ0 the rest overlap (YADE's `unp`):
//!
//! - **Normal force** (compression positive): the spring force
//!   kn·(δ − δ0) plus, with restitution, the dashpot cn·δ̇. An intact bond
//!   whose spring pulls harder than its adhesion a_n (−kn·(δ − δ0) > a_n,
//!   the dashpot not counted, as YADE's law has none) breaks if it is
//!   fragile; a non-fragile bond yields instead: its spring force stays at
//!   −a_n and δ0 follows, δ0 = δ + a_n/kn, until the rest gap −δ0 exceeds the
//!   largest plastic opening, when it breaks. Without an intact bond the
//!   spring never pulls: kn·max(δ − δ0, 0), where δ0 ≥ 0 (the dashpot alone
//!   may pull, in the last instant of an impact, so the restitution
//!   coefficient is exactly the one the dashpot was set from).
//! - **Shear force**: incremental (carried into the new contact plane, then
//!   −ks·Δu_s), capped at max(a_s + Fn·tan φ, 0) for an intact bond and at
//!   max(Fn, 0)·tan φ otherwise. A fragile bond whose cap is exceeded breaks
//!   (the cap falls to the frictional one in that step); a non-fragile bond
//!   slides at its cap. A bond that slides (or breaks in shear) in tension
//!   carries no normal force in that step (as in YADE).
//! - **Rolling and twisting moments**: incremental from the relative
//!   rotation, on every contact (YADE's `always_use_moment_law`), capped at
//!   η·R·|Fn| (η_tw·R·|Fn|); a negative η (η_tw) means no cap.
//! - **A broken bond** leaves a purely frictional contact, deleted when
//!   the spheres separate (δ ≤ 0), that pushes once its overlap passes
//!   max(δ0, 0): a bond made across a gap (δ0 < 0) leaves the plain contact
//!   kn·max(δ, 0), and a stress-free bond (δ0 > 0) leaves its rest overlap
//!   as the contact's rest state. Breaking a bond never creates elastic
//!   energy: a stress-free bond stored none at δ0, and restoring kn·δ0 at the
//!   break would push the grains apart with a force the packing never held
//!   (YADE's bonds all have δ0 = 0, so the two agree on them). A bond that
//!   broke in tension also starts its springs from zero, as the fresh
//!   contact YADE makes when it finds the pair again after erasing it.

use super::{BreakMode, ContactLanes, ContactLaw, InvalidLawParameter, LawOutput, LawOutputLanes, NamedLaw, PairInfo};
use crate::geometry::{carry_into_contact_plane, ContactKinematics, KinematicsOf};
use crate::lanes::{lanes_array, Lanes, Mask, Real, LANES, V3};
use crate::material::{damping_ratio_from_restitution, harmonic_mean, Material};
use crate::math::Vec3;
use serde::{Deserialize, Serialize};

/// The cohesive-frictional law; each part can be switched off. Its table in
/// a file is `[law.cohesive_frictional]`, every switch true by default; its
/// parameters are the materials'.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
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

impl NamedLaw for CohesiveFrictional {
    const KIND: &'static str = "cohesive_frictional";

    /// Switches only: nothing to check (the materials check themselves).
    fn check(&self, _materials: &[Material]) -> Result<(), InvalidLawParameter> {
        Ok(())
    }
}

impl Default for CohesiveFrictional {
    fn default() -> Self {
        CohesiveFrictional { friction: true, rolling: true, twisting: true, cohesion: true, viscous: true }
    }
}

/// The limits of one contact, taken from the materials and radii at every step.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct CohesiveLimits {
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
}

impl CohesiveLimits {
    /// The mixing rules of the module documentation (no division).
    #[inline(always)]
    pub fn new(pair: &PairInfo) -> Self {
        let (m1, m2) = (pair.material_1, pair.material_2);
        let (r1, r2) = (pair.radius_1_m, pair.radius_2_m);
        let r_min = pair.min_radius_m();
        CohesiveLimits {
            tan_friction: m1.friction.min(m2.friction),
            rolling_limit_m: (m1.rolling_friction * r1).min(m2.rolling_friction * r2),
            twisting_limit_m: (m1.twisting_friction() * r1).min(m2.twisting_friction() * r2),
            normal_adhesion_n: m1.normal_cohesion_pa.min(m2.normal_cohesion_pa) * r_min * r_min,
            shear_adhesion_n: m1.shear_cohesion_pa.min(m2.shear_cohesion_pa) * r_min * r_min,
        }
    }
}

/// How the bonds of [`LANES`] contacts (or one) give way, from the
/// materials at every step like [`CohesiveLimits`], but read only when a
/// lane holds an intact bond.
#[derive(Clone, Copy)]
struct BondRules<R: Real> {
    /// A bond breaks when a strength is exceeded (otherwise it yields).
    fragile: R::Mask,
    /// Largest rest gap −δ0 of a yielding bond, m (infinite: no limit).
    max_plastic_opening_m: R,
}

impl<R: Real> BondRules<R> {
    /// Lane `l` holds the rules of pair `pair(l)`: fragile if either
    /// material is, the smaller largest opening.
    #[inline(always)]
    fn from_fn<'p>(pair: impl Fn(usize) -> &'p PairInfo<'p>) -> Self {
        let opening = |m: &Material| m.max_plastic_opening_m.unwrap_or(f64::INFINITY);
        BondRules {
            fragile: R::Mask::from_fn(|l| pair(l).material_1.fragile || pair(l).material_2.fragile),
            max_plastic_opening_m: R::from_fn(|l| opening(pair(l).material_1).min(opening(pair(l).material_2))),
        }
    }
}

/// The parameters of a contact that cost divisions or square roots, fixed
/// when it forms and kept in its state (the [`CohesiveLimits`] are recomputed
/// each step, which keeps the state at 120 bytes).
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
        let ktw = harmonic_mean(m1.twisting_stiffness(), m2.twisting_stiffness()) * ks * r1 * r2;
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

    fn set_shear_force(&self, state: &mut CohesiveState, force: Vec3) -> bool {
        state.shear_force = force;
        true
    }

    fn compute(&self, pair: &PairInfo, kin: &ContactKinematics, state: &mut CohesiveState, dt_s: f64) -> LawOutput {
        let kinematics = KinematicsOf::<f64>::from_fn(|_| kin);
        let inputs = StepInputs::gather([CohesiveLimits::new(pair)], &kinematics, [&*state]);
        let step = self.advance::<f64>(&inputs, || BondRules::from_fn(|_| pair), dt_s);
        step.update_state(state, 0);
        let forces = step.forces();
        LawOutput {
            force_on_1: forces.force_on_1.into(),
            moment_on_1: forces.moment_on_1.into(),
            normal_force_n: forces.normal_force_n,
            shear_force_n: forces.shear_force_n,
            broke: step.broke(0),
            alive: step.alive,
        }
    }

    /// The lanes at once (SIMD), with the bits of [`ContactLaw::compute`].
    #[inline(always)]
    fn compute_lanes(&self, contacts: &mut ContactLanes<'_, '_, CohesiveState>, dt_s: f64) -> LawOutputLanes {
        let states = &mut contacts.states;
        let real = states.len();
        let inputs = StepInputs::<Lanes>::gather(
            lanes_array(|l| CohesiveLimits::new(&contacts.pairs[l])),
            contacts.kinematics,
            lanes_array(|l| &*states[l.min(real - 1)]),
        );
        let pairs = &contacts.pairs;
        let step = self.advance(&inputs, || BondRules::from_fn(|l| &pairs[l]), dt_s);
        // A loop of constant length, unrolled: each lane is read from registers.
        for l in 0..LANES {
            if l < real {
                step.update_state(states[l], l);
            }
        }
        let forces = step.forces();
        LawOutputLanes {
            force_on_1: forces.force_on_1,
            moment_on_1: forces.moment_on_1,
            normal_force_n: forces.normal_force_n,
            shear_force_n: forces.shear_force_n,
            broke: lanes_array(|l| step.broke(l)),
            alive: lanes_array(|l| step.alive.lane(l)),
        }
    }
}

/// What one step of a contact (or of [`LANES`] contacts) starts from.
#[derive(Clone, Copy)]
struct StepInputs<R: Real> {
    normal: V3<R>,
    overlap_m: R,
    relative_velocity: V3<R>,
    relative_spin: V3<R>,
    mean_normal_spin: R,
    kn: R,
    ks: R,
    kr: R,
    ktw: R,
    normal_damping: R,
    shear_damping: R,
    tan_friction: R,
    rolling_limit_m: R,
    twisting_limit_m: R,
    normal_adhesion_n: R,
    shear_adhesion_n: R,
    rest_overlap_m: R,
    /// The springs carried from the last step.
    springs: Springs<R>,
    /// The contact holds an intact bond.
    intact: R::Mask,
}

/// The part of [`CohesiveState`] a step changes.
#[derive(Clone, Copy)]
struct Springs<R: Real> {
    shear_force: V3<R>,
    rolling_moment: V3<R>,
    twisting_moment: R,
}

/// What one step gives: the law's output and the new springs.
struct Step<R: Real> {
    force_on_1: V3<R>,
    moment_on_1: V3<R>,
    normal_force_n: R,
    shear_force_n: R,
    alive: R::Mask,
    broke_tensile: R::Mask,
    broke_shear: R::Mask,
    /// The rest overlap δ0 from now on (moved by yielding, max(δ0, 0) once broken).
    rest_overlap_m: R,
    /// Some lane's rest overlap moved (else `rest_overlap_m` is the state's).
    rest_overlap_moved: bool,
    springs: Springs<R>,
}

impl<R: Real> StepInputs<R> {
    /// Lane `l` holds the contact of state `state[l]` and limits
    /// `limits[l]`, moving as `kin` (`N` is 1 for `f64`, [`LANES`] for [`Lanes`]).
    #[inline(always)]
    fn gather<const N: usize>(limits: [CohesiveLimits; N], kin: &KinematicsOf<R>, state: [&CohesiveState; N]) -> Self {
        let stiffness = |l: usize| &state[l].stiffness;
        StepInputs {
            normal: kin.normal,
            overlap_m: kin.overlap_m,
            relative_velocity: kin.relative_velocity,
            relative_spin: kin.relative_angular_velocity,
            mean_normal_spin: kin.mean_normal_spin,
            kn: R::from_fn(|l| stiffness(l).kn),
            ks: R::from_fn(|l| stiffness(l).ks),
            kr: R::from_fn(|l| stiffness(l).kr),
            ktw: R::from_fn(|l| stiffness(l).ktw),
            normal_damping: R::from_fn(|l| stiffness(l).normal_damping_n_s_m),
            shear_damping: R::from_fn(|l| stiffness(l).shear_damping_n_s_m),
            tan_friction: R::from_fn(|l| limits[l].tan_friction),
            rolling_limit_m: R::from_fn(|l| limits[l].rolling_limit_m),
            twisting_limit_m: R::from_fn(|l| limits[l].twisting_limit_m),
            normal_adhesion_n: R::from_fn(|l| limits[l].normal_adhesion_n),
            shear_adhesion_n: R::from_fn(|l| limits[l].shear_adhesion_n),
            rest_overlap_m: R::from_fn(|l| state[l].rest_overlap_m),
            springs: Springs {
                shear_force: V3::from_fn(|l| state[l].shear_force),
                rolling_moment: V3::from_fn(|l| state[l].rolling_moment),
                twisting_moment: R::from_fn(|l| state[l].twisting_moment),
            },
            intact: R::Mask::from_fn(|l| state[l].bond == BondStatus::Intact),
        }
    }
}

/// The forces of a step, zero where the contact has ended.
struct Forces<R: Real> {
    force_on_1: V3<R>,
    moment_on_1: V3<R>,
    normal_force_n: R,
    shear_force_n: R,
}

impl<R: Real> Step<R> {
    /// How lane `l`'s bond failed this step, if it did.
    #[inline(always)]
    fn broke(&self, l: usize) -> Option<BreakMode> {
        if self.broke_tensile.lane(l) {
            Some(BreakMode::Tensile)
        } else if self.broke_shear.lane(l) {
            Some(BreakMode::Shear)
        } else {
            None
        }
    }

    /// Updates lane `l`'s state (bond status, rest overlap, and the springs
    /// of a contact still alive), one field at a time.
    #[inline(always)]
    fn update_state(&self, state: &mut CohesiveState, l: usize) {
        if (self.broke_tensile | self.broke_shear).lane(l) {
            state.bond = BondStatus::Broken;
        }
        if self.rest_overlap_moved {
            state.rest_overlap_m = self.rest_overlap_m.lane(l);
        }
        if self.alive.lane(l) {
            state.shear_force = self.springs.shear_force.lane(l);
            state.rolling_moment = self.springs.rolling_moment.lane(l);
            state.twisting_moment = self.springs.twisting_moment.lane(l);
        }
    }

    /// The forces on body 1, zero in the lanes whose contact has ended.
    #[inline(always)]
    fn forces(&self) -> Forces<R> {
        let zero = R::splat(0.0);
        Forces {
            force_on_1: V3::select(self.alive, &self.force_on_1, &V3::zeros()),
            moment_on_1: V3::select(self.alive, &self.moment_on_1, &V3::zeros()),
            normal_force_n: R::select(self.alive, self.normal_force_n, zero),
            shear_force_n: R::select(self.alive, self.shear_force_n, zero),
        }
    }
}

/// The normal spring of a step: its force, and what it does to the bond.
struct NormalSpring<R: Real> {
    /// Spring force, N (compression positive, the dashpot not included).
    force: R,
    /// The lane still holds an intact bond after this step's tension.
    bonded: R::Mask,
    /// The bond broke in tension (fragile, or opened too far).
    broke_tensile: R::Mask,
    /// The bond yielded in tension (non-fragile): its rest overlap moved.
    yielded: R::Mask,
    /// The lane's bond breaks when a strength is exceeded (false without a bond).
    fragile: R::Mask,
    /// The rest overlap δ0 after yielding, m (as before where nothing yielded).
    rest_overlap_m: R,
}

impl<R: Real> NormalSpring<R> {
    /// Every lane, bonded or not: a bond pulls up to its adhesion, then
    /// breaks (fragile) or yields; without a bond the spring only pushes,
    /// from max(δ0, 0).
    #[inline(always)]
    fn bonded(c: &StepInputs<R>, rules: &BondRules<R>) -> Self {
        let overlap = c.overlap_m;
        let spring_force = c.kn * (overlap - c.rest_overlap_m);
        let overstretched = c.intact & (-spring_force).gt(c.normal_adhesion_n);
        let yielded = overstretched & !rules.fragile;
        let yielded_rest_overlap = overlap + c.normal_adhesion_n / c.kn;
        let opened_too_far = yielded & (-yielded_rest_overlap).gt(rules.max_plastic_opening_m);
        let broke_tensile = (overstretched & rules.fragile) | opened_too_far;
        let bonded = c.intact & !broke_tensile;
        let bond_force = R::select(yielded, -c.normal_adhesion_n, spring_force);
        let frictional = Self::frictional(c);
        NormalSpring {
            force: R::select(bonded, bond_force, frictional.force),
            bonded,
            broke_tensile,
            yielded,
            fragile: rules.fragile,
            rest_overlap_m: R::select(yielded, yielded_rest_overlap, c.rest_overlap_m),
        }
    }

    /// Lanes without an intact bond (δ0 ≥ 0 there): kn·max(δ − δ0, 0); the
    /// same bits as [`NormalSpring::bonded`] gives such lanes.
    #[inline(always)]
    fn frictional(c: &StepInputs<R>) -> Self {
        let zero = R::splat(0.0);
        NormalSpring {
            force: c.kn * (c.overlap_m - c.rest_overlap_m.max(zero)).max(zero),
            bonded: R::Mask::splat(false),
            broke_tensile: R::Mask::splat(false),
            yielded: R::Mask::splat(false),
            fragile: R::Mask::splat(false),
            rest_overlap_m: c.rest_overlap_m,
        }
    }
}

impl CohesiveFrictional {
    /// One step of the law (module documentation), written once for one
    /// contact and for [`LANES`]: every branch is a per-lane select.
    #[inline(always)]
    fn advance<R: Real>(&self, c: &StepInputs<R>, rules: impl FnOnce() -> BondRules<R>, dt_s: f64) -> Step<R> {
        // Written out twice by the compiler: without a bond in any lane, the
        // bond's selects fold away.
        if c.intact.any() {
            self.advance_with(c, NormalSpring::bonded(c, &rules()), dt_s)
        } else {
            self.advance_with(c, NormalSpring::frictional(c), dt_s)
        }
    }

    /// [`CohesiveFrictional::advance`] once the normal spring is known.
    #[inline(always)]
    fn advance_with<R: Real>(&self, c: &StepInputs<R>, spring: NormalSpring<R>, dt_s: f64) -> Step<R> {
        let zero = R::splat(0.0);
        let dt = R::splat(dt_s);
        let n = c.normal;
        let overlap = c.overlap_m;
        // A contact without an intact bond ends when it separates.
        let separated = overlap.le(zero);

        // Normal force (compression positive): the spring and the dashpot.
        let viscous_normal = if self.viscous { c.normal_damping * c.relative_velocity.dot(&n) } else { zero };
        let bonded = spring.bonded;
        let broke_tensile = spring.broke_tensile;
        let normal_force = spring.force + viscous_normal;

        // A bond that broke in tension leaves a fresh frictional contact.
        let springs = if broke_tensile.any() {
            Springs {
                shear_force: V3::select(broke_tensile, &V3::zeros(), &c.springs.shear_force),
                rolling_moment: V3::select(broke_tensile, &V3::zeros(), &c.springs.rolling_moment),
                twisting_moment: R::select(broke_tensile, zero, c.springs.twisting_moment),
            }
        } else {
            c.springs
        };

        // Shear force: carried into the new contact plane, then incremented.
        let spin_angle = c.mean_normal_spin * dt;
        let tangential_velocity = c.relative_velocity.tangential_part(&n);
        let shear =
            carry_into_contact_plane(&springs.shear_force, &n, spin_angle) - tangential_velocity.scale(c.ks * dt);
        let tan_phi = if self.friction { c.tan_friction } else { zero };
        let friction_limit = normal_force.max(zero) * tan_phi;
        let bond_limit = (c.shear_adhesion_n + normal_force * tan_phi).max(zero);
        let limit = R::select(bonded, bond_limit, friction_limit);
        let sliding = shear.norm_squared().gt(limit * limit);
        let broke_shear = sliding & bonded & spring.fragile;
        let limit = R::select(broke_shear, friction_limit, limit);
        let shear = V3::select(sliding, &shear.capped(limit), &shear);
        // The dashpot acts only while the contact sticks, and spring plus
        // dashpot never exceed the Coulomb (or bond) limit.
        let total_shear = if self.viscous {
            let damped = (shear - tangential_velocity.scale(c.shear_damping)).capped(limit);
            V3::select(sliding, &shear, &damped)
        } else {
            shear
        };
        // A bond that slides, or breaks in shear, in tension pulls no more in this step.
        let normal_force = if bonded.any() {
            R::select(sliding & bonded & zero.gt(normal_force), zero, normal_force)
        } else {
            normal_force
        };

        // Rolling and twisting moments (on every contact, bonded or not);
        // a negative limit means an elastic moment.
        let mut moment = V3::zeros();
        let mut rolling_moment = springs.rolling_moment;
        if self.rolling {
            let rolls = c.kr.gt(zero);
            let rolling_rate = c.relative_spin.tangential_part(&n);
            let rolling = carry_into_contact_plane(&rolling_moment, &n, spin_angle) - rolling_rate.scale(c.kr * dt);
            let capped = V3::select(
                zero.gt(c.rolling_limit_m),
                &rolling,
                &rolling.capped(c.rolling_limit_m * normal_force.abs()),
            );
            rolling_moment = V3::select(rolls, &capped, &rolling_moment);
            moment = V3::select(rolls, &(moment + rolling_moment), &moment);
        }
        let mut twisting_moment = springs.twisting_moment;
        if self.twisting {
            let twists = c.ktw.gt(zero);
            let limit = c.twisting_limit_m * normal_force.abs();
            let twist = twisting_moment - c.ktw * c.relative_spin.dot(&n) * dt;
            let clamped = R::select((-limit).gt(twist), -limit, twist);
            let clamped = R::select(clamped.gt(limit), limit, clamped);
            let twist = R::select(zero.gt(c.twisting_limit_m), twist, clamped);
            twisting_moment = R::select(twists, twist, twisting_moment);
            moment = V3::select(twists, &(moment + n.scale(twisting_moment)), &moment);
        }

        let broke = broke_tensile | broke_shear;
        Step {
            force_on_1: total_shear - n.scale(normal_force),
            moment_on_1: moment,
            normal_force_n: normal_force,
            shear_force_n: total_shear.norm(),
            alive: !(separated & !bonded),
            broke_tensile,
            broke_shear,
            rest_overlap_m: if broke.any() {
                R::select(broke, c.rest_overlap_m.max(zero), spring.rest_overlap_m)
            } else {
                spring.rest_overlap_m
            },
            rest_overlap_moved: spring.yielded.any() || broke.any(),
            springs: Springs { shear_force: shear, rolling_moment, twisting_moment },
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::{BodyMotion, BodyMotionOf, RelativeVelocity};
    use crate::material::Material;
    use arrayvec::ArrayVec;
    use rand::{RngExt, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    /// A contact of two spheres with random motion, springs and bond.
    fn random_contact(rng: &mut ChaCha8Rng) -> (BodyMotion, f64, BodyMotion, f64, CohesiveState) {
        let mut v = |scale: f64| {
            Vec3::new(rng.random_range(-1.0..1.0), rng.random_range(-1.0..1.0), rng.random_range(-1.0..1.0)) * scale
        };
        let (r1, r2) = (1e-3, 0.7e-3);
        let direction = v(1.0).normalize();
        let gap = v(1e-5).x; // overlap of up to ±10 µm
        let body_1 = BodyMotion { center: v(1e-2), velocity: v(1e-2), angular_velocity: v(10.0) };
        let body_2 = BodyMotion {
            center: body_1.center + direction * (r1 + r2 + gap),
            velocity: v(1e-2),
            angular_velocity: v(10.0),
        };
        let mut state_rng = |k: u32| rng.random_range(0..k);
        let bond = [BondStatus::Unbonded, BondStatus::Intact, BondStatus::Broken][state_rng(3) as usize];
        let scale = [0.0, 1e-4, 1e-2][state_rng(3) as usize];
        let mut w = |s: f64| {
            Vec3::new(rng.random_range(-1.0..1.0), rng.random_range(-1.0..1.0), rng.random_range(-1.0..1.0)) * s
        };
        let shear_force = w(scale);
        let rolling_moment = w(scale * 1e-3);
        let twisting_moment = w(scale * 1e-3).x;
        let rest_overlap_m = match bond {
            BondStatus::Intact => w(5e-6).x,
            BondStatus::Broken => w(5e-6).x.abs(),
            BondStatus::Unbonded => 0.0,
        };
        let placeholder = CohesiveStiffness {
            kn: 0.0,
            ks: 0.0,
            kr: 0.0,
            ktw: 0.0,
            normal_damping_n_s_m: 0.0,
            shear_damping_n_s_m: 0.0,
        };
        let state = CohesiveState {
            stiffness: placeholder,
            shear_force,
            rolling_moment,
            twisting_moment,
            rest_overlap_m,
            bond,
        };
        (body_1, r1, body_2, r2, state)
    }

    #[test]
    fn lanes_give_the_bits_of_compute() {
        let mut rng = ChaCha8Rng::seed_from_u64(7);
        let mut material = Material::frictional("cemented", 2500.0, 2.16e6, 0.3, 0.5);
        material.rolling_friction = 0.05;
        material.rolling_stiffness = 2.0;
        material.twisting_friction = Some(0.05);
        material.twisting_stiffness = Some(2.0);
        material.normal_cohesion_pa = 2e4;
        material.shear_cohesion_pa = 2e4;
        material.restitution = Some(0.5);
        // A plastic bond with elastic moments, to reach the other branches.
        let mut plastic = material.clone();
        plastic.fragile = false;
        plastic.max_plastic_opening_m = Some(2e-6);
        plastic.rolling_friction = -1.0;
        plastic.twisting_friction = Some(-1.0);
        let dt = 1e-5;
        let mut seen = std::collections::BTreeSet::new();
        for (law, material) in [
            (CohesiveFrictional::default(), &material),
            (CohesiveFrictional { viscous: false, twisting: false, ..Default::default() }, &material),
            (CohesiveFrictional::default(), &plastic),
        ] {
            let pair = PairInfo {
                material_1: material,
                material_2: material,
                radius_1_m: 1e-3,
                radius_2_m: 0.7e-3,
                reduced_mass_kg: 5e-6,
                with_wall: false,
            };
            for _ in 0..2000 {
                let real = rng.random_range(1..=LANES);
                let contacts: Vec<_> = (0..real).map(|_| random_contact(&mut rng)).collect();
                let mut states: Vec<CohesiveState> = contacts
                    .iter()
                    .map(|(_, _, _, _, s)| CohesiveState { stiffness: CohesiveStiffness::new(&pair), ..s.clone() })
                    .collect();
                // One at a time.
                let before = states.clone();
                let mut scalar_states = states.clone();
                let scalar: Vec<LawOutput> = contacts
                    .iter()
                    .zip(&mut scalar_states)
                    .map(|((b1, r1, b2, r2, _), state)| {
                        let g = crate::geometry::sphere_sphere(&b1.center, *r1, &b2.center, *r2).unwrap();
                        law.compute(&pair, &ContactKinematics::new(g, b1, b2), state, dt)
                    })
                    .collect();
                // Side by side (padding repeats the last contact).
                let last = |l: usize| &contacts[l.min(real - 1)];
                let body =
                    |side: usize| BodyMotionOf::<Lanes>::from_fn(|l| if side == 0 { last(l).0 } else { last(l).2 });
                let kinematics = KinematicsOf::sphere_pair(
                    &body(0),
                    Lanes::from_fn(|l| last(l).1),
                    &body(1),
                    Lanes::from_fn(|l| last(l).3),
                    RelativeVelocity::ContactPoints,
                );
                let lanes: ArrayVec<_, LANES> = states.iter_mut().collect();
                let out = law.compute_lanes(
                    &mut ContactLanes { pairs: [pair; LANES], kinematics: &kinematics, states: lanes },
                    dt,
                );
                let outputs: Vec<LawOutput> = (0..real).map(|l| out.lane(l)).collect();
                assert_eq!(format!("{outputs:?}"), format!("{scalar:?}"));
                assert_eq!(format!("{states:?}"), format!("{scalar_states:?}"));
                for ((out, old), new) in scalar.iter().zip(&before).zip(&scalar_states) {
                    let yielded = new.bond == BondStatus::Intact && new.rest_overlap_m != old.rest_overlap_m;
                    seen.insert(match (out.alive, out.broke) {
                        (_, Some(BreakMode::Tensile)) => "tensile break",
                        (_, Some(BreakMode::Shear)) => "shear break",
                        (false, None) => "ended",
                        (true, None) if yielded => "yielded in tension",
                        (true, None) if out.shear_force_n > 0.0 => "loaded",
                        (true, None) => "unloaded",
                    });
                }
            }
        }
        // The random contacts reach every branch of the law.
        assert_eq!(seen.len(), 6, "outcomes seen: {seen:?}");
    }
}
