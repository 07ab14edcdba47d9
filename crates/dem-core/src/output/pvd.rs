//! ParaView `.pvd` collection: the index of a time series of VTK files.

use std::io::Write;
use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};

use super::atomic::{write_atomically, OutputError};
use super::csv::RoundTrip;
use super::vtk::escape;

/// One data file of a [`PvdCollection`].
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct PvdEntry {
    /// Simulation time of the file (s).
    pub time: f64,
    /// Name of the part the file belongs to (e.g. `particles`, `contacts`,
    /// `walls`); each part is one block in ParaView.
    pub part: String,
    /// File name, relative to the directory of the `.pvd` file.
    pub file: String,
}

/// Index of a time series of VTK files, written as a `.pvd` file that
/// ParaView opens as one time-dependent dataset.
///
/// The `.pvd` file is rewritten (atomically) whenever entries are added, so
/// it can be opened at any moment of a run. Files of several parts written
/// at one time (particles, contacts, walls) become blocks of one multiblock
/// dataset: the `part` attribute is the index of the part in order of first
/// appearance, and the `name` attribute its name. Each part should get an
/// entry at every output time, as ParaView shows for a time only the files
/// recorded at that time.
///
/// The collection is `Serialize`/`Deserialize` so a checkpoint can store it;
/// after restoring, call [`PvdCollection::resume`] with the checkpoint time.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct PvdCollection {
    path: PathBuf,
    entries: Vec<PvdEntry>,
}

impl PvdCollection {
    /// An empty collection to be written to `path` (usually ending in
    /// `.pvd`). Nothing is written until the first entry is added.
    pub fn new(path: impl Into<PathBuf>) -> Self {
        Self { path: path.into(), entries: Vec::new() }
    }

    /// Path of the `.pvd` file.
    pub fn path(&self) -> &Path {
        &self.path
    }

    /// Entries in the order they were added.
    pub fn entries(&self) -> &[PvdEntry] {
        &self.entries
    }

    /// Part names in order of first appearance (their `part` index).
    pub fn parts(&self) -> Vec<&str> {
        let mut parts: Vec<&str> = Vec::new();
        for e in &self.entries {
            if !parts.contains(&e.part.as_str()) {
                parts.push(&e.part);
            }
        }
        parts
    }

    /// Records `file` (relative to the `.pvd` file's directory) as part
    /// `part` at time `time` (s) and rewrites the `.pvd` file.
    pub fn add(&mut self, time: f64, part: &str, file: &str) -> Result<(), OutputError> {
        self.add_frame(time, &[(part, file)])
    }

    /// Records several `(part, file)` pairs at one time `time` (s) and
    /// rewrites the `.pvd` file once. Nothing is recorded if an entry is
    /// invalid (non-finite time, empty part or file name).
    pub fn add_frame(&mut self, time: f64, files: &[(&str, &str)]) -> Result<(), OutputError> {
        if !time.is_finite() {
            return Err(OutputError::invalid(&self.path, format!("time {time} is not finite")));
        }
        if let Some((part, file)) = files.iter().find(|(p, f)| p.is_empty() || f.is_empty()) {
            return Err(OutputError::invalid(
                &self.path,
                format!("empty part or file name in entry (`{part}`, `{file}`)"),
            ));
        }
        self.entries.extend(files.iter().map(|&(part, file)| PvdEntry {
            time,
            part: part.to_owned(),
            file: file.to_owned(),
        }));
        self.write()
    }

    /// Continues the collection at `path` (the `.pvd` file of the folder a
    /// run is resumed in, which may not be the one it started in), dropping
    /// the entries after time `after_time` (s), as for a run restarted from a
    /// checkpoint at that time, and rewrites the `.pvd` file (unless there
    /// is neither an entry nor a file).
    pub fn resume(&mut self, path: impl Into<PathBuf>, after_time: f64) -> Result<(), OutputError> {
        self.path = path.into();
        self.entries.retain(|e| e.time <= after_time);
        if self.entries.is_empty() && !self.path.exists() {
            return Ok(());
        }
        self.write()
    }

    /// Writes the `.pvd` file atomically.
    pub fn write(&self) -> Result<(), OutputError> {
        let parts = self.parts();
        write_atomically(&self.path, |out| {
            out.write_all(b"<?xml version=\"1.0\"?>\n")?;
            out.write_all(b"<VTKFile type=\"Collection\" version=\"0.1\" byte_order=\"LittleEndian\">\n")?;
            out.write_all(b"  <Collection>\n")?;
            for e in &self.entries {
                let index = parts.iter().position(|p| *p == e.part).unwrap_or(0);
                writeln!(
                    out,
                    "    <DataSet timestep=\"{}\" group=\"\" part=\"{index}\" name=\"{}\" file=\"{}\"/>",
                    RoundTrip(e.time),
                    escape(&e.part),
                    escape(&e.file)
                )?;
            }
            out.write_all(b"  </Collection>\n</VTKFile>\n")
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::output::test_dir;

    #[test]
    fn lists_entries_in_order_and_resumes() {
        let dir = test_dir("pvd");
        let path = dir.join("run.pvd");
        let mut pvd = PvdCollection::new(&path);
        assert!(!path.exists());
        pvd.add(0.0, "particles", "particles_0.vtp").unwrap();
        let first = std::fs::read_to_string(&path).unwrap();
        assert_eq!(first.matches("<DataSet").count(), 1);
        pvd.add_frame(0.0, &[("contacts", "contacts_0.vtp"), ("walls", "walls_0.vtp")]).unwrap();
        pvd.add_frame(0.1, &[("particles", "particles_1.vtp"), ("contacts", "c&1.vtp")]).unwrap();
        assert!(pvd.add(f64::NAN, "particles", "x.vtp").is_err());
        assert_eq!(pvd.entries().len(), 5);
        assert_eq!(pvd.parts(), ["particles", "contacts", "walls"]);

        let xml = std::fs::read_to_string(&path).unwrap();
        let expected = [
            ("0", "0", "particles_0.vtp"),
            ("0", "1", "contacts_0.vtp"),
            ("0", "2", "walls_0.vtp"),
            ("0.1", "0", "particles_1.vtp"),
            ("0.1", "1", "c&amp;1.vtp"),
        ];
        let lines: Vec<&str> = xml.lines().filter(|l| l.contains("<DataSet")).collect();
        assert_eq!(lines.len(), expected.len());
        for (line, (t, part, file)) in lines.iter().zip(expected) {
            assert!(line.contains(&format!("timestep=\"{t}\"")), "{line}");
            assert!(line.contains(&format!("part=\"{part}\"")), "{line}");
            assert!(line.contains(&format!("file=\"{file}\"")), "{line}");
        }
        assert!(xml.ends_with("</Collection>\n</VTKFile>\n"));

        // Checkpoint round trip, then restart from t = 0.
        let json = serde_json::to_string(&pvd).unwrap();
        let mut restored: PvdCollection = serde_json::from_str(&json).unwrap();
        assert_eq!(restored, pvd);
        let moved = dir.join("moved.pvd");
        restored.resume(&moved, 0.05).unwrap();
        assert_eq!(restored.entries().len(), 3);
        assert_eq!(restored.path(), moved);
        let xml = std::fs::read_to_string(&moved).unwrap();
        assert_eq!(xml.matches("<DataSet").count(), 3);
        assert!(!xml.contains("particles_1.vtp"));
        assert_eq!(std::fs::read_to_string(&path).unwrap().matches("<DataSet").count(), 5, "the old file is left");
    }
}
