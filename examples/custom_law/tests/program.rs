//! The example's own binary, the whole `dem` program with `linear_bond`:
//! a scene run with the law, a refused key, and a quick compression test.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

const K_N_M: f64 = 2.0e4;
const BREAK_FORCE_N: f64 = 0.5;
const V_REL_M_S: f64 = 0.01;
const DT_S: f64 = 1.0e-7;

/// A folder in the temporary folder for this test process and `name`, empty.
fn scratch(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("custom-law-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

/// Runs the example's binary with `args` and `--quiet`.
fn custom_law(args: &[&Path]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_custom-law")).args(args).arg("--quiet").output().expect("custom-law runs")
}

fn summary(out: &Path) -> serde_json::Value {
    serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap()
}

/// Two fixed spheres of radius 1 mm touching at t = 0, moving apart at
/// ±v_rel/2 along x, cemented at t = 0 with `[law.linear_bond]` holding `table`.
fn pulled_pair(dir: &Path, table: &str) -> PathBuf {
    let half = 0.5 * V_REL_M_S;
    let text = format!(
        "[simulation]\ngravity = [0.0, 0.0, 0.0]\ndt = {DT_S:e}\nduration = 4.0e-3\n\n[cementation]\n\n\
         [law]\nkind = \"linear_bond\"\n[law.linear_bond]\n{table}\n\n\
         [[materials]]\nname = \"sand\"\ndensity_kg_m3 = 2650.0\nyoung_pa = 1.0e7\nstiffness_ratio = 0.4\nfriction = 0.5\n\n\
         [[particles]]\nposition = [0.0, 0.0, 0.0]\nradius = 0.001\nvelocity = [-{half:e}, 0.0, 0.0]\nfixed = true\n\n\
         [[particles]]\nposition = [0.002, 0.0, 0.0]\nradius = 0.001\nvelocity = [{half:e}, 0.0, 0.0]\nfixed = true\n"
    );
    let path = dir.join("scene.toml");
    std::fs::write(&path, text).unwrap();
    path
}

/// The pair touches when bonded (no initial gap), so the bond breaks when
/// k·v_rel·t reaches F_b: at t = F_b/(k·v_rel) = 0.5/(2e4 · 0.01) = 2.5e-3 s.
#[test]
fn a_scene_with_the_law_breaks_its_bond_at_the_analytic_time() {
    let dir = scratch("scene");
    let table = format!("bond_stiffness_n_m = {K_N_M:e}\nbreak_force_n = {BREAK_FORCE_N}");
    let scene = pulled_pair(&dir, &table);
    let out = dir.join("out");
    let run = custom_law(&[Path::new("run"), &scene, Path::new("--out"), &out]);
    assert!(run.status.success(), "{}", String::from_utf8_lossy(&run.stderr));
    let s = summary(&out);
    assert_eq!((s["bonds_initial"].as_u64(), s["bonds_broken"].as_u64()), (Some(1), Some(1)), "{s}");
    let breaks = std::fs::read_to_string(out.join("break_events.csv")).unwrap();
    assert_eq!(breaks.lines().count(), 2, "one break:\n{breaks}");
    let row: Vec<&str> = breaks.lines().nth(1).unwrap().split(',').collect();
    assert_eq!(row.last(), Some(&"tensile"));
    let time: f64 = row[0].parse().unwrap();
    let expected = BREAK_FORCE_N / K_N_M / V_REL_M_S;
    println!("break at {time:e} s, analytic {expected:e} s");
    // The opening grows by v_rel·dt = 1e-9 m a step.
    assert!((time - expected).abs() <= 2.0 * DT_S, "break at {time} s, expected {expected} s");
}

#[test]
fn an_unknown_key_of_the_law_table_is_refused_naming_it() {
    let dir = scratch("unknown");
    let scene = pulled_pair(&dir, "break_force = 0.5");
    let out = dir.join("out");
    let run = custom_law(&[Path::new("run"), &scene, Path::new("--out"), &out]);
    let err = String::from_utf8_lossy(&run.stderr);
    assert_eq!(run.status.code(), Some(2), "{err}");
    assert!(err.contains("break_force") && err.contains("linear_bond"), "{err}");
    assert!(!out.exists(), "nothing is written for a refused scene");

    let scene = pulled_pair(&dir, "bond_stiffness_n_m = -1.0");
    let run = custom_law(&[Path::new("run"), &scene, Path::new("--out"), &out]);
    let err = String::from_utf8_lossy(&run.stderr);
    assert_eq!(run.status.code(), Some(2), "{err}");
    assert!(err.contains("law.linear_bond.bond_stiffness_n_m"), "{err}");
}

/// The quick jawad column (800 grains) cemented by the law stands once the
/// mould is removed and is compressed to a finite peak.
#[test]
fn a_quick_ucs_run_with_the_law_reaches_a_peak() {
    let config = Path::new(env!("CARGO_MANIFEST_DIR")).join("ucs_linear_bond.toml");
    let out = scratch("ucs").join("out");
    let run =
        custom_law(&[Path::new("ucs"), Path::new("--quick"), Path::new("--config"), &config, Path::new("--out"), &out]);
    assert!(run.status.success(), "{}", String::from_utf8_lossy(&run.stderr));
    let s = summary(&out);
    assert_eq!(s["law"], "linear_bond", "{s}");
    let peak = s["peak_stress_pa"].as_f64().expect("a peak stress");
    println!("peak stress {peak:e} Pa, bonds {} made, {} broken", s["bonds_initial"], s["bonds_broken"]);
    assert!(peak.is_finite() && peak > 0.0, "{s}");
    assert_eq!(s["column_stands"], true, "{s}");
}
