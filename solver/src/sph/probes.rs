//! Probes: the fluid's velocity and pressure at points of space, by the
//! Shepard-normalised kernel interpolation of the fluid particles
//! (Shepard 1968; Monaghan 2005, §2.3),
//!   A(x) = Σ_j A_j W(|x − x_j|, h) / Σ_j W(|x − x_j|, h),
//! over the fluid particles within the support 2h of x. Normalising by
//! Σ W keeps the value of a uniform field exact next to walls and free
//! surfaces, where the support is only partly filled; a point with no
//! fluid particle in its support has no value.

use super::kernel::Kernel;
use super::neighbours::neighbours;
use super::wcsph::{Evaluation, Fluid, State};

/// What a probe reads at one point.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Sample {
    /// v [m/s] and p [Pa].
    pub velocity: [f64; 3],
    pub pressure: f64,
}

/// The samples at `points` of `state`, whose pressures `evaluation` holds;
/// `None` where no fluid particle is within 2h.
pub fn sample(
    fluid: &Fluid,
    state: &State,
    evaluation: &Evaluation,
    points: &[[f64; 3]],
) -> Vec<Option<Sample>> {
    let count = state.position.len();
    let mut x = state.position.clone();
    x.extend_from_slice(points);
    let h = fluid.smoothing_length;
    let lists = neighbours(&x, &fluid.domain, Kernel::SUPPORT * h);
    (count..x.len())
        .map(|k| lists.of(k))
        .map(|list| {
            let (mut weight, mut pressure, mut velocity) = (0.0, 0.0, [0.0; 3]);
            for n in list.iter().filter(|n| n.index < count) {
                let w = fluid.kernel.value(fluid.dimension, n.distance, h);
                weight += w;
                pressure += evaluation.pressure[n.index] * w;
                for (v, own) in velocity.iter_mut().zip(state.velocity[n.index]) {
                    *v += own * w;
                }
            }
            (weight > 0.0).then(|| Sample {
                velocity: velocity.map(|v| v / weight),
                pressure: pressure / weight,
            })
        })
        .collect()
}

/// `count` points evenly spaced from `from` to `to`, ends included: a
/// line probe.
pub fn line(from: [f64; 3], to: [f64; 3], count: usize) -> Vec<[f64; 3]> {
    assert!(count >= 2, "a line probe needs two points or more");
    (0..count)
        .map(|k| {
            let t = k as f64 / (count - 1) as f64;
            std::array::from_fn(|a| from[a] + t * (to[a] - from[a]))
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sph::eos::Eos;
    use crate::sph::kernel::Dimension;
    use crate::sph::lattice::cell_centres;
    use crate::sph::neighbours::Domain;
    use crate::sph::walls::Walls;
    use approx::assert_relative_eq;

    /// On a periodic lattice carrying a linear velocity u = a + b·x and
    /// pressure, the Shepard interpolation is exact for the constant and,
    /// by the lattice's symmetry, for the linear part at lattice points
    /// and mid-points; a point far outside the fluid has no value.
    #[test]
    fn probes_interpolate_linear_fields_on_a_lattice() {
        let (n, spacing) = (20usize, 0.05);
        let position = cell_centres([0.0; 2], [n, n], spacing);
        let fluid = Fluid {
            eos: Eos::Tait {
                density: 1000.0,
                sound_speed: 1.0,
                exponent: 7.0,
                background: 0.0,
            },
            viscosity: 0.0,
            artificial_viscosity: 0.0,
            density_diffusion: 0.0,
            free_surface: false,
            kernel: Kernel::CubicSpline,
            dimension: Dimension::Two,
            smoothing_length: 1.3 * spacing,
            domain: Domain {
                origin: [0.0, 0.0, -1.0],
                lengths: [1.0, 1.0, 5.0],
                periodic: [false, false, false],
            },
            body_force: [0.0; 3],
        };
        let velocity: Vec<[f64; 3]> = position
            .iter()
            .map(|x| [1.0 + 2.0 * x[1], 0.5, 0.0])
            .collect();
        let state = State::new(
            position,
            velocity,
            vec![1000.0; n * n],
            vec![1000.0 * spacing * spacing; n * n],
            Walls::default(),
        );
        let evaluation = Evaluation {
            acceleration: vec![[0.0; 3]; n * n],
            density_rate: vec![0.0; n * n],
            pressure: vec![7.0; n * n],
            walls: vec![],
        };
        let points = line([0.5, 0.3, 0.0], [0.5, 0.7, 0.0], 9);
        for (x, s) in points
            .iter()
            .zip(sample(&fluid, &state, &evaluation, &points))
        {
            let s = s.expect("inside the fluid");
            assert_relative_eq!(s.pressure, 7.0, max_relative = 1e-14);
            assert_relative_eq!(s.velocity[1], 0.5, max_relative = 1e-14);
            assert_relative_eq!(s.velocity[0], 1.0 + 2.0 * x[1], max_relative = 1e-12);
        }
        let outside = sample(&fluid, &state, &evaluation, &[[0.5, 0.5, 3.0]]);
        assert_eq!(outside, vec![None]);
    }
}
