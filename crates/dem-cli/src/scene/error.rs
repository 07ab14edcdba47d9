//! The one error type of scene loading and validation.

use std::fmt;
use std::path::PathBuf;

/// What went wrong with a scene; `Display` gives one line naming the file
/// (and line when known), the field path and the offending value.
#[derive(Debug, thiserror::Error)]
pub enum SceneError {
    /// A file could not be read.
    #[error("{}: cannot read: {source}", path.display())]
    Io {
        /// The file.
        path: PathBuf,
        /// The I/O error.
        #[source]
        source: std::io::Error,
    },
    /// TOML syntax, a wrong type, a missing or unknown key (reported by the
    /// TOML parser / serde).
    #[error("{}{}", Place(file, *line, *column), TomlText { path, value, message })]
    Toml {
        /// The scene file.
        file: String,
        /// 1-based line, when known.
        line: Option<usize>,
        /// 1-based column (characters), when known.
        column: Option<usize>,
        /// Key path like `particles[0].radius`, when found.
        path: Option<String>,
        /// The source text of the offending value, when the error is on a value.
        value: Option<String>,
        /// The parser's message (for an unknown key, reworded to name the table).
        message: String,
    },
    /// A value that parses but is not allowed.
    #[error("{}: {field}{}: {reason}", Place(file, *line, None), Value(value))]
    Invalid {
        /// The file (or a CSV row like `cloud.csv line 7` for CSV particles).
        file: String,
        /// 1-based line in `file`, when known.
        line: Option<usize>,
        /// Field path like `particles[1].radius`.
        field: String,
        /// The offending value as written (`None` for a missing value).
        value: Option<String>,
        /// Why it is refused.
        reason: String,
    },
    /// A problem in the particle CSV file.
    #[error("{}{}: {reason}", Place(file, *line, None), CsvCell(column, value))]
    Csv {
        /// The CSV file.
        file: String,
        /// 1-based line, when the problem is on one line.
        line: Option<usize>,
        /// Column name (from the header), when the problem is in one cell.
        column: Option<String>,
        /// The cell's text.
        value: Option<String>,
        /// Why it is refused.
        reason: String,
    },
    /// Particles overlap, there is no `[cementation]` and
    /// `simulation.accept_initial_overlaps` is not set.
    #[error(
        "{file}: {first} and {second} overlap by {overlap:.4e} m (centre distance {distance:.6e} m < \
         r1 + r2 = {radii_sum:.6e} m); {count} pair(s) overlap in all, the largest by {:.3} % of the smaller \
         radius, and there is no [cementation] section: move them apart, add [cementation] to bond touching \
         particles, or set accept_initial_overlaps = true under [simulation] to start from them (e.g. a \
         packing made by dem pack)", 100.0 * max_rel
    )]
    Overlap {
        /// The scene file.
        file: String,
        /// The first particle, e.g. `particles[3]`, `cloud.csv line 7`, `clumps[1].members[0]`.
        first: String,
        /// The second particle.
        second: String,
        /// Centre distance, m.
        distance: f64,
        /// Sum of the radii, m.
        radii_sum: f64,
        /// radii_sum − distance, m.
        overlap: f64,
        /// Number of overlapping pairs.
        count: usize,
        /// Largest overlap over the smaller radius of its pair.
        max_rel: f64,
    },
}

impl SceneError {
    /// An [`SceneError::Invalid`] without line.
    pub(crate) fn invalid(
        file: &str,
        field: impl Into<String>,
        value: Option<String>,
        reason: impl Into<String>,
    ) -> Self {
        SceneError::Invalid { file: file.to_string(), line: None, field: field.into(), value, reason: reason.into() }
    }

    /// A [`SceneError::Csv`].
    pub(crate) fn csv(
        file: &str,
        line: Option<usize>,
        column: Option<&str>,
        value: Option<&str>,
        reason: impl Into<String>,
    ) -> Self {
        SceneError::Csv {
            file: file.to_string(),
            line,
            column: column.map(str::to_string),
            value: value.map(str::to_string),
            reason: reason.into(),
        }
    }
}

struct Place<'a>(&'a str, Option<usize>, Option<usize>);

impl fmt::Display for Place<'_> {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}", self.0)?;
        match (self.1, self.2) {
            (Some(l), Some(c)) => write!(f, " line {l}, column {c}"),
            (Some(l), None) => write!(f, " line {l}"),
            _ => Ok(()),
        }
    }
}

struct TomlText<'a> {
    path: &'a Option<String>,
    value: &'a Option<String>,
    message: &'a str,
}

impl fmt::Display for TomlText<'_> {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, ": ")?;
        if let Some(p) = self.path {
            write!(f, "{p}")?;
            if let Some(v) = self.value {
                write!(f, " = {v}")?;
            }
            write!(f, ": ")?;
        }
        write!(f, "{}", self.message)
    }
}

struct Value<'a>(&'a Option<String>);

impl fmt::Display for Value<'_> {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self.0 {
            Some(v) => write!(f, " = {v}"),
            None => Ok(()),
        }
    }
}

struct CsvCell<'a>(&'a Option<String>, &'a Option<String>);

impl fmt::Display for CsvCell<'_> {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        if let Some(c) = self.0 {
            write!(f, ", column {c}")?;
            if let Some(v) = self.1 {
                write!(f, " = {v}")?;
            }
        }
        Ok(())
    }
}
