//! Checkpoints: the whole state of a run in one binary file, so a run can be
//! resumed and gives the same result as an uninterrupted one.
//!
//! A checkpoint is verified before its state is read back: a file that is
//! not a checkpoint of this format, that was damaged (a flipped byte, zeroed
//! bytes, truncated, junk appended), or that belongs to another program
//! version, another contact law or another input is refused, and the error
//! ([`CheckpointError`]) says which check failed.
//!
//! Layout (integers little-endian):
//!
//! | bytes | what |
//! | --- | --- |
//! | 0..8 | `DEMCKP` and the format version as two digits ([`FORMAT_VERSION`]) |
//! | 8..12 | CRC-32 of every byte after these four |
//! | 12..16 | length H of the header, bytes |
//! | 16..16+H | the header, JSON: the [`Stamp`] and the body's length |
//! | 16+H.. | the body: the state, postcard |
//!
//! Files are written atomically: a crash while saving keeps the previous one.

use crate::error::CoreError;
use crate::output::write_atomically;
use serde::{de::DeserializeOwned, Deserialize, Serialize};
use std::io::Write;
use std::path::Path;

/// First bytes of every checkpoint file, before the format version.
const MAGIC: &[u8; 6] = b"DEMCKP";
/// Version of the layout and of the body's encoding, two ASCII digits.
pub const FORMAT_VERSION: &[u8; 2] = b"09";
/// Bytes before the header: magic, version, checksum, header length.
const PREAMBLE: usize = 16;

/// What ties a checkpoint to the runs that may continue it; every field must
/// match for a resume.
#[derive(Clone, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct Stamp {
    /// Version of the program that wrote it (`CARGO_PKG_VERSION`).
    pub program_version: String,
    /// Name of the contact law ([`dem_contact::law::NamedLaw::KIND`]).
    pub law: String,
    /// Fingerprint of the scene or config the run was made from.
    pub input_digest: u64,
}

/// The header: the stamp, and the body's length to tell a truncated file
/// from one with junk appended.
#[derive(Serialize, Deserialize)]
struct Header {
    #[serde(flatten)]
    stamp: Stamp,
    body_bytes: u64,
}

/// Why a checkpoint was refused.
#[derive(Debug, thiserror::Error)]
pub enum CheckpointError {
    /// The file does not start with `DEMCKP`.
    #[error("not a checkpoint (bad magic: the file does not start with `DEMCKP`)")]
    NotACheckpoint,
    /// The file is a checkpoint of another format version.
    #[error("checkpoint format version {found}, this program reads version {expected}")]
    FormatVersion {
        /// The version in the file.
        found: String,
        /// The version this program writes and reads.
        expected: String,
    },
    /// The checksum does not match: the file was damaged after it was written.
    #[error("checksum mismatch: {0}")]
    Checksum(String),
    /// Another version of the program wrote it.
    #[error("checkpoint was written by program version {found}, this is version {expected}")]
    ProgramVersion {
        /// The version that wrote the checkpoint.
        found: String,
        /// This program's version.
        expected: String,
    },
    /// A run with another contact law wrote it.
    #[error("checkpoint was written by law `{found}`, this run uses `{expected}`")]
    Law {
        /// The checkpoint's law.
        found: String,
        /// This run's law.
        expected: String,
    },
    /// A run of another scene or config wrote it.
    #[error("this checkpoint was made from a different scene or configuration")]
    Input,
}

/// Saves `state` (a world, or a runner holding one) to `path`, stamped with `stamp`.
pub fn save<T: Serialize>(state: &T, stamp: &Stamp, path: &Path) -> Result<(), CoreError> {
    let body = postcard::to_stdvec(state).map_err(|e| io_error(path, &e))?;
    let header = Header { stamp: stamp.clone(), body_bytes: body.len() as u64 };
    let header = serde_json::to_vec(&header).map_err(|e| io_error(path, &e))?;
    let header_len = (header.len() as u32).to_le_bytes();
    let mut crc = crc32fast::Hasher::new();
    for part in [&header_len[..], &header, &body] {
        crc.update(part);
    }
    write_atomically(path, |out| {
        out.write_all(MAGIC)?;
        out.write_all(FORMAT_VERSION)?;
        out.write_all(&crc.finalize().to_le_bytes())?;
        out.write_all(&header_len)?;
        out.write_all(&header)?;
        out.write_all(&body)
    })
    .map_err(|e| io_error(path, &e))
}

/// Loads a state saved by [`save`], after checking the file and that its
/// stamp equals `expected`.
pub fn load<T: DeserializeOwned>(path: &Path, expected: &Stamp) -> Result<T, CoreError> {
    let bytes = std::fs::read(path).map_err(|e| io_error(path, &e))?;
    let refused = |source| CoreError::Checkpoint { path: path.display().to_string(), source };
    let (header, body) = verified_parts(&bytes).map_err(refused)?;
    check_stamp(&header.stamp, expected).map_err(refused)?;
    postcard::from_bytes(body).map_err(|e| io_error(path, &format!("checkpoint body does not decode: {e}")))
}

/// The header and body of a checkpoint, once the magic, the format version
/// and the checksum are right.
fn verified_parts(bytes: &[u8]) -> Result<(Header, &[u8]), CheckpointError> {
    if !bytes.starts_with(MAGIC) {
        return Err(CheckpointError::NotACheckpoint);
    }
    if bytes.len() < PREAMBLE {
        return Err(CheckpointError::Checksum(format!("the file is truncated ({} bytes)", bytes.len())));
    }
    let version = &bytes[MAGIC.len()..MAGIC.len() + 2];
    if version != FORMAT_VERSION {
        return Err(CheckpointError::FormatVersion {
            found: String::from_utf8_lossy(version).into_owned(),
            expected: String::from_utf8_lossy(FORMAT_VERSION).into_owned(),
        });
    }
    let stored = u32::from_le_bytes(bytes[8..12].try_into().expect("4 bytes"));
    let header_len = u32::from_le_bytes(bytes[12..16].try_into().expect("4 bytes")) as usize;
    let header_end = PREAMBLE.saturating_add(header_len).min(bytes.len());
    let header: Option<Header> = serde_json::from_slice(&bytes[PREAMBLE..header_end]).ok();
    if crc32fast::hash(&bytes[12..]) != stored {
        return Err(CheckpointError::Checksum(damage(header.as_ref(), bytes.len() - header_end)));
    }
    let header = header.ok_or_else(|| CheckpointError::Checksum("the header does not decode".into()))?;
    Ok((header, &bytes[header_end..]))
}

/// What a checksum mismatch most likely means, from the body's length.
fn damage(header: Option<&Header>, body_len: usize) -> String {
    match header.map(|h| h.body_bytes) {
        Some(expected) if (body_len as u64) < expected => {
            format!("the file is truncated (body of {body_len} bytes, {expected} written)")
        }
        Some(expected) if (body_len as u64) > expected => {
            format!("{} bytes of junk after the end of the checkpoint", body_len as u64 - expected)
        }
        _ => "the file is corrupt (bytes were changed after it was written)".into(),
    }
}

/// Refuses a stamp that differs from `expected`, naming the first field that does.
fn check_stamp(found: &Stamp, expected: &Stamp) -> Result<(), CheckpointError> {
    if found.program_version != expected.program_version {
        return Err(CheckpointError::ProgramVersion {
            found: found.program_version.clone(),
            expected: expected.program_version.clone(),
        });
    }
    if found.law != expected.law {
        return Err(CheckpointError::Law { found: found.law.clone(), expected: expected.law.clone() });
    }
    if found.input_digest != expected.input_digest {
        return Err(CheckpointError::Input);
    }
    Ok(())
}

fn io_error(path: &Path, e: &dyn std::fmt::Display) -> CoreError {
    CoreError::Io { path: path.display().to_string(), message: e.to_string() }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn stamp() -> Stamp {
        Stamp { program_version: "1.2.3".into(), law: "cohesive_frictional".into(), input_digest: 42 }
    }

    /// A saved checkpoint of some numbers, its bytes and its path.
    fn saved(name: &str) -> (Vec<f64>, Vec<u8>, std::path::PathBuf) {
        let path = std::env::temp_dir().join(format!("dem-core-checkpoint-{}-{name}.bin", std::process::id()));
        let state: Vec<f64> = (0..500).map(|i| i as f64 * 0.1).collect();
        save(&state, &stamp(), &path).unwrap();
        let bytes = std::fs::read(&path).unwrap();
        (state, bytes, path)
    }

    fn refusal(path: &Path, expected: &Stamp) -> String {
        let e = load::<Vec<f64>>(path, expected).unwrap_err().to_string();
        assert!(e.contains(&path.display().to_string()), "the message names the file: {e}");
        e
    }

    #[test]
    fn round_trip() {
        let (state, _, path) = saved("ok");
        assert_eq!(load::<Vec<f64>>(&path, &stamp()).unwrap(), state);
    }

    #[test]
    fn damaged_files_are_refused_with_the_checksum() {
        let (_, bytes, path) = saved("damaged");
        for (what, at) in [("in the body", bytes.len() - 100), ("in the header", 30), ("in the checksum", 9)] {
            let mut flipped = bytes.clone();
            flipped[at] ^= 0x10;
            std::fs::write(&path, &flipped).unwrap();
            let e = refusal(&path, &stamp());
            assert!(e.contains("checksum mismatch"), "flipped byte {what}: {e}");
        }
        let mut zeroed = bytes.clone();
        let middle = bytes.len() - 2000;
        zeroed[middle..middle + 64].fill(0);
        std::fs::write(&path, &zeroed).unwrap();
        assert!(refusal(&path, &stamp()).contains("corrupt"));
        std::fs::write(&path, &bytes[..bytes.len() - 7]).unwrap();
        assert!(refusal(&path, &stamp()).contains("truncated"));
        std::fs::write(&path, [&bytes[..], b"junk"].concat()).unwrap();
        assert!(refusal(&path, &stamp()).contains("4 bytes of junk"));
        std::fs::write(&path, &bytes[..5]).unwrap();
        assert!(refusal(&path, &stamp()).contains("bad magic"));
    }

    #[test]
    fn other_format_versions_and_files_are_refused() {
        let (_, bytes, path) = saved("format");
        let mut old = bytes.clone();
        old[6..8].copy_from_slice(b"07");
        std::fs::write(&path, &old).unwrap();
        let e = refusal(&path, &stamp());
        let ours = std::str::from_utf8(FORMAT_VERSION).unwrap();
        assert!(e.contains("format version 07") && e.contains(&format!("reads version {ours}")), "{e}");
        std::fs::write(&path, "id,x,y,z\n").unwrap();
        assert!(refusal(&path, &stamp()).contains("not a checkpoint"));
    }

    #[test]
    fn another_version_law_or_input_is_refused_naming_both() {
        let (_, _, path) = saved("stamp");
        let other = Stamp { program_version: "1.3.0".into(), ..stamp() };
        let e = refusal(&path, &other);
        assert!(e.contains("program version 1.2.3") && e.contains("1.3.0"), "{e}");
        let other = Stamp { law: "parallel_bond".into(), ..stamp() };
        let e = refusal(&path, &other);
        assert!(e.contains("law `cohesive_frictional`, this run uses `parallel_bond`"), "{e}");
        let other = Stamp { input_digest: 43, ..stamp() };
        assert!(refusal(&path, &other).contains("different scene or configuration"));
    }
}
