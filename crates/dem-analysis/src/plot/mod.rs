//! PNG plots of the measurements (plotters, bitmap backend).
//!
//! Text is drawn with ab_glyph from DejaVuSans.ttf embedded in the crate
//! (`assets/`, Bitstream Vera / Arev licence beside it), so no system font is
//! needed. Every function writes one PNG and returns an error naming the file
//! if the backend fails; none panics on empty data (it draws an empty plot
//! with a note).

mod crack_map;
mod heap;
mod mean_force;
mod mohr;
mod pile;
mod sample;
mod stress_strain;
mod xy;

pub use crack_map::{plot_crack_map, plot_crack_maps, CrackPanel};
pub use heap::plot_heap_profiles;
pub use mean_force::plot_mean_force;
pub use mohr::plot_mohr_circles;
pub use pile::plot_pile;
pub use sample::{broken_bond_counts, displacement_magnitudes, plot_failed_sample, SampleView};
pub use stress_strain::{plot_stress_strain, StressStrainCurve};
pub use xy::{plot_xy, plot_xy_panels, XyPanel, XySeries, XyStyle};

use std::path::Path;
use std::sync::Once;

use plotters::coord::types::RangedCoordf64;
use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};
use plotters::style::{register_font, FontStyle};

use crate::error::AnalysisError;

/// The embedded font (DejaVu Sans).
static FONT: &[u8] = include_bytes!("../../assets/DejaVuSans.ttf");
static REGISTER: Once = Once::new();

/// Font family name used by all plots.
pub(crate) const FAMILY: &str = "sans-serif";

/// Registers the embedded font with plotters (idempotent, thread-safe).
pub(crate) fn ensure_font() {
    REGISTER.call_once(|| {
        for style in [FontStyle::Normal, FontStyle::Bold, FontStyle::Italic, FontStyle::Oblique] {
            // The bytes are a valid TrueType font checked by the tests; a
            // failure would only lose text, so it is ignored here.
            let _ = register_font(FAMILY, style, FONT);
        }
    });
}

/// Size and title of a plot.
#[derive(Debug, Clone, PartialEq)]
pub struct PlotOptions {
    /// Image width, in pixels (default 1200).
    pub width: u32,
    /// Image height, in pixels (default 800; some plots adapt it to keep
    /// equal scales on both axes).
    pub height: u32,
    /// Title (default: a title built from the results).
    pub title: Option<String>,
}

impl Default for PlotOptions {
    fn default() -> Self {
        Self { width: 1200, height: 800, title: None }
    }
}

/// Blue → cyan → green → yellow → red colour map ("jet"), `t` in [0, 1]
/// (clamped; NaN gives grey). Returns (r, g, b).
pub fn colormap(t: f64) -> (u8, u8, u8) {
    if !t.is_finite() {
        return (128, 128, 128);
    }
    let t = t.clamp(0.0, 1.0);
    let f = |x: f64| (255.0 * (1.5 - (4.0 * t - x).abs()).clamp(0.0, 1.0)).round() as u8;
    (f(3.0), f(2.0), f(1.0))
}

pub(crate) fn cmap(t: f64) -> RGBColor {
    let (r, g, b) = colormap(t);
    RGBColor(r, g, b)
}

/// Distinct line colours for overlaid series.
pub(crate) fn palette(k: usize) -> RGBColor {
    const P: [RGBColor; 8] = [
        RGBColor(31, 119, 180),
        RGBColor(214, 39, 40),
        RGBColor(44, 160, 44),
        RGBColor(255, 127, 14),
        RGBColor(148, 103, 189),
        RGBColor(140, 86, 75),
        RGBColor(227, 119, 194),
        RGBColor(23, 190, 207),
    ];
    P[k % P.len()]
}

/// Draws the series legend in the upper right corner, the same in every plot.
pub(crate) fn draw_legend<'a, DB: DrawingBackend + 'a, CT: plotters::coord::CoordTranslate>(
    chart: &mut ChartContext<'a, DB, CT>,
    path: &Path,
) -> Result<(), AnalysisError>
where
    DB::ErrorType: 'static,
{
    chart
        .configure_series_labels()
        .position(SeriesLabelPosition::UpperRight)
        .background_style(WHITE.mix(0.85))
        .border_style(BLACK)
        .label_font((FAMILY, 16))
        .draw()
        .map_err(|e| plot_err(path, e))
}

pub(crate) fn plot_err(path: &Path, e: impl std::fmt::Display) -> AnalysisError {
    AnalysisError::Plot { path: path.display().to_string(), reason: e.to_string() }
}

pub(crate) fn check_size(path: &Path, w: u32, h: u32) -> Result<(), AnalysisError> {
    if (64..=10_000).contains(&w) && (64..=10_000).contains(&h) {
        Ok(())
    } else {
        Err(AnalysisError::Plot {
            path: path.display().to_string(),
            reason: format!("image size {w}×{h} px outside 64..=10000"),
        })
    }
}

/// Draws a vertical colour bar into `area`: values from `vmin` to `vmax`
/// (already in display units), labelled `label`.
/// Each of `markers` is a value drawn as a black line with its label.
pub(crate) fn draw_colorbar<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    vmin: f64,
    vmax: f64,
    label: &str,
    markers: &[(f64, &str)],
) -> Result<(), String> {
    let (lo, hi) = if vmax > vmin { (vmin, vmax) } else { (vmin, vmin + 1.0) };
    let step = (hi - lo) / 8.0;
    let decimals = if step > 0.0 { (-(step.log10().floor()) as i32).clamp(0, 12) as usize } else { 3 };
    let mut chart = ChartBuilder::on(area)
        .margin_top(40)
        .margin_bottom(60)
        .margin_right(10)
        .y_label_area_size(70)
        .caption(label, (FAMILY, 18))
        .build_cartesian_2d(0.0..1.0, lo..hi)
        .map_err(|e| e.to_string())?;
    chart
        .configure_mesh()
        .disable_x_mesh()
        .disable_y_mesh()
        .disable_x_axis()
        .y_labels(8)
        .y_label_formatter(&|v| {
            if (1e-3..1e5).contains(&v.abs()) || *v == 0.0 {
                format!("{v:.decimals$}")
            } else {
                format_tick(*v)
            }
        })
        .label_style((FAMILY, 15))
        .draw()
        .map_err(|e| e.to_string())?;
    let steps = 200;
    chart
        .draw_series((0..steps).map(|k| {
            let a = lo + (hi - lo) * k as f64 / steps as f64;
            let b = lo + (hi - lo) * (k + 1) as f64 / steps as f64;
            Rectangle::new([(0.0, a), (1.0, b)], cmap((k as f64 + 0.5) / steps as f64).filled())
        }))
        .map_err(|e| e.to_string())?;
    for &(v, text) in markers {
        if !(v.is_finite() && v >= lo && v <= hi) {
            continue;
        }
        chart
            .draw_series([PathElement::new(vec![(0.0, v), (1.0, v)], ShapeStyle::from(&BLACK).stroke_width(3))])
            .map_err(|e| e.to_string())?;
        // Label on a white box 20 px high just above the line (below it at the top).
        let bar_px = chart.plotting_area().get_pixel_range().1.len().max(1) as f64;
        let hbox = (hi - lo) * (20.0 / bar_px).min(0.5);
        let (b0, b1) = if v + hbox <= hi { (v, v + hbox) } else { (v - hbox, v) };
        chart.draw_series([Rectangle::new([(0.03, b0), (0.97, b1)], WHITE.filled())]).map_err(|e| e.to_string())?;
        draw_label(&chart, text, (0.0, 0.5 * (b0 + b1)), 6, 14, VPos::Center)?;
    }
    Ok(())
}

/// Draws `text` (font size `size` px) beside the data point `at` of
/// `chart`: starting `gap` pixels to its right, or, if it would not fit
/// there, ending `gap` pixels to its left; vertically aligned at `at` as `v`
/// says; then moved as little as needed to stay inside the plotting area.
/// Every annotation goes through here, so none is cut at an edge.
pub(crate) fn draw_label<DB: DrawingBackend>(
    chart: &ChartContext<'_, DB, Cartesian2d<RangedCoordf64, RangedCoordf64>>,
    text: &str,
    at: (f64, f64),
    gap: i32,
    size: u32,
    v: VPos,
) -> Result<(), String> {
    let area = chart.plotting_area();
    let style = TextStyle::from((FAMILY, size).into_font()).color(&BLACK);
    let (w, h) = area.estimate_text_size(text, &style).map_err(|e| e.to_string())?;
    let (w, h) = (w as i32, h as i32);
    let (xr, yr) = area.get_pixel_range();
    let (px, py) = area.map_coordinate(&at);
    let pad = 3;
    let right = px + gap;
    let left = if right + w <= xr.end - pad { right } else { px - gap - w };
    let top = match v {
        VPos::Top => py,
        VPos::Center => py - h / 2,
        VPos::Bottom => py - h,
    };
    let x = left.min(xr.end - w - pad).max(xr.start + pad);
    let y = top.min(yr.end - h - pad).max(yr.start + pad);
    let style = style.pos(Pos::new(HPos::Left, VPos::Top));
    area.use_screen_coord().draw(&Text::new(text.to_string(), (x, y), style)).map_err(|e| e.to_string())
}

/// Tick label with a sensible number of digits.
pub(crate) fn format_tick(v: f64) -> String {
    let a = v.abs();
    if a == 0.0 {
        "0".into()
    } else if !(1e-3..1000.0).contains(&a) {
        format!("{v:.2e}")
    } else if a >= 100.0 {
        format!("{v:.0}")
    } else if a >= 10.0 {
        format!("{v:.1}")
    } else if a >= 1.0 {
        format!("{v:.2}")
    } else {
        format!("{v:.3}")
    }
}

/// `v` with `digits` significant digits (no exponent for |v| in 1e-3..1e6).
pub(crate) fn sig(v: f64, digits: usize) -> String {
    if !v.is_finite() {
        return "–".into();
    }
    if v == 0.0 {
        return "0".into();
    }
    let mag = v.abs().log10().floor() as i32;
    if !(-3..6).contains(&mag) {
        return format!("{:.*e}", digits.saturating_sub(1), v);
    }
    let decimals = (digits as i32 - 1 - mag).max(0) as usize;
    format!("{v:.decimals$}")
}

/// Unit and divisor for a stress or modulus in Pa: kPa below 1 MPa, MPa
/// below 1 GPa, GPa above.
pub(crate) fn pressure_unit(v: f64) -> (&'static str, f64) {
    let a = v.abs();
    if a >= 1e9 {
        ("GPa", 1e9)
    } else if a >= 1e6 {
        ("MPa", 1e6)
    } else {
        ("kPa", 1e3)
    }
}

/// Rough pixel width of `text` at `size` px in DejaVu Sans.
pub(crate) fn text_width(text: &str, size: f64) -> f64 {
    0.6 * size * text.chars().count() as f64
}

/// Draws a centred note (e.g. "no data") on an area.
pub(crate) fn draw_note<DB: DrawingBackend>(area: &DrawingArea<DB, Shift>, text: &str) -> Result<(), String> {
    let (w, h) = area.dim_in_pixel();
    area.draw(&Text::new(
        text.to_string(),
        (w as i32 / 2 - 8 * text.chars().count() as i32 / 2, h as i32 / 2),
        (FAMILY, 22).into_font().color(&BLACK),
    ))
    .map_err(|e| e.to_string())
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Draws `text` beside a point at the right edge of a chart in memory
    /// and returns the image and the chart's pixel range.
    fn label_at_the_edge(text: &str, at: (f64, f64)) -> (Vec<u8>, (std::ops::Range<i32>, std::ops::Range<i32>)) {
        ensure_font();
        let (w, h) = (400u32, 200u32);
        let mut buf = vec![255u8; (w * h * 3) as usize];
        let range = {
            let root = BitMapBackend::with_buffer(&mut buf, (w, h)).into_drawing_area();
            let chart = ChartBuilder::on(&root).margin(40).build_cartesian_2d(0.0..1.0, 0.0..1.0).unwrap();
            draw_label(&chart, text, at, 8, 16, VPos::Center).unwrap();
            let range = chart.plotting_area().get_pixel_range();
            root.present().unwrap();
            range
        };
        (buf, range)
    }

    #[test]
    fn labels_stay_inside_the_plotting_area() {
        // A point at the right edge and one at the top: the labels would
        // run 40 px and more past the plotting area if not moved.
        for at in [(0.98, 0.5), (0.5, 1.0), (1.0, 0.0)] {
            let (buf, (xr, yr)) = label_at_the_edge("peak 383.4 kPa, ε = 6.22%", at);
            let ink = |x: i32, y: i32| buf[((y * 400 + x) * 3) as usize] < 128;
            let inked: Vec<(i32, i32)> =
                (0..200).flat_map(|y| (0..400).map(move |x| (x, y))).filter(|&(x, y)| ink(x, y)).collect();
            assert!(inked.len() > 100, "the label is drawn at {at:?}");
            assert!(inked.iter().all(|(x, y)| xr.contains(x) && yr.contains(y)), "ink outside the area at {at:?}");
        }
    }
}
