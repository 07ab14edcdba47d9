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
    /// Make a packing: sizes, a cloud, densification or deposition (docs/packing.md).
    Pack(crate::pack::PackArgs),
    /// Case 1: angle of repose of 2000 glass beads (paper section 4.1).
    Repose(crate::cases::CaseArgs),
    /// Case 2: heap of 5000 spheres, a fraction of them clumped as triads (paper section 4.2).
    Heap {
        /// Fraction of the spheres in triads, in [0, 1] (default: the config's, 1).
        #[arg(long, allow_negative_numbers = true)]
        triad_fraction: Option<f64>,
        /// Run one heap per fraction, comma-separated, each in OUT/triad-fraction-F/, and plot H, the
        /// cone angle and n against f (OUT/triad_sweep.csv, triad_sweep.png).
        #[arg(
            long,
            value_delimiter = ',',
            allow_negative_numbers = true,
            value_name = "F",
            conflicts_with = "triad_fraction"
        )]
        triad_fractions: Option<Vec<f64>>,
        /// Common case options.
        #[command(flatten)]
        common: crate::cases::CaseArgs,
    },
    /// Case 3: unconfined compression of a cemented cylinder (paper section 4.3).
    Ucs {
        /// Which sample: jawad (Table 2), porter (Table 3 as printed) or porter-swapped.
        #[arg(long, value_enum, default_value = "jawad")]
        case: crate::cases::ucs::UcsPreset,
        /// Degree of cementation: the grains' mean calcite content, in [0, 1] (overrides the config's
        /// cementation.degree; needs a law that reads it, `[law] kind = "calcite_bond"`).
        #[arg(long, value_name = "D", allow_negative_numbers = true)]
        cementation_degree: Option<f64>,
        /// Keep the grains' own sizes (0.1 mm for jawad) and fill the sample at its porosity with as
        /// many as it takes, instead of scaling the sizes to `particles` grains (sets the config's
        /// `real_sizes`; about 1.0e8 grains for the whole jawad cylinder: give a config with a small
        /// `height_m` for a slice, and run on several ranks with `mpirun`).
        #[arg(long, conflicts_with = "particles")]
        real_sizes: bool,
        /// Common case options.
        #[command(flatten)]
        common: crate::cases::CaseArgs,
    },
    /// Drained triaxial compression of the Table 2 sand at one or more confining pressures, and its
    /// Mohr–Coulomb envelope (docs/validation.md).
    Triaxial {
        /// Confining pressures σ3, Pa, comma-separated (default: the config's, 50e3,100e3,200e3).
        #[arg(long, value_delimiter = ',', allow_negative_numbers = true, value_name = "PA")]
        confining: Option<Vec<f64>>,
        /// Cement the sample as `dem ucs` does (default: loose sand, unless the config has a `[cementation]` table).
        #[arg(long)]
        cemented: bool,
        /// Common case options.
        #[command(flatten)]
        common: crate::cases::CaseArgs,
    },
    /// Oedometric (K0) compression of the Table 2 sand, loaded and unloaded in steps (docs/validation.md).
    Oedometer {
        /// Cement the sample as `dem ucs` does (default: loose sand, unless the config has a `[cementation]` table).
        #[arg(long)]
        cemented: bool,
        /// Common case options.
        #[command(flatten)]
        common: crate::cases::CaseArgs,
    },
    /// Find config values that make a case reproduce measured figures, with their uncertainty
    /// (Bayesian optimisation over several seeds; docs/calibration.md).
    Calibrate(crate::calibrate::CalibrateArgs),
    /// Time the step loop on a settled bed of spheres and print one JSON line (docs/performance.md).
    Bench(crate::bench::BenchArgs),
    /// List the contact laws that `[law] kind` can name.
    Laws,
    /// Print the full default config of a case as TOML.
    Config {
        /// One of: repose, heap, ucs-jawad, ucs-porter, ucs-porter-swapped, triaxial, triaxial-cemented, oedometer, oedometer-cemented.
        case: String,
        /// The law whose default parameters fill the `[law]` table (see `dem laws`; default cohesive_frictional).
        #[arg(long, value_name = "KIND")]
        law: Option<String>,
    },
    /// Check the MPI transport under mpirun: every byte of exchanges and all-gathers, optionally the
    /// latency and bandwidth between ranks 0 and 1 (for CI, .ci/mpi.sh; feature `mpi`).
    #[cfg(feature = "mpi")]
    #[command(hide = true)]
    MpiSelftest(crate::mpi_selftest::MpiSelftestArgs),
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
    /// Continue the run saved in DIR/checkpoint.bin, writing into DIR.
    #[arg(long)]
    pub resume: bool,
    /// Replace the outputs of an earlier run in DIR: the files its manifest.json lists, and nothing else.
    #[arg(long, conflicts_with = "resume")]
    pub overwrite: bool,
    /// Stop after this many steps of this invocation, leaving a checkpoint (for testing resume).
    #[arg(long, hide = true)]
    pub stop_after_steps: Option<u64>,
    /// No progress bar.
    #[arg(long)]
    pub quiet: bool,
    /// Print the whole summary.json on stdout instead of the headline figures.
    #[arg(long)]
    pub json: bool,
}
