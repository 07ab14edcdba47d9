//! Mohr circles of triaxial tests at failure, with their Mohr–Coulomb
//! envelope: normal stress σ on x, shear stress τ on y, both in kPa and on
//! the same scale, so that a circle looks round and the envelope's slope is
//! the friction angle.

use std::path::Path;

use plotters::prelude::*;

use super::{check_size, draw_legend, draw_note, ensure_font, palette, plot_err, PlotOptions, FAMILY};
use crate::error::AnalysisError;
use crate::mohr_coulomb::MohrCoulombFit;

/// Points drawn on each half circle.
const ARC_POINTS: usize = 180;

/// Plots the upper halves of the Mohr circles of `states` (σ3, σ1), Pa,
/// labelled by `labels`, and `envelope` when given, from σ = 0 (or its
/// intercept on the σ axis, for a negative cohesion) to the largest σ1.
pub fn plot_mohr_circles(
    path: impl AsRef<Path>,
    states: &[(f64, f64)],
    labels: &[String],
    envelope: Option<&MohrCoulombFit>,
    opts: &PlotOptions,
) -> Result<(), AnalysisError> {
    let path = path.as_ref();
    check_size(path, opts.width, opts.height)?;
    crate::error::check_len("labels", states.len(), labels.len())?;
    ensure_font();
    let circles: Vec<(f64, f64, &String)> = states
        .iter()
        .zip(labels)
        .filter(|((s3, s1), _)| s3.is_finite() && s1.is_finite())
        .map(|((s3, s1), l)| (0.5e-3 * (s1 + s3), 0.5e-3 * (s1 - s3).abs(), l))
        .collect();
    let x_max = circles.iter().map(|(c, r, _)| c + r).fold(0.0f64, f64::max).max(1.0) * 1.1;
    // Equal scales: the y range follows from the x range and the plot's aspect.
    let (plot_w, plot_h) = (opts.width.saturating_sub(150) as f64, opts.height.saturating_sub(140) as f64);
    let y_max = x_max * plot_h / plot_w.max(1.0);
    let root = BitMapBackend::new(path, (opts.width, opts.height)).into_drawing_area();
    root.fill(&WHITE).map_err(|e| plot_err(path, e))?;
    let title = opts.title.clone().unwrap_or_else(|| match envelope {
        Some(f) => {
            format!("Mohr circles at peak: φ = {:.1}°, c = {:.1} kPa", f.friction_angle_deg, 1e-3 * f.cohesion_pa)
        }
        None => "Mohr circles at peak".to_string(),
    });
    let mut chart = ChartBuilder::on(&root)
        .margin(20)
        .margin_right(40)
        .caption(title, (FAMILY, 24))
        .x_label_area_size(55)
        .y_label_area_size(90)
        .build_cartesian_2d(0.0..x_max, 0.0..y_max)
        .map_err(|e| plot_err(path, e))?;
    chart
        .configure_mesh()
        .x_desc("normal stress σ (kPa)")
        .y_desc("shear stress τ (kPa)")
        .label_style((FAMILY, 16))
        .axis_desc_style((FAMILY, 18))
        .light_line_style(RGBColor(235, 235, 235))
        .draw()
        .map_err(|e| plot_err(path, e))?;
    if circles.is_empty() {
        draw_note(&root, "no test").map_err(|e| plot_err(path, e))?;
    }
    for (k, &(centre, radius, label)) in circles.iter().enumerate() {
        let colour = palette(k);
        let arc = (0..=ARC_POINTS).map(|i| {
            let a = std::f64::consts::PI * i as f64 / ARC_POINTS as f64;
            (centre + radius * a.cos(), radius * a.sin())
        });
        chart
            .draw_series(LineSeries::new(arc, ShapeStyle::from(&colour).stroke_width(2)))
            .map_err(|e| plot_err(path, e))?
            .label(label.as_str())
            .legend(move |(x, y)| {
                PathElement::new(vec![(x, y), (x + 20, y)], ShapeStyle::from(&colour).stroke_width(3))
            });
    }
    if let Some(fit) = envelope {
        let tan = fit.friction_angle_deg.to_radians().tan();
        let c_kpa = 1e-3 * fit.cohesion_pa;
        let x0 = if c_kpa < 0.0 && tan > 0.0 { -c_kpa / tan } else { 0.0 };
        let line = [(x0, c_kpa + tan * x0), (x_max, c_kpa + tan * x_max)];
        chart
            .draw_series(LineSeries::new(line, ShapeStyle::from(&BLACK).stroke_width(2)))
            .map_err(|e| plot_err(path, e))?
            .label("Mohr–Coulomb envelope")
            .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], ShapeStyle::from(&BLACK).stroke_width(3)));
    }
    if !circles.is_empty() {
        draw_legend(&mut chart, path)?;
    }
    root.present().map_err(|e| plot_err(path, e))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::mohr_coulomb::fit_mohr_coulomb;

    #[test]
    fn writes_circles_and_envelope_and_an_empty_plot() {
        let dir = std::env::temp_dir().join(format!("dem-mohr-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let states = [(50e3, 180e3), (100e3, 330e3), (200e3, 640e3)];
        let labels: Vec<String> = states.iter().map(|s| format!("σ3 = {:.0} kPa", s.0 / 1e3)).collect();
        let fit = fit_mohr_coulomb(&states).unwrap();
        let path = dir.join("mohr.png");
        plot_mohr_circles(&path, &states, &labels, Some(&fit), &PlotOptions::default()).unwrap();
        assert!(std::fs::metadata(&path).unwrap().len() > 1000);
        let empty = dir.join("empty.png");
        plot_mohr_circles(&empty, &[], &[], None, &PlotOptions::default()).unwrap();
        assert!(empty.exists());
        assert!(plot_mohr_circles(&empty, &states, &labels[..1], None, &PlotOptions::default()).is_err());
    }
}
