//! The refinement study shared by the linear-elastic case kinds: one
//! boundary-value problem with a known exact solution, solved with P1
//! tetrahedra on every level of the case.
//!
//! Per level: build the mesh, let the problem impose its constraints and
//! loads, solve, measure the L2, H1 and energy errors against the exact
//! field and the problem's scalars (strain energy, wall displacement, …).
//! Over the study: the observed order of each norm and of each scalar whose
//! exact value is known (least squares and pairwise), Richardson
//! extrapolation with GCI (Celik et al. 2008) of each scalar on the three
//! finest levels, and, when the case names one, the agreement with an
//! external code's outputs on the same meshes. Then each expectation of the
//! case becomes a verdict.

use super::convergence::{least_squares_order, pairwise_orders};
use super::gci::gci_three_grid;
use crate::case::{Case, CaseError, FormulationSpec, LinearSolverSpec, MaterialModel};
use crate::compare::Measured;
use crate::external::{self, ExternalOutputs};
use crate::levels;
use crate::results::{Artifact, Effort, Gci, Level, NewtonEffort, OrderFit, Study};
use crate::run::Outcome;
use nalgebra::{Matrix3, Point3, Vector3};
use std::collections::BTreeMap;
use std::path::Path;
use std::time::Instant;
use tavi_solver::fem::dofs::DofMap;
use tavi_solver::fem::linear_elastic::{LinearElastic, von_mises};
use tavi_solver::fem::linear_solver::LinearSolver;
use tavi_solver::fem::linear_solver::SolveStats;
use tavi_solver::fem::linear_static::LinearStaticSolution;
use tavi_solver::fem::linear_static::{
    LinearStaticProblem, Traction, element_stresses, solve_linear_static,
};
use tavi_solver::fem::load::{BodyForce, body_force_vector, traction_vector};
use tavi_solver::fem::material::Material;
use tavi_solver::fem::neo_hookean::NeoHookean;
use tavi_solver::fem::newton::NewtonSettings;
use tavi_solver::fem::norms::error_norms;
use tavi_solver::fem::solid::{Formulation, Solid};
use tavi_solver::fem::statics::{load_steps as load_steps_of, solve_path};
use tavi_solver::mesh::vtu::{VtuField, write_vtu};
use tavi_solver::mesh::{TagRef, TetMesh};

/// Norms measured per level: name, unit, a-priori order for P1.
const NORMS: [(&str, &str, f64); 3] = [
    ("L2", "m", 2.0),
    ("H1", "1", 1.0),
    ("energy", "J^(1/2)", 1.0),
];

/// Constraints and loads of one level.
pub struct Loads {
    pub dofs: DofMap,
    /// Faces carrying [`ExactElasticity::traction`].
    pub traction_faces: Vec<usize>,
}

/// An exact value and how it was obtained (shown beside the verdict).
pub type Exact = (f64, String);

/// A linear-elastic boundary-value problem whose solution is known.
pub trait ExactElasticity: Sync {
    /// u(x) [m].
    fn displacement(&self, x: &Point3<f64>) -> Vector3<f64>;
    /// ∇u(x), ∂u_i/∂x_j in row i, column j.
    fn gradient(&self, x: &Point3<f64>) -> Matrix3<f64>;
    /// Body force b(x) [N/m³], or `None` where the problem has none.
    fn body_force(&self) -> Option<Box<BodyForce<'_>>>;
    /// Traction on the faces [`Loads::traction_faces`] names [Pa].
    fn traction(&self, x: &Point3<f64>, n: &Vector3<f64>) -> Vector3<f64>;
    /// Which dofs are prescribed on `mesh`, and which faces are loaded.
    fn loads(&self, case: &Case, mesh: &TetMesh) -> Result<Loads, CaseError>;
    /// Names and units of the scalars measured on each level.
    fn scalar_names(&self) -> &'static [(&'static str, &'static str)];
    /// Their values on a level's solution `u` with element stresses
    /// `stresses`, in the order of [`Self::scalar_names`].
    fn scalars(
        &self,
        mesh: &TetMesh,
        materials: &[LinearElastic],
        stresses: &[Matrix3<f64>],
        u: &[f64],
    ) -> Vec<f64>;
    /// The exact value of scalar `name` on the level meshed by `mesh`
    /// (quadrature of the exact field to `degree` where needed), if known.
    fn exact_scalar(&self, name: &str, mesh: &TetMesh, degree: usize) -> Option<Exact>;
    /// Whether the exact value of scalar `name` is the same on every level,
    /// so that Richardson's limit can be held to it (true of a continuum
    /// quantity; false of an integral over each level's own polygonal domain).
    fn exact_is_level_independent(&self, name: &str) -> bool;
    /// The a-priori order of the relative error |φ_h − φ|/|φ| of scalar
    /// `name`, and its unit (1), when the study should fit one.
    fn scalar_order(&self, name: &str) -> Option<(f64, &'static str)>;
    /// What the VTU file of the finest level holds, for the artifact list.
    fn describe_fields(&self) -> &'static str;
    /// The finite-strain law the problem is posed for (solved by Newton);
    /// `None` for small-strain linear elasticity.
    fn law(&self) -> Option<Material> {
        None
    }
}

/// The material of every tetrahedron of `mesh`: `[material]`, replaced
/// where a `[[region]]` names the tetrahedron's volume tag (later regions
/// win). A tag the mesh does not have is an error naming it.
pub fn element_materials(case: &Case, mesh: &TetMesh) -> Result<Vec<LinearElastic>, CaseError> {
    let mut materials = vec![material(case); mesh.n_tets()];
    for region in &case.regions {
        let law =
            LinearElastic::from_young_poisson(region.youngs, region.nu).expect("checked on load");
        for tag in &region.tags {
            let number = mesh
                .resolve_tag(3, &TagRef::from(tag))
                .map_err(|e| case.error_at(region.span.clone(), format!("region.tags: {e}")))?;
            for (m, &t) in materials.iter_mut().zip(&mesh.tet_tags) {
                if t == number {
                    *m = law;
                }
            }
        }
    }
    Ok(materials)
}

/// The case's finite-strain law, when its material model is one.
pub fn finite_strain_law(case: &Case) -> Option<Material> {
    let spec = case.file.material.as_ref()?;
    let (youngs, nu) = case.material.expect("checked on load");
    match spec.model {
        MaterialModel::LinearElastic => None,
        MaterialModel::NeoHookean => Some(Material::NeoHookean(
            NeoHookean::from_young_poisson(youngs, nu).expect("checked on load"),
        )),
        MaterialModel::Corotational
        | MaterialModel::MooneyRivlin
        | MaterialModel::Ogden
        | MaterialModel::J2 => unreachable!("rejected on load for the elastic-study kinds"),
    }
}

/// The case's linear solver.
pub fn linear_solver(case: &Case) -> LinearSolver {
    match case.file.solver.linear {
        LinearSolverSpec::Cholesky => LinearSolver::Cholesky,
        LinearSolverSpec::Cg => LinearSolver::ConjugateGradient {
            relative_tolerance: case.file.solver.cg_tolerance,
            max_iterations: 100_000,
        },
    }
}

/// The case's material, checked on load.
pub fn material(case: &Case) -> LinearElastic {
    let (youngs, nu) = case.material.expect("checked on load");
    LinearElastic::from_young_poisson(youngs, nu).expect("checked on load")
}

/// Runs the study of `problem` over the case's levels; `progress(label)`
/// is called as each level starts; fields go under `out_dir/fields/`.
pub fn run(
    case: &Case,
    problem: &dyn ExactElasticity,
    out_dir: &Path,
    progress: &dyn Fn(&str),
) -> Result<Outcome, CaseError> {
    let reference =
        match &case.external {
            Some(ext) => Some(ExternalOutputs::load(ext).map_err(|e| {
                CaseError::new(&case.path, "", None, format!("external.outputs: {e}"))
            })?),
            None => None,
        };
    let mut levels = Vec::new();
    let mut agreement = Vec::new();
    // Levels the external outputs lack (a nightly level, say) are listed,
    // not compared; outputs that share no level with the case are an error.
    let mut not_in_outputs = Vec::new();
    let mut compared_h = Vec::new();
    let mut finest = None;
    for (index, spec) in case.levels.iter().enumerate() {
        let label = spec.label();
        progress(&format!(
            "level {}/{} {label}",
            index + 1,
            case.levels.len()
        ));
        let mesh = build_mesh(case, index)?;
        let (level, displacement) = solve_level(case, problem, &mesh, &label)?;
        if let Some(reference) = &reference {
            match reference.level(&label) {
                None => not_in_outputs.push(label),
                Some(theirs) => {
                    let exact = nodal_exact(problem, &mesh);
                    let compared = reference
                        .compare_level(theirs, &mesh, &displacement, &exact, &level)
                        .map_err(|e| {
                            CaseError::new(&case.path, "", None, format!("external.outputs: {e}"))
                        })?;
                    agreement.push(compared);
                    compared_h.push(level.h);
                }
            }
        }
        levels.push(level);
        finest = Some((mesh, displacement));
    }
    let (mesh, displacement) = finest.expect("a case has at least one level");
    if let Some(reference) = &reference
        && agreement.is_empty()
    {
        return Err(CaseError::new(
            &case.path,
            "",
            None,
            format!(
                "external.outputs: {}: none of the case's levels ({}) is among the outputs' levels ({}); regenerate them (reference/fenicsx/regenerate.sh)",
                reference.dir.join("results.json").display(),
                not_in_outputs.join(", "),
                reference.labels().join(", ")
            ),
        ));
    }
    let error_degree = case.file.solver.error_quadrature;

    let mut measured = BTreeMap::new();
    let h: Vec<f64> = levels.iter().map(|l| l.h).collect();
    // Levels run coarse to fine: "finest" and the GCI's grid order rely on it.
    if let Some(pair) = h.windows(2).find(|w| w[1] >= w[0]) {
        return Err(study_error(
            case,
            "the levels",
            format!(
                "h must decrease from level to level (coarse first), but {:.4e} m is followed by {:.4e} m",
                pair[0], pair[1]
            ),
        ));
    }
    let scalar_names = problem.scalar_names();
    let mut fitted: Vec<(&str, &str, f64)> = NORMS.to_vec();
    for (name, _) in scalar_names {
        if let Some((order, unit)) = problem.scalar_order(name) {
            fitted.push((name, unit, order));
        }
    }
    let mut orders = Vec::new();
    for (norm, unit, expected) in fitted {
        let e: Vec<f64> = levels.iter().map(|l| l.errors[norm]).collect();
        measured.insert(
            format!("error.{norm}.finest"),
            Measured {
                value: *e.last().expect("levels"),
                unit: unit.into(),
                exact: None,
                reference_kind: "analytic",
            },
        );
        if levels.len() < 2 {
            continue;
        }
        let fit = OrderFit {
            norm: norm.into(),
            unit: unit.into(),
            expected,
            least_squares: least_squares_order(&h, &e)
                .map_err(|err| study_error(case, norm, err))?,
            pairwise: pairwise_orders(&h, &e).map_err(|err| study_error(case, norm, err))?,
        };
        for (suffix, value) in [
            ("", fit.least_squares),
            (
                ".finest_pair",
                *fit.pairwise.last().expect("two levels give one pair"),
            ),
        ] {
            measured.insert(
                format!("order.{norm}{suffix}"),
                Measured {
                    value,
                    unit: "1".into(),
                    exact: None,
                    reference_kind: "theory",
                },
            );
        }
        orders.push(fit);
    }
    // Numerical solver error: the worst relative residual of any level.
    measured.insert(
        "solver.relative_residual.max".into(),
        Measured {
            value: levels
                .iter()
                .map(|l| l.effort.relative_residual)
                .fold(0.0, f64::max),
            unit: "1".into(),
            exact: None,
            reference_kind: "analytic",
        },
    );
    if let Some(newton) = levels.last().and_then(|l| l.effort.newton.as_ref()) {
        let most = levels
            .iter()
            .filter_map(|l| l.effort.newton.as_ref())
            .map(|n| n.max_step_iterations)
            .max()
            .unwrap_or(0);
        measured.insert(
            "newton.iterations.max".into(),
            Measured {
                value: most as f64,
                unit: "1".into(),
                exact: None,
                reference_kind: "theory",
            },
        );
        if let Some(order) = newton_order(&newton.first_step_residuals) {
            measured.insert(
                "newton.convergence_order".into(),
                Measured {
                    value: order,
                    unit: "1".into(),
                    exact: None,
                    reference_kind: "theory",
                },
            );
        }
    }
    // The levels mesh one domain (a box, not the successive polygonal
    // approximations of a curved one) when their volumes h³·N agree.
    let volumes: Vec<f64> = levels
        .iter()
        .map(|l| l.h.powi(3) * l.elements as f64)
        .collect();
    let same_domain = volumes
        .iter()
        .all(|v| (v - volumes[0]).abs() <= 1e-10 * volumes[0]);
    let mut gci = Vec::new();
    for (name, unit) in scalar_names {
        let phi: Vec<f64> = levels.iter().map(|l| l.scalars[*name]).collect();
        let exact = problem.exact_scalar(name, &mesh, error_degree);
        measured.insert(
            format!("{name}.finest"),
            Measured {
                value: *phi.last().expect("levels"),
                unit: (*unit).into(),
                exact: exact.clone(),
                reference_kind: "analytic",
            },
        );
        if levels.len() < 3 {
            continue;
        }
        // Richardson's limit tends to the exact value of one domain only
        // when every level meshes that same domain, or when the exact value
        // is a property of the continuum.
        let limit = exact.filter(|_| same_domain || problem.exact_is_level_independent(name));
        gci.push(three_grid_gci(
            case,
            name,
            unit,
            &h,
            &phi,
            limit,
            &mut measured,
        )?);
    }
    if let Some(reference) = &reference {
        external::measure(reference, &agreement, &compared_h, &mut measured);
    }

    let quantities = case.judge(&measured)?;

    let mut artifacts = Vec::new();
    if case.file.output.vtu.unwrap_or(true) {
        let rel = format!(
            "fields/{}-finest.vtu",
            crate::report::file_safe(&case.file.name)
        );
        let materials = element_materials(case, &mesh)?;
        write_fields(
            &out_dir.join(&rel),
            &mesh,
            &materials,
            &displacement,
            problem,
        )
        .map_err(|e| CaseError::new(&case.path, "", None, format!("writing {rel}: {e}")))?;
        artifacts.push(Artifact {
            kind: "vtu".into(),
            path: rel,
            description: format!(
                "finest level ({}): {}",
                levels.last().expect("levels").label,
                problem.describe_fields()
            ),
        });
    }
    Ok(Outcome {
        comparisons: vec![],
        quantities,
        studies: vec![Study {
            name: "refinement".into(),
            levels,
            orders,
            gci,
        }],
        artifacts,
        external: reference.map(|r| r.summary(agreement, not_in_outputs)),
        plots: vec![],
    })
}

/// Residuals below this are at the rounding floor of the relative
/// residual and say nothing about the rate.
const RESIDUAL_FLOOR: f64 = 1e-13;

/// The observed local order of Newton's method from a residual history,
/// q = ln(r_(k+1)/r_k) / ln(r_k/r_(k−1)) on the last three residuals above
/// the rounding floor (q = 2 for quadratic convergence); `None` when fewer
/// than three are above it.
pub fn newton_order(residuals: &[f64]) -> Option<f64> {
    let above: Vec<f64> = residuals
        .iter()
        .copied()
        .take_while(|&r| r > RESIDUAL_FLOOR)
        .collect();
    let [a, b, c] = above.get(above.len().checked_sub(3)?..)? else {
        return None;
    };
    Some((c / b).ln() / (b / a).ln())
}

/// GCI of `phi` on the three finest levels, recorded as measured quantities
/// `gci.<name>.{p, phi_ext, gci21}`.
fn three_grid_gci(
    case: &Case,
    name: &str,
    unit: &str,
    h: &[f64],
    phi: &[f64],
    limit: Option<Exact>,
    measured: &mut BTreeMap<String, Measured>,
) -> Result<Gci, CaseError> {
    let n = h.len();
    let hh = [h[n - 1], h[n - 2], h[n - 3]];
    let phi = [phi[n - 1], phi[n - 2], phi[n - 3]];
    let g = gci_three_grid(hh, phi).map_err(|err| study_error(case, name, err))?;
    for (what, value, exact, unit, kind) in [
        ("p", g.p, None, "1", "theory"),
        ("phi_ext", g.phi_ext, limit.clone(), unit, "analytic"),
        ("gci21", g.gci21, None, "1", "analytic"),
    ] {
        measured.insert(
            format!("gci.{name}.{what}"),
            Measured {
                value,
                unit: unit.into(),
                exact,
                reference_kind: kind,
            },
        );
    }
    Ok(g.record(name.into(), unit, hh, phi, limit.map(|(v, _)| v)))
}

fn study_error(case: &Case, what: &str, err: impl std::fmt::Display) -> CaseError {
    CaseError::new(&case.path, "", None, format!("study of {what}: {err}"))
}

/// The mesh of level `index`, or an error naming the level.
pub fn build_mesh(case: &Case, index: usize) -> Result<TetMesh, CaseError> {
    let spec = &case.levels[index];
    levels::build(spec)
        .map_err(|e| CaseError::new(&case.path, "", None, format!("level {}: {e}", spec.label())))
}

/// Solves one level and measures it; returns the level's record and the
/// nodal displacement.
pub fn solve_level(
    case: &Case,
    problem: &dyn ExactElasticity,
    mesh: &TetMesh,
    label: &str,
) -> Result<(Level, Vec<f64>), CaseError> {
    let start = Instant::now();
    let solver = linear_solver(case);
    let (load_degree, error_degree) = (
        case.file.solver.load_quadrature,
        case.file.solver.error_quadrature,
    );
    let Loads {
        dofs,
        mut traction_faces,
    } = problem.loads(case, mesh)?;
    // A face named twice (the same tag listed twice, overlapping groups)
    // carries its traction once.
    traction_faces.sort_unstable();
    traction_faces.dedup();
    let materials = element_materials(case, mesh)?;
    let traction = |x: &Point3<f64>, n: &Vector3<f64>| problem.traction(x, n);
    let body = problem.body_force();
    let level_error = |e: &dyn std::fmt::Display| {
        CaseError::new(&case.path, "", None, format!("level {label}: {e}"))
    };
    let law = problem.law();
    let formulation = match case.file.solver.formulation {
        FormulationSpec::Standard => Formulation::Standard,
        FormulationSpec::NodalVolume => Formulation::NodalVolume,
    };
    let mut newton = None;
    let (solution, stresses) = match (&law, formulation) {
        (None, Formulation::Standard) => {
            let linear = LinearStaticProblem {
                mesh,
                materials: &materials,
                dofs,
                body_force: body.as_deref(),
                tractions: vec![Traction {
                    faces: traction_faces,
                    load: &traction,
                }],
                load_degree,
                solver,
            };
            let solution = solve_linear_static(&linear).map_err(|e| level_error(&e))?;
            let stresses = element_stresses(mesh, &materials, &solution.displacement);
            (solution, stresses)
        }
        _ => {
            let mut external = vec![0.0; 3 * mesh.n_nodes()];
            if let Some(b) = body.as_deref() {
                add(&mut external, &body_force_vector(mesh, load_degree, b));
            }
            let traction_load = traction_vector(mesh, &traction_faces, load_degree, &traction)
                .map_err(|e| level_error(&e))?;
            add(&mut external, &traction_load);
            // One law per distinct material, in order of first use.
            let (laws, element_material) = match law {
                Some(law) => (vec![law], vec![0; mesh.n_tets()]),
                None => {
                    let mut distinct: Vec<LinearElastic> = Vec::new();
                    let index = materials
                        .iter()
                        .map(|m| match distinct.iter().position(|d| d == m) {
                            Some(i) => i,
                            None => {
                                distinct.push(*m);
                                distinct.len() - 1
                            }
                        })
                        .collect();
                    (
                        distinct.into_iter().map(Material::LinearElastic).collect(),
                        index,
                    )
                }
            };
            let steps = case.file.solver.load_steps;
            let (solution, stresses, effort) = solve_newton(
                mesh,
                &laws,
                &element_material,
                formulation,
                dofs,
                &external,
                solver,
                steps,
            )
            .map_err(|e| level_error(&e))?;
            newton = Some(effort);
            (solution, stresses)
        }
    };
    let total_s = start.elapsed().as_secs_f64();
    let norms = error_norms(
        mesh,
        &materials,
        &solution.displacement,
        error_degree,
        &|x| problem.displacement(x),
        &|x| problem.gradient(x),
    );
    let mut errors = BTreeMap::from([
        ("L2".to_string(), norms.l2),
        ("H1".to_string(), norms.h1_semi),
        ("energy".to_string(), norms.energy),
    ]);
    let mut scalars = BTreeMap::new();
    let values = problem.scalars(mesh, &materials, &stresses, &solution.displacement);
    for (&(name, _), value) in problem.scalar_names().iter().zip(values) {
        if problem.scalar_order(name).is_some()
            && let Some((exact, _)) = problem.exact_scalar(name, mesh, error_degree)
        {
            // Relative, so scalars of any unit share the convergence plot.
            errors.insert(name.to_string(), ((value - exact) / exact).abs());
        }
        scalars.insert(name.to_string(), value);
    }
    let level = Level {
        label: label.to_string(),
        h: mesh.characteristic_size(),
        nodes: mesh.n_nodes(),
        elements: mesh.n_tets(),
        dofs: solution.n_free,
        errors,
        scalars,
        effort: Effort {
            linear_solver: solver.describe(),
            matrix_nonzeros: solution.matrix_nonzeros,
            factor_nonzeros: solution.stats.factor_nonzeros,
            iterations: solution.stats.iterations,
            relative_residual: solution.stats.relative_residual,
            assembly_s: solution.assembly_s,
            solve_s: solution.solve_s,
            total_s,
            newton,
        },
    };
    Ok((level, solution.displacement))
}

fn add(target: &mut [f64], source: &[f64]) {
    target.iter_mut().zip(source).for_each(|(t, s)| *t += s);
}

/// Newton's method over `load_steps` equal load steps, for a finite-strain
/// law or the nodal-volume formulation (for the linear law one step, two
/// iterations: the second confirms the first), timed and reported like the
/// linear-static driver, with Newton's effort.
#[allow(clippy::too_many_arguments)]
fn solve_newton(
    mesh: &TetMesh,
    materials: &[Material],
    element_material: &[usize],
    formulation: Formulation,
    dofs: DofMap,
    external: &[f64],
    solver: LinearSolver,
    load_steps: usize,
) -> Result<(LinearStaticSolution, Vec<Matrix3<f64>>, NewtonEffort), String> {
    let start = Instant::now();
    let solid = Solid::new(mesh, materials, element_material, &[], formulation)
        .map_err(|e| e.to_string())?;
    let n_free = dofs.n_free();
    let setup_s = start.elapsed().as_secs_f64();
    let start = Instant::now();
    let path = solve_path(
        &solid,
        dofs,
        external,
        &load_steps_of(load_steps),
        NewtonSettings::default(),
        solver,
        |_, _| {},
    )
    .map_err(|e| e.to_string())?;
    let solve_s = start.elapsed().as_secs_f64();
    let stresses = solid
        .element_stresses(&path.displacement, &path.states)
        .map_err(|e| e.to_string())?;
    let step = path.steps.last().expect("one step at least");
    let effort = NewtonEffort {
        load_steps: path.steps.len(),
        iterations: path.newton_iterations(),
        max_step_iterations: path
            .steps
            .iter()
            .map(|s| s.record.iterations)
            .max()
            .unwrap_or(0),
        first_step_residuals: path.steps[0].record.residuals.clone(),
    };
    let solution = LinearStaticSolution {
        displacement: path.displacement,
        n_free,
        matrix_nonzeros: 0,
        stats: SolveStats {
            factor_nonzeros: None,
            iterations: None,
            relative_residual: *step
                .record
                .residuals
                .last()
                .expect("one iteration at least"),
        },
        assembly_s: setup_s,
        solve_s,
    };
    Ok((solution, stresses, effort))
}

/// The exact displacement at every node, three components per node.
fn nodal_exact(problem: &dyn ExactElasticity, mesh: &TetMesh) -> Vec<f64> {
    mesh.nodes
        .iter()
        .flat_map(|x| {
            let v = problem.displacement(x);
            [v.x, v.y, v.z]
        })
        .collect()
}

fn write_fields(
    path: &Path,
    mesh: &TetMesh,
    materials: &[LinearElastic],
    u: &[f64],
    problem: &dyn ExactElasticity,
) -> std::io::Result<()> {
    if let Some(dir) = path.parent() {
        std::fs::create_dir_all(dir)?;
    }
    let exact = nodal_exact(problem, mesh);
    let error: Vec<f64> = u.iter().zip(&exact).map(|(a, b)| a - b).collect();
    let stresses = element_stresses(mesh, materials, u);
    let stress: Vec<f64> = stresses
        .iter()
        .flat_map(|s| s.transpose().iter().copied().collect::<Vec<_>>())
        .collect();
    let mises: Vec<f64> = stresses.iter().map(von_mises).collect();
    write_vtu(
        path,
        mesh,
        &[
            VtuField {
                name: "displacement",
                components: 3,
                values: u,
            },
            VtuField {
                name: "exact_displacement",
                components: 3,
                values: &exact,
            },
            VtuField {
                name: "error",
                components: 3,
                values: &error,
            },
        ],
        &[
            VtuField {
                name: "stress",
                components: 9,
                values: &stress,
            },
            VtuField {
                name: "von_mises",
                components: 1,
                values: &mises,
            },
        ],
    )
}

#[cfg(test)]
mod tests {
    use super::newton_order;

    /// r_(k+1) = r_k²: order 2; r_(k+1) = r_k / 10: order 1; residuals at
    /// the rounding floor are ignored, and fewer than three above it give
    /// no order.
    #[test]
    fn newton_order_reads_the_rate_off_the_history() {
        let quadratic = [1e-1, 1e-2, 1e-4, 1e-8, 3e-15];
        assert!((newton_order(&quadratic).unwrap() - 2.0).abs() < 1e-12);
        let linear = [1e-1, 1e-2, 1e-3, 1e-4];
        assert!((newton_order(&linear).unwrap() - 1.0).abs() < 1e-12);
        assert_eq!(newton_order(&[1e-2, 1e-9, 1e-15]), None);
    }
}
