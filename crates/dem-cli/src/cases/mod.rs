//! The paper's three validation cases (`../shared/cases.md`): `dem repose`,
//! `dem heap`, `dem ucs`, and `dem config` to print their default configs.

pub mod box_sample;
pub mod cell;
pub mod config;
pub mod heap;
pub mod heap_sweep;
pub mod measure;
pub mod named;
pub mod oedometer;
pub mod on_ranks;
pub mod phase;
pub mod repose;
pub mod setup;
pub mod triaxial;
pub mod ucs;

use crate::budget;
use crate::error::CliError;
use clap::Args;
use std::path::PathBuf;

/// Options common to every case command.
#[derive(Debug, Args, Clone)]
pub struct CaseArgs {
    /// Config file (TOML); print the defaults with `dem config <case>`.
    #[arg(long)]
    pub config: Option<PathBuf>,
    /// Random seed (overrides the config's).
    #[arg(long, allow_negative_numbers = true)]
    pub seed: Option<u64>,
    /// Worker threads (default: all cores).
    #[arg(long, allow_negative_numbers = true)]
    pub threads: Option<usize>,
    /// Number of spheres (overrides the config's; the geometry is scaled to keep the case's shape).
    #[arg(long, allow_negative_numbers = true)]
    pub particles: Option<usize>,
    /// Output directory (default `out/<case>`).
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// A small version for smoke tests (a few hundred grains, short caps).
    #[arg(long)]
    pub quick: bool,
    /// No progress bar.
    #[arg(long)]
    pub quiet: bool,
    /// Print the whole summary.json on stdout instead of the headline figures.
    #[arg(long)]
    pub json: bool,
    /// Save `checkpoint.bin` in the output directory every S simulated seconds.
    #[arg(long, value_name = "S")]
    pub checkpoint_every: Option<f64>,
    /// Continue the run saved in the output directory's `checkpoint.bin`.
    #[arg(long)]
    pub resume: bool,
    /// Replace the outputs of an earlier run in the output directory: the files its manifest.json lists, and nothing else.
    #[arg(long, conflicts_with = "resume")]
    pub overwrite: bool,
    /// Stop (leaving a checkpoint) after this many steps of this invocation (to test resuming).
    #[arg(long, hide = true)]
    pub stop_after_steps: Option<u64>,
}

impl CaseArgs {
    /// The output directory: `--out`, else `out/<case>`.
    pub fn out_dir(&self, case: &str) -> PathBuf {
        self.out.clone().unwrap_or_else(|| PathBuf::from("out").join(case))
    }

    /// Where the number of spheres came from, for messages: `--particles`,
    /// else the config file's `particles` key (or the default's).
    pub fn particles_source(&self) -> String {
        match (&self.particles, &self.config) {
            (Some(_), _) => "--particles".into(),
            (None, Some(path)) => format!("{}: particles", path.display()),
            (None, None) => "particles".into(),
        }
    }
}

/// A case's number of spheres (`source` names where it came from, as
/// [`CaseArgs::particles_source`] does): refuses fewer than `min` (`why` says what
/// goes wrong then) and more than fit in memory at `bytes_per_sphere`,
/// held on several ranks as `holding` says ([`crate::budget`]), before
/// anything is allocated.
pub fn check_particle_count(
    source: &str,
    case: &str,
    count: usize,
    min: usize,
    why: &str,
    bytes_per_sphere: f64,
    holding: budget::Holding,
) -> Result<(), CliError> {
    if count < min {
        return Err(CliError::Message(format!(
            "{source} = {count}: the {case} case needs at least {min} spheres ({why})"
        )));
    }
    let what = format!("the {case} case");
    let need = budget::Need { flag: source, count: count as u64, bytes_per_sphere, what: &what };
    budget::check_held(&need, holding).map_err(CliError::Message)
}

/// How a case holds its spheres on several ranks when rank 0 builds the
/// whole world.
pub const WHOLE: budget::Holding = budget::Holding::WholeOnRankZero;

/// Refuses a config whose own `particles` is 0 when `--particles` rescales
/// the geometry from it.
pub fn check_base_count(args: &CaseArgs, base: usize) -> Result<(), CliError> {
    if base == 0 {
        let file = args.config.as_ref().map_or("config".into(), |p| p.display().to_string());
        return Err(CliError::Message(format!(
            "{file}: particles = 0: must be at least 1 (the geometry is scaled from it to --particles)"
        )));
    }
    Ok(())
}
