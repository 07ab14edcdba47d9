//! The error type of the crate: every variant names the input that was wrong.

use thiserror::Error;

/// Errors of the analysis functions. Every variant names the offending input
/// (`what` / `name`) so that a caller can tell which argument to fix.
#[derive(Debug, Error, Clone, PartialEq)]
pub enum AnalysisError {
    /// An input slice was empty (or nothing was left after filtering).
    #[error("`{what}` is empty")]
    Empty {
        /// Which input was empty.
        what: &'static str,
    },
    /// Two inputs that must have the same length do not.
    #[error("`{what}` has length {got}, expected {expected}")]
    LengthMismatch {
        /// Which input has the wrong length.
        what: &'static str,
        /// The length it should have.
        expected: usize,
        /// The length it has.
        got: usize,
    },
    /// An input value is NaN or infinite.
    #[error("`{what}`[{index}] is not finite")]
    NonFinite {
        /// Which input holds the bad value.
        what: &'static str,
        /// Index of the first bad entry.
        index: usize,
    },
    /// A parameter (option) is out of its valid range.
    #[error("parameter `{name}` = {value} is invalid: {reason}")]
    InvalidParameter {
        /// Name of the parameter.
        name: &'static str,
        /// The value that was given.
        value: f64,
        /// What the valid range is.
        reason: &'static str,
    },
    /// An index (e.g. of a bonded pair) points outside the particle arrays.
    #[error("`{what}`[{entry}] refers to particle {index}, but there are only {len}")]
    IndexOutOfRange {
        /// Which input holds the bad index.
        what: &'static str,
        /// Position of the bad entry in that input.
        entry: usize,
        /// The bad index.
        index: usize,
        /// Number of particles.
        len: usize,
    },
    /// Not enough data points for a fit.
    #[error("too few points for `{what}`: need {needed}, got {got}")]
    TooFewPoints {
        /// Which fit or measurement.
        what: &'static str,
        /// Minimum number of points.
        needed: usize,
        /// Number available.
        got: usize,
    },
    /// The data are degenerate for the requested fit (e.g. all x equal).
    #[error("`{what}` is degenerate: {reason}")]
    Degenerate {
        /// Which fit or input.
        what: &'static str,
        /// Why.
        reason: String,
    },
    /// Writing a plot failed.
    #[error("plot `{path}` failed: {reason}")]
    Plot {
        /// Output file.
        path: String,
        /// Backend message.
        reason: String,
    },
}

/// Result alias of the crate.
pub type Result<T> = std::result::Result<T, AnalysisError>;

/// Checks that every value of `values` is finite.
pub(crate) fn check_finite(what: &'static str, values: &[f64]) -> Result<()> {
    match values.iter().position(|v| !v.is_finite()) {
        Some(index) => Err(AnalysisError::NonFinite { what, index }),
        None => Ok(()),
    }
}

/// Checks that every component of every point is finite.
pub(crate) fn check_finite3(what: &'static str, values: &[[f64; 3]]) -> Result<()> {
    match values.iter().position(|v| !(v[0].is_finite() && v[1].is_finite() && v[2].is_finite())) {
        Some(index) => Err(AnalysisError::NonFinite { what, index }),
        None => Ok(()),
    }
}

/// Checks that `got` equals `expected`.
pub(crate) fn check_len(what: &'static str, expected: usize, got: usize) -> Result<()> {
    if expected == got {
        Ok(())
    } else {
        Err(AnalysisError::LengthMismatch { what, expected, got })
    }
}

/// Checks that a parameter is finite and strictly positive.
pub(crate) fn check_positive(name: &'static str, value: f64) -> Result<()> {
    if value.is_finite() && value > 0.0 {
        Ok(())
    } else {
        Err(AnalysisError::InvalidParameter { name, value, reason: "must be finite and > 0" })
    }
}

/// Checks that `lo < hi` are fractions in [0, 1].
pub(crate) fn check_fraction_range(name_lo: &'static str, lo: f64, name_hi: &'static str, hi: f64) -> Result<()> {
    if !(lo.is_finite() && (0.0..1.0).contains(&lo)) {
        return Err(AnalysisError::InvalidParameter {
            name: name_lo,
            value: lo,
            reason: "must be in [0, 1) and below the upper fraction",
        });
    }
    if !(hi.is_finite() && hi > lo && hi <= 1.0) {
        return Err(AnalysisError::InvalidParameter {
            name: name_hi,
            value: hi,
            reason: "must be in (lower fraction, 1]",
        });
    }
    Ok(())
}
