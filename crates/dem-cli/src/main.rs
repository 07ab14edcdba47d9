//! The `dem` command. See `dem --help` and the README.

use clap::Parser;
use dem_cli::cases::ucs::{UcsConfig, UcsPreset};
use dem_cli::cases::{self, CaseArgs};
use dem_cli::cli::{Cli, Command, RunArgs};
use dem_cli::error::CliError;
use dem_cli::report::{self, Report};
use dem_cli::{build, scene};
use std::process::ExitCode;

fn main() -> ExitCode {
    let cli = Cli::parse();
    let result = match cli.command {
        Command::Run(args) => run_scene(&args),
        Command::Pack(args) => dem_cli::pack::run(&args).map_err(CliError::Message),
        Command::Repose(args) => run_case(&args, cases::repose::run),
        Command::Heap { triad_fraction, common } => run_case(&common, |a| cases::heap::run(a, triad_fraction)),
        Command::Ucs { case, common } => run_case(&common, |a| cases::ucs::run(a, case)),
        Command::Bench(args) => run_bench(&args),
        Command::Config { case } => print_config(&case),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e @ CliError::Interrupted(_)) => {
            eprintln!("{e}");
            ExitCode::SUCCESS
        }
        Err(e @ CliError::BlowUp(_)) => {
            eprintln!("error: {e}");
            ExitCode::from(3)
        }
        Err(e) => {
            eprintln!("error: {e}");
            ExitCode::from(2)
        }
    }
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

fn run_scene(args: &RunArgs) -> Result<(), CliError> {
    let scene = scene::load_scene(&args.scene)?;
    let threads = args.threads.or(scene.simulation.threads);
    let summary = with_threads(threads, || build::run(&scene, args))??;
    if summary.interrupted {
        eprintln!("stopped on request; the run continues with --resume from {}", args.out.display());
        return Ok(());
    }
    report::print(&summary, args.json)?;
    if !args.json {
        println!("results in {}", args.out.display());
    }
    Ok(())
}

fn run_case<S: Report + Send>(
    args: &CaseArgs,
    case: impl FnOnce(&CaseArgs) -> Result<S, CliError> + Send,
) -> Result<(), CliError> {
    let summary = with_threads(args.threads, || case(args))??;
    report::print(&summary, args.json)?;
    Ok(())
}

fn run_bench(args: &dem_cli::bench::BenchArgs) -> Result<(), CliError> {
    let report = with_threads(Some(args.threads), || dem_cli::bench::run(args))??;
    let line = serde_json::to_string(&report).map_err(|e| CliError::Message(e.to_string()))?;
    println!("{line}");
    Ok(())
}

fn print_config(case: &str) -> Result<(), CliError> {
    let text = match case {
        "repose" => cases::config::to_toml(&cases::repose::ReposeConfig::default())?,
        "heap" => cases::config::to_toml(&cases::heap::HeapConfig::default())?,
        "ucs-jawad" => cases::config::to_toml(&UcsConfig::preset(UcsPreset::Jawad))?,
        "ucs-porter" => cases::config::to_toml(&UcsConfig::preset(UcsPreset::Porter))?,
        "ucs-porter-swapped" => cases::config::to_toml(&UcsConfig::preset(UcsPreset::PorterSwapped))?,
        other => {
            return Err(CliError::Message(format!(
                "dem config {other}: unknown case (known: repose, heap, ucs-jawad, ucs-porter, ucs-porter-swapped)"
            )))
        }
    };
    print!("{text}");
    Ok(())
}
