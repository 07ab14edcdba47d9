//! The output folder of one run (`dem run` and the cases).
//!
//! - A new run [`claim`]s its folder: a folder that holds another run's
//!   outputs (a `manifest.json`, or files this program writes) is refused,
//!   unless `--overwrite` is given, which first removes exactly the files
//!   that run's manifest lists. The new run's manifest then lists every file
//!   it writes, before it writes it ([`dem_core::output::manifest`]).
//! - A resumed run [`reopen`]s its folder: the checkpoint must be there, and
//!   the temporary files of a killed process are removed.
//! - Checkpoints are saved and loaded here, stamped with the program
//!   version, the law and the input's fingerprint.

use crate::error::CliError;
use crate::provenance::PROGRAM_VERSION;
use dem_contact::ContactLaw;
use dem_core::checkpoint::{self, Stamp};
use dem_core::domain::{whole_of_saved, SavedPart};
use dem_core::output::{write_atomically, Manifest, RunStatus, MANIFEST_FILE};
use dem_core::{CoreError, World};
use serde::{de::DeserializeOwned, Serialize};
use std::path::{Path, PathBuf};

/// File name of the checkpoint in an output folder.
pub const CHECKPOINT: &str = "checkpoint.bin";

/// Files that only a run of this program writes: a folder holding one of
/// them (and no manifest, as before manifests existed) holds another run's outputs.
const KNOWN_OUTPUTS: &[&str] = &[
    MANIFEST_FILE,
    CHECKPOINT,
    "summary.json",
    "series.csv",
    "series.csv.partial",
    "final_state.csv",
    "break_events.csv",
    "frames.pvd",
    "packing.csv",
    "profile.csv",
    "stress_strain.csv",
];

/// Claims `dir` (created if missing) for a new run and starts its manifest.
/// With `overwrite`, the files listed by the manifest already there are
/// removed first, and nothing else.
pub fn claim(dir: &Path, overwrite: bool) -> Result<(), CliError> {
    match Manifest::read(dir)? {
        Some(earlier) => {
            // A run that failed before writing anything left only its manifest.
            let outputs = earlier.files.iter().find(|f| f.as_str() != MANIFEST_FILE && dir.join(f).exists());
            if let Some(found) = outputs.filter(|_| !overwrite) {
                return Err(taken(dir, found));
            }
            earlier.remove_listed(dir)?;
        }
        None => {
            if let Some(found) = KNOWN_OUTPUTS.iter().find(|f| dir.join(f).exists()).filter(|_| !overwrite) {
                return Err(taken(dir, found));
            }
        }
    }
    Manifest::start(dir)?;
    Ok(())
}

/// The refusal of a folder that holds another run's outputs (`found` is one of them).
fn taken(dir: &Path, found: &str) -> CliError {
    let resume = if dir.join(CHECKPOINT).exists() { ", --resume to continue the run saved there," } else { "" };
    CliError::Message(format!(
        "{}: this folder holds the outputs of another run ({found}); use --overwrite to replace them{resume} \
         or another --out",
        dir.display()
    ))
}

/// Reopens `dir` to resume the run saved there; returns the checkpoint's path.
pub fn reopen(dir: &Path) -> Result<PathBuf, CliError> {
    let path = dir.join(CHECKPOINT);
    if !path.is_file() {
        return Err(CliError::Message(format!(
            "{}: no checkpoint to resume from (a run removes it when it ends); run without --resume to start over",
            path.display()
        )));
    }
    if let Some(manifest) = Manifest::read(dir)? {
        manifest.remove_temporaries(dir)?;
    }
    Ok(path)
}

/// The stamp of a checkpoint of this program, with the law named `law`, on
/// an input of fingerprint `input_digest`.
pub fn stamp(law: &str, input_digest: u64) -> Stamp {
    Stamp { program_version: PROGRAM_VERSION.to_string(), law: law.to_string(), input_digest }
}

/// Loads the checkpoint at `path`, which must carry `stamp`; a refusal says
/// how to start over.
pub fn load_checkpoint<T: DeserializeOwned>(path: &Path, stamp: &Stamp) -> Result<T, CliError> {
    checkpoint::load(path, stamp).map_err(|e| match e {
        e @ CoreError::Checkpoint { .. } => cannot_resume(e),
        e => e.into(),
    })
}

/// A refusal to resume (`reason`), with how to start over instead.
pub fn cannot_resume(reason: impl std::fmt::Display) -> CliError {
    CliError::Message(format!("{reason}; run with --overwrite instead of --resume to start over"))
}

/// Saves `state` as the checkpoint of the run in `dir`.
pub fn save_checkpoint<T: Serialize>(dir: &Path, state: &T, stamp: &Stamp) -> Result<(), CliError> {
    Manifest::add(dir, &[CHECKPOINT])?;
    checkpoint::save(state, stamp, &dir.join(CHECKPOINT))?;
    Ok(())
}

/// File name of rank `rank`'s piece of the checkpoint of step `step` of a
/// run on several ranks (beside [`CHECKPOINT`], which then holds the run
/// without its spheres and names the pieces). The step is in the name so
/// that a crash while the pieces are saved leaves the earlier checkpoint whole.
pub fn checkpoint_piece(step: u64, rank: usize) -> String {
    format!("checkpoint_{step:010}_p{rank}.bin")
}

/// On how many ranks the checkpoint in `dir` was saved, read from the
/// pieces its manifest lists ([`checkpoint_piece`]) without opening them:
/// those of the earliest step listed (a later step's are listed only while
/// they are being saved, before `checkpoint.bin` names them). `None` when
/// no piece is listed: saved on one rank, or no checkpoint (or manifest).
pub fn checkpoint_ranks(dir: &Path) -> Option<usize> {
    let manifest = Manifest::read(dir).ok().flatten()?;
    let mut pieces = manifest.files.iter().filter_map(|name| piece_step_and_rank(name)).peekable();
    let earliest = pieces.peek()?.0;
    Some(pieces.take_while(|&(step, _)| step == earliest).count())
}

/// The step and rank of a piece's file name ([`checkpoint_piece`]).
fn piece_step_and_rank(name: &str) -> Option<(u64, usize)> {
    let (step, rank) = name.strip_prefix("checkpoint_")?.strip_suffix(".bin")?.split_once("_p")?;
    Some((step.parse().ok()?, rank.parse().ok()?))
}

/// Lists the pieces of a checkpoint in the manifest of `dir`, before they are written.
pub fn list_pieces(dir: &Path, pieces: &[String]) -> Result<(), CliError> {
    let names: Vec<&str> = pieces.iter().map(String::as_str).collect();
    Manifest::add(dir, &names)?;
    Ok(())
}

/// Removes the pieces of an earlier checkpoint from `dir` (and its manifest).
pub fn remove_pieces(dir: &Path, pieces: &[String]) -> Result<(), CliError> {
    for name in pieces {
        Manifest::remove_file(dir, name)?;
    }
    Ok(())
}

/// The whole world of a checkpoint saved on several ranks: `frame`, the
/// world without its spheres that `checkpoint.bin` holds, and the pieces
/// named `pieces` in `dir`, each checked as a checkpoint is (stamp,
/// checksum) and against the frame (step, rank, rank count).
pub fn load_pieces<L: ContactLaw>(
    dir: &Path,
    pieces: &[String],
    frame: World<L>,
    stamp: &Stamp,
) -> Result<World<L>, CliError>
where
    L::State: DeserializeOwned,
{
    let mut parts: Vec<SavedPart<L::State>> = Vec::with_capacity(pieces.len());
    for name in pieces {
        let path = dir.join(name);
        if !path.is_file() {
            return Err(cannot_resume(format!(
                "{}: this piece of the checkpoint of step {} on {} ranks is missing",
                path.display(),
                frame.step_count(),
                pieces.len()
            )));
        }
        parts.push(load_checkpoint(&path, stamp)?);
    }
    whole_of_saved(frame, parts).map_err(|e| cannot_resume(format!("{}: {e}", dir.join(CHECKPOINT).display())))
}

/// Marks the run in `dir` as stopped on request (its checkpoint is left).
pub fn interrupted(dir: &Path) -> Result<(), CliError> {
    Manifest::set_status(dir, RunStatus::Interrupted)?;
    Ok(())
}

/// Removes the checkpoint of the run in `dir`, which has ended, and its `pieces`.
pub fn remove_checkpoint(dir: &Path, pieces: &[String]) -> Result<(), CliError> {
    Manifest::remove_file(dir, CHECKPOINT)?;
    remove_pieces(dir, pieces)
}

/// Writes `contents` to `dir/name` atomically, listed in the manifest first.
pub fn write_file(dir: &Path, name: &str, contents: &[u8]) -> Result<(), CliError> {
    Manifest::add(dir, &[name])?;
    write_atomically(&dir.join(name), |out| std::io::Write::write_all(out, contents))?;
    Ok(())
}

/// Writes `value` as pretty JSON to `dir/name`, listed in the manifest first.
pub fn write_json(dir: &Path, name: &str, value: &impl Serialize) -> Result<(), CliError> {
    let text = serde_json::to_string_pretty(value).map_err(|e| CliError::Message(e.to_string()))?;
    write_file(dir, name, text.as_bytes())
}

/// Writes `summary.json` into `dir` and marks the run [`finished`].
pub fn write_summary(dir: &Path, summary: &impl Serialize) -> Result<(), CliError> {
    write_json(dir, "summary.json", summary)?;
    finished(dir)
}

/// Writes the `summary.json` of a run that blew up into `dir` and marks it
/// [`RunStatus::Failed`].
pub fn write_failed_summary(dir: &Path, summary: &impl Serialize) -> Result<(), CliError> {
    write_json(dir, "summary.json", summary)?;
    Manifest::set_status(dir, RunStatus::Failed)?;
    Ok(())
}

/// True when the run in `dir` ended normally ([`write_summary`]): with
/// `--resume`, a finished part of a larger run is read back, not run again.
pub fn is_finished(dir: &Path) -> Result<bool, CliError> {
    Ok(Manifest::read(dir)?.is_some_and(|m| m.status == RunStatus::Finished))
}

/// The `summary.json` in `dir`, read as `T`; a file that is not one is
/// refused as a folder to resume from (`what`: what it should have been).
pub fn read_summary<T: DeserializeOwned>(dir: &Path, what: &str) -> Result<T, CliError> {
    let path = dir.join("summary.json");
    let text = std::fs::read_to_string(&path).map_err(|e| CliError::Message(format!("{}: {e}", path.display())))?;
    serde_json::from_str(&text).map_err(|e| cannot_resume(format!("{}: not {what}: {e}", path.display())))
}

/// Marks the run in `dir` as ended normally, its results complete.
pub fn finished(dir: &Path) -> Result<(), CliError> {
    Manifest::set_status(dir, RunStatus::Finished)?;
    Ok(())
}

/// Lists `files` (relative to `dir`) in the manifest before they are written
/// by a writer that does not list its own (plots, tables of the analysis).
pub fn will_write(dir: &Path, files: &[&str]) -> Result<(), CliError> {
    Manifest::add(dir, files)?;
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_ranks_of_a_checkpoint_are_those_of_its_earliest_pieces_listed() {
        let dir = std::env::temp_dir().join(format!("dem-run-folder-test-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        Manifest::start(&dir).unwrap();
        assert_eq!(checkpoint_ranks(&dir), None, "no pieces: saved on one rank");
        // Saved on 3 ranks at step 900; the pieces of step 1200 on 2 ranks are being saved.
        let pieces: Vec<String> =
            (0..3).map(|r| checkpoint_piece(900, r)).chain((0..2).map(|r| checkpoint_piece(1200, r))).collect();
        list_pieces(&dir, &pieces).unwrap();
        Manifest::add(&dir, &[CHECKPOINT, "series.csv"]).unwrap();
        assert_eq!(checkpoint_ranks(&dir), Some(3));
        assert_eq!(piece_step_and_rank(&checkpoint_piece(12, 10)), Some((12, 10)));
        assert_eq!(piece_step_and_rank("checkpoint.bin"), None);
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
