//! `platen_friction` of the compression case: a bad value is refused with
//! the file, the key and the value named, and smooth platens (0) change a
//! quick jawad run from the default (the grains' friction, 0.4).

mod common;

use serde_json::Value;
use std::path::Path;

const PREFIX: &str = "dem-platen-friction-test";

/// Runs a quick jawad `dem ucs` with `config` into `out`; the parsed summary.json.
fn quick_ucs(config: Option<&Path>, out: &Path) -> Value {
    let mut args = vec!["ucs", "--case", "jawad", "--quick", "--threads", "1", "--out", out.to_str().unwrap()];
    if let Some(config) = config {
        args.extend(["--config", config.to_str().unwrap()]);
    }
    let o = common::dem_quiet(&args);
    assert!(o.status.success(), "dem {args:?} failed: {}", String::from_utf8_lossy(&o.stderr));
    serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap()
}

#[test]
fn a_negative_or_non_finite_platen_friction_is_refused() {
    let dir = common::scratch_dir(PREFIX, "bad");
    for (value, shown) in [("-0.1", "-0.1"), ("nan", "NaN"), ("inf", "inf")] {
        let path = dir.join("bad.toml");
        std::fs::write(&path, format!("seed = 1\nplaten_friction = {value}\n")).unwrap();
        let out = dir.join("out");
        let o =
            common::dem_quiet(&["ucs", "--config", path.to_str().unwrap(), "--quick", "--out", out.to_str().unwrap()]);
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "{value}: {err}");
        for part in ["bad.toml", "line 2", "platen_friction", shown, "≥ 0"] {
            assert!(err.contains(part), "{value}: `{part}` not in {err}");
        }
        assert!(!out.join("summary.json").exists());
    }
}

#[test]
fn smooth_platens_give_a_different_finite_result() {
    let dir = common::scratch_dir(PREFIX, "smooth");
    let smooth = dir.join("smooth.toml");
    std::fs::write(&smooth, "platen_friction = 0.0\n").unwrap();
    let default = quick_ucs(None, &dir.join("default"));
    let zero = quick_ucs(Some(&smooth), &dir.join("zero"));
    assert!(default["config"].get("platen_friction").is_none(), "the default leaves the key out");
    assert_eq!(zero["config"]["platen_friction"], 0.0);
    let peak = |s: &Value| s["peak_stress_pa"].as_f64().unwrap();
    assert!(peak(&zero).is_finite() && peak(&zero) > 0.0, "{}", zero["peak_stress_pa"]);
    assert_ne!(peak(&zero), peak(&default), "platen friction 0 changes the peak");
}

#[test]
fn dem_config_shows_the_key_as_a_comment() {
    for case in ["ucs-jawad", "ucs-porter", "ucs-porter-swapped"] {
        let o = std::process::Command::new(env!("CARGO_BIN_EXE_dem")).args(["config", case]).output().unwrap();
        let text = String::from_utf8(o.stdout).unwrap();
        assert!(o.status.success() && text.contains("\n# platen_friction = "), "{case}: {text}");
        let table: toml::Table = text.parse().unwrap_or_else(|e| panic!("{case}: {e}"));
        assert!(!table.contains_key("platen_friction"), "{case}: absent by default");
    }
}
