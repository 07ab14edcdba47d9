//! The whole `dem` program (run, repose, heap, ucs, config, laws, ...) with
//! one more law: scene files and case configs choose it with
//! `[law] kind = "linear_bond"` and its table `[law.linear_bond]`.

fn main() -> std::process::ExitCode {
    dem_cli::Dem::new().law::<custom_law::LinearBond>().main()
}
