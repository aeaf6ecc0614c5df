//! One valve-in-aorta domain, from placement to the joined CFD surface:
//! the paper's procedure.
//!
//! 1. Pose the valve on the centre-line ([`Placement`]).
//! 2. Cast the sewing rays from its loops at the wall and, for
//!    [`Sewing::Refinement`], embed the loops in the wall.
//! 3. Free the wall within a sphere of radius `region` about the valve's
//!    origin (the paper's bounding box; the rest, and any vertex the caller
//!    fixes, stays put) and give it distance, bending and area constraints.
//! 4. Shrink the valve until it fits inside the wall, then grow it back to
//!    its labelled size over `growth_steps` XPBD steps while the contacts
//!    push the wall out and the sewing constraints pull the wall onto its
//!    loops; then let the wall settle.
//! 5. Join wall and valve into one surface ([`sewing::join`]).

use super::collision::{QueryError, RigidSurface, SurfaceRays};
use super::placement::{Placement, PlacementError, Pose};
use super::sewing::{self, Embedded, Loops, Sewing, SewingError};
use super::valve::Valve;
use super::xpbd::{
    self, Attachment, Compliance, Constraints, Particles, PbdError, Settings, Workspace,
};
use crate::anatomy::centreline::Centreline;
use crate::mesh::surface::{TopologyError, TriMesh, check_closed, self_intersections};
use nalgebra::{Point3, Vector3};

/// How a deployment runs.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DeploySettings {
    pub sewing: Sewing,
    /// Radius of the simulated region about the valve's origin [m].
    pub region: f64,
    /// The smallest fraction of its size the valve may start from: a valve
    /// that fits only when shrunk further is too large for this aorta.
    pub smallest_start: f64,
    pub growth_steps: usize,
    /// The most steps of settling after the growth.
    pub settle_steps: usize,
    /// Settled when no particle moves more than this fraction of the mean
    /// edge length in a step.
    pub tolerance: f64,
    pub xpbd: Settings,
    pub compliance: Compliance,
    /// Wall density [kg/m³] and thickness [m], for the lumped masses.
    pub density: f64,
    pub thickness: f64,
    /// A uniform pressure on the wall [Pa], positive outward.
    pub pressure: f64,
}

impl Default for DeploySettings {
    /// The settings of the `pbd` cases: refinement sewing; a simplified
    /// wall of E t = 2000 N/m and D = 1.3 mN m (a 2 mm wall of E ≈ 1 MPa),
    /// 1060 kg/m³; a region of 25 mm; 20 growth steps and up to 40
    /// settling steps of 1 ms, one substep of two passes; a 0.05 mm margin.
    /// The area compliance is that of a triangle of 1 mm² at E t.
    fn default() -> DeploySettings {
        DeploySettings {
            sewing: Sewing::Refinement,
            region: 0.025,
            smallest_start: 0.6,
            growth_steps: 20,
            settle_steps: 40,
            tolerance: 1e-3,
            xpbd: Settings {
                time_step: 1e-3,
                substeps: 1,
                iterations: 2,
                damping: 0.1,
                margin: 5e-5,
            },
            compliance: Compliance {
                distance: 1.0 / 2000.0,
                bending: 1.0 / 1.3e-3,
                area: 1e-6 / 2000.0,
                attachment: 0.0,
            },
            density: 1060.0,
            thickness: 0.002,
            pressure: 0.0,
        }
    }
}

/// Why a deployment failed.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum DeployError {
    #[error(transparent)]
    Placement(#[from] PlacementError),
    #[error(transparent)]
    Query(#[from] QueryError),
    #[error(transparent)]
    Sewing(#[from] SewingError),
    #[error(transparent)]
    Xpbd(#[from] PbdError),
    #[error(
        "the {size_mm:.1} mm valve fits inside the wall only when shrunk to {fits:.3} of its size, below the smallest start {smallest} allowed: it is too large for the aorta here"
    )]
    TooLarge {
        size_mm: f64,
        fits: f64,
        smallest: f64,
    },
    #[error(
        "triangle {triangle} of the wall, outside the strip the sewing ring covers, turned inside out during the deployment"
    )]
    Inverted { triangle: usize },
}

/// A deployed valve and its domain.
#[derive(Clone, Debug)]
pub struct Deployed {
    /// The wall before the deformation, with the loops embedded when the
    /// sewing refined it (same numbering as `wall`).
    pub rest: TriMesh,
    /// The deformed wall.
    pub wall: TriMesh,
    /// The valve's surface in the world.
    pub valve: TriMesh,
    /// The joined CFD domain surface.
    pub domain: TriMesh,
    /// The wall vertices sewn to each loop's vertices.
    pub sewn: [Vec<usize>; 2],
    pub pose: Pose,
    /// The fraction of its size the valve started from.
    pub start_scale: f64,
    pub steps: usize,
    /// The number of free wall particles.
    pub free: usize,
    /// The largest distance between a loop vertex and the wall vertex sewn
    /// to it, before the join closes it [m].
    pub sewing_gap: f64,
    /// The largest motion of a particle in the last settling step, over
    /// the wall's mean edge length: how still the wall was at the end.
    pub residual: f64,
    /// Whether each wall triangle lies (at rest) in the strip between the
    /// valve's two loops, which the domain leaves out.
    pub strip: Vec<bool>,
}

impl Deployed {
    /// |x − X| of each wall vertex [m].
    pub fn displacement(&self) -> Vec<f64> {
        self.wall
            .vertices
            .iter()
            .zip(&self.rest.vertices)
            .map(|(x, x0)| (x - x0).norm())
            .collect()
    }

    /// The largest |l/L − 1| over the edges of the wall that the domain
    /// keeps (the strip under the sewing ring is cut away).
    pub fn largest_strain(&self) -> f64 {
        let mut largest: f64 = 0.0;
        for (&[a, b, c], _) in self
            .rest
            .triangles
            .iter()
            .zip(&self.strip)
            .filter(|(_, s)| !**s)
        {
            for (i, j) in [(a, b), (b, c), (c, a)] {
                let rest = (self.rest.vertices[i] - self.rest.vertices[j]).norm();
                let now = (self.wall.vertices[i] - self.wall.vertices[j]).norm();
                largest = largest.max((now / rest - 1.0).abs());
            }
        }
        largest
    }
}

/// Deploys `valve` in `wall` (closed, outward normals) at `placement`;
/// the vertices in `fixed` never move.
pub fn deploy(
    wall: &TriMesh,
    fixed: &[usize],
    centreline: &Centreline,
    valve: &Valve,
    placement: &Placement,
    settings: &DeploySettings,
) -> Result<Deployed, DeployError> {
    let pose = placement.pose(centreline)?;
    let reach = 2.0 * valve.size;
    let loops = Loops::posed(&valve.surface, &valve.inflow, &valve.outflow, &pose, 1.0);
    let near = |mesh: &TriMesh| {
        let radius = settings.region.max(reach);
        SurfaceRays::near(mesh, &pose.origin, radius)
    };
    let hits = sewing::cast_rays(&near(wall)?, &loops, reach)?;
    let (rest, sewn, band) = match settings.sewing {
        Sewing::Refinement => {
            let e = sewing::embed(wall, &loops, &hits)?;
            (e.mesh, e.loops, e.band)
        }
        Sewing::NearestVertex => (
            wall.clone(),
            sewing::nearest_vertices(wall, &hits),
            Vec::new(),
        ),
    };

    let n = rest.n_vertices();
    let mut free = vec![false; n];
    for (k, x) in rest.vertices.iter().enumerate() {
        free[k] = (x - pose.origin).norm() < settings.region;
    }
    for &k in fixed {
        if k < n {
            free[k] = false;
        }
    }
    // The simulated part: the triangles with a free vertex and their
    // vertices, numbered locally, so a step costs what the region holds.
    let region: Vec<usize> = (0..rest.n_triangles())
        .filter(|&t| rest.triangles[t].iter().any(|&v| free[v]))
        .collect();
    let mut local = vec![usize::MAX; n];
    let mut global = Vec::new();
    for &t in &region {
        for &v in &rest.triangles[t] {
            if local[v] == usize::MAX {
                local[v] = global.len();
                global.push(v);
            }
        }
    }
    let sub = TriMesh {
        vertices: global.iter().map(|&g| rest.vertices[g]).collect(),
        triangles: region
            .iter()
            .map(|&t| rest.triangles[t].map(|v| local[v]))
            .collect(),
    };
    let sub_free: Vec<bool> = global.iter().map(|&g| free[g]).collect();
    let mass = lumped_masses(&sub, settings.density * settings.thickness);
    let mut particles = Particles::at_rest(sub.vertices.clone(), &mass, &sub_free);
    let mut constraints = Constraints::of_surface(&sub, &sub_free, settings.compliance);

    let mut body = RigidSurface::new(&valve.solid, pose)?;
    let bound = valve
        .solid
        .vertices
        .iter()
        .map(|v| v.coords.norm())
        .fold(0.0, f64::max);
    let h = rest.mean_edge_length();
    // The sewn vertices belong on the valve's loops, not a margin off it.
    let sewn_set: std::collections::HashSet<usize> = sewn.iter().flatten().copied().collect();
    let candidates: Vec<usize> = (0..global.len())
        .filter(|&k| {
            sub_free[k]
                && !sewn_set.contains(&global[k])
                && (sub.vertices[k] - pose.origin).norm() < bound + 2.0 * h
        })
        .collect();

    let fits = fitting_scale(
        &body,
        &particles.position,
        &candidates,
        settings.xpbd.margin,
        reach,
    );
    let start_scale = if fits >= 1.0 { 1.0 } else { 0.98 * fits };
    if start_scale < settings.smallest_start {
        return Err(DeployError::TooLarge {
            size_mm: valve.size * 1e3,
            fits,
            smallest: settings.smallest_start,
        });
    }

    let pressure = settings.pressure;
    let force =
        |p: &Particles, f: &mut [Vector3<f64>]| add_pressure(&sub.triangles, p, pressure, f);
    let mut workspace = Workspace::default();
    let mut steps = 0;
    let targets =
        |scale: f64| Loops::posed(&valve.surface, &valve.inflow, &valve.outflow, &pose, scale);
    let attach = |constraints: &mut Constraints, scale: f64| {
        let l = targets(scale);
        constraints.attachment = sewn[0]
            .iter()
            .zip(&l.inflow)
            .chain(sewn[1].iter().zip(&l.outflow))
            .filter(|(k, _)| free[**k])
            .map(|(&k, &target)| Attachment {
                vertex: local[k],
                target,
            })
            .collect();
    };
    let mut advance =
        |particles: &mut Particles, constraints: &Constraints, body: &RigidSurface| {
            xpbd::step(
                particles,
                constraints,
                &force,
                Some((body, &candidates)),
                &settings.xpbd,
                &mut workspace,
            )
        };
    for g in 0..settings.growth_steps {
        let scale =
            start_scale + (1.0 - start_scale) * (g + 1) as f64 / settings.growth_steps as f64;
        body.set_scale(scale);
        attach(&mut constraints, scale);
        advance(&mut particles, &constraints, &body)?;
        steps += 1;
    }
    body.set_scale(1.0);
    attach(&mut constraints, 1.0);
    let mut residual = f64::INFINITY;
    for _ in 0..settings.settle_steps {
        let report = advance(&mut particles, &constraints, &body)?;
        steps += 1;
        residual = report.largest_motion / h;
        if residual < settings.tolerance {
            break;
        }
    }
    // A fold in the strip between the loops is cut away with it; one
    // anywhere else would be in the domain.
    let ring = [&valve.inflow, &valve.outflow].map(|ids| {
        ids.iter()
            .map(|&i| valve.surface.vertices[i].z)
            .sum::<f64>()
            / ids.len() as f64
    });
    let strip: Vec<bool> = rest
        .triangles
        .iter()
        .map(|t| {
            let centroid = Point3::from(
                t.iter()
                    .map(|&v| rest.vertices[v].coords)
                    .sum::<Vector3<f64>>()
                    / 3.0,
            );
            let height = pose.to_local(&centroid).z;
            ring[0] < height && height < ring[1] && (centroid - pose.origin).norm() < reach
        })
        .collect();
    for (t, &global_t) in region.iter().enumerate() {
        if strip[global_t] {
            continue;
        }
        let [a, b, c] = sub.triangles[t].map(|v| particles.position[v]);
        if sub.scaled_normal(t).dot(&(b - a).cross(&(c - a))) <= 0.0 {
            return Err(DeployError::Inverted { triangle: global_t });
        }
    }
    let mut positions = rest.vertices.clone();
    for (k, &g) in global.iter().enumerate() {
        positions[g] = particles.position[k];
    }
    let wall = TriMesh {
        vertices: positions,
        triangles: rest.triangles.clone(),
    };
    let final_loops = targets(1.0);
    let sewing_gap = sewn[0]
        .iter()
        .zip(&final_loops.inflow)
        .chain(sewn[1].iter().zip(&final_loops.outflow))
        .map(|(&k, p)| (wall.vertices[k] - p).norm())
        .fold(0.0, f64::max);

    // The nearest-vertex sewing left the wall's topology alone; its loops
    // are embedded now, in the deformed wall, for the domain only (the
    // wall keeps its own numbering for the displacement and strain).
    let embedded = match settings.sewing {
        Sewing::Refinement => Embedded {
            mesh: wall.clone(),
            loops: sewn.clone(),
            band,
        },
        Sewing::NearestVertex => {
            let again = sewing::cast_rays(&near(&wall)?, &final_loops, reach)?;
            sewing::embed(&wall, &final_loops, &again)?
        }
    };
    let valve_world = TriMesh {
        vertices: valve
            .surface
            .vertices
            .iter()
            .map(|v| pose.to_world(v))
            .collect(),
        triangles: valve.surface.triangles.clone(),
    };
    let domain = sewing::join(
        &embedded,
        &valve_world,
        [&valve.inflow, &valve.outflow],
        &pose.axis(),
    )?;
    Ok(Deployed {
        rest,
        wall,
        valve: valve_world,
        domain,
        sewn,
        pose,
        start_scale,
        steps,
        free: sub_free.iter().filter(|&&f| f).count(),
        sewing_gap,
        residual,
        strip,
    })
}

/// m_k = ρ t Σ_{T ∋ k} |T|/3: the wall's lumped masses (every vertex of
/// the simulated region is in one of its triangles).
fn lumped_masses(mesh: &TriMesh, areal_density: f64) -> Vec<f64> {
    let mut mass = vec![0.0; mesh.n_vertices()];
    for t in 0..mesh.n_triangles() {
        let share = areal_density * 0.5 * mesh.scaled_normal(t).norm() / 3.0;
        for &v in &mesh.triangles[t] {
            mass[v] += share;
        }
    }
    mass
}

/// Adds f_k = p Σ_{T ∋ k} A_T n_T / 3, in the current shape, to `f`.
fn add_pressure(triangles: &[[usize; 3]], p: &Particles, pressure: f64, f: &mut [Vector3<f64>]) {
    if pressure == 0.0 {
        return;
    }
    for &[a, b, c] in triangles {
        let n = (p.position[b] - p.position[a]).cross(&(p.position[c] - p.position[a]));
        let share = pressure * 0.5 * n / 3.0;
        for v in [a, b, c] {
            f[v] += share;
        }
    }
}

/// The largest scale σ ≤ 1 of the valve (by bisection to 1e-4) at which
/// no candidate particle lies within the margin of it; 1 when the valve
/// fits at its size.
fn fitting_scale(
    body: &RigidSurface,
    x: &[Point3<f64>],
    candidates: &[usize],
    margin: f64,
    reach: f64,
) -> f64 {
    let clear = |scale: f64| {
        candidates.iter().all(|&k| {
            body.signed_distance_at(&x[k], reach, scale)
                .is_none_or(|(d, _)| d >= margin * scale)
        })
    };
    if clear(1.0) {
        return 1.0;
    }
    let (mut lo, mut hi) = (0.0, 1.0);
    while hi - lo > 1e-4 {
        let mid = 0.5 * (lo + hi);
        if clear(mid) {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    lo
}

/// The checks a deployed domain must pass to serve CFD.
#[derive(Clone, Debug, PartialEq)]
pub struct Validity {
    /// Why the domain surface is not closed, manifold and consistently
    /// oriented, if it is not.
    pub topology: Option<TopologyError>,
    /// Pairs of domain triangles, sharing no vertex, that intersect: valve
    /// against wall and wall against itself.
    pub intersections: usize,
    /// The smallest signed distance of a wall vertex (other than the sewn
    /// ones, which lie on the valve's loops) from the valve's solid [m]:
    /// negative is a vertex inside the valve.
    pub clearance: f64,
    pub sewing_gap: f64,
    pub largest_strain: f64,
    /// The largest displacement in the outer quarter of the region,
    /// relative to the largest anywhere: how the deformation has decayed
    /// by the region's edge.
    pub decay: f64,
    /// The domain's enclosed volume [m³].
    pub volume: f64,
}

impl Validity {
    /// Every check a CFD mesher needs: closed and manifold, no
    /// intersections, no wall vertex inside the valve beyond `tolerance`.
    pub fn is_valid(&self, tolerance: f64) -> bool {
        self.topology.is_none() && self.intersections == 0 && self.clearance >= -tolerance
    }
}

/// Checks `deployed` against the valve it deployed (`region` as in its
/// settings).
pub fn validate(deployed: &Deployed, valve: &Valve, region: f64) -> Result<Validity, DeployError> {
    let body = RigidSurface::new(&valve.solid, deployed.pose)?;
    let sewn: std::collections::HashSet<usize> = deployed.sewn.iter().flatten().copied().collect();
    let reach = 2.0 * valve.size;
    let clearance = (0..deployed.wall.n_vertices())
        .filter(|k| !sewn.contains(k))
        .filter_map(|k| body.signed_distance(&deployed.wall.vertices[k], reach))
        .map(|(d, _)| d)
        .fold(f64::INFINITY, f64::min);
    let displacement = deployed.displacement();
    let largest = displacement.iter().copied().fold(0.0, f64::max);
    let outer = deployed
        .rest
        .vertices
        .iter()
        .zip(&displacement)
        .filter(|(x, _)| {
            let r = (*x - deployed.pose.origin).norm();
            (0.75 * region..region).contains(&r)
        })
        .map(|(_, &d)| d)
        .fold(0.0, f64::max);
    Ok(Validity {
        topology: check_closed(&deployed.domain).err(),
        intersections: self_intersections(&deployed.domain).len(),
        clearance,
        sewing_gap: deployed.sewing_gap,
        largest_strain: deployed.largest_strain(),
        decay: if largest > 0.0 { outer / largest } else { 0.0 },
        volume: deployed.domain.enclosed_volume(),
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::anatomy::aorta::{AortaParams, ParametricAorta, generate};
    use crate::pbd::valve::{ValveParams, surgical_valve};

    fn scene(size: f64) -> (ParametricAorta, Vec<usize>, Valve, Placement) {
        let a = generate(&AortaParams::default()).unwrap();
        let fixed = a.inlet.iter().chain(&a.outlet).copied().collect();
        let valve = surgical_valve(&ValveParams {
            size,
            ..ValveParams::default()
        })
        .unwrap();
        let rays = SurfaceRays::new(&a.wall).unwrap();
        let at = Placement::at_narrowest(&a.centreline, &rays, valve.ring_height(), [0.02, 0.4])
            .unwrap();
        (a, fixed, valve, at)
    }

    fn settings(sewing: Sewing) -> DeploySettings {
        DeploySettings {
            sewing,
            settle_steps: 100,
            ..DeploySettings::default()
        }
    }

    /// A 23 mm valve does not fit the 11.5 mm annulus with its margin, so
    /// it grows from a smaller size; the tilted, turned and offset
    /// placement is sewn by refinement, and the joined domain is closed,
    /// manifold and free of intersections, no wall vertex is inside the
    /// valve (clearance at least the margin, to rounding), the loops are
    /// closed to round-off, and the wall's strain stays below 0.6: 0.50
    /// here, on the edges at the seam that the offset loop pulls sideways
    /// (0.15 for the centred placement of the `pbd-deployment` case). Twice the
    /// same run gives the same domain, bit for bit.
    #[test]
    fn refinement_gives_a_valid_domain_and_repeats_exactly() {
        let (a, fixed, valve, at) = scene(0.023);
        let placement = Placement {
            rotation: 0.6,
            tilt: 0.1,
            offset: [2e-4, -3e-4],
            ..at
        };
        let s = settings(Sewing::Refinement);
        let d = deploy(&a.wall, &fixed, &a.centreline, &valve, &placement, &s).unwrap();
        assert!(
            d.start_scale < 1.0 && d.start_scale > 0.9,
            "{}",
            d.start_scale
        );
        let v = validate(&d, &valve, s.region).unwrap();
        assert_eq!(v.topology, None);
        assert_eq!(v.intersections, 0);
        assert!(
            v.clearance > s.xpbd.margin * (1.0 - 1e-6),
            "{}",
            v.clearance
        );
        assert!(v.sewing_gap < 1e-12, "{}", v.sewing_gap);
        assert!(v.largest_strain < 0.6, "{}", v.largest_strain);
        assert!(v.decay < 0.3, "{}", v.decay);
        // Closed, so the enclosed volume is the lumen's: positive, and
        // below the undeformed wall's (the valve takes some of it).
        assert!(v.volume > 0.0 && v.volume < a.wall.enclosed_volume());
        let again = deploy(&a.wall, &fixed, &a.centreline, &valve, &placement, &s).unwrap();
        assert_eq!(d.domain, again.domain);
    }

    /// The paper's other sewing: zero-length constraints to the nearest
    /// wall vertex. Several loop vertices share a wall vertex, so a gap of
    /// the order of the loop's spacing stays (the paper's reason for a
    /// Boolean union afterwards); the loops embedded after the deformation
    /// still give a closed, intersection-free domain.
    #[test]
    fn nearest_vertex_sewing_leaves_a_gap_but_a_valid_domain() {
        let (a, fixed, valve, at) = scene(0.023);
        let s = settings(Sewing::NearestVertex);
        let d = deploy(&a.wall, &fixed, &a.centreline, &valve, &at, &s).unwrap();
        let v = validate(&d, &valve, s.region).unwrap();
        assert_eq!(v.topology, None);
        assert_eq!(v.intersections, 0);
        let spacing = std::f64::consts::TAU * valve.annulus_radius() / valve.inflow.len() as f64;
        assert!(
            v.sewing_gap > 0.1 * spacing && v.sewing_gap < 3.0 * spacing,
            "{}",
            v.sewing_gap
        );
    }

    /// A valve that fits only when shrunk below the smallest start is too
    /// large, and says so with its size.
    #[test]
    fn a_valve_too_large_is_refused() {
        let (a, fixed, valve, at) = scene(0.040);
        let e = deploy(
            &a.wall,
            &fixed,
            &a.centreline,
            &valve,
            &at,
            &settings(Sewing::Refinement),
        )
        .unwrap_err();
        assert!(matches!(e, DeployError::TooLarge { .. }), "{e}");
        assert!(e.to_string().contains("40.0 mm"), "{e}");
    }

    /// The pressure load f_k = p Σ A_T n_T/3 on a closed surface sums to
    /// zero and does the work Σ f_k·x_k = 3 p V (the divergence theorem,
    /// exact for flat triangles), on the parametric aorta's wall.
    #[test]
    fn pressure_forces_balance_and_do_the_enclosed_volumes_work() {
        let a = generate(&AortaParams::default().with_resolution(24)).unwrap();
        let n = a.wall.n_vertices();
        let p = Particles::at_rest(a.wall.vertices.clone(), &vec![1.0; n], &vec![true; n]);
        let pressure = 1e4;
        let mut f = vec![Vector3::zeros(); n];
        add_pressure(&a.wall.triangles, &p, pressure, &mut f);
        let total: Vector3<f64> = f.iter().sum();
        let scale = pressure * a.wall.enclosed_volume().powf(2.0 / 3.0);
        assert!(total.norm() < 1e-12 * scale, "{total}");
        let work: f64 = f
            .iter()
            .zip(&p.position)
            .map(|(f, x)| f.dot(&x.coords))
            .sum();
        let exact = 3.0 * pressure * a.wall.enclosed_volume();
        assert!((work / exact - 1.0).abs() < 1e-12, "{work} against {exact}");
    }

    /// A placement off the centre-line is an error naming s.
    #[test]
    fn a_placement_outside_the_centre_line_is_refused() {
        let (a, fixed, valve, at) = scene(0.021);
        let off = Placement { s: 1.2, ..at };
        let e = deploy(
            &a.wall,
            &fixed,
            &a.centreline,
            &valve,
            &off,
            &settings(Sewing::Refinement),
        )
        .unwrap_err();
        assert!(matches!(e, DeployError::Placement(_)), "{e}");
        assert!(e.to_string().contains("1.2"), "{e}");
    }
}
