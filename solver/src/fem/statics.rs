//! Quasi-static analysis: equilibrium along a load path, one Newton solve
//! per step from the previous step's solution, committing the material
//! history (plastic strains) only when a step converges.
//!
//! A path is a list of load factors t_k (proportional loading: prescribed
//! displacements t ū and external forces t f; t may fall again, for
//! unloading). `load_steps(n)` is the usual 1/n, 2/n, …, 1. Moving contact
//! obstacles follow t too, and the contact's friction history is committed
//! with the material's.

use super::dofs::DofMap;
use super::linear_solver::LinearSolver;
use super::material::PointState;
use super::newton::{Equilibrium, NewtonError, NewtonSettings, StepRecord};
use super::solid::Solid;
use crate::contact::ContactPoint;

/// t_k = k/n, k = 1..n.
pub fn load_steps(n: usize) -> Vec<f64> {
    (1..=n).map(|k| k as f64 / n as f64).collect()
}

/// One converged step of a path.
#[derive(Clone, Debug, PartialEq)]
pub struct PathStep {
    pub load_factor: f64,
    pub record: StepRecord,
    /// f_int − f_ext over all dofs: the reactions at prescribed dofs (zero
    /// to tolerance elsewhere) [N].
    pub reaction: Vec<f64>,
    pub energy: Option<f64>,
    /// Elements whose law reports failure (plastic strain beyond the
    /// failure strain), first reached at or before this step.
    pub failed_elements: Vec<usize>,
    /// The active contacts at the converged state (empty without contact).
    pub contact: Vec<ContactPoint>,
}

pub struct StaticSolution {
    pub displacement: Vec<f64>,
    pub states: Vec<PointState>,
    pub steps: Vec<PathStep>,
}

impl StaticSolution {
    pub fn newton_iterations(&self) -> usize {
        self.steps.iter().map(|s| s.record.iterations).sum()
    }
}

/// Follows `path` from the undeformed state. `dofs` holds the prescribed
/// values at t = 1, `external` the external force at t = 1 (full vector).
/// `observe` sees each converged step with its displacement (for probes).
pub fn solve_path(
    solid: &Solid,
    dofs: DofMap,
    external: &[f64],
    path: &[f64],
    settings: NewtonSettings,
    solver: LinearSolver,
    mut observe: impl FnMut(&PathStep, &[f64]),
) -> Result<StaticSolution, NewtonError> {
    let full: Vec<f64> = (0..solid.n_dofs())
        .map(|d| dofs.prescribed_value(d))
        .collect();
    let equilibrium = Equilibrium::new(solid, dofs, settings, solver);
    let mut u = vec![0.0; solid.n_dofs()];
    let mut states = vec![PointState::default(); solid.mesh.n_tets()];
    let mut steps = Vec::with_capacity(path.len());
    for (k, &t) in path.iter().enumerate() {
        let target: Vec<f64> = full.iter().map(|v| t * v).collect();
        let load: Vec<f64> = external.iter().map(|f| t * f).collect();
        if let Some(contact) = solid.contact {
            contact.set_load_factor(t);
        }
        let converged = equilibrium.solve(k + 1, &mut u, &target, &load, &states, None)?;
        let contact = match (solid.contact, &converged.evaluation.contact) {
            (Some(model), Some(evaluation)) => {
                model.commit(evaluation, &u);
                evaluation.points.clone()
            }
            _ => Vec::new(),
        };
        states = converged.evaluation.states;
        let reaction = converged
            .evaluation
            .force
            .iter()
            .zip(&load)
            .map(|(f, e)| f - e)
            .collect();
        let failed_elements = (0..states.len())
            .filter(|&e| solid.material_of(e).has_failed(&states[e]))
            .collect();
        let step = PathStep {
            load_factor: t,
            record: converged.record,
            reaction,
            energy: converged.evaluation.energy,
            failed_elements,
            contact,
        };
        observe(&step, &u);
        steps.push(step);
    }
    Ok(StaticSolution {
        displacement: u,
        states,
        steps,
    })
}

/// [`solve_path`] with the default Newton settings, the Cholesky solver and
/// no observer: the call the solver's own tests make.
#[cfg(test)]
pub(crate) fn solve_default(
    solid: &Solid,
    dofs: DofMap,
    external: &[f64],
    path: &[f64],
) -> Result<StaticSolution, NewtonError> {
    solve_path(
        solid,
        dofs,
        external,
        path,
        NewtonSettings::default(),
        LinearSolver::Cholesky,
        |_, _| {},
    )
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::fem::linear_elastic::LinearElastic;
    use crate::fem::linear_static::{LinearStaticProblem, prescribe_nodes, solve_linear_static};
    use crate::fem::material::Material;
    use crate::fem::solid::Formulation;
    use crate::mesh::generate::unit_box;
    use nalgebra::Vector3;

    /// On a linear law Newton reproduces the linear-static solution after
    /// one iteration (the second only confirms the increment vanished), to
    /// the solver's rounding.
    #[test]
    fn newton_on_a_linear_law_is_the_linear_solve() {
        let mesh = unit_box(4);
        let elastic = LinearElastic::from_young_poisson(1e6, 0.3).unwrap();
        let law = Material::LinearElastic(elastic);
        let solid = Solid::uniform(&mesh, &law, &[], Formulation::Standard).unwrap();
        let mut dofs = DofMap::new(mesh.n_nodes());
        let bottom = mesh.nodes_where(|x| x.z < 1e-12);
        let top = mesh.nodes_where(|x| x.z > 1.0 - 1e-12);
        prescribe_nodes(&mut dofs, &mesh, &bottom, &[0, 1, 2], |_| Vector3::zeros());
        prescribe_nodes(&mut dofs, &mesh, &top, &[0, 1, 2], |x| {
            Vector3::new(0.01 * x.y, 0.0, 0.02)
        });
        let solution =
            solve_default(&solid, dofs.clone(), &vec![0.0; 3 * mesh.n_nodes()], &[1.0]).unwrap();
        let linear = solve_linear_static(&LinearStaticProblem {
            mesh: &mesh,
            materials: &vec![elastic; mesh.n_tets()],
            dofs,
            body_force: None,
            tractions: vec![],
            load_degree: 2,
            solver: LinearSolver::Cholesky,
        })
        .unwrap();
        assert!(
            solution.steps[0].record.iterations <= 2,
            "{:?}",
            solution.steps[0].record
        );
        let scale = linear
            .displacement
            .iter()
            .fold(0.0f64, |m, v| m.max(v.abs()));
        for (a, b) in solution.displacement.iter().zip(&linear.displacement) {
            assert!((a - b).abs() <= 1e-12 * scale, "{a} vs {b}");
        }
    }

    /// Uniaxial stretch of a block with symmetry planes and free lateral
    /// faces: `stretch` on x = 1.
    fn uniaxial(mesh: &crate::mesh::TetMesh, stretch: f64) -> DofMap {
        let mut dofs = DofMap::new(mesh.n_nodes());
        for (n, x) in mesh.nodes.iter().enumerate() {
            for c in 0..3 {
                if x[c] < 1e-12 {
                    dofs.prescribe(n, c, 0.0);
                }
            }
            if x.x > 1.0 - 1e-12 {
                dofs.prescribe(n, 0, stretch - 1.0);
            }
        }
        dofs
    }

    /// Unloading back to the undeformed state: the solution there is u = 0
    /// exactly, where relative criteria have no scale of their own; the
    /// path's scales carry over and the step converges.
    #[test]
    fn a_path_back_through_the_reference_state_converges() {
        use crate::fem::neo_hookean::NeoHookean;
        let mesh = unit_box(2);
        let law = Material::NeoHookean(NeoHookean::from_young_poisson(1e6, 0.3).unwrap());
        let solid = Solid::uniform(&mesh, &law, &[], Formulation::Standard).unwrap();
        let solution = solve_path(
            &solid,
            uniaxial(&mesh, 1.2),
            &vec![0.0; 3 * mesh.n_nodes()],
            &[0.5, 1.0, 0.5, 0.0, -0.5],
            NewtonSettings::default(),
            LinearSolver::Cholesky,
            |step, u| {
                if step.load_factor == 0.0 {
                    assert!(
                        u.iter().all(|v| v.abs() < 1e-12),
                        "u ≠ 0 at the reference state"
                    );
                }
            },
        )
        .unwrap();
        assert_eq!(solution.steps.len(), 5);
        assert!(solution.steps.iter().all(|s| s.record.iterations <= 6));
    }

    /// A large step of a nearly incompressible solid (κ/μ ≈ 5000) makes the
    /// first iterate's tangent indefinite: Cholesky meets a non-positive
    /// pivot, LU takes over, and the step converges to the same solution as
    /// the same stretch taken in small steps.
    #[test]
    fn an_indefinite_tangent_is_solved_by_lu() {
        use crate::fem::neo_hookean::NeoHookean;
        let mesh = unit_box(2);
        let law = Material::NeoHookean(NeoHookean::from_young_poisson(1e6, 0.4999).unwrap());
        let solid = Solid::uniform(&mesh, &law, &[], Formulation::Standard).unwrap();
        let zero = vec![0.0; 3 * mesh.n_nodes()];
        let run = |path: &[f64]| solve_default(&solid, uniaxial(&mesh, 1.5), &zero, path).unwrap();
        let one = run(&[1.0]);
        let many = run(&load_steps(50));
        assert!(
            one.steps[0].record.indefinite_tangents >= 1,
            "{:?}",
            one.steps[0].record
        );
        let scale = many.displacement.iter().fold(0.0f64, |m, v| m.max(v.abs()));
        for (a, b) in one.displacement.iter().zip(&many.displacement) {
            assert!((a - b).abs() <= 1e-9 * scale, "{a} vs {b}");
        }
    }

    /// A target that no valid deformation reaches (the far face pushed
    /// through the fixed one): the line search halves until it gives up,
    /// and the error names the step, the iteration and an inverted element
    /// with its centroid.
    #[test]
    fn an_impossible_compression_names_the_inverted_element() {
        use crate::fem::neo_hookean::NeoHookean;
        let mesh = unit_box(2);
        let law = Material::NeoHookean(NeoHookean::from_young_poisson(1e6, 0.3).unwrap());
        let solid = Solid::uniform(&mesh, &law, &[], Formulation::Standard).unwrap();
        let error = solve_default(
            &solid,
            uniaxial(&mesh, -0.2),
            &vec![0.0; 3 * mesh.n_nodes()],
            &[1.0],
        )
        .err()
        .expect("no valid deformation reaches the target");
        let message = error.to_string();
        assert!(
            matches!(
                error,
                NewtonError::Solid {
                    step: 1,
                    source: crate::fem::solid::SolidError::Inverted { .. },
                    ..
                }
            ),
            "{message}"
        );
        assert!(
            message.contains("step 1, iteration") && message.contains("inverted"),
            "{message}"
        );
    }

    /// The stent steel pulled past its failure strain (0.47 equivalent
    /// plastic strain): the path goes on, and the steps from the one that
    /// crosses it list every element as failed; before it, none.
    #[test]
    fn reaching_the_failure_strain_is_reported() {
        use crate::fem::plasticity::{Hardening, J2Plasticity};
        let mesh = unit_box(1);
        let steel = J2Plasticity::new(
            200e9,
            0.3,
            Hardening::new(&[(0.0, 250e6), (0.47, 600e6)]).unwrap(),
            Some(0.47),
        )
        .unwrap();
        let law = Material::J2(steel);
        let solid = Solid::uniform(&mesh, &law, &[], Formulation::Standard).unwrap();
        // Stretch 1.6: the plastic strain reaches about 0.6 − σ/E ≈ 0.597.
        let path = [0.25, 0.5, 0.75, 1.0];
        let solution = solve_default(
            &solid,
            uniaxial(&mesh, 1.6),
            &vec![0.0; 3 * mesh.n_nodes()],
            &path,
        )
        .unwrap();
        let failed: Vec<usize> = solution
            .steps
            .iter()
            .map(|s| s.failed_elements.len())
            .collect();
        // ε̄ᵖ ≈ 0.15, 0.30, 0.45, 0.60 at the four steps: failure at the last.
        assert_eq!(failed, [0, 0, 0, mesh.n_tets()], "{failed:?}");
    }

    /// A non-finite prescribed value or load is refused before any solve,
    /// with the node and component named; a NaN that arises inside an
    /// element (say from a law) is named with the element.
    #[test]
    fn a_nan_is_named_not_solved() {
        use crate::fem::neo_hookean::NeoHookean;
        let mesh = unit_box(2);
        let law = Material::NeoHookean(NeoHookean::from_young_poisson(1e6, 0.3).unwrap());
        let solid = Solid::uniform(&mesh, &law, &[], Formulation::Standard).unwrap();
        let zero = vec![0.0; 3 * mesh.n_nodes()];
        let run = |dofs: DofMap, external: &[f64]| {
            solve_default(&solid, dofs, external, &[1.0])
                .err()
                .expect("NaN cannot converge")
        };
        let far = mesh.nodes_where(|x| x.x > 1.0 - 1e-12)[0];
        let error = run(uniaxial(&mesh, f64::NAN), &zero);
        assert!(
            matches!(error, NewtonError::NonFiniteInput { what: "prescribed displacement", node, component: 0, .. } if node == far),
            "{error}"
        );
        let mut load = zero.clone();
        load[3 * 5 + 1] = f64::INFINITY;
        let error = run(uniaxial(&mesh, 1.1), &load);
        assert!(
            matches!(
                error,
                NewtonError::NonFiniteInput {
                    what: "external force",
                    node: 5,
                    component: 1,
                    ..
                }
            ),
            "{error}"
        );
        assert!(error.to_string().contains("node 5, component 1"), "{error}");
    }
}
