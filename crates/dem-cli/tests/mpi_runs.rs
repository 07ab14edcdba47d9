//! `dem run` and the cases on several MPI ranks (feature `mpi`; needs
//! `mpirun` on the PATH, as `.ci/mpi.sh` installs it): the same output
//! files, byte for byte, on 1, 2 and 3 ranks (a cemented column, a scene
//! with a clump, the repose, ucs and triaxial cases), but for VTK frames,
//! which several ranks write in pieces that hold, point for point, the
//! frame of one rank; a run stopped on 2 ranks (each saving its piece of
//! the checkpoint) and resumed on 3 ends where the uninterrupted one does;
//! `dem pack` on 2 and 3 ranks writes the packing of one; and what cannot
//! run on several ranks is refused with a message, never a hang.
#![cfg(feature = "mpi")]

mod common;

use common::{examples, fresh_path};
use std::path::Path;
use std::process::{Command, Output, Stdio};
use std::time::{Duration, Instant};

/// What no run may take longer than (a hang fails the test instead).
const LIMIT: Duration = Duration::from_secs(300);

/// `dem args` on `ranks` ranks: under `mpirun` (two or more), or alone.
fn dem_on(ranks: usize, args: &[&str]) -> Output {
    dem_on_with(ranks, args, &[])
}

/// [`dem_on`] with the environment variables `env` set on every rank.
fn dem_on_with(ranks: usize, args: &[&str], env: &[(&str, &str)]) -> Output {
    let dem = env!("CARGO_BIN_EXE_dem");
    let mut command = if ranks == 1 {
        Command::new(dem)
    } else {
        let mut c = Command::new("mpirun");
        // Root in CI containers; more ranks than cores on a 2-core machine.
        c.args(["--allow-run-as-root", "--oversubscribe", "-n", &ranks.to_string()]);
        for (name, _) in env {
            c.args(["-x", name]);
        }
        c.arg(dem);
        c
    };
    command.envs(env.iter().copied());
    command.args(args).args(["--quiet", "--threads", "1"]);
    let mut child = command.stdout(Stdio::piped()).stderr(Stdio::piped()).spawn().expect("mpirun or dem starts");
    let started = Instant::now();
    while child.try_wait().expect("the run").is_none() {
        if started.elapsed() > LIMIT {
            let _ = child.kill();
            panic!("{ranks} ranks, {args:?}: no end after {LIMIT:?}");
        }
        std::thread::sleep(Duration::from_millis(50));
    }
    child.wait_with_output().expect("the run's output")
}

fn ok(output: Output, what: &str) -> Output {
    assert!(output.status.success(), "{what}: {}\n{}", output.status, String::from_utf8_lossy(&output.stderr));
    output
}

/// The files of a run that must be the same whatever the ranks (the
/// summary holds the wall time and the manifest the file list only).
const SAME_FILES: [&str; 8] = [
    "series.csv",
    "final_state.csv",
    "break_events.csv",
    "frames.pvd",
    "vtk/particles_000001.vtp",
    "vtk/contacts_000002.vtp",
    "vtk/particles_000003.vtp",
    "vtk/walls_000003.vtp",
];

fn assert_same_files(a: &Path, b: &Path, what: &str) {
    for f in SAME_FILES {
        assert!(same_file(a, b, Path::new(f)), "{what}: {f} differs from the run on one rank");
    }
}

/// A frame's particles or contacts on several ranks: a `.pvtp` file and its
/// pieces, where one rank writes one `.vtp` (the frame written before the
/// world is shared out is one `.vtp` on any number of ranks).
fn on_ranks(dir: &Path, file: &Path) -> std::path::PathBuf {
    let pieces = file.with_extension("pvtp");
    match dir.join(&pieces).exists() {
        true => pieces,
        false => file.to_path_buf(),
    }
}

/// True when `file` of the run on one rank in `a` holds what the run on
/// several in `b` holds: the same bytes, but for VTK frames written in
/// pieces, which hold the same points and lines (in rank order), and the
/// `frames.pvd` and `manifest.json` that name them.
fn same_file(a: &Path, b: &Path, file: &Path) -> bool {
    use dem_core::output::vtk_read::{line_rows, point_rows};
    let read = |dir: &Path, f: &Path| std::fs::read(dir.join(f)).unwrap_or_else(|e| panic!("{f:?}: {e}"));
    let name = file.file_name().map(|n| n.to_string_lossy().into_owned()).unwrap_or_default();
    if name == "frames.pvd" {
        let many = String::from_utf8(read(b, file)).expect("text").replace(".pvtp\"", ".vtp\"");
        return read(a, file) == many.into_bytes();
    }
    if name == "manifest.json" {
        let json = |dir: &Path| serde_json::from_slice::<serde_json::Value>(&read(dir, file)).expect("JSON");
        let (one, mut many) = (json(a), json(b));
        let files: std::collections::BTreeSet<String> = many["files"]
            .as_array()
            .expect("a list")
            .iter()
            .map(|f| f.as_str().expect("a name"))
            .filter(|f| !is_piece(Path::new(f)))
            .map(|f| f.replace(".pvtp", ".vtp"))
            .collect();
        many["files"] = serde_json::json!(files);
        return one == many;
    }
    let many = on_ranks(b, file);
    if many.extension().is_none_or(|e| e != "pvtp") {
        return read(a, file) == read(b, file);
    }
    let rows = if name.contains("contacts_") { line_rows } else { point_rows };
    let sorted = |path: std::path::PathBuf| {
        let mut rows = rows(&path).unwrap_or_else(|e| panic!("{e}"));
        rows.sort();
        rows
    };
    sorted(a.join(file)) == sorted(b.join(many))
}

fn summary(out: &Path) -> serde_json::Value {
    serde_json::from_slice(&std::fs::read(out.join("summary.json")).expect("summary.json")).expect("JSON")
}

#[test]
fn a_crushed_column_gives_the_same_files_on_one_two_and_three_ranks() {
    // Its series has the sample columns of the middle third of the column
    // (stress, fabric, porosity), which spans the slabs of every rank.
    let scene = examples().join("mpi/column.toml");
    let scene = scene.to_str().unwrap();
    let one = fresh_path("mpi", "one");
    ok(dem_on(1, &["run", scene, "--out", one.to_str().unwrap()]), "one rank");
    let s = summary(&one);
    assert!(s["bonds_broken"].as_u64().unwrap() > 50, "bonds break: {s}");
    let series = std::fs::read_to_string(one.join("series.csv")).expect("series.csv");
    assert!(series.lines().next().is_some_and(|h| h.contains(",stress_zz_pa,")), "the sample's columns");
    for ranks in [2, 3] {
        let out = fresh_path("mpi", &format!("ranks{ranks}"));
        ok(dem_on(ranks, &["run", scene, "--out", out.to_str().unwrap()]), &format!("{ranks} ranks"));
        assert_same_files(&one, &out, &format!("{ranks} ranks"));
        let t = summary(&out);
        assert_eq!(t["bonds_broken"], s["bonds_broken"]);
        assert_eq!(t["bonds_initial"], s["bonds_initial"]);
        assert_eq!(t["steps"], s["steps"]);
    }

    // Stopped on 2 ranks after cementation, each saving its piece of the
    // checkpoint; stopped again on 2, which replaces the pieces; resumed on
    // 3: the same files as the uninterrupted run, and no checkpoint left.
    let resumed = fresh_path("mpi", "resumed");
    let r = resumed.to_str().unwrap();
    let stopped = ok(dem_on(2, &["run", scene, "--out", r, "--stop-after-steps", "2500"]), "stopped");
    assert!(String::from_utf8_lossy(&stopped.stderr).contains("--resume"), "told how to go on");
    let first = checkpoint_pieces(&resumed);
    assert_eq!(first, ["checkpoint_0000002500_p0.bin", "checkpoint_0000002500_p1.bin"], "a piece per rank");
    assert_listed(&resumed, &first);
    ok(dem_on(2, &["run", scene, "--out", r, "--resume", "--stop-after-steps", "1000"]), "stopped again");
    let second = checkpoint_pieces(&resumed);
    assert_eq!(second, ["checkpoint_0000003500_p0.bin", "checkpoint_0000003500_p1.bin"], "the earlier pieces removed");
    assert_listed(&resumed, &second);
    ok(dem_on(3, &["run", scene, "--out", r, "--resume"]), "resumed on 3 ranks");
    assert_same_files(&one, &resumed, "stopped on 2 ranks twice, resumed on 3");
    assert!(checkpoint_pieces(&resumed).is_empty() && !resumed.join("checkpoint.bin").exists(), "no checkpoint left");

    // A piece of a frame or of the checkpoint lost or damaged: the resume
    // is refused, naming it.
    let lost = fresh_path("mpi", "lost");
    let l = lost.to_str().unwrap();
    ok(dem_on(2, &["run", scene, "--out", l, "--stop-after-steps", "2500"]), "stopped");
    let refusal = || {
        let refused = dem_on(2, &["run", scene, "--out", l, "--resume"]);
        assert!(!refused.status.success(), "refused");
        String::from_utf8_lossy(&refused.stderr).into_owned()
    };
    let frame_piece = lost.join("vtk/particles_000001_p1.vtp");
    let kept = std::fs::read(&frame_piece).expect("the frame's piece of rank 1");
    std::fs::remove_file(&frame_piece).expect("removed");
    let message = refusal();
    assert!(message.contains("particles_000001_p1.vtp") && message.contains("missing"), "{message}");
    std::fs::write(&frame_piece, kept).expect("put back");
    let piece = lost.join("checkpoint_0000002500_p1.bin");
    let mut bytes = std::fs::read(&piece).expect("the checkpoint's piece of rank 1");
    let middle = bytes.len() / 2;
    bytes[middle] ^= 0x10;
    std::fs::write(&piece, &bytes).expect("damaged");
    let message = refusal();
    assert!(message.contains("checkpoint_0000002500_p1.bin") && message.contains("checksum"), "{message}");
    std::fs::remove_file(&piece).expect("removed");
    let message = refusal();
    assert!(message.contains("checkpoint_0000002500_p1.bin") && message.contains("missing"), "{message}");
}

/// The pieces of the checkpoint in `dir`, by name.
fn checkpoint_pieces(dir: &Path) -> Vec<String> {
    let mut names: Vec<String> = std::fs::read_dir(dir)
        .expect("the folder")
        .map(|e| e.expect("an entry").file_name().to_string_lossy().into_owned())
        .filter(|name| name.starts_with("checkpoint_") && name.ends_with(".bin"))
        .collect();
    names.sort();
    names
}

/// `dir`'s manifest lists the files `names`.
fn assert_listed(dir: &Path, names: &[String]) {
    let manifest: serde_json::Value =
        serde_json::from_slice(&std::fs::read(dir.join("manifest.json")).expect("manifest.json")).expect("JSON");
    let listed: Vec<&str> = manifest["files"].as_array().expect("a list").iter().filter_map(|f| f.as_str()).collect();
    assert!(names.iter().all(|n| listed.contains(&n.as_str())), "{names:?} in {listed:?}");
}

#[test]
fn what_cannot_run_on_several_ranks_is_refused() {
    // Two spheres 2 mm apart: no room for two slabs of the ghost layer.
    let head_on = examples().join("head_on/scene.toml");
    let out = fresh_path("mpi", "head_on");
    let refused = dem_on(2, &["run", head_on.to_str().unwrap(), "--out", out.to_str().unwrap()]);
    assert!(!refused.status.success());
    let message = String::from_utf8_lossy(&refused.stderr);
    assert!(message.contains("2 ranks") && message.contains("at most 1"), "{message}");

    // The memory estimate is per node: with 4 MB, one rank holds the
    // column's 1536 spheres (1.5 MB), two ranks on one node do not (rank 0
    // holds the whole world, and each rank its part), and every rank says so.
    let column = examples().join("mpi/column.toml");
    let memory = [("DEM_AVAILABLE_MEMORY_BYTES", "4000000")];
    let out = fresh_path("mpi", "memory");
    let o = out.to_str().unwrap();
    let one = dem_on_with(1, &["run", column.to_str().unwrap(), "--out", o, "--stop-after-steps", "10"], &memory);
    ok(one, "one rank fits");
    let out = fresh_path("mpi", "memory-two");
    let refused = dem_on_with(2, &["run", column.to_str().unwrap(), "--out", out.to_str().unwrap()], &memory);
    assert!(!refused.status.success());
    let message = String::from_utf8_lossy(&refused.stderr);
    assert!(message.contains("on 2 ranks would need about") && message.contains("(ranks [0, 1])"), "{message}");
    assert!(
        message.contains("rank 0 builds and holds the whole world") && message.contains("4.00 MB available"),
        "{message}"
    );
    assert!(!out.exists(), "nothing written");

    // At real sizes the whole jawad cylinder (1.02e8 grains of 0.1 mm) is
    // weighed per node before anything is packed: no rank holds the whole
    // world, so rank 0 is charged what only it keeps of the sample.
    let memory = [("DEM_AVAILABLE_MEMORY_BYTES", "1000000000")];
    let out = fresh_path("mpi", "real-sizes");
    let refused = dem_on_with(2, &["ucs", "--real-sizes", "--out", out.to_str().unwrap()], &memory);
    assert!(!refused.status.success());
    let message = String::from_utf8_lossy(&refused.stderr);
    assert!(message.contains("real sizes (the grains that fill the sample) = 102395724"), "{message}");
    assert!(
        message.contains("on 2 ranks would need about") && message.contains("rank 0 holds what only it keeps"),
        "{message}"
    );
    assert!(!out.exists(), "nothing written");

    // Deposition is not made on several ranks.
    let out = fresh_path("mpi", "pack");
    let deposit = ["pack", "--method", "deposit", "--diameter", "0.012", "--height", "0.036", "--particles", "100"];
    let refused = dem_on(2, &[&deposit[..], &["--out", out.to_str().unwrap()]].concat());
    assert!(!refused.status.success());
    let message = String::from_utf8_lossy(&refused.stderr);
    assert!(message.contains("--method = deposit") && message.contains("several ranks"), "{message}");
    assert!(!out.exists(), "nothing written");

    // A case packs on every rank once rank 0 has claimed the folder: a
    // folder that holds another run's outputs is refused, on every rank.
    let taken = fresh_path("mpi", "taken");
    std::fs::create_dir_all(&taken).unwrap();
    std::fs::write(taken.join("series.csv"), "t\n").unwrap();
    let refused = dem_on(2, &["ucs", "--quick", "--out", taken.to_str().unwrap()]);
    assert!(!refused.status.success());
    let message = String::from_utf8_lossy(&refused.stderr);
    assert!(message.contains("outputs of another run"), "{message}");

    // A sample built on the ranks bonds the grains in contact only.
    let config = fresh_path("mpi", "reach.toml");
    std::fs::create_dir_all(config.parent().unwrap()).unwrap();
    std::fs::write(&config, "[cementation]\ndetection_factor = 1.05\n").unwrap();
    let out = fresh_path("mpi", "reach");
    let args = ["ucs", "--quick", "--config", config.to_str().unwrap(), "--out", out.to_str().unwrap()];
    let refused = dem_on(2, &args);
    assert!(!refused.status.success());
    let message = String::from_utf8_lossy(&refused.stderr);
    assert!(message.contains("cementation.detection_factor = 1.05: on several ranks"), "{message}");
    assert!(!out.exists(), "nothing written");
}

/// `dem pack` on 2 and 3 ranks, each rank growing only its part of the
/// grains, writes the packing of one rank, byte for byte, and its summary
/// but for the wall time.
#[test]
fn a_packing_on_two_and_three_ranks_is_the_packing_of_one() {
    let pack = |ranks: usize| {
        let out = fresh_path("mpi", &format!("pack-{ranks}"));
        let o = out.to_str().unwrap();
        let args = ["pack", "--diameter", "0.012", "--height", "0.036", "--particles", "1500", "--porosity", "0.4"];
        ok(dem_on(ranks, &[&args[..], &["--out", o]].concat()), &format!("pack on {ranks} ranks"));
        let mut summary = summary(&out);
        summary.as_object_mut().unwrap().remove("wall_time_s");
        (std::fs::read(out.join("packing.csv")).unwrap(), summary)
    };
    let one = pack(1);
    assert_eq!(one.0.iter().filter(|&&b| b == b'\n').count(), 1501, "a header and 1500 spheres");
    for ranks in [2, 3] {
        let (csv, summary) = pack(ranks);
        assert!(csv == one.0, "packing.csv on {ranks} ranks differs from one rank's");
        assert_eq!(summary, one.1, "summary.json on {ranks} ranks");
    }
}

/// Every file in `dir` and its subfolders, by path relative to it, as a
/// run on one rank names them: without the pieces of VTK frames, and their
/// `.pvtp` files named as `.vtp` files ([`same_file`]).
fn files_in(dir: &Path) -> Vec<std::path::PathBuf> {
    let mut files = Vec::new();
    let mut folders = vec![dir.to_path_buf()];
    while let Some(folder) = folders.pop() {
        for entry in std::fs::read_dir(&folder).expect("a folder") {
            let path = entry.expect("an entry").path();
            if path.is_dir() {
                folders.push(path);
            } else if !is_piece(&path) {
                let file = path.strip_prefix(dir).expect("inside");
                files.push(if file.extension().is_some_and(|e| e == "pvtp") {
                    file.with_extension("vtp")
                } else {
                    file.to_path_buf()
                });
            }
        }
    }
    files.sort();
    files
}

/// A piece of a VTK frame, `…_p<rank>.vtp`.
fn is_piece(path: &Path) -> bool {
    let stem = path.file_stem().map(|s| s.to_string_lossy().into_owned()).unwrap_or_default();
    stem.rsplit_once("_p").is_some_and(|(_, rank)| !rank.is_empty() && rank.bytes().all(|b| b.is_ascii_digit()))
}

/// The same files in `a` and `b`, byte for byte: every CSV and plot, and
/// VTK frames that hold the same ([`same_file`]). Each `summary.json`
/// differs in its wall times and output folder only: its headline figures
/// are compared as `figures` names them.
fn assert_same_case_files(a: &Path, b: &Path, figures: &[&str], what: &str) {
    let (files, others) = (files_in(a), files_in(b));
    assert_eq!(files, others, "{what}: the same files");
    assert!(files.len() > 10, "{what}: {files:?}");
    for f in &files {
        if f.file_name().is_some_and(|n| n == "summary.json") {
            continue;
        }
        assert!(same_file(a, b, f), "{what}: {f:?} differs");
    }
    let (s, t) = (summary(a), summary(b));
    for figure in figures {
        assert!(!s[figure].is_null(), "{what}: {figure} in summary.json");
        assert_eq!(s[figure], t[figure], "{what}: {figure}");
    }
}

#[test]
fn the_cases_give_the_same_files_on_one_and_two_ranks() {
    // repose: a wall removed under the grains' weight; ucs: a cemented
    // column cracked by a moving platen; triaxial: six servo walls on a box
    // whose grains every rank holds; a sweep of heaps (of one heap of
    // triads here): a command that runs cases in turn, in folders of its own.
    let cases: [(&str, &[&str], &[&str]); 4] = [
        ("repose", &[], &["angle_of_repose_deg", "particles_remaining", "steps"]),
        ("ucs", &[], &["peak_stress_pa", "strain_at_peak", "bonds_broken_tensile", "steps"]),
        ("triaxial", &[], &["particles", "bonds_initial", "steps"]),
        ("heap", &["--triad-fractions", "1"], &["triad_fractions", "trends"]),
    ];
    for (case, options, figures) in cases {
        let (one, two) = (fresh_path("mpi", &format!("{case}1")), fresh_path("mpi", &format!("{case}2")));
        let (one_s, two_s) = (one.to_str().unwrap(), two.to_str().unwrap());
        ok(dem_on(1, &[&[case, "--quick", "--out", one_s], options].concat()), &format!("{case} on one rank"));
        ok(dem_on(2, &[&[case, "--quick", "--out", two_s], options].concat()), &format!("{case} on two ranks"));
        assert_same_case_files(&one, &two, figures, &format!("{case} on two ranks"));
        if case == "ucs" {
            // Stopped on 2 ranks while loading, resumed on 3.
            let resumed = fresh_path("mpi", "ucs-resumed");
            let r = resumed.to_str().unwrap();
            ok(dem_on(2, &["ucs", "--quick", "--out", r, "--stop-after-steps", "9000"]), "ucs stopped");
            // On 3 ranks rank 0 puts the whole world together from the 2
            // pieces: without the memory for it, refused, naming the 2
            // ranks on which it needs none, and the checkpoint is kept.
            let little = [("DEM_AVAILABLE_MEMORY_BYTES", "100000")];
            let refused = dem_on_with(3, &["ucs", "--quick", "--out", r, "--resume"], &little);
            let message = String::from_utf8_lossy(&refused.stderr);
            assert!(!refused.status.success(), "refused: {message}");
            assert!(message.contains("whole world together") && message.contains("mpirun -n 2"), "{message}");
            assert_eq!(checkpoint_pieces(&resumed).len(), 2, "the pieces are kept");
            ok(dem_on(3, &["ucs", "--quick", "--out", r, "--resume"]), "ucs resumed on 3 ranks");
            assert_same_case_files(&one, &resumed, figures, "ucs stopped on 2 ranks, resumed on 3");
            // Stopped on 2 ranks while standing, resumed on 2: each rank
            // takes up its own piece of the checkpoint.
            let resumed = fresh_path("mpi", "ucs-resumed-2");
            let r = resumed.to_str().unwrap();
            ok(dem_on(2, &["ucs", "--quick", "--out", r, "--stop-after-steps", "300"]), "ucs stopped");
            ok(dem_on(2, &["ucs", "--quick", "--out", r, "--resume"]), "ucs resumed on 2 ranks");
            assert_same_case_files(&one, &resumed, figures, "ucs stopped on 2 ranks, resumed on 2");
        }
    }
}

#[test]
fn a_scene_with_a_clump_and_a_wall_removed_gives_the_same_files_on_two_ranks() {
    // examples/features: a spinning triad, two held spheres bonded at t = 0
    // and pulled apart, a wall removed at 0.2 s, a cloud from a CSV file.
    let scene = examples().join("features/scene.toml");
    let (one, two) = (fresh_path("mpi", "features1"), fresh_path("mpi", "features2"));
    ok(dem_on(1, &["run", scene.to_str().unwrap(), "--out", one.to_str().unwrap()]), "one rank");
    ok(dem_on(2, &["run", scene.to_str().unwrap(), "--out", two.to_str().unwrap()]), "two ranks");
    for f in ["series.csv", "final_state.csv", "break_events.csv", "vtk/particles_000005.vtp"] {
        assert!(same_file(&one, &two, Path::new(f)), "{f} differs between one and two ranks");
    }
    assert!(two.join("vtk/particles_000005_p1.vtp").is_file(), "the frame in pieces");
    assert_eq!(summary(&two)["clumps"], 1);
}

#[test]
fn without_mpirun_the_mpi_build_runs_as_one_rank() {
    let head_on = examples().join("head_on/scene.toml");
    let out = fresh_path("mpi", "alone");
    ok(dem_on(1, &["run", head_on.to_str().unwrap(), "--out", out.to_str().unwrap()]), "one rank");
    assert_eq!(summary(&out)["particles"], 2);
}
