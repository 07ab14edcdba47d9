//! Parallel PolyData (`.pvtp`): the index of a dataset written in pieces,
//! one `.vtp` file per rank, which ParaView opens as one dataset. It names
//! the pieces (relative to its own folder) and the arrays every piece has.

use super::atomic::{write_atomically, OutputError};
use super::vtk::{active_fields, escape, write_head, Field};
use super::vtk_read::attribute;
use std::io::{self, Write};
use std::path::Path;

/// Writes `path`, the index of the `pieces` (file names relative to the
/// folder of `path`), each with the point and cell arrays of `point_fields`
/// and `cell_fields` (their names and types; their values are not used).
pub fn write_pvtp(
    path: &Path,
    pieces: &[String],
    point_fields: &[Field],
    cell_fields: &[Field],
) -> Result<(), OutputError> {
    if pieces.is_empty() {
        return Err(OutputError::invalid(path, "a parallel dataset of no pieces"));
    }
    write_atomically(path, |out| {
        write_head(out, "PPolyData")?;
        out.write_all(b"  <PPolyData GhostLevel=\"0\">\n")?;
        write_section(out, "PPointData", point_fields)?;
        write_section(out, "PCellData", cell_fields)?;
        out.write_all(b"    <PPoints>\n")?;
        out.write_all(b"      <PDataArray type=\"Float64\" Name=\"Points\" NumberOfComponents=\"3\"/>\n")?;
        out.write_all(b"    </PPoints>\n")?;
        for piece in pieces {
            writeln!(out, "    <Piece Source=\"{}\"/>", escape(piece))?;
        }
        out.write_all(b"  </PPolyData>\n</VTKFile>\n")
    })
}

fn write_section(out: &mut impl Write, tag: &str, fields: &[Field]) -> io::Result<()> {
    writeln!(out, "    <{tag}{}>", active_fields(fields))?;
    for f in fields {
        let (vtk_type, components) = f.layout();
        write!(out, "      <PDataArray type=\"{vtk_type}\" Name=\"{}\"", escape(f.name()))?;
        if components != 1 {
            write!(out, " NumberOfComponents=\"{components}\"")?;
        }
        out.write_all(b"/>\n")?;
    }
    writeln!(out, "    </{tag}>")
}

/// The pieces that the `.pvtp` file at `path` names, relative to its folder.
pub fn piece_sources(path: &Path) -> Result<Vec<String>, OutputError> {
    let xml = std::fs::read_to_string(path).map_err(|e| OutputError::io(path, e))?;
    if !xml.contains("<VTKFile type=\"PPolyData\"") {
        return Err(OutputError::invalid(path, "not a parallel PolyData file (.pvtp)"));
    }
    let sources: Vec<String> = xml
        .split("<Piece ")
        .skip(1)
        .map(|tag| attribute(&format!(" {tag}"), "Source").map(unescape))
        .collect::<Option<_>>()
        .ok_or_else(|| OutputError::invalid(path, "a piece without a Source"))?;
    if sources.is_empty() {
        return Err(OutputError::invalid(path, "it names no pieces"));
    }
    Ok(sources)
}

/// The inverse of [`escape`].
fn unescape(s: &str) -> String {
    s.replace("&lt;", "<").replace("&gt;", ">").replace("&quot;", "\"").replace("&apos;", "'").replace("&amp;", "&")
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::output::test_dir;

    #[test]
    fn a_pvtp_names_its_pieces_and_their_arrays() {
        let dir = test_dir("pvtp");
        let path = dir.join("particles_000003.pvtp");
        let pieces = vec!["particles_000003_p0.vtp".to_string(), "particles_000003_p1.vtp".to_string()];
        let fields = [Field::Scalar { name: "radius", values: &[] }, Field::Int { name: "id", values: &[] }];
        write_pvtp(&path, &pieces, &fields, &[]).unwrap();
        let xml = std::fs::read_to_string(&path).unwrap();
        assert!(xml.contains("<PPointData Scalars=\"radius\">"), "{xml}");
        assert!(xml.contains("<PDataArray type=\"Int64\" Name=\"id\"/>"), "{xml}");
        assert!(xml.contains("<PDataArray type=\"Float64\" Name=\"Points\" NumberOfComponents=\"3\"/>"));
        assert_eq!(piece_sources(&path).unwrap(), pieces);
        assert!(write_pvtp(&dir.join("none.pvtp"), &[], &fields, &[]).is_err());
    }

    #[test]
    fn a_file_that_is_not_a_pvtp_is_refused() {
        let dir = test_dir("pvtp_refused");
        let path = dir.join("x.pvtp");
        std::fs::write(&path, "<?xml version=\"1.0\"?>\n<VTKFile type=\"PolyData\"></VTKFile>\n").unwrap();
        assert!(piece_sources(&path).unwrap_err().to_string().contains("not a parallel"));
        assert!(piece_sources(&dir.join("missing.pvtp")).is_err());
    }
}
