//! Terminal progress of long runs (hidden when stderr is not a terminal).
//! A line fits in 80 columns: the phase, a bar, the per cent done, the time
//! left (from how fast the fraction has grown) and a short figure.

use indicatif::{ProgressBar, ProgressStyle};

/// A progress bar over the fraction of a phase done.
pub struct Progress {
    bar: ProgressBar,
}

/// Ticks of the bar over the whole phase.
const TICKS: u64 = 1000;

/// Characters of the template around the figure: the phase (8), " [", the
/// bar (20), "] ", the per cent (3), "% ", the time left (4) and " left ".
const TEMPLATE_WIDTH: usize = 8 + 2 + 20 + 2 + 3 + 2 + 4 + 6;

/// Characters of the figure shown after the bar.
const FIGURE_WIDTH: usize = 32;

const _: () = assert!(TEMPLATE_WIDTH + FIGURE_WIDTH <= 80, "a progress line fits in 80 columns");

impl Progress {
    /// A bar for a phase named `phase` (8 characters are shown).
    pub fn new(phase: &str, quiet: bool) -> Self {
        let bar = if quiet { ProgressBar::hidden() } else { ProgressBar::new(TICKS) };
        bar.set_style(
            ProgressStyle::with_template("{prefix:>8} [{bar:20}] {percent:>3}% {eta:>4} left {msg}")
                .unwrap_or_else(|_| ProgressStyle::default_bar())
                .progress_chars("=> "),
        );
        bar.set_prefix(phase.chars().take(8).collect::<String>());
        Progress { bar }
    }

    /// Shows the fraction done (in [0, 1]) and the figure that decides the
    /// end, cut to fit the line.
    pub fn update(&self, fraction: f64, figure: String) {
        self.bar.set_position((fraction.clamp(0.0, 1.0) * TICKS as f64) as u64);
        self.bar.set_message(figure.chars().take(FIGURE_WIDTH).collect::<String>());
    }

    /// True when the bar is drawn: not `--quiet`, and stderr a terminal
    /// (so the figure it shows is worth computing).
    pub fn shown(&self) -> bool {
        !self.bar.is_hidden()
    }

    /// Removes the bar.
    pub fn finish(&self) {
        self.bar.finish_and_clear();
    }
}
