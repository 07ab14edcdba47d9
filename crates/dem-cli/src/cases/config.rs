//! Loading and printing case configs (TOML, every key optional, defaults
//! from `cases.md`).

use crate::error::CliError;
use serde::{de::DeserializeOwned, Serialize};
use std::path::Path;

/// Reads a config file over the defaults: keys in the file replace those of
/// `T::default()`, the rest keep their defaults. Unknown keys are refused.
pub fn load<T: Serialize + DeserializeOwned + Default>(path: Option<&Path>) -> Result<T, CliError> {
    load_over(T::default(), path)
}

/// Reads a config file over `base` (e.g. a preset): keys in the file replace
/// those of `base`. Unknown keys are refused, naming the file and the key.
pub fn load_over<T: Serialize + DeserializeOwned>(base: T, path: Option<&Path>) -> Result<T, CliError> {
    let Some(path) = path else { return Ok(base) };
    let text = std::fs::read_to_string(path).map_err(|e| CliError::Message(format!("{}: {e}", path.display())))?;
    let file: toml::Table = toml::from_str(&text).map_err(|e| {
        let place = e
            .span()
            .map(|s| format!(" line {}", text[..s.start.min(text.len())].matches('\n').count() + 1))
            .unwrap_or_default();
        CliError::Message(format!("{}{place}: {}", path.display(), e.message()))
    })?;
    let mut merged = toml::Table::try_from(&base).map_err(|e| CliError::Message(format!("config: {e}")))?;
    merge(&mut merged, file);
    merged.try_into().map_err(|e: toml::de::Error| CliError::Message(format!("{}: {}", path.display(), e.message())))
}

/// Deep merge: tables are merged key by key, anything else replaces.
fn merge(into: &mut toml::Table, from: toml::Table) {
    for (key, value) in from {
        match (into.get_mut(&key), value) {
            (Some(toml::Value::Table(a)), toml::Value::Table(b)) => merge(a, b),
            (_, value) => {
                into.insert(key, value);
            }
        }
    }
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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::cases::repose::ReposeConfig;

    fn write(name: &str, text: &str) -> std::path::PathBuf {
        let path = std::env::temp_dir().join(format!("dem-config-test-{}-{name}.toml", std::process::id()));
        std::fs::write(&path, text).unwrap();
        path
    }

    #[test]
    fn a_partial_file_changes_only_its_keys() {
        let path = write("partial", "[pan]\nthickness_m = 0.04\n");
        let cfg: ReposeConfig = load(Some(&path)).unwrap();
        let mut expected = ReposeConfig::default();
        expected.pan.thickness_m = 0.04;
        assert_eq!(cfg, expected);
    }

    #[test]
    fn unknown_keys_and_bad_values_name_the_file_and_key() {
        let path = write("typo", "[pan]\nthicknes_m = 0.04\n");
        let e = load::<ReposeConfig>(Some(&path)).unwrap_err().to_string();
        assert!(e.contains("typo.toml") && e.contains("thicknes_m"), "{e}");
        let path = write("syntax", "seed = \n");
        let e = load::<ReposeConfig>(Some(&path)).unwrap_err().to_string();
        assert!(e.contains("syntax.toml line 1"), "{e}");
    }
}
