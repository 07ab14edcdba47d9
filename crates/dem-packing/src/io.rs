//! Packing files: `packing.csv` (id,x,y,z,r,clump; clump −1 for a single
//! sphere, otherwise the triad's index; SI units, numbers that read back
//! bit-exactly) and `summary.json`, both written atomically.

use crate::error::{PackError, Result};
use crate::packing::Packing;
use dem_contact::Vec3;
use dem_core::output::{format_f64, write_atomically};
use serde::Serialize;
use std::io::Write;
use std::path::Path;

/// The header of `packing.csv`.
pub const PACKING_HEADER: &str = "id,x,y,z,r,clump";

/// Writes the packing as CSV (see the module documentation).
pub fn write_packing_csv(path: &Path, packing: &Packing) -> Result<()> {
    write_atomically(path, |out| {
        writeln!(out, "{PACKING_HEADER}")?;
        for i in 0..packing.len() {
            let x = packing.positions[i];
            writeln!(
                out,
                "{i},{},{},{},{},{}",
                format_f64(x.x),
                format_f64(x.y),
                format_f64(x.z),
                format_f64(packing.radii[i]),
                packing.clump[i]
            )?;
        }
        Ok(())
    })?;
    Ok(())
}

/// Reads a `packing.csv` (ids are taken as row order).
pub fn read_packing_csv(path: &Path) -> Result<Packing> {
    let name = path.display().to_string();
    let text =
        std::fs::read_to_string(path).map_err(|e| PackError::Io { path: name.clone(), message: e.to_string() })?;
    let mut lines = text.lines();
    let header = lines.next().unwrap_or("").trim();
    if header != PACKING_HEADER {
        return Err(PackError::Io { path: name, message: format!("header `{header}`, expected `{PACKING_HEADER}`") });
    }
    let mut packing = Packing::default();
    for (k, line) in lines.enumerate().filter(|(_, l)| !l.trim().is_empty()) {
        let f: Vec<&str> = line.split(',').map(str::trim).collect();
        let bad = || PackError::Io {
            path: name.clone(),
            message: format!("line {}: `{line}` is not id,x,y,z,r,clump", k + 2),
        };
        if f.len() != 6 {
            return Err(bad());
        }
        let v: Vec<f64> =
            f[1..5].iter().map(|s| s.parse::<f64>()).collect::<std::result::Result<_, _>>().map_err(|_| bad())?;
        let clump: i64 = f[5].parse().map_err(|_| bad())?;
        packing.push(Vec3::new(v[0], v[1], v[2]), v[3], clump);
    }
    Ok(packing)
}

/// Writes any serializable summary as pretty JSON.
pub fn write_json(path: &Path, value: &impl Serialize) -> Result<()> {
    let text = serde_json::to_string_pretty(value)
        .map_err(|e| PackError::Io { path: path.display().to_string(), message: e.to_string() })?;
    write_atomically(path, |out| {
        out.write_all(text.as_bytes())?;
        out.write_all(b"\n")
    })?;
    Ok(())
}
