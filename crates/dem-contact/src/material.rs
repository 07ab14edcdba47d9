//! Material parameters of a particle or a wall, in YADE `CohFrictMat` terms.

use serde::{Deserialize, Serialize};

/// The micro-parameters of one material (paper eqs. 1–6, YADE `CohFrictMat`).
///
/// Pair values are formed by the laws from the two materials of a contact
/// (see [`crate::law::cohesive_frictional`] for the mixing rules).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Material {
    /// Name used in scene files.
    pub name: String,
    /// Density ρ, kg/m³.
    pub density_kg_m3: f64,
    /// Young's modulus E of the contact, Pa (kn = E·R for equal spheres).
    pub young_pa: f64,
    /// Ratio ks/kn (YADE calls it `poisson`; it is not Poisson's ratio of the solid).
    pub stiffness_ratio: f64,
    /// Sliding friction coefficient μ = tan φ.
    pub friction: f64,
    /// Rolling friction η (YADE `etaRoll`): the rolling moment is capped at
    /// η·R·|Fn|; a negative value means no cap (an elastic rolling moment).
    pub rolling_friction: f64,
    /// Rolling stiffness coefficient β (YADE `alphaKr`): kr = β·ks·R1·R2.
    pub rolling_stiffness: f64,
    /// Twisting friction η_tw (YADE `etaTwist`): the twisting moment is
    /// capped at η_tw·R·|Fn|; a negative value means no cap (elastic).
    pub twisting_friction: f64,
    /// Twisting stiffness coefficient β_tw (YADE `alphaKtw`): ktw = β_tw·ks·R1·R2.
    pub twisting_stiffness: f64,
    /// Normal cohesion C_n, Pa: a bond's tensile adhesion is C_n·R_min².
    pub normal_cohesion_pa: f64,
    /// Shear cohesion C_s, Pa: a bond's shear adhesion is C_s·R_min².
    pub shear_cohesion_pa: f64,
    /// A bond breaks as soon as its tensile or shear strength is exceeded
    /// (YADE `fragile`, the default). `false`: it yields instead, plastic in
    /// tension (up to [`Material::max_plastic_opening_m`]) and perfectly
    /// plastic in shear. A pair's bond is fragile if either material is.
    pub fragile: bool,
    /// For a non-fragile bond: the largest rest gap −δ0, m, that yielding in
    /// tension may open before the bond breaks (YADE's `unpMax`, counted from
    /// zero overlap); `None`: no limit. A pair takes the smaller of the two.
    pub max_plastic_opening_m: Option<f64>,
    /// Coefficient of restitution used to set viscous dashpots; `None`: no dashpots.
    pub restitution: Option<f64>,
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
            twisting_friction: 0.0,
            twisting_stiffness: 0.0,
            normal_cohesion_pa: 0.0,
            shear_cohesion_pa: 0.0,
            fragile: true,
            max_plastic_opening_m: None,
            restitution: None,
        }
    }

    /// P-wave time-step estimate for a sphere of this material, s: R·sqrt(ρ/E).
    pub fn p_wave_time_s(&self, radius_m: f64) -> f64 {
        radius_m * (self.density_kg_m3 / self.young_pa).sqrt()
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

/// Harmonic mean 2ab/(a+b), 0 when a + b = 0.
pub(crate) fn harmonic_mean(a: f64, b: f64) -> f64 {
    if a + b > 0.0 {
        2.0 * a * b / (a + b)
    } else {
        0.0
    }
}
