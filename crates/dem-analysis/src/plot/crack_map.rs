//! Crack maps (paper Fig. 10): the inter-grain distance network on the
//! unrolled lateral surface, coloured blue (small) to red (separated), one
//! map or a row of maps of one run sharing one colour bar in mm.

use std::path::Path;

use plotters::coord::Shift;
use plotters::prelude::*;

use super::{check_size, cmap, draw_colorbar, draw_note, ensure_font, plot_err, PlotOptions, FAMILY};
use crate::crack_map::{CrackMap, DistanceMeasure};
use crate::error::AnalysisError;

/// Width of the colour bar, in pixels.
const BAR_W: u32 = 170;
/// Pixels around a map's plot: y labels, x labels, caption, margin.
const LEFT: u32 = 75;
const BOTTOM: u32 = 55;
const TOP: u32 = 60;
const MARGIN: u32 = 15;
/// Height of the figure title of a row, in pixels.
const ROW_TITLE: u32 = 45;

/// Millimetres per metre (the maps are drawn in mm).
const MM: f64 = 1e3;

/// One map of [`plot_crack_maps`] and its caption.
#[derive(Debug, Clone, Copy)]
pub struct CrackPanel<'a> {
    /// Caption above the map (e.g. its strain).
    pub caption: &'a str,
    /// The map.
    pub map: &'a CrackMap,
}

/// Plots a crack map: one line per drawn pair between the two grains'
/// unrolled positions (θ·R horizontally, z vertically, mm, equal scales),
/// coloured by its value on the map's colour scale (blue small, red large,
/// saturated beyond the scale), separated pairs drawn thicker and on top.
/// A colour bar in mm is on the right, with the initial mean and the
/// separation distance marked. Pairs that cross the θ = 0 seam are split at
/// the seam ([`crate::CrackSegment::pieces`]). The image height is adapted
/// to the aspect of the unrolled surface; the title defaults to the counts.
pub fn plot_crack_map(path: impl AsRef<Path>, map: &CrackMap, opts: &PlotOptions) -> Result<(), AnalysisError> {
    let caption = opts.title.clone().unwrap_or_else(|| {
        let what = match map.measure {
            DistanceMeasure::CentreDistance => "inter-grain distance",
            DistanceMeasure::Gap => "inter-grain gap",
        };
        format!(
            "Crack map: {what}, {} of {} surface pairs separated (> {:.3} mm)",
            map.n_separated,
            map.segments.len(),
            map.threshold * MM
        )
    });
    draw_maps(path.as_ref(), &[CrackPanel { caption: &caption, map }], None, opts.width)
}

/// Plots a row of crack maps of one run (e.g. at several strains), left to
/// right in the order given, each as in [`plot_crack_map`] with its caption,
/// on one z range and one colour bar, under the title `opts.title` (default:
/// the colour scale). `opts.width` is the width of the whole row.
///
/// Errors: no map, or maps whose colour scales or measures differ (they
/// could not share the bar; maps of one run with the default
/// [`crate::ColorRange`] share it).
pub fn plot_crack_maps(
    path: impl AsRef<Path>,
    panels: &[CrackPanel<'_>],
    opts: &PlotOptions,
) -> Result<(), AnalysisError> {
    let path = path.as_ref();
    let Some(first) = panels.first().map(|p| p.map) else {
        return Err(AnalysisError::Plot { path: path.display().to_string(), reason: "no crack map to draw".into() });
    };
    let same =
        |m: &CrackMap| m.color_min == first.color_min && m.color_max == first.color_max && m.measure == first.measure;
    if !panels.iter().all(|p| same(p.map)) {
        return Err(AnalysisError::Plot {
            path: path.display().to_string(),
            reason: "the maps have different colour scales or measures and cannot share one colour bar".into(),
        });
    }
    let title = opts.title.clone().unwrap_or_else(|| {
        let what = match first.measure {
            DistanceMeasure::CentreDistance => "Inter-grain distance",
            DistanceMeasure::Gap => "Inter-grain gap",
        };
        format!(
            "{what} on the unrolled surface: blue ≤ initial mean {:.3} mm, red ≥ separation {:.3} mm",
            first.color_min * MM,
            first.color_max * MM
        )
    });
    draw_maps(path, panels, Some(&title), opts.width)
}

/// Draws `panels` side by side (with `title` above them, if given) and the
/// colour bar of the first, in an image `width` pixels wide.
fn draw_maps(path: &Path, panels: &[CrackPanel<'_>], title: Option<&str>, width: u32) -> Result<(), AnalysisError> {
    ensure_font();
    let n = panels.len().max(1) as u32;
    let z = z_range(panels);
    let c = panels.iter().map(|p| p.map.circumference * MM).fold(0.0, f64::max);
    let c = if c > 0.0 { c } else { 1.0 };
    let panel_w = width.saturating_sub(BAR_W) / n;
    let plot_w = panel_w.saturating_sub(LEFT + 2 * MARGIN).max(50) as f64;
    let plot_h = (plot_w * (z.1 - z.0) / c).clamp(150.0, 2400.0);
    let title_h = if title.is_some() { ROW_TITLE } else { 0 };
    let h = plot_h as u32 + BOTTOM + TOP + 2 * MARGIN + title_h;
    check_size(path, width, h)?;
    let root = BitMapBackend::new(path, (width, h)).into_drawing_area();
    root.fill(&WHITE).map_err(|e| plot_err(path, e))?;
    let body = match title {
        Some(t) => root.titled(t, (FAMILY, 24)).map_err(|e| plot_err(path, e))?,
        None => root.clone(),
    };
    let (maps, bar) = body.split_horizontally(width - BAR_W);
    let areas = maps.split_evenly((1, n as usize));
    for (panel, area) in panels.iter().zip(&areas) {
        draw_panel(path, area, panel, c, z)?;
    }
    let map = panels[0].map;
    let label = match map.measure {
        DistanceMeasure::CentreDistance => "distance (mm)",
        DistanceMeasure::Gap => "gap (mm)",
    };
    let markers = [(map.initial_mean * MM, "initial mean"), (map.separation * MM, "separated")];
    draw_colorbar(&bar, map.color_min * MM, map.color_max * MM, label, &markers).map_err(|e| plot_err(path, e))?;
    root.present().map_err(|e| plot_err(path, e))?;
    Ok(())
}

/// The z range (mm) of all panels, padded by 3 %.
fn z_range(panels: &[CrackPanel<'_>]) -> (f64, f64) {
    let (mut z0, mut z1) = panels
        .iter()
        .filter(|p| !p.map.segments.is_empty())
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), p| (a.min(p.map.z_range[0]), b.max(p.map.z_range[1])));
    (z0, z1) = (z0 * MM, z1 * MM);
    if !(z1 > z0) {
        (z0, z1) = if z0.is_finite() { (z0 - 1.0, z0 + 1.0) } else { (-1.0, 1.0) };
    }
    let pad = 0.03 * (z1 - z0);
    (z0 - pad, z1 + pad)
}

/// One map in `area`: s ∈ [0, `c`] mm, z in `z` mm.
fn draw_panel<DB: DrawingBackend>(
    path: &Path,
    area: &DrawingArea<DB, Shift>,
    panel: &CrackPanel<'_>,
    c: f64,
    z: (f64, f64),
) -> Result<(), AnalysisError>
where
    DB::ErrorType: 'static,
{
    let map = panel.map;
    let mut chart = ChartBuilder::on(area)
        .margin(MARGIN)
        .caption(panel.caption, (FAMILY, 22))
        .x_label_area_size(BOTTOM)
        .y_label_area_size(LEFT)
        .build_cartesian_2d(0.0..c, z.0..z.1)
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
        draw_note(area, "no bonded pair near the surface").map_err(|e| plot_err(path, e))?;
    }
    // Lines 2 px wide (separated pairs 4 px) on a map 500 px wide or more, half that below.
    let thin = if area.dim_in_pixel().0 >= 500 + LEFT + 2 * MARGIN { 2 } else { 1 };
    let mut order: Vec<usize> = (0..map.segments.len()).collect();
    order.sort_by(|&i, &j| map.segments[i].value.total_cmp(&map.segments[j].value));
    for k in order {
        let s = &map.segments[k];
        if !(s.value.is_finite() && s.a.iter().chain(&s.b).all(|v| v.is_finite())) {
            continue;
        }
        let style = ShapeStyle::from(&cmap(map.color_fraction(s.value))).stroke_width(if s.separated {
            2 * thin
        } else {
            thin
        });
        for [a, b] in s.pieces(map.circumference) {
            chart
                .draw_series(LineSeries::new([(a[0] * MM, a[1] * MM), (b[0] * MM, b[1] * MM)], style))
                .map_err(|e| plot_err(path, e))?;
        }
    }
    Ok(())
}
