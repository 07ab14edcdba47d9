//! `dem heap --triad-fractions` on quick heaps: one folder per fraction
//! with its usual outputs, a table whose rows are the folders' own
//! summary.json figures, a plot, a sweep that resumes (an interrupted heap
//! from its checkpoint, a finished one read back), and bad lists refused
//! before anything runs.

mod common;

use common::{csv_rows, dem_quiet, fresh_path};
use serde_json::Value;
use std::path::Path;

fn json(path: &Path) -> Value {
    let text = std::fs::read_to_string(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    serde_json::from_str(&text).unwrap()
}

/// Runs `dem heap --quick --out OUT extra`; panics with its stderr on failure.
fn sweep(out: &Path, extra: &[&str]) {
    let run = dem_quiet(&[&["heap", "--quick", "--out", out.to_str().unwrap()], extra].concat());
    assert!(run.status.success(), "{extra:?}: {}", String::from_utf8_lossy(&run.stderr));
}

/// A figure of a heap's summary.json; NaN when written as null.
fn figure(summary: &Value, key: &str) -> f64 {
    summary[key].as_f64().unwrap_or(f64::NAN)
}

fn same(a: f64, b: f64) -> bool {
    a == b || (a.is_nan() && b.is_nan())
}

#[test]
fn one_heap_per_fraction_and_a_table_of_their_summaries_also_when_resumed() {
    let out = fresh_path("dem-heap-sweep", "two");
    let fractions = ["--triad-fractions", "1,0"];
    // Stopped inside the first heap (f = 1), then resumed to the end.
    sweep(&out, &[&fractions[..], &["--stop-after-steps", "2000"]].concat());
    assert!(out.join("triad-fraction-1/checkpoint.bin").is_file(), "the first heap left no checkpoint");
    assert!(!out.join("triad-fraction-0").exists(), "the second heap started before the first ended");
    assert!(!out.join("summary.json").exists());
    sweep(&out, &[&fractions[..], &["--resume"]].concat());

    let rows = csv_rows(&out.join("triad_sweep.csv"));
    assert_eq!(rows.len(), 2, "one row per fraction");
    let columns = ["heap_height_m", "slope_angle_deg", "profile_exponent", "profile_r2", "particles", "clumps"];
    for (row, f) in rows.iter().zip(["0", "1"]) {
        let dir = out.join(format!("triad-fraction-{f}"));
        let heap = json(&dir.join("summary.json"));
        assert_eq!(row["triad_fraction"], f.parse::<f64>().unwrap(), "rows in increasing f");
        assert_eq!(row["triad_fraction"], figure(&heap, "triad_fraction"));
        for c in columns {
            assert!(same(row[c], figure(&heap, c)), "f = {f}, {c}: table {} against summary.json {}", row[c], heap[c]);
        }
        for file in ["profile.csv", "profile.png", "series.csv", "final_state.csv", "effective_config.toml"] {
            assert!(dir.join(file).is_file(), "{}/{file} missing", dir.display());
        }
        assert!(!dir.join("checkpoint.bin").exists());
    }
    assert_eq!(rows[0]["clumps"], 0.0, "f = 0 has no triads");
    assert!(rows[1]["clumps"] > 0.0 && rows[1]["clumps"] <= rows[1]["particles"] / 3.0);
    let png = std::fs::read(out.join("triad_sweep.png")).unwrap();
    assert!(png.starts_with(b"\x89PNG\r\n\x1a\n") && png.len() > 10_000, "triad_sweep.png");
    let summary = json(&out.join("summary.json"));
    assert_eq!(summary["triad_fractions"], serde_json::json!([1.0, 0.0]));
    assert_eq!(summary["heaps"].as_array().unwrap().len(), 2);
    assert_eq!(summary["trends"].as_array().unwrap().len(), 3);
    assert_eq!(summary["heaps"][0]["reused"], false, "f = 0 ran in the resumed invocation");

    // A finished sweep resumed again reads both heaps back and writes the same table.
    let table = std::fs::read(out.join("triad_sweep.csv")).unwrap();
    let steps = json(&out.join("triad-fraction-0/summary.json"))["steps"].clone();
    sweep(&out, &[&fractions[..], &["--resume"]].concat());
    assert_eq!(std::fs::read(out.join("triad_sweep.csv")).unwrap(), table);
    let again = json(&out.join("summary.json"));
    assert!(again["heaps"].as_array().unwrap().iter().all(|h| h["reused"] == true), "{}", again["heaps"]);
    assert_eq!(json(&out.join("triad-fraction-0/summary.json"))["steps"], steps, "a finished heap ran again");
}

#[test]
fn bad_lists_are_refused_before_anything_runs() {
    let refusal = |list: &str| {
        let out = fresh_path("dem-heap-sweep", "refused");
        let run = dem_quiet(&["heap", "--quick", "--out", out.to_str().unwrap(), "--triad-fractions", list]);
        assert!(!run.status.success(), "{list:?} was accepted");
        assert!(!out.exists(), "{list:?}: the output folder was made before the refusal");
        String::from_utf8_lossy(&run.stderr).to_string()
    };
    let e = refusal("0,1.5");
    assert!(e.contains("--triad-fractions: 1.5 (fraction 2 of the list) must be in [0, 1]"), "{e}");
    let e = refusal("-0.25");
    assert!(e.contains("-0.25 (fraction 1 of the list) must be in [0, 1]"), "{e}");
    let e = refusal("0.5,0,0.50");
    assert!(e.contains("--triad-fractions: 0.5 is given twice"), "{e}");
    let e = refusal("");
    assert!(e.contains("--triad-fractions"), "{e}");
    let out = fresh_path("dem-heap-sweep", "both");
    let run = dem_quiet(&["heap", "--out", out.to_str().unwrap(), "--triad-fraction", "1", "--triad-fractions", "0,1"]);
    assert!(!run.status.success() && String::from_utf8_lossy(&run.stderr).contains("cannot be used with"));
}
