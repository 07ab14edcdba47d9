//! `dem triaxial` on quick samples: the consolidation holds σ3 on every
//! wall and in the grains' Love–Weber stress, the side walls hold it during
//! the loading, the walls' q and volume change agree with the grains' own
//! (Love–Weber q, porosity), cementation adds strength, a resumed run ends
//! where an uninterrupted one does, and bad input is refused by name.

mod common;

use common::{csv_rows, dem_quiet, fresh_path, scratch_dir};
use std::path::Path;

fn json(path: &Path) -> serde_json::Value {
    serde_json::from_str(&std::fs::read_to_string(path).unwrap()).unwrap()
}

/// Runs `dem triaxial --quick` with `extra` into `out`; panics with its stderr on failure.
fn triaxial(out: &Path, extra: &[&str]) -> serde_json::Value {
    let args = [&["triaxial", "--quick", "--out", out.to_str().unwrap()], extra].concat();
    let run = dem_quiet(&args);
    assert!(run.status.success(), "{}", String::from_utf8_lossy(&run.stderr));
    json(&out.join("summary.json"))
}

#[test]
fn walls_and_grains_agree_on_stress_and_volume_and_the_envelope_is_fitted() {
    let out = fresh_path("dem-triaxial", "two");
    let s = triaxial(&out, &["--confining", "40e3,120e3"]);
    common::assert_calibration_targets(&s, "triaxial");
    let tests = s["tests"].as_array().unwrap();
    assert_eq!(tests.len(), 2);
    for t in tests {
        let sigma3 = t["confining_pa"].as_f64().unwrap();
        // Consolidated: every wall within the 1 % tolerance, and the grains'
        // Love–Weber mean stress equal to the walls' (smooth walls: 2 %).
        let c = &t["consolidation"];
        assert!(c["max_wall_error"].as_f64().unwrap() < 0.01, "{c}");
        let love = c["love_mean_stress_pa"].as_f64().unwrap();
        assert!((love / sigma3 - 1.0).abs() < 0.02, "σ3 {sigma3}: Love mean stress {love}");
        // Held during the loading.
        assert!(t["curve"]["max_confining_error"].as_f64().unwrap() < 0.05, "{t}");
        let dir = out.join(format!("confining-{}kPa", sigma3 / 1e3));
        let rows = csv_rows(&dir.join("triaxial.csv"));
        assert!(rows.len() > 100, "{} rows", rows.len());
        let (first, last) = (&rows[0], rows.last().unwrap());
        // The walls' q against the grains' own deviatoric stress.
        let (q, love_q) = (last["q_pa"], last["love_q_pa"]);
        assert!(q > 0.5 * sigma3, "q {q} at σ3 {sigma3}");
        assert!((love_q / q - 1.0).abs() < 0.03, "walls q {q}, Love–Weber q {love_q}");
        // The grains' volume is conserved: 1 − ε_v = (1 − n0)/(1 − n).
        let from_porosity = 1.0 - (1.0 - first["porosity"]) / (1.0 - last["porosity"]);
        let from_walls = (last["volumetric_strain"] - first["volumetric_strain"]) / (1.0 - first["volumetric_strain"]);
        assert!((from_porosity - from_walls).abs() < 1e-9, "ε_v {from_walls} from the walls, {from_porosity} from n");
    }
    // Higher confinement, higher strength; an envelope with a friction angle.
    assert!(tests[1]["peak_q_pa"].as_f64() > tests[0]["peak_q_pa"].as_f64());
    let phi = s["friction_angle_deg"].as_f64().unwrap();
    assert!(phi > 5.0 && phi < 60.0, "φ = {phi}");
    for plot in ["q_axial_strain.png", "volumetric_strain.png", "mohr_circles.png"] {
        assert!(std::fs::metadata(out.join(plot)).unwrap().len() > 1000, "{plot}");
    }
}

#[test]
fn cementation_adds_strength_at_the_same_confinement() {
    let loose = triaxial(&fresh_path("dem-triaxial", "loose"), &["--confining", "50e3"]);
    let cemented = triaxial(&fresh_path("dem-triaxial", "cemented"), &["--confining", "50e3", "--cemented"]);
    let peak = |s: &serde_json::Value| s["tests"][0]["peak_q_pa"].as_f64().unwrap();
    assert!(cemented["bonds_initial"].as_u64().unwrap() > 1000, "{}", cemented["bonds_initial"]);
    assert!(peak(&cemented) > 1.2 * peak(&loose), "cemented {} against loose {}", peak(&cemented), peak(&loose));
    // One pressure: no envelope, and a warning that says so.
    assert!(loose["friction_angle_deg"].is_null());
    assert!(loose["warnings"].to_string().contains("one confining pressure"));
}

#[test]
fn a_resumed_run_ends_where_an_uninterrupted_one_does() {
    let args = ["--confining", "50e3,100e3", "--seed", "3"];
    let whole = fresh_path("dem-triaxial", "whole");
    triaxial(&whole, &args);
    let pieces = fresh_path("dem-triaxial", "pieces");
    // Stop in the first test, then in the second, then finish.
    let base = [&["triaxial", "--quick", "--out", pieces.to_str().unwrap()], &args[..]].concat();
    let stops = [&["--stop-after-steps", "3000"][..], &["--resume", "--stop-after-steps", "5000"], &["--resume"]];
    let checkpoints = ["confining-50kPa", "confining-100kPa"];
    for (k, extra) in stops.iter().enumerate() {
        let run = dem_quiet(&[&base[..], extra].concat());
        assert!(run.status.success(), "{extra:?}: {}", String::from_utf8_lossy(&run.stderr));
        if let Some(test) = checkpoints.get(k) {
            assert!(pieces.join(test).join("checkpoint.bin").is_file(), "no checkpoint in {test} after stop {k}");
            assert!(!pieces.join("summary.json").exists());
        }
    }
    for test in ["confining-50kPa", "confining-100kPa"] {
        for file in ["triaxial.csv", "series.csv", "final_state.csv"] {
            let (a, b) = (whole.join(test).join(file), pieces.join(test).join(file));
            assert!(std::fs::read(&a).unwrap() == std::fs::read(&b).unwrap(), "{test}/{file} differs");
        }
    }
    let peaks = |s: serde_json::Value| {
        s["tests"].as_array().unwrap().iter().map(|t| t["peak_q_pa"].clone()).collect::<Vec<_>>()
    };
    assert_eq!(peaks(json(&whole.join("summary.json"))), peaks(json(&pieces.join("summary.json"))));
}

#[test]
fn bad_input_is_refused_by_name() {
    let refusal = |args: &[&str]| {
        let out = fresh_path("dem-triaxial", "refused");
        let run = dem_quiet(&[&["triaxial", "--quick", "--out", out.to_str().unwrap()], args].concat());
        assert!(!run.status.success(), "{args:?} was accepted");
        String::from_utf8_lossy(&run.stderr).to_string()
    };
    assert!(refusal(&["--confining", "50e3,0"]).contains("confining_pa = 0"));
    assert!(refusal(&["--confining", "-1e3"]).contains("confining_pa = -1000"));
    assert!(refusal(&["--particles", "100"]).contains("at least 300"));
    let dir = scratch_dir("dem-triaxial", "config");
    let config = dir.join("gain.toml");
    std::fs::write(&config, "[cell]\nservo_gain = 2.0\n").unwrap();
    let e = refusal(&["--config", config.to_str().unwrap()]);
    assert!(e.contains("gain.toml line 2, column 1: cell.servo_gain = 2: must be in (0, 1]"), "{e}");
}
