//! What a calibration writes: `calibration.json` (the best values, their
//! posterior interval, every evaluation, whether the targets are met),
//! `history.csv` (one row per evaluation) and `calibration.png` (the misfit
//! against each parameter).

use super::evaluate::{Figure, Job};
use super::spec::{Parameter, Target};
use super::surrogate::{misfit, Aim, Posterior};
use crate::error::CliError;
use crate::provenance::Provenance;
use crate::report::Report;
use crate::run_folder;
use dem_analysis::plot::{plot_xy_panels, PlotOptions, XyPanel, XySeries, XyStyle};
use serde::Serialize;
use std::collections::BTreeMap;
use std::path::Path;

/// The summary file.
pub const SUMMARY_FILE: &str = "calibration.json";
/// One row per evaluation.
pub const HISTORY_FILE: &str = "history.csv";
/// The misfit against each parameter.
pub const PLOT_FILE: &str = "calibration.png";

/// One evaluation: a point of the parameter box run at every seed.
#[derive(Clone, Debug, Serialize)]
pub struct Evaluation {
    /// 1, 2, … in the order run.
    pub index: usize,
    /// 0 for the starting Latin hypercube, then 1, 2, … for each batch of proposals.
    pub batch: usize,
    /// The parameter values, by key.
    pub parameters: BTreeMap<String, f64>,
    /// The point scaled to [0, 1] per parameter, in the order of `--param`.
    pub unit: Vec<f64>,
    /// Per target, in the order of `--target`: its figure over the seeds.
    pub figures: Vec<Figure>,
    /// Σₖ ((meanₖ − targetₖ)/toleranceₖ)² (`None`: a target was not measured by any seed).
    pub objective: Option<f64>,
    /// Its folder, relative to the calibration's.
    pub folder: String,
    #[serde(skip)]
    order: Vec<String>,
}

impl Evaluation {
    /// The evaluation `index` of `job` (batch `batch`, point `unit`) with its `figures`.
    pub fn new(
        index: usize,
        batch: usize,
        unit: Vec<f64>,
        job: Job,
        parameters: &[Parameter],
        targets: &[Target],
        figures: Vec<Figure>,
    ) -> Self {
        let means: Option<Vec<f64>> = figures.iter().map(|f| f.mean).collect();
        let aims: Vec<Aim> = targets.iter().map(aim_of).collect();
        Evaluation {
            index,
            batch,
            parameters: parameters.iter().map(|p| p.key.clone()).zip(job.values.iter().copied()).collect(),
            unit,
            objective: means.map(|m| misfit(&m, &aims)),
            figures,
            folder: job.folder,
            order: parameters.iter().map(|p| p.key.clone()).collect(),
        }
    }

    /// The parameter values in the order of `--param`.
    pub fn values(&self) -> Vec<f64> {
        self.order.iter().map(|k| self.parameters[k]).collect()
    }

    /// The progress line after it ran: `evaluation 4/20: key = v, … → target = mean ± std, misfit J`.
    pub fn progress_line(&self, of: usize, targets: &[Target]) -> String {
        let values: Vec<String> = self.order.iter().map(|k| format!("{k} = {:.4}", self.parameters[k])).collect();
        let figures: Vec<String> = targets.iter().zip(&self.figures).map(|(t, f)| describe(&t.key, f)).collect();
        let objective = self.objective.map_or("not measured".into(), |j| format!("misfit {j:.3}"));
        format!("evaluation {}/{of}: {} → {}; {objective}", self.index, values.join(", "), figures.join(", "))
    }
}

fn aim_of(t: &Target) -> Aim {
    Aim { value: t.value, tolerance: t.tolerance, mean_variance: 0.0 }
}

/// `key = mean ± std` of a figure.
fn describe(key: &str, f: &Figure) -> String {
    match (f.mean, f.std) {
        (Some(m), Some(s)) => format!("{key} = {m:.4} ± {s:.4}"),
        (Some(m), None) => format!("{key} = {m:.4}"),
        _ => format!("{key} not measured"),
    }
}

/// Whether each target's mean is within its tolerance.
fn met(targets: &[Target], figures: &[Figure]) -> bool {
    targets.iter().zip(figures).all(|(t, f)| f.mean.is_some_and(|m| (m - t.value).abs() <= t.tolerance))
}

/// The posterior of each parameter.
#[derive(Clone, Debug, Serialize)]
pub struct Interval {
    /// Per parameter, the 5 % and 95 % posterior quantiles.
    pub bounds: BTreeMap<String, [f64; 2]>,
    /// Per parameter, the posterior mean.
    pub mean: BTreeMap<String, f64>,
    /// The quantiles of `bounds`.
    pub quantiles: [f64; 2],
    /// Effective number of the weighted points that carry the posterior (small: not to be trusted).
    pub effective_points: f64,
}

impl Interval {
    /// The interval of `posterior` over `parameters` at quantiles `q`.
    pub fn of(posterior: &Posterior, parameters: &[Parameter], q: [f64; 2]) -> Self {
        let at = |p: &Parameter, u: f64| p.low + u * (p.high - p.low);
        Interval {
            bounds: parameters
                .iter()
                .enumerate()
                .map(|(d, p)| (p.key.clone(), q.map(|q| at(p, posterior.quantile(d, q)))))
                .collect(),
            mean: parameters.iter().enumerate().map(|(d, p)| (p.key.clone(), at(p, posterior.mean(d)))).collect(),
            quantiles: q,
            effective_points: posterior.effective_size(),
        }
    }
}

/// The best values run again on fresh seeds.
#[derive(Clone, Debug, Serialize)]
pub struct Check {
    /// The fresh seeds.
    pub seeds: Vec<u64>,
    /// Per target key, its figure over those seeds.
    pub figures: BTreeMap<String, Figure>,
    /// True when every target's mean over them is within its tolerance.
    pub target_met: bool,
}

impl Check {
    /// The check on `seeds` with `figures` (in the order of `targets`).
    pub fn new(seeds: Vec<u64>, targets: &[Target], figures: Vec<Figure>) -> Self {
        let target_met = met(targets, &figures);
        Check { seeds, figures: targets.iter().map(|t| t.key.clone()).zip(figures).collect(), target_met }
    }
}

/// What [`CalibrationSummary::new`] is made of.
pub struct Parts<'a> {
    /// The case's name.
    pub case: &'a str,
    /// The targets.
    pub targets: Vec<Target>,
    /// The parameters.
    pub parameters: Vec<Parameter>,
    /// The seeds of every evaluation.
    pub seeds: Vec<u64>,
    /// The evaluation of least misfit.
    pub best: Evaluation,
    /// The posterior interval (`None`: fewer than two evaluations measured).
    pub interval: Option<Interval>,
    /// The fresh-seed check.
    pub check: Option<Check>,
    /// Every evaluation.
    pub evaluations: Vec<Evaluation>,
    /// What went wrong on the way (a surrogate that could not be fitted).
    pub notes: Vec<String>,
    /// Wall time of this invocation, s.
    pub wall_time_s: f64,
    /// Where the result came from.
    pub provenance: Provenance,
}

/// `calibration.json`.
#[derive(Debug, Serialize)]
pub struct CalibrationSummary {
    /// The case's name.
    pub case: String,
    /// The targets, in the order given.
    pub targets: Vec<Target>,
    /// The parameters and their ranges.
    pub parameters: Vec<Parameter>,
    /// The seeds of every evaluation.
    pub seeds: Vec<u64>,
    /// The values of the evaluation of least misfit, by key.
    pub best: BTreeMap<String, f64>,
    /// Its index in `evaluations`.
    pub best_evaluation: usize,
    /// Its figures, by target key.
    pub best_figures: BTreeMap<String, Figure>,
    /// True when every target's mean over the seeds is within its tolerance at `best`.
    pub target_met: bool,
    /// The posterior of the parameters.
    pub interval: Option<Interval>,
    /// The best values on fresh seeds (`--check-seeds`).
    pub check: Option<Check>,
    /// Every evaluation, in the order run.
    pub evaluations: Vec<Evaluation>,
    /// Wall time of this invocation, s.
    pub wall_time_s: f64,
    /// What the reader should know before trusting the result.
    pub warnings: Vec<String>,
    /// Where the result came from.
    pub provenance: Provenance,
}

impl CalibrationSummary {
    /// The summary of `parts`, with its warnings.
    pub fn new(parts: Parts<'_>) -> Self {
        let target_met = met(&parts.targets, &parts.best.figures);
        let mut warnings = parts.notes;
        if !target_met {
            warnings.push("no evaluation has every target within its tolerance: widen the ranges, add evaluations, or the model cannot reach the targets".into());
        }
        if parts.interval.as_ref().is_some_and(|i| i.effective_points < 50.0) {
            warnings.push("the posterior rests on few points: its interval is not to be trusted".into());
        }
        let failed: usize = parts.evaluations.iter().filter(|e| e.objective.is_none()).count();
        if failed > 0 {
            warnings.push(format!(
                "{failed} evaluation(s) measured no value of some target (their runs blew up or did not measure it)"
            ));
        }
        if parts.check.as_ref().is_some_and(|c| !c.target_met) {
            warnings.push("on the fresh seeds the best values miss a target: the seed scatter is larger than the tolerance allows".into());
        }
        CalibrationSummary {
            case: parts.case.into(),
            best: parts.best.parameters.clone(),
            best_evaluation: parts.best.index,
            best_figures: parts.targets.iter().map(|t| t.key.clone()).zip(parts.best.figures.iter().cloned()).collect(),
            target_met,
            targets: parts.targets,
            parameters: parts.parameters,
            seeds: parts.seeds,
            interval: parts.interval,
            check: parts.check,
            evaluations: parts.evaluations,
            wall_time_s: parts.wall_time_s,
            warnings,
            provenance: parts.provenance,
        }
    }

    /// Writes the history, the plot and the summary into `out`.
    pub fn write(&self, out: &Path) -> Result<(), CliError> {
        run_folder::will_write(out, &[HISTORY_FILE, PLOT_FILE])?;
        let mut columns = vec!["evaluation".to_string(), "batch".to_string()];
        columns.extend(self.parameters.iter().map(|p| p.key.clone()));
        for t in &self.targets {
            columns.push(format!("{}_mean", t.key));
            columns.push(format!("{}_std", t.key));
        }
        columns.push("objective".into());
        let header: Vec<&str> = columns.iter().map(String::as_str).collect();
        let nan = f64::NAN;
        let rows = self.evaluations.iter().map(|e| {
            let mut row = vec![e.index as f64, e.batch as f64];
            row.extend(e.values());
            for f in &e.figures {
                row.push(f.mean.unwrap_or(nan));
                row.push(f.std.unwrap_or(nan));
            }
            row.push(e.objective.unwrap_or(nan));
            row
        });
        dem_core::output::write_csv(&out.join(HISTORY_FILE), &header, rows)?;
        self.plot(&out.join(PLOT_FILE))?;
        run_folder::write_json(out, SUMMARY_FILE, self)?;
        run_folder::finished(out)
    }

    /// One panel per parameter: log10(1 + misfit) of each evaluation against its value, the best one apart.
    fn plot(&self, path: &Path) -> Result<(), CliError> {
        let score = |e: &Evaluation| e.objective.map_or(f64::NAN, |j| (1.0 + j).log10());
        type Points = Vec<(f64, f64)>;
        let points: Vec<(Points, Points)> = self
            .parameters
            .iter()
            .map(|p| {
                let all = self.evaluations.iter().map(|e| (e.parameters[&p.key], score(e))).collect();
                let best = self.evaluations.iter().filter(|e| e.index == self.best_evaluation);
                (all, best.map(|e| (e.parameters[&p.key], score(e))).collect())
            })
            .collect();
        let series: Vec<[XySeries<'_>; 2]> = points
            .iter()
            .map(|(all, best)| {
                [
                    XySeries { label: "evaluations", points: all, style: XyStyle::Dots },
                    XySeries { label: "best", points: best, style: XyStyle::Dots },
                ]
            })
            .collect();
        let panels: Vec<XyPanel<'_>> = series
            .iter()
            .zip(&self.parameters)
            .map(|(s, p)| XyPanel { series: s, y_label: "log10(1 + misfit)", x_label: Some(&p.key) })
            .collect();
        let keys: Vec<&str> = self.targets.iter().map(|t| t.key.as_str()).collect();
        let title =
            format!("Calibration of {} to {}: {} evaluations", self.case, keys.join(", "), self.evaluations.len());
        let opts = PlotOptions { width: 1000, height: 500 * panels.len() as u32, title: Some(title) };
        plot_xy_panels(path, &panels, "parameter", &opts).map_err(|e| CliError::Message(e.to_string()))
    }
}

impl Report for CalibrationSummary {
    fn headline(&self) -> Vec<String> {
        let best: Vec<String> = self.best.iter().map(|(k, v)| format!("{k} = {v:.4}")).collect();
        let mut lines = vec![format!(
            "best: {} (evaluation {} of {})",
            best.join(", "),
            self.best_evaluation,
            self.evaluations.len()
        )];
        for t in &self.targets {
            let figure = describe(&t.key, &self.best_figures[&t.key]);
            lines.push(format!("{figure} over {} seeds (target {} ± {})", self.seeds.len(), t.value, t.tolerance));
        }
        lines.push(format!("target met: {}", if self.target_met { "yes" } else { "no" }));
        if let Some(interval) = &self.interval {
            let q = interval.quantiles.map(|q| (100.0 * q).round());
            for (k, [lo, hi]) in &interval.bounds {
                lines.push(format!(
                    "posterior {}–{} %: {k} in {lo:.4} … {hi:.4} (mean {:.4})",
                    q[0], q[1], interval.mean[k]
                ));
            }
        }
        if let Some(check) = &self.check {
            let figures: Vec<String> = check.figures.iter().map(|(k, f)| describe(k, f)).collect();
            let met = if check.target_met { "met" } else { "missed" };
            lines.push(format!("on fresh seeds {:?}: {}: {met}", check.seeds, figures.join(", ")));
        }
        lines.push(format!("{:.1} s of wall time", self.wall_time_s));
        lines
    }

    fn warnings(&self) -> &[String] {
        &self.warnings
    }
}
