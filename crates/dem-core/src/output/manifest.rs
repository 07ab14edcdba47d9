//! `manifest.json`: the files one run wrote into its output folder, so that
//! a later run can tell that the folder holds another run's outputs, and
//! can remove exactly those files (and nothing else) when told to overwrite.
//!
//! Every writer adds a file to the manifest *before* it creates the file,
//! so the manifest of a run killed at any moment still lists everything the
//! run left. A listed file `NAME` also owns its partial forms:
//! `NAME.partial` (a [`super::SeriesWriter`] still going) and
//! `.NAME.<pid>-<n>.partial` (the temporary file of
//! [`super::write_atomically`], which only a killed process leaves behind).

use super::atomic::{partial_path, temporary_target, write_atomically, OutputError};
use serde::{Deserialize, Serialize};
use std::collections::{BTreeMap, BTreeSet};
use std::io::{self, Write};
use std::path::{Component, Path, PathBuf};

/// File name of the manifest in an output folder.
pub const MANIFEST_FILE: &str = "manifest.json";

/// Where the run that owns a folder is.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum RunStatus {
    /// Started and not ended: still going, or killed.
    #[default]
    Running,
    /// Stopped on request, leaving a checkpoint to resume from.
    Interrupted,
    /// Ended normally; its results are complete.
    Finished,
    /// Ended on a blow-up: its outputs stop there and are not a result.
    Failed,
}

/// The contents of `manifest.json`.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Manifest {
    /// Where the run is.
    pub status: RunStatus,
    /// The files, relative to the folder, parts separated by `/`.
    pub files: BTreeSet<String>,
}

impl Manifest {
    /// Reads `dir/manifest.json`; `None` when there is none.
    pub fn read(dir: &Path) -> Result<Option<Self>, OutputError> {
        let path = dir.join(MANIFEST_FILE);
        let text = match std::fs::read_to_string(&path) {
            Ok(text) => text,
            Err(e) if e.kind() == io::ErrorKind::NotFound => return Ok(None),
            Err(e) => return Err(OutputError::io(&path, e)),
        };
        let manifest: Manifest = serde_json::from_str(&text)
            .map_err(|e| OutputError::invalid(&path, format!("not a manifest of this program: {e}")))?;
        for file in &manifest.files {
            checked_path(&path, dir, file)?;
        }
        Ok(Some(manifest))
    }

    /// Starts the manifest of a new run in `dir` (created if missing), listing only itself.
    pub fn start(dir: &Path) -> Result<(), OutputError> {
        std::fs::create_dir_all(dir).map_err(|e| OutputError::io(dir, e))?;
        let manifest = Manifest { status: RunStatus::Running, files: BTreeSet::from([MANIFEST_FILE.to_string()]) };
        manifest.write(dir)
    }

    /// Adds `files` (relative to `dir`) to `dir`'s manifest, which is made
    /// if there is none; the file is rewritten only when a name is new.
    pub fn add(dir: &Path, files: &[&str]) -> Result<(), OutputError> {
        let mut manifest = Self::read(dir)?.unwrap_or_default();
        let before = manifest.files.len();
        manifest.files.insert(MANIFEST_FILE.to_string());
        for file in files {
            checked_path(&dir.join(MANIFEST_FILE), dir, file)?;
            manifest.files.insert(file.to_string());
        }
        if manifest.files.len() > before {
            manifest.write(dir)?;
        }
        Ok(())
    }

    /// Sets the status in `dir`'s manifest.
    pub fn set_status(dir: &Path, status: RunStatus) -> Result<(), OutputError> {
        let mut manifest = Self::read(dir)?.unwrap_or_default();
        manifest.files.insert(MANIFEST_FILE.to_string());
        manifest.status = status;
        manifest.write(dir)
    }

    /// Deletes `file` (relative to `dir`; it may be missing) and drops it
    /// from `dir`'s manifest.
    pub fn remove_file(dir: &Path, file: &str) -> Result<(), OutputError> {
        let path = checked_path(&dir.join(MANIFEST_FILE), dir, file)?;
        remove_if_present(&path)?;
        if let Some(mut manifest) = Self::read(dir)? {
            if manifest.files.remove(file) {
                manifest.write(dir)?;
            }
        }
        Ok(())
    }

    /// Removes every listed file of `dir` with its partial forms, then the
    /// listed files' folders that are left empty; the manifest itself goes
    /// last. Nothing that is not listed (or a partial form of a listed file)
    /// is touched. Returns how many files were removed.
    pub fn remove_listed(&self, dir: &Path) -> Result<usize, OutputError> {
        let mut removed = self.remove_temporaries(dir)?;
        let manifest_path = dir.join(MANIFEST_FILE);
        for file in self.files.iter().filter(|f| f.as_str() != MANIFEST_FILE) {
            let path = checked_path(&manifest_path, dir, file)?;
            removed += remove_if_present(&path)? as usize;
            removed += remove_if_present(&partial_path(&path))? as usize;
        }
        for folder in self.folders(dir).keys().filter(|f| f.as_path() != dir) {
            // Only an empty folder can be removed, so a user's files there are kept.
            let _ = std::fs::remove_dir(folder);
        }
        removed += remove_if_present(&manifest_path)? as usize;
        Ok(removed)
    }

    /// Removes the temporary files (`.NAME.<pid>-<n>.partial`) that a killed
    /// process left beside the listed files, keeping `NAME.partial` (a series
    /// to resume). Returns how many were removed.
    pub fn remove_temporaries(&self, dir: &Path) -> Result<usize, OutputError> {
        let mut removed = 0;
        for (folder, names) in self.folders(dir) {
            let entries = match std::fs::read_dir(&folder) {
                Ok(entries) => entries,
                Err(e) if e.kind() == io::ErrorKind::NotFound => continue,
                Err(e) => return Err(OutputError::io(&folder, e)),
            };
            for entry in entries {
                let entry = entry.map_err(|e| OutputError::io(&folder, e))?;
                let name = entry.file_name();
                let owner = name.to_str().and_then(temporary_target);
                if owner.is_some_and(|owner| names.contains(owner)) {
                    removed += remove_if_present(&entry.path())? as usize;
                }
            }
        }
        Ok(removed)
    }

    /// The listed files' names grouped by the folder that holds them.
    fn folders(&self, dir: &Path) -> BTreeMap<PathBuf, BTreeSet<String>> {
        let mut folders: BTreeMap<PathBuf, BTreeSet<String>> = BTreeMap::new();
        for file in &self.files {
            let path = dir.join(file);
            if let (Some(parent), Some(name)) = (path.parent(), path.file_name().and_then(|n| n.to_str())) {
                folders.entry(parent.to_path_buf()).or_default().insert(name.to_string());
            }
        }
        folders
    }

    fn write(&self, dir: &Path) -> Result<(), OutputError> {
        let path = dir.join(MANIFEST_FILE);
        let text = serde_json::to_string_pretty(self).map_err(|e| OutputError::invalid(&path, e.to_string()))?;
        write_atomically(&path, |out| {
            out.write_all(text.as_bytes())?;
            out.write_all(b"\n")
        })
    }
}

/// `dir/file`, once `file` is known to be a plain relative path inside `dir`
/// (no `..`, no root), so a manifest can never name a file elsewhere.
fn checked_path(manifest: &Path, dir: &Path, file: &str) -> Result<PathBuf, OutputError> {
    let relative = Path::new(file);
    let plain = relative.components().all(|c| matches!(c, Component::Normal(_)));
    if file.is_empty() || !plain {
        return Err(OutputError::invalid(manifest, format!("`{file}` is not a file inside the output folder")));
    }
    Ok(dir.join(relative))
}

/// Removes `path` if it exists; true when it did.
fn remove_if_present(path: &Path) -> Result<bool, OutputError> {
    match std::fs::remove_file(path) {
        Ok(()) => Ok(true),
        Err(e) if e.kind() == io::ErrorKind::NotFound => Ok(false),
        Err(e) => Err(OutputError::io(path, e)),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::output::test_dir;

    #[test]
    fn lists_files_and_removes_only_them() {
        let dir = test_dir("manifest");
        Manifest::start(&dir).unwrap();
        Manifest::add(&dir, &["series.csv", "vtk/particles_000000.vtp"]).unwrap();
        std::fs::create_dir_all(dir.join("vtk")).unwrap();
        for f in ["series.csv.partial", "vtk/particles_000000.vtp", "vtk/.particles_000000.vtp.77-3.partial"] {
            std::fs::write(dir.join(f), "x").unwrap();
        }
        // A user's files, including ones that look like partials of unlisted files.
        for f in ["notes.txt", ".notes.txt.77-3.partial", "vtk/mine.vtp"] {
            std::fs::write(dir.join(f), "mine").unwrap();
        }
        let manifest = Manifest::read(&dir).unwrap().unwrap();
        assert_eq!(manifest.status, RunStatus::Running);
        assert_eq!(manifest.files.len(), 3);

        assert_eq!(manifest.remove_temporaries(&dir).unwrap(), 1);
        assert!(dir.join("series.csv.partial").exists(), "a series to resume is kept");
        assert_eq!(manifest.remove_listed(&dir).unwrap(), 3);
        let mut left: Vec<String> = walk(&dir);
        left.sort();
        assert_eq!(left, [".notes.txt.77-3.partial", "notes.txt", "vtk/mine.vtp"]);
    }

    #[test]
    fn remove_file_drops_it_and_bad_paths_are_refused() {
        let dir = test_dir("manifest_remove");
        Manifest::add(&dir, &["checkpoint.bin"]).unwrap();
        std::fs::write(dir.join("checkpoint.bin"), "x").unwrap();
        Manifest::remove_file(&dir, "checkpoint.bin").unwrap();
        assert!(!dir.join("checkpoint.bin").exists());
        Manifest::set_status(&dir, RunStatus::Finished).unwrap();
        let manifest = Manifest::read(&dir).unwrap().unwrap();
        assert_eq!(manifest.files, BTreeSet::from([MANIFEST_FILE.to_string()]));
        assert_eq!(manifest.status, RunStatus::Finished);

        for bad in ["../outside.txt", "/etc/passwd", ""] {
            assert!(Manifest::add(&dir, &[bad]).is_err(), "{bad} accepted");
        }
        std::fs::write(dir.join(MANIFEST_FILE), r#"{"status":"finished","files":["../x"]}"#).unwrap();
        let e = Manifest::read(&dir).unwrap_err().to_string();
        assert!(e.contains("manifest.json") && e.contains("../x"), "{e}");
    }

    fn walk(dir: &Path) -> Vec<String> {
        let mut out = Vec::new();
        for entry in std::fs::read_dir(dir).unwrap() {
            let path = entry.unwrap().path();
            let name = path.strip_prefix(dir).unwrap().to_string_lossy().into_owned();
            if path.is_dir() {
                out.extend(walk(&path).into_iter().map(|f| format!("{name}/{f}")));
            } else {
                out.push(name);
            }
        }
        out
    }
}
