//! Least-squares straight lines and low-order polynomials, solved with faer
//! (column-pivoted QR of the design matrix, which is better conditioned than
//! the normal equations). The abscissa is centred and scaled before the
//! solve, so fits of millimetre-sized data in metres are accurate.

use faer::prelude::*;
use serde::{Deserialize, Serialize};

use crate::error::{check_finite, check_len, AnalysisError, Result};

/// A least-squares straight line `y = slope·x + intercept`.
///
/// Units follow the data: `slope` is (unit of y)/(unit of x), `intercept`
/// is in the unit of y.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct LineFit {
    /// Slope dy/dx, in units of y per unit of x.
    pub slope: f64,
    /// Value of the line at x = 0, in units of y.
    pub intercept: f64,
    /// Coefficient of determination R² = 1 − SS_res/SS_tot (1 for a perfect
    /// fit; 1 also when all y are equal and the fit is exact).
    pub r_squared: f64,
    /// Standard error of the slope, sqrt(SS_res/(n−2)/Sxx) (0 when n = 2).
    pub slope_std_error: f64,
    /// Number of points used.
    pub n_points: usize,
}

impl LineFit {
    /// Value of the line at `x`.
    pub fn eval(&self, x: f64) -> f64 {
        self.slope * x + self.intercept
    }

    /// Inclination of the line, atan(|slope|), in degrees (meaningful when x
    /// and y have the same unit).
    pub fn angle_deg(&self) -> f64 {
        self.slope.abs().atan().to_degrees()
    }
}

/// Fits `y = slope·x + intercept` by least squares.
///
/// Errors: different lengths, fewer than 2 points, non-finite values, or all
/// `x` equal (vertical line).
pub fn fit_line(x: &[f64], y: &[f64]) -> Result<LineFit> {
    check_len("y", x.len(), y.len())?;
    if x.len() < 2 {
        return Err(AnalysisError::TooFewPoints { what: "line fit", needed: 2, got: x.len() });
    }
    check_finite("x", x)?;
    check_finite("y", y)?;
    let coeffs = poly_fit_centred(x, y, 1, None)?;
    let (xc, xs) = (coeffs.x_centre, coeffs.x_scale);
    let slope = coeffs.coefficients[1] / xs;
    let intercept = coeffs.coefficients[0] - slope * xc;
    let n = x.len() as f64;
    let sxx: f64 = x.iter().map(|v| (v - xc) * (v - xc)).sum();
    let slope_std_error = if x.len() > 2 && sxx > 0.0 { (coeffs.ss_res / (n - 2.0) / sxx).sqrt() } else { 0.0 };
    Ok(LineFit { slope, intercept, r_squared: coeffs.r_squared, slope_std_error, n_points: x.len() })
}

/// A least-squares polynomial in the scaled variable
/// `t = (x − x_centre)/x_scale`: `y = Σ_k coefficients[k]·t^k`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PolyFit {
    /// Centre of the abscissa used for scaling, in units of x.
    pub x_centre: f64,
    /// Scale of the abscissa (> 0), in units of x.
    pub x_scale: f64,
    /// Coefficients in t, lowest order first, in units of y.
    pub coefficients: Vec<f64>,
    /// Coefficient of determination R².
    pub r_squared: f64,
    /// Residual sum of squares, in units of y².
    pub ss_res: f64,
}

impl PolyFit {
    /// Value at `x`.
    pub fn eval(&self, x: f64) -> f64 {
        let t = (x - self.x_centre) / self.x_scale;
        self.coefficients.iter().rev().fold(0.0, |acc, c| acc * t + c)
    }

    /// Derivative dy/dx at `x`, in units of y per unit of x.
    pub fn derivative(&self, x: f64) -> f64 {
        let t = (x - self.x_centre) / self.x_scale;
        let mut d = 0.0;
        for (k, c) in self.coefficients.iter().enumerate().skip(1).rev() {
            d = d * t + (k as f64) * c;
        }
        // Horner on the derivative polynomial: Σ k c_k t^(k-1).
        d / self.x_scale
    }
}

/// Fits a polynomial of degree `degree` by least squares. `centre`, if given,
/// is the abscissa about which the polynomial is expanded (default: mean of
/// x); the scale is the largest |x − centre|.
///
/// Errors: different lengths, fewer than `degree + 1` points, non-finite
/// values, fewer than `degree + 1` distinct abscissae.
pub fn fit_polynomial(x: &[f64], y: &[f64], degree: usize, centre: Option<f64>) -> Result<PolyFit> {
    check_len("y", x.len(), y.len())?;
    if x.len() < degree + 1 {
        return Err(AnalysisError::TooFewPoints { what: "polynomial fit", needed: degree + 1, got: x.len() });
    }
    check_finite("x", x)?;
    check_finite("y", y)?;
    if let Some(c) = centre {
        if !c.is_finite() {
            return Err(AnalysisError::InvalidParameter { name: "centre", value: c, reason: "must be finite" });
        }
    }
    poly_fit_centred(x, y, degree, centre)
}

fn poly_fit_centred(x: &[f64], y: &[f64], degree: usize, centre: Option<f64>) -> Result<PolyFit> {
    let n = x.len();
    let xc = centre.unwrap_or_else(|| x.iter().sum::<f64>() / n as f64);
    let xs = x.iter().map(|v| (v - xc).abs()).fold(0.0, f64::max);
    // Distinct abscissae (to relative precision) must be at least degree + 1.
    let mut sorted: Vec<f64> = x.to_vec();
    sorted.sort_by(|a, b| a.total_cmp(b));
    let tol = 1e-12 * xs.max(xc.abs()).max(f64::MIN_POSITIVE);
    let mut distinct = 1;
    for w in sorted.windows(2) {
        if w[1] - w[0] > tol {
            distinct += 1;
        }
    }
    if xs <= 0.0 || distinct < degree + 1 {
        return Err(AnalysisError::Degenerate {
            what: "x",
            reason: format!("{distinct} distinct abscissae, a degree-{degree} fit needs {}", degree + 1),
        });
    }
    let a = Mat::<f64>::from_fn(n, degree + 1, |i, k| ((x[i] - xc) / xs).powi(k as i32));
    let b = Mat::<f64>::from_fn(n, 1, |i, _| y[i]);
    let sol = a.col_piv_qr().solve_lstsq(&b);
    let coefficients: Vec<f64> = (0..=degree).map(|k| sol[(k, 0)]).collect();
    if coefficients.iter().any(|c| !c.is_finite()) {
        return Err(AnalysisError::Degenerate {
            what: "polynomial fit",
            reason: "the least-squares solve gave non-finite coefficients".into(),
        });
    }
    let fit = PolyFit { x_centre: xc, x_scale: xs, coefficients, r_squared: 0.0, ss_res: 0.0 };
    let ymean = y.iter().sum::<f64>() / n as f64;
    let ss_res: f64 = x.iter().zip(y).map(|(xi, yi)| (yi - fit.eval(*xi)).powi(2)).sum();
    let ss_tot: f64 = y.iter().map(|yi| (yi - ymean).powi(2)).sum();
    Ok(PolyFit { r_squared: r_squared(ss_res, ss_tot), ss_res, ..fit })
}

/// R² from the residual and total sums of squares; 1 for an exact fit of
/// constant data.
pub(crate) fn r_squared(ss_res: f64, ss_tot: f64) -> f64 {
    if ss_tot > 0.0 {
        1.0 - ss_res / ss_tot
    } else if ss_res <= f64::EPSILON {
        1.0
    } else {
        0.0
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn exact_line() {
        let x: Vec<f64> = (0..10).map(|i| 0.001 * i as f64 + 0.05).collect();
        let y: Vec<f64> = x.iter().map(|v| -0.7536 * v + 0.02).collect();
        let f = fit_line(&x, &y).unwrap();
        assert!((f.slope + 0.7536).abs() < 1e-10);
        assert!((f.intercept - 0.02).abs() < 1e-12);
        assert!((f.r_squared - 1.0).abs() < 1e-12);
    }

    #[test]
    fn quadratic_derivative() {
        let x: Vec<f64> = (0..20).map(|i| i as f64 * 0.1).collect();
        let y: Vec<f64> = x.iter().map(|v| 3.0 + 2.0 * v - 0.5 * v * v).collect();
        let f = fit_polynomial(&x, &y, 2, Some(0.0)).unwrap();
        assert!((f.derivative(0.0) - 2.0).abs() < 1e-10);
        assert!((f.derivative(1.0) - 1.0).abs() < 1e-10);
        assert!((f.eval(1.5) - (3.0 + 3.0 - 0.5 * 2.25)).abs() < 1e-10);
    }

    #[test]
    fn degenerate_inputs() {
        assert!(matches!(fit_line(&[1.0, 1.0], &[0.0, 1.0]), Err(AnalysisError::Degenerate { .. })));
        assert!(matches!(fit_line(&[1.0], &[0.0]), Err(AnalysisError::TooFewPoints { .. })));
        assert!(matches!(
            fit_line(&[1.0, f64::NAN], &[0.0, 1.0]),
            Err(AnalysisError::NonFinite { what: "x", index: 1 })
        ));
    }
}
