//! The SPH operators of weakly compressible flow (Monaghan 1992, 2005;
//! Morris, Fox & Zhu 1997, J. Comput. Phys. 136:214), on particles i with
//! mass m, density ρ, pressure p, velocity v and their neighbour lists,
//! with ∇_i W_ij = (dW/dr)(r_ij) x_ij / r_ij, x_ij = x_i − x_j, v_ij =
//! v_i − v_j and η² = 0.01 h²:
//! - continuity: dρ_i/dt = Σ_j m_j v_ij·∇_i W_ij;
//! - pressure: dv_i/dt = −Σ_j m_j (p_i/ρ_i² + p_j/ρ_j²) ∇_i W_ij, which
//!   conserves momentum pairwise;
//! - laminar viscosity (Morris et al. 1997, eq. 8):
//!   dv_i/dt = Σ_j m_j (μ_i + μ_j)/(ρ_i ρ_j) · (x_ij·∇_i W_ij)/(r_ij² + η²) · v_ij,
//!   a second-derivative estimate from first derivatives of the kernel,
//!   which approximates (1/ρ) ∇·(μ ∇v) for smooth μ;
//! - bulk (artificial) viscosity (Monaghan 1992, eq. 4.1): for approaching
//!   pairs, v_ij·x_ij < 0, dv_i/dt = −Σ_j m_j Π_ij ∇_i W_ij with
//!   Π_ij = −α c0 h (v_ij·x_ij)/(r_ij² + η²) / ρ̄_ij, ρ̄_ij = (ρ_i + ρ_j)/2,
//!   a shock-capturing pressure that also damps the particle noise of
//!   violent free-surface flows; α is its coefficient;
//! - density diffusion (Molteni & Colagrossi 2009, Comput. Phys. Commun.
//!   180:861): dρ_i/dt gains δ h c0 · 2 Σ_j (m_j/ρ_j) (ρ_i − ρ_j)
//!   (x_ij·∇_i W_ij)/(r_ij² + η²), a Laplacian of ρ of the same form as
//!   Morris's, which smooths the pressure noise of the continuity equation.
//!   It acts between fluid particles only: across a wall the extrapolated
//!   density carries the hydrostatic jump, which it must not diffuse.
//!
//! The momentum terms come from one pass over the pairs and the density
//! terms from another, so that a step can take the density rate at the new
//! velocities (`wcsph`). They pass over a half list, each pair's term
//! added to both particles (`half_rates`); the tests check them against
//! each particle summing its own full list.

use super::kernel::{Dimension, Kernel};
use super::neighbours::{Neighbour, Neighbours};
use rayon::prelude::*;

/// What the operators need of the particles: fluid particles first, then
/// wall particles, whose pressure and density are extrapolated from the
/// fluid and whose velocity in the laminar term is the no-slip one
/// (`walls`).
pub struct Particles<'a> {
    pub mass: &'a [f64],
    pub density: &'a [f64],
    /// p/ρ² and 1/ρ of each particle (`per_particle`), read per pair.
    pub pressure_term: &'a [f64],
    pub inverse_density: &'a [f64],
    pub velocity: &'a [[f64; 3]],
    /// The velocity the laminar viscosity sees: a fluid particle's own, a
    /// wall particle's mirrored one.
    pub viscous_velocity: &'a [[f64; 3]],
    /// Particles below this index are fluid.
    pub fluid: usize,
    pub neighbours: &'a Neighbours,
    /// (dW/dr)/r of each listed pair, aligned with `neighbours.entries`
    /// (`pair_gradients`): both passes of a step read it.
    pub pair_gradient: &'a [f64],
    /// h [m].
    pub smoothing_length: f64,
}

/// p/ρ² and 1/ρ of each particle, for pressures `p` and densities `rho`.
pub fn per_particle(p: &[f64], rho: &[f64]) -> (Vec<f64>, Vec<f64>) {
    (
        p.iter().zip(rho).map(|(p, r)| p / (r * r)).collect(),
        rho.iter().map(|r| 1.0 / r).collect(),
    )
}

/// (dW/dr)/r for every listed pair, in parallel; zero beyond the support.
pub fn pair_gradients(
    neighbours: &Neighbours,
    kernel: Kernel,
    dimension: Dimension,
    h: f64,
) -> Vec<f64> {
    neighbours
        .entries
        .par_iter()
        .map(|n| kernel.gradient(dimension, n.distance, h) / n.distance)
        .collect()
}

/// The coefficients of the terms.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Terms {
    /// μ [Pa s].
    pub viscosity: f64,
    /// Monaghan's α (dimensionless; 0 turns the term off).
    pub artificial_viscosity: f64,
    /// δ of the density diffusion (dimensionless; 0 turns it off).
    pub density_diffusion: f64,
    /// c0 [m/s], the speed in both.
    pub sound_speed: f64,
}

impl Particles<'_> {
    /// The listed neighbours of i with their (dW/dr)/r (a Verlet list also
    /// lists pairs beyond the support, whose factor is zero).
    fn near(&self, i: usize) -> impl Iterator<Item = (&Neighbour, f64)> {
        let range = self.neighbours.offsets[i]..self.neighbours.offsets[i + 1];
        self.neighbours.entries[range.clone()]
            .iter()
            .zip(self.pair_gradient[range].iter().copied())
    }

    /// F_ij, the momentum pair term per unit neighbour mass: dv_i/dt gains
    /// m_j F_ij from pressure, laminar and bulk viscosity, and for a fluid
    /// pair dv_j/dt gains m_i F_ji = −m_i F_ij (the terms are symmetric in
    /// i and j times ∇_i W_ij = −∇_j W_ji).
    fn momentum_pair(&self, i: usize, n: &Neighbour, dw: f64, terms: &Terms) -> [f64; 3] {
        let h = self.smoothing_length;
        let (rho, v, vv) = (self.density, self.velocity, self.viscous_velocity);
        let (pt, inv_rho) = (self.pressure_term, self.inverse_density);
        let j = n.index;
        let x = n.separation;
        let r2 = n.distance * n.distance;
        let inv_r2 = 1.0 / (r2 + 0.01 * h * h);
        let mut scalar = -(pt[i] + pt[j]);
        let bulk = terms.artificial_viscosity * terms.sound_speed * h;
        if bulk > 0.0 {
            let approach: f64 = (0..3).map(|a| (v[i][a] - v[j][a]) * x[a]).sum();
            if approach < 0.0 {
                // Π_ij = −α c0 h (v_ij·x_ij)/(r² + η²) / ρ̄_ij.
                scalar += bulk * approach * inv_r2 * 2.0 / (rho[i] + rho[j]);
            }
        }
        let laminar = 2.0 * terms.viscosity * inv_rho[i] * inv_rho[j] * dw * r2 * inv_r2;
        std::array::from_fn(|a| scalar * dw * x[a] + laminar * (v[i][a] - vv[j][a]))
    }

    /// The continuity pair term dw v_ij·x_ij (the same for i and j), and
    /// the diffusion's for i and for j, each per unit neighbour mass.
    fn density_pair(&self, i: usize, n: &Neighbour, dw: f64, terms: &Terms) -> (f64, f64, f64) {
        let (v, rho, inv_rho) = (self.velocity, self.density, self.inverse_density);
        let j = n.index;
        let continuity = dw
            * (0..3)
                .map(|a| (v[i][a] - v[j][a]) * n.separation[a])
                .sum::<f64>();
        if terms.density_diffusion == 0.0 || j >= self.fluid {
            return (continuity, 0.0, 0.0);
        }
        let h = self.smoothing_length;
        let r2 = n.distance * n.distance;
        let laplacian =
            terms.density_diffusion * h * terms.sound_speed * 2.0 * dw * r2 / (r2 + 0.01 * h * h);
        (
            continuity,
            (rho[i] * inv_rho[j] - 1.0) * laplacian,
            (rho[j] * inv_rho[i] - 1.0) * laplacian,
        )
    }

    /// dv/dt and dρ/dt of every fluid particle from a half list: each fluid
    /// pair listed once, under its lower index, and each fluid–wall pair
    /// under the fluid particle. Every pair term is computed once and added
    /// to both particles (Newton's third law), which halves the work of the
    /// full lists `momentum` and `density_rate` read.
    ///
    /// The owners are cut into `HALF_CHUNKS` ranges whatever the thread
    /// count; each range adds into its own accumulators, which are then
    /// summed range by range in order, so the result is the same on any
    /// machine. With `momentum` it returns dv/dt (and no densities), else
    /// dρ/dt (and no accelerations): a step takes them at different
    /// velocities.
    pub fn half_rates(&self, terms: &Terms, momentum: bool) -> (Vec<[f64; 3]>, Vec<f64>) {
        let fluid = self.fluid;
        let bounds: Vec<usize> = (0..=HALF_CHUNKS).map(|c| c * fluid / HALF_CHUNKS).collect();
        // Each range's accumulators cover its owners and every fluid
        // neighbour they list: [start, end).
        let chunks: Vec<Chunk> = (0..HALF_CHUNKS)
            .into_par_iter()
            .map(|c| {
                let (start, stop) = (bounds[c], bounds[c + 1]);
                let end = (start..stop)
                    .flat_map(|i| self.neighbours.of(i).iter().map(|n| n.index))
                    .filter(|&j| j < fluid)
                    .max()
                    .map_or(stop, |j| j.max(stop - 1) + 1);
                let span = end - start;
                let mut acc = vec![[0.0; 3]; if momentum { span } else { 0 }];
                let mut rate = vec![0.0; if momentum { 0 } else { span }];
                for i in start..stop {
                    for (n, dw) in self.near(i) {
                        let j = n.index;
                        let (mi, mj) = (self.mass[i], self.mass[j]);
                        if momentum {
                            let f = self.momentum_pair(i, n, dw, terms);
                            for a in 0..3 {
                                acc[i - start][a] += mj * f[a];
                            }
                            if j < fluid {
                                for a in 0..3 {
                                    acc[j - start][a] -= mi * f[a];
                                }
                            }
                        } else {
                            let (continuity, to_i, to_j) = self.density_pair(i, n, dw, terms);
                            rate[i - start] += mj * (continuity + to_i);
                            if j < fluid {
                                rate[j - start] += mi * (continuity + to_j);
                            }
                        }
                    }
                }
                Chunk {
                    start,
                    span,
                    acc,
                    rate,
                }
            })
            .collect();
        let covering = |i: usize| {
            chunks
                .iter()
                .filter(move |c| i >= c.start && i - c.start < c.span)
                .map(move |c| (i - c.start, &c.acc, &c.rate))
        };
        if momentum {
            let acc = (0..fluid)
                .into_par_iter()
                .map(|i| {
                    let mut sum = [0.0; 3];
                    for (k, a, _) in covering(i) {
                        for c in 0..3 {
                            sum[c] += a[k][c];
                        }
                    }
                    sum
                })
                .collect();
            (acc, Vec::new())
        } else {
            let rate = (0..fluid)
                .into_par_iter()
                .map(|i| covering(i).map(|(k, _, r)| r[k]).sum())
                .collect();
            (Vec::new(), rate)
        }
    }
}

/// The owner ranges of `half_rates`: a few per thread on any machine this
/// runs on, and fixed, so that sums do not depend on the thread count.
pub const HALF_CHUNKS: usize = 16;

/// One owner range's accumulators in `half_rates`, over the particles
/// [start, start + span): its owners and the fluid neighbours they list.
struct Chunk {
    start: usize,
    span: usize,
    acc: Vec<[f64; 3]>,
    rate: Vec<f64>,
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sph::neighbours::{Domain, candidates_within, neighbours};
    use std::f64::consts::PI;

    /// The full-list sums, the reference `half_rates` is checked against:
    /// each particle adds its own neighbours' terms.
    impl Particles<'_> {
        /// dv_i/dt from pressure, laminar and bulk viscosity (body force
        /// excluded) [m/s²], over i's listed neighbours.
        fn momentum(&self, i: usize, terms: &Terms) -> [f64; 3] {
            let mut acc = [0.0; 3];
            for (n, dw) in self.near(i) {
                let f = self.momentum_pair(i, n, dw, terms);
                for a in 0..3 {
                    acc[a] += self.mass[n.index] * f[a];
                }
            }
            acc
        }

        /// dρ_i/dt from continuity and density diffusion [kg/(m³ s)], over
        /// i's listed neighbours.
        fn density_rate(&self, i: usize, terms: &Terms) -> f64 {
            self.near(i)
                .map(|(n, dw)| {
                    let (continuity, diffusion, _) = self.density_pair(i, n, dw, terms);
                    self.mass[n.index] * (continuity + diffusion)
                })
                .sum()
        }
    }

    /// A periodic square lattice of n × n particles of spacing Δ = L/n.
    fn lattice(n: usize, length: f64) -> (Vec<[f64; 3]>, Domain) {
        let d = length / n as f64;
        let x = (0..n * n)
            .map(|k| [((k % n) as f64 + 0.5) * d, ((k / n) as f64 + 0.5) * d, 0.0])
            .collect();
        let domain = Domain {
            origin: [0.0; 3],
            lengths: [length, length, 1.0],
            periodic: [true, true, false],
        };
        (x, domain)
    }

    /// Uniform pressure pushes nothing, a rigid translation compresses,
    /// shears and diffuses nothing, and pairwise forces conserve momentum:
    /// on a periodic lattice each is zero to rounding.
    #[test]
    fn uniform_states_are_at_rest() {
        let (x, domain) = lattice(16, 1.0);
        let h = 1.3 / 16.0;
        let lists = neighbours(&x, &domain, Kernel::SUPPORT * h);
        let gradient = pair_gradients(&lists, Kernel::CubicSpline, Dimension::Two, h);
        let n = x.len();
        let mass = vec![1000.0 / (16.0 * 16.0); n];
        let density = vec![1000.0; n];
        let translating = vec![[0.3, -0.2, 0.0]; n];
        let p = vec![1.0e4; n];
        let varying: Vec<f64> = (0..n).map(|k| 1e4 * (1.0 + (k as f64).sin())).collect();
        let terms = Terms {
            viscosity: 1e-3,
            artificial_viscosity: 0.1,
            density_diffusion: 0.1,
            sound_speed: 1.0,
        };
        let uniform_terms = per_particle(&p, &density);
        let varying_terms = per_particle(&varying, &density);
        let particles = |pressure: &'static str| {
            let (pt, inv) = match pressure {
                "uniform" => &uniform_terms,
                _ => &varying_terms,
            };
            Particles {
                mass: &mass,
                density: &density,
                pressure_term: pt,
                inverse_density: inv,
                velocity: &translating,
                viscous_velocity: &translating,
                fluid: n,
                neighbours: &lists,
                pair_gradient: &gradient,
                smoothing_length: h,
            }
        };
        let mut total = [0.0; 3];
        for (i, m) in mass.iter().enumerate() {
            assert!(particles("uniform").density_rate(i, &terms).abs() < 1e-9);
            let a = particles("uniform").momentum(i, &terms);
            assert!(a.iter().all(|c| c.abs() < 1e-9), "{a:?}");
            let b = particles("varying").momentum(i, &terms);
            for c in 0..3 {
                total[c] += m * b[c];
            }
        }
        // Σ_i m_i a_i = 0 for any pressures: pairwise antisymmetry.
        assert!(total.iter().all(|c| c.abs() < 1e-6), "{total:?}");
    }

    /// The half list gives the full lists' rates: each pair once, added to
    /// both particles, against every particle summing its own neighbours,
    /// on a disordered lattice with varying pressure, density and velocity,
    /// all terms on, and the last rows standing in for walls (mirrored
    /// velocities, no rates of their own); equal to rounding (1e-12 of the
    /// largest rate).
    #[test]
    fn the_half_list_gives_the_full_lists_rates() {
        let (x0, domain) = lattice(20, 1.0);
        let x: Vec<[f64; 3]> = x0
            .iter()
            .enumerate()
            .map(|(k, p)| {
                let k = k as f64;
                [
                    p[0] + 0.01 * (1.3 * k).sin(),
                    p[1] + 0.01 * (0.7 * k).cos(),
                    0.0,
                ]
            })
            .map(|p| [p[0].rem_euclid(1.0), p[1].rem_euclid(1.0), 0.0])
            .collect();
        let n = x.len();
        let fluid = n - 60;
        let h = 1.3 / 20.0;
        let mass: Vec<f64> = (0..n)
            .map(|k| 2.5 * (1.0 + 0.1 * (k as f64).sin()))
            .collect();
        let density: Vec<f64> = (0..n)
            .map(|k| 1000.0 * (1.0 + 0.01 * (0.3 * k as f64).cos()))
            .collect();
        let pressure: Vec<f64> = (0..n)
            .map(|k| 1e3 * (1.0 + (0.2 * k as f64).sin()))
            .collect();
        let velocity: Vec<[f64; 3]> = (0..n)
            .map(|k| [(0.1 * k as f64).sin(), (0.17 * k as f64).cos(), 0.0])
            .collect();
        let viscous: Vec<[f64; 3]> = (0..n)
            .map(|k| {
                if k < fluid {
                    velocity[k]
                } else {
                    [-velocity[k][0], 0.3, 0.0]
                }
            })
            .collect();
        let (pressure_term, inverse_density) = per_particle(&pressure, &density);
        let terms = Terms {
            viscosity: 1.0,
            artificial_viscosity: 0.2,
            density_diffusion: 0.1,
            sound_speed: 10.0,
        };
        let support = Kernel::SUPPORT * h;
        let particles =
            |lists: &Neighbours, gradient: &[f64], half: bool| -> (Vec<[f64; 3]>, Vec<f64>) {
                let p = Particles {
                    mass: &mass,
                    density: &density,
                    pressure_term: &pressure_term,
                    inverse_density: &inverse_density,
                    velocity: &velocity,
                    viscous_velocity: &viscous,
                    fluid,
                    neighbours: lists,
                    pair_gradient: gradient,
                    smoothing_length: h,
                };
                if half {
                    (p.half_rates(&terms, true).0, p.half_rates(&terms, false).1)
                } else {
                    (
                        (0..fluid).map(|i| p.momentum(i, &terms)).collect(),
                        (0..fluid).map(|i| p.density_rate(i, &terms)).collect(),
                    )
                }
            };
        let full = candidates_within(&x, &domain, support, &|i, j| i < fluid || j < fluid);
        let half = candidates_within(&x, &domain, support, &|i, j| match (i < fluid, j < fluid) {
            (true, true) => i < j,
            (false, false) => false,
            _ => true,
        });
        let gradient = |l: &Neighbours| pair_gradients(l, Kernel::CubicSpline, Dimension::Two, h);
        let (acc, rate) = particles(&full, &gradient(&full), false);
        let (half_acc, half_rate) = particles(&half, &gradient(&half), true);
        let largest = acc.iter().flatten().fold(0.0f64, |m, a| m.max(a.abs()));
        for (a, b) in acc.iter().flatten().zip(half_acc.iter().flatten()) {
            assert!((a - b).abs() < 1e-12 * largest, "{a} against {b}");
        }
        let largest = rate.iter().fold(0.0f64, |m, r| m.max(r.abs()));
        for (a, b) in rate.iter().zip(&half_rate) {
            assert!((a - b).abs() < 1e-12 * largest, "{a} against {b}");
        }
    }

    /// Morris's operator on the periodic shear wave v_x = sin(2π y/L)
    /// approaches ν ∇²v_x = −ν (2π/L)² sin(2π y/L): the largest error over
    /// the particles, relative to the amplitude, falls at second order in
    /// Δ at fixed h/Δ = 1.3 (Morris et al. 1997): 2.1 %, 0.54 %, 0.15 % on
    /// 16², 32², 64², pairwise orders 1.93 and 1.87 (asserted 2 ± 0.2 on
    /// the finest pair; an operator off by a factor, or a first-order
    /// one, fails it).
    #[test]
    fn the_viscous_operator_converges_to_the_laplacian_at_second_order() {
        let (length, nu, rho0) = (1.0, 1e-3, 1000.0);
        let mut errors = Vec::new();
        let resolutions = [16, 32, 64];
        for n in resolutions {
            let (x, domain) = lattice(n, length);
            let h = 1.3 * length / n as f64;
            let lists = neighbours(&x, &domain, Kernel::SUPPORT * h);
            let gradient = pair_gradients(&lists, Kernel::CubicSpline, Dimension::Two, h);
            let count = x.len();
            let mass = vec![rho0 * (length / n as f64).powi(2); count];
            let density = vec![rho0; count];
            let k = 2.0 * PI / length;
            let velocity: Vec<[f64; 3]> = x.iter().map(|p| [(k * p[1]).sin(), 0.0, 0.0]).collect();
            let pressure = vec![0.0; count];
            let (pressure_term, inverse_density) = per_particle(&pressure, &density);
            let particles = Particles {
                mass: &mass,
                density: &density,
                pressure_term: &pressure_term,
                inverse_density: &inverse_density,
                velocity: &velocity,
                viscous_velocity: &velocity,
                fluid: count,
                neighbours: &lists,
                pair_gradient: &gradient,
                smoothing_length: h,
            };
            let terms = Terms {
                viscosity: nu * rho0,
                artificial_viscosity: 0.0,
                density_diffusion: 0.0,
                sound_speed: 1.0,
            };
            let amplitude = nu * k * k;
            let error = (0..count)
                .map(|i| {
                    let a = particles.momentum(i, &terms);
                    (a[0] + amplitude * (k * x[i][1]).sin()).abs() / amplitude
                })
                .fold(0.0, f64::max);
            errors.push(error);
        }
        let order = (errors[1] / errors[2]).ln() / 2.0f64.ln();
        assert!(
            (order - 2.0).abs() < 0.2,
            "errors {errors:?}, order {order}"
        );
        assert!(errors[2] < 1e-2, "{errors:?}");
    }
}
