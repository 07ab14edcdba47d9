//! The one step loop of every run, `dem run` and the cases alike: a run is
//! a sequence of phases (settle, flow, load…; a scene run has one), each of
//! which steps the world until its stop criteria hold or the run's own
//! condition says so, recording outputs and showing progress. The run can
//! save itself to `out/checkpoint.bin` and continue from there, in the
//! output folder given then, to the same result as an uninterrupted run;
//! every run's checkpoint has the layout of [`Run`].

use crate::error::CliError;
use crate::progress::Progress;
use crate::provenance::Provenance;
use crate::ranks::Root;
use crate::run_folder;
use dem_contact::law::NamedLaw;
use dem_contact::{ContactLaw, Vec3};
use dem_core::checkpoint::Stamp;
use dem_core::domain::without_bodies;
use dem_core::health::{self, BlowUp, HealthLimits};
use dem_core::measures::Figures;
use dem_core::measures::SphereTotals;
use dem_core::record::{FinalSphere, PieceWriter, Reading, Recorder, RecorderSettings, SampleRegion};
use dem_core::sample::SampleMeasures;
use dem_core::stop::{PhaseStart, ProgressGauge};
use dem_core::{StopCriteria, World};
use serde::{de::DeserializeOwned, Deserialize, Serialize};
use std::path::PathBuf;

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

/// What `summary.json` holds when a run blew up: no headline figures, the
/// phases done and the diagnosis.
#[derive(Serialize)]
struct FailedRun<'a> {
    stop_reason: &'static str,
    blow_up: &'a BlowUp,
    phase: &'a str,
    phases: &'a [PhaseLog],
    steps: u64,
    simulated_time_s: f64,
    provenance: &'a Provenance,
}

/// What a run is made from and how this invocation runs it: its output
/// folder, the copy of its input kept there, the fingerprint that ties its
/// checkpoints to that input, and the options of the command line. None of
/// it is saved in the checkpoint.
#[derive(Debug, Default)]
pub struct RunContext {
    /// The output folder.
    pub out: PathBuf,
    /// File name of the input's copy in `out` (e.g. `effective_scene.toml`).
    pub input_copy_name: &'static str,
    /// The contents of that copy.
    pub input_copy: Vec<u8>,
    /// Fingerprint of the input ([`digest`]), in the checkpoints' stamp.
    pub input_digest: u64,
    /// Where the result comes from, for summary.json.
    pub provenance: Provenance,
    /// Simulated seconds between checkpoints (`--checkpoint-every`).
    pub checkpoint_every_s: Option<f64>,
    /// Stop, leaving a checkpoint, after this many steps of this invocation.
    pub stop_after_steps: Option<u64>,
    /// No progress bar.
    pub quiet: bool,
}

/// The invocation's own counters (not saved).
#[derive(Debug, Default)]
struct Control {
    context: RunContext,
    /// What this run's checkpoints are stamped with.
    stamp: Stamp,
    steps_here: u64,
    phase_calls: usize,
}

/// A run in progress: the world, its recorder, the finished phases, the
/// phase under way and the run's own state `S` (a case's, or the scene's
/// cementation). All of it but the [`RunContext`] is what `checkpoint.bin`
/// holds.
#[derive(Serialize, Deserialize)]
#[serde(bound = "L: Serialize + DeserializeOwned, S: Serialize + DeserializeOwned")]
pub struct Run<L: ContactLaw, S> {
    /// The world: on several ranks, rank 0's copy of the whole world
    /// (its *view*), brought up to date when read ([`Run::world`]).
    world: World<L>,
    /// Its outputs.
    pub recorder: Recorder,
    /// The run's own state.
    pub state: S,
    /// The finished phases.
    pub phases: Vec<PhaseLog>,
    /// Where the phase under way began.
    current: Option<PhaseStart>,
    /// Simulated time of the next checkpoint, s.
    next_checkpoint_s: f64,
    /// The pieces of the checkpoint saved last on several ranks, one per
    /// rank ([`run_folder::checkpoint_piece`]), which hold the spheres
    /// that the checkpoint's `world` is then saved without; empty when it
    /// holds them.
    pieces: Vec<String>,
    #[serde(skip)]
    control: Control,
    /// The ranks, once the world is shared out to them ([`crate::ranks`]),
    /// at the first step on several ranks.
    #[serde(skip)]
    ranks: Option<Root<L>>,
    /// The view was changed ([`Run::world_mut`]) since it was shared out:
    /// it is shared out again before the next step.
    #[serde(skip)]
    edited: bool,
    /// The ranks built their parts themselves ([`Run::start_on_ranks`])
    /// and rank 0 holds no view: `world` is the frame alone (clock,
    /// settings, walls) until something asks for the whole world.
    #[serde(skip)]
    without_view: bool,
}

/// The world as a phase's step hook sees it after a step. On one rank it is
/// the world itself. On several, its clock, settings and walls (with their
/// forces and servos) are always current, but its spheres and pairs are as
/// last brought up to date: what a hook reads of them comes through
/// [`Live::figures`], [`Live::sample_measures`] and [`Live::positions`],
/// which reduce or gather them over the ranks.
pub struct Live<'a, L: ContactLaw> {
    view: &'a mut World<L>,
    ranks: Option<&'a mut Root<L>>,
}

impl<L: NamedLaw> Live<'_, L> {
    /// The clock, settings and walls. Do not read spheres or pairs from it
    /// (they may be some steps old on several ranks): see [`Live`].
    pub fn clock_and_walls(&self) -> &World<L> {
        self.view
    }

    /// The whole world's figures (unbalanced force, mean contact force…),
    /// up to date: on several ranks a reduction over them, not a gather.
    pub fn figures(&mut self) -> Result<Figures, CliError> {
        figures_of(self.view, self.ranks.as_deref_mut())
    }

    /// The centres of the whole world's spheres, up to date, in its order:
    /// on several ranks a gather of them alone.
    pub fn positions(&mut self) -> Result<Vec<Vec3>, CliError> {
        match self.ranks.as_deref_mut() {
            None => Ok(self.view.spheres().position().to_vec()),
            Some(ranks) => ranks.positions(),
        }
    }

    /// The measures of the sample in the box [`min`, `max`]
    /// ([`World::sample_measures`]), up to date: on several ranks a
    /// reduction over them, not a gather.
    pub fn sample_measures(&mut self, min: Vec3, max: Vec3) -> Result<Option<SampleMeasures>, CliError> {
        sample_measures_of(self.view, self.ranks.as_deref_mut(), min, max)
    }
}

/// What a run gives back at its end ([`Run::finish_spheres`]).
pub struct Finished<L: ContactLaw, S> {
    /// The world: on several ranks its frame (clock, settings, walls).
    pub world: World<L>,
    /// What `final_state.csv` holds of every sphere, in the whole world's order.
    pub spheres: Vec<FinalSphere>,
    /// The run's state.
    pub state: S,
    /// The phases.
    pub phases: Vec<PhaseLog>,
}

/// What a series row reads now of the spheres of `world`, or of the ranks'
/// parts when on several: the figures, and the measures of the sample in
/// `region` if the series has sample columns (over the ranks, reductions;
/// the box is read from the walls, current on rank 0).
fn reading_of<L: NamedLaw>(
    world: &World<L>,
    mut ranks: Option<&mut Root<L>>,
    region: Option<&SampleRegion>,
) -> Result<Reading, CliError> {
    let figures = figures_of(world, ranks.as_deref_mut())?;
    let sample = match region.and_then(|region| region.bounds(world)) {
        None => None,
        Some((min, max)) => sample_measures_of(world, ranks, min, max)?,
    };
    Ok(Reading { figures, sample })
}

/// The figures of `world`, or of the ranks' parts when on several.
fn figures_of<L: NamedLaw>(world: &World<L>, ranks: Option<&mut Root<L>>) -> Result<Figures, CliError> {
    match ranks {
        None => Ok(world.figures()),
        Some(ranks) => ranks.figures(),
    }
}

/// The measures of the sample in the box [`min`, `max`] of `world`, or of
/// the ranks' parts when on several.
fn sample_measures_of<L: NamedLaw>(
    world: &World<L>,
    ranks: Option<&mut Root<L>>,
    min: Vec3,
    max: Vec3,
) -> Result<Option<SampleMeasures>, CliError> {
    match ranks {
        None => Ok(world.sample_measures(min, max)),
        Some(ranks) => ranks.sample_measures(min, max),
    }
}

/// How the VTK frames are written on several ranks: in pieces, each rank
/// its own ([`Root::write_pieces`]); `None` on one.
fn piece_writer<L: NamedLaw>(ranks: Option<&mut Root<L>>) -> Option<PieceWriter<'_, CliError>> {
    ranks.map(|ranks| PieceWriter {
        ranks: ranks.ranks(),
        write: Box::new(move |dir, frame, with_contacts| ranks.write_pieces(dir, frame, with_contacts)),
    })
}

/// A change to the world that a phase makes after the first step at which
/// `due` holds (read from the clock and the run's state): on several ranks
/// the whole world is put together for it and shared out again after.
pub struct Edit<'a, L: ContactLaw, S> {
    /// True when the change is to be made now.
    pub due: &'a dyn Fn(&World<L>, &S) -> bool,
    /// The change.
    pub apply: &'a dyn Fn(&mut World<L>, &mut S),
}

impl<L: NamedLaw, S: Serialize + DeserializeOwned> Run<L, S> {
    /// Starts a run on `world`, recording into `context.out` (claimed
    /// beforehand, see [`run_folder::claim`]). The input's copy is written there.
    pub fn start(
        mut world: World<L>,
        recorder: RecorderSettings,
        state: S,
        context: RunContext,
    ) -> Result<Self, CliError> {
        let control = Control::new(context, L::KIND);
        control.write_input_copy()?;
        let recorder = Recorder::start(&control.context.out, recorder, &mut world)?;
        Ok(Self::begun(world, recorder, state, control, None))
    }

    /// Starts a run on several ranks whose parts the ranks built themselves
    /// (`ranks`, [`Root::from_part`]), rank 0 holding `frame`, the world's
    /// frame without spheres (law, materials, walls, settings, clock), and
    /// no copy of the whole world: the first series row is reduced and the
    /// first frame written in pieces. Otherwise as [`Run::start`].
    pub fn start_on_ranks(
        mut frame: World<L>,
        mut ranks: Root<L>,
        recorder: RecorderSettings,
        state: S,
        context: RunContext,
    ) -> Result<Self, CliError> {
        let control = Control::new(context, L::KIND);
        control.write_input_copy()?;
        let region = recorder.sample;
        let reading = Some(reading_of(&frame, Some(&mut ranks), region.as_ref())?);
        let mut pieces = piece_writer(Some(&mut ranks));
        let recorder = Recorder::start_with(&control.context.out, recorder, &mut frame, reading, pieces.as_mut())?;
        drop(pieces);
        Ok(Self::begun(frame, recorder, state, control, Some(ranks)))
    }

    /// A run at its start, its initial state recorded: on `ranks` (built
    /// by themselves, rank 0 holding no view) when given.
    fn begun(world: World<L>, recorder: Recorder, state: S, control: Control, ranks: Option<Root<L>>) -> Self {
        let next_checkpoint_s = world.time_s() + control.checkpoint_every_s();
        let without_view = ranks.is_some();
        Run {
            world,
            recorder,
            state,
            phases: Vec::new(),
            current: None,
            next_checkpoint_s,
            pieces: Vec::new(),
            control,
            ranks,
            edited: false,
            without_view,
        }
    }

    /// Continues the run saved in `context.out/checkpoint.bin`, which must
    /// come from the same program version, law `L` and input.
    pub fn resume(context: RunContext) -> Result<Self, CliError> {
        let path = run_folder::reopen(&context.out)?;
        let control = Control::new(context, L::KIND);
        let mut run: Self = run_folder::load_checkpoint(&path, &control.stamp)?;
        let ranks = crate::ranks::transport().map_or(1, |t| t.size());
        if run.pieces.len() == ranks && ranks > 1 {
            // On as many ranks as saved it, each rank takes up its own piece.
            let out = &control.context.out;
            run.ranks = Some(Root::resume(out, &run.pieces, &control.stamp, &run.world)?);
            run.without_view = true;
        } else if !run.pieces.is_empty() {
            let frame = without_bodies(&run.world);
            run.world = run_folder::load_pieces(&control.context.out, &run.pieces, frame, &control.stamp)?;
        }
        run.recorder.resume(&control.context.out, &run.world).map_err(run_folder::cannot_resume)?;
        control.write_input_copy()?;
        if !run.next_checkpoint_s.is_finite() {
            run.next_checkpoint_s = run.world.time_s() + control.checkpoint_every_s();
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

    /// The world's clock, settings and walls, always current. Do not read
    /// spheres or pairs from it: on several ranks they are as last
    /// gathered, or absent ([`Run::start_on_ranks`]).
    pub fn clock_and_walls(&self) -> &World<L> {
        &self.world
    }

    /// The world, up to date (on several ranks, gathered from them first).
    pub fn world(&mut self) -> Result<&World<L>, CliError> {
        self.sync()?;
        Ok(&self.world)
    }

    /// The world to change (walls placed, removed or driven, servos set…):
    /// on several ranks it is gathered first and shared out again before
    /// the next step.
    pub fn world_mut(&mut self) -> Result<&mut World<L>, CliError> {
        self.sync()?;
        self.edited = true;
        Ok(&mut self.world)
    }

    /// What `read` makes of the world, up to date ([`Run::world`]), and the run's state.
    pub fn read<R>(&mut self, read: impl FnOnce(&World<L>, &S) -> R) -> Result<R, CliError> {
        self.sync()?;
        Ok(read(&self.world, &self.state))
    }

    /// Changes the world and the run's state with `change` ([`Run::world_mut`]).
    pub fn edit<R>(&mut self, change: impl FnOnce(&mut World<L>, &mut S) -> R) -> Result<R, CliError> {
        self.sync()?;
        self.edited = true;
        Ok(change(&mut self.world, &mut self.state))
    }

    /// One step: on several ranks, of every rank, the world shared out to
    /// them first at the run's first step and after every change.
    fn step_world(&mut self) -> Result<(), CliError> {
        if self.ranks.is_none() {
            self.ranks = Root::share(&self.world)?;
            self.edited = false;
        }
        match self.ranks.as_mut() {
            None => self.world.step(),
            Some(ranks) => {
                if std::mem::take(&mut self.edited) {
                    ranks.reshare(&self.world)?;
                }
                ranks.step(&mut self.world)?
            }
        }
        Ok(())
    }

    /// Brings the world up to date from the ranks (nothing on one rank).
    /// A run without a view gets one here: the whole world, gathered.
    fn sync(&mut self) -> Result<(), CliError> {
        match self.ranks.as_mut() {
            None => Ok(()),
            Some(ranks) => {
                self.without_view = false;
                ranks.sync(&mut self.world)
            }
        }
    }

    /// Changes the walls (placed, removed, driven) and the run's state with
    /// `change`, which reads and changes nothing of the spheres: on several
    /// ranks every rank takes the new walls, and nothing is gathered.
    pub fn edit_walls<R>(&mut self, change: impl FnOnce(&mut World<L>, &mut S) -> R) -> Result<R, CliError> {
        let result = change(&mut self.world, &mut self.state);
        if let Some(ranks) = self.ranks.as_mut() {
            ranks.set_walls(&self.world)?;
        }
        Ok(result)
    }

    /// The mass and height of the whole world's spheres, up to date: on
    /// several ranks a reduction, not a gather.
    pub fn sphere_totals(&mut self) -> Result<SphereTotals, CliError> {
        match self.ranks.as_mut() {
            None => Ok(self.world.sphere_totals(&|_| true)),
            Some(ranks) => ranks.sphere_totals(),
        }
    }

    /// What a series row reads now of the spheres ([`reading_of`]).
    fn reading(&mut self) -> Result<Reading, CliError> {
        reading_of(&self.world, self.ranks.as_mut(), self.recorder.sample_region())
    }

    fn blow_up(&mut self) -> Result<Option<BlowUp>, CliError> {
        match self.ranks.as_mut() {
            None => Ok(self.world.blow_up(&HealthLimits::default())),
            Some(ranks) => ranks.blow_up(),
        }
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
        each_step: impl FnMut(&mut Live<'_, L>, &Recorder, &mut S) -> Result<bool, CliError>,
        figure: impl Fn(&World<L>, &S) -> String,
    ) -> Result<(), CliError> {
        self.phase_editing(name, criteria, each_step, figure, None)
    }

    /// [`Run::phase`], making `edit` when it is due. `each_step` sees the
    /// world as a [`Live`]; `figure` sees it up to date, and is asked only
    /// when the progress line is drawn (not with `--quiet` nor when stderr
    /// is no terminal, as in a cluster's batch job).
    pub fn phase_editing(
        &mut self,
        name: &str,
        criteria: &StopCriteria,
        mut each_step: impl FnMut(&mut Live<'_, L>, &Recorder, &mut S) -> Result<bool, CliError>,
        figure: impl Fn(&World<L>, &S) -> String,
        edit: Option<Edit<'_, L, S>>,
    ) -> Result<(), CliError> {
        let index = self.control.phase_calls;
        self.control.phase_calls += 1;
        if index < self.phases.len() {
            return Ok(());
        }
        let start =
            *self.current.get_or_insert(PhaseStart { time_s: self.world.time_s(), step: self.world.step_count() });
        let progress = Progress::new(name, self.control.context.quiet);
        let mut gauge = ProgressGauge::new(criteria, start);
        let (stop_reason, settled) = loop {
            let (world, ranks) = (&self.world, self.ranks.as_mut());
            if let Some(reason) = criteria.check_reading(world, &start, || figures_of(world, ranks))? {
                break (reason.as_str(), reason != dem_core::StopReason::TimeCap);
            }
            if self.control.context.stop_after_steps.is_some_and(|n| self.control.steps_here >= n) {
                progress.finish();
                self.save()?;
                run_folder::interrupted(&self.control.context.out)?;
                return Err(CliError::Interrupted(self.control.context.out.join(run_folder::CHECKPOINT)));
            }
            self.step_world()?;
            self.control.steps_here += 1;
            // A series row reads the figures and the sample, reduced over
            // the ranks; the ranks write the pieces of a frame.
            let reading = match self.recorder.series_due(&self.world) {
                true => Some(self.reading()?),
                false => None,
            };
            let mut pieces = piece_writer(self.ranks.as_mut());
            self.recorder.record_with(&mut self.world, reading, pieces.as_mut())?;
            drop(pieces);
            let mut live = Live { view: &mut self.world, ranks: self.ranks.as_mut() };
            if each_step(&mut live, &self.recorder, &mut self.state)? {
                break ("condition", true);
            }
            if let Some(edit) = edit.as_ref().filter(|e| (e.due)(&self.world, &self.state)) {
                self.edit(edit.apply)?;
            }
            if self.world.step_count().is_multiple_of(health::CHECK_EVERY_STEPS) {
                if let Some(blow_up) = self.blow_up()? {
                    progress.finish();
                    return Err(self.fail(name, blow_up));
                }
            }
            let half_dt = 0.5 * self.world.settings().dt_s;
            if self.world.time_s() + half_dt >= self.next_checkpoint_s {
                self.save()?;
                self.next_checkpoint_s += self.control.checkpoint_every_s();
            }
            if (self.world.step_count() - start.step).is_multiple_of(500) && progress.shown() {
                // Without a view, `figure` sees the clock, walls and state alone.
                if !self.without_view {
                    self.sync()?;
                }
                let figure = figure(&self.world, &self.state);
                progress.update(gauge.fraction(&self.world), figure);
            }
        };
        progress.finish();
        if let Some(blow_up) = self.blow_up()? {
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
    /// the run's state and the phases.
    pub fn finish(mut self) -> Result<(World<L>, S, Vec<PhaseLog>), CliError> {
        self.sync()?;
        self.close(None)?;
        Ok((self.world, self.state, self.phases))
    }

    /// [`Run::finish`] without a gather of the whole world: gives back the
    /// world (on several ranks its frame, or the view if one was asked
    /// for), what `final_state.csv` holds of every sphere, in the whole
    /// world's order (on several ranks a gather of that alone), the run's
    /// state and the phases.
    pub fn finish_spheres(mut self) -> Result<Finished<L, S>, CliError> {
        let spheres = self.final_spheres()?;
        self.close(Some(&spheres))?;
        Ok(Finished { world: self.world, spheres, state: self.state, phases: self.phases })
    }

    /// What `final_state.csv` holds of every sphere, in the whole world's
    /// order: on several ranks a gather of that alone.
    fn final_spheres(&mut self) -> Result<Vec<FinalSphere>, CliError> {
        match self.ranks.as_mut() {
            None => Ok(self.world.final_spheres()),
            Some(ranks) => ranks.final_spheres(),
        }
    }

    /// Closes the outputs (`final_state.csv` from `spheres` when given,
    /// else from the world, up to date) and removes the checkpoint.
    fn close(&mut self, spheres: Option<&[FinalSphere]>) -> Result<(), CliError> {
        let mut pieces = piece_writer(self.ranks.as_mut());
        self.recorder.finish_with(&self.world, spheres, pieces.as_mut())?;
        drop(pieces);
        run_folder::remove_checkpoint(&self.control.context.out, &self.pieces)
    }

    /// Ends the run on `blow_up` in phase `phase`: closes the outputs,
    /// removes the checkpoint and writes the failed run's summary. Returns
    /// the error the run stops with (or the one that kept it from this).
    fn fail(&mut self, phase: &str, blow_up: BlowUp) -> CliError {
        // final_state.csv is written from the spheres alone: no whole world.
        let spheres = match self.final_spheres() {
            Ok(spheres) => spheres,
            Err(e) => return e,
        };
        let closed = self.close(Some(&spheres)).and_then(|()| {
            let summary = FailedRun {
                stop_reason: "blow_up",
                blow_up: &blow_up,
                phase,
                phases: &self.phases,
                steps: self.world.step_count(),
                simulated_time_s: self.world.time_s(),
                provenance: &self.control.context.provenance,
            };
            run_folder::write_failed_summary(&self.control.context.out, &summary)
        });
        match closed {
            Ok(()) => CliError::BlowUp(Box::new(blow_up)),
            Err(e) => e,
        }
    }

    /// Saves the checkpoint. On several ranks, each saves its piece of the
    /// world, and rank 0 the run with its view's frame (no spheres), which
    /// names the pieces; the earlier checkpoint's pieces are removed once
    /// the new one is whole, so a crash while saving keeps that one.
    fn save(&mut self) -> Result<(), CliError> {
        self.recorder.flush()?;
        let out = self.control.context.out.clone();
        let Some(ranks) = self.ranks.as_mut() else {
            return run_folder::save_checkpoint(&out, &*self, &self.control.stamp);
        };
        if std::mem::take(&mut self.edited) {
            ranks.reshare(&self.world)?;
        }
        let step = self.world.step_count();
        let pieces: Vec<String> = (0..ranks.ranks()).map(|rank| run_folder::checkpoint_piece(step, rank)).collect();
        run_folder::list_pieces(&out, &pieces)?;
        ranks.save_pieces(&out, step, &self.control.stamp)?;
        let earlier = std::mem::replace(&mut self.pieces, pieces);
        let frame = without_bodies(&self.world);
        let view = std::mem::replace(&mut self.world, frame);
        let saved = run_folder::save_checkpoint(&out, &*self, &self.control.stamp);
        self.world = view;
        saved?;
        let gone: Vec<String> = earlier.into_iter().filter(|name| !self.pieces.contains(name)).collect();
        run_folder::remove_pieces(&out, &gone)
    }
}

impl Control {
    fn new(context: RunContext, law: &str) -> Self {
        let stamp = run_folder::stamp(law, context.input_digest);
        Control { context, stamp, steps_here: 0, phase_calls: 0 }
    }

    fn checkpoint_every_s(&self) -> f64 {
        self.context.checkpoint_every_s.unwrap_or(f64::INFINITY)
    }

    fn write_input_copy(&self) -> Result<(), CliError> {
        let c = &self.context;
        run_folder::write_file(&c.out, c.input_copy_name, &c.input_copy)
    }
}

/// `--checkpoint-every`, refused unless a positive number of simulated seconds.
pub fn checkpoint_every(every: Option<f64>) -> Result<Option<f64>, CliError> {
    match every {
        Some(s) if !(s.is_finite() && s > 0.0) => {
            Err(CliError::Message(format!("--checkpoint-every = {s}: must be a positive number of simulated seconds")))
        }
        every => Ok(every),
    }
}

/// FNV-1a fingerprint of some bytes (to tie a checkpoint to its input).
pub fn digest(bytes: &[u8]) -> u64 {
    bytes.iter().fold(0xcbf29ce484222325u64, |h, b| (h ^ *b as u64).wrapping_mul(0x100000001b3))
}

/// The step hook of a phase that only its stop criteria end.
pub fn no_condition<L: ContactLaw, S>(_: &mut Live<'_, L>, _: &Recorder, _: &mut S) -> Result<bool, CliError> {
    Ok(false)
}

/// The progress figure of a settling phase: the unbalanced force.
pub fn unbalanced_force<L: ContactLaw, S>(world: &World<L>, _: &S) -> String {
    format!("unbal. {:.2e}", world.unbalanced_force_ratio())
}
