//! Material parameters of a particle or a wall, in YADE `CohFrictMat` terms.
//!
//! [`Material`] is at once the engine's type and the file format: scene files
//! (`[[materials]]`) and case configs (`[material]`) hold it as it is, with
//! the same key names, and [`Material::validate`] is the one check of its
//! values that every reader applies.

use serde::{Deserialize, Serialize};

/// The micro-parameters of one material (paper eqs. 1–6, YADE `CohFrictMat`).
///
/// Pair values are formed by the laws from the two materials of a contact
/// (see [`crate::law::cohesive_frictional`] for the mixing rules). In a file,
/// `name`, `density_kg_m3`, `young_pa`, `stiffness_ratio` and `friction` are
/// required; every other key has the default given on its field.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Material {
    /// Name used in scene files and messages.
    pub name: String,
    /// Density ρ, kg/m³ (> 0).
    pub density_kg_m3: f64,
    /// Young's modulus E of the contact, Pa (> 0): kn = E·R for equal spheres.
    pub young_pa: f64,
    /// The ratio ks/kn of shear to normal contact stiffness (≥ 0). YADE calls
    /// it `poisson`; it is not Poisson's ratio of the solid.
    pub stiffness_ratio: f64,
    /// Sliding friction coefficient μ = tan φ (≥ 0).
    pub friction: f64,
    /// Rolling friction η (YADE `etaRoll`): the rolling moment is capped at
    /// η·R·|Fn|; a negative value means no cap (an elastic rolling moment).
    /// Default 0.
    #[serde(default)]
    pub rolling_friction: f64,
    /// Rolling stiffness coefficient β (YADE `alphaKr`, ≥ 0): kr = β·ks·R1·R2.
    /// Default 0.
    #[serde(default)]
    pub rolling_stiffness: f64,
    /// Twisting friction η_tw (YADE `etaTwist`): the twisting moment is
    /// capped at η_tw·R·|Fn|; negative means no cap (elastic). `None`
    /// (default): the rolling friction; see [`Material::twisting_friction`].
    #[serde(default)]
    pub twisting_friction: Option<f64>,
    /// Twisting stiffness coefficient β_tw (YADE `alphaKtw`, ≥ 0):
    /// ktw = β_tw·ks·R1·R2. `None` (default): the rolling stiffness; see
    /// [`Material::twisting_stiffness`].
    #[serde(default)]
    pub twisting_stiffness: Option<f64>,
    /// Normal cohesion C_n, Pa (≥ 0): a bond's tensile adhesion is C_n·R_min².
    /// Default 0.
    #[serde(default)]
    pub normal_cohesion_pa: f64,
    /// Shear cohesion C_s, Pa (≥ 0): a bond's shear adhesion is C_s·R_min².
    /// Default 0.
    #[serde(default)]
    pub shear_cohesion_pa: f64,
    /// A bond breaks as soon as its tensile or shear strength is exceeded
    /// (YADE `fragile`, the default). `false`: it yields instead, plastic in
    /// tension (up to [`Material::max_plastic_opening_m`]) and perfectly
    /// plastic in shear. A pair's bond is fragile if either material is.
    #[serde(default = "fragile_by_default")]
    pub fragile: bool,
    /// For a non-fragile bond: the largest rest gap −δ0, m (≥ 0), that
    /// yielding in tension may open before the bond breaks (YADE's `unpMax`,
    /// counted from zero overlap); `None` (default): no limit. A pair takes
    /// the smaller of the two. Only with `fragile = false`.
    #[serde(default)]
    pub max_plastic_opening_m: Option<f64>,
    /// Coefficient of restitution in (0, 1] that sets viscous dashpots;
    /// `None` (default): no dashpots.
    #[serde(default)]
    pub restitution: Option<f64>,
}

fn fragile_by_default() -> bool {
    true
}

/// A material value outside its range: the key, the value and what is accepted.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
#[error("{field} = {value}: {expected}")]
pub struct InvalidMaterial {
    /// The key, as in a file (`young_pa`).
    pub field: &'static str,
    /// The value as given.
    pub value: String,
    /// What would be accepted.
    pub expected: &'static str,
}

impl Material {
    /// A frictional material with no rolling resistance, cohesion or dashpots.
    pub fn frictional(name: &str, density_kg_m3: f64, young_pa: f64, stiffness_ratio: f64, friction: f64) -> Self {
        Material {
            name: name.to_string(),
            density_kg_m3,
            young_pa,
            stiffness_ratio,
            friction,
            rolling_friction: 0.0,
            rolling_stiffness: 0.0,
            twisting_friction: None,
            twisting_stiffness: None,
            normal_cohesion_pa: 0.0,
            shear_cohesion_pa: 0.0,
            fragile: true,
            max_plastic_opening_m: None,
            restitution: None,
        }
    }

    /// The twisting friction η_tw in use: the given one, or the rolling friction.
    #[inline(always)]
    pub fn twisting_friction(&self) -> f64 {
        self.twisting_friction.unwrap_or(self.rolling_friction)
    }

    /// The twisting stiffness coefficient β_tw in use: the given one, or the rolling one.
    #[inline(always)]
    pub fn twisting_stiffness(&self) -> f64 {
        self.twisting_stiffness.unwrap_or(self.rolling_stiffness)
    }

    /// P-wave time-step estimate for a sphere of this material, s: R·sqrt(ρ/E).
    pub fn p_wave_time_s(&self, radius_m: f64) -> f64 {
        radius_m * (self.density_kg_m3 / self.young_pa).sqrt()
    }

    /// Checks every value against its range (the name is the caller's
    /// concern: uniqueness is a property of a set of materials).
    pub fn validate(&self) -> Result<(), InvalidMaterial> {
        let fail = |field, value: f64, expected| Err(InvalidMaterial { field, value: format!("{value:?}"), expected });
        for (field, v) in [("density_kg_m3", self.density_kg_m3), ("young_pa", self.young_pa)] {
            if !(v.is_finite() && v > 0.0) {
                return fail(field, v, "must be a positive number");
            }
        }
        let non_negative = [
            ("stiffness_ratio", Some(self.stiffness_ratio)),
            ("friction", Some(self.friction)),
            ("rolling_stiffness", Some(self.rolling_stiffness)),
            ("twisting_stiffness", self.twisting_stiffness),
            ("normal_cohesion_pa", Some(self.normal_cohesion_pa)),
            ("shear_cohesion_pa", Some(self.shear_cohesion_pa)),
            ("max_plastic_opening_m", self.max_plastic_opening_m),
        ];
        for (field, v) in non_negative {
            if let Some(v) = v.filter(|v| !(v.is_finite() && *v >= 0.0)) {
                return fail(field, v, "must be a non-negative number");
            }
        }
        // A negative rolling or twisting friction means an elastic moment.
        for (field, v) in
            [("rolling_friction", Some(self.rolling_friction)), ("twisting_friction", self.twisting_friction)]
        {
            if let Some(v) = v.filter(|v| !v.is_finite()) {
                return fail(field, v, "must be a finite number (negative: an elastic moment, no cap)");
            }
        }
        if let (Some(opening), true) = (self.max_plastic_opening_m, self.fragile) {
            return fail(
                "max_plastic_opening_m",
                opening,
                "applies to non-fragile bonds only: set fragile = false, or remove it",
            );
        }
        if let Some(e) = self.restitution.filter(|e| !(*e > 0.0 && *e <= 1.0)) {
            return fail("restitution", e, "must be in (0, 1]");
        }
        Ok(())
    }
}

/// Viscous damping ratio ζ of a linear spring–dashpot whose restitution
/// coefficient is `e`: ζ = −ln e / sqrt(π² + ln² e) (0 for e = 1).
pub fn damping_ratio_from_restitution(e: f64) -> f64 {
    if e >= 1.0 {
        return 0.0;
    }
    let ln_e = e.max(1e-12).ln();
    -ln_e / (std::f64::consts::PI.powi(2) + ln_e * ln_e).sqrt()
}

/// Harmonic mean 2ab/(a+b), 0 when a + b = 0: the stiffness of a contact
/// made of two halves in series (YADE's kn of two materials).
pub fn harmonic_mean(a: f64, b: f64) -> f64 {
    if a + b > 0.0 {
        2.0 * a * b / (a + b)
    } else {
        0.0
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn sand() -> Material {
        Material::frictional("sand", 2500.0, 1e7, 0.3, 0.5)
    }

    #[test]
    fn twisting_follows_rolling_unless_given() {
        let mut m = Material { rolling_friction: 0.2, rolling_stiffness: 1.5, ..sand() };
        assert_eq!((m.twisting_friction(), m.twisting_stiffness()), (0.2, 1.5));
        m.twisting_friction = Some(-1.0);
        m.twisting_stiffness = Some(0.0);
        assert_eq!((m.twisting_friction(), m.twisting_stiffness()), (-1.0, 0.0));
    }

    #[test]
    fn validate_names_the_key_the_value_and_the_range() {
        assert_eq!(sand().validate(), Ok(()));
        let e = Material { young_pa: 0.0, ..sand() }.validate().unwrap_err();
        assert_eq!(e.to_string(), "young_pa = 0.0: must be a positive number");
        let e = Material { twisting_stiffness: Some(-1.0), ..sand() }.validate().unwrap_err();
        assert_eq!((e.field, e.value.as_str()), ("twisting_stiffness", "-1.0"));
        let e = Material { rolling_friction: f64::NAN, ..sand() }.validate().unwrap_err();
        assert_eq!(e.field, "rolling_friction");
        assert_eq!(Material { rolling_friction: -1.0, ..sand() }.validate(), Ok(()), "negative: elastic");
        let e = Material { max_plastic_opening_m: Some(1e-5), ..sand() }.validate().unwrap_err();
        assert!(e.expected.contains("fragile = false"), "{e}");
        let non_fragile = Material { fragile: false, max_plastic_opening_m: Some(1e-5), ..sand() };
        assert_eq!(non_fragile.validate(), Ok(()));
        for e in [0.0, 1.5, f64::NAN] {
            assert_eq!(Material { restitution: Some(e), ..sand() }.validate().unwrap_err().field, "restitution");
        }
    }
}
