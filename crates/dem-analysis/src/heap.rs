//! Case 2 (`heap`): axisymmetric surface profile h(r) of a 3-D heap, its
//! height, base radius, cone angle and power-law shape.
//!
//! Method (cases.md, case 2):
//! 1. the axis is the vertical line through the centroid of the grains
//!    (volume-weighted, i.e. weights r³; plain mean for one size), unless
//!    given;
//! 2. grains are binned in r (distance of the centre from the axis), bin
//!    width Δr; the surface point of an annulus is the top (z + r_grain) of
//!    its highest grain, at that grain's r; heights are measured from the
//!    floor (default: the lowest grain bottom);
//! 3. H is the highest surface point; the base radius R_b is where, walking
//!    outward from the peak, h first falls below the base threshold (default
//!    1.05 grain diameters: a single layer of grains lying on the floor has
//!    its top one diameter up, less any overlap, and counts as the base; an
//!    empty annulus counts as h = 0, and the profile ends with one empty
//!    annulus beyond the outermost grain), interpolated linearly between the
//!    last surface point above and the centre of the first annulus below
//!    (resolution: one bin);
//! 4. the cone angle is atan(|slope|) of a straight least-squares line
//!    through the points with r ≤ R_b and 0.15·H ≤ h ≤ 0.85·H;
//! 5. the shape is the robust fit of h(r) = H·(1 − (r/R)^n) to the points
//!    with r ≤ R_b ([`crate::curve_fit`]).

use serde::{Deserialize, Serialize};

use crate::curve_fit::{fit_power_law_profile, PowerLawFit, PowerLawOptions};
use crate::error::{
    check_finite, check_finite3, check_fraction_range, check_len, check_positive, AnalysisError, Result,
};
use crate::line_fit::{fit_line, LineFit};

/// Options of [`heap_profile`].
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct HeapProfileOptions {
    /// Width of the radial bins Δr, in m (e.g. one grain diameter).
    pub bin_width: f64,
    /// Grain diameter d, in m (sets the base threshold).
    pub grain_diameter: f64,
    /// Height below which the heap's base is reached, in m. `None`: 1.05·d.
    pub base_threshold: Option<f64>,
    /// Floor height, in m. `None`: the lowest grain bottom min(z − r).
    pub floor_z: Option<f64>,
    /// (x, y) of the vertical axis, in m. `None`: centroid of the grains.
    pub axis_xy: Option<[f64; 2]>,
    /// Lower bound of the cone fit band as a fraction of H (default 0.15).
    pub lower_fraction: f64,
    /// Upper bound of the cone fit band as a fraction of H (default 0.85).
    pub upper_fraction: f64,
    /// Options of the power-law fit.
    pub fit: PowerLawOptions,
}

impl HeapProfileOptions {
    /// Defaults of case 2: bins of one diameter, base at 1.05 d, band
    /// 15%–85%.
    pub fn new(grain_diameter: f64) -> Self {
        Self {
            bin_width: grain_diameter,
            grain_diameter,
            base_threshold: None,
            floor_z: None,
            axis_xy: None,
            lower_fraction: 0.15,
            upper_fraction: 0.85,
            fit: PowerLawOptions::default(),
        }
    }
}

/// One annulus of the radial profile.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct RadialBin {
    /// Inner radius of the annulus, in m.
    pub r_inner: f64,
    /// Outer radius of the annulus, in m.
    pub r_outer: f64,
    /// Radial position of the surface point, in m (r of the highest grain;
    /// the annulus centre when empty).
    pub r: f64,
    /// Surface height above the floor, in m (0 when empty).
    pub h: f64,
    /// Number of grains whose centre is in the annulus.
    pub count: usize,
}

/// Straight-line (cone) fit of the heap flank.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ConeFit {
    /// Line h = slope·r + intercept (m).
    pub line: LineFit,
    /// Slope angle atan(|slope|), in degrees.
    pub angle_deg: f64,
    /// Points used, (r, h) in m.
    pub points: Vec<[f64; 2]>,
}

/// Result of [`heap_profile`].
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct HeapProfile {
    /// (x, y) of the axis used, in m.
    pub axis_xy: [f64; 2],
    /// Floor height used, in m.
    pub floor_z: f64,
    /// All annuli from r = 0 to one beyond the outermost grain (empty ones
    /// have count 0 and h = 0).
    pub bins: Vec<RadialBin>,
    /// Heap height H above the floor, in m.
    pub height: f64,
    /// r of the highest surface point, in m.
    pub peak_r: f64,
    /// Base threshold used, in m.
    pub base_threshold: f64,
    /// Base radius R_b, in m.
    pub base_radius: f64,
    /// False only if the threshold is not positive relative to the profile
    /// (the profile always ends with an empty annulus, h = 0).
    pub base_reached: bool,
    /// Cone fit (`None` if fewer than 3 points in the band).
    pub cone: Option<ConeFit>,
    /// Power-law fit (`None` if it failed; see `fit_error`).
    pub power_law: Option<PowerLawFit>,
    /// Why the power-law fit failed, if it did.
    pub fit_error: Option<String>,
}

impl HeapProfile {
    /// The non-empty surface points with r ≤ R_b, as (r, h) in m (the points
    /// of the power-law fit).
    pub fn fit_points(&self) -> Vec<[f64; 2]> {
        self.bins.iter().filter(|b| b.count > 0 && b.r <= self.base_radius).map(|b| [b.r, b.h]).collect()
    }
}

/// Radial surface profile of a heap of spheres (centres in m, radii in m).
///
/// Errors: empty or mismatched inputs, NaN, non-positive bin width or grain
/// diameter, invalid fractions, a heap of zero height.
pub fn heap_profile(positions: &[[f64; 3]], radii: &[f64], opts: &HeapProfileOptions) -> Result<HeapProfile> {
    if positions.is_empty() {
        return Err(AnalysisError::Empty { what: "positions" });
    }
    check_len("radii", positions.len(), radii.len())?;
    check_finite3("positions", positions)?;
    check_finite("radii", radii)?;
    check_positive("bin_width", opts.bin_width)?;
    check_positive("grain_diameter", opts.grain_diameter)?;
    check_fraction_range("lower_fraction", opts.lower_fraction, "upper_fraction", opts.upper_fraction)?;
    if let Some(i) = radii.iter().position(|r| *r < 0.0) {
        return Err(AnalysisError::InvalidParameter { name: "radii", value: radii[i], reason: "radii must be >= 0" });
    }
    let base_threshold = opts.base_threshold.unwrap_or(1.05 * opts.grain_diameter);
    check_positive("base_threshold", base_threshold)?;
    let axis = match opts.axis_xy {
        Some(a) => {
            if !(a[0].is_finite() && a[1].is_finite()) {
                return Err(AnalysisError::InvalidParameter {
                    name: "axis_xy",
                    value: if a[0].is_finite() { a[1] } else { a[0] },
                    reason: "must be finite",
                });
            }
            a
        }
        None => {
            let (mut sx, mut sy, mut sw) = (0.0, 0.0, 0.0);
            for (p, r) in positions.iter().zip(radii) {
                let w = if *r > 0.0 { r * r * r } else { 0.0 };
                sx += w * p[0];
                sy += w * p[1];
                sw += w;
            }
            if sw > 0.0 {
                [sx / sw, sy / sw]
            } else {
                let n = positions.len() as f64;
                [positions.iter().map(|p| p[0]).sum::<f64>() / n, positions.iter().map(|p| p[1]).sum::<f64>() / n]
            }
        }
    };
    let floor = match opts.floor_z {
        Some(f) if f.is_finite() => f,
        Some(f) => return Err(AnalysisError::InvalidParameter { name: "floor_z", value: f, reason: "must be finite" }),
        None => positions.iter().zip(radii).map(|(p, r)| p[2] - r).fold(f64::INFINITY, f64::min),
    };
    let rs: Vec<f64> = positions.iter().map(|p| ((p[0] - axis[0]).powi(2) + (p[1] - axis[1]).powi(2)).sqrt()).collect();
    let rmax = rs.iter().copied().fold(0.0, f64::max);
    // One empty annulus beyond the outermost grain: the profile always ends
    // at h = 0.
    let nbins = (rmax / opts.bin_width).floor() as usize + 2;
    if nbins > 10_000_000 {
        return Err(AnalysisError::InvalidParameter {
            name: "bin_width",
            value: opts.bin_width,
            reason: "gives more than 1e7 radial bins",
        });
    }
    let mut bins: Vec<RadialBin> = (0..nbins)
        .map(|k| {
            let r_inner = k as f64 * opts.bin_width;
            RadialBin {
                r_inner,
                r_outer: r_inner + opts.bin_width,
                r: r_inner + 0.5 * opts.bin_width,
                h: 0.0,
                count: 0,
            }
        })
        .collect();
    for (i, p) in positions.iter().enumerate() {
        let k = ((rs[i] / opts.bin_width).floor() as usize).min(nbins - 1);
        let top = p[2] + radii[i] - floor;
        let b = &mut bins[k];
        if b.count == 0 || top > b.h {
            b.h = top;
            b.r = rs[i];
        }
        b.count += 1;
    }
    let (kpeak, peak) = bins
        .iter()
        .enumerate()
        .filter(|(_, b)| b.count > 0)
        .fold(None::<(usize, RadialBin)>, |acc, (k, b)| match acc {
            Some((_, a)) if a.h >= b.h => acc,
            _ => Some((k, *b)),
        })
        .ok_or(AnalysisError::Empty { what: "positions" })?;
    let height = peak.h;
    if height <= 0.0 {
        return Err(AnalysisError::Degenerate {
            what: "heap",
            reason: format!("height above the floor is {height} m"),
        });
    }
    // Base radius: first bin beyond the peak below the threshold.
    let mut base_radius = bins[nbins - 1].r_outer;
    let mut base_reached = false;
    for k in kpeak + 1..nbins {
        if bins[k].h < base_threshold {
            // Between the last surface point above and the centre of the
            // first annulus below (whose highest grain is arbitrary when a
            // whole floor layer ties at one diameter).
            let (a, b) = (bins[k - 1], bins[k]);
            let rb = 0.5 * (b.r_inner + b.r_outer);
            base_radius = if a.h > b.h {
                let s = ((a.h - base_threshold) / (a.h - b.h)).clamp(0.0, 1.0);
                a.r + s * (rb - a.r)
            } else {
                rb
            };
            base_reached = true;
            break;
        }
    }
    if height < base_threshold {
        base_radius = peak.r;
    }
    let lo = opts.lower_fraction * height;
    let hi = opts.upper_fraction * height;
    let band: Vec<[f64; 2]> = bins
        .iter()
        .filter(|b| b.count > 0 && b.r <= base_radius && b.r >= peak.r && b.h >= lo && b.h <= hi)
        .map(|b| [b.r, b.h])
        .collect();
    let cone = if band.len() >= 3 {
        let x: Vec<f64> = band.iter().map(|p| p[0]).collect();
        let y: Vec<f64> = band.iter().map(|p| p[1]).collect();
        fit_line(&x, &y).ok().map(|line| ConeFit { angle_deg: line.angle_deg(), line, points: band })
    } else {
        None
    };
    let mut profile = HeapProfile {
        axis_xy: axis,
        floor_z: floor,
        bins,
        height,
        peak_r: peak.r,
        base_threshold,
        base_radius,
        base_reached,
        cone,
        power_law: None,
        fit_error: None,
    };
    let pts = profile.fit_points();
    let r: Vec<f64> = pts.iter().map(|p| p[0]).collect();
    let h: Vec<f64> = pts.iter().map(|p| p[1]).collect();
    match fit_power_law_profile(&r, &h, &opts.fit) {
        Ok(f) => profile.power_law = Some(f),
        Err(e) => profile.fit_error = Some(e.to_string()),
    }
    Ok(profile)
}
