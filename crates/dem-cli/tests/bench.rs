//! `dem bench` on a small bed: the JSON line, a bed that carries its weight,
//! the same contacts on 1 and 2 threads, and clear errors.

use serde_json::Value;
use std::process::Command;

fn dem(args: &[&str]) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_dem")).arg("bench").args(args).arg("--quiet").output().expect("dem runs")
}

fn report(args: &[&str]) -> Value {
    let o = dem(args);
    assert!(o.status.success(), "dem bench {args:?} failed: {}", String::from_utf8_lossy(&o.stderr));
    let text = String::from_utf8(o.stdout).expect("utf-8");
    assert_eq!(text.lines().count(), 1, "one JSON line expected, got {text}");
    serde_json::from_str(&text).expect("the line is JSON")
}

fn number(v: &Value, key: &str) -> f64 {
    v[key].as_f64().unwrap_or_else(|| panic!("{key} missing or not a number in {v}"))
}

#[test]
fn times_a_settled_bed_and_reports_every_field() {
    let dir = std::env::temp_dir().join(format!("dem-bench-test-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let bed = dir.join("bed.csv");
    let bed = bed.to_str().unwrap();
    let first = report(&["--particles", "300", "--steps", "50", "--bed-out", bed]);
    for key in ["particle_steps_per_s", "us_per_particle_step", "wall_time_s", "dt_s", "settle_unbalanced_force"] {
        assert!(number(&first, key) > 0.0, "{key} in {first}");
    }
    assert_eq!(first["particles"], 300);
    assert_eq!(first["steps"], 50);
    assert_eq!(first["threads"], 1);
    let shares = &first["stage_shares"];
    let total: f64 = ["broad_phase", "contacts", "integration", "other"].iter().map(|k| number(shares, k)).sum();
    assert!((total - 1.0).abs() < 1e-9, "stage shares sum to {total}");
    // A settled bed of 1 mm spheres rests on many contacts (a loose random
    // packing has a coordination number of about 4, i.e. 2 contacts per sphere).
    assert!(number(&first, "contacts") > 300.0, "contacts {}", first["contacts"]);
    assert!(number(&first, "peak_rss_bytes") > 0.0 || !cfg!(target_os = "linux"));

    // The same bed from the file: identical contacts on 1 and 2 threads.
    let one = report(&["--particles", "300", "--steps", "50", "--bed", bed, "--threads", "1"]);
    let two = report(&["--particles", "300", "--steps", "50", "--bed", bed, "--threads", "2"]);
    for key in ["contacts", "wall_contacts", "candidate_pairs", "rebuilds", "settle_unbalanced_force"] {
        assert_eq!(one[key], two[key], "{key}: 1 thread {} vs 2 threads {}", one[key], two[key]);
    }
    assert_eq!(two["threads"], 2);

    // The same bed copied 2 × 2 and settled again as one.
    let wide = report(&["--particles", "1200", "--replicate", "2", "--steps", "20", "--copy-bed", bed]);
    assert_eq!(wide["particles"], 1200);
    assert!(number(&wide, "settle_steps") > 0.0, "the copies settle again: {wide}");
    assert!(number(&wide, "contacts") > 1200.0, "the copies rest on their contacts: {wide}");
    let o = dem(&["--particles", "1000", "--replicate", "2", "--copy-bed", bed]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(!o.status.success() && err.contains("300 spheres, expected 250"), "{err}");
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn bad_arguments_give_clear_errors() {
    let o = dem(&["--particles", "301", "--replicate", "2"]);
    assert!(!o.status.success());
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(err.contains("--replicate = 2") && err.contains("multiple of its square"), "{err}");

    let o = dem(&["--particles", "10", "--bed", "/nonexistent/bed.csv"]);
    assert!(!o.status.success());
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(err.contains("/nonexistent/bed.csv") && err.contains("cannot read"), "{err}");
}
