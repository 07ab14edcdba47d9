//! One phase of a case (settle, flow, load…): steps the world until its stop
//! criteria hold or the case's own condition says so, recording outputs and
//! showing progress.

use crate::error::CliError;
use crate::progress::Progress;
use dem_contact::ContactLaw;
use dem_core::record::Recorder;
use dem_core::stop::PhaseStart;
use dem_core::{StopCriteria, World};
use serde::Serialize;

/// What a phase did.
#[derive(Clone, Debug, Serialize)]
pub struct PhaseLog {
    /// Name of the phase.
    pub name: String,
    /// Why it ended: a stop criterion's name, or `condition` for the case's own test.
    pub stop_reason: &'static str,
    /// False when it ended on its time cap.
    pub settled: bool,
    /// Simulated time spent, s.
    pub simulated_time_s: f64,
    /// Steps.
    pub steps: u64,
}

/// Runs one phase. After every step (and its recording) `each_step` may end
/// the phase by returning `true`, and gives the figure shown on the
/// progress line.
pub fn run_phase<L: ContactLaw>(
    world: &mut World<L>,
    recorder: &mut Recorder,
    name: &str,
    criteria: &StopCriteria,
    quiet: bool,
    mut each_step: impl FnMut(&mut World<L>, &Recorder) -> Result<(bool, String), CliError>,
) -> Result<PhaseLog, CliError> {
    let start = PhaseStart { time_s: world.time_s, step: world.step_count };
    let horizon = criteria.duration_s.or(criteria.max_time_s).unwrap_or(f64::INFINITY);
    let progress = Progress::new(name, horizon, quiet);
    let (stop_reason, settled) = loop {
        if let Some(reason) = criteria.check(world, &start) {
            break (reason.as_str(), reason != dem_core::StopReason::TimeCap);
        }
        world.step();
        recorder.record(world)?;
        let (done, figure) = each_step(world, recorder)?;
        if done {
            break ("condition", true);
        }
        if (world.step_count - start.step).is_multiple_of(500) {
            progress.update(world.time_s - start.time_s, format!("t = {:.4} s, {figure}", world.time_s));
        }
    };
    progress.finish();
    Ok(PhaseLog {
        name: name.to_string(),
        stop_reason,
        settled,
        simulated_time_s: world.time_s - start.time_s,
        steps: world.step_count - start.step,
    })
}

/// The step hook of a settling phase: never ends it early, shows the unbalanced force.
pub fn settling<L: ContactLaw>(world: &mut World<L>, _: &Recorder) -> Result<(bool, String), CliError> {
    Ok((false, format!("unbalanced force = {:.3e}", world.unbalanced_force_ratio())))
}
