//! The sphere contact model of the deployment paper (000, §2.2
//! "Contacts"): a sphere of radius r around each host vertex (the aortic
//! root's, r = 1 mm there); a guest vertex (of the implant, or a
//! non-neighbouring vertex of the same body for self-contact) that enters
//! it is pushed out by a spring between the two vertices, stiffness k,
//! with Coulomb friction μ (0.1 there) on their relative tangential motion.
//!
//! The spring acts only in compression: the energy is ½ k (r − d)² for
//! d = |x_b − x_a| < r, the gap g = d − r of [`super`]'s contact element.
//! The paper gives k = 100 kPa, a pressure: a spring needs a force per
//! length, and a case must say which length turns one into the other (the
//! cases here take k = (stiffness) × r, the pressure acting over the
//! sphere's r² area across its radius).
//!
//! Self-contact excludes neighbours: pairs of vertices of the same body
//! (connected through tetrahedra) closer than r in the reference
//! configuration, or sharing a tetrahedron, would push the body apart at
//! rest, so they never form a contact. Vertices of different bodies always
//! may, however close they start.
//!
//! The search buckets guests in a uniform grid of cell r: each host looks
//! in its own and the 26 neighbouring cells, O(1) per vertex for bounded
//! density, so a search is O(N). Pairs come out sorted (guest, host), so
//! the assembly order, and the results, are deterministic.

use super::friction::Coulomb;
use crate::mesh::TetMesh;
use nalgebra::{Point3, Vector3};
use std::collections::{BTreeSet, HashMap};

pub struct SphereModel {
    /// Vertices carrying a sphere.
    pub hosts: Vec<usize>,
    /// Vertices that may enter one.
    pub guests: Vec<usize>,
    /// r [m].
    pub radius: f64,
    /// k [N/m].
    pub stiffness: f64,
    pub friction: Coulomb,
    /// (guest, host) pairs that never touch.
    excluded: BTreeSet<(usize, usize)>,
}

/// A guest inside a host's sphere.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Overlap {
    pub guest: usize,
    pub host: usize,
    /// d = |x_guest − x_host| [m], below r.
    pub distance: f64,
    /// (x_guest − x_host)/d.
    pub direction: Vector3<f64>,
}

impl SphereModel {
    /// The model over `hosts` and `guests` of `mesh`, excluding the pairs
    /// that are neighbours in its reference configuration.
    pub fn new(
        mesh: &TetMesh,
        hosts: Vec<usize>,
        guests: Vec<usize>,
        radius: f64,
        stiffness: f64,
        friction: Coulomb,
    ) -> Self {
        let reference = |n: usize| mesh.nodes[n];
        let body = bodies(mesh);
        let mut excluded: BTreeSet<(usize, usize)> =
            pairs_within(&hosts, &guests, radius, &reference)
                .into_iter()
                .filter(|o| body[o.guest] == body[o.host])
                .map(|o| (o.guest, o.host))
                .collect();
        let hosts_set: BTreeSet<usize> = hosts.iter().copied().collect();
        let guests_set: BTreeSet<usize> = guests.iter().copied().collect();
        for tet in &mesh.tets {
            for &a in tet {
                for &b in tet {
                    if guests_set.contains(&a) && hosts_set.contains(&b) {
                        excluded.insert((a, b));
                    }
                }
            }
        }
        for &g in &guests {
            excluded.insert((g, g));
        }
        Self {
            hosts,
            guests,
            radius,
            stiffness,
            friction,
            excluded,
        }
    }

    /// The guests inside a host's sphere at the positions `position`.
    pub fn overlaps(&self, position: &dyn Fn(usize) -> Point3<f64>) -> Vec<Overlap> {
        pairs_within(&self.hosts, &self.guests, self.radius, position)
            .into_iter()
            .filter(|o| !self.excluded.contains(&(o.guest, o.host)))
            .collect()
    }
}

/// The body of each node: its connected component through tetrahedra
/// (union–find with path halving; a node in no tetrahedron is alone).
fn bodies(mesh: &TetMesh) -> Vec<usize> {
    fn root(parent: &mut [usize], mut n: usize) -> usize {
        while parent[n] != n {
            parent[n] = parent[parent[n]];
            n = parent[n];
        }
        n
    }
    let mut parent: Vec<usize> = (0..mesh.n_nodes()).collect();
    for tet in &mesh.tets {
        for &other in &tet[1..] {
            let (a, b) = (root(&mut parent, tet[0]), root(&mut parent, other));
            if a != b {
                parent[a.max(b)] = a.min(b);
            }
        }
    }
    (0..mesh.n_nodes()).map(|n| root(&mut parent, n)).collect()
}

/// Every (guest, host) pair closer than `radius`, sorted, coincident
/// points excepted (their direction is undefined).
fn pairs_within(
    hosts: &[usize],
    guests: &[usize],
    radius: f64,
    position: &dyn Fn(usize) -> Point3<f64>,
) -> Vec<Overlap> {
    let cell = |x: &Point3<f64>| (x / radius).map(|c| c.floor() as i64);
    let mut grid: HashMap<[i64; 3], Vec<usize>> = HashMap::new();
    for &g in guests {
        let c = cell(&position(g));
        grid.entry([c.x, c.y, c.z]).or_default().push(g);
    }
    let mut pairs = Vec::new();
    for &h in hosts {
        let xh = position(h);
        let c = cell(&xh);
        for dx in -1..=1 {
            for dy in -1..=1 {
                for dz in -1..=1 {
                    let Some(bucket) = grid.get(&[c.x + dx, c.y + dy, c.z + dz]) else {
                        continue;
                    };
                    for &g in bucket {
                        let d = position(g) - xh;
                        let distance = d.norm();
                        if distance < radius && distance > 0.0 {
                            pairs.push(Overlap {
                                guest: g,
                                host: h,
                                distance,
                                direction: d / distance,
                            });
                        }
                    }
                }
            }
        }
    }
    pairs.sort_by_key(|o| (o.guest, o.host));
    pairs
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::mesh::generate::unit_box;

    /// The grid finds exactly the pairs a scan over all pairs finds.
    #[test]
    fn the_grid_search_finds_every_pair_a_full_scan_finds() {
        let points: Vec<Point3<f64>> = (0..300)
            .map(|i| {
                let f = i as f64;
                Point3::new(
                    (f * 0.618).fract(),
                    (f * 0.414).fract(),
                    (f * 0.732).fract(),
                )
            })
            .collect();
        let position = |n: usize| points[n];
        let hosts: Vec<usize> = (0..150).collect();
        let guests: Vec<usize> = (100..300).collect();
        let found: Vec<(usize, usize)> = pairs_within(&hosts, &guests, 0.1, &position)
            .iter()
            .map(|o| (o.guest, o.host))
            .collect();
        let mut scan = Vec::new();
        for &g in &guests {
            for &h in &hosts {
                let d = (points[g] - points[h]).norm();
                if d < 0.1 && d > 0.0 {
                    scan.push((g, h));
                }
            }
        }
        scan.sort_unstable();
        assert!(!scan.is_empty());
        assert_eq!(found, scan);
    }

    /// At rest a body in self-contact touches nothing: its neighbours are
    /// excluded.
    #[test]
    fn self_contact_excludes_the_reference_neighbours() {
        let mesh = unit_box(3);
        let all: Vec<usize> = (0..mesh.n_nodes()).collect();
        let model = SphereModel::new(
            &mesh,
            all.clone(),
            all,
            0.5,
            1.0,
            Coulomb { coefficient: 0.0 },
        );
        assert!(model.overlaps(&|n| mesh.nodes[n]).is_empty());
        // Folding the top layer onto the bottom brings far vertices close.
        let folded = |n: usize| {
            let x = mesh.nodes[n];
            if x.z > 0.99 {
                Point3::new(x.x, x.y, 0.05)
            } else {
                x
            }
        };
        assert!(!model.overlaps(&folded).is_empty());
    }
}
