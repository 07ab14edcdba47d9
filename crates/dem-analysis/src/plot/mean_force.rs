//! The mean contact force against the axial strain of a compression test,
//! with the peak stress marked and the trend in the title.

use std::path::Path;

use super::{plot_xy, PlotOptions, XySeries, XyStyle};
use crate::error::{check_len, AnalysisError};
use crate::force_trend::ForceTrend;

/// Plots the mean contact force `force_n` (N) against `strain` (drawn in %),
/// with a dot at the peak stress (`strain_at_peak`, `trend.at_peak_n`) and
/// the values at the peak and at the end in the title (unless
/// `opts.title` is given).
///
/// Errors: different lengths, or the backend failing.
pub fn plot_mean_force(
    path: impl AsRef<Path>,
    strain: &[f64],
    force_n: &[f64],
    strain_at_peak: f64,
    trend: &ForceTrend,
    opts: &PlotOptions,
) -> Result<(), AnalysisError> {
    check_len("force_n", strain.len(), force_n.len())?;
    let points: Vec<(f64, f64)> = strain.iter().zip(force_n).map(|(e, f)| (100.0 * e, *f)).collect();
    let peak = [(100.0 * strain_at_peak, trend.at_peak_n)];
    let series = [
        XySeries { label: "mean contact force", points: &points, style: XyStyle::Line },
        XySeries { label: "at the peak stress", points: &peak, style: XyStyle::LineAndDots },
    ];
    let title = opts.title.clone().unwrap_or_else(|| {
        format!(
            "Mean contact force: {:.3} N at the peak, {:.3} N at the end ({:.2} × the peak)",
            trend.at_peak_n, trend.end_n, trend.end_over_peak
        )
    });
    let opts = PlotOptions { title: Some(title), ..opts.clone() };
    plot_xy(path, &series, "axial strain ε (%)", "mean contact force (N)", &opts)
}
