//! Placing the valve along the centre-line, as the paper does: its axis
//! (the main flow direction) along the tangent t(s), its origin (the centre
//! of gravity) at f(s), then turned by a rotation about t, a tilt against
//! t and an offset in the normal–binormal plane; or automatically, with its
//! sewing ring at a local minimum of the centre-line radius.

use super::collision::SurfaceRays;
use crate::anatomy::centreline::{Centreline, CentrelineError};
use nalgebra::{Matrix3, Point3, Rotation3, Unit, Vector3};

/// A rigid motion: x_world = origin + R x_local.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Pose {
    pub rotation: Matrix3<f64>,
    pub origin: Point3<f64>,
}

impl Pose {
    pub fn identity() -> Pose {
        Pose {
            rotation: Matrix3::identity(),
            origin: Point3::origin(),
        }
    }

    pub fn to_world(&self, local: &Point3<f64>) -> Point3<f64> {
        self.origin + self.rotation * local.coords
    }

    /// Rᵀ (x − o), as a vector of the valve's frame.
    pub fn to_local(&self, world: &Point3<f64>) -> Point3<f64> {
        Point3::from(self.rotation.transpose() * (world - self.origin))
    }

    /// The valve's axis (local +z) in the world.
    pub fn axis(&self) -> Vector3<f64> {
        self.rotation.column(2).into()
    }
}

/// Where and how the valve sits on the centre-line.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Placement {
    /// s ∈ [0, 1], the centre-line parameter of the valve's origin.
    pub s: f64,
    /// Rotation about the tangent t(s) [rad].
    pub rotation: f64,
    /// Tilt of the valve's axis away from t(s) [rad], about the rotated
    /// normal.
    pub tilt: f64,
    /// Offset of the origin along n(s) and b(s) [m].
    pub offset: [f64; 2],
}

/// Why a placement cannot be made.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum PlacementError {
    #[error("the placement is outside the centre-line: {0}")]
    Centreline(#[from] CentrelineError),
    #[error(
        "no local minimum of the centre-line radius for s in [{from}, {to}]: the radius falls or rises throughout; give the placement's s instead"
    )]
    NoNarrowing { from: f64, to: f64 },
    #[error(
        "the centre-line at s = {s} is not inside the wall: a ray in its normal plane hit nothing"
    )]
    Outside { s: f64 },
}

impl Placement {
    /// The valve's pose: local (x, y, z) onto (n, b, t) at f(s), turned by
    /// the rotation about t, then tilted about the turned normal, and
    /// moved by the offset.
    pub fn pose(&self, centreline: &Centreline) -> Result<Pose, PlacementError> {
        let (f, frame) = centreline.at(self.s)?;
        let aligned = Matrix3::from_columns(&[frame.normal, frame.binormal, frame.tangent]);
        let t = Unit::new_normalize(frame.tangent);
        let turn = Rotation3::from_axis_angle(&t, self.rotation);
        let turned_normal = Unit::new_normalize(turn * frame.normal);
        let tilt = Rotation3::from_axis_angle(&turned_normal, self.tilt);
        let rotation = tilt.matrix() * turn.matrix() * aligned;
        let origin = f + self.offset[0] * frame.normal + self.offset[1] * frame.binormal;
        Ok(Pose { rotation, origin })
    }
}

/// The radius of the wall about the centre-line at s: the mean distance
/// from f(s) to the wall along `rays` directions spread evenly in the
/// normal plane (the mean, not the smallest, so the sinus bulges count).
pub fn radius_at(
    centreline: &Centreline,
    wall: &SurfaceRays,
    s: f64,
    rays: usize,
) -> Result<f64, PlacementError> {
    let (f, frame) = centreline.at(s)?;
    let reach = 10.0 * centreline.length();
    let mut sum = 0.0;
    for k in 0..rays {
        // Offset by an irrational fraction of a step, so the rays do not
        // run through the vertices of a regularly meshed ring.
        let phi = std::f64::consts::TAU * (k as f64 + 0.381_966) / rays as f64;
        let d = phi.cos() * frame.normal + phi.sin() * frame.binormal;
        sum += wall
            .cast(&f, &d, reach)
            .ok_or(PlacementError::Outside { s })?
            .distance;
    }
    Ok(sum / rays as f64)
}

/// The parameter s of the narrowest section within [from, to]: the local
/// minimum of [`radius_at`] over the centre-line's own points there with
/// the smallest radius (the paper's automatic positioning). A local
/// minimum is a point no wider than both neighbours; the ends of the range
/// do not count, so a radius that only grows gives an error rather than
/// the range's end.
pub fn narrowest(
    centreline: &Centreline,
    wall: &SurfaceRays,
    from: f64,
    to: f64,
) -> Result<f64, PlacementError> {
    let samples: Vec<f64> = centreline
        .parameters()
        .iter()
        .copied()
        .filter(|s| (from..=to).contains(s))
        .collect();
    let radii = samples
        .iter()
        .map(|&s| radius_at(centreline, wall, s, 16))
        .collect::<Result<Vec<_>, _>>()?;
    (1..radii.len().saturating_sub(1))
        .filter(|&i| radii[i] <= radii[i - 1] && radii[i] <= radii[i + 1])
        .min_by(|&a, &b| radii[a].total_cmp(&radii[b]))
        .map(|i| samples[i])
        .ok_or(PlacementError::NoNarrowing { from, to })
}

impl Placement {
    /// The automatic placement: the valve's sewing ring (at `ring_height`
    /// along its axis from its origin) at the narrowest section within
    /// [from, to] ([`narrowest`]), its origin moved along the centre-line
    /// accordingly; no rotation, tilt or offset.
    pub fn at_narrowest(
        centreline: &Centreline,
        wall: &SurfaceRays,
        ring_height: f64,
        [from, to]: [f64; 2],
    ) -> Result<Placement, PlacementError> {
        let s = narrowest(centreline, wall, from, to)? - ring_height / centreline.length();
        // Checked here so an origin pushed off the curve says so.
        centreline.at(s)?;
        Ok(Placement {
            s,
            rotation: 0.0,
            tilt: 0.0,
            offset: [0.0, 0.0],
        })
    }
}
