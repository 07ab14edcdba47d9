//! What a calibration asks for: targets (`KEY=VALUE:TOL`, a figure of the
//! case's `summary.json`, the value it should have and the tolerance) and
//! parameters (`KEY=LOW:HIGH`, a numeric key of the case's config and its
//! range). Every one is checked against the case before any run starts.

use crate::cases::named::CaseName;
use crate::error::CliError;
use serde::{Deserialize, Serialize};

/// A figure the case should reproduce.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Target {
    /// Dotted path into the case's `summary.json`, e.g. `angle_of_repose_deg`.
    pub key: String,
    /// The value aimed at, in the key's units.
    pub value: f64,
    /// The tolerance, > 0, in the key's units: the target is met when the
    /// seeds' mean is within `value ± tolerance`.
    pub tolerance: f64,
}

/// A config key the calibration varies, within a range.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Parameter {
    /// Dotted path into the case's config, e.g. `material.rolling_friction`.
    pub key: String,
    /// Lower end of the range, in the key's units.
    pub low: f64,
    /// Upper end, > `low`.
    pub high: f64,
    /// True when the config holds an integer there (values are rounded).
    pub integer: bool,
}

impl Parameter {
    /// The value at `u` in [0, 1] along the range (rounded for an integer key).
    pub fn value_at(&self, u: f64) -> f64 {
        let v = self.low + u * (self.high - self.low);
        if self.integer {
            v.round()
        } else {
            v
        }
    }
}

/// Reads `--target KEY=VALUE:TOL`.
pub fn parse_target(text: &str) -> Result<Target, CliError> {
    let refuse = |why: &str| CliError::Message(format!("--target {text}: {why}"));
    let (key, rest) =
        text.split_once('=').ok_or_else(|| refuse("expected KEY=VALUE:TOL, e.g. angle_of_repose_deg=37:1"))?;
    let (value, tolerance) = rest
        .split_once(':')
        .ok_or_else(|| refuse("no tolerance: expected KEY=VALUE:TOL, e.g. angle_of_repose_deg=37:1"))?;
    let value = number(value).ok_or_else(|| refuse(&format!("the value {value:?} is not a finite number")))?;
    let tolerance =
        number(tolerance).ok_or_else(|| refuse(&format!("the tolerance {tolerance:?} is not a finite number")))?;
    if tolerance <= 0.0 {
        return Err(refuse(&format!("tolerance {tolerance} must be > 0")));
    }
    Ok(Target { key: key.trim().to_string(), value, tolerance })
}

/// Reads `--param KEY=LOW:HIGH` (the key's kind is set by [`check`]).
pub fn parse_parameter(text: &str) -> Result<Parameter, CliError> {
    let refuse = |why: &str| CliError::Message(format!("--param {text}: {why}"));
    let (key, range) =
        text.split_once('=').ok_or_else(|| refuse("expected KEY=LOW:HIGH, e.g. material.rolling_friction=0:0.1"))?;
    let (low, high) = range
        .split_once(':')
        .ok_or_else(|| refuse("expected a range LOW:HIGH, e.g. material.rolling_friction=0:0.1"))?;
    let low = number(low).ok_or_else(|| refuse(&format!("the lower end {low:?} is not a finite number")))?;
    let high = number(high).ok_or_else(|| refuse(&format!("the upper end {high:?} is not a finite number")))?;
    if high <= low {
        return Err(refuse(&format!("the range {low}:{high} is empty: the upper end must be above the lower")));
    }
    Ok(Parameter { key: key.trim().to_string(), low, high, integer: false })
}

fn number(text: &str) -> Option<f64> {
    text.trim().parse::<f64>().ok().filter(|v| v.is_finite())
}

/// Checks the targets and parameters against `case` and its whole config
/// `config` (`config_name`: the file or "the defaults", for messages), and
/// marks integer parameters. A key the config leaves out (an optional one,
/// such as a ucs's `platen_friction`) is a number parameter if `knows`
/// says the case knows it in the config with it set (to the range's lower end).
pub fn check(
    case: CaseName,
    config: &toml::Table,
    config_name: &str,
    targets: &[Target],
    parameters: &mut [Parameter],
    knows: impl Fn(&toml::Table) -> bool,
) -> Result<(), CliError> {
    if targets.is_empty() {
        return Err(CliError::Message(format!(
            "dem calibrate {}: no --target given (the case writes {})",
            case.name(),
            case.targets().join(", ")
        )));
    }
    if parameters.is_empty() {
        return Err(CliError::Message(
            "dem calibrate: no --param given (e.g. --param material.friction=0.2:0.6)".into(),
        ));
    }
    for (k, target) in targets.iter().enumerate() {
        if !case.targets().contains(&target.key.as_str()) {
            return Err(CliError::Message(format!(
                "--target {}: the {} case does not write this figure (it writes {})",
                target.key,
                case.name(),
                case.targets().join(", ")
            )));
        }
        if targets[..k].iter().any(|t| t.key == target.key) {
            return Err(CliError::Message(format!("--target {}: given twice", target.key)));
        }
    }
    for k in 0..parameters.len() {
        let key = parameters[k].key.clone();
        if parameters[..k].iter().any(|p| p.key == key) {
            return Err(CliError::Message(format!("--param {key}: given twice")));
        }
        let Some(value) = lookup(config, &key) else {
            let mut with_key = config.clone();
            set(&mut with_key, &key, toml::Value::Float(parameters[k].low));
            if knows(&with_key) {
                parameters[k].integer = false;
                continue;
            }
            return Err(CliError::Message(format!(
                "--param {key}: no such key in {config_name} of the {} case (print them with `dem config {}`)",
                case.name(),
                case.name()
            )));
        };
        parameters[k].integer = match value {
            toml::Value::Float(_) => false,
            toml::Value::Integer(_) => true,
            other => {
                return Err(CliError::Message(format!(
                    "--param {key}: {config_name} holds a {} there ({other}), not a number",
                    other.type_str()
                )))
            }
        };
    }
    Ok(())
}

/// The value at dotted path `key` of `table`.
fn lookup<'a>(table: &'a toml::Table, key: &str) -> Option<&'a toml::Value> {
    let mut parts = key.split('.');
    let mut value = table.get(parts.next()?)?;
    for part in parts {
        value = value.as_table()?.get(part)?;
    }
    Some(value)
}

/// The config table `base` with each of `parameters` set to its value of
/// `values` (an integer where the config holds one).
pub fn with_values(base: &toml::Table, parameters: &[Parameter], values: &[f64]) -> toml::Table {
    let mut table = base.clone();
    for (p, &v) in parameters.iter().zip(values) {
        let value = if p.integer { toml::Value::Integer(v as i64) } else { toml::Value::Float(v) };
        set(&mut table, &p.key, value);
    }
    table
}

/// Sets dotted path `key` of `table` to `value`, creating the tables on
/// the way (the file a run reads is its config file's keys and these).
fn set(table: &mut toml::Table, key: &str, value: toml::Value) {
    let mut parts: Vec<&str> = key.split('.').collect();
    let last = parts.pop().unwrap_or(key);
    let mut here = table;
    for part in parts {
        let entry = here.entry(part).or_insert_with(|| toml::Value::Table(toml::Table::new()));
        if !entry.is_table() {
            *entry = toml::Value::Table(toml::Table::new());
        }
        here = entry.as_table_mut().expect("made a table just above");
    }
    here.insert(last.to_string(), value);
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn targets_and_parameters_are_read_and_bad_ones_refused() {
        let t = parse_target("angle_of_repose_deg=37:1").unwrap();
        assert_eq!((t.key.as_str(), t.value, t.tolerance), ("angle_of_repose_deg", 37.0, 1.0));
        let refusal = |text: &str| parse_target(text).unwrap_err().to_string();
        assert!(refusal("angle_of_repose_deg=37").contains("no tolerance"), "{}", refusal("a=37"));
        assert!(refusal("angle_of_repose_deg=37:0").contains("tolerance 0 must be > 0"));
        assert!(refusal("angle_of_repose_deg=37:-1").contains("tolerance -1 must be > 0"));
        assert!(refusal("angle_of_repose_deg=x:1").contains("\"x\" is not a finite number"));
        let p = parse_parameter("material.rolling_friction=0:0.1").unwrap();
        assert_eq!((p.low, p.high), (0.0, 0.1));
        let refusal = |text: &str| parse_parameter(text).unwrap_err().to_string();
        assert!(refusal("material.friction=0.5:0.5").contains("the range 0.5:0.5 is empty"));
        assert!(refusal("material.friction=0.6:0.5").contains("is empty"));
        assert!(refusal("material.friction=0.5").contains("expected a range LOW:HIGH"));
    }

    #[test]
    fn keys_are_checked_against_the_case_and_its_config() {
        let case = CaseName::Repose;
        let config: toml::Table =
            toml::from_str("particles = 2000\n[material]\nfriction = 0.5\nname = \"glass\"").unwrap();
        let target = |key: &str| Target { key: key.into(), value: 1.0, tolerance: 0.1 };
        let param = |key: &str| parse_parameter(&format!("{key}=0:1")).unwrap();
        // The case takes one key its config leaves out, `material.optional`.
        let accepts = |table: &toml::Table| {
            let material = table["material"].as_table().unwrap();
            material.keys().all(|k| ["friction", "name", "optional"].contains(&k.as_str()))
        };
        let refusal = |targets: &[Target], params: &mut [Parameter]| {
            check(case, &config, "the defaults", targets, params, accepts).unwrap_err().to_string()
        };
        let mut params = [param("material.friction"), param("particles"), param("material.optional")];
        check(case, &config, "the defaults", &[target("angle_of_repose_deg")], &mut params, accepts).unwrap();
        assert!(!params[0].integer && params[1].integer && !params[2].integer);
        let message = refusal(&[target("peak_stress_pa")], &mut [param("material.friction")]);
        assert!(message.contains("--target peak_stress_pa: the repose case does not write this figure"), "{message}");
        let message = refusal(&[target("angle_of_repose_deg")], &mut [param("material.frction")]);
        assert!(message.contains("--param material.frction: no such key in the defaults of the repose case"));
        let message = refusal(&[target("angle_of_repose_deg")], &mut [param("material.name")]);
        assert!(message.contains("holds a string there"), "{message}");
        let twice = refusal(&[target("angle_of_repose_deg"), target("angle_of_repose_deg")], &mut [param("particles")]);
        assert!(twice.contains("given twice"));
    }

    #[test]
    fn a_dotted_key_is_set_in_nested_tables() {
        let mut table = toml::Table::new();
        set(&mut table, "material.rolling_friction", toml::Value::Float(0.02));
        set(&mut table, "wall_friction_angle_deg", toml::Value::Float(15.0));
        assert_eq!(lookup(&table, "material.rolling_friction"), Some(&toml::Value::Float(0.02)));
        assert_eq!(table["wall_friction_angle_deg"].as_float(), Some(15.0));
        let p = Parameter { key: "particles".into(), low: 100.0, high: 200.0, integer: true };
        assert_eq!(p.value_at(0.333), 133.0);
    }
}
