//! The one error type of the CLI: every failure becomes one clear message.

use thiserror::Error;

/// What can stop a `dem` command.
#[derive(Debug, Error)]
pub enum CliError {
    /// The scene file is invalid (boxed: scene errors carry much text).
    #[error("{0}")]
    Scene(Box<crate::scene::SceneError>),
    /// The engine refused something.
    #[error("{0}")]
    Core(#[from] dem_core::CoreError),
    /// Writing results failed.
    #[error("{0}")]
    Output(#[from] dem_core::output::OutputError),
    /// The run blew up; its outputs up to then are kept, marked as failed.
    #[error("{0}; the outputs up to this point are kept and marked as from a failed run")]
    BlowUp(Box<dem_core::health::BlowUp>),
    /// A case stopped on `--stop-after-steps`, leaving this checkpoint (not a failure).
    #[error("stopped on request; the run continues with --resume from {}", .0.display())]
    Interrupted(std::path::PathBuf),
    /// A run on several ranks failed in its transport or its decomposition
    /// (the ranks are ended at once, see [`crate::ranks::abort`]).
    #[error("{0}")]
    Ranks(String),
    /// A rank other than 0 was released by rank 0, which reports the run;
    /// the exit code it gave.
    #[error("released by rank 0 with exit code {0}")]
    Released(u8),
    /// Anything else, already worded for the user.
    #[error("{0}")]
    Message(String),
}

impl From<crate::scene::SceneError> for CliError {
    fn from(e: crate::scene::SceneError) -> Self {
        CliError::Scene(Box::new(e))
    }
}
