//! Criterion benchmarks of weakly compressible SPH steps (equation of
//! state, continuity, pressure and viscous operators, integration) on a
//! periodic 2D shear wave at 10⁴ and 10⁵ particles: particle-steps per
//! second, whose constancy across the two sizes is the O(N) cost per step
//! the cell lists promise. `step` times a step from a fresh state, which
//! builds the Verlet list; `steps` times ten steps in a row, which reuse
//! it (the particles move less than half the skin), as a run does.

use criterion::{BenchmarkId, Criterion, Throughput, criterion_group, criterion_main};

#[path = "../tests/common/mod.rs"]
mod common;
use common::shear_wave;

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
