//! Picture of the failed sample (paper Fig. 11): a side projection of the
//! grains coloured by a per-grain value (broken bonds, displacement, ...).

use std::path::Path;

use plotters::prelude::*;

use super::{check_size, cmap, draw_colorbar, ensure_font, plot_err, text_width, PlotOptions, FAMILY};
use crate::error::{check_finite3, check_len, AnalysisError, Result};

/// How to project the sample.
#[derive(Debug, Clone, PartialEq)]
pub struct SampleView {
    /// Project along x (picture plane y–z) when true, along y (picture plane
    /// x–z) when false (default).
    pub along_x: bool,
    /// Only grains whose depth coordinate (x when `along_x`, else y; m) lies
    /// in this range are drawn (e.g. a thin slice through the axis to see
    /// inside). `None`: all grains, far ones first so the near surface is
    /// on top, like a photograph.
    pub depth_range: Option<[f64; 2]>,
    /// Multiplier from value units to displayed units (e.g. 1e3 for m → mm).
    pub value_scale: f64,
    /// Colour-bar label, with the displayed unit.
    pub value_label: String,
    /// Colour range in displayed units. `None`: min..max of the values.
    pub range: Option<[f64; 2]>,
}

impl Default for SampleView {
    fn default() -> Self {
        Self {
            along_x: false,
            depth_range: None,
            value_scale: 1.0,
            value_label: "broken bonds per grain".into(),
            range: None,
        }
    }
}

/// Number of broken bonds per grain: for each pair in `broken_pairs`, both
/// grains count one. Errors if an index is ≥ `n_particles`.
pub fn broken_bond_counts(n_particles: usize, broken_pairs: &[[usize; 2]]) -> Result<Vec<f64>> {
    let mut c = vec![0.0; n_particles];
    for (k, p) in broken_pairs.iter().enumerate() {
        for &i in p {
            if i >= n_particles {
                return Err(AnalysisError::IndexOutOfRange {
                    what: "broken_pairs",
                    entry: k,
                    index: i,
                    len: n_particles,
                });
            }
            c[i] += 1.0;
        }
    }
    Ok(c)
}

/// Displacement magnitude |current − initial| of each grain, in m.
pub fn displacement_magnitudes(initial: &[[f64; 3]], current: &[[f64; 3]]) -> Result<Vec<f64>> {
    check_len("current", initial.len(), current.len())?;
    check_finite3("initial", initial)?;
    check_finite3("current", current)?;
    Ok(initial
        .iter()
        .zip(current)
        .map(|(a, b)| ((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2) + (a[2] - b[2]).powi(2)).sqrt())
        .collect())
}

/// Draws the side projection of the grains (mm, equal scales), each a disc
/// of its radius coloured by its value (jet map, blue = small), with a colour
/// bar. Grains with non-finite values are grey. The image height adapts to
/// the sample's aspect.
pub fn plot_failed_sample(
    path: impl AsRef<Path>,
    positions: &[[f64; 3]],
    radii: &[f64],
    values: &[f64],
    view: &SampleView,
    opts: &PlotOptions,
) -> Result<()> {
    let path = path.as_ref();
    check_len("radii", positions.len(), radii.len())?;
    check_len("values", positions.len(), values.len())?;
    ensure_font();
    let mm = 1e3;
    let (hx, dx) = if view.along_x { (1, 0) } else { (0, 1) };
    let mut idx: Vec<usize> = (0..positions.len())
        .filter(|&i| positions[i].iter().all(|v| v.is_finite()) && radii[i].is_finite() && radii[i] >= 0.0)
        .filter(|&i| view.depth_range.is_none_or(|[a, b]| positions[i][dx] >= a && positions[i][dx] <= b))
        .collect();
    // Far grains first (the viewer looks from −depth towards +depth: grains
    // with small depth are nearest and drawn last).
    idx.sort_by(|&i, &j| positions[j][dx].total_cmp(&positions[i][dx]));
    let (mut x0, mut x1, mut z0, mut z1) = (f64::INFINITY, f64::NEG_INFINITY, f64::INFINITY, f64::NEG_INFINITY);
    for &i in &idx {
        let p = positions[i];
        x0 = x0.min((p[hx] - radii[i]) * mm);
        x1 = x1.max((p[hx] + radii[i]) * mm);
        z0 = z0.min((p[2] - radii[i]) * mm);
        z1 = z1.max((p[2] + radii[i]) * mm);
    }
    if !(x1 > x0 && z1 > z0) {
        (x0, x1, z0, z1) = (-1.0, 1.0, -1.0, 1.0);
    }
    let (px, pz) = (0.05 * (x1 - x0), 0.03 * (z1 - z0));
    let (mut x0, mut x1, z0, z1) = (x0 - px, x1 + px, z0 - pz, z1 + pz);
    let shown: Vec<f64> = idx.iter().map(|&i| values[i] * view.value_scale).filter(|v| v.is_finite()).collect();
    let (vmin, vmax) = match view.range {
        Some([a, b]) if a.is_finite() && b.is_finite() && b > a => (a, b),
        _ => {
            let a = shown.iter().copied().fold(f64::INFINITY, f64::min);
            let b = shown.iter().copied().fold(f64::NEG_INFINITY, f64::max);
            if a.is_finite() && b > a {
                (a, b)
            } else if a.is_finite() {
                (a, a + 1.0)
            } else {
                (0.0, 1.0)
            }
        }
    };
    let bar_w = 190u32;
    let (left, bottom, top, margin) = (70u32, 55u32, 60u32, 15u32);
    let h = opts.height;
    let plot_h = h.saturating_sub(bottom + top + 2 * margin).max(50) as f64;
    let title = opts.title.clone().unwrap_or_else(|| "Failed sample (side view)".to_string());
    let mut plot_w = (plot_h * (x1 - x0) / (z1 - z0)).min(3000.0);
    // Wide enough for the title: widen the x range to keep equal scales.
    // The title is centred over the main area (plot + y labels + margins).
    let min_w = (text_width(&title, 22.0) + 30.0 - (left + 2 * margin) as f64).max(320.0);
    if plot_w < min_w {
        let extra = 0.5 * (x1 - x0) * (min_w / plot_w - 1.0);
        x0 -= extra;
        x1 += extra;
        plot_w = min_w;
    }
    let w = plot_w as u32 + left + 2 * margin + bar_w;
    check_size(path, w, h)?;
    let px_per_mm = plot_w / (x1 - x0);
    let root = BitMapBackend::new(path, (w, h)).into_drawing_area();
    root.fill(&WHITE).map_err(|e| plot_err(path, e))?;
    let (main, bar) = root.split_horizontally(w - bar_w);
    let mut chart = ChartBuilder::on(&main)
        .margin(margin)
        .caption(title, (FAMILY, 22))
        .x_label_area_size(bottom)
        .y_label_area_size(left)
        .build_cartesian_2d(x0..x1, z0..z1)
        .map_err(|e| plot_err(path, e))?;
    chart
        .configure_mesh()
        .disable_mesh()
        .x_labels(7)
        .x_desc(if view.along_x { "y (mm)" } else { "x (mm)" })
        .y_desc("z (mm)")
        .label_style((FAMILY, 16))
        .axis_desc_style((FAMILY, 18))
        .draw()
        .map_err(|e| plot_err(path, e))?;
    let span = vmax - vmin;
    for &i in &idx {
        let p = positions[i];
        let v = values[i] * view.value_scale;
        let col = if v.is_finite() { cmap((v - vmin) / span) } else { RGBColor(150, 150, 150) };
        let rad = ((radii[i] * mm * px_per_mm).round() as i32).max(1);
        chart
            .draw_series([
                Circle::new((p[hx] * mm, p[2] * mm), rad, col.filled()),
                Circle::new((p[hx] * mm, p[2] * mm), rad, ShapeStyle::from(&RGBColor(60, 60, 60)).stroke_width(1)),
            ])
            .map_err(|e| plot_err(path, e))?;
    }
    draw_colorbar(&bar, vmin, vmax, &view.value_label, &[]).map_err(|e| plot_err(path, e))?;
    root.present().map_err(|e| plot_err(path, e))?;
    Ok(())
}
