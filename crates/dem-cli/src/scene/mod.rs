//! The declarative scene file of `dem run SCENE.toml --out DIR`: schema,
//! defaults, loading and validation (user documentation: `docs/scene.md`).
//!
//! [`load_scene`] reads the TOML file, loads `particles_csv` (relative to the
//! scene file's directory), fills in every default and validates the result
//! into a [`Scene`]; [`Scene::validate`] repeats the checks on scenes built
//! in code. Errors ([`SceneError`]) print as one line naming the file (and
//! line), the field path and the offending value.

// Errors are rare and carry text; their size does not matter.
#![allow(clippy::result_large_err)]

mod error;
mod load;
mod particles_csv;
mod placement;
mod raw;
mod sample;
mod schema;
mod validate;

#[cfg(test)]
mod tests;

pub use error::SceneError;
pub use load::{load_scene, parse_scene_str};
pub use schema::{
    Cementation, ClumpMember, ClumpSpec, Domain, Material, Output, ParticleSpec, PlaneBounds, SampleSpec, Scene,
    Simulation, Stop, WallGeometry, WallSpec,
};
