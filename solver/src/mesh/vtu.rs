//! VTK XML output for ParaView: one `.vtu` file per state, and `.pvd`
//! collections that bind the states of a series to their times.
//!
//! The layout is that of the VTK User's Guide, chapter "VTK File Formats",
//! section "XML File Formats" (`UnstructuredGrid` and `Collection`; online
//! at <https://docs.vtk.org/en/latest/vtk_file_formats/vtkxml_file_format.html>,
//! with the binary headers spelled out at
//! <https://itk.org/Wiki/VTK_XML_Formats>). The data arrays of a `.vtu` are
//! written in one of three [`VtuEncoding`]s:
//!
//! - Compressed, the default: binary, each array cut into 32 KiB blocks
//!   compressed by zlib (`compressor="vtkZLibDataCompressor"`), as VTK's
//!   own writer does. Solution fields shrink by 10–35 % (the 9-component
//!   stress most), connectivity, offsets, types and tags tenfold or more: a
//!   32³-cell box (196 608 tetrahedra) with displacement, exact
//!   displacement and error on the points and stress and von Mises on the
//!   cells takes 18.3 MB, against 37.4 MB binary and 55.3 MB ASCII, for
//!   about 0.7 s of writing (binary 0.07 s, ASCII 0.4 s; measured).
//! - Binary: `format="binary"` inline data, the base64 encoding of the
//!   array's byte count as a UInt64 followed by its values, the two encoded
//!   as one base64 stream as `vtkXMLWriter` writes uncompressed data.
//! - ASCII: `format="ascii"` decimal text, one tuple (or tetrahedron) a
//!   line, for files that tests diff or people read. Numbers are written in
//!   the shortest decimal form that reads back to the same `f64`, so a field
//!   written and read back is bit-identical, except that subnormal values
//!   (|v| < 2.2e-308) are written as zero: C++ stream readers, which VTK's
//!   ASCII parser is built on, may refuse them as out of range.
//!
//! Binary values are little-endian (`byte_order="LittleEndian"`), headers
//! UInt64 (`header_type="UInt64"`, which needs file version 1.0), and every
//! value, subnormals included, is stored bit for bit.

use std::collections::HashSet;
use std::io::{self, Write};
use std::path::Path;

use base64::engine::general_purpose::STANDARD;
use base64::write::EncoderWriter;
use flate2::Compression;
use flate2::write::ZlibEncoder;

use super::TetMesh;
use super::gmsh::{check_volume_arrays, write_atomically};

/// VTK's cell type number for the linear tetrahedron (`VTK_TETRA`).
const VTK_TETRA: u8 = 10;
/// The VTK cell type of a single point.
const VTK_VERTEX: u8 = 1;

/// Name of the cell array that carries the physical tag of each
/// tetrahedron; reserved, so a caller's field cannot shadow it.
const TAG_ARRAY: &str = "tag";

/// Uncompressed bytes per zlib block of a compressed array: 32 KiB, the
/// default block size of VTK's own writer.
const ZLIB_BLOCK: usize = 1 << 15;

/// How the data arrays of a `.vtu` file are written (see the module
/// documentation for the three forms and their sizes).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum VtuEncoding {
    /// Decimal text: diffable and readable, the largest.
    Ascii,
    /// Base64 of the little-endian bytes behind a UInt64 byte count.
    Binary,
    /// As [`VtuEncoding::Binary`], with every array compressed by zlib: the
    /// smallest, and how VTK's own writers store arrays by default.
    #[default]
    Compressed,
}

/// A field to write on the points (one tuple per node) or the cells (one
/// tuple per tetrahedron) of a `.vtu` file.
///
/// `values` is flat and entity-major: component `c` of entity `i` is
/// `values[i * components + c]`. ParaView shows 1 component as a scalar,
/// 3 as a vector, 6 as a symmetric tensor (order xx, yy, zz, xy, yz, xz)
/// and 9 as a full tensor (row-major).
#[derive(Clone, Copy, Debug)]
pub struct VtuField<'a> {
    /// Array name shown in ParaView; must be unique within its list.
    pub name: &'a str,
    /// Number of components per entity (at least 1).
    pub components: usize,
    /// `components` values per entity, entity after entity.
    pub values: &'a [f64],
}

/// [`write_vtu_with`] in the default encoding, [`VtuEncoding::Compressed`].
pub fn write_vtu(
    path: &Path,
    mesh: &TetMesh,
    point_data: &[VtuField],
    cell_data: &[VtuField],
) -> io::Result<()> {
    write_vtu_with(path, mesh, point_data, cell_data, VtuEncoding::Compressed)
}

/// Writes `mesh` with its fields to `path` as a VTK XML `UnstructuredGrid`
/// (`.vtu`) that ParaView opens, with every data array in `encoding`:
/// Points (Float64, 3 components), Cells (Int64 connectivity and offsets,
/// UInt8 types, all 10 = `VTK_TETRA`), PointData from `point_data`, and
/// CellData holding an Int32 array `"tag"` with `mesh.tet_tags` followed by
/// `cell_data`.
///
/// Fields are checked before anything is written: a wrong number of values
/// for the mesh, zero components, an empty, repeated or reserved (`"tag"`)
/// name, or a non-finite value is an [`io::ErrorKind::InvalidInput`] error
/// that names the field, as are mesh arrays that disagree. Non-finite
/// values are refused in every encoding, so that which fields a file
/// accepts does not depend on its encoding: ParaView's ASCII reader cannot
/// parse them. The file is written to `path.with_extension("vtu.tmp")` and
/// renamed onto `path`, so a viewer never sees a partial file.
pub fn write_vtu_with(
    path: &Path,
    mesh: &TetMesh,
    point_data: &[VtuField],
    cell_data: &[VtuField],
    encoding: VtuEncoding,
) -> io::Result<()> {
    check_volume_arrays(mesh)?;
    check_fields("point", point_data, mesh.n_nodes(), "nodes")?;
    check_fields("cell", cell_data, mesh.n_tets(), "tetrahedra")?;
    if cell_data.iter().any(|f| f.name == TAG_ARRAY) {
        return Err(invalid_input(format!(
            "cell field name {TAG_ARRAY:?} is reserved for the physical tags"
        )));
    }
    let n_tets = mesh.n_tets();
    write_atomically(path, &path.with_extension("vtu.tmp"), |w| {
        writeln!(w, r#"<?xml version="1.0"?>"#)?;
        let compressor = match encoding {
            VtuEncoding::Compressed => r#" compressor="vtkZLibDataCompressor""#,
            VtuEncoding::Ascii | VtuEncoding::Binary => "",
        };
        writeln!(
            w,
            r#"<VTKFile type="UnstructuredGrid" version="1.0" byte_order="LittleEndian" header_type="UInt64"{compressor}>"#
        )?;
        writeln!(w, "  <UnstructuredGrid>")?;
        writeln!(
            w,
            r#"    <Piece NumberOfPoints="{}" NumberOfCells="{n_tets}">"#,
            mesh.n_nodes()
        )?;
        let field = |w: &mut _, f: &VtuField| {
            let values = f.values.iter().copied();
            write_array(w, encoding, f.name, f.components, f.components, values)
        };

        writeln!(w, "      <PointData>")?;
        for f in point_data {
            field(w, f)?;
        }
        writeln!(w, "      </PointData>")?;

        writeln!(w, "      <CellData>")?;
        let tags = mesh.tet_tags.iter().copied();
        write_array(w, encoding, TAG_ARRAY, 1, 1, tags)?;
        for f in cell_data {
            field(w, f)?;
        }
        writeln!(w, "      </CellData>")?;

        writeln!(w, "      <Points>")?;
        let coordinates = (0..3 * mesh.n_nodes()).map(|k| mesh.nodes[k / 3][k % 3]);
        write_array(w, encoding, "Points", 3, 3, coordinates)?;
        writeln!(w, "      </Points>")?;

        // Node indices are below `mesh.n_nodes()`, so they fit an Int64.
        writeln!(w, "      <Cells>")?;
        let connectivity = mesh.tets.as_flattened().iter().map(|&i| i as i64);
        write_array(w, encoding, "connectivity", 1, 4, connectivity)?;
        let offsets = (1..n_tets + 1).map(|e| 4 * e as i64);
        write_array(w, encoding, "offsets", 1, 1, offsets)?;
        let types = std::iter::repeat_n(VTK_TETRA, n_tets);
        write_array(w, encoding, "types", 1, 1, types)?;
        writeln!(w, "      </Cells>")?;

        writeln!(w, "    </Piece>")?;
        writeln!(w, "  </UnstructuredGrid>")?;
        writeln!(w, "</VTKFile>")
    })
}

/// Writes particles (an SPH state) to `path` as a `.vtu` of `VTK_VERTEX`
/// cells, one per point, with `point_data` on them, compressed: ParaView
/// shows them as points to colour by any field (or as spheres with its
/// Point Gaussian representation). Fields are checked as by
/// [`write_vtu_with`], and the file is written to a temporary name and
/// renamed.
pub fn write_points_vtu(
    path: &Path,
    points: &[[f64; 3]],
    point_data: &[VtuField],
) -> io::Result<()> {
    check_fields("point", point_data, points.len(), "points")?;
    let encoding = VtuEncoding::Compressed;
    let n = points.len();
    write_atomically(path, &path.with_extension("vtu.tmp"), |w| {
        writeln!(w, r#"<?xml version="1.0"?>"#)?;
        writeln!(
            w,
            r#"<VTKFile type="UnstructuredGrid" version="1.0" byte_order="LittleEndian" header_type="UInt64" compressor="vtkZLibDataCompressor">"#
        )?;
        writeln!(w, "  <UnstructuredGrid>")?;
        writeln!(w, r#"    <Piece NumberOfPoints="{n}" NumberOfCells="{n}">"#)?;
        writeln!(w, "      <PointData>")?;
        for f in point_data {
            let values = f.values.iter().copied();
            write_array(w, encoding, f.name, f.components, f.components, values)?;
        }
        writeln!(w, "      </PointData>")?;
        writeln!(w, "      <Points>")?;
        let coordinates = (0..3 * n).map(|k| points[k / 3][k % 3]);
        write_array(w, encoding, "Points", 3, 3, coordinates)?;
        writeln!(w, "      </Points>")?;
        writeln!(w, "      <Cells>")?;
        write_array(w, encoding, "connectivity", 1, 1, (0..n).map(|i| i as i64))?;
        write_array(w, encoding, "offsets", 1, 1, (1..=n).map(|i| i as i64))?;
        write_array(
            w,
            encoding,
            "types",
            1,
            1,
            std::iter::repeat_n(VTK_VERTEX, n),
        )?;
        writeln!(w, "      </Cells>")?;
        writeln!(w, "    </Piece>")?;
        writeln!(w, "  </UnstructuredGrid>")?;
        writeln!(w, "</VTKFile>")
    })
}

/// Writes a ParaView collection (`.pvd`) listing the `.vtu` files of a
/// series with their times: each `(time, file)` entry becomes a
/// `<DataSet timestep=… file=…/>`, in the order given, and ParaView then
/// plays them as one time-dependent data set.
///
/// File names are written as given and must be relative (to the directory
/// of the `.pvd`), so a results folder stays readable when moved; absolute
/// or empty names and non-finite times are [`io::ErrorKind::InvalidInput`]
/// errors. Written to `path.with_extension("pvd.tmp")` and renamed onto
/// `path`, so the collection can be rewritten after every step of a running
/// series without a viewer ever reading half of it.
pub fn write_pvd(path: &Path, entries: &[(f64, String)]) -> io::Result<()> {
    for (time, file) in entries {
        if !time.is_finite() {
            return Err(invalid_input(format!(
                "time {time} of {file:?} is not finite"
            )));
        }
        if file.is_empty() || Path::new(file).is_absolute() {
            return Err(invalid_input(format!(
                "collection entry {file:?} must be a non-empty path relative to the .pvd file"
            )));
        }
    }
    write_atomically(path, &path.with_extension("pvd.tmp"), |w| {
        writeln!(w, r#"<?xml version="1.0"?>"#)?;
        writeln!(
            w,
            r#"<VTKFile type="Collection" version="0.1" byte_order="LittleEndian">"#
        )?;
        writeln!(w, "  <Collection>")?;
        for (time, file) in entries {
            writeln!(
                w,
                r#"    <DataSet timestep="{time}" group="" part="0" file="{}"/>"#,
                Escaped(file)
            )?;
        }
        writeln!(w, "  </Collection>")?;
        writeln!(w, "</VTKFile>")
    })
}

/// Checks a list of fields against the `count` entities (`what`) they
/// describe; `kind` ("point" or "cell") names the list in messages.
fn check_fields(kind: &str, fields: &[VtuField], count: usize, what: &str) -> io::Result<()> {
    let mut seen = HashSet::new();
    for f in fields {
        if f.name.is_empty() {
            return Err(invalid_input(format!("a {kind} field has an empty name")));
        }
        if !seen.insert(f.name) {
            return Err(invalid_input(format!(
                "{kind} field {:?} is given twice",
                f.name
            )));
        }
        if f.components == 0 {
            return Err(invalid_input(format!(
                "{kind} field {:?} has 0 components",
                f.name
            )));
        }
        let expected = count.checked_mul(f.components);
        if expected != Some(f.values.len()) {
            return Err(invalid_input(format!(
                "{kind} field {:?} has {} values, but {count} {what} × {} components need {}",
                f.name,
                f.values.len(),
                f.components,
                expected.map_or_else(|| "more than fit in memory".to_owned(), |n| n.to_string())
            )));
        }
        if let Some(i) = f.values.iter().position(|v| !v.is_finite()) {
            return Err(invalid_input(format!(
                "{kind} field {:?} has the non-finite value {} at entity {}, component {}, \
                 which ParaView's ASCII reader cannot parse",
                f.name,
                f.values[i],
                i / f.components,
                i % f.components
            )));
        }
    }
    Ok(())
}

fn invalid_input(message: String) -> io::Error {
    io::Error::new(io::ErrorKind::InvalidInput, message)
}

/// A value type of VTK data arrays.
trait Scalar: Copy {
    /// VTK's name of the type (the `type` attribute of a `DataArray`).
    const VTK_TYPE: &'static str;
    /// Appends the little-endian bytes of the value to `bytes`.
    fn put_le(self, bytes: &mut Vec<u8>);
    /// Writes the value as ASCII text.
    fn write_ascii(self, w: &mut impl Write) -> io::Result<()>;
}

impl Scalar for f64 {
    const VTK_TYPE: &'static str = "Float64";
    fn put_le(self, bytes: &mut Vec<u8>) {
        bytes.extend_from_slice(&self.to_le_bytes());
    }
    fn write_ascii(self, w: &mut impl Write) -> io::Result<()> {
        write!(w, "{:e}", readable(self))
    }
}

macro_rules! integer_scalar {
    ($($ty:ty => $name:literal),*) => {$(
        impl Scalar for $ty {
            const VTK_TYPE: &'static str = $name;
            fn put_le(self, bytes: &mut Vec<u8>) {
                bytes.extend_from_slice(&self.to_le_bytes());
            }
            fn write_ascii(self, w: &mut impl Write) -> io::Result<()> {
                write!(w, "{self}")
            }
        }
    )*};
}

integer_scalar!(i32 => "Int32", i64 => "Int64", u8 => "UInt8");

/// Writes a `DataArray` of `components`-tuples; in ASCII, `per_line`
/// values go to a line (a tuple, or the four nodes of a tetrahedron).
fn write_array<T: Scalar>(
    w: &mut impl Write,
    encoding: VtuEncoding,
    name: &str,
    components: usize,
    per_line: usize,
    values: impl Iterator<Item = T>,
) -> io::Result<()> {
    let format = match encoding {
        VtuEncoding::Ascii => "ascii",
        VtuEncoding::Binary | VtuEncoding::Compressed => "binary",
    };
    writeln!(
        w,
        r#"        <DataArray type="{}" Name="{}" NumberOfComponents="{components}" format="{format}">"#,
        T::VTK_TYPE,
        Escaped(name)
    )?;
    if encoding == VtuEncoding::Ascii {
        for (i, v) in values.enumerate() {
            v.write_ascii(w)?;
            w.write_all(if (i + 1) % per_line == 0 { b"\n" } else { b" " })?;
        }
    } else {
        let mut bytes = Vec::new();
        for v in values {
            v.put_le(&mut bytes);
        }
        w.write_all(b"          ")?;
        if encoding == VtuEncoding::Compressed {
            // Two base64 streams, as VTK writes them: it encodes the block
            // header on its own, to rewrite it once the sizes are known.
            let (header, blocks) = zlib_blocks(&bytes)?;
            write_base64(w, &[&header])?;
            write_base64(w, &[&blocks])?;
        } else {
            write_base64(w, &[&(bytes.len() as u64).to_le_bytes(), &bytes])?;
        }
        w.write_all(b"\n")?;
    }
    writeln!(w, "        </DataArray>")
}

/// `bytes` compressed by zlib in blocks of [`ZLIB_BLOCK`] bytes (the last
/// may be shorter), and the header that VTK reads before them: the UInt64s
/// number of blocks, block size, size of the last block if shorter (else
/// 0), then the compressed size of each block.
fn zlib_blocks(bytes: &[u8]) -> io::Result<(Vec<u8>, Vec<u8>)> {
    let blocks = bytes.chunks(ZLIB_BLOCK);
    let mut header = Vec::new();
    for word in [blocks.len(), ZLIB_BLOCK, bytes.len() % ZLIB_BLOCK] {
        header.extend_from_slice(&(word as u64).to_le_bytes());
    }
    let mut compressed = Vec::new();
    let mut zlib = ZlibEncoder::new(Vec::new(), Compression::default());
    for block in blocks {
        zlib.write_all(block)?;
        // Ends this block's zlib stream and starts a fresh one.
        let stream = zlib.reset(Vec::new())?;
        header.extend_from_slice(&(stream.len() as u64).to_le_bytes());
        compressed.extend_from_slice(&stream);
    }
    Ok((header, compressed))
}

/// Writes `parts` as one base64 stream, padded only at its end.
fn write_base64(w: &mut impl Write, parts: &[&[u8]]) -> io::Result<()> {
    let mut encoder = EncoderWriter::new(w, &STANDARD);
    for part in parts {
        encoder.write_all(part)?;
    }
    encoder.finish().map(drop)
}

/// `v`, with subnormals flushed to a zero of the same sign (see the module
/// documentation); for ASCII only.
fn readable(v: f64) -> f64 {
    if v.is_subnormal() {
        0.0f64.copysign(v)
    } else {
        v
    }
}

/// Text escaped for an XML attribute value in double quotes.
struct Escaped<'a>(&'a str);

impl std::fmt::Display for Escaped<'_> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        for c in self.0.chars() {
            match c {
                '&' => f.write_str("&amp;")?,
                '<' => f.write_str("&lt;")?,
                '>' => f.write_str("&gt;")?,
                '"' => f.write_str("&quot;")?,
                '\'' => f.write_str("&apos;")?,
                '\n' => f.write_str("&#10;")?,
                '\r' => f.write_str("&#13;")?,
                '\t' => f.write_str("&#9;")?,
                c => write!(f, "{c}")?,
            }
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use base64::Engine;
    use nalgebra::Point3;
    use std::io::Read;

    /// Two tetrahedra sharing the face (1, 2, 3).
    fn two_tets() -> TetMesh {
        TetMesh {
            nodes: vec![
                Point3::new(0.0, 0.0, 0.0),
                Point3::new(1.0, 0.0, 0.0),
                Point3::new(0.0, 1.0, 0.0),
                Point3::new(0.0, 0.0, 1.0),
                Point3::new(1.0, 1.0, 1.0),
            ],
            tets: vec![[0, 1, 2, 3], [1, 4, 2, 3]],
            tet_tags: vec![3, 7],
            ..TetMesh::default()
        }
    }

    /// The start tag and the text between it and `</DataArray>` of the
    /// `DataArray` named `name`.
    fn array_text<'t>(xml: &'t str, name: &str) -> (&'t str, &'t str) {
        let key = format!("Name=\"{name}\"");
        let at = xml.find(&key).unwrap_or_else(|| panic!("no array {name}"));
        let start = xml[..at].rfind("<DataArray").unwrap();
        let open_end = at + xml[at..].find('>').unwrap() + 1;
        let close = open_end + xml[open_end..].find("</DataArray>").unwrap();
        (&xml[start..open_end], &xml[open_end..close])
    }

    /// The start tag and the whitespace-separated contents of an ASCII
    /// `DataArray`.
    fn data_array<'t>(xml: &'t str, name: &str) -> (&'t str, Vec<&'t str>) {
        let (tag, text) = array_text(xml, name);
        assert!(tag.contains(r#"format="ascii""#), "{tag}");
        (tag, text.split_whitespace().collect())
    }

    /// The start tag and the value bytes of a binary `DataArray`, after
    /// checking that its header counts exactly those bytes: the UInt64 byte
    /// count ahead of them in one base64 stream, or, `compressed`, the zlib
    /// block header encoded on its own ahead of the blocks.
    fn binary_array<'t>(xml: &'t str, name: &str, compressed: bool) -> (&'t str, Vec<u8>) {
        let (tag, text) = array_text(xml, name);
        assert!(tag.contains(r#"format="binary""#), "{tag}");
        let text = text.trim();
        if !compressed {
            let mut bytes = STANDARD.decode(text).unwrap();
            let values = bytes.split_off(8);
            let header = u64::from_le_bytes(bytes.try_into().unwrap());
            assert_eq!(header, values.len() as u64, "byte count of {name}");
            return (tag, values);
        }
        // Blocks, block size, last block size: 24 bytes, 32 characters.
        let words = |bytes: &[u8]| -> Vec<usize> {
            let words = bytes.chunks_exact(8);
            words
                .map(|b| u64::from_le_bytes(b.try_into().unwrap()) as usize)
                .collect()
        };
        let n_blocks = words(&STANDARD.decode(&text[..32]).unwrap())[0];
        let header_chars = (8 * (3 + n_blocks)).div_ceil(3) * 4;
        let header = words(&STANDARD.decode(&text[..header_chars]).unwrap());
        assert_eq!(header[..2], [n_blocks, ZLIB_BLOCK], "{name}");
        let blocks = STANDARD.decode(&text[header_chars..]).unwrap();
        assert_eq!(blocks.len(), header[3..].iter().sum::<usize>(), "{name}");
        let (mut values, mut at) = (Vec::new(), 0);
        for (i, &size) in header[3..].iter().enumerate() {
            let mut block = Vec::new();
            flate2::read::ZlibDecoder::new(&blocks[at..at + size])
                .read_to_end(&mut block)
                .unwrap();
            let last = i + 1 == n_blocks && header[2] != 0;
            let expect = if last { header[2] } else { ZLIB_BLOCK };
            assert_eq!(block.len(), expect, "block {i} of {name}");
            values.extend(block);
            at += size;
        }
        (tag, values)
    }

    fn le_f64(bytes: &[u8]) -> Vec<f64> {
        let words = bytes.chunks_exact(8);
        assert!(words.remainder().is_empty());
        words
            .map(|b| f64::from_le_bytes(b.try_into().unwrap()))
            .collect()
    }

    fn le_i64(bytes: &[u8]) -> Vec<i64> {
        let words = bytes.chunks_exact(8);
        assert!(words.remainder().is_empty());
        words
            .map(|b| i64::from_le_bytes(b.try_into().unwrap()))
            .collect()
    }

    fn floats(tokens: &[&str]) -> Vec<f64> {
        tokens.iter().map(|t| t.parse().unwrap()).collect()
    }

    /// Point fields of [`write_sample`]: displacement (3 components) and
    /// pressure, which holds a normal tiny value and a negative subnormal.
    fn sample_point_fields() -> (Vec<f64>, [f64; 5]) {
        let displacement = (0..15).map(|k| (k as f64 - 7.0) / 3.0).collect();
        (displacement, [1.5, -2.25, 1e-300, 12_345.678_9, -5e-324])
    }

    const SAMPLE_ENERGY: [f64; 2] = [0.1, 1.0 / 7.0];
    const SAMPLE_ENERGY_NAME: &str = "strain energy <J/m³> & more";

    /// Writes [`two_tets`] with the sample fields in `encoding` to `state.vtu`
    /// in `dir`, checks what all encodings share, and returns the file.
    fn write_sample(dir: &Path, encoding: VtuEncoding) -> String {
        let path = dir.join("state.vtu");
        let (displacement, pressure) = sample_point_fields();
        write_vtu_with(
            &path,
            &two_tets(),
            &[
                VtuField {
                    name: "displacement",
                    components: 3,
                    values: &displacement,
                },
                VtuField {
                    name: "pressure",
                    components: 1,
                    values: &pressure,
                },
            ],
            &[VtuField {
                name: SAMPLE_ENERGY_NAME,
                components: 1,
                values: &SAMPLE_ENERGY,
            }],
            encoding,
        )
        .unwrap();
        let xml = std::fs::read_to_string(&path).unwrap();
        let compressor = match encoding {
            VtuEncoding::Compressed => r#" compressor="vtkZLibDataCompressor""#,
            VtuEncoding::Ascii | VtuEncoding::Binary => "",
        };
        assert!(xml.starts_with(&format!(
            "<?xml version=\"1.0\"?>\n<VTKFile type=\"UnstructuredGrid\" version=\"1.0\" \
             byte_order=\"LittleEndian\" header_type=\"UInt64\"{compressor}>\n"
        )));
        assert!(xml.contains(r#"<Piece NumberOfPoints="5" NumberOfCells="2">"#));
        assert!(xml.trim_end().ends_with("</VTKFile>"));
        assert!(!xml.contains("appended"));
        for (name, ty, components) in [
            ("connectivity", "Int64", 1),
            ("offsets", "Int64", 1),
            ("types", "UInt8", 1),
            ("Points", "Float64", 3),
            ("displacement", "Float64", 3),
            ("pressure", "Float64", 1),
            ("tag", "Int32", 1),
            ("strain energy &lt;J/m³&gt; &amp; more", "Float64", 1),
        ] {
            let (tag, _) = array_text(&xml, name);
            assert!(tag.contains(&format!(r#"type="{ty}""#)), "{tag}");
            assert!(
                tag.contains(&format!(r#"NumberOfComponents="{components}""#)),
                "{tag}"
            );
        }

        // Point fields sit in PointData, cell fields and tags in CellData.
        let section = |open: &str, close: &str| {
            let a = xml.find(open).unwrap();
            xml[a..a + xml[a..].find(close).unwrap()].to_owned()
        };
        let point_data = section("<PointData>", "</PointData>");
        assert!(point_data.contains("\"displacement\"") && point_data.contains("\"pressure\""));
        let cell_data = section("<CellData>", "</CellData>");
        assert!(cell_data.contains("Name=\"tag\"") && cell_data.contains("strain energy"));

        let files: Vec<_> = std::fs::read_dir(dir)
            .unwrap()
            .map(|e| e.unwrap().file_name())
            .collect();
        assert_eq!(files, ["state.vtu"], "no temporary file is left");
        xml
    }

    #[test]
    fn writes_ascii_structure_and_fields() {
        let dir = tempfile::tempdir().unwrap();
        let xml = write_sample(dir.path(), VtuEncoding::Ascii);
        assert!(!xml.contains("binary"));

        // One tetrahedron, one tuple a line.
        let (_, conn) = array_text(&xml, "connectivity");
        assert_eq!(conn, "\n0 1 2 3\n1 4 2 3\n        ");
        assert_eq!(data_array(&xml, "offsets").1, ["4", "8"]);
        assert_eq!(data_array(&xml, "types").1, ["10", "10"]);

        let points = data_array(&xml, "Points").1;
        let mesh = two_tets();
        let expect: Vec<f64> = mesh.nodes.iter().flat_map(|p| [p.x, p.y, p.z]).collect();
        assert_eq!(floats(&points), expect);

        let (displacement, pressure) = sample_point_fields();
        let values = data_array(&xml, "displacement").1;
        assert_eq!(floats(&values), displacement, "bit-identical round trip");
        let mut readable_pressure = pressure;
        readable_pressure[4] = -0.0;
        let written = floats(&data_array(&xml, "pressure").1);
        assert_eq!(written, readable_pressure);
        assert!(
            written[4].is_sign_negative(),
            "a flushed subnormal keeps its sign"
        );

        assert_eq!(data_array(&xml, "tag").1, ["3", "7"]);
        let (_, values) = data_array(&xml, "strain energy &lt;J/m³&gt; &amp; more");
        assert_eq!(floats(&values), SAMPLE_ENERGY);
    }

    #[test]
    fn writes_binary_bit_exact() {
        for encoding in [VtuEncoding::Binary, VtuEncoding::Compressed] {
            let compressed = encoding == VtuEncoding::Compressed;
            let dir = tempfile::tempdir().unwrap();
            let xml = write_sample(dir.path(), encoding);
            assert!(!xml.contains("ascii"));
            let array = |name| binary_array(&xml, name, compressed).1;

            assert_eq!(array("types"), [VTK_TETRA; 2]);
            assert_eq!(le_i64(&array("connectivity")), [0, 1, 2, 3, 1, 4, 2, 3]);
            assert_eq!(le_i64(&array("offsets")), [4, 8]);
            let mesh = two_tets();
            let expect: Vec<f64> = mesh.nodes.iter().flat_map(|p| [p.x, p.y, p.z]).collect();
            assert_eq!(le_f64(&array("Points")), expect);

            // Every value comes back bit for bit, the subnormal included.
            let (displacement, pressure) = sample_point_fields();
            let bytes = array("displacement");
            assert_eq!(bytes.len(), 8 * displacement.len());
            assert_eq!(le_f64(&bytes), displacement);
            let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
            assert_eq!(bits(&le_f64(&array("pressure"))), bits(&pressure));
            let energy = array("strain energy &lt;J/m³&gt; &amp; more");
            assert_eq!(le_f64(&energy), SAMPLE_ENERGY);

            let tags: Vec<i32> = array("tag")
                .chunks_exact(4)
                .map(|b| i32::from_le_bytes(b.try_into().unwrap()))
                .collect();
            assert_eq!(tags, mesh.tet_tags);

            if !compressed {
                // Header and values form one base64 stream, as VTK writes
                // it: the UInt64 count 2 then the bytes 10, 10, and the
                // count 8 then the Int32 tags 3, 7, padded only at the end.
                let (_, types) = array_text(&xml, "types");
                assert_eq!(types, "\n          AgAAAAAAAAAKCg==\n        ");
                let (_, tags) = array_text(&xml, "tag");
                assert_eq!(tags.trim(), "CAAAAAAAAAADAAAABwAAAA==");
            }
        }
    }

    #[test]
    fn compressed_blocks_follow_vtk_layout() {
        // 8192 tetrahedra: 32 768 bytes of Int32 tags (one full block),
        // 65 536 of Int64 offsets (two) and 8192 of UInt8 types (one short).
        let n_tets = 8192;
        let mesh = TetMesh {
            nodes: (0..n_tets + 3)
                .map(|i| Point3::new(i as f64, 0.0, 0.0))
                .collect(),
            tets: (0..n_tets).map(|e| [e, e + 1, e + 2, e + 3]).collect(),
            tet_tags: (0..n_tets as i32).collect(),
            ..TetMesh::default()
        };
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("blocks.vtu");
        write_vtu(&path, &mesh, &[], &[]).unwrap();
        let xml = std::fs::read_to_string(&path).unwrap();
        let leading_words = |name| -> Vec<u64> {
            let text = array_text(&xml, name).1.trim();
            let bytes = STANDARD.decode(&text[..32]).unwrap();
            let words = bytes.chunks_exact(8);
            words
                .map(|b| u64::from_le_bytes(b.try_into().unwrap()))
                .collect()
        };
        // Number of blocks, block size, size of a short last block or 0.
        assert_eq!(leading_words("tag"), [1, 32_768, 0]);
        assert_eq!(leading_words("offsets"), [2, 32_768, 0]);
        assert_eq!(leading_words("types"), [1, 32_768, 8192]);

        let tags: Vec<i32> = binary_array(&xml, "tag", true)
            .1
            .chunks_exact(4)
            .map(|b| i32::from_le_bytes(b.try_into().unwrap()))
            .collect();
        assert_eq!(tags, mesh.tet_tags);
        let offsets = le_i64(&binary_array(&xml, "offsets", true).1);
        assert!(
            offsets
                .iter()
                .enumerate()
                .all(|(e, &o)| o == 4 * (e as i64 + 1))
        );
        assert_eq!(binary_array(&xml, "types", true).1, [VTK_TETRA; 8192]);
    }

    /// Particles as vertex cells: the points and a field read back bit
    /// for bit, one cell per point of type 1 with offsets 1, 2, …
    #[test]
    fn writes_points_as_vertex_cells() {
        let points = [[0.1, 0.2, 0.0], [1.5, -0.25, 0.0], [3.0, 1e-3, 0.0]];
        let pressure = [1.0e5, -3.5, 1e-300];
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("particles.vtu");
        let field = VtuField {
            name: "pressure",
            components: 1,
            values: &pressure,
        };
        write_points_vtu(&path, &points, &[field]).unwrap();
        let xml = std::fs::read_to_string(&path).unwrap();
        assert!(
            xml.contains(r#"NumberOfPoints="3" NumberOfCells="3""#),
            "{xml}"
        );
        let coordinates = le_f64(&binary_array(&xml, "Points", true).1);
        assert_eq!(coordinates, points.as_flattened());
        assert_eq!(le_f64(&binary_array(&xml, "pressure", true).1), pressure);
        assert_eq!(
            le_i64(&binary_array(&xml, "connectivity", true).1),
            [0, 1, 2]
        );
        assert_eq!(le_i64(&binary_array(&xml, "offsets", true).1), [1, 2, 3]);
        assert_eq!(binary_array(&xml, "types", true).1, [VTK_VERTEX; 3]);
        let short = VtuField {
            name: "pressure",
            components: 1,
            values: &pressure[..2],
        };
        let error = write_points_vtu(&path, &points, &[short]).unwrap_err();
        assert!(error.to_string().contains("pressure"), "{error}");
    }

    #[test]
    fn writes_without_fields() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("bare.vtu");
        write_vtu(&path, &two_tets(), &[], &[]).unwrap();
        let xml = std::fs::read_to_string(&path).unwrap();
        assert!(xml.contains(r#"compressor="vtkZLibDataCompressor""#));
        assert!(xml.contains("<PointData>\n      </PointData>"));
        let tags = binary_array(&xml, "tag", true).1;
        assert_eq!(tags, [3, 0, 0, 0, 7, 0, 0, 0]);

        for encoding in [VtuEncoding::Binary, VtuEncoding::Compressed] {
            write_vtu_with(&path, &TetMesh::default(), &[], &[], encoding).unwrap();
            let xml = std::fs::read_to_string(&path).unwrap();
            assert!(xml.contains(r#"<Piece NumberOfPoints="0" NumberOfCells="0">"#));
            for name in ["Points", "connectivity", "offsets", "types", "tag"] {
                let compressed = encoding == VtuEncoding::Compressed;
                assert!(binary_array(&xml, name, compressed).1.is_empty(), "{name}");
            }
        }
    }

    #[test]
    fn mismatched_fields_are_refused_by_name() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("bad.vtu");
        let mesh = two_tets();
        let short = [0.0; 14];
        let err = write_vtu(
            &path,
            &mesh,
            &[VtuField {
                name: "displacement",
                components: 3,
                values: &short,
            }],
            &[],
        )
        .unwrap_err();
        assert_eq!(err.kind(), io::ErrorKind::InvalidInput);
        let text = err.to_string();
        assert!(
            text.contains("point field \"displacement\" has 14 values"),
            "{text}"
        );
        assert!(text.contains("5 nodes × 3 components need 15"), "{text}");

        let cells = [1.0; 3];
        let err = write_vtu(
            &path,
            &mesh,
            &[],
            &[VtuField {
                name: "energy",
                components: 1,
                values: &cells,
            }],
        )
        .unwrap_err();
        assert!(
            err.to_string()
                .contains("cell field \"energy\" has 3 values"),
            "{err}"
        );

        let nan = [0.0, f64::NAN];
        let err = write_vtu(
            &path,
            &mesh,
            &[],
            &[VtuField {
                name: "energy",
                components: 1,
                values: &nan,
            }],
        )
        .unwrap_err();
        assert!(
            err.to_string()
                .contains("\"energy\" has the non-finite value NaN at entity 1")
        );

        let two = [0.0, 1.0];
        let tag_field = VtuField {
            name: "tag",
            components: 1,
            values: &two,
        };
        let err = write_vtu(&path, &mesh, &[], &[tag_field]).unwrap_err();
        assert!(err.to_string().contains("reserved"), "{err}");
        let err = write_vtu(
            &path,
            &mesh,
            &[],
            &[
                VtuField {
                    name: "e",
                    ..tag_field
                },
                VtuField {
                    name: "e",
                    ..tag_field
                },
            ],
        )
        .unwrap_err();
        assert!(err.to_string().contains("\"e\" is given twice"), "{err}");

        let mut broken = two_tets();
        broken.tet_tags.pop();
        let err = write_vtu(&path, &broken, &[], &[]).unwrap_err();
        assert!(err.to_string().contains("tet_tags"), "{err}");
        assert!(!path.exists(), "nothing is written for refused input");
    }

    #[test]
    fn large_mesh_is_written_whole() {
        // 200 000 tetrahedra over a strip of nodes: the writer does not
        // look at geometry, so any in-range connectivity will do. With its
        // one 3-component point field this file takes 3.6 MB compressed
        // (the default), 24.8 MB binary and 23.0 MB ASCII (measured): its
        // integer arrays, which base64 makes longer than their decimal
        // digits, dominate it, and zlib shrinks them tenfold or more.
        let n_tets = 200_000;
        let nodes: Vec<Point3<f64>> = (0..n_tets + 3)
            .map(|i| Point3::new(i as f64 * 1e-3, (i % 7) as f64, 0.1 * (i % 3) as f64))
            .collect();
        let mesh = TetMesh {
            tets: (0..n_tets).map(|e| [e, e + 1, e + 2, e + 3]).collect(),
            tet_tags: vec![1; n_tets],
            nodes,
            ..TetMesh::default()
        };
        let u: Vec<f64> = (0..3 * mesh.n_nodes()).map(|k| k as f64 / 9.0).collect();
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("big.vtu");
        write_vtu(
            &path,
            &mesh,
            &[VtuField {
                name: "u",
                components: 3,
                values: &u,
            }],
            &[],
        )
        .unwrap();
        let xml = std::fs::read_to_string(&path).unwrap();
        let array = |name| binary_array(&xml, name, true).1;
        let offsets = le_i64(&array("offsets"));
        assert_eq!(offsets.len(), n_tets);
        assert_eq!(offsets[n_tets - 1], 4 * n_tets as i64);
        let conn = le_i64(&array("connectivity"));
        assert_eq!(conn[4 * n_tets - 1], n_tets as i64 + 2);
        assert_eq!(le_f64(&array("u")), u);
    }

    #[test]
    fn writes_collection() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("series.pvd");
        let entries = vec![
            (0.0, "series_0000.vtu".to_owned()),
            (0.1, "steps/series_0001.vtu".to_owned()),
            (1.0 / 3.0, "a&b.vtu".to_owned()),
        ];
        write_pvd(&path, &entries).unwrap();
        let xml = std::fs::read_to_string(&path).unwrap();
        assert!(xml.contains(r#"<VTKFile type="Collection""#));
        let sets: Vec<&str> = xml.lines().filter(|l| l.contains("<DataSet")).collect();
        assert_eq!(
            sets,
            [
                r#"    <DataSet timestep="0" group="" part="0" file="series_0000.vtu"/>"#,
                r#"    <DataSet timestep="0.1" group="" part="0" file="steps/series_0001.vtu"/>"#,
                r#"    <DataSet timestep="0.3333333333333333" group="" part="0" file="a&amp;b.vtu"/>"#,
            ]
        );
        assert!(xml.contains("<Collection>") && xml.contains("</Collection>"));
        assert!(!dir.path().join("series.pvd.tmp").exists());

        for bad in [
            vec![(f64::INFINITY, "x.vtu".to_owned())],
            vec![(0.0, "/abs/x.vtu".to_owned())],
            vec![(0.0, String::new())],
        ] {
            let err = write_pvd(&dir.path().join("bad.pvd"), &bad).unwrap_err();
            assert_eq!(err.kind(), io::ErrorKind::InvalidInput, "{err}");
        }
        assert!(!dir.path().join("bad.pvd").exists());
    }

    #[test]
    fn failed_write_leaves_no_file() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("missing-dir").join("x.vtu");
        let err = write_vtu(&path, &two_tets(), &[], &[]).unwrap_err();
        assert_eq!(err.kind(), io::ErrorKind::NotFound);
    }
}
