//! Recorders: what a run writes while it goes (time series, VTK frames, bond
//! breaks) and at its end (final state), on top of [`crate::output`].
//!
//! Files in the output directory:
//! - `series.csv`: one row per `series_every` of simulated time (see
//!   [`series`]), with the stress and fabric of a sample when
//!   [`RecorderSettings::sample`] names one ([`sample_columns`]);
//! - `break_events.csv`: every bond failure, between spheres or to a wall
//!   (time, ids, point, normal, mode; see [`tables::write_break_events`]);
//! - `final_state.csv`: one row per sphere (id,x,y,z,vx,vy,vz,wx,wy,wz,r,clump);
//! - `vtk/*.vtp` frames and `frames.pvd`, which ParaView opens as a time
//!   series. A world split over several ranks writes its particles and
//!   contacts in pieces, one `.vtp` per rank, and a `.pvtp` file that ties
//!   them into one dataset ([`PieceWriter`]); the frame written before the
//!   world is shared out (at the start) is one file.
//!
//! While a run is going, `series.csv` exists only as `series.csv.partial`;
//! every other file is replaced atomically, so a crash never leaves a
//! half-written file that looks complete. Each file is added to the folder's
//! `manifest.json` ([`crate::output::manifest`]) before it is first written.
//!
//! The folder is not saved in checkpoints: a resumed recorder writes into
//! the folder it is resumed in, after checking that the outputs it continues
//! (the series up to the checkpoint, the frames so far) are there.

pub mod frames;
pub mod sample_columns;
pub mod series;
pub mod tables;

pub use sample_columns::SampleRegion;

use crate::error::CoreError;
use crate::events::BreakEvent;
use crate::measures::Figures;
use crate::output::{piece_sources, Manifest, OutputError, PvdCollection, SeriesWriter};
use crate::sample::SampleMeasures;
use crate::world::World;
use dem_contact::ContactLaw;
pub use frames::SphereBounds;
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};
pub use tables::FinalSphere;

/// How often to record, in simulated seconds.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct RecorderSettings {
    /// Interval between VTK frames, s; `None`: no frames.
    pub vtk_every_s: Option<f64>,
    /// Interval between rows of `series.csv`, s.
    pub series_every_s: f64,
    /// Also write contacts and bonds as lines in the VTK frames.
    pub contacts_in_vtk: bool,
    /// Write `final_state.csv` at the end.
    pub final_state: bool,
    /// The sample whose stress, fabric, coordination and porosity
    /// `series.csv` gets columns for ([`series`]); `None`: no such columns.
    pub sample: Option<SampleRegion>,
}

impl RecorderSettings {
    /// Checks the settings against `world`: the sample region, if any
    /// ([`SampleRegion::check`]).
    pub fn check<L: ContactLaw>(&self, world: &World<L>) -> Result<(), CoreError> {
        self.sample.as_ref().map_or(Ok(()), |region| region.check(world))
    }
}

/// File names in the output folder.
const SERIES: &str = "series.csv";
const BREAK_EVENTS: &str = "break_events.csv";
const FINAL_STATE: &str = "final_state.csv";
const FRAMES: &str = "frames.pvd";

/// What a series row reads of the spheres and pairs, read elsewhere (over
/// the ranks of a world split over several).
pub struct Reading {
    /// The whole world's figures ([`World::figures`]).
    pub figures: Figures,
    /// The measures of the sample in the box of the region
    /// ([`Recorder::sample_region`]), if the series has sample columns;
    /// `None` there when the box has no volume.
    pub sample: Option<SampleMeasures>,
}

/// How the frames of a world split over several ranks are written: each
/// rank writes its pieces of the particles and contacts, then the recorder
/// writes the `.pvtp` files that tie them, and the walls.
pub struct PieceWriter<'a, E> {
    /// How many ranks, so how many pieces each part has.
    pub ranks: usize,
    /// Has every rank write its pieces of a frame.
    pub write: Box<WritePieces<'a, E>>,
}

/// Has every rank write its pieces of a frame (by its number) into the
/// output folder (contacts too when told), and gives the box of the spheres of all ranks.
pub type WritePieces<'a, E> = dyn FnMut(&Path, u64, bool) -> Result<SphereBounds, E> + 'a;

/// Writes the outputs of one run into one directory.
#[derive(Serialize, Deserialize)]
pub struct Recorder {
    #[serde(skip)]
    dir: PathBuf,
    settings: RecorderSettings,
    next_series_s: f64,
    next_frame_s: f64,
    frame: u64,
    pvd: PvdCollection,
    breaks: Vec<BreakEvent>,
    /// How many of `breaks` are of bonds to walls.
    wall_breaks: usize,
    /// Time of the last row of the series, s (checked against the file on resume).
    last_series_s: Option<f64>,
    #[serde(skip)]
    series: Option<SeriesWriter>,
}

impl Recorder {
    /// Starts recording `world` into `dir` (created if missing) and records
    /// its initial state. Refused, before anything is written, when the
    /// settings do not fit the world ([`RecorderSettings::check`]).
    pub fn start<L: ContactLaw>(
        dir: &Path,
        settings: RecorderSettings,
        world: &mut World<L>,
    ) -> Result<Self, CoreError> {
        Self::start_with(dir, settings, world, None, None::<&mut PieceWriter<'_, CoreError>>)
    }

    /// [`Recorder::start`], the initial state read and written as
    /// [`Recorder::record_with`] does (`reading` for the first series row,
    /// `pieces` for the first frame, of a world split over several ranks).
    pub fn start_with<L: ContactLaw, E: From<OutputError> + From<CoreError>>(
        dir: &Path,
        settings: RecorderSettings,
        world: &mut World<L>,
        reading: Option<Reading>,
        pieces: Option<&mut PieceWriter<'_, E>>,
    ) -> Result<Self, E> {
        settings.check(world)?;
        std::fs::create_dir_all(dir).map_err(|e| OutputError::io(dir, e))?;
        let header = series::header(world, settings.sample.as_ref());
        let header_refs: Vec<&str> = header.iter().map(String::as_str).collect();
        Manifest::add(dir, &[SERIES])?;
        let series = SeriesWriter::create(dir.join(SERIES), &header_refs)?;
        let mut recorder = Recorder {
            dir: dir.to_path_buf(),
            settings,
            next_series_s: world.time_s,
            next_frame_s: world.time_s,
            frame: 0,
            pvd: PvdCollection::new(dir.join(FRAMES)),
            breaks: Vec::new(),
            wall_breaks: 0,
            last_series_s: None,
            series: Some(series),
        };
        recorder.record_with(world, reading, pieces)?;
        Ok(recorder)
    }

    /// Continues, in `dir`, a recorder restored from a checkpoint taken at
    /// [`World::time_s`]: reopens the series there and keeps its frames up to
    /// that time. Refused when the series or a frame of the run so far is
    /// missing from `dir`, or the series ends before the checkpoint.
    pub fn resume<L: ContactLaw>(&mut self, dir: &Path, world: &World<L>) -> Result<(), OutputError> {
        let mut frames = Vec::new();
        let present = |file: &str| match dir.join(file).is_file() {
            true => Ok(()),
            false => Err(OutputError::invalid(
                &dir.join(file),
                "cannot resume: this frame (or piece of one) of the run so far is missing",
            )),
        };
        for entry in self.pvd.entries().iter().filter(|e| e.time <= world.time_s) {
            present(&entry.file)?;
            let pieces = pieces_of(dir, &entry.file)?;
            pieces.iter().try_for_each(|p| present(p))?;
            frames.push(entry.file.clone());
            frames.extend(pieces);
        }
        let header = series::header(world, self.settings.sample.as_ref());
        let header_refs: Vec<&str> = header.iter().map(String::as_str).collect();
        let series = SeriesWriter::resume(dir.join(SERIES), &header_refs, world.time_s)?;
        if series.last_time() != self.last_series_s {
            let at = |t: Option<f64>| t.map_or("no row".into(), |t| format!("a last row at t = {t} s"));
            return Err(OutputError::invalid(
                series.partial_path(),
                format!(
                    "cannot resume: the series has {}, it had {} at the checkpoint (rows are missing)",
                    at(series.last_time()),
                    at(self.last_series_s)
                ),
            ));
        }
        // The files so far, listed again in case the folder came without its manifest.
        let mut files = vec![SERIES, BREAK_EVENTS];
        if !frames.is_empty() {
            files.push(FRAMES);
        }
        files.extend(frames.iter().map(String::as_str));
        Manifest::add(dir, &files)?;
        self.series = Some(series);
        self.pvd.resume(dir.join(FRAMES), world.time_s)?;
        self.dir = dir.to_path_buf();
        Ok(())
    }

    /// Output directory.
    pub fn dir(&self) -> &Path {
        &self.dir
    }

    /// Bond breaks recorded so far, between spheres and to walls.
    pub fn breaks(&self) -> &[BreakEvent] {
        &self.breaks
    }

    /// Numbers of the bond breaks so far: (between spheres, to walls).
    pub fn break_counts(&self) -> (usize, usize) {
        (self.breaks.len() - self.wall_breaks, self.wall_breaks)
    }

    /// The region of the sample columns, if the series has them.
    pub fn sample_region(&self) -> Option<&SampleRegion> {
        self.settings.sample.as_ref()
    }

    /// True when a series row is due (to within half a step).
    pub fn series_due<L: ContactLaw>(&self, world: &World<L>) -> bool {
        world.time_s + 0.5 * world.settings.dt_s >= self.next_series_s
    }

    /// True when a VTK frame is due (to within half a step), if frames are written.
    fn frame_due<L: ContactLaw>(&self, world: &World<L>) -> bool {
        self.settings.vtk_every_s.is_some() && world.time_s + 0.5 * world.settings.dt_s >= self.next_frame_s
    }

    /// Records what is due after a step: bond breaks always, a series row
    /// and a VTK frame when their time has come. The series counts the
    /// bonds between spheres (`bonds`, `broken_bonds`); `break_events.csv`
    /// has the breaks of bonds to walls too.
    pub fn record<L: ContactLaw>(&mut self, world: &mut World<L>) -> Result<(), OutputError> {
        self.record_with(world, None, None)
    }

    /// [`Recorder::record`], with what the series row reads of the spheres
    /// given (`reading`, when it is due: of a world split over several
    /// ranks; read from `world` when `None`), and frames written in pieces
    /// by `pieces` when the world is split over several ranks. `world`'s
    /// clock and walls must be current, its spheres need not be.
    pub fn record_with<L: ContactLaw, E: From<OutputError>>(
        &mut self,
        world: &mut World<L>,
        reading: Option<Reading>,
        pieces: Option<&mut PieceWriter<'_, E>>,
    ) -> Result<(), E> {
        let events = world.take_break_events();
        self.wall_breaks += events.iter().filter(|e| e.sphere_ids().is_none()).count();
        self.breaks.extend(events);
        if self.series_due(world) {
            let (sphere_breaks, _) = self.break_counts();
            if let Some(series) = self.series.as_mut() {
                let region = self.settings.sample.as_ref();
                let (figures, sample) = match reading {
                    Some(r) => (r.figures, region.map(|_| sample_columns::columns_of(r.sample))),
                    None => (world.figures(), region.map(|r| r.values(world))),
                };
                series.write_row(&series::row(world, &figures, sphere_breaks, sample.as_ref()))?;
                self.last_series_s = Some(world.time_s);
            }
            self.next_series_s += self.settings.series_every_s.max(world.settings.dt_s);
            while self.next_series_s <= world.time_s {
                self.next_series_s += self.settings.series_every_s.max(world.settings.dt_s);
            }
        }
        if let Some(every) = self.settings.vtk_every_s.filter(|_| self.frame_due(world)) {
            self.write_frame(world, pieces)?;
            self.next_frame_s += every.max(world.settings.dt_s);
            while self.next_frame_s <= world.time_s {
                self.next_frame_s += every.max(world.settings.dt_s);
            }
        }
        Ok(())
    }

    /// Writes a VTK frame of `world` now: of the whole world, or in pieces
    /// by `pieces`.
    fn write_frame<L: ContactLaw, E: From<OutputError>>(
        &mut self,
        world: &World<L>,
        pieces: Option<&mut PieceWriter<'_, E>>,
    ) -> Result<(), E> {
        let with_contacts = self.settings.contacts_in_vtk;
        let ranks = pieces.as_ref().map_or(1, |p| p.ranks);
        let mut names: Vec<String> =
            frames::frame_files(self.frame, world, with_contacts, ranks).into_iter().map(|f| f.1).collect();
        names.extend(frames::piece_files(self.frame, with_contacts, ranks));
        names.push(FRAMES.to_string());
        Manifest::add(&self.dir, &names.iter().map(String::as_str).collect::<Vec<_>>())?;
        let files = match pieces {
            Some(pieces) => {
                let spheres = (pieces.write)(&self.dir, self.frame, with_contacts)?;
                frames::write_frame_of_pieces(&self.dir, self.frame, world, spheres, with_contacts, ranks)?
            }
            None => frames::write_frame(&self.dir, self.frame, world, with_contacts)?,
        };
        let refs: Vec<(&str, &str)> = files.iter().map(|(p, f)| (*p, f.as_str())).collect();
        self.pvd.add_frame(world.time_s, &refs)?;
        self.frame += 1;
        Ok(())
    }

    /// Flushes the series and writes `break_events.csv` as it stands (at checkpoints).
    pub fn flush(&mut self) -> Result<(), OutputError> {
        if let Some(series) = self.series.as_mut() {
            series.flush()?;
        }
        self.write_break_events()
    }

    /// Ends the run: the last frame, `final_state.csv`, `break_events.csv`, and `series.csv`.
    pub fn finish<L: ContactLaw>(&mut self, world: &World<L>) -> Result<(), OutputError> {
        self.finish_with(world, None, None)
    }

    /// [`Recorder::finish`] of a world split over several ranks: the last
    /// frame written in pieces by `pieces`, and `final_state.csv` from
    /// `spheres` (every sphere's, in the whole world's order) when given,
    /// else from `world`'s spheres.
    pub fn finish_with<L: ContactLaw, E: From<OutputError>>(
        &mut self,
        world: &World<L>,
        spheres: Option<&[FinalSphere]>,
        pieces: Option<&mut PieceWriter<'_, E>>,
    ) -> Result<(), E> {
        if self.settings.vtk_every_s.is_some() && self.pvd.entries().last().is_none_or(|e| e.time < world.time_s) {
            self.write_frame(world, pieces)?;
        }
        if self.settings.final_state {
            Manifest::add(&self.dir, &[FINAL_STATE])?;
            let path = self.dir.join(FINAL_STATE);
            match spheres {
                Some(spheres) => tables::write_final_state(&path, spheres)?,
                None => tables::write_final_state(&path, &world.final_spheres())?,
            }
        }
        self.write_break_events()?;
        if let Some(series) = self.series.take() {
            series.finish()?;
        }
        Ok(())
    }

    fn write_break_events(&self) -> Result<(), OutputError> {
        Manifest::add(&self.dir, &[BREAK_EVENTS])?;
        tables::write_break_events(&self.dir.join(BREAK_EVENTS), &self.breaks)
    }
}

/// The pieces that frame file `file` (relative to `dir`) ties, relative to
/// `dir`: those a `.pvtp` file names, none for a `.vtp` file.
fn pieces_of(dir: &Path, file: &str) -> Result<Vec<String>, OutputError> {
    if !file.ends_with(".pvtp") {
        return Ok(Vec::new());
    }
    let sources = piece_sources(&dir.join(file))?;
    Ok(sources.iter().map(|s| Path::new(file).with_file_name(s).to_string_lossy().into_owned()).collect())
}
