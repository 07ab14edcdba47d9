//! Per-stage wall-clock counters of the step loop.

use std::time::{Duration, Instant};

/// Time spent in each stage since the world was created or loaded.
#[derive(Clone, Copy, Debug, Default)]
pub struct StageTimings {
    /// Broad phase (candidate pairs) rebuilds.
    pub broad_phase: Duration,
    /// Narrow phase and contact laws.
    pub contacts: Duration,
    /// Summing forces on bodies and integrating motion.
    pub integration: Duration,
    /// Everything else in the step (walls, deletion, events).
    pub other: Duration,
    /// Number of broad-phase rebuilds.
    pub rebuilds: u64,
}

impl StageTimings {
    /// Total of all stages.
    pub fn total(&self) -> Duration {
        self.broad_phase + self.contacts + self.integration + self.other
    }

    /// Shares of the total, in the order broad phase, contacts, integration, other.
    pub fn shares(&self) -> [f64; 4] {
        let t = self.total().as_secs_f64().max(1e-300);
        [self.broad_phase, self.contacts, self.integration, self.other].map(|d| d.as_secs_f64() / t)
    }

    /// One line for logs.
    pub fn summary(&self) -> String {
        let [b, c, i, o] = self.shares();
        format!(
            "broad phase {:.1}% ({} rebuilds), contacts {:.1}%, integration {:.1}%, other {:.1}%",
            100.0 * b,
            self.rebuilds,
            100.0 * c,
            100.0 * i,
            100.0 * o
        )
    }
}

/// Adds the time since `*mark` to `slot` and moves the mark to now.
#[inline]
pub(crate) fn lap(mark: &mut Instant, slot: &mut Duration) {
    let now = Instant::now();
    *slot += now - *mark;
    *mark = now;
}
