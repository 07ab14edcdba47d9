//! Issue 13, item 9: what a finished run prints. A few lines of headline
//! figures on stdout, or with `--json` the whole summary, exactly as
//! `summary.json` holds it; warnings go to stderr.

mod common;

use serde_json::Value;
use std::path::{Path, PathBuf};
use std::process::Command;

fn head_on() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../../examples/head_on/scene.toml")
}

fn scratch(name: &str) -> PathBuf {
    common::fresh_path("dem-terminal", name)
}

fn run(out: &Path, extra: &[&str]) -> (String, String) {
    let o = Command::new(env!("CARGO_BIN_EXE_dem"))
        .args(["run", head_on().to_str().unwrap(), "--out", out.to_str().unwrap(), "--quiet"])
        .args(extra)
        .output()
        .expect("dem runs");
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    (String::from_utf8(o.stdout).unwrap(), String::from_utf8(o.stderr).unwrap())
}

#[test]
fn a_run_prints_its_headline_and_with_json_its_summary() {
    let out = scratch("plain");
    let (stdout, stderr) = run(&out, &[]);
    let lines: Vec<&str> = stdout.lines().collect();
    assert_eq!(lines.len(), 4, "{stdout}");
    assert!(lines[0].starts_with("stopped on duration at t = 2.000000e-3 s after 20 000 steps"), "{stdout}");
    assert!(lines[1].starts_with("2 particles"), "{stdout}");
    assert_eq!(lines[3], format!("results in {}", out.display()));
    assert!(stderr.is_empty(), "no warnings expected: {stderr}");

    let out = scratch("json");
    let (stdout, _) = run(&out, &["--json"]);
    let printed: Value = serde_json::from_str(&stdout).expect("stdout is the summary as JSON");
    let saved: Value = serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    assert_eq!(printed, saved);
    assert_eq!(saved["warnings"], serde_json::json!([]));
}
