//! Contact between bodies and with rigid tools, as penalty forces that
//! enter the residual and the consistent tangent of the Newton solvers.
//!
//! Three interactions, each built from one *contact element*: a slave node
//! s against the points it may touch, with a gap g(x) (negative when they
//! overlap), its gradient ∇g and Hessian ∇²g over the element's nodes, and
//! coefficients c_j that give the slip of s relative to what it touches,
//! Δ = Σ c_j (u_j − u_j^n), since the last committed step n:
//! - [`Interaction::Obstacle`]: surface nodes against a rigid plane or
//!   cylinder ([`obstacle`]); the element is the node alone, c = (1).
//! - [`Interaction::Surface`]: penalty node-to-surface contact between
//!   deformable bodies: slave nodes against the closest master triangle
//!   (found over a BVH, [`surface`]); g is the distance to its plane
//!   ([`node_to_surface`]), c = (1, −N1, −N2, −N3).
//! - [`Interaction::Sphere`]: the sphere model of the deployment paper
//!   (000, "Contacts"): a sphere of radius r around each host vertex, and
//!   a spring between it and any guest vertex inside ([`sphere`]);
//!   g = |x_b − x_a| − r, c = (1, −1).
//!
//! With penalty k_N [N/m] (ε_N times the slave's tributary area, or the
//! sphere spring's stiffness) an active element (g ≤ 0: a node exactly on
//! the surface is active with zero force, so bodies that start touching
//! are held from the first iteration) carries the normal
//! force f_N = −k_N g and adds to the internal force and tangent
//!   r = k_N g ∇g,  K = k_N (∇g ⊗ ∇g + g ∇²g),
//! the exact derivatives of the energy ½ k_N g². Friction adds the
//! tangential force f_T of the Coulomb return mapping ([`friction`]) with
//! trial f_T^tr = P f_T^n − k_T P Δ, P = I − n⊗n, as the internal force
//! −c_j f_T on node j. Its linearisation is complete: it includes the
//! turning of n (the obstacle's curvature, the sphere pair's direction,
//! the master triangle's rotation) and, for node-to-surface contact, the
//! motion of the slave's projection over the master (∂N_i/∂x).
//!
//! The contact keeps two pieces of state between steps: the committed
//! history (displacement and tangential force of every contact, updated by
//! [`Contact::commit`] when a step has converged, like a material's plastic
//! strain) and the load factor that drives moving obstacles. Both sit
//! behind interior mutability so a [`crate::fem::solid::Solid`] can share
//! the contact with the parallel code that evaluates it; they change only
//! between Newton solves.

pub mod friction;
pub mod node_to_surface;
pub mod obstacle;
pub mod sphere;
pub mod surface;

use crate::mesh::TetMesh;
use friction::Coulomb;
use nalgebra::{DMatrix, Matrix3, Vector3};
use obstacle::Obstacle;
use sphere::SphereModel;
use std::collections::BTreeMap;
use std::sync::Mutex;
use std::sync::atomic::{AtomicU64, Ordering};
use surface::ContactSurface;

/// How far beyond its closest triangle (in barycentric coordinates) a
/// slave node keeps that triangle's plane as its contact: a node on the
/// master's boundary edge (the corner of a block on a block) would
/// otherwise switch in and out with the rounding of its projection, and
/// Newton would chatter.
const EDGE_TOLERANCE: f64 = 1e-2;

/// Penalty parameters of a node-to-obstacle or node-to-surface pair.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Penalty {
    /// ε_N [Pa/m]: contact pressure per unit penetration.
    pub normal: f64,
    /// ε_T [Pa/m]: tangential traction per unit slip while sticking.
    pub tangential: f64,
    pub friction: Coulomb,
}

/// One kind of contact between named parts of the mesh.
pub enum Interaction {
    /// The nodes of `surface` against a rigid obstacle.
    Obstacle {
        surface: ContactSurface,
        obstacle: Obstacle,
        penalty: Penalty,
    },
    /// The nodes of `slave` against the triangles of `master`, looked for
    /// within `search_distance` [m] of each slave node.
    Surface {
        slave: ContactSurface,
        master: ContactSurface,
        penalty: Penalty,
        search_distance: f64,
    },
    Sphere(SphereModel),
}

/// An active contact at one evaluation.
#[derive(Clone, Debug, PartialEq)]
pub struct ContactPoint {
    /// Index of the interaction in [`Contact::interactions`].
    pub interaction: usize,
    /// The slave (guest) node.
    pub node: usize,
    /// What it touches: a master triangle (index into the master surface),
    /// a host vertex, or `None` for an obstacle.
    pub other: Option<usize>,
    /// g [m] (negative: overlap).
    pub gap: f64,
    /// n, from what it touches towards the slave node.
    pub normal: Vector3<f64>,
    /// f_N ≥ 0 [N], acting on the slave node along n.
    pub normal_force: f64,
    /// f_T [N] on the slave node.
    pub tangential_force: Vector3<f64>,
    /// The slave node's tributary area [m²] (`None` for the sphere model,
    /// whose springs carry no area).
    pub area: Option<f64>,
    pub slipping: bool,
}

impl ContactPoint {
    /// The contact pressure f_N / A [Pa], where the node has an area.
    pub fn pressure(&self) -> Option<f64> {
        self.area.map(|a| self.normal_force / a)
    }
}

/// The tangential force of every contact, keyed by (interaction, slave,
/// host) with `usize::MAX` where there is no host.
type Tangential = BTreeMap<(usize, usize, usize), Vector3<f64>>;

/// What the contact contributes at one displacement.
#[derive(Clone, Debug)]
pub struct ContactEvaluation {
    /// Added to the internal force, full dof vector [N].
    pub force: Vec<f64>,
    /// ½ Σ k_N g² [J] when frictionless; `None` with friction (the
    /// tangential work is path dependent).
    pub energy: Option<f64>,
    /// Tangent blocks over the listed nodes (3 dofs each), when asked for.
    pub blocks: Vec<(Vec<usize>, DMatrix<f64>)>,
    /// False when a slipping contact makes the tangent unsymmetric.
    pub symmetric: bool,
    pub points: Vec<ContactPoint>,
    /// The tangential forces this state would commit.
    tangential: Tangential,
}

impl ContactEvaluation {
    /// Σ f_N over the active contacts of `interaction` [N].
    pub fn total_normal_force(&self, interaction: usize) -> f64 {
        self.points
            .iter()
            .filter(|p| p.interaction == interaction)
            .map(|p| p.normal_force)
            .sum()
    }

    /// The force the contact exerts on each node (the negative of
    /// [`Self::force`]), full dof vector [N]: the VTU field.
    pub fn nodal_force(&self) -> Vec<f64> {
        self.force.iter().map(|f| -f).collect()
    }
}

/// Everything a [`crate::fem::solid::Solid`] needs to add contact.
pub struct Contact {
    pub interactions: Vec<Interaction>,
    committed: Mutex<(Vec<f64>, Tangential)>,
    load_factor: AtomicU64,
}

/// One contact element before assembly.
struct Element {
    nodes: Vec<usize>,
    /// Slip coefficients c_j.
    slip: Vec<f64>,
    gap: f64,
    normal: Vector3<f64>,
    gradient: Vec<f64>,
    /// ∇²g (3m × 3m), `None` when zero.
    hessian: Option<DMatrix<f64>>,
    /// ∂n/∂x_j per node, `None` where n is constant.
    normal_derivative: Option<Vec<Matrix3<f64>>>,
    /// ∂c_j/∂x_b (row j, columns 3b..3b+3), `None` where c is constant.
    slip_derivative: Option<DMatrix<f64>>,
    /// k_N and k_T [N/m].
    normal_stiffness: f64,
    tangential_stiffness: f64,
    friction: Coulomb,
    area: Option<f64>,
    other: Option<usize>,
    host: usize,
}

/// ∂n/∂x_j of a triangle's unit normal n = a/|a|, a = e1 × e2,
/// e1 = x2 − x1, e2 = x3 − x1, for the element's nodes (slave, x1, x2, x3):
/// ∂n = (I − n⊗n)/|a| ∂a with ∂a/∂x1 = [e2 − e1]×, ∂a/∂x2 = −[e2]×,
/// ∂a/∂x3 = [e1]×, and nothing for the slave.
fn face_normal_derivative(x: &[nalgebra::Point3<f64>; 3]) -> Vec<Matrix3<f64>> {
    let (e1, e2) = (x[1] - x[0], x[2] - x[0]);
    let a = e1.cross(&e2);
    let n = a / a.norm();
    let project = (Matrix3::identity() - n * n.transpose()) / a.norm();
    vec![
        Matrix3::zeros(),
        project * (e2 - e1).cross_matrix(),
        -project * e2.cross_matrix(),
        project * e1.cross_matrix(),
    ]
}

/// ∂c_j/∂x_b of the slip coefficients c = (1, −N1, −N2, −N3): from
/// ∂g/∂x_i = −N_i n and n·∂n = 0, ∂N_i/∂x_b = −nᵀ ∂²g/∂x_i∂x_b.
fn barycentric_derivative(g: &node_to_surface::NormalGap) -> DMatrix<f64> {
    DMatrix::from_fn(4, 12, |j, col| {
        if j == 0 {
            0.0
        } else {
            (0..3)
                .map(|r| g.normal[r] * g.hessian[(3 * j + r, col)])
                .sum()
        }
    })
}

impl Contact {
    pub fn new(interactions: Vec<Interaction>) -> Self {
        Self {
            interactions,
            committed: Mutex::new((Vec::new(), Tangential::new())),
            load_factor: AtomicU64::new(0.0f64.to_bits()),
        }
    }

    /// Sets the load factor t that moving obstacles follow (statics sets
    /// it before each step of a path).
    pub fn set_load_factor(&self, t: f64) {
        self.load_factor.store(t.to_bits(), Ordering::Relaxed);
    }

    pub fn load_factor(&self) -> f64 {
        f64::from_bits(self.load_factor.load(Ordering::Relaxed))
    }

    /// Node groups the tangent may couple, for the sparsity pattern: those
    /// of the current active set.
    pub fn couplings(evaluation: &ContactEvaluation) -> impl Iterator<Item = &[usize]> {
        evaluation
            .blocks
            .iter()
            .map(|(nodes, _)| nodes.as_slice())
            .filter(|nodes| nodes.len() > 1)
    }

    /// Makes the state of `evaluation`, at displacement `u`, the committed
    /// history the next step's friction starts from.
    pub fn commit(&self, evaluation: &ContactEvaluation, u: &[f64]) {
        let mut committed = self.committed.lock().expect("contact history lock");
        committed.0 = u.to_vec();
        committed.1 = evaluation.tangential.clone();
    }

    /// The contact forces at displacement `u` (and their tangent blocks
    /// when `tangent`).
    pub fn evaluate(&self, mesh: &TetMesh, u: &[f64], tangent: bool) -> ContactEvaluation {
        let t = self.load_factor();
        let position =
            |n: usize| mesh.nodes[n] + Vector3::new(u[3 * n], u[3 * n + 1], u[3 * n + 2]);
        let mut elements = Vec::new();
        for (i, interaction) in self.interactions.iter().enumerate() {
            match interaction {
                Interaction::Obstacle {
                    surface,
                    obstacle,
                    penalty,
                } => {
                    for (&node, &area) in surface.nodes.iter().zip(&surface.areas) {
                        let Some(p) = obstacle.proximity(&position(node), t) else {
                            continue;
                        };
                        if p.gap > 0.0 {
                            continue;
                        }
                        let curvature = p.curvature;
                        elements.push((
                            i,
                            Element {
                                nodes: vec![node],
                                slip: vec![1.0],
                                gap: p.gap,
                                normal: p.normal,
                                gradient: p.normal.as_slice().to_vec(),
                                hessian: (curvature != Matrix3::zeros())
                                    .then(|| DMatrix::from_fn(3, 3, |r, c| curvature[(r, c)])),
                                normal_derivative: Some(vec![curvature]),
                                slip_derivative: None,
                                normal_stiffness: penalty.normal * area,
                                tangential_stiffness: penalty.tangential * area,
                                friction: penalty.friction,
                                area: Some(area),
                                other: None,
                                host: usize::MAX,
                            },
                        ));
                    }
                }
                Interaction::Surface {
                    slave,
                    master,
                    penalty,
                    search_distance,
                } => {
                    let search = master.search(mesh, u, *search_distance);
                    for (&node, &area) in slave.nodes.iter().zip(&slave.areas) {
                        let xs = position(node);
                        let Some(projection) = search.closest(xs, *search_distance, Some(node))
                        else {
                            continue;
                        };
                        let triangle = master.triangles[projection.triangle];
                        let x = triangle.map(position);
                        let g = node_to_surface::normal_gap(&xs, [&x[0], &x[1], &x[2]]);
                        if g.gap > 0.0 || g.barycentric.iter().any(|&b| b < -EDGE_TOLERANCE) {
                            continue;
                        }
                        let mut nodes = vec![node];
                        nodes.extend_from_slice(&triangle);
                        let mut slip = vec![1.0];
                        slip.extend(g.barycentric.iter().map(|b| -b));
                        elements.push((
                            i,
                            Element {
                                nodes,
                                slip,
                                gap: g.gap,
                                normal: g.normal,
                                gradient: g.gradient.as_slice().to_vec(),
                                hessian: Some(DMatrix::from_fn(12, 12, |r, c| g.hessian[(r, c)])),
                                normal_derivative: Some(face_normal_derivative(&x)),
                                slip_derivative: Some(barycentric_derivative(&g)),
                                normal_stiffness: penalty.normal * area,
                                tangential_stiffness: penalty.tangential * area,
                                friction: penalty.friction,
                                area: Some(area),
                                other: Some(projection.triangle),
                                host: usize::MAX,
                            },
                        ));
                    }
                }
                Interaction::Sphere(model) => {
                    for pair in model.overlaps(&|n| position(n)) {
                        let e = pair.direction;
                        let g = (Matrix3::identity() - e * e.transpose()) / pair.distance;
                        elements.push((
                            i,
                            Element {
                                nodes: vec![pair.guest, pair.host],
                                slip: vec![1.0, -1.0],
                                gap: pair.distance - model.radius,
                                normal: e,
                                gradient: vec![e.x, e.y, e.z, -e.x, -e.y, -e.z],
                                hessian: Some(DMatrix::from_fn(6, 6, |r, c| {
                                    let sign = if (r < 3) == (c < 3) { 1.0 } else { -1.0 };
                                    sign * g[(r % 3, c % 3)]
                                })),
                                normal_derivative: Some(vec![g, -g]),
                                slip_derivative: None,
                                normal_stiffness: model.stiffness,
                                tangential_stiffness: model.stiffness,
                                friction: model.friction,
                                area: None,
                                other: Some(pair.host),
                                host: pair.host,
                            },
                        ));
                    }
                }
            }
        }
        let committed = self.committed.lock().expect("contact history lock");
        let (committed_u, committed_t) = (&committed.0, &committed.1);
        let mut out = ContactEvaluation {
            force: vec![0.0; u.len()],
            energy: Some(0.0),
            blocks: Vec::new(),
            symmetric: true,
            points: Vec::with_capacity(elements.len()),
            tangential: Tangential::new(),
        };
        for (i, element) in elements {
            let key = (i, element.nodes[0], element.host);
            let m = element.nodes.len();
            let kn = element.normal_stiffness;
            let normal_force = -kn * element.gap;
            let gradient = &element.gradient;
            for (d, g) in gradient.iter().enumerate() {
                out.force[3 * element.nodes[d / 3] + d % 3] += kn * element.gap * g;
            }
            out.energy = out.energy.map(|w| w + 0.5 * kn * element.gap * element.gap);
            // Friction.
            let n = element.normal;
            let projector = Matrix3::identity() - n * n.transpose();
            let moved: Vec<Vector3<f64>> = element
                .nodes
                .iter()
                .map(|&node| {
                    Vector3::from_fn(|d, _| {
                        u[3 * node + d] - committed_u.get(3 * node + d).copied().unwrap_or(0.0)
                    })
                })
                .collect();
            let slip: Vector3<f64> = moved.iter().zip(&element.slip).map(|(m, &c)| m * c).sum();
            let old = committed_t
                .get(&key)
                .copied()
                .unwrap_or_else(Vector3::zeros);
            let kt = element.tangential_stiffness;
            let trial = projector * old - projector * slip * kt;
            let returned = element.friction.return_map(trial, normal_force);
            let tangential = if element.friction.coefficient > 0.0 {
                returned.force
            } else {
                Vector3::zeros()
            };
            if element.friction.coefficient > 0.0 {
                out.energy = None;
                out.tangential.insert(key, tangential);
                for (&node, &c) in element.nodes.iter().zip(&element.slip) {
                    for d in 0..3 {
                        out.force[3 * node + d] -= c * tangential[d];
                    }
                }
            }
            if tangent {
                let mut k = DMatrix::from_fn(3 * m, 3 * m, |r, c| kn * gradient[r] * gradient[c]);
                if let Some(h) = &element.hessian {
                    k += h * (kn * element.gap);
                }
                if element.friction.coefficient > 0.0 {
                    // With w = f_T^n − k_T Δ, tr = P w and
                    // ∂tr/∂x_b = −((n·w) I + n⊗w) ∂n/∂x_b − k_T P c_b;
                    // ∂f_T/∂x_b = (∂f_T/∂tr) ∂tr/∂x_b + (∂f_T/∂f_N)(−k_N ∇g_b)ᵀ.
                    let w = old - slip * kt;
                    let turn = Matrix3::identity() * n.dot(&w) + n * w.transpose();
                    for (b, &cb) in element.slip.iter().enumerate() {
                        let grad_b =
                            Vector3::new(gradient[3 * b], gradient[3 * b + 1], gradient[3 * b + 2]);
                        // ∂Δ/∂x_b = c_b I + Σ_j Δx_j ⊗ ∂c_j/∂x_b.
                        let mut d_slip = Matrix3::identity() * cb;
                        if let Some(dc) = &element.slip_derivative {
                            for (j, m) in moved.iter().enumerate() {
                                d_slip += m * dc.fixed_view::<1, 3>(j, 3 * b);
                            }
                        }
                        let mut d_trial = projector * d_slip * (-kt);
                        if let Some(dn) = &element.normal_derivative {
                            d_trial -= turn * dn[b];
                        }
                        let d_ft = returned.d_trial * d_trial
                            + returned.d_normal * (grad_b.transpose() * -kn);
                        // r_a = −c_a f_T.
                        for (a, &ca) in element.slip.iter().enumerate() {
                            let mut block = d_ft * ca;
                            if let Some(dc) = &element.slip_derivative {
                                block += tangential * dc.fixed_view::<1, 3>(a, 3 * b);
                            }
                            for r in 0..3 {
                                for c in 0..3 {
                                    k[(3 * a + r, 3 * b + c)] -= block[(r, c)];
                                }
                            }
                        }
                    }
                    out.symmetric &= !returned.slipping;
                }
                out.blocks.push((element.nodes.clone(), k));
            }
            out.points.push(ContactPoint {
                interaction: i,
                node: element.nodes[0],
                other: element.other,
                gap: element.gap,
                normal: n,
                normal_force,
                tangential_force: tangential,
                area: element.area,
                slipping: element.friction.coefficient > 0.0 && returned.slipping,
            });
        }
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::mesh::TagRef;
    use crate::mesh::generate::{cuboid, union, unit_box};
    use nalgebra::{Point3, Unit};
    use obstacle::Side;

    fn surface(mesh: &TetMesh, name: &str) -> ContactSurface {
        ContactSurface::from_tag(
            mesh,
            mesh.resolve_tag(2, &TagRef::Name(name.into())).unwrap(),
        )
        .unwrap()
    }

    fn penalty(friction: f64) -> Penalty {
        Penalty {
            normal: 300.0,
            tangential: 200.0,
            friction: Coulomb {
                coefficient: friction,
            },
        }
    }

    /// The assembled contact tangent as a dense matrix over all dofs.
    fn dense(evaluation: &ContactEvaluation, n: usize) -> DMatrix<f64> {
        let mut k = DMatrix::zeros(n, n);
        for (nodes, block) in &evaluation.blocks {
            for (a, &na) in nodes.iter().enumerate() {
                for (b, &nb) in nodes.iter().enumerate() {
                    for r in 0..3 {
                        for c in 0..3 {
                            k[(3 * na + r, 3 * nb + c)] += block[(3 * a + r, 3 * b + c)];
                        }
                    }
                }
            }
        }
        k
    }

    /// The tangent is the derivative of the contact force at fixed history
    /// (central differences, step 1e-7 on unit lengths: truncation ~1e-14,
    /// rounding ~1e-8 of the largest entry), and the energy's gradient is
    /// the force where there is an energy. Returns the evaluation at `u`.
    fn check_consistency(contact: &Contact, mesh: &TetMesh, u: &[f64]) -> ContactEvaluation {
        let at = contact.evaluate(mesh, u, true);
        assert!(!at.points.is_empty(), "the test needs active contacts");
        let k = dense(&at, u.len());
        let scale = k.amax();
        let h = 1e-7;
        for d in 0..u.len() {
            let mut plus = u.to_vec();
            let mut minus = u.to_vec();
            plus[d] += h;
            minus[d] -= h;
            let (fp, fm) = (
                contact.evaluate(mesh, &plus, false),
                contact.evaluate(mesh, &minus, false),
            );
            for r in 0..u.len() {
                let fd = (fp.force[r] - fm.force[r]) / (2.0 * h);
                assert!(
                    (k[(r, d)] - fd).abs() <= 1e-6 * scale,
                    "K[{r}, {d}] = {:e}, difference quotient {fd:e}",
                    k[(r, d)]
                );
            }
            if let (Some(wp), Some(wm)) = (fp.energy, fm.energy) {
                let fd = (wp - wm) / (2.0 * h);
                assert!(
                    (at.force[d] - fd).abs()
                        <= 1e-6 * at.force.iter().fold(0.0f64, |m, f| m.max(f.abs()))
                );
            }
        }
        at
    }

    /// A displacement that presses the bottom of a unit box into z < 0
    /// and drags its nodes sideways by different amounts.
    fn pressed_and_dragged(mesh: &TetMesh) -> Vec<f64> {
        (0..mesh.n_nodes())
            .flat_map(|n| {
                let x = mesh.nodes[n];
                [0.02 + 0.03 * x.y, -0.01 * x.x, -0.05 - 0.02 * x.x * x.y]
            })
            .collect()
    }

    #[test]
    fn obstacle_contact_with_stick_and_slip_has_the_consistent_tangent() {
        let mesh = unit_box(2);
        for (obstacle, name) in [
            (
                Obstacle::Plane {
                    point: Point3::origin(),
                    normal: Unit::new_normalize(Vector3::new(0.1, 0.0, 1.0)),
                },
                "z0",
            ),
            (
                Obstacle::Cylinder {
                    centre: Point3::new(0.5, 0.5, 0.0),
                    axis: Vector3::z_axis(),
                    radius: [0.55, 0.55],
                    side: Side::Inside,
                },
                "x1",
            ),
        ] {
            for mu in [0.0, 0.2, 5.0] {
                let contact = Contact::new(vec![Interaction::Obstacle {
                    surface: surface(&mesh, name),
                    obstacle,
                    penalty: penalty(mu),
                }]);
                let at = check_consistency(&contact, &mesh, &pressed_and_dragged(&mesh));
                if name == "z0" && mu == 0.2 {
                    assert!(at.points.iter().any(|p| p.slipping), "some nodes slip");
                    assert!(!at.symmetric);
                }
                if mu == 5.0 {
                    assert!(at.points.iter().any(|p| !p.slipping), "some nodes stick");
                }
            }
        }
    }

    /// Slipping contacts carry exactly μ f_N; the committed force is where
    /// the next step's trial starts.
    #[test]
    fn slipping_contacts_carry_mu_times_the_normal_force() {
        let mesh = unit_box(2);
        let contact = Contact::new(vec![Interaction::Obstacle {
            surface: surface(&mesh, "z0"),
            obstacle: Obstacle::Plane {
                point: Point3::origin(),
                normal: Vector3::z_axis(),
            },
            penalty: penalty(0.2),
        }]);
        let u = pressed_and_dragged(&mesh);
        let at = contact.evaluate(&mesh, &u, false);
        for p in at.points.iter().filter(|p| p.slipping) {
            approx::assert_relative_eq!(
                p.tangential_force.norm(),
                0.2 * p.normal_force,
                max_relative = 1e-12
            );
            assert!(p.tangential_force.dot(&p.normal).abs() < 1e-12);
        }
        // Committed, the same displacement is no further slip: the
        // tangential force stays, its magnitude at most μ f_N.
        contact.commit(&at, &u);
        let again = contact.evaluate(&mesh, &u, false);
        for (p, q) in at.points.iter().zip(&again.points) {
            approx::assert_relative_eq!(p.tangential_force, q.tangential_force, epsilon = 1e-12);
            assert!(!q.slipping || p.slipping);
        }
    }

    /// Two boxes, the upper one's bottom pressed into the lower one's top.
    fn stacked() -> TetMesh {
        let lower = unit_box(2);
        let upper = cuboid([0.1, 0.15, 0.97], [0.8, 0.7, 0.5], [3, 2, 1]);
        union(&lower, &upper, 10, "upper.")
    }

    #[test]
    fn node_to_surface_contact_has_the_consistent_tangent() {
        let mesh = stacked();
        let u: Vec<f64> = (0..mesh.n_nodes())
            .flat_map(|n| {
                let x = mesh.nodes[n];
                [0.01 * x.z * x.y, 0.004 * x.x, -0.01 * x.z + 0.005 * x.x]
            })
            .collect();
        let surfaces = |mu: f64| {
            Contact::new(vec![Interaction::Surface {
                slave: surface(&mesh, "upper.z0"),
                master: surface(&mesh, "z1"),
                penalty: penalty(mu),
                search_distance: 0.2,
            }])
        };
        let at = check_consistency(&surfaces(0.0), &mesh, &u);
        // Newton's third law: the forces on the two bodies cancel.
        let total: Vector3<f64> = (0..mesh.n_nodes())
            .map(|n| Vector3::new(at.force[3 * n], at.force[3 * n + 1], at.force[3 * n + 2]))
            .sum();
        assert!(total.norm() < 1e-12 * at.force.iter().fold(0.0f64, |m, f| m.max(f.abs())));
        // With friction, on a master that translates and on one that
        // deforms under the sliding slave.
        let lower = unit_box(2).n_nodes();
        let translated: Vec<f64> = (0..mesh.n_nodes())
            .flat_map(|n| {
                let x = mesh.nodes[n];
                if n < lower {
                    [0.003, -0.002, 0.001]
                } else {
                    [0.03 * x.y * x.x, 0.01 * x.x, -0.01 * x.z + 0.005 * x.x]
                }
            })
            .collect();
        for mu in [0.05, 3.0] {
            check_consistency(&surfaces(mu), &mesh, &translated);
            check_consistency(&surfaces(mu), &mesh, &u);
        }
    }

    #[test]
    fn the_sphere_model_has_the_consistent_tangent() {
        let mesh = stacked();
        let lower_top: Vec<usize> = mesh.nodes_where(|x| x.z == 1.0);
        let upper_bottom: Vec<usize> = mesh.nodes_where(|x| (x.z - 0.97).abs() < 1e-12);
        let u = vec![0.001; 3 * mesh.n_nodes()];
        for mu in [0.0, 0.1] {
            let model = SphereModel::new(
                &mesh,
                lower_top.clone(),
                upper_bottom.clone(),
                0.3,
                50.0,
                Coulomb { coefficient: mu },
            );
            let contact = Contact::new(vec![Interaction::Sphere(model)]);
            let mut dragged = u.clone();
            for &n in &upper_bottom {
                dragged[3 * n] += 0.02;
            }
            check_consistency(&contact, &mesh, &dragged);
        }
    }
}
