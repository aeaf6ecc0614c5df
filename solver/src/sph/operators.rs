//! The SPH operators of weakly compressible flow (Monaghan 1992, 2005;
//! Morris, Fox & Zhu 1997, J. Comput. Phys. 136:214), on particles i with
//! mass m, density ρ, pressure p, velocity v and their neighbour lists,
//! with ∇_i W_ij = (dW/dr)(r_ij) x_ij / r_ij, x_ij = x_i − x_j:
//! - continuity: dρ_i/dt = Σ_j m_j (v_i − v_j)·∇_i W_ij;
//! - pressure: dv_i/dt = −Σ_j m_j (p_i/ρ_i² + p_j/ρ_j²) ∇_i W_ij, which
//!   conserves momentum pairwise;
//! - laminar viscosity (Morris et al. 1997, eq. 8):
//!   dv_i/dt = Σ_j m_j (μ_i + μ_j)/(ρ_i ρ_j) · (x_ij·∇_i W_ij)/(r_ij² + 0.01 h²) · v_ij,
//!   a second-derivative estimate from first derivatives of the kernel,
//!   which approximates (1/ρ) ∇·(μ ∇v) for smooth μ.

use super::kernel::{Dimension, Kernel};
use super::neighbours::Neighbour;

/// What the operators need of the particles.
pub struct Particles<'a> {
    pub mass: &'a [f64],
    pub density: &'a [f64],
    pub velocity: &'a [[f64; 3]],
    pub neighbours: &'a [Vec<Neighbour>],
    pub kernel: Kernel,
    pub dimension: Dimension,
    /// h [m].
    pub smoothing_length: f64,
}

impl Particles<'_> {
    /// ∇_i W_ij for one neighbour.
    fn gradient(&self, n: &Neighbour) -> [f64; 3] {
        let dw = self
            .kernel
            .gradient(self.dimension, n.distance, self.smoothing_length);
        n.separation.map(|s| dw * s / n.distance)
    }

    /// dρ_i/dt of the continuity equation.
    pub fn density_rate(&self, i: usize) -> f64 {
        self.neighbours[i]
            .iter()
            .map(|n| {
                let g = self.gradient(n);
                let v = &self.velocity;
                self.mass[n.index]
                    * (0..3)
                        .map(|a| (v[i][a] - v[n.index][a]) * g[a])
                        .sum::<f64>()
            })
            .sum()
    }

    /// The pressure acceleration of particle i, for pressures `p`.
    pub fn pressure_acceleration(&self, i: usize, p: &[f64]) -> [f64; 3] {
        let mut acc = [0.0; 3];
        let rho = self.density;
        for n in &self.neighbours[i] {
            let j = n.index;
            let g = self.gradient(n);
            let c = -self.mass[j] * (p[i] / (rho[i] * rho[i]) + p[j] / (rho[j] * rho[j]));
            for a in 0..3 {
                acc[a] += c * g[a];
            }
        }
        acc
    }

    /// Morris's laminar viscous acceleration of particle i, for dynamic
    /// viscosities `mu` [Pa s].
    pub fn viscous_acceleration(&self, i: usize, mu: &[f64]) -> [f64; 3] {
        let mut acc = [0.0; 3];
        let (rho, v) = (self.density, self.velocity);
        let eta2 = 0.01 * self.smoothing_length * self.smoothing_length;
        for n in &self.neighbours[i] {
            let j = n.index;
            let g = self.gradient(n);
            let xg: f64 = (0..3).map(|a| n.separation[a] * g[a]).sum();
            let c = self.mass[j] * (mu[i] + mu[j]) / (rho[i] * rho[j]) * xg
                / (n.distance * n.distance + eta2);
            for a in 0..3 {
                acc[a] += c * (v[i][a] - v[j][a]);
            }
        }
        acc
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sph::neighbours::{Domain, neighbours};
    use std::f64::consts::PI;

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

    /// Uniform pressure pushes nothing, a rigid translation compresses
    /// nothing, and pairwise forces conserve momentum: on a periodic
    /// lattice each is zero to rounding.
    #[test]
    fn uniform_states_are_at_rest() {
        let (x, domain) = lattice(16, 1.0);
        let h = 1.3 / 16.0;
        let lists = neighbours(&x, &domain, Kernel::SUPPORT * h);
        let n = x.len();
        let mass = vec![1000.0 / (16.0 * 16.0); n];
        let density = vec![1000.0; n];
        let translating = vec![[0.3, -0.2, 0.0]; n];
        let particles = Particles {
            mass: &mass,
            density: &density,
            velocity: &translating,
            neighbours: &lists,
            kernel: Kernel::CubicSpline,
            dimension: Dimension::Two,
            smoothing_length: h,
        };
        let p = vec![1.0e4; n];
        let varying: Vec<f64> = (0..n).map(|k| 1e4 * (1.0 + (k as f64).sin())).collect();
        let mut total = [0.0; 3];
        for (i, m) in mass.iter().enumerate() {
            assert!(particles.density_rate(i).abs() < 1e-9);
            let a = particles.pressure_acceleration(i, &p);
            assert!(a.iter().all(|c| c.abs() < 1e-9), "{a:?}");
            let b = particles.pressure_acceleration(i, &varying);
            for c in 0..3 {
                total[c] += m * b[c];
            }
        }
        // Σ_i m_i a_i = 0 for any pressures: pairwise antisymmetry.
        assert!(total.iter().all(|c| c.abs() < 1e-6), "{total:?}");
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
            let count = x.len();
            let mass = vec![rho0 * (length / n as f64).powi(2); count];
            let density = vec![rho0; count];
            let k = 2.0 * PI / length;
            let velocity: Vec<[f64; 3]> = x.iter().map(|p| [(k * p[1]).sin(), 0.0, 0.0]).collect();
            let mu = vec![nu * rho0; count];
            let particles = Particles {
                mass: &mass,
                density: &density,
                velocity: &velocity,
                neighbours: &lists,
                kernel: Kernel::CubicSpline,
                dimension: Dimension::Two,
                smoothing_length: h,
            };
            let amplitude = nu * k * k;
            let error = (0..count)
                .map(|i| {
                    let a = particles.viscous_acceleration(i, &mu);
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
