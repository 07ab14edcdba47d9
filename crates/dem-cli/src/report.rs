//! What a finished run says on the terminal: a few lines of headline
//! figures on stdout (the whole `summary.json` instead with `--json`), and
//! its warnings on stderr. The warnings are also kept in the summary's
//! `warnings` list: fits that should not be trusted, and phases that ended
//! on their time cap instead of their criterion.

use crate::cases::phase::PhaseLog;
use crate::error::CliError;
use serde::Serialize;

/// R² below which a fitted line or curve is reported as not to be trusted.
pub const LOW_R2: f64 = 0.9;

/// A fitted flank or band with fewer points than this is reported.
pub const FEW_POINTS: usize = 5;

/// A summary that can speak for its run.
pub trait Report: Serialize {
    /// The headline figures, one short line each.
    fn headline(&self) -> Vec<String>;
    /// What the reader should be told before trusting the figures.
    fn warnings(&self) -> &[String];
}

/// Prints `report`: its headline (or, with `json`, the whole summary) on
/// stdout, its warnings on stderr.
pub fn print(report: &impl Report, json: bool) -> Result<(), CliError> {
    if json {
        let text = serde_json::to_string_pretty(report).map_err(|e| CliError::Message(e.to_string()))?;
        println!("{text}");
    } else {
        for line in report.headline() {
            println!("{line}");
        }
    }
    for warning in report.warnings() {
        eprintln!("warning: {warning}");
    }
    Ok(())
}

/// Warnings about a fitted line or curve `what` of `r2` through `points` points.
pub fn fit_warnings(what: &str, r2: f64, points: usize) -> Vec<String> {
    let mut warnings = Vec::new();
    if !r2.is_finite() {
        warnings.push(format!("{what}: could not be fitted"));
        return warnings;
    }
    if points < FEW_POINTS {
        warnings.push(format!("{what}: fitted through only {points} points (fewer than {FEW_POINTS})"));
    }
    if r2 < LOW_R2 {
        warnings.push(format!("{what}: R² = {r2:.3} is low (below {LOW_R2}); the figure is not to be trusted"));
    }
    warnings
}

/// A warning for each phase that ended on its time cap.
pub fn time_cap_warnings(phases: &[PhaseLog]) -> Vec<String> {
    phases
        .iter()
        .filter(|p| !p.settled)
        .map(|p| {
            format!(
                "phase `{}` stopped on its time cap after {:.4} s of simulated time, not on its criterion: the \
                 grains were still moving",
                p.name, p.simulated_time_s
            )
        })
        .collect()
}

/// `x` with thousands separated by spaces (27402 → "27 402").
pub fn grouped(x: u64) -> String {
    let digits = x.to_string();
    let mut out = String::new();
    for (k, c) in digits.chars().enumerate() {
        if k > 0 && (digits.len() - k).is_multiple_of(3) {
            out.push(' ');
        }
        out.push(c);
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn fits_and_phases_are_warned_about() {
        assert!(fit_warnings("left flank", 0.99, 12).is_empty());
        let w = fit_warnings("left flank", 0.475, 3);
        assert_eq!(w.len(), 2, "{w:?}");
        assert!(w[0].contains("only 3 points") && w[1].contains("R² = 0.475"));
        assert_eq!(fit_warnings("cone", f64::NAN, 0), ["cone: could not be fitted"]);
        let phases = [
            PhaseLog {
                name: "settle".into(),
                stop_reason: "unbalanced_force".into(),
                settled: true,
                simulated_time_s: 0.3,
                steps: 10,
            },
            PhaseLog {
                name: "flow".into(),
                stop_reason: "time_cap".into(),
                settled: false,
                simulated_time_s: 6.0,
                steps: 20,
            },
        ];
        let w = time_cap_warnings(&phases);
        assert_eq!(w.len(), 1);
        assert!(w[0].contains("`flow` stopped on its time cap"));
        assert_eq!(grouped(27402), "27 402");
        assert_eq!(grouped(999), "999");
        assert_eq!(grouped(1_000_000), "1 000 000");
    }
}
