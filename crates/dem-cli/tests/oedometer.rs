//! `dem oedometer` on a quick sample: every step reaches its load, the
//! sample's grain volume is conserved in the rigid box (1 + e follows the
//! height), loading compacts and unloading swells less, and a resumed run
//! ends where an uninterrupted one does.

mod common;

use common::{dem_quiet, fresh_path};
use std::path::Path;

fn run(out: &Path, extra: &[&str]) -> serde_json::Value {
    let args = [&["oedometer", "--quick", "--out", out.to_str().unwrap()], extra].concat();
    let run = dem_quiet(&args);
    assert!(run.status.success(), "{}", String::from_utf8_lossy(&run.stderr));
    serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap()
}

#[test]
fn loading_compacts_unloading_swells_less_and_the_grains_keep_their_volume() {
    let out = fresh_path("dem-oedometer", "loose");
    let s = run(&out, &[]);
    common::assert_calibration_targets(&s, "oedometer");
    let steps = s["steps"].as_array().unwrap();
    let f = |step: &serde_json::Value, key: &str| step[key].as_f64().unwrap();
    let e0 = s["initial_void_ratio"].as_f64().unwrap();
    for step in steps {
        // The platen holds its load (1 % tolerance; the bottom platen agrees at rest).
        assert!((f(step, "sigma_v_pa") / f(step, "target_pa") - 1.0).abs() < 0.01, "{step}");
        // Rigid box, constant grain volume: (1 + e) = (1 + e0)(1 − ε_a).
        let expected = (1.0 + e0) * (1.0 - f(step, "axial_strain")) - 1.0;
        assert!((f(step, "void_ratio") - expected).abs() < 1e-9, "e {} against {expected}", f(step, "void_ratio"));
    }
    let (loading, unloading): (Vec<_>, Vec<_>) = steps.iter().partition(|s| s["loading"].as_bool().unwrap());
    for pair in loading[1..].windows(2) {
        assert!(f(pair[1], "void_ratio") < f(pair[0], "void_ratio"), "loading must compact");
    }
    for pair in unloading.windows(2) {
        assert!(f(pair[1], "void_ratio") > f(pair[0], "void_ratio"), "unloading must swell");
    }
    let (cc, cs) = (s["compression_index"].as_f64().unwrap(), s["swelling_index"].as_f64().unwrap());
    assert!(cc > cs && cs > 0.0, "Cc {cc}, Cs {cs}");
    // Normally consolidated sand: the side walls carry less than the platens.
    let k0 = s["k0"].as_f64().unwrap();
    assert!(k0 > 0.0 && k0 < 1.0, "K0 {k0}");
    assert!(std::fs::metadata(out.join("void_ratio.png")).unwrap().len() > 1000);
}

#[test]
fn a_resumed_oedometer_ends_where_an_uninterrupted_one_does() {
    let whole = fresh_path("dem-oedometer", "whole");
    run(&whole, &["--seed", "2"]);
    let pieces = fresh_path("dem-oedometer", "pieces");
    let base = ["oedometer", "--quick", "--seed", "2", "--out", pieces.to_str().unwrap()];
    for extra in [&["--stop-after-steps", "2500"][..], &["--resume"]] {
        let out = dem_quiet(&[&base[..], extra].concat());
        assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    }
    for file in ["oedometer.csv", "series.csv", "final_state.csv"] {
        assert!(
            std::fs::read(whole.join(file)).unwrap() == std::fs::read(pieces.join(file)).unwrap(),
            "{file} differs"
        );
    }
}
