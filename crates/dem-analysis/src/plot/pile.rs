//! Side view of a quasi-2-D pile (case 1) with its fitted flanks.

use std::path::Path;

use plotters::prelude::*;

use super::{check_size, draw_legend, ensure_font, palette, plot_err, PlotOptions, FAMILY};
use crate::error::{check_len, AnalysisError};
use crate::profile::{FlankFit, PileProfile};

/// Plots the pile side view (x–z, in mm, equal scales): grains as circles
/// projected on the x–z plane, the binned surface, the points used in the
/// fits and the two fitted lines with their angles in the legend and title.
///
/// `positions`/`radii` (m) may be empty (only the profile is drawn). The
/// image height is adapted to keep equal scales (between 300 and 1600 px).
pub fn plot_pile(
    path: impl AsRef<Path>,
    positions: &[[f64; 3]],
    radii: &[f64],
    profile: &PileProfile,
    opts: &PlotOptions,
) -> Result<(), AnalysisError> {
    let path = path.as_ref();
    check_len("radii", positions.len(), radii.len())?;
    ensure_font();
    let mm = 1e3;
    // Data extent (mm).
    let mut xlo = f64::INFINITY;
    let mut xhi = f64::NEG_INFINITY;
    for (p, r) in positions.iter().zip(radii) {
        if p[0].is_finite() && r.is_finite() {
            xlo = xlo.min((p[0] - r) * mm);
            xhi = xhi.max((p[0] + r) * mm);
        }
    }
    for s in &profile.surface {
        xlo = xlo.min(s.x * mm);
        xhi = xhi.max(s.x * mm);
    }
    if !(xlo.is_finite() && xhi > xlo) {
        xlo = -1.0;
        xhi = 1.0;
    }
    let pad = 0.03 * (xhi - xlo);
    let (mut x0, mut x1) = (xlo - pad, xhi + pad);
    let zlo = profile.floor_z * mm;
    let (mut z0, mut z1) = (zlo - 0.05 * profile.height * mm, zlo + 1.25 * profile.height * mm);
    if !(z1 > z0) {
        z0 = zlo - 1.0;
        z1 = zlo + 1.0;
    }
    let (left, bottom, top, margin) = (80u32, 60u32, 60u32, 20u32);
    let w = opts.width;
    let plot_w = w.saturating_sub(left + 2 * margin).max(10) as f64;
    let scale = plot_w / (x1 - x0); // px per mm
    let mut plot_h = (z1 - z0) * scale;
    if plot_h < 260.0 {
        // Too flat: extend z upward to fill a minimum height.
        z1 = z0 + 260.0 / scale;
        plot_h = 260.0;
    } else if plot_h > 1400.0 {
        // Too tall: extend x to keep the scales equal.
        let s2 = 1400.0 / (z1 - z0);
        let extra = (plot_w / s2 - (x1 - x0)) * 0.5;
        x0 -= extra;
        x1 += extra;
        plot_h = 1400.0;
    }
    let h = (plot_h as u32) + bottom + top + 2 * margin;
    check_size(path, w, h)?;
    let px_per_mm = plot_w / (x1 - x0);

    let root = BitMapBackend::new(path, (w, h)).into_drawing_area();
    root.fill(&WHITE).map_err(|e| plot_err(path, e))?;
    let angle = |f: &Option<FlankFit>| f.as_ref().map_or("–".to_string(), |f| format!("{:.1}°", f.angle_deg));
    let title = opts.title.clone().unwrap_or_else(|| {
        format!(
            "Angle of repose: left {}, right {}, mean {}   (H = {:.1} mm)",
            angle(&profile.left),
            angle(&profile.right),
            profile.mean_angle_deg.map_or("–".to_string(), |a| format!("{a:.1}°")),
            profile.height * mm
        )
    });
    let mut chart = ChartBuilder::on(&root)
        .margin(margin)
        .caption(title, (FAMILY, 24))
        .x_label_area_size(bottom)
        .y_label_area_size(left)
        .build_cartesian_2d(x0..x1, z0..z1)
        .map_err(|e| plot_err(path, e))?;
    chart
        .configure_mesh()
        .x_desc("x (mm)")
        .y_desc("z (mm)")
        .label_style((FAMILY, 16))
        .axis_desc_style((FAMILY, 18))
        .light_line_style(RGBColor(235, 235, 235))
        .draw()
        .map_err(|e| plot_err(path, e))?;

    let grain_fill = RGBColor(200, 200, 210);
    let grain_edge = RGBColor(120, 120, 130);
    chart
        .draw_series(
            positions.iter().zip(radii).filter(|(p, r)| p[0].is_finite() && p[2].is_finite() && r.is_finite()).map(
                |(p, r)| {
                    let rad = ((r * mm * px_per_mm).round() as i32).max(1);
                    Circle::new((p[0] * mm, p[2] * mm), rad, ShapeStyle::from(&grain_fill).filled())
                },
            ),
        )
        .map_err(|e| plot_err(path, e))?;
    chart
        .draw_series(
            positions.iter().zip(radii).filter(|(p, r)| p[0].is_finite() && p[2].is_finite() && r.is_finite()).map(
                |(p, r)| {
                    let rad = ((r * mm * px_per_mm).round() as i32).max(1);
                    Circle::new((p[0] * mm, p[2] * mm), rad, ShapeStyle::from(&grain_edge).stroke_width(1))
                },
            ),
        )
        .map_err(|e| plot_err(path, e))?;
    // Surface.
    chart
        .draw_series(LineSeries::new(
            profile.surface.iter().map(|s| (s.x * mm, s.z * mm)),
            ShapeStyle::from(&BLACK).stroke_width(1),
        ))
        .map_err(|e| plot_err(path, e))?
        .label("surface (highest grain top per bin)")
        .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], BLACK));
    // Fit band.
    for zb in profile.band_z {
        chart
            .draw_series(LineSeries::new(
                [(x0, zb * mm), (x1, zb * mm)],
                ShapeStyle::from(&RGBColor(170, 170, 170)).stroke_width(1),
            ))
            .map_err(|e| plot_err(path, e))?;
    }
    for (k, flank) in [&profile.left, &profile.right].into_iter().enumerate() {
        let Some(f) = flank else { continue };
        let col = palette(if k == 0 { 0 } else { 1 });
        chart
            .draw_series(f.points.iter().map(|p| Circle::new((p[0] * mm, p[1] * mm), 4, col.filled())))
            .map_err(|e| plot_err(path, e))?;
        // Line from the floor to the peak height.
        let a = f.line.slope;
        let b = f.line.intercept;
        let (za, zb) = (profile.floor_z, profile.peak_z);
        let pts = if a.abs() > 1e-12 {
            vec![(((za - b) / a) * mm, za * mm), (((zb - b) / a) * mm, zb * mm)]
        } else {
            vec![(x0, b * mm), (x1, b * mm)]
        };
        let name = if k == 0 { "left" } else { "right" };
        chart
            .draw_series(LineSeries::new(pts, ShapeStyle::from(&col).stroke_width(3)))
            .map_err(|e| plot_err(path, e))?
            .label(format!(
                "{name} fit: {:.1}°  (slope {:.3}, R² = {:.3}, {} points)",
                f.angle_deg, f.line.slope, f.line.r_squared, f.line.n_points
            ))
            .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], ShapeStyle::from(&col).stroke_width(3)));
    }
    draw_legend(&mut chart, path)?;
    root.present().map_err(|e| plot_err(path, e))?;
    Ok(())
}
