//! The `dem` command. See `dem --help` and the README.

fn main() -> std::process::ExitCode {
    dem_cli::Dem::new().main()
}
