//! The XPBD time step (Macklin, Müller & Chentanez 2016) for a wall of
//! particles held by compliant constraints and pushed by a rigid body.
//!
//! Each constraint C(x) = 0 has a compliance α, the inverse of its
//! stiffness, so that its elastic energy is U = C²/(2α). Per step of length
//! Δt, with α̃ = α/Δt² and the Lagrange multiplier λ reset to zero, each
//! Gauss–Seidel pass updates every constraint by
//!
//! ```text
//! Δλ = (−C(x) − α̃ λ) / (Σ_k w_k |∇_k C|² + α̃),   x_k += w_k ∇_k C Δλ,   λ += Δλ,
//! ```
//!
//! with w_k the inverse mass of particle k (zero for a fixed one). With
//! enough passes a step converges to implicit Euler on the energy ΣU, so at
//! rest the wall satisfies the static equilibrium of that energy; the
//! `pbd-chain` case holds the step to the analytic static solution of a
//! hanging chain. Following Macklin et al. 2019 ("small steps"), a frame is
//! split into substeps with few passes each, which converges faster than
//! many passes in one step.
//!
//! Constraints, all with rest values taken from the undeformed wall:
//! - **distance** C = |x_i − x_j| − L0 along every edge;
//! - **bending** C = θ − θ0, the dihedral angle across every interior edge,
//!   with the gradient of Bridson, Marino & Fedkiw 2003;
//! - **area** C = A − A0 of every triangle;
//! - **attachment** C = |x_i − p| to a point p of the rigid body, with zero
//!   rest length: the paper's sewing constraints.
//!
//! Contacts with the rigid body are inequality constraints with zero
//! compliance, (x − p)·n ≥ δ against the tangent plane at the closest point
//! p (normal n, out of the body) found once per substep, with δ a small
//! margin.

use crate::mesh::surface::TriMesh;
use nalgebra::{Point3, Vector3};
use std::collections::HashMap;
use thiserror::Error;

/// The wall's particles.
#[derive(Clone, Debug)]
pub struct Particles {
    pub position: Vec<Point3<f64>>,
    pub velocity: Vec<Vector3<f64>>,
    /// 1/m [1/kg]; zero holds the particle fixed.
    pub inverse_mass: Vec<f64>,
}

impl Particles {
    /// Particles at rest at `position` with masses `mass`; a particle whose
    /// `free` entry is false is fixed.
    pub fn at_rest(position: Vec<Point3<f64>>, mass: &[f64], free: &[bool]) -> Particles {
        let inverse_mass = mass
            .iter()
            .zip(free)
            .map(|(&m, &f)| if f { 1.0 / m } else { 0.0 })
            .collect();
        Particles {
            velocity: vec![Vector3::zeros(); position.len()],
            position,
            inverse_mass,
        }
    }

    pub fn len(&self) -> usize {
        self.position.len()
    }

    pub fn is_empty(&self) -> bool {
        self.position.is_empty()
    }
}

/// C = |x_i − x_j| − L0.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Distance {
    pub ends: [usize; 2],
    pub rest: f64,
}

/// C = θ − θ0 for the dihedral angle θ across the hinge edge: the hinge
/// runs from `hinge[0]` to `hinge[1]` in the triangle
/// (hinge[0], hinge[1], wings[0]) and back in (hinge[1], hinge[0], wings[1]).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Bending {
    pub hinge: [usize; 2],
    pub wings: [usize; 2],
    pub rest: f64,
}

/// C = A − A0 for the triangle's area A.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Area {
    pub vertices: [usize; 3],
    pub rest: f64,
}

/// C = |x_i − p|: particle `vertex` sewn to the point `target` of the rigid
/// body (moved by the caller as the body moves).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Attachment {
    pub vertex: usize,
    pub target: Point3<f64>,
}

/// Compliances α of each kind, the inverse stiffnesses of U = C²/(2α), in
/// the units that make C²/α an energy: distance [m/N], bending [1/(N m)]
/// (per radian²), area [m³/N], attachment [m/N]. Zero makes a constraint
/// rigid.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Compliance {
    pub distance: f64,
    pub bending: f64,
    pub area: f64,
    pub attachment: f64,
}

/// The wall's constraints.
#[derive(Clone, Debug, PartialEq)]
pub struct Constraints {
    pub distance: Vec<Distance>,
    pub bending: Vec<Bending>,
    pub area: Vec<Area>,
    pub attachment: Vec<Attachment>,
    pub compliance: Compliance,
}

impl Constraints {
    /// Distance constraints on every edge, bending on every interior edge
    /// and area on every triangle of `mesh`, at their rest values in its
    /// current shape, leaving out those whose particles are all fixed
    /// (`free[k]` false): they can never move. Edges are visited in the
    /// order of the triangles, so the Gauss–Seidel order is a function of
    /// the mesh alone.
    pub fn of_surface(mesh: &TriMesh, free: &[bool], compliance: Compliance) -> Constraints {
        let x = &mesh.vertices;
        let any_free = |ids: &[usize]| ids.iter().any(|&i| free[i]);
        // Each directed edge's triangle and opposite vertex.
        let mut opposite: HashMap<(usize, usize), usize> = HashMap::new();
        for &[a, b, c] in &mesh.triangles {
            for (i, j, k) in [(a, b, c), (b, c, a), (c, a, b)] {
                opposite.insert((i, j), k);
            }
        }
        let mut distance = Vec::new();
        let mut bending = Vec::new();
        for &[a, b, c] in &mesh.triangles {
            for (i, j, k) in [(a, b, c), (b, c, a), (c, a, b)] {
                let back = opposite.get(&(j, i)).copied();
                // One record per undirected edge: the lower-to-higher
                // direction, or the only direction of a boundary edge.
                if back.is_some() && i > j {
                    continue;
                }
                if any_free(&[i, j]) {
                    distance.push(Distance {
                        ends: [i, j],
                        rest: (x[i] - x[j]).norm(),
                    });
                }
                if let Some(l) = back
                    && any_free(&[i, j, k, l])
                {
                    let hinge = [i, j];
                    let wings = [k, l];
                    let rest = dihedral(hinge.map(|v| x[v]), wings.map(|v| x[v])).0;
                    bending.push(Bending { hinge, wings, rest });
                }
            }
        }
        let area = mesh
            .triangles
            .iter()
            .filter(|t| any_free(&t[..]))
            .map(|&vertices| Area {
                vertices,
                rest: 0.5 * triangle_normal(vertices.map(|v| x[v])).norm(),
            })
            .collect();
        Constraints {
            distance,
            bending,
            area,
            attachment: Vec::new(),
            compliance,
        }
    }

    fn count(&self) -> usize {
        self.distance.len() + self.bending.len() + self.area.len() + self.attachment.len()
    }
}

/// A contact plane: the particle must stay on the side of `normal`,
/// (x − point)·normal ≥ margin.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Contact {
    pub point: Point3<f64>,
    pub normal: Vector3<f64>,
}

/// A rigid body the particles collide with.
pub trait Collider {
    /// The contact plane for a particle at `x`: the closest point of the
    /// body and its outward normal, or `None` when x is farther than
    /// `reach` outside the body.
    fn contact(&self, x: &Point3<f64>, reach: f64) -> Option<Contact>;
}

/// How a step advances.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Settings {
    /// The step Δt [s], split into `substeps`.
    pub time_step: f64,
    pub substeps: usize,
    /// Gauss–Seidel passes per substep.
    pub iterations: usize,
    /// The fraction of the velocity removed after each substep, in [0, 1):
    /// the damping that lets a quasi-static deformation settle.
    pub damping: f64,
    /// δ [m], the clearance contacts keep.
    pub margin: f64,
}

/// Why a step failed.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum PbdError {
    #[error("XPBD diverged: particle {particle} has a non-finite position after substep {substep}")]
    NonFinite { particle: usize, substep: usize },
}

/// Reusable storage of a step: the multipliers, the positions at the
/// start of the step and of the substep, the external forces and the
/// contacts, so a step allocates nothing once the sizes are reached.
#[derive(Clone, Debug, Default)]
pub struct Workspace {
    lambda: Vec<f64>,
    start: Vec<Point3<f64>>,
    previous: Vec<Point3<f64>>,
    force: Vec<Vector3<f64>>,
    contacts: Vec<(usize, Contact)>,
}

/// What a step did, for the run's record.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct StepReport {
    /// The largest distance a particle moved over the step [m].
    pub largest_motion: f64,
    /// Contacts active in the last substep.
    pub contacts: usize,
}

/// Advances the particles by one step of `settings.time_step` under the
/// external forces [N] that `force` adds per particle into a zeroed slice
/// (a pressure load, gravity) and the constraints, colliding with the
/// body of `collider`, whose list names the particles tested for contact.
pub fn step(
    particles: &mut Particles,
    constraints: &Constraints,
    force: &dyn Fn(&Particles, &mut [Vector3<f64>]),
    collider: Option<(&dyn Collider, &[usize])>,
    settings: &Settings,
    workspace: &mut Workspace,
) -> Result<StepReport, PbdError> {
    let dt = settings.time_step / settings.substeps as f64;
    workspace.start.clone_from(&particles.position);
    let mut report = StepReport::default();
    for substep in 0..settings.substeps {
        workspace.force.clear();
        workspace.force.resize(particles.len(), Vector3::zeros());
        force(particles, &mut workspace.force);
        workspace.previous.clone_from(&particles.position);
        for (k, f) in workspace.force.iter().enumerate() {
            let w = particles.inverse_mass[k];
            if w > 0.0 {
                particles.velocity[k] += dt * w * f;
                particles.position[k] += dt * particles.velocity[k];
            }
        }
        workspace.contacts.clear();
        if let Some((body, candidates)) = collider {
            let reach = settings.margin + dt * max_speed(particles, candidates) * 2.0;
            for &k in candidates {
                if particles.inverse_mass[k] > 0.0
                    && let Some(c) = body.contact(&particles.position[k], reach)
                {
                    workspace.contacts.push((k, c));
                }
            }
        }
        workspace.lambda.clear();
        workspace.lambda.resize(constraints.count(), 0.0);
        for _ in 0..settings.iterations {
            project(particles, constraints, dt, &mut workspace.lambda);
            for &(k, c) in &workspace.contacts {
                let gap = (particles.position[k] - c.point).dot(&c.normal) - settings.margin;
                if gap < 0.0 {
                    particles.position[k] -= gap * c.normal;
                }
            }
        }
        report.contacts = workspace.contacts.len();
        let keep = 1.0 - settings.damping;
        for k in 0..particles.len() {
            let x = particles.position[k];
            if !(x.x.is_finite() && x.y.is_finite() && x.z.is_finite()) {
                return Err(PbdError::NonFinite {
                    particle: k,
                    substep,
                });
            }
            if particles.inverse_mass[k] > 0.0 {
                particles.velocity[k] = keep * (x - workspace.previous[k]) / dt;
            }
        }
    }
    report.largest_motion = particles
        .position
        .iter()
        .zip(&workspace.start)
        .map(|(x, x0)| (x - x0).norm())
        .fold(0.0, f64::max);
    Ok(report)
}

fn max_speed(particles: &Particles, candidates: &[usize]) -> f64 {
    candidates
        .iter()
        .map(|&k| particles.velocity[k].norm())
        .fold(0.0, f64::max)
}

/// One Gauss–Seidel pass over every constraint, in a fixed order.
fn project(particles: &mut Particles, constraints: &Constraints, dt: f64, lambda: &mut [f64]) {
    let inverse_dt2 = 1.0 / (dt * dt);
    let alpha = constraints.compliance;
    let mut slot = 0;
    let x = &mut particles.position;
    let w = &particles.inverse_mass;
    for d in &constraints.distance {
        let [i, j] = d.ends;
        let delta = x[i] - x[j];
        let length = delta.norm();
        if length > 0.0 {
            let n = delta / length;
            let g = [n, -n];
            update(
                x,
                w,
                &[i, j],
                &g,
                length - d.rest,
                alpha.distance * inverse_dt2,
                &mut lambda[slot],
            );
        }
        slot += 1;
    }
    for b in &constraints.bending {
        let ids = [b.hinge[0], b.hinge[1], b.wings[0], b.wings[1]];
        let (theta, g) = dihedral(b.hinge.map(|v| x[v]), b.wings.map(|v| x[v]));
        if let Some(g) = g {
            let c = wrap_angle(theta - b.rest);
            update(
                x,
                w,
                &ids,
                &g,
                c,
                alpha.bending * inverse_dt2,
                &mut lambda[slot],
            );
        }
        slot += 1;
    }
    for a in &constraints.area {
        let corners = a.vertices.map(|v| x[v]);
        let normal = triangle_normal(corners);
        let twice = normal.norm();
        if twice > 0.0 {
            let n = normal / twice;
            let [p, q, r] = corners;
            let g = [
                0.5 * (q - r).cross(&n),
                0.5 * (r - p).cross(&n),
                0.5 * (p - q).cross(&n),
            ];
            update(
                x,
                w,
                &a.vertices,
                &g,
                0.5 * twice - a.rest,
                alpha.area * inverse_dt2,
                &mut lambda[slot],
            );
        }
        slot += 1;
    }
    for s in &constraints.attachment {
        let delta = x[s.vertex] - s.target;
        let length = delta.norm();
        if length > 0.0 {
            let g = [delta / length];
            update(
                x,
                w,
                &[s.vertex],
                &g,
                length,
                alpha.attachment * inverse_dt2,
                &mut lambda[slot],
            );
        }
        slot += 1;
    }
}

/// The XPBD update of one constraint with value `c`, gradients `g` on
/// particles `ids` and α̃ = `alpha_tilde`.
fn update(
    x: &mut [Point3<f64>],
    w: &[f64],
    ids: &[usize],
    g: &[Vector3<f64>],
    c: f64,
    alpha_tilde: f64,
    lambda: &mut f64,
) {
    let denominator: f64 = ids
        .iter()
        .zip(g)
        .map(|(&k, gk)| w[k] * gk.norm_squared())
        .sum::<f64>()
        + alpha_tilde;
    if denominator <= 0.0 {
        return;
    }
    let delta = (-c - alpha_tilde * *lambda) / denominator;
    *lambda += delta;
    for (&k, gk) in ids.iter().zip(g) {
        x[k] += w[k] * delta * gk;
    }
}

/// (b − a) × (c − a).
fn triangle_normal([a, b, c]: [Point3<f64>; 3]) -> Vector3<f64> {
    (b - a).cross(&(c - a))
}

/// An angle difference brought into (−π, π].
fn wrap_angle(a: f64) -> f64 {
    use std::f64::consts::{PI, TAU};
    let r = a.rem_euclid(TAU);
    if r > PI { r - TAU } else { r }
}

/// The signed dihedral angle θ across the hinge x0 → x1 between the
/// triangles (x0, x1, x2) and (x1, x0, x3), zero when they are coplanar
/// (flat), and its gradient with respect to (x0, x1, x2, x3) (Bridson,
/// Marino & Fedkiw 2003, eq. 3), `None` when a triangle is degenerate.
///
/// With e = x1 − x0 and the unnormalised normals n_A = e × (x2 − x0),
/// n_B = (x3 − x0) × e:
///
/// ```text
/// ∂θ/∂x2 = −|e| n_A/|n_A|²,   ∂θ/∂x3 = −|e| n_B/|n_B|²,
/// ∂θ/∂x0 = (x1 − x2)·e/|e| n_A/|n_A|² + (x1 − x3)·e/|e| n_B/|n_B|²,
/// ∂θ/∂x1 = (x2 − x0)·e/|e| n_A/|n_A|² + (x3 − x0)·e/|e| n_B/|n_B|²,
/// ```
///
/// which sum to zero (a translation leaves θ unchanged). A unit test
/// checks them against finite differences.
pub(crate) fn dihedral(
    [x0, x1]: [Point3<f64>; 2],
    [x2, x3]: [Point3<f64>; 2],
) -> (f64, Option<[Vector3<f64>; 4]>) {
    let e = x1 - x0;
    let n_a = e.cross(&(x2 - x0));
    let n_b = (x3 - x0).cross(&e);
    let (la, lb, le) = (n_a.norm_squared(), n_b.norm_squared(), e.norm());
    if la == 0.0 || lb == 0.0 || le == 0.0 {
        return (0.0, None);
    }
    let (ua, ub) = (n_a / la.sqrt(), n_b / lb.sqrt());
    let theta = f64::atan2(ua.cross(&ub).dot(&(e / le)), ua.dot(&ub));
    let (ga, gb) = (n_a / la, n_b / lb);
    let gradient = [
        ((x1 - x2).dot(&e) / le) * ga + ((x1 - x3).dot(&e) / le) * gb,
        ((x2 - x0).dot(&e) / le) * ga + ((x3 - x0).dot(&e) / le) * gb,
        -le * ga,
        -le * gb,
    ];
    (theta, Some(gradient))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The analytic gradient of the dihedral angle matches central
    /// differences to 1e-6 relative (the O(h²) truncation at h = 1e-6).
    #[test]
    fn dihedral_gradient_matches_finite_differences() {
        let x = [
            Point3::new(0.1, -0.2, 0.05),
            Point3::new(1.0, 0.1, -0.1),
            Point3::new(0.4, 0.9, 0.3),
            Point3::new(0.6, -0.7, 0.45),
        ];
        let theta = |x: &[Point3<f64>; 4]| dihedral([x[0], x[1]], [x[2], x[3]]).0;
        let (_, g) = dihedral([x[0], x[1]], [x[2], x[3]]);
        let g = g.unwrap();
        let h = 1e-6;
        for k in 0..4 {
            for axis in 0..3 {
                let mut plus = x;
                let mut minus = x;
                plus[k][axis] += h;
                minus[k][axis] -= h;
                let fd = (theta(&plus) - theta(&minus)) / (2.0 * h);
                assert!(
                    (fd - g[k][axis]).abs() < 1e-6 * (1.0 + fd.abs()),
                    "vertex {k} axis {axis}: {fd} against {}",
                    g[k][axis]
                );
            }
        }
    }

    /// A flat pair has θ = 0; folding the wing up by 30° about the hinge
    /// gives |θ| = 30°.
    #[test]
    fn dihedral_angle_of_a_fold() {
        let hinge = [Point3::origin(), Point3::new(1.0, 0.0, 0.0)];
        let flat = dihedral(
            hinge,
            [Point3::new(0.5, 1.0, 0.0), Point3::new(0.5, -1.0, 0.0)],
        )
        .0;
        assert!(flat.abs() < 1e-15);
        let a = 30f64.to_radians();
        let folded = Point3::new(0.5, -a.cos(), a.sin());
        let theta = dihedral(hinge, [Point3::new(0.5, 1.0, 0.0), folded]).0;
        assert!((theta.abs() - a).abs() < 1e-12, "{theta}");
    }

    /// A chain of n unit masses hanging from a fixed particle, springs of
    /// stiffness k = 1/α: at rest spring j carries (n − j + 1) m g, so the
    /// tip hangs at −n L0 − m g n(n + 1)/(2k). One Gauss–Seidel pass per
    /// substep leaves an error that falls as Δt² (Macklin et al. 2019):
    /// halving the substep divides it by 4 (to ±5 %), and the `pbd-chain`
    /// case measures the order; enough passes per step remove it.
    #[test]
    fn hanging_chain_reaches_its_static_solution() {
        let tip = |substeps: usize, iterations: usize| {
            let (n, m, k, l0, g) = (10, 0.1, 100.0, 0.1, 9.81);
            let x = (0..=n)
                .map(|i| Point3::new(0.0, 0.0, -(i as f64) * l0))
                .collect();
            let free: Vec<bool> = (0..=n).map(|i| i > 0).collect();
            let mut p = Particles::at_rest(x, &vec![m; n + 1], &free);
            let c = Constraints {
                distance: (0..n)
                    .map(|i| Distance {
                        ends: [i, i + 1],
                        rest: l0,
                    })
                    .collect(),
                bending: vec![],
                area: vec![],
                attachment: vec![],
                compliance: Compliance {
                    distance: 1.0 / k,
                    bending: 0.0,
                    area: 0.0,
                    attachment: 0.0,
                },
            };
            let settings = Settings {
                time_step: 1.0 / 60.0,
                substeps,
                iterations,
                damping: 0.02 / substeps as f64,
                margin: 0.0,
            };
            let mut w = Workspace::default();
            let gravity =
                |_: &Particles, f: &mut [Vector3<f64>]| f.fill(Vector3::new(0.0, 0.0, -m * g));
            for _ in 0..6000 {
                step(&mut p, &c, &gravity, None, &settings, &mut w).unwrap();
            }
            let stretch = m * g * (n * (n + 1)) as f64 / (2.0 * k);
            let exact = -(n as f64) * l0 - stretch;
            (p.position[n].z - exact).abs() / stretch
        };
        assert!(tip(1, 32) < 1e-12, "{}", tip(1, 32));
        for substeps in [4, 8, 16] {
            let ratio = tip(substeps, 1) / tip(2 * substeps, 1);
            assert!(
                (ratio - 4.0).abs() < 0.2,
                "{substeps} substeps: ratio {ratio}"
            );
        }
    }

    /// The area gradient used in `project` matches finite differences.
    #[test]
    fn area_gradient_matches_finite_differences() {
        let t = [
            Point3::new(0.0, 0.0, 0.0),
            Point3::new(1.0, 0.2, 0.1),
            Point3::new(0.3, 0.8, -0.2),
        ];
        let area = |t: &[Point3<f64>; 3]| 0.5 * triangle_normal(*t).norm();
        let n = triangle_normal(t).normalize();
        let [p, q, r] = t;
        let g = [
            0.5 * (q - r).cross(&n),
            0.5 * (r - p).cross(&n),
            0.5 * (p - q).cross(&n),
        ];
        let h = 1e-6;
        for k in 0..3 {
            for axis in 0..3 {
                let (mut plus, mut minus) = (t, t);
                plus[k][axis] += h;
                minus[k][axis] -= h;
                let fd = (area(&plus) - area(&minus)) / (2.0 * h);
                assert!((fd - g[k][axis]).abs() < 1e-8, "vertex {k} axis {axis}");
            }
        }
    }
}
