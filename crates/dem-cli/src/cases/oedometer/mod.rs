//! `dem oedometer`: one-dimensional (K0) compression of the Table 2 sand,
//! loose or cemented, loaded and unloaded in steps (issue 15).
//!
//! The sample is the lab tests' box ([`crate::cases::box_sample`]). Its
//! four side walls and the bottom platen stay fixed, so it cannot strain
//! laterally; the top platen is servo-held at each vertical stress σ_v of
//! `steps_pa` in turn until the sample is at rest under it. At the end of
//! every step the case records σ_v (the platens' mean), σ_h (the side
//! walls' mean), K0 = σ_h/σ_v and the void ratio e = n/(1 − n) of the
//! grains inside the walls. The rigid box stands in for the lab's rigid
//! ring: its smooth walls carry no shear, so σ_h is the radial stress a
//! ring would measure.
//!
//! From the e–log10 σ_v curve: the compression index Cc = −de/dlog10 σ_v
//! on the loading steps from the second on (the first only seats the
//! platen), and the swelling index Cs on the unloading steps (a least-squares
//! line each, [`dem_analysis::fit_line`]).

pub mod config;

pub use config::OedometerConfig;

use super::box_sample::{pack_in_box, prepare, SampleInfo};
use super::cell::{Cell, BOTTOM, LATERAL, TOP};
use super::phase::{claim_folder, context, provenance, PhaseLog};
use super::setup::claim_and_pack;
use super::CaseArgs;
use crate::error::CliError;
use crate::provenance::Provenance;
use crate::report::{self, Report};
use crate::run_folder;
use crate::run_loop::Run;
use dem_analysis::plot::{plot_xy, PlotOptions, XySeries, XyStyle};
use dem_contact::law::NamedLaw;
use dem_core::{StopCriteria, World};
use serde::{Deserialize, Serialize};
use std::time::Instant;

/// The state at the end of one load step (a row of oedometer.csv).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct StepResult {
    /// Target vertical stress, Pa.
    pub target_pa: f64,
    /// True on a loading step (its target above the one before).
    pub loading: bool,
    /// Vertical stress, the mean of the two platens', Pa.
    pub sigma_v_pa: f64,
    /// Horizontal stress, the mean of the four side walls', Pa.
    pub sigma_h_pa: f64,
    /// K0 = σ_h/σ_v.
    pub k0: f64,
    /// Void ratio e = n/(1 − n) of the grains inside the walls.
    pub void_ratio: f64,
    /// Axial strain from the packed sample, 1 − H/H_packed.
    pub axial_strain: f64,
    /// Mechanical coordination number.
    pub mechanical_coordination: f64,
    /// Bonds broken so far.
    pub bonds_broken: usize,
}

/// The case's own state (saved in checkpoints).
#[derive(Serialize, Deserialize)]
struct OedometerState {
    cell: Cell,
    sample: SampleInfo,
    height0_m: f64,
    /// Void ratio of the packed sample, measured as the steps' are.
    void_ratio0: f64,
    checks_held: u32,
    steps: Vec<StepResult>,
}

/// `summary.json` of the oedometer case.
#[derive(Debug, Serialize)]
pub struct OedometerSummary {
    /// The contact law's kind.
    pub law: String,
    /// True when the sample was cemented.
    pub cemented: bool,
    /// Degree of cementation (the grains' mean calcite content), if given.
    pub cementation_degree: Option<f64>,
    /// K0 = σ_h/σ_v at the largest load, where the stresses locked in by
    /// the packing weigh least (the first steps' ratios reflect them).
    pub k0: f64,
    /// Δσ_h/Δσ_v between the last two loading steps (the normally
    /// consolidated K0, free of the locked-in stresses).
    pub k0_tangent: f64,
    /// Compression index Cc.
    pub compression_index: f64,
    /// Swelling index Cs (NaN without two unloading steps).
    pub swelling_index: f64,
    /// Void ratio of the packed sample before loading (of the grains whose
    /// centres are inside the walls, as the steps' void ratios).
    pub initial_void_ratio: f64,
    /// The load steps.
    pub steps: Vec<StepResult>,
    /// The sample.
    pub sample: SampleInfo,
    /// The phases (one per load step).
    pub phases: Vec<PhaseLog>,
    /// Steps of the time integration.
    pub time_steps: u64,
    /// Wall time, s.
    pub wall_time_s: f64,
    /// What to know before trusting the figures.
    pub warnings: Vec<String>,
    /// The config used.
    pub config: OedometerConfig,
    /// Where the result came from.
    pub provenance: Provenance,
}

/// Runs the case with `cfg` (from [`OedometerConfig::of_args`]) and `law`.
pub fn run_with<L: NamedLaw>(args: &CaseArgs, cfg: OedometerConfig, law: L) -> Result<OedometerSummary, CliError> {
    let started = Instant::now();
    let out = args.out_dir(if cfg.cementation.is_some() { "oedometer-cemented" } else { "oedometer" });
    // A new run packs on every rank, each growing its part, before the ranks
    // part ways; rank 0 gets the packing (so there, none means a resumed run).
    let setup = cfg.lab_setup();
    let packed = match args.resume {
        true => None,
        false => claim_and_pack(args, &out, |ranks, quiet| pack_in_box(&setup, ranks, quiet))?,
    };
    crate::ranks::part_ways::<L>()?;
    let mut run = if let Some(packed) = packed {
        let sample = prepare(law, &setup, &out, packed)?;
        let height0_m = sample.cell.size(&sample.world).z;
        let porosity0 = sample.cell.measures(&sample.world).map_or(f64::NAN, |m| m.porosity);
        let state = OedometerState {
            cell: sample.cell,
            sample: sample.info,
            height0_m,
            void_ratio0: void_ratio(porosity0),
            checks_held: 0,
            steps: Vec::new(),
        };
        let mut run = Run::start(sample.world, cfg.cell.recorder(&sample.cell), state, context(&cfg, args, &out)?)?;
        let cell = run.state.cell;
        for face in LATERAL.into_iter().chain([BOTTOM]) {
            cell.drive(run.world_mut()?, face, 0.0)?;
        }
        run
    } else {
        claim_folder(args, &out)?;
        Run::resume(context(&cfg, args, &out)?)?
    };
    let control = &cfg.cell;
    let cell = run.state.cell;
    let max_speed = control.max_speed_m_s(run.state.sample.mean_diameter_m, run.world()?.settings().dt_s);
    let criteria = StopCriteria { max_time_s: Some(cfg.step_max_time_s), ..StopCriteria::default() };
    for (k, &target) in cfg.steps_pa.iter().enumerate() {
        if run.begins_phase() {
            cell.hold(run.world_mut()?, &[TOP], target, control.servo_gain, max_speed)?;
            run.state.checks_held = 0;
        }
        let error = move |w: &World<L>| (cell.stresses(w)[TOP] / target - 1.0).abs();
        let name = format!("step-{}-{}kPa", k + 1, 1e-3 * target);
        run.phase(
            &name,
            &criteria,
            |live, _, s| {
                let error = error(live.clock_and_walls());
                control.held(live, error, &mut s.checks_held)
            },
            |w, _| format!("platen within {:.1} % of {:.0} kPa", 100.0 * error(w), 1e-3 * target),
        )?;
        if run.state.steps.len() == k {
            let loading = k == 0 || target > cfg.steps_pa[k - 1];
            let breaks = run.recorder.breaks().len();
            let result = run.read(|world, state| step_result(world, state, target, loading, breaks))?;
            run.state.steps.push(result);
        }
    }
    let (world, state, phases) = run.finish()?;
    summarise(&out, cfg, args, state, phases, world.step_count(), started)
}

/// The state at the end of a step toward `target_pa`.
fn step_result<L: NamedLaw>(
    world: &World<L>,
    state: &OedometerState,
    target_pa: f64,
    loading: bool,
    breaks: usize,
) -> StepResult {
    let (sigma_v, sigma_h) = state.cell.axial_and_lateral_stress_pa(world);
    let measures = state.cell.measures(world);
    let porosity = measures.map_or(f64::NAN, |m| m.porosity);
    StepResult {
        target_pa,
        loading,
        sigma_v_pa: sigma_v,
        sigma_h_pa: sigma_h,
        k0: sigma_h / sigma_v,
        void_ratio: void_ratio(porosity),
        axial_strain: 1.0 - state.cell.size(world).z / state.height0_m,
        mechanical_coordination: measures.map_or(f64::NAN, |m| m.mechanical_coordination),
        bonds_broken: breaks,
    }
}

/// The void ratio e = n/(1 − n) of porosity `n`.
fn void_ratio(n: f64) -> f64 {
    n / (1.0 - n)
}

/// −de/dlog10 σ_v of `steps`, least squares (NaN with fewer than two).
fn index_of(steps: &[StepResult]) -> f64 {
    let x: Vec<f64> = steps.iter().map(|s| s.sigma_v_pa.log10()).collect();
    let y: Vec<f64> = steps.iter().map(|s| s.void_ratio).collect();
    dem_analysis::fit_line(&x, &y).map_or(f64::NAN, |l| -l.slope)
}

fn summarise(
    out: &std::path::Path,
    cfg: OedometerConfig,
    args: &CaseArgs,
    state: OedometerState,
    phases: Vec<PhaseLog>,
    time_steps: u64,
    started: Instant,
) -> Result<OedometerSummary, CliError> {
    let steps = state.steps;
    // The virgin loading line: loading steps after the first, up to the largest load.
    let virgin: Vec<StepResult> = steps.iter().skip(1).take_while(|s| s.loading).copied().collect();
    let unloading: Vec<StepResult> = steps.iter().skip_while(|s| s.loading).copied().collect();
    let (k0, k0_tangent) = match virgin.as_slice() {
        [.., a, b] => (b.k0, (b.sigma_h_pa - a.sigma_h_pa) / (b.sigma_v_pa - a.sigma_v_pa)),
        [b] => (b.k0, f64::NAN),
        [] => (f64::NAN, f64::NAN),
    };
    let mut warnings = report::time_cap_warnings(&phases);
    if virgin.len() < 2 {
        warnings.push("fewer than two loading steps after the first: no compression index".into());
    }
    if unloading.len() < 2 {
        warnings.push("fewer than two unloading steps: no swelling index".into());
    }
    write_outputs(out, &steps)?;
    let summary = OedometerSummary {
        law: cfg.law.kind.clone(),
        cemented: cfg.cementation.is_some(),
        cementation_degree: cfg.cementation_degree(),
        k0,
        k0_tangent,
        compression_index: index_of(&virgin),
        swelling_index: index_of(&unloading),
        initial_void_ratio: state.void_ratio0,
        steps,
        sample: state.sample,
        phases,
        time_steps,
        wall_time_s: started.elapsed().as_secs_f64(),
        warnings,
        provenance: provenance(args, cfg.seed),
        config: cfg,
    };
    run_folder::write_summary(out, &summary)?;
    Ok(summary)
}

/// oedometer.csv and the e–log σ_v plot.
fn write_outputs(out: &std::path::Path, steps: &[StepResult]) -> Result<(), CliError> {
    run_folder::will_write(out, &["oedometer.csv", "void_ratio.png"])?;
    let header = [
        "target_pa",
        "loading",
        "sigma_v_pa",
        "sigma_h_pa",
        "k0",
        "void_ratio",
        "axial_strain",
        "mechanical_coordination",
        "bonds_broken",
    ];
    let rows = steps.iter().map(|s| {
        [
            s.target_pa,
            f64::from(u8::from(s.loading)),
            s.sigma_v_pa,
            s.sigma_h_pa,
            s.k0,
            s.void_ratio,
            s.axial_strain,
            s.mechanical_coordination,
            s.bonds_broken as f64,
        ]
    });
    dem_core::output::write_csv(&out.join("oedometer.csv"), &header, rows)?;
    let branch = |loading: bool| -> Vec<(f64, f64)> {
        steps.iter().filter(|s| s.loading == loading).map(|s| ((1e-3 * s.sigma_v_pa).log10(), s.void_ratio)).collect()
    };
    let (load, unload) = (branch(true), branch(false));
    let series = [
        XySeries { label: "loading", points: &load, style: XyStyle::LineAndDots },
        XySeries { label: "unloading", points: &unload, style: XyStyle::LineAndDots },
    ];
    let opts = PlotOptions {
        title: Some("Oedometric compression: void ratio against vertical stress".into()),
        ..PlotOptions::default()
    };
    plot_xy(out.join("void_ratio.png"), &series, "log10 of σ_v (kPa)", "void ratio e", &opts)
        .map_err(|e| CliError::Message(e.to_string()))
}

impl Report for OedometerSummary {
    fn headline(&self) -> Vec<String> {
        vec![
            format!(
                "K0 = {:.3} at the largest load ({:.3} tangent), compression index Cc = {:.4}, swelling index Cs = {:.4}",
                self.k0, self.k0_tangent, self.compression_index, self.swelling_index
            ),
            format!(
                "void ratio {:.4} packed, {:.4} at {:.0} kPa, {:.4} at the end",
                self.initial_void_ratio,
                self.steps.iter().rfind(|s| s.loading).map_or(f64::NAN, |s| s.void_ratio),
                self.steps.iter().map(|s| s.target_pa).fold(0.0, f64::max) * 1e-3,
                self.steps.last().map_or(f64::NAN, |s| s.void_ratio)
            ),
            format!(
                "{} grains{}; {} steps, {:.1} s of wall time",
                self.sample.packing.particles,
                if self.cemented { format!(", {} bonds", self.sample.bonds_initial) } else { String::new() },
                report::grouped(self.time_steps),
                self.wall_time_s
            ),
        ]
    }

    fn warnings(&self) -> &[String] {
        &self.warnings
    }
}
