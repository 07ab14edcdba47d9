//! The `dem` command as a library: the scene-file runner and the pieces the
//! validation cases share (CLI definitions, progress, checkpointed runner,
//! output folders and provenance).

#![warn(missing_docs)]

pub mod app;
pub mod bench;
pub mod budget;
pub mod build;
pub mod calibrate;
pub mod cases;
pub mod cli;
pub mod error;
pub mod law_choice;
pub mod laws;
#[cfg(feature = "mpi")]
pub mod mpi_comm;
#[cfg(feature = "mpi")]
pub mod mpi_selftest;
pub mod pack;
pub mod progress;
pub mod provenance;
pub mod ranks;
pub mod renamed_keys;
pub mod report;
pub mod run_folder;
pub mod run_loop;
pub mod runner;
pub mod scene;
mod toml_place;

pub use app::Dem;
