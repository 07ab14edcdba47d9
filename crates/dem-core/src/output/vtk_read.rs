//! Reads back the data arrays of a VTK XML file that [`super::vtk`] wrote
//! (inline base64, an 8-byte byte count before each array's values): for
//! checks and tests, such as the pieces of a frame written on several ranks
//! against the frame of one ([`point_rows`], [`line_rows`]). It is not a
//! reader of VTK files in general.

use super::atomic::OutputError;
use std::path::Path;

/// The data arrays of one file, in the order of the file.
pub struct VtkArrays {
    arrays: Vec<VtkArray>,
}

/// One data array: where it is, its name and its values' bytes.
struct VtkArray {
    /// The element it is in: `PointData`, `CellData`, `Points`, `Verts`, `Lines` or `Polys`.
    section: &'static str,
    /// Its name, as the file spells it (XML-escaped).
    name: String,
    bytes: Vec<u8>,
}

/// The elements that hold data arrays.
const SECTIONS: [&str; 6] = ["PointData", "CellData", "Points", "Verts", "Lines", "Polys"];

impl VtkArrays {
    /// Reads the arrays of the file at `path`.
    pub fn read(path: &Path) -> Result<Self, OutputError> {
        let xml = std::fs::read_to_string(path).map_err(|e| OutputError::io(path, e))?;
        Self::parse(path, &xml)
    }

    /// The arrays of `xml`, the text of the file at `path` (named in errors).
    pub fn parse(path: &Path, xml: &str) -> Result<Self, OutputError> {
        let mut arrays = Vec::new();
        let mut at = 0;
        while let Some(open) = xml[at..].find("<DataArray").map(|k| at + k) {
            let bad = |what: &str| OutputError::invalid(path, format!("array {}: {what}", arrays.len()));
            let tag_end = open + xml[open..].find('>').ok_or_else(|| bad("unclosed tag"))?;
            let name = attribute(&xml[open..tag_end], "Name").ok_or_else(|| bad("no name"))?.to_string();
            let close = tag_end + xml[tag_end..].find("</DataArray>").ok_or_else(|| bad("no end"))?;
            let raw = decode_base64(xml[tag_end + 1..close].trim()).ok_or_else(|| bad("not base64"))?;
            if raw.len() < 8 || u64::from_le_bytes(raw[..8].try_into().expect("8 bytes")) as usize != raw.len() - 8 {
                return Err(bad("its byte count does not match its values"));
            }
            let section = SECTIONS
                .into_iter()
                .filter_map(|tag| xml[..open].rfind(&format!("<{tag}")).map(|k| (k, tag)))
                .max()
                .ok_or_else(|| bad("outside any element of data"))?
                .1;
            arrays.push(VtkArray { section, name, bytes: raw[8..].to_vec() });
            at = close;
        }
        Ok(VtkArrays { arrays })
    }

    /// The bytes of the array `name` (as the file spells it, XML-escaped).
    pub fn bytes(&self, name: &str) -> Option<&[u8]> {
        self.arrays.iter().find(|a| a.name == name).map(|a| a.bytes.as_slice())
    }

    /// The values of a `Float64` array.
    pub fn f64s(&self, name: &str) -> Option<Vec<f64>> {
        Some(self.bytes(name)?.chunks(8).map(|c| f64::from_le_bytes(c.try_into().expect("8 bytes"))).collect())
    }

    /// The values of an `Int64` array.
    pub fn i64s(&self, name: &str) -> Option<Vec<i64>> {
        Some(self.bytes(name)?.chunks(8).map(|c| i64::from_le_bytes(c.try_into().expect("8 bytes"))).collect())
    }

    /// The names of the arrays, in the order of the file.
    pub fn names(&self) -> impl Iterator<Item = &str> {
        self.arrays.iter().map(|a| a.name.as_str())
    }

    /// Row `k` of `count` of every array in `section`: the bits of its values.
    fn row(&self, section: &str, k: usize, count: usize) -> Vec<u64> {
        let words = |a: &VtkArray| a.bytes.len() / 8 / count.max(1);
        self.arrays
            .iter()
            .filter(|a| a.section == section)
            .flat_map(|a| a.bytes[8 * k * words(a)..8 * (k + 1) * words(a)].chunks(8))
            .map(|c| u64::from_le_bytes(c.try_into().expect("8 bytes")))
            .collect()
    }

    fn points(&self) -> usize {
        self.bytes("Points").map_or(0, |b| b.len() / 24)
    }
}

/// The files a dataset is in: `path` itself for a `.vtp`, its pieces for a `.pvtp`.
fn dataset_files(path: &Path) -> Result<Vec<std::path::PathBuf>, OutputError> {
    match path.extension().is_some_and(|e| e == "pvtp") {
        false => Ok(vec![path.to_path_buf()]),
        true => {
            let folder = path.parent().unwrap_or(Path::new(""));
            Ok(super::pvtp::piece_sources(path)?.into_iter().map(|s| folder.join(s)).collect())
        }
    }
}

/// Each point of the dataset at `path` (a `.vtp`, or every piece of a
/// `.pvtp` in turn) as the bits of its point data and then of its
/// coordinates: rows to compare whatever the order of the points.
pub fn point_rows(path: &Path) -> Result<Vec<Vec<u64>>, OutputError> {
    let mut rows = Vec::new();
    for file in dataset_files(path)? {
        let arrays = VtkArrays::read(&file)?;
        let n = arrays.points();
        rows.extend((0..n).map(|k| [arrays.row("PointData", k, n), arrays.row("Points", k, n)].concat()));
    }
    Ok(rows)
}

/// Each line of the dataset at `path` (a `.vtp`, or every piece of a
/// `.pvtp` in turn) as the bits of its cell data and then of its two end
/// points' coordinates: rows to compare whatever the order of the lines.
pub fn line_rows(path: &Path) -> Result<Vec<Vec<u64>>, OutputError> {
    let mut rows = Vec::new();
    for file in dataset_files(path)? {
        let arrays = VtkArrays::read(&file)?;
        let (n, lines) = (arrays.points(), arrays.i64s("connectivity").unwrap_or_default());
        for (k, ends) in lines.chunks(2).enumerate() {
            let mut row = arrays.row("CellData", k, lines.len() / 2);
            for &end in ends {
                row.extend(arrays.row("Points", end as usize, n));
            }
            rows.push(row);
        }
    }
    Ok(rows)
}

/// The value of attribute `name` in the text of one tag.
pub(crate) fn attribute<'a>(tag: &'a str, name: &str) -> Option<&'a str> {
    let key = format!(" {name}=\"");
    let start = tag.find(&key)? + key.len();
    Some(&tag[start..start + tag[start..].find('"')?])
}

/// The bytes of standard base64 with `=` padding; `None` if it is not that.
pub(crate) fn decode_base64(text: &str) -> Option<Vec<u8>> {
    let bytes = text.as_bytes();
    if !bytes.len().is_multiple_of(4) {
        return None;
    }
    let value = |c: u8| super::vtk::BASE64_ALPHABET.iter().position(|&a| a == c).map(|v| v as u32);
    let mut out = Vec::with_capacity(bytes.len() / 4 * 3);
    for group in bytes.chunks(4) {
        let pad = group.iter().rev().take_while(|&&c| c == b'=').count();
        if pad > 2 {
            return None;
        }
        let mut triple = 0u32;
        for &c in &group[..4 - pad] {
            triple = (triple << 6) | value(c)?;
        }
        triple <<= 6 * pad as u32;
        out.extend_from_slice(&triple.to_be_bytes()[1..4 - pad]);
    }
    Some(out)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::output::{test_dir, write_points, Field};
    use nalgebra::Vector3;

    #[test]
    fn the_arrays_written_read_back_bit_for_bit() {
        let dir = test_dir("vtk_read");
        let path = dir.join("p.vtp");
        let points = [Vector3::new(1.0, -2.5, 1e-300), Vector3::new(f64::MAX, 0.1, -0.0)];
        let radius = [0.1, 0.2];
        let id = [7i64, -1];
        let fields = [Field::Scalar { name: "radius", values: &radius }, Field::Int { name: "id", values: &id }];
        write_points(&path, &points, &fields).unwrap();
        let arrays = VtkArrays::read(&path).unwrap();
        assert_eq!(arrays.names().collect::<Vec<_>>(), ["radius", "id", "Points", "connectivity", "offsets"]);
        assert_eq!(arrays.f64s("radius").unwrap(), radius);
        assert_eq!(arrays.i64s("id").unwrap(), id);
        let flat: Vec<f64> = points.iter().flat_map(|p| [p.x, p.y, p.z]).collect();
        let read = arrays.f64s("Points").unwrap();
        assert!(read.iter().zip(&flat).all(|(a, b)| a.to_bits() == b.to_bits()));
        assert!(arrays.bytes("velocity").is_none());
    }

    #[test]
    fn the_rows_of_a_pvtp_are_those_of_its_pieces() {
        let dir = test_dir("vtk_read_rows");
        let points = [Vector3::new(0.0, 0.0, 0.0), Vector3::new(1.0, 0.0, 0.0), Vector3::new(2.0, 0.5, 0.0)];
        let id = [10i64, 11, 12];
        write_points(&dir.join("whole.vtp"), &points, &[Field::Int { name: "id", values: &id }]).unwrap();
        write_points(&dir.join("a.vtp"), &points[..1], &[Field::Int { name: "id", values: &id[..1] }]).unwrap();
        write_points(&dir.join("b.vtp"), &points[1..], &[Field::Int { name: "id", values: &id[1..] }]).unwrap();
        let fields = [Field::Int { name: "id", values: &[] }];
        crate::output::write_pvtp(&dir.join("split.pvtp"), &["b.vtp".into(), "a.vtp".into()], &fields, &[]).unwrap();
        let (mut whole, mut split) =
            (point_rows(&dir.join("whole.vtp")).unwrap(), point_rows(&dir.join("split.pvtp")).unwrap());
        assert_eq!(whole[1], [11, 1f64.to_bits(), 0, 0], "id, then x, y, z");
        assert_ne!(whole, split, "the pieces in another order");
        whole.sort();
        split.sort();
        assert_eq!(whole, split);

        let force = [5.0, 6.0];
        let cells = [Field::Scalar { name: "normal_force", values: &force }];
        crate::output::write_lines(&dir.join("lines.vtp"), &points, &[[0, 1], [2, 1]], &cells).unwrap();
        let lines = line_rows(&dir.join("lines.vtp")).unwrap();
        assert_eq!(lines[1], [6f64.to_bits(), 2f64.to_bits(), 0.5f64.to_bits(), 0, 1f64.to_bits(), 0, 0]);
    }

    #[test]
    fn a_damaged_array_is_refused() {
        let path = Path::new("x.vtp");
        let bad_count = "<DataArray type=\"Int64\" Name=\"a\" format=\"binary\">AQAAAAAAAAA=</DataArray>";
        assert!(VtkArrays::parse(path, &format!("<PointData>{bad_count}")).is_err(), "one byte announced, none there");
        let not_base64 = "<DataArray type=\"Int64\" Name=\"a\" format=\"binary\">A*==</DataArray>";
        assert!(VtkArrays::parse(path, &format!("<PointData>{not_base64}")).is_err());
        let ok = "<DataArray type=\"Int64\" Name=\"a\" format=\"binary\">AAAAAAAAAAA=</DataArray>";
        assert!(VtkArrays::parse(path, ok).is_err(), "outside any element of data");
        assert!(VtkArrays::parse(path, &format!("<CellData>{ok}")).is_ok());
        assert_eq!(decode_base64("TWFu").unwrap(), b"Man");
        assert_eq!(decode_base64("TWE=").unwrap(), b"Ma");
    }
}
