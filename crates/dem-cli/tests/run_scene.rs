//! End-to-end tests of `dem run` on the example scenes.

mod common;

use std::path::{Path, PathBuf};

fn scratch(name: &str) -> PathBuf {
    common::scratch_dir("dem-cli-test", name)
}

fn run_ok(scene: &Path, out: &Path, extra: &[&str]) {
    let mut args = vec!["run", scene.to_str().unwrap(), "--out", out.to_str().unwrap()];
    args.extend_from_slice(extra);
    let o = common::dem_quiet(&args);
    assert!(o.status.success(), "dem run failed: {}", String::from_utf8_lossy(&o.stderr));
}

/// Rows of a CSV file as strings (header first).
fn csv_rows(path: &Path) -> Vec<Vec<String>> {
    let text = std::fs::read_to_string(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    text.lines().map(|l| l.split(',').map(str::to_string).collect()).collect()
}

#[test]
fn head_on_collision_rebounds_with_the_restitution_coefficient() {
    let out = scratch("head_on");
    run_ok(&common::examples().join("head_on/scene.toml"), &out, &[]);
    for f in ["final_state.csv", "series.csv", "break_events.csv", "summary.json"] {
        assert!(out.join(f).is_file(), "{f} missing");
    }
    let rows = csv_rows(&out.join("final_state.csv"));
    assert_eq!(rows[0].join(","), "id,x,y,z,vx,vy,vz,wx,wy,wz,r,clump");
    let vx: Vec<f64> = rows[1..].iter().map(|r| r[4].parse().unwrap()).collect();
    // Approach at 0.5 m/s each; e = 0.8 for the linear spring-dashpot: rebound at 0.4 m/s.
    assert!((vx[0] + 0.4).abs() < 0.4 * 0.01, "vx0 = {}", vx[0]);
    assert!((vx[1] - 0.4).abs() < 0.4 * 0.01, "vx1 = {}", vx[1]);
}

#[test]
fn feature_scene_runs_with_clump_bond_csv_and_wall_removal() {
    let out = scratch("features");
    run_ok(&common::examples().join("features/scene.toml"), &out, &[]);
    let rows = csv_rows(&out.join("final_state.csv"));
    let header = &rows[0];
    assert_eq!(header.last().map(String::as_str), Some("clump"));
    let members = rows[1..].iter().filter(|r| r.last().unwrap() != "-1").count();
    assert_eq!(members, 3, "the triad's members are listed with their clump id");
    // The bonded pair of fixed spheres is pulled apart at 1 mm/s: the bond breaks in tension.
    let breaks = csv_rows(&out.join("break_events.csv"));
    assert!(breaks.len() >= 2, "expected a break event");
    assert_eq!(breaks[1].last().map(String::as_str), Some("tensile"));
    let pvd = std::fs::read_to_string(out.join("frames.pvd")).unwrap();
    assert!(pvd.contains("particles_") && pvd.contains("walls_"));
    // The wall removed at 0.2 s no longer pushes after it.
    let series = csv_rows(&out.join("series.csv"));
    let col = series[0].iter().position(|h| h.starts_with("wall1_fx")).expect("wall1 column");
    let last = series.last().unwrap();
    assert_eq!(last[col].parse::<f64>().unwrap(), 0.0);
}

#[test]
fn resumed_run_gives_the_same_result_as_an_uninterrupted_one() {
    let scene = common::examples().join("features/scene.toml");
    let whole = scratch("whole");
    run_ok(&scene, &whole, &[]);
    let parts = scratch("parts");
    run_ok(&scene, &parts, &["--stop-after-steps", "20000"]);
    assert!(parts.join("checkpoint.bin").is_file());
    assert!(!parts.join("final_state.csv").exists(), "an interrupted run leaves no final state");
    assert!(!parts.join("series.csv").exists(), "an interrupted run leaves no complete-looking series");
    run_ok(&scene, &parts, &["--resume"]);
    for f in ["final_state.csv", "series.csv", "break_events.csv"] {
        let a = std::fs::read(whole.join(f)).unwrap();
        let b = std::fs::read(parts.join(f)).unwrap();
        assert!(a == b, "{f} differs after resume");
    }
}

#[test]
fn one_and_two_threads_give_identical_final_state() {
    let scene = common::examples().join("features/scene.toml");
    let one = scratch("threads1");
    let two = scratch("threads2");
    run_ok(&scene, &one, &["--threads", "1"]);
    run_ok(&scene, &two, &["--threads", "2"]);
    assert_eq!(
        std::fs::read(one.join("final_state.csv")).unwrap(),
        std::fs::read(two.join("final_state.csv")).unwrap()
    );
}

#[test]
fn bad_scenes_are_refused_before_any_step_naming_field_and_value() {
    let dir = scratch("bad");
    let good = std::fs::read_to_string(common::examples().join("head_on/scene.toml")).unwrap();
    let cases = [
        (good.replacen("radius = 0.001", "radius = -0.001", 1), "radius", "-0.001"),
        (good.replacen("material = \"glass\"", "material = \"glas\"", 1), "material", "glas"),
        (good.replacen("radius = 0.001", "radious = 0.001", 1), "radious", ""),
        (good.replacen("density_kg_m3 = 2500.0", "density_kg_m3 = nan", 1), "density", "nan"),
        (good.replacen("position = [0.00205, 0.0, 0.0]", "position = [0.0015, 0.0, 0.0]", 1), "overlap", ""),
        (good.clone() + "\n[[walls]]\nkind = \"plane\"\npoint = [0.0, 0.0, -0.01]\nnormal = [0.0, 0.0, 0.0]\nmaterial = \"glass\"\n", "normal", ""),
    ];
    for (k, (text, field, value)) in cases.iter().enumerate() {
        let path = dir.join(format!("bad{k}.toml"));
        std::fs::write(&path, text).unwrap();
        let out = dir.join(format!("out{k}"));
        let o = common::dem_quiet(&["run", path.to_str().unwrap(), "--out", out.to_str().unwrap()]);
        let err = String::from_utf8_lossy(&o.stderr).to_lowercase();
        assert!(!o.status.success(), "case {k} was accepted");
        assert!(err.contains(field) && err.contains(value), "case {k}: message does not name {field} {value}: {err}");
        assert!(err.contains(&format!("bad{k}.toml")), "case {k}: message does not name the file: {err}");
        assert!(!out.join("series.csv").exists() && !out.join(".series.csv.partial").exists(), "case {k} ran steps");
    }
}

/// A fixed sphere of radius 1 mm cemented to a floor (wall 1) that moves
/// down at 0.7 mm/s: kn = E·R = 1e4 N/m and a_n = C_n·R² = 0.1 N, so the
/// bond breaks in tension at t = a_n/(kn·v) = 14.2857 ms.
const WALL_BOND_SCENE: &str = r#"
[simulation]
gravity = [0.0, 0.0, 0.0]
dt = 1.0e-6
duration = 0.02

[cementation]
walls = true

[[materials]]
name = "cement"
density_kg_m3 = 2500.0
young_pa = 1.0e7
stiffness_ratio = 0.3
friction = 0.5
normal_cohesion_pa = 1.0e5
shear_cohesion_pa = 1.0e5

[[particles]]
position = [0.0, 0.0, 0.001]
radius = 0.001
fixed = true

[[walls]]
kind = "plane"
name = "far"
point = [1.0, 0.0, 0.0]
normal = [-1.0, 0.0, 0.0]

[[walls]]
kind = "plane"
name = "floor"
point = [0.0, 0.0, 0.0]
normal = [0.0, 0.0, 1.0]
velocity = [0.0, 0.0, -7.0e-4]
"#;

#[test]
fn a_broken_bond_to_a_wall_is_a_row_of_break_events_csv() {
    let dir = scratch("wall_bond");
    let scene = dir.join("scene.toml");
    std::fs::write(&scene, WALL_BOND_SCENE).unwrap();
    let out = dir.join("out");
    run_ok(&scene, &out, &[]);
    let rows = csv_rows(&out.join("break_events.csv"));
    assert_eq!(rows[0].join(","), "time_s,id1,id2,x,y,z,nx,ny,nz,mode");
    assert_eq!(rows.len(), 2, "one break: {rows:?}");
    let row = &rows[1];
    assert_eq!((row[1].as_str(), row[2].as_str(), row[9].as_str()), ("0", "wall:1", "tensile"));
    let t: f64 = row[0].parse().unwrap();
    assert!((t - 0.1 / (1e4 * 7e-4)).abs() <= 1e-6, "break at {t} s");
    assert_eq!(row[8].parse::<f64>().unwrap(), -1.0, "normal from the sphere to the floor");
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    let count = |key: &str| summary[key].as_u64().unwrap_or_else(|| panic!("{key} in summary.json"));
    assert_eq!([count("bonds_initial"), count("bonds_broken")], [0, 0]);
    assert_eq!([count("wall_bonds_initial"), count("wall_bonds_broken")], [1, 1]);
    // The series counts bonds between spheres only.
    let series = csv_rows(&out.join("series.csv"));
    let col = series[0].iter().position(|h| h == "broken_bonds").unwrap();
    assert!(series[1..].iter().all(|r| r[col].parse::<f64>().unwrap() == 0.0));
}
