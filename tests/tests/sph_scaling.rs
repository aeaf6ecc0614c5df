//! The cost of an SPH step grows as the particle count N, as the cell
//! lists promise (a bounded number of neighbours each, every loop of the
//! step one pass over particles or pairs): timed here on N = 10⁴ and
//! N = 16·10⁴, alone in its test binary so that no other test shares the
//! cores.

use std::time::Instant;
use tavi_solver::sph::eos::Eos;
use tavi_solver::sph::kernel::{Dimension, Kernel};
use tavi_solver::sph::neighbours::Domain;
use tavi_solver::sph::walls::Walls;
use tavi_solver::sph::wcsph::{Fluid, State};

/// Still water on an n × n periodic lattice of the unit square.
fn still_lattice(n: usize) -> (Fluid, State) {
    let (rho0, spacing) = (1000.0, 1.0 / n as f64);
    let fluid = Fluid {
        eos: Eos::Tait {
            density: rho0,
            sound_speed: 0.1,
            exponent: 7.0,
            background: 0.0,
        },
        viscosity: 1.0,
        artificial_viscosity: 0.1,
        density_diffusion: 0.1,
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
    let position: Vec<[f64; 3]> = (0..n * n)
        .map(|p| {
            let (i, j) = (p % n, p / n);
            [(i as f64 + 0.5) * spacing, (j as f64 + 0.5) * spacing, 0.0]
        })
        .collect();
    let count = position.len();
    let state = State::new(
        position,
        vec![[0.0; 3]; count],
        vec![rho0; count],
        vec![rho0 * spacing * spacing; count],
        Walls::default(),
    );
    (fluid, state)
}

/// The least time of one step [s] over `repetitions` runs of `steps`
/// steps each, after one step that builds the list and the buffers: the
/// least, since a shared machine only ever adds time.
fn step_time(n: usize, steps: usize, repetitions: usize) -> f64 {
    let (fluid, mut state) = still_lattice(n);
    fluid
        .step(1, &mut state, f64::INFINITY)
        .expect("a stable step");
    (0..repetitions)
        .map(|r| {
            let start = Instant::now();
            for k in 0..steps {
                let step = 2 + r * steps + k;
                fluid
                    .step(step, &mut state, f64::INFINITY)
                    .expect("a stable step");
            }
            start.elapsed().as_secs_f64() / steps as f64
        })
        .fold(f64::INFINITY, f64::min)
}

/// From N = 10⁴ to 16·10⁴ the step's time grows as N^k with k between
/// 0.7 and 1.4 (0.97 to 1.08 observed, on one thread and on two).
/// Linear cost gives k = 1, a little more where the larger lists leave
/// the cache; an O(N log N) step would give about 1.1, which the band
/// admits, and one that scans all pairs (k = 2) or does O(N^1.5) work
/// fails it. The band's width is the timing noise of a shared two-core
/// machine on the least of seven repetitions (±15 % each, ±0.1 on k).
#[test]
fn a_step_costs_in_proportion_to_the_particles() {
    let (small, large) = (100, 400);
    let (t_small, t_large) = (step_time(small, 20, 7), step_time(large, 4, 7));
    let ratio = ((large * large) as f64) / ((small * small) as f64);
    let k = (t_large / t_small).ln() / ratio.ln();
    assert!(
        (0.7..=1.4).contains(&k),
        "t ∝ N^{k:.2}: {:.3} ms at N = {} and {:.3} ms at N = {}",
        t_small * 1e3,
        small * small,
        t_large * 1e3,
        large * large
    );
}
