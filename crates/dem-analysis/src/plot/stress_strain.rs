//! Stress–strain curves (case 3) with the peak, the drop and the initial
//! modulus marked.

use std::path::Path;

use plotters::prelude::*;
use plotters::style::text_anchor::VPos;

use super::{
    check_size, draw_label, draw_legend, draw_note, ensure_font, palette, plot_err, pressure_unit, sig, PlotOptions,
    FAMILY,
};
use crate::error::{check_len, AnalysisError};
use crate::stress_strain::StressStrainSummary;

/// One curve of [`plot_stress_strain`].
#[derive(Debug, Clone, Copy)]
pub struct StressStrainCurve<'a> {
    /// Legend label.
    pub label: &'a str,
    /// Strain samples (dimensionless; drawn in %).
    pub strain: &'a [f64],
    /// Stress samples, in Pa (drawn in kPa or MPa).
    pub stress: &'a [f64],
    /// Its analysis (peak, drop, modulus are marked when given).
    pub summary: Option<&'a StressStrainSummary>,
}

/// Plots stress–strain curves: strain in %, stress in kPa (MPa when any
/// stress reaches 1 MPa). The peak is marked by a large dot and labelled with
/// its value and strain, the post-peak drop by a cross, and the initial
/// tangent modulus by a dashed line from the first sample. Non-finite
/// samples are skipped.
pub fn plot_stress_strain(
    path: impl AsRef<Path>,
    curves: &[StressStrainCurve<'_>],
    opts: &PlotOptions,
) -> Result<(), AnalysisError> {
    let path = path.as_ref();
    check_size(path, opts.width, opts.height)?;
    for c in curves {
        check_len("stress", c.strain.len(), c.stress.len())?;
    }
    ensure_font();
    let finite = |c: &StressStrainCurve<'_>| -> Vec<(f64, f64)> {
        c.strain.iter().zip(c.stress).filter(|(e, s)| e.is_finite() && s.is_finite()).map(|(e, s)| (*e, *s)).collect()
    };
    let (mut emin, mut emax, mut smin, mut smax) = (f64::INFINITY, f64::NEG_INFINITY, 0.0f64, 0.0f64);
    for c in curves {
        for (e, s) in finite(c) {
            emin = emin.min(e);
            emax = emax.max(e);
            smin = smin.min(s);
            smax = smax.max(s);
        }
    }
    if !(emax > emin) {
        emin = 0.0;
        emax = 0.01;
    }
    if !(smax > smin) {
        smax = smin + 1.0;
    }
    let (unit, div) = pressure_unit(smax.abs().max(smin.abs()));
    let pct = 100.0;
    let root = BitMapBackend::new(path, (opts.width, opts.height)).into_drawing_area();
    root.fill(&WHITE).map_err(|e| plot_err(path, e))?;
    let title = opts.title.clone().unwrap_or_else(|| match curves.first().and_then(|c| c.summary) {
        Some(s) => format!(
            "Unconfined compression: peak {} {unit} at ε = {}%",
            sig(s.peak_stress / div, 4),
            sig(s.strain_at_peak * pct, 3)
        ),
        None => "Unconfined compression".to_string(),
    });
    let span = emax - emin;
    let mut chart = ChartBuilder::on(&root)
        .margin(20)
        .caption(title, (FAMILY, 24))
        .x_label_area_size(55)
        .y_label_area_size(80)
        .build_cartesian_2d(
            (emin - 0.02 * span) * pct..(emax + 0.02 * span) * pct,
            (smin / div).min(0.0)..1.2 * smax / div,
        )
        .map_err(|e| plot_err(path, e))?;
    chart
        .configure_mesh()
        .x_desc("axial strain ε (%)")
        .y_desc(format!("axial stress σ ({unit})"))
        .label_style((FAMILY, 16))
        .axis_desc_style((FAMILY, 18))
        .light_line_style(RGBColor(235, 235, 235))
        .draw()
        .map_err(|e| plot_err(path, e))?;
    if curves.is_empty() {
        draw_note(&root, "no curve").map_err(|e| plot_err(path, e))?;
    }
    for (k, c) in curves.iter().enumerate() {
        let col = palette(k);
        let pts: Vec<(f64, f64)> = finite(c).into_iter().map(|(e, s)| (e * pct, s / div)).collect();
        let label = match c.summary {
            Some(s) => {
                let m = s.modulus.map_or("E₀ –".to_string(), |m| {
                    let (mu, md) = pressure_unit(m.tangent_modulus);
                    format!("E₀ = {} {mu}", sig(m.tangent_modulus / md, 4))
                });
                format!(
                    "{}: peak {} {unit} at ε = {}%, {m}",
                    c.label,
                    sig(s.peak_stress / div, 4),
                    sig(s.strain_at_peak * pct, 3)
                )
            }
            None => c.label.to_string(),
        };
        chart
            .draw_series(LineSeries::new(pts, ShapeStyle::from(&col).stroke_width(2)))
            .map_err(|e| plot_err(path, e))?
            .label(label)
            .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], ShapeStyle::from(&col).stroke_width(3)));
        let Some(s) = c.summary else { continue };
        if s.peak_index >= c.strain.len() {
            continue;
        }
        let peak = (s.strain_at_peak * pct, s.peak_stress / div);
        if let Some(m) = s.modulus {
            let e0 = c.strain[0];
            let s0 = c.stress[0];
            if e0.is_finite() && s0.is_finite() && m.tangent_modulus > 0.0 {
                // Up to the peak stress level.
                let e1 = e0 + (s.peak_stress - s0) / m.tangent_modulus;
                chart
                    .draw_series(DashedLineSeries::new(
                        [(e0 * pct, s0 / div), (e1 * pct, s.peak_stress / div)],
                        10,
                        6,
                        ShapeStyle::from(&col.mix(0.7)).stroke_width(2),
                    ))
                    .map_err(|e| plot_err(path, e))?;
            }
        }
        chart
            .draw_series([
                Circle::new(peak, 8, col.filled()),
                Circle::new(peak, 11, ShapeStyle::from(&BLACK).stroke_width(2)),
            ])
            .map_err(|e| plot_err(path, e))?;
        let text = format!("peak {} {unit}, ε = {}%", sig(s.peak_stress / div, 4), sig(s.strain_at_peak * pct, 3));
        draw_label(&chart, &text, (peak.0, peak.1 + 0.06 * smax / div), 8, 17, VPos::Top)
            .map_err(|e| plot_err(path, e))?;
        if let (Some(de), Some(ds)) = (s.drop_strain, s.drop_stress) {
            chart
                .draw_series([Cross::new((de * pct, ds / div), 8, ShapeStyle::from(&col).stroke_width(3))])
                .map_err(|e| plot_err(path, e))?;
            draw_label(&chart, "post-peak drop", (de * pct, ds / div), 14, 15, VPos::Center)
                .map_err(|e| plot_err(path, e))?;
        }
    }
    if !curves.is_empty() {
        draw_legend(&mut chart, path)?;
    }
    root.present().map_err(|e| plot_err(path, e))?;
    Ok(())
}
