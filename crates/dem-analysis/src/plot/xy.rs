//! A measured quantity against a parameter: points joined by lines, one
//! series per quantity (e.g. the peak stress against the degree of
//! cementation, or one curve per confining pressure).

use std::path::Path;

use plotters::coord::Shift;
use plotters::prelude::*;

use super::{check_size, draw_legend, draw_note, ensure_font, palette, plot_err, PlotOptions, FAMILY};
use crate::error::AnalysisError;

/// One series of [`plot_xy`].
#[derive(Debug, Clone, Copy)]
pub struct XySeries<'a> {
    /// Legend label.
    pub label: &'a str,
    /// The points (x, y) in display units; non-finite ones are skipped.
    pub points: &'a [(f64, f64)],
    /// How the points are drawn.
    pub style: XyStyle,
}

/// How an [`XySeries`] is drawn.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum XyStyle {
    /// Points joined by a line (a densely sampled curve).
    Line,
    /// Joined, with a dot at each point (a few measured points in order).
    LineAndDots,
    /// Dots alone (points in no order, e.g. the evaluations of a calibration).
    Dots,
}

/// One panel of [`plot_xy_panels`]: its series and the title of its y axis.
#[derive(Debug, Clone, Copy)]
pub struct XyPanel<'a> {
    /// The series drawn in the panel.
    pub series: &'a [XySeries<'a>],
    /// Title of the panel's y axis.
    pub y_label: &'a str,
    /// Title of the panel's own x axis (`None`: the one all panels share).
    pub x_label: Option<&'a str>,
}

/// Plots `series` as lines (with a dot at each point when it asks), with the axis titles `x_label`
/// and `y_label`, the y axis starting at 0 (or below, for negative values).
pub fn plot_xy(
    path: impl AsRef<Path>,
    series: &[XySeries<'_>],
    x_label: &str,
    y_label: &str,
    opts: &PlotOptions,
) -> Result<(), AnalysisError> {
    let title = opts.title.clone().unwrap_or_else(|| format!("{y_label} against {x_label}"));
    plot_xy_panels(
        path,
        &[XyPanel { series, y_label, x_label: None }],
        x_label,
        &PlotOptions { title: Some(title), ..opts.clone() },
    )
}

/// Plots `panels` one above the other, each as [`plot_xy`] draws its
/// series, against the same x quantity `x_label`; the title (default: the
/// panels' y titles against `x_label`) is above the first one. The image's
/// height is shared equally among the panels.
pub fn plot_xy_panels(
    path: impl AsRef<Path>,
    panels: &[XyPanel<'_>],
    x_label: &str,
    opts: &PlotOptions,
) -> Result<(), AnalysisError> {
    let path = path.as_ref();
    check_size(path, opts.width, opts.height)?;
    ensure_font();
    let root = BitMapBackend::new(path, (opts.width, opts.height)).into_drawing_area();
    root.fill(&WHITE).map_err(|e| plot_err(path, e))?;
    let title = opts.title.clone().unwrap_or_else(|| {
        let ys: Vec<&str> = panels.iter().map(|p| p.y_label).collect();
        format!("{} against {x_label}", ys.join(", "))
    });
    let areas = root.split_evenly((panels.len().max(1), 1));
    for (k, (panel, area)) in panels.iter().zip(&areas).enumerate() {
        let caption = if k == 0 { Some(title.as_str()) } else { None };
        draw_panel(path, area, panel, panel.x_label.unwrap_or(x_label), caption)?;
    }
    if panels.is_empty() {
        draw_note(&root, "no point").map_err(|e| plot_err(path, e))?;
    }
    root.present().map_err(|e| plot_err(path, e))
}

/// Draws one panel into `area`, with `caption` above it when given.
fn draw_panel(
    path: &Path,
    area: &DrawingArea<BitMapBackend<'_>, Shift>,
    panel: &XyPanel<'_>,
    x_label: &str,
    caption: Option<&str>,
) -> Result<(), AnalysisError> {
    let series = panel.series;
    let finite = |s: &XySeries<'_>| -> Vec<(f64, f64)> {
        s.points.iter().copied().filter(|(x, y)| x.is_finite() && y.is_finite()).collect()
    };
    let all: Vec<(f64, f64)> = series.iter().flat_map(finite).collect();
    let (mut x0, mut x1) = all.iter().fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), p| (a.min(p.0), b.max(p.0)));
    let (mut y0, mut y1) = all.iter().fold((0.0f64, f64::NEG_INFINITY), |(a, b), p| (a.min(p.1), b.max(p.1)));
    if !(x1 > x0) {
        (x0, x1) = if x0.is_finite() { (x0 - 1.0, x0 + 1.0) } else { (0.0, 1.0) };
    }
    if !(y1 > y0) {
        (y0, y1) = (y0.min(0.0), y0.max(0.0) + 1.0);
    }
    if y0 < 0.0 {
        // Room below the lowest point, as there is above the highest.
        y0 -= 0.05 * (y1 - y0);
    }
    let pad = 0.05 * (x1 - x0);
    let mut builder = ChartBuilder::on(area);
    builder.margin(20).margin_right(40).x_label_area_size(55).y_label_area_size(90);
    if let Some(caption) = caption {
        builder.caption(caption, (FAMILY, 24));
    }
    let mut chart =
        builder.build_cartesian_2d(x0 - pad..x1 + pad, y0..y1 + 0.15 * (y1 - y0)).map_err(|e| plot_err(path, e))?;
    chart
        .configure_mesh()
        .x_desc(x_label)
        .y_desc(panel.y_label)
        .label_style((FAMILY, 16))
        .axis_desc_style((FAMILY, 18))
        .light_line_style(RGBColor(235, 235, 235))
        .draw()
        .map_err(|e| plot_err(path, e))?;
    if all.is_empty() {
        draw_note(area, "no point").map_err(|e| plot_err(path, e))?;
    }
    for (k, s) in series.iter().enumerate() {
        let colour = palette(k);
        let points = finite(s);
        let line = if s.style == XyStyle::Dots { vec![] } else { points.clone() };
        chart
            .draw_series(LineSeries::new(line, ShapeStyle::from(&colour).stroke_width(2)))
            .map_err(|e| plot_err(path, e))?
            .label(s.label)
            .legend(move |(x, y)| {
                PathElement::new(vec![(x, y), (x + 20, y)], ShapeStyle::from(&colour).stroke_width(3))
            });
        if s.style != XyStyle::Line {
            chart
                .draw_series(points.into_iter().map(|p| Circle::new(p, 5, colour.filled())))
                .map_err(|e| plot_err(path, e))?;
        }
    }
    if !series.is_empty() {
        draw_legend(&mut chart, path)?;
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn writes_a_png_also_without_points() {
        let dir = std::env::temp_dir().join(format!("dem-xy-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let points = [(0.01, 150.0), (0.05, 300.0), (f64::NAN, 1.0), (0.1, 410.0)];
        let series = [XySeries { label: "peak stress", points: &points, style: XyStyle::LineAndDots }];
        let path = dir.join("xy.png");
        plot_xy(&path, &series, "degree", "UCS (kPa)", &PlotOptions::default()).unwrap();
        assert!(std::fs::metadata(&path).unwrap().len() > 1000);
        let empty = dir.join("empty.png");
        plot_xy(&empty, &[], "x", "y", &PlotOptions::default()).unwrap();
        assert!(empty.exists());
        let panels = [
            XyPanel { series: &series, y_label: "UCS (kPa)", x_label: None },
            XyPanel { series: &[], y_label: "none", x_label: Some("nothing") },
        ];
        let stacked = dir.join("panels.png");
        plot_xy_panels(&stacked, &panels, "degree", &PlotOptions::default()).unwrap();
        assert!(std::fs::metadata(&stacked).unwrap().len() > 1000);
    }
}
