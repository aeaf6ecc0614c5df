//! Tetrahedral meshes with physical tags, their generators, refinement,
//! quality checks and file formats.
//!
//! A [`TetMesh`] stores nodes and linear tetrahedra as flat arrays (structure
//! of arrays), so hot loops index plain slices. Tags follow Gmsh's
//! *physical groups*: every tetrahedron, boundary triangle and tagged point
//! carries an integer tag, and [`PhysicalName`] gives the optional name of a
//! `(dimension, tag)` pair. Boundary conditions attach to faces or points by
//! tag number or by name, resolved through [`TetMesh::resolve_tag`].

pub mod generate;
pub mod gmsh;
pub mod quality;
pub mod refine;
pub mod surface;
pub mod vtu;

use nalgebra::Point3;
use thiserror::Error;

/// The name Gmsh gives a physical group of dimension `dim` and number `tag`.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct PhysicalName {
    /// 0 for points, 2 for surfaces, 3 for volumes (1, curves, is kept but unused).
    pub dim: u8,
    pub tag: i32,
    pub name: String,
}

/// A linear tetrahedral mesh with tagged volumes, boundary faces and points.
///
/// Tetrahedra are stored with positive orientation: for `[a, b, c, d]`,
/// `(b − a) · ((c − a) × (d − a)) > 0`. Readers and generators guarantee it,
/// and [`quality::check`] rejects meshes that break it.
#[derive(Clone, Debug, Default)]
pub struct TetMesh {
    pub nodes: Vec<Point3<f64>>,
    pub tets: Vec<[usize; 4]>,
    /// Physical tag of each tetrahedron (0 when the source had none).
    pub tet_tags: Vec<i32>,
    /// Tagged boundary triangles (any orientation; normals are taken outward
    /// from the adjacent tetrahedron where needed).
    pub faces: Vec<[usize; 3]>,
    pub face_tags: Vec<i32>,
    /// Tagged points (Gmsh's 0-dimensional physical groups).
    pub points: Vec<usize>,
    pub point_tags: Vec<i32>,
    pub names: Vec<PhysicalName>,
}

/// A reference to a physical group, as a case file writes it.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum TagRef {
    Number(i32),
    Name(String),
}

impl std::fmt::Display for TagRef {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            TagRef::Number(n) => write!(f, "{n}"),
            TagRef::Name(s) => write!(f, "\"{s}\""),
        }
    }
}

#[derive(Debug, Error, PartialEq)]
pub enum TagError {
    #[error("no physical group of dimension {dim} is named {name:?} (known: {known})")]
    UnknownName {
        dim: u8,
        name: String,
        known: String,
    },
    #[error("no {what} carries physical tag {tag} (tags present: {known})")]
    UnknownNumber {
        what: &'static str,
        tag: i32,
        known: String,
    },
}

impl TetMesh {
    pub fn n_nodes(&self) -> usize {
        self.nodes.len()
    }

    pub fn n_tets(&self) -> usize {
        self.tets.len()
    }

    /// Characteristic size h = (V / N)^(1/3) with V the mesh volume and N the
    /// number of tetrahedra, the definition Celik et al. (2008) use for GCI.
    pub fn characteristic_size(&self) -> f64 {
        let volume: f64 = (0..self.n_tets()).map(|e| self.tet_volume(e)).sum();
        (volume / self.n_tets() as f64).cbrt()
    }

    /// Signed volume of tetrahedron `e` (positive for the stored orientation).
    pub fn tet_volume(&self, e: usize) -> f64 {
        let [a, b, c, d] = self.tets[e].map(|i| self.nodes[i]);
        (b - a).dot(&(c - a).cross(&(d - a))) / 6.0
    }

    /// Vertex coordinates of tetrahedron `e`.
    pub fn tet_vertices(&self, e: usize) -> [Point3<f64>; 4] {
        self.tets[e].map(|i| self.nodes[i])
    }

    /// The physical tag number a case's reference means, for entities of
    /// dimension `dim` (0 points, 2 faces, 3 volumes). Numbers are checked
    /// to occur in the mesh so a typo fails loudly instead of selecting
    /// nothing.
    pub fn resolve_tag(&self, dim: u8, tag: &TagRef) -> Result<i32, TagError> {
        match tag {
            TagRef::Name(name) => self
                .names
                .iter()
                .find(|p| p.dim == dim && &p.name == name)
                .map(|p| p.tag)
                .ok_or_else(|| TagError::UnknownName {
                    dim,
                    name: name.clone(),
                    known: self
                        .names
                        .iter()
                        .filter(|p| p.dim == dim)
                        .map(|p| format!("{:?}", p.name))
                        .collect::<Vec<_>>()
                        .join(", "),
                }),
            TagRef::Number(n) => {
                let (what, tags) = match dim {
                    0 => ("point", &self.point_tags),
                    2 => ("face", &self.face_tags),
                    _ => ("tetrahedron", &self.tet_tags),
                };
                if tags.contains(n) {
                    Ok(*n)
                } else {
                    let mut known: Vec<i32> = tags.clone();
                    known.sort_unstable();
                    known.dedup();
                    Err(TagError::UnknownNumber {
                        what,
                        tag: *n,
                        known: format!("{known:?}"),
                    })
                }
            }
        }
    }

    /// Nodes whose position satisfies `select`, in increasing order: for
    /// conditions on a region that no physical group names (a plane, a
    /// corner, a line of symmetry).
    pub fn nodes_where(&self, select: impl Fn(&Point3<f64>) -> bool) -> Vec<usize> {
        (0..self.n_nodes())
            .filter(|&n| select(&self.nodes[n]))
            .collect()
    }

    /// Sorted, de-duplicated nodes of the faces (dimension 2) and points
    /// (dimension 0) that carry `tag`.
    pub fn nodes_with_tag(&self, dim: u8, tag: i32) -> Vec<usize> {
        let mut out: Vec<usize> = match dim {
            0 => self
                .points
                .iter()
                .zip(&self.point_tags)
                .filter(|(_, t)| **t == tag)
                .map(|(p, _)| *p)
                .collect(),
            2 => self
                .faces
                .iter()
                .zip(&self.face_tags)
                .filter(|(_, t)| **t == tag)
                .flat_map(|(f, _)| f.iter().copied())
                .collect(),
            _ => self
                .tets
                .iter()
                .zip(&self.tet_tags)
                .filter(|(_, t)| **t == tag)
                .flat_map(|(t, _)| t.iter().copied())
                .collect(),
        };
        out.sort_unstable();
        out.dedup();
        out
    }

    /// Indices of the boundary faces that carry `tag`.
    pub fn faces_with_tag(&self, tag: i32) -> Vec<usize> {
        (0..self.faces.len())
            .filter(|&f| self.face_tags[f] == tag)
            .collect()
    }

    /// Gives volume tag `tag`, named `name`, to the tetrahedra whose
    /// vertices satisfy `select` (regions of a generated mesh: the layers of
    /// a tube), replacing their previous tag and any previous name of `tag`.
    pub fn tag_tets_where(
        &mut self,
        tag: i32,
        name: &str,
        select: impl Fn(&[Point3<f64>; 4]) -> bool,
    ) {
        for e in 0..self.n_tets() {
            if select(&self.tet_vertices(e)) {
                self.tet_tags[e] = tag;
            }
        }
        self.names.retain(|p| !(p.dim == 3 && p.tag == tag));
        self.names.push(PhysicalName {
            dim: 3,
            tag,
            name: name.into(),
        });
    }

    /// Name of a physical group, if it has one.
    pub fn name_of(&self, dim: u8, tag: i32) -> Option<&str> {
        self.names
            .iter()
            .find(|p| p.dim == dim && p.tag == tag)
            .map(|p| p.name.as_str())
    }
}
