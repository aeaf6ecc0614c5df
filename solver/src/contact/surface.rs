//! Contact surfaces of a tetrahedral mesh and their closest-point search.
//!
//! A [`ContactSurface`] is a set of boundary triangles of a [`TetMesh`], each
//! ordered so that its normal
//!
//! ```text
//! n = (x_b − x_a) × (x_c − x_a) / ‖(x_b − x_a) × (x_c − x_a)‖
//! ```
//!
//! points out of the body, together with the tributary reference area of
//! each of its nodes,
//!
//! ```text
//! A_k = Σ_{T ∋ k} |T| / 3   (= ∫ N_k dA, the lumped weight of node k),
//! ```
//!
//! which weighs node k in a node-to-surface penalty: the contact energy
//! ∫ ε g² / 2 dA of the slave surface, integrated at its nodes.
//!
//! Penalty contact needs, for every slave node x_s of the current
//! configuration x = X + u, the closest point of the master surface,
//!
//! ```text
//! p = argmin_{y ∈ ∪ T} ‖x_s − y‖,
//! ```
//!
//! the triangle it lies on and the signed distance (x_s − p)·n of that
//! triangle. A [`SurfaceSearch`] answers this in O(log n) per query for n
//! triangles: a bounding-volume hierarchy (parry's [`Bvh`]) over the
//! triangles' current axis-aligned boxes is walked nearest box first and
//! prunes every subtree whose box is farther than the best triangle found so
//! far; the narrow phase is parry's exact point–triangle projection (the
//! Voronoi regions of the vertices, the edges and the face). Equally distant
//! triangles resolve to the lowest triangle index, so a search is a pure
//! function of the geometry.

use crate::mesh::TetMesh;
use crate::mesh::generate::boundary_faces;
use nalgebra::{Point3, Vector3};
use parry3d_f64::bounding_volume::{Aabb, BoundingVolume};
use parry3d_f64::math::Vector;
use parry3d_f64::partitioning::{Bvh, BvhBuildStrategy};
use parry3d_f64::query::{PointQuery, PointQueryWithLocation};
use parry3d_f64::shape::{Triangle, TrianglePointLocation};
use std::collections::HashMap;

/// Why a tagged set of faces is not a contact surface.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum SurfaceError {
    /// The tag names no face of the mesh.
    #[error("face tag {tag} has no faces")]
    NoFaces { tag: i32 },
    /// A tagged face is shared by two tetrahedra or by none, so it has no
    /// outside to point to.
    #[error(
        "face {face} (nodes {nodes:?}) of tag {tag} is not a boundary face: it belongs to {tets} tetrahedra"
    )]
    NotOnBoundary {
        tag: i32,
        face: usize,
        nodes: [usize; 3],
        tets: usize,
    },
    /// The tag lists the same triangle twice, which would count its area twice.
    #[error("face {face} (nodes {nodes:?}) of tag {tag} repeats an earlier face of that tag")]
    Duplicate {
        tag: i32,
        face: usize,
        nodes: [usize; 3],
    },
}

/// Boundary triangles of a tetrahedral mesh, oriented outward, with the
/// tributary reference area of their nodes.
#[derive(Debug, Clone, PartialEq)]
pub struct ContactSurface {
    /// Mesh node indices of each triangle, ordered so that (b − a) × (c − a)
    /// points out of the body.
    pub triangles: Vec<[usize; 3]>,
    /// The distinct nodes of the triangles, sorted.
    pub nodes: Vec<usize>,
    /// Tributary reference area of each entry of `nodes`: Σ over its
    /// triangles of area / 3.
    pub areas: Vec<f64>,
}

impl ContactSurface {
    /// The faces of `mesh` tagged `tag`, each oriented outward: the one
    /// tetrahedron that contains the face has its fourth vertex on the inner
    /// side, (b − a) × (c − a) · (x_d − x_a) < 0.
    pub fn from_tag(mesh: &TetMesh, tag: i32) -> Result<Self, SurfaceError> {
        let faces = mesh.faces_with_tag(tag);
        if faces.is_empty() {
            return Err(SurfaceError::NoFaces { tag });
        }
        let sorted = |mut face: [usize; 3]| {
            face.sort_unstable();
            face
        };
        let mut slot_of = HashMap::with_capacity(faces.len());
        for (slot, &f) in faces.iter().enumerate() {
            if slot_of.insert(sorted(mesh.faces[f]), slot).is_some() {
                return Err(SurfaceError::Duplicate {
                    tag,
                    face: f,
                    nodes: mesh.faces[f],
                });
            }
        }
        // For every tagged face: how many tetrahedra contain it, and the
        // vertex opposite it in (the last) one of them.
        let mut owners = vec![(0usize, 0usize); faces.len()];
        for tet in &mesh.tets {
            for (k, &opposite) in tet.iter().enumerate() {
                let face = [1, 2, 3].map(|j| tet[(k + j) % 4]);
                if let Some(&slot) = slot_of.get(&sorted(face)) {
                    owners[slot].0 += 1;
                    owners[slot].1 = opposite;
                }
            }
        }
        let mut triangles = Vec::with_capacity(faces.len());
        for (&f, &(tets, opposite)) in faces.iter().zip(&owners) {
            let [a, b, c] = mesh.faces[f];
            if tets != 1 {
                return Err(SurfaceError::NotOnBoundary {
                    tag,
                    face: f,
                    nodes: [a, b, c],
                    tets,
                });
            }
            let x = |n: usize| mesh.nodes[n];
            let normal = (x(b) - x(a)).cross(&(x(c) - x(a)));
            triangles.push(if normal.dot(&(x(opposite) - x(a))) > 0.0 {
                [a, c, b]
            } else {
                [a, b, c]
            });
        }
        Ok(Self::from_triangles(mesh, triangles))
    }

    /// The whole boundary of `mesh`, oriented outward (the mesh's
    /// tetrahedra must be positively oriented).
    pub fn boundary(mesh: &TetMesh) -> Self {
        let triangles = boundary_faces(&mesh.tets)
            .into_iter()
            .map(|(face, _)| face)
            .collect();
        Self::from_triangles(mesh, triangles)
    }

    /// Collects the nodes of oriented `triangles` and their tributary areas
    /// in the reference configuration.
    fn from_triangles(mesh: &TetMesh, triangles: Vec<[usize; 3]>) -> Self {
        let mut nodes: Vec<usize> = triangles.iter().flatten().copied().collect();
        nodes.sort_unstable();
        nodes.dedup();
        let mut areas = vec![0.0; nodes.len()];
        for &[a, b, c] in &triangles {
            let x = |n: usize| mesh.nodes[n];
            let third = (x(b) - x(a)).cross(&(x(c) - x(a))).norm() / 6.0;
            for v in [a, b, c] {
                let k = nodes.binary_search(&v).expect("a node of the triangles");
                areas[k] += third;
            }
        }
        ContactSurface {
            triangles,
            nodes,
            areas,
        }
    }

    /// Tributary reference area of mesh node `node`, or `None` when the node
    /// is not on this surface.
    pub fn area_of(&self, node: usize) -> Option<f64> {
        self.nodes.binary_search(&node).ok().map(|k| self.areas[k])
    }

    /// A closest-point search over the triangles in the current
    /// configuration x = X + u (`u` holds three displacement components per
    /// mesh node). Each triangle's box is enlarged by `margin` ≥ 0, so that
    /// [`SurfaceSearch::refit`] leaves alone the triangles that stay inside
    /// their enlarged boxes; the queries are exact for any margin. Building
    /// costs O(n log n) for n triangles.
    ///
    /// # Panics
    ///
    /// If `u` does not have 3 entries per mesh node or `margin` is negative.
    pub fn search(&self, mesh: &TetMesh, u: &[f64], margin: f64) -> SurfaceSearch {
        assert!(margin >= 0.0, "the search margin must be non-negative");
        let shapes = current_triangles(&self.triangles, mesh, u);
        let boxes: Vec<Aabb> = shapes.iter().map(|t| bounding_box(t, margin)).collect();
        SurfaceSearch {
            triangles: self.triangles.clone(),
            bvh: Bvh::from_leaves(BvhBuildStrategy::Binned, &boxes),
            shapes,
            margin,
        }
    }
}

/// The closest point of a contact surface to a query point.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Projection {
    /// Index into [`ContactSurface::triangles`] of the triangle it lies on.
    pub triangle: usize,
    /// Barycentric coordinates of `point` in that triangle (each in [0, 1],
    /// summing to one).
    pub barycentric: [f64; 3],
    /// The closest point of the surface, in the current configuration.
    pub point: Point3<f64>,
    /// The unsigned distance ‖x − point‖.
    pub distance: f64,
    /// (x − point) · normal: negative behind the face (the query point
    /// penetrates the body). Off the face (on an edge or a vertex) it is the
    /// component of x − point along this triangle's normal.
    pub signed_distance: f64,
    /// Unit outward normal of the triangle, current configuration.
    pub normal: Vector3<f64>,
    /// Whether `point` is interior to the triangle, not on an edge or vertex.
    pub on_face: bool,
}

/// A bounding-volume hierarchy over the current triangles of a
/// [`ContactSurface`], answering closest-point queries in O(log n).
#[derive(Debug, Clone)]
pub struct SurfaceSearch {
    /// Mesh node indices of each triangle (a copy of the surface's).
    triangles: Vec<[usize; 3]>,
    /// Current coordinates of each triangle.
    shapes: Vec<Triangle>,
    /// Enlargement of each leaf box.
    margin: f64,
    /// Hierarchy of the enlarged leaf boxes; leaf t is triangle t.
    bvh: Bvh,
}

impl SurfaceSearch {
    /// Moves the triangles to the configuration x = X + u and refits the
    /// hierarchy in O(n): a triangle whose box left its enlarged box gets a
    /// new enlarged box, and the internal boxes are recomputed from the
    /// leaves. The tree's topology is kept, so queries stay exact but slow
    /// down if the surface deforms far from where the search was built;
    /// build a new one with [`ContactSurface::search`] then.
    ///
    /// # Panics
    ///
    /// If `u` does not have 3 entries per mesh node.
    pub fn refit(&mut self, mesh: &TetMesh, u: &[f64]) {
        self.shapes = current_triangles(&self.triangles, mesh, u);
        for (t, shape) in self.shapes.iter().enumerate() {
            self.bvh
                .insert_or_update_partially(bounding_box(shape, 0.0), t as u32, self.margin);
        }
        self.bvh.refit_without_opt();
    }

    /// The closest point to `point` on the triangles that do not contain
    /// mesh node `exclude_node` (a slave node's own triangles in
    /// self-contact, or when a node is both slave and master), if it is at
    /// most `max_distance` away. Of equally distant triangles the one with
    /// the lowest index is taken. (A triangle collapsed to zero area has no
    /// normal; its `normal` and `signed_distance` are NaN.)
    pub fn closest(
        &self,
        point: Point3<f64>,
        max_distance: f64,
        exclude_node: Option<usize>,
    ) -> Option<Projection> {
        let x = to_parry(&point);
        let project = |t: u32| -> Option<(f64, TriangleHit)> {
            let t = t as usize;
            if exclude_node.is_some_and(|n| self.triangles[t].contains(&n)) {
                return None;
            }
            let (projection, location) =
                self.shapes[t].project_local_point_and_get_location(x, false);
            Some((projection.point.distance(x), (projection.point, location)))
        };
        // Nearest box first; `find_best` keeps only strictly closer
        // candidates, so the bound is nudged up to include max_distance.
        let (_, (bound, _)) = self.bvh.find_best(
            max_distance.next_up(),
            |node, _| node.aabb().distance_to_local_point(x, true),
            |t, _| project(t),
        )?;
        // `find_best` keeps the first of equally close triangles and prunes
        // boxes exactly at the best distance: rescan the boxes within reach
        // of it (with slack for the rounding of box against triangle
        // distances) for the lowest (distance, index).
        let reach = bound + 4.0 * f64::EPSILON * (bound + x.abs().max_element());
        let (triangle, distance, (hit_point, location)) = self
            .bvh
            .leaves(|node| node.aabb().distance_to_local_point(x, true) <= reach)
            .filter_map(|t| project(t).map(|(d, hit)| (t, d, hit)))
            .min_by(|a, b| a.1.total_cmp(&b.1).then(a.0.cmp(&b.0)))
            .expect("the triangle found first is within reach");
        let shape = &self.shapes[triangle as usize];
        let normal = from_parry(shape.scaled_normal()).normalize();
        let hit_point = Point3::from(from_parry(hit_point));
        Some(Projection {
            triangle: triangle as usize,
            barycentric: location
                .barycentric_coordinates()
                .expect("a 3-D triangle projection has barycentric coordinates"),
            point: hit_point,
            distance,
            signed_distance: (point - hit_point).dot(&normal),
            normal,
            on_face: matches!(location, TrianglePointLocation::OnFace(..)),
        })
    }
}

/// A narrow-phase result: the projected point and where on the triangle it lies.
type TriangleHit = (Vector, TrianglePointLocation);

/// The triangles at x = X + u, as parry shapes.
fn current_triangles(triangles: &[[usize; 3]], mesh: &TetMesh, u: &[f64]) -> Vec<Triangle> {
    assert_eq!(
        u.len(),
        3 * mesh.n_nodes(),
        "the displacement needs 3 entries per mesh node"
    );
    let x = |n: usize| {
        let p = mesh.nodes[n];
        Vector::new(p.x + u[3 * n], p.y + u[3 * n + 1], p.z + u[3 * n + 2])
    };
    triangles
        .iter()
        .map(|&[a, b, c]| Triangle::new(x(a), x(b), x(c)))
        .collect()
}

/// Axis-aligned box of a triangle, enlarged by `margin` on every side.
fn bounding_box(t: &Triangle, margin: f64) -> Aabb {
    Aabb::new(t.a.min(t.b).min(t.c), t.a.max(t.b).max(t.c)).loosened(margin)
}

fn to_parry(p: &Point3<f64>) -> Vector {
    Vector::new(p.x, p.y, p.z)
}

fn from_parry(v: Vector) -> Vector3<f64> {
    Vector3::new(v.x, v.y, v.z)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::mesh::generate::{TubeSpec, cuboid, tube};
    use approx::assert_relative_eq;
    use proptest::prelude::*;
    use proptest::test_runner::RngSeed;

    fn normal_of(mesh: &TetMesh, [a, b, c]: [usize; 3]) -> Vector3<f64> {
        let x = |n: usize| mesh.nodes[n];
        (x(b) - x(a)).cross(&(x(c) - x(a))).normalize()
    }

    fn centroid(mesh: &TetMesh, triangle: [usize; 3]) -> Point3<f64> {
        Point3::from(
            triangle
                .map(|n| mesh.nodes[n].coords)
                .iter()
                .sum::<Vector3<f64>>()
                / 3.0,
        )
    }

    /// A 2 × 1 × 0.5 box, 3 × 4 × 5 cells.
    fn box_mesh() -> TetMesh {
        cuboid([0.0; 3], [2.0, 1.0, 0.5], [3, 4, 5])
    }

    #[test]
    fn tributary_areas_sum_to_the_face_area() {
        let mesh = box_mesh();
        // Tag 6 is z = 0.5, a 2 × 1 rectangle of 3 × 4 cells.
        let top = ContactSurface::from_tag(&mesh, 6).unwrap();
        assert_eq!(top.triangles.len(), 2 * 3 * 4);
        assert_eq!(top.nodes.len(), 4 * 5);
        // Sums of 24 exact products: only rounding, 1e-12 relative.
        assert_relative_eq!(top.areas.iter().sum::<f64>(), 2.0, max_relative = 1e-12);
        // A node inside a regularly split grid touches six triangles of
        // half a cell each: its area is one cell, (2/3) × (1/4).
        let inner = mesh.nodes_where(|x| {
            (x.x - 2.0 / 3.0).abs() < 1e-12 && (x.y - 0.25).abs() < 1e-12 && x.z > 0.5 - 1e-12
        });
        assert_eq!(inner.len(), 1);
        assert_relative_eq!(
            top.area_of(inner[0]).unwrap(),
            2.0 / 12.0,
            max_relative = 1e-12
        );
        let below = mesh.nodes_where(|x| x.z < 0.5 - 1e-12)[0];
        assert_eq!(top.area_of(below), None);
        // The whole boundary: 2 (2·1 + 2·0.5 + 1·0.5) = 7.
        let all = ContactSurface::boundary(&mesh);
        assert_relative_eq!(all.areas.iter().sum::<f64>(), 7.0, max_relative = 1e-12);
        assert_eq!(all.nodes.len(), mesh.nodes_where(on_box_boundary).len());
    }

    fn on_box_boundary(x: &Point3<f64>) -> bool {
        let size = [2.0, 1.0, 0.5];
        (0..3).any(|i| x[i].abs() < 1e-12 || (x[i] - size[i]).abs() < 1e-12)
    }

    #[test]
    fn box_faces_point_outward() {
        let mesh = box_mesh();
        // Tags 1..6 are x = 0, x = lx, y = 0, ...: normal ∓ e_axis.
        for tag in 1..=6 {
            let surface = ContactSurface::from_tag(&mesh, tag).unwrap();
            let axis = (tag as usize - 1) / 2;
            let sign = if tag % 2 == 1 { -1.0 } else { 1.0 };
            for &t in &surface.triangles {
                // Unit normals of axis-aligned faces: exact up to rounding.
                assert_relative_eq!(
                    normal_of(&mesh, t),
                    sign * Vector3::ith(axis, 1.0),
                    epsilon = 1e-12
                );
            }
        }
        let centre = Point3::new(1.0, 0.5, 0.25);
        let all = ContactSurface::boundary(&mesh);
        for &t in &all.triangles {
            assert!(normal_of(&mesh, t).dot(&(centroid(&mesh, t) - centre)) > 0.0);
        }
    }

    fn tube_mesh(circumferential: usize, axial: usize) -> TetMesh {
        tube(TubeSpec {
            inner_radius: 1.0,
            outer_radius: 1.5,
            length: 2.0,
            circumferential,
            radial: 2,
            axial,
        })
    }

    #[test]
    fn tube_walls_point_out_of_the_wall() {
        let mesh = tube_mesh(16, 4);
        // Tag 1 is the inner wall r = a (outward = towards the axis), tag 2
        // the outer wall r = b (outward = away from it).
        for (tag, sign) in [(1, -1.0), (2, 1.0)] {
            let surface = ContactSurface::from_tag(&mesh, tag).unwrap();
            assert_eq!(surface.triangles.len(), 2 * 16 * 4);
            for &t in &surface.triangles {
                let c = centroid(&mesh, t);
                let radial = Vector3::new(c.x, c.y, 0.0).normalize();
                // Each chord plane's normal is radial at the chord's mid-angle,
                // within π/16 of the centroid's angle: n · e_r ≥ cos(π/16) ≈ 0.98.
                assert!(sign * normal_of(&mesh, t).dot(&radial) > 0.9);
            }
        }
    }

    #[test]
    fn from_tag_rejects_missing_and_interior_faces() {
        let mut mesh = box_mesh();
        assert_eq!(
            ContactSurface::from_tag(&mesh, 42),
            Err(SurfaceError::NoFaces { tag: 42 })
        );
        // A face with a node inside the box is shared by two tetrahedra.
        let interior = mesh
            .tets
            .iter()
            .flat_map(|t| [[t[1], t[2], t[3]], [t[0], t[2], t[3]]])
            .find(|f| !f.iter().all(|&n| on_box_boundary(&mesh.nodes[n])))
            .unwrap();
        mesh.faces.push(interior);
        mesh.face_tags.push(7);
        let face = mesh.faces.len() - 1;
        assert_eq!(
            ContactSurface::from_tag(&mesh, 7),
            Err(SurfaceError::NotOnBoundary {
                tag: 7,
                face,
                nodes: interior,
                tets: 2
            })
        );
        let first_top = mesh.faces_with_tag(6)[0];
        mesh.faces.push(mesh.faces[first_top]);
        mesh.face_tags.push(6);
        assert!(matches!(
            ContactSurface::from_tag(&mesh, 6),
            Err(SurfaceError::Duplicate { tag: 6, .. })
        ));
    }

    #[test]
    fn closest_point_below_the_bottom_face() {
        let mesh = box_mesh();
        // Tag 5 is the bottom z = 0, outward normal −e_z.
        let bottom = ContactSurface::from_tag(&mesh, 5).unwrap();
        let search = bottom.search(&mesh, &vec![0.0; 3 * mesh.n_nodes()], 0.0);
        for (target, depth) in [([0.37, 0.81], 0.3), ([1.91, 0.04], -0.02)] {
            let x = Point3::new(target[0], target[1], -depth);
            let hit = search.closest(x, 1.0, None).unwrap();
            // A plane face: the closest point is the foot of the
            // perpendicular, exact up to rounding of order 1e-16.
            assert!(hit.on_face);
            assert_relative_eq!(hit.distance, depth.abs(), epsilon = 1e-14);
            // Below the bottom is outside the box: positive; above it, inside.
            assert_relative_eq!(hit.signed_distance, depth, epsilon = 1e-14);
            assert_relative_eq!(hit.normal, -Vector3::z(), epsilon = 1e-14);
            let corners = bottom.triangles[hit.triangle].map(|n| mesh.nodes[n].coords);
            let rebuilt: Vector3<f64> = (0..3).map(|i| hit.barycentric[i] * corners[i]).sum();
            assert_relative_eq!(
                rebuilt,
                Vector3::new(target[0], target[1], 0.0),
                epsilon = 1e-14
            );
            assert_relative_eq!(hit.point, Point3::from(rebuilt), epsilon = 1e-14);
        }
        // Out of reach: the point is 0.3 away, the search radius 0.29.
        assert_eq!(
            search.closest(Point3::new(0.5, 0.5, -0.3), 0.29, None),
            None
        );
    }

    #[test]
    fn excluded_node_removes_its_triangles() {
        let mesh = box_mesh();
        let top = ContactSurface::from_tag(&mesh, 6).unwrap();
        let search = top.search(&mesh, &vec![0.0; 3 * mesh.n_nodes()], 0.0);
        // Just above an interior node of the top, a 3 × 4 grid of cells
        // dx × dy = 2/3 × 1/4 split along (i, j) → (i+1, j+1).
        let (dx, dy, lift) = (2.0 / 3.0, 0.25, 0.01);
        let node = mesh.nodes_where(|x| {
            (x.x - dx).abs() < 1e-12 && (x.y - dy).abs() < 1e-12 && x.z > 0.5 - 1e-12
        })[0];
        let x = mesh.nodes[node] + Vector3::new(0.0, 0.0, lift);
        let own = search.closest(x, 1.0, None).unwrap();
        // Six triangles tie at the node (their vertex projections are the
        // node itself, bit for bit): the lowest index wins.
        let lowest = (0..top.triangles.len())
            .find(|&t| top.triangles[t].contains(&node))
            .unwrap();
        assert_eq!(own.triangle, lowest);
        assert!(!own.on_face);
        // The closest point is the node itself, up to rounding.
        assert_relative_eq!(own.distance, lift, epsilon = 1e-14);
        let other = search.closest(x, 1.0, Some(node)).unwrap();
        assert!(!top.triangles[other.triangle].contains(&node));
        // Its six triangles gone, the nearest point is on the diagonal from
        // (−dx, 0) to (0, dy) (relative to the node) of the cell to its upper
        // left, dx dy / √(dx² + dy²) away in the plane.
        let across = dx * dy / (dx * dx + dy * dy).sqrt();
        assert!(!other.on_face && other.barycentric.contains(&0.0));
        assert_relative_eq!(
            other.distance,
            (across * across + lift * lift).sqrt(),
            epsilon = 1e-14
        );
    }

    #[test]
    fn refit_follows_a_rigid_translation() {
        let mesh = tube_mesh(16, 4);
        let inner = ContactSurface::from_tag(&mesh, 1).unwrap();
        let zero = vec![0.0; 3 * mesh.n_nodes()];
        let shift = Vector3::new(0.3, -0.2, 0.5);
        let moved: Vec<f64> = (0..mesh.n_nodes())
            .flat_map(|_| shift.iter().copied())
            .collect();
        let mut refitted = inner.search(&mesh, &zero, 0.05);
        refitted.refit(&mesh, &moved);
        let rebuilt = inner.search(&mesh, &moved, 0.05);
        let x = Point3::new(0.9, 0.1, 1.1) + shift;
        // Same triangles, same arithmetic: identical answers.
        assert_eq!(
            refitted.closest(x, 2.0, None),
            rebuilt.closest(x, 2.0, None)
        );
        assert!(rebuilt.closest(x, 2.0, None).is_some());
    }

    /// Lowest (distance, index) over all triangles, by a linear scan.
    fn brute_force(
        surface: &ContactSurface,
        mesh: &TetMesh,
        u: &[f64],
        x: Point3<f64>,
        exclude_node: Option<usize>,
    ) -> Option<(usize, f64)> {
        current_triangles(&surface.triangles, mesh, u)
            .iter()
            .enumerate()
            .filter(|(t, _)| exclude_node.is_none_or(|n| !surface.triangles[*t].contains(&n)))
            .map(|(t, shape)| {
                let p = shape.project_local_point(to_parry(&x), false).point;
                (t, p.distance(to_parry(&x)))
            })
            .min_by(|a, b| a.1.total_cmp(&b.1).then(a.0.cmp(&b.0)))
    }

    proptest! {
        #![proptest_config(ProptestConfig {
            cases: 200,
            rng_seed: RngSeed::Fixed(20_060_101),
            ..ProptestConfig::default()
        })]

        /// The hierarchy finds the same triangle and distance as a linear
        /// scan, on a wavy deformed tube, for points inside and around it.
        #[test]
        fn agrees_with_a_linear_scan(
            x in prop::array::uniform3(-2.0..2.0f64),
            z in -0.5..2.5f64,
            radius in 0.05..3.0f64,
            exclude in prop::option::of(0usize..64),
        ) {
            let mesh = tube_mesh(16, 4);
            let u: Vec<f64> = mesh
                .nodes
                .iter()
                .flat_map(|p| [0.05 * (3.0 * p.z).sin(), 0.04 * (2.0 * p.x).cos(), 0.03 * p.y])
                .collect();
            let inner = ContactSurface::from_tag(&mesh, 1).unwrap();
            let search = inner.search(&mesh, &u, 0.01);
            let point = Point3::new(x[0], x[1], z);
            let exclude_node = exclude.map(|k| inner.nodes[k]);
            let expected = brute_force(&inner, &mesh, &u, point, exclude_node)
                .filter(|&(_, d)| d <= radius);
            let found = search.closest(point, radius, exclude_node);
            // Same narrow phase on the same triangle: bit-identical distance.
            prop_assert_eq!(found.map(|p| (p.triangle, p.distance)), expected);
        }
    }
}
