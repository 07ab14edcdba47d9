//! What a case adds to the one run loop ([`crate::run_loop`]): its config
//! as the run's input (copied beside the outputs as `effective_config.toml`,
//! fingerprinted into its checkpoints) and its command-line options.

use super::CaseArgs;
use crate::error::CliError;
use crate::provenance::Provenance;
use crate::run_folder;
use crate::run_loop::{self, RunContext};
use serde::Serialize;
use std::path::Path;

pub use crate::run_loop::{no_condition, unbalanced_force, PhaseLog};

/// Name of the copy of the case's config in the output folder.
pub const CONFIG_COPY: &str = "effective_config.toml";

/// What the run of a case needs of its config besides its contents.
pub trait CaseConfig: Serialize {
    /// The seed of the case's random choices.
    fn seed(&self) -> u64;
}

/// The context of a case's run in `out`: `config` is its input, `args` its options.
pub fn context(config: &impl CaseConfig, args: &CaseArgs, out: &Path) -> Result<RunContext, CliError> {
    let json = serde_json::to_vec(config).map_err(|e| CliError::Message(e.to_string()))?;
    Ok(RunContext {
        out: out.to_path_buf(),
        input_copy_name: CONFIG_COPY,
        input_copy: super::config::to_toml(config)?.into_bytes(),
        input_digest: run_loop::digest(&json),
        provenance: provenance(args, config.seed()),
        checkpoint_every_s: run_loop::checkpoint_every(args.checkpoint_every)?,
        stop_after_steps: args.stop_after_steps,
        quiet: args.quiet,
    })
}

/// Claims the case's output folder `out` for a new run, before the case
/// writes anything there (see [`run_folder::claim`]); with `--resume`,
/// [`run_loop::Run::resume`] reopens it instead.
pub fn claim_folder(args: &CaseArgs, out: &Path) -> Result<(), CliError> {
    run_loop::checkpoint_every(args.checkpoint_every)?;
    if args.resume {
        Ok(())
    } else {
        run_folder::claim(out, args.overwrite)
    }
}

/// The provenance of a case run with seed `seed`; its config file, if any, is its input.
pub fn provenance(args: &CaseArgs, seed: u64) -> Provenance {
    let inputs = args.config.iter().map(|c| ("config", c.display().to_string())).collect();
    Provenance::of_this_run(seed, inputs, CONFIG_COPY)
}
