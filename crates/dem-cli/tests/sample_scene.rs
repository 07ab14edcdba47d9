//! The sample columns of `series.csv` from a scene file: six servo walls
//! hold an isotropic stress that the sample between them carries, a resumed
//! run continues the columns, and bad `output.sample` tables are refused
//! naming the key and the value.

mod common;

use common::{dem_quiet, examples, fresh_path, last_series_row as last_row, scratch_dir};

/// At rest, the spheres between the six walls, each holding 1 kPa, carry a
/// mean stress of 1 kPa (to 2 %); the fabric's trace is 1.
#[test]
fn the_sample_between_six_servo_walls_carries_their_isotropic_stress() {
    let scene = examples().join("servo_cell/isotropic.toml");
    let out = fresh_path("dem-sample", "isotropic");
    let run = dem_quiet(&["run", scene.to_str().unwrap(), "--out", out.to_str().unwrap()]);
    assert!(run.status.success(), "{}", String::from_utf8_lossy(&run.stderr));
    let row = last_row(&out);
    let target = 1000.0;
    let p = row["mean_stress_pa"];
    assert!((p - target).abs() < 0.02 * target, "mean stress {p} Pa, the walls hold {target} Pa");
    for axis in ["xx", "yy", "zz"] {
        let s = row[&format!("stress_{axis}_pa")];
        assert!((s - target).abs() < 0.02 * target, "stress_{axis}_pa = {s} Pa");
    }
    assert!(row["deviatoric_stress_pa"] < 0.02 * target, "q = {} Pa", row["deviatoric_stress_pa"]);
    let trace = row["fabric_xx"] + row["fabric_yy"] + row["fabric_zz"];
    assert!((trace - 1.0).abs() < 1e-9, "fabric trace {trace}");
    assert_eq!(row["sample_spheres"], 27.0);
    assert!(row["porosity"] > 0.0 && row["porosity"] < 1.0, "porosity {}", row["porosity"]);
}

/// A run stopped half-way and resumed writes the same series, sample
/// columns included, as one run through.
#[test]
fn a_resumed_run_continues_the_sample_columns() {
    let scene = examples().join("servo_cell/isotropic.toml");
    let scene = scene.to_str().unwrap();
    let (whole, halves) = (fresh_path("dem-sample", "whole"), fresh_path("dem-sample", "halves"));
    let run = |out: &std::path::Path, extra: &[&str]| {
        let run = dem_quiet(&[&["run", scene, "--out", out.to_str().unwrap()], extra].concat());
        assert!(run.status.success(), "{}", String::from_utf8_lossy(&run.stderr));
    };
    run(&whole, &[]);
    run(&halves, &["--stop-after-steps", "20000"]);
    run(&halves, &["--resume"]);
    let series = |out: &std::path::Path| std::fs::read_to_string(out.join("series.csv")).unwrap();
    assert!(series(&whole).lines().next().unwrap().ends_with(",porosity,sample_spheres"));
    assert!(series(&whole) == series(&halves), "the resumed series differs");
}

/// An unknown wall, a wall that is not an axis plane facing the sample (a
/// tilted normal, a wall in the other side's place), five walls and a flat
/// box are refused with the key and the value.
#[test]
fn bad_sample_tables_are_refused_naming_the_key() {
    let dir = scratch_dir("dem-sample", "bad");
    let base = std::fs::read_to_string(examples().join("servo_cell/isotropic.toml")).unwrap();
    std::fs::copy(examples().join("servo_cell/grains.csv"), dir.join("grains.csv")).unwrap();
    let sample = "sample = { walls = [\"x0\", \"x1\", \"y0\", \"y1\", \"floor\", \"top\"] }";
    assert!(base.contains(sample));
    let line = base.lines().position(|l| l == sample).unwrap() + 1;
    let cases = [
        (
            sample.replace("\"top\"", "\"lid\""),
            format!("line {line}: output.sample.walls[5] = \"lid\": no wall of that name (known: x0, x1"),
        ),
        (
            sample.replace("\"floor\", \"top\"", "\"top\", \"floor\""),
            "output.sample.walls[4] = \"top\": the z-min wall of the sample must be a plane with normal [0.0, 0.0, 1.0]"
                .to_string(),
        ),
        (sample.replace(", \"top\"", ""), "output.sample.walls = [".to_string()),
        (
            "sample = { min = [0.0, 0.0, 0.0], max = [1.0, 0.0, 1.0] }".to_string(),
            "output.sample.max = [1.0, 0.0, 1.0]: must be greater than output.sample.min".to_string(),
        ),
    ];
    let tilted = (
        base.replace("normal = [-1.0, 0.0, 0.0]", "normal = [-0.8, 0.6, 0.0]"),
        "output.sample.walls[1] = \"x1\": the x-max wall of the sample must be a plane with normal [-1.0, 0.0, 0.0] \
         (along the axis, into the sample); this wall (walls[1]) is a plane with normal [-0.8, 0.6, 0.0]"
            .to_string(),
    );
    let scenes = cases.into_iter().map(|(replacement, expected)| (base.replace(sample, &replacement), expected));
    for (k, (text, expected)) in scenes.chain([tilted]).enumerate() {
        let path = dir.join(format!("scene{k}.toml"));
        std::fs::write(&path, text).unwrap();
        let out = fresh_path("dem-sample", &format!("bad{k}"));
        let run = dem_quiet(&["run", path.to_str().unwrap(), "--out", out.to_str().unwrap()]);
        assert_eq!(run.status.code(), Some(2), "case {k}");
        let err = String::from_utf8_lossy(&run.stderr);
        assert!(err.contains(&expected), "case {k}: {err}");
        assert!(!out.exists(), "case {k}: refused before the output folder is made");
    }
}
