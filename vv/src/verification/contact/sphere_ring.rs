//! The `sphere-contact-ring` case kind: the deployment paper's sphere
//! contact model (000, §2.2 "Contacts") holding a self-expanding ring of
//! springs (its "CoreValve Model", §2.2) inside an elastic tube, the
//! aortic wall's stand-in.
//!
//! The tube a ≤ r ≤ b, 0 ≤ z ≤ L (the `tube` generator, linear elastic)
//! is held at both ends, u = 0 on z = 0 and z = L. A ring of N vertices
//! in the mid-plane z = L/2 starts crimped at radius r0; its struts are
//! springs between consecutive vertices, stiffness k_st, at rest at the
//! crimped chord ℓ0 = 2 r0 sin(π/N). The paper's shape memory is a spring
//! between the undeployed and the deployed configuration: here a
//! zero-length spring, stiffness k_sm, from each vertex to an anchor node
//! that moves radially from r0 to the deployed radius r1 > a with the load
//! factor t, u = t (r1 − r0) e_r, so the deployment is gradual and no
//! Newton iterate jumps a vertex through the wall. The vertices keep
//! u_z = 0 (a plane ring); they and the anchors are nodes of no
//! tetrahedron.
//!
//! Free of the wall the ring stays a regular N-gon of radius R, each
//! vertex balancing its tether against its two struts, whose tensions
//! T = k_st (2 R sin(π/N) − ℓ0) pull it inwards by 2 T sin(π/N):
//!   k_sm (r1 − R) = 2 k_st (2 R sin(π/N) − ℓ0) sin(π/N),
//! so, with ρ = 4 k_st sin²(π/N)/k_sm and ℓ0 = 2 r0 sin(π/N),
//!   R = (r1 + ρ r0)/(1 + ρ),
//! exact for the spring network, the struts' geometric nonlinearity
//! included. The control run, without contact, reaches it: the ring ends
//! inside the wall's material, which nothing keeps it out of.
//!
//! Contact: every vertex of the tube's inner wall carries a sphere of
//! radius r; a ring vertex at distance d < r from it is pushed away by a
//! spring k_c (r − d) along the line between the two, with Coulomb
//! friction μ on their relative tangential motion
//! (`tavi_solver::contact::sphere`). The paper gives k = 100 kPa, a
//! pressure; the case makes it a spring as k_c = (100 kPa) × r. What the
//! spheres can hold is bounded, and this decides the case's stiffnesses:
//! - a vertex on the ray of a wall vertex, a clearance c inside it, feels
//!   one sphere, k_c (r − c) outwards, at most k_c r = (100 kPa) r² (at
//!   the wall vertex itself; past it the spring pushes the vertex on);
//! - a vertex midway between two wall vertices a chord s apart feels
//!   2 k_c (r − d) c/d, d = √(c² + s²/4), which vanishes at c = 0 and
//!   peaks in between; for r ≤ s/2 the vertex passes between the spheres
//!   untouched, so the study's radii must exceed s/2 (`setup` refuses the
//!   others).
//!
//! A ring pulled harder than that goes through the wall. At equilibrium a
//! held vertex sits at the clearance where the springs balance the pull,
//! c ≈ r − F/k_c on the ray of a wall vertex: the spheres keep the ring a
//! standoff of nearly r inside the wall, and c grows with r.
//!
//! What is measured, for each r of the study:
//! - the clearance of each vertex: the deformed inner wall's radius at the
//!   vertex's angle (where the ray from the axis crosses the chord between
//!   the two mid-plane wall vertices on either side: the discrete wall's
//!   cross-section) minus the vertex's radius; positive means the spheres
//!   held the vertex inside the wall;
//! - the ring's mean radius, the mean clearance and clearance/r;
//! - the mean radial displacement of the mid-plane inner-wall vertices, and
//!   its ratio to the total radial contact force (the tube is linear, so
//!   the ratio changes only with the load's distribution);
//! - the model's laws at the converged state: each contact's normal force
//!   against k_c (r − d) from the final positions, and |f_T| ≤ μ f_N;
//! - equilibrium through the model: the radial forces on the ring
//!   (tethers, struts and contact, computed here from the springs and from
//!   the contact points the solver reports) add to zero, and each free tube
//!   node's elastic force (a solid of the tube alone, evaluated at the
//!   solution) balances the contact forces reported on the ring, reversed
//!   onto their host vertices (Newton's third law).

use super::{STIFFNESS, contact_artifact, elastic, measured, newton_effort, own_table};
use crate::case::{Case, CaseError, CaseFile};
use crate::compare::Measured;
use crate::results::{Effort, Level, Plot, PlotSeries, SeriesStyle, Study};
use crate::run::Outcome;
use crate::units::Dimension;
use nalgebra::{Point3, Vector3};
use serde::Deserialize;
use std::collections::BTreeMap;
use std::f64::consts::{PI, TAU};
use std::path::Path;
use std::time::Instant;
use tavi_solver::contact::friction::Coulomb;
use tavi_solver::contact::sphere::SphereModel;
use tavi_solver::contact::{Contact, ContactPoint, Interaction};
use tavi_solver::fem::dofs::DofMap;
use tavi_solver::fem::linear_elastic::LinearElastic;
use tavi_solver::fem::linear_solver::LinearSolver;
use tavi_solver::fem::material::{Material, PointState};
use tavi_solver::fem::newton::NewtonSettings;
use tavi_solver::fem::solid::{Formulation, Solid};
use tavi_solver::fem::spring::{Spring, SpringEnd};
use tavi_solver::fem::statics::{load_steps, solve_path};
use tavi_solver::mesh::generate::{TubeSpec, tube};
use tavi_solver::mesh::{TagRef, TetMesh};
use toml::Spanned;

/// The `[ring]` table.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RingSpec {
    /// a, the tube's inner radius.
    pub inner_radius: Spanned<String>,
    /// b, its outer radius.
    pub outer_radius: Spanned<String>,
    /// L, its length.
    pub length: Spanned<String>,
    /// [circumferential, radial, axial] cells of the tube.
    pub divisions: Spanned<[usize; 3]>,
    /// N, the ring's vertices.
    pub vertices: Spanned<usize>,
    /// r0, where the ring starts, its struts at rest.
    pub crimped_radius: Spanned<String>,
    /// r1, where the shape memory pulls it.
    pub deployed_radius: Spanned<String>,
    /// k_sm [N/m] of each vertex's spring to its deployed place.
    pub shape_memory_stiffness: Spanned<String>,
    /// k_st [N/m] of the springs between consecutive vertices.
    pub strut_stiffness: Spanned<String>,
    /// The paper's sphere-spring stiffness, a pressure: k_c = (this) × r.
    pub contact_stiffness: Spanned<String>,
    /// μ between a ring vertex and a wall vertex.
    pub friction: Spanned<f64>,
    /// The radii r of the study, increasing.
    pub sphere_radii: Spanned<Vec<String>>,
    /// The radius of the figures and the VTU, one of `sphere_radii`.
    pub standard_radius: Spanned<String>,
    /// Steps over which the anchors move from r0 to r1.
    pub load_steps: Spanned<usize>,
}

/// A `sphere-contact-ring` case, checked and in SI.
#[derive(Clone, Debug, PartialEq)]
pub struct Setup {
    pub elastic: LinearElastic,
    pub a: f64,
    pub b: f64,
    pub length: f64,
    pub divisions: [usize; 3],
    pub vertices: usize,
    pub crimped_radius: f64,
    pub deployed_radius: f64,
    pub shape_memory_stiffness: f64,
    pub strut_stiffness: f64,
    /// [Pa]: k_c = contact_stiffness × r.
    pub contact_stiffness: f64,
    pub friction: f64,
    pub sphere_radii: Vec<f64>,
    pub standard_radius: f64,
    pub load_steps: usize,
}

/// Reads and checks the `[ring]` table and the material of a
/// `sphere-contact-ring` case.
pub fn setup(path: &Path, source: &str, file: &CaseFile) -> Result<Setup, CaseError> {
    let (spec, f) = own_table(
        path,
        source,
        file,
        "ring",
        file.ring.as_ref(),
        "inner_radius, outer_radius, length, divisions, vertices, crimped_radius, deployed_radius, shape_memory_stiffness, strut_stiffness, contact_stiffness, friction, sphere_radii, standard_radius, load_steps",
    )?;
    let elastic = elastic(path, source, file)?;
    let (a, b, length) = f.tube(&spec.inner_radius, &spec.outer_radius, &spec.length)?;
    let divisions = *spec.divisions.get_ref();
    let [nc, nr, nz] = divisions;
    if nc < 12 || nr < 1 || nz < 2 || nz % 2 != 0 || nc * nr * nz > 100_000 {
        return f.error(
            Some(spec.divisions.span()),
            "divisions",
            format!(
                "expected [circumferential, radial, axial] with at least 12 circumferential cells, an even axial count (the ring's plane z = L/2 must be a layer of nodes) and at most 100 000 cells, found {divisions:?}"
            ),
        );
    }
    let vertices = f.count_in(&spec.vertices, "vertices", 6, 1000)?;
    let crimped_radius = f.positive(&spec.crimped_radius, "crimped_radius", Dimension::LENGTH)?;
    let deployed_radius =
        f.positive(&spec.deployed_radius, "deployed_radius", Dimension::LENGTH)?;
    if deployed_radius <= crimped_radius {
        return f.error(
            Some(spec.deployed_radius.span()),
            "deployed_radius",
            format!(
                "expected a deployed radius above the crimped one ({:.4} mm): the shape memory expands the ring",
                crimped_radius * 1e3
            ),
        );
    }
    let shape_memory_stiffness = f.positive(
        &spec.shape_memory_stiffness,
        "shape_memory_stiffness",
        STIFFNESS,
    )?;
    let strut_stiffness = f.positive(&spec.strut_stiffness, "strut_stiffness", STIFFNESS)?;
    let contact_stiffness = f.positive(
        &spec.contact_stiffness,
        "contact_stiffness",
        Dimension::PRESSURE,
    )?;
    let friction = f.number_in(&spec.friction, "friction", 0.0, 1.0)?;
    let sphere_radii = f.positive_list(&spec.sphere_radii, "sphere_radii", Dimension::LENGTH)?;
    let half_chord = a * (PI / nc as f64).sin();
    if sphere_radii.len() < 3
        || sphere_radii.windows(2).any(|w| w[1] <= w[0])
        || sphere_radii[0] <= half_chord
    {
        return f.error(
            Some(spec.sphere_radii.span()),
            "sphere_radii",
            format!(
                "expected three or more increasing radii above half the inner wall's vertex spacing, s/2 = {:.4} mm (a smaller sphere leaves a gap between neighbours through which a vertex passes)",
                half_chord * 1e3
            ),
        );
    }
    let largest_radius = *sphere_radii.last().expect("three radii");
    if crimped_radius + largest_radius >= a {
        return f.error(
            Some(spec.crimped_radius.span()),
            "crimped_radius",
            format!(
                "the crimped ring must start outside every sphere: r0 + r = {:.4} mm reaches the inner wall at {:.4} mm",
                (crimped_radius + largest_radius) * 1e3,
                a * 1e3
            ),
        );
    }
    let standard_radius =
        f.positive(&spec.standard_radius, "standard_radius", Dimension::LENGTH)?;
    if !sphere_radii
        .iter()
        .any(|r| (r / standard_radius - 1.0).abs() <= 1e-12)
    {
        return f.error(
            Some(spec.standard_radius.span()),
            "standard_radius",
            "expected one of sphere_radii".into(),
        );
    }
    let load_steps = f.count_in(&spec.load_steps, "load_steps", 1, 200)?;
    let setup = Setup {
        elastic,
        a,
        b,
        length,
        divisions,
        vertices,
        crimped_radius,
        deployed_radius,
        shape_memory_stiffness,
        strut_stiffness,
        contact_stiffness,
        friction,
        sphere_radii,
        standard_radius,
        load_steps,
    };
    if setup.free_radius() <= a {
        return f.error(
            Some(spec.deployed_radius.span()),
            "deployed_radius",
            format!(
                "free of the wall the ring settles at (r1 + ρ r0)/(1 + ρ) = {:.4} mm, inside the inner wall ({:.4} mm): the control would never reach the wall; raise deployed_radius or lower strut_stiffness",
                setup.free_radius() * 1e3,
                a * 1e3
            ),
        );
    }
    Ok(setup)
}

impl Setup {
    /// ℓ0 = 2 r0 sin(π/N), the struts' rest length.
    pub fn strut_rest_length(&self) -> f64 {
        2.0 * self.crimped_radius * (PI / self.vertices as f64).sin()
    }

    /// ρ = 4 k_st sin²(π/N)/k_sm: the struts' radial stiffness per vertex
    /// over the tether's.
    pub fn strut_ratio(&self) -> f64 {
        4.0 * self.strut_stiffness * (PI / self.vertices as f64).sin().powi(2)
            / self.shape_memory_stiffness
    }

    /// R = (r1 + ρ r0)/(1 + ρ): the ring's radius free of the wall.
    pub fn free_radius(&self) -> f64 {
        let rho = self.strut_ratio();
        (self.deployed_radius + rho * self.crimped_radius) / (1.0 + rho)
    }

    /// a − R: the control's clearance on the rays of the wall's vertices
    /// (negative: the free ring ends inside the wall's material).
    pub fn free_clearance(&self) -> f64 {
        self.a - self.free_radius()
    }
}

/// The tube, the ring and its anchors, as one mesh and its springs.
struct Model {
    mesh: TetMesh,
    /// Nodes below this index are the tube's.
    tube_nodes: usize,
    /// The ring's vertices in angular order.
    ring: Vec<usize>,
    /// Each vertex's anchor node, where its tether ends.
    anchors: Vec<usize>,
    /// The N tethers, then the N struts (strut i joins vertices i and i + 1).
    springs: Vec<Spring>,
    /// The inner wall's vertices (the spheres' hosts).
    hosts: Vec<usize>,
    /// The inner wall's vertices in the plane z = L/2, in angular order.
    mid_wall: Vec<usize>,
    /// The nodes of z = 0 and z = L.
    ends: Vec<usize>,
}

impl Model {
    fn new(setup: &Setup) -> Result<Self, String> {
        let [nc, nr, nz] = setup.divisions;
        let mut mesh = tube(TubeSpec {
            inner_radius: setup.a,
            outer_radius: setup.b,
            length: setup.length,
            circumferential: nc,
            radial: nr,
            axial: nz,
        });
        let tag = |mesh: &TetMesh, name: &str| {
            mesh.resolve_tag(2, &TagRef::Name(name.into()))
                .map_err(|e| e.to_string())
        };
        let hosts = mesh.nodes_with_tag(2, tag(&mesh, "inner")?);
        let mut ends = mesh.nodes_with_tag(2, tag(&mesh, "bottom")?);
        ends.extend(mesh.nodes_with_tag(2, tag(&mesh, "top")?));
        let mid = 0.5 * setup.length;
        let mut mid_wall: Vec<usize> = hosts
            .iter()
            .copied()
            .filter(|&n| (mesh.nodes[n].z - mid).abs() <= 1e-9 * setup.length)
            .collect();
        mid_wall.sort_by(|&p, &q| angle(&mesh.nodes[p]).total_cmp(&angle(&mesh.nodes[q])));
        if mid_wall.len() != nc {
            return Err(format!(
                "found {} inner-wall vertices in the mid-plane, expected {nc}",
                mid_wall.len()
            ));
        }
        let n = setup.vertices;
        let tube_nodes = mesh.n_nodes();
        let ring: Vec<usize> = (tube_nodes..tube_nodes + n).collect();
        let anchors: Vec<usize> = (tube_nodes + n..tube_nodes + 2 * n).collect();
        // The vertices, then their anchors at the same crimped places.
        for _ in 0..2 {
            for k in 0..n {
                let theta = TAU * k as f64 / n as f64;
                mesh.nodes.push(Point3::new(
                    setup.crimped_radius * theta.cos(),
                    setup.crimped_radius * theta.sin(),
                    mid,
                ));
            }
        }
        let tethers = (0..n).map(|k| Spring {
            node: ring[k],
            other: SpringEnd::Node(anchors[k]),
            stiffness: setup.shape_memory_stiffness,
            rest_length: 0.0,
        });
        let struts = (0..n).map(|k| Spring {
            node: ring[k],
            other: SpringEnd::Node(ring[(k + 1) % n]),
            stiffness: setup.strut_stiffness,
            rest_length: setup.strut_rest_length(),
        });
        let springs = tethers.chain(struts).collect();
        Ok(Self {
            mesh,
            tube_nodes,
            ring,
            anchors,
            springs,
            hosts,
            mid_wall,
            ends,
        })
    }

    fn tethers(&self) -> &[Spring] {
        &self.springs[..self.ring.len()]
    }

    fn struts(&self) -> &[Spring] {
        &self.springs[self.ring.len()..]
    }
}

/// The polar angle of x in [0, 2π).
fn angle(x: &Point3<f64>) -> f64 {
    x.y.atan2(x.x).rem_euclid(TAU)
}

/// e_r at x, in the x–y plane.
fn radial(x: &Point3<f64>) -> Vector3<f64> {
    Vector3::new(x.x, x.y, 0.0) / x.x.hypot(x.y)
}

/// The radius, along the ray from the axis through x, of the closed
/// polygon through `wall` (in angular order), in the x–y plane.
fn wall_radius_at(wall: &[Point3<f64>], x: &Point3<f64>) -> Option<f64> {
    let d = radial(x);
    let cross = |p: &Vector3<f64>, q: &Vector3<f64>| p.x * q.y - p.y * q.x;
    (0..wall.len()).find_map(|j| {
        let w = Vector3::new(wall[j].x, wall[j].y, 0.0);
        let next = &wall[(j + 1) % wall.len()];
        let e = Vector3::new(next.x, next.y, 0.0) - w;
        // s d = w + τ e.
        let det = cross(&d, &e);
        if det == 0.0 {
            return None;
        }
        let s = cross(&w, &e) / det;
        let tau = cross(&w, &d) / det;
        ((0.0..=1.0).contains(&tau) && s > 0.0).then_some(s)
    })
}

/// The outcome of one deployment.
struct Solved {
    /// r, or `None` for the control without contact.
    radius: Option<f64>,
    displacement: Vec<f64>,
    points: Vec<ContactPoint>,
    /// The ring vertices' and the mid-plane wall vertices' final positions.
    ring: Vec<Point3<f64>>,
    wall: Vec<Point3<f64>>,
    /// Each ring vertex's clearance to the deformed wall [m].
    clearance: Vec<f64>,
    /// Mean u_r of the mid-plane inner-wall vertices [m].
    wall_displacement: f64,
    /// Σ F·e_r over the ring's vertices of the tethers, the struts and
    /// the contact [N].
    tether_force: f64,
    strut_force: f64,
    contact_force: f64,
    /// |Σ (tethers + struts + contact)·e_r| / |Σ tethers·e_r|.
    ring_balance: f64,
    /// max over the free tube nodes of |f_tube − f_contact| / max |f_contact|
    /// (`None` without contact).
    wall_balance: Option<f64>,
    /// max |f_N − k_c (r − d)| / (k_c r) over the contacts, d from the
    /// final positions (`None` without contact).
    sphere_law: Option<f64>,
    /// max |f_T|/f_N over the contacts, and how many slip.
    friction_ratio: f64,
    slipping: usize,
    effort: Effort,
    dofs: usize,
}

impl Solved {
    fn mean_ring_radius(&self) -> f64 {
        self.ring.iter().map(|x| x.x.hypot(x.y)).sum::<f64>() / self.ring.len() as f64
    }

    fn mean_clearance(&self) -> f64 {
        self.clearance.iter().sum::<f64>() / self.clearance.len() as f64
    }

    fn min_clearance(&self) -> f64 {
        smallest(self.clearance.iter().copied())
    }

    fn max_clearance(&self) -> f64 {
        largest(self.clearance.iter().copied())
    }

    fn label(&self) -> String {
        label(self.radius)
    }
}

/// "r = 1.25 mm" (to the µm), or "no contact".
fn label(radius: Option<f64>) -> String {
    match radius {
        Some(r) => format!("r = {} mm", (r * 1e6).round() / 1e3),
        None => "no contact".into(),
    }
}

/// Deploys the ring with spheres of radius `radius`, or without contact.
fn solve(setup: &Setup, model: &Model, radius: Option<f64>) -> Result<Solved, String> {
    let start = Instant::now();
    let mesh = &model.mesh;
    let contact = radius.map(|r| {
        Contact::new(vec![Interaction::Sphere(SphereModel::new(
            mesh,
            model.hosts.clone(),
            model.ring.clone(),
            r,
            setup.contact_stiffness * r,
            Coulomb {
                coefficient: setup.friction,
            },
        ))])
    });
    let law = Material::LinearElastic(setup.elastic);
    let mut solid = Solid::uniform(mesh, &law, &model.springs, Formulation::Standard)
        .map_err(|e| e.to_string())?;
    if let Some(contact) = &contact {
        solid = solid.with_contact(contact);
    }
    let mut dofs = DofMap::new(mesh.n_nodes());
    for &node in &model.ends {
        for c in 0..3 {
            dofs.prescribe(node, c, 0.0);
        }
    }
    let travel = setup.deployed_radius - setup.crimped_radius;
    for (&vertex, &anchor) in model.ring.iter().zip(&model.anchors) {
        dofs.prescribe(vertex, 2, 0.0);
        let e = radial(&mesh.nodes[anchor]);
        for c in 0..3 {
            dofs.prescribe(anchor, c, travel * e[c]);
        }
    }
    let n_free = dofs.n_free();
    let solution = solve_path(
        &solid,
        dofs,
        &vec![0.0; solid.n_dofs()],
        &load_steps(setup.load_steps),
        NewtonSettings::default(),
        LinearSolver::Cholesky,
        |_, _| {},
    )
    .map_err(|e| e.to_string())?;
    let step = solution.steps.last().expect("load steps");
    let points = step.contact.clone();
    let u = &solution.displacement;
    let at = |n: usize| mesh.nodes[n] + Vector3::new(u[3 * n], u[3 * n + 1], u[3 * n + 2]);
    let ring: Vec<Point3<f64>> = model.ring.iter().map(|&n| at(n)).collect();
    let wall: Vec<Point3<f64>> = model.mid_wall.iter().map(|&n| at(n)).collect();
    let clearance = ring
        .iter()
        .map(|x| {
            wall_radius_at(&wall, x)
                .map(|w| w - x.x.hypot(x.y))
                .ok_or_else(|| format!("no wall chord crosses the ray through {x}"))
        })
        .collect::<Result<Vec<f64>, String>>()?;
    let wall_displacement = model
        .mid_wall
        .iter()
        .map(|&n| {
            let e = radial(&mesh.nodes[n]);
            u[3 * n] * e.x + u[3 * n + 1] * e.y
        })
        .sum::<f64>()
        / model.mid_wall.len() as f64;
    // Ring vertex k is node tube_nodes + k. A spring's response is its
    // internal force on its node; it exerts the negative.
    let vertex = |node: usize| node - model.tube_nodes;
    let mut tether = vec![Vector3::zeros(); ring.len()];
    for (k, s) in model.tethers().iter().enumerate() {
        let SpringEnd::Node(anchor) = s.other else {
            unreachable!("tethers end at anchor nodes")
        };
        tether[k] = -s.response(&ring[k], &at(anchor)).1;
    }
    let mut strut = vec![Vector3::zeros(); ring.len()];
    for (k, s) in model.struts().iter().enumerate() {
        let SpringEnd::Node(next) = s.other else {
            unreachable!("struts join ring vertices")
        };
        let f = s.response(&ring[k], &ring[vertex(next)]).1;
        strut[k] -= f;
        strut[vertex(next)] += f;
    }
    let mut on_ring = vec![Vector3::zeros(); ring.len()];
    let mut on_hosts: BTreeMap<usize, Vector3<f64>> = BTreeMap::new();
    let mut sphere_law: Option<f64> = None;
    for p in &points {
        let f = p.normal * p.normal_force + p.tangential_force;
        on_ring[vertex(p.node)] += f;
        let host = p.other.ok_or("a sphere contact without its host")?;
        *on_hosts.entry(host).or_insert_with(Vector3::zeros) -= f;
        if let Some(r) = radius {
            let k = setup.contact_stiffness * r;
            let d = (at(p.node) - at(host)).norm();
            let error = (p.normal_force - k * (r - d)).abs() / (k * r);
            sphere_law = Some(sphere_law.map_or(error, |e| e.max(error)));
        }
    }
    let radial_sum = |forces: &[Vector3<f64>]| -> f64 {
        forces
            .iter()
            .zip(&ring)
            .map(|(f, x)| f.dot(&radial(x)))
            .sum()
    };
    let (tether_force, strut_force, contact_force) = (
        radial_sum(&tether),
        radial_sum(&strut),
        radial_sum(&on_ring),
    );
    let wall_balance = match radius {
        Some(_) => Some(wall_balance(setup, model, u, &on_hosts)?),
        None => None,
    };
    let total_s = start.elapsed().as_secs_f64();
    Ok(Solved {
        radius,
        ring,
        wall,
        clearance,
        wall_displacement,
        tether_force,
        strut_force,
        contact_force,
        ring_balance: (tether_force + strut_force + contact_force).abs() / tether_force.abs(),
        wall_balance,
        sphere_law,
        friction_ratio: points
            .iter()
            .map(|p| p.tangential_force.norm() / p.normal_force)
            .fold(0.0, f64::max),
        slipping: points.iter().filter(|p| p.slipping).count(),
        effort: Effort {
            linear_solver: "sparse Cholesky (faer), LU where friction slips".into(),
            relative_residual: *step.record.residuals.last().unwrap_or(&0.0),
            total_s,
            solve_s: total_s,
            newton: Some(newton_effort(&solution)),
            ..Effort::default()
        },
        dofs: n_free,
        points,
        displacement: solution.displacement,
    })
}

/// max over the tube's free nodes of |f_tube − f_contact| / max |f_contact|:
/// f_tube the elastic force of the tube alone at `u`, f_contact the force
/// the ring's vertices exert on the node through its sphere.
fn wall_balance(
    setup: &Setup,
    model: &Model,
    u: &[f64],
    on_hosts: &BTreeMap<usize, Vector3<f64>>,
) -> Result<f64, String> {
    let scale = largest(on_hosts.values().map(|f| f.norm()));
    if scale <= 0.0 {
        return Err("no sphere holds the ring at the end of the deployment".into());
    }
    let law = Material::LinearElastic(setup.elastic);
    let tube =
        Solid::uniform(&model.mesh, &law, &[], Formulation::Standard).map_err(|e| e.to_string())?;
    let states = vec![PointState::default(); model.mesh.n_tets()];
    let elastic = tube
        .evaluate(u, &states, None)
        .map_err(|e| e.to_string())?
        .force;
    let mut free = vec![true; model.tube_nodes];
    for &n in &model.ends {
        free[n] = false;
    }
    let worst = (0..model.tube_nodes)
        .filter(|&n| free[n])
        .map(|n| {
            let f = Vector3::new(elastic[3 * n], elastic[3 * n + 1], elastic[3 * n + 2]);
            (f - on_hosts.get(&n).copied().unwrap_or_else(Vector3::zeros)).norm()
        })
        .fold(0.0, f64::max);
    Ok(worst / scale)
}

/// The largest of `values` (−∞ for none).
fn largest(values: impl Iterator<Item = f64>) -> f64 {
    values.fold(f64::NEG_INFINITY, f64::max)
}

/// The smallest of `values` (+∞ for none).
fn smallest(values: impl Iterator<Item = f64>) -> f64 {
    values.fold(f64::INFINITY, f64::min)
}

/// min over consecutive entries of Δy/Δx.
fn smallest_slope(x: &[f64], y: &[f64]) -> f64 {
    x.windows(2)
        .zip(y.windows(2))
        .map(|(x, y)| (y[1] - y[0]) / (x[1] - x[0]))
        .fold(f64::INFINITY, f64::min)
}

/// Runs a `sphere-contact-ring` case: the control without contact, then
/// one deployment per sphere radius.
pub fn run(case: &Case, out_dir: &Path, progress: &dyn Fn(&str)) -> Result<Outcome, CaseError> {
    let setup = setup(&case.path, &case.source, &case.file)?;
    let fail = |e: String| CaseError::new(&case.path, "", None, e);
    let model = Model::new(&setup).map_err(fail)?;
    progress(&label(None));
    let control = solve(&setup, &model, None).map_err(|e| fail(format!("{}: {e}", label(None))))?;
    let mut runs = Vec::new();
    for &r in &setup.sphere_radii {
        let label = label(Some(r));
        progress(&label);
        runs.push(solve(&setup, &model, Some(r)).map_err(|e| fail(format!("{label}: {e}")))?);
    }
    let radii = &setup.sphere_radii;
    let standard = runs
        .iter()
        .min_by(|p, q| {
            let off = |s: &Solved| (s.radius.unwrap_or(0.0) - setup.standard_radius).abs();
            off(p).total_cmp(&off(q))
        })
        .expect("three radii");
    let over_r = |s: &Solved, c: f64| c / s.radius.expect("contact runs");
    let mean_clearance: Vec<f64> = runs.iter().map(Solved::mean_clearance).collect();
    let wall: Vec<f64> = runs.iter().map(|s| s.wall_displacement).collect();
    let compliance: Vec<f64> = runs
        .iter()
        .map(|s| s.wall_displacement / -s.contact_force)
        .collect();
    let compliance_mean = compliance.iter().sum::<f64>() / compliance.len() as f64;
    let iterations = std::iter::once(&control)
        .chain(&runs)
        .map(|s| {
            s.effort
                .newton
                .as_ref()
                .expect("Newton")
                .max_step_iterations
        })
        .max()
        .unwrap_or(0);
    let m: BTreeMap<String, Measured> = BTreeMap::from([
        (
            "clearance_over_radius.min".to_string(),
            measured(
                smallest(runs.iter().map(|s| over_r(s, s.min_clearance()))),
                "1",
                None,
                "analytic",
            ),
        ),
        (
            "clearance_over_radius.max".to_string(),
            measured(
                largest(runs.iter().map(|s| over_r(s, s.max_clearance()))),
                "1",
                None,
                "analytic",
            ),
        ),
        (
            "clearance.slope.min".to_string(),
            measured(smallest_slope(radii, &mean_clearance), "1", None, "analytic"),
        ),
        (
            "control.ring_radius.mean".to_string(),
            measured(
                control.mean_ring_radius(),
                "m",
                Some((
                    setup.free_radius(),
                    "(r1 + ρ r0)/(1 + ρ), ρ = 4 k_st sin²(π/N)/k_sm: the radial balance of a regular N-gon of tethers and struts".into(),
                )),
                "analytic",
            ),
        ),
        (
            "control.clearance.max".to_string(),
            measured(
                control.max_clearance(),
                "m",
                Some((
                    setup.free_clearance(),
                    "a − (r1 + ρ r0)/(1 + ρ): the vertices on the rays of wall vertices, against the untouched wall".into(),
                )),
                "analytic",
            ),
        ),
        (
            "equilibrium.ring.max".to_string(),
            measured(
                largest(std::iter::once(&control).chain(&runs).map(|s| s.ring_balance)),
                "1",
                None,
                "analytic",
            ),
        ),
        (
            "equilibrium.wall.max".to_string(),
            measured(
                largest(runs.iter().filter_map(|s| s.wall_balance)),
                "1",
                None,
                "analytic",
            ),
        ),
        (
            "sphere_law.max_rel_error".to_string(),
            measured(
                largest(runs.iter().filter_map(|s| s.sphere_law)),
                "1",
                None,
                "analytic",
            ),
        ),
        (
            "friction.max_ratio".to_string(),
            measured(
                largest(runs.iter().map(|s| s.friction_ratio)),
                "1",
                None,
                "analytic",
            ),
        ),
        (
            "wall_displacement.mean.standard".to_string(),
            measured(standard.wall_displacement, "m", None, "analytic"),
        ),
        (
            "wall_displacement.slope.min".to_string(),
            measured(smallest_slope(radii, &wall), "1", None, "analytic"),
        ),
        (
            "wall_compliance.spread".to_string(),
            measured(
                (largest(compliance.iter().copied()) - smallest(compliance.iter().copied()))
                    / compliance_mean,
                "1",
                None,
                "analytic",
            ),
        ),
        (
            "newton.iterations.max".to_string(),
            measured(iterations as f64, "1", None, "analytic"),
        ),
    ]);
    let quantities = case.judge(&m)?;
    let artifacts = contact_artifact(
        case,
        out_dir,
        "standard",
        (&model.mesh, &standard.displacement, &standard.points),
        format!(
            "{}, deployed: the tube's displacement, and the ring's vertices and anchors (nodes without cells) with the contact force on the vertices",
            standard.label()
        ),
    )
    .map_err(fail)?;
    let h = (PI * (setup.b * setup.b - setup.a * setup.a) * setup.length
        / model.mesh.n_tets() as f64)
        .cbrt();
    let levels = std::iter::once(&control)
        .chain(&runs)
        .map(|s| level(&setup, &model, s, h))
        .collect();
    Ok(Outcome {
        quantities,
        studies: vec![Study {
            name: "sphere-radius".into(),
            levels,
            orders: vec![],
            gci: vec![],
        }],
        artifacts,
        comparisons: vec![],
        external: None,
        plots: plots(&setup, &control, standard, &runs),
    })
}

/// One run of the study as a level: the same mesh, another sphere radius
/// (or none).
fn level(setup: &Setup, model: &Model, s: &Solved, h: f64) -> Level {
    let mut scalars = BTreeMap::from([
        ("ring_radius_mean".to_string(), s.mean_ring_radius()),
        ("clearance_mean".to_string(), s.mean_clearance()),
        ("clearance_min".to_string(), s.min_clearance()),
        ("clearance_max".to_string(), s.max_clearance()),
        ("wall_displacement_mean".to_string(), s.wall_displacement),
        ("tether_radial_force".to_string(), s.tether_force),
        ("strut_radial_force".to_string(), s.strut_force),
        ("contact_radial_force".to_string(), s.contact_force),
        ("ring_balance".to_string(), s.ring_balance),
        ("contacts".to_string(), s.points.len() as f64),
        ("slipping".to_string(), s.slipping as f64),
    ]);
    match s.radius {
        Some(r) => {
            scalars.extend([
                ("sphere_radius".to_string(), r),
                ("contact_stiffness".to_string(), setup.contact_stiffness * r),
                (
                    "clearance_over_radius_mean".to_string(),
                    s.mean_clearance() / r,
                ),
                (
                    "wall_compliance".to_string(),
                    s.wall_displacement / -s.contact_force,
                ),
                ("friction_ratio_max".to_string(), s.friction_ratio),
            ]);
            scalars.extend(s.wall_balance.map(|b| ("wall_balance".to_string(), b)));
            scalars.extend(s.sphere_law.map(|e| ("sphere_law_error".to_string(), e)));
        }
        None => {
            scalars.insert("ring_radius_exact".to_string(), setup.free_radius());
        }
    }
    Level {
        label: s.label(),
        h,
        nodes: model.mesh.n_nodes(),
        elements: model.mesh.n_tets(),
        dofs: s.dofs,
        // No level has an error norm: the study varies the model, not
        // the mesh (the control's exact radius is asserted as a quantity).
        errors: BTreeMap::new(),
        scalars,
        effort: s.effort.clone(),
    }
}

/// The closed polygon through `points` in the x–y plane [mm].
fn polygon(label: &str, points: &[Point3<f64>]) -> PlotSeries {
    let closed = points.iter().chain(points.first());
    PlotSeries {
        label: label.into(),
        x: closed.clone().map(|p| p.x * 1e3).collect(),
        y: closed.map(|p| p.y * 1e3).collect(),
        style: SeriesStyle::Points,
    }
}

/// A circle of radius `radius` [m], drawn in mm.
fn circle(label: String, radius: f64) -> PlotSeries {
    let angles: Vec<f64> = (0..=180).map(|k| TAU * k as f64 / 180.0).collect();
    PlotSeries {
        label,
        x: angles.iter().map(|t| radius * 1e3 * t.cos()).collect(),
        y: angles.iter().map(|t| radius * 1e3 * t.sin()).collect(),
        style: SeriesStyle::Line,
    }
}

/// The final cross-sections, and the clearance and ring radius against r.
fn plots(setup: &Setup, control: &Solved, standard: &Solved, runs: &[Solved]) -> Vec<Plot> {
    let radii_mm: Vec<f64> = runs
        .iter()
        .map(|s| s.radius.expect("contact runs") * 1e3)
        .collect();
    let across = |label: &str, value: &dyn Fn(&Solved) -> f64| PlotSeries {
        label: label.into(),
        x: radii_mm.clone(),
        y: runs.iter().map(|s| value(s) * 1e3).collect(),
        style: SeriesStyle::Points,
    };
    let constant = |label: String, value: f64| PlotSeries {
        label,
        x: vec![radii_mm[0], *radii_mm.last().expect("three radii")],
        y: vec![value * 1e3; 2],
        style: SeriesStyle::Line,
    };
    vec![
        Plot {
            name: "cross-section".into(),
            title: format!(
                "The plane z = L/2 deployed: {} and without contact",
                standard.label()
            ),
            x_label: "x [mm]".into(),
            y_label: "y [mm]".into(),
            log_x: false,
            log_y: false,
            series: vec![
                circle(
                    format!("inner wall at rest, a = {} mm", setup.a * 1e3),
                    setup.a,
                ),
                polygon(
                    &format!("inner-wall vertices, {}", standard.label()),
                    &standard.wall,
                ),
                polygon(&format!("ring, {}", standard.label()), &standard.ring),
                polygon("ring without contact", &control.ring),
                circle(
                    format!(
                        "free ring, closed form (r1 + ρ r0)/(1 + ρ) = {:.4} mm",
                        setup.free_radius() * 1e3
                    ),
                    setup.free_radius(),
                ),
            ],
        },
        Plot {
            name: "clearance".into(),
            title: "Clearance between the ring and the deformed wall against the sphere radius"
                .into(),
            x_label: "sphere radius r [mm]".into(),
            y_label: "clearance [mm]".into(),
            log_x: false,
            log_y: false,
            series: vec![
                PlotSeries {
                    label: "a sphere's reach: clearance = r".into(),
                    x: radii_mm.clone(),
                    y: radii_mm.clone(),
                    style: SeriesStyle::Line,
                },
                across("mean over the ring", &Solved::mean_clearance),
                across("smallest", &Solved::min_clearance),
            ],
        },
        Plot {
            name: "ring-radius".into(),
            title: "The deployed ring's mean radius against the sphere radius".into(),
            x_label: "sphere radius r [mm]".into(),
            y_label: "radius [mm]".into(),
            log_x: false,
            log_y: false,
            series: vec![
                constant(
                    format!(
                        "free ring, closed form: {:.4} mm",
                        setup.free_radius() * 1e3
                    ),
                    setup.free_radius(),
                ),
                constant(
                    format!("inner wall at rest, a = {} mm", setup.a * 1e3),
                    setup.a,
                ),
                across("ring, mean radius", &Solved::mean_ring_radius),
                across("inner wall, mean radius at z = L/2", &|s: &Solved| {
                    setup.a + s.wall_displacement
                }),
            ],
        },
    ]
}

#[cfg(test)]
mod tests {
    use super::*;

    fn example() -> Setup {
        Setup {
            elastic: LinearElastic::from_young_poisson(2e6, 0.45).unwrap(),
            a: 0.012,
            b: 0.014,
            length: 0.008,
            divisions: [24, 1, 2],
            vertices: 12,
            crimped_radius: 0.008,
            deployed_radius: 0.0135,
            shape_memory_stiffness: 10.0,
            strut_stiffness: 30.0,
            contact_stiffness: 1e5,
            friction: 0.1,
            sphere_radii: vec![0.001, 0.0015, 0.002],
            standard_radius: 0.001,
            load_steps: 4,
        }
    }

    /// The free radius satisfies the radial balance of the module header.
    #[test]
    fn the_free_radius_balances_tethers_and_struts() {
        let s = example();
        let r = s.free_radius();
        let sin = (PI / s.vertices as f64).sin();
        let tether = s.shape_memory_stiffness * (s.deployed_radius - r);
        let struts = 2.0 * s.strut_stiffness * (2.0 * r * sin - s.strut_rest_length()) * sin;
        approx::assert_relative_eq!(tether, struts, max_relative = 1e-12);
    }

    /// On a regular polygon the ray through a vertex meets it at the
    /// vertex, and the ray midway between two meets the chord at
    /// R cos(π/n).
    #[test]
    fn the_wall_radius_is_the_polygons() {
        let n = 12;
        let wall: Vec<Point3<f64>> = (0..n)
            .map(|k| {
                let t = TAU * k as f64 / n as f64;
                Point3::new(2.0 * t.cos(), 2.0 * t.sin(), 0.0)
            })
            .collect();
        let at = |t: f64| wall_radius_at(&wall, &Point3::new(t.cos(), t.sin(), 0.3)).unwrap();
        approx::assert_relative_eq!(at(TAU / 12.0 * 5.0), 2.0, max_relative = 1e-12);
        approx::assert_relative_eq!(
            at(TAU / 24.0 * 7.0),
            2.0 * (PI / 12.0).cos(),
            max_relative = 1e-12
        );
    }
}
