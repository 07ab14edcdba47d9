//! # dem-core
//!
//! The DEM engine: particle storage ([`spheres`]), clumps ([`clump`]),
//! walls ([`wall`]), the step loop ([`World::step`]) with leapfrog
//! integration and Cundall damping ([`integrate`]), cementation, stop
//! criteria, measures, checkpoints and output writers, on top of the
//! contact detection and laws of `dem-contact`.
//!
//! ```
//! use dem_core::{World, Settings, spheres::Motion};
//! use dem_contact::{law::CohesiveFrictional, Material, Vec3};
//!
//! let mut world = World::new(CohesiveFrictional::default(), Settings::default());
//! let glass = world.add_material(Material::frictional("glass", 2500.0, 1e7, 0.3, 0.5)).unwrap();
//! world.add_sphere(Vec3::new(0.0, 0.0, 0.01), 0.001, glass, Vec3::zeros(), Vec3::zeros(), Motion::Free).unwrap();
//! world.set_time_step(0.5 * world.p_wave_time_step_s());
//! for _ in 0..100 { world.step(); }
//! assert!(world.spheres().velocity()[0].z < 0.0); // falling
//! ```

#![warn(missing_docs)]

pub mod cementation;
pub mod cementation_degree;
pub mod checkpoint;
pub mod clump;
pub mod contacts;
pub mod domain;
pub mod error;
pub mod events;
pub mod exact_sum;
pub mod health;
pub mod integrate;
pub mod measures;
pub mod ordering;
pub mod output;
pub mod record;
pub mod sample;
pub mod servo;
pub mod spheres;
pub mod step;
pub mod stop;
pub mod timing;
pub mod user_columns;
pub mod wall;
pub mod world;

pub use cementation_degree::CementationDegree;
pub use error::CoreError;
pub use events::{BondPartner, BreakEvent};
pub use servo::{Servo, ServoArea};
pub use stop::{StopCriteria, StopReason};
pub use wall::{Wall, WallShape};
pub use world::{Settings, World};
