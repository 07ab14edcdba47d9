//! Loading and printing case configs (TOML, every key optional, defaults
//! from `cases.md`).

use crate::error::CliError;
use crate::toml_place::{find_span, line_column, locate_in_table, parse_path, path_string, span_of_path};
use serde::{de::DeserializeOwned, Serialize};
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::sync::{Mutex, PoisonError};

/// Reads a config file over the defaults: keys in the file replace those of
/// `T::default()`, the rest keep their defaults. Unknown keys are refused.
pub fn load<T: Serialize + DeserializeOwned + Default>(path: Option<&Path>) -> Result<T, CliError> {
    load_over(T::default(), path)
}

/// Reads a config file over `base` (e.g. a preset): keys in the file replace
/// those of `base`. Unknown keys and values of the wrong type are refused,
/// naming the file, the line and column, and the key.
pub fn load_over<T: Serialize + DeserializeOwned>(base: T, path: Option<&Path>) -> Result<T, CliError> {
    let Some(path) = path else { return Ok(base) };
    let (text, file) = read_table(path)?;
    let mut merged = toml::Table::try_from(&base).map_err(|e| CliError::Message(format!("config: {e}")))?;
    merge(&mut merged, file);
    // Read back from text, so that an error carries a span: its key path in
    // the merged text is then found in the user's file.
    let merged_text = toml::to_string(&merged).map_err(|e| CliError::Message(format!("config: {e}")))?;
    toml::from_str(&merged_text).map_err(|e: toml::de::Error| {
        let message = e.message().trim();
        let key_path = e.span().and_then(|s| key_path_at(&merged_text, s.start));
        let Some(key_path) = key_path else {
            return CliError::Message(format!("{}: {message}", path.display()));
        };
        let place = place_of(&text, &key_path).unwrap_or_default();
        let renamed = match message.strip_prefix("unknown field `").and_then(|r| r.split_once('`')) {
            Some((name, _)) => crate::renamed_keys::hint(name),
            None => String::new(),
        };
        CliError::Message(format!("{}{place}: {key_path}: {message}{renamed}", path.display()))
    })
}

/// The text of the config file at `path`. A file that is not a regular
/// one, such as the pipe of `--config <(...)`, gives its text only once:
/// the text is kept for the process's later reads of that path (the
/// config is read more than once: for its preset, its keys, the lines of
/// its errors).
pub fn config_text(path: &Path) -> Result<String, CliError> {
    static READ_ONCE: Mutex<BTreeMap<PathBuf, String>> = Mutex::new(BTreeMap::new());
    let regular = std::fs::metadata(path).is_ok_and(|m| m.is_file());
    let mut kept = READ_ONCE.lock().unwrap_or_else(PoisonError::into_inner);
    if let Some(text) = kept.get(path).filter(|_| !regular) {
        return Ok(text.clone());
    }
    let text = std::fs::read_to_string(path).map_err(|e| CliError::Message(format!("{}: {e}", path.display())))?;
    if !regular {
        kept.insert(path.to_path_buf(), text.clone());
    }
    Ok(text)
}

/// The text of the config file at `path` and its keys as a table; a file
/// that is not TOML is refused naming the file, the line and column.
pub fn read_table(path: &Path) -> Result<(String, toml::Table), CliError> {
    let text = config_text(path)?;
    let table = toml::from_str(&text).map_err(|e| {
        let place = e.span().map(|s| line_and_column(&text, s.start)).unwrap_or_default();
        CliError::Message(format!("{}{place}: {}", path.display(), e.message().trim()))
    })?;
    Ok((text, table))
}

/// Points an error of a config's checks (`config: material.young_pa = -3.0:
/// ...`) at the line of that key in the config file, when the file sets it.
pub fn at_line(error: CliError, path: Option<&Path>) -> CliError {
    let (CliError::Message(message), Some(path)) = (&error, path) else { return error };
    let Some(rest) = message.strip_prefix("config: ") else { return error };
    let key_path = rest.split([' ', ':']).next().unwrap_or_default();
    let Ok(text) = config_text(path) else { return error };
    let Ok(doc) = toml::de::DeTable::parse(&text) else { return error };
    match find_span(doc.get_ref(), &parse_path(key_path)) {
        Some(span) => CliError::Message(format!("{}{}: {rest}", path.display(), line_and_column(&text, span.start))),
        None => error,
    }
}

/// " line L, column C" of byte offset `pos`.
fn line_and_column(text: &str, pos: usize) -> String {
    let (line, column) = line_column(text, pos);
    format!(" line {line}, column {column}")
}

/// The key path of the item at byte offset `pos` of `text`.
fn key_path_at(text: &str, pos: usize) -> Option<String> {
    let doc = toml::de::DeTable::parse(text).ok()?;
    let mut segs = Vec::new();
    locate_in_table(doc.get_ref(), pos, &mut segs);
    (!segs.is_empty()).then(|| path_string(&segs))
}

/// " line L, column C" of `key_path` (or its deepest existing parent) in `text`.
fn place_of(text: &str, key_path: &str) -> Option<String> {
    let doc = toml::de::DeTable::parse(text).ok()?;
    span_of_path(doc.get_ref(), key_path).map(|span| line_and_column(text, span.start))
}

/// Deep merge: tables are merged key by key, anything else replaces. A
/// table of one variant (one key whose value is a table, as an enum such as
/// `[psd.Mono]` is written) is replaced by another variant in the file
/// (`[psd.Uniform]`) instead of merged into two.
fn merge(into: &mut toml::Table, from: toml::Table) {
    for (key, value) in from {
        match (into.get_mut(&key), value) {
            (Some(toml::Value::Table(a)), toml::Value::Table(b)) if !is_other_variant(a, &b) => merge(a, b),
            (_, value) => {
                into.insert(key, value);
            }
        }
    }
}

/// `base` and `file` each hold one key, a table, and not the same key.
fn is_other_variant(base: &toml::Table, file: &toml::Table) -> bool {
    let variant = |t: &toml::Table| match t.iter().next() {
        Some((name, toml::Value::Table(_))) if t.len() == 1 => Some(name.clone()),
        _ => None,
    };
    matches!((variant(base), variant(file)), (Some(a), Some(b)) if a != b)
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

/// Refuses a negative or non-finite value, naming the key.
pub fn non_negative(key: &str, value: f64) -> Result<(), CliError> {
    if value.is_finite() && value >= 0.0 {
        Ok(())
    } else {
        Err(CliError::Message(format!("config: {key} = {value}: must be a finite number ≥ 0")))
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

    /// A config file in the temporary folder, removed when dropped.
    struct TempConfig(std::path::PathBuf);

    impl std::ops::Deref for TempConfig {
        type Target = std::path::Path;
        fn deref(&self) -> &std::path::Path {
            &self.0
        }
    }

    impl Drop for TempConfig {
        fn drop(&mut self) {
            let _ = std::fs::remove_file(&self.0);
        }
    }

    fn write(name: &str, text: &str) -> TempConfig {
        let path = std::env::temp_dir().join(format!("dem-config-test-{}-{name}.toml", std::process::id()));
        std::fs::write(&path, text).unwrap();
        TempConfig(path)
    }

    #[test]
    fn a_partial_file_changes_only_its_keys() {
        let path = write("partial", "[pan]\nthickness_m = 0.04\n");
        let cfg: ReposeConfig = load(Some(&*path)).unwrap();
        let mut expected = ReposeConfig::default();
        expected.pan.thickness_m = 0.04;
        assert_eq!(cfg, expected);
    }

    #[test]
    fn another_size_distribution_replaces_the_presets() {
        use crate::cases::ucs::{UcsConfig, UcsPreset};
        use dem_packing::psd::Psd;
        let path = write("psd", "[psd.Uniform]\nd_min_m = 8e-5\nd_max_m = 1.2e-4\n");
        let cfg = load_over(UcsConfig::preset(UcsPreset::Jawad), Some(&*path)).unwrap();
        assert_eq!(cfg.psd, Psd::Uniform { d_min_m: 8e-5, d_max_m: 1.2e-4 });
        let path = write("psd-same", "[psd.Mono]\ndiameter_m = 2e-4\n");
        let cfg = load_over(UcsConfig::preset(UcsPreset::Jawad), Some(&*path)).unwrap();
        assert_eq!(cfg.psd, Psd::Mono { diameter_m: 2e-4 });
    }

    #[test]
    fn unknown_keys_and_bad_values_name_the_file_and_key() {
        let path = write("typo", "[pan]\nthicknes_m = 0.04\n");
        let e = load::<ReposeConfig>(Some(&*path)).unwrap_err().to_string();
        assert!(e.contains("typo.toml") && e.contains("thicknes_m"), "{e}");
        let path = write("syntax", "seed = \n");
        let e = load::<ReposeConfig>(Some(&*path)).unwrap_err().to_string();
        assert!(e.contains("syntax.toml line 1, column 8"), "{e}");
        let path = write("type", "seed = 1\n[material]\nyoung_pa = \"soft\"\n");
        let e = load::<ReposeConfig>(Some(&*path)).unwrap_err().to_string();
        assert!(e.contains("type.toml line 3, column 1: material.young_pa: invalid type"), "{e}");
        let path = write("renamed", "[material]\n\npoisson = 0.3\n");
        let e = load::<ReposeConfig>(Some(&*path)).unwrap_err().to_string();
        assert!(e.contains("renamed.toml line 3, column 1") && e.contains("now called stiffness_ratio"), "{e}");
    }

    #[test]
    fn a_failed_check_points_at_the_line_that_set_the_value() {
        let path = write("check", "seed = 1\n[material]\nyoung_pa = -3.0\n");
        let cfg: ReposeConfig = load(Some(&*path)).unwrap();
        let e = at_line(crate::cases::setup::check_material(&cfg.material).unwrap_err(), Some(&*path)).to_string();
        assert!(e.contains("check.toml line 3, column 1: material.young_pa = -3.0: must be a positive number"), "{e}");
    }
}
