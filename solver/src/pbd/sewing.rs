//! Sewing the valve's two free edge loops to the wall, and joining wall
//! and valve into one CFD domain surface.
//!
//! As in the paper, a ray is cast radially outward for every loop vertex
//! v_i of the valve, along a × e_i (a the valve's axis, e_i the loop's
//! direction at v_i), from the axis at v_i's height, so it finds the wall
//! whether v_i is inside it yet or not. Both of the paper's alternatives
//! are here:
//! - [`Sewing::NearestVertex`]: v_i is tied by a zero-length distance
//!   constraint to the wall vertex nearest the hit. Several valve vertices
//!   may share one wall vertex, so the wall's topology is left as it was and
//!   the loops are embedded only after the deformation, for the domain.
//! - [`Sewing::Refinement`]: every v_i gets a wall vertex w_i of its own
//!   before the deformation: a vertex within 0.4 of an edge length of the
//!   hit is moved onto it, or else the hit edge or triangle is split there.
//!
//! The paper's refinement sometimes needed manual repair of a face or two.
//! Here the topology clean-up works in the chart of the cylinder about the
//! valve's axis (angle × radius, axial position), where the wall near the
//! ring is a planar triangulation:
//! - a wall vertex lying nearly on a loop segment is moved along the axis,
//!   off it;
//! - each loop edge (w_i, w_{i+1}) is recovered by flipping the edges that
//!   cross it. Flipping a crossing edge whose quadrilateral is convex always
//!   makes progress and ends with the segment as an edge (Sloan 1993, the
//!   edge recovery of constrained Delaunay triangulation);
//! - the band around the loops is then flipped towards the constrained
//!   Delaunay triangulation, undoing the slivers the insertions left.
//!
//! No move is made that would turn a triangle over in the chart. With both
//! loops embedded, the wall between them (the strip the sewing ring covers)
//! is cut out, the valve's surface is put in its place with w_i identified
//! with v_i, and the result is a closed, consistently oriented surface when
//! the wall was one.

use super::collision::{Hit, SurfaceRays};
use super::placement::Pose;
use crate::mesh::surface::TriMesh;
use nalgebra::{Point2, Point3, Vector3};
use std::collections::{HashMap, HashSet};

/// The paper's two ways of tying the valve to the wall.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Sewing {
    NearestVertex,
    Refinement,
}

/// Why the valve cannot be sewn to the wall.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum SewingError {
    #[error(
        "the sewing ray from vertex {vertex} of the valve's {side} loop hit no wall within {reach:.3e} m: the valve is not inside the aorta there"
    )]
    Missed {
        side: &'static str,
        vertex: usize,
        reach: f64,
    },
    #[error(
        "the {side} loop could not be embedded in the wall between its vertices {from} and {to}: {reason}"
    )]
    Embedding {
        side: &'static str,
        from: usize,
        to: usize,
        reason: String,
    },
    #[error(
        "cutting the wall between the loops reached both sides of the {side} loop: the loops do not separate the wall"
    )]
    Leak { side: &'static str },
    #[error(
        "cutting the wall between the loops reached the rim of the band around them: the loops do not enclose a strip of the wall"
    )]
    Escaped,
}

/// The two loops of the valve in the world: positions of the inflow and
/// outflow loop vertices and the valve's axis.
#[derive(Clone, Debug)]
pub struct Loops {
    pub inflow: Vec<Point3<f64>>,
    pub outflow: Vec<Point3<f64>>,
    pub axis: Vector3<f64>,
    pub origin: Point3<f64>,
}

impl Loops {
    /// The loops of `surface` (valve coordinates) under `pose`, scaled by
    /// `scale` about the valve's origin.
    pub fn posed(
        surface: &TriMesh,
        inflow: &[usize],
        outflow: &[usize],
        pose: &Pose,
        scale: f64,
    ) -> Loops {
        let place = |ids: &[usize]| {
            ids.iter()
                .map(|&i| pose.to_world(&(surface.vertices[i] * scale)))
                .collect()
        };
        Loops {
            inflow: place(inflow),
            outflow: place(outflow),
            axis: pose.axis(),
            origin: pose.origin,
        }
    }

    fn sides(&self) -> [(&'static str, &[Point3<f64>]); 2] {
        [("inflow", &self.inflow), ("outflow", &self.outflow)]
    }
}

/// The sewing rays' hits, loop by loop.
pub fn cast_rays(
    wall: &SurfaceRays,
    loops: &Loops,
    reach: f64,
) -> Result<[Vec<Hit>; 2], SewingError> {
    let mut hits = [Vec::new(), Vec::new()];
    for (side, (name, points)) in loops.sides().into_iter().enumerate() {
        let m = points.len();
        for i in 0..m {
            let along = points[(i + 1) % m] - points[(i + m - 1) % m];
            let mut direction = loops.axis.cross(&along).normalize();
            // Radially outward, whichever way the loop runs, from the axis
            // at the vertex's height: the first wall crossing outward is
            // found whether the vertex is inside the wall or not.
            let height = (points[i] - loops.origin).dot(&loops.axis);
            let start = loops.origin + height * loops.axis;
            if direction.dot(&(points[i] - start)) < 0.0 {
                direction = -direction;
            }
            let hit = wall
                .cast(&start, &direction, reach)
                .ok_or(SewingError::Missed {
                    side: name,
                    vertex: i,
                    reach,
                })?;
            hits[side].push(hit);
        }
    }
    Ok(hits)
}

/// The wall vertex nearest each hit among its triangle's corners: the
/// partners of [`Sewing::NearestVertex`].
pub fn nearest_vertices(wall: &TriMesh, hits: &[Vec<Hit>; 2]) -> [Vec<usize>; 2] {
    hits.clone().map(|side| {
        side.iter()
            .map(|h| {
                let t = wall.triangles[h.triangle];
                *t.iter()
                    .min_by(|&&a, &&b| {
                        let da = (wall.vertices[a] - h.point).norm_squared();
                        let db = (wall.vertices[b] - h.point).norm_squared();
                        da.total_cmp(&db).then(a.cmp(&b))
                    })
                    .expect("a triangle has corners")
            })
            .collect()
    })
}

/// A triangle mesh under local edits: the edits stay within a band of
/// triangles around the loops, whose directed edges are mapped.
struct Editable {
    vertices: Vec<Point3<f64>>,
    triangles: Vec<[usize; 3]>,
    /// Directed edge (a, b) → the band triangle that runs a → b.
    edges: HashMap<(usize, usize), usize>,
    /// The band: the triangles that may be split or flipped, and those
    /// the splits make.
    band: Vec<usize>,
}

impl Editable {
    fn new(mesh: &TriMesh, band: Vec<usize>) -> Editable {
        let mut e = Editable {
            vertices: mesh.vertices.clone(),
            triangles: mesh.triangles.clone(),
            edges: HashMap::with_capacity(3 * band.len()),
            band,
        };
        for k in 0..e.band.len() {
            e.link(e.band[k]);
        }
        e
    }

    fn push(&mut self, t: [usize; 3]) -> usize {
        let id = self.triangles.len();
        self.triangles.push(t);
        self.band.push(id);
        self.link(id);
        id
    }

    fn link(&mut self, id: usize) {
        let [a, b, c] = self.triangles[id];
        for e in [(a, b), (b, c), (c, a)] {
            self.edges.insert(e, id);
        }
    }

    fn unlink(&mut self, id: usize) {
        let [a, b, c] = self.triangles[id];
        for e in [(a, b), (b, c), (c, a)] {
            if self.edges.get(&e) == Some(&id) {
                self.edges.remove(&e);
            }
        }
    }

    fn set(&mut self, id: usize, t: [usize; 3]) {
        self.unlink(id);
        self.triangles[id] = t;
        self.link(id);
    }

    /// The corner of triangle `t` opposite its edge that runs a → b.
    fn opposite(&self, t: usize, a: usize, b: usize) -> usize {
        let tri = self.triangles[t];
        *tri.iter()
            .find(|&&v| v != a && v != b)
            .expect("a triangle has three corners")
    }

    /// Splits triangle `t` at `p` into three; returns the new vertex and
    /// the two new triangles.
    fn split_triangle(&mut self, t: usize, p: Point3<f64>) -> (usize, [usize; 2]) {
        let v = self.vertices.len();
        self.vertices.push(p);
        let [a, b, c] = self.triangles[t];
        self.set(t, [a, b, v]);
        let t1 = self.push([b, c, v]);
        let t2 = self.push([c, a, v]);
        (v, [t1, t2])
    }

    /// Splits the edge a–b at `p` (both its triangles in two); returns
    /// the new vertex and the new triangles.
    fn split_edge(&mut self, a: usize, b: usize, p: Point3<f64>) -> (usize, Vec<usize>) {
        let v = self.vertices.len();
        self.vertices.push(p);
        let mut created = Vec::new();
        for (i, j) in [(a, b), (b, a)] {
            if let Some(&t) = self.edges.get(&(i, j)) {
                let k = self.opposite(t, i, j);
                self.set(t, [i, v, k]);
                created.push(self.push([v, j, k]));
            }
        }
        (v, created)
    }

    /// Flips the edge a–b of triangles (a, b, c) and (b, a, d) to c–d.
    fn flip(&mut self, a: usize, b: usize) -> bool {
        let (Some(&t1), Some(&t2)) = (self.edges.get(&(a, b)), self.edges.get(&(b, a))) else {
            return false;
        };
        let c = self.opposite(t1, a, b);
        let d = self.opposite(t2, b, a);
        if c == d || self.edges.contains_key(&(c, d)) || self.edges.contains_key(&(d, c)) {
            return false;
        }
        self.unlink(t1);
        self.unlink(t2);
        self.triangles[t1] = [a, d, c];
        self.triangles[t2] = [b, c, d];
        self.link(t1);
        self.link(t2);
        true
    }

    fn has_edge(&self, a: usize, b: usize) -> bool {
        self.edges.contains_key(&(a, b)) || self.edges.contains_key(&(b, a))
    }
}

/// The chart of the cylinder about the valve's axis: (radius × angle,
/// axial position), with the angle measured from a reference so that a
/// local figure is unwrapped about it.
struct Chart {
    origin: Point3<f64>,
    axis: Vector3<f64>,
    e1: Vector3<f64>,
    e2: Vector3<f64>,
    radius: f64,
}

impl Chart {
    fn new(loops: &Loops) -> Chart {
        let axis = loops.axis.normalize();
        let seed = if axis.x.abs() < 0.9 {
            Vector3::x()
        } else {
            Vector3::y()
        };
        let e1 = (seed - axis * seed.dot(&axis)).normalize();
        let e2 = axis.cross(&e1);
        let radius = loops
            .inflow
            .iter()
            .map(|p| radial(p, &loops.origin, &axis))
            .sum::<f64>()
            / loops.inflow.len() as f64;
        Chart {
            origin: loops.origin,
            axis,
            e1,
            e2,
            radius,
        }
    }

    fn angle(&self, p: &Point3<f64>) -> f64 {
        let d = p - self.origin;
        d.dot(&self.e2).atan2(d.dot(&self.e1))
    }

    fn axial(&self, p: &Point3<f64>) -> f64 {
        (p - self.origin).dot(&self.axis)
    }

    /// The chart point of `p`, its angle unwrapped about `reference`.
    fn at(&self, p: &Point3<f64>, reference: f64) -> Point2<f64> {
        use std::f64::consts::{PI, TAU};
        let mut da = self.angle(p) - reference;
        da = (da + PI).rem_euclid(TAU) - PI;
        Point2::new(self.radius * da, self.axial(p))
    }
}

fn radial(p: &Point3<f64>, origin: &Point3<f64>, axis: &Vector3<f64>) -> f64 {
    let d = p - origin;
    (d - axis * d.dot(axis)).norm()
}

/// Twice the signed area of the chart triangle (a, b, c).
fn orient(a: Point2<f64>, b: Point2<f64>, c: Point2<f64>) -> f64 {
    (b - a).perp(&(c - a))
}

/// Do the open segments p–q and a–b cross at a single interior point?
fn crosses(p: Point2<f64>, q: Point2<f64>, a: Point2<f64>, b: Point2<f64>) -> bool {
    let (d1, d2) = (orient(p, q, a), orient(p, q, b));
    let (d3, d4) = (orient(a, b, p), orient(a, b, q));
    d1 * d2 < 0.0 && d3 * d4 < 0.0
}

/// The wall with both loops embedded as edge cycles.
pub struct Embedded {
    pub mesh: TriMesh,
    /// w_i of each loop: the wall vertex sewn to valve loop vertex i.
    pub loops: [Vec<usize>; 2],
    /// The triangles within reach of the loops, where the embedding
    /// worked and the cut stays.
    pub band: Vec<usize>,
}

/// Embeds the loops in the wall at the sewing rays' hits: each hit gets a
/// wall vertex (an existing one within `snap` of an edge length, an edge
/// split, or a triangle split), wall vertices lying within `snap` of a
/// loop segment are moved along the axis off it, and each loop segment is
/// recovered as an edge by flips.
pub fn embed(wall: &TriMesh, loops: &Loops, hits: &[Vec<Hit>; 2]) -> Result<Embedded, SewingError> {
    const SNAP: f64 = 0.4;
    let chart = Chart::new(loops);
    let h = typical_edge(wall, hits);
    let reach = hits
        .iter()
        .flatten()
        .map(|hit| (hit.point - loops.origin).norm())
        .fold(0.0, f64::max)
        + 4.0 * h;
    let band = (0..wall.n_triangles())
        .filter(|&t| {
            wall.triangles[t]
                .iter()
                .any(|&v| (wall.vertices[v] - loops.origin).norm() < reach)
        })
        .collect();
    let mut mesh = Editable::new(wall, band);
    let mut claimed: HashSet<usize> = HashSet::new();
    let mut ids = [Vec::new(), Vec::new()];
    let names = ["inflow", "outflow"];
    for side in 0..2 {
        for (i, hit) in hits[side].iter().enumerate() {
            let t = locate(&mesh, &chart, hit).ok_or_else(|| SewingError::Embedding {
                side: names[side],
                from: i,
                to: i,
                reason: "the hit point is in no triangle near the one the ray hit".into(),
            })?;
            let corners = mesh.triangles[t];
            let nearest = *corners
                .iter()
                .min_by(|&&a, &&b| {
                    (mesh.vertices[a] - hit.point)
                        .norm()
                        .total_cmp(&(mesh.vertices[b] - hit.point).norm())
                })
                .expect("three corners");
            let close = (mesh.vertices[nearest] - hit.point).norm() < SNAP * h
                && !claimed.contains(&nearest);
            let before = mesh.vertices[nearest];
            if close {
                mesh.vertices[nearest] = hit.point;
            }
            // Taking a vertex moves it onto the hit; not if that turns a
            // triangle around it over.
            let v = if close && fan_keeps_orientation(&mesh, &chart, nearest, before) {
                nearest
            } else if let Some((a, b)) = near_edge(&mesh, t, &hit.point, SNAP * h) {
                mesh.split_edge(a, b, hit.point).0
            } else {
                mesh.split_triangle(t, hit.point).0
            };
            if v != nearest {
                mesh.vertices[nearest] = before;
            }
            claimed.insert(v);
            ids[side].push(v);
        }
    }
    // Vertices close to a loop segment (not its ends) are moved off it.
    let loop_set: HashSet<usize> = ids.iter().flatten().copied().collect();
    let mut band_vertices: Vec<usize> = mesh.band.iter().flat_map(|&t| mesh.triangles[t]).collect();
    band_vertices.sort_unstable();
    band_vertices.dedup();
    for w in &ids {
        let m = w.len();
        for i in 0..m {
            let (p, q) = (mesh.vertices[w[i]], mesh.vertices[w[(i + 1) % m]]);
            let reference = chart.angle(&p);
            let (p2, q2) = (chart.at(&p, reference), chart.at(&q, reference));
            let span = (q2 - p2).norm();
            for &k in &band_vertices {
                if loop_set.contains(&k) || (mesh.vertices[k] - p).norm() > span + 2.0 * h {
                    continue;
                }
                let x = chart.at(&mesh.vertices[k], reference);
                let along = (x - p2).dot(&(q2 - p2)) / (span * span);
                if !(0.0..=1.0).contains(&along) {
                    continue;
                }
                let offset = orient(p2, q2, x) / span;
                if offset.abs() < SNAP * h {
                    let away = if offset >= 0.0 { 1.0 } else { -1.0 };
                    // The chart's second coordinate is axial; move along
                    // the axis, keeping the side it was on, unless that
                    // would turn a triangle around the vertex over.
                    let normal_axial = away * (q2 - p2).x / span;
                    let push = (SNAP * h - offset.abs()) * normal_axial.signum();
                    let before = mesh.vertices[k];
                    mesh.vertices[k] += push * chart.axis;
                    if !fan_keeps_orientation(&mesh, &chart, k, before) {
                        mesh.vertices[k] = before;
                    }
                }
            }
        }
    }
    for side in 0..2 {
        let w = ids[side].clone();
        let m = w.len();
        for i in 0..m {
            recover(&mut mesh, &chart, w[i], w[(i + 1) % m], h).map_err(|reason| {
                SewingError::Embedding {
                    side: names[side],
                    from: i,
                    to: (i + 1) % m,
                    reason,
                }
            })?;
        }
    }
    let constrained: HashSet<(usize, usize)> = ids
        .iter()
        .flat_map(|w| (0..w.len()).map(move |i| (w[i], w[(i + 1) % w.len()])))
        .map(|(a, b)| (a.min(b), a.max(b)))
        .collect();
    delaunay(&mut mesh, &chart, &constrained);
    Ok(Embedded {
        mesh: TriMesh {
            vertices: mesh.vertices,
            triangles: mesh.triangles,
        },
        loops: ids,
        band: mesh.band,
    })
}

/// The mean length of the edges of the hit triangles: the wall's local
/// mesh size at the ring.
fn typical_edge(wall: &TriMesh, hits: &[Vec<Hit>; 2]) -> f64 {
    let mut sum = 0.0;
    let mut count = 0;
    for hit in hits.iter().flatten() {
        let [a, b, c] = wall.triangles[hit.triangle].map(|i| wall.vertices[i]);
        sum += (a - b).norm() + (b - c).norm() + (c - a).norm();
        count += 3;
    }
    sum / count.max(1) as f64
}

/// The current triangle holding the hit: the hit triangle, or one of the
/// pieces it was split into (searched among the band's triangles around
/// the hit triangle's corners, then among those near the hit).
fn locate(mesh: &Editable, chart: &Chart, hit: &Hit) -> Option<usize> {
    let start = hit.triangle;
    let reference = chart.angle(&hit.point);
    let x = chart.at(&hit.point, reference);
    let contains = |t: usize| {
        let [a, b, c] = mesh.triangles[t].map(|v| chart.at(&mesh.vertices[v], reference));
        let s = orient(a, b, c).signum();
        orient(a, b, x) * s >= 0.0 && orient(b, c, x) * s >= 0.0 && orient(c, a, x) * s >= 0.0
    };
    if contains(start) {
        return Some(start);
    }
    let corners: HashSet<usize> = mesh.triangles[start].iter().copied().collect();
    // Pieces of a split triangle share its corners or the new vertices;
    // look at every triangle touching the original corners.
    let band = || mesh.band.iter().copied();
    band()
        .filter(|&t| mesh.triangles[t].iter().any(|v| corners.contains(v)))
        .find(|&t| contains(t))
        // Pieces of pieces may have lost every original corner.
        .or_else(|| {
            band().find(|&t| {
                contains(t)
                    && (centroid(mesh, t) - hit.point).norm() < 4.0 * longest_edge(mesh, start)
            })
        })
}

fn centroid(mesh: &Editable, t: usize) -> Point3<f64> {
    Point3::from(
        mesh.triangles[t]
            .iter()
            .map(|&v| mesh.vertices[v].coords)
            .sum::<Vector3<f64>>()
            / 3.0,
    )
}

/// The longest edge of triangle `t`.
fn longest_edge(mesh: &Editable, t: usize) -> f64 {
    let [a, b, c] = mesh.triangles[t].map(|v| mesh.vertices[v]);
    (a - b).norm().max((b - c).norm()).max((c - a).norm())
}

/// The edge of triangle `t` within `tolerance` of `p`, if any (its
/// nearest).
fn near_edge(mesh: &Editable, t: usize, p: &Point3<f64>, tolerance: f64) -> Option<(usize, usize)> {
    let [a, b, c] = mesh.triangles[t];
    [(a, b), (b, c), (c, a)]
        .into_iter()
        .map(|(i, j)| {
            let (x, y) = (mesh.vertices[i], mesh.vertices[j]);
            let d = y - x;
            let s = ((p - x).dot(&d) / d.norm_squared()).clamp(0.0, 1.0);
            ((p - (x + s * d)).norm(), (i, j))
        })
        .filter(|(distance, _)| *distance < tolerance)
        .min_by(|a, b| a.0.total_cmp(&b.0))
        .map(|(_, e)| e)
}

/// Does every band triangle around vertex `k` keep the orientation it had
/// in the chart with `k` at `before`?
fn fan_keeps_orientation(mesh: &Editable, chart: &Chart, k: usize, before: Point3<f64>) -> bool {
    let reference = chart.angle(&before);
    mesh.band.iter().all(|&t| {
        let tri = mesh.triangles[t];
        if !tri.contains(&k) {
            return true;
        }
        let at = |moved: bool| {
            let [a, b, c] = tri.map(|v| {
                let x = if v == k && !moved {
                    before
                } else {
                    mesh.vertices[v]
                };
                chart.at(&x, reference)
            });
            orient(a, b, c)
        };
        at(false) * at(true) > 0.0
    })
}

/// Lawson's flips towards the constrained Delaunay triangulation of the
/// band in the chart: an edge that is not a loop edge, whose quadrilateral
/// is convex and whose far corner lies inside the circumcircle of the
/// triangle across it, is flipped, sweep after sweep until none is (at
/// most 50 sweeps). It undoes the slivers that vertex insertion and edge
/// recovery leave, so the wall's triangles stay well shaped and do not
/// fold under the deformation.
fn delaunay(mesh: &mut Editable, chart: &Chart, constrained: &HashSet<(usize, usize)>) {
    for _ in 0..50 {
        let mut flipped = false;
        for k in 0..mesh.band.len() {
            let t = mesh.band[k];
            let [x, y, z] = mesh.triangles[t];
            for (a, b) in [(x, y), (y, z), (z, x)] {
                if constrained.contains(&(a.min(b), a.max(b))) {
                    continue;
                }
                let (Some(&t1), Some(&t2)) = (mesh.edges.get(&(a, b)), mesh.edges.get(&(b, a)))
                else {
                    continue;
                };
                let c = mesh.opposite(t1, a, b);
                let d = mesh.opposite(t2, b, a);
                let reference = chart.angle(&mesh.vertices[a]);
                let [a2, b2, c2, d2] = [a, b, c, d].map(|v| chart.at(&mesh.vertices[v], reference));
                let convex = orient(a2, b2, c2) * orient(a2, b2, d2) < 0.0
                    && orient(c2, d2, a2) * orient(c2, d2, b2) < 0.0;
                if convex && in_circle(a2, b2, c2, d2) && mesh.flip(a, b) {
                    flipped = true;
                    break;
                }
            }
        }
        if !flipped {
            return;
        }
    }
}

/// Is d strictly inside the circumcircle of the triangle (a, b, c)? With
/// a relative margin, so cocircular points do not flip back and forth.
fn in_circle(a: Point2<f64>, b: Point2<f64>, c: Point2<f64>, d: Point2<f64>) -> bool {
    let [u, v, w] = [a - d, b - d, c - d];
    let det = (u.x * u.x + u.y * u.y) * v.perp(&w) - (v.x * v.x + v.y * v.y) * u.perp(&w)
        + (w.x * w.x + w.y * w.y) * u.perp(&v);
    let scale = u.norm_squared().max(v.norm_squared()).max(w.norm_squared());
    det * orient(a, b, c).signum() > 1e-9 * scale * scale
}

/// Makes p–q an edge by flipping the edges that cross it in the chart.
fn recover(mesh: &mut Editable, chart: &Chart, p: usize, q: usize, h: f64) -> Result<(), String> {
    let reference = chart.angle(&mesh.vertices[p]);
    let span = (mesh.vertices[q] - mesh.vertices[p]).norm();
    // Flips rewrite two triangles in place, so the triangles near the
    // segment stay the triangles near it.
    let centre = mesh.vertices[p];
    let local: Vec<usize> = mesh
        .band
        .iter()
        .copied()
        .filter(|&t| {
            mesh.triangles[t]
                .iter()
                .any(|&v| (mesh.vertices[v] - centre).norm() <= span + 2.0 * h)
        })
        .collect();
    for _ in 0..10_000 {
        if mesh.has_edge(p, q) {
            return Ok(());
        }
        let (p2, q2) = (
            chart.at(&mesh.vertices[p], reference),
            chart.at(&mesh.vertices[q], reference),
        );
        let mut crossing = Vec::new();
        for &t in &local {
            let [x, y, z] = mesh.triangles[t];
            for (a, b) in [(x, y), (y, z), (z, x)] {
                if a < b && ![a, b].contains(&p) && ![a, b].contains(&q) {
                    let (a2, b2) = (
                        chart.at(&mesh.vertices[a], reference),
                        chart.at(&mesh.vertices[b], reference),
                    );
                    if crosses(p2, q2, a2, b2) {
                        crossing.push((a, b));
                    }
                }
            }
        }
        crossing.sort_unstable();
        crossing.dedup();
        if crossing.is_empty() {
            // A vertex lies on the segment: move it off, along the axis,
            // as far as its triangles allow.
            let on = local
                .iter()
                .flat_map(|&t| mesh.triangles[t])
                .filter(|&v| v != p && v != q)
                .map(|v| {
                    let x = chart.at(&mesh.vertices[v], reference);
                    (orient(p2, q2, x).abs() / (q2 - p2).norm(), v)
                })
                .filter(|&(_, v)| {
                    let x = chart.at(&mesh.vertices[v], reference);
                    (x - p2).dot(&(q2 - p2)) > 0.0 && (x - q2).dot(&(p2 - q2)) > 0.0
                })
                .min_by(|a, b| a.0.total_cmp(&b.0))
                .map(|(_, v)| v);
            let Some(v) = on else {
                return Err("no edge crosses the segment, yet it is not an edge".into());
            };
            let before = mesh.vertices[v];
            let moved = [0.2, -0.2, 0.1, -0.1, 0.05, -0.05, 0.02, -0.02]
                .iter()
                .any(|&d| {
                    mesh.vertices[v] = before + d * h * chart.axis;
                    fan_keeps_orientation(mesh, chart, v, before)
                });
            if !moved {
                mesh.vertices[v] = before;
                return Err(format!(
                    "wall vertex {v} lies on the segment and cannot be moved off it"
                ));
            }
            continue;
        }
        let mut flipped = false;
        for (a, b) in crossing {
            let (Some(&t1), Some(&t2)) = (mesh.edges.get(&(a, b)), mesh.edges.get(&(b, a))) else {
                continue;
            };
            let c = mesh.opposite(t1, a, b);
            let d = mesh.opposite(t2, b, a);
            let [a2, b2, c2, d2] = [a, b, c, d].map(|v| chart.at(&mesh.vertices[v], reference));
            // The quadrilateral a, d, b, c is strictly convex when c and d
            // lie on opposite sides of a–b and a and b on opposite sides of
            // c–d.
            let convex = orient(a2, b2, c2) * orient(a2, b2, d2) < 0.0
                && orient(c2, d2, a2) * orient(c2, d2, b2) < 0.0;
            if convex && mesh.flip(a, b) {
                flipped = true;
                break;
            }
        }
        if !flipped {
            return Err("no crossing edge can be flipped".into());
        }
    }
    Err("edge recovery did not finish in 10000 flips".into())
}

/// Cuts the strip between the embedded loops out of the wall and puts
/// the valve's surface (in the world, normals into the blood) in its
/// place, identifying w_i with the valve's loop vertex i and moving it
/// there. The valve's triangles are reversed, so that the joined surface,
/// like the wall, has its normals pointing out of the blood.
pub fn join(
    embedded: &Embedded,
    valve: &TriMesh,
    valve_loops: [&[usize]; 2],
    axis: &Vector3<f64>,
) -> Result<TriMesh, SewingError> {
    let mesh = &embedded.mesh;
    let names = ["inflow", "outflow"];
    let mut cut_edges: HashSet<(usize, usize)> = HashSet::new();
    for side in &embedded.loops {
        let m = side.len();
        for i in 0..m {
            let (a, b) = (side[i], side[(i + 1) % m]);
            cut_edges.insert((a.min(b), a.max(b)));
        }
    }
    let mut edge_triangles: HashMap<(usize, usize), Vec<usize>> = HashMap::new();
    for &t in &embedded.band {
        let [a, b, c] = mesh.triangles[t];
        for (i, j) in [(a, b), (b, c), (c, a)] {
            edge_triangles
                .entry((i.min(j), i.max(j)))
                .or_default()
                .push(t);
        }
    }
    // The seed: the triangle on the first inflow segment whose third
    // corner lies downstream (towards the outflow loop).
    let [w0, w1] = [embedded.loops[0][0], embedded.loops[0][1]];
    let level = (mesh.vertices[w0] - Point3::origin()).dot(axis);
    let seed = *edge_triangles[&(w0.min(w1), w0.max(w1))]
        .iter()
        .max_by(|&&s, &&t| {
            let third = |t: usize| {
                let v = mesh.triangles[t]
                    .into_iter()
                    .find(|&v| v != w0 && v != w1)
                    .expect("third corner");
                (mesh.vertices[v] - Point3::origin()).dot(axis) - level
            };
            third(s).total_cmp(&third(t))
        })
        .expect("a loop edge has triangles");
    let mut removed = vec![false; mesh.triangles.len()];
    let mut stack = vec![seed];
    removed[seed] = true;
    while let Some(t) = stack.pop() {
        let [a, b, c] = mesh.triangles[t];
        for (i, j) in [(a, b), (b, c), (c, a)] {
            let key = (i.min(j), i.max(j));
            if cut_edges.contains(&key) {
                continue;
            }
            // An edge with one band triangle is on the band's rim: the
            // fill got out between the loops.
            if edge_triangles[&key].len() < 2 {
                return Err(SewingError::Escaped);
            }
            for &n in &edge_triangles[&key] {
                if !removed[n] {
                    removed[n] = true;
                    stack.push(n);
                }
            }
        }
    }
    // Every loop edge must keep exactly one of its triangles: the strip
    // lies on one side of each loop.
    for (side, ids) in embedded.loops.iter().enumerate() {
        let m = ids.len();
        for i in 0..m {
            let (a, b) = (ids[i], ids[(i + 1) % m]);
            let gone = edge_triangles[&(a.min(b), a.max(b))]
                .iter()
                .filter(|&&t| removed[t])
                .count();
            if gone != 1 {
                return Err(SewingError::Leak { side: names[side] });
            }
        }
    }
    // Vertex numbering of the joined surface: the valve's vertices first,
    // then the wall's that remain in use and are not sewn.
    let mut map: Vec<Option<usize>> = vec![None; mesh.vertices.len()];
    for (side, ids) in embedded.loops.iter().enumerate() {
        for (i, &w) in ids.iter().enumerate() {
            map[w] = Some(valve_loops[side][i]);
        }
    }
    let mut vertices = valve.vertices.clone();
    let mut triangles: Vec<[usize; 3]> =
        valve.triangles.iter().map(|&[a, b, c]| [a, c, b]).collect();
    for (t, tri) in mesh.triangles.iter().enumerate() {
        if removed[t] {
            continue;
        }
        let mapped = tri.map(|v| {
            *map[v].get_or_insert_with(|| {
                vertices.push(mesh.vertices[v]);
                vertices.len() - 1
            })
        });
        triangles.push(mapped);
    }
    Ok(TriMesh {
        vertices,
        triangles,
    })
}
