//! The mean contact force along a compression test, and whether it rises
//! at the end (the paper reads a late rise as the sign of collapse).

use serde::{Deserialize, Serialize};

use crate::error::{check_finite, check_len, AnalysisError, Result};
use crate::line_fit::fit_line;
use crate::stages::nearest;

/// How the mean contact force changes along a test; forces in N, strains
/// dimensionless.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct ForceTrend {
    /// At the first sample, N.
    pub start_n: f64,
    /// At the sample nearest the peak strain, N.
    pub at_peak_n: f64,
    /// At the last sample, N.
    pub end_n: f64,
    /// Largest, N.
    pub max_n: f64,
    /// Strain of the largest.
    pub strain_at_max: f64,
    /// `end_n / at_peak_n`: above 1 if the force rises after the peak.
    pub end_over_peak: f64,
    /// Rate k of an exponential F ∝ exp(k·ε) fitted (least squares on ln F)
    /// to the samples after the peak, per unit strain: positive if the
    /// force rises there. `None` with fewer than 3 such samples or a force
    /// ≤ 0 among them.
    pub post_peak_rate: Option<f64>,
    /// R² of that fit (`None` with it).
    pub post_peak_r2: Option<f64>,
}

/// The trend of the mean contact force `force` (N) sampled at `strain`,
/// around the peak at `strain_at_peak`.
///
/// Errors: different lengths, no sample, or non-finite values.
pub fn force_trend(strain: &[f64], force: &[f64], strain_at_peak: f64) -> Result<ForceTrend> {
    check_len("force", strain.len(), force.len())?;
    if strain.is_empty() {
        return Err(AnalysisError::Empty { what: "force samples" });
    }
    check_finite("strain", strain)?;
    check_finite("force", force)?;
    check_finite("strain_at_peak", &[strain_at_peak])?;
    let n = strain.len();
    let peak = nearest(strain, strain_at_peak).unwrap_or(0);
    let max = (0..n).max_by(|&a, &b| force[a].total_cmp(&force[b])).unwrap_or(0);
    let after = peak..n;
    let fit = if after.len() >= 3 && force[after.clone()].iter().all(|f| *f > 0.0) {
        let ln: Vec<f64> = force[after.clone()].iter().map(|f| f.ln()).collect();
        fit_line(&strain[after], &ln).ok()
    } else {
        None
    };
    Ok(ForceTrend {
        start_n: force[0],
        at_peak_n: force[peak],
        end_n: force[n - 1],
        max_n: force[max],
        strain_at_max: strain[max],
        end_over_peak: force[n - 1] / force[peak],
        post_peak_rate: fit.map(|f| f.slope),
        post_peak_r2: fit.map(|f| f.r_squared),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn exponential_rise_after_the_peak_is_measured() {
        // Linear to the peak at 5 %, then F = 2·exp(40·(ε − 0.05)).
        let strain: Vec<f64> = (0..=70).map(|k| k as f64 * 1e-3).collect();
        let force: Vec<f64> =
            strain.iter().map(|&e| if e <= 0.05 { 1.0 + 20.0 * e } else { 2.0 * (40.0 * (e - 0.05)).exp() }).collect();
        let t = force_trend(&strain, &force, 0.05).unwrap();
        assert!((t.at_peak_n - 2.0).abs() < 1e-12 && (t.start_n - 1.0).abs() < 1e-12);
        assert!((t.post_peak_rate.unwrap() - 40.0).abs() < 1e-9, "{t:?}");
        assert!(t.post_peak_r2.unwrap() > 0.999_999);
        assert!((t.end_over_peak - (40.0f64 * 0.02).exp()).abs() < 1e-9);
        assert_eq!(t.strain_at_max, 0.07);
    }

    #[test]
    fn falling_force_has_a_negative_rate_and_bad_input_is_refused() {
        let strain = [0.0, 0.01, 0.02, 0.03, 0.04];
        let force = [1.0, 2.0, 3.0, 1.5, 0.75];
        let t = force_trend(&strain, &force, 0.02).unwrap();
        assert!(t.post_peak_rate.unwrap() < 0.0 && t.end_over_peak == 0.25);
        assert_eq!((t.max_n, t.strain_at_max), (3.0, 0.02));
        // Too few samples after the peak: no fit.
        assert!(force_trend(&strain, &force, 0.04).unwrap().post_peak_rate.is_none());
        assert!(matches!(force_trend(&[], &[], 0.0), Err(AnalysisError::Empty { .. })));
        assert!(force_trend(&strain, &force[..3], 0.02).is_err());
        assert!(force_trend(&strain, &[1.0, f64::NAN, 1.0, 1.0, 1.0], 0.02).is_err());
    }
}
