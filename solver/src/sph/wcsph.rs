//! Weakly compressible SPH (Monaghan 1994; Morris et al. 1997): particles
//! carrying mass, density and velocity, the density from the continuity
//! equation, the pressure from an equation of state, and accelerations
//! from the pressure, Morris's laminar viscosity and a body force,
//! advanced by the symplectic Euler scheme
//!   v^{n+1} = v^n + Δt a(x^n, v^n, ρ^n),  x^{n+1} = x^n + Δt v^{n+1},
//!   ρ^{n+1} = ρ^n + Δt (dρ/dt)(x^n, v^n),
//! with the time step limited by the CFL condition Δt ≤ 0.25 h/(c + |v|),
//! the viscous condition Δt ≤ 0.125 h²/ν and the force condition
//! Δt ≤ 0.25 √(h/|a|) (Morris et al. 1997, eqs. 17–19).
//!
//! A step whose state is not finite, or whose density leaves [ρ0/2, 2ρ0]
//! (the weakly compressible assumption broken: the time step or the sound
//! speed is wrong), stops with an error naming the particle and the step.

use super::eos::Eos;
use super::kernel::{Dimension, Kernel};
use super::neighbours::{Domain, neighbours};
use super::operators::Particles;
use thiserror::Error;

/// The fluid and the setting it flows in.
#[derive(Clone, Debug, PartialEq)]
pub struct Fluid {
    pub eos: Eos,
    /// ρ0 [kg/m³] and c0 [m/s], for the checks and the time step.
    pub reference_density: f64,
    pub sound_speed: f64,
    /// μ [Pa s].
    pub viscosity: f64,
    pub kernel: Kernel,
    pub dimension: Dimension,
    /// h [m].
    pub smoothing_length: f64,
    pub domain: Domain,
    /// g [m/s²].
    pub body_force: [f64; 3],
}

/// The particles' state.
#[derive(Clone, Debug, PartialEq)]
pub struct State {
    pub time: f64,
    pub position: Vec<[f64; 3]>,
    pub velocity: Vec<[f64; 3]>,
    pub density: Vec<f64>,
    pub mass: Vec<f64>,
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
}

impl Fluid {
    /// The largest stable time step for `state` [s].
    pub fn time_step(&self, state: &State, accelerations: &[[f64; 3]]) -> f64 {
        let h = self.smoothing_length;
        let speed = state
            .velocity
            .iter()
            .map(|v| (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt())
            .fold(0.0, f64::max);
        let acceleration = accelerations
            .iter()
            .map(|a| (a[0] * a[0] + a[1] * a[1] + a[2] * a[2]).sqrt())
            .fold(0.0, f64::max);
        let nu = self.viscosity / self.reference_density;
        let mut dt = 0.25 * h / (self.sound_speed + speed);
        if nu > 0.0 {
            dt = dt.min(0.125 * h * h / nu);
        }
        if acceleration > 0.0 {
            dt = dt.min(0.25 * (h / acceleration).sqrt());
        }
        dt
    }

    /// The accelerations and density rates at `state`.
    pub fn rates(&self, state: &State) -> (Vec<[f64; 3]>, Vec<f64>) {
        let lists = neighbours(
            &state.position,
            &self.domain,
            Kernel::SUPPORT * self.smoothing_length,
        );
        let particles = Particles {
            mass: &state.mass,
            density: &state.density,
            velocity: &state.velocity,
            neighbours: &lists,
            kernel: self.kernel,
            dimension: self.dimension,
            smoothing_length: self.smoothing_length,
        };
        let pressure: Vec<f64> = state
            .density
            .iter()
            .map(|&r| self.eos.pressure(r, 0.0))
            .collect();
        let mu = vec![self.viscosity; state.mass.len()];
        let acceleration = (0..state.mass.len())
            .map(|i| {
                let p = particles.pressure_acceleration(i, &pressure);
                let v = particles.viscous_acceleration(i, &mu);
                std::array::from_fn(|a| p[a] + v[a] + self.body_force[a])
            })
            .collect();
        let rate = (0..state.mass.len())
            .map(|i| particles.density_rate(i))
            .collect();
        (acceleration, rate)
    }

    /// Advances `state` by one step of at most `max_dt`; returns the step
    /// taken [s]. `step` numbers it in errors.
    pub fn step(&self, step: usize, state: &mut State, max_dt: f64) -> Result<f64, SphError> {
        let (acceleration, rate) = self.rates(state);
        let dt = self.time_step(state, &acceleration).min(max_dt);
        for i in 0..state.mass.len() {
            for (a, acc) in acceleration[i].iter().enumerate() {
                state.velocity[i][a] += dt * acc;
                state.position[i][a] += dt * state.velocity[i][a];
                if self.domain.periodic[a] {
                    let (o, l) = (self.domain.origin[a], self.domain.lengths[a]);
                    state.position[i][a] = o + (state.position[i][a] - o).rem_euclid(l);
                }
            }
            state.density[i] += dt * rate[i];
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
            let ratio = state.density[i] / self.reference_density;
            if !(0.5..=2.0).contains(&ratio) {
                return Err(SphError::Density {
                    step,
                    particle: i,
                    density: state.density[i],
                });
            }
        }
        state.time += dt;
        Ok(dt)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f64::consts::PI;

    /// A periodic shear wave v_x = U sin(k y) in a viscous fluid decays as
    /// exp(−ν k² t) (the Navier–Stokes solution: the nonlinear term
    /// vanishes for a parallel flow). Its kinetic energy decays at 2νk²;
    /// on 32² particles, h = 1.3Δ, Mach 0.1, over half an e-folding time
    /// (62 steps), the SPH decay rate is 0.15 % below it. 1 % holds the
    /// viscous operator's error on this lattice (0.5 %, see `operators`)
    /// and fails a viscosity off by a factor or a first-order leak.
    #[test]
    fn a_periodic_shear_wave_decays_at_the_viscous_rate() {
        let (n, length, rho0, nu, u) = (32usize, 1.0, 1000.0, 1e-2, 1e-2);
        let spacing = length / n as f64;
        let c0 = 10.0 * u;
        let fluid = Fluid {
            eos: Eos::Tait {
                density: rho0,
                sound_speed: c0,
                exponent: 7.0,
                background: 0.0,
            },
            reference_density: rho0,
            sound_speed: c0,
            viscosity: nu * rho0,
            kernel: Kernel::CubicSpline,
            dimension: Dimension::Two,
            smoothing_length: 1.3 * spacing,
            domain: Domain {
                origin: [0.0; 3],
                lengths: [length, length, 1.0],
                periodic: [true, true, false],
            },
            body_force: [0.0; 3],
        };
        let k = 2.0 * PI / length;
        let position: Vec<[f64; 3]> = (0..n * n)
            .map(|p| {
                [
                    ((p % n) as f64 + 0.5) * spacing,
                    ((p / n) as f64 + 0.5) * spacing,
                    0.0,
                ]
            })
            .collect();
        let velocity = position
            .iter()
            .map(|x| [u * (k * x[1]).sin(), 0.0, 0.0])
            .collect();
        let mut state = State {
            time: 0.0,
            velocity,
            density: vec![rho0; n * n],
            mass: vec![rho0 * spacing * spacing; n * n],
            position,
        };
        let energy = |s: &State| -> f64 {
            s.velocity
                .iter()
                .zip(&s.mass)
                .map(|(v, m)| 0.5 * m * (v[0] * v[0] + v[1] * v[1]))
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
        let exact = 2.0 * nu * k * k;
        assert!(
            (rate / exact - 1.0).abs() < 0.01,
            "rate {rate}, exact {exact}, {step} steps"
        );
    }

    /// A non-finite velocity, or a density far from ρ0, stops the step
    /// with an error naming the particle, the quantity and the step.
    #[test]
    fn broken_states_are_reported_with_their_particle_and_step() {
        let fluid = Fluid {
            eos: Eos::Tait {
                density: 1000.0,
                sound_speed: 1.0,
                exponent: 7.0,
                background: 0.0,
            },
            reference_density: 1000.0,
            sound_speed: 1.0,
            viscosity: 1e-3,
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
        let mut thin = state;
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
    }
}
