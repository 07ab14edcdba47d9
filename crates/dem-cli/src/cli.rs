//! Command-line interface of the `dem` binary.

use clap::{Args, Parser, Subcommand};
use std::path::PathBuf;

/// DEM simulations of granular materials from loose to cemented (MICP).
#[derive(Debug, Parser)]
#[command(name = "dem", version, about, long_about = None)]
pub struct Cli {
    /// What to do.
    #[command(subcommand)]
    pub command: Command,
}

/// The subcommands.
#[derive(Debug, Subcommand)]
pub enum Command {
    /// Run a scene file (see docs/scene.md).
    Run(RunArgs),
}

/// Arguments of `dem run`.
#[derive(Debug, Args)]
pub struct RunArgs {
    /// The scene file (TOML).
    pub scene: PathBuf,
    /// Output directory (created if missing).
    #[arg(long, default_value = "out/run")]
    pub out: PathBuf,
    /// Worker threads (default: the scene's `simulation.threads`, else all cores).
    #[arg(long)]
    pub threads: Option<usize>,
    /// Save a checkpoint every this many simulated seconds (DIR/checkpoint.bin).
    #[arg(long, value_name = "SECONDS")]
    pub checkpoint_every: Option<f64>,
    /// Continue the run saved in DIR/checkpoint.bin.
    #[arg(long)]
    pub resume: bool,
    /// Stop after this many steps of this invocation, leaving a checkpoint (for testing resume).
    #[arg(long, hide = true)]
    pub stop_after_steps: Option<u64>,
    /// No progress bar.
    #[arg(long)]
    pub quiet: bool,
}
