//! Issue 13, item 1, end to end: a run that blows up stops with its own exit
//! code (3) and a message naming the step, the time, the particle and the
//! quantity; its summary says `"stop_reason": "blow_up"` with the diagnosis,
//! and its outputs up to then are kept, the manifest marking them failed. A
//! time step that would blow up, or never end, is refused before the run.

mod common;

use serde_json::Value;
use std::path::{Path, PathBuf};
use std::process::Output;

fn scratch(name: &str) -> PathBuf {
    common::scratch_dir("dem-blow-ups", name)
}

fn json(path: &Path) -> Value {
    serde_json::from_str(&std::fs::read_to_string(path).unwrap_or_else(|e| panic!("{}: {e}", path.display())))
        .expect("JSON")
}

/// Two beads of 1 mm in a box; `particle_0` and `simulation` are spliced in.
fn scene(dir: &Path, simulation: &str, velocity_0: &str) -> PathBuf {
    let text = format!(
        r#"
[simulation]
gravity = [0.0, 0.0, 0.0]
duration = 2.0e-3
{simulation}

[[materials]]
name = "glass"
density_kg_m3 = 2500.0
young_pa = 1.0e7
stiffness_ratio = 0.3
friction = 0.5

[[particles]]
position = [0.0, 0.0, 0.0]
radius = 0.001
velocity = {velocity_0}

[[particles]]
position = [0.003, 0.0, 0.0]
radius = 0.001

[output]
series_every = 1e-5
"#
    );
    let path = dir.join("scene.toml");
    std::fs::write(&path, text).unwrap();
    path
}

/// Checks the failed run in `out` (exit status `o`) and returns its summary.
fn failed_run(o: &Output, out: &Path) -> Value {
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(3), "exit status of a blow-up; stderr: {stderr}");
    assert!(!stderr.contains("panicked"), "{stderr}");
    for part in ["blew up at step", "particle", "kept and marked as from a failed run"] {
        assert!(stderr.contains(part), "{stderr:?} lacks {part:?}");
    }
    let manifest = json(&out.join("manifest.json"));
    assert_eq!(manifest["status"], "failed");
    let summary = json(&out.join("summary.json"));
    assert_eq!(summary["stop_reason"], "blow_up");
    assert!(summary["provenance"]["git_commit"].is_string());
    summary
}

#[test]
fn a_sphere_at_a_million_metres_per_second_stops_the_run_and_is_named() {
    let dir = scratch("fast");
    let out = dir.join("out");
    let path = scene(&dir, "", "[1.0e6, 0.0, 0.0]");
    let o = common::dem_quiet(&["run", path.to_str().unwrap(), "--out", out.to_str().unwrap()]);
    let summary = failed_run(&o, &out);
    let b = &summary["blow_up"];
    assert_eq!(b["quantity"], "displacement_per_step");
    assert_eq!(b["particle_id"], 0);
    assert_eq!(b["step"], 100, "found at the first check");
    assert!(b["value"].as_f64().unwrap() > b["limit"].as_f64().unwrap());
    assert!(String::from_utf8_lossy(&o.stderr).contains("moved"));
    // The outputs up to the blow-up are there, complete files.
    let series = std::fs::read_to_string(out.join("series.csv")).expect("series kept");
    assert!(series.lines().count() > 2);
    assert!(out.join("final_state.csv").is_file());
    assert!(!out.join("series.csv.partial").exists());
}

#[test]
fn time_steps_that_would_blow_up_are_refused_before_the_run() {
    let dir = scratch("dt");
    let out = dir.join("out");
    // 60 times the P-wave estimate, and E = 1e13 Pa at the usual step.
    let estimate = 1e-3 * (2500.0f64 / 1e7).sqrt();
    for (simulation, young) in [(format!("dt = {:e}", 60.0 * estimate), "1.0e7"), ("dt = 1e-6".to_string(), "1.0e13")] {
        let path = scene(&dir, &simulation, "[0.0, 0.0, 0.0]");
        std::fs::write(
            &path,
            std::fs::read_to_string(&path).unwrap().replace("young_pa = 1.0e7", &format!("young_pa = {young}")),
        )
        .unwrap();
        let o = common::dem_quiet(&["run", path.to_str().unwrap(), "--out", out.to_str().unwrap()]);
        let stderr = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "{stderr}");
        assert!(stderr.contains("simulation.dt") && stderr.contains("critical estimate"), "{stderr}");
        assert!(!out.join("summary.json").exists(), "nothing was run");
    }
}

#[test]
fn a_case_that_blows_up_keeps_its_outputs_marked_failed() {
    // An elastic rolling spring 5000 times stiffer than the default is
    // unstable at the P-wave time step (which ignores rotations).
    let dir = scratch("case");
    let out = dir.join("out");
    let config = dir.join("stiff_rolling.toml");
    std::fs::write(
        &config,
        "[material]\nrolling_friction = -1.0\ntwisting_friction = -1.0\nrolling_stiffness = 10000.0\n\
         twisting_stiffness = 10000.0\n",
    )
    .unwrap();
    let o =
        common::dem_quiet(&["repose", "--quick", "--config", config.to_str().unwrap(), "--out", out.to_str().unwrap()]);
    let summary = failed_run(&o, &out);
    assert_eq!(summary["phase"], "settle");
    assert!(summary["blow_up"]["particle_id"].is_u64());
    assert!(out.join("series.csv").is_file() && out.join("frames.pvd").is_file());
    assert!(!out.join("checkpoint.bin").exists());
}
