//! The SPH fixture the criterion benchmarks (`benches/sph.rs`) and the
//! scaling test (`tests/sph_scaling.rs`) share, so that the test holds the
//! step the benchmarks time.

use tavi_solver::sph::eos::Eos;
use tavi_solver::sph::kernel::{Dimension, Kernel};
use tavi_solver::sph::lattice::cell_centres;
use tavi_solver::sph::neighbours::Domain;
use tavi_solver::sph::walls::Walls;
use tavi_solver::sph::wcsph::{Fluid, State};

/// A shear wave on n × n particles in the unit square.
pub fn shear_wave(n: usize) -> (Fluid, State) {
    let (rho0, spacing) = (1000.0, 1.0 / n as f64);
    let fluid = Fluid {
        eos: Eos::Tait {
            density: rho0,
            sound_speed: 0.1,
            exponent: 7.0,
            background: 0.0,
        },
        viscosity: 10.0,
        artificial_viscosity: 0.0,
        density_diffusion: 0.0,
        free_surface: false,
        kernel: Kernel::CubicSpline,
        dimension: Dimension::Two,
        smoothing_length: 1.3 * spacing,
        domain: Domain {
            origin: [0.0; 3],
            lengths: [1.0, 1.0, 1.0],
            periodic: [true, true, false],
        },
        body_force: [0.0; 3],
    };
    let position = cell_centres([0.0; 2], [n, n], spacing);
    let velocity = position
        .iter()
        .map(|x| [0.01 * (std::f64::consts::TAU * x[1]).sin(), 0.0, 0.0])
        .collect();
    let state = State::new(
        position,
        velocity,
        vec![rho0; n * n],
        vec![rho0 * spacing * spacing; n * n],
        Walls::default(),
    );
    (fluid, state)
}
