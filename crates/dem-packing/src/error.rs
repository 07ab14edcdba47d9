//! Errors of sample preparation. Every message names the parameter and the
//! value concerned.

use thiserror::Error;

/// Anything that can go wrong while making a packing.
#[derive(Debug, Error)]
pub enum PackError {
    /// A parameter is out of range or malformed.
    #[error("{parameter} = {value}: {reason}")]
    Invalid {
        /// The parameter, e.g. `porosity` or `psd`.
        parameter: String,
        /// The offending value, as text.
        value: String,
        /// Why it is refused.
        reason: String,
    },
    /// The loose cloud could not be placed without overlaps.
    #[error(
        "cloud: only {placed} of {total} grains could be placed without overlap in the {container} \
         (cloud porosity {porosity:.4}); use fewer grains, a looser cloud or a larger container"
    )]
    CloudTooDense {
        /// Grains placed before giving up.
        placed: usize,
        /// Grains requested.
        total: usize,
        /// Porosity of the cloud that was attempted.
        porosity: f64,
        /// Description of the container.
        container: String,
    },
    /// The target porosity cannot be reached with physical overlaps.
    #[error(
        "porosity = {target:.4} cannot be reached: {detail}; the closest porosity reached is {closest:.4} \
         (mean overlap {:.2} % of R, limit {:.2} %)", 100.0 * closest_mean_overlap_rel, 100.0 * limit
    )]
    Unreachable {
        /// The porosity asked for.
        target: f64,
        /// The closest porosity reached with overlaps within the limit.
        closest: f64,
        /// Mean overlap (relative to the radius) at `closest`.
        closest_mean_overlap_rel: f64,
        /// The limit on the mean overlap, relative to the radius.
        limit: f64,
        /// What happened at the target.
        detail: String,
    },
    /// A simulation did not settle within its cap.
    #[error("{stage}: not stable after {steps} steps (unbalanced force {unbalanced:.4}, limit {limit}); {hint}")]
    NotStable {
        /// Which stage (densify, deposit).
        stage: String,
        /// Steps done.
        steps: u64,
        /// Unbalanced-force ratio reached.
        unbalanced: f64,
        /// The limit asked for.
        limit: f64,
        /// What to try.
        hint: String,
    },
    /// The grains lost their contact forces while settling after the growth:
    /// the target is looser than the jammed packing at this friction.
    #[error(
        "porosity = {target:.4} is looser than the jammed packing of these grains at friction {friction}: \
         after the growth their mean stress fell from {peak_pa:.3e} Pa to {now_pa:.3e} Pa in {steps} steps \
         without coming to rest (they float); {}, or pack to a lower porosity",
        if *friction == 0.0 {
            "grow them with friction (a frictional compaction, `dem pack --growth-friction 0.4`, or leave \
             --growth-friction out to let dem pack switch to it)"
        } else {
            "start the frictional compaction with more friction (--growth-friction)"
        }
    )]
    Floating {
        /// The porosity asked for.
        target: f64,
        /// Friction of the grains while settling.
        friction: f64,
        /// Highest mean stress of the grains in the settle, Pa.
        peak_pa: f64,
        /// Mean stress when the settle was given up, Pa.
        now_pa: f64,
        /// Steps done.
        steps: u64,
    },
    /// The engine refused something.
    #[error("engine: {0}")]
    Core(#[from] dem_core::CoreError),
    /// The ranks of a packing grown on several could not go on (one stopped,
    /// or the domain holds fewer ranks).
    #[error("ranks: {0}")]
    Ranks(String),
    /// Writing an output file failed.
    #[error("{0}")]
    Output(#[from] dem_core::output::OutputError),
    /// Reading or writing a file failed.
    #[error("{path}: {message}")]
    Io {
        /// The file.
        path: String,
        /// What failed.
        message: String,
    },
}

impl PackError {
    /// Shorthand for [`PackError::Invalid`].
    pub fn invalid(parameter: impl Into<String>, value: impl std::fmt::Display, reason: impl Into<String>) -> Self {
        PackError::Invalid { parameter: parameter.into(), value: value.to_string(), reason: reason.into() }
    }
}

impl From<dem_core::domain::DomainError> for PackError {
    fn from(e: dem_core::domain::DomainError) -> Self {
        PackError::Ranks(e.to_string())
    }
}

/// Result of this crate.
pub type Result<T> = std::result::Result<T, PackError>;
