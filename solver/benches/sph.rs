//! Criterion benchmarks of weakly compressible SPH steps (equation of
//! state, continuity, pressure and viscous operators, integration) on a
//! periodic 2D shear wave at 10⁴ and 10⁵ particles: particle-steps per
//! second, whose constancy across the two sizes is the O(N) cost per step
//! the cell lists promise. `step` times a step from a fresh state, which
//! builds the Verlet list; `steps` times ten steps in a row, which reuse
//! it (the particles move less than half the skin), as a run does.

use criterion::{BenchmarkId, Criterion, Throughput, criterion_group, criterion_main};
use tavi_solver::sph::eos::Eos;
use tavi_solver::sph::kernel::{Dimension, Kernel};
use tavi_solver::sph::neighbours::Domain;
use tavi_solver::sph::walls::Walls;
use tavi_solver::sph::wcsph::{Fluid, State};

/// A shear wave on n × n particles in the unit square.
fn shear_wave(n: usize) -> (Fluid, State) {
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

fn step(benchmark: &mut Criterion) {
    let mut group = benchmark.benchmark_group("sph_step");
    group.sample_size(10);
    for n in [100, 317] {
        let (fluid, state) = shear_wave(n);
        group.throughput(Throughput::Elements((n * n) as u64));
        group.bench_with_input(BenchmarkId::new("particles", n * n), &state, |b, state| {
            b.iter_batched(
                || state.clone(),
                |mut s| fluid.step(1, &mut s, f64::INFINITY).expect("a stable step"),
                criterion::BatchSize::LargeInput,
            )
        });
    }
    group.finish();
}

fn steps(benchmark: &mut Criterion) {
    let mut group = benchmark.benchmark_group("sph_ten_steps");
    group.sample_size(10);
    for n in [100, 317] {
        let (fluid, state) = shear_wave(n);
        group.throughput(Throughput::Elements((10 * n * n) as u64));
        group.bench_with_input(BenchmarkId::new("particles", n * n), &state, |b, state| {
            b.iter_batched(
                || state.clone(),
                |mut s| {
                    for k in 1..=10 {
                        fluid.step(k, &mut s, f64::INFINITY).expect("a stable step");
                    }
                    s
                },
                criterion::BatchSize::LargeInput,
            )
        });
    }
    group.finish();
}

criterion_group!(sph, step, steps);
criterion_main!(sph);
