//! The SPH operators of weakly compressible flow (Monaghan 1992, 2005;
//! Morris, Fox & Zhu 1997, J. Comput. Phys. 136:214), on particles i with
//! mass m, density ρ, pressure p, velocity v and their neighbour lists,
//! with ∇_i W_ij = (dW/dr)(r_ij) x_ij / r_ij, x_ij = x_i − x_j, v_ij =
//! v_i − v_j and η² = 0.01 h²:
//! - continuity: dρ_i/dt = Σ_j m_j v_ij·∇_i W_ij;
//! - pressure: dv_i/dt = −Σ_j m_j (p_i/ρ_i² + p_j/ρ_j²) ∇_i W_ij, which
//!   conserves momentum pairwise;
//! - laminar viscosity (Morris et al. 1997, eq. 8):
//!   dv_i/dt = Σ_j m_j (μ_i + μ_j)/(ρ_i ρ_j) · (x_ij·∇_i W_ij)/(r_ij² + η²) · v_ij,
//!   a second-derivative estimate from first derivatives of the kernel,
//!   which approximates (1/ρ) ∇·(μ ∇v) for smooth μ;
//! - bulk (artificial) viscosity (Monaghan 1992, eq. 4.1): for approaching
//!   pairs, v_ij·x_ij < 0, dv_i/dt = −Σ_j m_j Π_ij ∇_i W_ij with
//!   Π_ij = −α c0 h (v_ij·x_ij)/(r_ij² + η²) / ρ̄_ij, ρ̄_ij = (ρ_i + ρ_j)/2,
//!   a shock-capturing pressure that also damps the particle noise of
//!   violent free-surface flows; α is its coefficient;
//! - density diffusion (Molteni & Colagrossi 2009, Comput. Phys. Commun.
//!   180:861): dρ_i/dt gains δ h c0 · 2 Σ_j (m_j/ρ_j) (ρ_i − ρ_j)
//!   (x_ij·∇_i W_ij)/(r_ij² + η²), a Laplacian of ρ of the same form as
//!   Morris's, which smooths the pressure noise of the continuity equation.
//!   It acts between fluid particles only: across a wall the extrapolated
//!   density carries the hydrostatic jump, which it must not diffuse.
//!
//! The momentum terms come from one sweep over the pairs and the density
//! terms from another, so that a step can take the density rate at the new
//! velocities (`wcsph`); the first leaves each pair's kernel factors for
//! the second. Both sweep a half Verlet list in cell order, each pair's
//! term computed once and added to both particles (Newton's third law);
//! the tests check them against each particle summing all of its own.

use super::kernel::Radial;
use super::neighbours::{Chunk, Domain, VerletList};
use super::team::{self, Shared, Team};

/// One particle as the sweeps read it, at its place in the Verlet list:
/// fluid places first, then wall places, whose density and pressure are
/// extrapolated from the fluid (`walls`). In the plane it is eight
/// numbers, one cache line, which the AVX2 sweeps load as two vectors.
#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Body<const D: usize> {
    pub position: [f64; D],
    pub velocity: [f64; D],
    pub density: f64,
    /// 1/ρ and p/ρ², read per pair.
    pub inverse_density: f64,
    pub pressure_term: f64,
    pub mass: f64,
}

impl<const D: usize> Default for Body<D> {
    fn default() -> Self {
        Self {
            position: [0.0; D],
            velocity: [0.0; D],
            density: 0.0,
            inverse_density: 0.0,
            pressure_term: 0.0,
            mass: 0.0,
        }
    }
}

/// x_i − x_j in D dimensions, the minimum image on periodic axes.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Image<const D: usize> {
    /// Half the length on a periodic axis, infinite on a bounded one.
    pub half: [f64; D],
    pub length: [f64; D],
    /// Whether any axis is periodic: without one, a separation is the
    /// plain difference and the sweeps skip the wrap.
    pub periodic: bool,
}

impl<const D: usize> Image<D> {
    pub fn of(domain: &Domain) -> Self {
        Self {
            half: std::array::from_fn(|a| {
                if domain.periodic[a] {
                    0.5 * domain.lengths[a]
                } else {
                    f64::INFINITY
                }
            }),
            length: std::array::from_fn(|a| domain.lengths[a]),
            periodic: domain.periodic[..D].iter().any(|&p| p),
        }
    }

    #[inline(always)]
    pub fn separation(&self, a: &[f64; D], b: &[f64; D]) -> [f64; D] {
        std::array::from_fn(|k| {
            let d = a[k] - b[k];
            if self.periodic { self.wrap(k, d) } else { d }
        })
    }

    /// The minimum image of a difference d along axis k: (d + up) − down,
    /// with up and down the length or zero, as the AVX2 sweeps compute it
    /// (on every axis once one is periodic: a bounded axis adds and takes
    /// zero).
    #[inline(always)]
    pub fn wrap(&self, k: usize, d: f64) -> f64 {
        let up = if d < -self.half[k] {
            self.length[k]
        } else {
            0.0
        };
        let down = if d > self.half[k] {
            self.length[k]
        } else {
            0.0
        };
        d + up - down
    }
}

/// The coefficients of the terms, and the kernel and periodicity the
/// pairs are measured with.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Terms<const D: usize> {
    /// μ [Pa s].
    pub viscosity: f64,
    /// 2 α c0 h, twice the bulk viscosity's scale (0 turns it off), the
    /// two of ρ̄_ij = (ρ_i + ρ_j)/2 [m²/s].
    pub bulk: f64,
    /// 2 δ h c0, the density diffusion's (0 turns it off) [m²/s].
    pub diffusion: f64,
    /// η² = 0.01 h² [m²].
    pub softening: f64,
    pub kernel: Radial,
    pub image: Image<D>,
}

impl<const D: usize> Terms<D> {
    /// The terms of viscosity μ, Monaghan's α and the diffusion's δ at
    /// sound speed c0 and smoothing length h.
    pub fn new(
        viscosity: f64,
        artificial_viscosity: f64,
        density_diffusion: f64,
        sound_speed: f64,
        h: f64,
        kernel: Radial,
        domain: &Domain,
    ) -> Self {
        Self {
            viscosity,
            bulk: 2.0 * artificial_viscosity * sound_speed * h,
            diffusion: 2.0 * density_diffusion * h * sound_speed,
            softening: 0.01 * h * h,
            kernel,
            image: Image::of(domain),
        }
    }

    /// F_ij, the momentum pair term per unit neighbour mass, for a
    /// partner j whose velocity in the laminar term is `viscous_j` (its
    /// own for fluid, the mirrored one for a wall): dv_i/dt gains m_j F_ij
    /// from pressure, laminar and bulk viscosity, and for a fluid pair
    /// dv_j/dt gains m_i F_ji = −m_i F_ij (the terms are symmetric in i
    /// and j times ∇_i W_ij = −∇_j W_ji). With it the pair's kernel
    /// gradient ∇_i W_ij = (dW/dr)/r x_ij, which the continuity reuses,
    /// and Morris's factor (dW/dr)/r · r²/(r² + η²), which the diffusion
    /// takes. One division serves 1/r, 1/(r² + η²) and 1/(ρ_i + ρ_j); it
    /// divides by r² rather than r, so that it runs beside the square root
    /// instead of after it, which shortens a pair's longest chain of
    /// operations by a third. A term whose coefficient is zero is left
    /// out, not added as zero.
    ///
    /// The AVX2 sweeps (`lanes`) do this arithmetic, operation for
    /// operation, on four pairs at once; any change here is a change
    /// there.
    #[inline(always)]
    pub fn momentum_pair(
        &self,
        i: &Body<D>,
        j: &Body<D>,
        viscous_j: &[f64; D],
    ) -> ([f64; D], [f64; D], f64) {
        let s = self.image.separation(&i.position, &j.position);
        let mut r2 = s[0] * s[0];
        for s in s.iter().skip(1) {
            r2 += s * s;
        }
        let r = r2.sqrt();
        let sum = i.density + j.density;
        let soft = r2 + self.softening;
        let both = soft * sum;
        // 1/(r² (r² + η²)(ρ_i + ρ_j)), which need not wait for the root.
        let inverse = 1.0 / (r2 * both);
        let f = self.kernel.factor(r, inverse * both * r);
        // 1/((r² + η²)(ρ_i + ρ_j)).
        let inverse_both = inverse * r2;
        let shrunk = f * r2 * (inverse_both * sum);
        let mut scalar = -(i.pressure_term + j.pressure_term);
        if self.bulk != 0.0 {
            // Π_ij = −α c0 h (v_ij·x_ij)/(r² + η²) / ρ̄_ij for approaching
            // pairs.
            let mut approach = (i.velocity[0] - j.velocity[0]) * s[0];
            for (a, s) in s.iter().enumerate().skip(1) {
                approach += (i.velocity[a] - j.velocity[a]) * s;
            }
            let approach = if approach < 0.0 { approach } else { 0.0 };
            scalar += self.bulk * approach * inverse_both;
        }
        let pull = scalar * f;
        let mut force: [f64; D] = std::array::from_fn(|a| pull * s[a]);
        if self.viscosity != 0.0 {
            let laminar = 2.0 * self.viscosity * i.inverse_density * j.inverse_density * shrunk;
            for (a, force) in force.iter_mut().enumerate() {
                *force += laminar * (i.velocity[a] - viscous_j[a]);
            }
        }
        (force, std::array::from_fn(|a| f * s[a]), shrunk)
    }

    /// The continuity pair term v_ij·∇_i W_ij, the same for i and j, per
    /// unit neighbour mass, from the pair's kernel `gradient`.
    #[inline(always)]
    pub fn continuity_pair(&self, i: &Body<D>, j: &Body<D>, gradient: &[f64; D]) -> f64 {
        let mut dot = (i.velocity[0] - j.velocity[0]) * gradient[0];
        for (a, g) in gradient.iter().enumerate().skip(1) {
            dot += (i.velocity[a] - j.velocity[a]) * g;
        }
        dot
    }

    /// The density diffusion of a fluid pair with Morris's factor
    /// `shrunk`, for i and for j, per unit neighbour mass.
    #[inline(always)]
    pub fn diffusion_pair(&self, i: &Body<D>, j: &Body<D>, shrunk: f64) -> (f64, f64) {
        let laplacian = self.diffusion * shrunk;
        (
            (i.density * j.inverse_density - 1.0) * laplacian,
            (j.density * i.inverse_density - 1.0) * laplacian,
        )
    }
}

/// The sweeps over a Verlet list's pairs.
pub struct Sweep<'a, const D: usize> {
    /// By place: fluid, then walls.
    pub bodies: &'a [Body<D>],
    /// The walls' mirrored velocities, by wall place (place − fluid).
    pub mirrored: &'a [[f64; D]],
    pub list: &'a VerletList,
    pub terms: &'a Terms<D>,
    /// Whether to take the AVX2 lanes where the processor has them (the
    /// same numbers, bit for bit; the tests compare the two).
    pub lanes: bool,
}

impl<'a, const D: usize> Sweep<'a, D> {
    /// The sweeps of `bodies` and the walls' `mirrored` velocities over
    /// `list`, in the lanes where the processor has them.
    pub fn new(
        bodies: &'a [Body<D>],
        mirrored: &'a [[f64; D]],
        list: &'a VerletList,
        terms: &'a Terms<D>,
    ) -> Self {
        Self {
            bodies,
            mirrored,
            list,
            terms,
            lanes: true,
        }
    }

    /// dv/dt of every fluid place from pressure, laminar and bulk
    /// viscosity and the body force g into `out` [m/s²]; returns the
    /// largest |dv/dt|. For `density` it leaves each pair's kernel
    /// gradient, by slot, in `gradients`, and each chunk's density
    /// accumulator in `rates` opened with the diffusion, which does not
    /// depend on the velocities. `scratch` and `rates` keep the chunks'
    /// accumulators from call to call. A step runs the same on its own
    /// team (`momentum_in`).
    pub fn momentum(
        &self,
        body_force: [f64; D],
        gradients: &mut Vec<[f64; D]>,
        scratch: &mut Vec<Vec<[f64; D]>>,
        rates: &mut Vec<Vec<f64>>,
        out: &mut Vec<[f64; D]>,
    ) -> f64 {
        let list = self.list;
        gradients.resize(list.partners().len(), [0.0; D]);
        scratch.resize_with(list.chunks().len(), Vec::new);
        rates.resize_with(list.chunks().len(), Vec::new);
        out.resize(list.fluid(), [0.0; D]);
        let (gradients, scratch, rates, out) = (
            Shared::new(gradients),
            Shared::new(scratch),
            Shared::new(rates),
            Shared::new(out),
        );
        let largest = team::run(list.parallel(), |team| {
            self.momentum_in(team, body_force, &gradients, &scratch, &rates, &out)
        });
        largest.into_iter().fold(0.0, f64::max)
    }

    /// `momentum` on a running team: this thread's share of the chunks'
    /// terms, a wait for the team, then the sums of this thread's share of
    /// the places into `out`; returns the share's largest |dv/dt|.
    pub fn momentum_in(
        &self,
        team: &Team,
        body_force: [f64; D],
        gradients: &Shared<[f64; D]>,
        scratch: &Shared<Vec<[f64; D]>>,
        rates: &Shared<Vec<f64>>,
        out: &Shared<[f64; D]>,
    ) -> f64 {
        self.momentum_share(team, gradients, scratch, rates);
        team.wait();
        // SAFETY: past the barrier no thread writes the accumulators.
        let sums = unsafe { scratch.read(0..scratch.len()) };
        // The largest |dv/dt|² and its root: the root of the largest, as
        // the root is monotone, and one root instead of one a place.
        gather(team, self.list, sums, out, |a| {
            finish_acceleration(a, body_force)
        })
        .sqrt()
    }

    /// The momentum terms of this thread's share of the chunks, each into
    /// its accumulator in `scratch`, their diffusion into its accumulator
    /// in `rates`, and their pairs' kernel gradients into `gradients` (by
    /// slot): the first half of `momentum_in`.
    fn momentum_share(
        &self,
        team: &Team,
        gradients: &Shared<[f64; D]>,
        scratch: &Shared<Vec<[f64; D]>>,
        rates: &Shared<Vec<f64>>,
    ) {
        let chunks = self.list.chunks();
        let share = team.share(chunks.len());
        for (k, c) in share.clone().zip(&chunks[share]) {
            let slots = self.list.slots(c.owners.clone());
            // SAFETY: chunk k, its accumulators and its slots are this
            // thread's alone.
            let (acc, rate, gradients) = unsafe {
                (
                    &mut scratch.write(k..k + 1)[0],
                    &mut rates.write(k..k + 1)[0],
                    gradients.write(slots.clone()),
                )
            };
            let reach = c.end - c.owners.start;
            acc.clear();
            acc.resize(reach, [0.0; D]);
            rate.clear();
            rate.resize(reach, 0.0);
            let mut sums = ChunkSums {
                acc,
                rate,
                gradients,
                start: c.owners.start,
                base: slots.start,
            };
            if self.lanes && super::lanes::momentum(self, c, &mut sums) {
                continue;
            }
            self.momentum_chunk(c, &mut sums)
        }
    }

    /// One chunk's momentum terms and diffusion into its sums, pair by
    /// pair, in the order the lanes take them. An owner's fluid partners
    /// and then its wall partners go in whole fours, each partner into
    /// the lane of its place in its four (`Fours`), which total into the
    /// owner's sums. The one to three left of each run wait until four
    /// have gathered, from this owner or the next (`Leftovers`, one for
    /// fluid partners and one for walls), and go four at a time straight
    /// into the accumulators; fewer than four at the chunk's end go pair
    /// by pair. So the lanes take nearly every pair four at a time: a
    /// place has about twelve partners, and its few left over, taken
    /// alone, cost a fifth of the sweep.
    fn momentum_chunk(&self, c: &Chunk, sums: &mut ChunkSums<'_, D>) {
        let list = self.list;
        let mut left = [Leftovers::default(), Leftovers::default()];
        for i in c.owners.clone() {
            let (fluid, walls) = (list.fluid_slots(i), list.wall_slots(i));
            let (fluid_fours, wall_fours) = (whole_fours(&fluid), whole_fours(&walls));
            let mut fours = Fours::<D>::default();
            for (runs, fluid) in [(fluid_fours.clone(), true), (wall_fours.clone(), false)] {
                for (n, slot) in runs.enumerate() {
                    self.momentum_at(i, slot, &mut fours.0[n % 4], fluid, sums);
                }
            }
            let rest = [fluid_fours.end..fluid.end, wall_fours.end..walls.end];
            for ((rest, left), fluid) in rest.into_iter().zip(&mut left).zip([true, false]) {
                for slot in rest {
                    if let Some(pairs) = left.push(i, slot) {
                        for (i, slot) in pairs {
                            self.leftover_pair(i, slot, fluid, sums)
                        }
                    }
                }
            }
            sums.close(i, fours.total());
        }
        for (left, fluid) in left.iter().zip([true, false]) {
            for &(i, slot) in left.rest() {
                self.leftover_pair(i, slot, fluid, sums)
            }
        }
    }

    /// Owner i's pair at `slot`, past its whole fours: its terms straight
    /// into the accumulators of i and, for a fluid partner (`fluid`), of
    /// the partner, with the pair's kernel gradient. (Adding to i's
    /// accumulator through sums of its own that start at zero adds the
    /// same numbers: an accumulator starts at +0 and so is never −0.)
    #[inline(always)]
    pub fn leftover_pair(&self, i: usize, slot: usize, fluid: bool, sums: &mut ChunkSums<'_, D>) {
        let mut own = ([0.0; D], 0.0);
        self.momentum_at(i, slot, &mut own, fluid, sums);
        sums.close(i, own);
    }

    /// Fluid place i's momentum terms with its partner at `slot`: into
    /// i's own sums `own` (dv/dt, and dρ/dt from the diffusion), into the
    /// partner's accumulators in `sums` if it is fluid (`fluid`), and the
    /// pair's kernel gradient into the sums' gradients. The diffusion acts
    /// between fluid particles only: across a wall the extrapolated
    /// density carries the hydrostatic jump, which it must not smooth.
    #[inline(always)]
    fn momentum_at(
        &self,
        i: usize,
        slot: usize,
        own: &mut Own<D>,
        fluid: bool,
        sums: &mut ChunkSums<'_, D>,
    ) {
        let j = self.list.partners()[slot] as usize;
        let (bi, bj) = (&self.bodies[i], &self.bodies[j]);
        let viscous = if fluid {
            &bj.velocity
        } else {
            &self.mirrored[j - self.list.fluid()]
        };
        let (force, gradient, shrunk) = self.terms.momentum_pair(bi, bj, viscous);
        for (own, force) in own.0.iter_mut().zip(&force) {
            *own += bj.mass * force;
        }
        if fluid {
            let k = j - sums.start;
            for (into_j, force) in sums.acc[k].iter_mut().zip(&force) {
                *into_j -= bi.mass * force;
            }
            if self.terms.diffusion != 0.0 {
                let (to_i, to_j) = self.terms.diffusion_pair(bi, bj, shrunk);
                own.1 += bj.mass * to_i;
                sums.rate[k] += bi.mass * to_j;
            }
        }
        sums.gradients[slot - sums.base] = gradient;
    }

    /// dρ/dt of every fluid place into `out` [kg/(m³ s)]: the continuity,
    /// from the kernel gradients `momentum` left, added to the chunks'
    /// accumulators `rates` it opened with the diffusion; as `momentum`,
    /// on a team of its own (`density_in`).
    pub fn density(&self, gradients: &[[f64; D]], rates: &mut [Vec<f64>], out: &mut Vec<f64>) {
        let list = self.list;
        out.resize(list.fluid(), 0.0);
        let (rates, out) = (Shared::new(rates), Shared::new(out));
        team::run(list.parallel(), |team| {
            self.density_in(team, gradients, &rates, &out)
        });
    }

    /// `density` on a running team: this thread's share of the chunks'
    /// continuity, a wait for the team, then the sums of this thread's
    /// share of the places into `out`.
    pub fn density_in(
        &self,
        team: &Team,
        gradients: &[[f64; D]],
        rates: &Shared<Vec<f64>>,
        out: &Shared<f64>,
    ) {
        self.density_share(team, gradients, rates);
        team.wait();
        // SAFETY: past the barrier no thread writes the accumulators.
        let sums = unsafe { rates.read(0..rates.len()) };
        gather(team, self.list, sums, out, |_| 0.0);
    }

    /// The continuity of this thread's share of the chunks, each added to
    /// its accumulator in `rates`: the first half of `density_in`.
    fn density_share(&self, team: &Team, gradients: &[[f64; D]], rates: &Shared<Vec<f64>>) {
        let chunks = self.list.chunks();
        let share = team.share(chunks.len());
        for (k, c) in share.clone().zip(&chunks[share]) {
            // SAFETY: chunk k's accumulator is this thread's alone.
            let acc = unsafe { &mut rates.write(k..k + 1)[0] };
            let slots = self.list.slots(c.owners.clone());
            self.density_chunk(c, acc, &gradients[slots.clone()], slots.start)
        }
    }

    /// One chunk's continuity into its accumulator, pair by pair.
    fn density_chunk(&self, c: &Chunk, acc: &mut [f64], gradients: &[[f64; D]], base: usize) {
        let list = self.list;
        let start = c.owners.start;
        for i in c.owners.clone() {
            let bi = &self.bodies[i];
            let mut own = 0.0;
            for slot in list.fluid_slots(i) {
                let j = list.partners()[slot] as usize;
                let bj = &self.bodies[j];
                let continuity = self.terms.continuity_pair(bi, bj, &gradients[slot - base]);
                own += bj.mass * continuity;
                acc[j - start] += bi.mass * continuity;
            }
            for slot in list.wall_slots(i) {
                let bj = &self.bodies[list.partners()[slot] as usize];
                own += bj.mass * self.terms.continuity_pair(bi, bj, &gradients[slot - base]);
            }
            acc[i - start] += own;
        }
    }
}

/// What a chunk's momentum sweep writes: its accumulators of dv/dt and of
/// the diffusion's dρ/dt over the places from its first owner `start` to
/// the last its pairs reach, and its pairs' kernel gradients from slot
/// `base` on.
pub struct ChunkSums<'s, const D: usize> {
    pub acc: &'s mut [[f64; D]],
    pub rate: &'s mut [f64],
    pub gradients: &'s mut [[f64; D]],
    pub start: usize,
    pub base: usize,
}

impl<const D: usize> ChunkSums<'_, D> {
    /// Adds owner i's own sums, once its partners are done.
    #[inline(always)]
    pub fn close(&mut self, i: usize, own: Own<D>) {
        for a in 0..D {
            self.acc[i - self.start][a] += own.0[a];
        }
        self.rate[i - self.start] += own.1;
    }
}

/// An owner's own sums while its partners go: dv/dt, and dρ/dt from the
/// diffusion.
pub type Own<const D: usize> = ([f64; D], f64);

/// An owner's own sums over its whole fours of partners, by lane: the
/// partner at offset n of a run adds into lane n mod 4, as the AVX2 lanes
/// add it, and the lanes then total ((0 + 1) + (2 + 3)), as the lanes do.
pub struct Fours<const D: usize>(pub [Own<D>; 4]);

impl<const D: usize> Default for Fours<D> {
    fn default() -> Self {
        Self([([0.0; D], 0.0); 4])
    }
}

impl<const D: usize> Fours<D> {
    #[inline(always)]
    pub fn total(&self) -> Own<D> {
        let [a, b, c, d] = &self.0;
        (
            std::array::from_fn(|k| (a.0[k] + b.0[k]) + (c.0[k] + d.0[k])),
            (a.1 + b.1) + (c.1 + d.1),
        )
    }
}

/// Pairs (owner, slot) past their owners' whole fours of partners, held
/// until four have gathered (`Sweep::momentum_chunk`).
#[derive(Default)]
pub struct Leftovers {
    pairs: [(usize, usize); 4],
    len: usize,
}

impl Leftovers {
    /// Holds owner i's pair at `slot`; the four, and none held, once four
    /// have gathered.
    #[inline(always)]
    pub fn push(&mut self, i: usize, slot: usize) -> Option<[(usize, usize); 4]> {
        self.pairs[self.len] = (i, slot);
        self.len += 1;
        (self.len == 4).then(|| {
            self.len = 0;
            self.pairs
        })
    }

    pub fn rest(&self) -> &[(usize, usize)] {
        &self.pairs[..self.len]
    }
}

/// The slots of a run that fill whole fours, from its start.
pub fn whole_fours(slots: &std::ops::Range<usize>) -> std::ops::Range<usize> {
    slots.start..slots.start + slots.len() / 4 * 4
}

/// Completes a fluid place's dv/dt with the body force g; returns
/// |dv/dt|².
fn finish_acceleration<const D: usize>(a: &mut [f64; D], body_force: [f64; D]) -> f64 {
    for (c, g) in a.iter_mut().zip(body_force) {
        *c += g;
    }
    a.iter().map(|c| c * c).sum::<f64>()
}

/// Sums the chunks' accumulators `sums` (each over the places from its
/// first owner to the last fluid place its pairs reach) into `out`, one
/// value per fluid place, for the owners of this thread's share of the
/// chunks, chunk by chunk in order: the same sums whatever the team.
/// `finish` then completes each value in place; the largest number it
/// returns is returned.
fn gather<T: Copy + Sum>(
    team: &Team,
    list: &VerletList,
    sums: &[Vec<T>],
    out: &Shared<T>,
    finish: impl Fn(&mut T) -> f64,
) -> f64 {
    let chunks = list.chunks();
    let share = team.share(chunks.len());
    let mut largest: f64 = 0.0;
    for owner in &chunks[share] {
        let (start, stop) = (owner.owners.start, owner.owners.end);
        // SAFETY: the owners of this thread's chunks are its own.
        let piece = unsafe { out.write(owner.owners.clone()) };
        piece.fill(T::ZERO);
        for (c, acc) in chunks.iter().zip(sums) {
            for k in c.owners.start.max(start)..c.end.min(stop) {
                piece[k - start].add(&acc[k - c.owners.start]);
            }
        }
        largest = piece.iter_mut().map(&finish).fold(largest, f64::max);
    }
    largest
}

/// What an accumulator adds.
trait Sum {
    const ZERO: Self;
    fn add(&mut self, other: &Self);
}

impl Sum for f64 {
    const ZERO: Self = 0.0;
    #[inline(always)]
    fn add(&mut self, other: &Self) {
        *self += other;
    }
}

impl<const D: usize> Sum for [f64; D] {
    const ZERO: Self = [0.0; D];
    #[inline(always)]
    fn add(&mut self, other: &Self) {
        for a in 0..D {
            self[a] += other[a];
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sph::kernel::{Dimension, Kernel};
    use std::f64::consts::PI;

    /// Particles in the state's order, fluid first.
    #[derive(Clone)]
    struct Cloud {
        x: Vec<[f64; 3]>,
        velocity: Vec<[f64; 3]>,
        viscous: Vec<[f64; 3]>,
        mass: Vec<f64>,
        density: Vec<f64>,
        pressure: Vec<f64>,
        fluid: usize,
    }

    impl Cloud {
        /// Its bodies at their places in `list`, and the walls' mirrored
        /// velocities.
        fn bodies(&self, list: &VerletList) -> (Vec<Body<2>>, Vec<[f64; 2]>) {
            let bodies = list
                .order()
                .iter()
                .map(|&i| Body {
                    position: [self.x[i][0], self.x[i][1]],
                    velocity: [self.velocity[i][0], self.velocity[i][1]],
                    mass: self.mass[i],
                    density: self.density[i],
                    inverse_density: 1.0 / self.density[i],
                    pressure_term: self.pressure[i] / (self.density[i] * self.density[i]),
                })
                .collect();
            let mirrored = list.order()[self.fluid..]
                .iter()
                .map(|&i| [self.viscous[i][0], self.viscous[i][1]])
                .collect();
            (bodies, mirrored)
        }

        /// dv/dt and dρ/dt of the fluid in the state's order, by the
        /// sweeps over a Verlet list.
        fn swept(
            &self,
            domain: &Domain,
            h: f64,
            terms: &Terms<2>,
            lanes: bool,
        ) -> (Vec<[f64; 2]>, Vec<f64>) {
            let mut list = VerletList::new(Kernel::SUPPORT * h, 0.2 * h);
            list.refresh(&self.x[..self.fluid], &self.x[self.fluid..], domain);
            let (bodies, mirrored) = self.bodies(&list);
            let sweep = Sweep {
                bodies: &bodies,
                mirrored: &mirrored,
                list: &list,
                terms,
                lanes,
            };
            let (mut gradients, mut rates) = (Vec::new(), Vec::new());
            let (mut acc, mut rate) = (Vec::new(), Vec::new());
            sweep.momentum(
                [0.0; 2],
                &mut gradients,
                &mut Vec::new(),
                &mut rates,
                &mut acc,
            );
            sweep.density(&gradients, &mut rates, &mut rate);
            let mut by_index = (vec![[0.0; 2]; self.fluid], vec![0.0; self.fluid]);
            for (k, &i) in list.order()[..self.fluid].iter().enumerate() {
                by_index.0[i] = acc[k];
                by_index.1[i] = rate[k];
            }
            by_index
        }

        /// The same rates with every fluid particle summing the terms of
        /// all particles within the support, its own list in full.
        fn summed(&self, domain: &Domain, h: f64, terms: &Terms<2>) -> (Vec<[f64; 2]>, Vec<f64>) {
            let mut list = VerletList::new(Kernel::SUPPORT * h, 0.0);
            list.refresh(&self.x, &[], domain);
            let (bodies, _) = Cloud {
                fluid: self.x.len(),
                ..self.clone()
            }
            .bodies(&list);
            let mut place = vec![0; self.x.len()];
            for (k, &i) in list.order().iter().enumerate() {
                place[i] = k;
            }
            let support = Kernel::SUPPORT * h;
            (0..self.fluid)
                .map(|i| {
                    let bi = &bodies[place[i]];
                    let (mut acc, mut rate) = ([0.0; 2], 0.0);
                    for j in (0..self.x.len()).filter(|&j| j != i) {
                        let s = domain.separation(&self.x[i], &self.x[j]);
                        if (s[0] * s[0] + s[1] * s[1]).sqrt() >= support {
                            continue;
                        }
                        let bj = &bodies[place[j]];
                        let viscous = [self.viscous[j][0], self.viscous[j][1]];
                        let (force, gradient, shrunk) = terms.momentum_pair(bi, bj, &viscous);
                        for a in 0..2 {
                            acc[a] += bj.mass * force[a];
                        }
                        let diffusion = if j < self.fluid {
                            terms.diffusion_pair(bi, bj, shrunk).0
                        } else {
                            0.0
                        };
                        rate += bj.mass * (terms.continuity_pair(bi, bj, &gradient) + diffusion);
                    }
                    (acc, rate)
                })
                .unzip()
        }
    }

    /// A periodic square lattice of n × n particles of spacing Δ = L/n.
    fn lattice(n: usize, length: f64) -> (Vec<[f64; 3]>, Domain) {
        let x = crate::sph::lattice::cell_centres([0.0; 2], [n, n], length / n as f64);
        let domain = Domain {
            origin: [0.0; 3],
            lengths: [length, length, 1.0],
            periodic: [true, true, false],
        };
        (x, domain)
    }

    fn terms(h: f64, domain: &Domain, coefficients: [f64; 4]) -> Terms<2> {
        let [viscosity, alpha, delta, c0] = coefficients;
        let kernel = Kernel::CubicSpline.at(Dimension::Two, h);
        Terms::new(viscosity, alpha, delta, c0, h, kernel, domain)
    }

    /// Uniform pressure pushes nothing, a rigid translation compresses,
    /// shears and diffuses nothing, and pairwise forces conserve momentum:
    /// on a periodic lattice each is zero to rounding.
    #[test]
    fn uniform_states_are_at_rest() {
        let (x, domain) = lattice(16, 1.0);
        let h = 1.3 / 16.0;
        let n = x.len();
        let mut cloud = Cloud {
            velocity: vec![[0.3, -0.2, 0.0]; n],
            viscous: vec![[0.3, -0.2, 0.0]; n],
            mass: vec![1000.0 / (16.0 * 16.0); n],
            density: vec![1000.0; n],
            pressure: vec![1.0e4; n],
            fluid: n,
            x,
        };
        let terms = terms(h, &domain, [1e-3, 0.1, 0.1, 1.0]);
        let (acc, rate) = cloud.swept(&domain, h, &terms, true);
        assert!(rate.iter().all(|r| r.abs() < 1e-9), "{rate:?}");
        assert!(acc.iter().flatten().all(|c| c.abs() < 1e-9), "{acc:?}");
        // Σ_i m_i a_i = 0 for any pressures: pairwise antisymmetry.
        cloud.pressure = (0..n).map(|k| 1e4 * (1.0 + (k as f64).sin())).collect();
        let (acc, _) = cloud.swept(&domain, h, &terms, true);
        let total: [f64; 2] = std::array::from_fn(|a| {
            acc.iter()
                .zip(&cloud.mass)
                .map(|(acc, m)| m * acc[a])
                .sum::<f64>()
        });
        assert!(total.iter().all(|c| c.abs() < 1e-6), "{total:?}");
    }

    /// The sweeps over the half list give what each particle summing all
    /// of its neighbours gives: each pair once, added to both particles
    /// and gathered over the chunks, against the full sums, on a
    /// disordered lattice with varying pressure, density and velocity, all
    /// terms on, and the last rows standing in for walls (mirrored
    /// velocities, no rates of their own); equal to rounding (1e-12 of the
    /// largest rate).
    #[test]
    fn the_half_list_gives_the_full_sums() {
        let (cloud, domain, h) = disordered();
        let terms = terms(h, &domain, [1.0, 0.2, 0.1, 10.0]);
        let (acc, rate) = cloud.summed(&domain, h, &terms);
        let (half_acc, half_rate) = cloud.swept(&domain, h, &terms, true);
        let largest = acc.iter().flatten().fold(0.0f64, |m, a| m.max(a.abs()));
        for (a, b) in acc.iter().flatten().zip(half_acc.iter().flatten()) {
            assert!((a - b).abs() < 1e-12 * largest, "{a} against {b}");
        }
        let largest = rate.iter().fold(0.0f64, |m, r| m.max(r.abs()));
        for (a, b) in rate.iter().zip(&half_rate) {
            assert!((a - b).abs() < 1e-12 * largest, "{a} against {b}");
        }
    }

    /// The AVX lanes give the pair-by-pair sweep's numbers bit for bit, on
    /// the disordered cloud, whose places have from a few to a few tens of
    /// partners, so that full blocks of four and the pairs left over, fluid
    /// and wall partners, all come in; for each of the sixteen loops the
    /// lanes compile, one per set of terms: periodic images (which the
    /// lanes wrap by their own selects) or none, and each of the laminar
    /// and bulk viscosities and the diffusion on or off. A varying
    /// velocity makes the bulk term act wherever pairs approach. On a
    /// processor without the lanes' features both runs take the
    /// pair-by-pair path, and the test checks only that it is
    /// deterministic.
    #[test]
    fn the_lanes_give_the_pair_by_pair_numbers() {
        let (cloud, periodic, h) = disordered();
        let bounded = Domain {
            periodic: [false; 3],
            ..periodic
        };
        for domain in [periodic, bounded] {
            for on in 0..8 {
                let coefficient = |bit: usize, value: f64| if on & bit != 0 { value } else { 0.0 };
                let coefficients = [
                    coefficient(1, 1.0),
                    coefficient(2, 0.2),
                    coefficient(4, 0.1),
                    10.0,
                ];
                let terms = terms(h, &domain, coefficients);
                let bits = |lanes| {
                    let (acc, rate) = cloud.swept(&domain, h, &terms, lanes);
                    let acc = acc.into_iter().flatten().map(f64::to_bits);
                    acc.chain(rate.into_iter().map(f64::to_bits))
                        .collect::<Vec<_>>()
                };
                assert_eq!(
                    bits(true),
                    bits(false),
                    "coefficients {coefficients:?}, periodic {:?}",
                    domain.periodic
                );
            }
        }
    }

    /// The lanes take the sweeps wherever the processor has AVX2, and
    /// nowhere else: a check on the features they ask for that any other
    /// processor would fail (as it once failed every processor without
    /// AVX-512, which then went pair by pair at 0.8 times the speed).
    #[test]
    fn the_lanes_run_wherever_the_processor_has_avx2() {
        let (cloud, domain, h) = disordered();
        let mut list = VerletList::new(Kernel::SUPPORT * h, 0.2 * h);
        list.refresh(&cloud.x[..cloud.fluid], &cloud.x[cloud.fluid..], &domain);
        let (bodies, mirrored) = cloud.bodies(&list);
        let terms = terms(h, &domain, [1.0, 0.2, 0.1, 10.0]);
        let sweep = Sweep::new(&bodies, &mirrored, &list, &terms);
        let c = &list.chunks()[0];
        let (mut acc, mut rate) = (
            vec![[0.0; 2]; c.end - c.owners.start],
            vec![0.0; c.end - c.owners.start],
        );
        let slots = list.slots(c.owners.clone());
        let mut gradients = vec![[0.0; 2]; slots.len()];
        let mut sums = ChunkSums {
            acc: &mut acc,
            rate: &mut rate,
            gradients: &mut gradients,
            start: c.owners.start,
            base: slots.start,
        };
        let ran = super::super::lanes::momentum(&sweep, c, &mut sums);
        #[cfg(target_arch = "x86_64")]
        let expected = std::arch::is_x86_feature_detected!("avx2");
        #[cfg(not(target_arch = "x86_64"))]
        let expected = false;
        assert_eq!(ran, expected);
        assert!(
            !ran || acc.iter().flatten().any(|&a| a != 0.0),
            "the lanes summed nothing"
        );
    }

    /// The sweeps give the same numbers, bit for bit, on one thread and on
    /// two: on 100 × 100 particles (about 130,000 listed pairs, above the
    /// size a step keeps on one thread), the chunks' sums are gathered in
    /// chunk order whichever thread made them.
    #[test]
    fn the_sweeps_give_the_same_numbers_on_one_thread_and_on_two() {
        let (cloud, domain, h) = disordered_lattice(100);
        let mut list = VerletList::new(Kernel::SUPPORT * h, 0.2 * h);
        list.refresh(&cloud.x[..cloud.fluid], &cloud.x[cloud.fluid..], &domain);
        assert!(
            list.parallel(),
            "{} pairs stay on one thread",
            list.partners().len()
        );
        let terms = terms(h, &domain, [1.0, 0.2, 0.1, 10.0]);
        let bits = |threads| {
            let pool = rayon::ThreadPoolBuilder::new()
                .num_threads(threads)
                .build()
                .unwrap();
            let swept = || cloud.swept(&domain, h, &terms, true);
            let (acc, rate) = match threads {
                1 => pool.install(swept),
                _ => pool.install(|| team::until_a_team_forms(swept)),
            };
            let acc = acc.into_iter().flatten().map(f64::to_bits);
            acc.chain(rate.into_iter().map(f64::to_bits))
                .collect::<Vec<_>>()
        };
        assert_eq!(bits(1), bits(2));
    }

    /// A periodic 20 × 20 lattice disordered by a fifth of its spacing,
    /// with varying pressure, density, mass and velocity, its last 60
    /// particles standing in for walls (mirrored velocities, no rates of
    /// their own); and its domain and h.
    fn disordered() -> (Cloud, Domain, f64) {
        disordered_lattice(20)
    }

    /// The same on m × m particles, disordered by a fifth of a spacing,
    /// the last three rows walls, h = 1.3 spacings.
    fn disordered_lattice(m: usize) -> (Cloud, Domain, f64) {
        let (x0, domain) = lattice(m, 1.0);
        let spacing = 1.0 / m as f64;
        let x: Vec<[f64; 3]> = x0
            .iter()
            .enumerate()
            .map(|(k, p)| {
                let k = k as f64;
                [
                    p[0] + 0.2 * spacing * (1.3 * k).sin(),
                    p[1] + 0.2 * spacing * (0.7 * k).cos(),
                    0.0,
                ]
            })
            .map(|p| [p[0].rem_euclid(1.0), p[1].rem_euclid(1.0), 0.0])
            .collect();
        let n = x.len();
        let fluid = n - 3 * m;
        let h = 1.3 * spacing;
        let velocity: Vec<[f64; 3]> = (0..n)
            .map(|k| [(0.1 * k as f64).sin(), (0.17 * k as f64).cos(), 0.0])
            .collect();
        let cloud = Cloud {
            viscous: (0..n)
                .map(|k| {
                    if k < fluid {
                        velocity[k]
                    } else {
                        [-velocity[k][0], 0.3, 0.0]
                    }
                })
                .collect(),
            velocity,
            mass: (0..n)
                .map(|k| 2.5 * (1.0 + 0.1 * (k as f64).sin()))
                .collect(),
            density: (0..n)
                .map(|k| 1000.0 * (1.0 + 0.01 * (0.3 * k as f64).cos()))
                .collect(),
            pressure: (0..n)
                .map(|k| 1e3 * (1.0 + (0.2 * k as f64).sin()))
                .collect(),
            fluid,
            x,
        };
        (cloud, domain, h)
    }

    /// Morris's operator on the periodic shear wave v_x = sin(2π y/L)
    /// approaches ν ∇²v_x = −ν (2π/L)² sin(2π y/L): the largest error over
    /// the particles, relative to the amplitude, falls at second order in
    /// Δ at fixed h/Δ = 1.3 (Morris et al. 1997): 2.1 %, 0.54 %, 0.15 % on
    /// 16², 32², 64², pairwise orders 1.93 and 1.87 (asserted 2 ± 0.2 on
    /// the finest pair; an operator off by a factor, or a first-order
    /// one, fails it).
    #[test]
    fn the_viscous_operator_converges_to_the_laplacian_at_second_order() {
        let (length, nu, rho0) = (1.0, 1e-3, 1000.0);
        let mut errors = Vec::new();
        for n in [16, 32, 64] {
            let (x, domain) = lattice(n, length);
            let h = 1.3 * length / n as f64;
            let count = x.len();
            let k = 2.0 * PI / length;
            let velocity: Vec<[f64; 3]> = x.iter().map(|p| [(k * p[1]).sin(), 0.0, 0.0]).collect();
            let cloud = Cloud {
                viscous: velocity.clone(),
                velocity,
                mass: vec![rho0 * (length / n as f64).powi(2); count],
                density: vec![rho0; count],
                pressure: vec![0.0; count],
                fluid: count,
                x,
            };
            let terms = terms(h, &domain, [nu * rho0, 0.0, 0.0, 1.0]);
            let (acc, _) = cloud.swept(&domain, h, &terms, true);
            let amplitude = nu * k * k;
            let error = acc
                .iter()
                .zip(&cloud.x)
                .map(|(a, p)| (a[0] + amplitude * (k * p[1]).sin()).abs() / amplitude)
                .fold(0.0, f64::max);
            errors.push(error);
        }
        let order = (errors[1] / errors[2]).ln() / 2.0f64.ln();
        assert!(
            (order - 2.0).abs() < 0.2,
            "errors {errors:?}, order {order}"
        );
        assert!(errors[2] < 1e-2, "{errors:?}");
    }
}
