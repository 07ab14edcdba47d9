//! Overlays stress–strain curves from CSV files (columns `strain` and
//! `stress_pa`, e.g. `dem ucs`'s stress_strain.csv and a YADE run's curve):
//!
//! `cargo run --release -p dem-analysis --example compare_stress_strain -- OUT.png LABEL=FILE.csv ...`

use dem_analysis::plot::{plot_stress_strain, PlotOptions, StressStrainCurve};
use dem_analysis::{analyse_stress_strain, StressStrainSummary};

/// The `strain` and `stress_pa` columns of a CSV file.
fn read_curve(path: &str) -> Result<(Vec<f64>, Vec<f64>), String> {
    let text = std::fs::read_to_string(path).map_err(|e| format!("{path}: {e}"))?;
    let mut lines = text.lines();
    let header: Vec<&str> = lines.next().ok_or(format!("{path}: empty"))?.split(',').collect();
    let column = |name: &str| header.iter().position(|h| h.trim() == name).ok_or(format!("{path}: no column {name}"));
    let (i, j) = (column("strain")?, column("stress_pa")?);
    let mut curve = (Vec::new(), Vec::new());
    for (n, line) in lines.enumerate() {
        let cells: Vec<&str> = line.split(',').collect();
        let value = |k: usize| {
            cells.get(k).and_then(|c| c.trim().parse::<f64>().ok()).ok_or(format!("{path} line {}: bad number", n + 2))
        };
        curve.0.push(value(i)?);
        curve.1.push(value(j)?);
    }
    Ok(curve)
}

fn main() -> Result<(), String> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let (out, inputs) = args.split_first().ok_or("usage: OUT.png LABEL=FILE.csv ...")?;
    let mut curves = Vec::new();
    for input in inputs {
        let (label, path) = input.split_once('=').ok_or(format!("{input}: expected LABEL=FILE.csv"))?;
        let (strain, stress) = read_curve(path)?;
        let summary: StressStrainSummary =
            analyse_stress_strain(&strain, &stress, &Default::default()).map_err(|e| format!("{path}: {e}"))?;
        curves.push((label.to_string(), strain, stress, summary));
    }
    let views: Vec<StressStrainCurve> = curves
        .iter()
        .map(|(label, strain, stress, summary)| StressStrainCurve { label, strain, stress, summary: Some(summary) })
        .collect();
    plot_stress_strain(out, &views, &PlotOptions::default()).map_err(|e| e.to_string())
}
