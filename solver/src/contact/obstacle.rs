//! Rigid analytic obstacles: a plane (the rigid flat of Hertz's problem, a
//! support) and a circular cylinder of prescribed radius, the body lying
//! outside it (an expanding balloon or stent) or inside it (a crimping
//! tool). The cylinder's radius may move along the load path,
//! R(t) = R0 + t (R1 − R0), with t the load factor of the step.
//!
//! Each obstacle gives, at a point x, the gap g (the signed distance from
//! its surface, negative where x penetrates it), the unit normal n = ∂g/∂x
//! pointing from the obstacle towards the body, and D = ∂n/∂x, the
//! curvature term of the consistent penalty tangent:
//! - plane through p with normal n: g = (x − p)·n, D = 0;
//! - cylinder of axis a through c, radius R, with r = (I − a⊗a)(x − c),
//!   ρ = |r|: body outside, g = ρ − R, n = r/ρ; body inside, g = R − ρ,
//!   n = −r/ρ; in both D = ±(I − a⊗a − n⊗n)/ρ.
//!
//! The obstacles move only normal to themselves (the cylinder's radius),
//! so the obstacle point a body point sticks to moves along n, and a
//! tangential slip is the tangential part of the body point's own motion.

use nalgebra::{Matrix3, Point3, Unit, Vector3};

/// Which side of the cylinder wall the body occupies.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Side {
    /// The body surrounds the cylinder (a tube on a balloon).
    Outside,
    /// The body is inside the cylinder (a stent in a crimping tool).
    Inside,
}

#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Obstacle {
    Plane {
        point: Point3<f64>,
        /// Points from the obstacle into the body's half-space.
        normal: Unit<Vector3<f64>>,
    },
    Cylinder {
        centre: Point3<f64>,
        axis: Unit<Vector3<f64>>,
        /// R0 and R1 [m]: the radius at load factors 0 and 1.
        radius: [f64; 2],
        side: Side,
    },
}

/// The obstacle as seen from one point.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Proximity {
    /// g [m], negative inside the obstacle.
    pub gap: f64,
    pub normal: Vector3<f64>,
    /// D = ∂n/∂x [1/m].
    pub curvature: Matrix3<f64>,
}

impl Obstacle {
    /// The cylinder's radius at load factor t (a plane has none).
    pub fn radius_at(&self, t: f64) -> Option<f64> {
        match self {
            Obstacle::Plane { .. } => None,
            Obstacle::Cylinder { radius, .. } => Some(radius[0] + t * (radius[1] - radius[0])),
        }
    }

    /// Gap, normal and curvature at `x` with the obstacle at load factor t.
    /// `None` on the cylinder's axis, where the normal is undefined.
    pub fn proximity(&self, x: &Point3<f64>, t: f64) -> Option<Proximity> {
        match *self {
            Obstacle::Plane { point, normal } => Some(Proximity {
                gap: (x - point).dot(&normal),
                normal: normal.into_inner(),
                curvature: Matrix3::zeros(),
            }),
            Obstacle::Cylinder {
                centre, axis, side, ..
            } => {
                let radius = self.radius_at(t).expect("a cylinder has a radius");
                let d = x - centre;
                let r = d - axis.into_inner() * d.dot(&axis);
                let rho = r.norm();
                if rho == 0.0 {
                    return None;
                }
                let outward = r / rho;
                let transverse = Matrix3::identity()
                    - axis.into_inner() * axis.transpose()
                    - outward * outward.transpose();
                Some(match side {
                    Side::Outside => Proximity {
                        gap: rho - radius,
                        normal: outward,
                        curvature: transverse / rho,
                    },
                    Side::Inside => Proximity {
                        gap: radius - rho,
                        normal: -outward,
                        curvature: -transverse / rho,
                    },
                })
            }
        }
    }

    pub fn describe(&self) -> String {
        match self {
            Obstacle::Plane { point, normal } => format!(
                "rigid plane through ({:.4e}, {:.4e}, {:.4e}) m, normal ({:.3}, {:.3}, {:.3})",
                point.x, point.y, point.z, normal.x, normal.y, normal.z
            ),
            Obstacle::Cylinder { radius, side, .. } => format!(
                "rigid cylinder, radius {:.4e} → {:.4e} m, body {}",
                radius[0],
                radius[1],
                match side {
                    Side::Outside => "outside",
                    Side::Inside => "inside",
                }
            ),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;

    fn cylinder(side: Side) -> Obstacle {
        Obstacle::Cylinder {
            centre: Point3::new(0.1, -0.2, 0.3),
            axis: Unit::new_normalize(Vector3::new(0.2, 0.3, 1.0)),
            radius: [1.0, 2.0],
            side,
        }
    }

    /// n = ∂g/∂x and D = ∂n/∂x by central differences (step 1e-6 of
    /// lengths ~1: truncation ~1e-12, rounding ~1e-10).
    #[test]
    fn normal_and_curvature_are_the_derivatives_of_the_gap() {
        let plane = Obstacle::Plane {
            point: Point3::new(0.0, 0.0, 1.0),
            normal: Unit::new_normalize(Vector3::new(1.0, -1.0, 2.0)),
        };
        let x = Point3::new(1.3, 0.4, -0.6);
        for obstacle in [plane, cylinder(Side::Outside), cylinder(Side::Inside)] {
            let p = obstacle.proximity(&x, 0.5).unwrap();
            let h = 1e-6;
            for k in 0..3 {
                let mut e = Vector3::zeros();
                e[k] = h;
                let plus = obstacle.proximity(&(x + e), 0.5).unwrap();
                let minus = obstacle.proximity(&(x - e), 0.5).unwrap();
                assert_relative_eq!(
                    p.normal[k],
                    (plus.gap - minus.gap) / (2.0 * h),
                    epsilon = 1e-9
                );
                assert_relative_eq!(
                    p.curvature.column(k).into_owned(),
                    (plus.normal - minus.normal) / (2.0 * h),
                    epsilon = 1e-8
                );
            }
        }
    }

    /// A point at distance 1.7 from the axis of a cylinder of radius 1.5 at
    /// t = 0.5: gap +0.2 outside, −0.2 inside.
    #[test]
    fn the_cylinder_gap_is_the_distance_from_its_wall_at_the_load_factor() {
        let obstacle = Obstacle::Cylinder {
            centre: Point3::origin(),
            axis: Vector3::z_axis(),
            radius: [1.0, 2.0],
            side: Side::Outside,
        };
        let x = Point3::new(1.7, 0.0, 5.0);
        assert_relative_eq!(
            obstacle.proximity(&x, 0.5).unwrap().gap,
            0.2,
            epsilon = 1e-15
        );
        let inside = Obstacle::Cylinder {
            centre: Point3::origin(),
            axis: Vector3::z_axis(),
            radius: [1.0, 2.0],
            side: Side::Inside,
        };
        assert_relative_eq!(
            inside.proximity(&x, 0.5).unwrap().gap,
            -0.2,
            epsilon = 1e-15
        );
        assert!(
            obstacle
                .proximity(&Point3::new(0.0, 0.0, 1.0), 0.5)
                .is_none()
        );
    }
}
