//! Failure-mode classification of a compressed cylinder from its broken
//! bonds (case 3, paper Fig. 11): axial (vertical) splitting, an inclined
//! shear band, a horizontal crack, or diffuse failure.
//!
//! Method:
//! 1. **Plane search.** The break positions (e.g. bond midpoints at break)
//!    are searched for the plane slab of half-width w holding the most
//!    events: for each of a fixed set of candidate normals (the three
//!    principal axes of the whole cloud, 12 horizontal directions, 12
//!    directions tilted 45° and 12 tilted 60° from the vertical), the densest
//!    window of width 2w along the normal is found, then the slab is refined
//!    by repeated PCA of its inliers (faer self-adjoint eigen-decomposition of
//!    the 3×3 covariance; the new normal is the eigenvector of the smallest
//!    eigenvalue) until the inlier set stops changing. The best slab wins.
//!    w defaults to a tenth of the cloud's middle extent, 0.1·sqrt(12·λ₂)
//!    with λ₁ ≤ λ₂ ≤ λ₃ the covariance eigenvalues of all events (≈ 0.1 D for
//!    a cylinder of diameter D); pass about 1.5 grain diameters instead when
//!    the grain size is known.
//! 2. **Planar?** The cluster is a plane when the slab holds at least
//!    `planar_fraction` (default 0.5) of the events and is thin:
//!    sqrt(λ₁/λ₂) of its inliers ≤ `max_thinness` (default 0.35). A random
//!    cloud in a cylinder puts about 0.2 of its events in the best slab.
//! 3. **Orientation.** With tilt = angle between the plane's normal and the
//!    vertical: tilt ≥ 70° (plane within 20° of vertical) ⇒ axial split;
//!    30° ≤ tilt < 70° ⇒ shear band; tilt < 30° ⇒ horizontal crack. No plane
//!    ⇒ diffuse. Fewer than `min_events` (default 10) events ⇒ undetermined.
//! 4. **Normals (optional).** The bond directions at break are summarised
//!    (mean |n_z|, fraction within 20° of horizontal, dominant direction of
//!    the orientation tensor ⟨n nᵀ⟩ and its angle to the plane normal).
//!    Horizontal normals mean vertical crack faces: for an axial split the
//!    dominant normal is close to the plane normal. They are reported and
//!    quoted in the reason; the label is decided by the geometry.

use faer::prelude::*;
use faer::Side;
use serde::{Deserialize, Serialize};

use crate::error::{check_finite3, check_len, AnalysisError, Result};

/// Options of [`classify_failure`] (angles in degrees).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct FailureModeOptions {
    /// Minimum number of events to classify (default 10).
    pub min_events: usize,
    /// Half-width of the plane slab, in m. `None`: 0.1·sqrt(12·λ₂).
    pub band_half_width: Option<f64>,
    /// Minimum fraction of events in the slab for a plane (default 0.5).
    pub planar_fraction: f64,
    /// Maximum sqrt(λ₁/λ₂) of the slab's events for a plane (default 0.35).
    pub max_thinness: f64,
    /// Tilt of the plane normal from vertical at and above which the plane is
    /// an axial split, in degrees (default 70).
    pub split_min_tilt_deg: f64,
    /// Tilt at and above which (below `split_min_tilt_deg`) the plane is a
    /// shear band, in degrees (default 30).
    pub shear_min_tilt_deg: f64,
    /// The vertical (loading) direction (default (0, 0, 1)).
    pub vertical: [f64; 3],
}

impl Default for FailureModeOptions {
    fn default() -> Self {
        Self {
            min_events: 10,
            band_half_width: None,
            planar_fraction: 0.5,
            max_thinness: 0.35,
            split_min_tilt_deg: 70.0,
            shear_min_tilt_deg: 30.0,
            vertical: [0.0, 0.0, 1.0],
        }
    }
}

/// Failure mode.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum FailureMode {
    /// Breaks concentrated on a (near-)vertical plane.
    AxialSplit,
    /// Breaks concentrated on a plane inclined 30°–70° (normal from
    /// vertical).
    ShearBand,
    /// Breaks concentrated on a near-horizontal plane.
    HorizontalCrack,
    /// No planar concentration.
    Diffuse,
    /// Too few events.
    Undetermined,
}

/// Statistics of the break normals (unit bond directions at break).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct NormalStats {
    /// Mean |n·vertical| (1/2 for isotropic normals, 0 for all horizontal).
    pub mean_abs_vertical: f64,
    /// Fraction of normals within 20° of horizontal (|n·vertical| < sin 20°;
    /// 0.34 for isotropic normals).
    pub horizontal_fraction: f64,
    /// Dominant direction: eigenvector of the largest eigenvalue of ⟨n nᵀ⟩.
    pub dominant: [f64; 3],
    /// Largest eigenvalue of ⟨n nᵀ⟩ (1/3 isotropic, 1 all parallel).
    pub dominant_weight: f64,
    /// Angle between the dominant direction and the fitted plane's normal,
    /// in degrees (0..90).
    pub angle_to_plane_normal_deg: f64,
}

/// Result of [`classify_failure`]: the label and the numbers behind it.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct FailureModeReport {
    /// The label.
    pub mode: FailureMode,
    /// Number of break events used.
    pub n_events: usize,
    /// Covariance eigenvalues of all events, ascending, in m².
    pub eigenvalues: [f64; 3],
    /// sqrt(λ₁/λ₂) of all events.
    pub thinness_all: f64,
    /// Slab half-width used, in m.
    pub band_half_width: f64,
    /// Unit normal of the best plane (z component ≥ 0).
    pub plane_normal: [f64; 3],
    /// A point of the best plane (centroid of its events), in m.
    pub plane_point: [f64; 3],
    /// Angle between the plane normal and the vertical, in degrees (90 =
    /// vertical plane).
    pub plane_tilt_deg: f64,
    /// Fraction of events within the slab.
    pub inlier_fraction: f64,
    /// sqrt(λ₁/λ₂) of the slab's events.
    pub inlier_thinness: f64,
    /// Break-normal statistics, when normals were given.
    pub normals: Option<NormalStats>,
    /// One-line explanation of the decision.
    pub reason: String,
}

#[derive(Debug, Clone, Copy)]
struct Pca {
    centroid: [f64; 3],
    /// Ascending.
    values: [f64; 3],
    /// Column k is the eigenvector of values[k].
    vectors: [[f64; 3]; 3],
}

fn pca(points: &[[f64; 3]], idx: &[usize]) -> Option<Pca> {
    if idx.is_empty() {
        return None;
    }
    let m = idx.len() as f64;
    let mut c = [0.0; 3];
    for &i in idx {
        for k in 0..3 {
            c[k] += points[i][k] / m;
        }
    }
    let cov = Mat::<f64>::from_fn(3, 3, |a, b| {
        idx.iter().map(|&i| (points[i][a] - c[a]) * (points[i][b] - c[b])).sum::<f64>() / m
    });
    let evd = cov.self_adjoint_eigen(Side::Lower).ok()?;
    let s = evd.S();
    let u = evd.U();
    let mut values = [0.0; 3];
    let mut vectors = [[0.0; 3]; 3];
    for k in 0..3 {
        values[k] = s[k].max(0.0);
        for r in 0..3 {
            vectors[k][r] = u[(r, k)];
        }
    }
    if values.iter().any(|v| !v.is_finite()) {
        return None;
    }
    Some(Pca { centroid: c, values, vectors })
}

fn dot(a: [f64; 3], b: [f64; 3]) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}

fn normalise(a: [f64; 3]) -> Option<[f64; 3]> {
    let n = dot(a, a).sqrt();
    if n.is_finite() && n > 0.0 {
        Some([a[0] / n, a[1] / n, a[2] / n])
    } else {
        None
    }
}

fn thinness(values: [f64; 3]) -> f64 {
    if values[1] > 0.0 {
        (values[0] / values[1]).sqrt()
    } else {
        1.0
    }
}

/// Densest window of width 2w of the projections onto `n`: (count, centre).
fn densest_window(points: &[[f64; 3]], n: [f64; 3], w: f64) -> (usize, f64) {
    let mut d: Vec<f64> = points.iter().map(|p| dot(*p, n)).collect();
    d.sort_by(|a, b| a.total_cmp(b));
    let (mut best, mut centre, mut j) = (0, d[0], 0);
    for i in 0..d.len() {
        while d[i] - d[j] > 2.0 * w {
            j += 1;
        }
        if i + 1 - j > best {
            best = i + 1 - j;
            centre = 0.5 * (d[i] + d[j]);
        }
    }
    (best, centre)
}

/// Refines a slab by PCA of its inliers; returns (inliers, normal, offset).
fn refine(points: &[[f64; 3]], mut n: [f64; 3], mut c: f64, w: f64) -> (Vec<usize>, [f64; 3], f64) {
    let select = |n: [f64; 3], c: f64| -> Vec<usize> {
        (0..points.len()).filter(|&i| (dot(points[i], n) - c).abs() <= w).collect()
    };
    let mut inl = select(n, c);
    for _ in 0..30 {
        if inl.len() < 3 {
            break;
        }
        let Some(p) = pca(points, &inl) else { break };
        let nn = p.vectors[0];
        let cc = dot(p.centroid, nn);
        let next = select(nn, cc);
        if next.len() < inl.len() {
            break;
        }
        let same = next == inl;
        inl = next;
        n = nn;
        c = cc;
        if same {
            break;
        }
    }
    (inl, n, c)
}

/// Classifies the failure mode from break events.
///
/// * `positions`: where the bonds broke (m), e.g. the midpoints of the pairs;
/// * `normals`: optional bond directions at break (any length, normalised
///   here; zero vectors are skipped in the statistics).
///
/// Errors: mismatched lengths, NaN, invalid options. Too few events is not
/// an error: the mode is then `Undetermined`.
pub fn classify_failure(
    positions: &[[f64; 3]],
    normals: Option<&[[f64; 3]]>,
    opts: &FailureModeOptions,
) -> Result<FailureModeReport> {
    check_finite3("positions", positions)?;
    if let Some(nr) = normals {
        check_len("normals", positions.len(), nr.len())?;
        check_finite3("normals", nr)?;
    }
    let vertical = normalise(opts.vertical).ok_or(AnalysisError::InvalidParameter {
        name: "vertical",
        value: dot(opts.vertical, opts.vertical).sqrt(),
        reason: "must be a finite non-zero vector",
    })?;
    for (name, v, ok) in [
        ("planar_fraction", opts.planar_fraction, opts.planar_fraction > 0.0 && opts.planar_fraction <= 1.0),
        ("max_thinness", opts.max_thinness, opts.max_thinness > 0.0),
        (
            "split_min_tilt_deg",
            opts.split_min_tilt_deg,
            opts.split_min_tilt_deg > opts.shear_min_tilt_deg && opts.split_min_tilt_deg <= 90.0,
        ),
        (
            "shear_min_tilt_deg",
            opts.shear_min_tilt_deg,
            opts.shear_min_tilt_deg >= 0.0 && opts.shear_min_tilt_deg < 90.0,
        ),
    ] {
        if !(v.is_finite() && ok) {
            return Err(AnalysisError::InvalidParameter {
                name,
                value: v,
                reason: "out of range (fractions in (0, 1], 0 ≤ shear tilt < split tilt ≤ 90)",
            });
        }
    }
    let n_events = positions.len();
    let mut report = FailureModeReport {
        mode: FailureMode::Undetermined,
        n_events,
        eigenvalues: [0.0; 3],
        thinness_all: 1.0,
        band_half_width: 0.0,
        plane_normal: vertical,
        plane_point: [0.0; 3],
        plane_tilt_deg: 0.0,
        inlier_fraction: 0.0,
        inlier_thinness: 1.0,
        normals: None,
        reason: String::new(),
    };
    let all: Vec<usize> = (0..n_events).collect();
    let Some(pall) = pca(positions, &all) else {
        report.reason = "no break events".into();
        return Ok(report);
    };
    report.eigenvalues = pall.values;
    report.thinness_all = thinness(pall.values);
    let w = match opts.band_half_width {
        Some(w) if w.is_finite() && w > 0.0 => w,
        Some(w) => {
            return Err(AnalysisError::InvalidParameter {
                name: "band_half_width",
                value: w,
                reason: "must be finite and > 0",
            })
        }
        None => 0.1 * (12.0 * pall.values[1]).sqrt(),
    };
    report.band_half_width = w;
    if n_events < opts.min_events.max(3) || !(w > 0.0) {
        report.reason = format!("{n_events} events, at least {} needed (or all at one point)", opts.min_events.max(3));
        return Ok(report);
    }
    // Candidate normals in a frame whose third axis is the vertical.
    let e1 = normalise(if vertical[0].abs() > 0.9 {
        [-vertical[1], vertical[0], 0.0]
    } else {
        [0.0, -vertical[2], vertical[1]]
    })
    .unwrap_or([1.0, 0.0, 0.0]);
    let e2 = [
        vertical[1] * e1[2] - vertical[2] * e1[1],
        vertical[2] * e1[0] - vertical[0] * e1[2],
        vertical[0] * e1[1] - vertical[1] * e1[0],
    ];
    let mut candidates: Vec<[f64; 3]> = pall.vectors.to_vec();
    for tilt in [90f64, 45.0, 60.0] {
        let (st, ct) = tilt.to_radians().sin_cos();
        for k in 0..12 {
            let az = (k as f64 * 30.0).to_radians() * if tilt == 90.0 { 0.5 } else { 1.0 };
            let (sa, ca) = az.sin_cos();
            candidates.push([
                st * (ca * e1[0] + sa * e2[0]) + ct * vertical[0],
                st * (ca * e1[1] + sa * e2[1]) + ct * vertical[1],
                st * (ca * e1[2] + sa * e2[2]) + ct * vertical[2],
            ]);
        }
    }
    let mut best: Option<(Vec<usize>, [f64; 3])> = None;
    for cand in candidates {
        let Some(n0) = normalise(cand) else { continue };
        let (_, c0) = densest_window(positions, n0, w);
        let (inl, n, _) = refine(positions, n0, c0, w);
        if best.as_ref().is_none_or(|(b, _)| inl.len() > b.len()) {
            best = Some((inl, n));
        }
    }
    let (inliers, mut normal) = best.unwrap_or((Vec::new(), vertical));
    if dot(normal, vertical) < 0.0 {
        normal = [-normal[0], -normal[1], -normal[2]];
    }
    let pin = pca(positions, &inliers);
    report.plane_normal = normal;
    report.plane_point = pin.map_or(pall.centroid, |p| p.centroid);
    report.inlier_thinness = pin.map_or(1.0, |p| thinness(p.values));
    report.inlier_fraction = inliers.len() as f64 / n_events as f64;
    report.plane_tilt_deg = dot(normal, vertical).abs().min(1.0).acos().to_degrees();

    if let Some(nr) = normals {
        let units: Vec<[f64; 3]> = nr.iter().filter_map(|v| normalise(*v)).collect();
        if !units.is_empty() {
            let m = units.len() as f64;
            let mean_abs_vertical = units.iter().map(|u| dot(*u, vertical).abs()).sum::<f64>() / m;
            let s20 = 20f64.to_radians().sin();
            let horizontal_fraction = units.iter().filter(|u| dot(**u, vertical).abs() < s20).count() as f64 / m;
            let t = Mat::<f64>::from_fn(3, 3, |a, b| units.iter().map(|u| u[a] * u[b]).sum::<f64>() / m);
            if let Ok(evd) = t.self_adjoint_eigen(Side::Lower) {
                let dominant = [evd.U()[(0, 2)], evd.U()[(1, 2)], evd.U()[(2, 2)]];
                report.normals = Some(NormalStats {
                    mean_abs_vertical,
                    horizontal_fraction,
                    dominant,
                    dominant_weight: evd.S()[2],
                    angle_to_plane_normal_deg: dot(dominant, normal).abs().min(1.0).acos().to_degrees(),
                });
            }
        }
    }
    let planar = report.inlier_fraction >= opts.planar_fraction && report.inlier_thinness <= opts.max_thinness;
    report.mode = if !planar {
        FailureMode::Diffuse
    } else if report.plane_tilt_deg >= opts.split_min_tilt_deg {
        FailureMode::AxialSplit
    } else if report.plane_tilt_deg >= opts.shear_min_tilt_deg {
        FailureMode::ShearBand
    } else {
        FailureMode::HorizontalCrack
    };
    let normals_note = report.normals.map_or(String::new(), |s| {
        format!(
            "; break normals: {:.0}% within 20° of horizontal, dominant normal {:.0}° from the plane normal",
            100.0 * s.horizontal_fraction,
            s.angle_to_plane_normal_deg
        )
    });
    report.reason = if planar {
        format!(
            "{:.0}% of {} events within ±{:.2} mm of a plane (≥ {:.0}% needed), thinness {:.2} (≤ {:.2}), plane normal {:.1}° from vertical{}",
            100.0 * report.inlier_fraction,
            n_events,
            1e3 * w,
            100.0 * opts.planar_fraction,
            report.inlier_thinness,
            opts.max_thinness,
            report.plane_tilt_deg,
            normals_note
        )
    } else {
        format!(
            "best plane holds {:.0}% of {} events within ±{:.2} mm (≥ {:.0}% needed), thinness {:.2} (≤ {:.2}): no planar cluster{}",
            100.0 * report.inlier_fraction,
            n_events,
            1e3 * w,
            100.0 * opts.planar_fraction,
            report.inlier_thinness,
            opts.max_thinness,
            normals_note
        )
    };
    Ok(report)
}
