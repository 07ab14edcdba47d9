//! Mass properties (mass, centre of mass, inertia tensor, principal frame) of
//! clumps: rigid bodies made of overlapping or touching spheres of a single
//! density.
//!
//! All quantities are SI: lengths in m, density in kg/m³, mass in kg, inertia
//! in kg·m².
//!
//! # Method
//!
//! The body occupies the *union* of its member spheres, so overlapping regions
//! must be counted once. The volume moments (∫1, ∫x, ∫x xᵀ over the union) are
//! computed as
//!
//! ```text
//! ∫_union g dV = Σ_i ∫_sphere_i g dV − ∫ (n(x) − 1)₊ g dV
//! ```
//!
//! where `n(x)` is the number of member spheres covering the point `x`.
//!
//! 1. Members that lie entirely inside another member are dropped first
//!    (exactly, they add nothing to the union).
//! 2. The first term is evaluated analytically for every remaining sphere
//!    (`V = 4/3 π r³`, first moment `V c`, second moment `V (c cᵀ + r²/5 𝟙)`).
//! 3. The second term (the "excess", non-zero only where members overlap) is
//!    integrated numerically, and only if some pair overlaps: over the (x, y)
//!    bounding rectangle of the pairwise overlap regions a regular grid of
//!    columns is laid out (midpoint rule in x and y, cell size ≈ r_min / 256
//!    where r_min is the smallest radius of an overlapping member, coarsened
//!    if needed so that at most [`MAX_COLUMNS`] columns are used). Along each
//!    column (the z direction) the chords of the member spheres are
//!    intervals, and `(n − 1)₊` is piecewise constant along z; it is obtained
//!    by an event sweep over the sorted chord end points and `∫1, ∫z, ∫z²` are
//!    integrated *exactly* per column.
//!
//! Because only the (small) overlap correction is integrated numerically,
//! the result is exact for non-overlapping members and very accurate
//! otherwise: for two equal spheres overlapping by half a radius (centre
//! distance 1.5 r) the measured relative error is ~8e-7 in volume and
//! ~6e-7 in the principal moments (see the tests), at a run time of ~1 ms;
//! 3–10 heavily overlapping members take a few to ~30 ms. When the column
//! cap coarsens the grid (very small members overlapping far apart from
//! each other) the error grows, but it only affects the small overlap
//! correction.
//!
//! The principal moments and axes come from the symmetric eigen-decomposition
//! of the inertia tensor computed with `faer`.

use nalgebra::{Matrix3, Rotation3, UnitQuaternion, Vector3};
use std::f64::consts::PI;

/// Relative tolerance (dimensionless) used to decide whether two members
/// overlap: members `i`, `j` at centre distance `d` (m) overlap when
/// `d < (r_i + r_j)(1 − OVERLAP_RELATIVE_TOLERANCE)`, so that exactly
/// touching spheres do not count as overlapping. The same relative tolerance
/// (relative to the larger radius) is used to decide that one member lies
/// entirely inside another.
pub const OVERLAP_RELATIVE_TOLERANCE: f64 = 1e-9;

/// Target number of grid cells (dimensionless) per smallest overlapping
/// member radius along x and y for the numerical overlap correction.
pub const GRID_CELLS_PER_MIN_RADIUS: f64 = 256.0;

/// Upper bound on the number of (x, y) columns (dimensionless count) used by
/// the numerical overlap correction; the grid is coarsened beyond it to keep
/// the run time bounded.
pub const MAX_COLUMNS: usize = 2_000_000;

/// Mass properties of a rigid body made of spheres of one density.
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct MassProperties {
    /// Total mass of the union of the member spheres, kg.
    pub mass_kg: f64,
    /// Centre of mass, world frame, m.
    pub centroid_m: Vector3<f64>,
    /// Inertia tensor about the centre of mass, world axes, kg·m².
    /// Symmetric positive definite.
    pub inertia_kg_m2: Matrix3<f64>,
    /// Principal moments of inertia about the centre of mass, in ascending
    /// order, kg·m².
    pub principal_moments_kg_m2: Vector3<f64>,
    /// Rotation from the body (principal) frame to the world frame
    /// (dimensionless). The columns of its rotation matrix `R` are the
    /// principal axes (world frame) in the order of
    /// [`principal_moments_kg_m2`](Self::principal_moments_kg_m2); the frame is
    /// right-handed and `Rᵀ · inertia_kg_m2 · R` is diagonal. For degenerate
    /// moments (a single sphere, symmetric shapes) any such frame is returned.
    pub principal_axes: UnitQuaternion<f64>,
}

/// Errors of [`clump_mass_properties`].
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum MassPropertiesError {
    /// No member spheres were given.
    #[error("a clump needs at least one member sphere")]
    NoMembers,
    /// The centre and radius slices have different lengths.
    #[error("{centers} member centres but {radii} member radii")]
    LengthMismatch {
        /// Number of centres given.
        centers: usize,
        /// Number of radii given.
        radii: usize,
    },
    /// A member radius (m) is not a finite positive number.
    #[error("member {index} has invalid radius {value} m (must be finite and > 0)")]
    BadRadius {
        /// Index of the member.
        index: usize,
        /// The offending radius, m.
        value: f64,
    },
    /// The density (kg/m³) is not a finite positive number.
    #[error("invalid density {0} kg/m^3 (must be finite and > 0)")]
    BadDensity(f64),
    /// A member centre has a non-finite (NaN or infinite) coordinate.
    #[error("member {index} has a non-finite centre")]
    NonFinite {
        /// Index of the member.
        index: usize,
    },
    /// The computed mass properties are not finite (the inputs overflow `f64`).
    #[error("mass properties overflow (non-finite result)")]
    NonFiniteResult,
    /// The symmetric eigen-decomposition of the inertia tensor did not converge.
    #[error("eigen-decomposition of the inertia tensor did not converge")]
    EigenDecomposition,
}

/// Returns `true` if any pair of member spheres overlaps, i.e. has centre
/// distance `d < (r_i + r_j)(1 − 1e-9)` (lengths in m); exactly touching
/// spheres do not count (see [`OVERLAP_RELATIVE_TOLERANCE`]).
///
/// A member lying entirely inside another one counts as overlapping. Only the
/// first `min(centers_m.len(), radii_m.len())` members are considered; pairs
/// involving NaN values never count as overlapping. Never panics.
pub fn members_overlap(centers_m: &[Vector3<f64>], radii_m: &[f64]) -> bool {
    let n = centers_m.len().min(radii_m.len());
    (0..n).any(|i| (i + 1..n).any(|j| pair_overlaps(&centers_m[i], radii_m[i], &centers_m[j], radii_m[j])))
}

fn pair_overlaps(ci: &Vector3<f64>, ri: f64, cj: &Vector3<f64>, rj: f64) -> bool {
    let s = (ri + rj) * (1.0 - OVERLAP_RELATIVE_TOLERANCE);
    (ci - cj).norm_squared() < s * s
}

/// Computes the mass properties of the union of the spheres with centres
/// `centers_m` (m, world frame) and radii `radii_m` (m), made of a material of
/// density `density_kg_m3` (kg/m³).
///
/// Overlapping regions are counted once (see the module documentation for
/// the method and its accuracy); non-overlapping members are summed exactly.
///
/// # Errors
///
/// [`MassPropertiesError::NoMembers`] for empty input,
/// [`MassPropertiesError::LengthMismatch`] for slices of different lengths,
/// [`MassPropertiesError::BadRadius`] for a non-positive, NaN or infinite
/// radius, [`MassPropertiesError::BadDensity`] for a non-positive, NaN or
/// infinite density, [`MassPropertiesError::NonFinite`] for a non-finite
/// centre, and [`MassPropertiesError::NonFiniteResult`] /
/// [`MassPropertiesError::EigenDecomposition`] if the result overflows or the
/// eigen-solver fails. Never panics.
pub fn clump_mass_properties(
    centers_m: &[Vector3<f64>],
    radii_m: &[f64],
    density_kg_m3: f64,
) -> Result<MassProperties, MassPropertiesError> {
    validate(centers_m, radii_m, density_kg_m3)?;

    // Work relative to the mean of the centres for numerical conditioning.
    let n = centers_m.len();
    let reference = centers_m.iter().fold(Vector3::zeros(), |acc, c| acc + c) / n as f64;
    let local: Vec<Vector3<f64>> = centers_m.iter().map(|c| c - reference).collect();

    // Drop members entirely contained in another (kept) member.
    let mut kept = vec![true; n];
    for i in 0..n {
        for j in 0..n {
            if i == j || !kept[j] {
                continue;
            }
            let d = (local[i] - local[j]).norm();
            if d + radii_m[i] <= radii_m[j] * (1.0 + OVERLAP_RELATIVE_TOLERANCE) {
                kept[i] = false;
                break;
            }
        }
    }
    let spheres: Vec<Sphere> = (0..n).filter(|&i| kept[i]).map(|i| Sphere { c: local[i], r: radii_m[i] }).collect();

    // Volume moments of the union: V (m³), ∫p dV (m⁴), ∫p pᵀ dV (m⁵).
    let mut moments = VolumeMoments::default();
    for s in &spheres {
        let v = 4.0 / 3.0 * PI * s.r.powi(3);
        moments.v += v;
        moments.first += v * s.c;
        moments.second += v * (s.c * s.c.transpose() + Matrix3::from_diagonal_element(s.r * s.r / 5.0));
    }
    let excess = overlap_excess(&spheres);
    moments.v -= excess.v;
    moments.first -= excess.first;
    moments.second -= excess.second;

    let rho = density_kg_m3;
    let mass_kg = rho * moments.v;
    let c_local = moments.first / moments.v;
    // Second moment about the centroid (covariance), kg·m².
    let cov = rho * (moments.second - moments.v * c_local * c_local.transpose());
    let mut inertia = Matrix3::from_diagonal_element(cov.trace()) - cov;
    inertia = 0.5 * (inertia + inertia.transpose());
    let centroid_m = c_local + reference;

    if !mass_kg.is_finite()
        || mass_kg <= 0.0
        || centroid_m.iter().any(|x| !x.is_finite())
        || inertia.iter().any(|x| !x.is_finite())
    {
        return Err(MassPropertiesError::NonFiniteResult);
    }

    let (principal_moments_kg_m2, principal_axes) = principal_frame(&inertia)?;
    Ok(MassProperties { mass_kg, centroid_m, inertia_kg_m2: inertia, principal_moments_kg_m2, principal_axes })
}

fn validate(centers_m: &[Vector3<f64>], radii_m: &[f64], density_kg_m3: f64) -> Result<(), MassPropertiesError> {
    if centers_m.len() != radii_m.len() {
        return Err(MassPropertiesError::LengthMismatch { centers: centers_m.len(), radii: radii_m.len() });
    }
    if centers_m.is_empty() {
        return Err(MassPropertiesError::NoMembers);
    }
    if !(density_kg_m3 > 0.0 && density_kg_m3.is_finite()) {
        return Err(MassPropertiesError::BadDensity(density_kg_m3));
    }
    for (index, &value) in radii_m.iter().enumerate() {
        if !(value > 0.0 && value.is_finite()) {
            return Err(MassPropertiesError::BadRadius { index, value });
        }
    }
    for (index, c) in centers_m.iter().enumerate() {
        if c.iter().any(|x| !x.is_finite()) {
            return Err(MassPropertiesError::NonFinite { index });
        }
    }
    Ok(())
}

#[derive(Clone, Copy, Debug)]
struct Sphere {
    c: Vector3<f64>,
    r: f64,
}

/// Geometric (unit-density) moments: volume (m³), first moment (m⁴), second
/// moment `∫ p pᵀ dV` (m⁵).
#[derive(Clone, Debug)]
struct VolumeMoments {
    v: f64,
    first: Vector3<f64>,
    second: Matrix3<f64>,
}

impl Default for VolumeMoments {
    fn default() -> Self {
        Self { v: 0.0, first: Vector3::zeros(), second: Matrix3::zeros() }
    }
}

/// Moments of the excess `(n(p) − 1)₊` over space, where `n(p)` is the number
/// of spheres covering `p`. Zero when no two spheres overlap.
fn overlap_excess(spheres: &[Sphere]) -> VolumeMoments {
    let mut out = VolumeMoments::default();

    // (x, y) bounding rectangle of all pairwise overlap regions.
    let (mut x0, mut x1, mut y0, mut y1) = (f64::INFINITY, f64::NEG_INFINITY, f64::INFINITY, f64::NEG_INFINITY);
    let mut r_min = f64::INFINITY;
    let mut any = false;
    for (i, a) in spheres.iter().enumerate() {
        for b in &spheres[i + 1..] {
            if !pair_overlaps(&a.c, a.r, &b.c, b.r) {
                continue;
            }
            let lo_x = (a.c.x - a.r).max(b.c.x - b.r);
            let hi_x = (a.c.x + a.r).min(b.c.x + b.r);
            let lo_y = (a.c.y - a.r).max(b.c.y - b.r);
            let hi_y = (a.c.y + a.r).min(b.c.y + b.r);
            if !(hi_x > lo_x && hi_y > lo_y) {
                continue;
            }
            any = true;
            x0 = x0.min(lo_x);
            x1 = x1.max(hi_x);
            y0 = y0.min(lo_y);
            y1 = y1.max(hi_y);
            r_min = r_min.min(a.r).min(b.r);
        }
    }
    if !any {
        return out;
    }

    let (lx, ly) = (x1 - x0, y1 - y0);
    let mut h = r_min / GRID_CELLS_PER_MIN_RADIUS;
    let cols = |h: f64| ((lx / h).ceil().max(1.0), (ly / h).ceil().max(1.0));
    let (mut nx, mut ny) = cols(h);
    if nx * ny > MAX_COLUMNS as f64 {
        h *= (nx * ny / MAX_COLUMNS as f64).sqrt() * 1.0001;
        (nx, ny) = cols(h);
    }
    let (nx, ny) = (nx as usize, ny as usize);
    let hx = lx / nx as f64;
    let hy = ly / ny as f64;
    let area = hx * hy;
    let hx2_12 = hx * hx / 12.0;
    let hy2_12 = hy * hy / 12.0;

    let mut active: Vec<Sphere> = Vec::with_capacity(spheres.len());
    let mut events: Vec<(f64, i32)> = Vec::with_capacity(2 * spheres.len());

    for ix in 0..nx {
        let x = x0 + (ix as f64 + 0.5) * hx;
        active.clear();
        active.extend(spheres.iter().filter(|s| (x - s.c.x).abs() < s.r).copied());
        if active.len() < 2 {
            continue;
        }
        // Strip accumulators: Σ e0, Σ y e0, Σ (y² + hy²/12) e0, Σ e1, Σ y e1, Σ e2.
        let (mut s0, mut sy, mut syy, mut s1, mut sy1, mut s2) = (0.0, 0.0, 0.0, 0.0, 0.0, 0.0);
        for iy in 0..ny {
            let y = y0 + (iy as f64 + 0.5) * hy;
            events.clear();
            for s in &active {
                let dx = x - s.c.x;
                let dy = y - s.c.y;
                let q = s.r * s.r - dx * dx - dy * dy;
                if q > 0.0 {
                    let half = q.sqrt();
                    events.push((s.c.z - half, 1));
                    events.push((s.c.z + half, -1));
                }
            }
            if events.len() < 4 {
                continue;
            }
            events.sort_unstable_by(|a, b| a.0.total_cmp(&b.0));
            // Exact ∫ (n − 1)₊ {1, z, z²} dz along the column.
            let (mut e0, mut e1, mut e2) = (0.0, 0.0, 0.0);
            let mut count = 0i32;
            for k in 0..events.len() - 1 {
                count += events[k].1;
                if count >= 2 {
                    let w = f64::from(count - 1);
                    let (a, b) = (events[k].0, events[k + 1].0);
                    e0 += w * (b - a);
                    e1 += w * 0.5 * (b - a) * (b + a);
                    e2 += w * (b - a) * (a * a + a * b + b * b) / 3.0;
                }
            }
            if e0 == 0.0 {
                continue;
            }
            s0 += e0;
            sy += y * e0;
            syy += (y * y + hy2_12) * e0;
            s1 += e1;
            sy1 += y * e1;
            s2 += e2;
        }
        if s0 == 0.0 {
            continue;
        }
        out.v += area * s0;
        out.first += area * Vector3::new(x * s0, sy, s1);
        let sxx = (x * x + hx2_12) * s0;
        let sxy = x * sy;
        let sxz = x * s1;
        out.second += area * Matrix3::new(sxx, sxy, sxz, sxy, syy, sy1, sxz, sy1, s2);
    }
    out
}

/// Principal moments (ascending, kg·m²) and a right-handed principal frame
/// (body → world) of a symmetric inertia tensor, via faer's self-adjoint
/// eigen-decomposition.
fn principal_frame(inertia: &Matrix3<f64>) -> Result<(Vector3<f64>, UnitQuaternion<f64>), MassPropertiesError> {
    let a = faer::Mat::<f64>::from_fn(3, 3, |i, j| inertia[(i, j)]);
    let evd = a.self_adjoint_eigen(faer::Side::Lower).map_err(|_| MassPropertiesError::EigenDecomposition)?;
    let u = evd.U();
    let s = evd.S().column_vector();
    let mut moments = Vector3::new(s[0], s[1], s[2]);
    let mut axes = Matrix3::from_fn(|i, j| u[(i, j)]);
    if moments.iter().any(|x| !x.is_finite()) || axes.iter().any(|x| !x.is_finite()) {
        return Err(MassPropertiesError::EigenDecomposition);
    }
    // faer sorts ascending already; enforce it anyway (stable for ties).
    let mut order = [0usize, 1, 2];
    order.sort_by(|&i, &j| moments[i].total_cmp(&moments[j]));
    if order != [0, 1, 2] {
        let (m0, a0) = (moments, axes);
        for (k, &o) in order.iter().enumerate() {
            moments[k] = m0[o];
            axes.set_column(k, &a0.column(o));
        }
    }
    // Re-orthonormalise (Gram–Schmidt) and force a right-handed frame.
    let e0 = axes.column(0).normalize();
    let c1 = axes.column(1) - e0 * e0.dot(&axes.column(1));
    let e1 = c1.normalize();
    let e2 = e0.cross(&e1);
    let rot = Matrix3::from_columns(&[e0, e1, e2]);
    if rot.iter().any(|x| !x.is_finite()) {
        return Err(MassPropertiesError::EigenDecomposition);
    }
    let q = UnitQuaternion::from_rotation_matrix(&Rotation3::from_matrix_unchecked(rot));
    Ok((moments, q))
}

#[cfg(test)]
mod tests {
    use super::*;

    const RHO: f64 = 2500.0;

    fn sphere_mass(r: f64) -> f64 {
        4.0 / 3.0 * PI * r.powi(3) * RHO
    }

    fn rel(a: f64, b: f64) -> f64 {
        (a - b).abs() / b.abs()
    }

    fn mat_rel(a: &Matrix3<f64>, b: &Matrix3<f64>) -> f64 {
        (a - b).norm() / b.norm()
    }

    /// Checks that the principal frame diagonalises the tensor with the
    /// ascending moments and is right-handed.
    fn check_principal(mp: &MassProperties, tol: f64) {
        let r = mp.principal_axes.to_rotation_matrix().into_inner();
        assert!((r.determinant() - 1.0).abs() < 1e-12);
        assert!((r.transpose() * r - Matrix3::identity()).norm() < 1e-12);
        let d = r.transpose() * mp.inertia_kg_m2 * r;
        let scale = mp.inertia_kg_m2.norm();
        let expected = Matrix3::from_diagonal(&mp.principal_moments_kg_m2);
        assert!((d - expected).norm() <= tol * scale, "{d} vs {expected}");
        let m = mp.principal_moments_kg_m2;
        assert!(m[0] <= m[1] && m[1] <= m[2]);
    }

    /// Three-point Gauss–Legendre (exact for polynomials up to degree 5).
    fn gauss3(f: impl Fn(f64) -> f64, a: f64, b: f64) -> f64 {
        let (c, h) = (0.5 * (a + b), 0.5 * (b - a));
        let x = (0.6f64).sqrt();
        h * (5.0 / 9.0 * f(c - h * x) + 8.0 / 9.0 * f(c) + 5.0 / 9.0 * f(c + h * x))
    }

    /// Analytic mass, axial and transverse (about the centroid) moments of the
    /// union of two equal spheres of radius `r` at `±d/2` on an axis (solid
    /// of revolution; the profile radius² is polynomial per half).
    fn equal_pair_analytic(r: f64, d: f64) -> (f64, f64, f64) {
        // Half x > 0: profile of the sphere centred at +d/2; u = x − d/2.
        let r2 = |u: f64| r * r - u * u;
        let vol = 2.0 * gauss3(|u| PI * r2(u), -d / 2.0, r);
        let ia = 2.0 * RHO * gauss3(|u| PI * r2(u).powi(2) / 2.0, -d / 2.0, r);
        let it = 2.0 * RHO * gauss3(|u| PI * (r2(u).powi(2) / 4.0 + r2(u) * (u + d / 2.0).powi(2)), -d / 2.0, r);
        (RHO * vol, ia, it)
    }

    fn rotation() -> Rotation3<f64> {
        Rotation3::from_axis_angle(&nalgebra::Unit::new_normalize(Vector3::new(0.3, -0.7, 0.5)), 1.234)
    }

    #[test]
    fn mass_properties_single_sphere() {
        let r = 0.003;
        let c = Vector3::new(1.0, -2.0, 0.5);
        let mp = clump_mass_properties(&[c], &[r], RHO).unwrap();
        let m = sphere_mass(r);
        assert!(rel(mp.mass_kg, m) < 1e-14);
        assert!((mp.centroid_m - c).norm() < 1e-15);
        let i = 0.4 * m * r * r;
        assert!(mat_rel(&mp.inertia_kg_m2, &Matrix3::from_diagonal_element(i)) < 1e-12);
        for k in 0..3 {
            assert!(rel(mp.principal_moments_kg_m2[k], i) < 1e-12);
        }
        check_principal(&mp, 1e-12);
    }

    #[test]
    fn mass_properties_two_touching_spheres() {
        let r = 0.01;
        let centers = [Vector3::new(-r, 0.0, 0.0), Vector3::new(r, 0.0, 0.0)];
        assert!(!members_overlap(&centers, &[r, r]));
        let mp = clump_mass_properties(&centers, &[r, r], RHO).unwrap();
        let m = sphere_mass(r);
        assert!(rel(mp.mass_kg, 2.0 * m) < 1e-14);
        assert!(mp.centroid_m.norm() < 1e-16);
        let ixx = 2.0 * 0.4 * m * r * r;
        let iperp = 2.0 * (0.4 * m * r * r + m * r * r);
        let expected = Matrix3::from_diagonal(&Vector3::new(ixx, iperp, iperp));
        assert!(mat_rel(&mp.inertia_kg_m2, &expected) < 1e-12);
        assert!(rel(mp.principal_moments_kg_m2[0], ixx) < 1e-12);
        assert!(rel(mp.principal_moments_kg_m2[1], iperp) < 1e-12);
        assert!(rel(mp.principal_moments_kg_m2[2], iperp) < 1e-12);
        // The smallest-moment axis is the line through both centres.
        let axis0 = mp.principal_axes * Vector3::x();
        assert!(axis0.x.abs() > 1.0 - 1e-12);
        check_principal(&mp, 1e-12);
    }

    #[test]
    fn mass_properties_touching_triad() {
        let r = 0.5;
        let side = 2.0 * r;
        let circum = side / 3f64.sqrt();
        let centers: Vec<Vector3<f64>> = (0..3)
            .map(|k| {
                let a = 2.0 * PI * k as f64 / 3.0 + 0.1;
                Vector3::new(circum * a.cos(), circum * a.sin(), 0.0) + Vector3::new(0.2, 0.3, -0.4)
            })
            .collect();
        let radii = [r; 3];
        assert!(!members_overlap(&centers, &radii));
        let mp = clump_mass_properties(&centers, &radii, RHO).unwrap();
        let m = sphere_mass(r);
        // Analytic tensor: Σ 2/5 m r² 𝟙 + m (|d|² 𝟙 − d dᵀ), d about the centroid.
        let g = centers.iter().fold(Vector3::zeros(), |a, c| a + c) / 3.0;
        let mut expected = Matrix3::zeros();
        for c in &centers {
            let d = c - g;
            expected += Matrix3::from_diagonal_element(0.4 * m * r * r + m * d.norm_squared()) - m * d * d.transpose();
        }
        assert!(rel(mp.mass_kg, 3.0 * m) < 1e-14);
        assert!((mp.centroid_m - g).norm() < 1e-14);
        assert!(mat_rel(&mp.inertia_kg_m2, &expected) < 1e-12);
        let pm = mp.principal_moments_kg_m2;
        assert!(rel(pm[0], pm[1]) < 1e-12);
        // Planar mass distribution of point offsets: I_normal = I_a + I_b − Σ 2·(2/5 m r²)... the
        // offset parts add, the sphere parts are isotropic: I_n − 3·0.4 m r² = (I_a − 1.2 m r²) + (I_b − 1.2 m r²).
        let iso = 3.0 * 0.4 * m * r * r;
        assert!(rel(pm[2] - iso, (pm[0] - iso) + (pm[1] - iso)) < 1e-12);
        assert!(rel(pm[2], expected[(2, 2)]) < 1e-12);
        // Normal axis is z.
        let normal = mp.principal_axes * Vector3::z();
        assert!(normal.z.abs() > 1.0 - 1e-12);
        check_principal(&mp, 1e-12);
    }

    #[test]
    fn mass_properties_overlapping_pair_matches_lens() {
        let r = 0.002;
        let d = 1.5 * r; // overlap by half a radius
        let mid = Vector3::new(0.01, -0.02, 0.03);
        let axis = Vector3::new(1.0, 2.0, -0.5).normalize();
        let centers = [mid - 0.5 * d * axis, mid + 0.5 * d * axis];
        assert!(members_overlap(&centers, &[r, r]));
        let t = std::time::Instant::now();
        let mp = clump_mass_properties(&centers, &[r, r], RHO).unwrap();
        let elapsed = t.elapsed();
        let lens = PI * (4.0 * r + d) * (2.0 * r - d).powi(2) / 12.0;
        let v = 2.0 * 4.0 / 3.0 * PI * r.powi(3) - lens;
        let mass_err = rel(mp.mass_kg, RHO * v);
        assert!(mass_err < 1e-3, "{mass_err}");
        assert!((mp.centroid_m - mid).norm() < 1e-6 * r);
        let (m_an, ia, it) = equal_pair_analytic(r, d);
        assert!(rel(m_an, RHO * v) < 1e-12);
        let ia_err = rel(mp.principal_moments_kg_m2[0], ia);
        let it_err = rel(mp.principal_moments_kg_m2[1], it).max(rel(mp.principal_moments_kg_m2[2], it));
        assert!(ia_err < 1e-3 && it_err < 1e-3, "{ia_err} {it_err}");
        let expected = Matrix3::from_diagonal_element(it) + (ia - it) * axis * axis.transpose();
        let tensor_err = mat_rel(&mp.inertia_kg_m2, &expected);
        assert!(tensor_err < 1e-3);
        check_principal(&mp, 1e-10);
        println!(
            "overlapping pair d = 1.5 r: mass rel err {mass_err:.2e}, axial {ia_err:.2e}, transverse {it_err:.2e}, \
             tensor {tensor_err:.2e}, centroid err {:.2e} r, time {elapsed:?}",
            (mp.centroid_m - mid).norm() / r
        );
    }

    #[test]
    fn mass_properties_overlapping_unequal_pair_matches_lens() {
        let (r1, r2, d) = (1.0, 0.6, 1.1);
        let centers = [Vector3::new(0.0, 0.0, 0.0), Vector3::new(0.0, 0.0, d)];
        let mp = clump_mass_properties(&centers, &[r1, r2], RHO).unwrap();
        let lens = PI
            * (r1 + r2 - d).powi(2)
            * (d * d + 2.0 * d * r2 - 3.0 * r2 * r2 + 2.0 * d * r1 + 6.0 * r2 * r1 - 3.0 * r1 * r1)
            / (12.0 * d);
        let v = 4.0 / 3.0 * PI * (r1.powi(3) + r2.powi(3)) - lens;
        let err = rel(mp.mass_kg, RHO * v);
        assert!(err < 1e-3, "{err}");
        // Symmetric about z: centroid on the axis, two equal transverse moments.
        assert!(mp.centroid_m.x.abs() < 1e-9 && mp.centroid_m.y.abs() < 1e-9);
        check_principal(&mp, 1e-10);
    }

    #[test]
    fn mass_properties_collinear_triple_overlap() {
        // Equal spheres at 0, d, 2d on an axis with d < r: the outer two also
        // overlap, so some points are covered three times. The union is a
        // solid of revolution whose profile is that of the nearest centre.
        let (r, d) = (0.01, 0.8 * 0.01);
        let axis = Vector3::new(-0.4, 0.9, 0.2).normalize();
        let base = Vector3::new(0.5, 0.1, -0.2);
        let centers: Vec<_> = (0..3).map(|k| base + k as f64 * d * axis).collect();
        let mp = clump_mass_properties(&centers, &[r; 3], RHO).unwrap();
        // Pieces in the axial coordinate x (centroid at x = d).
        let pieces = [(0.0, -r, 0.5 * d), (d, 0.5 * d, 1.5 * d), (2.0 * d, 1.5 * d, 2.0 * d + r)];
        let (mut m, mut ia, mut it) = (0.0, 0.0, 0.0);
        for (c, a, b) in pieces {
            let r2 = |x: f64| r * r - (x - c) * (x - c);
            m += RHO * gauss3(|x| PI * r2(x), a, b);
            ia += RHO * gauss3(|x| PI * r2(x).powi(2) / 2.0, a, b);
            it += RHO * gauss3(|x| PI * (r2(x).powi(2) / 4.0 + r2(x) * (x - d).powi(2)), a, b);
        }
        let expected = Matrix3::from_diagonal_element(it) + (ia - it) * axis * axis.transpose();
        assert!(rel(mp.mass_kg, m) < 1e-4, "{}", rel(mp.mass_kg, m));
        assert!((mp.centroid_m - centers[1]).norm() < 1e-5 * r);
        let e = mat_rel(&mp.inertia_kg_m2, &expected);
        assert!(e < 1e-4, "{e}");
        println!("collinear triple: mass rel err {:.2e}, tensor rel err {e:.2e}", rel(mp.mass_kg, m));
        check_principal(&mp, 1e-10);
    }

    #[test]
    fn mass_properties_contained_sphere_is_ignored() {
        let big = Vector3::new(0.1, 0.2, 0.3);
        let centers = [big, big + Vector3::new(0.2, -0.1, 0.3), big];
        let radii = [1.0, 0.3, 1.0]; // includes an identical duplicate
        let mp = clump_mass_properties(&centers, &radii, RHO).unwrap();
        let m = sphere_mass(1.0);
        assert!(rel(mp.mass_kg, m) < 1e-14);
        assert!((mp.centroid_m - big).norm() < 1e-14);
        assert!(mat_rel(&mp.inertia_kg_m2, &Matrix3::from_diagonal_element(0.4 * m)) < 1e-12);
        check_principal(&mp, 1e-12);
    }

    #[test]
    fn mass_properties_rotation_covariance() {
        let rot = rotation();
        let shift = Vector3::new(3.0, -1.0, 2.0);
        // Non-overlapping (exact) and overlapping (numerical) clumps.
        let cases: [(Vec<Vector3<f64>>, Vec<f64>); 2] = [
            (
                vec![Vector3::new(0.0, 0.0, 0.0), Vector3::new(1.0, 0.0, 0.0), Vector3::new(0.0, 2.0, 0.5)],
                vec![0.5, 0.4, 0.3],
            ),
            (
                vec![
                    Vector3::new(0.0, 0.0, 0.0),
                    Vector3::new(0.7, 0.0, 0.1),
                    Vector3::new(0.2, 0.6, -0.1),
                    Vector3::new(0.3, 0.2, 0.5),
                ],
                vec![0.5, 0.4, 0.35, 0.3],
            ),
        ];
        for (k, (centers, radii)) in cases.iter().enumerate() {
            let tol = if k == 0 { 1e-12 } else { 1e-4 };
            let a = clump_mass_properties(centers, radii, RHO).unwrap();
            let rotated: Vec<_> = centers.iter().map(|c| rot * c + shift).collect();
            let b = clump_mass_properties(&rotated, radii, RHO).unwrap();
            assert!(rel(b.mass_kg, a.mass_kg) < tol);
            assert!((b.centroid_m - (rot * a.centroid_m + shift)).norm() < tol);
            let expected = rot.matrix() * a.inertia_kg_m2 * rot.matrix().transpose();
            let e = mat_rel(&b.inertia_kg_m2, &expected);
            assert!(e < tol, "case {k}: {e}");
            for i in 0..3 {
                assert!(rel(b.principal_moments_kg_m2[i], a.principal_moments_kg_m2[i]) < tol);
            }
            check_principal(&a, 1e-10);
            check_principal(&b, 1e-10);
        }
    }

    #[test]
    fn mass_properties_principal_axes_diagonalise() {
        let centers = [
            Vector3::new(0.0, 0.0, 0.0),
            Vector3::new(0.9, 0.3, 0.0),
            Vector3::new(-0.2, 1.1, 0.4),
            Vector3::new(0.4, -0.3, 0.9),
            Vector3::new(1.5, 1.0, 1.0),
        ];
        let radii = [0.5, 0.45, 0.6, 0.4, 0.3];
        let mp = clump_mass_properties(&centers, &radii, RHO).unwrap();
        check_principal(&mp, 1e-10);
        let pm = mp.principal_moments_kg_m2;
        assert!(pm[0] < pm[1] && pm[1] < pm[2]);
        // Triangle inequality of principal moments of a physical body.
        assert!(pm[0] + pm[1] >= pm[2]);
    }

    #[test]
    fn mass_properties_many_members_fast() {
        // 10 heavily overlapping members of mixed size.
        let centers: Vec<Vector3<f64>> = (0..10)
            .map(|k| {
                let t = k as f64;
                Vector3::new(0.3 * t, 0.2 * (1.7 * t).sin(), 0.25 * (2.3 * t).cos())
            })
            .collect();
        let radii: Vec<f64> = (0..10).map(|k| 0.25 + 0.05 * (k % 3) as f64).collect();
        let t = std::time::Instant::now();
        let mp = clump_mass_properties(&centers, &radii, RHO).unwrap();
        let elapsed = t.elapsed();
        println!("10 overlapping members: {elapsed:?}");
        assert!(elapsed.as_secs_f64() < 2.0);
        let sum: f64 = radii.iter().map(|&r| sphere_mass(r)).sum();
        assert!(mp.mass_kg < sum && mp.mass_kg > radii.iter().map(|&r| sphere_mass(r)).fold(0.0, f64::max));
        check_principal(&mp, 1e-10);
    }

    #[test]
    fn mass_properties_errors() {
        let c = [Vector3::zeros()];
        assert!(matches!(clump_mass_properties(&[], &[], RHO), Err(MassPropertiesError::NoMembers)));
        assert!(matches!(
            clump_mass_properties(&c, &[1.0, 2.0], RHO),
            Err(MassPropertiesError::LengthMismatch { centers: 1, radii: 2 })
        ));
        for bad in [0.0, -1.0, f64::NAN, f64::INFINITY] {
            assert!(matches!(
                clump_mass_properties(&c, &[bad], RHO),
                Err(MassPropertiesError::BadRadius { index: 0, .. })
            ));
            assert!(matches!(clump_mass_properties(&c, &[1.0], bad), Err(MassPropertiesError::BadDensity(_))));
        }
        let cs = [Vector3::zeros(), Vector3::new(0.0, f64::NAN, 0.0)];
        assert!(matches!(
            clump_mass_properties(&cs, &[1.0, 1.0], RHO),
            Err(MassPropertiesError::NonFinite { index: 1 })
        ));
        let cs = [Vector3::zeros(), Vector3::new(f64::INFINITY, 0.0, 0.0)];
        assert!(matches!(
            clump_mass_properties(&cs, &[1.0, 1.0], RHO),
            Err(MassPropertiesError::NonFinite { index: 1 })
        ));
        assert!(matches!(
            clump_mass_properties(&[Vector3::new(1e300, 0.0, 0.0)], &[1e300], RHO),
            Err(MassPropertiesError::NonFiniteResult)
        ));
    }

    #[test]
    fn mass_properties_members_overlap_tolerance() {
        let r = 0.1;
        let touching = [Vector3::zeros(), Vector3::new(2.0 * r, 0.0, 0.0)];
        assert!(!members_overlap(&touching, &[r, r]));
        let close = [Vector3::zeros(), Vector3::new(2.0 * r * (1.0 - 1e-6), 0.0, 0.0)];
        assert!(members_overlap(&close, &[r, r]));
        assert!(!members_overlap(&close, &[r]));
        assert!(!members_overlap(&[], &[]));
        let apart = [Vector3::zeros(), Vector3::new(0.0, 0.0, 3.0 * r)];
        assert!(!members_overlap(&apart, &[r, r]));
    }

    #[test]
    fn mass_properties_serde_roundtrip_types() {
        fn is_serde<T: serde::Serialize + for<'de> serde::Deserialize<'de>>() {}
        is_serde::<MassProperties>();
    }
}
