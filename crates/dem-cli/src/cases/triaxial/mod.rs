//! `dem triaxial`: drained triaxial compression of the Table 2 sand, loose
//! or cemented, at one or several confining pressures, and the
//! Mohr–Coulomb envelope they give (issue 15).
//!
//! The sample is packed once ([`crate::cases::box_sample`]): N grains in a
//! box to a porosity, bonded when `[cementation]` is given. Each confining
//! pressure σ3 then tests its own copy of it in a cell of six smooth walls
//! ([`crate::cases::cell`]), without gravity:
//!
//! 1. **consolidate**: all six walls servo-held at σ3 until each is within
//!    `cell.tolerance` of it and the sample is at rest;
//! 2. **shear**: the bottom platen fixed, the top one moving down at
//!    `strain_rate_per_s` × H0, the four side walls still held at σ3, to
//!    `max_axial_strain` ([`shear`]).
//!
//! Each test writes its own folder `confining-<σ3>kPa/` (triaxial.csv,
//! series.csv, VTK frames, summary.json); the top folder has packing.csv,
//! the plots and summary.json with the envelope
//! ([`dem_analysis::fit_mohr_coulomb`]) once there are two pressures.

pub mod config;
pub mod shear;
mod summary;

pub use config::{TriaxialConfig, TriaxialRunConfig};
pub use summary::{TestSummary, TriaxialSummary};

use super::box_sample::{pack_alone, pack_in_box, prepare, Sample, SampleInfo};
use super::cell::{Cell, BOTTOM, LATERAL, TOP};
use super::phase::{claim_folder, context};
use super::setup::claim_and_pack;
use super::CaseArgs;
use crate::error::CliError;
use crate::run_folder;
use crate::run_loop::Run;
use dem_contact::law::NamedLaw;
use dem_core::{StopCriteria, World};
use serde::{Deserialize, Serialize};
use shear::{CurveFigures, Shearing, TriaxialPoint};
use std::path::Path;
use std::time::Instant;

/// The state of one test (saved in its checkpoints).
#[derive(Serialize, Deserialize)]
struct TestState {
    cell: Cell,
    confining_pa: f64,
    sample: SampleInfo,
    checks_held: u32,
    consolidation: Option<Consolidation>,
    shearing: Option<Shearing>,
}

/// The consolidated sample, before the loading.
#[derive(Clone, Copy, Debug, Serialize, Deserialize)]
pub struct Consolidation {
    /// Porosity inside the walls.
    pub porosity: f64,
    /// Love–Weber mean stress of the grains, Pa.
    pub love_mean_stress_pa: f64,
    /// Largest departure of a wall's stress from σ3, fraction of σ3.
    pub max_wall_error: f64,
    /// Mechanical coordination number.
    pub mechanical_coordination: f64,
    /// Edge lengths of the consolidated sample, m.
    pub size_m: [f64; 3],
}

/// Runs the case with `cfg` (from [`TriaxialConfig::of_args`]) and `law`.
pub fn run_with<L: NamedLaw>(args: &CaseArgs, cfg: TriaxialConfig, law: L) -> Result<TriaxialSummary, CliError> {
    let started = Instant::now();
    let out = args.out_dir(if cfg.cementation.is_some() { "triaxial-cemented" } else { "triaxial" });
    // A new run packs on every rank, each growing its part, before the ranks
    // part ways, and rank 0 gets the packing; a resumed one packs on rank 0
    // alone, if a test still needs the sample.
    let setup = cfg.lab_setup();
    let mut packed = match args.resume {
        true => None,
        false => claim_and_pack(args, &out, |ranks, quiet| pack_in_box(&setup, ranks, quiet))?,
    };
    crate::ranks::part_ways::<L>()?;
    if args.resume {
        claim_folder(args, &out)?;
    }
    if args.resume && !out.is_dir() {
        return Err(CliError::Message(format!("{}: no triaxial run to resume here", out.display())));
    }
    let mut sample: Option<Sample<L>> = None;
    let mut tests = Vec::new();
    let mut steps_left = args.stop_after_steps;
    for &confining_pa in &cfg.confining_pa {
        let dir = out.join(test_folder(confining_pa));
        if args.resume {
            if let Some(done) = finished_test(&dir)? {
                tests.push(done);
                continue;
            }
        }
        let resuming = args.resume && dir.join(run_folder::CHECKPOINT).is_file();
        let test_args = CaseArgs { stop_after_steps: steps_left, resume: resuming, ..args.clone() };
        let test_cfg = TriaxialConfig { confining_pa: vec![confining_pa], ..cfg.clone() };
        claim_folder(&test_args, &dir)?;
        let mut run = if resuming {
            Run::resume(context(&test_cfg, &test_args, &dir)?)?
        } else {
            let sample = match sample.as_ref() {
                Some(s) => s,
                None => {
                    let packed = match packed.take() {
                        Some(packed) => packed,
                        None => pack_alone(&setup, args.quiet)?,
                    };
                    sample.insert(prepare(law.clone(), &setup, &out, packed)?)
                }
            };
            let state = TestState {
                cell: sample.cell,
                confining_pa,
                sample: sample.info.clone(),
                checks_held: 0,
                consolidation: None,
                shearing: None,
            };
            let context = context(&test_cfg, &test_args, &dir)?;
            Run::start(sample.world.clone(), cfg.cell.recorder(&sample.cell), state, context)?
        };
        let steps_before = run.world()?.step_count();
        let (test, points) = run_test(run, &test_cfg, &dir)?;
        steps_left = steps_left.map(|n| n.saturating_sub(test.steps - steps_before));
        tests.push((test, points));
    }
    let packing_wall_time_s = sample.map_or(0.0, |s| s.info.packing_wall_time_s);
    summary::finish(&out, cfg, args, tests, packing_wall_time_s, started)
}

/// The folder of the test at `confining_pa`: `confining-50kPa`, `confining-12.5kPa`.
pub fn test_folder(confining_pa: f64) -> String {
    format!("confining-{}kPa", 1e-3 * confining_pa)
}

/// The test saved in `dir` by an earlier invocation, if it finished there.
fn finished_test(dir: &Path) -> Result<Option<(TestSummary, Vec<TriaxialPoint>)>, CliError> {
    if !run_folder::is_finished(dir)? {
        return Ok(None);
    }
    let test: TestSummary = run_folder::read_summary(dir, "a triaxial test's summary")?;
    let curve = dir.join(shear::CURVE_FILE);
    let text = std::fs::read_to_string(&curve).map_err(|e| CliError::Message(format!("{}: {e}", curve.display())))?;
    let points = shear::read_csv(&curve, &text)?;
    Ok(Some((test, points)))
}

/// Consolidates and shears one test, writes its folder's results; gives
/// its summary and curve.
fn run_test<L: NamedLaw>(
    mut run: Run<L, TestState>,
    cfg: &TriaxialConfig,
    dir: &Path,
) -> Result<(TestSummary, Vec<TriaxialPoint>), CliError> {
    let (r, control) = (&cfg.run, &cfg.cell);
    let (cell, confining) = (run.state.cell, run.state.confining_pa);
    let max_speed = control.max_speed_m_s(run.state.sample.mean_diameter_m, run.world()?.settings().dt_s);

    // (1) Isotropic consolidation to σ3.
    if run.begins_phase() {
        cell.hold(run.world_mut()?, &[0, 1, 2, 3, 4, 5], confining, control.servo_gain, max_speed)?;
    }
    let wall_error =
        move |w: &World<L>| cell.stresses(w).iter().map(|s| (s / confining - 1.0).abs()).fold(0.0, f64::max);
    let consolidate = StopCriteria { max_time_s: Some(r.consolidation_max_time_s), ..StopCriteria::default() };
    run.phase(
        "consolidate",
        &consolidate,
        |live, _, s| {
            let error = wall_error(live.clock_and_walls());
            control.held(live, error, &mut s.checks_held)
        },
        |w, _| format!("walls within {:.1} % of σ3", 100.0 * wall_error(w)),
    )?;

    // (2) Axial loading, the side walls held at σ3.
    if run.begins_phase() {
        let breaks = run.recorder.breaks().len();
        run.edit(|world, state| -> Result<(), CliError> {
            let measures = cell.measures(world);
            let size = cell.size(world);
            state.consolidation = Some(Consolidation {
                porosity: measures.map_or(f64::NAN, |m| m.porosity),
                love_mean_stress_pa: measures.map_or(f64::NAN, |m| m.mean_stress_pa()),
                max_wall_error: wall_error(world),
                mechanical_coordination: measures.map_or(f64::NAN, |m| m.mechanical_coordination),
                size_m: size.into(),
            });
            cell.drive(world, BOTTOM, 0.0)?;
            cell.drive(world, TOP, r.strain_rate_per_s * size.z)?;
            cell.hold(world, &LATERAL, confining, control.servo_gain, max_speed)?;
            state.shearing = Some(Shearing::start(world, cell, breaks, r.sample_every_strain, r.max_axial_strain));
            Ok(())
        })??;
    }
    let duration = 1.2 * r.max_axial_strain / r.strain_rate_per_s;
    let load = StopCriteria { max_time_s: Some(duration), check_every: control.check_every, ..StopCriteria::default() };
    run.phase(
        "shear",
        &load,
        |live, rec, s| match s.shearing.as_mut() {
            Some(shearing) => shearing.observe(live, rec.breaks().len()),
            None => Err(CliError::Message("triaxial: the loading began without its bookkeeping".into())),
        },
        |_, s| s.shearing.as_ref().map_or_else(String::new, Shearing::figure),
    )?;
    let breaks = run.recorder.breaks().len();
    let (world, state, phases) = run.finish()?;
    let points = state.shearing.map(|s| s.points).unwrap_or_default();
    run_folder::will_write(dir, &[shear::CURVE_FILE])?;
    shear::write_csv(&dir.join(shear::CURVE_FILE), &points)?;
    let figures = CurveFigures::of(&points, confining, r.critical_state_window);
    let test = TestSummary::new(
        confining,
        figures,
        state.consolidation,
        breaks,
        world.bond_count(),
        state.sample,
        phases,
        world.step_count(),
        r,
    );
    run_folder::write_summary(dir, &test)?;
    Ok((test, points))
}
