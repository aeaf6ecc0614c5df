//! A parametric rigid surgical valve in the spirit of the position-based
//! dynamics paper's scanned Magna Ease (seed 002): a sewing ring, a stent
//! with three posts and open leaflets, as an open surface whose two free
//! edge loops lie on the annulus side (where the wall is sewn on), scalable
//! to a labelled size D (19–25 mm).
//!
//! The surface is swept around the valve axis (local +z, the main flow
//! direction) from a profile in the (r, z) half-plane shaped like a "C"
//! opening outward. With heights relative to the inflow face z0:
//!
//! 1. inflow loop (R_o, z0) inward along the sewing ring's inflow face to
//!    (R_i, z0);
//! 2. up the lumen (inner face of ring, stent and open leaflets) at r = R_i
//!    to the ring's outflow height z1, then on to the free edge z_top(θ);
//! 3. across the stent thickness to (R_i + w, z_top(θ));
//! 4. down the stent's outer face to (R_i + w, z1);
//! 5. outward along the ring's outflow face to the outflow loop (R_o, z1).
//!
//! The cross-section is the ring [R_i, R_o] × [z0, z1] joined to the stent
//! [R_i, R_i + w] × [z1, z_top(θ)], with the scalloped free edge
//! z_top(θ) = z1 + H − d·sin²(3θ/2): height H at the posts (θ = 0°, 120°,
//! 240°), H − d midway between them.

use std::f64::consts::PI;

use nalgebra::{Point3, Vector3};
use thiserror::Error;

use crate::mesh::surface::TriMesh;

/// Outer radius R_o, where the valve meets the wall, as a fraction of the
/// labelled size D: the labelled diameter itself.
pub const OUTER_RADIUS: f64 = 0.50;
/// Lumen radius R_i / D.
pub const INNER_RADIUS: f64 = 0.40;
/// Stent (and open leaflet) thickness w / D.
pub const STENT_THICKNESS: f64 = 0.05;
/// Sewing-ring height (z1 − z0) / D, the axial distance between the loops.
pub const RING_HEIGHT: f64 = 0.15;
/// Post height above the ring's outflow face, H / D.
pub const POST_HEIGHT: f64 = 0.60;
/// Scallop depth of the free edge between posts, d / D.
pub const SCALLOP_DEPTH: f64 = 0.35;

/// Resolution and size of the parametric surgical valve.
#[derive(Clone, Debug, PartialEq)]
pub struct ValveParams {
    /// Labelled diameter D [m]; all dimensions scale with it.
    pub size: f64,
    /// Vertices per loop around the axis; a multiple of 3 (three posts).
    pub around: usize,
    /// Segments across the stent thickness w; every other part of the
    /// profile is divided at the same spacing w/profile (rounded up).
    pub profile: usize,
}

impl Default for ValveParams {
    /// D = 21 mm (the paper's scanned sample), 96 vertices per loop and 2
    /// segments across the stent: profile spacing 0.025 D against a
    /// circumferential spacing of 0.026–0.033 D, roughly isotropic.
    fn default() -> ValveParams {
        ValveParams {
            size: 0.021,
            around: 96,
            profile: 2,
        }
    }
}

/// Why the valve parameters were rejected.
#[derive(Clone, Debug, Error, PartialEq)]
pub enum ValveError {
    /// The labelled size is zero, negative or not finite.
    #[error("valve parameter `size` (labelled diameter) = {size} m must be positive and finite")]
    Size { size: f64 },
    /// `around` is not a multiple of 3 or below 24.
    #[error(
        "valve parameter `around` = {around} must be a multiple of 3 (one third per post) and at least 24"
    )]
    Around { around: usize },
    /// `profile` is zero.
    #[error("valve parameter `profile` = {profile} segments across the stent must be at least 1")]
    Profile { profile: usize },
}

/// A rigid valve in its local frame: axis +z (main flow direction), origin
/// at the area-weighted centroid of `surface`.
#[derive(Clone, Debug, PartialEq)]
pub struct Valve {
    /// The open surface, normals pointing out of the valve's material into
    /// the blood. Vertex `i·around + j` is profile node i at θ = 2πj/around;
    /// its only boundary is the two loops `inflow` (i = 0) and `outflow`
    /// (the last i).
    pub surface: TriMesh,
    /// The inflow loop (upstream, ring inflow face) at radius R_o, in
    /// increasing θ.
    pub inflow: Vec<usize>,
    /// The outflow loop (ring outflow face) at radius R_o, in increasing θ.
    pub outflow: Vec<usize>,
    /// The collision body: the same vertices as `surface` (identical
    /// vertex layout) with extra triangles closing the band r = R_o between
    /// the loops; closed, consistently oriented, watertight, outward normals
    /// (topologically a torus).
    pub solid: TriMesh,
    /// Current labelled diameter D [m].
    pub size: f64,
}

impl Valve {
    /// Radius of the two loops, R_o = [`OUTER_RADIUS`]·D at the current
    /// size: where the valve meets the aortic wall.
    pub fn annulus_radius(&self) -> f64 {
        OUTER_RADIUS * self.size
    }

    /// The height of the sewing ring's mid-plane along the axis, from the
    /// origin (the centre of gravity, downstream of the ring): where the
    /// valve meets the annulus.
    pub fn ring_height(&self) -> f64 {
        let loops = self.inflow.iter().chain(&self.outflow);
        let sum: f64 = loops.map(|&i| self.surface.vertices[i].z).sum();
        sum / (self.inflow.len() + self.outflow.len()) as f64
    }
}

/// Builds the parametric surgical valve for `params`, translated so that
/// the area-weighted centroid of its open surface is the origin.
///
/// Quads of the (profile node, θ) grid are split into two triangles along a
/// diagonal alternating in a checkerboard pattern. On the scalloped posts
/// the profile keeps its node count, so triangles there shorten axially
/// down to about 0.4 of their length at the posts.
pub fn surgical_valve(params: &ValveParams) -> Result<Valve, ValveError> {
    let &ValveParams {
        size,
        around,
        profile,
    } = params;
    if !(size > 0.0 && size.is_finite()) {
        return Err(ValveError::Size { size });
    }
    if !around.is_multiple_of(3) || around < 24 {
        return Err(ValveError::Around { around });
    }
    if profile == 0 {
        return Err(ValveError::Profile { profile });
    }

    let (r_o, r_i, w) = (
        OUTER_RADIUS * size,
        INNER_RADIUS * size,
        STENT_THICKNESS * size,
    );
    let (z0, z1) = (0.0, RING_HEIGHT * size);
    let h = w / profile as f64;
    let steps = |length: f64| ((length / h) * (1.0 - 1e-12)).ceil().max(1.0) as usize;
    let counts = [
        steps(r_o - r_i),
        steps(z1 - z0),
        steps(POST_HEIGHT * size),
        profile,
        steps(POST_HEIGHT * size),
        steps(r_o - r_i - w),
    ];
    let rows = counts.iter().sum::<usize>() + 1;

    let mut vertices = vec![Point3::origin(); rows * around];
    for j in 0..around {
        let theta = 2.0 * PI * j as f64 / around as f64;
        let z_top = z1 + (POST_HEIGHT - SCALLOP_DEPTH * (1.5 * theta).sin().powi(2)) * size;
        let corners = [
            [r_o, z0],
            [r_i, z0],
            [r_i, z1],
            [r_i, z_top],
            [r_i + w, z_top],
            [r_i + w, z1],
            [r_o, z1],
        ];
        let (c, s) = (theta.cos(), theta.sin());
        let mut row = 0;
        let mut put = |[r, z]: [f64; 2]| {
            vertices[row * around + j] = Point3::new(r * c, r * s, z);
            row += 1;
        };
        put(corners[0]);
        for (part, &n) in counts.iter().enumerate() {
            let ([ra, za], [rb, zb]) = (corners[part], corners[part + 1]);
            for q in 1..=n {
                let u = q as f64 / n as f64;
                put([ra + (rb - ra) * u, za + (zb - za) * u]);
            }
        }
    }

    // Row i → i + 1 runs along the profile (∂u), j → j + 1 around (∂θ);
    // ∂u × ∂θ points out of the material for the clockwise-in-(r, z)
    // profile traversal above.
    let quad = |triangles: &mut Vec<[usize; 3]>, i: usize, inext: usize, j: usize| {
        let jn = (j + 1) % around;
        let (a, b) = (i * around + j, inext * around + j);
        let (c, d) = (inext * around + jn, i * around + jn);
        if (i + j).is_multiple_of(2) {
            triangles.push([a, b, c]);
            triangles.push([a, c, d]);
        } else {
            triangles.push([a, b, d]);
            triangles.push([b, c, d]);
        }
    };
    let mut triangles = Vec::with_capacity(2 * rows * around);
    for i in 0..rows - 1 {
        for j in 0..around {
            quad(&mut triangles, i, i + 1, j);
        }
    }
    let surface_triangles = triangles.len();
    // The band r = R_o from the outflow loop down to the inflow loop.
    for j in 0..around {
        quad(&mut triangles, rows - 1, 0, j);
    }

    let mut surface = TriMesh {
        vertices,
        triangles: triangles[..surface_triangles].to_vec(),
    };
    let centroid = area_centroid(&surface);
    for p in &mut surface.vertices {
        *p -= centroid;
    }
    let solid = TriMesh {
        vertices: surface.vertices.clone(),
        triangles,
    };
    Ok(Valve {
        surface,
        inflow: (0..around).collect(),
        outflow: ((rows - 1) * around..rows * around).collect(),
        solid,
        size,
    })
}

/// Area-weighted centroid Σ A_t x̄_t / Σ A_t of a triangle surface (the
/// centre of gravity of a thin shell of uniform areal density).
fn area_centroid(mesh: &TriMesh) -> Vector3<f64> {
    let mut moment = Vector3::zeros();
    let mut area = 0.0;
    for (t, tri) in mesh.triangles.iter().enumerate() {
        let a = mesh.scaled_normal(t).norm() / 2.0;
        let centre = tri
            .iter()
            .map(|&i| mesh.vertices[i].coords)
            .sum::<Vector3<f64>>()
            / 3.0;
        moment += centre * a;
        area += a;
    }
    moment / area
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::mesh::surface::{boundary_loops, check_closed};
    use std::collections::HashSet;

    #[test]
    fn surface_has_two_boundary_loops_on_the_annulus() {
        let params = ValveParams::default();
        let v = surgical_valve(&params).unwrap();
        let d = params.size;
        let loops = boundary_loops(&v.surface).unwrap();
        assert_eq!(loops.len(), 2);
        let sets: Vec<HashSet<usize>> = loops.iter().map(|l| l.iter().copied().collect()).collect();
        let inflow: HashSet<usize> = v.inflow.iter().copied().collect();
        let outflow: HashSet<usize> = v.outflow.iter().copied().collect();
        assert!(sets.contains(&inflow) && sets.contains(&outflow));
        for l in [&v.inflow, &v.outflow] {
            assert_eq!(l.len(), params.around);
            let z = v.surface.vertices[l[0]].z;
            let mut previous = -1.0;
            for &i in l {
                let p = v.surface.vertices[i];
                assert!((p.x.hypot(p.y) - d / 2.0).abs() < 1e-12 * d);
                assert!((p.z - z).abs() < 1e-12 * d);
                let theta = p.y.atan2(p.x).rem_euclid(2.0 * PI);
                // Increasing θ from θ = 0 (allow rounding at θ = 0).
                let theta = if theta > 2.0 * PI - 1e-9 { 0.0 } else { theta };
                assert!(theta > previous);
                previous = theta;
            }
        }
        let dz = v.surface.vertices[v.outflow[0]].z - v.surface.vertices[v.inflow[0]].z;
        assert!((dz - RING_HEIGHT * d).abs() < 1e-12 * d);
        assert!((v.annulus_radius() - d / 2.0).abs() < 1e-18);
    }

    #[test]
    fn solid_is_closed_oriented_and_has_the_swept_volume() {
        for params in [
            ValveParams::default(),
            ValveParams {
                size: 0.025,
                around: 48,
                profile: 1,
            },
        ] {
            let v = surgical_valve(&params).unwrap();
            assert_eq!(v.solid.vertices, v.surface.vertices);
            assert_eq!(
                v.solid.triangles[..v.surface.triangles.len()],
                v.surface.triangles
            );
            assert_eq!(check_closed(&v.solid), Ok(()));
            let edges = 3 * v.solid.triangles.len() / 2;
            let euler =
                v.solid.vertices.len() as i64 - edges as i64 + v.solid.triangles.len() as i64;
            assert_eq!(euler, 0, "a swept closed profile is a torus");

            // Pappus: V = ∫dθ ∫∫ r dr dz. The ring contributes
            // π(R_o² − R_i²)(z1 − z0); the stent π((R_i+w)² − R_i²)·mean
            // height, and the mean of H − d sin²(3θ/2) is H − d/2.
            let d = params.size;
            let (r_o, r_i, w) = (OUTER_RADIUS * d, INNER_RADIUS * d, STENT_THICKNESS * d);
            let exact = PI * (r_o * r_o - r_i * r_i) * RING_HEIGHT * d
                + PI * ((r_i + w).powi(2) - r_i * r_i) * (POST_HEIGHT - SCALLOP_DEPTH / 2.0) * d;
            let vol = v.solid.enclosed_volume();
            assert!(vol > 0.0);
            // Inscribed polygons lose 1 − sin(Δθ)/Δθ ≈ Δθ²/6 of the area;
            // allow twice that, Δθ²/3 (0.14 % at around = 96).
            let dtheta = 2.0 * PI / params.around as f64;
            let error = (vol / exact - 1.0).abs();
            assert!(error < dtheta * dtheta / 3.0, "{vol} vs {exact}: {error}");
        }
    }

    #[test]
    fn surface_normals_point_into_the_blood() {
        let params = ValveParams::default();
        let v = surgical_valve(&params).unwrap();
        let d = params.size;
        let (mut lumen, mut outer) = (0, 0);
        for (t, tri) in v.surface.triangles.iter().enumerate() {
            let r: Vec<f64> = tri
                .iter()
                .map(|&i| v.surface.vertices[i].x.hypot(v.surface.vertices[i].y))
                .collect();
            let centre: Vector3<f64> = tri.iter().map(|&i| v.surface.vertices[i].coords).sum();
            let radial = Vector3::new(centre.x, centre.y, 0.0).normalize();
            let n = v.surface.scaled_normal(t).normalize();
            if r.iter().all(|r| (r - INNER_RADIUS * d).abs() < 1e-9 * d) {
                assert!(n.dot(&radial) < -0.99, "lumen normal must point inward");
                lumen += 1;
            }
            if r.iter()
                .all(|r| (r - (INNER_RADIUS + STENT_THICKNESS) * d).abs() < 1e-9 * d)
            {
                assert!(
                    n.dot(&radial) > 0.99,
                    "outer stent normal must point outward"
                );
                outer += 1;
            }
        }
        assert!(lumen > 0 && outer > 0);
    }

    #[test]
    fn centre_of_gravity_is_the_origin() {
        let v = surgical_valve(&ValveParams::default()).unwrap();
        let c = area_centroid(&v.surface);
        assert!(c.norm() < 1e-12 * v.size, "{c}");
        // The posts rise above the origin, the inflow face lies below it.
        assert!(v.surface.vertices[v.inflow[0]].z < 0.0);
        let top = v
            .surface
            .vertices
            .iter()
            .map(|p| p.z)
            .fold(f64::MIN, f64::max);
        assert!(top > 0.0);
    }

    #[test]
    fn bad_parameters_are_rejected() {
        let d = ValveParams::default();
        for size in [0.0, -0.021, f64::NAN, f64::INFINITY] {
            let e = surgical_valve(&ValveParams { size, ..d.clone() }).unwrap_err();
            assert!(matches!(e, ValveError::Size { .. }));
            assert!(e.to_string().contains("`size`"));
        }
        for around in [95, 21, 0] {
            let e = surgical_valve(&ValveParams {
                around,
                ..d.clone()
            })
            .unwrap_err();
            assert_eq!(e, ValveError::Around { around });
            assert!(e.to_string().contains("multiple of 3"));
        }
        let e = surgical_valve(&ValveParams { profile: 0, ..d }).unwrap_err();
        assert_eq!(e, ValveError::Profile { profile: 0 });
    }
}
