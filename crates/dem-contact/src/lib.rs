//! # dem-contact
//!
//! Contact detection and contact laws for spherical particles, usable on its
//! own: every function here takes plain slices of positions and radii, and
//! no type from `dem-core` appears in its API.
//!
//! * [`broad_phase`]: candidate pairs within a skin distance (a uniform cell
//!   grid, or parry3d's BVH with the `parry` feature), rebuilt only when a
//!   particle has moved more than half the skin.
//! * [`geometry`]: sphere–sphere, sphere–plane and sphere–cylinder (inside)
//!   overlap, normal and contact point, and the relative motion at the
//!   contact.
//! * [`lanes`]: arithmetic written once for one contact or four side by
//!   side (SIMD), with the same bits; the cohesive-frictional law and the
//!   sphere-pair kinematics are written with it.
//! * [`law`]: the [`law::ContactLaw`] trait, the cohesive-frictional law of
//!   YADE's `CohFrictMat` ([`law::CohesiveFrictional`]) and the Potyondy &
//!   Cundall (2004) parallel bond ([`law::ParallelBond`]), which is built on
//!   the trait alone.
//! * [`mechanics`]: the reduced mass of a pair and the torques of a
//!   contact's force and couple on its two bodies.
//!
//! All quantities are SI (m, kg, s, N, Pa). The contact normal of a pair
//! (1, 2) points from body 1 to body 2; a positive overlap means the bodies
//! interpenetrate; the force a law returns acts on body 1, and body 2 gets
//! its opposite.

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
pub use law::{BreakMode, ContactLanes, ContactLaw, LawOutput, LawOutputLanes, PairInfo};
pub use material::Material;
pub use math::Vec3;
pub use store::ContactStore;
