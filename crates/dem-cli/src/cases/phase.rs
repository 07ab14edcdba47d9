//! The phases of a case (settle, flow, load…) and the run that holds them:
//! each phase steps the world until its stop criteria hold or the case's
//! own condition says so, recording outputs and showing progress. The run
//! can save itself to `out/checkpoint.bin` and continue from there, in the
//! output folder given then, to the same result as an uninterrupted run.

use super::CaseArgs;
use crate::error::CliError;
use crate::progress::Progress;
use crate::provenance::Provenance;
use crate::run_folder;
use dem_contact::ContactLaw;
use dem_core::checkpoint::Stamp;
use dem_core::health::{self, BlowUp, HealthLimits};
use dem_core::record::{Recorder, RecorderSettings};
use dem_core::stop::{PhaseStart, ProgressGauge};
use dem_core::{StopCriteria, World};
use serde::{de::DeserializeOwned, Deserialize, Serialize};
use std::path::{Path, PathBuf};

/// What a phase did.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct PhaseLog {
    /// Name of the phase.
    pub name: String,
    /// Why it ended: a stop criterion's name, or `condition` for the case's own test.
    pub stop_reason: String,
    /// False when it ended on its time cap.
    pub settled: bool,
    /// Simulated time spent, s.
    pub simulated_time_s: f64,
    /// Steps.
    pub steps: u64,
}

/// Name of the copy of the case's config in the output folder.
pub const CONFIG_COPY: &str = "effective_config.toml";

/// What the run of a case needs of its config besides its contents.
pub trait CaseConfig: Serialize {
    /// The seed of the case's random choices.
    fn seed(&self) -> u64;
}

/// What `summary.json` holds when a case blew up: no headline figures, the
/// phases done and the diagnosis.
#[derive(Serialize)]
struct FailedCase<'a> {
    stop_reason: &'static str,
    blow_up: &'a BlowUp,
    phase: &'a str,
    phases: &'a [PhaseLog],
    steps: u64,
    simulated_time_s: f64,
    provenance: &'a Provenance,
}

/// The checkpoint options of one invocation (not saved).
#[derive(Debug, Default)]
struct Control {
    /// The output folder.
    out: PathBuf,
    /// What this run's checkpoints are stamped with.
    stamp: Stamp,
    every_s: Option<f64>,
    stop_after_steps: Option<u64>,
    steps_here: u64,
    phase_calls: usize,
    quiet: bool,
    provenance: Provenance,
}

/// A case in progress: the world, its recorder, the finished phases, the
/// phase under way and the case's own state `S`. All of it but the
/// invocation's options is what `checkpoint.bin` holds.
#[derive(Serialize, Deserialize)]
#[serde(bound = "L: Serialize + DeserializeOwned, S: Serialize + DeserializeOwned")]
pub struct CaseRun<L: ContactLaw, S> {
    /// The world.
    pub world: World<L>,
    /// Its outputs.
    pub recorder: Recorder,
    /// The case's own state.
    pub state: S,
    /// The finished phases.
    pub phases: Vec<PhaseLog>,
    /// Where the phase under way began.
    current: Option<PhaseStart>,
    /// Simulated time of the next checkpoint, s.
    next_checkpoint_s: f64,
    #[serde(skip)]
    control: Control,
}

impl<L: ContactLaw + Serialize + DeserializeOwned, S: Serialize + DeserializeOwned> CaseRun<L, S> {
    /// Starts a case on `world`, recording into `out` (claimed beforehand
    /// with [`claim_folder`]). `config` is the case's config: a copy is kept
    /// in `out`, and its fingerprint ties a checkpoint to it.
    pub fn start(
        mut world: World<L>,
        recorder: RecorderSettings,
        state: S,
        config: &impl CaseConfig,
        args: &CaseArgs,
        out: &Path,
    ) -> Result<Self, CliError> {
        let control = Control::new(args, out, config, run_folder::stamp(world.law().name(), digest(config)?))?;
        run_folder::write_file(out, CONFIG_COPY, super::config::to_toml(config)?.as_bytes())?;
        let recorder = Recorder::start(out, recorder, &mut world)?;
        let next_checkpoint_s = world.time_s() + control.every_s.unwrap_or(f64::INFINITY);
        Ok(CaseRun { world, recorder, state, phases: Vec::new(), current: None, next_checkpoint_s, control })
    }

    /// Continues, in `out`, the case saved in `out/checkpoint.bin`, which
    /// must come from the same program version, `law` and config.
    pub fn resume(law: &L, config: &impl CaseConfig, args: &CaseArgs, out: &Path) -> Result<Self, CliError> {
        let path = run_folder::reopen(out)?;
        let control = Control::new(args, out, config, run_folder::stamp(law.name(), digest(config)?))?;
        let mut run: Self = run_folder::load_checkpoint(&path, &control.stamp)?;
        run.recorder.resume(out, &run.world).map_err(run_folder::cannot_resume)?;
        run_folder::write_file(out, CONFIG_COPY, super::config::to_toml(config)?.as_bytes())?;
        if !run.next_checkpoint_s.is_finite() {
            run.next_checkpoint_s = run.world.time_s() + control.every_s.unwrap_or(f64::INFINITY);
        }
        run.control = control;
        Ok(run)
    }

    /// True when the next phase starts now: neither finished nor under way
    /// in the checkpoint this run resumed from. The setup before a phase
    /// (removing walls…) is done only then.
    pub fn begins_phase(&self) -> bool {
        self.current.is_none() && self.phases.len() == self.control.phase_calls
    }

    /// Runs the next phase (or skips it when a resumed run has finished it).
    /// After every step (and its recording) `each_step` may end the phase by
    /// returning `true`; `figure` gives what the progress line shows (asked
    /// only when the line is redrawn). Stops with [`CliError::Interrupted`]
    /// after `--stop-after-steps`, and with [`CliError::BlowUp`] (its outputs
    /// closed, its summary written, marked as failed) when the run blows up.
    pub fn phase(
        &mut self,
        name: &str,
        criteria: &StopCriteria,
        mut each_step: impl FnMut(&mut World<L>, &Recorder, &mut S) -> Result<bool, CliError>,
        figure: impl Fn(&World<L>, &S) -> String,
    ) -> Result<(), CliError> {
        let index = self.control.phase_calls;
        self.control.phase_calls += 1;
        if index < self.phases.len() {
            return Ok(());
        }
        let start =
            *self.current.get_or_insert(PhaseStart { time_s: self.world.time_s(), step: self.world.step_count() });
        let progress = Progress::new(name, self.control.quiet);
        let mut gauge = ProgressGauge::new(criteria, start);
        let (stop_reason, settled) = loop {
            if let Some(reason) = criteria.check(&self.world, &start) {
                break (reason.as_str(), reason != dem_core::StopReason::TimeCap);
            }
            if self.control.stop_after_steps.is_some_and(|n| self.control.steps_here >= n) {
                progress.finish();
                self.save()?;
                run_folder::interrupted(&self.control.out)?;
                return Err(CliError::Interrupted(self.control.out.join(run_folder::CHECKPOINT)));
            }
            self.world.step();
            self.control.steps_here += 1;
            self.recorder.record(&mut self.world)?;
            if each_step(&mut self.world, &self.recorder, &mut self.state)? {
                break ("condition", true);
            }
            if self.world.step_count().is_multiple_of(health::CHECK_EVERY_STEPS) {
                if let Some(blow_up) = self.world.blow_up(&HealthLimits::default()) {
                    progress.finish();
                    return Err(self.fail(name, blow_up));
                }
            }
            let half_dt = 0.5 * self.world.settings().dt_s;
            if self.world.time_s() + half_dt >= self.next_checkpoint_s {
                self.save()?;
                self.next_checkpoint_s += self.control.every_s.unwrap_or(f64::INFINITY);
            }
            if (self.world.step_count() - start.step).is_multiple_of(500) {
                let figure = figure(&self.world, &self.state);
                progress.update(gauge.fraction(&self.world), figure);
            }
        };
        progress.finish();
        if let Some(blow_up) = self.world.blow_up(&HealthLimits::default()) {
            return Err(self.fail(name, blow_up));
        }
        self.current = None;
        self.phases.push(PhaseLog {
            name: name.to_string(),
            stop_reason: stop_reason.to_string(),
            settled,
            simulated_time_s: self.world.time_s() - start.time_s,
            steps: self.world.step_count() - start.step,
        });
        Ok(())
    }

    /// Closes the outputs and removes the checkpoint; gives back the world,
    /// the case's state and the phases.
    pub fn finish(mut self) -> Result<(World<L>, S, Vec<PhaseLog>), CliError> {
        self.recorder.finish(&self.world)?;
        run_folder::remove_checkpoint(&self.control.out)?;
        Ok((self.world, self.state, self.phases))
    }

    /// Ends the run on `blow_up` in phase `phase`: closes the outputs,
    /// removes the checkpoint and writes the failed run's summary. Returns
    /// the error the case stops with (or the one that kept it from this).
    fn fail(&mut self, phase: &str, blow_up: BlowUp) -> CliError {
        let out = self.control.out.clone();
        let summary = FailedCase {
            stop_reason: "blow_up",
            blow_up: &blow_up,
            phase,
            phases: &self.phases,
            steps: self.world.step_count(),
            simulated_time_s: self.world.time_s(),
            provenance: &self.control.provenance,
        };
        let closed = self
            .recorder
            .finish(&self.world)
            .map_err(CliError::from)
            .and_then(|()| run_folder::remove_checkpoint(&out))
            .and_then(|()| run_folder::write_failed_summary(&out, &summary));
        match closed {
            Ok(()) => CliError::BlowUp(Box::new(blow_up)),
            Err(e) => e,
        }
    }

    fn save(&mut self) -> Result<(), CliError> {
        self.recorder.flush()?;
        run_folder::save_checkpoint(&self.control.out, &*self, &self.control.stamp)
    }
}

/// Claims the case's output folder `out` for a new run, before the case
/// writes anything there (see [`run_folder::claim`]); with `--resume`,
/// [`CaseRun::resume`] reopens it instead.
pub fn claim_folder(args: &CaseArgs, out: &Path) -> Result<(), CliError> {
    checkpoint_every(args)?;
    if args.resume {
        Ok(())
    } else {
        run_folder::claim(out, args.overwrite)
    }
}

impl Control {
    fn new(args: &CaseArgs, out: &Path, config: &impl CaseConfig, stamp: Stamp) -> Result<Self, CliError> {
        Ok(Control {
            out: out.to_path_buf(),
            stamp,
            every_s: checkpoint_every(args)?,
            stop_after_steps: args.stop_after_steps,
            quiet: args.quiet,
            provenance: provenance(args, config.seed()),
            ..Control::default()
        })
    }
}

/// The provenance of a case run with seed `seed`; its config file, if any, is its input.
pub fn provenance(args: &CaseArgs, seed: u64) -> Provenance {
    let inputs = args.config.iter().map(|c| ("config", c.display().to_string())).collect();
    Provenance::of_this_run(seed, inputs, CONFIG_COPY)
}

/// `--checkpoint-every`, refused unless a positive number of seconds.
fn checkpoint_every(args: &CaseArgs) -> Result<Option<f64>, CliError> {
    match args.checkpoint_every {
        Some(s) if !(s.is_finite() && s > 0.0) => {
            Err(CliError::Message(format!("--checkpoint-every = {s}: must be a positive number of seconds")))
        }
        every => Ok(every),
    }
}

/// Fingerprint of a config (its JSON form).
fn digest(config: &impl Serialize) -> Result<u64, CliError> {
    let json = serde_json::to_vec(config).map_err(|e| CliError::Message(e.to_string()))?;
    Ok(crate::runner::digest(&json))
}

/// The step hook of a phase that only its stop criteria end.
pub fn no_condition<L: ContactLaw, S>(_: &mut World<L>, _: &Recorder, _: &mut S) -> Result<bool, CliError> {
    Ok(false)
}

/// The progress figure of a settling phase: the unbalanced force.
pub fn unbalanced_force<L: ContactLaw, S>(world: &World<L>, _: &S) -> String {
    format!("unbal. {:.2e}", world.unbalanced_force_ratio())
}
