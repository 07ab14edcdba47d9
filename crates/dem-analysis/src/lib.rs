//! # dem-analysis
//!
//! Measurements and fits of the three validation cases (see
//! `docs/analysis.md` and `shared/cases.md`), each working on plain data —
//! slices of positions, radii, index pairs and curves — with no dependency
//! on the simulation engine. SI units throughout (m, Pa, rad unless a field
//! says degrees), z up.
//!
//! | case | function | module |
//! | --- | --- | --- |
//! | 1 `repose` | [`pile_profile`]: binned free surface, flank line fits, angles | [`profile`] |
//! | 2 `heap` | [`heap_profile`]: h(r), H, R_b, cone angle, fit H(1 − (r/R)^n) | [`heap`], [`curve_fit`] |
//! | 3 `ucs` | [`analyse_stress_strain`]: peak, strain at peak, modulus, drop | [`stress_strain`] |
//! | 3 `ucs` | [`crack_map()`]: inter-grain distances on the unrolled surface | [`crack_map`](mod@crack_map) |
//! | 3 `ucs` | [`pick_stages`]: the snapshots to map, before the peak to the end | [`stages`] |
//! | 3 `ucs` | [`force_trend()`]: the mean contact force around and after the peak | [`force_trend`](mod@force_trend) |
//! | 3 `ucs` | [`classify_failure`]: axial split / shear band / diffuse | [`failure_mode`] |
//! | `triaxial` | [`fit_mohr_coulomb`]: friction angle and cohesion from failure states | [`mohr_coulomb`] |
//!
//! Plots (PNG, no system fonts needed) are in [`plot`].
//!
//! Errors are [`AnalysisError`] values naming the bad input; no function
//! panics on empty inputs or NaN.

#![warn(missing_docs)]
// `!(a > b)` is used on purpose: it is also true when a value is NaN.
#![allow(clippy::neg_cmp_op_on_partial_ord)]

pub mod crack_map;
pub mod curve_fit;
pub mod error;
pub mod failure_mode;
pub mod force_trend;
pub mod heap;
pub mod line_fit;
pub mod mohr_coulomb;
pub mod plot;
pub mod profile;
pub mod stages;
pub mod stress_strain;

pub use crack_map::{
    crack_map, near_surface, surface_band, ColorRange, CrackMap, CrackMapOptions, CrackSegment, Cylinder,
    DistanceMeasure, SeparationThreshold,
};
pub use curve_fit::{fit_power_law_profile, PowerLawFit, PowerLawOptions};
pub use error::{AnalysisError, Result};
pub use failure_mode::{classify_failure, FailureMode, FailureModeOptions, FailureModeReport, NormalStats};
pub use force_trend::{force_trend, ForceTrend};
pub use heap::{heap_profile, ConeFit, HeapProfile, HeapProfileOptions, RadialBin};
pub use line_fit::{fit_line, fit_polynomial, LineFit, PolyFit};
pub use mohr_coulomb::{fit_mohr_coulomb, mobilised_friction_angle_deg, MohrCoulombFit};
pub use profile::{
    pile_profile, pile_profile_from_points, Flank, FlankFit, PileProfile, PileProfileOptions, SurfacePoint,
};
pub use stages::{pick_stages, Stage};
pub use stress_strain::{
    analyse_stress_strain, find_peak, ModulusFit, PeakSearch, StressStrainOptions, StressStrainSummary,
};
