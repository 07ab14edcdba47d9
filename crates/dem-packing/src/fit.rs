//! Fitting N grains to a volume: the size scale factor.
//!
//! The paper's samples ("10000 particles of 0.1 mm" in a 37 × 80 mm
//! cylinder) cannot be filled at the stated porosity: N grains of volume
//! v̄ fill a volume V at porosity n only if N·v̄ = (1 − n)·V. Keeping the
//! distribution's shape, all diameters are multiplied by the scale factor
//!
//! s = ((1 − n)·V / Σᵢ π dᵢ³/6)^(1/3),
//!
//! computed on the sampled diameters themselves, so that the sample fills
//! the volume exactly (for the `jawad` preset, s ≈ 21.7: 2.17 mm grains).

use crate::error::{PackError, Result};
use crate::psd::Psd;
use std::f64::consts::PI;

/// Checks a porosity value.
pub fn check_porosity(parameter: &str, porosity: f64) -> Result<()> {
    if porosity.is_finite() && porosity > 0.0 && porosity < 1.0 {
        Ok(())
    } else {
        Err(PackError::invalid(parameter, porosity, "must be in (0, 1)"))
    }
}

/// Total volume of spheres of these diameters, m³.
pub fn solid_volume_of_diameters(diameters_m: &[f64]) -> f64 {
    diameters_m.iter().map(|d| PI / 6.0 * d * d * d).sum()
}

/// The factor by which to multiply `diameters_m` so that the grains fill
/// `volume_m3` at `porosity`.
pub fn scale_factor(diameters_m: &[f64], volume_m3: f64, porosity: f64) -> Result<f64> {
    check_porosity("porosity", porosity)?;
    if diameters_m.is_empty() {
        return Err(PackError::invalid("particles", 0, "must be at least 1"));
    }
    if !(volume_m3.is_finite() && volume_m3 > 0.0) {
        return Err(PackError::invalid("container volume", volume_m3, "must be positive"));
    }
    Ok(((1.0 - porosity) * volume_m3 / solid_volume_of_diameters(diameters_m)).cbrt())
}

/// The scale factor expected for `n` grains of the distribution (from its
/// mean d³, before sampling).
pub fn expected_scale_factor(psd: &Psd, n: usize, volume_m3: f64, porosity: f64) -> Result<f64> {
    check_porosity("porosity", porosity)?;
    if n == 0 {
        return Err(PackError::invalid("particles", 0, "must be at least 1"));
    }
    Ok(((1.0 - porosity) * volume_m3 / (n as f64 * PI / 6.0 * psd.mean_cube_m3())).cbrt())
}

/// The most grains a packing places: the loose cloud's placement grid
/// numbers every grain of the sample with a `u32`, one value of which
/// marks an empty cell. (Whether they fit in memory is the caller's check.)
pub const MAX_GRAINS: usize = u32::MAX as usize - 1;

/// The number of grains of the distribution, at their real sizes, that fill
/// `volume_m3` at `porosity` (at least 1, at most [`MAX_GRAINS`]).
pub fn count_for_volume(psd: &Psd, volume_m3: f64, porosity: f64) -> Result<usize> {
    check_porosity("porosity", porosity)?;
    let n = (1.0 - porosity) * volume_m3 / (PI / 6.0 * psd.mean_cube_m3());
    if !(n.is_finite()) || n > MAX_GRAINS as f64 {
        return Err(PackError::invalid(
            "particles",
            format!("{n:.3e}"),
            format!(
                "the grains at their real sizes would be too many (more than {MAX_GRAINS}, the most a packing places)"
            ),
        ));
    }
    Ok((n.round() as usize).max(1))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn jawad_needs_grains_of_about_2_2_mm() {
        let v = PI * 0.0185f64.powi(2) * 0.08;
        let s = expected_scale_factor(&Psd::Mono { diameter_m: 1e-4 }, 10000, v, 0.3767).unwrap();
        let d = s * 1e-4;
        assert!((d - 2.17e-3).abs() < 0.01e-3, "d = {d}");
        let exact = scale_factor(&vec![1e-4; 10000], v, 0.3767).unwrap();
        assert!((exact / s - 1.0).abs() < 1e-12);
    }

    #[test]
    fn bad_porosity_is_named() {
        let e = scale_factor(&[1e-3], 1.0, 1.2).unwrap_err().to_string();
        assert!(e.starts_with("porosity = 1.2"), "{e}");
    }
}
