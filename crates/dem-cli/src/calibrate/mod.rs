//! `dem calibrate CASE --target KEY=VALUE:TOL --param KEY=LOW:HIGH …`: finds
//! the config values that make a case reproduce measured figures, with
//! their uncertainty (issue 16, item 3).
//!
//! 1. Every option is checked against the case before any run
//!    ([`spec`]): a target the case does not write, a parameter its config
//!    lacks, an empty range and a tolerance ≤ 0 are refused, and the
//!    config is checked at both corners of the parameter box.
//! 2. A Latin hypercube of starting points is run, then batches of points
//!    that maximise the expected improvement of the misfit on Gaussian-process
//!    surrogates ([`surrogate`]). Each point is one evaluation: the case at
//!    every seed ([`evaluate`]), runs in parallel.
//! 3. The best evaluation, a posterior interval of each parameter, and,
//!    with `--check-seeds`, the best values run again on fresh seeds, go
//!    into `calibration.json`, with `history.csv` and `calibration.png`
//!    ([`output`]).
//!
//! `--resume` continues a calibration: its finished runs are read back, a
//! run with a checkpoint continues, and the next points, a function of the
//! evaluations before them, come out the same.

pub mod evaluate;
pub mod output;
pub mod spec;
pub mod surrogate;

use crate::cases::named::CaseName;
use crate::cases::CaseArgs;
use crate::error::CliError;
use crate::laws::Laws;
use crate::provenance::Provenance;
use crate::run_folder;
use clap::Args;
use evaluate::{Figure, Job, Runner};
use output::{Check, Evaluation, Interval};
use serde::{Deserialize, Serialize};
use spec::{Parameter, Target};
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::time::Instant;
use surrogate::{Aim, Point, Surrogate};

/// File recording what a calibration was started with, for `--resume`.
pub const PLAN_FILE: &str = "calibration_plan.json";
/// Folder of the fresh-seed check of the best values.
const CHECK_FOLDER: &str = "check";
/// Posterior quantiles of the reported interval.
const INTERVAL: [f64; 2] = [0.05, 0.95];

/// Arguments of `dem calibrate`.
#[derive(Debug, Args, Clone)]
pub struct CalibrateArgs {
    /// The case, by the names of `dem config` (repose, heap, ucs-jawad, …, triaxial, oedometer-cemented).
    pub case: String,
    /// A figure of the case's summary.json to reproduce: KEY=VALUE:TOL, e.g. angle_of_repose_deg=37:1 (repeatable).
    #[arg(long = "target", value_name = "KEY=VALUE:TOL", required = true, allow_hyphen_values = true)]
    pub targets: Vec<String>,
    /// A config key to vary and its range: KEY=LOW:HIGH, e.g. material.rolling_friction=0:0.1 (repeatable).
    #[arg(long = "param", value_name = "KEY=LOW:HIGH", required = true, allow_hyphen_values = true)]
    pub params: Vec<String>,
    /// Evaluations in all (each runs every seed).
    #[arg(long, default_value_t = 20)]
    pub evaluations: usize,
    /// Seeds per evaluation: the config's seed and the next ones.
    #[arg(long, default_value_t = 3)]
    pub seeds: usize,
    /// Points proposed together after the starting ones (their runs go in parallel).
    #[arg(long, default_value_t = 2)]
    pub batch: usize,
    /// Runs at a time (default: one per core; each run then gets the cores divided among them).
    #[arg(long)]
    pub jobs: Option<usize>,
    /// After the calibration, run the best values on this many fresh seeds and report the figures.
    #[arg(long, default_value_t = 0)]
    pub check_seeds: usize,
    /// Config file (TOML) of the case, whose keys every run keeps unless a --param sets them.
    #[arg(long)]
    pub config: Option<PathBuf>,
    /// First seed (default: the config's).
    #[arg(long)]
    pub seed: Option<u64>,
    /// Number of spheres of every run (overrides the config's).
    #[arg(long)]
    pub particles: Option<usize>,
    /// Runs the case's small version (`--quick`).
    #[arg(long)]
    pub quick: bool,
    /// Output directory (default `out/calibrate-<case>`).
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Each run saves a checkpoint every S simulated seconds.
    #[arg(long, value_name = "S")]
    pub checkpoint_every: Option<f64>,
    /// Continue the calibration in the output directory.
    #[arg(long)]
    pub resume: bool,
    /// Replace the outputs of an earlier calibration in the output directory.
    #[arg(long, conflicts_with = "resume")]
    pub overwrite: bool,
    /// No progress lines.
    #[arg(long)]
    pub quiet: bool,
    /// Print the whole calibration.json on stdout instead of the headline figures.
    #[arg(long)]
    pub json: bool,
    /// Each run stops (leaving a checkpoint) after this many steps (to test resuming).
    #[arg(long, hide = true)]
    pub stop_after_steps: Option<u64>,
}

/// What a calibration was started with: `--resume` refuses other options.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
struct Plan {
    case: String,
    targets: Vec<Target>,
    parameters: Vec<Parameter>,
    evaluations: usize,
    seeds: Vec<u64>,
    batch: usize,
    quick: bool,
    particles: Option<usize>,
    config: toml::Table,
}

/// Runs the calibration of `args` with the laws of `laws`.
pub fn run(laws: &Laws, args: &CalibrateArgs) -> Result<output::CalibrationSummary, CliError> {
    let started = Instant::now();
    let case = CaseName::parse(&args.case, "dem calibrate")?;
    let targets = args.targets.iter().map(|t| spec::parse_target(t)).collect::<Result<Vec<_>, _>>()?;
    let mut parameters = args.params.iter().map(|p| spec::parse_parameter(p)).collect::<Result<Vec<_>, _>>()?;
    for (flag, value) in [("--evaluations", args.evaluations), ("--seeds", args.seeds), ("--batch", args.batch)] {
        if value == 0 {
            return Err(CliError::Message(format!("{flag} = 0: must be at least 1")));
        }
    }
    let jobs = args.jobs.unwrap_or_else(cores);
    if jobs == 0 {
        return Err(CliError::Message("--jobs = 0: must be at least 1".into()));
    }
    let case_args = CaseArgs {
        config: args.config.clone(),
        seed: None,
        threads: None,
        particles: args.particles,
        out: None,
        quick: args.quick,
        quiet: true,
        json: false,
        checkpoint_every: args.checkpoint_every,
        resume: false,
        overwrite: args.overwrite,
        stop_after_steps: args.stop_after_steps,
    };
    let whole = case.config_table(&CaseArgs { quick: false, particles: None, ..case_args.clone() })?;
    let config_name = args.config.as_ref().map_or("the defaults".into(), |p| format!("config file {}", p.display()));
    // A key is the case's if its config is refused for no unknown field (a
    // value out of range is the corners' to refuse, below).
    let knows = |table: &toml::Table| match accepted(case, table, &case_args) {
        Ok(()) => true,
        Err(refused) => !refused.to_string().contains("unknown field"),
    };
    spec::check(case, &whole, &config_name, &targets, &mut parameters, knows)?;
    let base_config = user_config(args.config.as_deref())?;
    check_corners(case, &base_config, &parameters, &case_args)?;
    let first_seed = args.seed.or_else(|| whole.get("seed").and_then(|s| s.as_integer()).map(|s| s as u64));
    let first_seed = first_seed.unwrap_or(1);
    let seeds: Vec<u64> = (0..args.seeds as u64).map(|s| first_seed + s).collect();
    let check_seeds: Vec<u64> = (0..args.check_seeds as u64).map(|s| first_seed + args.seeds as u64 + s).collect();

    let out = args.out.clone().unwrap_or_else(|| PathBuf::from("out").join(format!("calibrate-{}", case.name())));
    let plan = Plan {
        case: case.name().into(),
        targets: targets.clone(),
        parameters: parameters.clone(),
        evaluations: args.evaluations,
        seeds: seeds.clone(),
        batch: args.batch,
        quick: args.quick,
        particles: args.particles,
        config: base_config.clone(),
    };
    open_folder(&out, &plan, args)?;

    let say = |line: &str| {
        if !args.quiet {
            eprintln!("{line}");
        }
    };
    let runner = Runner {
        laws,
        case,
        base_config: &base_config,
        parameters: &parameters,
        targets: &targets,
        case_args,
        out: &out,
        jobs,
        threads_per_run: (cores() / jobs).max(1),
        resume: args.resume,
    };
    let dims = parameters.len();
    let design = surrogate::latin_hypercube(args.evaluations.min(starting_points(dims)), dims, first_seed);
    let mut evaluations: Vec<Evaluation> = Vec::new();
    let mut batch_points = design;
    let mut batch = 0;
    let mut notes = Vec::new();
    loop {
        let jobs: Vec<Job> = batch_points
            .iter()
            .enumerate()
            .map(|(i, u)| Job {
                folder: format!("eval-{:02}", evaluations.len() + i + 1),
                values: parameters.iter().zip(u).map(|(p, &u)| p.value_at(u)).collect(),
            })
            .collect();
        let figures = runner.run(&jobs, &seeds, &say)?;
        for ((job, u), figures) in jobs.into_iter().zip(&batch_points).zip(figures) {
            let evaluation =
                Evaluation::new(evaluations.len() + 1, batch, u.clone(), job, &parameters, &targets, figures);
            say(&evaluation.progress_line(args.evaluations, &targets));
            evaluations.push(evaluation);
        }
        let left = args.evaluations - evaluations.len();
        if left == 0 {
            break;
        }
        batch += 1;
        let aims = aims(&targets, &evaluations, seeds.len());
        let points = surrogate_points(&evaluations);
        let count = left.min(args.batch);
        // The Gaussian-process crate asserts on what it cannot factor: a batch of random points then.
        let proposal = std::panic::catch_unwind(|| {
            Surrogate::fit(&points, &aims).map(|s| s.next_points(count, first_seed ^ ((batch as u64) << 32)))
        });
        batch_points = match proposal {
            Ok(Some(points)) => points,
            Ok(None) => surrogate::latin_hypercube(count, dims, first_seed + batch as u64),
            Err(_) => {
                notes.push(format!(
                    "batch {batch}: the surrogates could not be fitted; its points were drawn at random"
                ));
                surrogate::latin_hypercube(count, dims, first_seed + batch as u64)
            }
        };
    }

    let aims = aims(&targets, &evaluations, seeds.len());
    let best = evaluations
        .iter()
        .filter(|e| e.objective.is_some())
        .min_by(|a, b| a.objective.unwrap_or(f64::INFINITY).total_cmp(&b.objective.unwrap_or(f64::INFINITY)));
    let best = best.cloned().ok_or_else(|| {
        CliError::Message(format!(
            "dem calibrate: no evaluation measured every target; see the runs in {}",
            out.display()
        ))
    })?;
    let interval = std::panic::catch_unwind(|| {
        Surrogate::fit(&surrogate_points(&evaluations), &aims).map(|s| {
            let posterior = s.posterior(dims, first_seed.wrapping_add(0x9e37_79b9));
            Interval::of(&posterior, &parameters, INTERVAL)
        })
    });
    let interval = interval.unwrap_or_else(|_| {
        notes.push("the surrogates could not be fitted to every evaluation: no posterior interval".into());
        None
    });
    let check = if check_seeds.is_empty() {
        None
    } else {
        say(&format!("checking the best values (evaluation {}) on seeds {check_seeds:?}", best.index));
        let job = Job { folder: CHECK_FOLDER.into(), values: best.values() };
        let figures = runner.run(std::slice::from_ref(&job), &check_seeds, &say)?.remove(0);
        Some(Check::new(check_seeds, &targets, figures))
    };
    let summary = output::CalibrationSummary::new(output::Parts {
        case: case.name(),
        targets,
        parameters,
        seeds,
        best,
        interval,
        check,
        evaluations,
        notes,
        wall_time_s: started.elapsed().as_secs_f64(),
        provenance: Provenance::of_this_run(first_seed, inputs(args), PLAN_FILE),
    });
    summary.write(&out)?;
    Ok(summary)
}

/// The number of starting points for `dims` parameters.
fn starting_points(dims: usize) -> usize {
    (2 * dims + 2).max(4)
}

/// The cores of this machine.
fn cores() -> usize {
    std::thread::available_parallelism().map_or(1, |n| n.get())
}

/// The targets with the seed scatter of a mean over `seeds` seeds, pooled
/// over the evaluations so far.
fn aims(targets: &[Target], evaluations: &[Evaluation], seeds: usize) -> Vec<Aim> {
    targets
        .iter()
        .enumerate()
        .map(|(k, t)| {
            let variances: Vec<f64> = evaluations.iter().filter_map(|e| e.figures[k].std).map(|s| s * s).collect();
            let pooled =
                if variances.is_empty() { 0.0 } else { variances.iter().sum::<f64>() / variances.len() as f64 };
            Aim { value: t.value, tolerance: t.tolerance, mean_variance: pooled / seeds as f64 }
        })
        .collect()
}

fn surrogate_points(evaluations: &[Evaluation]) -> Vec<Point> {
    evaluations
        .iter()
        .map(|e| Point { u: e.unit.clone(), means: e.figures.iter().map(|f: &Figure| f.mean).collect() })
        .collect()
}

/// The keys of the user's config file (an empty table without one).
fn user_config(path: Option<&Path>) -> Result<toml::Table, CliError> {
    match path {
        Some(path) => Ok(crate::cases::config::read_table(path)?.1),
        None => Ok(toml::Table::new()),
    }
}

/// Checks the case's config at the lower and the upper ends of every range
/// (a range that crosses a key's limits is refused here, before any run).
fn check_corners(
    case: CaseName,
    base: &toml::Table,
    parameters: &[Parameter],
    case_args: &CaseArgs,
) -> Result<(), CliError> {
    for (corner, u) in [("lower", 0.0), ("upper", 1.0)] {
        let values: Vec<f64> = parameters.iter().map(|p| p.value_at(u)).collect();
        let table = spec::with_values(base, parameters, &values);
        if let Err(e) = accepted(case, &table, case_args) {
            let ends: Vec<String> = parameters.iter().map(|p| format!("{} = {}", p.key, p.value_at(u))).collect();
            let reason = e.to_string();
            let reason = reason.split_once(": ").map_or(reason.as_str(), |(_, r)| r);
            return Err(CliError::Message(format!(
                "--param: at the {corner} ends of the ranges ({}) the config is refused: {reason}",
                ends.join(", ")
            )));
        }
    }
    Ok(())
}

/// Whether `case` takes `table` as its config file (written to a temporary
/// file, read as `--config` is, then removed): the case's refusal if not.
fn accepted(case: CaseName, table: &toml::Table, case_args: &CaseArgs) -> Result<(), CliError> {
    let path = std::env::temp_dir().join(format!("dem-calibrate-{}-check.toml", std::process::id()));
    let text = toml::to_string(table).map_err(|e| CliError::Message(format!("config: {e}")))?;
    std::fs::write(&path, text).map_err(|e| CliError::Message(format!("{}: {e}", path.display())))?;
    let checked = case.config_table(&CaseArgs { config: Some(path.clone()), ..case_args.clone() });
    let _ = std::fs::remove_file(&path);
    checked.map(drop)
}

/// Claims `out` for a new calibration, or, with `--resume`, checks that it
/// holds one started with the same options.
fn open_folder(out: &Path, plan: &Plan, args: &CalibrateArgs) -> Result<(), CliError> {
    let path = out.join(PLAN_FILE);
    if args.resume {
        let text = std::fs::read_to_string(&path).map_err(|_| {
            CliError::Message(format!("{}: no calibration to resume here (no {PLAN_FILE})", out.display()))
        })?;
        let earlier: Plan = serde_json::from_str(&text)
            .map_err(|e| run_folder::cannot_resume(format!("{}: not a calibration plan: {e}", path.display())))?;
        if earlier != *plan {
            let differs = plan_difference(&earlier, plan);
            return Err(run_folder::cannot_resume(format!(
                "{}: the calibration there was started with other options ({differs})",
                out.display()
            )));
        }
        return Ok(());
    }
    if args.overwrite {
        remove_earlier_runs(out)?;
    }
    run_folder::claim(out, args.overwrite)?;
    run_folder::write_json(out, PLAN_FILE, plan)
}

/// Removes the runs of the evaluations of an earlier calibration in `out`
/// (its manifest lists each evaluation's `config.toml`; the runs beside it,
/// `seed-N/`, have manifests of their own), each as [`run_folder::claim`]
/// removes a run's files: only the files a manifest lists. The claim then
/// removes the configs and the folders left empty.
fn remove_earlier_runs(out: &Path) -> Result<(), CliError> {
    let Some(earlier) = dem_core::output::Manifest::read(out)? else { return Ok(()) };
    for config in earlier.files.iter().filter(|f| f.ends_with("/config.toml")) {
        let evaluation = out.join(config.trim_end_matches("/config.toml"));
        let Ok(runs) = std::fs::read_dir(&evaluation) else { continue };
        for run in runs.flatten().map(|entry| entry.path()).filter(|path| path.is_dir()) {
            if let Some(manifest) = dem_core::output::Manifest::read(&run)? {
                manifest.remove_listed(&run)?;
                // Only an empty folder goes: a user's files there are kept.
                let _ = std::fs::remove_dir(&run);
            }
        }
    }
    Ok(())
}

/// Which field of two plans differs, for the refusal to resume.
fn plan_difference(earlier: &Plan, now: &Plan) -> String {
    let fields = [
        ("the case", earlier.case != now.case),
        ("--target", earlier.targets != now.targets),
        ("--param", earlier.parameters != now.parameters),
        ("--evaluations", earlier.evaluations != now.evaluations),
        ("--seeds or --seed", earlier.seeds != now.seeds),
        ("--batch", earlier.batch != now.batch),
        ("--quick", earlier.quick != now.quick),
        ("--particles", earlier.particles != now.particles),
        ("the config file", earlier.config != now.config),
    ];
    let names: Vec<&str> = fields.iter().filter(|f| f.1).map(|f| f.0).collect();
    format!("{} differ", names.join(", "))
}

fn inputs(args: &CalibrateArgs) -> BTreeMap<&'static str, String> {
    args.config.iter().map(|c| ("config", c.display().to_string())).collect()
}
