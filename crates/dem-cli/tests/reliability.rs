//! Issue 13, items 2, 3, 4 and 8, end to end on small scenes: checkpoints
//! are verified, a resume writes into the folder it is given, output
//! folders are never mixed, and every summary says where it came from.

mod common;

use serde_json::Value;
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::process::{Command, Output};

/// Two beads colliding: 20000 steps of two spheres, no frames.
fn head_on() -> PathBuf {
    common::examples().join("head_on/scene.toml")
}

/// A clump, a bond, a CSV cloud, wall removal and VTK frames.
fn features() -> PathBuf {
    common::examples().join("features/scene.toml")
}

fn scratch(name: &str) -> PathBuf {
    common::scratch_dir("dem-reliability", name)
}

/// `dem run SCENE --out OUT EXTRA…`.
fn run(scene: &Path, out: &Path, extra: &[&str]) -> Output {
    let mut args = vec!["run", scene.to_str().unwrap(), "--out", out.to_str().unwrap()];
    args.extend_from_slice(extra);
    common::dem_quiet(&args)
}

fn run_ok(scene: &Path, out: &Path, extra: &[&str]) {
    let o = run(scene, out, extra);
    assert!(o.status.success(), "dem run failed: {}", String::from_utf8_lossy(&o.stderr));
}

/// The error of a run that must fail.
fn run_err(scene: &Path, out: &Path, extra: &[&str]) -> String {
    let o = run(scene, out, extra);
    let err = String::from_utf8_lossy(&o.stderr).into_owned();
    assert!(!o.status.success(), "dem run {extra:?} into {} was accepted", out.display());
    assert!(!err.contains("panicked"), "{err}");
    err
}

/// Every file under `dir` (relative, `/`-separated) with its bytes.
fn snapshot(dir: &Path) -> BTreeMap<String, Vec<u8>> {
    let mut files = BTreeMap::new();
    let mut stack = vec![dir.to_path_buf()];
    while let Some(d) = stack.pop() {
        for entry in std::fs::read_dir(&d).unwrap() {
            let path = entry.unwrap().path();
            if path.is_dir() {
                stack.push(path);
            } else {
                let name = path.strip_prefix(dir).unwrap().to_string_lossy().replace('\\', "/");
                files.insert(name, std::fs::read(&path).unwrap());
            }
        }
    }
    files
}

/// Copies the folder `from` to `to` (as `cp -a`).
fn copy_dir(from: &Path, to: &Path) {
    for (name, bytes) in snapshot(from) {
        let path = to.join(&name);
        std::fs::create_dir_all(path.parent().unwrap()).unwrap();
        std::fs::write(path, bytes).unwrap();
    }
}

fn manifest(dir: &Path) -> Value {
    serde_json::from_str(&std::fs::read_to_string(dir.join("manifest.json")).unwrap()).unwrap()
}

fn listed(dir: &Path) -> Vec<String> {
    manifest(dir)["files"].as_array().unwrap().iter().map(|f| f.as_str().unwrap().to_string()).collect()
}

/// A head-on run stopped after 5000 of its 20000 steps, leaving a checkpoint.
fn interrupted_head_on(name: &str) -> PathBuf {
    let out = scratch(name);
    run_ok(&head_on(), &out, &["--stop-after-steps", "5000"]);
    assert!(out.join("checkpoint.bin").is_file());
    out
}

// Item 2: checkpoints are verified.

#[test]
fn damaged_checkpoints_are_refused_by_their_checksum() {
    let good = std::fs::read(interrupted_head_on("ckp-damage").join("checkpoint.bin")).unwrap();
    let middle = good.len() / 2;
    let mut flipped = good.clone();
    flipped[middle] ^= 0x01;
    let mut zeroed = good.clone();
    zeroed[middle..middle + 64].fill(0);
    let junk = [&good[..], b"some junk appended"].concat();
    let truncated = good[..good.len() - 100].to_vec();
    for (fault, bytes, says) in [
        ("flipped byte", flipped, "corrupt"),
        ("64 zeroed bytes", zeroed, "corrupt"),
        ("junk appended", junk, "18 bytes of junk"),
        ("truncated", truncated, "truncated"),
    ] {
        let out = interrupted_head_on("ckp-fault");
        std::fs::write(out.join("checkpoint.bin"), &bytes).unwrap();
        let err = run_err(&head_on(), &out, &["--resume"]);
        assert!(
            err.contains("checkpoint.bin") && err.contains("checksum mismatch") && err.contains(says),
            "{fault}: {err}"
        );
        assert!(!out.join("final_state.csv").exists() && !out.join("summary.json").exists(), "{fault}: it ran");
    }
}

#[test]
fn checkpoints_of_another_law_scene_version_or_format_are_refused() {
    let text = std::fs::read_to_string(head_on()).unwrap();
    let dir = scratch("ckp-other");

    let bonded = dir.join("parallel_bond.toml");
    let law = "\n[law]\nkind = \"parallel_bond\"\n[law.parallel_bond.cement.default]\n\
               normal_stiffness_per_area_pa_m = 1.0e12\nshear_stiffness_per_area_pa_m = 1.0e12\n\
               tensile_strength_pa = 1.0e6\nshear_strength_pa = 1.0e6\n";
    std::fs::write(&bonded, text.clone() + law).unwrap();
    let err = run_err(&bonded, &interrupted_head_on("ckp-law"), &["--resume"]);
    assert!(
        err.contains("checkpoint was written by law `cohesive_frictional`, this run uses `parallel_bond`"),
        "{err}"
    );

    let faster = dir.join("faster.toml");
    std::fs::write(&faster, text.replace("velocity = [0.5, 0.0, 0.0]", "velocity = [0.6, 0.0, 0.0]")).unwrap();
    let err = run_err(&faster, &interrupted_head_on("ckp-scene"), &["--resume"]);
    assert!(err.contains("different scene or configuration"), "{err}");

    // A header forged as by another version: same layout, checksum made anew.
    let out = interrupted_head_on("ckp-version");
    let bytes = std::fs::read(out.join("checkpoint.bin")).unwrap();
    let ours = format!("\"program_version\":\"{}\"", env!("CARGO_PKG_VERSION"));
    let theirs = format!("\"program_version\":\"{}\"", "9".repeat(env!("CARGO_PKG_VERSION").len()));
    let header_len = u32::from_le_bytes(bytes[12..16].try_into().unwrap()) as usize;
    let header = String::from_utf8(bytes[16..16 + header_len].to_vec()).unwrap();
    assert!(header.contains(&ours), "{header}");
    let mut forged = [&bytes[..16], header.replace(&ours, &theirs).as_bytes(), &bytes[16 + header_len..]].concat();
    let crc = crc32fast::hash(&forged[12..]);
    forged[8..12].copy_from_slice(&crc.to_le_bytes());
    std::fs::write(out.join("checkpoint.bin"), &forged).unwrap();
    let err = run_err(&head_on(), &out, &["--resume"]);
    assert!(err.contains("written by program version 9") && err.contains(env!("CARGO_PKG_VERSION")), "{err}");

    // The format before this one.
    let mut old = bytes.clone();
    old[..8].copy_from_slice(b"DEMCKP04");
    std::fs::write(out.join("checkpoint.bin"), &old).unwrap();
    let err = run_err(&head_on(), &out, &["--resume"]);
    assert!(err.contains("format version 04"), "{err}");
}

// Item 3: resume writes where it is told.

#[test]
fn resume_of_a_copied_or_moved_folder_writes_there_only() {
    let whole = scratch("resume-whole");
    run_ok(&features(), &whole, &[]);
    let a = scratch("resume-a");
    run_ok(&features(), &a, &["--stop-after-steps", "20000"]);

    // cp -a A B; resume into B: every output lands in B, A is untouched.
    let b = scratch("resume-b");
    copy_dir(&a, &b);
    let before = snapshot(&a);
    run_ok(&features(), &b, &["--resume"]);
    assert!(snapshot(&a) == before, "resuming in the copy changed the original");
    for f in ["final_state.csv", "series.csv", "break_events.csv"] {
        assert!(std::fs::read(whole.join(f)).unwrap() == std::fs::read(b.join(f)).unwrap(), "{f} differs");
    }
    assert!(!b.join("checkpoint.bin").exists() && b.join("summary.json").exists());
    let pvd = std::fs::read_to_string(b.join("frames.pvd")).unwrap();
    let frames: Vec<&str> = pvd.split("file=\"").skip(1).map(|s| s.split('"').next().unwrap()).collect();
    assert_eq!(frames.len(), std::fs::read_to_string(whole.join("frames.pvd")).unwrap().matches("file=").count());
    assert!(frames.iter().all(|f| b.join(f).is_file()), "frames.pvd of B names files B lacks");

    // mv A M; resume in M.
    let m = scratch("resume-moved");
    std::fs::remove_dir(&m).unwrap();
    std::fs::rename(&a, &m).unwrap();
    run_ok(&features(), &m, &["--resume"]);
    assert!(std::fs::read(whole.join("final_state.csv")).unwrap() == std::fs::read(m.join("final_state.csv")).unwrap());
}

#[test]
fn resume_without_the_series_so_far_is_refused() {
    let out = interrupted_head_on("resume-no-series");
    std::fs::remove_file(out.join("series.csv.partial")).unwrap();
    let err = run_err(&head_on(), &out, &["--resume"]);
    assert!(err.contains("series.csv.partial") && err.contains("missing"), "{err}");
    assert!(out.join("checkpoint.bin").exists() && !out.join("series.csv").exists());

    // A series cut short (rows lost) is refused too.
    let out = interrupted_head_on("resume-short-series");
    let series = std::fs::read_to_string(out.join("series.csv.partial")).unwrap();
    let header = series.lines().next().unwrap();
    std::fs::write(out.join("series.csv.partial"), format!("{header}\n")).unwrap();
    let err = run_err(&head_on(), &out, &["--resume"]);
    assert!(err.contains("series.csv.partial") && err.contains("rows are missing"), "{err}");

    // No checkpoint at all.
    let err = run_err(&head_on(), &scratch("resume-nothing"), &["--resume"]);
    assert!(err.contains("checkpoint.bin") && err.contains("no checkpoint"), "{err}");
}

// Item 4: output folders are never mixed.

#[test]
fn a_second_run_into_a_used_folder_is_refused() {
    let out = scratch("second-run");
    run_ok(&head_on(), &out, &[]);
    let before = snapshot(&out);
    let err = run_err(&head_on(), &out, &[]);
    assert!(err.contains(out.to_str().unwrap()) && err.contains("--overwrite") && err.contains("--out"), "{err}");
    assert!(snapshot(&out) == before, "the refused run changed the folder");

    // A folder of an older run, without manifest, is recognised by its files.
    std::fs::remove_file(out.join("manifest.json")).unwrap();
    let err = run_err(&head_on(), &out, &[]);
    assert!(err.contains("outputs of another run"), "{err}");
    // --resume and --overwrite together make no sense.
    let err = run_err(&head_on(), &out, &["--resume", "--overwrite"]);
    assert!(err.contains("--overwrite") && err.contains("--resume"), "{err}");
}

#[test]
fn overwrite_removes_the_listed_files_and_nothing_else() {
    let out = scratch("overwrite");
    run_ok(&features(), &out, &[]);
    assert_eq!(manifest(&out)["status"], "finished");
    let mut first = listed(&out);
    first.sort();
    let mut present: Vec<String> = snapshot(&out).into_keys().collect();
    present.sort();
    assert_eq!(first, present, "the manifest lists exactly the files of the run");
    assert!(first.iter().filter(|f| f.starts_with("vtk/")).count() > 10);

    std::fs::write(out.join("notes.txt"), "mine").unwrap();
    std::fs::write(out.join("vtk/mine.vtp"), "mine too").unwrap();
    // A run without frames replaces one with frames: none of the old frames stays.
    run_ok(&head_on(), &out, &["--overwrite"]);
    let files: Vec<String> = snapshot(&out).into_keys().collect();
    assert!(files.contains(&"notes.txt".to_string()) && files.contains(&"vtk/mine.vtp".to_string()));
    assert!(!out.join("frames.pvd").exists() && !out.join("vtk/particles_000000.vtp").exists());
    let second = listed(&out);
    for f in files.iter().filter(|f| !f.contains("mine") && *f != "notes.txt") {
        assert!(second.contains(f), "{f} is not in the manifest");
    }
}

#[test]
fn a_killed_run_leaves_only_listed_files_and_overwrite_cleans_them() {
    let out = scratch("killed");
    let mut child = Command::new(env!("CARGO_BIN_EXE_dem"))
        .args(["run", features().to_str().unwrap(), "--out", out.to_str().unwrap(), "--quiet"])
        .spawn()
        .unwrap();
    std::thread::sleep(std::time::Duration::from_millis(300));
    let _ = child.kill();
    let _ = child.wait();
    if !out.join("manifest.json").exists() {
        assert!(snapshot(&out).is_empty(), "killed before its manifest, yet it wrote files");
        return;
    }
    // Also what a kill in the middle of an atomic write (of the listed frames.pvd) leaves.
    std::fs::write(out.join(".frames.pvd.4242-7.partial"), "half").unwrap();
    let names = listed(&out);
    for f in snapshot(&out).into_keys() {
        let owner = f.trim_end_matches(".partial");
        let owned = names.iter().any(|n| {
            let (dir, file) = n.rsplit_once('/').map_or(("", n.as_str()), |(d, f)| (d, f));
            let (fdir, fname) = owner.rsplit_once('/').map_or(("", owner), |(d, f)| (d, f));
            dir == fdir && (fname == file || fname.starts_with(&format!(".{file}.")))
        });
        assert!(owned, "{f} is neither listed nor a partial form of a listed file ({names:?})");
    }
    run_ok(&head_on(), &out, &["--overwrite"]);
    let left: Vec<String> = snapshot(&out).into_keys().collect();
    assert!(left.iter().all(|f| !f.ends_with(".partial") && !f.starts_with("vtk/")), "{left:?}");
}

#[test]
fn a_resume_removes_what_a_killed_process_left() {
    let out = interrupted_head_on("killed-resume");
    assert_eq!(manifest(&out)["status"], "interrupted");
    std::fs::write(out.join(".break_events.csv.4242-8.partial"), "half").unwrap();
    run_ok(&head_on(), &out, &["--resume"]);
    assert!(snapshot(&out).keys().all(|f| !f.ends_with(".partial")));
    assert_eq!(manifest(&out)["status"], "finished");
}

// Item 8: results say where they came from.

#[test]
fn summary_holds_the_provenance_and_the_folder_a_copy_of_the_scene() {
    let out = scratch("provenance");
    run_ok(&features(), &out, &["--threads", "1"]);
    let summary: Value = serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    let p = &summary["provenance"];
    assert_eq!(p["program_version"], env!("CARGO_PKG_VERSION"));
    let commit = p["git_commit"].as_str().unwrap();
    assert!(commit == "unknown" || (commit.len() == 40 && commit.bytes().all(|b| b.is_ascii_hexdigit())), "{commit}");
    let line: Vec<&str> = p["command_line"].as_array().unwrap().iter().map(|a| a.as_str().unwrap()).collect();
    assert!(line.contains(&"run") && line.contains(&out.to_str().unwrap()) && line.contains(&"--threads"), "{line:?}");
    assert_eq!(p["seed"], 1);
    assert_eq!(p["threads"], 1);
    assert!(p["input_files"]["scene"].as_str().unwrap().ends_with("scene.toml"));
    assert!(p["input_files"]["particles_csv"].as_str().unwrap().ends_with("cloud.csv"));
    assert_eq!(p["input_copy"], "effective_scene.toml");
    assert_eq!(std::fs::read(out.join("effective_scene.toml")).unwrap(), std::fs::read(features()).unwrap());
}

#[test]
fn pack_writes_a_manifest_and_refuses_a_used_folder() {
    let out = scratch("pack");
    let args = ["pack", "--shape", "box", "--size", "0.01", "0.01", "0.01", "--particles", "50", "--psd", "mono"];
    let args: Vec<&str> = args.iter().copied().chain(["--porosity", "0.6", "--out", out.to_str().unwrap()]).collect();
    let o = common::dem_quiet(&args);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let mut files = listed(&out);
    files.sort();
    assert_eq!(files, ["manifest.json", "packing.csv", "summary.json"]);
    let o = common::dem_quiet(&args);
    assert!(!o.status.success() && String::from_utf8_lossy(&o.stderr).contains("--overwrite"));
    let o = common::dem_quiet(&[&args[..], &["--overwrite"]].concat());
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
}
