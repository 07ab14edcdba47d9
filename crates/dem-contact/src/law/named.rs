//! Laws that files can name: a scene file or case config chooses a law by
//! its `kind` and reads the law's parameters from the table
//! `[law.<kind>]` straight into the law's own serde form.
//!
//! ```toml
//! [law]
//! kind = "parallel_bond"
//!
//! [law.parallel_bond.cement.default]
//! normal_stiffness_per_area_pa_m = 1.0e12
//! ...
//! ```
//!
//! A law that owns per-material parameters keeps them in its own table too,
//! keyed by material name ([`PerMaterial`]), and mixes the two materials of
//! a pair when a contact forms or is bonded, as YADE's Ip2 functors and
//! LAMMPS' per-type coefficients do.

use super::ContactLaw;
use crate::material::Material;
use serde::{de::DeserializeOwned, Deserialize, Serialize};
use std::collections::BTreeMap;

/// A contact law that scene files and case configs can choose by `kind`.
///
/// Its serde form is its file format: every field a key of `[law.<KIND>]`
/// (give the struct `#[serde(default, deny_unknown_fields)]` when every key
/// has a default). The `dem` binary's registry lists these laws; see
/// `docs/laws.md`.
pub trait NamedLaw: ContactLaw + Clone + Serialize + DeserializeOwned + 'static {
    /// The `kind` that names the law, and the name of its table.
    const KIND: &'static str;

    /// Checks the parameters read from the law's table, and that the
    /// materials they name exist among `materials`.
    fn check(&self, materials: &[Material]) -> Result<(), InvalidLawParameter>;

    /// The user columns the law reads when contacts form or are bonded
    /// (e.g. `calcite`); none by default. A run that writes a column the
    /// law does not read (a degree of cementation) is refused.
    fn user_columns(&self) -> Vec<String> {
        Vec::new()
    }
}

/// A law parameter outside its range: the key within the law's table, the
/// value and what is accepted.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
#[error("{key} = {value}: {expected}")]
pub struct InvalidLawParameter {
    /// The key, relative to the law's table (`cement.tensile_strength_pa`).
    pub key: String,
    /// The value as given.
    pub value: String,
    /// What would be accepted.
    pub expected: String,
}

impl InvalidLawParameter {
    /// Refuses `value` of `key` unless it is finite and > 0.
    pub fn positive(key: &str, value: f64) -> Result<(), InvalidLawParameter> {
        if value.is_finite() && value > 0.0 {
            Ok(())
        } else {
            let expected = "must be a positive number".into();
            Err(InvalidLawParameter { key: key.into(), value: format!("{value:?}"), expected })
        }
    }
}

/// How two materials' values of one parameter combine at a contact.
pub trait Mix {
    /// The value at a contact between a body with `self` and one with `other`
    /// (symmetric: `a.mix(b) == b.mix(a)`).
    fn mix(&self, other: &Self) -> Self;
}

/// Parameters a law owns per material: a default for every material, values
/// for the materials named in `materials`, mixed at each contact by
/// [`Mix`]. In a file:
///
/// ```toml
/// [law.parallel_bond.cement.default]         # every material not listed
/// tensile_strength_pa = 1.0e6
/// # ... the other keys
/// [law.parallel_bond.cement.materials.weak]  # the material named "weak"
/// tensile_strength_pa = 2.0e5
/// # ... every key again: an entry is a whole parameter set
/// ```
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PerMaterial<P> {
    /// The values of every material not listed in `materials`.
    pub default: P,
    /// Values by material name. Default: none.
    #[serde(default = "BTreeMap::new")]
    pub materials: BTreeMap<String, P>,
}

impl<P: Mix + Clone> PerMaterial<P> {
    /// The same values for every material.
    pub fn uniform(default: P) -> Self {
        PerMaterial { default, materials: BTreeMap::new() }
    }

    /// The values of material `m`.
    pub fn of(&self, m: &Material) -> &P {
        self.materials.get(&m.name).unwrap_or(&self.default)
    }

    /// The mixed values at a contact of `m1` and `m2` (without mixing when
    /// both take the same values).
    pub fn for_pair(&self, m1: &Material, m2: &Material) -> P {
        let (p1, p2) = (self.of(m1), self.of(m2));
        if std::ptr::eq(p1, p2) {
            p1.clone()
        } else {
            p1.mix(p2)
        }
    }

    /// Refuses a name in `materials` that is not among `known`; `table` is
    /// the key of the per-material table, for the message.
    pub fn check_names(&self, table: &str, known: &[Material]) -> Result<(), InvalidLawParameter> {
        match self.materials.keys().find(|name| !known.iter().any(|m| &m.name == *name)) {
            None => Ok(()),
            Some(name) => Err(InvalidLawParameter {
                key: format!("{table}.{name}"),
                value: "(table)".into(),
                expected: format!(
                    "no material is named \"{name}\" (materials: {})",
                    known.iter().map(|m| format!("\"{}\"", m.name)).collect::<Vec<_>>().join(", ")
                ),
            }),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[derive(Clone, Debug, PartialEq)]
    struct Strength(f64);
    impl Mix for Strength {
        fn mix(&self, other: &Self) -> Self {
            Strength(self.0.min(other.0))
        }
    }

    fn material(name: &str) -> Material {
        Material::frictional(name, 2500.0, 1e7, 0.4, 0.5)
    }

    #[test]
    fn a_listed_material_takes_its_values_and_a_pair_is_mixed() {
        let mut table = PerMaterial::uniform(Strength(3.0));
        table.materials.insert("weak".into(), Strength(1.0));
        let (weak, other) = (material("weak"), material("sand"));
        assert_eq!(table.for_pair(&other, &other), Strength(3.0));
        assert_eq!(table.for_pair(&weak, &weak), Strength(1.0));
        assert_eq!(table.for_pair(&weak, &other), Strength(1.0));
        assert_eq!(table.for_pair(&other, &weak), Strength(1.0));
        assert!(table.check_names("materials", &[weak.clone(), other.clone()]).is_ok());
        let e = table.check_names("materials", &[other]).unwrap_err().to_string();
        assert!(e.starts_with("materials.weak = (table): no material is named \"weak\""), "{e}");
    }
}
