//! Robust fit of the heap profile `h(r) = H·(1 − (r/R)^n)` (case 2).
//!
//! For a fixed exponent n the model is linear in (a, b) = (H, −H/R^n):
//! `h = a + b·r^n`, solved in closed form by weighted least squares (a
//! 2-column QR with faer). The exponent is found by a 1-D search over ln n
//! (a grid, then golden-section refinement around the best grid point), so
//! there is no starting guess to get wrong and no local minimum in (H, R).
//! Robustness to noisy bins: iteratively reweighted least squares, with
//! Huber weights for the first iterations and Tukey bisquare weights after
//! them, the residual scale being 1.4826 × the median absolute residual.
//! A bin far off the curve (a perched grain, an empty annulus near the axis)
//! ends with weight zero and does not move the fit.

use faer::prelude::*;
use serde::{Deserialize, Serialize};

use crate::error::{check_finite, check_len, AnalysisError, Result};
use crate::line_fit::r_squared;

/// Options of [`fit_power_law_profile`].
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct PowerLawOptions {
    /// Smallest exponent searched (default 0.1).
    pub n_min: f64,
    /// Largest exponent searched (default 10).
    pub n_max: f64,
    /// Number of grid points in ln n before refinement (default 121).
    pub grid_points: usize,
    /// Reweight the points to reject outliers (default true). `false` gives
    /// the plain least-squares fit.
    pub robust: bool,
    /// Maximum number of reweighting iterations (default 30).
    pub max_iterations: usize,
}

impl Default for PowerLawOptions {
    fn default() -> Self {
        Self { n_min: 0.1, n_max: 10.0, grid_points: 121, robust: true, max_iterations: 30 }
    }
}

/// Result of [`fit_power_law_profile`]: `h(r) = H·(1 − (r/R)^n)`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct PowerLawFit {
    /// H, height at r = 0, in m (units of h).
    pub height: f64,
    /// R, radius where the curve reaches zero, in m (units of r).
    pub radius: f64,
    /// Exponent n (1 = cone, > 1 = rounded top, < 1 = cusped top).
    pub exponent: f64,
    /// R² of the fit over all points, unweighted.
    pub r_squared: f64,
    /// R² over the points kept by the robust weights (weight ≥ 0.5).
    pub r_squared_inliers: f64,
    /// Root-mean-square residual over all points, in m.
    pub rms_residual: f64,
    /// Number of points given.
    pub n_points: usize,
    /// Number of points whose final robust weight is below 0.5 (outliers).
    pub n_outliers: usize,
    /// Reweighting iterations performed.
    pub iterations: usize,
}

impl PowerLawFit {
    /// Model value at radius `r` (m); negative beyond `radius`, `height` at
    /// r ≤ 0.
    pub fn eval(&self, r: f64) -> f64 {
        if r <= 0.0 {
            return self.height;
        }
        self.height * (1.0 - (r / self.radius).powf(self.exponent))
    }
}

/// Fits `h(r) = H·(1 − (r/R)^n)` to the points (r_i, h_i) (any consistent
/// length unit, normally m).
///
/// Errors: mismatched or non-finite inputs, negative r, fewer than 4 points or
/// 3 distinct positive radii, invalid options, or a profile that does not
/// decrease with r for any n in the searched range.
pub fn fit_power_law_profile(r: &[f64], h: &[f64], opts: &PowerLawOptions) -> Result<PowerLawFit> {
    check_len("h", r.len(), h.len())?;
    check_finite("r", r)?;
    check_finite("h", h)?;
    if r.len() < 4 {
        return Err(AnalysisError::TooFewPoints { what: "power-law profile fit", needed: 4, got: r.len() });
    }
    if let Some(i) = r.iter().position(|v| *v < 0.0) {
        return Err(AnalysisError::InvalidParameter { name: "r", value: r[i], reason: "radii must be >= 0" });
    }
    if !(opts.n_min.is_finite() && opts.n_min > 0.0) {
        return Err(AnalysisError::InvalidParameter {
            name: "n_min",
            value: opts.n_min,
            reason: "must be finite and > 0",
        });
    }
    if !(opts.n_max.is_finite() && opts.n_max > opts.n_min) {
        return Err(AnalysisError::InvalidParameter {
            name: "n_max",
            value: opts.n_max,
            reason: "must be finite and > n_min",
        });
    }
    let rmax = r.iter().copied().fold(0.0, f64::max);
    let mut pos: Vec<f64> = r.iter().copied().filter(|v| *v > 0.0).collect();
    pos.sort_by(|a, b| a.total_cmp(b));
    pos.dedup_by(|a, b| (*a - *b).abs() <= 1e-12 * rmax);
    if pos.len() < 3 {
        return Err(AnalysisError::Degenerate {
            what: "r",
            reason: format!("{} distinct positive radii, need 3", pos.len()),
        });
    }
    let t: Vec<f64> = r.iter().map(|v| v / rmax).collect();
    let n = r.len();
    let mut w = vec![1.0; n];
    let grid = opts.grid_points.max(5);
    let (lmin, lmax) = (opts.n_min.ln(), opts.n_max.ln());

    let mut best = search_exponent(&t, h, &w, lmin, lmax, grid).ok_or_else(|| AnalysisError::Degenerate {
        what: "h",
        reason: "the profile does not decrease with r for any exponent in range".into(),
    })?;
    let mut iterations = 0;
    if opts.robust {
        for it in 0..opts.max_iterations {
            let res: Vec<f64> = (0..n).map(|i| h[i] - best.eval(t[i])).collect();
            let mut abs: Vec<f64> = res.iter().map(|e| e.abs()).collect();
            abs.sort_by(|a, b| a.total_cmp(b));
            let scale = 1.4826 * median_sorted(&abs);
            let hscale = h.iter().map(|v| v.abs()).fold(0.0, f64::max);
            if !(scale > 1e-12 * hscale.max(f64::MIN_POSITIVE)) {
                break;
            }
            let huber = it < 3;
            let new_w: Vec<f64> = res
                .iter()
                .map(|e| {
                    if huber {
                        let k = 1.345 * scale;
                        if e.abs() <= k {
                            1.0
                        } else {
                            k / e.abs()
                        }
                    } else {
                        let c = 4.685 * scale;
                        let u = e / c;
                        if u.abs() < 1.0 {
                            (1.0 - u * u).powi(2)
                        } else {
                            0.0
                        }
                    }
                })
                .collect();
            if new_w.iter().filter(|v| **v > 0.0).count() < 4 {
                break;
            }
            iterations = it + 1;
            let Some(next) = search_exponent(&t, h, &new_w, lmin, lmax, grid) else {
                break;
            };
            let change = (next.ln_n - best.ln_n).abs();
            w = new_w;
            best = next;
            if !huber && change < 1e-9 {
                break;
            }
        }
    }
    let exponent = best.ln_n.exp();
    let height = best.a;
    let radius = rmax * (best.a / -best.b).powf(1.0 / exponent);
    let fit = PowerLawFit {
        height,
        radius,
        exponent,
        r_squared: 0.0,
        r_squared_inliers: 0.0,
        rms_residual: 0.0,
        n_points: n,
        n_outliers: w.iter().filter(|v| **v < 0.5).count(),
        iterations,
    };
    let stats = |keep: &dyn Fn(usize) -> bool| -> (f64, f64, usize) {
        let idx: Vec<usize> = (0..n).filter(|i| keep(*i)).collect();
        let m = idx.len().max(1) as f64;
        let mean = idx.iter().map(|i| h[*i]).sum::<f64>() / m;
        let ss_res: f64 = idx.iter().map(|i| (h[*i] - fit.eval(r[*i])).powi(2)).sum();
        let ss_tot: f64 = idx.iter().map(|i| (h[*i] - mean).powi(2)).sum();
        (ss_res, ss_tot, idx.len())
    };
    let (ss_res, ss_tot, _) = stats(&|_| true);
    let (ss_res_in, ss_tot_in, _) = stats(&|i| w[i] >= 0.5);
    Ok(PowerLawFit {
        r_squared: r_squared(ss_res, ss_tot),
        r_squared_inliers: r_squared(ss_res_in, ss_tot_in),
        rms_residual: (ss_res / n as f64).sqrt(),
        ..fit
    })
}

/// Linear sub-problem at fixed exponent: h ≈ a + b·t^n.
#[derive(Debug, Clone, Copy)]
struct Sub {
    ln_n: f64,
    a: f64,
    b: f64,
    sse: f64,
}

impl Sub {
    fn eval(&self, t: f64) -> f64 {
        if t <= 0.0 {
            self.a
        } else {
            self.a + self.b * t.powf(self.ln_n.exp())
        }
    }
}

/// Weighted least squares for (a, b) at exponent exp(ln_n); `None` if the
/// solution is not a decreasing profile with positive height.
fn solve_fixed(t: &[f64], h: &[f64], w: &[f64], ln_n: f64) -> Option<Sub> {
    let nexp = ln_n.exp();
    let idx: Vec<usize> = (0..t.len()).filter(|i| w[*i] > 0.0).collect();
    if idx.len() < 2 {
        return None;
    }
    let m = idx.len();
    let a = Mat::<f64>::from_fn(m, 2, |row, col| {
        let i = idx[row];
        let sw = w[i].sqrt();
        if col == 0 {
            sw
        } else {
            sw * t[i].powf(nexp)
        }
    });
    let rhs = Mat::<f64>::from_fn(m, 1, |row, _| {
        let i = idx[row];
        w[i].sqrt() * h[i]
    });
    let sol = a.col_piv_qr().solve_lstsq(&rhs);
    let (ca, cb) = (sol[(0, 0)], sol[(1, 0)]);
    if !(ca.is_finite() && cb.is_finite()) || ca <= 0.0 || cb >= 0.0 {
        return None;
    }
    let sse = idx.iter().map(|&i| w[i] * (h[i] - ca - cb * t[i].powf(nexp)).powi(2)).sum();
    Some(Sub { ln_n, a: ca, b: cb, sse })
}

/// Grid over ln n, then golden-section refinement around the best node.
fn search_exponent(t: &[f64], h: &[f64], w: &[f64], lmin: f64, lmax: f64, grid: usize) -> Option<Sub> {
    let step = (lmax - lmin) / (grid - 1) as f64;
    let mut best: Option<(usize, Sub)> = None;
    for k in 0..grid {
        let l = lmin + step * k as f64;
        if let Some(s) = solve_fixed(t, h, w, l) {
            if best.as_ref().is_none_or(|(_, b)| s.sse < b.sse) {
                best = Some((k, s));
            }
        }
    }
    let (k, mut sbest) = best?;
    let mut lo = lmin + step * (k.saturating_sub(1)) as f64;
    let mut hi = (lmin + step * (k + 1) as f64).min(lmax);
    let gr = 0.5 * (5f64.sqrt() - 1.0);
    let f = |l: f64| solve_fixed(t, h, w, l);
    let mut x1 = hi - gr * (hi - lo);
    let mut x2 = lo + gr * (hi - lo);
    let mut f1 = f(x1);
    let mut f2 = f(x2);
    let cost = |s: &Option<Sub>| s.map_or(f64::INFINITY, |s| s.sse);
    for _ in 0..80 {
        if hi - lo < 1e-12 {
            break;
        }
        if cost(&f1) < cost(&f2) {
            hi = x2;
            x2 = x1;
            f2 = f1;
            x1 = hi - gr * (hi - lo);
            f1 = f(x1);
        } else {
            lo = x1;
            x1 = x2;
            f1 = f2;
            x2 = lo + gr * (hi - lo);
            f2 = f(x2);
        }
    }
    for cand in [f1, f2].into_iter().flatten() {
        if cand.sse < sbest.sse {
            sbest = cand;
        }
    }
    Some(sbest)
}

pub(crate) fn median_sorted(v: &[f64]) -> f64 {
    if v.is_empty() {
        return 0.0;
    }
    let m = v.len() / 2;
    if v.len() % 2 == 1 {
        v[m]
    } else {
        0.5 * (v[m - 1] + v[m])
    }
}
