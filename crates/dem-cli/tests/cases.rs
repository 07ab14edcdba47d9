//! The three validation cases at `--quick` size: physical ranges, the
//! comparisons the paper makes, and every output file present and parsable.

mod common;

use serde_json::Value;
use std::path::{Path, PathBuf};
use std::process::Command;

fn scratch(name: &str) -> PathBuf {
    common::fresh_path("dem-case-test", name)
}

/// Runs `dem <args> --quick --quiet --out DIR` and returns the parsed summary.json.
fn run_case(args: &[&str], out: &Path) -> Value {
    let o = Command::new(env!("CARGO_BIN_EXE_dem"))
        .args(args)
        .args(["--quick", "--quiet", "--out", out.to_str().unwrap()])
        .output()
        .expect("dem runs");
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert!(o.status.success(), "dem {args:?} failed: {stderr}");
    let text = std::fs::read_to_string(out.join("summary.json")).expect("summary.json");
    let summary: Value = serde_json::from_str(&text).expect("summary.json parses");
    // The terminal gets a few lines of headline figures, and every warning.
    let stdout = String::from_utf8_lossy(&o.stdout);
    let lines: Vec<&str> = stdout.lines().collect();
    assert!((2..=5).contains(&lines.len()), "headline of dem {args:?}: {stdout}");
    assert!(lines.iter().all(|l| l.chars().count() <= 100), "long headline lines: {stdout}");
    for w in summary["warnings"].as_array().expect("a warnings list") {
        assert!(stderr.contains(&format!("warning: {}", w.as_str().unwrap())), "{w} not on the terminal: {stderr}");
    }
    summary
}

fn number(v: &Value, key: &str) -> f64 {
    v[key].as_f64().unwrap_or_else(|| panic!("{key} missing or not a number in {v}"))
}

/// Every file exists and is non-empty; CSV files have a header and at least one row of numbers.
fn check_files(out: &Path, files: &[&str]) {
    for f in files {
        let path = out.join(f);
        let bytes = std::fs::read(&path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
        assert!(!bytes.is_empty(), "{f} is empty");
        if f.ends_with(".csv") && *f != "break_events.csv" {
            let text = String::from_utf8(bytes).expect("utf-8");
            let mut lines = text.lines();
            let header = lines.next().expect("header");
            let row = lines.next().unwrap_or_else(|| panic!("{f} has no rows"));
            assert_eq!(header.split(',').count(), row.split(',').count(), "{f}: row width");
            assert!(row.split(',').all(|c| c.parse::<f64>().is_ok()), "{f}: non-numeric row {row}");
        }
        if f.ends_with(".png") {
            assert!(std::fs::read(&path).unwrap().starts_with(b"\x89PNG\r\n\x1a\n"), "{f} is not a PNG");
        }
    }
}

/// Every file under `dir`, relative, `/`-separated.
fn files_under(dir: &Path) -> Vec<String> {
    let mut files = Vec::new();
    for entry in std::fs::read_dir(dir).unwrap() {
        let path = entry.unwrap().path();
        let name = path.file_name().unwrap().to_string_lossy().into_owned();
        if path.is_dir() {
            files.extend(files_under(&path).into_iter().map(|f| format!("{name}/{f}")));
        } else {
            files.push(name);
        }
    }
    files
}

/// The folder of a finished case: its manifest lists every file there, the
/// effective config reads back, and the summary says where it came from.
fn check_folder_and_provenance(out: &Path, summary: &Value) {
    let manifest: Value = serde_json::from_str(&std::fs::read_to_string(out.join("manifest.json")).unwrap()).unwrap();
    assert_eq!(manifest["status"], "finished");
    let listed: Vec<&str> = manifest["files"].as_array().unwrap().iter().map(|f| f.as_str().unwrap()).collect();
    for f in files_under(out) {
        assert!(listed.contains(&f.as_str()), "{f} is not in the manifest of {}", out.display());
    }
    let config: toml::Table = std::fs::read_to_string(out.join("effective_config.toml")).unwrap().parse().unwrap();
    assert_eq!(config["seed"].as_integer(), summary["config"]["seed"].as_i64());
    assert_eq!(config["particles"].as_integer(), summary["config"]["particles"].as_i64());
    let p = &summary["provenance"];
    assert_eq!(p["program_version"], env!("CARGO_PKG_VERSION"));
    assert!(p["git_commit"].is_string() && p["threads"].as_u64().unwrap() >= 1);
    assert_eq!(p["seed"], summary["config"]["seed"]);
    assert!(p["command_line"].as_array().unwrap().iter().any(|a| a == "--quick"));
    assert_eq!(p["input_copy"], "effective_config.toml");
}

#[test]
fn repose_angle_is_physical_and_both_flanks_agree() {
    let out = scratch("repose");
    let s = run_case(&["repose"], &out);
    common::assert_calibration_targets(&s, "repose");
    let (left, right, mean) =
        (number(&s, "angle_left_deg"), number(&s, "angle_right_deg"), number(&s, "angle_of_repose_deg"));
    assert!((20.0..60.0).contains(&mean), "angle of repose {mean}°");
    assert!((left - right).abs() < 5.0, "flanks disagree: {left}° vs {right}°");
    assert!(number(&s, "pile_height_m") > 0.0);
    for key in ["particles", "steps", "simulated_time_s", "wall_time_s"] {
        number(&s, key);
    }
    assert!(s["settled"].is_boolean());
    check_files(
        &out,
        &["summary.json", "profile.csv", "series.csv", "final_state.csv", "break_events.csv", "pile.png", "frames.pvd"],
    );
    check_folder_and_provenance(&out, &s);
}

#[test]
fn triad_heap_is_steeper_than_loose_heap() {
    let root = scratch("heaps");
    let loose = run_case(&["heap", "--triad-fraction", "0"], &root.join("heap_f0"));
    let triads = run_case(&["heap", "--triad-fraction", "1"], &root.join("heap_f1"));
    assert_eq!(number(&loose, "particles"), number(&triads, "particles"));
    assert_eq!(number(&loose, "clumps"), 0.0);
    assert!(number(&triads, "clumps") > 0.0);
    let (a0, a1) = (number(&loose, "slope_angle_deg"), number(&triads, "slope_angle_deg"));
    assert!(a1 > a0, "triad heap {a1}° not steeper than loose heap {a0}°");
    assert!(number(&triads, "heap_height_m") > number(&loose, "heap_height_m"));
    for s in [&loose, &triads] {
        common::assert_calibration_targets(s, "heap");
        for key in ["base_radius_m", "profile_exponent", "profile_r2", "steps", "wall_time_s", "triad_fraction"] {
            number(s, key);
        }
        assert!(s["settled"].is_boolean());
    }
    check_files(
        &root.join("heap_f1"),
        &["summary.json", "profile.csv", "series.csv", "profile.png", "profiles.png", "frames.pvd"],
    );
    check_folder_and_provenance(&root.join("heap_f0"), &loose);
    check_folder_and_provenance(&root.join("heap_f1"), &triads);
}

/// The quick porter samples (800 graded grains, the largest 13.8 mm in the
/// 30 mm mould) used to blow up as soon as the mould was removed: their
/// frictional compaction grew fast at several times its compaction stress
/// and left a small grain wedged into a large one by half its radius. Both
/// readings now pack within a few percent of R and load to the end.
#[test]
fn quick_porter_columns_pack_without_deep_overlaps_and_load_to_the_end() {
    for case in ["porter", "porter-swapped"] {
        let out = scratch(&format!("ucs-{case}"));
        let s = run_case(&["ucs", "--case", case, "--threads", "1"], &out);
        let peak = number(&s, "peak_stress_pa");
        assert!(peak.is_finite() && peak > 0.0, "{case}: peak {peak} Pa");
        assert!(s["failure_mode"].is_string(), "{case}: failure_mode {}", s["failure_mode"]);
        // The blow-up check refuses an overlap of half the smaller radius;
        // the packing stays far from it, at the wall too.
        let packing = &s["packing"];
        for key in ["max_overlap_rel", "wall_max_overlap_rel"] {
            let overlap = number(packing, key);
            assert!(overlap < 0.2, "{case}: packing {key} {overlap}");
        }
        assert!(number(&s, "bonds_initial") > 0.0);
    }
}

#[test]
fn cemented_column_stands_peaks_and_fails_with_growing_breaks() {
    let out = scratch("ucs");
    let s = run_case(&["ucs", "--case", "jawad"], &out);
    common::assert_calibration_targets(&s, "ucs-jawad");
    assert_eq!(s["column_stands"], Value::Bool(true), "height loss {}", s["height_loss"]);
    let peak = number(&s, "peak_stress_pa");
    assert!(peak > 0.0);
    assert!(number(&s, "bonds_initial") > 0.0);
    assert!(number(&s, "bonds_broken_tensile") + number(&s, "bonds_broken_shear") > 0.0);
    for key in ["strain_at_peak", "initial_modulus_pa", "porosity", "scale_factor", "particles", "steps", "wall_time_s"]
    {
        number(&s, key);
    }
    assert!(s["failure_mode"].is_string() && s["case"].is_string());

    // The curve: rises from the first touch, peaks, then falls below half the peak.
    let text = std::fs::read_to_string(out.join("stress_strain.csv")).unwrap();
    let rows: Vec<Vec<f64>> =
        text.lines().skip(1).map(|l| l.split(',').map(|c| c.parse().unwrap()).collect()).collect();
    let (strain, stress): (Vec<f64>, Vec<f64>) = rows.iter().map(|r| (r[0], r[1])).unzip();
    let i_peak = (0..stress.len()).max_by(|&a, &b| stress[a].total_cmp(&stress[b])).unwrap();
    assert!(strain[i_peak] > 0.0 && i_peak + 1 < stress.len(), "the peak is neither at the start nor at the end");
    assert!(stress[i_peak] > 10.0 * stress[0], "stress rose from {} to {}", stress[0], stress[i_peak]);
    assert!(stress.last().unwrap() < &(0.5 * stress[i_peak]), "no post-peak drop below half the peak");
    // Broken bonds never decrease and grow with strain.
    let broken: Vec<f64> = rows.iter().map(|r| r[4]).collect();
    assert!(broken.windows(2).all(|w| w[1] >= w[0]));
    assert!(broken.last().unwrap() > &broken[i_peak / 2]);
    check_files(
        &out,
        &[
            "summary.json",
            "packing.csv",
            "stress_strain.csv",
            "series.csv",
            "final_state.csv",
            "break_events.csv",
            "stress_strain.png",
            "crack_map_before_peak.png",
            "crack_map_at_peak.png",
            "crack_map_after_peak.png",
            "crack_maps_by_strain.png",
            "mean_contact_force.png",
            "failed_sample.png",
            "frames.pvd",
        ],
    );
    check_folder_and_provenance(&out, &s);
    check_crack_maps_and_mean_force(&s["analysis"], &rows);
}

/// The row of crack maps runs from before the peak to the end of the test
/// on the three maps' one colour scale, and the mean-force trend reads the
/// curve's column.
fn check_crack_maps_and_mean_force(analysis: &Value, rows: &[Vec<f64>]) {
    let maps = |key: &str| analysis[key].as_array().unwrap_or_else(|| panic!("{key}")).clone();
    let (three, row) = (maps("crack_maps"), maps("crack_map_row"));
    let stages: Vec<&str> = row.iter().map(|m| m["stage"].as_str().unwrap()).collect();
    assert_eq!(stages, ["before_peak", "before_peak", "at_peak", "after_peak", "after_peak", "after_peak"]);
    let strains: Vec<f64> = row.iter().map(|m| number(m, "strain")).collect();
    assert!(strains.windows(2).all(|w| w[1] > w[0]), "{strains:?}");
    let (last_strain, last_force) = (rows.last().unwrap()[0], rows.last().unwrap()[5]);
    assert_eq!(strains[5], last_strain, "the last map is at the end of the test");
    assert_eq!(three[2]["strain"], row[5]["strain"]);
    for m in three.iter().chain(&row) {
        assert_eq!(m["color_scale_m"], three[0]["color_scale_m"], "one colour scale for every map");
        assert_eq!(m["threshold_m"], three[0]["threshold_m"]);
        assert_eq!(number(m, "separated_fraction"), number(m, "separated") / number(m, "pairs"));
    }
    let scale = &three[0]["color_scale_m"];
    assert_eq!(scale[0], three[0]["threshold_m"], "blue at the initial mean");
    assert!(number(&row[5], "separated_fraction") > number(&row[0], "separated_fraction"));
    let force = &analysis["mean_contact_force"];
    assert_eq!(number(force, "end_n"), last_force);
    assert_eq!(number(force, "start_n"), rows[0][5]);
    assert!(number(force, "max_n") >= number(force, "at_peak_n"));
}

#[test]
fn config_prints_every_case_and_reads_back() {
    let dir = scratch("config");
    std::fs::create_dir_all(&dir).unwrap();
    for case in ["repose", "heap", "ucs-jawad", "ucs-porter", "ucs-porter-swapped"] {
        let o = Command::new(env!("CARGO_BIN_EXE_dem")).args(["config", case]).output().unwrap();
        assert!(o.status.success(), "dem config {case}");
        let text = String::from_utf8(o.stdout).unwrap();
        assert!(text.parse::<toml::Table>().is_ok(), "dem config {case} is not TOML");
    }
    // A typo in a config file is refused with the file and key named.
    let bad = dir.join("bad.toml");
    std::fs::write(&bad, "particlez = 10\n").unwrap();
    let o = Command::new(env!("CARGO_BIN_EXE_dem"))
        .args(["repose", "--config", bad.to_str().unwrap(), "--quiet"])
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(!o.status.success() && err.contains("bad.toml") && err.contains("particlez"), "{err}");
}

/// Runs `dem <args> --quick --quiet --out DIR` and asserts it succeeded.
fn run_dem(args: &[&str], out: &Path) {
    let o = Command::new(env!("CARGO_BIN_EXE_dem"))
        .args(args)
        .args(["--quick", "--quiet", "--out", out.to_str().unwrap()])
        .output()
        .expect("dem runs");
    assert!(o.status.success(), "dem {args:?} failed: {}", String::from_utf8_lossy(&o.stderr));
}

/// Runs `args` once straight through, and once interrupted twice (by
/// `--stop-after-steps` at `stops`, each time leaving a checkpoint and no
/// summary) and resumed; the outputs `files` must be the same bytes.
fn check_resume_gives_the_same_result(name: &str, args: &[&str], stops: [&str; 2], files: &[&str]) {
    let (whole, pieces) = (scratch(&format!("{name}-whole")), scratch(&format!("{name}-pieces")));
    run_dem(args, &whole);
    let interrupted = [args, &["--checkpoint-every", "0.05", "--stop-after-steps", stops[0]]].concat();
    run_dem(&interrupted, &pieces);
    assert!(pieces.join("checkpoint.bin").exists() && !pieces.join("summary.json").exists());
    run_dem(&[args, &["--resume", "--stop-after-steps", stops[1]]].concat(), &pieces);
    assert!(pieces.join("checkpoint.bin").exists() && !pieces.join("summary.json").exists());
    run_dem(&[args, &["--resume"]].concat(), &pieces);
    assert!(pieces.join("summary.json").exists() && !pieces.join("checkpoint.bin").exists());
    for f in files {
        let (a, b) = (std::fs::read(whole.join(f)).unwrap(), std::fs::read(pieces.join(f)).unwrap());
        assert!(a == b, "{name}: {f} differs after resuming");
    }
}

#[test]
fn resumed_repose_gives_the_same_result_as_an_uninterrupted_one() {
    // Stops in the settling, then in the flow (of about 12600 + 11800 steps).
    let args = ["repose", "--particles", "300"];
    let files = ["final_state.csv", "series.csv", "break_events.csv"];
    check_resume_gives_the_same_result("repose-resume", &args, ["5000", "10000"], &files);

    // A checkpoint is refused by a different config, naming the file.
    let out = scratch("repose-other-config");
    let o = Command::new(env!("CARGO_BIN_EXE_dem"))
        .args(["repose", "--particles", "300", "--quick", "--quiet", "--stop-after-steps", "10"])
        .args(["--out", out.to_str().unwrap()])
        .output()
        .unwrap();
    assert!(o.status.success());
    let o = Command::new(env!("CARGO_BIN_EXE_dem"))
        .args(["repose", "--particles", "300", "--seed", "2", "--quick", "--quiet", "--resume"])
        .args(["--out", out.to_str().unwrap()])
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(!o.status.success() && err.contains("checkpoint.bin") && err.contains("different"), "{err}");
}

#[test]
fn resumed_ucs_gives_the_same_result_as_an_uninterrupted_one() {
    // Stops while the column stands (about 3200 steps), then during the compression.
    let args = ["ucs", "--case", "jawad"];
    let files = ["final_state.csv", "series.csv", "break_events.csv", "stress_strain.csv"];
    check_resume_gives_the_same_result("ucs-resume", &args, ["3000", "3000"], &files);
}

#[test]
fn a_case_refuses_a_used_folder_and_a_damaged_checkpoint() {
    let out = scratch("case-folder");
    let dem = |extra: &[&str]| {
        Command::new(env!("CARGO_BIN_EXE_dem"))
            .args(["repose", "--particles", "300", "--quick", "--quiet", "--out", out.to_str().unwrap()])
            .args(extra)
            .output()
            .unwrap()
    };
    assert!(dem(&["--stop-after-steps", "10"]).status.success());
    let o = dem(&["--stop-after-steps", "10"]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(!o.status.success() && err.contains("--overwrite") && err.contains("--resume"), "{err}");

    let path = out.join("checkpoint.bin");
    let mut bytes = std::fs::read(&path).unwrap();
    let middle = bytes.len() / 2;
    bytes[middle] ^= 0x40;
    std::fs::write(&path, &bytes).unwrap();
    let o = dem(&["--resume"]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(!o.status.success() && err.contains("checkpoint.bin") && err.contains("checksum mismatch"), "{err}");

    std::fs::write(out.join("notes.txt"), "mine").unwrap();
    assert!(dem(&["--overwrite", "--stop-after-steps", "10"]).status.success());
    assert!(out.join("notes.txt").exists());
    assert!(dem(&["--resume", "--stop-after-steps", "10"]).status.success(), "the new checkpoint resumes");
}

#[test]
fn a_config_given_as_a_pipe_is_read_whole() {
    // `--config <(...)` is a pipe, which gives its text once, and a ucs
    // reads its config more than once (for its preset, then its keys).
    let out = scratch("piped-config");
    let script =
        "exec \"$0\" ucs --quick --config <(printf 'height_m = 0.07\\n') --out \"$1\" --stop-after-steps 1 --quiet";
    let run = Command::new("bash")
        .args(["-c", script, env!("CARGO_BIN_EXE_dem"), out.to_str().unwrap()])
        .output()
        .expect("bash runs");
    assert!(run.status.success(), "{}", String::from_utf8_lossy(&run.stderr));
    let config: toml::Table = std::fs::read_to_string(out.join("effective_config.toml")).unwrap().parse().unwrap();
    assert_eq!(config["height_m"].as_float(), Some(0.07), "the piped key is kept");
}
