//! Recorders: what a run writes while it goes (time series, VTK frames, bond
//! breaks) and at its end (final state), on top of [`crate::output`].
//!
//! Files in the output directory:
//! - `series.csv`: one row per `series_every` of simulated time (see [`series`]);
//! - `break_events.csv`: every bond failure (time, ids, point, normal, mode);
//! - `final_state.csv`: one row per sphere (id,x,y,z,vx,vy,vz,wx,wy,wz,r,clump);
//! - `vtk/*.vtp` frames and `frames.pvd`, which ParaView opens as a time series.
//!
//! While a run is going, `series.csv` exists only as `.series.csv.partial`;
//! every other file is replaced atomically, so a crash never leaves a
//! half-written file that looks complete.

pub mod frames;
pub mod series;
pub mod tables;

use crate::events::BreakEvent;
use crate::output::{OutputError, PvdCollection, SeriesWriter};
use crate::world::World;
use dem_contact::ContactLaw;
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};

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
}

/// Writes the outputs of one run into one directory.
#[derive(Serialize, Deserialize)]
pub struct Recorder {
    dir: PathBuf,
    settings: RecorderSettings,
    next_series_s: f64,
    next_frame_s: f64,
    frame: u64,
    pvd: PvdCollection,
    breaks: Vec<BreakEvent>,
    #[serde(skip)]
    series: Option<SeriesWriter>,
}

impl Recorder {
    /// Starts recording `world` into `dir` (created if missing) and records its initial state.
    pub fn start<L: ContactLaw>(
        dir: &Path,
        settings: RecorderSettings,
        world: &mut World<L>,
    ) -> Result<Self, OutputError> {
        std::fs::create_dir_all(dir.join("vtk")).map_err(|e| OutputError::io(dir, e))?;
        let header = series::header(world);
        let header_refs: Vec<&str> = header.iter().map(String::as_str).collect();
        let series = SeriesWriter::create(dir.join("series.csv"), &header_refs)?;
        let mut recorder = Recorder {
            dir: dir.to_path_buf(),
            settings,
            next_series_s: world.time_s,
            next_frame_s: world.time_s,
            frame: 0,
            pvd: PvdCollection::new(dir.join("frames.pvd")),
            breaks: Vec::new(),
            series: Some(series),
        };
        recorder.record(world)?;
        Ok(recorder)
    }

    /// Reopens the files of a recorder restored from a checkpoint taken at `world.time_s`.
    pub fn resume<L: ContactLaw>(&mut self, world: &World<L>) -> Result<(), OutputError> {
        let header = series::header(world);
        let header_refs: Vec<&str> = header.iter().map(String::as_str).collect();
        self.series = Some(SeriesWriter::resume(self.dir.join("series.csv"), &header_refs, world.time_s)?);
        self.pvd.resume(world.time_s)?;
        Ok(())
    }

    /// Output directory.
    pub fn dir(&self) -> &Path {
        &self.dir
    }

    /// Bond breaks recorded so far.
    pub fn breaks(&self) -> &[BreakEvent] {
        &self.breaks
    }

    /// Records what is due after a step: bond breaks always, a series row
    /// and a VTK frame when their time has come.
    pub fn record<L: ContactLaw>(&mut self, world: &mut World<L>) -> Result<(), OutputError> {
        self.breaks.extend(world.take_break_events());
        let tolerance = 0.5 * world.settings.dt_s;
        if world.time_s + tolerance >= self.next_series_s {
            if let Some(series) = self.series.as_mut() {
                series.write_row(&series::row(world, self.breaks.len()))?;
            }
            self.next_series_s += self.settings.series_every_s.max(world.settings.dt_s);
            while self.next_series_s <= world.time_s {
                self.next_series_s += self.settings.series_every_s.max(world.settings.dt_s);
            }
        }
        if let Some(every) = self.settings.vtk_every_s {
            if world.time_s + tolerance >= self.next_frame_s {
                self.write_frame(world)?;
                self.next_frame_s += every.max(world.settings.dt_s);
                while self.next_frame_s <= world.time_s {
                    self.next_frame_s += every.max(world.settings.dt_s);
                }
            }
        }
        Ok(())
    }

    /// Writes a VTK frame of `world` now.
    pub fn write_frame<L: ContactLaw>(&mut self, world: &World<L>) -> Result<(), OutputError> {
        let files = frames::write_frame(&self.dir, self.frame, world, self.settings.contacts_in_vtk)?;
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
        tables::write_break_events(&self.dir.join("break_events.csv"), &self.breaks)
    }

    /// Ends the run: the last frame, `final_state.csv`, `break_events.csv`, and `series.csv`.
    pub fn finish<L: ContactLaw>(mut self, world: &World<L>) -> Result<(), OutputError> {
        if self.settings.vtk_every_s.is_some() && self.pvd.entries().last().is_none_or(|e| e.time < world.time_s) {
            self.write_frame(world)?;
        }
        if self.settings.final_state {
            tables::write_final_state(&self.dir.join("final_state.csv"), world)?;
        }
        tables::write_break_events(&self.dir.join("break_events.csv"), &self.breaks)?;
        if let Some(series) = self.series.take() {
            series.finish()?;
        }
        Ok(())
    }
}
