//! Runs a built world to the end of its stop criteria, with cementation at a
//! chosen time, recorders, progress, and checkpoints that resume to the same
//! result as an uninterrupted run.

use crate::error::CliError;
use crate::progress::Progress;
use crate::provenance::Provenance;
use crate::report::Report;
use crate::run_folder;
use dem_contact::ContactLaw;
use dem_core::checkpoint::Stamp;
use dem_core::health::{self, BlowUp, HealthLimits};
use dem_core::record::{Recorder, RecorderSettings};
use dem_core::stop::{PhaseStart, ProgressGauge};
use dem_core::{StopCriteria, StopReason, World};
use serde::{de::DeserializeOwned, Deserialize, Serialize};
use std::path::Path;
use std::time::Instant;

/// When and how to cement.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct CementationPlan {
    /// Simulated time of cementation, s.
    pub time_s: f64,
    /// Bond pairs closer than this × (R1 + R2).
    pub detection_factor: f64,
    /// Bonds start without force.
    pub stress_free: bool,
    /// Also bond the spheres that touch walls (or are as close as the detection factor says).
    pub walls: bool,
}

/// Everything about a run except the world itself.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct RunPlan {
    /// When to stop.
    pub stop: StopCriteria,
    /// Optional cementation.
    pub cementation: Option<CementationPlan>,
    /// What to record.
    pub recorder: RecorderSettings,
    /// Simulated seconds between checkpoints.
    pub checkpoint_every_s: Option<f64>,
    /// Fingerprint of the input, in the checkpoints' stamp.
    pub input_digest: u64,
}

/// How the run ended.
#[derive(Clone, Debug, Serialize)]
pub struct RunSummary {
    /// Why it stopped (`blow_up` when the run blew up).
    pub stop_reason: &'static str,
    /// What blew up, where and when (with `stop_reason = "blow_up"`); the
    /// outputs then stop at that point and are not a result.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub blow_up: Option<BlowUp>,
    /// Steps done.
    pub steps: u64,
    /// Simulated time reached, s.
    pub simulated_time_s: f64,
    /// Time step, s.
    pub dt_s: f64,
    /// Spheres alive at the end.
    pub particles: usize,
    /// Clumps.
    pub clumps: usize,
    /// Bonds between spheres made at cementation.
    pub bonds_initial: usize,
    /// Breaks of bonds between spheres.
    pub bonds_broken: usize,
    /// Bonds between spheres and walls made at cementation.
    pub wall_bonds_initial: usize,
    /// Breaks of bonds between spheres and walls.
    pub wall_bonds_broken: usize,
    /// Wall time of this invocation, s.
    pub wall_time_s: f64,
    /// Share of time per stage (broad phase, contacts, integration, other).
    pub stage_shares: [f64; 4],
    /// The same in words, with the number of broad-phase rebuilds.
    pub stages: String,
    /// False when the run stopped on its time cap.
    pub settled_or_finished: bool,
    /// True when this invocation stopped early on request (a checkpoint is left).
    pub interrupted: bool,
    /// Fingerprint of the scene the run was made from (as in its checkpoints), hexadecimal.
    pub input_digest: String,
    /// What to know before trusting the result (see [`crate::report`]).
    pub warnings: Vec<String>,
    /// Where the result came from.
    pub provenance: Provenance,
}

#[derive(Serialize, Deserialize)]
#[serde(bound = "L: Serialize + DeserializeOwned")]
struct Checkpoint<L: ContactLaw> {
    plan: RunPlan,
    world: World<L>,
    recorder: Recorder,
    cemented: bool,
    bonds_initial: usize,
    wall_bonds_initial: usize,
    next_checkpoint_s: f64,
}

/// Options of one invocation.
pub struct Invocation<'a> {
    /// Output directory.
    pub out: &'a Path,
    /// Continue from `out/checkpoint.bin`.
    pub resume: bool,
    /// Replace the outputs of an earlier run in `out` (those its manifest lists).
    pub overwrite: bool,
    /// Stop (leaving a checkpoint) after this many steps.
    pub stop_after_steps: Option<u64>,
    /// No progress bar.
    pub quiet: bool,
    /// The input kept beside the outputs: its file name there and its contents.
    pub input_copy: (&'a str, &'a [u8]),
    /// Where the result comes from, for summary.json.
    pub provenance: Provenance,
    /// What the input itself gives warning of (e.g. [`crate::scene::Scene::warnings`]).
    pub warnings: Vec<String>,
}

/// Runs `world` under `plan` (or the run saved in the output directory).
pub fn execute<L>(world: World<L>, plan: RunPlan, inv: &Invocation) -> Result<RunSummary, CliError>
where
    L: ContactLaw + Serialize + DeserializeOwned,
{
    let started = Instant::now();
    let stamp = run_folder::stamp(world.law().name(), plan.input_digest);
    let mut state = if inv.resume {
        let path = run_folder::reopen(inv.out)?;
        let mut saved: Checkpoint<L> = run_folder::load_checkpoint(&path, &stamp)?;
        saved.recorder.resume(inv.out, &saved.world).map_err(run_folder::cannot_resume)?;
        saved.plan = plan;
        saved
    } else {
        world.validate_settings()?;
        plan.recorder.check(&world)?;
        run_folder::claim(inv.out, inv.overwrite)?;
        let mut world = world;
        let recorder = Recorder::start(inv.out, plan.recorder.clone(), &mut world)?;
        let next_checkpoint_s = plan.checkpoint_every_s.unwrap_or(f64::INFINITY);
        Checkpoint {
            plan,
            world,
            recorder,
            cemented: false,
            bonds_initial: 0,
            wall_bonds_initial: 0,
            next_checkpoint_s,
        }
    };
    run_folder::write_file(inv.out, inv.input_copy.0, inv.input_copy.1)?;

    let progress = Progress::new("run", inv.quiet);
    let start = PhaseStart { time_s: 0.0, step: 0 };
    let mut gauge = ProgressGauge::new(&state.plan.stop, start);
    let mut steps_here = 0u64;
    let mut blow_up = None;
    let reason = loop {
        let half_dt = 0.5 * state.world.settings().dt_s;
        if let Some(c) = state.plan.cementation.as_ref().filter(|_| !state.cemented) {
            if state.world.time_s() + half_dt >= c.time_s {
                state.bonds_initial = state.world.cement(c.detection_factor, c.stress_free);
                if c.walls {
                    state.wall_bonds_initial = state.world.cement_walls(c.detection_factor, c.stress_free);
                }
                state.cemented = true;
            }
        }
        if let Some(reason) = state.plan.stop.check(&state.world, &start) {
            break Some(reason);
        }
        if inv.stop_after_steps.is_some_and(|n| steps_here >= n) {
            save(&mut state, inv.out, &stamp)?;
            run_folder::interrupted(inv.out)?;
            break None;
        }
        state.world.step();
        steps_here += 1;
        state.recorder.record(&mut state.world)?;
        if state.world.step_count().is_multiple_of(health::CHECK_EVERY_STEPS) {
            blow_up = state.world.blow_up(&HealthLimits::default());
            if blow_up.is_some() {
                break None;
            }
        }
        if state.world.time_s() + half_dt >= state.next_checkpoint_s {
            save(&mut state, inv.out, &stamp)?;
            state.next_checkpoint_s += state.plan.checkpoint_every_s.unwrap_or(f64::INFINITY);
        }
        if steps_here.is_multiple_of(500) {
            let w = &state.world;
            let figure = format!("t {:.3e} s, unbal. {:.2e}", w.time_s(), w.unbalanced_force_ratio());
            progress.update(gauge.fraction(w), figure);
        }
    };
    progress.finish();
    if reason.is_some() {
        blow_up = state.world.blow_up(&HealthLimits::default());
    }
    let reason = reason.filter(|_| blow_up.is_none());

    let world = &state.world;
    let (bonds_broken, wall_bonds_broken) = state.recorder.break_counts();
    let stop_reason = match (&blow_up, reason) {
        (Some(_), _) => "blow_up",
        (None, reason) => reason.map_or("interrupted", StopReason::as_str),
    };
    let summary = RunSummary {
        stop_reason,
        blow_up: blow_up.clone(),
        steps: world.step_count(),
        simulated_time_s: world.time_s(),
        dt_s: world.settings().dt_s,
        particles: world.spheres().alive_count(),
        clumps: world.clumps().iter().filter(|c| c.alive).count(),
        bonds_initial: state.bonds_initial,
        bonds_broken,
        wall_bonds_initial: state.wall_bonds_initial,
        wall_bonds_broken,
        wall_time_s: started.elapsed().as_secs_f64(),
        stage_shares: world.timings().shares(),
        stages: world.timings().summary(),
        settled_or_finished: reason.is_some_and(|r| r != StopReason::TimeCap),
        interrupted: reason.is_none() && blow_up.is_none(),
        input_digest: format!("{:016x}", state.plan.input_digest),
        warnings: run_warnings(&inv.warnings, reason, world.time_s()),
        provenance: inv.provenance.clone(),
    };
    if reason.is_some() || blow_up.is_some() {
        let Checkpoint { world, mut recorder, .. } = state;
        recorder.finish(&world)?;
        run_folder::remove_checkpoint(inv.out)?;
        if let Some(b) = blow_up {
            run_folder::write_failed_summary(inv.out, &summary)?;
            return Err(CliError::BlowUp(Box::new(b)));
        }
        run_folder::write_summary(inv.out, &summary)?;
    }
    Ok(summary)
}

/// The input's warnings, and a stop on the time cap.
fn run_warnings(input: &[String], reason: Option<StopReason>, time_s: f64) -> Vec<String> {
    let mut warnings = input.to_vec();
    if reason == Some(StopReason::TimeCap) {
        warnings.push(format!(
            "the run stopped on its time cap stop.max_time at t = {time_s:.6e} s, before its settling criterion was met"
        ));
    }
    warnings
}

impl Report for RunSummary {
    fn headline(&self) -> Vec<String> {
        let mut bonds = format!(
            "{} particles, {} clumps, {} bonds made, {} broken",
            self.particles, self.clumps, self.bonds_initial, self.bonds_broken
        );
        if self.wall_bonds_initial > 0 {
            bonds += &format!("; {} bonds to walls made, {} broken", self.wall_bonds_initial, self.wall_bonds_broken);
        }
        vec![
            format!(
                "stopped on {} at t = {:.6e} s after {} steps",
                self.stop_reason,
                self.simulated_time_s,
                crate::report::grouped(self.steps)
            ),
            bonds,
            format!("{:.2} s of wall time ({})", self.wall_time_s, self.stages),
        ]
    }

    fn warnings(&self) -> &[String] {
        &self.warnings
    }
}

fn save<L: ContactLaw + Serialize + DeserializeOwned>(
    state: &mut Checkpoint<L>,
    out: &Path,
    stamp: &Stamp,
) -> Result<(), CliError> {
    state.recorder.flush()?;
    run_folder::save_checkpoint(out, state, stamp)
}

/// FNV-1a fingerprint of some bytes (to tie a checkpoint to its input).
pub fn digest(bytes: &[u8]) -> u64 {
    bytes.iter().fold(0xcbf29ce484222325u64, |h, b| (h ^ *b as u64).wrapping_mul(0x100000001b3))
}
