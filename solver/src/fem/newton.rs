//! Equilibrium of the discrete solid by Newton's method with a
//! backtracking line search: the static solver, and the per-step solver
//! of implicit dynamics (which adds inertia and damping through [`Inertia`]).
//!
//! At iterate u with prescribed target ū_p, one iteration solves
//! K_ff Δu_f = −R_f(u) − K_fp Δu_p, Δu_p = ū_p − u_p,
//! with R = f_int(u) − f_ext and K = ∂R/∂u (consistent, so convergence is
//! quadratic near the solution: the residual history records it). The step
//! u + s Δu takes the largest s in {1, ½, ¼, …} that keeps every element
//! valid (det F > 0) and decreases ‖R_f‖ (Armijo, c = 10⁻⁴; the first
//! iteration of a step that moves prescribed dofs only needs validity,
//! since it changes the problem).
//!
//! Convergence: the prescribed values are reached, ‖s Δu‖ ≤ tol_u ‖u‖,
//! and ‖R_f‖ ≤ tol_r · ref with ref = max(‖f_ext‖, ‖f_int‖) over all dofs
//! (reactions included, so displacement-driven problems have a scale) or,
//! failing that, the residual has stopped falling (its rounding floor).
//! Both scales are the largest met so far on the path, so a step whose
//! solution is the undeformed state (unloading back through λ = 1) still
//! has one.
//!
//! The tangent is symmetric; it is factorised by Cholesky and, where that
//! meets a non-positive pivot (an unstable iterate: the first of a large
//! step of a nearly incompressible solid, a buckling structure), by LU, the
//! line search then keeping the iteration on course. Slipping friction
//! makes it unsymmetric, and LU then solves it from the start. The step
//! records how often either happened.

use super::assembly::CscMatrix;
use super::dofs::DofMap;
use super::linear_solver::{LinearSolver, SolveError, solve_indefinite, solve_ordered};
use super::material::PointState;
use super::ordering::nested_dissection;
use super::solid::{Evaluation, Solid, SolidError};
use std::sync::atomic::{AtomicU64, Ordering};
use thiserror::Error;

#[derive(Clone, Copy, Debug, PartialEq)]
pub struct NewtonSettings {
    pub max_iterations: usize,
    /// tol_r, relative to the force scale.
    pub residual_tolerance: f64,
    /// tol_u, relative to ‖u‖.
    pub increment_tolerance: f64,
    /// Halvings of the step the line search may try.
    pub max_bisections: usize,
}

impl Default for NewtonSettings {
    fn default() -> Self {
        Self {
            max_iterations: 30,
            residual_tolerance: 1e-10,
            increment_tolerance: 1e-10,
            max_bisections: 8,
        }
    }
}

/// Where Newton stopped, and why.
#[derive(Debug, Error, Clone, PartialEq)]
pub enum NewtonError {
    #[error("step {step}, iteration {iteration}: {source}")]
    Solid {
        step: usize,
        iteration: usize,
        source: SolidError,
    },
    #[error("step {step}, iteration {iteration}: the tangent solve failed: {message}")]
    Solve {
        step: usize,
        iteration: usize,
        message: String,
    },
    #[error(
        "step {step}: no convergence in {iterations} iterations (relative residual {residual:.3e}, relative increment {increment:.3e}); the largest residual is at node {node} ({:.4e}, {:.4e}, {:.4e}) m",
        position[0], position[1], position[2]
    )]
    NotConverged {
        step: usize,
        iterations: usize,
        residual: f64,
        increment: f64,
        node: usize,
        position: [f64; 3],
    },
    #[error("step {step}: the {what} is not finite at node {node}, component {component}")]
    NonFiniteInput {
        step: usize,
        what: &'static str,
        node: usize,
        component: usize,
    },
    #[error(
        "no equilibrium after {steps} time steps: the kinetic energy is {ratio:.3e} of its peak and the last static residual checked {residual:.3e}"
    )]
    NoEquilibrium {
        steps: usize,
        ratio: f64,
        residual: f64,
    },
    #[error(
        "step {step}, iteration {iteration}: diverged, relative residual {residual:.3e} (non-finite or 10¹⁰ times the step's first)"
    )]
    Diverged {
        step: usize,
        iteration: usize,
        residual: f64,
    },
}

/// The effort of one converged step.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct StepRecord {
    pub iterations: usize,
    /// ‖R_f‖ / ref after each iteration.
    pub residuals: Vec<f64>,
    /// ‖s Δu‖ / ‖u‖ after each iteration.
    pub increments: Vec<f64>,
    /// Halvings the line search made, summed over the step.
    pub bisections: usize,
    /// Iterations whose tangent was indefinite (solved by LU).
    pub indefinite_tangents: usize,
    /// Iterations whose tangent was unsymmetric, from slipping friction
    /// (solved by LU).
    pub unsymmetric_tangents: usize,
}

/// Inertia and damping of a time step, as extra residual and tangent
/// terms at the iterate (see `dynamics`).
pub trait Inertia {
    /// Adds the inertia and damping forces at displacement `u` to `residual`.
    fn add_force(&self, u: &[f64], residual: &mut [f64]);
    /// Adds their derivative to the tangent K_ff, and to `lifting` their
    /// prescribed columns times `increment` (the prescribed Δu_p, full vector).
    fn add_tangent(&self, k: &mut CscMatrix, lifting: &mut [f64], increment: &[f64]);
}

/// Newton on one step: the solid, its constraints and loads, and the
/// state the step starts from.
pub struct Equilibrium<'s, 'a> {
    pub solid: &'s Solid<'a>,
    /// The constrained dofs (values unused: targets come per step).
    pub dofs: DofMap,
    pub settings: NewtonSettings,
    pub solver: LinearSolver,
    order: Option<Vec<usize>>,
    /// The largest force and displacement norms met on the path so far.
    force_scale: Scale,
    displacement_scale: Scale,
}

/// The converged result of one step.
pub struct Converged {
    pub evaluation: Evaluation,
    pub record: StepRecord,
}

impl<'s, 'a> Equilibrium<'s, 'a> {
    pub fn new(
        solid: &'s Solid<'a>,
        dofs: DofMap,
        settings: NewtonSettings,
        solver: LinearSolver,
    ) -> Self {
        // The elimination order depends only on the mesh and the
        // constraints: computed once for every iteration of every step.
        let order = matches!(solver, LinearSolver::Cholesky)
            .then(|| nested_dissection(solid.mesh, solid.graph(), &dofs));
        Self {
            solid,
            dofs,
            settings,
            solver,
            order,
            force_scale: Scale::default(),
            displacement_scale: Scale::default(),
        }
    }

    /// Solves R(u) = 0 with u_p = `target` at the prescribed dofs (full
    /// vector; free entries ignored), starting from `u` (updated in place),
    /// with material history `committed` and external force `external`.
    pub fn solve(
        &self,
        step: usize,
        u: &mut [f64],
        target: &[f64],
        external: &[f64],
        committed: &[PointState],
        inertia: Option<&dyn Inertia>,
    ) -> Result<Converged, NewtonError> {
        let solid_error = |iteration: usize| {
            move |source| NewtonError::Solid {
                step,
                iteration,
                source,
            }
        };
        let residual_of = |evaluation: &Evaluation, u: &[f64]| {
            let mut r: Vec<f64> = evaluation
                .force
                .iter()
                .zip(external)
                .map(|(f, e)| f - e)
                .collect();
            if let Some(inertia) = inertia {
                inertia.add_force(u, &mut r);
            }
            r
        };
        let input = |what: &'static str, values: &[f64], only_prescribed: bool| match (0..values
            .len())
            .find(|&d| (!only_prescribed || self.dofs.is_prescribed(d)) && !values[d].is_finite())
        {
            Some(d) => Err(NewtonError::NonFiniteInput {
                step,
                what,
                node: d / 3,
                component: d % 3,
            }),
            None => Ok(()),
        };
        input("prescribed displacement", target, true)?;
        input("external force", external, false)?;
        let mut record = StepRecord::default();
        let mut increment_dofs = self.dofs.clone();
        let mut first_residual = None;
        for iteration in 1..=self.settings.max_iterations {
            let increment: Vec<f64> = (0..u.len())
                .map(|d| {
                    if self.dofs.is_prescribed(d) {
                        target[d] - u[d]
                    } else {
                        0.0
                    }
                })
                .collect();
            let moves_constraints = increment.iter().any(|&v| v != 0.0);
            increment_dofs.set_prescribed_values(&increment);
            let evaluation = self
                .solid
                .evaluate(u, committed, Some(&increment_dofs))
                .map_err(solid_error(iteration))?;
            let residual = residual_of(&evaluation, u);
            let scale = force_scale(&evaluation.force, external);
            let (mut k, mut lifting) = evaluation.stiffness.expect("tangent requested");
            if let Some(inertia) = inertia {
                inertia.add_tangent(&mut k, &mut lifting, &increment);
            }
            let mut rhs = self.dofs.restrict(&residual);
            rhs.iter_mut().zip(&lifting).for_each(|(r, l)| *r = -*r + l);
            let solve_error = |e: SolveError| NewtonError::Solve {
                step,
                iteration,
                message: e.to_string(),
            };
            let solution = if evaluation.symmetric {
                solve_ordered(&k, &rhs, self.solver, self.order.as_deref())
            } else {
                record.unsymmetric_tangents += 1;
                solve_indefinite(&k, &rhs)
            };
            let du_free = match solution {
                Ok((du, _)) => du,
                Err(SolveError::NotPositiveDefinite { .. }) => {
                    record.indefinite_tangents += 1;
                    solve_indefinite(&k, &rhs).map_err(solve_error)?.0
                }
                Err(e) => return Err(solve_error(e)),
            };
            let mut du = increment_dofs.expand(&du_free);
            let start_norm = norm(&self.dofs.restrict(&residual));
            // Line search.
            let mut s = 1.0;
            let mut accepted = None;
            let mut last_error = None;
            for bisection in 0..=self.settings.max_bisections {
                // A full step lands on the prescribed targets exactly.
                let trial: Vec<f64> = (0..u.len())
                    .map(|d| {
                        if s == 1.0 && self.dofs.is_prescribed(d) {
                            target[d]
                        } else {
                            u[d] + s * du[d]
                        }
                    })
                    .collect();
                match self.solid.evaluate(&trial, committed, None) {
                    Ok(next) => {
                        let r = residual_of(&next, &trial);
                        let r_norm = norm(&self.dofs.restrict(&r));
                        let decreases = r_norm <= (1.0 - 1e-4 * s) * start_norm;
                        if moves_constraints
                            || decreases
                            || bisection == self.settings.max_bisections
                        {
                            accepted = Some((trial, next, r_norm));
                            record.bisections += bisection;
                            break;
                        }
                    }
                    Err(e) => last_error = Some(e),
                }
                s *= 0.5;
            }
            let Some((trial, next, r_norm)) = accepted else {
                return Err(solid_error(iteration)(last_error.expect("a trial failed")));
            };
            du.iter_mut().for_each(|d| *d *= s);
            u.copy_from_slice(&trial);
            let scale = scale
                .max(force_scale(&next.force, external))
                .max(self.force_scale.get());
            let relative = if scale > 0.0 { r_norm / scale } else { 0.0 };
            let u_norm = norm(u).max(self.displacement_scale.get());
            let du_relative = if u_norm > 0.0 {
                norm(&du) / u_norm
            } else {
                0.0
            };
            record.iterations = iteration;
            record.residuals.push(relative);
            record.increments.push(du_relative);
            let first = *first_residual.get_or_insert(relative.max(f64::MIN_POSITIVE));
            if !relative.is_finite() || relative > 1e10 * first.max(1e-300) && relative > 1.0 {
                return Err(NewtonError::Diverged {
                    step,
                    iteration,
                    residual: relative,
                });
            }
            let reached = (0..u.len()).all(|d| !self.dofs.is_prescribed(d) || u[d] == target[d]);
            // Below tol_u the increment cannot reduce a residual that has
            // stopped falling: that residual is the rounding floor of the
            // system (‖R‖ ~ ε κ(K) ‖f‖, large for ν → 0.5), not an error.
            let stagnated = record.residuals.len() >= 2
                && relative >= 0.5 * record.residuals[record.residuals.len() - 2];
            if reached
                && du_relative <= self.settings.increment_tolerance
                && (relative <= self.settings.residual_tolerance || stagnated)
            {
                self.force_scale.set(scale);
                self.displacement_scale.set(u_norm);
                return Ok(Converged {
                    evaluation: next,
                    record,
                });
            }
        }
        let evaluation = self
            .solid
            .evaluate(u, committed, None)
            .map_err(solid_error(0))?;
        let residual = residual_of(&evaluation, u);
        let node = (0..u.len() / 3)
            .max_by(|&a, &b| {
                let load = |n: usize| {
                    (0..3)
                        .filter(|c| !self.dofs.is_prescribed(3 * n + c))
                        .map(|c| residual[3 * n + c].powi(2))
                        .sum::<f64>()
                };
                load(a).total_cmp(&load(b))
            })
            .unwrap_or(0);
        Err(NewtonError::NotConverged {
            step,
            iterations: record.iterations,
            residual: *record.residuals.last().unwrap_or(&f64::NAN),
            increment: *record.increments.last().unwrap_or(&f64::NAN),
            node,
            position: self.solid.mesh.nodes[node].coords.into(),
        })
    }
}

/// A norm remembered across steps; atomic so an `Equilibrium` can be
/// shared with the parallel code around it.
#[derive(Default)]
struct Scale(AtomicU64);

impl Scale {
    fn get(&self) -> f64 {
        f64::from_bits(self.0.load(Ordering::Relaxed))
    }

    fn set(&self, value: f64) {
        self.0.store(value.to_bits(), Ordering::Relaxed);
    }
}

fn norm(v: &[f64]) -> f64 {
    v.iter().map(|x| x * x).sum::<f64>().sqrt()
}

/// max(‖f_ext‖, ‖f_int‖) over all dofs.
fn force_scale(internal: &[f64], external: &[f64]) -> f64 {
    norm(internal).max(norm(external))
}
