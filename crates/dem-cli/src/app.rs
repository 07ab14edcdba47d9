//! The `dem` program as a library: the same commands, with the laws one
//! registers. A crate with a law of its own gets the whole program, every
//! output, checkpoint and progress bar included, in a few lines:
//!
//! ```no_run
//! # use dem_contact::law::CohesiveFrictional as MyBond;
//! fn main() -> std::process::ExitCode {
//!     dem_cli::Dem::new().law::<MyBond>().main()
//! }
//! ```
//!
//! Scene files and case configs then choose it with `[law] kind = "…"`
//! (its `NamedLaw::KIND`).

use crate::cases::heap::HeapConfig;
use crate::cases::oedometer::OedometerConfig;
use crate::cases::repose::ReposeConfig;
use crate::cases::triaxial::TriaxialConfig;
use crate::cases::ucs::UcsConfig;
use crate::cases::{self, CaseArgs};
use crate::cli::{Cli, Command, RunArgs};
use crate::error::CliError;
use crate::laws::{LawChoice, Laws, DEFAULT_KIND};
use crate::ranks;
use crate::report::{self, Report};
use crate::scene;
use clap::{CommandFactory, FromArgMatches};
use dem_contact::law::NamedLaw;
use std::process::ExitCode;

/// The `dem` program with a set of laws.
#[derive(Clone, Default)]
pub struct Dem {
    laws: Laws,
    name: Option<&'static str>,
}

impl Dem {
    /// The program with the built-in laws ([`Laws::builtin`]).
    pub fn new() -> Self {
        Dem { laws: Laws::builtin(), name: None }
    }

    /// Names the program `name` in its help and usage lines (default `dem`).
    pub fn name(self, name: &'static str) -> Self {
        Dem { name: Some(name), ..self }
    }

    /// The command line the program parses: its subcommands, under its name.
    pub fn command(&self) -> clap::Command {
        let command = Cli::command();
        match self.name {
            Some(name) => command.name(name).bin_name(name),
            None => command,
        }
    }

    /// Adds law `L` (it replaces a built-in law of the same kind).
    pub fn law<L: NamedLaw>(self) -> Self {
        Dem { laws: self.laws.with::<L>(), ..self }
    }

    /// The laws runs can name.
    pub fn laws(&self) -> &Laws {
        &self.laws
    }

    /// Parses the process's arguments, runs the command and gives the exit
    /// code: 0 on success (also when stopped on request), 2 for an error,
    /// 3 when a run blew up.
    pub fn main(&self) -> ExitCode {
        let cli = Cli::from_arg_matches(&self.command().get_matches()).unwrap_or_else(|e| e.exit());
        #[cfg(feature = "mpi")]
        if let Err(e) = crate::mpi_comm::install() {
            eprintln!("error: MPI: {e}");
            return ExitCode::from(2);
        }
        let result = self.execute(cli.command);
        let code = match &result {
            Ok(()) | Err(CliError::Interrupted(_)) => 0,
            Err(CliError::BlowUp(_)) => 3,
            Err(CliError::Released(code)) => *code,
            Err(_) => 2,
        };
        // On several ranks, rank 0 reports; the others only what went wrong
        // in their own part (and then every rank is ended at once).
        let reports = !ranks::is_follower() || matches!(result, Err(CliError::Ranks(_)));
        match &result {
            Err(e @ CliError::Interrupted(_)) if reports => eprintln!("{e}"),
            Err(CliError::Released(_)) | Ok(()) | Err(CliError::Interrupted(_)) => {}
            Err(e) if reports => eprintln!("error: {e}"),
            Err(_) => {}
        }
        if matches!(result, Err(CliError::Ranks(_))) {
            ranks::abort(code as i32);
        }
        ranks::release_followers(code);
        #[cfg(feature = "mpi")]
        crate::mpi_comm::finish();
        ExitCode::from(code)
    }

    /// Runs one command.
    pub fn execute(&self, command: Command) -> Result<(), CliError> {
        let laws = &self.laws;
        if ranks::transport().is_some() && !runs_on_ranks(&command) {
            return Err(CliError::Message(
                "only `dem run`, `dem bench`, `dem pack` and the cases `repose`, `heap`, `ucs`, `triaxial` and `oedometer` run on \
                 several ranks so far: start this command without mpirun (or with one rank)"
                    .into(),
            ));
        }
        match command {
            Command::Run(args) => self.run_scene(&args),
            Command::Pack(args) => crate::pack::run(&args).map_err(CliError::Message),
            Command::Repose(args) => run_case(&args, |a| laws.run_repose(a, ReposeConfig::of_args(a)?)),
            Command::Heap { triad_fractions: Some(fractions), common, .. } => {
                run_case(&common, |a| cases::heap_sweep::run(laws, a, &fractions))
            }
            Command::Heap { triad_fraction, common, .. } => {
                run_case(&common, |a| laws.run_heap(a, HeapConfig::of_args(a, triad_fraction)?))
            }
            Command::Ucs { case, cementation_degree, real_sizes, common } => {
                run_case(&common, |a| laws.run_ucs(a, UcsConfig::of_args(a, case, cementation_degree, real_sizes)?))
            }
            Command::Triaxial { confining, cemented, common } => {
                run_case(&common, |a| laws.run_triaxial(a, TriaxialConfig::of_args(a, cemented, confining.clone())?))
            }
            Command::Oedometer { cemented, common } => {
                run_case(&common, |a| laws.run_oedometer(a, OedometerConfig::of_args(a, cemented)?))
            }
            Command::Calibrate(args) => {
                let summary = crate::calibrate::run(laws, &args)?;
                report::print(&summary, args.json)
            }
            Command::Bench(args) => run_bench(&args),
            Command::Config { case, law } => self.print_config(&case, law.as_deref()),
            Command::Laws => {
                println!("{}", laws.kinds().join("\n"));
                Ok(())
            }
            #[cfg(feature = "mpi")]
            Command::MpiSelftest(args) => crate::mpi_selftest::run(&args),
        }
    }

    fn run_scene(&self, args: &RunArgs) -> Result<(), CliError> {
        let scene = scene::load_scene(&args.scene, &self.laws)?;
        let threads = args.threads.or(scene.simulation.threads);
        let summary = with_threads(threads, || self.laws.run_scene(&scene, args))??;
        report::print(&summary, args.json)?;
        if !args.json {
            println!("results in {}", args.out.display());
        }
        Ok(())
    }
}

/// True for the commands that run on several ranks.
fn runs_on_ranks(command: &Command) -> bool {
    #[cfg(feature = "mpi")]
    if matches!(command, Command::MpiSelftest(_)) {
        return true;
    }
    matches!(
        command,
        Command::Run(_)
            | Command::Bench(_)
            | Command::Pack(_)
            | Command::Repose(_)
            | Command::Heap { .. }
            | Command::Ucs { .. }
            | Command::Triaxial { .. }
            | Command::Oedometer { .. }
    )
}

/// Runs `f` on a pool of `threads` workers (all cores when `None`).
fn with_threads<T: Send>(threads: Option<usize>, f: impl FnOnce() -> T + Send) -> Result<T, CliError> {
    let mut builder = rayon::ThreadPoolBuilder::new();
    if let Some(n) = threads {
        if n == 0 {
            return Err(CliError::Message("--threads = 0: must be at least 1".into()));
        }
        builder = builder.num_threads(n);
    }
    let pool = builder.build().map_err(|e| CliError::Message(format!("cannot start worker threads: {e}")))?;
    Ok(pool.install(f))
}

fn run_case<S: Report + Send>(
    args: &CaseArgs,
    case: impl FnOnce(&CaseArgs) -> Result<S, CliError> + Send,
) -> Result<(), CliError> {
    let summary = with_threads(args.threads, || case(args))??;
    report::print(&summary, args.json)?;
    Ok(())
}

fn run_bench(args: &crate::bench::BenchArgs) -> Result<(), CliError> {
    let report = with_threads(Some(args.threads), || crate::bench::run(args))??;
    let line = serde_json::to_string(&report).map_err(|e| CliError::Message(e.to_string()))?;
    println!("{line}");
    Ok(())
}

/// Prints a case's whole default config, the default law's table written out.
impl Dem {
    /// Prints the default config of `case`, with the defaults of law `kind`
    /// (default: the default law) as its `[law]` table.
    fn print_config(&self, case: &str, kind: Option<&str>) -> Result<(), CliError> {
        let kind = kind.unwrap_or(DEFAULT_KIND);
        let choice = LawChoice { kind: kind.to_string(), ..LawChoice::default() };
        let entry = self.laws.find(&choice).map_err(|e| CliError::Message(format!("dem config --law: {e}")))?;
        let law = entry.default_choice().map_err(|e| CliError::Message(format!("dem config --law {kind}: {e}")))?;
        print_case_config(case, law)
    }
}

/// Prints the default config of `case` with `law` as its `[law]` table.
fn print_case_config(case: &str, law: LawChoice) -> Result<(), CliError> {
    let text = cases::named::CaseName::parse(case, "dem config")?.default_config_toml(law)?;
    print!("{text}");
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_program_takes_the_name_it_is_given() {
        let usage = |dem: &Dem| dem.command().render_usage().to_string();
        assert!(usage(&Dem::new()).contains("dem <COMMAND>"), "{}", usage(&Dem::new()));
        let named = Dem::new().name("lab-dem").law::<dem_contact::law::CohesiveFrictional>();
        assert!(usage(&named).contains("lab-dem <COMMAND>"), "{}", usage(&named));
        assert_eq!(named.laws().kinds(), Dem::new().laws().kinds(), "adding a law keeps the name and the laws");
    }
}
