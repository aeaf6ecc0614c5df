//! VTK XML output for ParaView: one `.vtu` file per state, and `.pvd`
//! collections that bind the states of a series to their times.
//!
//! Three kinds of `.vtu` are written: tetrahedral meshes ([`write_vtu`]),
//! particles ([`write_points_vtu`]) and triangle surfaces
//! ([`write_surface_vtu`]); [`read_surface_vtu`] reads the surfaces back
//! (and triangle `.vtu` files from VTK itself, within the limits it
//! documents), so a surface can travel through ParaView and return.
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
use std::io::{self, Read, Write};
use std::path::Path;

use base64::Engine;
use base64::engine::general_purpose::STANDARD;
use base64::write::EncoderWriter;
use flate2::Compression;
use flate2::write::ZlibEncoder;

use nalgebra::Point3;

use super::TetMesh;
use super::gmsh::{check_volume_arrays, write_atomically};
use super::surface::{SurfaceReadError, TriMesh, check_surface_arrays};

/// VTK's cell type number for the linear tetrahedron (`VTK_TETRA`).
const VTK_TETRA: u8 = 10;
/// VTK's cell type number for the linear triangle (`VTK_TRIANGLE`).
const VTK_TRIANGLE: u8 = 5;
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
        write_grid_start(w, encoding, mesh.n_nodes(), n_tets)?;
        write_fields(w, encoding, "PointData", point_data, |_| Ok(()))?;
        write_fields(w, encoding, "CellData", cell_data, |w| {
            write_array(w, encoding, TAG_ARRAY, 1, 1, mesh.tet_tags.iter().copied())
        })?;
        let coordinates = mesh.nodes.iter().flat_map(|p| [p.x, p.y, p.z]);
        let cells = Cells {
            connectivity: mesh.tets.as_flattened(),
            corners: 4,
            vtk_type: VTK_TETRA,
        };
        write_points_and_cells(w, encoding, coordinates, &cells)?;
        write_grid_end(w)
    })
}

/// Cells of one VTK type, each of `corners` points listed in
/// `connectivity`.
struct Cells<'a> {
    connectivity: &'a [usize],
    corners: usize,
    vtk_type: u8,
}

/// A `<PointData>` or `<CellData>` element (`element`): what `lead` writes
/// first, then `fields`.
fn write_fields<W: Write>(
    w: &mut W,
    encoding: VtuEncoding,
    element: &str,
    fields: &[VtuField],
    lead: impl FnOnce(&mut W) -> io::Result<()>,
) -> io::Result<()> {
    writeln!(w, "      <{element}>")?;
    lead(w)?;
    for f in fields {
        let values = f.values.iter().copied();
        write_array(w, encoding, f.name, f.components, f.components, values)?;
    }
    writeln!(w, "      </{element}>")
}

/// The `<Points>` (x, y, z of each point in turn) and `<Cells>` elements.
/// Point indices are below the number of points, so they fit an Int64.
fn write_points_and_cells(
    w: &mut impl Write,
    encoding: VtuEncoding,
    coordinates: impl Iterator<Item = f64>,
    cells: &Cells,
) -> io::Result<()> {
    let n = cells.connectivity.len() / cells.corners;
    writeln!(w, "      <Points>")?;
    write_array(w, encoding, "Points", 3, 3, coordinates)?;
    writeln!(w, "      </Points>")?;
    writeln!(w, "      <Cells>")?;
    let connectivity = cells.connectivity.iter().map(|&i| i as i64);
    write_array(w, encoding, "connectivity", 1, cells.corners, connectivity)?;
    let offsets = (1..n + 1).map(|e| (cells.corners * e) as i64);
    write_array(w, encoding, "offsets", 1, 1, offsets)?;
    let types = std::iter::repeat_n(cells.vtk_type, n);
    write_array(w, encoding, "types", 1, 1, types)?;
    writeln!(w, "      </Cells>")
}

/// Writes the start of a `.vtu` file up to the opening `<Piece>` of
/// `n_points` points and `n_cells` cells.
fn write_grid_start(
    w: &mut impl Write,
    encoding: VtuEncoding,
    n_points: usize,
    n_cells: usize,
) -> io::Result<()> {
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
        r#"    <Piece NumberOfPoints="{n_points}" NumberOfCells="{n_cells}">"#
    )
}

/// Closes what [`write_grid_start`] opened.
fn write_grid_end(w: &mut impl Write) -> io::Result<()> {
    writeln!(w, "    </Piece>")?;
    writeln!(w, "  </UnstructuredGrid>")?;
    writeln!(w, "</VTKFile>")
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
    let identity: Vec<usize> = (0..n).collect();
    write_atomically(path, &path.with_extension("vtu.tmp"), |w| {
        write_grid_start(w, encoding, n, n)?;
        write_fields(w, encoding, "PointData", point_data, |_| Ok(()))?;
        let cells = Cells {
            connectivity: &identity,
            corners: 1,
            vtk_type: VTK_VERTEX,
        };
        write_points_and_cells(w, encoding, points.iter().flatten().copied(), &cells)?;
        write_grid_end(w)
    })
}

/// [`write_surface_vtu_with`] in the default encoding,
/// [`VtuEncoding::Compressed`].
pub fn write_surface_vtu(
    path: &Path,
    mesh: &TriMesh,
    point_data: &[VtuField],
    cell_data: &[VtuField],
) -> io::Result<()> {
    write_surface_vtu_with(path, mesh, point_data, cell_data, VtuEncoding::Compressed)
}

/// Writes a triangle surface with its fields to `path` as a `.vtu` of
/// `VTK_TRIANGLE` (5) cells that ParaView opens, every data array in
/// `encoding`: Points (Float64, 3 components), Cells (Int64 connectivity
/// and offsets, UInt8 types), PointData from `point_data` (one tuple per
/// vertex) and CellData from `cell_data` (one tuple per triangle).
///
/// Fields are checked as by [`write_vtu_with`], and vertex indices out of
/// range and non-finite coordinates are [`io::ErrorKind::InvalidInput`]
/// errors, found before anything is written. The file is written to
/// `path.with_extension("vtu.tmp")` and renamed onto `path`.
/// [`read_surface_vtu`] reads it back.
pub fn write_surface_vtu_with(
    path: &Path,
    mesh: &TriMesh,
    point_data: &[VtuField],
    cell_data: &[VtuField],
    encoding: VtuEncoding,
) -> io::Result<()> {
    check_surface_arrays(mesh)?;
    check_fields("point", point_data, mesh.n_vertices(), "vertices")?;
    check_fields("cell", cell_data, mesh.n_triangles(), "triangles")?;
    let n = mesh.n_triangles();
    write_atomically(path, &path.with_extension("vtu.tmp"), |w| {
        write_grid_start(w, encoding, mesh.n_vertices(), n)?;
        write_fields(w, encoding, "PointData", point_data, |_| Ok(()))?;
        write_fields(w, encoding, "CellData", cell_data, |_| Ok(()))?;
        let coordinates = mesh.vertices.iter().flat_map(|p| [p.x, p.y, p.z]);
        let cells = Cells {
            connectivity: mesh.triangles.as_flattened(),
            corners: 3,
            vtk_type: VTK_TRIANGLE,
        };
        write_points_and_cells(w, encoding, coordinates, &cells)?;
        write_grid_end(w)
    })
}

/// Reads the triangle surface of a `.vtu` file: its points and its cells,
/// which must all be triangles (`VTK_TRIANGLE`, 5); fields are not read.
///
/// Reads what [`write_surface_vtu_with`] writes in each [`VtuEncoding`],
/// and more generally one-`Piece` `UnstructuredGrid` files with inline
/// ASCII or base64 binary data arrays of any VTK number type, UInt32 or
/// UInt64 headers, uncompressed or zlib-compressed, little-endian.
/// Appended data, other compressors, big-endian data and several pieces
/// are refused with a message that says so. Errors name the file as `path`
/// gives it and what is wrong: a missing element or array, an array of the
/// wrong length or type, a cell that is not a triangle (its index and VTK
/// type), an index out of range, a non-finite coordinate, no cells.
pub fn read_surface_vtu(path: &Path) -> Result<TriMesh, SurfaceReadError> {
    let file = path.display().to_string();
    let text = std::fs::read_to_string(path).map_err(|error| SurfaceReadError::Io {
        file: file.clone(),
        error,
    })?;
    let format_error = |message: String| SurfaceReadError::Format {
        file: file.clone(),
        message,
    };
    let (grid, _) = element(&text, "VTKFile")
        .ok_or_else(|| format_error("no <VTKFile> element: not a VTK XML file".into()))?;
    let attribute = |name: &str| {
        grid.attributes
            .iter()
            .find(|a| a.0 == name)
            .map(|a| a.1.as_str())
    };
    if attribute("type") != Some("UnstructuredGrid") {
        return Err(format_error(format!(
            "VTKFile type {:?} is not \"UnstructuredGrid\"",
            attribute("type").unwrap_or("")
        )));
    }
    if let Some(order) = attribute("byte_order").filter(|&o| o != "LittleEndian") {
        return Err(format_error(format!(
            "byte_order {order:?} is not supported, only \"LittleEndian\""
        )));
    }
    let header = match attribute("header_type").unwrap_or("UInt32") {
        "UInt32" => 4,
        "UInt64" => 8,
        other => {
            return Err(format_error(format!(
                "header_type {other:?} is not UInt32 or UInt64"
            )));
        }
    };
    let compressed = match attribute("compressor") {
        None | Some("") => false,
        Some("vtkZLibDataCompressor") => true,
        Some(other) => {
            return Err(format_error(format!(
                "compressor {other:?} is not supported, only \"vtkZLibDataCompressor\""
            )));
        }
    };
    let (piece, piece_end) =
        element(grid.body, "Piece").ok_or_else(|| format_error("no <Piece> element".into()))?;
    if element(&grid.body[piece_end..], "Piece").is_some() {
        return Err(format_error(
            "more than one <Piece>: only single-piece files are read".into(),
        ));
    }
    let count = |name: &str| -> Result<usize, SurfaceReadError> {
        let value = piece
            .attributes
            .iter()
            .find(|a| a.0 == name)
            .map(|a| a.1.as_str());
        value.and_then(|v| v.trim().parse().ok()).ok_or_else(|| {
            format_error(format!(
                "the <Piece> attribute {name} is {}, not a count",
                value.map_or_else(|| "missing".to_owned(), |v| format!("{v:?}"))
            ))
        })
    };
    let (n_points, n_cells) = (count("NumberOfPoints")?, count("NumberOfCells")?);
    let section = |name: &str| {
        element(piece.body, name)
            .map(|(e, _)| e.body)
            .ok_or_else(|| format_error(format!("no <{name}> element in the <Piece>")))
    };
    let points_section = section("Points")?;
    let cells_section = section("Cells")?;
    let read = |section: &str, name: Option<&str>, tuples: usize, components: usize| {
        let arrays = data_arrays(section).map_err(&format_error)?;
        let array = match name {
            Some(name) => arrays.into_iter().find(|a| a.name == name),
            None => arrays.into_iter().next(),
        };
        let what = name.unwrap_or("Points");
        let array = array.ok_or_else(|| format_error(format!("no DataArray {what:?}")))?;
        if array.components != components {
            return Err(format_error(format!(
                "DataArray {what:?} has {} components, not {components}",
                array.components
            )));
        }
        let values = array
            .decode(header, compressed)
            .map_err(|m| format_error(format!("DataArray {what:?}: {m}")))?;
        if values.len() != tuples * components {
            return Err(format_error(format!(
                "DataArray {what:?} has {} values, but {tuples} × {components} were expected",
                values.len()
            )));
        }
        Ok(values)
    };

    let coordinates = read(points_section, None, n_points, 3)?.into_floats();
    if let Some(k) = coordinates.iter().position(|x| !x.is_finite()) {
        return Err(SurfaceReadError::NonFinite {
            file,
            location: format!("point {}", k / 3),
            value: coordinates[k],
        });
    }
    let integers = |name: &str, len: usize| -> Result<Vec<i64>, SurfaceReadError> {
        read(cells_section, Some(name), len, 1)?
            .into_integers()
            .ok_or_else(|| format_error(format!("DataArray {name:?} is not of an integer type")))
    };
    let offsets = integers("offsets", n_cells)?;
    let types = integers("types", n_cells)?;
    let connectivity_len = offsets.last().map_or(Ok(0), |&n| {
        usize::try_from(n).map_err(|_| format_error(format!("the last offset, {n}, is negative")))
    })?;
    let connectivity = integers("connectivity", connectivity_len)?;
    if n_cells == 0 {
        return Err(SurfaceReadError::NoTriangles { file });
    }
    let mut triangles = Vec::with_capacity(n_cells);
    let mut start = 0;
    for (cell, (&end, &vtk_type)) in offsets.iter().zip(&types).enumerate() {
        if vtk_type != i64::from(VTK_TRIANGLE) {
            return Err(SurfaceReadError::NotTriangle {
                file,
                cell,
                vtk_type,
            });
        }
        if end.checked_sub(start) != Some(3) {
            return Err(format_error(format!(
                "cell {cell} is a triangle, but its offsets ({start} to {end}) do not give it 3 points"
            )));
        }
        let mut t = [0; 3];
        for (k, index) in t.iter_mut().enumerate() {
            // `start` is at least 0 and `start + 2` below the last offset,
            // the length of the connectivity.
            let p = connectivity[start as usize + k];
            *index = usize::try_from(p)
                .ok()
                .filter(|&p| p < n_points)
                .ok_or_else(|| {
                    format_error(format!(
                        "cell {cell} refers to point {p}, but the file has {n_points} points"
                    ))
                })?;
        }
        triangles.push(t);
        start = end;
    }
    Ok(TriMesh {
        vertices: coordinates
            .chunks_exact(3)
            .map(|c| Point3::new(c[0], c[1], c[2]))
            .collect(),
        triangles,
    })
}

/// An XML element found by [`element`]: its attributes (values
/// unescaped) and the text between its start and end tags.
struct Element<'t> {
    attributes: Vec<(String, String)>,
    body: &'t str,
}

/// The first element named `name` in `text`, and the position just after
/// it. Enough XML for VTK files: no comments or CDATA that hide tags.
fn element<'t>(text: &'t str, name: &str) -> Option<(Element<'t>, usize)> {
    let open = format!("<{name}");
    let mut from = 0;
    let start = loop {
        let at = from + text[from..].find(&open)?;
        let after = text[at + open.len()..].chars().next()?;
        if after.is_whitespace() || after == '>' || after == '/' {
            break at + open.len();
        }
        from = at + open.len();
    };
    // The end of the start tag: the first '>' outside quotes.
    let mut quote = None;
    let tag_end = start
        + text[start..].char_indices().find_map(|(i, c)| {
            match (quote, c) {
                (None, '"' | '\'') => quote = Some(c),
                (Some(q), c) if c == q => quote = None,
                (None, '>') => return Some(i),
                _ => {}
            }
            None
        })?;
    let inside = &text[start..tag_end];
    let attributes = attributes(inside.strip_suffix('/').unwrap_or(inside))?;
    if inside.ends_with('/') {
        let body = &text[tag_end..tag_end];
        return Some((Element { attributes, body }, tag_end + 1));
    }
    let close = format!("</{name}>");
    let body_start = tag_end + 1;
    let body_end = body_start + text[body_start..].find(&close)?;
    Some((
        Element {
            attributes,
            body: &text[body_start..body_end],
        },
        body_end + close.len(),
    ))
}

/// The `key="value"` (or `key='value'`) pairs of a start tag, unescaped.
fn attributes(mut text: &str) -> Option<Vec<(String, String)>> {
    let mut out = Vec::new();
    loop {
        text = text.trim_start();
        if text.is_empty() {
            return Some(out);
        }
        let eq = text.find('=')?;
        let key = text[..eq].trim().to_owned();
        let rest = text[eq + 1..].trim_start();
        let quote = rest.chars().next().filter(|&c| c == '"' || c == '\'')?;
        let len = rest[1..].find(quote)?;
        out.push((key, unescape(&rest[1..1 + len])));
        text = &rest[len + 2..];
    }
}

/// XML attribute text with its entity and character references replaced.
fn unescape(text: &str) -> String {
    let mut out = String::with_capacity(text.len());
    let mut rest = text;
    while let Some(at) = rest.find('&') {
        out.push_str(&rest[..at]);
        rest = &rest[at..];
        let reference = rest.find(';').map(|end| (&rest[1..end], end));
        let replaced = reference.and_then(|(name, end)| {
            let c = match name {
                "amp" => '&',
                "lt" => '<',
                "gt" => '>',
                "quot" => '"',
                "apos" => '\'',
                _ => {
                    let code = match name.strip_prefix("#x") {
                        Some(hex) => u32::from_str_radix(hex, 16).ok(),
                        None => name.strip_prefix('#').and_then(|d| d.parse().ok()),
                    };
                    char::from_u32(code?)?
                }
            };
            Some((c, end))
        });
        match replaced {
            Some((c, end)) => {
                out.push(c);
                rest = &rest[end + 1..];
            }
            None => {
                out.push('&');
                rest = &rest[1..];
            }
        }
    }
    out.push_str(rest);
    out
}

/// A `DataArray` element as [`data_arrays`] finds it.
struct DataArray<'t> {
    name: String,
    vtk_type: String,
    components: usize,
    ascii: bool,
    body: &'t str,
}

/// The values of a data array: floating-point or integer.
enum Values {
    Floats(Vec<f64>),
    Integers(Vec<i64>),
}

impl Values {
    fn len(&self) -> usize {
        match self {
            Values::Floats(v) => v.len(),
            Values::Integers(v) => v.len(),
        }
    }

    /// The values as floats (integers converted).
    fn into_floats(self) -> Vec<f64> {
        match self {
            Values::Floats(v) => v,
            Values::Integers(v) => v.into_iter().map(|i| i as f64).collect(),
        }
    }

    fn into_integers(self) -> Option<Vec<i64>> {
        match self {
            Values::Floats(_) => None,
            Values::Integers(v) => Some(v),
        }
    }
}

/// The `DataArray`s of a section (`<Points>`, `<Cells>`) in file order.
fn data_arrays(mut section: &str) -> Result<Vec<DataArray<'_>>, String> {
    let mut arrays = Vec::new();
    while let Some((e, end)) = element(section, "DataArray") {
        let attribute = |name: &str| {
            e.attributes
                .iter()
                .find(|a| a.0 == name)
                .map(|a| a.1.clone())
        };
        let name = attribute("Name").unwrap_or_default();
        let components = match attribute("NumberOfComponents") {
            None => 1,
            Some(c) => c
                .trim()
                .parse()
                .map_err(|_| format!("DataArray {name:?} has NumberOfComponents {c:?}"))?,
        };
        let ascii = match attribute("format").as_deref() {
            Some("ascii") => true,
            Some("binary") => false,
            other => {
                return Err(format!(
                    "DataArray {name:?} has format {:?}; only inline \"ascii\" and \"binary\" \
                     arrays are read",
                    other.unwrap_or("")
                ));
            }
        };
        arrays.push(DataArray {
            vtk_type: attribute("type").unwrap_or_default(),
            name,
            components,
            ascii,
            body: e.body,
        });
        section = &section[end..];
    }
    Ok(arrays)
}

impl DataArray<'_> {
    /// The values of the array; `header` is the byte width of binary
    /// headers (4 or 8), `compressed` whether binary data is zlib blocks.
    fn decode(&self, header: usize, compressed: bool) -> Result<Values, String> {
        let (width, float) = match self.vtk_type.as_str() {
            "Int8" | "UInt8" => (1, false),
            "Int16" | "UInt16" => (2, false),
            "Int32" | "UInt32" => (4, false),
            "Int64" | "UInt64" => (8, false),
            "Float32" => (4, true),
            "Float64" => (8, true),
            other => return Err(format!("unknown type {other:?}")),
        };
        if self.ascii {
            let words = self.body.split_whitespace().enumerate();
            return if float {
                let parse = |(i, w): (usize, &str)| {
                    w.parse()
                        .map_err(|_| format!("value {i}, {w:?}, is not a {}", self.vtk_type))
                };
                words
                    .map(parse)
                    .collect::<Result<_, _>>()
                    .map(Values::Floats)
            } else {
                let parse = |(i, w): (usize, &str)| {
                    w.parse()
                        .map_err(|_| format!("value {i}, {w:?}, is not a {}", self.vtk_type))
                };
                words
                    .map(parse)
                    .collect::<Result<_, _>>()
                    .map(Values::Integers)
            };
        }
        let text: Vec<u8> = self
            .body
            .bytes()
            .filter(|b| !b.is_ascii_whitespace())
            .collect();
        let bytes = if compressed {
            zlib_decode(&text, header)?
        } else {
            base64_decode(&text, header)?
        };
        if bytes.len() % width != 0 {
            return Err(format!(
                "{} bytes are not a whole number of {}-byte values",
                bytes.len(),
                width
            ));
        }
        let words = bytes.chunks_exact(width);
        Ok(match self.vtk_type.as_str() {
            "Float32" => Values::Floats(words.map(|b| f32::from_le_bytes(le(b)) as f64).collect()),
            "Float64" => Values::Floats(words.map(|b| f64::from_le_bytes(le(b))).collect()),
            "Int8" => Values::Integers(words.map(|b| i8::from_le_bytes(le(b)) as i64).collect()),
            "UInt8" => Values::Integers(words.map(|b| b[0] as i64).collect()),
            "Int16" => Values::Integers(words.map(|b| i16::from_le_bytes(le(b)) as i64).collect()),
            "UInt16" => Values::Integers(words.map(|b| u16::from_le_bytes(le(b)) as i64).collect()),
            "Int32" => Values::Integers(words.map(|b| i32::from_le_bytes(le(b)) as i64).collect()),
            "UInt32" => Values::Integers(words.map(|b| u32::from_le_bytes(le(b)) as i64).collect()),
            "Int64" => Values::Integers(words.map(|b| i64::from_le_bytes(le(b))).collect()),
            _ => {
                let values: Result<Vec<i64>, String> = words
                    .map(|b| {
                        let v = u64::from_le_bytes(le(b));
                        i64::try_from(v).map_err(|_| format!("value {v} is too large"))
                    })
                    .collect();
                Values::Integers(values?)
            }
        })
    }
}

/// `bytes` (of the length `N` the caller chunked them to) as an array.
fn le<const N: usize>(bytes: &[u8]) -> [u8; N] {
    let mut out = [0; N];
    out.copy_from_slice(bytes);
    out
}

/// The little-endian unsigned header words of `bytes`, `width` bytes each.
fn header_words(bytes: &[u8], width: usize) -> Vec<u64> {
    bytes
        .chunks_exact(width)
        .map(|b| {
            let mut word = [0; 8];
            word[..width].copy_from_slice(b);
            u64::from_le_bytes(word)
        })
        .collect()
}

/// Characters of the base64 encoding of `n` bytes, with padding.
fn base64_len(n: usize) -> usize {
    n.div_ceil(3) * 4
}

/// The values of an uncompressed binary array: a byte count of `header`
/// bytes followed by the values, as one base64 stream or as two (the
/// count encoded on its own).
fn base64_decode(text: &[u8], header: usize) -> Result<Vec<u8>, String> {
    let split = |mut bytes: Vec<u8>| -> Option<Vec<u8>> {
        let values = bytes.split_off(header.min(bytes.len()));
        (header_words(&bytes, header) == [values.len() as u64]).then_some(values)
    };
    if let Some(values) = STANDARD.decode(text).ok().and_then(split) {
        return Ok(values);
    }
    let head_len = base64_len(header).min(text.len());
    let (head, rest) = text.split_at(head_len);
    let head = STANDARD
        .decode(head)
        .map_err(|e| format!("the byte count is not base64: {e}"))?;
    let values = STANDARD
        .decode(rest)
        .map_err(|e| format!("the data are not base64: {e}"))?;
    let count = header_words(&head, header);
    if count != [values.len() as u64] {
        return Err(format!(
            "the header announces {count:?} bytes, but {} follow",
            values.len()
        ));
    }
    Ok(values)
}

/// The values of a zlib-compressed binary array: the block header (number
/// of blocks, block size, size of the last block or 0, compressed size of
/// each block, `header` bytes each) as one base64 stream, then the blocks
/// as another.
fn zlib_decode(text: &[u8], header: usize) -> Result<Vec<u8>, String> {
    let first = base64_len(3 * header);
    let start = text.get(..first).ok_or("the block header is cut short")?;
    let start = STANDARD
        .decode(start)
        .map_err(|e| format!("the block header is not base64: {e}"))?;
    let n_blocks = usize::try_from(header_words(&start, header)[0])
        .map_err(|_| "the block count does not fit in memory".to_owned())?;
    let head_len = n_blocks
        .checked_add(3)
        .and_then(|n| n.checked_mul(header))
        .map(base64_len)
        .filter(|&n| n <= text.len())
        .ok_or_else(|| format!("the header of {n_blocks} blocks is cut short"))?;
    let words = STANDARD
        .decode(&text[..head_len])
        .map_err(|e| format!("the block header is not base64: {e}"))?;
    let words = header_words(&words, header);
    if words.len() < 3 + n_blocks {
        return Err(format!("the header of {n_blocks} blocks is cut short"));
    }
    let (block, last) = (words[1] as usize, words[2] as usize);
    let blocks = STANDARD
        .decode(&text[head_len..])
        .map_err(|e| format!("the compressed blocks are not base64: {e}"))?;
    let mut values = Vec::new();
    let mut at = 0usize;
    for (i, &size) in words[3..].iter().enumerate() {
        let end = at
            .checked_add(size as usize)
            .filter(|&e| e <= blocks.len())
            .ok_or_else(|| format!("block {i} of {n_blocks} is cut short"))?;
        let expected = if i + 1 == n_blocks && last != 0 {
            last
        } else {
            block
        };
        let before = values.len();
        flate2::read::ZlibDecoder::new(&blocks[at..end])
            .read_to_end(&mut values)
            .map_err(|e| format!("block {i} does not decompress: {e}"))?;
        if values.len() - before != expected {
            return Err(format!(
                "block {i} holds {} bytes, but the header announces {expected}",
                values.len() - before
            ));
        }
        at = end;
    }
    Ok(values)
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

    /// Two triangles sharing an edge, with coordinates that need all 53
    /// bits, a subnormal and a negative zero.
    fn square() -> TriMesh {
        TriMesh {
            vertices: vec![
                Point3::new(0.0, 0.0, 0.0),
                Point3::new(1.0 / 3.0, 0.0, 1e-310),
                Point3::new(1.0 / 3.0, 2.0f64.sqrt(), -0.0),
                Point3::new(0.0, 2.0f64.sqrt(), 7.0 / 11.0),
            ],
            triangles: vec![[0, 1, 2], [0, 2, 3]],
        }
    }

    #[test]
    fn surface_round_trip_in_each_encoding() {
        let mesh = square();
        let pressure = [1.0, 2.0, 3.0, 4.0];
        let area = [0.5, 0.25];
        for encoding in [
            VtuEncoding::Ascii,
            VtuEncoding::Binary,
            VtuEncoding::Compressed,
        ] {
            let dir = tempfile::tempdir().unwrap();
            let path = dir.path().join("surface.vtu");
            write_surface_vtu_with(
                &path,
                &mesh,
                &[VtuField {
                    name: "pressure",
                    components: 1,
                    values: &pressure,
                }],
                &[VtuField {
                    name: "area",
                    components: 1,
                    values: &area,
                }],
                encoding,
            )
            .unwrap();
            let xml = std::fs::read_to_string(&path).unwrap();
            assert!(xml.contains(r#"<Piece NumberOfPoints="4" NumberOfCells="2">"#));
            if encoding == VtuEncoding::Ascii {
                assert_eq!(data_array(&xml, "types").1, ["5", "5"]);
                assert_eq!(data_array(&xml, "offsets").1, ["3", "6"]);
                let (_, conn) = array_text(&xml, "connectivity");
                assert_eq!(conn, "\n0 1 2\n0 2 3\n        ");
            } else {
                let compressed = encoding == VtuEncoding::Compressed;
                assert_eq!(binary_array(&xml, "types", compressed).1, [5, 5]);
                assert_eq!(le_f64(&binary_array(&xml, "area", compressed).1), area);
            }
            let read = read_surface_vtu(&path).unwrap();
            if encoding == VtuEncoding::Ascii {
                // ASCII flushes the subnormal to zero.
                let mut flushed = mesh.clone();
                flushed.vertices[1].z = 0.0;
                assert_eq!(read, flushed, "{encoding:?}");
            } else {
                assert_eq!(read, mesh, "{encoding:?}");
                let bits = |m: &TriMesh| -> Vec<u64> {
                    m.vertices
                        .iter()
                        .flat_map(|p| p.coords.iter().map(|x| x.to_bits()).collect::<Vec<_>>())
                        .collect()
                };
                assert_eq!(bits(&read), bits(&mesh), "bit for bit");
            }
        }
    }

    #[test]
    fn surface_larger_than_a_zlib_block_round_trips() {
        // 3 × 8 × 20 000 coordinate bytes: several 32 KiB blocks.
        let n = 20_000;
        let vertices: Vec<Point3<f64>> = (0..n + 2)
            .map(|i| Point3::new(i as f64 * 1e-3, ((i * 7) % 13) as f64, (i % 2) as f64 / 3.0))
            .collect();
        let mesh = TriMesh {
            triangles: (0..n).map(|e| [e, e + 1, e + 2]).collect(),
            vertices,
        };
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("strip.vtu");
        write_surface_vtu(&path, &mesh, &[], &[]).unwrap();
        assert_eq!(read_surface_vtu(&path).unwrap(), mesh);
    }

    #[test]
    fn surface_errors_name_the_problem() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("tets.vtu");
        for encoding in [VtuEncoding::Ascii, VtuEncoding::Compressed] {
            write_vtu_with(&path, &two_tets(), &[], &[], encoding).unwrap();
            let err = read_surface_vtu(&path).unwrap_err();
            assert!(
                matches!(
                    err,
                    SurfaceReadError::NotTriangle {
                        cell: 0,
                        vtk_type: 10,
                        ..
                    }
                ),
                "{err}"
            );
            let text = err.to_string();
            assert!(text.starts_with(&path.display().to_string()), "{text}");
            assert!(text.contains("cell 0 has VTK type 10"), "{text}");
        }

        let path = dir.path().join("surface.vtu");
        write_surface_vtu_with(&path, &square(), &[], &[], VtuEncoding::Ascii).unwrap();
        let xml = std::fs::read_to_string(&path).unwrap();
        let broken = [
            (
                xml.replace("0 2 3\n", "0 2 9\n"),
                "cell 1 refers to point 9, but the file has 4 points",
            ),
            (xml.replace("\n5\n5\n", "\n5\n7\n"), "cell 1 has VTK type 7"),
            (
                xml.replace("<Points>", "<Pts>")
                    .replace("</Points>", "</Pts>"),
                "no <Points> element",
            ),
            (
                xml.replace(r#"format="ascii""#, r#"format="appended""#),
                "only inline",
            ),
            (xml.replace("3.333", "x.333"), "DataArray \"Points\": value"),
            (
                xml.replace(r#"NumberOfPoints="4""#, r#"NumberOfPoints="5""#),
                "has 12 values, but 5 × 3 were expected",
            ),
            (
                xml.replace("6.363636363636364e-1", "inf"),
                "point 3: the coordinate inf is not finite",
            ),
            (
                xml.replace("UnstructuredGrid\"", "PolyData\""),
                "is not \"UnstructuredGrid\"",
            ),
        ];
        for (text, message) in broken {
            assert_ne!(text, xml, "{message}");
            std::fs::write(&path, &text).unwrap();
            let err = read_surface_vtu(&path).unwrap_err().to_string();
            assert!(err.starts_with(&path.display().to_string()), "{err}");
            assert!(err.contains(message), "{err} lacks {message}");
        }

        let empty = TriMesh {
            vertices: square().vertices,
            triangles: vec![],
        };
        write_surface_vtu(&path, &empty, &[], &[]).unwrap();
        assert!(matches!(
            read_surface_vtu(&path),
            Err(SurfaceReadError::NoTriangles { .. })
        ));

        let mut bad = square();
        bad.triangles[1][2] = 4;
        let err = write_surface_vtu(&path, &bad, &[], &[]).unwrap_err();
        assert!(
            err.to_string().contains("triangle 1 refers to vertex 4"),
            "{err}"
        );
        let short = [1.0];
        let err = write_surface_vtu(
            &path,
            &square(),
            &[],
            &[VtuField {
                name: "area",
                components: 1,
                values: &short,
            }],
        )
        .unwrap_err();
        assert!(err.to_string().contains("2 triangles"), "{err}");
    }

    #[test]
    fn failed_write_leaves_no_file() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("missing-dir").join("x.vtu");
        let err = write_vtu(&path, &two_tets(), &[], &[]).unwrap_err();
        assert_eq!(err.kind(), io::ErrorKind::NotFound);
    }
}
