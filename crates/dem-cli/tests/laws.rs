//! Laws chosen by name in scene files and case configs: the calcite bond
//! with a degree of cementation, and the refusals of a degree the law
//! cannot use.

mod common;

use common::{dem_quiet, examples, fresh_path, scratch_dir};
use std::path::Path;

/// Two fixed spheres touching at t = 0, pulled apart at `v_rel` (m/s),
/// cemented by `[cementation]` with `extra` added to the file.
fn pulled_pair(dir: &Path, extra: &str) -> std::path::PathBuf {
    let text = format!(
        "[simulation]\ngravity = [0.0, 0.0, 0.0]\ndt = 1.0e-7\nduration = 1.0e-2\n\n{extra}\n\
         [[materials]]\nname = \"sand\"\ndensity_kg_m3 = 2650.0\nyoung_pa = 1.0e7\nstiffness_ratio = 0.4\nfriction = 0.5\n\n\
         [[particles]]\nposition = [0.0, 0.0, 0.0]\nradius = 0.001\nvelocity = [-0.005, 0.0, 0.0]\nfixed = true\nmaterial = \"sand\"\n\n\
         [[particles]]\nposition = [0.002, 0.0, 0.0]\nradius = 0.001\nvelocity = [0.005, 0.0, 0.0]\nfixed = true\nmaterial = \"sand\"\n"
    );
    let path = dir.join("scene.toml");
    std::fs::write(&path, text).unwrap();
    path
}

fn summary(out: &Path) -> serde_json::Value {
    serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap()
}

/// The degree of cementation reaches the law through the `calcite` column:
/// the law's own `calcite` is 0 (no bond from it), yet the pair is bonded,
/// and the bridge breaks in tension when the opening reaches
/// u_f = 2·G_f/σ_t = 2·20/5e5 = 8e-5 m, at t = u_f / v_rel = 8e-3 s.
#[test]
fn a_degree_of_cementation_bonds_through_the_calcite_bond_which_breaks_at_its_failure_opening() {
    let dir = scratch_dir("dem-laws", "degree");
    let law = "[law]\nkind = \"calcite_bond\"\n[law.calcite_bond]\ncalcite = 0.0\n";
    let scene = pulled_pair(&dir, &format!("[cementation]\ndegree = 0.1\n\n{law}"));
    let out = fresh_path("dem-laws", "degree-out");
    let run = dem_quiet(&["run", scene.to_str().unwrap(), "--out", out.to_str().unwrap()]);
    assert!(run.status.success(), "{}", String::from_utf8_lossy(&run.stderr));
    let s = summary(&out);
    assert_eq!((s["bonds_initial"].as_u64(), s["bonds_broken"].as_u64()), (Some(1), Some(1)), "{s}");
    let breaks = std::fs::read_to_string(out.join("break_events.csv")).unwrap();
    let row: Vec<&str> = breaks.lines().nth(1).unwrap().split(',').collect();
    let time: f64 = row[0].parse().unwrap();
    assert_eq!(row.last(), Some(&"tensile"));
    // The opening grows by v_rel·dt = 1e-9 m a step.
    assert!((time - 8.0e-3).abs() <= 2.0e-7, "break at {time} s");

    // Without the degree, the law's own calcite (0) makes no bond.
    let scene = pulled_pair(&dir, &format!("[cementation]\n\n{law}"));
    let out = fresh_path("dem-laws", "no-degree-out");
    let run = dem_quiet(&["run", scene.to_str().unwrap(), "--out", out.to_str().unwrap()]);
    assert!(run.status.success(), "{}", String::from_utf8_lossy(&run.stderr));
    assert_eq!(summary(&out)["bonds_initial"].as_u64(), Some(0));
}

/// A degree with a law that does not read calcite, and a degree beside a
/// particles file's own calcite column, are refused before any run.
#[test]
fn a_degree_the_law_cannot_use_is_refused_naming_the_key() {
    let dir = scratch_dir("dem-laws", "refused");
    let scene = pulled_pair(&dir, "[cementation]\ndegree = 0.1\n");
    let out = fresh_path("dem-laws", "refused-out");
    let run = dem_quiet(&["run", scene.to_str().unwrap(), "--out", out.to_str().unwrap()]);
    assert_eq!(run.status.code(), Some(2));
    let err = String::from_utf8_lossy(&run.stderr);
    assert!(err.contains("scene.toml") && err.contains("cementation.degree = 0.1"), "{err}");
    assert!(err.contains("law \"cohesive_frictional\" does not read the grains' calcite"), "{err}");
    assert!(!out.exists(), "nothing is written for a refused scene");

    let run = dem_quiet(&["ucs", "--quick", "--cementation-degree", "0.05", "--out", out.to_str().unwrap()]);
    assert_eq!(run.status.code(), Some(2));
    let err = String::from_utf8_lossy(&run.stderr);
    assert!(err.contains("cementation.degree = 0.05") && err.contains("calcite_bond"), "{err}");
}

/// The quick jawad sample with calcite bridges is stronger at a higher
/// degree of cementation (the bridges' area grows as √c), and the summary
/// says which law and degree made it.
#[test]
fn the_calcite_ucs_sample_is_stronger_at_a_higher_degree() {
    let config = examples().join("cases/ucs_calcite.toml");
    let mut peaks = Vec::new();
    for degree in ["0.01", "0.1"] {
        let out = fresh_path("dem-laws", &format!("ucs-{degree}"));
        let run = dem_quiet(&[
            "ucs",
            "--quick",
            "--config",
            config.to_str().unwrap(),
            "--cementation-degree",
            degree,
            "--out",
            out.to_str().unwrap(),
        ]);
        assert!(run.status.success(), "{}", String::from_utf8_lossy(&run.stderr));
        let s = summary(&out);
        assert_eq!(s["law"], "calcite_bond");
        assert_eq!(s["cementation_degree"].as_f64(), Some(degree.parse().unwrap()));
        peaks.push(s["peak_stress_pa"].as_f64().unwrap());
    }
    assert!(peaks[1] > 1.5 * peaks[0], "peaks {peaks:?}");
}

/// `dem config CASE --law KIND` fills the `[law]` table with that law's
/// defaults; a law without defaults for every key, and an unknown law,
/// are refused with the reason.
#[test]
fn config_prints_the_defaults_of_the_law_it_is_given() {
    let config = |args: &[&str]| {
        let o = std::process::Command::new(env!("CARGO_BIN_EXE_dem")).arg("config").args(args).output().unwrap();
        (o.status.success(), String::from_utf8(o.stdout).unwrap(), String::from_utf8_lossy(&o.stderr).into_owned())
    };
    let (ok, text, err) = config(&["ucs-jawad", "--law", "calcite_bond"]);
    assert!(ok, "{err}");
    let table: toml::Table = text.parse().expect("TOML");
    assert_eq!(table["law"]["kind"].as_str(), Some("calcite_bond"));
    let calcite = &table["law"]["calcite_bond"];
    assert_eq!(calcite["calcite_young_pa"].as_float(), Some(5.0e7), "{calcite}");
    let (ok, text, _) = config(&["ucs-jawad"]);
    assert!(ok && text.contains("kind = \"cohesive_frictional\"\n\n[law.cohesive_frictional]"), "{text}");

    let (ok, _, err) = config(&["ucs-jawad", "--law", "parallel_bond"]);
    assert!(!ok && err.contains("--law parallel_bond") && err.contains("missing field `cement`"), "{err}");
    let (ok, _, err) = config(&["heap", "--law", "nope"]);
    assert!(!ok && err.contains("\"nope\": unknown law (known: \"cohesive_frictional\""), "{err}");
}
