//! Errors of the engine.

use thiserror::Error;

/// Anything that can go wrong when a world is built, stepped or saved.
#[derive(Debug, Error)]
pub enum CoreError {
    /// A value given to the world builder is out of range; `field` names it.
    #[error("{field} = {value}: {reason}")]
    InvalidInput {
        /// What was being set, e.g. `sphere 3 radius`.
        field: String,
        /// The offending value, as text.
        value: String,
        /// Why it is refused.
        reason: String,
    },
    /// A clump's members do not make a valid rigid body.
    #[error("clump {index}: {source}")]
    Clump {
        /// Index of the clump in the order of creation.
        index: usize,
        /// What was wrong.
        source: crate::clump::mass_properties::MassPropertiesError,
    },
    /// A checkpoint was refused: damaged, or not one this run can continue.
    #[error("{path}: checkpoint refused: {source}")]
    Checkpoint {
        /// The checkpoint file.
        path: String,
        /// Which check failed.
        source: crate::checkpoint::CheckpointError,
    },
    /// Writing an output file failed (see [`crate::output`]).
    #[error(transparent)]
    Output(#[from] crate::output::OutputError),
    /// Reading or writing a file failed.
    #[error("{path}: {message}")]
    Io {
        /// The file.
        path: String,
        /// What failed.
        message: String,
    },
}

impl CoreError {
    /// Shorthand for [`CoreError::InvalidInput`].
    pub fn invalid(field: impl Into<String>, value: impl std::fmt::Display, reason: impl Into<String>) -> Self {
        CoreError::InvalidInput { field: field.into(), value: value.to_string(), reason: reason.into() }
    }
}
