//! Weakly compressible SPH (Monaghan 1994; Morris et al. 1997): fluid
//! particles carrying mass, density and velocity, the density from the
//! continuity equation, the pressure from an equation of state, and
//! accelerations from the pressure, Morris's laminar viscosity, Monaghan's
//! bulk viscosity and a body force, bounded by periodic axes and by wall
//! particles (`walls`), and advanced by the symplectic Euler scheme
//!   v^{n+1} = v^n + Δt a(x^n, v^n, ρ^n),  x^{n+1} = x^n + Δt v^{n+1},
//!   ρ^{n+1} = ρ^n + Δt (dρ/dt)(x^n, v^{n+1}),
//! with the time step limited by the CFL condition Δt ≤ 0.25 h/(c0 + |v|),
//! the viscous condition Δt ≤ 0.125 h²/ν and the force condition
//! Δt ≤ 0.25 √(h/|a|) (Morris et al. 1997, eqs. 17–19). Wall particles move
//! with their prescribed velocities. In d dimensions only the first d
//! components of positions and velocities enter; the code is the same for
//! d = 1, 2, 3, compiled once for each.
//!
//! A step sweeps the pairs twice (`operators`): for the accelerations at
//! the old velocities and for the density rates at the new ones. Both run
//! over a Verlet list in cell order on a copy of the particles in that
//! order (`Body`), which the step keeps with its other buffers in the
//! state's `workspace`, so that a step allocates none of its own. A step
//! of a few thousand pairs or more runs on a team of threads (`team`):
//! each thread checks the Verlet list, prepares, sweeps, kicks and moves
//! its own share of the particles, and waits for the others between those
//! loops.
//!
//! A step whose state is not finite, whose density leaves [ρ0/2, 2ρ0] (the
//! weakly compressible assumption broken: the time step or the sound speed
//! is wrong), or which carries a fluid particle out of the domain across a
//! non-periodic axis (through a wall) stops with an error naming the
//! particle and the step.

use super::eos::Eos;
use super::kernel::{Dimension, Kernel};
use super::neighbours::{Domain, VerletList, lattice_skin};
use super::operators::{Body, Sweep, Terms};
use super::team::{self, Shared, Team};
use super::walls::{FluidField, Sample, WallState, Walls};
use thiserror::Error;

/// The fluid and the setting it flows in.
#[derive(Clone, Debug, PartialEq)]
pub struct Fluid {
    /// The law, which also gives ρ0 and c0.
    pub eos: Eos,
    /// μ [Pa s].
    pub viscosity: f64,
    /// Monaghan's α and the density diffusion's δ (0: off).
    pub artificial_viscosity: f64,
    pub density_diffusion: f64,
    pub kernel: Kernel,
    pub dimension: Dimension,
    /// h [m].
    pub smoothing_length: f64,
    /// A liquid with a free surface holds no tension: pressures below the
    /// background p(ρ0) are cut to it, which keeps the surface's particles
    /// from the tensile instability (Swegle et al. 1995) that otherwise
    /// clumps and ejects them where the truncated kernel rarefies them.
    pub free_surface: bool,
    /// Periodic axes wrap; fluid leaving a non-periodic axis is lost.
    pub domain: Domain,
    /// g [m/s²].
    pub body_force: [f64; 3],
}

/// The particles' state: fluid, and the walls that bound it.
///
/// `step` keeps the fluid in the neighbour list's cell order: each time it
/// rebuilds the list it moves the fluid particles into that order, so
/// that the step's loops read and write them in memory order. `id`
/// follows them: the number of each fluid particle (its index when the
/// state was made, with `State::new`), which errors name. The fluid's
/// vectors, `id` among them, have one entry per fluid particle. Wall
/// particles keep their order.
#[derive(Clone, Debug, PartialEq)]
pub struct State {
    pub time: f64,
    pub position: Vec<[f64; 3]>,
    pub velocity: Vec<[f64; 3]>,
    pub density: Vec<f64>,
    pub mass: Vec<f64>,
    pub id: Vec<usize>,
    pub walls: Walls,
    /// The neighbour list carried from step to step (rebuilt by `step` as
    /// the particles move).
    pub neighbour_list: VerletList,
    /// The step's buffers, kept so that a step allocates nothing.
    pub workspace: Workspace,
}

impl State {
    /// Fluid particles at `position` with their velocities, densities and
    /// masses, numbered in that order, bounded by `walls`, at time 0.
    pub fn new(
        position: Vec<[f64; 3]>,
        velocity: Vec<[f64; 3]>,
        density: Vec<f64>,
        mass: Vec<f64>,
        walls: Walls,
    ) -> Self {
        Self {
            time: 0.0,
            id: (0..position.len()).collect(),
            position,
            velocity,
            density,
            mass,
            walls,
            neighbour_list: VerletList::default(),
            workspace: Workspace::default(),
        }
    }

    /// Puts the fluid in the order of the Verlet list just built, which
    /// numbers its places from then on as the state does.
    fn follow_list(&mut self) {
        let order = self.neighbour_list.renumber_fluid();
        self.reorder_fluid(&order);
    }

    /// Moves fluid particle `order[k]` to index k, for every k.
    fn reorder_fluid(&mut self, order: &[usize]) {
        fn by<T: Copy>(values: &mut Vec<T>, order: &[usize]) {
            *values = order.iter().map(|&i| values[i]).collect();
        }
        by(&mut self.position, order);
        by(&mut self.velocity, order);
        by(&mut self.density, order);
        by(&mut self.mass, order);
        by(&mut self.id, order);
    }
}

/// The fluid's rates at a state, with the pressures they came from.
#[derive(Clone, Debug, PartialEq)]
pub struct Evaluation {
    /// dv/dt of each fluid particle, body force included [m/s²].
    pub acceleration: Vec<[f64; 3]>,
    /// dρ/dt [kg/(m³ s)].
    pub density_rate: Vec<f64>,
    /// p of each fluid particle [Pa].
    pub pressure: Vec<f64>,
    /// What the fluid imposes on each wall particle.
    pub walls: Vec<WallState>,
}

/// A step's buffers, in the neighbour list's order, in the fluid's
/// dimension. A step writes every buffer before it reads it, so they carry
/// nothing from one step to the next but their memory: any two workspaces
/// are equal, and two states are equal when their particles are.
#[derive(Clone, Debug, Default)]
pub enum Workspace {
    #[default]
    Empty,
    One(Buffers<1>),
    Two(Buffers<2>),
    Three(Buffers<3>),
}

impl PartialEq for Workspace {
    fn eq(&self, _: &Self) -> bool {
        true
    }
}

/// What a step writes besides the state, by place in the neighbour list.
#[derive(Clone, Debug, Default)]
pub struct Buffers<const D: usize> {
    bodies: Vec<Body<D>>,
    /// The walls' mirrored velocities, by wall place.
    mirrored: Vec<[f64; D]>,
    /// p of each fluid place, and each wall place's state.
    pressure: Vec<f64>,
    walls: Vec<WallState>,
    acceleration: Vec<[f64; D]>,
    density_rate: Vec<f64>,
    /// Each pair's kernel gradient, by slot, from the momentum sweep to the
    /// density sweep.
    gradients: Vec<[f64; D]>,
    momentum_chunks: Vec<Vec<[f64; D]>>,
    density_chunks: Vec<Vec<f64>>,
    /// Each thread's fastest speed and largest |dv/dt|.
    maxima: Vec<[f64; 2]>,
    /// Whether a particle of each thread's share has moved half the skin.
    moved: Vec<bool>,
}

/// The buffers of one dimension, taken out of a workspace and put back.
trait InWorkspace: Sized + Default {
    fn take(workspace: &mut Workspace) -> Self;
    fn put(self, workspace: &mut Workspace);
}

macro_rules! in_workspace {
    ($d:literal, $variant:ident) => {
        impl InWorkspace for Buffers<$d> {
            fn take(workspace: &mut Workspace) -> Self {
                match std::mem::take(workspace) {
                    Workspace::$variant(buffers) => buffers,
                    _ => Self::default(),
                }
            }

            fn put(self, workspace: &mut Workspace) {
                *workspace = Workspace::$variant(self);
            }
        }
    };
}

in_workspace!(1, One);
in_workspace!(2, Two);
in_workspace!(3, Three);

/// The first D components of a vector, and back.
fn head<const D: usize>(v: &[f64; 3]) -> [f64; D] {
    std::array::from_fn(|a| v[a])
}

fn padded<const D: usize>(v: &[f64; D]) -> [f64; 3] {
    std::array::from_fn(|a| if a < D { v[a] } else { 0.0 })
}

#[derive(Debug, Error, Clone, PartialEq)]
pub enum SphError {
    #[error("step {step}: particle {particle} at ({:.4e}, {:.4e}, {:.4e}) m has a non-finite {what}", position[0], position[1], position[2])]
    NonFinite {
        step: usize,
        particle: usize,
        what: &'static str,
        position: [f64; 3],
    },
    #[error(
        "step {step}: particle {particle} reached density {density:.4e} kg/m³, outside [ρ0/2, 2ρ0]: the flow is no longer weakly compressible (time step or sound speed too small)"
    )]
    Density {
        step: usize,
        particle: usize,
        density: f64,
    },
    #[error(
        "step {step}: particle {particle} left the domain at ({:.4e}, {:.4e}, {:.4e}) m across axis {axis}: it passed through a wall (too few wall layers, or a time step too large)", position[0], position[1], position[2]
    )]
    Lost {
        step: usize,
        particle: usize,
        axis: usize,
        position: [f64; 3],
    },
}

impl Fluid {
    /// c0 [m/s].
    pub fn sound_speed(&self) -> f64 {
        self.eos.sound_speed(self.eos.reference_density())
    }

    /// The largest stable time step for the fastest particle's `speed` and
    /// the largest `acceleration` [s].
    fn stable_step(&self, speed: f64, acceleration: f64) -> f64 {
        let h = self.smoothing_length;
        let nu = self.viscosity / self.eos.reference_density();
        let mut dt = 0.25 * h / (self.sound_speed() + speed);
        if nu > 0.0 {
            dt = dt.min(0.125 * h * h / nu);
        }
        if acceleration > 0.0 {
            dt = dt.min(0.25 * (h / acceleration).sqrt());
        }
        dt
    }

    /// The skin of the Verlet list for the fluid of `state`: a tenth of
    /// the support, cut short of the next shell of the lattice the fluid
    /// starts on (`neighbours::lattice_skin`), whose spacing Δ is the
    /// root of the mean m/ρ. With h = 1.3Δ that is 0.084 of the support,
    /// which lists a sixth fewer pairs than a tenth and steps the SPH
    /// cases 8 to 12 % faster; LAMMPS takes it too and is as fast with it
    /// as with any skin tried (reference/lammps/README.md). Ours rebuilds
    /// the list every 25 steps or so in the dam break and not in the
    /// channels' 200 bench steps.
    pub fn verlet_skin(&self, state: &State) -> f64 {
        let support = Kernel::SUPPORT * self.smoothing_length;
        let (d, n) = (self.dimension as usize, state.mass.len());
        let volume = state
            .mass
            .iter()
            .zip(&state.density)
            .map(|(m, rho)| m / rho)
            .sum::<f64>()
            / n as f64;
        // No fluid, no lattice: NaN, which takes a tenth.
        lattice_skin(support, volume.powf(1.0 / d as f64), d)
    }

    fn terms<const D: usize>(&self) -> Terms<D> {
        Terms::new(
            self.viscosity,
            self.artificial_viscosity,
            self.density_diffusion,
            self.sound_speed(),
            self.smoothing_length,
            self.kernel.at(self.dimension, self.smoothing_length),
            &self.domain,
        )
    }

    /// This thread's share of the fluid places' bodies and pressures, from
    /// the particles `p`; returns the share's fastest speed.
    fn prepare_fluid<const D: usize>(
        &self,
        team: &Team,
        p: &Particles,
        list: &VerletList,
        b: &Parts<D>,
    ) -> f64 {
        let fluid = list.fluid();
        let floor = if self.free_surface {
            self.eos.pressure(self.eos.reference_density(), 0.0)
        } else {
            f64::NEG_INFINITY
        };
        let share = team.share(fluid);
        // SAFETY: no thread writes the particles in this phase; the
        // share's bodies and pressures are this thread's.
        let (position, velocity, density) = unsafe {
            (
                p.position.read(0..fluid),
                p.velocity.read(0..fluid),
                p.density.read(0..fluid),
            )
        };
        let (bodies, pressures) = unsafe {
            (
                b.bodies.write(share.clone()),
                b.pressure.write(share.clone()),
            )
        };
        let mut speed2: f64 = 0.0;
        for ((body, pressure), &i) in bodies.iter_mut().zip(pressures).zip(&list.order()[share]) {
            let density = density[i];
            *pressure = self.eos.pressure(density, 0.0).max(floor);
            let inverse_density = 1.0 / density;
            *body = Body {
                position: head(&position[i]),
                velocity: head(&velocity[i]),
                density,
                inverse_density,
                pressure_term: *pressure * inverse_density * inverse_density,
                mass: p.mass[i],
            };
            speed2 = speed2.max(body.velocity.iter().map(|c| c * c).sum::<f64>());
        }
        // The root of the largest |v|², which is the largest |v|.
        speed2.sqrt()
    }

    /// This thread's share of the wall places' bodies, states and
    /// mirrored velocities, from the fluid around them (`prepare_fluid`'s
    /// bodies and pressures, all written).
    fn prepare_walls<const D: usize>(
        &self,
        team: &Team,
        p: &Particles,
        list: &VerletList,
        terms: &Terms<D>,
        b: &Parts<D>,
    ) {
        let (fluid, places) = (list.fluid(), list.order().len());
        let field = FluidField {
            eos: &self.eos,
            kernel: terms.kernel,
            body_force: self.body_force,
        };
        let image = &terms.image;
        let share = team.share(places - fluid);
        let walls = fluid + share.start..fluid + share.end;
        // SAFETY: no thread writes the fluid's bodies and pressures or the
        // walls' positions in this phase; the share's wall places are this
        // thread's.
        let (fluid_bodies, pressure, wall_position) = unsafe {
            (
                b.bodies.read(0..fluid),
                b.pressure.read(0..fluid),
                p.wall_position.read(0..places - fluid),
            )
        };
        let (bodies, states, mirrored) = unsafe {
            (
                b.bodies.write(walls.clone()),
                b.walls.write(share.clone()),
                b.mirrored.write(share),
            )
        };
        for (((body, wall), mirrored), place) in
            bodies.iter_mut().zip(states).zip(mirrored).zip(walls)
        {
            let i = list.order()[place] - fluid;
            let (position, velocity) = (head(&wall_position[i]), head(&p.wall_velocity[i]));
            let samples = list.partners()[list.fluid_slots(place)].iter().map(|&f| {
                let f = f as usize;
                let other = &fluid_bodies[f];
                let separation = image.separation(&position, &other.position);
                let distance = separation.iter().map(|c| c * c).sum::<f64>().sqrt();
                Sample {
                    pressure: pressure[f],
                    density: other.density,
                    velocity: other.velocity,
                    separation,
                    distance,
                }
            });
            *wall = field.wall_state(velocity, samples);
            let inverse_density = 1.0 / wall.density;
            *body = Body {
                position,
                velocity,
                density: wall.density,
                inverse_density,
                pressure_term: wall.pressure * inverse_density * inverse_density,
                mass: p.wall_mass[i],
            };
            *mirrored = head(&wall.viscous_velocity);
        }
    }

    /// The sweep over the bodies (all written).
    ///
    /// # Safety
    /// No thread may write the bodies or the mirrored velocities while
    /// the sweep lives.
    unsafe fn sweep<'a, const D: usize>(
        list: &'a VerletList,
        terms: &'a Terms<D>,
        b: &'a Parts<D>,
    ) -> Sweep<'a, D> {
        // SAFETY: the caller keeps writers away.
        let (bodies, mirrored) = unsafe {
            (
                b.bodies.read(0..b.bodies.len()),
                b.mirrored.read(0..b.mirrored.len()),
            )
        };
        Sweep::new(bodies, mirrored, list, terms)
    }

    /// dv/dt of this thread's share of the fluid places, body force
    /// included, into the accelerations, leaving the pairs' kernel
    /// gradients and the diffusion for `density_rates`; returns the
    /// share's largest |dv/dt|. Waits for the team between the sweep and
    /// the sums.
    fn accelerations<const D: usize>(
        &self,
        team: &Team,
        list: &VerletList,
        terms: &Terms<D>,
        b: &Parts<D>,
    ) -> f64 {
        // SAFETY: nothing writes the bodies in this phase.
        let sweep = unsafe { Self::sweep(list, terms, b) };
        let g = head(&self.body_force);
        sweep.momentum_in(
            team,
            g,
            &b.gradients,
            &b.momentum_chunks,
            &b.density_chunks,
            &b.acceleration,
        )
    }

    /// dρ/dt of this thread's share of the fluid places into the density
    /// rates, at the bodies' velocities. Waits for the team between the
    /// sweep and the sums.
    fn density_rates<const D: usize>(
        &self,
        team: &Team,
        list: &VerletList,
        terms: &Terms<D>,
        b: &Parts<D>,
    ) {
        // SAFETY: nothing writes the bodies or the gradients in this phase.
        let (sweep, gradients) = unsafe {
            (
                Self::sweep(list, terms, b),
                b.gradients.read(0..b.gradients.len()),
            )
        };
        sweep.density_in(team, gradients, &b.density_chunks, &b.density_rate);
    }

    /// The accelerations and density rates at `state`, with the pressures
    /// they came from, in the state's order.
    pub fn evaluate(&self, state: &State) -> Evaluation {
        match self.dimension {
            Dimension::One => self.evaluate_in::<1>(state),
            Dimension::Two => self.evaluate_in::<2>(state),
            Dimension::Three => self.evaluate_in::<3>(state),
        }
    }

    fn evaluate_in<const D: usize>(&self, state: &State) -> Evaluation {
        let mut list = VerletList::new(Kernel::SUPPORT * self.smoothing_length, 0.0);
        list.refresh(&state.position, &state.walls.position, &self.domain);
        let mut b = Buffers::<D>::default();
        let terms = self.terms::<D>();
        let mut copy = state.clone();
        let p = Particles::of(&mut copy);
        let parts = b.parts(&list);
        team::run(list.parallel(), |team| {
            self.prepare_fluid(team, &p, &list, &parts);
            team.wait();
            self.prepare_walls(team, &p, &list, &terms, &parts);
            team.wait();
            self.accelerations(team, &list, &terms, &parts);
            team.wait();
            self.density_rates(team, &list, &terms, &parts);
        });
        let fluid = state.mass.len();
        let mut e = Evaluation {
            acceleration: vec![[0.0; 3]; fluid],
            density_rate: vec![0.0; fluid],
            pressure: vec![0.0; fluid],
            walls: vec![WallState::default(); state.walls.len()],
        };
        for (k, &i) in list.order().iter().enumerate() {
            if k < fluid {
                e.acceleration[i] = padded(&b.acceleration[k]);
                e.density_rate[i] = b.density_rate[k];
                e.pressure[i] = b.pressure[k];
            } else {
                e.walls[i - fluid] = b.walls[k - fluid];
            }
        }
        e
    }

    /// Whether a particle's state is sound: finite, its density within
    /// [ρ0/2, 2ρ0], and inside the domain across the bounded axes. The
    /// check a step makes of every particle; `broken` says what failed.
    #[inline(always)]
    fn sound(&self, x: &[f64; 3], v: &[f64; 3], rho: f64) -> bool {
        let (o, l) = (self.domain.origin, self.domain.lengths);
        v.iter().chain(x).all(|c| c.is_finite())
            && (0.5..=2.0).contains(&(rho / self.eos.reference_density()))
            && (0..3).all(|a| self.domain.periodic[a] || (o[a]..=o[a] + l[a]).contains(&x[a]))
    }

    /// What broke the particle numbered `particle` at step `step`, whose
    /// state `sound` failed: a state not finite, a density outside
    /// [ρ0/2, 2ρ0], or else a position out of the domain across a bounded
    /// axis.
    fn broken(
        &self,
        step: usize,
        particle: usize,
        x: &[f64; 3],
        v: &[f64; 3],
        rho: f64,
    ) -> SphError {
        debug_assert!(!self.sound(x, v, rho));
        let fail = |what| SphError::NonFinite {
            step,
            particle,
            what,
            position: *x,
        };
        let (o, l) = (self.domain.origin, self.domain.lengths);
        if !v.iter().all(|c| c.is_finite()) {
            fail("velocity")
        } else if !x.iter().all(|c| c.is_finite()) {
            fail("position")
        } else if !rho.is_finite() {
            fail("density")
        } else if !(0.5..=2.0).contains(&(rho / self.eos.reference_density())) {
            SphError::Density {
                step,
                particle,
                density: rho,
            }
        } else {
            let axis = (0..3)
                .find(|&a| !self.domain.periodic[a] && !(o[a]..=o[a] + l[a]).contains(&x[a]))
                .expect("a sound density and finite state, so a bounded axis it left");
            SphError::Lost {
                step,
                particle,
                axis,
                position: *x,
            }
        }
    }

    /// Wraps `x` into [o, o + L) along its periodic axes. A position
    /// inside stays as it is, bit for bit; one that a step carried past
    /// an end, by less than a period (the CFL bound), moves by one period.
    /// That costs comparisons where `rem_euclid`'s `fmod` cost a third of
    /// the channel's update; it remains for a position further out, or one
    /// that the period's rounding leaves a hair outside.
    fn wrap(&self, x: &mut [f64; 3]) {
        for (a, c) in x.iter_mut().enumerate() {
            let (o, l) = (self.domain.origin[a], self.domain.lengths[a]);
            if self.domain.periodic[a] && !(o..o + l).contains(c) {
                let mut y = if *c < o { *c + l } else { *c - l };
                if !(o..o + l).contains(&y) {
                    y = o + (*c - o).rem_euclid(l);
                    if y >= o + l {
                        y = o;
                    }
                }
                *c = y;
            }
        }
    }

    /// Brings the state's Verlet list up to date, as each step does first:
    /// rebuilt (and the fluid put in its cell order) once some particle has
    /// moved half the skin, or for a new support. Called before a run, it
    /// takes the first build out of the first step, as LAMMPS's `setup`
    /// builds its lists before its loop.
    pub fn refresh_neighbours(&self, state: &mut State) {
        self.fit_support(state);
        let (fluid, walls) = (&state.position, &state.walls.position);
        if state.neighbour_list.refresh(fluid, walls, &self.domain) {
            state.follow_list();
        }
    }

    /// A new, empty Verlet list if the state's is for another support.
    fn fit_support(&self, state: &mut State) {
        let support = Kernel::SUPPORT * self.smoothing_length;
        if state.neighbour_list.radius() != support {
            state.neighbour_list = VerletList::new(support, self.verlet_skin(state));
        }
    }

    /// Builds the state's Verlet list and puts the fluid in its order.
    fn rebuild(&self, state: &mut State) {
        let (fluid, walls) = (&state.position, &state.walls.position);
        state.neighbour_list.build(fluid, walls, &self.domain);
        state.follow_list();
    }

    /// Advances `state` by one step of at most `max_dt`; returns the step
    /// taken [s]. `step` numbers it in errors.
    pub fn step(&self, step: usize, state: &mut State, max_dt: f64) -> Result<f64, SphError> {
        match self.dimension {
            Dimension::One => self.step_in::<1>(step, state, max_dt),
            Dimension::Two => self.step_in::<2>(step, state, max_dt),
            Dimension::Three => self.step_in::<3>(step, state, max_dt),
        }
    }

    fn step_in<const D: usize>(
        &self,
        step: usize,
        state: &mut State,
        max_dt: f64,
    ) -> Result<f64, SphError>
    where
        Buffers<D>: InWorkspace,
    {
        let n = state.mass.len();
        assert!(
            [
                state.position.len(),
                state.velocity.len(),
                state.density.len(),
                state.id.len()
            ]
            .iter()
            .all(|&len| len == n),
            "an SPH state needs one position, velocity, density, mass and id per fluid particle"
        );
        // The list is checked by the step's team, which starts over on a
        // list rebuilt if some particle has moved half the skin; a list
        // just built needs no check.
        self.fit_support(state);
        let mut fresh = state
            .neighbour_list
            .stale(&state.position, &state.walls.position);
        if fresh {
            self.rebuild(state);
        }
        let mut b = Buffers::<D>::take(&mut state.workspace);
        let terms = self.terms::<D>();
        let outcome = loop {
            let list = &state.neighbour_list;
            let p = Particles::of_fields(
                &mut state.position,
                &mut state.velocity,
                &mut state.density,
                &state.mass,
                &state.id,
                &mut state.walls,
            );
            let parts = b.parts(list);
            let outcome = team::run(list.parallel(), |team| {
                // The check shares the bodies' barrier: past it, every
                // thread finds the same flags and drops the bodies it made
                // if one is up.
                self.check_moved(!fresh, team, &p, list, &parts);
                let speed = self.prepare_fluid(team, &p, list, &parts);
                team.wait();
                // SAFETY: past the barrier no thread writes the flags.
                if unsafe { parts.moved.read(0..team.threads()) }.contains(&true) {
                    return None;
                }
                self.prepare_walls(team, &p, list, &terms, &parts);
                team.wait();
                let acceleration = self.accelerations(team, list, &terms, &parts);
                // SAFETY: slot `index` is this thread's.
                unsafe {
                    parts.maxima.write(team.index()..team.index() + 1)[0] = [speed, acceleration]
                };
                team.wait();
                // Every thread finds the same step from the same maxima.
                // SAFETY: past the barrier no thread writes the maxima.
                let (speed, acceleration) = unsafe { parts.maxima.read(0..team.threads()) }
                    .iter()
                    .fold((0.0, 0.0), |(s, a): (f64, f64), m| {
                        (s.max(m[0]), a.max(m[1]))
                    });
                let dt = self.stable_step(speed, acceleration).min(max_dt);
                self.kick(team, list, &parts, dt);
                team.wait();
                // The density at the new velocities: continuity then pairs
                // with the momentum equation as position does, and the step
                // stays symplectic for the acoustic waves (explicit Euler
                // on (ρ, v) would amplify them by 1 + (c k Δt)²/2 each
                // step).
                self.density_rates(team, list, &terms, &parts);
                team.wait();
                Some((dt, self.update(team, &p, list, &parts, dt)))
            });
            if let Some(outcome) = outcome.into_iter().collect::<Option<Vec<_>>>() {
                break outcome;
            }
            self.rebuild(state);
            fresh = true;
        };
        Buffers::put(b, &mut state.workspace);
        let dt = outcome[0].0;
        if let Some((id, i)) = outcome.iter().filter_map(|o| o.1).min() {
            let (x, v, rho) = (&state.position[i], &state.velocity[i], state.density[i]);
            return Err(self.broken(step, id, x, v, rho));
        }
        state.time += dt;
        Ok(dt)
    }

    /// Whether some particle of this thread's share has moved half the
    /// list's skin since its build, into this thread's flag, if `check`
    /// (else no, for a list just built): past the next barrier every
    /// thread reads the same flags.
    fn check_moved<const D: usize>(
        &self,
        check: bool,
        team: &Team,
        p: &Particles,
        list: &VerletList,
        b: &Parts<D>,
    ) {
        // SAFETY: no thread writes the particles in this phase; slot
        // `index` is this thread's.
        let (fluid, walls) = unsafe {
            (
                p.position.read(0..p.position.len()),
                p.wall_position.read(0..p.wall_position.len()),
            )
        };
        let moved = check && list.moved(team, fluid, walls, &self.domain);
        unsafe { b.moved.write(team.index()..team.index() + 1)[0] = moved };
    }

    /// v += Δt a for this thread's share of the fluid bodies.
    fn kick<const D: usize>(&self, team: &Team, list: &VerletList, b: &Parts<D>, dt: f64) {
        let share = team.share(list.fluid());
        // SAFETY: the share's bodies are this thread's; no thread writes
        // the accelerations in this phase.
        let (bodies, acceleration) =
            unsafe { (b.bodies.write(share.clone()), b.acceleration.read(share)) };
        for (body, a) in bodies.iter_mut().zip(acceleration) {
            for (v, a) in body.velocity.iter_mut().zip(a) {
                *v += dt * a;
            }
        }
    }

    /// This thread's share of the particles advanced from the bodies'
    /// velocities and the density rates, and of the walls moved by
    /// theirs; of the particles that broke, the lowest number and its
    /// index.
    fn update<const D: usize>(
        &self,
        team: &Team,
        p: &Particles,
        list: &VerletList,
        b: &Parts<D>,
        dt: f64,
    ) -> Option<(usize, usize)> {
        let fluid = list.fluid();
        let share = team.share(fluid);
        // SAFETY: the share's particles are this thread's; no thread
        // writes the bodies or the rates in this phase.
        let (position, velocity, density) = unsafe {
            (
                p.position.write(share.clone()),
                p.velocity.write(share.clone()),
                p.density.write(share.clone()),
            )
        };
        let (bodies, rates) = unsafe { (b.bodies.read(0..fluid), b.density_rate.read(0..fluid)) };
        let mut broken: Option<(usize, usize)> = None;
        let places = &list.places()[share.clone()];
        for (i, (((x, v), rho), &k)) in position
            .iter_mut()
            .zip(velocity)
            .zip(density)
            .zip(places)
            .enumerate()
        {
            let i = share.start + i;
            *v = padded(&bodies[k].velocity);
            for a in 0..3 {
                x[a] += dt * v[a];
            }
            self.wrap(x);
            *rho += dt * rates[k];
            if !self.sound(x, v, *rho) {
                let this = (p.id[i], i);
                broken = Some(broken.map_or(this, |first| first.min(this)));
            }
        }
        let walls = team.share(p.wall_position.len());
        // SAFETY: the share's walls are this thread's.
        for (x, v) in unsafe { p.wall_position.write(walls.clone()) }
            .iter_mut()
            .zip(&p.wall_velocity[walls])
        {
            for a in 0..3 {
                x[a] += dt * v[a];
            }
            self.wrap(x);
        }
        broken
    }
}

/// The particles of a state, as a step's team shares them: the fluid's
/// positions, velocities and densities and the walls' positions, which
/// the step writes, and what it only reads.
struct Particles<'a> {
    position: Shared<'a, [f64; 3]>,
    velocity: Shared<'a, [f64; 3]>,
    density: Shared<'a, f64>,
    mass: &'a [f64],
    id: &'a [usize],
    wall_position: Shared<'a, [f64; 3]>,
    wall_velocity: &'a [[f64; 3]],
    wall_mass: &'a [f64],
}

impl<'a> Particles<'a> {
    fn of(state: &'a mut State) -> Self {
        Self::of_fields(
            &mut state.position,
            &mut state.velocity,
            &mut state.density,
            &state.mass,
            &state.id,
            &mut state.walls,
        )
    }

    fn of_fields(
        position: &'a mut [[f64; 3]],
        velocity: &'a mut [[f64; 3]],
        density: &'a mut [f64],
        mass: &'a [f64],
        id: &'a [usize],
        walls: &'a mut Walls,
    ) -> Self {
        Self {
            position: Shared::new(position),
            velocity: Shared::new(velocity),
            density: Shared::new(density),
            mass,
            id,
            wall_position: Shared::new(&mut walls.position),
            wall_velocity: &walls.velocity,
            wall_mass: &walls.mass,
        }
    }
}

/// A step's buffers as its team shares them.
struct Parts<'a, const D: usize> {
    bodies: Shared<'a, Body<D>>,
    mirrored: Shared<'a, [f64; D]>,
    pressure: Shared<'a, f64>,
    walls: Shared<'a, WallState>,
    acceleration: Shared<'a, [f64; D]>,
    density_rate: Shared<'a, f64>,
    gradients: Shared<'a, [f64; D]>,
    momentum_chunks: Shared<'a, Vec<[f64; D]>>,
    density_chunks: Shared<'a, Vec<f64>>,
    maxima: Shared<'a, [f64; 2]>,
    moved: Shared<'a, bool>,
}

impl<const D: usize> Buffers<D> {
    /// The buffers sized for `list`, shared.
    fn parts(&mut self, list: &VerletList) -> Parts<'_, D> {
        let (fluid, places) = (list.fluid(), list.order().len());
        self.bodies.resize(places, Body::default());
        self.mirrored.resize(places - fluid, [0.0; D]);
        self.pressure.resize(fluid, 0.0);
        self.walls.resize(places - fluid, WallState::default());
        self.acceleration.resize(fluid, [0.0; D]);
        self.density_rate.resize(fluid, 0.0);
        self.gradients.resize(list.partners().len(), [0.0; D]);
        self.momentum_chunks
            .resize_with(list.chunks().len(), Vec::new);
        self.density_chunks
            .resize_with(list.chunks().len(), Vec::new);
        self.maxima.resize(rayon::current_num_threads(), [0.0; 2]);
        self.moved.resize(rayon::current_num_threads(), false);
        Parts {
            bodies: Shared::new(&mut self.bodies),
            mirrored: Shared::new(&mut self.mirrored),
            pressure: Shared::new(&mut self.pressure),
            walls: Shared::new(&mut self.walls),
            acceleration: Shared::new(&mut self.acceleration),
            density_rate: Shared::new(&mut self.density_rate),
            gradients: Shared::new(&mut self.gradients),
            momentum_chunks: Shared::new(&mut self.momentum_chunks),
            density_chunks: Shared::new(&mut self.density_chunks),
            maxima: Shared::new(&mut self.maxima),
            moved: Shared::new(&mut self.moved),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f64::consts::PI;

    /// The kinetic-energy decay rate of a periodic shear wave
    /// v_x = U sin(k y) on a lattice of n particles per side in `dim`
    /// dimensions (h = 1.3Δ, Mach 0.1, over half an e-folding time), and
    /// the Navier–Stokes rate 2νk² (the nonlinear term vanishes for a
    /// parallel flow).
    fn shear_wave_decay(dim: Dimension, n: usize) -> (f64, f64, usize) {
        let (length, rho0, nu, u) = (1.0, 1000.0, 1e-2, 1e-2);
        let spacing = length / n as f64;
        let d = dim as usize;
        let c0 = 10.0 * u;
        let mut periodic = [false; 3];
        periodic[..d].fill(true);
        let fluid = Fluid {
            eos: Eos::Tait {
                density: rho0,
                sound_speed: c0,
                exponent: 7.0,
                background: 0.0,
            },
            viscosity: nu * rho0,
            artificial_viscosity: 0.0,
            density_diffusion: 0.0,
            free_surface: false,
            kernel: Kernel::CubicSpline,
            dimension: dim,
            smoothing_length: 1.3 * spacing,
            domain: Domain {
                origin: [0.0; 3],
                lengths: [length; 3],
                periodic,
            },
            body_force: [0.0; 3],
        };
        let k = 2.0 * PI / length;
        let count = n.pow(d as u32);
        let position: Vec<[f64; 3]> = (0..count)
            .map(|p| {
                let mut x = [0.0; 3];
                for (a, c) in x.iter_mut().enumerate().take(d) {
                    *c = ((p / n.pow(a as u32)) % n) as f64 * spacing + 0.5 * spacing;
                }
                x
            })
            .collect();
        let velocity = position
            .iter()
            .map(|x| [u * (k * x[1]).sin(), 0.0, 0.0])
            .collect();
        let mut state = State::new(
            position,
            velocity,
            vec![rho0; count],
            vec![rho0 * spacing.powi(d as i32); count],
            Walls::default(),
        );
        let energy = |s: &State| -> f64 {
            s.velocity
                .iter()
                .zip(&s.mass)
                .map(|(v, m)| 0.5 * m * (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]))
                .sum()
        };
        let e0 = energy(&state);
        let end = 0.5 / (nu * k * k);
        let mut step = 0;
        while state.time < end {
            step += 1;
            let left = end - state.time;
            fluid.step(step, &mut state, left).unwrap();
        }
        let rate = -(energy(&state) / e0).ln() / state.time;
        (rate, 2.0 * nu * k * k, step)
    }

    /// On 32² particles the SPH decay rate is 0.15 % below 2νk² (62
    /// steps). 1 % holds the viscous operator's error on this lattice
    /// (0.5 %, see `operators`) and fails a viscosity off by a factor or a
    /// first-order leak.
    #[test]
    fn a_periodic_shear_wave_decays_at_the_viscous_rate() {
        let (rate, exact, steps) = shear_wave_decay(Dimension::Two, 32);
        assert!(
            (rate / exact - 1.0).abs() < 0.01,
            "rate {rate}, exact {exact}, {steps} steps"
        );
    }

    /// The same code path in 3-D (kernel normalisation, neighbours across
    /// three periodic axes, the mass ρ0Δ³): on 16³ particles the rate is
    /// 1.9 % below 2νk² (12³: 2.3 %). That is the lattice error of Morris's
    /// operator at h = 1.3Δ in 3-D, which a finer lattice at the same h/Δ
    /// does not remove (in 2-D the same sums are exact to 1e-4, see
    /// `neighbours`). 3 % holds it; a 2-D normalisation (×1.4) or a
    /// missing third axis of neighbours fails it.
    #[test]
    fn the_shear_wave_decays_at_the_viscous_rate_in_three_dimensions() {
        let (rate, exact, steps) = shear_wave_decay(Dimension::Three, 16);
        assert!(
            (rate / exact - 1.0).abs() < 0.03,
            "rate {rate}, exact {exact}, {steps} steps"
        );
    }

    /// Water of ρ0 = 1000 kg/m³, c0 = 1 m/s and μ = 1e-3 Pa s in the unit
    /// square of the plane, periodic along `periodic`, smoothed over `h`,
    /// with no bulk viscosity, diffusion or body force.
    fn still_water(h: f64, periodic: [bool; 3]) -> Fluid {
        Fluid {
            eos: Eos::Tait {
                density: 1000.0,
                sound_speed: 1.0,
                exponent: 7.0,
                background: 0.0,
            },
            viscosity: 1e-3,
            artificial_viscosity: 0.0,
            density_diffusion: 0.0,
            free_surface: false,
            kernel: Kernel::CubicSpline,
            dimension: Dimension::Two,
            smoothing_length: h,
            domain: Domain {
                origin: [0.0; 3],
                lengths: [1.0, 1.0, 1.0],
                periodic,
            },
            body_force: [0.0; 3],
        }
    }

    /// The periodic wrap on the unit period along x, none along y: a
    /// position inside stays bit for bit; one a step carried past an end
    /// comes back by one period (to rounding); one several periods out
    /// comes back into [0, 1) too, as does one a hair below 0, whose
    /// one-period move rounds to 1 itself; y is left alone, and NaN stays
    /// NaN for the step's check to name.
    #[test]
    fn the_wrap_keeps_what_is_inside_and_brings_back_the_rest() {
        let fluid = still_water(0.1, [true, false, false]);
        let wrapped = |x: f64| {
            let mut p = [x, 1.5, 0.0];
            fluid.wrap(&mut p);
            assert_eq!(p[1], 1.5, "the bounded axis moved");
            p[0]
        };
        for inside in [0.0, 0.123_456_789, 1.0 - f64::EPSILON] {
            assert_eq!(wrapped(inside).to_bits(), inside.to_bits());
        }
        for (x, back) in [(1.01, 0.01), (-0.01, 0.99), (3.25, 0.25), (-2.75, 0.25)] {
            assert!((wrapped(x) - back).abs() < 1e-12, "{x} → {}", wrapped(x));
        }
        let hair = wrapped(-1e-20);
        assert!((0.0..1.0).contains(&hair), "{hair}");
        assert!(wrapped(f64::NAN).is_nan());
    }

    /// An n × n lattice of the unit square visited in a scrambled order
    /// (k → 5k mod n²), and its spacing.
    fn shuffled_lattice(n: usize) -> (Vec<[f64; 3]>, f64) {
        let spacing = 1.0 / n as f64;
        let lattice = crate::sph::lattice::cell_centres([0.0; 2], [n, n], spacing);
        let position = (0..n * n).map(|k| lattice[(5 * k) % (n * n)]).collect();
        (position, spacing)
    }

    /// A step moves the fluid into the neighbour list's cell order and
    /// each particle's numbers go with it: on a shuffled periodic lattice,
    /// one step of 1e-9 s later every particle, found by its `id`, has its
    /// own mass exactly and has moved from its own position by its
    /// velocity times the step (to 1e-6 of that; the lattice is at rest
    /// but for a uniform drift, so nothing accelerates it), and the order
    /// did change (else the test would say nothing).
    #[test]
    fn a_step_reorders_the_fluid_with_its_numbers() {
        let (position, spacing) = shuffled_lattice(12);
        let count = position.len();
        let mass: Vec<f64> = (0..count).map(|k| 1.0 + k as f64 * 1e-3).collect();
        let fluid = still_water(1.3 * spacing, [true, true, false]);
        let before = State::new(
            position,
            vec![[0.1, -0.2, 0.0]; count],
            vec![1000.0; count],
            mass,
            Walls::default(),
        );
        let mut state = before.clone();
        fluid.step(1, &mut state, 1e-9).unwrap();
        assert_ne!(state.id, before.id, "the step kept the order");
        let mut seen = vec![false; count];
        for (k, &id) in state.id.iter().enumerate() {
            seen[id] = true;
            assert_eq!(state.mass[k], before.mass[id]);
            for a in 0..2 {
                let moved = state.position[k][a] - before.position[id][a];
                let drift = 1e-9 * before.velocity[id][a];
                assert!(
                    (moved - drift).abs() < 1e-6 * drift.abs(),
                    "particle {id} moved {moved}"
                );
            }
        }
        assert!(seen.iter().all(|&s| s), "ids {:?}", state.id);
    }

    /// The same particles, bit for bit: numbers, in the same order, and
    /// their positions, velocities and densities.
    fn assert_same_particles(a: &State, b: &State) {
        assert_eq!(a.id, b.id);
        assert_eq!(a.position, b.position);
        assert_eq!(a.velocity, b.velocity);
        assert_eq!(a.density, b.density);
    }

    /// Refreshing the list before the first step does that step's build:
    /// the step then finds the list current (one build in all) and gives
    /// the same state, bit for bit, as a step that built the list itself.
    /// On a shuffled lattice the build also reorders the fluid, which the
    /// refresh must do as the step would.
    #[test]
    fn a_refresh_before_the_first_step_is_the_build_that_step_would_do() {
        let (position, spacing) = shuffled_lattice(12);
        let count = position.len();
        let fluid = still_water(1.3 * spacing, [true, true, false]);
        let velocity = (0..count)
            .map(|k| [1e-3 * (k % 7) as f64, -1e-3 * (k % 5) as f64, 0.0])
            .collect();
        let start = State::new(
            position,
            velocity,
            vec![1000.0; count],
            vec![1.0; count],
            Walls::default(),
        );
        let (mut built, mut refreshed) = (start.clone(), start);
        fluid.step(1, &mut built, 1e-3).unwrap();
        fluid.refresh_neighbours(&mut refreshed);
        assert_eq!(refreshed.neighbour_list.builds, 1);
        fluid.step(1, &mut refreshed, 1e-3).unwrap();
        assert_eq!(refreshed.neighbour_list.builds, 1, "the step rebuilt");
        assert_same_particles(&refreshed, &built);
    }

    /// A particle moved more than half the skin since the list's build
    /// makes the step's team find it, rebuild the list and start over: on
    /// a team of two over 576 particles, the step builds once more and
    /// gives, bit for bit, the step after an explicit refresh; a particle
    /// moved less leaves the list as it was.
    #[test]
    fn the_step_rebuilds_the_list_a_particle_has_moved_half_the_skin_from() {
        let (position, spacing) = shuffled_lattice(24);
        let count = position.len();
        let fluid = still_water(1.3 * spacing, [true, true, false]);
        let mut start = State::new(
            position,
            vec![[0.0; 3]; count],
            vec![1000.0; count],
            vec![1.0; count],
            Walls::default(),
        );
        fluid.refresh_neighbours(&mut start);
        assert!(start.neighbour_list.parallel(), "the step runs on a team");
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(2)
            .build()
            .unwrap();
        let step = |state: &State| {
            pool.install(|| {
                team::until_a_team_forms(|| {
                    let mut stepped = state.clone();
                    fluid.step(1, &mut stepped, 1e-6).unwrap();
                    stepped
                })
            })
        };
        let half = 0.5 * start.neighbour_list.skin();
        for (moved, builds) in [(0.9 * half, 1), (1.1 * half, 2)] {
            let mut shifted = start.clone();
            // The last particle, in the second thread's share.
            shifted.position[count - 1][0] += moved;
            let stepped = step(&shifted);
            assert_eq!(stepped.neighbour_list.builds, builds, "moved {moved:e}");
            let mut refreshed = shifted.clone();
            fluid.refresh_neighbours(&mut refreshed);
            let after = step(&refreshed);
            assert_eq!(after.neighbour_list.builds, builds);
            assert_same_particles(&stepped, &after);
        }
    }

    /// Water on a floor of three layers of wall particles under gravity,
    /// periodic sideways, with every term on (laminar and bulk viscosity,
    /// density diffusion): 24 × 16 fluid particles, a shuffled start and a
    /// swirl, so that the list is built in the first step and the fluid
    /// moves. Returns the fluid and the state.
    fn swirling_pool() -> (Fluid, State) {
        let (n, rows) = (24, 16);
        let spacing = 1.0 / n as f64;
        let lattice = crate::sph::lattice::cell_centres([0.0; 2], [n, rows], spacing);
        let count = lattice.len();
        let position: Vec<[f64; 3]> = (0..count).map(|k| lattice[(5 * k) % count]).collect();
        let velocity = position
            .iter()
            .map(|x| {
                let (a, b) = (2.0 * PI * x[0], PI * x[1] / (rows as f64 * spacing));
                [0.05 * a.sin() * b.cos(), -0.05 * a.cos() * b.sin(), 0.0]
            })
            .collect();
        let floor = crate::sph::lattice::cell_centres([0.0, -3.0 * spacing], [n, 3], spacing);
        let mass = 1000.0 * spacing * spacing;
        let walls = Walls {
            velocity: vec![[0.0; 3]; floor.len()],
            mass: vec![mass; floor.len()],
            position: floor,
        };
        let mut fluid = still_water(1.3 * spacing, [true, false, false]);
        fluid.eos = Eos::Tait {
            density: 1000.0,
            sound_speed: 10.0,
            exponent: 7.0,
            background: 0.0,
        };
        fluid.artificial_viscosity = 0.1;
        fluid.density_diffusion = 0.1;
        fluid.body_force = [0.0, -9.81, 0.0];
        fluid.domain = Domain {
            origin: [0.0, -0.2, -0.5],
            lengths: [1.0, 1.4, 1.0],
            periodic: [true, false, false],
        };
        let state = State::new(
            position,
            velocity,
            vec![1000.0; count],
            vec![mass; count],
            walls,
        );
        (fluid, state)
    }

    /// Ten steps on a team of two give the particles of ten steps on one
    /// thread, bit for bit: the shares and the order of every sum are the
    /// team's, not the thread count's, and no thread reads what another
    /// has not yet written.
    #[test]
    fn steps_on_a_team_of_two_are_those_of_one_thread() {
        let (fluid, start) = swirling_pool();
        let run = |threads: usize| {
            let pool = rayon::ThreadPoolBuilder::new()
                .num_threads(threads)
                .build()
                .unwrap();
            pool.install(|| {
                let steps = || {
                    let mut state = start.clone();
                    for k in 1..=10 {
                        fluid.step(k, &mut state, 1.0).unwrap();
                    }
                    state
                };
                if threads == 1 {
                    steps()
                } else {
                    team::until_a_team_forms(steps)
                }
            })
        };
        let (alone, team) = (run(1), run(2));
        assert!(team.neighbour_list.parallel(), "the steps ran on a team");
        assert_ne!(alone.velocity, start.velocity, "nothing moved");
        assert_same_particles(&alone, &team);
    }

    /// Where the largest |dv/dt| limits the step more than the speed does
    /// (gravity of 10⁵ m/s², Δt = 0.25 √(h/|a|)), the step kicks every
    /// particle with that shorter step: v + Δt a, with a as `evaluate`
    /// gives it (whose list, without a skin, sums in another order: to
    /// 1e-9 of the kick g Δt; a kick with the speed's step would be off by
    /// five times the kick).
    #[test]
    fn a_step_the_acceleration_limits_kicks_with_that_step() {
        let (mut fluid, mut state) = swirling_pool();
        let g = 1e5;
        fluid.body_force = [0.0, -g, 0.0];
        fluid.refresh_neighbours(&mut state);
        let evaluation = fluid.evaluate(&state);
        let before = state.clone();
        let dt = fluid.step(1, &mut state, 1.0).unwrap();
        let cfl = 0.25 * fluid.smoothing_length / (fluid.sound_speed() + 0.1);
        assert!(dt < 0.2 * cfl, "Δt = {dt:e}, the speed's limit {cfl:e}");
        assert_eq!(state.id, before.id, "the list was current");
        for (k, v) in state.velocity.iter().enumerate() {
            for (a, v) in v.iter().enumerate().take(2) {
                let kicked = before.velocity[k][a] + dt * evaluation.acceleration[k][a];
                assert!(
                    (v - kicked).abs() <= 1e-9 * g * dt,
                    "particle {k}, axis {a}: {v} against {kicked}"
                );
            }
        }
    }

    /// A non-finite velocity, a density far from ρ0, or a particle leaving
    /// the domain stops the step with an error naming the particle, the
    /// quantity and the step.
    #[test]
    fn broken_states_are_reported_with_their_particle_and_step() {
        let fluid = still_water(0.13, [true, false, false]);
        // Particle 1 lies beyond the others' support (2h = 0.26 m); the
        // first step sorts the three by cell, 1 first, so that the errors
        // name the particles by number, not by their index in the state.
        let state = State::new(
            vec![[0.45, 0.5, 0.0], [0.1, 0.1, 0.0], [0.5, 0.6, 0.0]],
            vec![[0.0; 3]; 3],
            vec![1000.0; 3],
            vec![10.0; 3],
            Walls::default(),
        );
        let mut nan = state.clone();
        nan.velocity[1][0] = f64::NAN;
        let error = fluid.step(7, &mut nan, 1.0).unwrap_err();
        assert!(
            matches!(
                error,
                SphError::NonFinite {
                    step: 7,
                    particle: 1,
                    what: "velocity",
                    ..
                }
            ),
            "{error}"
        );
        let mut thin = state.clone();
        thin.density[2] = 400.0;
        let error = fluid.step(3, &mut thin, 1e-6).unwrap_err();
        assert!(
            matches!(
                error,
                SphError::Density {
                    step: 3,
                    particle: 2,
                    ..
                }
            ),
            "{error}"
        );
        assert!(error.to_string().contains("weakly compressible"));
        // Leaving the domain across its bounded axis in the plane,
        // y ∈ [0, 1] m: 3.2e-4 s at 100 m/s carries it 3 cm below.
        let mut escaping = state;
        escaping.position[1][1] = 1e-3;
        escaping.velocity[1][1] = -100.0;
        let error = fluid.step(9, &mut escaping, 1e-3).unwrap_err();
        assert!(
            matches!(
                error,
                SphError::Lost {
                    step: 9,
                    particle: 1,
                    axis: 1,
                    ..
                }
            ),
            "{error}"
        );
        assert!(error.to_string().contains("passed through a wall"));
    }
}
