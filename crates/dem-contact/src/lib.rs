//! # dem-contact
//!
//! Contact detection and contact laws for spherical particles, usable on its
//! own: every function here takes plain slices of positions and radii, and
//! no type from `dem-core` appears in its API.
//!
//! * [`broad_phase`]: candidate pairs within a skin distance (a uniform cell
//!   grid, or parry3d's BVH with the `parry` feature), rebuilt only when a
//!   particle has moved more than half the skin.
//! * [`store`]: the contact states of the candidate pairs, kept across
//!   broad-phase rebuilds ([`ContactStore`]), bonds beyond the skin
//!   included.
//! * [`geometry`]: sphere–sphere, sphere–plane and sphere–cylinder (inside)
//!   overlap, normal and contact point, and the relative motion at the
//!   contact.
//! * [`law`]: the [`law::ContactLaw`] trait, the cohesive-frictional law of
//!   YADE's `CohFrictMat` ([`law::CohesiveFrictional`]) and the Potyondy &
//!   Cundall (2004) parallel bond ([`law::ParallelBond`]), which is built on
//!   the trait alone.
//! * [`mechanics`]: the reduced mass of a pair and the torques of a
//!   contact's force and couple on its two bodies.
//! * [`lanes`]: arithmetic written once for one contact or four side by
//!   side (SIMD), with the same bits; the cohesive-frictional law and the
//!   sphere-pair kinematics are written with it.
//!
//! All quantities are SI (m, kg, s, N, Pa). The contact normal of a pair
//! (1, 2) points from body 1 to body 2; a positive overlap means the bodies
//! interpenetrate; the force a law returns acts on body 1, and body 2 gets
//! its opposite.
//!
//! # Using it alone
//!
//! Depend on the crate by path or git (it inherits nothing from the
//! workspace), e.g. `dem-contact = { path = "../dem/crates/dem-contact" }`.
//! Cargo features:
//!
//! * `parry` (default): the `parry_bvh` broad phase
//!   (`broad_phase::ParryBvh`, `BroadPhaseKind::ParryBvh`) on parry3d-f64.
//!   With `default-features = false` parry3d is not compiled; code naming
//!   `ParryBvh` does not compile, and parsing the name "parry_bvh" gives
//!   [`broad_phase::ParseBroadPhaseKindError::FeatureDisabled`], naming the
//!   feature. The default broad phase, [`broad_phase::CellGrid`], is always
//!   there.
//!
//! One step of a simulation on plain arrays: find the candidates (when the
//! [`broad_phase::SkinTracker`] says so) and merge them into the
//! [`ContactStore`]; for each stored pair that touches or holds a state,
//! form the [`ContactKinematics`], create the state on first touch
//! ([`ContactLaw::new_contact`]), run [`ContactLaw::compute`], clear the
//! state when the output is no longer `alive`, and add the force and
//! [`mechanics::contact_torques`] to the two bodies; then integrate.
//! `examples/standalone.rs` does this for a head-on impact and checks the
//! contact duration and restitution against the analytic ones
//! (`cargo run --release --example standalone`).
//!
//! Two touching spheres, from the broad phase to the force:
//!
//! ```
//! use dem_contact::broad_phase::{BroadPhase, CellGrid};
//! use dem_contact::geometry::{sphere_sphere, BodyMotion};
//! use dem_contact::law::CohesiveFrictional;
//! use dem_contact::mechanics::reduced_mass_kg;
//! use dem_contact::{ContactKinematics, ContactLaw, ContactStore, Material, PairInfo, Vec3};
//!
//! // Glass spheres of radius 1 mm: two overlapping by 1 µm, one far away.
//! let (r, delta) = (1e-3, 1e-6);
//! let positions = [Vec3::zeros(), Vec3::new(2.0 * r - delta, 0.0, 0.0), Vec3::new(1.0, 0.0, 0.0)];
//! let radii = [r; 3];
//! let mut candidates = Vec::new();
//! CellGrid::new().find_pairs(&positions, &radii, &[true; 3], 0.1 * r, &mut candidates);
//! assert_eq!(candidates, [[0, 1]]);
//!
//! let law = CohesiveFrictional::default();
//! let mut store = ContactStore::new();
//! store.rebuild(&candidates, &law);
//!
//! let glass = Material::frictional("glass", 2500.0, 1e7, 0.3, 0.5);
//! let mass_kg = 2500.0 * 4.0 / 3.0 * std::f64::consts::PI * r * r * r;
//! let info = PairInfo {
//!     material_1: &glass,
//!     material_2: &glass,
//!     radius_1_m: r,
//!     radius_2_m: r,
//!     reduced_mass_kg: reduced_mass_kg(mass_kg, mass_kg),
//!     with_wall: false,
//! };
//! let (pairs, states) = store.slots_mut();
//! for (&[i, j], state) in pairs.iter().zip(states.iter_mut()) {
//!     let (x1, x2) = (positions[i as usize], positions[j as usize]);
//!     let geometry = sphere_sphere(&x1, r, &x2, r).expect("distinct centres");
//!     let kin = ContactKinematics::new(geometry, &BodyMotion::at_rest(x1), &BodyMotion::at_rest(x2));
//!     let state = state.get_or_insert_with(|| law.new_contact(&info, &kin));
//!     let out = law.compute(&info, &kin, state, 1e-7);
//!     // Equal spheres: kn = E·R = 1e4 N/m, so Fn = kn·δ = 0.01 N.
//!     assert!((out.normal_force_n - 0.01).abs() < 1e-12);
//!     assert!(out.alive);
//! }
//! ```

#![warn(missing_docs)]

pub mod broad_phase;
pub mod geometry;
pub mod lanes;
pub mod law;
pub mod material;
pub mod math;
pub mod mechanics;
#[cfg(feature = "parry")]
mod parry_bridge;
pub mod store;

pub use geometry::{ContactGeometry, ContactKinematics, RelativeVelocity};
pub use law::{BreakMode, ContactLanes, ContactLaw, LawOutput, LawOutputLanes, PairBodies, PairInfo};
pub use material::Material;
pub use math::Vec3;
pub use store::ContactStore;
