//! Weakly compressible SPH (Monaghan 1994; Morris et al. 1997): fluid
//! particles carrying mass, density and velocity, the density from the
//! continuity equation, the pressure from an equation of state, and
//! accelerations from the pressure, Morris's laminar viscosity, Monaghan's
//! bulk viscosity and a body force, bounded by periodic axes and by wall
//! particles (`walls`), and advanced by the symplectic Euler scheme
//!   v^{n+1} = v^n + Δt a(x^n, v^n, ρ^n),  x^{n+1} = x^n + Δt v^{n+1},
//!   ρ^{n+1} = ρ^n + Δt (dρ/dt)(x^n, v^{n+1}),
//! with the time step limited by the CFL condition Δt ≤ 0.25 h/(c0 + |v|),
//! the viscous condition Δt ≤ 0.125 h²/ν and the force condition
//! Δt ≤ 0.25 √(h/|a|) (Morris et al. 1997, eqs. 17–19). Wall particles move
//! with their prescribed velocities.
//!
//! A step whose state is not finite, whose density leaves [ρ0/2, 2ρ0] (the
//! weakly compressible assumption broken: the time step or the sound speed
//! is wrong), or which carries a fluid particle out of the domain across a
//! non-periodic axis (through a wall) stops with an error naming the
//! particle and the step.

use super::eos::Eos;
use super::kernel::{Dimension, Kernel};
use super::neighbours::{Domain, Neighbours, VerletList, candidates_within};
use super::operators::{Particles, Terms, pair_gradients, per_particle};
use super::walls::{FluidField, WallState, Walls};
use rayon::prelude::*;
use thiserror::Error;

/// The fluid and the setting it flows in.
#[derive(Clone, Debug, PartialEq)]
pub struct Fluid {
    /// The law, which also gives ρ0 and c0.
    pub eos: Eos,
    /// μ [Pa s].
    pub viscosity: f64,
    /// Monaghan's α and the density diffusion's δ (0: off).
    pub artificial_viscosity: f64,
    pub density_diffusion: f64,
    pub kernel: Kernel,
    pub dimension: Dimension,
    /// h [m].
    pub smoothing_length: f64,
    /// A liquid with a free surface holds no tension: pressures below the
    /// background p(ρ0) are cut to it, which keeps the surface's particles
    /// from the tensile instability (Swegle et al. 1995) that otherwise
    /// clumps and ejects them where the truncated kernel rarefies them.
    pub free_surface: bool,
    /// Periodic axes wrap; fluid leaving a non-periodic axis is lost.
    pub domain: Domain,
    /// g [m/s²].
    pub body_force: [f64; 3],
}

/// The particles' state: fluid, and the walls that bound it.
#[derive(Clone, Debug, PartialEq)]
pub struct State {
    pub time: f64,
    pub position: Vec<[f64; 3]>,
    pub velocity: Vec<[f64; 3]>,
    pub density: Vec<f64>,
    pub mass: Vec<f64>,
    pub walls: Walls,
    /// The neighbour list carried from step to step (rebuilt by `step` as
    /// the particles move; start from `VerletList::default()`).
    pub neighbour_list: VerletList,
}

/// The fluid's rates at a state, with the pressures they came from.
#[derive(Clone, Debug, PartialEq)]
pub struct Evaluation {
    /// dv/dt of each fluid particle, body force included [m/s²].
    pub acceleration: Vec<[f64; 3]>,
    /// dρ/dt [kg/(m³ s)].
    pub density_rate: Vec<f64>,
    /// p of each fluid particle [Pa].
    pub pressure: Vec<f64>,
    /// What the fluid imposes on each wall particle.
    pub walls: Vec<WallState>,
}

/// The fluid and wall particles as the operators read them.
struct Assembly<'a> {
    mass: Vec<f64>,
    density: Vec<f64>,
    pressure_term: Vec<f64>,
    inverse_density: Vec<f64>,
    velocity: Vec<[f64; 3]>,
    viscous_velocity: Vec<[f64; 3]>,
    fluid: usize,
    lists: &'a Neighbours,
    pair_gradient: std::borrow::Cow<'a, [f64]>,
    /// The fluid's pressures and the walls' states.
    pressure: Vec<f64>,
    walls: Vec<WallState>,
}

impl Assembly<'_> {
    fn particles(&self, fluid: &Fluid) -> Particles<'_> {
        Particles {
            mass: &self.mass,
            density: &self.density,
            pressure_term: &self.pressure_term,
            inverse_density: &self.inverse_density,
            velocity: &self.velocity,
            viscous_velocity: &self.viscous_velocity,
            fluid: self.fluid,
            neighbours: self.lists,
            pair_gradient: &self.pair_gradient,
            smoothing_length: fluid.smoothing_length,
        }
    }
}

#[derive(Debug, Error, Clone, PartialEq)]
pub enum SphError {
    #[error("step {step}: particle {particle} at ({:.4e}, {:.4e}, {:.4e}) m has a non-finite {what}", position[0], position[1], position[2])]
    NonFinite {
        step: usize,
        particle: usize,
        what: &'static str,
        position: [f64; 3],
    },
    #[error(
        "step {step}: particle {particle} reached density {density:.4e} kg/m³, outside [ρ0/2, 2ρ0]: the flow is no longer weakly compressible (time step or sound speed too small)"
    )]
    Density {
        step: usize,
        particle: usize,
        density: f64,
    },
    #[error(
        "step {step}: particle {particle} left the domain at ({:.4e}, {:.4e}, {:.4e}) m across axis {axis}: it passed through a wall (too few wall layers, or a time step too large)", position[0], position[1], position[2]
    )]
    Lost {
        step: usize,
        particle: usize,
        axis: usize,
        position: [f64; 3],
    },
}

impl Fluid {
    /// c0 [m/s].
    pub fn sound_speed(&self) -> f64 {
        self.eos.sound_speed(self.eos.reference_density())
    }

    /// The largest stable time step for `state` [s].
    pub fn time_step(&self, state: &State, accelerations: &[[f64; 3]]) -> f64 {
        let h = self.smoothing_length;
        let norm = |v: &[f64; 3]| (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt();
        let speed = state.velocity.iter().map(norm).fold(0.0, f64::max);
        let acceleration = accelerations.iter().map(norm).fold(0.0, f64::max);
        let nu = self.viscosity / self.eos.reference_density();
        let mut dt = 0.25 * h / (self.sound_speed() + speed);
        if nu > 0.0 {
            dt = dt.min(0.125 * h * h / nu);
        }
        if acceleration > 0.0 {
            dt = dt.min(0.25 * (h / acceleration).sqrt());
        }
        dt
    }

    /// Fluid then wall positions, and the pairs `Particles::half_rates`
    /// reads: each fluid pair once under its lower index, each fluid–wall
    /// pair under both (the wall's states need its fluid), no wall–wall.
    fn positions(state: &State) -> (Vec<[f64; 3]>, impl Fn(usize, usize) -> bool + Sync + use<>) {
        let fluid = state.mass.len();
        let mut position = state.position.clone();
        position.extend_from_slice(&state.walls.position);
        let wanted = move |i: usize, j: usize| match (i < fluid, j < fluid) {
            (true, true) => i < j,
            (true, false) | (false, true) => true,
            (false, false) => false,
        };
        (position, wanted)
    }

    /// The skin of the Verlet list: a tenth of the support. LAMMPS's runs
    /// of these cases were fastest with it among skins of 0.05 to 0.3
    /// (reference/lammps/README.md); ours rebuilds the list every few tens
    /// of steps in the dam break and never in the channels.
    fn skin(&self) -> f64 {
        0.1 * Kernel::SUPPORT * self.smoothing_length
    }

    /// Everything the operators read at `state` with neighbours `lists`:
    /// the pressures, and the walls' states from the fluid around them.
    fn assemble<'a>(
        &self,
        state: &State,
        lists: &'a Neighbours,
        pair_gradient: std::borrow::Cow<'a, [f64]>,
    ) -> Assembly<'a> {
        let fluid = state.mass.len();
        let floor = if self.free_surface {
            self.eos.pressure(self.eos.reference_density(), 0.0)
        } else {
            f64::NEG_INFINITY
        };
        let pressure: Vec<f64> = state
            .density
            .iter()
            .map(|&r| self.eos.pressure(r, 0.0).max(floor))
            .collect();
        let field = FluidField {
            pressure: &pressure,
            density: &state.density,
            velocity: &state.velocity,
            eos: &self.eos,
            kernel: self.kernel,
            dimension: self.dimension,
            smoothing_length: self.smoothing_length,
            body_force: self.body_force,
        };
        let walls: Vec<WallState> = (0..state.walls.len())
            .into_par_iter()
            .map(|w| field.wall_state(state.walls.velocity[w], lists.of(fluid + w)))
            .collect();
        let chain = |own: &[f64], wall: fn(&WallState) -> f64| -> Vec<f64> {
            own.iter().copied().chain(walls.iter().map(wall)).collect()
        };
        let mut velocity = state.velocity.clone();
        velocity.extend_from_slice(&state.walls.velocity);
        let mut viscous_velocity = state.velocity.clone();
        viscous_velocity.extend(walls.iter().map(|w| w.viscous_velocity));
        let density = chain(&state.density, |w| w.density);
        let all_pressure = chain(&pressure, |w| w.pressure);
        let (pressure_term, inverse_density) = per_particle(&all_pressure, &density);
        Assembly {
            pressure_term,
            inverse_density,
            mass: state
                .mass
                .iter()
                .chain(&state.walls.mass)
                .copied()
                .collect(),
            density,
            velocity,
            viscous_velocity,
            fluid,
            pair_gradient,
            lists,
            pressure,
            walls,
        }
    }

    fn terms(&self) -> Terms {
        Terms {
            viscosity: self.viscosity,
            artificial_viscosity: self.artificial_viscosity,
            density_diffusion: self.density_diffusion,
            sound_speed: self.sound_speed(),
        }
    }

    /// dv/dt of every fluid particle, body force included.
    fn accelerations(&self, a: &Assembly<'_>) -> Vec<[f64; 3]> {
        let (mut acceleration, _) = a.particles(self).half_rates(&self.terms(), true);
        for acc in &mut acceleration {
            for (c, g) in acc.iter_mut().zip(self.body_force) {
                *c += g;
            }
        }
        acceleration
    }

    /// dρ/dt of every fluid particle.
    fn density_rates(&self, a: &Assembly<'_>) -> Vec<f64> {
        a.particles(self).half_rates(&self.terms(), false).1
    }

    /// The accelerations and density rates at `state`, with the pressures
    /// they came from.
    pub fn evaluate(&self, state: &State) -> Evaluation {
        let (position, wanted) = Self::positions(state);
        let support = Kernel::SUPPORT * self.smoothing_length;
        let lists = candidates_within(&position, &self.domain, support, &wanted);
        let gradient = pair_gradients(&lists, self.kernel, self.dimension, self.smoothing_length);
        let a = self.assemble(state, &lists, gradient.into());
        Evaluation {
            acceleration: self.accelerations(&a),
            density_rate: self.density_rates(&a),
            pressure: a.pressure,
            walls: a.walls,
        }
    }

    /// Wraps `x` into the domain along its periodic axes.
    fn wrap(&self, x: &mut [f64; 3]) {
        for (a, c) in x.iter_mut().enumerate() {
            if self.domain.periodic[a] {
                let (o, l) = (self.domain.origin[a], self.domain.lengths[a]);
                *c = o + (*c - o).rem_euclid(l);
            }
        }
    }

    /// Advances `state` by one step of at most `max_dt`; returns the step
    /// taken [s]. `step` numbers it in errors.
    pub fn step(&self, step: usize, state: &mut State, max_dt: f64) -> Result<f64, SphError> {
        let (position, wanted) = Self::positions(state);
        let support = Kernel::SUPPORT * self.smoothing_length;
        if state.neighbour_list.radius() != support {
            state.neighbour_list = VerletList::new(support, self.skin());
        }
        let kernel = self.kernel.at(self.dimension, self.smoothing_length);
        state
            .neighbour_list
            .refresh(&position, &self.domain, &wanted, &|r| {
                kernel.gradient(r) / r
            });
        let list = &state.neighbour_list;
        let mut assembly = self.assemble(
            state,
            list.neighbours(),
            std::borrow::Cow::Borrowed(list.factors()),
        );
        let acceleration = self.accelerations(&assembly);
        let dt = self.time_step(state, &acceleration).min(max_dt);
        for (i, acc) in acceleration.iter().enumerate() {
            for (v, a) in state.velocity[i].iter_mut().zip(acc) {
                *v += dt * a;
            }
            assembly.velocity[i] = state.velocity[i];
        }
        // The density at the new velocities: continuity then pairs with the
        // momentum equation as position does, and the step stays symplectic
        // for the acoustic waves (explicit Euler on (ρ, v) would amplify them
        // by 1 + (c k Δt)²/2 each step).
        let density_rate = self.density_rates(&assembly);
        let rho0 = self.eos.reference_density();
        for (i, rate) in density_rate.iter().enumerate() {
            for a in 0..3 {
                state.position[i][a] += dt * state.velocity[i][a];
            }
            self.wrap(&mut state.position[i]);
            state.density[i] += dt * rate;
            let fail = |what| SphError::NonFinite {
                step,
                particle: i,
                what,
                position: state.position[i],
            };
            if !state.velocity[i].iter().all(|v| v.is_finite()) {
                return Err(fail("velocity"));
            }
            if !state.position[i].iter().all(|v| v.is_finite()) {
                return Err(fail("position"));
            }
            if !state.density[i].is_finite() {
                return Err(fail("density"));
            }
            if !(0.5..=2.0).contains(&(state.density[i] / rho0)) {
                return Err(SphError::Density {
                    step,
                    particle: i,
                    density: state.density[i],
                });
            }
            let (o, l) = (self.domain.origin, self.domain.lengths);
            let x = state.position[i];
            if let Some(axis) =
                (0..3).find(|&a| !self.domain.periodic[a] && !(o[a]..=o[a] + l[a]).contains(&x[a]))
            {
                return Err(SphError::Lost {
                    step,
                    particle: i,
                    axis,
                    position: x,
                });
            }
        }
        for w in 0..state.walls.len() {
            for a in 0..3 {
                state.walls.position[w][a] += dt * state.walls.velocity[w][a];
            }
            self.wrap(&mut state.walls.position[w]);
        }
        state.time += dt;
        Ok(dt)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f64::consts::PI;

    /// The kinetic-energy decay rate of a periodic shear wave
    /// v_x = U sin(k y) on a lattice of n particles per side in `dim`
    /// dimensions (h = 1.3Δ, Mach 0.1, over half an e-folding time), and
    /// the Navier–Stokes rate 2νk² (the nonlinear term vanishes for a
    /// parallel flow).
    fn shear_wave_decay(dim: Dimension, n: usize) -> (f64, f64, usize) {
        let (length, rho0, nu, u) = (1.0, 1000.0, 1e-2, 1e-2);
        let spacing = length / n as f64;
        let d = dim as usize;
        let c0 = 10.0 * u;
        let mut periodic = [false; 3];
        periodic[..d].fill(true);
        let fluid = Fluid {
            eos: Eos::Tait {
                density: rho0,
                sound_speed: c0,
                exponent: 7.0,
                background: 0.0,
            },
            viscosity: nu * rho0,
            artificial_viscosity: 0.0,
            density_diffusion: 0.0,
            free_surface: false,
            kernel: Kernel::CubicSpline,
            dimension: dim,
            smoothing_length: 1.3 * spacing,
            domain: Domain {
                origin: [0.0; 3],
                lengths: [length; 3],
                periodic,
            },
            body_force: [0.0; 3],
        };
        let k = 2.0 * PI / length;
        let count = n.pow(d as u32);
        let position: Vec<[f64; 3]> = (0..count)
            .map(|p| {
                let mut x = [0.0; 3];
                for (a, c) in x.iter_mut().enumerate().take(d) {
                    *c = ((p / n.pow(a as u32)) % n) as f64 * spacing + 0.5 * spacing;
                }
                x
            })
            .collect();
        let velocity = position
            .iter()
            .map(|x| [u * (k * x[1]).sin(), 0.0, 0.0])
            .collect();
        let mut state = State {
            time: 0.0,
            velocity,
            density: vec![rho0; count],
            mass: vec![rho0 * spacing.powi(d as i32); count],
            position,
            walls: Walls::default(),
            neighbour_list: Default::default(),
        };
        let energy = |s: &State| -> f64 {
            s.velocity
                .iter()
                .zip(&s.mass)
                .map(|(v, m)| 0.5 * m * (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]))
                .sum()
        };
        let e0 = energy(&state);
        let end = 0.5 / (nu * k * k);
        let mut step = 0;
        while state.time < end {
            step += 1;
            let left = end - state.time;
            fluid.step(step, &mut state, left).unwrap();
        }
        let rate = -(energy(&state) / e0).ln() / state.time;
        (rate, 2.0 * nu * k * k, step)
    }

    /// On 32² particles the SPH decay rate is 0.15 % below 2νk² (62
    /// steps). 1 % holds the viscous operator's error on this lattice
    /// (0.5 %, see `operators`) and fails a viscosity off by a factor or a
    /// first-order leak.
    #[test]
    fn a_periodic_shear_wave_decays_at_the_viscous_rate() {
        let (rate, exact, steps) = shear_wave_decay(Dimension::Two, 32);
        assert!(
            (rate / exact - 1.0).abs() < 0.01,
            "rate {rate}, exact {exact}, {steps} steps"
        );
    }

    /// The same code path in 3-D (kernel normalisation, neighbours across
    /// three periodic axes, the mass ρ0Δ³): on 16³ particles the rate is
    /// 1.9 % below 2νk² (12³: 2.3 %). That is the lattice error of Morris's
    /// operator at h = 1.3Δ in 3-D, which a finer lattice at the same h/Δ
    /// does not remove (in 2-D the same sums are exact to 1e-4, see
    /// `neighbours`). 3 % holds it; a 2-D normalisation (×1.4) or a
    /// missing third axis of neighbours fails it.
    #[test]
    fn the_shear_wave_decays_at_the_viscous_rate_in_three_dimensions() {
        let (rate, exact, steps) = shear_wave_decay(Dimension::Three, 16);
        assert!(
            (rate / exact - 1.0).abs() < 0.03,
            "rate {rate}, exact {exact}, {steps} steps"
        );
    }

    /// A non-finite velocity, a density far from ρ0, or a particle leaving
    /// the domain stops the step with an error naming the particle, the
    /// quantity and the step.
    #[test]
    fn broken_states_are_reported_with_their_particle_and_step() {
        let fluid = Fluid {
            eos: Eos::Tait {
                density: 1000.0,
                sound_speed: 1.0,
                exponent: 7.0,
                background: 0.0,
            },
            viscosity: 1e-3,
            artificial_viscosity: 0.0,
            density_diffusion: 0.0,
            free_surface: false,
            kernel: Kernel::CubicSpline,
            dimension: Dimension::Two,
            smoothing_length: 0.13,
            domain: Domain {
                origin: [0.0; 3],
                lengths: [1.0, 1.0, 1.0],
                periodic: [true, true, false],
            },
            body_force: [0.0; 3],
        };
        let state = State {
            time: 0.0,
            // Particle 1 lies beyond the others' support (2h = 0.26 m).
            position: vec![[0.45, 0.5, 0.0], [0.1, 0.1, 0.0], [0.5, 0.6, 0.0]],
            velocity: vec![[0.0; 3]; 3],
            density: vec![1000.0; 3],
            mass: vec![10.0; 3],
            walls: Walls::default(),
            neighbour_list: Default::default(),
        };
        let mut nan = state.clone();
        nan.velocity[1][0] = f64::NAN;
        let error = fluid.step(7, &mut nan, 1.0).unwrap_err();
        assert!(
            matches!(
                error,
                SphError::NonFinite {
                    step: 7,
                    particle: 1,
                    what: "velocity",
                    ..
                }
            ),
            "{error}"
        );
        let mut thin = state.clone();
        thin.density[2] = 400.0;
        let error = fluid.step(3, &mut thin, 1e-6).unwrap_err();
        assert!(
            matches!(
                error,
                SphError::Density {
                    step: 3,
                    particle: 2,
                    ..
                }
            ),
            "{error}"
        );
        assert!(error.to_string().contains("weakly compressible"));
        // Leaving the domain across its one bounded axis, z ∈ [0, 1] m.
        let mut escaping = state;
        escaping.velocity[0][2] = -1.0;
        let error = fluid.step(9, &mut escaping, 1e-3).unwrap_err();
        assert!(
            matches!(
                error,
                SphError::Lost {
                    step: 9,
                    particle: 0,
                    axis: 2,
                    ..
                }
            ),
            "{error}"
        );
        assert!(error.to_string().contains("passed through a wall"));
    }
}
