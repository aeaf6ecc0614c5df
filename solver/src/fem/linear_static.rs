//! Linear elastostatics with P1 tetrahedra: find u with u = g on Γ_D and
//! ∫ ε(v) : C : ε(u) dV = ∫ v · b dV + ∫_Γ_N v · t dA for all admissible v.
//!
//! This is the driver the harness calls: it checks the mesh, assembles,
//! solves, and returns the displacement with the effort and time each stage
//! took. Materials are given per tetrahedron, so regions of different tags
//! can carry different materials.

use super::assembly::{assemble, node_graph};
use super::dofs::DofMap;
use super::linear_elastic::LinearElastic;
use super::linear_solver::{LinearSolver, SolveError, SolveStats, solve_ordered};
use super::load::{BodyForce, LoadError, TractionField, body_force_vector, traction_vector};
use super::ordering::nested_dissection;
use super::p1::P1Tet;
use crate::mesh::TetMesh;
use crate::mesh::quality::{self, MeshError};
use nalgebra::{Matrix3, Point3, Vector3};
use rayon::prelude::*;
use std::time::Instant;
use thiserror::Error;

#[derive(Debug, Error)]
pub enum FemError {
    #[error("invalid mesh: {0}")]
    Mesh(#[from] MeshError),
    #[error("invalid load: {0}")]
    Load(#[from] LoadError),
    #[error("linear solve failed: {0}")]
    Solve(#[from] SolveError),
    #[error("{materials} materials given for {tets} tetrahedra")]
    MaterialCount { materials: usize, tets: usize },
    #[error("the {what} is not finite at node {node} ({x:?}), component {component}")]
    NonFinite {
        what: &'static str,
        node: usize,
        component: usize,
        x: [f64; 3],
    },
}

/// The first non-finite entry of a full dof vector, as an error naming the node.
fn check_finite(mesh: &TetMesh, what: &'static str, full: &[f64]) -> Result<(), FemError> {
    match full.iter().position(|v| !v.is_finite()) {
        None => Ok(()),
        Some(dof) => Err(FemError::NonFinite {
            what,
            node: dof / 3,
            component: dof % 3,
            x: mesh.nodes[dof / 3].coords.into(),
        }),
    }
}

/// A traction applied to a set of boundary faces.
pub struct Traction<'a> {
    pub faces: Vec<usize>,
    pub load: &'a TractionField<'a>,
}

pub struct LinearStaticProblem<'a> {
    pub mesh: &'a TetMesh,
    /// One material per tetrahedron.
    pub materials: &'a [LinearElastic],
    /// Which dofs are prescribed, and to what.
    pub dofs: DofMap,
    pub body_force: Option<&'a BodyForce<'a>>,
    pub tractions: Vec<Traction<'a>>,
    /// Degree of the quadrature used for the loads.
    pub load_degree: usize,
    pub solver: LinearSolver,
}

#[derive(Clone, Debug)]
pub struct LinearStaticSolution {
    /// Full dof vector, 3 per node (x, y, z).
    pub displacement: Vec<f64>,
    pub n_free: usize,
    pub matrix_nonzeros: usize,
    pub stats: SolveStats,
    pub assembly_s: f64,
    pub solve_s: f64,
}

impl LinearStaticSolution {
    pub fn node_displacement(&self, node: usize) -> Vector3<f64> {
        Vector3::new(
            self.displacement[3 * node],
            self.displacement[3 * node + 1],
            self.displacement[3 * node + 2],
        )
    }
}

/// Prescribes components `components` of `nodes` to `g(x)` (a function of
/// the node's position, so a manufactured or analytic field can be imposed).
pub fn prescribe_nodes(
    dofs: &mut DofMap,
    mesh: &TetMesh,
    nodes: &[usize],
    components: &[usize],
    g: impl Fn(&Point3<f64>) -> Vector3<f64>,
) {
    dofs.prescribe_all(nodes.iter().flat_map(|&n| {
        let value = g(&mesh.nodes[n]);
        components.iter().map(move |&c| (n, c, value[c]))
    }));
}

pub fn solve_linear_static(
    problem: &LinearStaticProblem,
) -> Result<LinearStaticSolution, FemError> {
    let mesh = problem.mesh;
    if problem.materials.len() != mesh.n_tets() {
        return Err(FemError::MaterialCount {
            materials: problem.materials.len(),
            tets: mesh.n_tets(),
        });
    }
    quality::check(mesh)?;
    let dofs = &problem.dofs;
    let start = Instant::now();
    let graph = node_graph(mesh.n_nodes(), &mesh.tets);
    let (k, lifting) = assemble(&mesh.tets, &graph, dofs, |e| {
        let tet =
            P1Tet::new(mesh.tet_vertices(e)).expect("quality check rejects degenerate elements");
        problem.materials[e].element_stiffness(&tet)
    });
    let mut load = vec![0.0; dofs.n_dofs()];
    if let Some(b) = problem.body_force {
        add(&mut load, &body_force_vector(mesh, problem.load_degree, b));
    }
    for traction in &problem.tractions {
        add(
            &mut load,
            &traction_vector(mesh, &traction.faces, problem.load_degree, traction.load)?,
        );
    }
    check_finite(mesh, "load vector", &load)?;
    let prescribed: Vec<f64> = (0..dofs.n_dofs())
        .map(|d| dofs.prescribed_value(d))
        .collect();
    check_finite(mesh, "prescribed displacement", &prescribed)?;
    let mut rhs = dofs.restrict(&load);
    add(&mut rhs, &lifting);
    let assembly_s = start.elapsed().as_secs_f64();
    let start = Instant::now();
    // The elimination order is part of the factorisation's cost.
    let order = matches!(problem.solver, LinearSolver::Cholesky)
        .then(|| nested_dissection(mesh, &graph, dofs));
    let (unknowns, stats) = solve_ordered(&k, &rhs, problem.solver, order.as_deref())?;
    let solve_s = start.elapsed().as_secs_f64();
    let displacement = dofs.expand(&unknowns);
    check_finite(mesh, "displacement", &displacement)?;
    Ok(LinearStaticSolution {
        displacement,
        n_free: dofs.n_free(),
        matrix_nonzeros: k.nnz(),
        stats,
        assembly_s,
        solve_s,
    })
}

fn add(target: &mut [f64], source: &[f64]) {
    target.iter_mut().zip(source).for_each(|(t, s)| *t += s);
}

/// Constant stress of each tetrahedron for nodal displacements `u`.
pub fn element_stresses(
    mesh: &TetMesh,
    materials: &[LinearElastic],
    u: &[f64],
) -> Vec<Matrix3<f64>> {
    (0..mesh.n_tets())
        .into_par_iter()
        .map(|e| {
            let tet = P1Tet::new(mesh.tet_vertices(e)).expect("mesh checked before solving");
            let nodal = mesh.tets[e].map(|n| Vector3::new(u[3 * n], u[3 * n + 1], u[3 * n + 2]));
            materials[e].stress(&tet.gradient(&nodal))
        })
        .collect()
}

/// ½ uᵀ K u = Σ_e V_e W(∇u_h) [J].
pub fn strain_energy(mesh: &TetMesh, materials: &[LinearElastic], u: &[f64]) -> f64 {
    let parts: Vec<f64> = (0..mesh.n_tets())
        .into_par_iter()
        .map(|e| {
            let tet = P1Tet::new(mesh.tet_vertices(e)).expect("mesh checked before solving");
            let nodal = mesh.tets[e].map(|n| Vector3::new(u[3 * n], u[3 * n + 1], u[3 * n + 2]));
            tet.volume * materials[e].energy_density(&tet.gradient(&nodal))
        })
        .collect();
    parts.iter().sum()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::mesh::TagRef;
    use crate::mesh::generate::{cuboid, unit_box};
    use approx::assert_relative_eq;
    use proptest::prelude::*;

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(48))]
        /// Patch test (Irons): any affine displacement imposed on the whole
        /// boundary of an irregular patch (interior nodes moved at random) is
        /// reproduced exactly inside, and every element carries the same
        /// constant stress, for any admissible material.
        #[test]
        fn patch_test_reproduces_affine_fields(
            g in prop::array::uniform9(-1e-3..1e-3f64),
            t in prop::array::uniform3(-1e-3..1e-3f64),
            shifts in prop::collection::vec(prop::array::uniform3(-0.06..0.06f64), 8),
            nu in 0.0..0.49f64,
        ) {
            let mut mesh = unit_box(3);
            let interior = mesh.nodes_where(|x| x.iter().all(|c| *c > 1e-9 && *c < 1.0 - 1e-9));
            prop_assert_eq!(interior.len(), 8);
            for (n, d) in interior.iter().zip(&shifts) {
                mesh.nodes[*n] += Vector3::from(*d);
            }
            // Shifts of h/6 rarely invert an element; skip the few that do.
            prop_assume!(crate::mesh::quality::check(&mesh).is_ok());
            let material = LinearElastic::from_young_poisson(2e6, nu).unwrap();
            let materials = vec![material; mesh.n_tets()];
            let g = Matrix3::from_row_slice(&g);
            let exact = |x: &Point3<f64>| g * x.coords + Vector3::from(t);
            let mut dofs = DofMap::new(mesh.n_nodes());
            let boundary: Vec<usize> = mesh.faces.iter().flatten().copied().collect();
            prescribe_nodes(&mut dofs, &mesh, &boundary, &[0, 1, 2], exact);
            let problem = LinearStaticProblem {
                mesh: &mesh,
                materials: &materials,
                dofs,
                body_force: None,
                tractions: vec![],
                load_degree: 2,
                solver: LinearSolver::Cholesky,
            };
            let sol = solve_linear_static(&problem).unwrap();
            prop_assert_eq!(sol.n_free, 3 * 8);
            // Rounding only: displacements are O(1e-3), stiffness O(1e6).
            for n in 0..mesh.n_nodes() {
                prop_assert!((sol.node_displacement(n) - exact(&mesh.nodes[n])).norm() < 1e-15);
            }
            let expect = material.stress(&g);
            for s in element_stresses(&mesh, &materials, &sol.displacement) {
                prop_assert!((s - expect).norm() <= 1e-9 * expect.norm().max(1e-12));
            }
        }
    }

    /// A load that evaluates to NaN somewhere (e.g. sqrt of a negative
    /// number in a manufactured field) is caught before the solve, naming a
    /// node where it happens.
    #[test]
    fn non_finite_loads_name_the_node() {
        let mesh = unit_box(2);
        let materials = vec![LinearElastic::from_young_poisson(1.0, 0.3).unwrap(); mesh.n_tets()];
        let mut dofs = DofMap::new(mesh.n_nodes());
        let x0 = mesh.resolve_tag(2, &TagRef::Name("x0".into())).unwrap();
        prescribe_nodes(
            &mut dofs,
            &mesh,
            &mesh.nodes_with_tag(2, x0),
            &[0, 1, 2],
            |_| Vector3::zeros(),
        );
        let body = |x: &Point3<f64>| Vector3::new(0.0, (0.75 - x.x).sqrt(), 0.0);
        let problem = LinearStaticProblem {
            mesh: &mesh,
            materials: &materials,
            dofs,
            body_force: Some(&body),
            tractions: vec![],
            load_degree: 2,
            solver: LinearSolver::Cholesky,
        };
        match solve_linear_static(&problem) {
            Err(FemError::NonFinite {
                what: "load vector",
                node,
                component: 1,
                x,
            }) => {
                // NaN arises at quadrature points with x > 0.75, inside elements
                // spanning 0.5 ≤ x ≤ 1 (h = 0.5): their nodes have x ≥ 0.5.
                assert!(
                    x[0] >= 0.5,
                    "node {node} at {x:?} touches no element with a NaN point"
                );
            }
            other => panic!("expected a non-finite load error, got {other:?}"),
        }
    }

    /// A bar under uniaxial traction: with the Poisson contraction left free
    /// (symmetry planes, not clamps), the exact solution is linear and P1
    /// reproduces it: u_x = σ x / E, u_y = −ν σ y / E.
    #[test]
    fn uniaxial_traction_gives_hookes_law() {
        let mesh = cuboid([0.0; 3], [2.0, 1.0, 1.0], [4, 2, 2]);
        let (e, nu, sigma) = (1e6, 0.3, 1e3);
        let material = LinearElastic::from_young_poisson(e, nu).unwrap();
        let materials = vec![material; mesh.n_tets()];
        let tag = |n: &str| mesh.resolve_tag(2, &TagRef::Name(n.into())).unwrap();
        let mut dofs = DofMap::new(mesh.n_nodes());
        for (side, comp) in [("x0", 0), ("y0", 1), ("z0", 2)] {
            prescribe_nodes(
                &mut dofs,
                &mesh,
                &mesh.nodes_with_tag(2, tag(side)),
                &[comp],
                |_| Vector3::zeros(),
            );
        }
        let pull = |_: &Point3<f64>, n: &Vector3<f64>| n * sigma;
        let problem = LinearStaticProblem {
            mesh: &mesh,
            materials: &materials,
            dofs,
            body_force: None,
            tractions: vec![Traction {
                faces: mesh.faces_with_tag(tag("x1")),
                load: &pull,
            }],
            load_degree: 1,
            solver: LinearSolver::Cholesky,
        };
        let sol = solve_linear_static(&problem).unwrap();
        for (n, x) in mesh.nodes.iter().enumerate() {
            let u = sol.node_displacement(n);
            assert_relative_eq!(u.x, sigma * x.x / e, epsilon = 1e-12);
            assert_relative_eq!(u.y, -nu * sigma * x.y / e, epsilon = 1e-12);
        }
        // ½ σ²/E per unit volume, volume 2.
        assert_relative_eq!(
            strain_energy(&mesh, &materials, &sol.displacement),
            sigma * sigma / e,
            max_relative = 1e-10
        );
    }
}
