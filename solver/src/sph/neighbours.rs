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
//! then only measures the listed pairs. It lists the particles in cell
//! order, so that a sweep over it reads neighbours that lie together in
//! memory.
//!
//! Periodic directions wrap the cells and the separations (minimum image),
//! for Poiseuille, Couette and Taylor–Green flows. The lists are built in
//! parallel per particle, each in a fixed order (cell by cell, particles
//! in index order within a cell), so the result does not depend on the
//! thread count.

use super::team::{self, Team};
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

    /// |a − b|²: of the minimum image where `PERIODIC`, else of the plain
    /// difference, which a domain without a periodic axis takes, compiled
    /// without the wrap's tests.
    #[inline(always)]
    pub fn distance2<const PERIODIC: bool>(&self, a: &[f64; 3], b: &[f64; 3]) -> f64 {
        let s = if PERIODIC {
            self.separation(a, b)
        } else {
            std::array::from_fn(|k| a[k] - b[k])
        };
        s[0] * s[0] + s[1] * s[1] + s[2] * s[2]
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

/// Cubic cells no smaller than a search radius over the particles: on a
/// periodic axis a whole number of cells across the domain, so wrapping
/// keeps the 3^d-cell rule; otherwise cells of edge `radius` over the
/// particles' extent.
struct CellGrid {
    origin: [f64; 3],
    size: [f64; 3],
    cells: [usize; 3],
    periodic: [bool; 3],
}

impl CellGrid {
    fn new(x: &[[f64; 3]], domain: &Domain, radius: f64) -> Self {
        let (mut low, mut high) = ([f64::INFINITY; 3], [f64::NEG_INFINITY; 3]);
        for p in x {
            for a in 0..3 {
                low[a] = low[a].min(p[a]);
                high[a] = high[a].max(p[a]);
            }
        }
        let mut grid = CellGrid {
            origin: [0.0; 3],
            size: [radius; 3],
            cells: [1; 3],
            periodic: domain.periodic,
        };
        for a in 0..3 {
            if domain.periodic[a] {
                grid.cells[a] = ((domain.lengths[a] / radius).floor() as usize).max(1);
                grid.size[a] = domain.lengths[a] / grid.cells[a] as f64;
                grid.origin[a] = domain.origin[a];
            } else if high[a] >= low[a] {
                grid.origin[a] = low[a];
                grid.cells[a] = ((high[a] - low[a]) / radius).floor() as usize + 1;
            }
        }
        grid
    }

    fn total(&self) -> usize {
        self.cells.iter().product()
    }

    fn cell_of(&self, p: &[f64; 3]) -> [usize; 3] {
        std::array::from_fn(|a| {
            let c = ((p[a] - self.origin[a]) / self.size[a]).floor() as i64;
            if self.periodic[a] {
                c.rem_euclid(self.cells[a] as i64) as usize
            } else {
                (c.max(0) as usize).min(self.cells[a] - 1)
            }
        })
    }

    /// The cell's place in x-fastest order.
    fn flat(&self, c: [usize; 3]) -> usize {
        (c[2] * self.cells[1] + c[1]) * self.cells[0] + c[0]
    }

    /// The cell at place f in x-fastest order: `flat`'s inverse.
    fn unflat(&self, f: usize) -> [usize; 3] {
        let [nx, ny, _] = self.cells;
        [f % nx, (f / nx) % ny, f / (nx * ny)]
    }

    /// The cells around cell c and c itself, each once, in a fixed order
    /// (z, y, x from below): wrapped on periodic axes, where fewer than
    /// three cells can bring the same cell round twice, and cut at the
    /// ends of bounded ones. Returns them and their count.
    fn around(&self, c: [usize; 3]) -> ([usize; 27], usize) {
        let mut found = [0usize; 27];
        let mut count = 0;
        let step = |a: usize, d: i64| -> Option<usize> {
            let (k, n) = (c[a] as i64 + d, self.cells[a] as i64);
            if self.periodic[a] {
                Some(k.rem_euclid(n) as usize)
            } else {
                (0..n).contains(&k).then_some(k as usize)
            }
        };
        for dz in -1..=1 {
            let Some(z) = step(2, dz) else { continue };
            for dy in -1..=1 {
                let Some(y) = step(1, dy) else { continue };
                for dx in -1..=1 {
                    let Some(x) = step(0, dx) else { continue };
                    let f = self.flat([x, y, z]);
                    if !found[..count].contains(&f) {
                        found[count] = f;
                        count += 1;
                    }
                }
            }
        }
        (found, count)
    }
}

/// A counting sort of items by their cells `home` (of `total`): the items
/// cell by cell, index order kept within each, and where each cell's
/// items start (`total + 1` entries).
fn by_cell(home: &[usize], total: usize) -> (Vec<usize>, Vec<usize>) {
    let mut start = vec![0usize; total + 1];
    for &c in home {
        start[c + 1] += 1;
    }
    for c in 0..total {
        start[c + 1] += start[c];
    }
    let mut fill = start.clone();
    let mut sorted = vec![0usize; home.len()];
    for (i, &c) in home.iter().enumerate() {
        sorted[fill[c]] = i;
        fill[c] += 1;
    }
    (sorted, start)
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
    let grid = CellGrid::new(x, domain, radius);
    let home: Vec<usize> = x.iter().map(|p| grid.flat(grid.cell_of(p))).collect();
    let (sorted, start) = by_cell(&home, grid.total());
    let r2 = radius * radius;
    let lists: Vec<Vec<Neighbour>> = (0..x.len())
        .into_par_iter()
        .map(|i| {
            let mut found = Vec::new();
            let (cells, count) = grid.around(grid.cell_of(&x[i]));
            for &f in &cells[..count] {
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

/// The owner ranges a sweep over a Verlet list cuts the fluid into, of
/// nearly equal numbers of pairs, for `pairs` listed: the most of 2, 4, 8
/// and 16 that leaves each at least `CHUNK_PAIRS`. A chunk's accumulators
/// span its owners and the places their pairs reach, a couple of rows of
/// cells past them, which its sweep zeroes and the gather sums; small
/// chunks spend more on that overlap than on their pairs. The count
/// follows the list, not the thread count, so that sums do not depend on
/// the thread count; up to 16 gives a few to each thread of the machines
/// this runs on.
fn chunk_count(pairs: usize) -> usize {
    (1..=4)
        .map(|k| 1 << k)
        .take_while(|&c| c == 2 || pairs / c >= CHUNK_PAIRS)
        .last()
        .expect("two chunks at least")
}

/// The fewest pairs of a chunk, above two chunks. The channel's 352
/// particles (2,736 pairs) stepped in 9.4 ms in 2 chunks, 9.8 ms in 8 and
/// 11.3 ms in 16 (`vv bench-worker` on 2 cores, medians of 10 interleaved
/// runs); the dam break's 16,178 (128,005 pairs) as fast in 16 as in 2.
const CHUNK_PAIRS: usize = 4096;

/// Below this many listed pairs a step runs on its calling thread alone;
/// from it, on a team of as many threads as the thread pool has (`team`).
/// A step of fewer pairs takes a few tens of microseconds, and the
/// barriers between its loops, with the jitter of the slower thread, cost
/// what the second thread saves. On a 2-core AMD Zen machine (`vv
/// bench-worker`, solve time per 200 steps, least and median of 8
/// interleaved runs, lists of a tenth of the support for skin) the
/// Poiseuille channel's 112 particles (1,128 pairs) stepped in 4.7 and
/// 4.8 ms alone and 5.9 and 9.2 ms on a team, its 352 (3,792 pairs) in
/// 14.0 ms alone and 11.7 ms on a team: the bound lies between, near the
/// geometric mean of the two counts.
const ONE_THREAD_PAIRS: usize = 2_048;

/// Places a build lists partners for in one task.
const BUILD_BLOCK: usize = 1024;

/// A build's places in cell order: the fluid sorted by cell, then the
/// walls sorted by cell.
struct Sorted<'a> {
    /// Each place's position and cell (as `CellGrid::flat`).
    placed: &'a [[f64; 3]],
    cell: &'a [usize],
    fluid: usize,
    /// Where each cell's fluid places, and its wall places counted from
    /// the first wall place, start (`by_cell`).
    fluid_start: &'a [usize],
    wall_start: &'a [usize],
}

/// Block `b` of a build's places (`BUILD_BLOCK` places from
/// b·`BUILD_BLOCK`), each with its partners among the candidates j in the
/// cells around it for which `near(position, j)`: the fluid places above
/// it (every fluid place, for a wall place), then, for a fluid place, the
/// wall places. Returns the partners in order and each place's ends of
/// its fluid and of all its partners in them.
///
/// Every candidate is written past the partners, and the length moves
/// past it only if it is near (on a lattice in the plane, 10 of about 36
/// candidates), with no branch to mispredict; each place's cell comes
/// from the sort, not from its position again. A build of 100,000
/// particles on a periodic lattice took 47.5 ms with a branch per
/// candidate and the cells found again, 38.5 ms so; on a bounded one 31.0
/// and 30.4 ms (one core of a 2-core AMD EPYC, least of 20 builds).
fn list_block(
    b: usize,
    sorted: &Sorted,
    grid: &CellGrid,
    near: impl Fn(&[f64; 3], usize) -> bool,
) -> (Vec<u32>, Vec<[usize; 2]>) {
    let Sorted {
        placed,
        cell,
        fluid,
        fluid_start,
        wall_start,
    } = *sorted;
    let places = b * BUILD_BLOCK..((b + 1) * BUILD_BLOCK).min(placed.len());
    let (mut partners, mut ends) = (Vec::new(), Vec::with_capacity(places.len()));
    // Writes candidates `js` past the end of `partners`, keeping the near.
    let keep_near = |partners: &mut Vec<u32>, here: &[f64; 3], js: std::ops::Range<usize>| {
        partners.reserve(js.len());
        let spare = partners.spare_capacity_mut();
        let mut kept = 0;
        for j in js {
            spare[kept].write(j as u32);
            kept += usize::from(near(here, j));
        }
        // SAFETY: the first `kept` of the spare places were written.
        unsafe { partners.set_len(partners.len() + kept) };
    };
    // Places come cell by cell: the cells around are the last
    // place's until the cell changes.
    let mut around = (usize::MAX, [0usize; 27], 0);
    for (k, position) in placed
        .iter()
        .enumerate()
        .take(places.end)
        .skip(places.start)
    {
        if cell[k] != around.0 {
            let (cells, count) = grid.around(grid.unflat(cell[k]));
            around = (cell[k], cells, count);
        }
        let cells = &around.1[..around.2];
        let lowest = if k < fluid { k + 1 } else { 0 };
        for &c in cells {
            keep_near(
                &mut partners,
                position,
                fluid_start[c].max(lowest)..fluid_start[c + 1].max(lowest),
            );
        }
        let split = partners.len();
        if k < fluid {
            for &c in cells {
                keep_near(
                    &mut partners,
                    position,
                    fluid + wall_start[c]..fluid + wall_start[c + 1],
                );
            }
        }
        ends.push([split, partners.len()]);
    }
    (partners, ends)
}

/// The skin of a Verlet list over the support `radius` for particles that
/// start on a square (in space, cubic) lattice of `spacing` in
/// `dimension` dimensions: a tenth of the support, or less where a tenth
/// would reach the lattice's next shell of neighbours past the support.
/// Those pairs interact with none (they lie beyond the support), yet a
/// list that holds them sweeps them every step, until the flow has
/// carried the particles far from the lattice: with h = 1.3Δ the support
/// is 2.6Δ, and a tenth more reaches the shell at √8 Δ = 2.83Δ: four
/// neighbours of each particle in the plane, a sixth of the list (twelve
/// in space). The skin then stops a hundredth of a spacing short of the
/// shell, but it is never below a twentieth of the support, where
/// rebuilds would cost more than the pairs; without a spacing (not finite
/// and positive) it is a tenth.
/// The lattice sets no accuracy: any skin lists every pair within the
/// support.
pub fn lattice_skin(radius: f64, spacing: f64, dimension: usize) -> f64 {
    let (longest, shortest) = (0.1 * radius, 0.05 * radius);
    if !(spacing > 0.0 && spacing.is_finite()) {
        return longest;
    }
    // Lattice vectors n Δ, n ∈ {0, …, m}^dimension, reach every distance
    // up to the longest reach.
    let m = ((radius + longest) / spacing).ceil() as usize + 1;
    let first_shell = (0..(m + 1).pow(dimension as u32))
        .map(|code| {
            let squares: usize = (0..dimension)
                .map(|a| (code / (m + 1).pow(a as u32)) % (m + 1))
                .map(|n| n * n)
                .sum();
            (squares as f64).sqrt() * spacing
        })
        .filter(|&d| d > radius + shortest)
        .fold(f64::INFINITY, f64::min);
    if first_shell <= radius + longest {
        (first_shell - 0.01 * spacing - radius).max(shortest)
    } else {
        longest
    }
}

/// One owner range of a Verlet list: its owners, and the end of the fluid
/// places their pairs reach (each pair is listed under its lower place, so
/// a range's pairs touch the places [owners.start, end)).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Chunk {
    pub owners: std::ops::Range<usize>,
    pub end: usize,
}

/// A Verlet list over the support `radius` with skin `skin`, for fluid
/// particles and the wall particles that bound them, in cell order: the
/// list's places are the fluid particles sorted by cell, then the wall
/// particles sorted by cell, so that the neighbours a sweep reads lie
/// near each other in memory. Each fluid pair is listed once, under its
/// lower place; each fluid–wall pair under both (a wall particle's state
/// is extrapolated from its fluid); wall–wall pairs not at all. A place's
/// fluid partners come before its wall partners.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct VerletList {
    radius: f64,
    skin: f64,
    /// Fluid then wall positions at the last build, in the state's order.
    reference: Vec<[f64; 3]>,
    /// The state index of each place (wall w as fluid + w), and the place
    /// of each state index.
    order: Vec<usize>,
    place: Vec<usize>,
    fluid: usize,
    /// The partners of place k, as places: fluid ones in
    /// `partners[offsets[k]..split[k]]`, wall ones in
    /// `partners[split[k]..offsets[k + 1]]`.
    offsets: Vec<usize>,
    split: Vec<usize>,
    partners: Vec<u32>,
    chunks: Vec<Chunk>,
    /// Builds so far, for the record.
    pub builds: usize,
}

impl VerletList {
    pub fn new(radius: f64, skin: f64) -> Self {
        Self {
            radius,
            skin,
            ..Self::default()
        }
    }

    /// The support it lists pairs for.
    pub fn radius(&self) -> f64 {
        self.radius
    }

    /// The skin beyond the support it lists pairs within.
    pub fn skin(&self) -> f64 {
        self.skin
    }

    /// Rebuilds the list for fluid positions `fluid` and wall positions
    /// `walls` if some particle has moved half the skin since the last
    /// build, or the particles changed; until then no pair can have come
    /// within the support unlisted. Returns whether it rebuilt.
    pub fn refresh(&mut self, fluid: &[[f64; 3]], walls: &[[f64; 3]], domain: &Domain) -> bool {
        let moved = self.stale(fluid, walls)
            || team::run(self.parallel(), |team| {
                self.moved(team, fluid, walls, domain)
            })
            .into_iter()
            .any(|moved| moved);
        if moved {
            self.build(fluid, walls, domain);
        }
        moved
    }

    /// Whether the list was built for other particles than these, or not
    /// at all.
    pub fn stale(&self, fluid: &[[f64; 3]], walls: &[[f64; 3]]) -> bool {
        self.reference.len() != fluid.len() + walls.len() || self.fluid != fluid.len()
    }

    /// Whether some particle of this thread's share, fluid then walls, has
    /// moved half the skin since the build (of a list not `stale`).
    pub fn moved(
        &self,
        team: &Team,
        fluid: &[[f64; 3]],
        walls: &[[f64; 3]],
        domain: &Domain,
    ) -> bool {
        let half = 0.5 * self.skin;
        let periodic = domain.periodic.contains(&true);
        let far = |now: &[f64; 3], then: &[f64; 3]| {
            let d2 = if periodic {
                domain.distance2::<true>(now, then)
            } else {
                domain.distance2::<false>(now, then)
            };
            d2 > half * half
        };
        let (f, share) = (fluid.len(), team.share(self.reference.len()));
        let (then_fluid, then_walls) = self.reference.split_at(f);
        let fluid_share = share.start.min(f)..share.end.min(f);
        let wall_share = share.start.max(f) - f..share.end.max(f) - f;
        fluid[fluid_share.clone()]
            .iter()
            .zip(&then_fluid[fluid_share])
            .chain(
                walls[wall_share.clone()]
                    .iter()
                    .zip(&then_walls[wall_share]),
            )
            .any(|(now, then)| far(now, then))
    }

    /// Sorts the fluid and the walls by cell, each into its own run of
    /// places, and lists every place's partners by scanning the cells
    /// around it in both runs.
    pub fn build(&mut self, fluid: &[[f64; 3]], walls: &[[f64; 3]], domain: &Domain) {
        let f = fluid.len();
        let x: Vec<[f64; 3]> = fluid.iter().chain(walls).copied().collect();
        let reach = self.radius + self.skin;
        let grid = CellGrid::new(&x, domain, reach);
        let home: Vec<usize> = x.par_iter().map(|p| grid.flat(grid.cell_of(p))).collect();
        let (fluid_order, fluid_start) = by_cell(&home[..f], grid.total());
        let (wall_order, wall_start) = by_cell(&home[f..], grid.total());
        let order: Vec<usize> = fluid_order
            .into_iter()
            .chain(wall_order.into_iter().map(|w| f + w))
            .collect();
        let placed: Vec<[f64; 3]> = order.iter().map(|&i| x[i]).collect();
        let cell: Vec<usize> = order.iter().map(|&i| home[i]).collect();
        let sorted = Sorted {
            placed: &placed,
            cell: &cell,
            fluid: f,
            fluid_start: &fluid_start,
            wall_start: &wall_start,
        };
        let reach2 = reach * reach;
        // Places in blocks, each listing its places' partners in order:
        // the fluid ones (above k for a fluid place), then the walls (for
        // a fluid place only).
        let blocks = x.len().div_ceil(BUILD_BLOCK);
        let periodic = domain.periodic.contains(&true);
        let listed: Vec<(Vec<u32>, Vec<[usize; 2]>)> = (0..blocks)
            .into_par_iter()
            .map(|b| {
                // The domain and the candidates' positions held here, not
                // behind references the compiler must read again after
                // every partner it writes.
                let (domain, placed) = (*domain, placed.as_slice());
                if periodic {
                    list_block(b, &sorted, &grid, |here, j| {
                        domain.distance2::<true>(here, &placed[j]) < reach2
                    })
                } else {
                    list_block(b, &sorted, &grid, |here, j| {
                        domain.distance2::<false>(here, &placed[j]) < reach2
                    })
                }
            })
            .collect();
        self.partners.clear();
        self.offsets.clear();
        self.split.clear();
        self.offsets.push(0);
        for (partners, ends) in &listed {
            let base = self.partners.len();
            self.partners.extend_from_slice(partners);
            for &[split, end] in ends {
                self.split.push(base + split);
                self.offsets.push(base + end);
            }
        }
        let (offsets, partners) = (&self.offsets, &self.partners);
        // Owner ranges of nearly equal numbers of pairs, which is what a
        // chunk's sweep costs: the first place whose pairs start at or past
        // each c/chunks of the fluid's.
        let chunks = chunk_count(offsets[f]);
        let bound = |c: usize| {
            let target = c * offsets[f] / chunks;
            offsets[..f].partition_point(|&o| o < target)
        };
        self.chunks = (0..chunks)
            .map(|c| {
                let owners = bound(c)..if c + 1 == chunks { f } else { bound(c + 1) };
                let end = partners[offsets[owners.start]..offsets[owners.end]]
                    .iter()
                    .map(|&j| j as usize)
                    .filter(|&j| j < f)
                    .fold(owners.end, |e, j| e.max(j + 1));
                Chunk { owners, end }
            })
            .collect();
        self.place = vec![0; x.len()];
        for (k, &i) in order.iter().enumerate() {
            self.place[i] = k;
        }
        self.reference = x;
        self.order = order;
        self.fluid = f;
        self.builds += 1;
    }

    /// Hands the fluid's cell order to the state: returns the state index
    /// of each fluid place, and from then on fluid place k is state index
    /// k, the caller having moved its fluid particles into that order (as
    /// `wcsph::State` does). The walls' places are unchanged.
    pub fn renumber_fluid(&mut self) -> Vec<usize> {
        let f = self.fluid;
        let order: Vec<usize> = self.order[..f].to_vec();
        let reference: Vec<[f64; 3]> = order.iter().map(|&i| self.reference[i]).collect();
        self.reference[..f].copy_from_slice(&reference);
        for k in 0..f {
            self.order[k] = k;
            self.place[k] = k;
        }
        order
    }

    /// Whether a step over this list runs on a team of threads (`team`):
    /// from `ONE_THREAD_PAIRS` listed pairs.
    pub fn parallel(&self) -> bool {
        self.partners.len() >= ONE_THREAD_PAIRS
    }

    /// The state index of each place (wall w as fluid + w).
    pub fn order(&self) -> &[usize] {
        &self.order
    }

    /// The place of each state index.
    pub fn places(&self) -> &[usize] {
        &self.place
    }

    /// Places below this are fluid.
    pub fn fluid(&self) -> usize {
        self.fluid
    }

    /// The slots in `partners` of place k's fluid partners and of its wall
    /// partners.
    pub fn fluid_slots(&self, k: usize) -> std::ops::Range<usize> {
        self.offsets[k]..self.split[k]
    }

    pub fn wall_slots(&self, k: usize) -> std::ops::Range<usize> {
        self.split[k]..self.offsets[k + 1]
    }

    /// Every listed partner, as places, by slot.
    pub fn partners(&self) -> &[u32] {
        &self.partners
    }

    /// The slots of all pairs the owners `owners` list.
    pub fn slots(&self, owners: std::ops::Range<usize>) -> std::ops::Range<usize> {
        self.offsets[owners.start]..self.offsets[owners.end]
    }

    /// The owner ranges of the fluid places.
    pub fn chunks(&self) -> &[Chunk] {
        &self.chunks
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

    /// A Verlet list of fluid and wall particles lists every fluid pair
    /// within the support once and every fluid–wall pair under both,
    /// while the particles move less than half the skin, without
    /// rebuilding; a larger move rebuilds it. Its places are a permutation
    /// with the fluid first, and its chunks cover the fluid in a row, each
    /// with an equal share of the pairs to within one owner's.
    #[test]
    fn a_verlet_list_holds_every_pair_until_a_particle_moves_half_its_skin() {
        let domain = Domain {
            origin: [0.0; 3],
            lengths: [1.0; 3],
            periodic: [true, false, true],
        };
        let (radius, skin) = (0.12, 0.02);
        let mut x = scatter(500, 5);
        let fluid = 420;
        let mut list = VerletList::new(radius, skin);
        for step in 0..5 {
            let rebuilt = list.refresh(&x[..fluid], &x[fluid..], &domain);
            assert_eq!(rebuilt, step == 0);
            assert_eq!(list.builds, 1, "step {step}: no particle moved s/2");
            let order = list.order();
            let mut place = vec![usize::MAX; x.len()];
            for (k, &i) in order.iter().enumerate() {
                place[i] = k;
            }
            assert!(place.iter().all(|&k| k < x.len()), "a permutation");
            assert!(order[..fluid].iter().all(|&i| i < fluid), "fluid first");
            let listed = |k: usize, j: usize| {
                let slots = if j < fluid {
                    list.fluid_slots(k)
                } else {
                    list.wall_slots(k)
                };
                list.partners()[slots].contains(&(j as u32))
            };
            for (i, near) in brute(&x, &domain, radius).iter().enumerate() {
                for &j in near {
                    let (ki, kj) = (place[i], place[j]);
                    match (i < fluid, j < fluid) {
                        (true, true) => assert!(listed(ki.min(kj), ki.max(kj))),
                        (true, false) => assert!(listed(ki, kj) && listed(kj, ki)),
                        _ => {}
                    }
                }
            }
            let chunks = list.chunks();
            assert_eq!(chunks[0].owners.start, 0);
            assert_eq!(chunks.last().expect("chunks").owners.end, fluid);
            // In a row, each of nearly an equal share of the pairs: off
            // by less than one owner's pairs.
            let total = list.slots(0..fluid).len();
            let widest = (0..fluid).map(|k| list.slots(k..k + 1).len()).max();
            for pair in chunks.windows(2) {
                assert_eq!(pair[0].owners.end, pair[1].owners.start);
            }
            for c in chunks {
                let pairs = list.slots(c.owners.clone()).len();
                assert!(pairs.abs_diff(total / chunks.len()) <= widest.unwrap_or(0) + 1);
            }
            for c in chunks {
                for k in c.owners.clone() {
                    assert!(
                        list.partners()[list.fluid_slots(k)]
                            .iter()
                            .all(|&j| (k as u32) < j && (j as usize) < c.end)
                    );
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
        assert!(list.refresh(&x[..fluid], &x[fluid..], &domain));
        assert_eq!(list.builds, 2, "a move beyond s/2 rebuilds");
    }

    /// On a bounded domain, whose scan takes plain differences for
    /// separations, a Verlet list holds exactly the pairs within the
    /// support plus the skin that a full scan finds: each fluid pair once,
    /// each fluid–wall pair under both, no wall pair.
    #[test]
    fn a_verlet_list_of_a_bounded_domain_holds_what_a_full_scan_finds() {
        let domain = Domain {
            origin: [0.0; 3],
            lengths: [1.0; 3],
            periodic: [false; 3],
        };
        let (radius, skin, fluid) = (0.12, 0.02, 420);
        let x = scatter(500, 7);
        let mut list = VerletList::new(radius, skin);
        list.build(&x[..fluid], &x[fluid..], &domain);
        let order = list.order();
        let mut listed: Vec<(usize, usize)> = (0..order.len())
            .flat_map(|k| {
                let slots = list.fluid_slots(k).start..list.wall_slots(k).end;
                list.partners()[slots]
                    .iter()
                    .map(move |&j| (order[k], order[j as usize]))
            })
            .map(|(i, j)| {
                if i < fluid && j < fluid {
                    (i.min(j), i.max(j))
                } else {
                    (i, j)
                }
            })
            .collect();
        listed.sort_unstable();
        let mut expected: Vec<(usize, usize)> = brute(&x, &domain, radius + skin)
            .iter()
            .enumerate()
            .flat_map(|(i, near)| near.iter().map(move |&j| (i, j)))
            .filter(|&(i, j)| (i < fluid && j < fluid && i < j) || ((i < fluid) != (j < fluid)))
            .collect();
        expected.sort_unstable();
        assert!(listed.len() > 1000, "{} pairs", listed.len());
        assert_eq!(listed, expected);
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

    /// A list is cut into two chunks until each of four would hold
    /// `CHUNK_PAIRS`, then into the most of 4, 8 and 16 that hold as many.
    /// The bench's lists (pairs of their fluid places, as built): the
    /// channel's 112, 352 and 1,216 particles (728, 2,736 and 10,592 pairs)
    /// in 2, the dam break's 1,658 (8,005) in 2, its 4,898 (32,005) in 4
    /// and its 16,178 (128,005) in 16.
    #[test]
    fn lists_are_cut_into_fewer_chunks_the_fewer_their_pairs() {
        for (pairs, chunks) in [
            (0, 2),
            (728, 2),
            (2_736, 2),
            (10_592, 2),
            (8_005, 2),
            (4 * CHUNK_PAIRS, 4),
            (32_005, 4),
            (16 * CHUNK_PAIRS - 1, 8),
            (128_005, 16),
            (10_000_000, 16),
        ] {
            assert_eq!(chunk_count(pairs), chunks, "{pairs} pairs");
        }
    }

    /// The skin stops short of the lattice's next shell past the support:
    /// with h = 1.3Δ, in the plane and in space, the shell at √8 Δ, which
    /// a tenth of the support would reach (2.86Δ); on a periodic square
    /// lattice the list then holds exactly the pairs within the support,
    /// where a tenth holds two more per particle (the half of the shell's
    /// four that each particle lists). Where no shell lies within a
    /// tenth (h = 1.2Δ: support 2.4Δ, next shell 2.83Δ), or no spacing is
    /// known, the skin is a tenth.
    #[test]
    fn the_skin_stops_short_of_the_lattice_shell_past_the_support() {
        let spacing = 0.01;
        let radius = 2.6 * spacing;
        let short = (8f64.sqrt() - 0.01) * spacing - radius;
        for d in [2, 3] {
            approx::assert_relative_eq!(
                lattice_skin(radius, spacing, d),
                short,
                max_relative = 1e-12
            );
        }
        approx::assert_relative_eq!(
            lattice_skin(2.4 * spacing, spacing, 2),
            0.24 * spacing,
            max_relative = 1e-12
        );
        assert_eq!(lattice_skin(radius, f64::NAN, 2), 0.1 * radius);

        let n = 20;
        let domain = Domain {
            origin: [0.0; 3],
            lengths: [n as f64 * spacing, n as f64 * spacing, 1.0],
            periodic: [true, true, false],
        };
        let x = crate::sph::lattice::cell_centres([0.0; 2], [n, n], spacing);
        let within: usize = brute(&x, &domain, radius).iter().map(Vec::len).sum();
        let listed = |skin: f64| {
            let mut list = VerletList::new(radius, skin);
            list.build(&x, &[], &domain);
            list.partners().len()
        };
        assert_eq!(listed(lattice_skin(radius, spacing, 2)), within / 2);
        assert_eq!(listed(0.1 * radius), within / 2 + 2 * n * n);
    }
}
