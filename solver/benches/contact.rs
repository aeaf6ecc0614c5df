//! Criterion benchmarks of the contact search: closest-point queries per
//! second against the size of the master surface, and the cost of building
//! (and refitting) the bounding-volume hierarchy.
//!
//! The surface is the inner wall r = 1 of a tube 0 ≤ z ≤ π (so that the
//! cells are square with circumferential = 2 × axial divisions) at 1k, 4k,
//! 16k and 64k triangles. There is one query per surface node, pushed 10 %
//! of a cell width into the wall (radially outward, as a penetrating slave
//! node would be), searched within one cell width: the work of one contact
//! evaluation when every slave node is near the master surface.
//!
//! A third group times whole contact evaluations (search, gaps, forces,
//! friction and tangent blocks): two concentric tubes touching at r = 1,
//! the inner one expanded into the outer one by a tenth of a cell, as
//! node-to-surface contact with friction and as the sphere model, per
//! slave node.

use criterion::{BenchmarkId, Criterion, Throughput, criterion_group, criterion_main};
use nalgebra::{Point3, Vector3};
use std::hint::black_box;
use tavi_solver::contact::surface::ContactSurface;
use tavi_solver::mesh::TetMesh;
use tavi_solver::mesh::generate::{TubeSpec, tube};

/// Circumferential divisions; axial = half of them, two triangles a cell.
const CIRCUMFERENTIAL: [usize; 4] = [32, 64, 128, 256];

/// The tube, its inner wall (tag 1) and the cell width 2π / circumferential.
fn inner_wall(circumferential: usize) -> (TetMesh, ContactSurface, f64) {
    let mesh = tube(TubeSpec {
        inner_radius: 1.0,
        outer_radius: 1.2,
        length: std::f64::consts::PI,
        circumferential,
        radial: 1,
        axial: circumferential / 2,
    });
    let surface = ContactSurface::from_tag(&mesh, 1).expect("the tube tags its inner wall");
    (
        mesh,
        surface,
        std::f64::consts::TAU / circumferential as f64,
    )
}

fn queries(benchmark: &mut Criterion) {
    let mut group = benchmark.benchmark_group("contact_closest");
    group.sample_size(10);
    for circumferential in CIRCUMFERENTIAL {
        let (mesh, surface, width) = inner_wall(circumferential);
        let u = vec![0.0; 3 * mesh.n_nodes()];
        let search = surface.search(&mesh, &u, 0.0);
        let points: Vec<Point3<f64>> = surface
            .nodes
            .iter()
            .map(|&n| {
                let x = mesh.nodes[n];
                x + 0.1 * width * Vector3::new(x.x, x.y, 0.0).normalize()
            })
            .collect();
        group.throughput(Throughput::Elements(points.len() as u64));
        group.bench_with_input(
            BenchmarkId::new("triangles", surface.triangles.len()),
            &points,
            |b, points| {
                b.iter(|| {
                    for &x in points {
                        black_box(search.closest(x, width, None));
                    }
                })
            },
        );
    }
    group.finish();
}

fn hierarchy(benchmark: &mut Criterion) {
    let mut group = benchmark.benchmark_group("contact_bvh");
    group.sample_size(10);
    for circumferential in CIRCUMFERENTIAL {
        let (mesh, surface, width) = inner_wall(circumferential);
        let n = surface.triangles.len();
        let u = vec![0.0; 3 * mesh.n_nodes()];
        // A uniform radial expansion by a tenth of a cell: every box moves.
        let expanded: Vec<f64> = mesh
            .nodes
            .iter()
            .flat_map(|x| [0.1 * width * x.x, 0.1 * width * x.y, 0.0])
            .collect();
        group.throughput(Throughput::Elements(n as u64));
        group.bench_with_input(BenchmarkId::new("build", n), &u, |b, u| {
            b.iter(|| black_box(surface.search(&mesh, u, 0.0)))
        });
        let mut search = surface.search(&mesh, &u, 0.0);
        group.bench_with_input(BenchmarkId::new("refit", n), &expanded, |b, moved| {
            b.iter(|| search.refit(&mesh, black_box(moved)))
        });
    }
    group.finish();
}

fn evaluations(benchmark: &mut Criterion) {
    use tavi_solver::contact::friction::Coulomb;
    use tavi_solver::contact::sphere::SphereModel;
    use tavi_solver::contact::{Contact, Interaction, Penalty};
    let mut group = benchmark.benchmark_group("contact_evaluate");
    group.sample_size(10);
    for circumferential in CIRCUMFERENTIAL {
        let spec = |a: f64, b: f64| TubeSpec {
            inner_radius: a,
            outer_radius: b,
            length: std::f64::consts::PI,
            circumferential,
            radial: 1,
            axial: circumferential / 2,
        };
        let inner = tube(spec(0.8, 1.0));
        let mesh = tavi_solver::mesh::generate::union(&inner, &tube(spec(1.0, 1.2)), 10, "outer.");
        let width = std::f64::consts::TAU / circumferential as f64;
        let slave = ContactSurface::from_tag(&mesh, 2).expect("the inner tube's outer wall");
        let master = ContactSurface::from_tag(&mesh, 11).expect("the outer tube's inner wall");
        let expanded: Vec<f64> = (0..mesh.n_nodes())
            .flat_map(|n| {
                let x = mesh.nodes[n];
                let s = if n < inner.n_nodes() {
                    0.1 * width
                } else {
                    0.0
                };
                [s * x.x, s * x.y, 0.0]
            })
            .collect();
        let n = slave.nodes.len();
        let hosts = master.nodes.clone();
        let guests = slave.nodes.clone();
        let friction = Coulomb { coefficient: 0.1 };
        let surfaces = Contact::new(vec![Interaction::Surface {
            slave,
            master,
            penalty: Penalty {
                normal: 1e3,
                tangential: 1e3,
                friction,
            },
            search_distance: width,
        }]);
        let spheres = Contact::new(vec![Interaction::Sphere(SphereModel::new(
            &mesh, hosts, guests, width, 1.0, friction,
        ))]);
        group.throughput(Throughput::Elements(n as u64));
        for (name, contact) in [("node_to_surface", &surfaces), ("sphere_model", &spheres)] {
            group.bench_with_input(BenchmarkId::new(name, n), &expanded, |b, u| {
                b.iter(|| black_box(contact.evaluate(&mesh, u, true)))
            });
        }
    }
    group.finish();
}

criterion_group!(contact, queries, hierarchy, evaluations);
criterion_main!(contact);
