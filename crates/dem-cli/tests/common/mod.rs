//! Helpers shared by the integration tests of the `dem` binary. Each test
//! file is its own crate and uses only some of them.
#![allow(dead_code)]

use std::collections::HashMap;
use std::path::{Path, PathBuf};
use std::process::{Command, Output};

/// The repository's `examples/` folder.
pub fn examples() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../../examples")
}

/// A path in the temporary folder, unique to this test process, `prefix`
/// (one per test file, as they run side by side) and `name`, with nothing
/// there: for a folder the program is to create.
pub fn fresh_path(prefix: &str, name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("{prefix}-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    dir
}

/// [`fresh_path`], created empty: a folder for the test's own files.
pub fn scratch_dir(prefix: &str, name: &str) -> PathBuf {
    let dir = fresh_path(prefix, name);
    std::fs::create_dir_all(&dir).expect("temp dir");
    dir
}

/// Runs `dem args --quiet`.
pub fn dem_quiet(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_dem")).args(args).arg("--quiet").output().expect("dem runs")
}

/// The rows of the CSV file at `path` (a header, then numbers), each by column name.
pub fn csv_rows(path: &Path) -> Vec<HashMap<String, f64>> {
    let text = std::fs::read_to_string(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    let mut lines = text.lines();
    let header: Vec<String> = lines.next().unwrap().split(',').map(String::from).collect();
    lines.map(|l| header.iter().cloned().zip(l.split(',').map(|v| v.parse::<f64>().unwrap())).collect()).collect()
}

/// The last row of `series.csv` in the output folder `out`, by column name.
pub fn last_series_row(out: &Path) -> HashMap<String, f64> {
    csv_rows(&out.join("series.csv")).pop().expect("series.csv has rows")
}

/// Every figure that `dem calibrate` may aim at for `case` (by the names of
/// `dem config`) is a number in the case's `summary`.
pub fn assert_calibration_targets(summary: &serde_json::Value, case: &str) {
    let case = dem_cli::cases::named::CaseName::parse(case, "test").unwrap();
    for key in case.targets() {
        let value = key.split('.').fold(summary, |v, part| &v[part]);
        assert!(value.is_number(), "{}: calibration target {key} is {value} in summary.json", case.name());
    }
}
