//! Loading and printing case configs (TOML, every key optional, defaults
//! from `cases.md`).

use crate::error::CliError;
use serde::{de::DeserializeOwned, Serialize};
use std::path::Path;

/// Reads a config file, or the defaults without one. Unknown keys are refused.
pub fn load<T: DeserializeOwned + Default>(path: Option<&Path>) -> Result<T, CliError> {
    let Some(path) = path else { return Ok(T::default()) };
    let text = std::fs::read_to_string(path).map_err(|e| CliError::Message(format!("{}: {e}", path.display())))?;
    toml::from_str(&text).map_err(|e| {
        let place = e
            .span()
            .map(|s| {
                let line = text[..s.start.min(text.len())].matches('\n').count() + 1;
                format!(" line {line}")
            })
            .unwrap_or_default();
        CliError::Message(format!("{}{place}: {}", path.display(), e.message()))
    })
}

/// The config as TOML text.
pub fn to_toml<T: Serialize>(config: &T) -> Result<String, CliError> {
    toml::to_string_pretty(config).map_err(|e| CliError::Message(format!("cannot print config: {e}")))
}

/// Refuses a non-positive or non-finite value, naming the key.
pub fn positive(key: &str, value: f64) -> Result<(), CliError> {
    if value.is_finite() && value > 0.0 {
        Ok(())
    } else {
        Err(CliError::Message(format!("config: {key} = {value}: must be a positive number")))
    }
}

/// Refuses a value outside [lo, hi], naming the key.
pub fn within(key: &str, value: f64, lo: f64, hi: f64) -> Result<(), CliError> {
    if value.is_finite() && (lo..=hi).contains(&value) {
        Ok(())
    } else {
        Err(CliError::Message(format!("config: {key} = {value}: must be in [{lo}, {hi}]")))
    }
}
