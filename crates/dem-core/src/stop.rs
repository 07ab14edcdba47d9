//! Stop criteria of a run or of one phase of it.

use crate::world::World;
use dem_contact::ContactLaw;
use serde::{Deserialize, Serialize};

/// When a run (or phase) ends. Thresholds are checked every `check_every`
/// steps; the first criterion met ends the run.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct StopCriteria {
    /// Simulated time of the phase, s.
    pub duration_s: Option<f64>,
    /// Steps of the phase.
    pub max_steps: Option<u64>,
    /// Cap on simulated time of the phase, s; reaching it is reported as such.
    pub max_time_s: Option<f64>,
    /// Stop when the unbalanced-force ratio falls below this.
    pub unbalanced_force: Option<f64>,
    /// Stop when the mean contact force falls below this, N.
    pub mean_contact_force_n: Option<f64>,
    /// Stop when the kinetic energy falls below this, J.
    pub kinetic_energy_j: Option<f64>,
    /// Steps between checks of the thresholds.
    pub check_every: u64,
}

impl Default for StopCriteria {
    fn default() -> Self {
        StopCriteria {
            duration_s: None,
            max_steps: None,
            max_time_s: None,
            unbalanced_force: None,
            mean_contact_force_n: None,
            kinetic_energy_j: None,
            check_every: 100,
        }
    }
}

/// Why a run stopped.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub enum StopReason {
    /// The requested duration was simulated.
    Duration,
    /// The requested number of steps was done.
    Steps,
    /// The unbalanced-force ratio fell below its threshold.
    UnbalancedForce,
    /// The mean contact force fell below its threshold.
    MeanContactForce,
    /// The kinetic energy fell below its threshold.
    KineticEnergy,
    /// The time cap was hit before any other criterion.
    TimeCap,
}

impl StopReason {
    /// True when a settling criterion (not time or steps) ended the run.
    pub fn settled(self) -> bool {
        matches!(self, StopReason::UnbalancedForce | StopReason::MeanContactForce | StopReason::KineticEnergy)
    }

    /// Snake-case name for summaries.
    pub fn as_str(self) -> &'static str {
        match self {
            StopReason::Duration => "duration",
            StopReason::Steps => "steps",
            StopReason::UnbalancedForce => "unbalanced_force",
            StopReason::MeanContactForce => "mean_contact_force",
            StopReason::KineticEnergy => "kinetic_energy",
            StopReason::TimeCap => "time_cap",
        }
    }
}

/// Where a phase began.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct PhaseStart {
    /// Simulated time at the start, s.
    pub time_s: f64,
    /// Step count at the start.
    pub step: u64,
}

impl StopCriteria {
    /// True if no criterion can ever end a run.
    pub fn is_unbounded(&self) -> bool {
        self.duration_s.is_none() && self.max_steps.is_none() && self.max_time_s.is_none()
    }

    /// The reason to stop now, if any.
    pub fn check<L: ContactLaw>(&self, world: &World<L>, start: &PhaseStart) -> Option<StopReason> {
        let elapsed = world.time_s - start.time_s;
        let steps = world.step_count - start.step;
        let half_dt = 0.5 * world.settings.dt_s;
        if self.duration_s.is_some_and(|d| elapsed >= d - half_dt) {
            return Some(StopReason::Duration);
        }
        if self.max_steps.is_some_and(|n| steps >= n) {
            return Some(StopReason::Steps);
        }
        if steps > 0 && steps.is_multiple_of(self.check_every.max(1)) {
            if self.unbalanced_force.is_some_and(|t| world.unbalanced_force_ratio() < t) {
                return Some(StopReason::UnbalancedForce);
            }
            if self.mean_contact_force_n.is_some_and(|t| world.mean_contact_force_n() < t) {
                return Some(StopReason::MeanContactForce);
            }
            if self.kinetic_energy_j.is_some_and(|t| world.kinetic_energy_j() < t) {
                return Some(StopReason::KineticEnergy);
            }
        }
        if self.max_time_s.is_some_and(|t| elapsed >= t - half_dt) {
            return Some(StopReason::TimeCap);
        }
        None
    }
}

impl<L: ContactLaw> World<L> {
    /// Steps until a criterion is met, calling `each_step` after every step
    /// (for outputs and progress), and returns why it stopped.
    pub fn run(&mut self, criteria: &StopCriteria, mut each_step: impl FnMut(&mut World<L>)) -> StopReason {
        let start = PhaseStart { time_s: self.time_s, step: self.step_count };
        self.run_from(criteria, &start, &mut each_step)
    }

    /// Like [`World::run`] for a phase that began at `start` (after a resume).
    pub fn run_from(
        &mut self,
        criteria: &StopCriteria,
        start: &PhaseStart,
        each_step: &mut impl FnMut(&mut World<L>),
    ) -> StopReason {
        loop {
            if let Some(reason) = criteria.check(self, start) {
                return reason;
            }
            self.step();
            each_step(self);
        }
    }
}
