//! End-to-end tests of `dem pack`: bad numbers get a clear error naming the
//! flag, `--real-sizes` with `--particles` is refused for expand, a
//! frictionless target at which the grains float is refused or redone with
//! friction, and a packing can be run by `dem run` without cementation.

mod common;

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn scratch(name: &str) -> PathBuf {
    common::scratch_dir("dem-cli-pack", name)
}

fn dem(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_dem")).args(args).output().expect("dem runs")
}

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).to_string()
}

/// `dem pack` on a 10 mm cylinder with `extra`, expected to be refused.
fn pack_refused(extra: &[&str]) -> String {
    let out = scratch("refused");
    let mut args = vec!["pack", "--diameter", "0.01", "--height", "0.01", "--out", out.to_str().unwrap()];
    args.extend_from_slice(extra);
    let o = dem(&args);
    let e = stderr(&o);
    assert_eq!(o.status.code(), Some(2), "{extra:?}: {e}");
    assert!(!e.contains("panicked"), "{extra:?}: {e}");
    e
}

#[test]
fn bad_numbers_name_the_flag_and_what_is_accepted() {
    let base = ["--particles", "100", "--porosity", "0.4"];
    let cases: [(&[&str], &str); 13] = [
        (&["--particles", "100", "--porosity", "-0.1"], "--porosity = -0.1: must be in (0, 1)"),
        (&["--particles", "100", "--porosity", "nan"], "--porosity = NaN: must be in (0, 1)"),
        (&["--particles", "100", "--porosity", "1"], "--porosity = 1: must be in (0, 1)"),
        (&["--particles", "-5", "--porosity", "0.4"], "invalid value '-5' for '--particles <PARTICLES>'"),
        (&["--triad-fraction", "-1"], "--triad-fraction = -1: must be in [0, 1]"),
        (&["--young", "-5"], "--young = -5: must be a positive Young's modulus in Pa"),
        (&["--young", "inf"], "--young = inf: must be a positive"),
        (&["--density", "0"], "--density = 0: must be a positive density"),
        (&["--friction", "-0.2"], "--friction = -0.2: must be a friction coefficient ≥ 0"),
        (&["--growth-friction", "nan"], "--growth-friction = NaN: must be a friction coefficient ≥ 0"),
        (&["--max-mean-overlap", "-0.01"], "--max-mean-overlap = -0.01: must be in (0, 1]"),
        (&["--threads", "0"], "--threads = 0: must be at least 1"),
        (&["--seed", "-1"], "invalid value '-1' for '--seed <SEED>'"),
    ];
    for (extra, expected) in cases {
        let mut args: Vec<&str> = if extra.contains(&"--particles") { vec![] } else { base.to_vec() };
        args.extend_from_slice(extra);
        let e = pack_refused(&args);
        assert!(e.contains(expected), "{args:?}: {e}");
    }
    let out = scratch("box");
    let o = dem(&[
        "pack",
        "--shape",
        "box",
        "--size",
        "0.01",
        "-0.01",
        "0.01",
        "--particles",
        "10",
        "--porosity",
        "0.5",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(stderr(&o).contains("--size = -0.01: Y must be a positive length in m"), "{}", stderr(&o));
    let o = dem(&["pack", "--diameter", "-1", "--height", "1", "--out", out.to_str().unwrap()]);
    assert!(stderr(&o).contains("--diameter = -1: must be a positive length in m"), "{}", stderr(&o));
}

#[test]
fn real_sizes_with_a_count_are_refused_for_expand_with_the_count_that_fills() {
    let e =
        pack_refused(&["--particles", "1000", "--porosity", "0.4", "--psd", "loguniform:7e-4:2e-3", "--real-sizes"]);
    assert!(e.contains("--particles = 1000 with --real-sizes"), "{e}");
    assert!(e.contains("leave out --particles to fill it at porosity 0.4"), "{e}");
    assert!(e.contains("1000 grains of these sizes leave a porosity of 0.2476"), "{e}");
}

/// 1000 graded grains at 0.41 in a 15 mm box float without friction: with
/// `--growth-friction 0` that is refused within seconds (it ran to the step
/// cap before); by default the packing is made by the frictional compaction.
#[test]
fn a_target_at_which_frictionless_grains_float_is_refused_or_compacted_with_friction() {
    let out = scratch("float");
    let out = out.to_str().unwrap();
    let args = [
        "pack",
        "--shape",
        "box",
        "--size",
        "0.015",
        "0.015",
        "0.015",
        "--particles",
        "1000",
        "--porosity",
        "0.41",
        "--psd",
        "loguniform:3e-4:9e-4",
        "--out",
        out,
    ];
    let mut frictionless = args.to_vec();
    frictionless.extend(["--growth-friction", "0"]);
    let o = dem(&frictionless);
    let e = stderr(&o);
    assert_eq!(o.status.code(), Some(2), "{e}");
    assert!(e.contains("porosity = 0.4100 is looser than the jammed packing of these grains at friction 0"), "{e}");
    let o = dem(&args);
    let e = stderr(&o);
    assert!(o.status.success(), "{e}");
    assert!(e.contains("without friction the grains float") && e.contains("made by a frictional compaction"), "{e}");
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(Path::new(out).join("summary.json")).unwrap()).unwrap();
    assert_eq!(summary["jammed"], true);
    assert_eq!(summary["frictional_fallback"], true);
    assert!(summary["unbalanced_force"].as_f64().unwrap() < 0.01);
}

/// A scene with walls like the packing's box, its material, and its grains.
fn scene_for(packing: &Path, accept: Option<bool>) -> String {
    let accept = accept.map_or(String::new(), |a| format!("accept_initial_overlaps = {a}\n"));
    format!(
        "particles_csv = \"{}\"\n\n[simulation]\ngravity = [0.0, 0.0, 0.0]\ndamping = 0.2\n{accept}\n\
         [stop]\nmax_steps = 2000\n\n[[materials]]\nname = \"sand\"\ndensity_kg_m3 = 2500.0\nyoung_pa = 17.0e6\n\
         stiffness_ratio = 0.3\nfriction = 0.4\n\n[[walls]]\nkind = \"box\"\nname = \"mould\"\nmin = [0.0, 0.0, 0.0]\n\
         max = [0.01, 0.01, 0.01]\n",
        packing.display()
    )
}

fn column(csv: &str, name: &str) -> Vec<f64> {
    let mut lines = csv.lines();
    let k = lines.next().unwrap().split(',').position(|c| c == name).unwrap();
    lines.map(|l| l.split(',').nth(k).unwrap().parse().unwrap()).collect()
}

/// A jammed packing from `dem pack` has overlaps (its grains press on each
/// other and on the walls): `dem run` refuses them with the count and the
/// largest, and with `accept_initial_overlaps` runs it, the grains staying
/// put under the walls' pressure.
#[test]
fn a_packing_runs_without_cementation_when_its_overlaps_are_accepted() {
    let dir = scratch("run");
    let pack_out = dir.join("pack");
    let o = dem(&[
        "pack",
        "--shape",
        "box",
        "--size",
        "0.01",
        "0.01",
        "0.01",
        "--particles",
        "300",
        "--porosity",
        "0.42",
        "--quiet",
        "--out",
        pack_out.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let packing = pack_out.join("packing.csv");
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(pack_out.join("summary.json")).unwrap()).unwrap();
    assert_eq!(summary["jammed"], true);

    for accept in [None, Some(false)] {
        let scene = dir.join("refused.toml");
        std::fs::write(&scene, scene_for(&packing, accept)).unwrap();
        let o = dem(&["run", scene.to_str().unwrap(), "--out", dir.join("refused").to_str().unwrap(), "--quiet"]);
        let e = stderr(&o);
        assert_eq!(o.status.code(), Some(2), "{e}");
        assert!(e.contains("pair(s) overlap in all, the largest by") && e.contains("accept_initial_overlaps"), "{e}");
    }

    let scene = dir.join("accepted.toml");
    std::fs::write(&scene, scene_for(&packing, Some(true))).unwrap();
    let run_out = dir.join("accepted");
    let o = dem(&["run", scene.to_str().unwrap(), "--out", run_out.to_str().unwrap(), "--quiet"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let before = std::fs::read_to_string(&packing).unwrap();
    let after = std::fs::read_to_string(run_out.join("final_state.csv")).unwrap();
    let radii = column(&before, "r");
    let r_min = radii.iter().copied().fold(f64::INFINITY, f64::min);
    for axis in ["x", "y", "z"] {
        let moved =
            column(&before, axis).iter().zip(column(&after, axis)).map(|(a, b)| (a - b).abs()).fold(0.0, f64::max);
        assert!(moved < 0.02 * r_min, "a grain moved by {moved} m along {axis} (smallest radius {r_min} m)");
    }
    // Still pressing on the walls: the series' last row has wall forces.
    let series = std::fs::read_to_string(run_out.join("series.csv")).unwrap();
    let fx = column(&series, "mould.xmax_fx_n");
    assert!(fx.last().copied().unwrap() > 0.0, "no force on the wall at x = 0.01: {fx:?}");
}
