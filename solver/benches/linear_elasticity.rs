//! Criterion benchmarks of the linear-elastic spine on a 32³ box (196 608
//! tetrahedra, 107 811 dofs before constraints): assembly of the stiffness
//! matrix, and its sparse Cholesky (AMD and nested-dissection orders) and
//! CG solves. A 16³ box beside it shows
//! how each stage scales with the number of unknowns.

use criterion::{BenchmarkId, Criterion, criterion_group, criterion_main};
use nalgebra::Vector3;
use std::hint::black_box;
use tavi_solver::fem::assembly::{assemble, node_graph};
use tavi_solver::fem::dofs::DofMap;
use tavi_solver::fem::linear_elastic::LinearElastic;
use tavi_solver::fem::linear_solver::{LinearSolver, solve, solve_ordered};
use tavi_solver::fem::linear_static::prescribe_nodes;
use tavi_solver::fem::ordering::nested_dissection;
use tavi_solver::fem::p1::P1Tet;
use tavi_solver::mesh::generate::unit_box;
use tavi_solver::mesh::{TagRef, TetMesh};

fn clamped(mesh: &TetMesh) -> DofMap {
    let mut dofs = DofMap::new(mesh.n_nodes());
    let x0 = mesh
        .resolve_tag(2, &TagRef::Name("x0".into()))
        .expect("box has x0");
    prescribe_nodes(
        &mut dofs,
        mesh,
        &mesh.nodes_with_tag(2, x0),
        &[0, 1, 2],
        |_| Vector3::zeros(),
    );
    dofs
}

fn benches(c: &mut Criterion) {
    let material = LinearElastic::from_young_poisson(2e6, 0.3).expect("valid material");
    let mut group = c.benchmark_group("linear_elasticity");
    group.sample_size(10);
    for n in [16, 32] {
        let mesh = unit_box(n);
        let dofs = clamped(&mesh);
        let graph = node_graph(mesh.n_nodes(), &mesh.tets);
        let element =
            |e| material.element_stiffness(&P1Tet::new(mesh.tet_vertices(e)).expect("valid"));
        group.bench_with_input(BenchmarkId::new("assemble", n), &n, |b, _| {
            b.iter(|| black_box(assemble(&mesh.tets, &graph, &dofs, element)))
        });
        let (k, _) = assemble(&mesh.tets, &graph, &dofs, element);
        let f = vec![1.0; k.n];
        group.bench_with_input(BenchmarkId::new("cholesky_amd", n), &n, |b, _| {
            b.iter(|| black_box(solve(&k, &f, LinearSolver::Cholesky).expect("SPD")))
        });
        // The ordering is computed inside the timed loop: it is part of
        // what linear statics pays for the factorisation.
        group.bench_with_input(
            BenchmarkId::new("cholesky_nested_dissection", n),
            &n,
            |b, _| {
                b.iter(|| {
                    let order = nested_dissection(&mesh, &graph, &dofs);
                    black_box(
                        solve_ordered(&k, &f, LinearSolver::Cholesky, Some(&order)).expect("SPD"),
                    )
                })
            },
        );
        let cg = LinearSolver::ConjugateGradient {
            relative_tolerance: 1e-8,
            max_iterations: 10_000,
        };
        group.bench_with_input(BenchmarkId::new("cg_jacobi", n), &n, |b, _| {
            b.iter(|| black_box(solve(&k, &f, cg).expect("converges")))
        });
    }
    group.finish();
}

criterion_group!(linear_elasticity, benches);
criterion_main!(linear_elasticity);
