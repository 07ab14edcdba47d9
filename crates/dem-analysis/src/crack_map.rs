//! Inter-grain distance network on the unrolled lateral surface of a
//! cylinder, the crack maps of case 3 (paper Fig. 10).
//!
//! For each initially bonded pair (i, j) with *both* grains near the lateral
//! surface — judged on the initial positions, so the same network is drawn
//! at every strain: ρ + r ≥ R − band, ρ the distance of the centre from the
//! axis, band one largest diameter by default — the map holds a segment
//! between the two grains' current centres on the unrolled surface
//! (horizontal s = θ·R with θ ∈ [0, 2π) measured from the reference
//! direction, vertical z along the axis from the axis point) and a value:
//! the current centre-to-centre distance (default) or gap
//! |x_i − x_j| − r_i − r_j. The separation threshold is, by default, the
//! mean d̄₀ of the same value over the drawn pairs in the initial state
//! ("red beyond the initial mean inter-grain distance = separation").
//!
//! A pair is counted as *separated* when its value is above the threshold
//! **and** it has opened since the initial state by more than `min_opening`
//! (default 1% of r_i + r_j). The second condition matters: the initial
//! distances are spread (overlaps differ, bonds may span small gaps), so
//! about half of the pairs are above the initial mean before any load; only
//! pairs that actually moved apart count as cracks.
//!
//! The colour scale is by default fixed by the initial state alone
//! ([`ColorRange::InitialMeanToSeparation`]): blue at d̄₀ and below, red at
//! the separation distance (threshold + mean minimum opening) and beyond.
//! Maps of one run at different strains therefore share one scale, and no
//! outlier pair can stretch it.

use nalgebra::Vector3;
use serde::{Deserialize, Serialize};

use crate::error::{check_finite, check_finite3, check_len, check_positive, AnalysisError, Result};

/// A cylinder (the sample): axis through `axis_point` along `axis_dir`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Cylinder {
    /// A point on the axis, in m (normally the centre of the bottom face:
    /// z is then measured from the bottom).
    pub axis_point: [f64; 3],
    /// Direction of the axis (normalised internally; z up: (0, 0, 1)).
    pub axis_dir: [f64; 3],
    /// Radius of the lateral surface, in m.
    pub radius: f64,
    /// Direction of θ = 0 (projected onto the plane normal to the axis).
    /// `None`: +x (or +y if the axis is along x).
    pub reference_dir: Option<[f64; 3]>,
}

impl Cylinder {
    /// A vertical cylinder of radius `radius` (m) whose bottom-face centre is
    /// at `(x, y, z_bottom)`.
    pub fn vertical(x: f64, y: f64, z_bottom: f64, radius: f64) -> Self {
        Self { axis_point: [x, y, z_bottom], axis_dir: [0.0, 0.0, 1.0], radius, reference_dir: None }
    }

    /// Orthonormal frame (e1, e2, axis) with θ measured from e1 towards e2.
    fn frame(&self) -> Result<(Vector3<f64>, Vector3<f64>, Vector3<f64>)> {
        let a = Vector3::from(self.axis_dir);
        let an = a.norm();
        if !(an.is_finite() && an > 0.0) {
            return Err(AnalysisError::InvalidParameter {
                name: "axis_dir",
                value: an,
                reason: "norm must be finite and > 0",
            });
        }
        let a = a / an;
        let mut r = match self.reference_dir {
            Some(d) => Vector3::from(d),
            None => {
                if a.x.abs() > 0.9 {
                    Vector3::y()
                } else {
                    Vector3::x()
                }
            }
        };
        r -= a * a.dot(&r);
        let rn = r.norm();
        if !(rn.is_finite() && rn > 1e-12) {
            return Err(AnalysisError::InvalidParameter {
                name: "reference_dir",
                value: rn,
                reason: "must be finite and not parallel to the axis",
            });
        }
        let e1 = r / rn;
        let e2 = a.cross(&e1);
        Ok((e1, e2, a))
    }

    /// Cylindrical coordinates (ρ, θ ∈ [0, 2π), z) of a point, in m, rad, m.
    pub fn cylindrical(&self, p: [f64; 3]) -> Result<[f64; 3]> {
        let (e1, e2, a) = self.frame()?;
        Ok(cyl(&e1, &e2, &a, &Vector3::from(self.axis_point), p))
    }
}

fn cyl(e1: &Vector3<f64>, e2: &Vector3<f64>, a: &Vector3<f64>, c: &Vector3<f64>, p: [f64; 3]) -> [f64; 3] {
    let d = Vector3::from(p) - c;
    let z = d.dot(a);
    let x = d.dot(e1);
    let y = d.dot(e2);
    let mut th = y.atan2(x);
    if th < 0.0 {
        th += std::f64::consts::TAU;
    }
    if th >= std::f64::consts::TAU {
        th = 0.0;
    }
    [(x * x + y * y).sqrt(), th, z]
}

/// What value is drawn for a pair.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
pub enum DistanceMeasure {
    /// Centre-to-centre distance |x_i − x_j|, in m.
    #[default]
    CentreDistance,
    /// Surface gap |x_i − x_j| − r_i − r_j, in m (negative = overlap).
    Gap,
}

/// The separation threshold ("red").
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, Default)]
pub enum SeparationThreshold {
    /// Mean of the value over the drawn pairs in the initial state.
    #[default]
    InitialMean,
    /// Initial mean plus this margin, in m.
    InitialMeanPlus(f64),
    /// A fixed value, in m.
    Absolute(f64),
}

/// The colour scale of the map.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, Default)]
pub enum ColorRange {
    /// Blue at the initial mean d̄₀ (and below), red at the separation
    /// distance [`CrackMap::separation`] (and beyond, saturated). Set by the
    /// initial state only: the same for every strain of a run, whatever the
    /// largest current value.
    #[default]
    InitialMeanToSeparation,
    /// Blue at the smallest value (initial or current), red at the largest
    /// current value but never below the separation threshold. Changes with
    /// the strain, and one outlying pair sets the whole scale.
    MinToMax,
    /// Blue at the smallest initial value, red at the threshold (saturated
    /// above it). Literal, but intact pairs longer than the mean are red
    /// too (about half of them).
    MinToThreshold,
    /// Fixed range (min, max), in m.
    Fixed(f64, f64),
}

/// Options of [`crack_map`].
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, Default)]
pub struct CrackMapOptions {
    /// Width of the surface band, in m: a grain is near the surface when
    /// ρ + r ≥ R − band. `None`: the largest grain diameter.
    pub surface_band: Option<f64>,
    /// Value drawn.
    pub measure: DistanceMeasure,
    /// Separation threshold.
    pub threshold: SeparationThreshold,
    /// Colour scale.
    pub color_range: ColorRange,
    /// Minimum opening (current − initial value) for a pair to count as
    /// separated, in m. `None`: 1% of r_i + r_j.
    pub min_opening: Option<f64>,
}

/// One drawn pair.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct CrackSegment {
    /// Index of the pair in the input list.
    pub pair: usize,
    /// First grain.
    pub i: usize,
    /// Second grain.
    pub j: usize,
    /// Unrolled position of grain i, (s = θ·R, z), in m; s ∈ [0, 2πR).
    pub a: [f64; 2],
    /// Unrolled position of grain j, in m, taken on the short way round: s
    /// may lie outside [0, 2πR) when the segment crosses θ = 0 (`wraps`).
    pub b: [f64; 2],
    /// Current value, in m.
    pub value: f64,
    /// Initial value, in m.
    pub initial_value: f64,
    /// Value above the separation threshold and opened by more than the
    /// minimum opening.
    pub separated: bool,
    /// The segment crosses the θ = 0 seam.
    pub wraps: bool,
    /// Mean angle of the two grains, in rad ∈ [0, 2π).
    pub theta: f64,
}

impl CrackSegment {
    /// The pieces to draw on the unrolled surface of width `circumference`
    /// (m), each from one point (s, z) to another, in m. A segment that
    /// crosses the θ = 0 seam (`wraps`) is cut where it meets the seam: one
    /// piece ends on the edge at s = 0 or 2πR, the other starts on the
    /// opposite edge at the same z, so nothing is drawn across the map.
    pub fn pieces(&self, circumference: f64) -> Vec<[[f64; 2]; 2]> {
        let (a, b) = (self.a, self.b);
        if !self.wraps || !(circumference > 0.0) {
            return vec![[a, b]];
        }
        // b lies past one edge; the seam is that edge.
        let (edge, other) = if b[0] >= circumference { (circumference, 0.0) } else { (0.0, circumference) };
        let ds = b[0] - a[0];
        let f = if ds != 0.0 { (edge - a[0]) / ds } else { 0.0 };
        let z = a[1] + f * (b[1] - a[1]);
        vec![[a, [edge, z]], [[other, z], [b[0] + other - edge, b[1]]]]
    }
}

/// Result of [`crack_map`].
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct CrackMap {
    /// Drawn pairs.
    pub segments: Vec<CrackSegment>,
    /// Measure used.
    pub measure: DistanceMeasure,
    /// Mean initial value over the drawn pairs, in m.
    pub initial_mean: f64,
    /// Separation threshold, in m.
    pub threshold: f64,
    /// Separation distance, in m: the threshold plus the mean minimum
    /// opening of the drawn pairs, the value at which a pair that starts at
    /// the initial mean counts as separated (red on the default scale).
    pub separation: f64,
    /// Lower end of the colour scale (blue), in m.
    pub color_min: f64,
    /// Upper end of the colour scale (red), in m.
    pub color_max: f64,
    /// Number of separated segments.
    pub n_separated: usize,
    /// Width of the unrolled surface 2πR, in m.
    pub circumference: f64,
    /// Cylinder radius R, in m.
    pub radius: f64,
    /// Axial extent of the drawn grains (min, max), in m.
    pub z_range: [f64; 2],
    /// Surface band used, in m.
    pub surface_band: f64,
}

impl CrackMap {
    /// Position of `value` (m) on the colour scale: 0 at [`Self::color_min`]
    /// (blue), 1 at [`Self::color_max`] (red), clamped to [0, 1] beyond
    /// them; NaN stays NaN (drawn grey).
    pub fn color_fraction(&self, value: f64) -> f64 {
        let t = (value - self.color_min) / (self.color_max - self.color_min);
        if t.is_nan() {
            t
        } else {
            t.clamp(0.0, 1.0)
        }
    }

    /// Fraction of drawn segments that are separated (0 when none drawn).
    pub fn separated_fraction(&self) -> f64 {
        if self.segments.is_empty() {
            0.0
        } else {
            self.n_separated as f64 / self.segments.len() as f64
        }
    }
}

/// The width of the surface band, m: `band` when given (it must be
/// positive), else the largest diameter of `radii` (m), as
/// [`CrackMapOptions::surface_band`] says.
pub fn surface_band(radii: &[f64], band: Option<f64>) -> Result<f64> {
    match band {
        Some(b) => {
            check_positive("surface_band", b)?;
            Ok(b)
        }
        None => Ok(2.0 * radii.iter().copied().fold(0.0, f64::max)),
    }
}

/// For each grain, whether a crack map may draw its pairs: its centre at
/// `initial_positions` (m) and its radius in `radii` (m) put it within
/// `band_m` of the lateral surface of `cylinder` (ρ + r ≥ R − band).
/// [`crack_map`] draws only the pairs of two such grains, so the grains
/// it never draws can be left out of its inputs (the band then given).
pub fn near_surface(
    initial_positions: &[[f64; 3]],
    radii: &[f64],
    cylinder: &Cylinder,
    band_m: f64,
) -> Result<Vec<bool>> {
    check_len("initial_positions", radii.len(), initial_positions.len())?;
    let (e1, e2, ax) = cylinder.frame()?;
    let c = Vector3::from(cylinder.axis_point);
    let big_r = cylinder.radius;
    Ok(initial_positions.iter().zip(radii).map(|(&p, &r)| cyl(&e1, &e2, &ax, &c, p)[0] + r >= big_r - band_m).collect())
}

/// Builds the crack map of a cylindrical sample.
///
/// * `pairs`: initially bonded pairs (grain indices);
/// * `initial_positions`: centres when the bonds were made (m), used for the
///   surface selection and the initial values;
/// * `positions`: current centres (m);
/// * `radii`: radii (m).
///
/// Errors: mismatched lengths, NaN, indices out of range, bad cylinder or
/// options. No drawn pairs is not an error (an empty map).
pub fn crack_map(
    pairs: &[[usize; 2]],
    initial_positions: &[[f64; 3]],
    positions: &[[f64; 3]],
    radii: &[f64],
    cylinder: &Cylinder,
    opts: &CrackMapOptions,
) -> Result<CrackMap> {
    let n = radii.len();
    check_len("initial_positions", n, initial_positions.len())?;
    check_len("positions", n, positions.len())?;
    check_finite3("initial_positions", initial_positions)?;
    check_finite3("positions", positions)?;
    check_finite("radii", radii)?;
    if let Some(i) = radii.iter().position(|r| *r < 0.0) {
        return Err(AnalysisError::InvalidParameter { name: "radii", value: radii[i], reason: "radii must be >= 0" });
    }
    check_positive("cylinder.radius", cylinder.radius)?;
    if !cylinder.axis_point.iter().all(|v| v.is_finite()) {
        return Err(AnalysisError::NonFinite { what: "cylinder.axis_point", index: 0 });
    }
    for (k, p) in pairs.iter().enumerate() {
        for &idx in p {
            if idx >= n {
                return Err(AnalysisError::IndexOutOfRange { what: "pairs", entry: k, index: idx, len: n });
            }
        }
    }
    let band = surface_band(radii, opts.surface_band)?;
    let near = near_surface(initial_positions, radii, cylinder, band)?;
    let (e1, e2, ax) = cylinder.frame()?;
    let c = Vector3::from(cylinder.axis_point);
    let big_r = cylinder.radius;
    let tau = std::f64::consts::TAU;
    let value = |p: &[[f64; 3]], i: usize, j: usize| -> f64 {
        let d = (Vector3::from(p[i]) - Vector3::from(p[j])).norm();
        match opts.measure {
            DistanceMeasure::CentreDistance => d,
            DistanceMeasure::Gap => d - radii[i] - radii[j],
        }
    };
    let mut segments = Vec::new();
    let mut zr = [f64::INFINITY, f64::NEG_INFINITY];
    for (k, &[i, j]) in pairs.iter().enumerate() {
        if i == j || !near[i] || !near[j] {
            continue;
        }
        let ci = cyl(&e1, &e2, &ax, &c, positions[i]);
        let cj = cyl(&e1, &e2, &ax, &c, positions[j]);
        let mut dth = cj[1] - ci[1];
        if dth > std::f64::consts::PI {
            dth -= tau;
        } else if dth < -std::f64::consts::PI {
            dth += tau;
        }
        let sb = (ci[1] + dth) * big_r;
        let mut theta = ci[1] + 0.5 * dth;
        theta = theta.rem_euclid(tau);
        zr[0] = zr[0].min(ci[2]).min(cj[2]);
        zr[1] = zr[1].max(ci[2]).max(cj[2]);
        segments.push(CrackSegment {
            pair: k,
            i,
            j,
            a: [ci[1] * big_r, ci[2]],
            b: [sb, cj[2]],
            value: value(positions, i, j),
            initial_value: value(initial_positions, i, j),
            separated: false,
            wraps: !(0.0..tau * big_r).contains(&sb),
            theta,
        });
    }
    if segments.is_empty() {
        zr = [0.0, 0.0];
    }
    let m = segments.len().max(1) as f64;
    let initial_mean = segments.iter().map(|s| s.initial_value).sum::<f64>() / m;
    let threshold = match opts.threshold {
        SeparationThreshold::InitialMean => initial_mean,
        SeparationThreshold::InitialMeanPlus(d) => {
            check_finite("threshold margin", &[d])?;
            initial_mean + d
        }
        SeparationThreshold::Absolute(t) => {
            check_finite("threshold", &[t])?;
            t
        }
    };
    if let Some(m) = opts.min_opening {
        if !(m.is_finite() && m >= 0.0) {
            return Err(AnalysisError::InvalidParameter {
                name: "min_opening",
                value: m,
                reason: "must be finite and >= 0",
            });
        }
    }
    let mut n_separated = 0;
    let mut opening_sum = 0.0;
    for s in &mut segments {
        let min_opening = opts.min_opening.unwrap_or(0.01 * (radii[s.i] + radii[s.j]));
        opening_sum += min_opening;
        s.separated = s.value > threshold && s.value - s.initial_value > min_opening;
        n_separated += s.separated as usize;
    }
    let separation = threshold + opening_sum / m;
    let (mut cmin, mut cmax) = match opts.color_range {
        ColorRange::InitialMeanToSeparation => (initial_mean.min(threshold), separation),
        ColorRange::MinToThreshold => {
            (segments.iter().map(|s| s.initial_value).fold(f64::INFINITY, f64::min), threshold)
        }
        ColorRange::MinToMax => (
            segments.iter().map(|s| s.value.min(s.initial_value)).fold(f64::INFINITY, f64::min),
            segments.iter().map(|s| s.value).fold(threshold, f64::max),
        ),
        ColorRange::Fixed(a, b) => {
            check_finite("color_range", &[a, b])?;
            (a, b)
        }
    };
    if !cmin.is_finite() || !cmax.is_finite() {
        cmin = threshold;
        cmax = threshold;
    }
    if cmax <= cmin {
        // Degenerate scale (e.g. identical initial distances): widen it so
        // that colours stay defined.
        let pad = 1e-6_f64.max(1e-3 * cmax.abs());
        cmin = cmax - pad;
        if cmin >= cmax {
            cmax = cmin + pad;
        }
    }
    Ok(CrackMap {
        segments,
        measure: opts.measure,
        initial_mean,
        threshold,
        separation,
        color_min: cmin,
        color_max: cmax,
        n_separated,
        circumference: tau * big_r,
        radius: big_r,
        z_range: zr,
        surface_band: band,
    })
}
