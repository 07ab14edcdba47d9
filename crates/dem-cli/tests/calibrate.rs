//! `dem calibrate` on quick piles of case 1: its files agree with the runs
//! they come from, a calibration stopped in its runs and resumed (with
//! another number of parallel runs) ends with the same evaluations as one
//! run straight through, and bad options are refused before any run.

mod common;

use common::{csv_rows, dem_quiet, fresh_path};
use serde_json::Value;
use std::path::Path;

fn json(path: &Path) -> Value {
    let text = std::fs::read_to_string(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    serde_json::from_str(&text).unwrap()
}

/// `dem calibrate repose` on 300 beads, 5 evaluations of 2 seeds, into `out`.
fn calibrate(out: &Path, extra: &[&str]) -> std::process::Output {
    calibrate_to("angle_of_repose_deg=33:3", out, extra)
}

/// [`calibrate`] with the target `target`.
fn calibrate_to(target: &str, out: &Path, extra: &[&str]) -> std::process::Output {
    let args = [
        "calibrate",
        "repose",
        "--quick",
        "--particles",
        "300",
        "--target",
        target,
        "--param",
        "material.rolling_friction=0:0.1",
        "--evaluations",
        "5",
        "--seeds",
        "2",
        "--out",
        out.to_str().unwrap(),
    ];
    dem_quiet(&[&args[..], extra].concat())
}

#[test]
fn a_calibration_agrees_with_its_runs_and_resumes_to_the_same_evaluations() {
    let straight = fresh_path("dem-calibrate", "straight");
    let run = calibrate(&straight, &["--jobs", "2"]);
    assert!(run.status.success(), "{}", String::from_utf8_lossy(&run.stderr));
    let summary = json(&straight.join("calibration.json"));
    let evaluations = summary["evaluations"].as_array().unwrap();
    assert_eq!(evaluations.len(), 5);
    assert_eq!(summary["seeds"], serde_json::json!([1, 2]), "the config's seed and the next");
    let rows = csv_rows(&straight.join("history.csv"));
    assert_eq!(rows.len(), 5, "one history row per evaluation");
    for (e, row) in evaluations.iter().zip(&rows) {
        let value = e["parameters"]["material.rolling_friction"].as_f64().unwrap();
        assert!((0.0..=0.1).contains(&value), "inside the range: {value}");
        assert_eq!(row["material.rolling_friction"], value);
        // The figures are those of the runs' own summaries, and the row is their mean.
        let folder = straight.join(e["folder"].as_str().unwrap());
        let config = std::fs::read_to_string(folder.join("config.toml")).unwrap();
        assert!(config.contains(&format!("rolling_friction = {value}")), "{config}");
        let angles: Vec<f64> = [1, 2]
            .iter()
            .map(|s| json(&folder.join(format!("seed-{s}/summary.json")))["angle_of_repose_deg"].as_f64().unwrap())
            .collect();
        assert_eq!(e["figures"][0]["values"], serde_json::json!(angles));
        assert_eq!(row["angle_of_repose_deg_mean"], 0.5 * (angles[0] + angles[1]));
        let miss = (row["angle_of_repose_deg_mean"] - 33.0) / 3.0;
        assert!((row["objective"] - miss * miss).abs() < 1e-12, "the misfit is ((mean − target)/tol)²");
    }
    assert_eq!(evaluations[4]["batch"], 1, "four starting points for one parameter, then a proposal");
    // The best is the least misfit, and target_met says whether its mean is within the tolerance.
    let best = summary["best_evaluation"].as_u64().unwrap() as usize;
    let least = rows.iter().map(|r| r["objective"]).fold(f64::INFINITY, f64::min);
    assert_eq!(rows[best - 1]["objective"], least);
    let mean = rows[best - 1]["angle_of_repose_deg_mean"];
    assert_eq!(summary["target_met"], (mean - 33.0).abs() <= 3.0);
    assert_eq!(summary["best"]["material.rolling_friction"], rows[best - 1]["material.rolling_friction"]);
    let [lo, hi] = [0, 1].map(|i| summary["interval"]["bounds"]["material.rolling_friction"][i].as_f64().unwrap());
    assert!(0.0 <= lo && lo < hi && hi <= 0.1, "posterior interval {lo}..{hi} inside the range");
    let png = std::fs::read(straight.join("calibration.png")).unwrap();
    assert!(png.starts_with(b"\x89PNG\r\n\x1a\n") && png.len() > 10_000);

    // Stopped inside its first runs, then resumed on one worker: the same evaluations.
    let resumed = fresh_path("dem-calibrate", "resumed");
    let stopped = calibrate(&resumed, &["--jobs", "2", "--stop-after-steps", "3000"]);
    assert!(stopped.status.success(), "{}", String::from_utf8_lossy(&stopped.stderr));
    assert!(!resumed.join("calibration.json").exists(), "a stopped calibration wrote its result");
    assert!(resumed.join("eval-01/seed-1/checkpoint.bin").is_file(), "the first run left no checkpoint");
    let run = calibrate(&resumed, &["--jobs", "1", "--resume"]);
    assert!(run.status.success(), "{}", String::from_utf8_lossy(&run.stderr));
    let again = json(&resumed.join("calibration.json"));
    for key in ["evaluations", "best", "interval", "target_met"] {
        let strip = |v: &Value| v.to_string();
        assert_eq!(strip(&again[key]), strip(&summary[key]), "{key} differs after resuming");
    }
    // A finished calibration resumed reads every run back; a run that used
    // another config than the calibration gives it is refused.
    let run = calibrate(&resumed, &["--resume"]);
    assert!(run.status.success(), "{}", String::from_utf8_lossy(&run.stderr));
    assert_eq!(json(&resumed.join("calibration.json"))["evaluations"], summary["evaluations"]);
    let copy = resumed.join("eval-01/seed-1/effective_config.toml");
    let text = std::fs::read_to_string(&copy).unwrap();
    let changed = text.replace("rolling_friction = ", "rolling_friction = 1");
    assert_ne!(changed, text);
    std::fs::write(&copy, changed).unwrap();
    let run = calibrate(&resumed, &["--resume"]);
    let message = String::from_utf8_lossy(&run.stderr);
    assert!(!run.status.success() && message.contains("this run used another config"), "{message}");
    // Resuming with another target is refused, naming it.
    let other = calibrate_to("angle_of_repose_deg=30:3", &resumed, &["--resume"]);
    let message = String::from_utf8_lossy(&other.stderr);
    assert!(!other.status.success() && message.contains("other options (--target differ)"), "{message}");

    // Overwritten by a calibration of one evaluation of one seed: the
    // earlier evaluations' runs go, but for a file of the user's.
    std::fs::write(resumed.join("eval-05/notes.txt"), "mine").unwrap();
    let args = ["calibrate", "repose", "--quick", "--particles", "300", "--target", "angle_of_repose_deg=33:3"];
    let smaller = ["--param", "material.rolling_friction=0:0.1", "--evaluations", "1", "--seeds", "1", "--overwrite"];
    let run = dem_quiet(&[&args[..], &smaller[..], &["--out", resumed.to_str().unwrap()]].concat());
    assert!(run.status.success(), "{}", String::from_utf8_lossy(&run.stderr));
    assert!(resumed.join("eval-01/seed-1/summary.json").is_file(), "the new run");
    assert!(!resumed.join("eval-01/seed-2").exists(), "the earlier second seed's run is left");
    for e in 2..=5 {
        assert!(!resumed.join(format!("eval-0{e}/seed-1")).exists(), "eval-0{e}'s earlier run is left");
    }
    assert!(!resumed.join("eval-04").exists(), "an earlier evaluation's folder is left");
    assert_eq!(std::fs::read_to_string(resumed.join("eval-05/notes.txt")).unwrap(), "mine", "the user's file");
}

#[test]
fn bad_options_are_refused_before_any_run() {
    let out = fresh_path("dem-calibrate", "refused");
    let refusal = |target: &str, param: &str| {
        let run =
            dem_quiet(&["calibrate", "repose", "--target", target, "--param", param, "--out", out.to_str().unwrap()]);
        assert_eq!(run.status.code(), Some(2), "{target} {param}");
        assert!(!out.exists(), "{target} {param}: something ran");
        String::from_utf8_lossy(&run.stderr).to_string()
    };
    let ok_param = "material.rolling_friction=0:0.1";
    let message = refusal("peak_stress_pa=400e3:10e3", ok_param);
    assert!(message.contains("--target peak_stress_pa: the repose case does not write this figure"), "{message}");
    assert!(message.contains("angle_of_repose_deg"), "the refusal lists the figures: {message}");
    let message = refusal("angle_of_repose_deg=37:1", "material.rolling_frction=0:0.1");
    assert!(message.contains("--param material.rolling_frction: no such key in the defaults of the repose case"));
    let message = refusal("angle_of_repose_deg=37:1", "material.rolling_friction=0.1:0.1");
    assert!(message.contains("the range 0.1:0.1 is empty"), "{message}");
    let message = refusal("angle_of_repose_deg=37:0", ok_param);
    assert!(message.contains("tolerance 0 must be > 0"), "{message}");
    let message = refusal("angle_of_repose_deg=37:-2", ok_param);
    assert!(message.contains("tolerance -2 must be > 0"), "{message}");
    // A range that leaves the key's own limits is refused at its end, by the case's check.
    let message = refusal("angle_of_repose_deg=37:1", "material.friction=-0.5:0.5");
    assert!(message.contains("at the lower ends of the ranges (material.friction = -0.5)"), "{message}");
    // A key the config leaves out but the case takes (the platens' friction
    // of a ucs) is a parameter: its range is then checked like any other.
    let ucs = dem_quiet(&[
        "calibrate",
        "ucs-jawad",
        "--target",
        "peak_stress_pa=400e3:10e3",
        "--param",
        "platen_friction=-0.1:0.5",
        "--out",
        out.to_str().unwrap(),
    ]);
    let message = String::from_utf8_lossy(&ucs.stderr);
    assert!(message.contains("at the lower ends of the ranges (platen_friction = -0.1)"), "{message}");
    assert!(!out.exists(), "something ran");
    let message = refusal("angle_of_repose_deg=37:1", "platen_friction=0:0.5");
    assert!(message.contains("--param platen_friction: no such key in the defaults of the repose case"), "{message}");
    let message = dem_quiet(&["calibrate", "repos", "--target", "a=1:1", "--param", ok_param]);
    assert!(String::from_utf8_lossy(&message.stderr).contains("unknown case (known: repose, heap, ucs-jawad"));
}
