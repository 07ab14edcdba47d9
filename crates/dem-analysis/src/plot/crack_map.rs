//! Crack map (paper Fig. 10): the inter-grain distance network on the
//! unrolled lateral surface, coloured blue (small) to red (separated), with a
//! colour bar in mm.

use std::path::Path;

use plotters::prelude::*;

use super::{check_size, cmap, draw_colorbar, draw_note, ensure_font, plot_err, PlotOptions, FAMILY};
use crate::crack_map::{CrackMap, DistanceMeasure};
use crate::error::AnalysisError;

/// Plots a crack map: one line per drawn pair between the two grains'
/// unrolled positions (θ·R horizontally, z vertically, mm, equal scales),
/// coloured by its value on the map's colour scale (blue small, red large),
/// separated pairs drawn thicker and on top. A colour bar in mm is on the
/// right, with the separation threshold marked. Pairs that
/// cross the θ = 0 seam are split at the seam. The image height is adapted
/// to the aspect of the unrolled surface.
pub fn plot_crack_map(path: impl AsRef<Path>, map: &CrackMap, opts: &PlotOptions) -> Result<(), AnalysisError> {
    let path = path.as_ref();
    ensure_font();
    let mm = 1e3;
    let c = map.circumference * mm;
    let (mut z0, mut z1) = (map.z_range[0] * mm, map.z_range[1] * mm);
    if !(z1 > z0) {
        z0 -= 1.0;
        z1 += 1.0;
    }
    let padz = 0.03 * (z1 - z0);
    let (z0, z1) = (z0 - padz, z1 + padz);
    let (c0, c1) = (0.0, if c > 0.0 { c } else { 1.0 });
    let bar_w = 170u32;
    let (left, bottom, top, margin) = (75u32, 55u32, 60u32, 15u32);
    let w = opts.width;
    let plot_w = w.saturating_sub(bar_w + left + 2 * margin).max(50) as f64;
    let plot_h = (plot_w * (z1 - z0) / (c1 - c0)).clamp(250.0, 2400.0);
    let h = plot_h as u32 + bottom + top + 2 * margin;
    check_size(path, w, h)?;
    let root = BitMapBackend::new(path, (w, h)).into_drawing_area();
    root.fill(&WHITE).map_err(|e| plot_err(path, e))?;
    let (main, bar) = root.split_horizontally(w - bar_w);
    let what = match map.measure {
        DistanceMeasure::CentreDistance => "inter-grain distance",
        DistanceMeasure::Gap => "inter-grain gap",
    };
    let title = opts.title.clone().unwrap_or_else(|| {
        format!(
            "Crack map: {what}, {} of {} surface pairs separated (> {:.3} mm)",
            map.n_separated,
            map.segments.len(),
            map.threshold * mm
        )
    });
    let mut chart = ChartBuilder::on(&main)
        .margin(margin)
        .caption(title, (FAMILY, 22))
        .x_label_area_size(bottom)
        .y_label_area_size(left)
        .build_cartesian_2d(c0..c1, z0..z1)
        .map_err(|e| plot_err(path, e))?;
    chart
        .configure_mesh()
        .x_desc("θ·R, unrolled circumference (mm)")
        .y_desc("z (mm)")
        .label_style((FAMILY, 16))
        .axis_desc_style((FAMILY, 18))
        .light_line_style(RGBColor(240, 240, 240))
        .draw()
        .map_err(|e| plot_err(path, e))?;
    if map.segments.is_empty() {
        draw_note(&main, "no bonded pair near the surface").map_err(|e| plot_err(path, e))?;
    }
    let span = map.color_max - map.color_min;
    let t_of = |v: f64| {
        if span > 0.0 {
            (v - map.color_min) / span
        } else {
            1.0
        }
    };
    // Pieces of each segment on the unrolled surface, split at the seam.
    let pieces = |s: &crate::crack_map::CrackSegment| -> Vec<[(f64, f64); 2]> {
        let a = (s.a[0] * mm, s.a[1] * mm);
        let b = (s.b[0] * mm, s.b[1] * mm);
        if !s.wraps || c <= 0.0 {
            return vec![[a, b]];
        }
        let edge = if b.0 >= c { c } else { 0.0 };
        let f = if (b.0 - a.0).abs() > 0.0 { (edge - a.0) / (b.0 - a.0) } else { 0.0 };
        let zc = a.1 + f * (b.1 - a.1);
        let other = if edge == c { 0.0 } else { c };
        let shift = if edge == c { -c } else { c };
        vec![[a, (edge, zc)], [(other, zc), (b.0 + shift, b.1)]]
    };
    let mut order: Vec<usize> = (0..map.segments.len()).collect();
    order.sort_by(|&i, &j| map.segments[i].value.total_cmp(&map.segments[j].value));
    for k in order {
        let s = &map.segments[k];
        if !(s.value.is_finite() && s.a.iter().chain(&s.b).all(|v| v.is_finite())) {
            continue;
        }
        let col = cmap(t_of(s.value));
        let width = if s.separated { 4 } else { 2 };
        for p in pieces(s) {
            chart
                .draw_series(LineSeries::new(p, ShapeStyle::from(&col).stroke_width(width)))
                .map_err(|e| plot_err(path, e))?;
        }
    }
    let label = match map.measure {
        DistanceMeasure::CentreDistance => "distance (mm)",
        DistanceMeasure::Gap => "gap (mm)",
    };
    draw_colorbar(&bar, map.color_min * mm, map.color_max * mm, label, Some((map.threshold * mm, "separation")))
        .map_err(|e| plot_err(path, e))?;
    root.present().map_err(|e| plot_err(path, e))?;
    Ok(())
}
