//! Triangle surface meshes: the aortic wall, a rigid valve and the CFD
//! domain surface joined from them.
//!
//! A [`TriMesh`] stores vertices and triangles as flat arrays. A triangle
//! `[a, b, c]` has the normal (x_b − x_a) × (x_c − x_a); on a closed surface
//! the normals point out of the enclosed volume.
//!
//! Besides the geometry of single triangles (area, normal) and of the whole
//! surface (enclosed volume, mean edge length) the module checks what a
//! surface must satisfy before it bounds a CFD domain or meets another one:
//!
//! - Topology: [`check_closed`] accepts a watertight, edge- and
//!   vertex-manifold, consistently oriented surface without degenerate
//!   triangles or unused vertices, and [`boundary_loops`] returns the rims
//!   of an open one (the inflow and outflow rings of a vessel); a
//!   [`TopologyError`] names what is wrong and where. Edges are found by
//!   sorting the 3n half-edges, so both take O(n log n) for n triangles.
//! - Intersections: [`triangles_intersect`] is a separating-axis test of two
//!   triangles; [`self_intersections`] and [`intersections_between`] run it
//!   on the pairs whose boxes overlap in a bounding-volume hierarchy
//!   (parry's [`Bvh`]), O(n log n) for surfaces that do not intersect.
//! - Files: [`read_stl`] reads ASCII and binary STL and welds the repeated
//!   vertices of its facets, and [`write_stl`] writes binary STL; `.vtu`
//!   surfaces are written and read by [`super::vtu::write_surface_vtu`] and
//!   [`super::vtu::read_surface_vtu`]. Read errors are
//!   [`SurfaceReadError`]s that name the file and the place in it.

use std::collections::HashMap;
use std::io::{self, Write};
use std::path::Path;

use nalgebra::{Point3, Vector3};
use parry3d_f64::bounding_volume::{Aabb, BoundingVolume};
use parry3d_f64::math::Vector;
use parry3d_f64::partitioning::{Bvh, BvhBuildStrategy};
use thiserror::Error;

use super::gmsh::write_atomically;

/// A triangle surface mesh.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct TriMesh {
    pub vertices: Vec<Point3<f64>>,
    pub triangles: Vec<[usize; 3]>,
}

impl TriMesh {
    /// Number of vertices.
    pub fn n_vertices(&self) -> usize {
        self.vertices.len()
    }

    /// Number of triangles.
    pub fn n_triangles(&self) -> usize {
        self.triangles.len()
    }

    /// (x_b − x_a) × (x_c − x_a) of triangle `t`: twice its area along its normal.
    pub fn scaled_normal(&self, t: usize) -> Vector3<f64> {
        let [a, b, c] = self.triangles[t].map(|i| self.vertices[i]);
        (b - a).cross(&(c - a))
    }

    /// Area of triangle `t`, |(x_b − x_a) × (x_c − x_a)| / 2.
    pub fn area(&self, t: usize) -> f64 {
        0.5 * self.scaled_normal(t).norm()
    }

    /// Unit normal of triangle `t`, n / |n| with n its
    /// [`scaled_normal`](Self::scaled_normal), or `None` for a degenerate
    /// triangle: one whose |n| is at most 4 ε ℓ², with ℓ its longest edge
    /// and ε the machine epsilon, so that the direction of n would be
    /// rounding noise (this includes repeated vertices and non-finite
    /// coordinates).
    pub fn unit_normal(&self, t: usize) -> Option<Vector3<f64>> {
        let [a, b, c] = self.triangles[t].map(|i| self.vertices[i]);
        let n = (b - a).cross(&(c - a));
        let longest = (b - a)
            .norm_squared()
            .max((c - b).norm_squared())
            .max((a - c).norm_squared());
        let norm = n.norm();
        (norm > 4.0 * f64::EPSILON * longest).then(|| n / norm)
    }

    /// Volume enclosed by the surface, by the divergence theorem:
    /// V = Σ_t (x_a − o) · ((x_b − o) × (x_c − o)) / 6 over the triangles
    /// `[a, b, c]`, positive when the normals point outward.
    ///
    /// For a closed surface the sum does not depend on the point o; it is
    /// taken at the mean of the vertices, which keeps rounding small for a
    /// surface far from the origin. For an open surface the value depends
    /// on o and means nothing. 0 for a mesh without vertices.
    pub fn enclosed_volume(&self) -> f64 {
        if self.vertices.is_empty() {
            return 0.0;
        }
        let sum: Vector3<f64> = self.vertices.iter().map(|p| p.coords).sum();
        let o = Point3::from(sum / self.vertices.len() as f64);
        let six_v: f64 = self
            .triangles
            .iter()
            .map(|t| {
                let [a, b, c] = t.map(|i| self.vertices[i] - o);
                a.dot(&b.cross(&c))
            })
            .sum();
        six_v / 6.0
    }

    /// Mean length of the 3n triangle edges (an edge shared by two
    /// triangles counts twice): the length scale of the mesh, against which
    /// [`check_closed`] measures degenerate triangles. 0 for a mesh without
    /// triangles.
    pub fn mean_edge_length(&self) -> f64 {
        if self.triangles.is_empty() {
            return 0.0;
        }
        let total: f64 = self
            .triangles
            .iter()
            .map(|t| {
                let [a, b, c] = t.map(|i| self.vertices[i]);
                (b - a).norm() + (c - b).norm() + (a - c).norm()
            })
            .sum();
        total / (3 * self.triangles.len()) as f64
    }

    /// The vertex coordinates of triangle `t`.
    pub fn triangle(&self, t: usize) -> [Point3<f64>; 3] {
        self.triangles[t].map(|i| self.vertices[i])
    }
}

/// What makes a surface unfit for [`check_closed`] or [`boundary_loops`].
///
/// Edges are named by their two vertex indices, triangles and vertices by
/// their index in the mesh. The checks run in the order of the variants
/// here (non-manifold and inconsistent edges in one pass) and each reports
/// the fault of the lowest triangle, vertex or edge (edges ordered by their
/// smaller, then larger vertex), so the error is deterministic.
#[derive(Clone, Debug, Error, PartialEq)]
pub enum TopologyError {
    /// The mesh has no triangles.
    #[error("the surface has no triangles")]
    Empty,
    /// A triangle refers to a vertex that does not exist.
    #[error("triangle {triangle} refers to vertex {vertex}, which does not exist")]
    IndexOutOfRange { triangle: usize, vertex: usize },
    /// A vertex no triangle uses.
    #[error("vertex {vertex} belongs to no triangle")]
    UnusedVertex { vertex: usize },
    /// A triangle with a repeated vertex index, or with an area of at most
    /// 1e-14 times the square of the mesh's mean edge length.
    #[error("triangle {triangle} is degenerate (a repeated vertex, or zero area)")]
    Degenerate { triangle: usize },
    /// An edge that more than two triangles share.
    #[error("edge ({a}, {b}) is shared by {triangles} triangles; a manifold edge has at most two")]
    NonManifoldEdge {
        a: usize,
        b: usize,
        triangles: usize,
    },
    /// Two triangles that both traverse their shared edge from `a` to `b`
    /// (or both from `b` to `a`): their normals point to opposite sides.
    #[error(
        "the two triangles at edge ({a}, {b}) traverse it in the same direction: \
         their orientations disagree"
    )]
    Inconsistent { a: usize, b: usize },
    /// An edge, traversed from `a` to `b`, that only one triangle uses: a
    /// hole in a surface that should be closed.
    #[error("edge ({a}, {b}) belongs to one triangle only: the surface is not closed")]
    OpenEdge { a: usize, b: usize },
    /// A vertex whose triangles form more than one fan (two cones touching
    /// at their tips).
    #[error(
        "the triangles around vertex {vertex} form more than one fan: \
         the surface pinches there"
    )]
    NonManifoldVertex { vertex: usize },
}

/// Checks that `mesh` is a closed surface that bounds a volume: every
/// triangle has three distinct in-range vertices and a non-zero area
/// (above 1e-14 ℓ̄², ℓ̄ the [mean edge length](TriMesh::mean_edge_length)),
/// every vertex is used, every edge is shared by exactly two triangles that
/// traverse it in opposite directions (watertight, edge-manifold,
/// consistently oriented) and the triangles around every vertex form a
/// single fan (vertex-manifold).
///
/// It does not check the orientation is outward (a positive
/// [`TriMesh::enclosed_volume`] does) nor that the surface does not cross
/// itself ([`self_intersections`]). O(n log n) for n triangles.
pub fn check_closed(mesh: &TriMesh) -> Result<(), TopologyError> {
    let boundary = check_edges(mesh)?;
    if let Some(&(a, b)) = boundary.first() {
        return Err(TopologyError::OpenEdge { a, b });
    }
    check_vertex_fans(mesh)
}

/// The boundary loops of an open surface that is otherwise as
/// [`check_closed`] requires (an edge used by one triangle is a boundary
/// edge, not an error): each loop is the cycle of its vertex indices in the
/// direction its triangles traverse their boundary edges, so that walking
/// along it with the normals as up, the surface lies on the left. Loops
/// are sorted by their smallest vertex index and each starts at
/// it, so the result does not depend on the order of the triangles. A
/// closed surface has none. O(n log n) for n triangles.
pub fn boundary_loops(mesh: &TriMesh) -> Result<Vec<Vec<usize>>, TopologyError> {
    let boundary = check_edges(mesh)?;
    check_vertex_fans(mesh)?;
    // A vertex-manifold, consistently oriented vertex with boundary edges
    // has exactly one outgoing and one incoming boundary edge.
    let next: HashMap<usize, usize> = boundary.iter().copied().collect();
    let mut starts: Vec<usize> = boundary.iter().map(|&(a, _)| a).collect();
    starts.sort_unstable();
    let mut visited = vec![false; mesh.n_vertices()];
    let mut loops = Vec::new();
    for start in starts {
        if visited[start] {
            continue;
        }
        let mut cycle = Vec::new();
        let mut v = start;
        loop {
            visited[v] = true;
            cycle.push(v);
            v = next[&v];
            if v == start {
                break;
            }
        }
        loops.push(cycle);
    }
    Ok(loops)
}

/// The checks [`check_closed`] and [`boundary_loops`] share, up to and
/// including the edges; returns the boundary edges (used by one triangle),
/// directed as their triangle traverses them, sorted by their vertices.
fn check_edges(mesh: &TriMesh) -> Result<Vec<(usize, usize)>, TopologyError> {
    if mesh.triangles.is_empty() {
        return Err(TopologyError::Empty);
    }
    let n = mesh.n_vertices();
    let mut used = vec![false; n];
    for (triangle, t) in mesh.triangles.iter().enumerate() {
        for &vertex in t {
            if vertex >= n {
                return Err(TopologyError::IndexOutOfRange { triangle, vertex });
            }
            used[vertex] = true;
        }
    }
    if let Some(vertex) = used.iter().position(|&u| !u) {
        return Err(TopologyError::UnusedVertex { vertex });
    }
    let length = mesh.mean_edge_length();
    let min_area = 1e-14 * length * length;
    for (triangle, &[a, b, c]) in mesh.triangles.iter().enumerate() {
        let area = mesh.area(triangle);
        if a == b || b == c || c == a || area.is_nan() || area <= min_area {
            return Err(TopologyError::Degenerate { triangle });
        }
    }

    // Half-edges keyed by their sorted vertices, with the direction in
    // which their triangle traverses them (true: from smaller to larger).
    let mut half_edges: Vec<(usize, usize, bool)> = mesh
        .triangles
        .iter()
        .flat_map(|&[a, b, c]| [(a, b), (b, c), (c, a)])
        .map(|(a, b)| (a.min(b), a.max(b), a < b))
        .collect();
    half_edges.sort_unstable();
    let mut boundary = Vec::new();
    for group in half_edges.chunk_by(|x, y| (x.0, x.1) == (y.0, y.1)) {
        let (a, b, forward) = group[0];
        match group.len() {
            1 if forward => boundary.push((a, b)),
            1 => boundary.push((b, a)),
            2 if group[1].2 == forward => return Err(TopologyError::Inconsistent { a, b }),
            2 => {}
            triangles => return Err(TopologyError::NonManifoldEdge { a, b, triangles }),
        }
    }
    Ok(boundary)
}

/// Checks that the triangles around each vertex form one fan: that the
/// links (the edges opposite the vertex) of its triangles are connected.
/// Expects in-range indices and every vertex used.
fn check_vertex_fans(mesh: &TriMesh) -> Result<(), TopologyError> {
    let n = mesh.n_vertices();
    // The link edges of each vertex, in compressed rows.
    let mut start = vec![0usize; n + 1];
    for t in &mesh.triangles {
        for &v in t {
            start[v + 1] += 1;
        }
    }
    for v in 0..n {
        start[v + 1] += start[v];
    }
    let mut fill = start.clone();
    let mut links = vec![(0, 0); 3 * mesh.n_triangles()];
    for &[a, b, c] in &mesh.triangles {
        for (v, link) in [(a, (b, c)), (b, (c, a)), (c, (a, b))] {
            links[fill[v]] = link;
            fill[v] += 1;
        }
    }
    let mut nodes = Vec::new();
    let mut parent = Vec::new();
    for vertex in 0..n {
        let link = &links[start[vertex]..start[vertex + 1]];
        nodes.clear();
        nodes.extend(link.iter().flat_map(|&(b, c)| [b, c]));
        nodes.sort_unstable();
        nodes.dedup();
        parent.clear();
        parent.extend(0..nodes.len());
        let mut components = nodes.len();
        for &(b, c) in link {
            let (rb, rc) = (
                root(&mut parent, index_of(&nodes, b)),
                root(&mut parent, index_of(&nodes, c)),
            );
            if rb != rc {
                parent[rb] = rc;
                components -= 1;
            }
        }
        if components > 1 {
            return Err(TopologyError::NonManifoldVertex { vertex });
        }
    }
    Ok(())
}

/// Position of `v` in the sorted `nodes`, which hold it.
fn index_of(nodes: &[usize], v: usize) -> usize {
    nodes.partition_point(|&x| x < v)
}

/// Root of `i` in a union-find forest, halving the path on the way.
fn root(parent: &mut [usize], mut i: usize) -> usize {
    while parent[i] != i {
        parent[i] = parent[parent[i]];
        i = parent[i];
    }
    i
}

/// Whether the closed triangles `a` and `b` have a point in common
/// (touching counts), by the separating-axis theorem: two convex sets are
/// disjoint if and only if their projections onto some axis are. For two
/// triangles, with normals n_a, n_b and edges e_a,i, e_b,j, the candidate
/// axes are n_a, n_b, the nine e_a,i × e_b,j (for crossing planes), and
/// n_a × e and n_b × e for the six edges e (the in-plane edge normals,
/// for coplanar triangles and for segments); axes that vanish are skipped.
///
/// Coordinates are taken relative to `a[0]`, and projections that are
/// apart by no more than a few rounding errors (16 ε |axis| L, L the
/// largest relative coordinate) do not count as separated: triangles
/// closer than about 1e-15 of their size are reported as intersecting.
/// The test is exact up to that for non-degenerate triangles and for a
/// segment (collinear vertices) against a triangle; for two segments it
/// may report a crossing of disjoint collinear segments.
pub fn triangles_intersect(a: [Point3<f64>; 3], b: [Point3<f64>; 3]) -> bool {
    let o = a[0];
    let p = a.map(|x| x - o);
    let q = b.map(|x| x - o);
    let scale = p.iter().chain(&q).map(|v| v.amax()).fold(0.0, f64::max);
    let edges = |t: &[Vector3<f64>; 3]| [t[1] - t[0], t[2] - t[1], t[0] - t[2]];
    let (ea, eb) = (edges(&p), edges(&q));
    let na = ea[0].cross(&ea[1]);
    let nb = eb[0].cross(&eb[1]);
    let separates = |axis: Vector3<f64>| {
        let norm = axis.norm();
        if norm == 0.0 {
            return false;
        }
        let range = |t: &[Vector3<f64>; 3]| {
            let d = t.map(|v| v.dot(&axis));
            (d[0].min(d[1]).min(d[2]), d[0].max(d[1]).max(d[2]))
        };
        let ((lo_a, hi_a), (lo_b, hi_b)) = (range(&p), range(&q));
        let tolerance = 16.0 * f64::EPSILON * norm * scale;
        lo_b > hi_a + tolerance || lo_a > hi_b + tolerance
    };
    if separates(na) || separates(nb) {
        return false;
    }
    for e in ea.iter().chain(&eb) {
        if separates(na.cross(e)) || separates(nb.cross(e)) {
            return false;
        }
    }
    !ea.iter().any(|u| eb.iter().any(|v| separates(u.cross(v))))
}

/// The pairs `[i, j]`, i < j, sorted, of triangles of `mesh` that
/// intersect (in the sense of [`triangles_intersect`]) and share no
/// vertex: triangles that share a vertex or an edge are neighbours, which
/// touch by construction, and are not tested (so a fold between
/// neighbours is not found; [`check_closed`] and the normals see those).
///
/// The broad phase queries the box of each triangle in a bounding-volume
/// hierarchy over all of them, so a surface without intersections takes
/// O(n log n), not O(n²). Panics if a triangle refers to a vertex that
/// does not exist.
pub fn self_intersections(mesh: &TriMesh) -> Vec<[usize; 2]> {
    let triangles: Vec<[Point3<f64>; 3]> =
        (0..mesh.n_triangles()).map(|t| mesh.triangle(t)).collect();
    let boxes: Vec<Aabb> = triangles.iter().map(bounding_box).collect();
    if boxes.is_empty() {
        return Vec::new();
    }
    let bvh = Bvh::from_leaves(BvhBuildStrategy::Binned, &boxes);
    let mut pairs = Vec::new();
    for (i, bx) in boxes.iter().enumerate() {
        let ti = &mesh.triangles[i];
        for j in bvh.intersect_aabb(bx) {
            let j = j as usize;
            if j <= i || mesh.triangles[j].iter().any(|v| ti.contains(v)) {
                continue;
            }
            if triangles_intersect(triangles[i], triangles[j]) {
                pairs.push([i, j]);
            }
        }
    }
    pairs.sort_unstable();
    pairs
}

/// The pairs `[i, j]`, sorted, of a triangle i of `a` and a triangle j of
/// `b` that intersect (in the sense of [`triangles_intersect`]): where a
/// valve crosses the wall it sits in. Every pair is tested, as the two
/// meshes share no vertices. A bounding-volume hierarchy over `b` makes it
/// O((n_a + n_b) log n_b) for meshes that do not meet. Panics if a triangle
/// refers to a vertex that does not exist.
pub fn intersections_between(a: &TriMesh, b: &TriMesh) -> Vec<[usize; 2]> {
    let tb: Vec<[Point3<f64>; 3]> = (0..b.n_triangles()).map(|t| b.triangle(t)).collect();
    let boxes: Vec<Aabb> = tb.iter().map(bounding_box).collect();
    if boxes.is_empty() {
        return Vec::new();
    }
    let bvh = Bvh::from_leaves(BvhBuildStrategy::Binned, &boxes);
    let mut pairs = Vec::new();
    for i in 0..a.n_triangles() {
        let ta = a.triangle(i);
        let bx = bounding_box(&ta);
        for j in bvh.intersect_aabb(&bx) {
            let j = j as usize;
            if triangles_intersect(ta, tb[j]) {
                pairs.push([i, j]);
            }
        }
    }
    pairs.sort_unstable();
    pairs
}

/// Axis-aligned box of a triangle, enlarged by a few rounding errors of
/// its coordinates so that it holds every triangle that
/// [`triangles_intersect`] may call touching.
fn bounding_box(t: &[Point3<f64>; 3]) -> Aabb {
    let [a, b, c] = t.map(|p| to_parry(&p));
    let scale = a.abs().max(b.abs()).max(c.abs()).max_element();
    Aabb::new(a.min(b).min(c), a.max(b).max(c)).loosened(64.0 * f64::EPSILON * scale)
}

fn to_parry(p: &Point3<f64>) -> Vector {
    Vector::new(p.x, p.y, p.z)
}

/// Why a surface file (STL or `.vtu`) could not be read.
///
/// Every message starts with the file name as given and says where in the
/// file (line of an ASCII file; triangle and byte offset of a binary STL;
/// point or cell of a `.vtu`) and what was expected.
#[derive(Debug, Error)]
pub enum SurfaceReadError {
    /// The file could not be opened or read.
    #[error("{file}: cannot read: {error}")]
    Io {
        file: String,
        #[source]
        error: io::Error,
    },
    /// A word of an ASCII STL file is not what the format has there.
    #[error("{file}:{line}: expected {expected}, found {found}")]
    Parse {
        file: String,
        /// 1-based line number.
        line: usize,
        expected: String,
        found: String,
    },
    /// A binary STL file ends before the header or the triangles it
    /// announces.
    #[error("{file}: truncated binary STL: the file ends after {size} bytes, inside {part}")]
    Truncated {
        file: String,
        /// The size of the file in bytes.
        size: u64,
        /// What is incomplete: the header, or triangle k of n and its bytes.
        part: String,
    },
    /// A coordinate is infinite or not a number.
    #[error("{file}: {location}: the coordinate {value} is not finite")]
    NonFinite {
        file: String,
        /// Line (ASCII), triangle, vertex and byte offset (binary STL) or
        /// point (`.vtu`).
        location: String,
        value: f64,
    },
    /// The file is well formed but holds no triangles.
    #[error("{file}: the file holds no triangles")]
    NoTriangles { file: String },
    /// A `.vtu` cell is not a triangle.
    #[error("{file}: cell {cell} has VTK type {vtk_type}, not a triangle (VTK_TRIANGLE = 5)")]
    NotTriangle {
        file: String,
        cell: usize,
        vtk_type: i64,
    },
    /// The file as a whole is wrong: a binary STL whose size disagrees with
    /// its triangle count, a `.vtu` that lacks an element or whose arrays
    /// disagree.
    #[error("{file}: {message}")]
    Format { file: String, message: String },
}

/// Bytes of a binary STL header and triangle count.
const STL_HEADER: usize = 84;
/// Bytes of a binary STL triangle: normal, three vertices (f32) and a
/// 2-byte attribute.
const STL_TRIANGLE: usize = 50;

/// Reads an STL file, ASCII or binary, from `path`.
///
/// A file is binary when its size is 84 + 50 n bytes, n the triangle count
/// in bytes 80–84: binary files may start with "solid" too, so the first
/// word alone cannot tell. Any other file that starts with "solid" is read
/// as ASCII (`solid name`, then per facet `facet normal nx ny nz`,
/// `outer loop`, three `vertex x y z`, `endloop`, `endfacet`, and
/// `endsolid name`; keywords in any case, several solids one after the
/// other), and any other is a truncated or oversized binary file.
///
/// Vertices with identical coordinates (bit for bit, ±0 alike) are welded
/// into one, numbered in the order of first appearance, so the result is
/// deterministic; nearby but different vertices are not merged. Triangles
/// keep the vertex order of the file: the facet normals in it are ignored
/// (exporters disagree about them) and the normals follow the vertex order
/// as in [`TriMesh`]. Errors name the file as `path` gives it.
pub fn read_stl(path: &Path) -> Result<TriMesh, SurfaceReadError> {
    let file = path.display().to_string();
    let bytes = std::fs::read(path).map_err(|error| SurfaceReadError::Io {
        file: file.clone(),
        error,
    })?;
    let size = bytes.len() as u64;
    let count = bytes
        .get(80..STL_HEADER)
        .map(|c| u32::from_le_bytes([c[0], c[1], c[2], c[3]]) as u64);
    let binary_size = count.map(|n| STL_HEADER as u64 + STL_TRIANGLE as u64 * n);
    if binary_size == Some(size) {
        return read_binary_stl(&file, &bytes);
    }
    let starts_solid = bytes
        .trim_ascii_start()
        .get(..5)
        .is_some_and(|w| w.eq_ignore_ascii_case(b"solid"));
    if starts_solid {
        return match std::str::from_utf8(&bytes) {
            Ok(text) => read_ascii_stl(&file, text),
            Err(e) => Err(SurfaceReadError::Format {
                file,
                message: format!(
                    "the file starts with \"solid\" but is not ASCII STL (byte {} is not text), \
                     and its size, {size} bytes, is not that of a binary STL ({})",
                    e.valid_up_to(),
                    match (count, binary_size) {
                        (Some(n), Some(b)) =>
                            format!("{b} bytes for the {n} triangles its header announces"),
                        _ => "at least 84 bytes".to_owned(),
                    }
                ),
            }),
        };
    }
    match (count, binary_size) {
        (Some(n), Some(expected)) if size > expected => Err(SurfaceReadError::Format {
            file,
            message: format!(
                "the file does not start with \"solid\", so it is binary STL, whose header \
                 announces {n} triangles in {expected} bytes, but the file has {size} bytes"
            ),
        }),
        (Some(n), Some(_)) => {
            let k = (size - STL_HEADER as u64) / STL_TRIANGLE as u64;
            let from = STL_HEADER as u64 + STL_TRIANGLE as u64 * k;
            Err(SurfaceReadError::Truncated {
                file,
                size,
                part: format!(
                    "triangle {k} of the {n} the header announces (bytes {from}..{})",
                    from + STL_TRIANGLE as u64
                ),
            })
        }
        _ => Err(SurfaceReadError::Truncated {
            file,
            size,
            part: "the 84-byte header and triangle count".to_owned(),
        }),
    }
}

/// Vertices welded by their exact coordinates.
#[derive(Default)]
struct Welder {
    index: HashMap<[u64; 3], usize>,
    vertices: Vec<Point3<f64>>,
}

impl Welder {
    /// The index of the vertex at `p`, a new one if `p` is new.
    fn vertex(&mut self, p: [f64; 3]) -> usize {
        // Adding +0 turns −0 into +0, so both weld.
        let key = p.map(|x| (x + 0.0).to_bits());
        *self.index.entry(key).or_insert_with(|| {
            self.vertices.push(Point3::from(p));
            self.vertices.len() - 1
        })
    }
}

fn read_binary_stl(file: &str, bytes: &[u8]) -> Result<TriMesh, SurfaceReadError> {
    let body = &bytes[STL_HEADER..];
    if body.is_empty() {
        return Err(SurfaceReadError::NoTriangles { file: file.into() });
    }
    let mut welder = Welder::default();
    let mut triangles = Vec::with_capacity(body.len() / STL_TRIANGLE);
    for (k, record) in body.chunks_exact(STL_TRIANGLE).enumerate() {
        let mut t = [0; 3];
        for (v, index) in t.iter_mut().enumerate() {
            let mut p = [0.0; 3];
            for (i, x) in p.iter_mut().enumerate() {
                let at = 12 + 12 * v + 4 * i;
                let c = &record[at..at + 4];
                *x = f32::from_le_bytes([c[0], c[1], c[2], c[3]]) as f64;
                if !x.is_finite() {
                    return Err(SurfaceReadError::NonFinite {
                        file: file.into(),
                        location: format!(
                            "triangle {k}, vertex {v} (byte offset {})",
                            STL_HEADER + STL_TRIANGLE * k + at
                        ),
                        value: *x,
                    });
                }
            }
            *index = welder.vertex(p);
        }
        triangles.push(t);
    }
    Ok(TriMesh {
        vertices: welder.vertices,
        triangles,
    })
}

/// The words of an ASCII STL file with their line numbers, read in order.
struct Words<'t> {
    file: &'t str,
    words: Vec<(&'t str, usize)>,
    at: usize,
}

impl<'t> Words<'t> {
    fn new(file: &'t str, text: &'t str) -> Self {
        let words = text
            .lines()
            .enumerate()
            .flat_map(|(i, line)| line.split_whitespace().map(move |w| (w, i + 1)))
            .collect();
        Words { file, words, at: 0 }
    }

    fn next(&mut self) -> Option<(&'t str, usize)> {
        let word = self.words.get(self.at).copied();
        self.at += 1;
        word
    }

    /// An error at the word last read (or the end of the file).
    fn error(&self, expected: &str) -> SurfaceReadError {
        let (found, line) = match self.words.get(self.at - 1) {
            Some(&(w, line)) => (format!("\"{w}\""), line),
            None => (
                "the end of the file".to_owned(),
                self.words.last().map_or(1, |w| w.1),
            ),
        };
        SurfaceReadError::Parse {
            file: self.file.into(),
            line,
            expected: expected.into(),
            found,
        }
    }

    fn keyword(&mut self, keyword: &str) -> Result<(), SurfaceReadError> {
        match self.next() {
            Some((w, _)) if w.eq_ignore_ascii_case(keyword) => Ok(()),
            _ => Err(self.error(&format!("\"{keyword}\""))),
        }
    }

    fn number(&mut self) -> Result<(f64, usize), SurfaceReadError> {
        match self.next() {
            Some((w, line)) => match w.parse() {
                Ok(x) => Ok((x, line)),
                Err(_) => Err(self.error("a number")),
            },
            None => Err(self.error("a number")),
        }
    }

    /// Skips the rest of the line of the word last read (a solid's name).
    fn skip_line(&mut self) {
        let line = self.words[self.at - 1].1;
        while self.words.get(self.at).is_some_and(|w| w.1 == line) {
            self.at += 1;
        }
    }
}

fn read_ascii_stl(file: &str, text: &str) -> Result<TriMesh, SurfaceReadError> {
    let mut words = Words::new(file, text);
    let mut welder = Welder::default();
    let mut triangles = Vec::new();
    words.keyword("solid")?;
    words.skip_line();
    loop {
        match words.next() {
            Some((w, _)) if w.eq_ignore_ascii_case("facet") => {
                words.keyword("normal")?;
                for _ in 0..3 {
                    words.number()?;
                }
                words.keyword("outer")?;
                words.keyword("loop")?;
                let mut t = [0; 3];
                for index in &mut t {
                    words.keyword("vertex")?;
                    let mut p = [0.0; 3];
                    for x in &mut p {
                        let (value, line) = words.number()?;
                        if !value.is_finite() {
                            return Err(SurfaceReadError::NonFinite {
                                file: file.into(),
                                location: format!("line {line}"),
                                value,
                            });
                        }
                        *x = value;
                    }
                    *index = welder.vertex(p);
                }
                words.keyword("endloop")?;
                words.keyword("endfacet")?;
                triangles.push(t);
            }
            Some((w, _)) if w.eq_ignore_ascii_case("endsolid") => {
                words.skip_line();
                match words.next() {
                    None => break,
                    Some((w, _)) if w.eq_ignore_ascii_case("solid") => words.skip_line(),
                    Some(_) => return Err(words.error("\"solid\" or the end of the file")),
                }
            }
            _ => return Err(words.error("\"facet\" or \"endsolid\"")),
        }
    }
    if triangles.is_empty() {
        return Err(SurfaceReadError::NoTriangles { file: file.into() });
    }
    Ok(TriMesh {
        vertices: welder.vertices,
        triangles,
    })
}

/// Checks what a surface writer relies on: vertex indices in range and
/// finite coordinates; errors are [`io::ErrorKind::InvalidInput`].
pub(crate) fn check_surface_arrays(mesh: &TriMesh) -> io::Result<()> {
    if let Some(i) = mesh
        .vertices
        .iter()
        .position(|p| !p.coords.iter().all(|x| x.is_finite()))
    {
        return Err(invalid_input(format!(
            "vertex {i} has a non-finite coordinate: {:?}",
            mesh.vertices[i]
        )));
    }
    for (t, triangle) in mesh.triangles.iter().enumerate() {
        if let Some(&v) = triangle.iter().find(|&&v| v >= mesh.n_vertices()) {
            return Err(invalid_input(format!(
                "triangle {t} refers to vertex {v}, but the mesh has {} vertices",
                mesh.n_vertices()
            )));
        }
    }
    Ok(())
}

fn invalid_input(message: String) -> io::Error {
    io::Error::new(io::ErrorKind::InvalidInput, message)
}

/// Writes `mesh` to `path` as binary STL: an 80-byte header (which does not
/// start with "solid", so no reader takes it for ASCII), the triangle
/// count, and per triangle its unit normal (zero for a degenerate one, see
/// [`TriMesh::unit_normal`]), its vertices in their order, as f32, and a
/// zero attribute.
///
/// Coordinates are rounded to f32 (about 7 digits: 0.1 µm at 1 m). Indices
/// out of range, non-finite coordinates, coordinates beyond the range of
/// f32 and more than 2³² − 1 triangles are [`io::ErrorKind::InvalidInput`]
/// errors, found before anything is written. The file is written to
/// `path.with_extension("stl.tmp")` and renamed onto `path`, so a reader
/// never sees a partial file.
pub fn write_stl(path: &Path, mesh: &TriMesh) -> io::Result<()> {
    check_surface_arrays(mesh)?;
    let count = u32::try_from(mesh.n_triangles()).map_err(|_| {
        invalid_input(format!(
            "{} triangles are more than binary STL can count (2^32 - 1)",
            mesh.n_triangles()
        ))
    })?;
    if let Some(i) = mesh
        .vertices
        .iter()
        .position(|p| !p.coords.iter().all(|&x| (x as f32).is_finite()))
    {
        return Err(invalid_input(format!(
            "vertex {i} at {:?} is beyond the range of the f32 coordinates of STL",
            mesh.vertices[i]
        )));
    }
    let mut header = [b' '; 80];
    let title = b"binary STL written by tavi-solver";
    header[..title.len()].copy_from_slice(title);
    write_atomically(path, &path.with_extension("stl.tmp"), |w| {
        w.write_all(&header)?;
        w.write_all(&count.to_le_bytes())?;
        for t in 0..mesh.n_triangles() {
            let normal = mesh.unit_normal(t).unwrap_or_else(Vector3::zeros);
            let [a, b, c] = mesh.triangle(t);
            for v in [normal, a.coords, b.coords, c.coords] {
                for x in v.iter() {
                    w.write_all(&(*x as f32).to_le_bytes())?;
                }
            }
            w.write_all(&[0, 0])?;
        }
        Ok(())
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f64::consts::PI;

    fn p(x: f64, y: f64, z: f64) -> Point3<f64> {
        Point3::new(x, y, z)
    }

    /// The octahedron |x| + |y| + |z| = 1, normals outward: volume 4/3.
    fn octahedron() -> TriMesh {
        let vertices = vec![
            p(1.0, 0.0, 0.0),
            p(-1.0, 0.0, 0.0),
            p(0.0, 1.0, 0.0),
            p(0.0, -1.0, 0.0),
            p(0.0, 0.0, 1.0),
            p(0.0, 0.0, -1.0),
        ];
        let mut triangles = Vec::new();
        // Each octant (sx, sy, sz) has the face through ±x, ±y, ±z,
        // ordered so its normal points along (sx, sy, sz).
        for (x, sx) in [(0, 1.0), (1, -1.0)] {
            for (y, sy) in [(2, 1.0), (3, -1.0)] {
                for (z, sz) in [(4, 1.0), (5, -1.0)] {
                    let sign: f64 = sx * sy * sz;
                    triangles.push(if sign > 0.0 { [x, y, z] } else { [x, z, y] });
                }
            }
        }
        TriMesh {
            vertices,
            triangles,
        }
    }

    /// A tetrahedron with outward normals, its vertices at `origin` plus
    /// `size` times the unit axes.
    fn tetrahedron(origin: Point3<f64>, size: f64) -> TriMesh {
        let o = origin;
        TriMesh {
            vertices: vec![
                o,
                o + Vector3::x() * size,
                o + Vector3::y() * size,
                o + Vector3::z() * size,
            ],
            triangles: vec![[0, 2, 1], [0, 1, 3], [0, 3, 2], [1, 2, 3]],
        }
    }

    /// `a` and `b` as one mesh, `b`'s vertices numbered after `a`'s.
    fn merged(a: &TriMesh, b: &TriMesh) -> TriMesh {
        let n = a.n_vertices();
        TriMesh {
            vertices: a.vertices.iter().chain(&b.vertices).copied().collect(),
            triangles: a
                .triangles
                .iter()
                .copied()
                .chain(b.triangles.iter().map(|t| t.map(|v| v + n)))
                .collect(),
        }
    }

    /// A UV sphere of radius `r` with `stacks` rings of latitude and
    /// `slices` of longitude, closed by two poles, normals outward:
    /// 2 slices (stacks − 1) triangles.
    fn sphere(r: f64, stacks: usize, slices: usize) -> TriMesh {
        let mut vertices = vec![p(0.0, 0.0, r), p(0.0, 0.0, -r)];
        for i in 1..stacks {
            let theta = PI * i as f64 / stacks as f64;
            for j in 0..slices {
                let phi = 2.0 * PI * j as f64 / slices as f64;
                vertices.push(p(
                    r * theta.sin() * phi.cos(),
                    r * theta.sin() * phi.sin(),
                    r * theta.cos(),
                ));
            }
        }
        let ring = |i: usize, j: usize| 2 + (i - 1) * slices + j % slices;
        let mut triangles = Vec::new();
        for j in 0..slices {
            triangles.push([0, ring(1, j), ring(1, j + 1)]);
            triangles.push([1, ring(stacks - 1, j + 1), ring(stacks - 1, j)]);
            for i in 1..stacks - 1 {
                let (a, b) = (ring(i, j), ring(i, j + 1));
                let (c, d) = (ring(i + 1, j), ring(i + 1, j + 1));
                triangles.push([a, c, d]);
                triangles.push([a, d, b]);
            }
        }
        TriMesh {
            vertices,
            triangles,
        }
    }

    /// An open cylinder of radius 1 and height 1 about the z axis, with
    /// rings 0 to `rings` of `slices` vertices each (ring r numbered from
    /// r·slices), normals outward.
    fn open_cylinder(rings: usize, slices: usize) -> TriMesh {
        let mut vertices = Vec::new();
        for r in 0..=rings {
            for s in 0..slices {
                let phi = 2.0 * PI * s as f64 / slices as f64;
                vertices.push(p(phi.cos(), phi.sin(), r as f64 / rings as f64));
            }
        }
        let v = |r: usize, s: usize| r * slices + s % slices;
        let mut triangles = Vec::new();
        for r in 0..rings {
            for s in 0..slices {
                triangles.push([v(r, s), v(r, s + 1), v(r + 1, s + 1)]);
                triangles.push([v(r, s), v(r + 1, s + 1), v(r + 1, s)]);
            }
        }
        TriMesh {
            vertices,
            triangles,
        }
    }

    #[test]
    fn octahedron_geometry() {
        let mesh = octahedron();
        assert_eq!(check_closed(&mesh), Ok(()));
        assert!((mesh.enclosed_volume() - 4.0 / 3.0).abs() < 1e-14);
        // Equilateral with edges √2.
        let face = 3.0f64.sqrt() / 2.0;
        for t in 0..8 {
            assert!((mesh.area(t) - face).abs() < 1e-14);
            let n = mesh.unit_normal(t).unwrap();
            let centre = mesh
                .triangle(t)
                .iter()
                .map(|p| p.coords)
                .sum::<Vector3<f64>>()
                / 3.0;
            assert!((n - centre.normalize()).norm() < 1e-14, "outward normal");
        }
        assert!((mesh.mean_edge_length() - 2.0f64.sqrt()).abs() < 1e-14);

        let flipped = TriMesh {
            triangles: mesh.triangles.iter().map(|&[a, b, c]| [a, c, b]).collect(),
            ..mesh.clone()
        };
        assert!((flipped.enclosed_volume() + 4.0 / 3.0).abs() < 1e-14);

        let shifted = TriMesh {
            vertices: mesh
                .vertices
                .iter()
                .map(|p| p + Vector3::new(1e3, -2e3, 5e2))
                .collect(),
            ..mesh
        };
        assert!((shifted.enclosed_volume() - 4.0 / 3.0).abs() < 1e-10);
    }

    #[test]
    fn sphere_is_closed_with_near_analytic_volume() {
        let mesh = sphere(2.0, 40, 80);
        assert_eq!(check_closed(&mesh), Ok(()));
        assert_eq!(boundary_loops(&mesh), Ok(vec![]));
        let exact = 4.0 / 3.0 * PI * 8.0;
        let v = mesh.enclosed_volume();
        assert!(v < exact && v > 0.99 * exact, "{v} vs {exact}");
    }

    #[test]
    fn degenerate_triangle_has_no_normal() {
        let mesh = TriMesh {
            vertices: vec![p(0.0, 0.0, 0.0), p(1.0, 0.0, 0.0), p(2.0, 0.0, 0.0)],
            triangles: vec![[0, 1, 2], [0, 0, 1]],
        };
        assert_eq!(mesh.unit_normal(0), None);
        assert_eq!(mesh.unit_normal(1), None);
        assert_eq!(mesh.area(0), 0.0);
    }

    #[test]
    fn each_topology_error_is_found() {
        assert_eq!(check_closed(&TriMesh::default()), Err(TopologyError::Empty));
        assert_eq!(
            boundary_loops(&TriMesh::default()),
            Err(TopologyError::Empty)
        );

        let mut mesh = octahedron();
        mesh.triangles[3][1] = 9;
        assert_eq!(
            check_closed(&mesh),
            Err(TopologyError::IndexOutOfRange {
                triangle: 3,
                vertex: 9
            })
        );

        let mut mesh = octahedron();
        mesh.vertices.push(p(5.0, 5.0, 5.0));
        assert_eq!(
            check_closed(&mesh),
            Err(TopologyError::UnusedVertex { vertex: 6 })
        );

        let mut mesh = octahedron();
        mesh.triangles[2] = [
            mesh.triangles[2][0],
            mesh.triangles[2][0],
            mesh.triangles[2][2],
        ];
        assert_eq!(
            check_closed(&mesh),
            Err(TopologyError::Degenerate { triangle: 2 })
        );
        // Zero area without a repeated index: a vertex moved onto the
        // line through two others.
        let mut mesh = octahedron();
        mesh.vertices.push(p(0.0, 0.0, 0.0));
        mesh.triangles.push([0, 1, 6]);
        assert_eq!(
            check_closed(&mesh),
            Err(TopologyError::Degenerate { triangle: 8 })
        );

        // A fin: a third triangle on the edge (0, 2).
        let mut mesh = octahedron();
        mesh.vertices.push(p(3.0, 3.0, 0.0));
        mesh.triangles.push([0, 2, 6]);
        let err = check_closed(&mesh).unwrap_err();
        assert_eq!(
            err,
            TopologyError::NonManifoldEdge {
                a: 0,
                b: 2,
                triangles: 3
            }
        );
        assert!(
            err.to_string()
                .contains("edge (0, 2) is shared by 3 triangles")
        );

        let mut mesh = octahedron();
        let [a, b, c] = mesh.triangles[0];
        mesh.triangles[0] = [a, c, b];
        let err = check_closed(&mesh).unwrap_err();
        assert!(matches!(err, TopologyError::Inconsistent { .. }), "{err}");
        let TopologyError::Inconsistent { a: x, b: y } = err else {
            unreachable!()
        };
        assert!([a, b, c].contains(&x) && [a, b, c].contains(&y) && x < y);

        let mut mesh = octahedron();
        let [a, b, c] = mesh.triangles.pop().unwrap();
        let err = check_closed(&mesh).unwrap_err();
        // The hole's edges run against the removed triangle's.
        let hole = [(b, a), (c, b), (a, c)];
        let TopologyError::OpenEdge { a: x, b: y } = err else {
            panic!("{err}")
        };
        assert!(hole.contains(&(x, y)), "{x} {y}");
        assert_eq!(boundary_loops(&mesh).unwrap().len(), 1);

        // Two tetrahedra sharing only the vertex 0.
        let first = tetrahedron(p(0.0, 0.0, 0.0), 1.0);
        let mut second = tetrahedron(p(0.0, 0.0, 0.0), -1.0);
        for t in &mut second.triangles {
            t.swap(1, 2);
        }
        let mut bowtie = merged(&first, &second);
        for t in &mut bowtie.triangles {
            for v in t.iter_mut() {
                if *v == 4 {
                    *v = 0;
                }
                if *v > 4 {
                    *v -= 1;
                }
            }
        }
        bowtie.vertices.remove(4);
        assert!(bowtie.enclosed_volume() > 0.0);
        let err = check_closed(&bowtie).unwrap_err();
        assert_eq!(err, TopologyError::NonManifoldVertex { vertex: 0 });
        assert!(err.to_string().contains("vertex 0"));
        assert_eq!(
            boundary_loops(&bowtie),
            Err(TopologyError::NonManifoldVertex { vertex: 0 })
        );
    }

    #[test]
    fn open_cylinder_has_two_ordered_loops() {
        let (rings, slices) = (3, 8);
        let mesh = open_cylinder(rings, slices);
        let loops = boundary_loops(&mesh).unwrap();
        let bottom: Vec<usize> = (0..slices).collect();
        let top_first = rings * slices;
        let top: Vec<usize> = std::iter::once(top_first)
            .chain((1..slices).rev().map(|s| top_first + s))
            .collect();
        assert_eq!(loops, vec![bottom, top]);
        assert!(matches!(
            check_closed(&mesh),
            Err(TopologyError::OpenEdge { .. })
        ));

        // The triangle order does not matter.
        let mut shuffled = mesh.clone();
        shuffled.triangles.reverse();
        shuffled.triangles.swap(0, 17);
        assert_eq!(boundary_loops(&shuffled).unwrap(), loops);
    }

    #[test]
    fn triangle_pairs() {
        let tri = |a: [f64; 3], b: [f64; 3], c: [f64; 3]| {
            [Point3::from(a), Point3::from(b), Point3::from(c)]
        };
        let base = tri([0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]);
        // Crossing: a vertical triangle through the interior of the base.
        let crossing = tri([0.2, 0.2, -1.0], [0.3, 0.2, 1.0], [0.2, 0.3, 1.0]);
        assert!(triangles_intersect(base, crossing));
        assert!(triangles_intersect(crossing, base));
        // Close but apart: the same, above the base.
        let above = tri([0.2, 0.2, 1e-6], [0.3, 0.2, 1.0], [0.2, 0.3, 1.0]);
        assert!(!triangles_intersect(base, above));
        // Crossing the base's plane outside the base, near its hypotenuse.
        let beside = tri([0.6, 0.6, -1.0], [0.7, 0.6, 1.0], [0.6, 0.7, 1.0]);
        assert!(!triangles_intersect(base, beside));
        // Parallel planes.
        let parallel = tri([0.0, 0.0, 0.5], [1.0, 0.0, 0.5], [0.0, 1.0, 0.5]);
        assert!(!triangles_intersect(base, parallel));
        // Coplanar, overlapping; coplanar, one inside the other; coplanar apart.
        let overlap = tri([0.5, 0.5, 0.0], [-0.5, 0.2, 0.0], [0.3, -0.4, 0.0]);
        assert!(triangles_intersect(base, overlap));
        let inside = tri([0.1, 0.1, 0.0], [0.2, 0.1, 0.0], [0.1, 0.2, 0.0]);
        assert!(triangles_intersect(base, inside) && triangles_intersect(inside, base));
        let apart = tri([0.6, 0.6, 0.0], [1.5, 0.6, 0.0], [0.6, 1.5, 0.0]);
        assert!(!triangles_intersect(base, apart));
        // Touching: a vertex on the base's face; an edge on its edge.
        let touching = tri([0.2, 0.2, 0.0], [0.3, 0.2, 1.0], [0.2, 0.3, 1.0]);
        assert!(triangles_intersect(base, touching));
        let edge = tri([0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.5, -1.0, 0.5]);
        assert!(triangles_intersect(base, edge));
        // Edge through edge, crossing, in perpendicular planes.
        let pierce = tri([0.5, -0.5, 0.0], [0.5, 0.5, 0.0], [0.5, 0.0, -1.0]);
        assert!(triangles_intersect(base, pierce));
        // A segment (degenerate triangle) through the base and beside it.
        let segment = tri([0.2, 0.2, -1.0], [0.2, 0.2, 1.0], [0.2, 0.2, 0.0]);
        assert!(triangles_intersect(base, segment));
        let segment = tri([0.8, 0.8, -1.0], [0.8, 0.8, 1.0], [0.8, 0.8, 0.0]);
        assert!(!triangles_intersect(base, segment));
        // Far from the origin the tolerance scales with the coordinates.
        let shift = Vector3::new(1e6, 1e6, 1e6);
        assert!(triangles_intersect(
            base.map(|p| p + shift),
            crossing.map(|p| p + shift)
        ));
        assert!(!triangles_intersect(
            base.map(|p| p + shift),
            beside.map(|p| p + shift)
        ));
    }

    #[test]
    fn crossing_tetrahedra_are_found() {
        let a = tetrahedron(p(0.0, 0.0, 0.0), 1.0);
        let b = tetrahedron(p(0.2, 0.2, 0.2), 1.0);
        let mesh = merged(&a, &b);
        let pairs = self_intersections(&mesh);
        assert!(!pairs.is_empty());
        for &[i, j] in &pairs {
            assert!(i < 4 && (4..8).contains(&j), "{i} {j}");
        }
        let between = intersections_between(&a, &b);
        assert_eq!(
            between,
            pairs.iter().map(|&[i, j]| [i, j - 4]).collect::<Vec<_>>()
        );
        // Face [1, 2, 3] of `a` (x + y + z = 1) cuts into `b` through its
        // three side faces; `b`'s slanted face lies beyond `a`.
        for j in [0, 1, 2] {
            assert!(between.contains(&[3, j]), "{between:?}");
        }
        assert!(self_intersections(&a).is_empty());
        let far = tetrahedron(p(5.0, 0.0, 0.0), 1.0);
        assert!(intersections_between(&a, &far).is_empty());
        assert!(self_intersections(&merged(&a, &far)).is_empty());
    }

    #[test]
    fn sphere_has_no_self_intersections_and_scales() {
        // 100 stacks × 100 slices: 19 800 triangles.
        let mesh = sphere(0.0125, 100, 100);
        assert_eq!(mesh.n_triangles(), 19_800);
        let start = std::time::Instant::now();
        assert_eq!(check_closed(&mesh), Ok(()));
        assert!(self_intersections(&mesh).is_empty());
        let elapsed = start.elapsed().as_secs_f64();
        let limit = if cfg!(debug_assertions) { 30.0 } else { 2.0 };
        assert!(elapsed < limit, "{elapsed} s for 19 800 triangles");

        // A dent pushed through the far side is found.
        let mut dented = mesh.clone();
        dented.vertices[0].z = -0.02;
        let pairs = self_intersections(&dented);
        assert!(!pairs.is_empty());
        assert!(pairs.windows(2).all(|w| w[0] < w[1]) && pairs.iter().all(|&[i, j]| i < j));
    }

    fn ascii_stl(mesh: &TriMesh, name: &str) -> String {
        let mut text = format!("solid {name}\n");
        for t in 0..mesh.n_triangles() {
            text += "  facet normal 0 0 1\n    outer loop\n";
            for v in mesh.triangle(t) {
                text += &format!("      vertex {:e} {:e} {:e}\n", v.x, v.y, v.z);
            }
            text += "    endloop\n  endfacet\n";
        }
        text + &format!("endsolid {name}\n")
    }

    #[test]
    fn ascii_stl_round_trip_welds() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("sphere.stl");
        let mesh = sphere(0.0125, 6, 9);
        std::fs::write(&path, ascii_stl(&mesh, "wall part")).unwrap();
        let read = read_stl(&path).unwrap();
        assert_eq!(read.n_triangles(), mesh.n_triangles());
        assert_eq!(read.n_vertices(), mesh.n_vertices(), "welded");
        // Same geometry, bit for bit, triangle by triangle.
        for t in 0..mesh.n_triangles() {
            assert_eq!(read.triangle(t), mesh.triangle(t));
        }
        assert_eq!(check_closed(&read), Ok(()));

        // Two solids, upper-case keywords, −0 welded with +0.
        let text = "SOLID a\nFACET NORMAL 0 0 0\nOUTER LOOP\nVERTEX 0 0 0\nVERTEX 1 0 0\n\
                    VERTEX 0 1 0\nENDLOOP\nENDFACET\nENDSOLID a\nsolid b\nfacet normal 1 1 1 \
                    outer loop vertex -0 0 0 vertex 0 1 0 vertex 0 0 1 endloop endfacet endsolid\n";
        std::fs::write(&path, text).unwrap();
        let read = read_stl(&path).unwrap();
        assert_eq!(read.triangles, vec![[0, 1, 2], [0, 2, 3]]);
    }

    #[test]
    fn ascii_stl_errors_name_file_and_line() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("bad.stl");
        let cases = [
            (
                "solid x\nfacet normal 0 0 1\nouter loop\nvertex 0 0 0\nvertex 1 zero 0\n",
                ":5: expected a number, found \"zero\"",
            ),
            (
                "solid x\nfacet normal 0 0 1\nouter loop\nvertex 0 0 0\nvertex 1 0 0\n",
                ":5: expected \"vertex\", found the end of the file",
            ),
            (
                "solid x\nfacet normal 0 0 1\nouterloop\n",
                ":3: expected \"outer\"",
            ),
            ("solid x\nendsolid x\n", "holds no triangles"),
            (
                "solid x\nvertex 0 0 0\n",
                ":2: expected \"facet\" or \"endsolid\"",
            ),
            (
                "solid x\nfacet normal 0 0 1\nouter loop\nvertex 0 0 0\nvertex 1 0 0\n\
                 vertex 0 inf 0\nendloop\nendfacet\nendsolid\n",
                "line 6: the coordinate inf is not finite",
            ),
        ];
        for (text, message) in cases {
            std::fs::write(&path, text).unwrap();
            let err = read_stl(&path).unwrap_err().to_string();
            assert!(err.starts_with(&path.display().to_string()), "{err}");
            assert!(err.contains(message), "{err} lacks {message}");
        }
        let missing = dir.path().join("missing.stl");
        let err = read_stl(&missing).unwrap_err();
        assert!(matches!(err, SurfaceReadError::Io { .. }));
        assert!(err.to_string().contains("missing.stl"));
    }

    /// A mesh with coordinates exact in f32.
    fn f32_exact() -> TriMesh {
        let mut mesh = octahedron();
        for v in &mut mesh.vertices {
            *v = Point3::from(v.coords * 0.375 + Vector3::new(0.25, -1.5, 0.5));
        }
        mesh
    }

    #[test]
    fn binary_stl_round_trip() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("octa.stl");
        let mesh = f32_exact();
        write_stl(&path, &mesh).unwrap();
        let bytes = std::fs::read(&path).unwrap();
        assert_eq!(bytes.len(), 84 + 50 * 8);
        assert!(!bytes.starts_with(b"solid"));
        // The normal of triangle 0 is its unit normal.
        let n0: Vec<f32> = (0..3)
            .map(|i| f32::from_le_bytes(bytes[84 + 4 * i..88 + 4 * i].try_into().unwrap()))
            .collect();
        let expect = mesh.unit_normal(0).unwrap();
        for i in 0..3 {
            assert!((n0[i] as f64 - expect[i]).abs() < 1e-6);
        }
        let read = read_stl(&path).unwrap();
        assert_eq!(read.n_vertices(), 6, "welded");
        for t in 0..8 {
            assert_eq!(read.triangle(t), mesh.triangle(t), "bit for bit");
        }
        // Vertices are numbered by first appearance, so a second round
        // trip reproduces the mesh read.
        let again = dir.path().join("again.stl");
        write_stl(&again, &read).unwrap();
        assert_eq!(read_stl(&again).unwrap(), read);
        std::fs::remove_file(&again).unwrap();
        let files: Vec<_> = std::fs::read_dir(dir.path())
            .unwrap()
            .map(|e| e.unwrap().file_name())
            .collect();
        assert_eq!(files, ["octa.stl"], "no temporary file is left");

        // A header starting with "solid", as some exporters write it.
        let mut solid = bytes.clone();
        solid[..12].copy_from_slice(b"solid binary");
        std::fs::write(&path, &solid).unwrap();
        assert_eq!(read_stl(&path).unwrap(), read);

        // Bad input is refused before anything is written.
        let mut bad = mesh.clone();
        bad.vertices[2].y = f64::NAN;
        let out = dir.path().join("bad.stl");
        let err = write_stl(&out, &bad).unwrap_err();
        assert_eq!(err.kind(), io::ErrorKind::InvalidInput);
        assert!(err.to_string().contains("vertex 2"), "{err}");
        bad.vertices[2].y = 1e39;
        assert!(write_stl(&out, &bad).is_err());
        let mut bad = mesh.clone();
        bad.triangles[5][2] = 6;
        assert!(
            write_stl(&out, &bad)
                .unwrap_err()
                .to_string()
                .contains("triangle 5")
        );
        assert!(!out.exists());
    }

    #[test]
    fn broken_binary_stl_is_named() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("cut.stl");
        write_stl(&path, &f32_exact()).unwrap();
        let bytes = std::fs::read(&path).unwrap();

        std::fs::write(&path, &bytes[..84 + 50 * 3 + 20]).unwrap();
        let err = read_stl(&path).unwrap_err();
        assert!(matches!(err, SurfaceReadError::Truncated { .. }), "{err}");
        let text = err.to_string();
        assert!(text.starts_with(&path.display().to_string()), "{text}");
        assert!(text.contains("after 254 bytes"), "{text}");
        assert!(text.contains("triangle 3 of the 8"), "{text}");

        std::fs::write(&path, &bytes[..40]).unwrap();
        let text = read_stl(&path).unwrap_err().to_string();
        assert!(text.contains("84-byte header"), "{text}");

        let mut long = bytes.clone();
        long.extend_from_slice(&[0; 7]);
        std::fs::write(&path, &long).unwrap();
        let text = read_stl(&path).unwrap_err().to_string();
        assert!(
            text.contains("announces 8 triangles in 484 bytes"),
            "{text}"
        );

        // Truncated, with a header that starts with "solid".
        let mut solid = bytes[..200].to_vec();
        solid[..5].copy_from_slice(b"solid");
        std::fs::write(&path, &solid).unwrap();
        let text = read_stl(&path).unwrap_err().to_string();
        assert!(text.contains("not ASCII STL"), "{text}");

        let mut nan = bytes.clone();
        let at = 84 + 50 * 2 + 12 + 12 + 4;
        nan[at..at + 4].copy_from_slice(&f32::INFINITY.to_le_bytes());
        std::fs::write(&path, &nan).unwrap();
        let text = read_stl(&path).unwrap_err().to_string();
        assert!(
            text.contains("triangle 2, vertex 1 (byte offset 212)"),
            "{text}"
        );

        let mut empty = bytes[..84].to_vec();
        empty[80..84].copy_from_slice(&0u32.to_le_bytes());
        std::fs::write(&path, &empty).unwrap();
        assert!(matches!(
            read_stl(&path),
            Err(SurfaceReadError::NoTriangles { .. })
        ));
    }
}
