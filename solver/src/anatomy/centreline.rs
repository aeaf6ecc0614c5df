//! Vessel centre-lines: the curve f(s), s ∈ [0, 1], along which a valve is
//! placed, with a moving frame (tangent t, normal n, binormal b = t × n).
//!
//! The curve is the polyline through given points, parameterised by
//! normalised arc length. Its frames are rotation-minimising frames (RMF)
//! computed by the double-reflection method of Wang, Jüttler, Zheng & Liu,
//! "Computation of rotation minimizing frames", ACM Trans. Graph. 27(1),
//! 2008: the Frenet normal is undefined on straight stretches (zero
//! curvature) and flips at inflection points, while an RMF is defined
//! everywhere and does not twist about the tangent.

use nalgebra::{Point3, Vector3};
use thiserror::Error;

/// Below this sine of the turning angle between the first two segments the
/// first three points are treated as collinear (no Frenet normal).
const COLLINEAR_SINE: f64 = 1e-10;

/// Relative size below which the central difference p_{i+1} − p_{i−1} is
/// treated as vanishing (the polyline turns back on itself).
const CUSP_RELATIVE: f64 = 1e-12;

/// Why a centre-line could not be built or evaluated.
#[derive(Clone, Debug, Error, PartialEq)]
pub enum CentrelineError {
    /// Fewer than two points: no curve.
    #[error("a centre-line needs at least 2 points, got {count}")]
    TooFewPoints { count: usize },
    /// A coordinate of a point is NaN or infinite.
    #[error("centre-line point {index} is not finite: ({x}, {y}, {z}) m")]
    NonFinite {
        index: usize,
        x: f64,
        y: f64,
        z: f64,
    },
    /// Two consecutive points coincide, so the segment has no direction.
    #[error(
        "centre-line points {index} and {} coincide: consecutive points must be distinct",
        index + 1
    )]
    Coincident { index: usize },
    /// The neighbours of a point coincide (the polyline turns back on
    /// itself), so the central-difference tangent there is undefined.
    #[error(
        "centre-line turns back on itself at point {index}: its two neighbours (nearly) coincide, so the tangent there is undefined"
    )]
    Cusp { index: usize },
    /// The curve parameter is not in [0, 1].
    #[error("centre-line parameter s = {s} is outside the valid range [0, 1]")]
    Outside { s: f64 },
}

/// An orthonormal, right-handed moving frame: `binormal = tangent × normal`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Frame {
    pub tangent: Vector3<f64>,
    pub normal: Vector3<f64>,
    pub binormal: Vector3<f64>,
}

impl Frame {
    /// The frame with unit `tangent` and unit `normal` ⟂ `tangent`.
    fn new(tangent: Vector3<f64>, normal: Vector3<f64>) -> Frame {
        Frame {
            tangent,
            normal,
            binormal: tangent.cross(&normal),
        }
    }
}

/// A centre-line f(s): the polyline through its points, parameterised by
/// normalised arc length s ∈ [0, 1], with a rotation-minimising frame at
/// every point (double reflection, Wang et al. 2008).
#[derive(Clone, Debug, PartialEq)]
pub struct Centreline {
    points: Vec<Point3<f64>>,
    parameters: Vec<f64>,
    frames: Vec<Frame>,
    length: f64,
}

impl Centreline {
    /// Builds the centre-line through `points` (at least 2, finite,
    /// consecutive ones distinct).
    ///
    /// Tangents at the points are the normalised central differences
    /// p_{i+1} − p_{i−1} (one-sided at the ends). The first normal is the
    /// Frenet normal (the part of the turn e₁ − e₀ of the first two unit
    /// segment directions perpendicular to t₀) unless the first three points
    /// are collinear, else the coordinate axis of least |component| of t₀
    /// made perpendicular to t₀. Later normals follow by double reflection:
    /// reflect (n_i, t_i) in the plane bisecting p_i p_{i+1}, then reflect in
    /// the plane that maps the reflected tangent onto t_{i+1}.
    pub fn from_points(points: Vec<Point3<f64>>) -> Result<Centreline, CentrelineError> {
        let count = points.len();
        if count < 2 {
            return Err(CentrelineError::TooFewPoints { count });
        }
        if let Some((index, p)) = points
            .iter()
            .enumerate()
            .find(|(_, p)| !p.iter().all(|c| c.is_finite()))
        {
            return Err(CentrelineError::NonFinite {
                index,
                x: p.x,
                y: p.y,
                z: p.z,
            });
        }
        let segment_lengths: Vec<f64> = points.windows(2).map(|w| (w[1] - w[0]).norm()).collect();
        if let Some(index) = segment_lengths.iter().position(|&l| l == 0.0) {
            return Err(CentrelineError::Coincident { index });
        }

        let mut arc = Vec::with_capacity(count);
        arc.push(0.0);
        for l in &segment_lengths {
            arc.push(arc.last().copied().unwrap_or(0.0) + l);
        }
        let length = arc[count - 1];
        let mut parameters: Vec<f64> = arc.iter().map(|a| a / length).collect();
        parameters[count - 1] = 1.0;

        let mut tangents = Vec::with_capacity(count);
        for i in 0..count {
            let chord = if i == 0 {
                points[1] - points[0]
            } else if i == count - 1 {
                points[count - 1] - points[count - 2]
            } else {
                let chord = points[i + 1] - points[i - 1];
                let scale = segment_lengths[i - 1] + segment_lengths[i];
                if chord.norm() <= CUSP_RELATIVE * scale {
                    return Err(CentrelineError::Cusp { index: i });
                }
                chord
            };
            tangents.push(chord.normalize());
        }

        let mut frames = Vec::with_capacity(count);
        let mut normal = first_normal(&points, &tangents[0]);
        frames.push(Frame::new(tangents[0], normal));
        for i in 0..count - 1 {
            // Double reflection (Wang et al. 2008, Algorithm in §4).
            let v1 = points[i + 1] - points[i];
            let c1 = v1.dot(&v1);
            let normal_l = normal - v1 * (2.0 * v1.dot(&normal) / c1);
            let tangent_l = tangents[i] - v1 * (2.0 * v1.dot(&tangents[i]) / c1);
            let v2 = tangents[i + 1] - tangent_l;
            let c2 = v2.dot(&v2);
            // c2 ≈ 4 on a smooth curve; it vanishes only when the tangent
            // reverses, where the first reflection alone is the best guess.
            let reflected = if c2 > 1e-24 {
                normal_l - v2 * (2.0 * v2.dot(&normal_l) / c2)
            } else {
                normal_l
            };
            normal = normal_towards(&tangents[i + 1], &reflected);
            frames.push(Frame::new(tangents[i + 1], normal));
        }

        Ok(Centreline {
            points,
            parameters,
            frames,
            length,
        })
    }

    /// Total arc length of the polyline [m].
    pub fn length(&self) -> f64 {
        self.length
    }

    /// The points the polyline passes through.
    pub fn points(&self) -> &[Point3<f64>] {
        &self.points
    }

    /// The normalised arc-length parameter s of each point (0 at the first,
    /// 1 at the last, strictly increasing).
    pub fn parameters(&self) -> &[f64] {
        &self.parameters
    }

    /// The rotation-minimising frame at each point.
    pub fn frames(&self) -> &[Frame] {
        &self.frames
    }

    /// Position f(s) and frame at parameter `s` ∈ [0, 1].
    ///
    /// The position is interpolated linearly along the segment holding `s`.
    /// The frame blends the two point frames: the tangent is interpolated
    /// linearly and renormalised, the normal is interpolated linearly, made
    /// perpendicular to the tangent and normalised, and b = t × n. This is
    /// continuous in s, orthonormal, and exact at the points.
    pub fn at(&self, s: f64) -> Result<(Point3<f64>, Frame), CentrelineError> {
        if !(0.0..=1.0).contains(&s) {
            return Err(CentrelineError::Outside { s });
        }
        let last_segment = self.points.len() - 2;
        let i = self
            .parameters
            .partition_point(|&p| p <= s)
            .saturating_sub(1)
            .min(last_segment);
        let (s0, s1) = (self.parameters[i], self.parameters[i + 1]);
        let u = if s1 > s0 {
            ((s - s0) / (s1 - s0)).clamp(0.0, 1.0)
        } else {
            0.0
        };
        let (p0, p1) = (self.points[i], self.points[i + 1]);
        let (f0, f1) = (&self.frames[i], &self.frames[i + 1]);
        let position = p0 + (p1 - p0) * u;
        let tangent = f0
            .tangent
            .lerp(&f1.tangent, u)
            .try_normalize(1e-12)
            .unwrap_or_else(|| (p1 - p0).normalize());
        let normal = normal_towards(&tangent, &f0.normal.lerp(&f1.normal, u));
        Ok((position, Frame::new(tangent, normal)))
    }
}

/// The first normal: the Frenet normal when the first three points turn,
/// else a deterministic perpendicular to `tangent`.
fn first_normal(points: &[Point3<f64>], tangent: &Vector3<f64>) -> Vector3<f64> {
    if points.len() >= 3 {
        let e0 = (points[1] - points[0]).normalize();
        let e1 = (points[2] - points[1]).normalize();
        if e0.cross(&e1).norm() > COLLINEAR_SINE {
            return normal_towards(tangent, &(e1 - e0));
        }
    }
    perpendicular_to(tangent)
}

/// `v` made perpendicular to the unit vector `tangent` and normalised, or
/// [`perpendicular_to`] where `v` is (nearly) parallel to it.
fn normal_towards(tangent: &Vector3<f64>, v: &Vector3<f64>) -> Vector3<f64> {
    (v - tangent * tangent.dot(v))
        .try_normalize(1e-12)
        .unwrap_or_else(|| perpendicular_to(tangent))
}

/// A unit vector perpendicular to the unit vector `t`: the coordinate axis
/// of least |component| of `t` (the first on ties) with its `t` part removed.
fn perpendicular_to(t: &Vector3<f64>) -> Vector3<f64> {
    let mut axis = 0;
    for k in 1..3 {
        if t[k].abs() < t[axis].abs() {
            axis = k;
        }
    }
    let e = Vector3::ith(axis, 1.0);
    (e - t * t[axis]).normalize()
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f64::consts::PI;

    fn assert_orthonormal(f: &Frame, tol: f64) {
        assert!((f.tangent.norm() - 1.0).abs() < tol);
        assert!((f.normal.norm() - 1.0).abs() < tol);
        assert!((f.binormal.norm() - 1.0).abs() < tol);
        assert!(f.tangent.dot(&f.normal).abs() < tol);
        assert!(f.tangent.dot(&f.binormal).abs() < tol);
        assert!(f.normal.dot(&f.binormal).abs() < tol);
        assert!((f.tangent.cross(&f.normal) - f.binormal).norm() < tol);
    }

    #[test]
    fn straight_line_has_constant_frames() {
        let d = Vector3::new(1.0, 2.0, 3.0).normalize();
        let steps = [0.0, 0.001, 0.0025, 0.004, 0.01, 0.011];
        let points: Vec<_> = steps.iter().map(|&a| Point3::origin() + d * a).collect();
        let c = Centreline::from_points(points).unwrap();
        assert!((c.length() - 0.011).abs() < 1e-15);
        assert_eq!(c.parameters()[0], 0.0);
        assert_eq!(*c.parameters().last().unwrap(), 1.0);
        assert!(c.parameters().windows(2).all(|w| w[1] > w[0]));
        let f0 = c.frames()[0];
        // Least |component| of d is x: n ∝ e_x − d_x d.
        let expected = (Vector3::x() - d * d.x).normalize();
        assert!((f0.normal - expected).norm() < 1e-14);
        for f in c.frames() {
            assert_orthonormal(f, 1e-14);
            assert!((f.tangent - d).norm() < 1e-14);
            assert!((f.normal - f0.normal).norm() < 1e-14);
            assert!((f.binormal - f0.binormal).norm() < 1e-14);
        }
    }

    #[test]
    fn circle_arc_keeps_binormal_on_the_plane_normal() {
        let (radius, n) = (0.03, 2001);
        let sweep = 1.5 * PI;
        let points: Vec<_> = (0..n)
            .map(|i| {
                let phi = sweep * i as f64 / (n - 1) as f64;
                Point3::new(radius * phi.cos(), radius * phi.sin(), 0.0)
            })
            .collect();
        let c = Centreline::from_points(points).unwrap();
        let h = sweep / (n - 1) as f64;
        for (i, (f, p)) in c.frames().iter().zip(c.points()).enumerate() {
            assert_orthonormal(f, 1e-12);
            assert!((f.binormal - Vector3::z()).norm() < 1e-9, "point {i}");
            let phi = sweep * i as f64 / (n - 1) as f64;
            let analytic = Vector3::new(-phi.sin(), phi.cos(), 0.0);
            // Central differences are exact on a uniformly sampled circle;
            // the one-sided end tangents are off by half a step.
            let tol = if i == 0 || i == n - 1 { h } else { 1e-12 };
            assert!((f.tangent - analytic).norm() < tol, "point {i}");
            // The normal stays the in-plane inward normal (Frenet start).
            let inward = -(p - Point3::origin()) / radius;
            let tol = if i == 0 || i == n - 1 { h } else { 1e-9 };
            assert!((f.normal - inward).norm() < tol, "point {i}");
        }
        let expected_length = 2.0 * (n - 1) as f64 * radius * (h / 2.0).sin();
        assert!((c.length() / expected_length - 1.0).abs() < 1e-12);
    }

    #[test]
    fn helix_frame_does_not_twist_about_the_tangent() {
        // f(φ) = (a cos φ, a sin φ, c φ): curvature a/(a²+c²), torsion
        // τ = c/(a²+c²). An RMF normal U = cos ψ N + sin ψ B in the Frenet
        // frame (N, B) satisfies U' ∥ T, i.e. ψ' = −τ per unit arc length.
        let (a, c, n) = (0.02, 0.01, 4001);
        let sweep = 4.0 * PI;
        let points: Vec<_> = (0..n)
            .map(|i| {
                let phi = sweep * i as f64 / (n - 1) as f64;
                Point3::new(a * phi.cos(), a * phi.sin(), c * phi)
            })
            .collect();
        let line = Centreline::from_points(points).unwrap();
        let speed = (a * a + c * c).sqrt();
        let torsion = c / (a * a + c * c);
        let mut psi0 = 0.0;
        let mut previous = 0.0;
        let mut max_error: f64 = 0.0;
        for (i, f) in line.frames().iter().enumerate() {
            assert_orthonormal(f, 1e-12);
            let phi = sweep * i as f64 / (n - 1) as f64;
            let frenet_n = Vector3::new(-phi.cos(), -phi.sin(), 0.0);
            let frenet_b = Vector3::new(c * phi.sin(), -c * phi.cos(), a) / speed;
            let mut psi = f.normal.dot(&frenet_b).atan2(f.normal.dot(&frenet_n));
            if i == 0 {
                psi0 = psi;
            } else {
                while psi - previous > PI {
                    psi -= 2.0 * PI;
                }
                while psi - previous < -PI {
                    psi += 2.0 * PI;
                }
            }
            previous = psi;
            let expected = psi0 - torsion * speed * phi;
            max_error = max_error.max((psi - expected).abs());
        }
        // Total twist of the Frenet frame here is τ·L ≈ 5.6 rad.
        assert!(torsion * speed * sweep > 5.0);
        assert!(max_error < 1e-4, "RMF deviates by {max_error} rad");
    }

    #[test]
    fn at_interpolates_and_rejects_outside() {
        let points = vec![
            Point3::new(0.0, 0.0, 0.0),
            Point3::new(0.0, 0.0, 0.01),
            Point3::new(0.005, 0.0, 0.018),
            Point3::new(0.012, 0.0, 0.02),
        ];
        let c = Centreline::from_points(points.clone()).unwrap();
        let (p0, f0) = c.at(0.0).unwrap();
        assert!((p0 - points[0]).norm() < 1e-15);
        assert!((f0.tangent - c.frames()[0].tangent).norm() < 1e-14);
        assert!((f0.normal - c.frames()[0].normal).norm() < 1e-14);
        let (p1, f1) = c.at(1.0).unwrap();
        assert!((p1 - points[3]).norm() < 1e-15);
        assert!((f1.normal - c.frames()[3].normal).norm() < 1e-14);
        let s1 = c.parameters()[1];
        let (pm, _) = c.at(s1 / 2.0).unwrap();
        assert!((pm - Point3::new(0.0, 0.0, 0.005)).norm() < 1e-15);
        let mut last = f0;
        for k in 0..=1000 {
            let (_, f) = c.at(k as f64 / 1000.0).unwrap();
            assert_orthonormal(&f, 1e-12);
            assert!((f.normal - last.normal).norm() < 0.05);
            last = f;
        }
        for s in [-1e-12, 1.0 + 1e-12, f64::NAN, f64::INFINITY] {
            let e = c.at(s).unwrap_err();
            assert!(matches!(e, CentrelineError::Outside { .. }));
            assert!(e.to_string().contains("[0, 1]"));
        }
    }

    #[test]
    fn bad_points_are_rejected_by_index() {
        let p = |z: f64| Point3::new(0.0, 0.0, z);
        assert_eq!(
            Centreline::from_points(vec![p(0.0)]),
            Err(CentrelineError::TooFewPoints { count: 1 })
        );
        let e = Centreline::from_points(vec![p(0.0), p(1.0), p(1.0)]).unwrap_err();
        assert_eq!(e, CentrelineError::Coincident { index: 1 });
        assert!(e.to_string().contains("points 1 and 2"));
        let e = Centreline::from_points(vec![p(0.0), p(f64::NAN)]).unwrap_err();
        assert!(matches!(e, CentrelineError::NonFinite { index: 1, .. }));
        let e = Centreline::from_points(vec![p(0.0), p(1.0), p(0.0)]).unwrap_err();
        assert_eq!(e, CentrelineError::Cusp { index: 1 });
        assert!(e.to_string().contains("point 1"));
    }
}
