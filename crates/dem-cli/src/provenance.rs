//! Where a result came from, as every `summary.json` states it: the program
//! version and the git commit it was built from, the command line, the
//! seed, the threads, the input files and the copy of the effective scene
//! or config kept in the output folder.

use serde::Serialize;
use std::collections::BTreeMap;

/// Version of the `dem` program (the workspace version).
pub const PROGRAM_VERSION: &str = env!("CARGO_PKG_VERSION");

/// Git commit the program was built from (`unknown` outside a git checkout; see build.rs).
pub const GIT_COMMIT: &str = env!("DEM_GIT_COMMIT");

/// The provenance block of a summary.
#[derive(Clone, Debug, Default, Serialize)]
pub struct Provenance {
    /// Version of the `dem` program.
    pub program_version: &'static str,
    /// Git commit it was built from, or `unknown`.
    pub git_commit: &'static str,
    /// Command line of the invocation that ended the run (the last one, after `--resume`).
    pub command_line: Vec<String>,
    /// Random seed of the run.
    pub seed: u64,
    /// Worker threads.
    pub threads: usize,
    /// Files the run read, by role (`scene`, `particles_csv`, `config`).
    pub input_files: BTreeMap<&'static str, String>,
    /// The copy of the effective scene or config in the output folder.
    pub input_copy: &'static str,
}

impl Provenance {
    /// The provenance of the run going on in this process, on the current
    /// thread pool (call it inside the pool the run uses).
    pub fn of_this_run(seed: u64, input_files: BTreeMap<&'static str, String>, input_copy: &'static str) -> Self {
        Provenance {
            program_version: PROGRAM_VERSION,
            git_commit: GIT_COMMIT,
            command_line: std::env::args().collect(),
            seed,
            threads: rayon::current_num_threads(),
            input_files,
            input_copy,
        }
    }
}
