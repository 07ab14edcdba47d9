//! `[law]` of scene files and case configs: the law's `kind`, and its
//! parameters in its own table `[law.<kind>]`, read into the law's serde form.

use dem_contact::law::NamedLaw;
use dem_contact::Material;
use serde::{Deserialize, Serialize};

/// The user column a degree of cementation writes the grains' calcite
/// contents into.
pub const CALCITE_COLUMN: &str = "calcite";

/// The law used when `[law]` names none.
pub const DEFAULT_KIND: &str = "cohesive_frictional";

/// `[law]`: which law, with its own table.
///
/// ```toml
/// [law]
/// kind = "calcite_bond"
/// [law.calcite_bond]
/// tensile_strength_pa = 8.0e5
/// ```
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct LawChoice {
    /// The law's name (see `dem laws`). Default `"cohesive_frictional"`.
    #[serde(default = "default_kind")]
    pub kind: String,
    /// Every other key of `[law]`: the law's table `[law.<kind>]` (absent:
    /// its defaults). Anything else is refused when the law is built.
    #[serde(flatten)]
    pub tables: toml::Table,
}

fn default_kind() -> String {
    DEFAULT_KIND.to_string()
}

impl Default for LawChoice {
    fn default() -> Self {
        LawChoice { kind: default_kind(), tables: toml::Table::new() }
    }
}

/// A refused `[law]`: the key path (from the file's top, `law.…`), the value
/// if there is one, and why.
#[derive(Clone, Debug, PartialEq)]
pub struct LawError {
    /// Key path, e.g. `law.calcite_bond.tensile_strength_pa`.
    pub path: String,
    /// The value as given.
    pub value: Option<String>,
    /// What is wrong, and what would be accepted.
    pub reason: String,
}

impl std::fmt::Display for LawError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match &self.value {
            Some(v) => write!(f, "{} = {v}: {}", self.path, self.reason),
            None => write!(f, "{}: {}", self.path, self.reason),
        }
    }
}

/// What a scene loader asks of the laws it knows ([`crate::laws::Laws`]):
/// whether `choice` names one of them with parameters it accepts for
/// `materials`, and one that reads the grains' calcite if a degree of
/// cementation is given.
pub trait CheckLaw {
    /// `Ok` when `choice` can be run.
    fn check(&self, choice: &LawChoice, materials: &[Material], degree: Option<f64>) -> Result<(), LawError>;
}

impl LawChoice {
    /// The choice of law `L` with its parameters `law` written out.
    pub fn of<L: NamedLaw>(law: &L) -> Result<Self, String> {
        let table = toml::Table::try_from(law).map_err(|e| format!("law.{}: {e}", L::KIND))?;
        Ok(LawChoice {
            kind: L::KIND.to_string(),
            tables: toml::Table::from_iter([(L::KIND.to_string(), table.into())]),
        })
    }

    /// The law `L` (whose `KIND` is `self.kind`) with the parameters of its
    /// table, checked against `materials`. Refuses any other key of `[law]`.
    pub fn build<L: NamedLaw>(&self, materials: &[Material]) -> Result<L, LawError> {
        debug_assert_eq!(self.kind, L::KIND);
        let error = |path: String, value: Option<String>, reason: String| LawError { path, value, reason };
        if let Some((key, value)) = self.tables.iter().find(|(key, _)| *key != L::KIND) {
            return Err(match value {
                toml::Value::Table(_) => error(
                    format!("law.{key}"),
                    None,
                    format!(
                        "a table of parameters for law \"{key}\", but law.kind = \"{}\": remove it, or set kind = \"{key}\"",
                        self.kind
                    ),
                ),
                other => error(
                    format!("law.{key}"),
                    Some(other.to_string()),
                    format!(
                        "[law] holds only `kind` and the law's own table: this key goes in [law.{}] if that law has it (see docs/laws.md)",
                        self.kind
                    ),
                ),
            });
        }
        let table = match self.tables.get(L::KIND) {
            None => toml::Table::new(),
            Some(toml::Value::Table(t)) => t.clone(),
            Some(other) => {
                return Err(error(format!("law.{}", L::KIND), Some(other.to_string()), "must be a table".into()))
            }
        };
        let law: L = toml::Value::Table(table)
            .try_into()
            .map_err(|e: toml::de::Error| error(format!("law.{}", L::KIND), None, e.message().trim().to_string()))?;
        law.check(materials).map_err(|e| error(format!("law.{}.{}", L::KIND, e.key), Some(e.value), e.expected))?;
        Ok(law)
    }
}
