//! Implicit structural dynamics, M ü + C u̇ + f_int(u) = f_ext, as the
//! deployment paper (000, §2.2) runs it: lumped mass from the densities,
//! Rayleigh damping C = α M + β K₀ and implicit time stepping, with a
//! Newton solve per step.
//!
//! Integrators, for the state (u, v, a) at t_n:
//! - **Backward (implicit) Euler**, first order: v₁ = (u₁ − u₀)/Δt,
//!   a₁ = (v₁ − v₀)/Δt. Strongly dissipative (damps mode ω by a factor
//!   1/(1 + ω² Δt²)^½ per step), which is why the paper uses it to reach
//!   equilibrium.
//! - **Newmark average acceleration** (β = ¼, γ = ½), second order and
//!   energy-conserving for linear systems without damping:
//!   u₁ = u₀ + Δt v₀ + Δt² ((½ − β) a₀ + β a₁), v₁ = v₀ + Δt ((1 − γ) a₀ + γ a₁)
//!   (Hughes, "The Finite Element Method", §9.1).
//!
//! Both make v₁ and a₁ affine in u₁: v₁ = c_v u₁ + …, a₁ = c_a u₁ + …,
//! so each step is an equilibrium problem with the extra tangent
//! c_a M + c_v C (see [`Inertia`]).
//!
//! The stiffness-proportional damping uses K₀, the tangent of the
//! undeformed solid: constant, so the step's Newton tangent stays exact
//! (a tangent-dependent β K(u) would add a term in ∂K/∂u · v that the
//! Rayleigh model does not define).
//!
//! Lumped mass: the row sums of the P1 consistent mass, ρ V_e / 4 per node
//! and direction (exact for P1 tetrahedra: every row of the consistent
//! mass ρ V (1 + δ_ab)/20 sums to ρ V/4).

use super::assembly::CscMatrix;
use super::dofs::DofMap;
use super::linear_solver::LinearSolver;
use super::material::PointState;
use super::newton::{Equilibrium, Inertia, NewtonError, NewtonSettings, StepRecord};
use super::solid::{Solid, SolidError};
use rayon::prelude::*;

/// Time integrators.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Integrator {
    BackwardEuler,
    /// Newmark's family; (β, γ) = (¼, ½) is average acceleration.
    Newmark {
        beta: f64,
        gamma: f64,
    },
}

impl Integrator {
    pub const AVERAGE_ACCELERATION: Integrator = Integrator::Newmark {
        beta: 0.25,
        gamma: 0.5,
    };

    pub fn describe(&self) -> String {
        match self {
            Integrator::BackwardEuler => "backward Euler".into(),
            Integrator::Newmark { beta, gamma } => format!("Newmark (β = {beta}, γ = {gamma})"),
        }
    }
}

/// C = α M + β K₀.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Rayleigh {
    /// α [1/s].
    pub mass: f64,
    /// β [s].
    pub stiffness: f64,
}

/// Lumped mass per dof [kg]: ρ V_e / 4 to each node of each element, with
/// `densities` per material [kg/m³].
pub fn lumped_mass(solid: &Solid, densities: &[f64]) -> Vec<f64> {
    let mut mass = vec![0.0; solid.n_dofs()];
    for (e, tet) in solid.mesh.tets.iter().enumerate() {
        let share = densities[solid.element_material[e]] * solid.reference(e).volume / 4.0;
        for &n in tet {
            for c in 0..3 {
                mass[3 * n + c] += share;
            }
        }
    }
    mass
}

/// The state of a time integration.
#[derive(Clone, Debug, PartialEq)]
pub struct Motion {
    pub time: f64,
    pub displacement: Vec<f64>,
    pub velocity: Vec<f64>,
    pub acceleration: Vec<f64>,
    pub states: Vec<PointState>,
}

/// One step's inertia: the affine maps u₁ ↦ (v₁, a₁) and the forces.
struct StepInertia<'m> {
    mass: &'m [f64],
    rayleigh: Rayleigh,
    /// K₀ over all dofs, for the damping force.
    k0_full: Option<&'m CscMatrix>,
    /// K₀ over the free dofs, for the tangent.
    k0_free: Option<&'m CscMatrix>,
    dofs: &'m DofMap,
    /// v₁ = c_v u₁ + v_shift, a₁ = c_a u₁ + a_shift.
    c_v: f64,
    c_a: f64,
    v_shift: Vec<f64>,
    a_shift: Vec<f64>,
}

impl StepInertia<'_> {
    fn velocity(&self, u: &[f64]) -> Vec<f64> {
        u.iter()
            .zip(&self.v_shift)
            .map(|(u, s)| self.c_v * u + s)
            .collect()
    }

    fn acceleration(&self, u: &[f64]) -> Vec<f64> {
        u.iter()
            .zip(&self.a_shift)
            .map(|(u, s)| self.c_a * u + s)
            .collect()
    }
}

impl Inertia for StepInertia<'_> {
    fn add_force(&self, u: &[f64], residual: &mut [f64]) {
        let v = self.velocity(u);
        let a = self.acceleration(u);
        for d in 0..residual.len() {
            residual[d] += self.mass[d] * (a[d] + self.rayleigh.mass * v[d]);
        }
        if let Some(k0) = self.k0_full {
            let mut kv = vec![0.0; v.len()];
            k0.mul_symmetric(&v, &mut kv);
            residual
                .iter_mut()
                .zip(&kv)
                .for_each(|(r, f)| *r += self.rayleigh.stiffness * f);
        }
    }

    fn add_tangent(&self, k: &mut CscMatrix, lifting: &mut [f64], increment: &[f64]) {
        let diagonal: Vec<f64> = self
            .dofs
            .restrict(self.mass)
            .iter()
            .map(|m| m * (self.c_a + self.c_v * self.rayleigh.mass))
            .collect();
        k.add_diagonal(&diagonal);
        if let (Some(free), Some(full)) = (self.k0_free, self.k0_full) {
            let scale = self.c_v * self.rayleigh.stiffness;
            k.add_scaled(scale, free);
            // Prescribed columns of c_v β K₀ times the prescribed increment.
            let mut coupling = vec![0.0; increment.len()];
            full.mul_symmetric(increment, &mut coupling);
            let coupling = self.dofs.restrict(&coupling);
            lifting
                .iter_mut()
                .zip(&coupling)
                .for_each(|(l, c)| *l -= scale * c);
        }
    }
}

/// Time stepping of a solid.
pub struct Dynamics<'s, 'a> {
    equilibrium: Equilibrium<'s, 'a>,
    pub integrator: Integrator,
    pub rayleigh: Rayleigh,
    mass: Vec<f64>,
    k0: Option<(CscMatrix, CscMatrix)>,
}

impl<'s, 'a> Dynamics<'s, 'a> {
    /// `dofs` fixes which dofs are prescribed (their values come per step).
    pub fn new(
        solid: &'s Solid<'a>,
        dofs: DofMap,
        densities: &[f64],
        rayleigh: Rayleigh,
        integrator: Integrator,
        settings: NewtonSettings,
        solver: LinearSolver,
    ) -> Result<Self, SolidError> {
        let mass = lumped_mass(solid, densities);
        let k0 = if rayleigh.stiffness != 0.0 {
            let zero = vec![0.0; solid.n_dofs()];
            let states = vec![PointState::default(); solid.mesh.n_tets()];
            let mut free_dofs = dofs.clone();
            free_dofs.set_prescribed_values(&zero);
            let free = solid.evaluate(&zero, &states, Some(&free_dofs))?.stiffness;
            let all = DofMap::new(solid.mesh.n_nodes());
            let full = solid.evaluate(&zero, &states, Some(&all))?.stiffness;
            Some((full.expect("asked").0, free.expect("asked").0))
        } else {
            None
        };
        Ok(Self {
            equilibrium: Equilibrium::new(solid, dofs, settings, solver),
            integrator,
            rayleigh,
            mass,
            k0,
        })
    }

    pub fn mass(&self) -> &[f64] {
        &self.mass
    }

    /// The state at rest-free start: displacement `u0`, velocity `v0`, and
    /// the acceleration that balances them, a₀ = M⁻¹ (f_ext − f_int − C v₀)
    /// at free dofs (zero at prescribed dofs).
    pub fn start(
        &self,
        u0: Vec<f64>,
        v0: Vec<f64>,
        external: &[f64],
    ) -> Result<Motion, SolidError> {
        let solid = self.equilibrium.solid;
        let states = vec![PointState::default(); solid.mesh.n_tets()];
        let evaluation = solid.evaluate(&u0, &states, None)?;
        let mut damping: Vec<f64> = v0
            .iter()
            .zip(&self.mass)
            .map(|(v, m)| self.rayleigh.mass * m * v)
            .collect();
        if let Some((full, _)) = &self.k0 {
            let mut kv = vec![0.0; v0.len()];
            full.mul_symmetric(&v0, &mut kv);
            damping
                .iter_mut()
                .zip(&kv)
                .for_each(|(d, f)| *d += self.rayleigh.stiffness * f);
        }
        let acceleration = (0..u0.len())
            .into_par_iter()
            .map(|d| {
                if self.equilibrium.dofs.is_prescribed(d) {
                    0.0
                } else {
                    (external[d] - evaluation.force[d] - damping[d]) / self.mass[d]
                }
            })
            .collect();
        Ok(Motion {
            time: 0.0,
            displacement: u0,
            velocity: v0,
            acceleration,
            states: evaluation.states,
        })
    }

    /// Advances `motion` by `dt` to prescribed values `target` (full
    /// vector) under external force `external` at the new time.
    pub fn step(
        &self,
        step: usize,
        motion: &mut Motion,
        dt: f64,
        target: &[f64],
        external: &[f64],
    ) -> Result<StepRecord, NewtonError> {
        let (u0, v0, a0) = (&motion.displacement, &motion.velocity, &motion.acceleration);
        let (c_v, c_a, v_shift, a_shift) = match self.integrator {
            Integrator::BackwardEuler => {
                let c_v = 1.0 / dt;
                let c_a = 1.0 / (dt * dt);
                let v_shift: Vec<f64> = u0.iter().map(|u| -u / dt).collect();
                let a_shift = v_shift.iter().zip(v0).map(|(s, v)| (s - v) / dt).collect();
                (c_v, c_a, v_shift, a_shift)
            }
            Integrator::Newmark { beta, gamma } => {
                let c_a = 1.0 / (beta * dt * dt);
                let a_shift: Vec<f64> = (0..u0.len())
                    .map(|d| -(u0[d] + dt * v0[d]) * c_a - (0.5 - beta) / beta * a0[d])
                    .collect();
                let c_v = gamma * dt * c_a;
                let v_shift = (0..u0.len())
                    .map(|d| v0[d] + dt * ((1.0 - gamma) * a0[d] + gamma * a_shift[d]))
                    .collect();
                (c_v, c_a, v_shift, a_shift)
            }
        };
        let inertia = StepInertia {
            mass: &self.mass,
            rayleigh: self.rayleigh,
            k0_full: self.k0.as_ref().map(|k| &k.0),
            k0_free: self.k0.as_ref().map(|k| &k.1),
            dofs: &self.equilibrium.dofs,
            c_v,
            c_a,
            v_shift,
            a_shift,
        };
        let mut u = u0.clone();
        let converged = self.equilibrium.solve(
            step,
            &mut u,
            target,
            external,
            &motion.states,
            Some(&inertia),
        )?;
        motion.velocity = inertia.velocity(&u);
        motion.acceleration = inertia.acceleration(&u);
        if let (Some(contact), Some(evaluation)) = (
            self.equilibrium.solid.contact,
            &converged.evaluation.contact,
        ) {
            contact.commit(evaluation, &u);
        }
        motion.displacement = u;
        motion.states = converged.evaluation.states;
        motion.time += dt;
        Ok(converged.record)
    }

    /// Steps with fixed loads until the motion has died out: the kinetic
    /// energy below `criterion.kinetic` times its peak *and* the static
    /// residual ‖(f_int − f_ext)_f‖ below `criterion.residual` times the
    /// force scale (the paper runs the implicit-Euler dynamics "until
    /// equilibrium"; this is the stated criterion). The kinetic energy alone
    /// would stop at a turning point of an oscillation, where it vanishes
    /// for an instant; the residual does not. Errors after `max_steps`.
    pub fn run_to_equilibrium(
        &self,
        motion: &mut Motion,
        dt: f64,
        target: &[f64],
        external: &[f64],
        criterion: EquilibriumCriterion,
        max_steps: usize,
    ) -> Result<EquilibriumRun, NewtonError> {
        let solid = self.equilibrium.solid;
        let dofs = &self.equilibrium.dofs;
        let mut peak = self.kinetic_energy(motion);
        let mut newton_iterations = 0;
        let mut residual = f64::INFINITY;
        for step in 1..=max_steps {
            newton_iterations += self.step(step, motion, dt, target, external)?.iterations;
            let kinetic = self.kinetic_energy(motion);
            peak = peak.max(kinetic);
            if !(peak > 0.0 && kinetic <= criterion.kinetic * peak) {
                continue;
            }
            let evaluation = solid
                .evaluate(&motion.displacement, &motion.states, None)
                .map_err(|source| NewtonError::Solid {
                    step,
                    iteration: 0,
                    source,
                })?;
            let r: Vec<f64> = evaluation
                .force
                .iter()
                .zip(external)
                .map(|(f, e)| f - e)
                .collect();
            let norm = |v: &[f64]| v.iter().map(|x| x * x).sum::<f64>().sqrt();
            let scale = norm(&evaluation.force).max(norm(external));
            residual = norm(&dofs.restrict(&r)) / scale.max(f64::MIN_POSITIVE);
            if residual <= criterion.residual {
                return Ok(EquilibriumRun {
                    steps: step,
                    final_kinetic_energy: kinetic,
                    peak_kinetic_energy: peak,
                    static_residual: residual,
                    newton_iterations,
                });
            }
        }
        Err(NewtonError::NoEquilibrium {
            steps: max_steps,
            ratio: self.kinetic_energy(motion) / peak.max(f64::MIN_POSITIVE),
            residual,
        })
    }

    /// Kinetic energy ½ vᵀ M v [J].
    pub fn kinetic_energy(&self, motion: &Motion) -> f64 {
        0.5 * motion
            .velocity
            .iter()
            .zip(&self.mass)
            .map(|(v, m)| m * v * v)
            .sum::<f64>()
    }
}

/// When a run to equilibrium stops (see [`Dynamics::run_to_equilibrium`]).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct EquilibriumCriterion {
    /// Kinetic energy relative to its peak.
    pub kinetic: f64,
    /// Static residual relative to the force scale.
    pub residual: f64,
}

/// How a run to equilibrium ended.
#[derive(Clone, Debug, PartialEq)]
pub struct EquilibriumRun {
    pub steps: usize,
    pub final_kinetic_energy: f64,
    pub peak_kinetic_energy: f64,
    /// ‖(f_int − f_ext)_f‖ / force scale at the stop.
    pub static_residual: f64,
    pub newton_iterations: usize,
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::fem::linear_elastic::LinearElastic;
    use crate::fem::material::Material;
    use crate::fem::solid::Formulation;
    use crate::mesh::generate::cuboid;

    /// Backward Euler with Rayleigh damping, run to equilibrium under a
    /// constant end load, settles on the static solution: with the static
    /// residual at 1e-8 the displacement is within 1e-6 of the static one
    /// (observed 3e-7: the error is κ(K) times the residual, and the tip
    /// mode of this slender bar is soft).
    #[test]
    fn run_to_equilibrium_reaches_the_static_solution() {
        use crate::fem::statics::solve_default;
        let mesh = cuboid([0.0; 3], [1.0, 0.2, 0.2], [8, 2, 2]);
        let law = Material::LinearElastic(LinearElastic::from_young_poisson(1e5, 0.3).unwrap());
        let solid = Solid::uniform(&mesh, &law, &[], Formulation::Standard).unwrap();
        let mut dofs = DofMap::new(mesh.n_nodes());
        for n in mesh.nodes_where(|x| x.x < 1e-12) {
            dofs.prescribe_all((0..3).map(|c| (n, c, 0.0)));
        }
        let n = solid.n_dofs();
        let mut external = vec![0.0; n];
        let tip = mesh.nodes_where(|x| x.x > 1.0 - 1e-12);
        for &t in &tip {
            external[3 * t] = 10.0 / tip.len() as f64;
        }
        let zero = vec![0.0; n];
        let statics = solve_default(&solid, dofs.clone(), &external, &[1.0]).unwrap();
        let dynamics = Dynamics::new(
            &solid,
            dofs,
            &[1000.0],
            Rayleigh {
                mass: 10.0,
                stiffness: 1e-3,
            },
            Integrator::BackwardEuler,
            NewtonSettings::default(),
            LinearSolver::Cholesky,
        )
        .unwrap();
        let criterion = EquilibriumCriterion {
            kinetic: 1e-12,
            residual: 1e-8,
        };
        let mut motion = dynamics
            .start(zero.clone(), zero.clone(), &external)
            .unwrap();
        let run = dynamics
            .run_to_equilibrium(&mut motion, 5e-3, &zero, &external, criterion, 20_000)
            .unwrap();
        assert!(run.final_kinetic_energy <= 1e-12 * run.peak_kinetic_energy);
        assert!(run.static_residual <= 1e-8);
        let scale = statics
            .displacement
            .iter()
            .fold(0.0f64, |m, v| m.max(v.abs()));
        for (a, b) in motion.displacement.iter().zip(&statics.displacement) {
            assert!((a - b).abs() <= 1e-6 * scale, "{a} vs {b}");
        }
        // Too few steps: an error that says how far it got.
        let mut again = dynamics
            .start(zero.clone(), zero.clone(), &external)
            .unwrap();
        let error = dynamics
            .run_to_equilibrium(&mut again, 5e-3, &zero, &external, criterion, 3)
            .unwrap_err();
        assert!(
            matches!(error, NewtonError::NoEquilibrium { steps: 3, .. }),
            "{error}"
        );
    }

    /// Total energy of an undamped linear system under average
    /// acceleration is conserved exactly (Hughes §9.1.3); backward Euler
    /// dissipates it every step.
    #[test]
    fn average_acceleration_conserves_energy_and_backward_euler_dissipates_it() {
        let mesh = cuboid([0.0; 3], [1.0, 0.2, 0.2], [8, 2, 2]);
        let law = Material::LinearElastic(LinearElastic::from_young_poisson(1e5, 0.0).unwrap());
        let solid = Solid::uniform(&mesh, &law, &[], Formulation::Standard).unwrap();
        let mut dofs = DofMap::new(mesh.n_nodes());
        for n in mesh.nodes_where(|x| x.x < 1e-12) {
            dofs.prescribe_all((0..3).map(|c| (n, c, 0.0)));
        }
        let n = solid.n_dofs();
        let u0: Vec<f64> = (0..n)
            .map(|d| {
                if d % 3 == 0 {
                    0.01 * mesh.nodes[d / 3].x
                } else {
                    0.0
                }
            })
            .collect();
        let zero = vec![0.0; n];
        for (integrator, conserves) in [
            (Integrator::AVERAGE_ACCELERATION, true),
            (Integrator::BackwardEuler, false),
        ] {
            let dynamics = Dynamics::new(
                &solid,
                dofs.clone(),
                &[1000.0],
                Rayleigh::default(),
                integrator,
                NewtonSettings::default(),
                LinearSolver::Cholesky,
            )
            .unwrap();
            let mut motion = dynamics.start(u0.clone(), zero.clone(), &zero).unwrap();
            let total = |m: &Motion| {
                let strain = solid
                    .evaluate(&m.displacement, &m.states, None)
                    .unwrap()
                    .energy
                    .unwrap();
                strain + dynamics.kinetic_energy(m)
            };
            let e0 = total(&motion);
            let mut previous = e0;
            for step in 1..=40 {
                dynamics
                    .step(step, &mut motion, 2e-3, &zero, &zero)
                    .unwrap();
                let e = total(&motion);
                if conserves {
                    assert!((e - e0).abs() <= 1e-8 * e0, "step {step}: {e} vs {e0}");
                } else {
                    assert!(e < previous, "step {step}: {e} ≥ {previous}");
                }
                previous = e;
            }
        }
    }

    /// A block dropped 1 mm onto a rigid plane (penalty contact, friction
    /// committed every step) falls, bounces and comes to rest on it: at
    /// equilibrium the contact carries its whole weight (to the static
    /// residual, 1e-8) and the base rests at the penetration the penalty
    /// needs, p/ε_N.
    #[test]
    fn a_dropped_block_comes_to_rest_on_a_plane_carrying_its_weight() {
        use crate::contact::friction::Coulomb;
        use crate::contact::obstacle::Obstacle;
        use crate::contact::surface::ContactSurface;
        use crate::contact::{Contact, Interaction, Penalty};
        use crate::mesh::TagRef;
        use nalgebra::{Point3, Vector3};
        let mesh = cuboid([0.0; 3], [0.1, 0.1, 0.05], [3, 3, 2]);
        let base = mesh.resolve_tag(2, &TagRef::Name("z0".into())).unwrap();
        let penalty = 1e11;
        let contact = Contact::new(vec![Interaction::Obstacle {
            surface: ContactSurface::from_tag(&mesh, base).unwrap(),
            obstacle: Obstacle::Plane {
                point: Point3::new(0.0, 0.0, -1e-3),
                normal: Vector3::z_axis(),
            },
            penalty: Penalty {
                normal: penalty,
                tangential: penalty,
                friction: Coulomb { coefficient: 0.3 },
            },
        }]);
        let law = Material::LinearElastic(LinearElastic::from_young_poisson(1e7, 0.3).unwrap());
        let solid = Solid::uniform(&mesh, &law, &[], Formulation::Standard)
            .unwrap()
            .with_contact(&contact);
        let density = 1000.0;
        let dynamics = Dynamics::new(
            &solid,
            DofMap::new(mesh.n_nodes()),
            &[density],
            Rayleigh {
                mass: 200.0,
                stiffness: 0.0,
            },
            Integrator::BackwardEuler,
            NewtonSettings::default(),
            LinearSolver::Cholesky,
        )
        .unwrap();
        let n = solid.n_dofs();
        let weight: Vec<f64> = (0..n)
            .map(|d| {
                if d % 3 == 2 {
                    -9.81 * dynamics.mass()[d]
                } else {
                    0.0
                }
            })
            .collect();
        let total_weight = 9.81 * density * 0.1 * 0.1 * 0.05;
        let zero = vec![0.0; n];
        let mut motion = dynamics.start(zero.clone(), zero.clone(), &weight).unwrap();
        let criterion = EquilibriumCriterion {
            kinetic: 1e-12,
            residual: 1e-8,
        };
        dynamics
            .run_to_equilibrium(&mut motion, 1e-3, &zero, &weight, criterion, 5_000)
            .unwrap();
        let evaluation = solid
            .evaluate(&motion.displacement, &motion.states, None)
            .unwrap();
        let contact = evaluation.contact.unwrap();
        approx::assert_relative_eq!(
            contact.total_normal_force(0),
            total_weight,
            max_relative = 1e-7
        );
        // The mean penetration carries the mean pressure: Σ A g ε = W.
        let mean_gap = contact
            .points
            .iter()
            .map(|p| p.gap * p.area.unwrap())
            .sum::<f64>()
            / 0.01;
        approx::assert_relative_eq!(
            -mean_gap * penalty,
            total_weight / 0.01,
            max_relative = 1e-6
        );
    }
}
