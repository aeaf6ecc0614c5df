//! Criterion benchmarks of one valve-in-aorta domain (the position-based
//! dynamics paper's unit of work): a 23 mm valve deployed at the narrowest
//! section of the parametric aorta, sewn by refinement and joined, on
//! walls of about 12k and 49k vertices. The paper's seed took under 30 s
//! per domain; the target here is under 1 s at 50k vertices on 2 cores.
//! The XPBD step runs on the region around the valve only, so the time
//! should grow with the region's vertices (a quarter of the wall here),
//! while building the ray hierarchy and the band stay small.

use criterion::{BenchmarkId, Criterion, Throughput, criterion_group, criterion_main};
use tavi_solver::anatomy::aorta::{AortaParams, generate};
use tavi_solver::pbd::collision::SurfaceRays;
use tavi_solver::pbd::deploy::{DeploySettings, deploy};
use tavi_solver::pbd::placement::Placement;
use tavi_solver::pbd::valve::{ValveParams, surgical_valve};

fn domains(c: &mut Criterion) {
    let mut group = c.benchmark_group("pbd_domain");
    group.sample_size(10);
    let valve = surgical_valve(&ValveParams {
        size: 0.023,
        ..ValveParams::default()
    })
    .unwrap();
    for around in [64, 128] {
        let a = generate(&AortaParams::default().with_resolution(around)).unwrap();
        let fixed: Vec<usize> = a.inlet.iter().chain(&a.outlet).copied().collect();
        let rays = SurfaceRays::new(&a.wall).unwrap();
        let at = Placement::at_narrowest(&a.centreline, &rays, valve.ring_height(), [0.02, 0.4])
            .unwrap();
        let n = a.wall.n_vertices();
        group.throughput(Throughput::Elements(n as u64));
        let s = DeploySettings::default();
        group.bench_with_input(BenchmarkId::new("deploy", n), &n, |b, _| {
            b.iter(|| deploy(&a.wall, &fixed, &a.centreline, &valve, &at, &s).unwrap())
        });
    }
    group.finish();
}

criterion_group!(benches, domains);
criterion_main!(benches);
