//! Contact laws and the trait through which a new one plugs in.
//!
//! A law sees one contact at a time: the two materials and radii
//! ([`PairInfo`]), the geometry and relative motion ([`ContactKinematics`]),
//! and its own persistent state (`ContactLaw::State`: springs, bond). It
//! returns the force and couple on body 1 ([`LawOutput`]); the engine applies
//! the opposite to body 2, sums forces on bodies, and records bond breaks.
//! Nothing else in the engine depends on which law is used.
//!
//! The engine hands the touching contacts over four at a time
//! ([`ContactLaw::compute_lanes`]); a new law needs only `compute`, and may
//! later override `compute_lanes` with a SIMD version written over
//! [`crate::lanes::Real`], as [`CohesiveFrictional`] does.

pub mod calcite_bond;
pub mod cohesive_frictional;
pub mod delegate;
pub mod named;
pub mod parallel_bond;

pub use calcite_bond::{Bridge, CalciteBond, CalciteBondState};
pub use cohesive_frictional::{BondStatus, CohesiveFrictional, CohesiveState, CohesiveStiffness};
pub use named::{InvalidLawParameter, Mix, NamedLaw, PerMaterial};
pub use parallel_bond::{ParallelBond, ParallelBondParameters, ParallelBondState};

use crate::geometry::{ContactKinematics, KinematicsOf};
use crate::lanes::{lanes_array, Lanes, LANES, V3};
use crate::material::Material;
use crate::math::Vec3;
use arrayvec::ArrayVec;
use serde::{de::DeserializeOwned, Deserialize, Serialize};

/// The two bodies of a contact, as the law needs them.
#[derive(Clone, Copy, Debug)]
pub struct PairInfo<'a> {
    /// Material of body 1 (always a sphere).
    pub material_1: &'a Material,
    /// Material of body 2 (a sphere or a wall).
    pub material_2: &'a Material,
    /// Radius of sphere 1, m.
    pub radius_1_m: f64,
    /// Radius of sphere 2, m; for a wall, equal to `radius_1_m` (YADE's convention).
    pub radius_2_m: f64,
    /// Reduced mass m1·m2/(m1+m2) of the two bodies, kg (m1 against a wall);
    /// used only to set dashpots from a restitution coefficient.
    pub reduced_mass_kg: f64,
    /// Body 2 is a wall.
    pub with_wall: bool,
}

impl PairInfo<'_> {
    /// min(R1, R2), m.
    #[inline]
    pub fn min_radius_m(&self) -> f64 {
        self.radius_1_m.min(self.radius_2_m)
    }
}

/// Who the two bodies of a contact are, and the user data they carry: what
/// [`ContactLaw::new_contact_between`] and [`ContactLaw::bond_between`] see
/// besides the [`PairInfo`]. Built only when a contact forms or is bonded,
/// never in the step's hot loop.
#[derive(Clone, Copy, Debug)]
pub struct PairBodies<'a> {
    /// The user-facing id of sphere 1 (the particles file's `id`).
    pub id_1: u64,
    /// The id of sphere 2, or the index of the wall (see [`PairInfo::with_wall`]).
    pub id_2: u64,
    /// Names of the user columns (extra numeric columns of a particles
    /// file, e.g. `calcite`), in the order of the value slices.
    pub column_names: &'a [String],
    /// Sphere 1's value of each user column (NaN: not given for this sphere).
    pub values_1: &'a [f64],
    /// Sphere 2's value of each user column; empty for a wall.
    pub values_2: &'a [f64],
}

impl PairBodies<'_> {
    /// No ids and no user columns (a pair outside any world).
    pub const NONE: PairBodies<'static> =
        PairBodies { id_1: 0, id_2: 0, column_names: &[], values_1: &[], values_2: &[] };

    /// The two bodies' values of the user column `name` (`None` for a column
    /// the world does not have; body 2's is `None` for a wall, and either is
    /// NaN where the sphere was given no value).
    pub fn column(&self, name: &str) -> Option<(f64, Option<f64>)> {
        let k = self.column_names.iter().position(|n| n == name)?;
        Some((self.values_1[k], self.values_2.get(k).copied()))
    }
}

/// How a bond failed.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub enum BreakMode {
    /// The normal (tensile) strength was exceeded.
    Tensile,
    /// The shear strength was exceeded.
    Shear,
}

impl BreakMode {
    /// Lower-case name used in output files ("tensile", "shear").
    pub fn as_str(self) -> &'static str {
        match self {
            BreakMode::Tensile => "tensile",
            BreakMode::Shear => "shear",
        }
    }
}

/// What a law returns for one contact and one step.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct LawOutput {
    /// Force on body 1, N (body 2 gets the opposite).
    pub force_on_1: Vec3,
    /// Pure couple on body 1 (rolling and twisting moments), N·m (body 2 gets the opposite).
    pub moment_on_1: Vec3,
    /// Normal force, N, positive in compression, negative in (bond) tension.
    pub normal_force_n: f64,
    /// Magnitude of the shear force, N.
    pub shear_force_n: f64,
    /// Set in the step the bond failed.
    pub broke: Option<BreakMode>,
    /// False when the contact has ended (separated and not bonded): the engine drops its state.
    pub alive: bool,
}

/// [`LANES`] contacts side by side, handed to [`ContactLaw::compute_lanes`].
/// Lanes past `states.len()` are padding: their pair and kinematics repeat
/// the last real lane's, and their outputs are not read.
pub struct ContactLanes<'a, 's, S> {
    /// The two bodies of each lane.
    pub pairs: [PairInfo<'a>; LANES],
    /// Geometry and relative motion of each lane this step.
    pub kinematics: &'a KinematicsOf<Lanes>,
    /// The state of each real lane, advanced in place.
    pub states: ArrayVec<&'s mut S, LANES>,
}

/// The outputs of the lanes of a [`ContactLanes`], side by side: lane `l`
/// holds what [`ContactLaw::compute`] returns for lane `l`.
#[derive(Clone, Copy, Debug)]
pub struct LawOutputLanes {
    /// Force on body 1, N.
    pub force_on_1: V3<Lanes>,
    /// Pure couple on body 1, N·m.
    pub moment_on_1: V3<Lanes>,
    /// Normal force, N (compression positive).
    pub normal_force_n: Lanes,
    /// Magnitude of the shear force, N.
    pub shear_force_n: Lanes,
    /// Set in the step the bond failed.
    pub broke: [Option<BreakMode>; LANES],
    /// False when the contact has ended.
    pub alive: [bool; LANES],
}

impl LawOutputLanes {
    /// Lane `l` holds `outputs[l]`.
    #[inline(always)]
    pub fn from_outputs(outputs: &[LawOutput; LANES]) -> Self {
        LawOutputLanes {
            force_on_1: V3::from_fn(|l| outputs[l].force_on_1),
            moment_on_1: V3::from_fn(|l| outputs[l].moment_on_1),
            normal_force_n: Lanes(lanes_array(|l| outputs[l].normal_force_n)),
            shear_force_n: Lanes(lanes_array(|l| outputs[l].shear_force_n)),
            broke: lanes_array(|l| outputs[l].broke),
            alive: lanes_array(|l| outputs[l].alive),
        }
    }

    /// The output of lane `l`.
    #[inline(always)]
    pub fn lane(&self, l: usize) -> LawOutput {
        LawOutput {
            force_on_1: self.force_on_1.lane(l),
            moment_on_1: self.moment_on_1.lane(l),
            normal_force_n: self.normal_force_n.0[l],
            shear_force_n: self.shear_force_n.0[l],
            broke: self.broke[l],
            alive: self.alive[l],
        }
    }
}

/// A contact law with persistent per-contact state.
///
/// Implement this to add a bond law: the engine creates a state with
/// [`ContactLaw::new_contact`] when two bodies first overlap, turns it into a
/// bond with [`ContactLaw::bond`] at cementation, advances it every step with
/// [`ContactLaw::compute`], and drops it when `compute` says the contact is no
/// longer alive. Bonded contacts stay alive across gaps for as long as the law
/// says so. The state is saved in checkpoints, hence the serde bounds.
pub trait ContactLaw: Send + Sync {
    /// Persistent state of one contact (springs, bond).
    type State: Clone + Send + Sync + std::fmt::Debug + Serialize + DeserializeOwned;

    /// State of a contact that has just formed.
    fn new_contact(&self, pair: &PairInfo, kinematics: &ContactKinematics) -> Self::State;

    /// Cement the contact. `stress_free`: the bond's rest state is the current
    /// geometry (otherwise it keeps the force the contact carries now).
    fn bond(&self, pair: &PairInfo, kinematics: &ContactKinematics, state: &mut Self::State, stress_free: bool);

    /// [`ContactLaw::new_contact`], seeing also who the bodies are and
    /// their user columns (the engine calls this). The default ignores them;
    /// a law whose state depends on per-particle data overrides it.
    fn new_contact_between(
        &self,
        pair: &PairInfo,
        _bodies: &PairBodies,
        kinematics: &ContactKinematics,
    ) -> Self::State {
        self.new_contact(pair, kinematics)
    }

    /// [`ContactLaw::bond`], seeing also who the bodies are and their user
    /// columns (the engine calls this), e.g. a bond whose strength follows
    /// the calcite of its two grains. The default ignores them.
    fn bond_between(
        &self,
        pair: &PairInfo,
        _bodies: &PairBodies,
        kinematics: &ContactKinematics,
        state: &mut Self::State,
        stress_free: bool,
    ) {
        self.bond(pair, kinematics, state, stress_free)
    }

    /// True while the contact holds an intact bond.
    fn is_bonded(&self, state: &Self::State) -> bool;

    /// True when a contact with this state must be kept even though the
    /// broad phase no longer lists its pair (the gap has grown wider than
    /// the skin): [`crate::store::ContactStore::rebuild`] keeps such pairs
    /// and drops the other unlisted ones. The default is
    /// [`ContactLaw::is_bonded`]: a bond holds across any gap until it
    /// breaks, while a contact without one has ended once the bodies are
    /// apart. A law whose contacts act at a distance without a bond
    /// overrides it.
    fn keeps_contact(&self, state: &Self::State) -> bool {
        self.is_bonded(state)
    }

    /// Sets the shear force the contact carries (on body 1, N, in the
    /// contact plane), e.g. one carried over from the packing the contact
    /// was made in; the law caps it at its own limit in the next step.
    /// Returns false, changing nothing, for a law that keeps no shear force
    /// (the default).
    fn set_shear_force(&self, _state: &mut Self::State, _force: Vec3) -> bool {
        false
    }

    /// Advance the contact by one time step `dt_s` and return the forces.
    fn compute(&self, pair: &PairInfo, kinematics: &ContactKinematics, state: &mut Self::State, dt_s: f64)
        -> LawOutput;

    /// [`ContactLaw::compute`] for each real lane of `contacts` (the engine
    /// calls this). A law may override it to treat the lanes at once (SIMD,
    /// see [`crate::lanes`]); each lane must get exactly what `compute` would
    /// give it.
    #[inline(always)]
    fn compute_lanes(&self, contacts: &mut ContactLanes<'_, '_, Self::State>, dt_s: f64) -> LawOutputLanes {
        let mut outputs = [LawOutput::default(); LANES];
        for (l, state) in contacts.states.iter_mut().enumerate() {
            outputs[l] = self.compute(&contacts.pairs[l], &contacts.kinematics.lane(l), state, dt_s);
        }
        LawOutputLanes::from_outputs(&outputs)
    }
}
