//! Stress-controlled walls from a scene file: the example cell's top wall
//! holds its target stress, and bad `servo` tables are refused.

mod common;

use common::{dem_quiet, examples, fresh_path, last_series_row as last_row, scratch_dir};

/// At rest, the top wall and the floor each carry σ·A = 1 kPa × (6.3 mm)²
/// (A between the side walls), to within 0.5 %.
#[test]
fn the_servo_top_wall_of_the_example_cell_holds_its_stress() {
    let scene = examples().join("servo_cell/scene.toml");
    let out = fresh_path("dem-servo", "cell");
    let run = dem_quiet(&["run", scene.to_str().unwrap(), "--out", out.to_str().unwrap()]);
    assert!(run.status.success(), "{}", String::from_utf8_lossy(&run.stderr));
    let row = last_row(&out);
    let expected = 1000.0 * 6.3e-3 * 6.3e-3;
    for column in ["top_fz_n", "floor_fz_n"] {
        let force = row[column].abs();
        assert!((force - expected).abs() < 5e-3 * expected, "{column} = {force} N, expected {expected} N");
    }
}

/// A servo on a box, two areas or none, and an area naming a missing wall
/// are refused with the key.
#[test]
fn bad_servo_tables_are_refused_naming_the_key() {
    let dir = scratch_dir("dem-servo", "bad");
    let base = std::fs::read_to_string(examples().join("servo_cell/scene.toml")).unwrap();
    std::fs::copy(examples().join("servo_cell/grains.csv"), dir.join("grains.csv")).unwrap();
    let servo = "servo = { target_stress_pa = 1000.0, area_between = [[\"x0\", \"x1\"], [\"y0\", \"y1\"]] }";
    let cases = [
        (
            servo.replace(
                "area_between = [[\"x0\", \"x1\"], [\"y0\", \"y1\"]]",
                "area_m2 = 1e-4, area_between = [[\"x0\", \"x1\"], [\"y0\", \"y1\"]]",
            ),
            "walls[5].servo.area_m2",
        ),
        (
            servo.replace("area_between = [[\"x0\", \"x1\"], [\"y0\", \"y1\"]]", "gain = 0.5"),
            "give exactly one of area_m2 and area_between",
        ),
        (servo.replace("\"y1\"]]", "\"side\"]]"), "walls[5].servo.area_between = \"side\""),
        (servo.replace("1000.0", "-5.0"), "walls[5].servo.target_stress_pa = -5.0"),
        (servo.replace("area_between", "area_betwen"), "unknown field `area_betwen`"),
    ];
    for (k, (replacement, expected)) in cases.iter().enumerate() {
        let path = dir.join(format!("scene{k}.toml"));
        std::fs::write(&path, base.replace(servo, replacement)).unwrap();
        let out = fresh_path("dem-servo", &format!("bad{k}"));
        let run = dem_quiet(&["run", path.to_str().unwrap(), "--out", out.to_str().unwrap()]);
        assert_eq!(run.status.code(), Some(2), "case {k}");
        let err = String::from_utf8_lossy(&run.stderr);
        assert!(err.contains(expected), "case {k}: {err}");
    }
}
