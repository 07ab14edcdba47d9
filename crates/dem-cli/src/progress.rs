//! Terminal progress of long runs (hidden when stderr is not a terminal).

use indicatif::{ProgressBar, ProgressStyle};

/// A progress bar over simulated time.
pub struct Progress {
    bar: ProgressBar,
    total_s: f64,
}

/// Ticks of the bar over the whole run.
const TICKS: u64 = 1000;

impl Progress {
    /// A bar for a phase named `phase` lasting up to `total_s` simulated seconds.
    pub fn new(phase: &str, total_s: f64, quiet: bool) -> Self {
        let bar = if quiet { ProgressBar::hidden() } else { ProgressBar::new(TICKS) };
        bar.set_style(
            ProgressStyle::with_template("{prefix:>10} [{bar:30}] {percent:>3}% ETA {eta:>4} {msg}")
                .unwrap_or_else(|_| ProgressStyle::default_bar())
                .progress_chars("=> "),
        );
        bar.set_prefix(phase.to_string());
        Progress { bar, total_s: total_s.max(f64::MIN_POSITIVE) }
    }

    /// Shows the simulated time reached and the figure that decides the end.
    pub fn update(&self, time_s: f64, message: String) {
        let fraction = (time_s / self.total_s).clamp(0.0, 1.0);
        self.bar.set_position((fraction * TICKS as f64) as u64);
        self.bar.set_message(message);
    }

    /// Removes the bar.
    pub fn finish(&self) {
        self.bar.finish_and_clear();
    }
}
