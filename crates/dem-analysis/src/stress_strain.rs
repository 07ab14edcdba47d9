//! Case 3 (`ucs`): processing of a stress–strain curve (compression
//! positive): peak, strain at peak, initial modulus, post-peak drop.
//!
//! Definitions (samples are taken in the order given, normally increasing
//! strain; nothing is smoothed, so every reported point is a sample):
//! * **post-peak drop**: scanning forward while keeping the running maximum
//!   σ_max, the first sample with σ < `drop_fraction`·σ_max (default 50%) —
//!   the stop criterion of case 3;
//! * **peak**: the running maximum at the moment of that drop, i.e. the
//!   failure peak. Later re-loading above it (platens meeting debris) does
//!   not move it. Without a drop, the peak is the global maximum and
//!   `peak_at_end` tells whether it is the last sample (curve still rising);
//! * **initial modulus**: the samples from the first one up to (excluding)
//!   the first sample whose stress exceeds `modulus_fraction`·σ_peak
//!   (default 30%) are fitted by least squares twice: a straight line (its
//!   slope is `linear_modulus`, the chord-like initial stiffness) and a
//!   quadratic about the first sample (its derivative there is
//!   `tangent_modulus`, the initial tangent modulus, free of the curvature
//!   bias of the straight line: for σ = E·ε·exp(−ε/ε0) the line gives about
//!   0.89·E over the 30% range, the quadratic 0.996·E).

use serde::{Deserialize, Serialize};

use crate::error::{check_finite, check_len, AnalysisError, Result};
use crate::line_fit::{fit_line, fit_polynomial};

/// Options of [`analyse_stress_strain`].
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct StressStrainOptions {
    /// Upper end of the initial-modulus range as a fraction of the peak
    /// stress (default 0.3).
    pub modulus_fraction: f64,
    /// The post-peak drop is the first sample below this fraction of the
    /// running peak (default 0.5).
    pub drop_fraction: f64,
}

impl Default for StressStrainOptions {
    fn default() -> Self {
        Self { modulus_fraction: 0.3, drop_fraction: 0.5 }
    }
}

/// Initial stiffness of the curve.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct ModulusFit {
    /// Initial tangent modulus (derivative at the first sample of a
    /// least-squares quadratic over the range), in Pa; equals
    /// `linear_modulus` when the range has only 2 samples.
    pub tangent_modulus: f64,
    /// Slope of the least-squares straight line over the range, in Pa.
    pub linear_modulus: f64,
    /// R² of the straight line.
    pub linear_r_squared: f64,
    /// Intercept of the straight line (stress at zero strain), in Pa.
    pub linear_intercept: f64,
    /// Number of samples in the range.
    pub n_points: usize,
    /// Strain range of the fit (first, last sample), dimensionless.
    pub strain_range: [f64; 2],
    /// Stress limit of the range, `modulus_fraction`·σ_peak, in Pa.
    pub stress_limit: f64,
}

/// Result of [`analyse_stress_strain`].
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct StressStrainSummary {
    /// Number of samples.
    pub n_samples: usize,
    /// Index of the peak sample.
    pub peak_index: usize,
    /// Peak stress, in Pa.
    pub peak_stress: f64,
    /// Strain at the peak (dimensionless).
    pub strain_at_peak: f64,
    /// Index of the global maximum (differs from `peak_index` only when the
    /// curve rises again after the drop).
    pub global_max_index: usize,
    /// Global maximum stress, in Pa.
    pub global_max_stress: f64,
    /// True when the peak is the last sample (no softening seen yet).
    pub peak_at_end: bool,
    /// Index of the first sample after the peak below `drop_fraction`·peak.
    pub drop_index: Option<usize>,
    /// Strain of that sample.
    pub drop_strain: Option<f64>,
    /// Stress of that sample, in Pa.
    pub drop_stress: Option<f64>,
    /// Initial modulus (`None` when fewer than 2 samples lie below the
    /// modulus limit, or their strains are all equal).
    pub modulus: Option<ModulusFit>,
}

/// Processes a stress–strain curve. `strain` is dimensionless, `stress` in
/// Pa (compression positive).
///
/// Errors: empty or mismatched inputs, NaN/inf samples, fractions outside
/// (0, 1).
pub fn analyse_stress_strain(
    strain: &[f64],
    stress: &[f64],
    opts: &StressStrainOptions,
) -> Result<StressStrainSummary> {
    if strain.is_empty() {
        return Err(AnalysisError::Empty { what: "strain" });
    }
    check_len("stress", strain.len(), stress.len())?;
    check_finite("strain", strain)?;
    check_finite("stress", stress)?;
    for (name, v) in [("modulus_fraction", opts.modulus_fraction), ("drop_fraction", opts.drop_fraction)] {
        if !(v.is_finite() && v > 0.0 && v < 1.0) {
            return Err(AnalysisError::InvalidParameter { name, value: v, reason: "must be in (0, 1)" });
        }
    }
    let peak = find_peak(stress, opts.drop_fraction);
    let n = stress.len();
    let global_max_index = (0..n).fold(0, |m, i| if stress[i] > stress[m] { i } else { m });
    let peak_stress = stress[peak.peak_index];
    let modulus = initial_modulus(strain, stress, peak.peak_index, opts.modulus_fraction * peak_stress);
    Ok(StressStrainSummary {
        n_samples: n,
        peak_index: peak.peak_index,
        peak_stress,
        strain_at_peak: strain[peak.peak_index],
        global_max_index,
        global_max_stress: stress[global_max_index],
        peak_at_end: peak.drop_index.is_none() && peak.peak_index == n - 1,
        drop_index: peak.drop_index,
        drop_strain: peak.drop_index.map(|i| strain[i]),
        drop_stress: peak.drop_index.map(|i| stress[i]),
        modulus,
    })
}

/// Peak and drop found by [`find_peak`].
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub struct PeakSearch {
    /// Index of the peak sample.
    pub peak_index: usize,
    /// Index of the first sample below `drop_fraction`·peak after it.
    pub drop_index: Option<usize>,
}

/// Smoothing-free failure-peak detection (see the module docs): the running
/// maximum at the first sample that falls below `drop_fraction` of it, or the
/// global maximum if no sample does. Non-positive running maxima never
/// trigger a drop. `stress` must be non-empty and finite (not checked here;
/// an empty slice gives index 0).
pub fn find_peak(stress: &[f64], drop_fraction: f64) -> PeakSearch {
    let mut m = 0;
    for (i, &s) in stress.iter().enumerate() {
        if s > stress[m] {
            m = i;
        }
        if stress[m] > 0.0 && s < drop_fraction * stress[m] {
            return PeakSearch { peak_index: m, drop_index: Some(i) };
        }
    }
    PeakSearch { peak_index: m, drop_index: None }
}

fn initial_modulus(strain: &[f64], stress: &[f64], peak_index: usize, limit: f64) -> Option<ModulusFit> {
    let end = (0..=peak_index).find(|&i| stress[i] > limit).unwrap_or(peak_index + 1);
    if end < 2 {
        return None;
    }
    let x = &strain[..end];
    let y = &stress[..end];
    let line = fit_line(x, y).ok()?;
    let tangent = if end >= 3 {
        fit_polynomial(x, y, 2, Some(x[0])).map(|p| p.derivative(x[0])).unwrap_or(line.slope)
    } else {
        line.slope
    };
    Some(ModulusFit {
        tangent_modulus: tangent,
        linear_modulus: line.slope,
        linear_r_squared: line.r_squared,
        linear_intercept: line.intercept,
        n_points: end,
        strain_range: [x[0], x[end - 1]],
        stress_limit: limit,
    })
}
