//! Neighbour search by cell lists (Monaghan 1992; Dominguez et al. 2011):
//! particles binned into cubic cells of edge 2h, the kernel's support, so
//! every neighbour of a particle lies in its own cell or the 3^d − 1
//! around it. Building the lists is O(N) and, at bounded particle density,
//! so is finding every pair; both are checked against a brute-force scan.
//!
//! Periodic directions wrap the cells and the separations (minimum image),
//! for Poiseuille, Couette and Taylor–Green flows. Each particle's list is
//! sorted by index, and the lists are built in parallel per particle, so the
//! result does not depend on the thread count.

use rayon::prelude::*;

/// The domain's extent along each axis, periodic or not.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Domain {
    /// Lower corner and lengths [m]; a non-periodic axis only uses the
    /// corner to place cells, particles may lie outside it.
    pub origin: [f64; 3],
    pub lengths: [f64; 3],
    pub periodic: [bool; 3],
}

/// One neighbour of a particle: its index and the separation
/// x_i − x_j (minimum image on periodic axes) and its length.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Neighbour {
    pub index: usize,
    pub separation: [f64; 3],
    pub distance: f64,
}

/// The neighbours within `radius` of every particle (itself excluded),
/// for positions `x` in `domain`. `radius` is the kernel support 2h.
pub fn neighbours(x: &[[f64; 3]], domain: &Domain, radius: f64) -> Vec<Vec<Neighbour>> {
    assert!(radius > 0.0, "the search radius must be positive");
    // Cells per axis: at least one, and on a periodic axis a whole number of
    // cells no smaller than the radius, so wrapping keeps the 27-cell rule.
    let cells: [i64; 3] = std::array::from_fn(|a| {
        if domain.periodic[a] {
            ((domain.lengths[a] / radius).floor() as i64).max(1)
        } else {
            i64::MAX
        }
    });
    let size: [f64; 3] = std::array::from_fn(|a| {
        if domain.periodic[a] {
            domain.lengths[a] / cells[a] as f64
        } else {
            radius
        }
    });
    let cell_of = |p: &[f64; 3]| -> [i64; 3] {
        std::array::from_fn(|a| {
            let c = ((p[a] - domain.origin[a]) / size[a]).floor() as i64;
            if domain.periodic[a] {
                c.rem_euclid(cells[a])
            } else {
                c
            }
        })
    };
    let mut grid: std::collections::HashMap<[i64; 3], Vec<usize>> =
        std::collections::HashMap::new();
    for (i, p) in x.iter().enumerate() {
        grid.entry(cell_of(p)).or_default().push(i);
    }
    let separation = |i: usize, j: usize| -> [f64; 3] {
        std::array::from_fn(|a| {
            let d = x[i][a] - x[j][a];
            if domain.periodic[a] {
                d - domain.lengths[a] * (d / domain.lengths[a]).round()
            } else {
                d
            }
        })
    };
    (0..x.len())
        .into_par_iter()
        .map(|i| {
            let c = cell_of(&x[i]);
            let mut visited: Vec<[i64; 3]> = Vec::with_capacity(27);
            let mut found = Vec::new();
            for dx in -1..=1 {
                for dy in -1..=1 {
                    for dz in -1..=1 {
                        let cell: [i64; 3] = std::array::from_fn(|a| {
                            let k = c[a] + [dx, dy, dz][a];
                            if domain.periodic[a] {
                                k.rem_euclid(cells[a])
                            } else {
                                k
                            }
                        });
                        // Fewer than three cells on a periodic axis: the
                        // same cell can come round twice.
                        if visited.contains(&cell) {
                            continue;
                        }
                        visited.push(cell);
                        for &j in grid.get(&cell).map(Vec::as_slice).unwrap_or(&[]) {
                            if j == i {
                                continue;
                            }
                            let s = separation(i, j);
                            let distance = (s[0] * s[0] + s[1] * s[1] + s[2] * s[2]).sqrt();
                            if distance < radius {
                                found.push(Neighbour {
                                    index: j,
                                    separation: s,
                                    distance,
                                });
                            }
                        }
                    }
                }
            }
            found.sort_by_key(|n| n.index);
            found
        })
        .collect()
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
                let found: Vec<Vec<usize>> = neighbours(&x, &domain, radius)
                    .iter()
                    .map(|l| l.iter().map(|n| n.index).collect())
                    .collect();
                assert_eq!(
                    found,
                    brute(&x, &domain, radius),
                    "{periodic:?} r = {radius}"
                );
            }
        }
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
            let rho: Vec<f64> = lists
                .iter()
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
