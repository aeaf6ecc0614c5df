//! Structured tetrahedral meshes: a box and a thick-walled tube.
//!
//! Both map a structured grid of hexahedra, indexed (i, j, k), and split
//! every hexahedron into the six tetrahedra of the Kuhn (Freudenthal)
//! triangulation: one tetrahedron per monotone path from the cell's corner
//! (i, j, k) to (i+1, j+1, k+1). Because every face diagonal then runs from
//! the face's lowest-index corner to its highest, neighbouring cells share
//! faces exactly and the mesh is conforming, including across the seam of a
//! periodic (circumferential) direction.

use super::{PhysicalName, TetMesh};
use nalgebra::Point3;
use std::collections::HashMap;

/// The six permutations of the axes; each is one Kuhn tetrahedron.
const KUHN_PATHS: [[usize; 3]; 6] = [
    [0, 1, 2],
    [0, 2, 1],
    [1, 0, 2],
    [1, 2, 0],
    [2, 0, 1],
    [2, 1, 0],
];

/// A box [0, lx] × [0, ly] × [0, lz] (translated by `origin`) with
/// `n[0] × n[1] × n[2]` hexahedra, six tetrahedra each.
///
/// Volume tag 1 `"domain"`; face tags 1–6 `"x0"`, `"x1"`, `"y0"`, `"y1"`,
/// `"z0"`, `"z1"` for the planes x = 0, x = lx, and so on.
pub fn unit_box(n: usize) -> TetMesh {
    cuboid([0.0; 3], [1.0; 3], [n; 3])
}

/// See [`unit_box`]; any size and any number of cells per direction.
pub fn cuboid(origin: [f64; 3], size: [f64; 3], n: [usize; 3]) -> TetMesh {
    assert!(
        n.iter().all(|&k| k >= 1),
        "a box needs at least one cell per direction"
    );
    let sides = ["x0", "x1", "y0", "y1", "z0", "z1"];
    structured(
        n,
        [false; 3],
        |idx| {
            Point3::new(
                origin[0] + size[0] * idx[0] as f64 / n[0] as f64,
                origin[1] + size[1] * idx[1] as f64 / n[1] as f64,
                origin[2] + size[2] * idx[2] as f64 / n[2] as f64,
            )
        },
        |idx| {
            let mut on = [false; 6];
            for axis in 0..3 {
                on[2 * axis] = idx[axis] == 0;
                on[2 * axis + 1] = idx[axis] == n[axis];
            }
            on.to_vec()
        },
        &sides,
        "domain",
    )
}

/// Divisions of a thick-walled tube.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TubeSpec {
    pub inner_radius: f64,
    pub outer_radius: f64,
    pub length: f64,
    pub circumferential: usize,
    pub radial: usize,
    pub axial: usize,
}

/// A thick-walled tube a ≤ r ≤ b, 0 ≤ z ≤ L around the z axis.
///
/// Volume tag 1 `"wall"`; face tags 1–4 `"inner"` (r = a), `"outer"`
/// (r = b), `"bottom"` (z = 0), `"top"` (z = L). Nodes of the inner and
/// outer surfaces lie exactly on their cylinders; faces between them are
/// chords, so the discrete volume converges to π (b² − a²) L at O(h²).
pub fn tube(spec: TubeSpec) -> TetMesh {
    let TubeSpec {
        inner_radius: a,
        outer_radius: b,
        length,
        circumferential: nc,
        radial: nr,
        axial: nz,
    } = spec;
    assert!(
        0.0 < a && a < b && length > 0.0,
        "a tube needs 0 < a < b and L > 0"
    );
    assert!(
        nc >= 3 && nr >= 1 && nz >= 1,
        "a tube needs nc ≥ 3, nr ≥ 1, nz ≥ 1"
    );
    let sides = ["inner", "outer", "bottom", "top"];
    structured(
        [nr, nc, nz],
        [false, true, false],
        |idx| {
            let r = a + (b - a) * idx[0] as f64 / nr as f64;
            let theta = std::f64::consts::TAU * idx[1] as f64 / nc as f64;
            let z = length * idx[2] as f64 / nz as f64;
            Point3::new(r * theta.cos(), r * theta.sin(), z)
        },
        |idx| vec![idx[0] == 0, idx[0] == nr, idx[2] == 0, idx[2] == nz],
        &sides,
        "wall",
    )
}

/// Kuhn-split structured grid with `n` cells per index direction; a
/// direction marked `periodic` wraps its last node layer onto the first.
/// `side_of(node index)` says on which named sides a grid node lies; a
/// boundary face belongs to a side when all three of its nodes do.
fn structured(
    n: [usize; 3],
    periodic: [bool; 3],
    position: impl Fn([usize; 3]) -> Point3<f64>,
    side_of: impl Fn([usize; 3]) -> Vec<bool>,
    side_names: &[&str],
    volume_name: &str,
) -> TetMesh {
    let layers: [usize; 3] = std::array::from_fn(|a| if periodic[a] { n[a] } else { n[a] + 1 });
    let node_id = |idx: [usize; 3]| -> usize {
        let w: [usize; 3] = std::array::from_fn(|a| idx[a] % layers[a]);
        w[0] + layers[0] * (w[1] + layers[1] * w[2])
    };
    let mut nodes = Vec::with_capacity(layers.iter().product());
    let mut sides = Vec::with_capacity(nodes.capacity());
    for k in 0..layers[2] {
        for j in 0..layers[1] {
            for i in 0..layers[0] {
                nodes.push(position([i, j, k]));
                sides.push(side_of([i, j, k]));
            }
        }
    }
    let mut tets = Vec::with_capacity(6 * n.iter().product::<usize>());
    for k in 0..n[2] {
        for j in 0..n[1] {
            for i in 0..n[0] {
                for path in KUHN_PATHS {
                    let mut idx = [i, j, k];
                    let mut tet = [node_id(idx); 4];
                    for (step, &axis) in path.iter().enumerate() {
                        idx[axis] += 1;
                        tet[step + 1] = node_id(idx);
                    }
                    tets.push(tet);
                }
            }
        }
    }
    let mut mesh = TetMesh {
        nodes,
        tet_tags: vec![1; tets.len()],
        tets,
        names: vec![PhysicalName {
            dim: 3,
            tag: 1,
            name: volume_name.to_string(),
        }],
        ..TetMesh::default()
    };
    orient_positive(&mut mesh);
    for (face, _) in boundary_faces(&mesh.tets) {
        for (s, _) in side_names.iter().enumerate() {
            if face.iter().all(|&v| sides[v][s]) {
                mesh.faces.push(face);
                mesh.face_tags.push(s as i32 + 1);
            }
        }
    }
    for (s, name) in side_names.iter().enumerate() {
        mesh.names.push(PhysicalName {
            dim: 2,
            tag: s as i32 + 1,
            name: name.to_string(),
        });
    }
    mesh
}

/// Swap two vertices of every negatively oriented tetrahedron (used by
/// generators and refinement, whose maps may reflect; file readers instead
/// report such elements).
pub(crate) fn orient_positive(mesh: &mut TetMesh) {
    for e in 0..mesh.tets.len() {
        if mesh.tet_volume(e) < 0.0 {
            mesh.tets[e].swap(2, 3);
        }
    }
}

/// Two bodies in one mesh (for contact between them): `b`'s nodes,
/// tetrahedra, faces and points follow `a`'s, its tags are offset by
/// `tag_offset` and its group names prefixed by `prefix` (`"upper."` makes
/// `"z0"` `"upper.z0"`). The bodies share no node.
pub fn union(a: &TetMesh, b: &TetMesh, tag_offset: i32, prefix: &str) -> TetMesh {
    let offset = a.n_nodes();
    let shift = |v: &[usize]| -> Vec<usize> { v.iter().map(|n| n + offset).collect() };
    let mut mesh = a.clone();
    mesh.nodes.extend_from_slice(&b.nodes);
    mesh.tets
        .extend(b.tets.iter().map(|t| t.map(|n| n + offset)));
    mesh.tet_tags
        .extend(b.tet_tags.iter().map(|t| t + tag_offset));
    mesh.faces
        .extend(b.faces.iter().map(|f| f.map(|n| n + offset)));
    mesh.face_tags
        .extend(b.face_tags.iter().map(|t| t + tag_offset));
    mesh.points.extend(shift(&b.points));
    mesh.point_tags
        .extend(b.point_tags.iter().map(|t| t + tag_offset));
    mesh.names.extend(b.names.iter().map(|n| PhysicalName {
        dim: n.dim,
        tag: n.tag + tag_offset,
        name: format!("{prefix}{}", n.name),
    }));
    mesh
}

/// Faces that belong to exactly one tetrahedron, each with that
/// tetrahedron's index, ordered so that the face normal (b − a) × (c − a)
/// points out of the tetrahedron when the tetrahedron is positively
/// oriented. Sorted by first appearance, so the result is deterministic.
pub fn boundary_faces(tets: &[[usize; 4]]) -> Vec<([usize; 3], usize)> {
    // Local faces opposite vertex 0..3, ordered outward for positive tets.
    const LOCAL: [[usize; 3]; 4] = [[1, 2, 3], [0, 3, 2], [0, 1, 3], [0, 2, 1]];
    let mut count: HashMap<[usize; 3], (usize, [usize; 3], usize)> = HashMap::new();
    let mut order = Vec::new();
    for (e, tet) in tets.iter().enumerate() {
        for local in LOCAL {
            let face = local.map(|l| tet[l]);
            let mut key = face;
            key.sort_unstable();
            count
                .entry(key)
                .and_modify(|entry| entry.0 += 1)
                .or_insert_with(|| {
                    order.push(key);
                    (1, face, e)
                });
        }
    }
    order
        .into_iter()
        .filter_map(|key| {
            let (n, face, e) = count[&key];
            (n == 1).then_some((face, e))
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::mesh::TagRef;
    use crate::mesh::quality;
    use approx::assert_relative_eq;

    /// The union keeps both bodies whole and names the second's groups.
    #[test]
    fn a_union_keeps_both_bodies_and_their_groups() {
        let a = unit_box(2);
        let b = cuboid([0.0, 0.0, 1.5], [1.0, 1.0, 0.5], [3, 3, 1]);
        let m = union(&a, &b, 10, "upper.");
        assert_eq!(m.n_nodes(), a.n_nodes() + b.n_nodes());
        assert_relative_eq!(total_volume(&m), 1.5, epsilon = 1e-12);
        quality::check(&m).unwrap();
        let tag = m.resolve_tag(2, &TagRef::Name("upper.z0".into())).unwrap();
        assert_eq!(tag, 15);
        assert_relative_eq!(face_area(&m, tag), 1.0, epsilon = 1e-12);
        assert!(
            m.nodes_with_tag(2, tag)
                .iter()
                .all(|&n| n >= a.n_nodes() && m.nodes[n].z == 1.5)
        );
    }

    fn total_volume(m: &TetMesh) -> f64 {
        (0..m.n_tets()).map(|e| m.tet_volume(e)).sum()
    }

    fn face_area(m: &TetMesh, tag: i32) -> f64 {
        m.faces_with_tag(tag)
            .into_iter()
            .map(|f| {
                let [a, b, c] = m.faces[f].map(|i| m.nodes[i]);
                0.5 * (b - a).cross(&(c - a)).norm()
            })
            .sum()
    }

    #[test]
    fn box_counts_volume_and_faces() {
        let m = cuboid([1.0, 2.0, 3.0], [2.0, 1.0, 0.5], [3, 4, 5]);
        assert_eq!(m.n_nodes(), 4 * 5 * 6);
        assert_eq!(m.n_tets(), 6 * 3 * 4 * 5);
        assert_relative_eq!(total_volume(&m), 1.0, epsilon = 1e-12);
        quality::check(&m).unwrap();
        // Each face tag covers its whole side, two triangles per quad.
        let expect = [
            (1, 0.5, 2 * 4 * 5),
            (3, 1.0, 2 * 3 * 5),
            (6, 2.0, 2 * 3 * 4),
        ];
        for (tag, area, count) in expect {
            assert_relative_eq!(face_area(&m, tag), area, epsilon = 1e-12);
            assert_eq!(m.faces_with_tag(tag).len(), count);
        }
        assert_eq!(m.faces.len(), 2 * 2 * (4 * 5 + 3 * 5 + 3 * 4));
    }

    #[test]
    fn box_is_conforming() {
        // Only the outer surface may be a boundary: an interior face shared
        // by a single tetrahedron would mean a crack in the triangulation.
        let m = unit_box(4);
        assert_eq!(boundary_faces(&m.tets).len(), 6 * 2 * 16);
    }

    #[test]
    fn boundary_faces_point_outward() {
        let m = unit_box(2);
        for (face, e) in boundary_faces(&m.tets) {
            let [a, b, c] = face.map(|i| m.nodes[i]);
            let normal = (b - a).cross(&(c - a));
            let centroid: Point3<f64> = Point3::from(
                m.tet_vertices(e)
                    .iter()
                    .map(|p| p.coords)
                    .sum::<nalgebra::Vector3<f64>>()
                    / 4.0,
            );
            assert!(normal.dot(&(a - centroid)) > 0.0);
        }
    }

    #[test]
    fn tube_is_conforming_and_converges_to_its_volume() {
        let spec = |n: usize| TubeSpec {
            inner_radius: 1.0,
            outer_radius: 2.0,
            length: 3.0,
            circumferential: 8 * n,
            radial: n,
            axial: n,
        };
        let exact = std::f64::consts::PI * 3.0 * 3.0;
        let errors: Vec<f64> = [1, 2]
            .map(|n| {
                let m = tube(spec(n));
                quality::check(&m).unwrap();
                // Boundary = inner + outer + two annuli, nothing else (the seam is closed).
                let (nc, nr, nz) = (8 * n, n, n);
                assert_eq!(
                    boundary_faces(&m.tets).len(),
                    2 * (2 * nc * nz + 2 * nc * nr)
                );
                assert_eq!(m.faces.len(), boundary_faces(&m.tets).len());
                (total_volume(&m) - exact).abs()
            })
            .to_vec();
        // Chords of a circle: the polygon area error falls as (π/nc)², order 2.
        let order = (errors[0] / errors[1]).log2();
        assert!((order - 2.0).abs() < 0.05, "volume order {order}");
    }
}
