//! Output writers working on plain data (slices), independent of the
//! engine's world type.
//!
//! - [`atomic`]: crash-safe file replacement ([`write_atomically`]) and the
//!   append-only, resumable time-series writer [`SeriesWriter`].
//! - [`csv`]: CSV tables whose numbers read back bit-exactly.
//! - [`vtk`]: VTK XML PolyData (`.vtp`) files of particles, contacts and
//!   walls for ParaView.
//! - [`pvtp`]: the `.pvtp` index of a dataset written in pieces, one per
//!   rank, that ParaView opens as one.
//! - [`vtk_read`]: reads back the arrays of the files [`vtk`] wrote.
//! - [`pvd`]: the `.pvd` collection that ties the `.vtp` (or `.pvtp`) files
//!   of a run into one time series.
//! - [`manifest`]: `manifest.json`, the files one run wrote into its folder.
//!
//! All errors are [`OutputError`]s naming the file concerned.

pub mod atomic;
pub mod csv;
pub mod manifest;
pub mod pvd;
pub mod pvtp;
pub mod vtk;
pub mod vtk_read;

pub use atomic::{write_atomically, OutputError, SeriesWriter};
pub use csv::{format_f64, write_csv, write_row, RoundTrip};
pub use manifest::{Manifest, RunStatus, MANIFEST_FILE};
pub use pvd::{PvdCollection, PvdEntry};
pub use pvtp::{piece_sources, write_pvtp};
pub use vtk::{
    cylinder_mesh, plane_axes, plane_quad, plane_square, write_lines, write_points, write_surfaces, Field, SurfaceMesh,
};

/// A fresh, empty directory for one test, unique to the test name and the
/// process.
#[cfg(test)]
pub(crate) fn test_dir(name: &str) -> std::path::PathBuf {
    let dir = std::env::temp_dir().join(format!("dem-core-output-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).expect("cannot create test directory");
    dir
}
