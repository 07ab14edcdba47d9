//! The Mohr–Coulomb envelope of triaxial tests: friction angle φ and
//! cohesion c from the principal stresses at failure (compression positive).
//!
//! A Mohr circle of diameter σ1 − σ3 touches the line τ = c + σ·tan φ
//! exactly when
//!
//! σ1 = N·σ3 + 2c·√N, with N = (1 + sin φ)/(1 − sin φ) = tan²(45° + φ/2),
//!
//! so the envelope of several tests is the least-squares line of σ1 against
//! σ3: its slope gives sin φ = (N − 1)/(N + 1) and its intercept 2c·√N,
//! which is also the unconfined compressive strength the envelope predicts
//! (σ3 = 0: UCS = 2c·cos φ/(1 − sin φ)). One test alone gives only the
//! mobilised angle of a cohesionless material, sin φ = (σ1 − σ3)/(σ1 + σ3).

use serde::{Deserialize, Serialize};

use crate::error::{AnalysisError, Result};
use crate::line_fit::fit_line;

/// A Mohr–Coulomb envelope fitted to the failure states of several tests.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct MohrCoulombFit {
    /// Friction angle φ, degrees.
    pub friction_angle_deg: f64,
    /// Cohesion c (the envelope's intercept on the τ axis), Pa.
    pub cohesion_pa: f64,
    /// The unconfined compressive strength the envelope predicts, 2c·√N, Pa.
    pub predicted_ucs_pa: f64,
    /// R² of the line σ1(σ3) (1 with two tests).
    pub r_squared: f64,
    /// Number of tests.
    pub tests: usize,
}

impl MohrCoulombFit {
    /// Shear stress of the envelope at normal stress `sigma_pa`, Pa.
    pub fn shear_stress_pa(&self, sigma_pa: f64) -> f64 {
        self.cohesion_pa + sigma_pa * self.friction_angle_deg.to_radians().tan()
    }
}

/// Fits the envelope to failure states `(σ3, σ1)`, Pa. Needs at least two
/// different σ3, finite stresses and σ1 ≥ σ3; a fitted slope N ≤ 1 (no
/// friction, or strength falling with confinement) is refused too.
pub fn fit_mohr_coulomb(states: &[(f64, f64)]) -> Result<MohrCoulombFit> {
    if states.len() < 2 {
        return Err(AnalysisError::TooFewPoints { what: "Mohr–Coulomb fit", needed: 2, got: states.len() });
    }
    if let Some(&(s3, _)) = states.iter().find(|(s3, s1)| !(s1 >= s3)) {
        return Err(AnalysisError::InvalidParameter {
            name: "sigma_1",
            value: s3,
            reason: "must be at least σ3 in every test (at this σ3 it is not, or is not finite)",
        });
    }
    let sigma3: Vec<f64> = states.iter().map(|s| s.0).collect();
    let sigma1: Vec<f64> = states.iter().map(|s| s.1).collect();
    let line = fit_line(&sigma3, &sigma1)?;
    let n = line.slope;
    if !(n > 1.0) {
        return Err(AnalysisError::InvalidParameter {
            name: "slope of σ1 against σ3",
            value: n,
            reason: "must exceed 1 for a positive friction angle",
        });
    }
    let sin_phi = (n - 1.0) / (n + 1.0);
    Ok(MohrCoulombFit {
        friction_angle_deg: sin_phi.asin().to_degrees(),
        cohesion_pa: line.intercept / (2.0 * n.sqrt()),
        predicted_ucs_pa: line.intercept,
        r_squared: line.r_squared,
        tests: states.len(),
    })
}

/// The friction angle one test mobilises if the material had no cohesion,
/// asin((σ1 − σ3)/(σ1 + σ3)), degrees (NaN when σ1 + σ3 ≤ 0).
pub fn mobilised_friction_angle_deg(sigma3_pa: f64, sigma1_pa: f64) -> f64 {
    if !(sigma1_pa + sigma3_pa > 0.0) {
        return f64::NAN;
    }
    ((sigma1_pa - sigma3_pa) / (sigma1_pa + sigma3_pa)).clamp(-1.0, 1.0).asin().to_degrees()
}

#[cfg(test)]
mod tests {
    use super::*;

    /// σ1 of a material of angle `phi_deg` and cohesion `c` at `s3`.
    fn failure(phi_deg: f64, c: f64, s3: f64) -> f64 {
        let s = phi_deg.to_radians().sin();
        let n = (1.0 + s) / (1.0 - s);
        n * s3 + 2.0 * c * n.sqrt()
    }

    #[test]
    fn recovers_angle_and_cohesion_of_exact_failure_states() {
        let states: Vec<(f64, f64)> = [50e3, 100e3, 200e3].iter().map(|&s3| (s3, failure(32.0, 15e3, s3))).collect();
        let fit = fit_mohr_coulomb(&states).unwrap();
        assert!((fit.friction_angle_deg - 32.0).abs() < 1e-9, "{fit:?}");
        assert!((fit.cohesion_pa - 15e3).abs() < 1e-6, "{fit:?}");
        // UCS = 2c cos φ / (1 − sin φ).
        let phi = 32f64.to_radians();
        assert!((fit.predicted_ucs_pa - 2.0 * 15e3 * phi.cos() / (1.0 - phi.sin())).abs() < 1e-6);
        assert!((fit.r_squared - 1.0).abs() < 1e-12);
        // Each circle touches the envelope: the distance from its centre to
        // the line equals its radius.
        let t = phi.tan();
        for (s3, s1) in states {
            let (centre, radius) = (0.5 * (s1 + s3), 0.5 * (s1 - s3));
            let distance = (t * centre + 15e3) / (1.0 + t * t).sqrt();
            assert!((distance - radius).abs() < 1e-6 * radius);
        }
    }

    #[test]
    fn one_test_gives_the_cohesionless_angle() {
        // σ1/σ3 = 3 ⇒ sin φ = 1/2 ⇒ φ = 30°.
        assert!((mobilised_friction_angle_deg(100e3, 300e3) - 30.0).abs() < 1e-12);
        assert!(mobilised_friction_angle_deg(0.0, 0.0).is_nan());
        // Without cohesion the fit and the single-test angle agree.
        let fit = fit_mohr_coulomb(&[(50e3, failure(36.5, 0.0, 50e3)), (80e3, failure(36.5, 0.0, 80e3))]).unwrap();
        assert!((fit.friction_angle_deg - mobilised_friction_angle_deg(50e3, failure(36.5, 0.0, 50e3))).abs() < 1e-9);
        assert!(fit.cohesion_pa.abs() < 1e-6);
    }

    #[test]
    fn refuses_what_has_no_envelope() {
        assert!(matches!(fit_mohr_coulomb(&[(1.0, 2.0)]), Err(AnalysisError::TooFewPoints { .. })));
        assert!(fit_mohr_coulomb(&[(1e3, 3e3), (2e3, 1e3)]).is_err(), "σ1 < σ3");
        assert!(fit_mohr_coulomb(&[(1e3, 5e3), (2e3, 5.5e3)]).is_err(), "slope below 1");
        assert!(fit_mohr_coulomb(&[(1e3, 5e3), (1e3, 6e3)]).is_err(), "one σ3 only");
        assert!(fit_mohr_coulomb(&[(1e3, f64::NAN), (2e3, 6e3)]).is_err());
    }
}
