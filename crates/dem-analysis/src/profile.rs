//! Case 1 (`repose`): free-surface profile of a quasi-2-D pile and its angle
//! of repose on each flank.
//!
//! Method (cases.md, case 1):
//! 1. bin the grains along x (bin width given, normally one diameter); the
//!    surface point of a bin is the top (z + r) of its highest grain, placed
//!    at that grain's x (the top of a sphere is right above its centre);
//! 2. the peak is the highest surface point; the pile height H is its height
//!    above the floor; the left flank is the surface left of the peak, the
//!    right flank the surface right of it;
//! 3. on each flank, the surface points whose height above the floor lies in
//!    [0.15·H, 0.85·H] (the fractions are options) are fitted by a straight
//!    least-squares line z = a·x + b; the angle is atan(|a|).

use serde::{Deserialize, Serialize};

use crate::error::{
    check_finite, check_finite3, check_fraction_range, check_len, check_positive, AnalysisError, Result,
};
use crate::line_fit::{fit_line, LineFit};

/// Options of [`pile_profile`].
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct PileProfileOptions {
    /// Bin width along x, in m (one grain diameter in case 1).
    pub bin_width: f64,
    /// Height of the floor, in m. `None`: the lowest grain bottom, min(z − r)
    /// (the floor when grains rest on it).
    pub floor_z: Option<f64>,
    /// Lower bound of the fitted band, as a fraction of the pile height
    /// (default 0.15).
    pub lower_fraction: f64,
    /// Upper bound of the fitted band, as a fraction of the pile height
    /// (default 0.85).
    pub upper_fraction: f64,
    /// Minimum number of surface points in the band for a flank to be fitted
    /// (default 3, at least 2).
    pub min_points: usize,
}

impl PileProfileOptions {
    /// Defaults of case 1 with the given bin width (m).
    pub fn new(bin_width: f64) -> Self {
        Self { bin_width, floor_z: None, lower_fraction: 0.15, upper_fraction: 0.85, min_points: 3 }
    }
}

/// One point of the binned free surface.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct SurfacePoint {
    /// Bin index (bin k covers [x_min + k·w, x_min + (k+1)·w)).
    pub bin: usize,
    /// Horizontal position of the surface point, in m (x of the grain whose
    /// top is highest in the bin; for plain surface points, their x).
    pub x: f64,
    /// Absolute height of the surface point (top of the highest grain), in m.
    pub z: f64,
    /// Index of that grain (or point) in the input.
    pub index: usize,
}

/// Which flank of the pile.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum Flank {
    /// x below the peak.
    Left,
    /// x above the peak.
    Right,
}

/// Straight-line fit of one flank.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct FlankFit {
    /// Which flank.
    pub flank: Flank,
    /// Line z = slope·x + intercept (x, z in m, absolute).
    pub line: LineFit,
    /// Angle of repose atan(|slope|), in degrees.
    pub angle_deg: f64,
    /// The surface points used in the fit, (x, z) in m.
    pub points: Vec<[f64; 2]>,
}

/// Result of [`pile_profile`].
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PileProfile {
    /// Bin width used, in m.
    pub bin_width: f64,
    /// Floor height used, in m.
    pub floor_z: f64,
    /// The binned surface (non-empty bins only), ordered by x.
    pub surface: Vec<SurfacePoint>,
    /// x of the peak, in m.
    pub peak_x: f64,
    /// Absolute height of the peak, in m.
    pub peak_z: f64,
    /// Pile height above the floor, in m.
    pub height: f64,
    /// Lower and upper bounds of the fitted band, absolute heights in m.
    pub band_z: [f64; 2],
    /// Fit of the left flank (`None` if it has fewer than `min_points`
    /// points in the band or they are degenerate).
    pub left: Option<FlankFit>,
    /// Fit of the right flank (same rule).
    pub right: Option<FlankFit>,
    /// Mean of the available flank angles, in degrees (`None` if neither).
    pub mean_angle_deg: Option<f64>,
}

/// Extracts the surface profile of a pile of spheres and fits both flanks.
///
/// `positions` are sphere centres (m), `radii` their radii (m). Grains are
/// binned over their whole x range; y is ignored (filter the grains first to
/// restrict the slab).
///
/// Errors: empty or mismatched inputs, NaN, non-positive bin width or radii
/// below zero, invalid fractions, a pile of zero height.
pub fn pile_profile(positions: &[[f64; 3]], radii: &[f64], opts: &PileProfileOptions) -> Result<PileProfile> {
    if positions.is_empty() {
        return Err(AnalysisError::Empty { what: "positions" });
    }
    check_len("radii", positions.len(), radii.len())?;
    check_finite3("positions", positions)?;
    check_finite("radii", radii)?;
    if let Some(i) = radii.iter().position(|r| *r < 0.0) {
        return Err(AnalysisError::InvalidParameter { name: "radii", value: radii[i], reason: "radii must be >= 0" });
    }
    let floor = match opts.floor_z {
        Some(f) => f,
        None => positions.iter().zip(radii).map(|(p, r)| p[2] - r).fold(f64::INFINITY, f64::min),
    };
    let xs: Vec<f64> = positions.iter().map(|p| p[0]).collect();
    let tops: Vec<f64> = positions.iter().zip(radii).map(|(p, r)| p[2] + r).collect();
    profile_from_tops(&xs, &tops, floor, opts)
}

/// Same as [`pile_profile`] for surface points given directly as (x, z) in m
/// (e.g. a measured contour). `floor_z` is the floor height (m); if `None` in
/// the options, the lowest point is taken as the floor.
pub fn pile_profile_from_points(points: &[[f64; 2]], opts: &PileProfileOptions) -> Result<PileProfile> {
    if points.is_empty() {
        return Err(AnalysisError::Empty { what: "points" });
    }
    let xs: Vec<f64> = points.iter().map(|p| p[0]).collect();
    let zs: Vec<f64> = points.iter().map(|p| p[1]).collect();
    check_finite("points.x", &xs)?;
    check_finite("points.z", &zs)?;
    let floor = opts.floor_z.unwrap_or_else(|| zs.iter().copied().fold(f64::INFINITY, f64::min));
    profile_from_tops(&xs, &zs, floor, opts)
}

/// Bins `tops` along `xs` and keeps the highest top per bin.
pub(crate) fn bin_highest(xs: &[f64], tops: &[f64], origin: f64, width: f64) -> Vec<SurfacePoint> {
    let xmax = xs.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    let nbins = (((xmax - origin) / width).floor() as usize).saturating_add(1);
    let mut best: Vec<Option<SurfacePoint>> = vec![None; nbins.min(10_000_000)];
    for (i, (&x, &t)) in xs.iter().zip(tops).enumerate() {
        let k = (((x - origin) / width).floor().max(0.0) as usize).min(best.len() - 1);
        let replace = match &best[k] {
            None => true,
            Some(s) => t > s.z,
        };
        if replace {
            best[k] = Some(SurfacePoint { bin: k, x, z: t, index: i });
        }
    }
    best.into_iter().flatten().collect()
}

fn profile_from_tops(xs: &[f64], tops: &[f64], floor: f64, opts: &PileProfileOptions) -> Result<PileProfile> {
    check_positive("bin_width", opts.bin_width)?;
    check_fraction_range("lower_fraction", opts.lower_fraction, "upper_fraction", opts.upper_fraction)?;
    if !floor.is_finite() {
        return Err(AnalysisError::InvalidParameter { name: "floor_z", value: floor, reason: "must be finite" });
    }
    let xmin = xs.iter().copied().fold(f64::INFINITY, f64::min);
    let xmax = xs.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    if (xmax - xmin) / opts.bin_width > 1.0e7 {
        return Err(AnalysisError::InvalidParameter {
            name: "bin_width",
            value: opts.bin_width,
            reason: "gives more than 1e7 bins over the x range",
        });
    }
    let surface = bin_highest(xs, tops, xmin, opts.bin_width);
    // Peak: highest surface point (first one on ties).
    let mut peak = surface[0];
    for s in &surface {
        if s.z > peak.z {
            peak = *s;
        }
    }
    let height = peak.z - floor;
    if height <= 0.0 {
        return Err(AnalysisError::Degenerate {
            what: "pile",
            reason: format!("height above the floor is {height} m"),
        });
    }
    let lo = floor + opts.lower_fraction * height;
    let hi = floor + opts.upper_fraction * height;
    let min_points = opts.min_points.max(2);
    let fit_side = |flank: Flank| -> Option<FlankFit> {
        let pts: Vec<[f64; 2]> = surface
            .iter()
            .filter(|s| match flank {
                Flank::Left => s.x < peak.x,
                Flank::Right => s.x > peak.x,
            })
            .filter(|s| s.z >= lo && s.z <= hi)
            .map(|s| [s.x, s.z])
            .collect();
        if pts.len() < min_points {
            return None;
        }
        let x: Vec<f64> = pts.iter().map(|p| p[0]).collect();
        let z: Vec<f64> = pts.iter().map(|p| p[1]).collect();
        let line = fit_line(&x, &z).ok()?;
        Some(FlankFit { flank, angle_deg: line.angle_deg(), line, points: pts })
    };
    let left = fit_side(Flank::Left);
    let right = fit_side(Flank::Right);
    let mean_angle_deg = match (&left, &right) {
        (Some(l), Some(r)) => Some(0.5 * (l.angle_deg + r.angle_deg)),
        (Some(l), None) => Some(l.angle_deg),
        (None, Some(r)) => Some(r.angle_deg),
        (None, None) => None,
    };
    Ok(PileProfile {
        bin_width: opts.bin_width,
        floor_z: floor,
        surface,
        peak_x: peak.x,
        peak_z: peak.z,
        height,
        band_z: [lo, hi],
        left,
        right,
        mean_angle_deg,
    })
}
