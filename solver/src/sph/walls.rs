//! No-slip walls by dummy particles (Adami, Hu & Adams 2012, "A
//! generalized wall boundary condition for smoothed particle
//! hydrodynamics", J. Comput. Phys. 231:7057).
//!
//! Wall particles fill a few layers (the kernel's support) behind the wall
//! on the particle lattice and move with a prescribed velocity v_w. Before
//! every evaluation each wall particle w takes, from the fluid particles f
//! around it, with W_wf = W(|x_w − x_f|):
//! - the pressure that holds the fluid against its acceleration (eq. 27),
//!   p_w = [Σ_f p_f W_wf + (g − a_w)·Σ_f ρ_f (x_w − x_f) W_wf] / Σ_f W_wf,
//!   so a fluid at rest under gravity g is held at its hydrostatic pressure;
//! - the density of that pressure through the fluid's equation of state;
//! - the mirrored velocity ṽ_w = 2 v_w − Σ_f v_f W_wf / Σ_f W_wf (eq. 23),
//!   which the laminar viscosity sees, so the velocity interpolated to the
//!   wall is v_w: no slip. Continuity and the bulk viscosity see v_w.
//!
//! A wall particle with no fluid in its support keeps the background
//! state: ρ0, p(ρ0), v_w.

use super::eos::Eos;
use super::kernel::Radial;

/// The wall particles: positions [m], prescribed velocities [m/s] and
/// masses [kg] (ρ0 Δ^d on a lattice of spacing Δ).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Walls {
    pub position: Vec<[f64; 3]>,
    pub velocity: Vec<[f64; 3]>,
    pub mass: Vec<f64>,
}

impl Walls {
    pub fn len(&self) -> usize {
        self.position.len()
    }

    pub fn is_empty(&self) -> bool {
        self.position.is_empty()
    }
}

/// What the fluid imposes on one wall particle.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct WallState {
    /// p_w [Pa] and ρ_w [kg/m³].
    pub pressure: f64,
    pub density: f64,
    /// ṽ_w [m/s].
    pub viscous_velocity: [f64; 3],
}

/// One fluid particle a wall particle sees.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Sample<const D: usize> {
    pub pressure: f64,
    pub density: f64,
    pub velocity: [f64; D],
    /// x_w − x_f and its length [m].
    pub separation: [f64; D],
    pub distance: f64,
}

/// What the extrapolation needs of the fluid: its law, the kernel at its
/// h, and the body force.
pub struct FluidField<'a> {
    pub eos: &'a Eos,
    pub kernel: Radial,
    /// g [m/s²].
    pub body_force: [f64; 3],
}

impl FluidField<'_> {
    /// The state of a wall particle moving at `velocity` (constant, so
    /// a_w = 0) from the fluid particles in its support.
    pub fn wall_state<const D: usize>(
        &self,
        velocity: [f64; D],
        fluid: impl Iterator<Item = Sample<D>>,
    ) -> WallState {
        let (mut weight, mut pressure, mut mirrored) = (0.0, 0.0, [0.0; D]);
        for f in fluid {
            let w = self.kernel.value(f.distance);
            let head: f64 = (0..D).map(|a| self.body_force[a] * f.separation[a]).sum();
            weight += w;
            pressure += (f.pressure + f.density * head) * w;
            for (m, v) in mirrored.iter_mut().zip(f.velocity) {
                *m += v * w;
            }
        }
        let mut viscous_velocity = [0.0; 3];
        if weight == 0.0 {
            let density = self.eos.reference_density();
            viscous_velocity[..D].copy_from_slice(&velocity);
            return WallState {
                pressure: self.eos.pressure(density, 0.0),
                density,
                viscous_velocity,
            };
        }
        // A wall pulls on no fluid: below a free surface the extrapolation
        // would give tension and suck the fluid into the wall.
        let pressure =
            (pressure / weight).max(self.eos.pressure(self.eos.reference_density(), 0.0));
        for a in 0..D {
            viscous_velocity[a] = 2.0 * velocity[a] - mirrored[a] / weight;
        }
        WallState {
            pressure,
            density: self.eos.density(pressure),
            viscous_velocity,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sph::kernel::{Dimension, Kernel};
    use crate::sph::lattice::cell_centres;
    use crate::sph::neighbours::{Domain, neighbours};
    use approx::assert_relative_eq;

    /// A column of fluid at rest under gravity at its hydrostatic pressure
    /// p = ρ0 g (H − y), above walls below y = 0 at rest: the extrapolated
    /// pressure continues the linear profile into the wall exactly, since
    /// p_f + ρ0 g (y_f − y_w) is the same for every f. A shear flow
    /// u = γ̇ y mirrors to ũ_w = −(the Shepard mean of the fluid's u).
    #[test]
    fn wall_particles_continue_the_hydrostatic_pressure_and_mirror_the_velocity() {
        let (n, spacing, rho0, g, height) = (10usize, 0.01, 1000.0, 9.81, 0.1);
        let eos = Eos::Tait {
            density: rho0,
            sound_speed: 20.0,
            exponent: 7.0,
            background: 0.0,
        };
        let mut x = cell_centres([0.0; 2], [n, n], spacing);
        let fluid = x.len();
        x.extend(cell_centres([0.0, -3.0 * spacing], [n, 3], spacing));
        let h = 1.3 * spacing;
        let domain = Domain {
            origin: [0.0, -0.05, 0.0],
            lengths: [n as f64 * spacing, 0.2, 1.0],
            periodic: [true, false, false],
        };
        let lists = neighbours(&x, &domain, Kernel::SUPPORT * h);
        let pressure: Vec<f64> = x[..fluid]
            .iter()
            .map(|p| rho0 * g * (height - p[1]))
            .collect();
        let shear = 3.0;
        let velocity: Vec<[f64; 3]> = x[..fluid]
            .iter()
            .map(|p| [shear * p[1], 0.0, 0.0])
            .collect();
        let field = FluidField {
            eos: &eos,
            kernel: Kernel::CubicSpline.at(Dimension::Two, h),
            body_force: [0.0, -g, 0.0],
        };
        let mut held = 0;
        for w in fluid..x.len() {
            let fluid_neighbours: Vec<_> = lists.of(w).iter().filter(|n| n.index < fluid).collect();
            let samples = fluid_neighbours.iter().map(|n| Sample {
                pressure: pressure[n.index],
                density: rho0,
                velocity: velocity[n.index],
                separation: n.separation,
                distance: n.distance,
            });
            let state = field.wall_state([0.0; 3], samples);
            if fluid_neighbours.is_empty() {
                // The third layer lies beyond 2h = 2.6Δ of every fluid particle.
                assert_eq!(state.density, rho0);
                assert_eq!(state.viscous_velocity, [0.0; 3]);
                continue;
            }
            held += 1;
            let y = x[w][1];
            assert_relative_eq!(
                state.pressure,
                rho0 * g * (height - y),
                max_relative = 1e-12
            );
            assert_relative_eq!(
                state.density,
                eos.density(state.pressure),
                max_relative = 1e-14
            );
            let (mut weight, mut mean) = (0.0, 0.0);
            for n in &fluid_neighbours {
                let w = Kernel::CubicSpline.value(Dimension::Two, n.distance, h);
                weight += w;
                mean += shear * x[n.index][1] * w;
            }
            assert_relative_eq!(
                state.viscous_velocity[0],
                -mean / weight,
                max_relative = 1e-12
            );
        }
        assert_eq!(held, 2 * n, "two layers see the fluid");
    }
}
