//! Runs a scene's world to the end of its stop criteria: one phase of the
//! run loop ([`crate::run_loop`]), which gives it its recorders, progress
//! and checkpoints, with cementation at a chosen time.

use crate::error::CliError;
use crate::provenance::Provenance;
use crate::report::{self, Report};
use crate::run_folder;
use crate::run_loop::{self, Edit, Run, RunContext};
use dem_contact::law::NamedLaw;
use dem_contact::ContactLaw;
use dem_core::record::RecorderSettings;
use dem_core::{StopCriteria, World};
use serde::{Deserialize, Serialize};
use std::time::Instant;

/// When and how to cement.
#[derive(Clone, Debug, PartialEq)]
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

/// Everything about a scene run except the world itself.
#[derive(Clone, Debug, PartialEq)]
pub struct RunPlan {
    /// When to stop.
    pub stop: StopCriteria,
    /// Optional cementation.
    pub cementation: Option<CementationPlan>,
    /// What to record.
    pub recorder: RecorderSettings,
    /// What the input itself gives warning of (e.g. [`crate::scene::Scene::warnings`]).
    pub warnings: Vec<String>,
}

/// How the run ended.
#[derive(Clone, Debug, Serialize)]
pub struct RunSummary {
    /// Why it stopped: the name of the stop criterion that held.
    pub stop_reason: String,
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
    /// Fingerprint of the scene the run was made from (as in its checkpoints), hexadecimal.
    pub input_digest: String,
    /// What to know before trusting the result (see [`crate::report`]).
    pub warnings: Vec<String>,
    /// Where the result came from.
    pub provenance: Provenance,
}

/// What a scene run keeps in its checkpoint besides the world and its
/// outputs: whether it has cemented, and the bonds made then.
#[derive(Clone, Copy, Debug, Default, Serialize, Deserialize)]
struct Cementation {
    done: bool,
    bonds: usize,
    wall_bonds: usize,
}

/// Options of one invocation.
pub struct Invocation {
    /// Output folder, input and command-line options.
    pub context: RunContext,
    /// Continue from `out/checkpoint.bin`.
    pub resume: bool,
    /// Replace the outputs of an earlier run in `out` (those its manifest lists).
    pub overwrite: bool,
}

/// Runs `world` under `plan` (or the run saved in the output folder, with
/// `resume`). A run stopped on request ends with [`CliError::Interrupted`],
/// one that blew up with [`CliError::BlowUp`] (its summary written).
pub fn execute<L>(world: World<L>, plan: RunPlan, inv: Invocation) -> Result<RunSummary, CliError>
where
    L: NamedLaw,
{
    let started = Instant::now();
    let out = inv.context.out.clone();
    let input_digest = inv.context.input_digest;
    let provenance = inv.context.provenance.clone();
    let mut run = if inv.resume {
        Run::resume(inv.context)?
    } else {
        world.validate_settings()?;
        plan.recorder.check(&world)?;
        run_folder::claim(&out, inv.overwrite)?;
        Run::start(world, plan.recorder.clone(), Cementation::default(), inv.context)?
    };
    let due = plan.cementation.as_ref();
    run.edit(|world, state| cement_if_due(world, state, due))?;
    let cementation = Edit {
        due: &|world: &World<L>, state: &Cementation| cementation_due(world, state, due),
        apply: &|world: &mut World<L>, state: &mut Cementation| cement_if_due(world, state, due),
    };
    let figure =
        |w: &World<L>, _: &Cementation| format!("t {:.3e} s, unbal. {:.2e}", w.time_s(), w.unbalanced_force_ratio());
    run.phase_editing("run", &plan.stop, run_loop::no_condition, figure, Some(cementation))?;
    let (bonds_broken, wall_bonds_broken) = run.recorder.break_counts();
    let wall_time_s = started.elapsed().as_secs_f64();
    let (world, cemented, phases) = run.finish()?;
    let mut warnings = plan.warnings;
    warnings.extend(report::time_cap_warnings(&phases));
    let phase = &phases[0];
    let summary = RunSummary {
        stop_reason: phase.stop_reason.clone(),
        steps: world.step_count(),
        simulated_time_s: world.time_s(),
        dt_s: world.settings().dt_s,
        particles: world.spheres().alive_count(),
        clumps: world.clumps().iter().filter(|c| c.alive).count(),
        bonds_initial: cemented.bonds,
        bonds_broken,
        wall_bonds_initial: cemented.wall_bonds,
        wall_bonds_broken,
        wall_time_s,
        stage_shares: world.timings().shares(),
        stages: world.timings().summary(),
        settled_or_finished: phase.settled,
        input_digest: format!("{input_digest:016x}"),
        warnings,
        provenance,
    };
    run_folder::write_summary(&out, &summary)?;
    Ok(summary)
}

/// True when `world`'s time has reached the plan's (to within half a step)
/// and it has not cemented yet.
fn cementation_due<L: ContactLaw>(world: &World<L>, state: &Cementation, plan: Option<&CementationPlan>) -> bool {
    plan.is_some_and(|c| !state.done && world.time_s() + 0.5 * world.settings().dt_s >= c.time_s)
}

/// Cements `world` once its time reaches the plan's (to within half a step).
fn cement_if_due<L: ContactLaw>(world: &mut World<L>, state: &mut Cementation, plan: Option<&CementationPlan>) {
    let Some(c) = plan.filter(|_| !state.done) else {
        return;
    };
    if cementation_due(world, state, plan) {
        state.bonds = world.cement(c.detection_factor, c.stress_free);
        if c.walls {
            state.wall_bonds = world.cement_walls(c.detection_factor, c.stress_free);
        }
        state.done = true;
    }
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
