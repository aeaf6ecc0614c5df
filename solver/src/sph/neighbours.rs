//! Neighbour search by cell lists (Monaghan 1992; Dominguez et al. 2011)
//! and Verlet lists (Verlet 1967): particles binned into cubic cells no
//! smaller than the search radius, so every neighbour of a particle lies in
//! its own cell or the 3^d − 1 around it. Binning is a counting sort,
//! O(N); finding every pair at bounded particle density is O(N) too; both
//! are checked against a brute-force scan.
//!
//! A Verlet list keeps the candidates within the support plus a skin s and
//! is rebuilt only once some particle has moved s/2 since the last build:
//! until then no pair can have come within the support unlisted. Each step
//! then only measures the listed pairs.
//!
//! Periodic directions wrap the cells and the separations (minimum image),
//! for Poiseuille, Couette and Taylor–Green flows. The lists are built in
//! parallel per particle, each in a fixed order (cell by cell, particles
//! in index order within a cell), so the result does not depend on the
//! thread count.

use rayon::prelude::*;

/// The domain's extent along each axis, periodic or not.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Domain {
    /// Lower corner and lengths [m]; on a non-periodic axis they bound
    /// the fluid (`wcsph` reports a particle that leaves).
    pub origin: [f64; 3],
    pub lengths: [f64; 3],
    pub periodic: [bool; 3],
}

impl Domain {
    /// x_i − x_j, the minimum image on periodic axes (for particles inside
    /// the domain, whose separations are below one length).
    pub fn separation(&self, a: &[f64; 3], b: &[f64; 3]) -> [f64; 3] {
        std::array::from_fn(|k| {
            let d = a[k] - b[k];
            let l = self.lengths[k];
            if !self.periodic[k] {
                d
            } else if d > 0.5 * l {
                d - l
            } else if d < -0.5 * l {
                d + l
            } else {
                d
            }
        })
    }
}

/// One neighbour of a particle: its index and the separation
/// x_i − x_j (minimum image on periodic axes) and its length.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Neighbour {
    pub index: usize,
    pub separation: [f64; 3],
    pub distance: f64,
}

/// Every particle's neighbours, one flat array: those of particle i are
/// `entries[offsets[i]..offsets[i + 1]]`.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Neighbours {
    pub offsets: Vec<usize>,
    pub entries: Vec<Neighbour>,
}

impl Neighbours {
    pub fn of(&self, i: usize) -> &[Neighbour] {
        &self.entries[self.offsets[i]..self.offsets[i + 1]]
    }

    /// Particles listed.
    pub fn len(&self) -> usize {
        self.offsets.len().saturating_sub(1)
    }

    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }
}

/// The pairs (i, j), j ≠ i, closer than `radius`, for which `wanted(i, j)`
/// holds: a cell-list search.
pub fn candidates_within(
    x: &[[f64; 3]],
    domain: &Domain,
    radius: f64,
    wanted: &(dyn Fn(usize, usize) -> bool + Sync),
) -> Neighbours {
    assert!(radius > 0.0, "the search radius must be positive");
    // Cells per axis: on a periodic axis a whole number of cells no smaller
    // than the radius, so wrapping keeps the 27-cell rule; otherwise cells
    // of edge `radius` over the particles' extent.
    let (mut low, mut high) = ([f64::INFINITY; 3], [f64::NEG_INFINITY; 3]);
    for p in x {
        for a in 0..3 {
            low[a] = low[a].min(p[a]);
            high[a] = high[a].max(p[a]);
        }
    }
    let mut origin = [0.0; 3];
    let mut size = [radius; 3];
    let mut cells = [1usize; 3];
    for a in 0..3 {
        if domain.periodic[a] {
            cells[a] = ((domain.lengths[a] / radius).floor() as usize).max(1);
            size[a] = domain.lengths[a] / cells[a] as f64;
            origin[a] = domain.origin[a];
        } else if high[a] >= low[a] {
            origin[a] = low[a];
            cells[a] = ((high[a] - low[a]) / radius).floor() as usize + 1;
        }
    }
    let cell_of = |p: &[f64; 3]| -> [usize; 3] {
        std::array::from_fn(|a| {
            let c = ((p[a] - origin[a]) / size[a]).floor() as i64;
            if domain.periodic[a] {
                c.rem_euclid(cells[a] as i64) as usize
            } else {
                (c.max(0) as usize).min(cells[a] - 1)
            }
        })
    };
    let flat = |c: [usize; 3]| (c[2] * cells[1] + c[1]) * cells[0] + c[0];
    // Counting sort of the particles by cell, index order kept within each.
    let total = cells[0] * cells[1] * cells[2];
    let home: Vec<usize> = x.iter().map(|p| flat(cell_of(p))).collect();
    let mut start = vec![0usize; total + 1];
    for &c in &home {
        start[c + 1] += 1;
    }
    for c in 0..total {
        start[c + 1] += start[c];
    }
    let mut fill = start.clone();
    let mut sorted = vec![0usize; x.len()];
    for (i, &c) in home.iter().enumerate() {
        sorted[fill[c]] = i;
        fill[c] += 1;
    }
    let r2 = radius * radius;
    let lists: Vec<Vec<Neighbour>> = (0..x.len())
        .into_par_iter()
        .map(|i| {
            let c = cell_of(&x[i]);
            let mut visited = [usize::MAX; 27];
            let mut seen = 0;
            let mut found = Vec::new();
            for dz in -1i64..=1 {
                for dy in -1i64..=1 {
                    for dx in -1i64..=1 {
                        let mut cell = [0usize; 3];
                        let mut inside = true;
                        for (a, d) in [dx, dy, dz].into_iter().enumerate() {
                            let k = c[a] as i64 + d;
                            let n = cells[a] as i64;
                            if domain.periodic[a] {
                                cell[a] = k.rem_euclid(n) as usize;
                            } else if (0..n).contains(&k) {
                                cell[a] = k as usize;
                            } else {
                                inside = false;
                            }
                        }
                        let f = flat(cell);
                        // Fewer than three cells on a periodic axis: the
                        // same cell can come round twice.
                        if !inside || visited[..seen].contains(&f) {
                            continue;
                        }
                        visited[seen] = f;
                        seen += 1;
                        for &j in &sorted[start[f]..start[f + 1]] {
                            if j == i || !wanted(i, j) {
                                continue;
                            }
                            let s = domain.separation(&x[i], &x[j]);
                            let d2 = s[0] * s[0] + s[1] * s[1] + s[2] * s[2];
                            if d2 < r2 {
                                found.push(Neighbour {
                                    index: j,
                                    separation: s,
                                    distance: d2.sqrt(),
                                });
                            }
                        }
                    }
                }
            }
            found
        })
        .collect();
    let mut offsets = Vec::with_capacity(x.len() + 1);
    offsets.push(0);
    for l in &lists {
        offsets.push(offsets.last().expect("one offset") + l.len());
    }
    Neighbours {
        offsets,
        entries: lists.into_iter().flatten().collect(),
    }
}

/// The neighbours within `radius` of every particle (itself excluded),
/// for positions `x` in `domain`. `radius` is the kernel support 2h.
pub fn neighbours(x: &[[f64; 3]], domain: &Domain, radius: f64) -> Neighbours {
    candidates_within(x, domain, radius, &|_, _| true)
}

/// A Verlet list over the support `radius` with skin `skin`, restricted
/// to the pairs `wanted` keeps (wall particles need no wall neighbours).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct VerletList {
    radius: f64,
    skin: f64,
    /// Positions at the last build, and the candidates then.
    reference: Vec<[f64; 3]>,
    candidates: Neighbours,
    /// The particle each listed pair belongs to.
    owner: Vec<usize>,
    /// f(r) of each listed pair, as of the last refresh.
    factors: Vec<f64>,
    /// Builds so far, for the record.
    pub builds: usize,
}

impl VerletList {
    /// The support it lists pairs for.
    pub fn radius(&self) -> f64 {
        self.radius
    }

    pub fn new(radius: f64, skin: f64) -> Self {
        Self {
            radius,
            skin,
            ..Self::default()
        }
    }

    /// Brings the listed pairs' separations and distances to positions
    /// `x`, with a radial factor f(r) of each (the kernel's (dW/dr)/r, in
    /// the same pass), rebuilding the list first if some particle has
    /// moved half the skin since the last build, or the particles
    /// changed. Pairs beyond the support stay listed, and weigh zero in
    /// every kernel sum.
    pub fn refresh(
        &mut self,
        x: &[[f64; 3]],
        domain: &Domain,
        wanted: &(dyn Fn(usize, usize) -> bool + Sync),
        factor: &(dyn Fn(f64) -> f64 + Sync),
    ) {
        let half = 0.5 * self.skin;
        let moved = self.reference.len() != x.len()
            || x.par_iter().zip(&self.reference).any(|(a, b)| {
                let s = domain.separation(a, b);
                s[0] * s[0] + s[1] * s[1] + s[2] * s[2] > half * half
            });
        if moved {
            self.candidates = candidates_within(x, domain, self.radius + self.skin, wanted);
            self.owner = (0..x.len())
                .flat_map(|i| std::iter::repeat_n(i, self.candidates.of(i).len()))
                .collect();
            self.reference = x.to_vec();
            self.builds += 1;
            self.factors = self
                .candidates
                .entries
                .par_iter()
                .map(|n| factor(n.distance))
                .collect();
            return;
        }
        self.candidates
            .entries
            .par_iter_mut()
            .zip(&self.owner)
            .zip(&mut self.factors)
            .for_each(|((n, &i), f)| {
                let s = domain.separation(&x[i], &x[n.index]);
                n.separation = s;
                n.distance = (s[0] * s[0] + s[1] * s[1] + s[2] * s[2]).sqrt();
                *f = factor(n.distance);
            });
    }

    /// The factors f(r) as of the last `refresh`, aligned with the pairs.
    pub fn factors(&self) -> &[f64] {
        &self.factors
    }

    /// The pairs as of the last `refresh`.
    pub fn neighbours(&self) -> &Neighbours {
        &self.candidates
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sph::kernel::{Dimension, Kernel};

    fn scatter(n: usize, seed: u64) -> Vec<[f64; 3]> {
        // A fixed low-discrepancy-ish sequence: reproducible without a crate.
        (0..n)
            .map(|i| {
                let f = (i as f64 + seed as f64 * 0.1) * 0.754_877_666;
                [
                    f.fract(),
                    (f * 0.569_840_29).fract(),
                    (f * 1.324_717_957).fract(),
                ]
            })
            .collect()
    }

    fn brute(x: &[[f64; 3]], domain: &Domain, radius: f64) -> Vec<Vec<usize>> {
        (0..x.len())
            .map(|i| {
                (0..x.len())
                    .filter(|&j| {
                        j != i && {
                            let d: f64 = (0..3)
                                .map(|a| {
                                    let mut s = x[i][a] - x[j][a];
                                    if domain.periodic[a] {
                                        s -= domain.lengths[a] * (s / domain.lengths[a]).round();
                                    }
                                    s * s
                                })
                                .sum();
                            d.sqrt() < radius
                        }
                    })
                    .collect()
            })
            .collect()
    }

    /// The cell lists find exactly the pairs a scan of all pairs finds, with
    /// and without periodic axes (including an axis of fewer than three
    /// cells).
    #[test]
    fn cell_lists_find_every_pair_a_full_scan_finds() {
        let x = scatter(600, 3);
        for periodic in [[false; 3], [true, false, true], [true; 3]] {
            let domain = Domain {
                origin: [0.0; 3],
                lengths: [1.0; 3],
                periodic,
            };
            for radius in [0.08, 0.45] {
                let lists = neighbours(&x, &domain, radius);
                let found: Vec<Vec<usize>> = (0..x.len())
                    .map(|i| {
                        let mut l: Vec<usize> = lists.of(i).iter().map(|n| n.index).collect();
                        l.sort_unstable();
                        l
                    })
                    .collect();
                assert_eq!(
                    found,
                    brute(&x, &domain, radius),
                    "{periodic:?} r = {radius}"
                );
            }
        }
    }

    /// A Verlet list keeps every pair within the support, measured afresh,
    /// while the particles move less than half the skin, without
    /// rebuilding; a larger move rebuilds it.
    #[test]
    fn a_verlet_list_holds_every_pair_until_a_particle_moves_half_its_skin() {
        let domain = Domain {
            origin: [0.0; 3],
            lengths: [1.0; 3],
            periodic: [true, false, true],
        };
        let (radius, skin) = (0.12, 0.02);
        let mut x = scatter(500, 5);
        let mut list = VerletList::new(radius, skin);
        let everything = |_: usize, _: usize| true;
        let unit = |_: f64| 1.0;
        for step in 0..5 {
            list.refresh(&x, &domain, &everything, &unit);
            assert_eq!(list.builds, 1, "step {step}: no particle moved s/2");
            let exact = brute(&x, &domain, radius);
            for (i, near) in exact.iter().enumerate() {
                let listed: Vec<&Neighbour> = list.neighbours().of(i).iter().collect();
                for j in near {
                    let n = listed.iter().find(|n| n.index == *j).expect("listed");
                    let s = domain.separation(&x[i], &x[*j]);
                    assert_eq!(n.separation, s);
                }
            }
            // Each particle moves 0.002 in a direction of its own: after
            // four moves, 0.008 < s/2 = 0.01 from where the list was built.
            for (k, p) in x.iter_mut().enumerate() {
                let angle = k as f64;
                p[0] = (p[0] + 0.002 * angle.cos()).rem_euclid(1.0);
                p[1] += 0.002 * angle.sin();
            }
        }
        x[7][1] += 0.02;
        list.refresh(&x, &domain, &everything, &unit);
        assert_eq!(list.builds, 2, "a move beyond s/2 rebuilds");
    }

    /// On a periodic lattice of spacing Δ the summation density
    /// Σ_j m W_ij (self included) is ρ0 up to the lattice quadrature error
    /// of the kernel, the same at every particle (a wrong periodic image
    /// breaks that at the edges). The errors, from the lattice sum
    /// Σ W(|k|Δ) Δ² evaluated independently: cubic spline at h = 1.3Δ,
    /// 5.3e-5; Wendland C2, which needs more neighbours (Dehnen & Aly 2012),
    /// 1.05e-2 at h = 1.3Δ and 1.2e-3 at h = 2Δ.
    #[test]
    fn summation_density_on_a_periodic_lattice_is_uniform() {
        let (n, spacing) = (20, 0.05);
        let rho0 = 1060.0;
        let mass = rho0 * spacing * spacing;
        let x: Vec<[f64; 3]> = (0..n * n)
            .map(|k| [(k % n) as f64 * spacing, (k / n) as f64 * spacing, 0.0])
            .collect();
        let domain = Domain {
            origin: [0.0; 3],
            lengths: [n as f64 * spacing, n as f64 * spacing, 1.0],
            periodic: [true, true, false],
        };
        for (kernel, ratio, error, tolerance) in [
            (Kernel::CubicSpline, 1.3, -5.323e-5, 1e-7),
            (Kernel::WendlandC2, 1.3, 1.04732e-2, 1e-6),
            (Kernel::WendlandC2, 2.0, 1.2058e-3, 1e-7),
        ] {
            let h = ratio * spacing;
            let lists = neighbours(&x, &domain, Kernel::SUPPORT * h);
            let rho: Vec<f64> = (0..x.len())
                .map(|i| lists.of(i))
                .map(|l| {
                    mass * (kernel.value(Dimension::Two, 0.0, h)
                        + l.iter()
                            .map(|nb| kernel.value(Dimension::Two, nb.distance, h))
                            .sum::<f64>())
                })
                .collect();
            assert!(
                (rho[0] / rho0 - 1.0 - error).abs() < tolerance,
                "{kernel:?} at h = {ratio}Δ: {}",
                rho[0] / rho0 - 1.0
            );
            for r in &rho {
                approx::assert_relative_eq!(*r, rho[0], max_relative = 1e-12);
            }
        }
    }
}
