//! Stop criteria of a run or of one phase of it.

use crate::measures::Figures;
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
        match self.check_reading(world, start, || Ok::<_, std::convert::Infallible>(world.figures())) {
            Ok(reason) => reason,
            Err(never) => match never {},
        }
    }

    /// [`StopCriteria::check`], reading the clock from `world` and its
    /// figures from `figures`, which is asked only when a threshold on the
    /// unbalanced force, contact force or kinetic energy is due (on several
    /// ranks, a reduction over them).
    pub fn check_reading<L: ContactLaw, E>(
        &self,
        world: &World<L>,
        start: &PhaseStart,
        figures: impl FnOnce() -> Result<Figures, E>,
    ) -> Result<Option<StopReason>, E> {
        let elapsed = world.time_s - start.time_s;
        let steps = world.step_count - start.step;
        let half_dt = 0.5 * world.settings.dt_s;
        if self.duration_s.is_some_and(|d| elapsed >= d - half_dt) {
            return Ok(Some(StopReason::Duration));
        }
        if self.max_steps.is_some_and(|n| steps >= n) {
            return Ok(Some(StopReason::Steps));
        }
        let thresholds =
            self.unbalanced_force.is_some() || self.mean_contact_force_n.is_some() || self.kinetic_energy_j.is_some();
        if thresholds && steps > 0 && steps.is_multiple_of(self.check_every.max(1)) {
            let f = figures()?;
            if self.unbalanced_force.is_some_and(|t| f.unbalanced_force_ratio < t) {
                return Ok(Some(StopReason::UnbalancedForce));
            }
            if self.mean_contact_force_n.is_some_and(|t| f.mean_contact_force_n < t) {
                return Ok(Some(StopReason::MeanContactForce));
            }
            if self.kinetic_energy_j.is_some_and(|t| f.kinetic_energy_j < t) {
                return Ok(Some(StopReason::KineticEnergy));
            }
        }
        if self.max_time_s.is_some_and(|t| elapsed >= t - half_dt) {
            return Ok(Some(StopReason::TimeCap));
        }
        Ok(None)
    }
}

/// How far a phase has come towards its end, for progress bars: the
/// largest of the fractions of its duration and step count done and, for
/// each settling threshold, of the way from the first value seen to the
/// threshold on a log scale (these fall by orders of magnitude). The time
/// cap counts only when the phase has nothing else to go by.
#[derive(Clone, Debug)]
pub struct ProgressGauge {
    criteria: StopCriteria,
    start: PhaseStart,
    /// First values seen of the unbalanced-force ratio, the mean contact force and the kinetic energy.
    first: [Option<f64>; 3],
    /// The largest fraction given so far (the gauge never goes back).
    reached: f64,
}

impl ProgressGauge {
    /// A gauge of the phase with these criteria that began at `start`.
    pub fn new(criteria: &StopCriteria, start: PhaseStart) -> Self {
        ProgressGauge { criteria: criteria.clone(), start, first: [None; 3], reached: 0.0 }
    }

    /// The fraction done, in [0, 1].
    pub fn fraction<L: ContactLaw>(&mut self, world: &World<L>) -> f64 {
        let c = &self.criteria;
        let elapsed = world.time_s - self.start.time_s;
        let mut fraction = 0.0f64;
        if let Some(d) = c.duration_s {
            fraction = fraction.max(elapsed / d);
        }
        if let Some(n) = c.max_steps {
            fraction = fraction.max((world.step_count - self.start.step) as f64 / n as f64);
        }
        let thresholds = [
            c.unbalanced_force.map(|t| (t, world.unbalanced_force_ratio())),
            c.mean_contact_force_n.map(|t| (t, world.mean_contact_force_n())),
            c.kinetic_energy_j.map(|t| (t, world.kinetic_energy_j())),
        ];
        for (first, threshold) in self.first.iter_mut().zip(thresholds) {
            let Some((target, value)) = threshold else { continue };
            if !(value.is_finite() && value > 0.0 && target > 0.0) {
                continue;
            }
            let from = *first.get_or_insert(value);
            let done = if from <= target { 1.0 } else { (from / value).ln() / (from / target).ln() };
            fraction = fraction.max(done);
        }
        let goals = c.duration_s.is_some() || c.max_steps.is_some() || thresholds.iter().any(Option::is_some);
        if let (false, Some(cap)) = (goals, c.max_time_s) {
            fraction = elapsed / cap;
        }
        self.reached = self.reached.max(fraction.clamp(0.0, 1.0));
        self.reached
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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::spheres::Motion;
    use crate::Settings;
    use dem_contact::law::CohesiveFrictional;
    use dem_contact::{Material, Vec3};

    #[test]
    fn the_gauge_follows_the_threshold_on_a_log_scale_not_the_time_cap() {
        let mut world = World::new(CohesiveFrictional::default(), Settings::default());
        let m = world.add_material(Material::frictional("glass", 2500.0, 1e7, 0.3, 0.5)).unwrap();
        world.add_sphere(Vec3::zeros(), 1e-3, m, Vec3::new(1.0, 0.0, 0.0), Vec3::zeros(), Motion::Free).unwrap();
        let e0 = world.kinetic_energy_j();
        let criteria = StopCriteria { kinetic_energy_j: Some(e0 / 100.0), max_time_s: Some(1.0), ..Default::default() };
        let mut gauge = ProgressGauge::new(&criteria, PhaseStart { time_s: 0.0, step: 0 });
        assert_eq!(gauge.fraction(&world), 0.0);
        // A tenth of the energy is half the way to a hundredth, on a log scale.
        world.spheres.velocity[0].x = 0.1f64.sqrt();
        assert!((gauge.fraction(&world) - 0.5).abs() < 1e-12, "{}", gauge.fraction(&world));
        // It never goes back, and the time cap does not count beside a threshold.
        world.spheres.velocity[0].x = 1.0;
        world.time_s = 0.9;
        assert!((gauge.fraction(&world) - 0.5).abs() < 1e-12);
        // With only a time cap, the time decides.
        let cap = StopCriteria { max_time_s: Some(2.0), ..Default::default() };
        let mut gauge = ProgressGauge::new(&cap, PhaseStart { time_s: 0.0, step: 0 });
        assert!((gauge.fraction(&world) - 0.45).abs() < 1e-12);
    }
}
