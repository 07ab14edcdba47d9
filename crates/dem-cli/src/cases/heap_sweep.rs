//! `dem heap --triad-fractions f1,f2,…`: case 2 at several degrees of
//! aggregation (issue 16, item 4). Each fraction runs the usual heap in its
//! own folder `triad-fraction-<f>/` (its outputs and summary.json, as
//! `dem heap --triad-fraction f` writes them); the top folder then gets
//! `triad_sweep.csv` (one row per fraction, read from the folders'
//! summary.json), `triad_sweep.png` (H, the cone angle and n against f) and
//! a summary.json with how each figure changes with f.
//!
//! With `--resume`, a fraction whose folder holds a finished heap is read
//! back instead of run again, one with a checkpoint is resumed, and the
//! others run.

use super::heap::HeapConfig;
use super::phase::{claim_folder, provenance};
use super::CaseArgs;
use crate::error::CliError;
use crate::laws::Laws;
use crate::provenance::Provenance;
use crate::report::Report;
use crate::run_folder;
use dem_analysis::plot::{plot_xy_panels, PlotOptions, XyPanel, XySeries, XyStyle};
use dem_analysis::{fit_line, LineFit};
use serde::{Deserialize, Serialize};
use std::path::Path;
use std::time::Instant;

/// The table of the sweep, in the top folder.
pub const CSV_FILE: &str = "triad_sweep.csv";
/// The plot of the sweep, in the top folder.
pub const PNG_FILE: &str = "triad_sweep.png";
/// Columns of [`CSV_FILE`].
const COLUMNS: [&str; 7] =
    ["triad_fraction", "heap_height_m", "slope_angle_deg", "profile_exponent", "profile_r2", "particles", "clumps"];

/// The folder of the heap at triad fraction `f`: `triad-fraction-0.25`.
pub fn heap_folder(f: f64) -> String {
    format!("triad-fraction-{f}")
}

/// Refuses an empty list, a fraction outside [0, 1] and a fraction given twice.
pub fn check_fractions(fractions: &[f64]) -> Result<(), CliError> {
    let refuse = |why: String| Err(CliError::Message(format!("--triad-fractions: {why}")));
    if fractions.is_empty() {
        return refuse("no fraction given: give one or more fractions in [0, 1], e.g. 0,0.5,1".into());
    }
    for (k, &f) in fractions.iter().enumerate() {
        if !(0.0..=1.0).contains(&f) {
            return refuse(format!(
                "{f} (fraction {} of the list) must be in [0, 1] (the fraction of the spheres in triads)",
                k + 1
            ));
        }
        if fractions[..k].contains(&f) {
            return refuse(format!("{f} is given twice: each fraction is one heap"));
        }
    }
    Ok(())
}

/// One heap of the sweep: the figures of its folder's summary.json.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct SweepHeap {
    /// Fraction of the spheres in triads.
    pub triad_fraction: f64,
    /// Height H of the heap, m (`None`: not measured).
    pub heap_height_m: Option<f64>,
    /// Cone slope angle, degrees.
    pub slope_angle_deg: Option<f64>,
    /// Exponent n of h(r) = H(1 − (r/R)^n).
    pub profile_exponent: Option<f64>,
    /// R² of that fit.
    pub profile_r2: Option<f64>,
    /// Spheres.
    pub particles: usize,
    /// Triads.
    pub clumps: usize,
    /// The heap's own warnings.
    pub warnings: Vec<String>,
    /// Its folder, relative to the sweep's.
    #[serde(default)]
    pub folder: String,
    /// True when a finished heap of an earlier invocation was read back (`--resume`).
    #[serde(default)]
    pub reused: bool,
}

impl SweepHeap {
    /// The row of [`CSV_FILE`].
    fn row(&self) -> [f64; 7] {
        let v = |x: Option<f64>| x.unwrap_or(f64::NAN);
        [
            self.triad_fraction,
            v(self.heap_height_m),
            v(self.slope_angle_deg),
            v(self.profile_exponent),
            v(self.profile_r2),
            self.particles as f64,
            self.clumps as f64,
        ]
    }
}

/// How one figure changes with the triad fraction.
#[derive(Clone, Debug, Serialize)]
pub struct Trend {
    /// Which figure (a key of the heaps' summary.json).
    pub quantity: &'static str,
    /// "increasing", "decreasing" or "not monotonic" (strictly, over f in increasing order).
    pub monotonic: &'static str,
    /// Its value at the smallest and the largest fraction.
    pub first_last: [f64; 2],
    /// The least-squares line of the figure against f (`None` with fewer than two values).
    pub line: Option<LineFit>,
}

impl Trend {
    fn of(quantity: &'static str, points: &[(f64, f64)]) -> Self {
        let points: Vec<(f64, f64)> = points.iter().copied().filter(|p| p.1.is_finite()).collect();
        let steps: Vec<f64> = points.windows(2).map(|w| w[1].1 - w[0].1).collect();
        let monotonic = if !steps.is_empty() && steps.iter().all(|d| *d > 0.0) {
            "increasing"
        } else if !steps.is_empty() && steps.iter().all(|d| *d < 0.0) {
            "decreasing"
        } else {
            "not monotonic"
        };
        let (f, y): (Vec<f64>, Vec<f64>) = points.iter().copied().unzip();
        let nan = f64::NAN;
        Trend {
            quantity,
            monotonic,
            first_last: [y.first().copied().unwrap_or(nan), y.last().copied().unwrap_or(nan)],
            line: fit_line(&f, &y).ok(),
        }
    }
}

/// `summary.json` of the sweep.
#[derive(Debug, Serialize)]
pub struct HeapSweepSummary {
    /// The fractions, in the order run.
    pub triad_fractions: Vec<f64>,
    /// One entry per fraction, in increasing f (the rows of [`CSV_FILE`]).
    pub heaps: Vec<SweepHeap>,
    /// H, the cone angle and n against f.
    pub trends: Vec<Trend>,
    /// Wall time of this invocation, s.
    pub wall_time_s: f64,
    /// The heaps' warnings, each prefixed with its fraction.
    pub warnings: Vec<String>,
    /// Where the result came from.
    pub provenance: Provenance,
}

impl Report for HeapSweepSummary {
    fn headline(&self) -> Vec<String> {
        let mm = |x: Option<f64>| x.map_or("–".into(), |x| format!("{:.1} mm", 1e3 * x));
        let num = |x: Option<f64>, d: usize| x.map_or("–".into(), |x| format!("{x:.d$}"));
        let mut lines: Vec<String> = self
            .heaps
            .iter()
            .map(|h| {
                format!(
                    "f = {:<4}: H {}, cone {}°, n {} (R² {}), {} triads{}",
                    h.triad_fraction,
                    mm(h.heap_height_m),
                    num(h.slope_angle_deg, 1),
                    num(h.profile_exponent, 2),
                    num(h.profile_r2, 3),
                    h.clumps,
                    if h.reused { " (earlier run)" } else { "" }
                )
            })
            .collect();
        let trends: Vec<String> = self.trends.iter().map(|t| format!("{} {}", t.quantity, t.monotonic)).collect();
        lines.push(format!("against f: {}; {:.1} s of wall time", trends.join(", "), self.wall_time_s));
        lines
    }

    fn warnings(&self) -> &[String] {
        &self.warnings
    }
}

/// Runs one heap per fraction of `fractions` with the laws of `laws`, then
/// writes the sweep's table, plot and summary.
pub fn run(laws: &Laws, args: &CaseArgs, fractions: &[f64]) -> Result<HeapSweepSummary, CliError> {
    let started = Instant::now();
    check_fractions(fractions)?;
    // Every config is checked before the first heap runs.
    let configs = fractions.iter().map(|&f| HeapConfig::of_args(args, Some(f))).collect::<Result<Vec<_>, _>>()?;
    let out = args.out_dir("heap-triad-sweep");
    // On several ranks, rank 0 alone reads and writes the folders.
    if let Some(first) = configs.first() {
        laws.part_ways(&first.law, args)?;
    }
    if args.resume && !out.is_dir() {
        return Err(CliError::Message(format!("{}: no heap sweep to resume here", out.display())));
    }
    claim_folder(args, &out)?;
    let mut heaps = Vec::new();
    let mut steps_left = args.stop_after_steps;
    for (k, cfg) in configs.into_iter().enumerate() {
        let f = cfg.triad_fraction;
        let folder = heap_folder(f);
        let dir = out.join(&folder);
        let say = |what: &str| {
            if !args.quiet {
                eprintln!("heap {}/{} (triad fraction {f}): {what} {}", k + 1, fractions.len(), dir.display());
            }
        };
        let finished = args.resume && run_folder::is_finished(&dir)?;
        if finished {
            say("finished earlier, read back from");
        } else {
            let resuming = args.resume && dir.join(run_folder::CHECKPOINT).is_file();
            say(if resuming { "resuming in" } else { "running in" });
            let heap_args =
                CaseArgs { out: Some(dir.clone()), resume: resuming, stop_after_steps: steps_left, ..args.clone() };
            let summary = laws.run_heap(&heap_args, cfg)?;
            // A resumed heap's steps include those before: this may stop the next one early, never late.
            steps_left = steps_left.map(|n| n.saturating_sub(summary.run.steps));
        }
        // NaN figures are written as null in the heap's summary.json.
        let heap: SweepHeap = run_folder::read_summary(&dir, "a heap's summary")?;
        heaps.push(SweepHeap { folder, reused: finished, ..heap });
    }
    heaps.sort_by(|a, b| a.triad_fraction.total_cmp(&b.triad_fraction));
    finish(&out, args, fractions, heaps, started)
}

/// Writes the table, the plot and the summary of `heaps` into `out`.
fn finish(
    out: &Path,
    args: &CaseArgs,
    fractions: &[f64],
    heaps: Vec<SweepHeap>,
    started: Instant,
) -> Result<HeapSweepSummary, CliError> {
    run_folder::will_write(out, &[CSV_FILE, PNG_FILE])?;
    dem_core::output::write_csv(&out.join(CSV_FILE), &COLUMNS, heaps.iter().map(SweepHeap::row))?;
    let against_f = |y: fn(&SweepHeap) -> Option<f64>, scale: f64| -> Vec<(f64, f64)> {
        heaps.iter().map(|h| (h.triad_fraction, y(h).map_or(f64::NAN, |v| scale * v))).collect()
    };
    let height = against_f(|h| h.heap_height_m, 1e3);
    let angle = against_f(|h| h.slope_angle_deg, 1.0);
    let exponent = against_f(|h| h.profile_exponent, 1.0);
    let series = [
        [XySeries { label: "heap height H", points: &height, style: XyStyle::LineAndDots }],
        [XySeries { label: "cone angle (15–85 % of H)", points: &angle, style: XyStyle::LineAndDots }],
        [XySeries { label: "exponent n of H(1 − (r/R)^n)", points: &exponent, style: XyStyle::LineAndDots }],
    ];
    let panels = [
        XyPanel { series: &series[0], y_label: "H (mm)", x_label: None },
        XyPanel { series: &series[1], y_label: "cone angle (°)", x_label: None },
        XyPanel { series: &series[2], y_label: "n (1: a cone)", x_label: None },
    ];
    let title = "Heap against the triad fraction f (degree of aggregation)".to_string();
    let opts = PlotOptions { width: 1000, height: 1400, title: Some(title) };
    plot_xy_panels(out.join(PNG_FILE), &panels, "triad fraction f", &opts)
        .map_err(|e| CliError::Message(e.to_string()))?;
    let trends = vec![
        Trend::of("heap_height_m", &against_f(|h| h.heap_height_m, 1.0)),
        Trend::of("slope_angle_deg", &angle),
        Trend::of("profile_exponent", &exponent),
    ];
    let warnings = heaps
        .iter()
        .flat_map(|h| h.warnings.iter().map(move |w| format!("triad fraction {}: {w}", h.triad_fraction)))
        .collect();
    let seed = args.seed.unwrap_or(HeapConfig::default().seed);
    let summary = HeapSweepSummary {
        triad_fractions: fractions.to_vec(),
        heaps,
        trends,
        wall_time_s: started.elapsed().as_secs_f64(),
        warnings,
        provenance: provenance(args, seed),
    };
    run_folder::write_summary(out, &summary)?;
    Ok(summary)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_list_is_refused_before_any_run_when_empty_repeated_or_out_of_range() {
        assert!(check_fractions(&[0.0, 0.25, 1.0]).is_ok());
        let refusal = |f: &[f64]| check_fractions(f).unwrap_err().to_string();
        assert!(refusal(&[]).contains("no fraction given"));
        assert!(refusal(&[0.0, 1.5]).contains("1.5 (fraction 2 of the list) must be in [0, 1]"));
        assert!(refusal(&[-0.1]).contains("-0.1 (fraction 1"));
        assert!(refusal(&[f64::NAN]).contains("NaN"));
        assert!(refusal(&[0.5, 0.0, 0.5]).contains("0.5 is given twice"));
    }

    #[test]
    fn trends_tell_monotonic_from_not() {
        let up = Trend::of("h", &[(0.0, 1.0), (0.5, 2.0), (1.0, 4.0)]);
        assert_eq!(up.monotonic, "increasing");
        assert_eq!(up.first_last, [1.0, 4.0]);
        assert!(up.line.unwrap().slope > 0.0);
        assert_eq!(Trend::of("h", &[(0.0, 3.0), (1.0, 2.0)]).monotonic, "decreasing");
        assert_eq!(Trend::of("h", &[(0.0, 1.0), (0.5, 3.0), (1.0, 2.0)]).monotonic, "not monotonic");
        assert_eq!(Trend::of("h", &[(0.0, 1.0), (0.5, f64::NAN), (1.0, 2.0)]).monotonic, "increasing");
        assert!(Trend::of("h", &[(0.0, 1.0)]).line.is_none());
        assert_eq!(heap_folder(0.25), "triad-fraction-0.25");
        assert_eq!(heap_folder(1.0), "triad-fraction-1");
    }
}
