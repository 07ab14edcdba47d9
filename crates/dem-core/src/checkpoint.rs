//! Checkpoints: the whole state of a run in one binary file (postcard), so a
//! run can be resumed and gives the same result as an uninterrupted one.
//! Files are written atomically: a crash while saving keeps the previous one.

use crate::error::CoreError;
use crate::output::write_atomically;
use serde::{de::DeserializeOwned, Serialize};
use std::io::Write;
use std::path::Path;

/// First bytes of a checkpoint file, with a format version.
const MAGIC: &[u8; 8] = b"DEMCKP03";

/// Saves `state` (a world, or a runner holding one) to `path`.
pub fn save<T: Serialize>(state: &T, path: &Path) -> Result<(), CoreError> {
    let bytes = postcard::to_stdvec(state).map_err(|e| io_error(path, &e))?;
    write_atomically(path, |out| {
        out.write_all(MAGIC)?;
        out.write_all(&bytes)
    })
    .map_err(|e| io_error(path, &e))
}

/// Loads a state saved by [`save`].
pub fn load<T: DeserializeOwned>(path: &Path) -> Result<T, CoreError> {
    let bytes = std::fs::read(path).map_err(|e| io_error(path, &e))?;
    let body = bytes
        .strip_prefix(MAGIC.as_slice())
        .ok_or_else(|| io_error(path, &"not a checkpoint of this version (bad header)"))?;
    postcard::from_bytes(body).map_err(|e| io_error(path, &format!("corrupt checkpoint: {e}")))
}

fn io_error(path: &Path, e: &dyn std::fmt::Display) -> CoreError {
    CoreError::Io { path: path.display().to_string(), message: e.to_string() }
}
