//! The jawad sample (Table 2) cemented by calcite bridges at several
//! degrees of cementation: one `dem ucs` run per degree, through the
//! library, then `sweep.csv` and `cementation_sweep.png` (peak stress and
//! initial modulus against the degree).
//!
//! ```text
//! cargo run --release -p dem-cli --example cementation_sweep -- \
//!     --degrees 0.01,0.02,0.05,0.1,0.15 --out out/cementation-sweep [--quick]
//! ```
//!
//! Each run's own folder (`<out>/degree-<D>`) holds every output of
//! `dem ucs`. The law and its parameters are those of
//! `examples/cases/ucs_calcite.toml` (or `--config`).

use clap::Parser;
use dem_analysis::plot::{plot_xy, PlotOptions, XySeries, XyStyle};
use dem_cli::cases::ucs::{UcsConfig, UcsPreset, UcsSummary};
use dem_cli::cases::CaseArgs;
use dem_cli::error::CliError;
use std::io::Write;
use std::path::PathBuf;

/// Options of the sweep.
#[derive(Parser)]
struct Sweep {
    /// Degrees of cementation (mean calcite contents), comma-separated.
    #[arg(long, value_delimiter = ',', default_value = "0.01,0.02,0.05,0.1,0.15")]
    degrees: Vec<f64>,
    /// Case config with a law that reads the calcite.
    #[arg(long, default_value = "examples/cases/ucs_calcite.toml")]
    config: PathBuf,
    /// Output folder.
    #[arg(long, default_value = "out/cementation-sweep")]
    out: PathBuf,
    /// The small samples of `dem ucs --quick`.
    #[arg(long)]
    quick: bool,
    /// Replace an earlier sweep's runs.
    #[arg(long)]
    overwrite: bool,
}

fn main() -> Result<(), CliError> {
    let sweep = Sweep::parse();
    let laws = dem_cli::laws::Laws::builtin();
    let mut rows = Vec::new();
    for &degree in &sweep.degrees {
        let args = CaseArgs {
            config: Some(sweep.config.clone()),
            seed: None,
            threads: None,
            particles: None,
            out: Some(sweep.out.join(format!("degree-{degree}"))),
            quick: sweep.quick,
            quiet: true,
            json: false,
            checkpoint_every: None,
            resume: false,
            overwrite: sweep.overwrite,
            stop_after_steps: None,
        };
        let summary = laws.run_ucs(&args, UcsConfig::of_args(&args, UcsPreset::Jawad, Some(degree), false)?)?;
        println!(
            "degree {degree}: peak {:.1} kPa at {:.2} %, {}, {:.0} s",
            1e-3 * summary.peak_stress_pa,
            100.0 * summary.strain_at_peak,
            summary.failure_mode,
            summary.wall_time_s
        );
        rows.push((degree, summary));
    }
    write_csv(&sweep, &rows)?;
    plot(&sweep, &rows)
}

fn write_csv(sweep: &Sweep, rows: &[(f64, UcsSummary)]) -> Result<(), CliError> {
    let mut text = String::from(
        "cementation_degree,peak_stress_pa,strain_at_peak,initial_modulus_pa,bonds_initial,bonds_broken_tensile,bonds_broken_shear,column_stands,failure_mode,wall_time_s\n",
    );
    for (d, s) in rows {
        text += &format!(
            "{d},{},{},{},{},{},{},{},{},{:.1}\n",
            s.peak_stress_pa,
            s.strain_at_peak,
            s.initial_modulus_pa,
            s.bonds_initial,
            s.bonds_broken_tensile,
            s.bonds_broken_shear,
            s.column_stands,
            s.failure_mode,
            s.wall_time_s
        );
    }
    let path = sweep.out.join("sweep.csv");
    let io = |e: std::io::Error| CliError::Message(format!("{}: {e}", path.display()));
    let temporary = path.with_extension("csv.part");
    std::fs::File::create(&temporary).and_then(|mut f| f.write_all(text.as_bytes())).map_err(io)?;
    std::fs::rename(&temporary, &path).map_err(io)
}

fn plot(sweep: &Sweep, rows: &[(f64, UcsSummary)]) -> Result<(), CliError> {
    let standing = || rows.iter().filter(|(_, s)| s.column_stands);
    let peaks: Vec<(f64, f64)> = standing().map(|(d, s)| (100.0 * d, 1e-3 * s.peak_stress_pa)).collect();
    let moduli: Vec<(f64, f64)> = standing().map(|(d, s)| (100.0 * d, 1e-4 * s.initial_modulus_pa)).collect();
    let series = [
        XySeries { label: "unconfined compressive strength (kPa)", points: &peaks, style: XyStyle::LineAndDots },
        XySeries { label: "initial modulus (10 kPa)", points: &moduli, style: XyStyle::LineAndDots },
    ];
    let title = format!(
        "Jawad sample, calcite bridges: strength against degree of cementation{}",
        if sweep.quick { " (quick samples)" } else { "" }
    );
    let options = PlotOptions { title: Some(title), ..PlotOptions::default() };
    let path = sweep.out.join("cementation_sweep.png");
    plot_xy(&path, &series, "degree of cementation: mean calcite content (%)", "kPa, 10 kPa", &options)
        .map_err(|e| CliError::Message(e.to_string()))
}
