//! Case kinds that verify the SPH solver (`tavi_solver::sph`) against
//! analytic flows and experiment: channel flows from rest against their
//! series (Poiseuille, Couette), a hydrostatic column, the collapse of a
//! water column against Martin & Moyce (1952), and the Taylor–Green
//! vortex. What they share: the `[fluid]` table, the walls around their
//! lattices (`tavi_solver::sph::lattice`), marching to output times with
//! progress, and the particle snapshots they write for ParaView.

pub mod channel;
pub mod dam_break;
pub mod hydrostatic;
pub mod lammps;
pub mod taylor_green;

use crate::case::{Case, CaseError, CaseFile};
use crate::results::{Artifact, Effort};
use crate::units::Dimension;
use crate::verification::fields::Fields;
use serde::Deserialize;
use std::path::Path;
use std::time::Instant;
use tavi_solver::mesh::vtu::{VtuField, write_points_vtu, write_pvd};
use tavi_solver::sph::eos::Eos;
use tavi_solver::sph::kernel::{Dimension as Dim, Kernel};
use tavi_solver::sph::neighbours::Domain;
use tavi_solver::sph::walls::Walls;
use tavi_solver::sph::wcsph::{Evaluation, Fluid, SphError, State};
use toml::Spanned;

/// The `[fluid]` table: the fluid's law and the SPH discretisation.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FluidSpec {
    /// ρ0 and c0.
    pub density: Spanned<String>,
    pub sound_speed: Spanned<String>,
    /// μ, dynamic (default 0).
    pub viscosity: Option<Spanned<String>>,
    /// `"tait"` (default) or `"us-up"`.
    pub eos: Option<Spanned<String>>,
    /// Tait's γ (default 7).
    pub exponent: Option<Spanned<f64>>,
    /// The Hugoniot's s and Γ0 (default 0, the SPH TAVI paper's).
    pub slope: Option<Spanned<f64>>,
    pub gruneisen: Option<Spanned<f64>>,
    /// p_b (default 0).
    pub background_pressure: Option<Spanned<String>>,
    /// `"cubic-spline"` (default) or `"wendland-c2"`.
    pub kernel: Option<Spanned<String>>,
    /// h/Δ (default 1.3).
    pub smoothing_ratio: Option<Spanned<f64>>,
    /// Monaghan's α and the density diffusion's δ (default 0).
    pub artificial_viscosity: Option<Spanned<f64>>,
    pub density_diffusion: Option<Spanned<f64>>,
}

/// The `[fluid]` table, checked.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FluidParams {
    pub eos: Eos,
    pub viscosity: f64,
    pub artificial_viscosity: f64,
    pub density_diffusion: f64,
    pub kernel: Kernel,
    pub smoothing_ratio: f64,
}

impl FluidParams {
    pub fn density(&self) -> f64 {
        self.eos.reference_density()
    }

    pub fn sound_speed(&self) -> f64 {
        self.eos.sound_speed(self.density())
    }

    /// ν [m²/s].
    pub fn kinematic_viscosity(&self) -> f64 {
        self.viscosity / self.density()
    }

    /// The 2-D fluid at particle spacing `spacing`, with a free surface or
    /// without.
    pub fn fluid(
        &self,
        spacing: f64,
        domain: Domain,
        body_force: [f64; 3],
        free_surface: bool,
    ) -> Fluid {
        Fluid {
            eos: self.eos,
            viscosity: self.viscosity,
            artificial_viscosity: self.artificial_viscosity,
            density_diffusion: self.density_diffusion,
            free_surface,
            kernel: self.kernel,
            dimension: Dim::Two,
            smoothing_length: self.smoothing_ratio * spacing,
            domain,
            body_force,
        }
    }

    /// The fixed time step a run at `spacing` with speeds up to `speed`
    /// and accelerations up to `acceleration` keeps below every limit of
    /// `Fluid::time_step`; what the external code is given, so both take
    /// the same steps.
    pub fn time_step(&self, spacing: f64, speed: f64, acceleration: f64) -> f64 {
        let h = self.smoothing_ratio * spacing;
        let mut dt = 0.25 * h / (self.sound_speed() + speed);
        let nu = self.kinematic_viscosity();
        if nu > 0.0 {
            dt = dt.min(0.125 * h * h / nu);
        }
        if acceleration > 0.0 {
            dt = dt.min(0.25 * (h / acceleration).sqrt());
        }
        dt
    }
}

/// Reads the `[fluid]` table of an SPH case.
pub fn fluid_params(path: &Path, source: &str, file: &CaseFile) -> Result<FluidParams, CaseError> {
    let spec = file.fluid.as_ref().ok_or_else(|| {
        CaseError::new(
            path,
            source,
            None,
            format!(
                "fluid: a {} case needs a [fluid] table (density, sound_speed, viscosity, …)",
                file.kind.as_str()
            ),
        )
    })?;
    let f = Fields {
        path,
        source,
        table: "fluid",
    };
    let density = f.positive(&spec.density, "density", Dimension::DENSITY)?;
    let sound_speed = f.positive(&spec.sound_speed, "sound_speed", Dimension::VELOCITY)?;
    let background = match &spec.background_pressure {
        Some(p) => {
            let text = p.get_ref();
            match crate::units::parse_quantity(text, Dimension::PRESSURE) {
                Ok(v) if v.is_finite() => v,
                Ok(_) => {
                    return f.error(
                        Some(p.span()),
                        "background_pressure",
                        "expected a finite pressure".into(),
                    );
                }
                Err(e) => return f.error(Some(p.span()), "background_pressure", e.to_string()),
            }
        }
        None => 0.0,
    };
    let number = |s: &Option<Spanned<f64>>, field: &str, low: f64, high: f64, default: f64| {
        s.as_ref()
            .map_or(Ok(default), |s| f.number_in(s, field, low, high))
    };
    let eos = match spec.eos.as_ref().map(|s| (s.get_ref().as_str(), s.span())) {
        None | Some(("tait", _)) => Eos::Tait {
            density,
            sound_speed,
            exponent: number(&spec.exponent, "exponent", 1.0, 10.0, 7.0)?,
            background,
        },
        Some(("us-up", _)) => Eos::UsUp {
            density,
            sound_speed,
            slope: number(&spec.slope, "slope", 0.0, 3.0, 0.0)?,
            gruneisen: number(&spec.gruneisen, "gruneisen", 0.0, 3.0, 0.0)?,
            background,
        },
        Some((other, span)) => {
            return f.error(
                Some(span),
                "eos",
                format!("expected \"tait\" or \"us-up\", found {other:?}"),
            );
        }
    };
    let kernel = match spec
        .kernel
        .as_ref()
        .map(|s| (s.get_ref().as_str(), s.span()))
    {
        None | Some(("cubic-spline", _)) => Kernel::CubicSpline,
        Some(("wendland-c2", _)) => Kernel::WendlandC2,
        Some((other, span)) => {
            return f.error(
                Some(span),
                "kernel",
                format!("expected \"cubic-spline\" or \"wendland-c2\", found {other:?}"),
            );
        }
    };
    Ok(FluidParams {
        eos,
        viscosity: spec.viscosity.as_ref().map_or(Ok(0.0), |s| {
            f.non_negative(s, "viscosity", Dimension::VISCOSITY)
        })?,
        artificial_viscosity: number(
            &spec.artificial_viscosity,
            "artificial_viscosity",
            0.0,
            1.0,
            0.0,
        )?,
        density_diffusion: number(&spec.density_diffusion, "density_diffusion", 0.0, 1.0, 0.0)?,
        kernel,
        // The support 2h must hold the neighbours the operators need
        // (h ≥ Δ) without reaching past the wall layers (h ≤ 1.5Δ).
        smoothing_ratio: number(&spec.smoothing_ratio, "smoothing_ratio", 1.0, 1.5, 1.3)?,
    })
}

/// Layers of wall particles behind a wall: the support 2h ≤ 3Δ.
pub const WALL_LAYERS: usize = 3;

/// A fluid at rest at density `density`, mass ρ0 Δ² per particle.
pub fn fluid_state(
    position: Vec<[f64; 3]>,
    density: Vec<f64>,
    rho0: f64,
    spacing: f64,
    walls: Walls,
) -> State {
    let n = position.len();
    let mass = vec![rho0 * spacing * spacing; n];
    State::new(position, vec![[0.0; 3]; n], density, mass, walls)
}

/// Wall particles at `position`, moving at `velocity`, of mass ρ0 Δ².
pub fn walls(position: Vec<[f64; 3]>, velocity: [f64; 3], rho0: f64, spacing: f64) -> Walls {
    let n = position.len();
    Walls {
        velocity: vec![velocity; n],
        mass: vec![rho0 * spacing * spacing; n],
        position,
    }
}

/// The effort of a march.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Marched {
    pub steps: usize,
    pub wall_s: f64,
}

impl Marched {
    /// Fluid and wall particles advanced per second of wall time.
    pub fn throughput(&self, particles: usize) -> f64 {
        (particles * self.steps) as f64 / self.wall_s
    }

    /// The march as a level's effort: steps, and their wall time.
    pub fn effort(&self) -> Effort {
        Effort {
            linear_solver: "explicit (symplectic Euler)".into(),
            iterations: Some(self.steps),
            total_s: self.wall_s,
            solve_s: self.wall_s,
            ..Effort::default()
        }
    }
}

/// Integrates `state` to each of `times` (increasing, after its time) in
/// turn, the last step before each shortened to land on it, and calls
/// `at` with the state there and its evaluation; `progress` hears how far
/// it is, every tenth of the way.
pub fn march(
    fluid: &Fluid,
    state: &mut State,
    times: &[f64],
    progress: &dyn Fn(&str),
    mut at: impl FnMut(&State, &Evaluation),
) -> Result<Marched, SphError> {
    // One placement of the stepping thread for the whole march.
    tavi_solver::sph::team::pinned(|| {
        let start = Instant::now();
        let end = times.last().copied().unwrap_or(state.time);
        let mut steps = 0;
        let mut told = 0;
        for &t in times {
            while state.time < t * (1.0 - 1e-12) {
                steps += 1;
                fluid.step(steps, state, t - state.time)?;
                let tenth = (10.0 * state.time / end) as usize;
                if tenth > told {
                    told = tenth;
                    progress(&format!(
                        "t = {:.4e} s of {end:.4e} s, {steps} steps",
                        state.time
                    ));
                }
            }
            at(state, &fluid.evaluate(state));
        }
        Ok(Marched {
            steps,
            wall_s: start.elapsed().as_secs_f64(),
        })
    })
}

/// Runs `steps` steps of at most `dt` from `state`, for the side-by-side
/// bench; returns the wall time of the steps alone. The first neighbour
/// list is built before the clock starts, as LAMMPS builds its lists in
/// `setup`, outside the "Loop time" its side reports; the rebuilds during
/// the steps are timed on both sides.
pub fn bench_steps(
    fluid: &Fluid,
    state: &mut State,
    steps: usize,
    dt: f64,
) -> Result<f64, SphError> {
    fluid.refresh_neighbours(state);
    tavi_solver::sph::team::pinned(|| {
        let start = Instant::now();
        for k in 1..=steps {
            fluid.step(k, state, dt)?;
        }
        Ok(start.elapsed().as_secs_f64())
    })
}

/// One particle snapshot of a series.
pub struct Snapshot {
    pub time: f64,
    pub position: Vec<[f64; 3]>,
    pub velocity: Vec<[f64; 3]>,
    pub pressure: Vec<f64>,
    pub density: Vec<f64>,
    /// 0 fluid, 1 wall.
    pub wall: Vec<f64>,
    /// Each particle's number: the fluid's `State::id`, then the walls'
    /// indices after the fluid's count. The solver reorders the fluid as
    /// it goes; ParaView follows a particle by this field.
    pub id: Vec<f64>,
}

impl Snapshot {
    /// Fluid and wall particles of `state`, with `evaluation`'s pressures.
    pub fn of(state: &State, evaluation: &Evaluation) -> Self {
        let w = &state.walls;
        let chain = |f: &[f64], wall: Vec<f64>| f.iter().copied().chain(wall).collect::<Vec<_>>();
        Self {
            time: state.time,
            position: state.position.iter().chain(&w.position).copied().collect(),
            velocity: state.velocity.iter().chain(&w.velocity).copied().collect(),
            pressure: chain(
                &evaluation.pressure,
                evaluation.walls.iter().map(|s| s.pressure).collect(),
            ),
            density: chain(
                &state.density,
                evaluation.walls.iter().map(|s| s.density).collect(),
            ),
            wall: chain(&vec![0.0; state.position.len()], vec![1.0; w.len()]),
            id: (state.id.iter().copied())
                .chain(state.position.len()..state.position.len() + w.len())
                .map(|i| i as f64)
                .collect(),
        }
    }
}

/// Writes `snapshots` as `fields/<case>-<label>-<k>.vtu` and their
/// collection `fields/<case>-<label>.pvd` under the run folder; the
/// collection is the report's artifact. None when the case turns VTU
/// output off.
pub fn write_series(
    case: &Case,
    out_dir: &Path,
    label: &str,
    snapshots: &[Snapshot],
    description: &str,
) -> Result<Vec<Artifact>, String> {
    if !case.file.output.vtu.unwrap_or(true) || snapshots.is_empty() {
        return Ok(Vec::new());
    }
    let stem = format!("{}-{label}", crate::report::file_safe(&case.file.name));
    let dir = out_dir.join("fields");
    std::fs::create_dir_all(&dir).map_err(|e| format!("{}: {e}", dir.display()))?;
    let mut entries = Vec::new();
    for (k, s) in snapshots.iter().enumerate() {
        let name = format!("{stem}-{k:03}.vtu");
        let velocity: Vec<f64> = s.velocity.iter().flatten().copied().collect();
        write_points_vtu(
            &dir.join(&name),
            &s.position,
            &[
                VtuField {
                    name: "velocity",
                    components: 3,
                    values: &velocity,
                },
                VtuField {
                    name: "pressure",
                    components: 1,
                    values: &s.pressure,
                },
                VtuField {
                    name: "density",
                    components: 1,
                    values: &s.density,
                },
                VtuField {
                    name: "wall",
                    components: 1,
                    values: &s.wall,
                },
                VtuField {
                    name: "id",
                    components: 1,
                    values: &s.id,
                },
            ],
        )
        .map_err(|e| format!("writing fields/{name}: {e}"))?;
        entries.push((s.time, name));
    }
    let pvd = format!("fields/{stem}.pvd");
    write_pvd(&out_dir.join(&pvd), &entries).map_err(|e| format!("writing {pvd}: {e}"))?;
    Ok(vec![Artifact {
        kind: "pvd".into(),
        path: pvd,
        description: description.into(),
    }])
}
