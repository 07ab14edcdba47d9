//! Radial heap profiles h(r) (case 2), several overlaid, with their fits.

use std::path::Path;

use plotters::prelude::*;

use super::{check_size, draw_legend, draw_note, ensure_font, palette, plot_err, PlotOptions, FAMILY};
use crate::error::AnalysisError;
use crate::heap::HeapProfile;

/// Plots one or more heap profiles h(r) (mm) on one chart: the surface
/// points of every non-empty annulus (filled: used in the fits; hollow:
/// beyond R_b), the power-law fit H·(1 − (r/R)^n) as a solid line, the cone
/// fit as a dashed line, and R_b as a short vertical tick. Each profile gets
/// a legend entry with H, R_b, the cone angle, n and R².
///
/// `profiles` pairs a label (e.g. "loose", "triads") with a profile; an empty
/// list draws an empty chart with a note.
pub fn plot_heap_profiles(
    path: impl AsRef<Path>,
    profiles: &[(&str, &HeapProfile)],
    opts: &PlotOptions,
) -> Result<(), AnalysisError> {
    let path = path.as_ref();
    check_size(path, opts.width, opts.height)?;
    ensure_font();
    let mm = 1e3;
    let mut rmax: f64 = 0.0;
    let mut hmax: f64 = 0.0;
    for (_, p) in profiles {
        for b in &p.bins {
            if b.count > 0 && b.r.is_finite() && b.h.is_finite() {
                rmax = rmax.max(b.r * mm);
                hmax = hmax.max(b.h * mm);
            }
        }
    }
    if !(rmax > 0.0) {
        rmax = 1.0;
    }
    if !(hmax > 0.0) {
        hmax = 1.0;
    }
    let root = BitMapBackend::new(path, (opts.width, opts.height)).into_drawing_area();
    root.fill(&WHITE).map_err(|e| plot_err(path, e))?;
    let title = opts.title.clone().unwrap_or_else(|| "Heap profile h(r) and fit H·(1 − (r/R)ⁿ)".to_string());
    let mut chart = ChartBuilder::on(&root)
        .margin(20)
        .caption(title, (FAMILY, 24))
        .x_label_area_size(55)
        .y_label_area_size(70)
        .build_cartesian_2d(0.0..1.05 * rmax, 0.0..1.35 * hmax)
        .map_err(|e| plot_err(path, e))?;
    chart
        .configure_mesh()
        .x_desc("r, distance from the heap axis (mm)")
        .y_desc("h, surface height (mm)")
        .label_style((FAMILY, 16))
        .axis_desc_style((FAMILY, 18))
        .light_line_style(RGBColor(235, 235, 235))
        .draw()
        .map_err(|e| plot_err(path, e))?;
    if profiles.is_empty() {
        draw_note(&root, "no profile").map_err(|e| plot_err(path, e))?;
    }
    for (k, (label, p)) in profiles.iter().enumerate() {
        let col = palette(k);
        let rb = p.base_radius;
        chart
            .draw_series(p.bins.iter().filter(|b| b.count > 0 && b.r.is_finite() && b.h.is_finite()).map(|b| {
                let style = if b.r <= rb { col.filled() } else { ShapeStyle::from(&col).stroke_width(1) };
                Circle::new((b.r * mm, b.h * mm), 4, style)
            }))
            .map_err(|e| plot_err(path, e))?;
        let cone = p.cone.as_ref().map_or("cone –".to_string(), |c| format!("cone {:.1}°", c.angle_deg));
        let fit = p.power_law.as_ref().map_or("fit failed".to_string(), |f| {
            format!("n = {:.2}, R = {:.1} mm, R² = {:.3}", f.exponent, f.radius * mm, f.r_squared)
        });
        let legend = format!("{label}: H = {:.1} mm, R_b = {:.1} mm, {cone}, {fit}", p.height * mm, rb * mm);
        if let Some(f) = &p.power_law {
            let rr = f.radius.min(1.05 * rmax / mm).max(0.0);
            let pts: Vec<(f64, f64)> = (0..=200)
                .map(|i| {
                    let r = rr * i as f64 / 200.0;
                    (r * mm, f.eval(r).max(0.0) * mm)
                })
                .collect();
            chart
                .draw_series(LineSeries::new(pts, ShapeStyle::from(&col).stroke_width(3)))
                .map_err(|e| plot_err(path, e))?
                .label(legend)
                .legend(move |(x, y)| {
                    PathElement::new(vec![(x, y), (x + 20, y)], ShapeStyle::from(&col).stroke_width(3))
                });
        } else {
            chart
                .draw_series(std::iter::empty::<Circle<(f64, f64), i32>>())
                .map_err(|e| plot_err(path, e))?
                .label(legend)
                .legend(move |(x, y)| Circle::new((x + 10, y), 4, col.filled()));
        }
        if let Some(c) = &p.cone {
            let (a, b) = (c.line.slope, c.line.intercept);
            let r_end = if a < 0.0 { (-b / a).min(1.05 * rmax / mm) } else { rb };
            chart
                .draw_series(DashedLineSeries::new(
                    [(0.0, b * mm), (r_end * mm, (a * r_end + b) * mm)],
                    8,
                    6,
                    ShapeStyle::from(&col.mix(0.8)).stroke_width(2),
                ))
                .map_err(|e| plot_err(path, e))?;
        }
        let tick = 0.06 * hmax;
        chart
            .draw_series(LineSeries::new([(rb * mm, 0.0), (rb * mm, tick)], ShapeStyle::from(&col).stroke_width(3)))
            .map_err(|e| plot_err(path, e))?;
    }
    if !profiles.is_empty() {
        draw_legend(&mut chart, path)?;
    }
    root.present().map_err(|e| plot_err(path, e))?;
    Ok(())
}
