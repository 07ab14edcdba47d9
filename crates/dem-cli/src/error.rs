//! The one error type of the CLI: every failure becomes one clear message.

use thiserror::Error;

/// What can stop a `dem` command.
#[derive(Debug, Error)]
pub enum CliError {
    /// The scene file is invalid.
    #[error("{0}")]
    Scene(#[from] crate::scene::SceneError),
    /// The engine refused something.
    #[error("{0}")]
    Core(#[from] dem_core::CoreError),
    /// Writing results failed.
    #[error("{0}")]
    Output(#[from] dem_core::output::OutputError),
    /// Anything else, already worded for the user.
    #[error("{0}")]
    Message(String),
}
