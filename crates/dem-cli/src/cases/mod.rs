//! The paper's three validation cases (`../shared/cases.md`): `dem repose`,
//! `dem heap`, `dem ucs`, and `dem config` to print their default configs.

pub mod config;
pub mod heap;
pub mod measure;
pub mod phase;
pub mod repose;
pub mod setup;
pub mod ucs;

use clap::Args;
use std::path::PathBuf;

/// Options common to every case command.
#[derive(Debug, Args, Clone)]
pub struct CaseArgs {
    /// Config file (TOML); print the defaults with `dem config <case>`.
    #[arg(long)]
    pub config: Option<PathBuf>,
    /// Random seed (overrides the config's).
    #[arg(long)]
    pub seed: Option<u64>,
    /// Worker threads (default: all cores).
    #[arg(long)]
    pub threads: Option<usize>,
    /// Number of spheres (overrides the config's; the geometry is scaled to keep the case's shape).
    #[arg(long)]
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
}
