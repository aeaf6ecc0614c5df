//! A parametric aorta: a closed tube along a curved centre-line with an
//! aortic root of three sinus bulges, the sino-tubular junction (STJ), a
//! straight ascending aorta, a circular arch and a straight descending
//! outlet; radii and curvature are parameters. It stands in for a
//! patient-specific surface in the position-based dynamics study (seed
//! 002), where the wall is deformed around a rigid valve placed along the
//! centre-line.
//!
//! Geometry: the centre-line starts at the inlet of a short left-ventricular
//! outflow tract (LVOT, length `lvot_length`, narrowing from `lvot_radius`
//! to the annulus), so the annulus, at the origin, is a narrowest section
//! inside the tube where a valve can sit; heading +z, it runs straight
//! through the root (length `sinus_height`) and
//! the ascending aorta (`ascending_length`), turns through `arch_angle` on a
//! circle of radius `arch_radius` in the x–z plane (bending towards +x, so
//! that at 180° it heads −z), and ends with a straight `outlet_length`. The
//! wall point at station z (arc length from the annulus, negative in the
//! LVOT) and angle θ,
//! measured from the centre-line normal towards the binormal, is
//! f + r(z, θ)(n cos θ + b sin θ).

use std::f64::consts::PI;

use nalgebra::{Point3, Vector3};
use thiserror::Error;

use super::centreline::{Centreline, CentrelineError};
use crate::mesh::surface::TriMesh;

/// Fraction of the ascending stretch over which the radius blends from the
/// STJ radius to the ascending radius (a cosine ramp); constant after.
pub const ASCENDING_BLEND_FRACTION: f64 = 0.5;

/// Shape parameters of the parametric aorta; lengths in metres, angles in
/// radians.
#[derive(Clone, Debug, PartialEq)]
pub struct AortaParams {
    /// Radius at the inlet of the LVOT, which narrows to the annulus.
    pub lvot_radius: f64,
    /// Length of the LVOT, upstream of the annulus.
    pub lvot_length: f64,
    /// Radius at the annulus (z = 0).
    pub annulus_radius: f64,
    /// Largest radius of the three sinus bulges (reached at mid-height of
    /// the root, at θ = 0°, 120°, 240°).
    pub sinus_radius: f64,
    /// Height of the root, annulus to sino-tubular junction.
    pub sinus_height: f64,
    /// Radius at the sino-tubular junction.
    pub stj_radius: f64,
    /// Radius of the ascending aorta, arch and descending outlet.
    pub ascending_radius: f64,
    /// Length of the straight ascending stretch from the STJ to the arch.
    pub ascending_length: f64,
    /// Radius of curvature of the arch's centre-line.
    pub arch_radius: f64,
    /// Angle the arch turns through, in [0, π].
    pub arch_angle: f64,
    /// Length of the straight descending stretch after the arch.
    pub outlet_length: f64,
    /// Vertices per ring.
    pub around: usize,
    /// Target arc-length spacing of the rings.
    pub spacing: f64,
}

impl Default for AortaParams {
    /// Typical adult values: an LVOT of 15 mm narrowing from a radius of
    /// 12.5 mm to the annulus radius 11.5 mm, sinus radius 16 mm,
    /// sinus height 20 mm, STJ radius 13 mm, ascending radius 15 mm over
    /// 50 mm, arch radius of curvature 35 mm through 180°, 20 mm descending
    /// outlet, 64 vertices per ring at the circumferential annulus spacing.
    fn default() -> AortaParams {
        AortaParams {
            lvot_radius: 0.0125,
            lvot_length: 0.015,
            annulus_radius: 0.0115,
            sinus_radius: 0.016,
            sinus_height: 0.020,
            stj_radius: 0.013,
            ascending_radius: 0.015,
            ascending_length: 0.050,
            arch_radius: 0.035,
            arch_angle: PI,
            outlet_length: 0.020,
            around: 64,
            spacing: 2.0 * PI * 0.0115 / 64.0,
        }
    }
}

impl AortaParams {
    /// These parameters with `around` vertices per ring and the ring spacing
    /// set to the circumferential spacing at the annulus,
    /// 2π·annulus_radius/around, so triangles near the root are roughly
    /// isotropic. The vertex count grows as around².
    pub fn with_resolution(self, around: usize) -> AortaParams {
        AortaParams {
            spacing: 2.0 * PI * self.annulus_radius / around as f64,
            around,
            ..self
        }
    }
}

/// Why the aorta parameters were rejected.
#[derive(Clone, Debug, Error, PartialEq)]
pub enum AortaError {
    /// A length or radius is zero, negative or not finite.
    #[error("aorta parameter `{name}` = {value} m must be positive and finite")]
    NotPositive { name: &'static str, value: f64 },
    /// The arch angle is outside [0, π].
    #[error("aorta parameter `arch_angle` = {value} rad must lie in [0, π]")]
    ArchAngle { value: f64 },
    /// The sinus radius is below the annulus or STJ radius.
    #[error(
        "aorta parameter `sinus_radius` = {sinus_radius} m must be at least `{other}` = {value} m: the sinuses bulge outward"
    )]
    SinusTooSmall {
        sinus_radius: f64,
        other: &'static str,
        value: f64,
    },
    /// The arch is bent more tightly than the tube is wide.
    #[error(
        "aorta parameter `arch_radius` = {arch_radius} m must exceed `ascending_radius` = {ascending_radius} m, else the tube folds on itself on the inner side of the arch"
    )]
    ArchFolds {
        arch_radius: f64,
        ascending_radius: f64,
    },
    /// Too few vertices per ring.
    #[error("aorta parameter `around` = {around} vertices per ring must be at least 12")]
    TooFewAround { around: usize },
    /// The sampled centre-line was rejected (not expected for valid
    /// parameters).
    #[error("aorta centre-line: {0}")]
    Centreline(#[from] CentrelineError),
}

/// The generated aorta: a closed wall surface, its centre-line and the
/// vertices of its end caps.
#[derive(Clone, Debug, PartialEq)]
pub struct ParametricAorta {
    /// Closed, consistently oriented, watertight triangle surface with
    /// outward normals: the rings' quad strips plus a flat fan cap at each
    /// end. Vertex `k·around + j` is vertex j (θ = 2πj/around) of ring k;
    /// the two cap centres come last (inlet, then outlet).
    pub wall: TriMesh,
    /// The centre-line sampled at the ring stations (one point per ring).
    pub centreline: Centreline,
    /// Vertices of the inlet cap at the annulus: the first ring in θ order,
    /// then the cap centre.
    pub inlet: Vec<usize>,
    /// Vertices of the outlet cap: the last ring in θ order, then the cap
    /// centre.
    pub outlet: Vec<usize>,
}

/// Generates the parametric aorta for `params`.
///
/// Each stretch (root, ascending, arch, descending) is divided into
/// ⌈length/spacing⌉ equal arc-length steps, so rings fall exactly on the
/// STJ and the ends of the arch. Each ring has `around` vertices at
/// θ_j = 2πj/around in the centre-line frame (n, b) of its station; each
/// quad between rings is split into two triangles along a diagonal that
/// alternates in a checkerboard pattern.
///
/// The root is straight along +z, so its first centre-line normal is +x
/// (see [`Centreline::from_points`]): the sinus lobe at θ = 0 faces +x,
/// the outer side of the arch, and the binormal is +y throughout.
pub fn generate(params: &AortaParams) -> Result<ParametricAorta, AortaError> {
    validate(params)?;
    let (points, arcs) = stations(params);
    let centreline = Centreline::from_points(points)?;
    let m = params.around;
    let rings = arcs.len();

    let mut vertices = Vec::with_capacity(rings * m + 2);
    for ((centre, frame), &z) in centreline
        .points()
        .iter()
        .zip(centreline.frames())
        .zip(&arcs)
    {
        for j in 0..m {
            let theta = 2.0 * PI * j as f64 / m as f64;
            let radial = frame.normal * theta.cos() + frame.binormal * theta.sin();
            vertices.push(centre + radial * wall_radius(params, z, theta));
        }
    }
    let inlet_centre = vertices.len();
    vertices.push(centreline.points()[0]);
    let outlet_centre = vertices.len();
    vertices.push(centreline.points()[rings - 1]);

    let mut triangles = Vec::with_capacity(2 * m * rings);
    for k in 0..rings - 1 {
        for j in 0..m {
            let jn = (j + 1) % m;
            let (a, b) = (k * m + j, k * m + jn);
            let (c, d) = ((k + 1) * m + jn, (k + 1) * m + j);
            // (b − a) ≈ e_θ, (d − a) ≈ t and e_θ × t = e_r: outward.
            if (j + k).is_multiple_of(2) {
                triangles.push([a, b, d]);
                triangles.push([b, c, d]);
            } else {
                triangles.push([a, b, c]);
                triangles.push([a, c, d]);
            }
        }
    }
    let last = (rings - 1) * m;
    for j in 0..m {
        let jn = (j + 1) % m;
        triangles.push([inlet_centre, jn, j]);
        triangles.push([outlet_centre, last + j, last + jn]);
    }

    let inlet = (0..m).chain([inlet_centre]).collect();
    let outlet = (last..last + m).chain([outlet_centre]).collect();
    Ok(ParametricAorta {
        wall: TriMesh {
            vertices,
            triangles,
        },
        centreline,
        inlet,
        outlet,
    })
}

fn validate(p: &AortaParams) -> Result<(), AortaError> {
    if p.around < 12 {
        return Err(AortaError::TooFewAround { around: p.around });
    }
    for (name, value) in [
        ("lvot_radius", p.lvot_radius),
        ("lvot_length", p.lvot_length),
        ("annulus_radius", p.annulus_radius),
        ("sinus_radius", p.sinus_radius),
        ("sinus_height", p.sinus_height),
        ("stj_radius", p.stj_radius),
        ("ascending_radius", p.ascending_radius),
        ("ascending_length", p.ascending_length),
        ("arch_radius", p.arch_radius),
        ("outlet_length", p.outlet_length),
        ("spacing", p.spacing),
    ] {
        if !(value > 0.0 && value.is_finite()) {
            return Err(AortaError::NotPositive { name, value });
        }
    }
    if !(0.0..=PI).contains(&p.arch_angle) {
        return Err(AortaError::ArchAngle {
            value: p.arch_angle,
        });
    }
    for (other, value) in [
        ("annulus_radius", p.annulus_radius),
        ("stj_radius", p.stj_radius),
    ] {
        if p.sinus_radius < value {
            return Err(AortaError::SinusTooSmall {
                sinus_radius: p.sinus_radius,
                other,
                value,
            });
        }
    }
    if p.arch_radius <= p.ascending_radius {
        return Err(AortaError::ArchFolds {
            arch_radius: p.arch_radius,
            ascending_radius: p.ascending_radius,
        });
    }
    Ok(())
}

/// Number of equal steps of at most about `spacing` covering `length`.
fn steps(length: f64, spacing: f64) -> usize {
    ((length / spacing) * (1.0 - 1e-12)).ceil().max(1.0) as usize
}

/// Ring stations: centre-line points and their analytic arc length from the
/// annulus.
fn stations(p: &AortaParams) -> (Vec<Point3<f64>>, Vec<f64>) {
    let mut points = vec![Point3::new(0.0, 0.0, -p.lvot_length)];
    let mut arcs = vec![-p.lvot_length];
    let straight_end = p.sinus_height + p.ascending_length;
    for (start, end) in [
        (-p.lvot_length, 0.0),
        (0.0, p.sinus_height),
        (p.sinus_height, straight_end),
    ] {
        let n = steps(end - start, p.spacing);
        for i in 1..=n {
            let z = start + (end - start) * i as f64 / n as f64;
            points.push(Point3::new(0.0, 0.0, z));
            arcs.push(z);
        }
    }
    let arch_length = p.arch_radius * p.arch_angle;
    if arch_length > 0.0 {
        let n = steps(arch_length, p.spacing);
        for i in 1..=n {
            let alpha = p.arch_angle * i as f64 / n as f64;
            points.push(Point3::new(
                p.arch_radius * (1.0 - alpha.cos()),
                0.0,
                straight_end + p.arch_radius * alpha.sin(),
            ));
            arcs.push(straight_end + p.arch_radius * alpha);
        }
    }
    let arch_end = points[points.len() - 1];
    let direction = Vector3::new(p.arch_angle.sin(), 0.0, p.arch_angle.cos());
    let n = steps(p.outlet_length, p.spacing);
    let arc_end = straight_end + arch_length;
    for i in 1..=n {
        let l = p.outlet_length * i as f64 / n as f64;
        points.push(arch_end + direction * l);
        arcs.push(arc_end + l);
    }
    (points, arcs)
}

/// Wall radius r(z, θ) at arc length `z` from the annulus and angle `theta`.
///
/// LVOT (z < 0): a cosine ramp from r_lvot at its inlet to r_annulus.
/// Root (ζ = z/sinus_height ∈ [0, 1]):
/// r = r_base + (r_sinus − r_base)·sin²(πζ)·lobe(θ), with
/// r_base = r_annulus + (r_stj − r_annulus)·(1 − cos πζ)/2 and
/// lobe(θ) = (1 + cos 3θ)/2 (smooth, ∈ [0, 1], maxima at 0°, 120°, 240°).
/// Ascending: a cosine ramp from r_stj to r_ascending over the first
/// [`ASCENDING_BLEND_FRACTION`] of the stretch, then r_ascending.
fn wall_radius(p: &AortaParams, z: f64, theta: f64) -> f64 {
    let ramp = |u: f64| (1.0 - (PI * u.clamp(0.0, 1.0)).cos()) / 2.0;
    if z < 0.0 {
        p.annulus_radius + (p.lvot_radius - p.annulus_radius) * ramp(-z / p.lvot_length)
    } else if z <= p.sinus_height {
        let zeta = z / p.sinus_height;
        let base = p.annulus_radius + (p.stj_radius - p.annulus_radius) * ramp(zeta);
        let lobe = (1.0 + (3.0 * theta).cos()) / 2.0;
        base + (p.sinus_radius - base) * (PI * zeta).sin().powi(2) * lobe
    } else {
        let u = (z - p.sinus_height) / (ASCENDING_BLEND_FRACTION * p.ascending_length);
        p.stj_radius + (p.ascending_radius - p.stj_radius) * ramp(u)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Asserts the wall is closed, manifold and consistently oriented;
    /// returns its Euler characteristic V − E + F (E = 3F/2 when closed).
    fn assert_closed_oriented(mesh: &TriMesh) -> i64 {
        assert_eq!(crate::mesh::surface::check_closed(mesh), Ok(()));
        let f = mesh.triangles.len() as i64;
        mesh.vertices.len() as i64 - 3 * f / 2 + f
    }

    fn volume(mesh: &TriMesh) -> f64 {
        mesh.enclosed_volume()
    }

    fn uniform(radius: f64, arch_angle: f64) -> AortaParams {
        AortaParams {
            lvot_radius: radius,
            annulus_radius: radius,
            sinus_radius: radius,
            stj_radius: radius,
            ascending_radius: radius,
            arch_angle,
            ..AortaParams::default()
        }
    }

    /// Ring radius of each vertex: distance from its station's centre point.
    fn ring_radii(a: &ParametricAorta, m: usize) -> Vec<Vec<f64>> {
        a.centreline
            .points()
            .iter()
            .enumerate()
            .map(|(k, c)| {
                (0..m)
                    .map(|j| (a.wall.vertices[k * m + j] - c).norm())
                    .collect()
            })
            .collect()
    }

    #[test]
    fn wall_is_closed_and_consistently_oriented() {
        for params in [AortaParams::default(), uniform(0.012, 0.0)] {
            let a = generate(&params).unwrap();
            assert_eq!(assert_closed_oriented(&a.wall), 2, "not a sphere");
            assert!(volume(&a.wall) > 0.0, "normals point inward");
        }
    }

    #[test]
    fn uniform_tube_volume_matches_the_tube_formula() {
        let r = 0.012;
        // Straight: V = π r² L. With the arch: Pappus/Weyl tube formula,
        // V = π r² L along a centre-line of curvature radius > r.
        for angle in [0.0, PI] {
            let params = uniform(r, angle);
            let a = generate(&params).unwrap();
            let length = params.lvot_length
                + params.sinus_height
                + params.ascending_length
                + params.arch_radius * angle
                + params.outlet_length;
            let exact = PI * r * r * length;
            let v = volume(&a.wall);
            assert!(
                (v / exact - 1.0).abs() < 0.03,
                "angle {angle}: {v} vs {exact}"
            );
        }
    }

    #[test]
    fn bulged_straight_tube_volume_matches_the_radius_profile() {
        // V = ∫ dz ∫ r(z, θ)²/2 dθ for a straight axis, by quadrature.
        let params = AortaParams {
            arch_angle: 0.0,
            ..AortaParams::default()
        };
        let a = generate(&params).unwrap();
        let length = params.lvot_length
            + params.sinus_height
            + params.ascending_length
            + params.outlet_length;
        let (nz, nt) = (4000, 720);
        let mut exact = 0.0;
        for iz in 0..nz {
            let z = length * (iz as f64 + 0.5) / nz as f64 - params.lvot_length;
            for it in 0..nt {
                let theta = 2.0 * PI * it as f64 / nt as f64;
                exact += 0.5 * wall_radius(&params, z, theta).powi(2);
            }
        }
        exact *= (length / nz as f64) * (2.0 * PI / nt as f64);
        let v = volume(&a.wall);
        assert!((v / exact - 1.0).abs() < 0.03, "{v} vs {exact}");
    }

    #[test]
    fn ring_radii_match_the_parameters() {
        let params = AortaParams::default();
        let a = generate(&params).unwrap();
        let m = params.around;
        let radii = ring_radii(&a, m);
        let (_, arcs) = stations(&params);
        let annulus = arcs
            .iter()
            .position(|&z| z == 0.0)
            .expect("a ring at the annulus");
        for (k, radius) in [(0, params.lvot_radius), (annulus, params.annulus_radius)] {
            assert!(
                radii[k].iter().all(|r| (r - radius).abs() < 1e-9),
                "ring {k}"
            );
        }
        let blend_end = params.sinus_height + ASCENDING_BLEND_FRACTION * params.ascending_length;
        let mut checked = 0;
        for (k, &z) in arcs.iter().enumerate() {
            if z >= blend_end {
                checked += 1;
                for r in &radii[k] {
                    assert!((r - params.ascending_radius).abs() < 1e-9, "ring {k}");
                }
            }
            if (z - params.sinus_height).abs() < 1e-15 {
                assert!(
                    radii[k]
                        .iter()
                        .all(|r| (r - params.stj_radius).abs() < 1e-9)
                );
            }
        }
        assert!(checked > 100);
        // Rings lie in planes perpendicular to the centre-line tangent.
        for (k, f) in a.centreline.frames().iter().enumerate() {
            let c = a.centreline.points()[k];
            for j in 0..m {
                assert!((a.wall.vertices[k * m + j] - c).dot(&f.tangent).abs() < 1e-12);
            }
        }
    }

    #[test]
    fn sinus_bulges_reach_the_sinus_radius_at_the_lobes() {
        // Nearest vertex to a lobe maximum is within Δθ = π/around of it and
        // the nearest ring within Δζ = 1/(2 n_root) of mid-height; with
        // lobe ≥ 1 − (3Δθ/2)² and sin²(πζ) ≥ 1 − (πΔζ)² the radius falls
        // short of r_sinus by at most
        // (r_sinus − min(r_annulus, r_stj))·((3Δθ/2)² + (πΔζ)²).
        let params = AortaParams::default();
        let a = generate(&params).unwrap();
        let m = params.around;
        let radii = ring_radii(&a, m);
        let n_root = steps(params.sinus_height, params.spacing);
        let (_, arcs) = stations(&params);
        let dtheta = PI / m as f64;
        let dzeta = 1.0 / (2.0 * n_root as f64);
        let tol = (params.sinus_radius - params.annulus_radius.min(params.stj_radius))
            * ((1.5 * dtheta).powi(2) + (PI * dzeta).powi(2));
        for lobe in [0.0, 2.0 * PI / 3.0, 4.0 * PI / 3.0] {
            let mut max: f64 = 0.0;
            for (k, &z) in arcs.iter().enumerate() {
                if z < 0.0 {
                    continue;
                }
                if z > params.sinus_height {
                    break;
                }
                for (j, r) in radii[k].iter().enumerate() {
                    let theta = 2.0 * PI * j as f64 / m as f64;
                    let off = (theta - lobe).sin().atan2((theta - lobe).cos()).abs();
                    if off < PI / 3.0 {
                        max = max.max(*r);
                    }
                }
            }
            assert!(max <= params.sinus_radius + 1e-12, "lobe {lobe}: {max}");
            assert!(
                params.sinus_radius - max <= tol,
                "lobe {lobe}: {max} short of {} by more than {tol}",
                params.sinus_radius
            );
        }
        // Between the lobes (θ = 60°) the root keeps its base radius.
        let mid = arcs
            .iter()
            .position(|&z| (z - params.sinus_height / 2.0).abs() < 1e-12)
            .expect("a ring at mid-height");
        let r60 = radii[mid][m / 6];
        let theta = 2.0 * PI * (m / 6) as f64 / m as f64;
        assert!((r60 - wall_radius(&params, params.sinus_height / 2.0, theta)).abs() < 1e-12);
        assert!(r60 < params.sinus_radius - 0.003);
    }

    #[test]
    fn vertex_count_scales_with_resolution() {
        let count = |m: usize| {
            let params = AortaParams::default().with_resolution(m);
            assert!((params.spacing - 2.0 * PI * params.annulus_radius / m as f64).abs() < 1e-18);
            let a = generate(&params).unwrap();
            let rings = a.centreline.points().len();
            assert_eq!(a.wall.vertices.len(), rings * m + 2);
            assert_eq!(a.wall.triangles.len(), 2 * m * rings);
            assert_eq!(a.inlet.len(), m + 1);
            assert_eq!(a.outlet.len(), m + 1);
            a.wall.vertices.len()
        };
        let (n32, n64, n128) = (count(32), count(64), count(128));
        for ratio in [n64 as f64 / n32 as f64, n128 as f64 / n64 as f64] {
            assert!((3.8..4.1).contains(&ratio), "{ratio}");
        }
        assert_eq!(
            AortaParams::default().with_resolution(64),
            AortaParams::default()
        );
    }

    #[test]
    fn caps_are_flat_and_at_the_ends() {
        let params = AortaParams::default();
        let a = generate(&params).unwrap();
        let first = a.centreline.frames()[0];
        let start = a.centreline.points()[0];
        for &i in &a.inlet {
            assert!((a.wall.vertices[i] - start).dot(&first.tangent).abs() < 1e-15);
        }
        let last = a.centreline.frames().last().unwrap();
        let end = a.centreline.points().last().unwrap();
        for &i in &a.outlet {
            assert!((a.wall.vertices[i] - end).dot(&last.tangent).abs() < 1e-12);
        }
        // The arch is planar (x–z), so the rotation-minimising binormal stays +y.
        for f in a.centreline.frames() {
            assert!((f.binormal - Vector3::y()).norm() < 1e-9);
        }
        // After a 180° arch the outlet heads −z.
        assert!((last.tangent + Vector3::z()).norm() < 1e-9);
    }

    #[test]
    fn bad_parameters_are_rejected() {
        let d = AortaParams::default();
        let e = generate(&AortaParams {
            arch_radius: 0.015,
            ..d.clone()
        })
        .unwrap_err();
        assert!(matches!(e, AortaError::ArchFolds { .. }));
        assert!(e.to_string().contains("folds"));
        let e = generate(&AortaParams {
            sinus_radius: 0.012,
            ..d.clone()
        })
        .unwrap_err();
        assert!(matches!(
            e,
            AortaError::SinusTooSmall {
                other: "stj_radius",
                ..
            }
        ));
        let e = generate(&AortaParams {
            sinus_height: -1.0,
            ..d.clone()
        })
        .unwrap_err();
        assert!(matches!(
            e,
            AortaError::NotPositive {
                name: "sinus_height",
                ..
            }
        ));
        assert!(e.to_string().contains("sinus_height"));
        let e = generate(&AortaParams {
            spacing: f64::NAN,
            ..d.clone()
        })
        .unwrap_err();
        assert!(matches!(
            e,
            AortaError::NotPositive {
                name: "spacing",
                ..
            }
        ));
        let e = generate(&AortaParams {
            arch_angle: 4.0,
            ..d.clone()
        })
        .unwrap_err();
        assert!(matches!(e, AortaError::ArchAngle { .. }));
        let e = generate(&d.clone().with_resolution(11)).unwrap_err();
        assert_eq!(e, AortaError::TooFewAround { around: 11 });
        assert!(e.to_string().contains("at least 12"));
    }
}
