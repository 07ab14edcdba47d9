//! Particle counts on the command line: a count whose memory is above the
//! available memory is refused at once, with both figures and the flag; no
//! count panics; counts too small for a case are refused naming the flag.
//! The available memory is set through `DEM_AVAILABLE_MEMORY_BYTES`, so no
//! test allocates much.

mod common;

use std::process::{Command, Output};
use std::time::{Duration, Instant};

fn scratch(name: &str) -> std::path::PathBuf {
    common::fresh_path("dem-cli-counts", name)
}

/// Runs `dem args` with `available` bytes of memory (`None`: the machine's),
/// returning its output and how long it took.
fn dem(args: &[&str], available: Option<u64>) -> (Output, Duration) {
    let mut cmd = Command::new(env!("CARGO_BIN_EXE_dem"));
    cmd.args(args).arg("--quiet");
    if let Some(bytes) = available {
        cmd.env("DEM_AVAILABLE_MEMORY_BYTES", bytes.to_string());
    }
    let start = Instant::now();
    let out = cmd.output().expect("dem runs");
    (out, start.elapsed())
}

fn refused(args: &[&str], available: Option<u64>) -> String {
    let (o, took) = dem(args, available);
    let err = String::from_utf8_lossy(&o.stderr).to_string();
    assert_eq!(o.status.code(), Some(2), "{args:?}: {err}");
    assert!(!err.contains("panicked"), "{args:?}: {err}");
    assert!(took < Duration::from_secs(1), "{args:?} took {took:?}: {err}");
    err
}

const PACK: [&str; 8] = ["pack", "--shape", "box", "--size", "0.03", "0.03", "0.03", "--porosity"];

fn pack_args<'a>(count: &'a str, out: &'a str) -> Vec<&'a str> {
    let mut args = PACK.to_vec();
    args.extend(["0.4", "--particles", count, "--out", out]);
    args
}

fn case_args<'a>(case: &'a str, count: &'a str, out: &'a str) -> Vec<&'a str> {
    vec![case, "--quick", "--particles", count, "--out", out]
}

#[test]
fn a_count_above_the_available_memory_is_refused_at_once_by_every_command() {
    let out = scratch("huge");
    let out = out.to_str().unwrap();
    let gigabyte = Some(1_000_000_000);
    let mut commands = vec![pack_args("1000000000", out)];
    for case in ["repose", "heap", "ucs"] {
        commands.push(case_args(case, "1000000000", out));
    }
    commands.push(vec!["bench", "--particles", "1000000000"]);
    for args in &commands {
        let e = refused(args, gigabyte);
        assert!(e.contains("--particles = 1000000000"), "{args:?}: {e}");
        assert!(e.contains("would need about") && e.contains(" TB ("), "{args:?}: {e}");
        assert!(e.contains("1.00 GB available"), "{args:?}: {e}");
    }
    // A count that fits is not refused.
    let mut cloud = PACK.to_vec();
    cloud.extend(["0.8", "--particles", "100", "--method", "cloud", "--out", out]);
    let (o, _) = dem(&cloud, gigabyte);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
}

#[test]
fn a_compression_test_at_real_sizes_counts_the_grains_that_fill_the_sample_and_is_refused_beyond_the_memory() {
    let out = scratch("real");
    let out = out.to_str().unwrap();
    // The jawad cylinder (37 × 80 mm) at porosity 0.3767 in grains of 0.1 mm.
    let volume = std::f64::consts::PI * 0.0185f64.powi(2) * 0.08;
    let count = ((1.0 - 0.3767) * volume / (std::f64::consts::PI / 6.0 * 1e-12)).round();
    let e = refused(&["ucs", "--real-sizes", "--out", out], Some(1_000_000_000));
    assert!(e.contains(&format!("real sizes (the grains that fill the sample) = {count}")), "{e}");
    assert!(e.contains("1.00 GB available") && e.contains("smaller `height_m`"), "{e}");
    // A count is not asked at real sizes.
    let (o, _) = dem(&["ucs", "--real-sizes", "--particles", "1000", "--out", out], None);
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(err.contains("'--real-sizes' cannot be used with '--particles"), "{err}");
    assert!(!std::path::Path::new(out).exists(), "a refused run made {out}");
    // A sample too small for the case at real sizes: 0.5 mm × 0.5 mm holds
    // 117 grains of 0.1 mm, and the refusal says to make it larger.
    let dir = common::scratch_dir("dem-cli-counts", "real-small");
    let config = dir.join("small.toml");
    std::fs::write(&config, "real_sizes = true\ndiameter_m = 0.0005\nheight_m = 0.0005\n").unwrap();
    let e = refused(&["ucs", "--config", config.to_str().unwrap(), "--out", out], None);
    assert!(e.contains("real sizes (the grains that fill the sample) = 117: the ucs case needs at least 200"), "{e}");
    assert!(e.contains("a larger sample holds more") && !e.contains("smaller"), "{e}");
}

#[test]
fn the_largest_count_is_refused_without_a_panic_even_when_the_memory_is_unknown() {
    let out = scratch("max");
    let out = out.to_str().unwrap();
    let max = u64::MAX.to_string();
    let mut commands = vec![pack_args(&max, out)];
    for case in ["repose", "heap", "ucs"] {
        commands.push(case_args(case, &max, out));
    }
    commands.push(vec!["bench", "--particles", &max]);
    commands.push(vec!["bench", "--particles", "4", "--replicate", "4294967296"]);
    for args in &commands {
        let e = refused(args, None);
        assert!(e.contains("18446744073709551615") || e.contains("--replicate"), "{args:?}: {e}");
    }
    // Where the available memory cannot be read, only counts beyond any allocation are refused.
    let mut unknown = Command::new(env!("CARGO_BIN_EXE_dem"));
    let o = unknown.args(pack_args(&max, out)).env("DEM_AVAILABLE_MEMORY_BYTES", "not a number").output().unwrap();
    let e = String::from_utf8_lossy(&o.stderr);
    assert!(o.status.code() == Some(2) && e.contains("more than any allocation can hold"), "{e}");
}

#[test]
fn counts_too_small_for_a_case_name_the_flag() {
    let out = scratch("small");
    let out = out.to_str().unwrap();
    for (case, min) in [("repose", "200"), ("heap", "200"), ("ucs", "200")] {
        for count in ["0", "1", "199"] {
            let e = refused(&case_args(case, count, out), None);
            assert!(e.contains(&format!("--particles = {count}: the {case} case needs at least {min}")), "{e}");
        }
    }
    let e = refused(&pack_args("0", out), None);
    assert!(e.contains("--particles = 0: must be at least 1"), "{e}");
    let e = refused(&["bench", "--particles", "0"], None);
    assert!(e.contains("--particles = 0"), "{e}");
}

#[test]
fn a_config_file_with_no_particles_is_named() {
    let dir = scratch("config");
    std::fs::create_dir_all(&dir).unwrap();
    let config = dir.join("repose.toml");
    std::fs::write(&config, "particles = 0\n").unwrap();
    let config = config.to_str().unwrap();
    let out = dir.join("out");
    let out = out.to_str().unwrap();
    let e = refused(&["repose", "--config", config, "--out", out], None);
    assert!(e.contains("repose.toml: particles = 0: the repose case needs at least 200"), "{e}");
    // As the base that --particles scales the pan from.
    let e = refused(&["repose", "--config", config, "--particles", "500", "--out", out], None);
    assert!(e.contains("repose.toml: particles = 0: must be at least 1"), "{e}");
}

#[test]
fn negative_numbers_reach_the_checks_of_cases_and_bench() {
    let out = scratch("negative");
    let out = out.to_str().unwrap();
    let cases: [(&[&str], &str); 6] = [
        (&["heap", "--quick", "--triad-fraction", "-0.5", "--out", out], "--triad-fraction = -0.5: must be in [0, 1]"),
        (&["heap", "--quick", "--triad-fraction", "nan", "--out", out], "--triad-fraction = NaN: must be in [0, 1]"),
        (&["repose", "--quick", "--particles", "-5", "--out", out], "invalid value '-5' for '--particles"),
        (&["ucs", "--quick", "--threads", "-1", "--out", out], "invalid value '-1' for '--threads"),
        (&["bench", "--replicate", "-2"], "invalid value '-2' for '--replicate"),
        (&["bench", "--settle-unbalanced-force", "nan"], "--settle-unbalanced-force = NaN: must be a positive"),
    ];
    for (args, expected) in cases {
        let e = refused(args, None);
        assert!(e.contains(expected), "{args:?}: {e}");
    }
}

#[test]
fn a_scene_whose_spheres_do_not_fit_is_refused_before_the_world_is_built() {
    let scene = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../examples/head_on/scene.toml");
    let out = scratch("scene");
    let args = ["run", scene.to_str().unwrap(), "--out", out.to_str().unwrap()];
    // Two spheres at 1000 B each need 2 kB.
    let e = refused(&args, Some(1500));
    assert!(e.contains("scene.toml: spheres = 2: the run would need about 2.00 kB"), "{e}");
    assert!(e.contains("more than the 1.50 kB available"), "{e}");
    assert!(!out.join("summary.json").exists());
}
