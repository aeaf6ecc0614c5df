//! Geometric queries of the deployment over parry's bounding-volume
//! hierarchies: the closest point of the rigid valve to a wall particle
//! (the contact planes of [`super::xpbd`]) and rays cast at the wall (the
//! sewing rays and the centre-line radius).

use super::placement::Pose;
use super::xpbd::{Collider, Contact};
use crate::mesh::surface::TriMesh;
use nalgebra::{Point3, Vector3};
use parry3d_f64::math::Vector;
use parry3d_f64::query::{PointQueryWithLocation, Ray, RayCast};
use parry3d_f64::shape::{TriMesh as ParryMesh, TriMeshFlags};

/// Why a surface cannot serve as a collision body or ray target.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum QueryError {
    #[error("the {what} surface has no triangles")]
    Empty { what: &'static str },
    #[error("the {what} surface cannot be indexed for queries: {reason}")]
    Topology { what: &'static str, reason: String },
}

fn parry_mesh(
    mesh: &TriMesh,
    flags: TriMeshFlags,
    what: &'static str,
) -> Result<ParryMesh, QueryError> {
    if mesh.triangles.is_empty() {
        return Err(QueryError::Empty { what });
    }
    let vertices = mesh.vertices.iter().map(to_parry).collect();
    let indices = mesh.triangles.iter().map(|t| t.map(|i| i as u32)).collect();
    ParryMesh::with_flags(vertices, indices, flags).map_err(|e| QueryError::Topology {
        what,
        reason: format!("{e:?}"),
    })
}

/// A closed rigid surface, posed and scaled: the valve's collision body.
///
/// The surface is held in its own (valve) coordinates; a point x of the
/// world is seen at x_l = Rᵀ (x − o)/σ for the pose (R, o) and the scale σ,
/// so growing the valve changes σ without rebuilding the hierarchy. Inside
/// and outside come from the angle-weighted pseudo-normals (Bærentzen &
/// Aanæs 2005) that parry computes for an oriented mesh.
pub struct RigidSurface {
    shape: ParryMesh,
    pose: Pose,
    scale: f64,
}

impl RigidSurface {
    /// `solid` must be closed and oriented with outward normals.
    pub fn new(solid: &TriMesh, pose: Pose) -> Result<RigidSurface, QueryError> {
        Ok(RigidSurface {
            shape: parry_mesh(solid, TriMeshFlags::ORIENTED, "valve")?,
            pose,
            scale: 1.0,
        })
    }

    pub fn set_scale(&mut self, scale: f64) {
        self.scale = scale;
    }

    /// The signed distance of `x` from the surface (negative inside) and
    /// the closest point, in world coordinates, if within `reach` of it.
    pub fn signed_distance(&self, x: &Point3<f64>, reach: f64) -> Option<(f64, Point3<f64>)> {
        self.signed_distance_at(x, reach, self.scale)
    }

    /// [`Self::signed_distance`] with the body at `scale` instead of its own.
    pub fn signed_distance_at(
        &self,
        x: &Point3<f64>,
        reach: f64,
        scale: f64,
    ) -> Option<(f64, Point3<f64>)> {
        let local = self.pose.to_local(x) / scale;
        let (projection, _) = self
            .shape
            .project_local_point_and_get_location_with_max_dist(
                Vector::new(local.x, local.y, local.z),
                false,
                reach / scale,
            )?;
        let p = self.pose.to_world(&(from_parry(projection.point) * scale));
        let d = (x - p).norm();
        Some((if projection.is_inside { -d } else { d }, p))
    }
}

impl Collider for RigidSurface {
    fn contact(&self, x: &Point3<f64>, reach: f64) -> Option<Contact> {
        let (distance, point) = self.signed_distance(x, reach)?;
        let d = x - point;
        let length = d.norm();
        // On the surface itself the direction is undefined; a particle
        // exactly there already satisfies any zero-margin contact, and the
        // next substep sees it off the surface.
        if length < 1e-12 * self.scale {
            return None;
        }
        let normal = if distance < 0.0 {
            -d / length
        } else {
            d / length
        };
        Some(Contact { point, normal })
    }
}

/// A ray hit on a surface.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Hit {
    pub triangle: usize,
    /// The distance along the (unit) ray direction.
    pub distance: f64,
    pub point: Point3<f64>,
}

/// Rays cast at a surface (the aortic wall in its current shape), or at
/// the part of it near a point.
pub struct SurfaceRays {
    shape: ParryMesh,
    /// The mesh's index of each triangle held.
    triangles: Vec<usize>,
}

impl SurfaceRays {
    pub fn new(mesh: &TriMesh) -> Result<SurfaceRays, QueryError> {
        Self::of(mesh, (0..mesh.n_triangles()).collect())
    }

    /// The triangles with a vertex within `radius` of `centre`: rays that
    /// start near `centre` and end within `radius` of it see the same hits
    /// as on the whole surface, for a hierarchy that costs what they hold.
    pub fn near(
        mesh: &TriMesh,
        centre: &Point3<f64>,
        radius: f64,
    ) -> Result<SurfaceRays, QueryError> {
        let ids = (0..mesh.n_triangles())
            .filter(|&t| {
                mesh.triangles[t]
                    .iter()
                    .any(|&v| (mesh.vertices[v] - centre).norm() < radius)
            })
            .collect();
        Self::of(mesh, ids)
    }

    fn of(mesh: &TriMesh, triangles: Vec<usize>) -> Result<SurfaceRays, QueryError> {
        let part = TriMesh {
            vertices: mesh.vertices.clone(),
            triangles: triangles.iter().map(|&t| mesh.triangles[t]).collect(),
        };
        Ok(SurfaceRays {
            shape: parry_mesh(&part, TriMeshFlags::empty(), "wall")?,
            triangles,
        })
    }

    /// The first hit of the ray from `origin` along the unit `direction`
    /// within `max_distance`, either side of the triangles.
    ///
    /// A ray through a vertex or along an edge can slip between the
    /// triangles there in floating point and miss them, or hit a farther
    /// wall instead. So three rays are cast, the ray itself and two tilted
    /// by 1e-9 rad about axes across it (which moves a hit by far less
    /// than any triangle), and the nearest hit of the three is taken.
    pub fn cast(
        &self,
        origin: &Point3<f64>,
        direction: &Vector3<f64>,
        max_distance: f64,
    ) -> Option<Hit> {
        let seed = if direction.x.abs() < 0.9 {
            Vector3::x()
        } else {
            Vector3::y()
        };
        let u = direction.cross(&seed).normalize();
        let v = direction.cross(&u);
        [Vector3::zeros(), u + v, u - v]
            .iter()
            .filter_map(|tilt| {
                self.cast_once(origin, &(direction + 1e-9 * tilt).normalize(), max_distance)
            })
            .min_by(|a, b| a.distance.total_cmp(&b.distance))
    }

    fn cast_once(
        &self,
        origin: &Point3<f64>,
        direction: &Vector3<f64>,
        max_distance: f64,
    ) -> Option<Hit> {
        let ray = Ray::new(to_parry(origin), to_parry_vector(direction));
        let hit = self
            .shape
            .cast_local_ray_and_get_normal(&ray, max_distance, false)?;
        Some(Hit {
            triangle: self.triangles[hit.subshape as usize],
            distance: hit.time_of_impact,
            point: origin + direction * hit.time_of_impact,
        })
    }
}

fn to_parry(p: &Point3<f64>) -> Vector {
    Vector::new(p.x, p.y, p.z)
}

fn to_parry_vector(v: &Vector3<f64>) -> Vector {
    Vector::new(v.x, v.y, v.z)
}

fn from_parry(v: Vector) -> Point3<f64> {
    Point3::new(v.x, v.y, v.z)
}
