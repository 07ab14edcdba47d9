//! VTK XML PolyData (`.vtp`) writers for ParaView.
//!
//! All arrays are written inline as base64-encoded little-endian binary
//! (`format="binary"`, `header_type="UInt64"`: each array is one base64
//! stream of an 8-byte byte count followed by the raw values). Floating
//! values are `Float64`, integers and cell connectivity `Int64`, so nothing
//! is rounded. Empty datasets (no points, no cells) are valid files. Every
//! file is written through [`write_atomically`].

use std::io::{self, Write};
use std::ops::Range;
use std::path::Path;

use nalgebra::Vector3;

use super::atomic::{write_atomically, OutputError};

/// A named data array attached to points or cells, one value per point
/// (or cell). Units are those of the data (SI).
#[derive(Clone, Copy, Debug)]
pub enum Field<'a> {
    /// One `f64` per item, e.g. radius (m) or normal force (N).
    Scalar {
        /// Array name shown in ParaView.
        name: &'a str,
        /// Values, one per item.
        values: &'a [f64],
    },
    /// One 3-vector per item, e.g. velocity (m/s).
    Vector {
        /// Array name shown in ParaView.
        name: &'a str,
        /// Values, one per item.
        values: &'a [Vector3<f64>],
    },
    /// One integer per item, e.g. clump id or coordination number.
    Int {
        /// Array name shown in ParaView.
        name: &'a str,
        /// Values, one per item.
        values: &'a [i64],
    },
}

impl<'a> Field<'a> {
    /// The array name.
    pub fn name(&self) -> &'a str {
        match *self {
            Field::Scalar { name, .. } | Field::Vector { name, .. } | Field::Int { name, .. } => name,
        }
    }

    /// Number of items (points or cells) the field has values for.
    pub fn len(&self) -> usize {
        match self {
            Field::Scalar { values, .. } => values.len(),
            Field::Vector { values, .. } => values.len(),
            Field::Int { values, .. } => values.len(),
        }
    }

    /// Whether the field has no values.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// The VTK type of its values and their number per item.
    pub(crate) fn layout(&self) -> (&'static str, usize) {
        match self {
            Field::Scalar { .. } => ("Float64", 1),
            Field::Vector { .. } => ("Float64", 3),
            Field::Int { .. } => ("Int64", 1),
        }
    }

    fn write(&self, out: &mut impl Write) -> io::Result<()> {
        let (vtk_type, components) = self.layout();
        write_array(out, self.name(), vtk_type, components, self.len(), |b| match *self {
            Field::Scalar { values, .. } => values.iter().try_for_each(|x| b.push(&x.to_le_bytes())),
            Field::Vector { values, .. } => values.iter().try_for_each(|v| push_vector(b, v)),
            Field::Int { values, .. } => values.iter().try_for_each(|x| b.push(&x.to_le_bytes())),
        })
    }
}

/// Writes particles (or any point cloud) as a `.vtp` file: one vertex cell
/// per point and `fields` as PointData, each with one value per point.
///
/// `points` are positions (m). In ParaView, show particles as spheres with
/// the Glyph filter: Glyph Type "Sphere", Scale Array the radius field, Scale
/// Factor 2 (the sphere source has radius 0.5, so the glyph diameter is
/// twice the radius), Glyph Mode "All Points". The first scalar and vector
/// fields are marked as the active scalars and vectors.
pub fn write_points(path: &Path, points: &[Vector3<f64>], fields: &[Field]) -> Result<(), OutputError> {
    write_polydata(path, points, Cells::Verts(points.len()), fields, &[])
}

/// Writes line segments as a `.vtp` file, e.g. contacts or bonds between
/// particle centres: `points` (m) are the end points, each segment indexes
/// two of them, and `cell_fields` hold one value per segment (normal force
/// in N, shear force, bond state, distance in m, …) as CellData.
pub fn write_lines(
    path: &Path,
    points: &[Vector3<f64>],
    segments: &[[u32; 2]],
    cell_fields: &[Field],
) -> Result<(), OutputError> {
    write_polydata(path, points, Cells::Lines(segments), &[], cell_fields)
}

/// Writes polygons as a `.vtp` file, e.g. walls: `vertices` (m) and
/// `polygons`, each a list of at least three vertex indices in
/// counter-clockwise order seen from the side the normal points to;
/// `cell_fields` hold one value per polygon as CellData. See
/// [`SurfaceMesh`], [`plane_quad`] and [`cylinder_mesh`] for building them.
pub fn write_surfaces(
    path: &Path,
    vertices: &[Vector3<f64>],
    polygons: &[Vec<u32>],
    cell_fields: &[Field],
) -> Result<(), OutputError> {
    write_polydata(path, vertices, Cells::Polys(polygons), &[], cell_fields)
}

/// The cells of one PolyData file.
#[derive(Clone, Copy)]
enum Cells<'a> {
    Verts(usize),
    Lines(&'a [[u32; 2]]),
    Polys(&'a [Vec<u32>]),
}

impl Cells<'_> {
    fn count(&self) -> usize {
        match self {
            Cells::Verts(n) => *n,
            Cells::Lines(s) => s.len(),
            Cells::Polys(p) => p.len(),
        }
    }

    fn tag(&self) -> &'static str {
        match self {
            Cells::Verts(_) => "Verts",
            Cells::Lines(_) => "Lines",
            Cells::Polys(_) => "Polys",
        }
    }

    fn connectivity_len(&self) -> usize {
        match self {
            Cells::Verts(n) => *n,
            Cells::Lines(s) => 2 * s.len(),
            Cells::Polys(p) => p.iter().map(Vec::len).sum(),
        }
    }

    /// Checks that every index is below `n_points` and polygons have at
    /// least three vertices.
    fn check(&self, path: &Path, n_points: usize) -> Result<(), OutputError> {
        let bad = |i: usize| OutputError::invalid(path, format!("cell {i} refers to a point index >= {n_points}"));
        match self {
            Cells::Verts(_) => Ok(()),
            Cells::Lines(segments) => match segments.iter().position(|s| s.iter().any(|&k| k as usize >= n_points)) {
                Some(i) => Err(bad(i)),
                None => Ok(()),
            },
            Cells::Polys(polygons) => {
                for (i, p) in polygons.iter().enumerate() {
                    if p.len() < 3 {
                        return Err(OutputError::invalid(path, format!("polygon {i} has fewer than 3 vertices")));
                    }
                    if p.iter().any(|&k| k as usize >= n_points) {
                        return Err(bad(i));
                    }
                }
                Ok(())
            }
        }
    }

    fn write(&self, out: &mut impl Write) -> io::Result<()> {
        writeln!(out, "      <{}>", self.tag())?;
        write_array(out, "connectivity", "Int64", 1, self.connectivity_len(), |b| match self {
            Cells::Verts(n) => (0..*n as i64).try_for_each(|k| b.push(&k.to_le_bytes())),
            Cells::Lines(s) => s.iter().flatten().try_for_each(|&k| b.push(&i64::from(k).to_le_bytes())),
            Cells::Polys(p) => p.iter().flatten().try_for_each(|&k| b.push(&i64::from(k).to_le_bytes())),
        })?;
        write_array(out, "offsets", "Int64", 1, self.count(), |b| {
            let mut end = 0i64;
            match self {
                Cells::Verts(n) => (0..*n).try_for_each(|_| {
                    end += 1;
                    b.push(&end.to_le_bytes())
                }),
                Cells::Lines(s) => s.iter().try_for_each(|_| {
                    end += 2;
                    b.push(&end.to_le_bytes())
                }),
                Cells::Polys(p) => p.iter().try_for_each(|poly| {
                    end += poly.len() as i64;
                    b.push(&end.to_le_bytes())
                }),
            }
        })?;
        writeln!(out, "      </{}>", self.tag())
    }
}

/// Checks that the fields of one section have `n` values each and distinct,
/// non-empty names.
fn check_fields(path: &Path, fields: &[Field], n: usize, what: &str) -> Result<(), OutputError> {
    for (i, f) in fields.iter().enumerate() {
        if f.name().is_empty() {
            return Err(OutputError::invalid(path, format!("{what} field {i} has an empty name")));
        }
        if f.len() != n {
            return Err(OutputError::invalid(
                path,
                format!("{what} field `{}` has {} values, expected {n}", f.name(), f.len()),
            ));
        }
        if fields[..i].iter().any(|g| g.name() == f.name()) {
            return Err(OutputError::invalid(path, format!("duplicate {what} field `{}`", f.name())));
        }
    }
    Ok(())
}

fn write_polydata(
    path: &Path,
    points: &[Vector3<f64>],
    cells: Cells,
    point_fields: &[Field],
    cell_fields: &[Field],
) -> Result<(), OutputError> {
    check_fields(path, point_fields, points.len(), "point")?;
    check_fields(path, cell_fields, cells.count(), "cell")?;
    cells.check(path, points.len())?;
    let count = |c: &str| if c == cells.tag() { cells.count() } else { 0 };
    write_atomically(path, |out| {
        write_head(out, "PolyData")?;
        out.write_all(b"  <PolyData>\n")?;
        writeln!(
            out,
            "    <Piece NumberOfPoints=\"{}\" NumberOfVerts=\"{}\" NumberOfLines=\"{}\" NumberOfStrips=\"0\" NumberOfPolys=\"{}\">",
            points.len(),
            count("Verts"),
            count("Lines"),
            count("Polys")
        )?;
        write_section(out, "PointData", point_fields)?;
        write_section(out, "CellData", cell_fields)?;
        out.write_all(b"      <Points>\n")?;
        write_array(out, "Points", "Float64", 3, points.len(), |b| points.iter().try_for_each(|p| push_vector(b, p)))?;
        out.write_all(b"      </Points>\n")?;
        cells.write(out)?;
        out.write_all(b"    </Piece>\n  </PolyData>\n</VTKFile>\n")
    })
}

/// Writes the XML declaration and the opening `<VTKFile>` tag of a file
/// of `file_type` (`PolyData`, `PPolyData`), little-endian, 8-byte sizes.
pub(crate) fn write_head(out: &mut impl Write, file_type: &str) -> io::Result<()> {
    out.write_all(b"<?xml version=\"1.0\"?>\n")?;
    writeln!(out, "<VTKFile type=\"{file_type}\" version=\"1.0\" byte_order=\"LittleEndian\" header_type=\"UInt64\">")
}

/// Writes `<PointData>` or `<CellData>` with its arrays, marking the first
/// scalar and the first vector field as active.
fn write_section(out: &mut impl Write, tag: &str, fields: &[Field]) -> io::Result<()> {
    writeln!(out, "      <{tag}{}>", active_fields(fields))?;
    for f in fields {
        f.write(out)?;
    }
    writeln!(out, "      </{tag}>")
}

/// The attributes that mark the first scalar and the first vector of
/// `fields` as the active ones (a space before each).
pub(crate) fn active_fields(fields: &[Field]) -> String {
    let mut attributes = String::new();
    if let Some(f) = fields.iter().find(|f| matches!(f, Field::Scalar { .. })) {
        attributes += &format!(" Scalars=\"{}\"", escape(f.name()));
    }
    if let Some(f) = fields.iter().find(|f| matches!(f, Field::Vector { .. })) {
        attributes += &format!(" Vectors=\"{}\"", escape(f.name()));
    }
    attributes
}

/// Writes one `<DataArray>` of `tuples * components` values of 8 bytes each,
/// whose bytes `fill` pushes into the base64 stream after the size header.
fn write_array(
    out: &mut impl Write,
    name: &str,
    vtk_type: &str,
    components: usize,
    tuples: usize,
    fill: impl FnOnce(&mut Base64<'_>) -> io::Result<()>,
) -> io::Result<()> {
    write!(out, "        <DataArray type=\"{vtk_type}\" Name=\"{}\"", escape(name))?;
    if components != 1 {
        write!(out, " NumberOfComponents=\"{components}\"")?;
    }
    out.write_all(b" format=\"binary\">")?;
    let n_bytes = (tuples * components * 8) as u64;
    let mut b64 = Base64::new(out);
    b64.push(&n_bytes.to_le_bytes())?;
    fill(&mut b64)?;
    b64.finish()?;
    out.write_all(b"</DataArray>\n")
}

fn push_vector(b: &mut Base64<'_>, v: &Vector3<f64>) -> io::Result<()> {
    b.push(&v.x.to_le_bytes())?;
    b.push(&v.y.to_le_bytes())?;
    b.push(&v.z.to_le_bytes())
}

/// Escapes a string for use in an XML attribute value.
pub(crate) fn escape(s: &str) -> String {
    let mut r = String::with_capacity(s.len());
    for c in s.chars() {
        match c {
            '&' => r.push_str("&amp;"),
            '<' => r.push_str("&lt;"),
            '>' => r.push_str("&gt;"),
            '"' => r.push_str("&quot;"),
            '\'' => r.push_str("&apos;"),
            c => r.push(c),
        }
    }
    r
}

pub(crate) const BASE64_ALPHABET: &[u8; 64] = b"ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";

/// Streaming base64 encoder (standard alphabet, `=` padding) writing to a
/// byte sink in chunks.
struct Base64<'w> {
    out: &'w mut dyn Write,
    pending: [u8; 3],
    pending_len: usize,
    buf: Vec<u8>,
}

impl<'w> Base64<'w> {
    const CHUNK: usize = 16 * 1024;

    fn new(out: &'w mut dyn Write) -> Self {
        Self { out, pending: [0; 3], pending_len: 0, buf: Vec::with_capacity(Self::CHUNK + 4) }
    }

    fn push(&mut self, mut bytes: &[u8]) -> io::Result<()> {
        while !bytes.is_empty() {
            let take = (3 - self.pending_len).min(bytes.len());
            self.pending[self.pending_len..self.pending_len + take].copy_from_slice(&bytes[..take]);
            self.pending_len += take;
            bytes = &bytes[take..];
            if self.pending_len == 3 {
                self.encode_pending();
                if self.buf.len() >= Self::CHUNK {
                    self.out.write_all(&self.buf)?;
                    self.buf.clear();
                }
            }
        }
        Ok(())
    }

    /// Encodes the pending 1..=3 bytes as one padded group of four chars.
    fn encode_pending(&mut self) {
        let [a, b, c] = self.pending;
        let n = self.pending_len;
        let b = if n > 1 { b } else { 0 };
        let c = if n > 2 { c } else { 0 };
        let triple = (u32::from(a) << 16) | (u32::from(b) << 8) | u32::from(c);
        for i in 0..4 {
            let sextet = (triple >> (18 - 6 * i)) & 0x3f;
            self.buf.push(if i <= n { BASE64_ALPHABET[sextet as usize] } else { b'=' });
        }
        self.pending_len = 0;
    }

    fn finish(mut self) -> io::Result<()> {
        if self.pending_len > 0 {
            self.encode_pending();
        }
        self.out.write_all(&self.buf)
    }
}

/// Vertices and polygons of a surface, ready for [`write_surfaces`].
#[derive(Clone, Debug, Default, PartialEq)]
pub struct SurfaceMesh {
    /// Vertex positions (m).
    pub vertices: Vec<Vector3<f64>>,
    /// Polygons as vertex indices, counter-clockwise seen from outside.
    pub polygons: Vec<Vec<u32>>,
}

impl SurfaceMesh {
    /// Appends `other` (re-indexing its polygons) and returns the range of
    /// indices its polygons got in `self.polygons`, e.g. to fill a per-wall
    /// cell field. Panics if the mesh would exceed `u32::MAX` vertices.
    pub fn append(&mut self, other: &SurfaceMesh) -> Range<usize> {
        let offset = u32::try_from(self.vertices.len()).expect("surface mesh exceeds u32::MAX vertices");
        let start = self.polygons.len();
        self.vertices.extend_from_slice(&other.vertices);
        self.polygons.extend(other.polygons.iter().map(|p| p.iter().map(|&k| k + offset).collect()));
        start..self.polygons.len()
    }

    /// Writes the mesh with [`write_surfaces`].
    pub fn write(&self, path: &Path, cell_fields: &[Field]) -> Result<(), OutputError> {
        write_surfaces(path, &self.vertices, &self.polygons, cell_fields)
    }
}

/// A bounded rectangle (one quad) with centre `center` (m), in-plane unit
/// axes `u` and `v` and half sizes `half_u`, `half_v` (m) along them. The
/// quad is counter-clockwise seen from the side `u × v` points to.
pub fn plane_quad(center: Vector3<f64>, u: Vector3<f64>, v: Vector3<f64>, half_u: f64, half_v: f64) -> SurfaceMesh {
    let (du, dv) = (u * half_u, v * half_v);
    SurfaceMesh {
        vertices: vec![center - du - dv, center + du - dv, center + du + dv, center - du + dv],
        polygons: vec![vec![0, 1, 2, 3]],
    }
}

/// A square of half side `half_extent` (m) centred on `point` (m) in the
/// plane with (non-zero) normal `normal`, for drawing an infinite plane wall;
/// counter-clockwise seen from the side `normal` points to.
pub fn plane_square(point: Vector3<f64>, normal: Vector3<f64>, half_extent: f64) -> SurfaceMesh {
    let (u, v) = plane_axes(normal);
    plane_quad(point, u, v, half_extent, half_extent)
}

/// Two unit vectors `(u, v)` orthogonal to the non-zero `normal` with
/// `u × v = normal / |normal|`.
pub fn plane_axes(normal: Vector3<f64>) -> (Vector3<f64>, Vector3<f64>) {
    let n = normal.normalize();
    let helper = if n.x.abs() < 0.9 { Vector3::x() } else { Vector3::y() };
    let u = (helper - n * n.dot(&helper)).normalize();
    (u, n.cross(&u))
}

/// The lateral surface of a cylinder with axis parallel to z through
/// `center_xy` (m), radius `radius` (m), from `z_min` to `z_max` (m), as
/// `segments` quads (at least 3) facing outwards. Vertex `i` is on the bottom
/// rim at angle `2π i / segments` from +x, vertex `segments + i` above it.
pub fn cylinder_mesh(center_xy: [f64; 2], radius: f64, z_min: f64, z_max: f64, segments: usize) -> SurfaceMesh {
    let n = segments.max(3);
    let mut vertices = Vec::with_capacity(2 * n);
    for z in [z_min, z_max] {
        for i in 0..n {
            let angle = std::f64::consts::TAU * i as f64 / n as f64;
            let (s, c) = angle.sin_cos();
            vertices.push(Vector3::new(center_xy[0] + radius * c, center_xy[1] + radius * s, z));
        }
    }
    let n32 = n as u32;
    let polygons = (0..n32)
        .map(|i| {
            let j = (i + 1) % n32;
            vec![i, j, n32 + j, n32 + i]
        })
        .collect();
    SurfaceMesh { vertices, polygons }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::output::test_dir;
    use crate::output::vtk_read::{decode_base64, VtkArrays};

    /// Integer value of attribute `name` in the first tag containing it.
    fn attr<'a>(xml: &'a str, name: &str) -> &'a str {
        let key = format!(" {name}=\"");
        let start = xml.find(&key).unwrap_or_else(|| panic!("no {name}")) + key.len();
        &xml[start..start + xml[start..].find('"').unwrap()]
    }

    /// Decoded payload of the DataArray named `name`, its byte count checked.
    fn array(xml: &str, name: &str) -> Vec<u8> {
        let arrays = VtkArrays::parse(Path::new("test.vtp"), xml).expect("arrays");
        arrays.bytes(name).unwrap_or_else(|| panic!("no array {name}")).to_vec()
    }

    fn f64s(bytes: &[u8]) -> Vec<f64> {
        bytes.chunks(8).map(|c| f64::from_le_bytes(c.try_into().unwrap())).collect()
    }

    fn i64s(bytes: &[u8]) -> Vec<i64> {
        bytes.chunks(8).map(|c| i64::from_le_bytes(c.try_into().unwrap())).collect()
    }

    fn flat(v: &[Vector3<f64>]) -> Vec<f64> {
        v.iter().flat_map(|p| [p.x, p.y, p.z]).collect()
    }

    fn check_well_formed(xml: &str) {
        assert!(xml.starts_with("<?xml version=\"1.0\"?>\n<VTKFile type=\"PolyData\""));
        assert!(xml.ends_with("</VTKFile>\n"));
        for tag in ["VTKFile", "PolyData", "Piece", "PointData", "CellData", "Points"] {
            assert_eq!(xml.matches(&format!("<{tag}")).count(), 1, "{tag}");
            assert_eq!(xml.matches(&format!("</{tag}>")).count(), 1, "{tag}");
        }
        assert_eq!(xml.matches("<DataArray").count(), xml.matches("</DataArray>").count());
    }

    #[test]
    fn base64_matches_reference() {
        let cases: [(&[u8], &str); 5] =
            [(b"", ""), (b"f", "Zg=="), (b"fo", "Zm8="), (b"foo", "Zm9v"), (b"foobar", "Zm9vYmFy")];
        for (input, expected) in cases {
            let mut out = Vec::new();
            let mut b = Base64::new(&mut out);
            for byte in input {
                b.push(std::slice::from_ref(byte)).unwrap();
            }
            b.finish().unwrap();
            assert_eq!(String::from_utf8(out).unwrap(), expected);
        }
        let data: Vec<u8> = (0..100_000u32).map(|i| (i * 7919 % 251) as u8).collect();
        let mut out = Vec::new();
        let mut b = Base64::new(&mut out);
        b.push(&data).unwrap();
        b.finish().unwrap();
        assert_eq!(decode_base64(std::str::from_utf8(&out).unwrap()).unwrap(), data);
    }

    #[test]
    fn points_round_trip() {
        let dir = test_dir("vtk_points");
        let path = dir.join("p.vtp");
        let points = vec![Vector3::new(0.1, -2.0, 3e-9), Vector3::new(1.0 / 3.0, 5.0, f64::MAX), Vector3::zeros()];
        let radius = [0.01, 0.02, 1.5e-3];
        let velocity = vec![Vector3::new(1.0, 2.0, 3.0), Vector3::new(-0.5, 0.0, 1e-300), Vector3::x()];
        let clump = [-1, 7, i64::MAX];
        let fields = [
            Field::Scalar { name: "radius", values: &radius },
            Field::Vector { name: "velocity", values: &velocity },
            Field::Int { name: "clump <id>", values: &clump },
        ];
        write_points(&path, &points, &fields).unwrap();
        let xml = std::fs::read_to_string(&path).unwrap();
        check_well_formed(&xml);
        assert_eq!(attr(&xml, "NumberOfPoints"), "3");
        assert_eq!(attr(&xml, "NumberOfVerts"), "3");
        assert_eq!(attr(&xml, "NumberOfLines"), "0");
        assert!(xml.contains("<PointData Scalars=\"radius\" Vectors=\"velocity\">"));
        assert_eq!(f64s(&array(&xml, "Points")), flat(&points));
        assert_eq!(f64s(&array(&xml, "radius")), radius);
        assert_eq!(f64s(&array(&xml, "velocity")), flat(&velocity));
        assert_eq!(i64s(&array(&xml, "clump &lt;id&gt;")), clump);
        assert_eq!(i64s(&array(&xml, "connectivity")), [0, 1, 2]);
        assert_eq!(i64s(&array(&xml, "offsets")), [1, 2, 3]);
    }

    #[test]
    fn lines_round_trip() {
        let dir = test_dir("vtk_lines");
        let path = dir.join("c.vtp");
        let points = vec![Vector3::zeros(), Vector3::x(), Vector3::y()];
        let segments = [[0, 1], [1, 2]];
        let force = [10.5, -0.25];
        let state = [1, 0];
        let fields =
            [Field::Scalar { name: "normal_force", values: &force }, Field::Int { name: "bond_state", values: &state }];
        write_lines(&path, &points, &segments, &fields).unwrap();
        let xml = std::fs::read_to_string(&path).unwrap();
        check_well_formed(&xml);
        assert_eq!(attr(&xml, "NumberOfPoints"), "3");
        assert_eq!(attr(&xml, "NumberOfLines"), "2");
        assert_eq!(attr(&xml, "NumberOfVerts"), "0");
        assert!(xml.contains("<Lines>") && !xml.contains("<Verts>"));
        assert_eq!(i64s(&array(&xml, "connectivity")), [0, 1, 1, 2]);
        assert_eq!(i64s(&array(&xml, "offsets")), [2, 4]);
        assert_eq!(f64s(&array(&xml, "normal_force")), force);
        assert_eq!(i64s(&array(&xml, "bond_state")), state);
    }

    #[test]
    fn surfaces_round_trip() {
        let dir = test_dir("vtk_surfaces");
        let path = dir.join("w.vtp");
        let mut mesh = plane_square(Vector3::zeros(), Vector3::z(), 1.0);
        let cyl = mesh.append(&cylinder_mesh([0.0, 0.0], 0.5, 0.0, 1.0, 8));
        assert_eq!(cyl, 1..9);
        let wall_id: Vec<i64> = (0..mesh.polygons.len()).map(|i| i64::from(cyl.contains(&i))).collect();
        mesh.write(&path, &[Field::Int { name: "wall", values: &wall_id }]).unwrap();
        let xml = std::fs::read_to_string(&path).unwrap();
        check_well_formed(&xml);
        assert_eq!(attr(&xml, "NumberOfPoints"), "20");
        assert_eq!(attr(&xml, "NumberOfPolys"), "9");
        let conn = i64s(&array(&xml, "connectivity"));
        assert_eq!(conn.len(), 36);
        assert_eq!(&conn[..8], [0, 1, 2, 3, 4, 5, 13, 12]);
        assert_eq!(i64s(&array(&xml, "offsets")), (1..=9).map(|k| 4 * k).collect::<Vec<_>>());
        assert_eq!(i64s(&array(&xml, "wall")), wall_id);
    }

    #[test]
    fn empty_datasets() {
        let dir = test_dir("vtk_empty");
        write_points(&dir.join("p.vtp"), &[], &[Field::Scalar { name: "radius", values: &[] }]).unwrap();
        write_lines(&dir.join("l.vtp"), &[], &[], &[Field::Scalar { name: "f", values: &[] }]).unwrap();
        write_surfaces(&dir.join("s.vtp"), &[], &[], &[]).unwrap();
        for name in ["p.vtp", "l.vtp", "s.vtp"] {
            let xml = std::fs::read_to_string(dir.join(name)).unwrap();
            check_well_formed(&xml);
            assert_eq!(attr(&xml, "NumberOfPoints"), "0");
            assert!(array(&xml, "Points").is_empty());
            assert!(array(&xml, "offsets").is_empty());
        }
    }

    #[test]
    fn invalid_input_is_rejected_without_file() {
        let dir = test_dir("vtk_invalid");
        let pts = [Vector3::zeros()];
        let short: [f64; 0] = [];
        let e = write_points(&dir.join("a.vtp"), &pts, &[Field::Scalar { name: "r", values: &short }]);
        assert!(matches!(e, Err(OutputError::Invalid { .. })));
        let e = write_lines(&dir.join("b.vtp"), &pts, &[[0, 1]], &[]);
        assert!(matches!(e, Err(OutputError::Invalid { .. })));
        let e = write_surfaces(&dir.join("c.vtp"), &pts, &[vec![0, 0]], &[]);
        assert!(matches!(e, Err(OutputError::Invalid { .. })));
        let r = [1.0];
        let dup = [Field::Scalar { name: "r", values: &r }, Field::Scalar { name: "r", values: &r }];
        assert!(write_points(&dir.join("d.vtp"), &pts, &dup).is_err());
        assert_eq!(std::fs::read_dir(&dir).unwrap().count(), 0);
    }

    #[test]
    fn geometry_helpers() {
        let n = Vector3::new(1.0, 2.0, -0.5);
        let (u, v) = plane_axes(n);
        assert!((u.norm() - 1.0).abs() < 1e-12 && (v.norm() - 1.0).abs() < 1e-12);
        assert!((u.cross(&v) - n.normalize()).norm() < 1e-12);
        let q = plane_quad(Vector3::new(1.0, 1.0, 1.0), Vector3::x(), Vector3::y(), 2.0, 0.5);
        assert_eq!(q.vertices[0], Vector3::new(-1.0, 0.5, 1.0));
        assert_eq!(q.vertices[2], Vector3::new(3.0, 1.5, 1.0));
        let c = cylinder_mesh([1.0, 2.0], 0.5, -1.0, 1.0, 2);
        assert_eq!((c.vertices.len(), c.polygons.len()), (6, 3));
        for p in &c.polygons {
            // Outward normal: (b - a) × (c - b) points away from the axis.
            let [a, b, d] = [p[0], p[1], p[2]].map(|k| c.vertices[k as usize]);
            let normal = (b - a).cross(&(d - b));
            let mid = (a + b) / 2.0 - Vector3::new(1.0, 2.0, a.z);
            assert!(normal.dot(&mid) > 0.0);
        }
    }
}
