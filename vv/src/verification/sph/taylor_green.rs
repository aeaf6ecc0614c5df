//! The `sph-taylor-green` case kind: the decaying Taylor–Green vortex
//! (Taylor & Green 1937, Proc. R. Soc. A 158:499) in a periodic square of
//! side L, k = 2π/L,
//!   u = U e^{−2νk²t} sin(kx) cos(ky),  v = −U e^{−2νk²t} cos(kx) sin(ky),
//!   p = p_b + ρ0 U² e^{−4νk²t} (cos 2kx + cos 2ky)/4,
//! an exact solution of the incompressible Navier–Stokes equations: the
//! field is divergence free, its convective acceleration is a gradient
//! that the pressure balances, and what is left, ν∇²u = −2νk²u, decays
//! each mode at 2νk². The kinetic energy decays as
//!   E(t) = E(0) e^{−4νk²t},
//! a test of the laminar viscosity far from walls with the pressure
//! gradient and the continuity equation at work (the parallel shear wave
//! of `wcsph`'s tests keeps its pressure uniform).
//!
//! Each level puts N × N particles of spacing Δ = L/N on a square lattice
//! in the doubly periodic cell, without walls, at the field at t = 0, each
//! at the density the equation of state gives its pressure, ρ_i = ρ(p_i),
//! so the run starts on the incompressible solution rather than relaxing
//! to it through sound waves; each particle's mass is ρ_i Δ², so its
//! volume m_i/ρ_i is its lattice cell. The measure of a level is the decay
//! rate of E = Σ ½ m_i |v_i|², fitted by least squares to ln E(t) at t = 0
//! and 50 samples to the end, against 4νk². Besides: the RMS over the
//! particles of |v_i − v(x_i, t)| at the end, relative to U e^{−2νk²t},
//! which sees the field's shape and not only its energy; and the lowest
//! pressure over the run.
//!
//! The pressure falls ρ0U²/2 below p_b at the vortex centres, so p_b
//! must exceed ρ0U²/2: a negative pressure pulls particles together
//! (the tensile instability; Swegle, Hicks & Attaway 1995, J. Comput.
//! Phys. 116:123). A larger p_b costs accuracy: on the regular lattice
//! it exerts no force, but the particles follow the flow (there is no
//! particle shifting), and on a strained lattice the symmetric pressure
//! gradient of a constant is not zero, an error that does not vanish as
//! Δ → 0 at fixed h/Δ (Quinlan, Basa & Lastiwka 2006, Int. J. Numer.
//! Meth. Eng. 66:2064). In the case's setting (Re = 10, c0 = 10U,
//! h = 1.3Δ, to 0.32 of the decay time 1/(4νk²)) the fitted rate rises
//! by 0.30 % per ρ0U² of p_b, the same on N = 16, 32 and 64 (measured
//! from p_b = 600 Pa to 2000 Pa, ρ0U² = 1000 Pa), and, extrapolated to
//! p_b = 0, falls short by about 0.1 %, which does not shrink with Δ
//! either. With p_b = 1.2 ρ0U²/2 the two nearly cancel, and over
//! N = 16, 32, 64 the error, 3.8 %, 0.92 %, 0.18 %, falls at second
//! order (the Morris operator's and the kernel's; Morris, Fox & Zhu
//! 1997), pairwise 2.05 and 2.35; at N = 128 it is 0.12 % (pairwise
//! 0.6): there the Δ-independent part, about 0.1 % of the rate, is what
//! is left. Run longer, the flow strains the lattice further and that
//! part grows: to 0.79 of the decay time the error is 4.1 %, 1.1 %,
//! 0.56 %, pairwise 1.9 and 1.0. The velocity error does not fall with
//! Δ at all, 0.4–0.6 % on every level at Mach 0.1; it falls with the
//! Mach number instead (0.11 % at c0 = 40U): it is the sound the weakly
//! compressible flow carries.

use super::{FluidParams, Marched, Snapshot, fluid_params, march, write_series};
use crate::case::{Case, CaseError, CaseFile};
use crate::compare::Measured;
use crate::results::{Level, Plot, PlotSeries, SeriesStyle, Study};
use crate::run::Outcome;
use crate::units::Dimension;
use crate::verification::fields::{measured, own_table, record_level_order};
use serde::Deserialize;
use std::collections::BTreeMap;
use std::f64::consts::PI;
use std::path::Path;
use tavi_solver::sph::lattice::cell_centres;
use tavi_solver::sph::neighbours::Domain;
use tavi_solver::sph::walls::Walls;
use tavi_solver::sph::wcsph::{Evaluation, Fluid, State};
use toml::Spanned;

/// The `[taylor_green]` table.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TaylorGreenSpec {
    /// L, the side of the periodic square: one period of the vortex array.
    pub side: Spanned<String>,
    /// U, the velocity amplitude at t = 0.
    pub velocity: Spanned<String>,
    /// N, particles along a side, coarse to fine.
    pub resolutions: Spanned<Vec<usize>>,
    /// Where the run ends.
    pub end_time: Spanned<String>,
}

#[derive(Clone, Debug, PartialEq)]
pub struct Setup {
    pub fluid: FluidParams,
    pub side: f64,
    pub velocity: f64,
    pub resolutions: Vec<usize>,
    pub end: f64,
}

pub fn setup(path: &Path, source: &str, file: &CaseFile) -> Result<Setup, CaseError> {
    let (spec, f) = own_table(
        path,
        source,
        file,
        "taylor_green",
        file.taylor_green.as_ref(),
        "side, velocity, resolutions, end_time",
    )?;
    let fluid = fluid_params(path, source, file)?;
    let side = f.positive(&spec.side, "side", Dimension::LENGTH)?;
    let velocity = f.positive(&spec.velocity, "velocity", Dimension::VELOCITY)?;
    let resolutions = f.resolutions(&spec.resolutions, 3, (8, 256), "along a side")?;
    let end = f.positive(&spec.end_time, "end_time", Dimension::TIME)?;
    if fluid.viscosity <= 0.0 {
        return Err(CaseError::new(
            path,
            source,
            None,
            "fluid.viscosity: the Taylor–Green vortex decays by viscosity alone; it needs a viscosity above zero",
        ));
    }
    let rho0 = fluid.density();
    let lowest = fluid.eos.pressure(rho0, 0.0) - 0.5 * rho0 * velocity * velocity;
    if lowest <= 0.0 {
        return Err(CaseError::new(
            path,
            source,
            None,
            format!(
                "fluid.background_pressure: the vortex's pressure falls ρ0U²/2 = {:.4e} Pa below it at the vortex centres; \
                 raise it above that so no pressure is negative (a negative pressure clumps the particles: the tensile instability)",
                0.5 * rho0 * velocity * velocity
            ),
        ));
    }
    Ok(Setup {
        fluid,
        side,
        velocity,
        resolutions,
        end,
    })
}

impl Setup {
    /// k = 2π/L [1/m].
    pub fn wavenumber(&self) -> f64 {
        2.0 * PI / self.side
    }

    /// 4νk² [1/s], the kinetic energy's decay rate.
    pub fn decay_rate(&self) -> f64 {
        4.0 * self.fluid.kinematic_viscosity() * self.wavenumber().powi(2)
    }

    /// The velocity at `x` and time `t` [m/s].
    pub fn velocity_at(&self, x: [f64; 3], t: f64) -> [f64; 3] {
        let (k, nu) = (self.wavenumber(), self.fluid.kinematic_viscosity());
        let u = self.velocity * (-2.0 * nu * k * k * t).exp();
        [
            u * (k * x[0]).sin() * (k * x[1]).cos(),
            -u * (k * x[0]).cos() * (k * x[1]).sin(),
            0.0,
        ]
    }

    /// The pressure at `x` and time `t` [Pa]: p_b, the law's pressure at
    /// ρ0, plus ρ0U²e^{−4νk²t}(cos 2kx + cos 2ky)/4.
    pub fn pressure_at(&self, x: [f64; 3], t: f64) -> f64 {
        let (k, u, rho0) = (self.wavenumber(), self.velocity, self.fluid.density());
        self.fluid.eos.pressure(rho0, 0.0)
            + 0.25
                * rho0
                * u
                * u
                * (-self.decay_rate() * t).exp()
                * ((2.0 * k * x[0]).cos() + (2.0 * k * x[1]).cos())
    }

    /// The lowest pressure of the vortex at t = 0 over the lattice of N
    /// particles along a side [Pa]: p_b − ρ0U²/2 where a particle sits at
    /// a vortex centre, a little above otherwise.
    pub fn lowest_pressure(&self, n: usize) -> f64 {
        cell_centres([0.0, 0.0], [n, n], self.spacing(n))
            .into_iter()
            .map(|x| self.pressure_at(x, 0.0))
            .fold(f64::INFINITY, f64::min)
    }

    /// Δ = L/N.
    pub fn spacing(&self, n: usize) -> f64 {
        self.side / n as f64
    }

    /// The fluid and the vortex at t = 0, N particles along a side.
    pub fn initial(&self, n: usize) -> (Fluid, State) {
        let (l, d) = (self.side, self.spacing(n));
        let position = cell_centres([0.0, 0.0], [n, n], d);
        let density: Vec<f64> = position
            .iter()
            .map(|&x| self.fluid.eos.density(self.pressure_at(x, 0.0)))
            .collect();
        let velocity = position.iter().map(|&x| self.velocity_at(x, 0.0)).collect();
        let mass = density.iter().map(|rho| rho * d * d).collect();
        let state = State::new(position, velocity, density, mass, Walls::default());
        let domain = Domain {
            origin: [0.0, 0.0, -1.0],
            lengths: [l, l, 2.0],
            periodic: [true, true, false],
        };
        (self.fluid.fluid(d, domain, [0.0; 3], false), state)
    }
}

/// E = Σ ½ m_i |v_i|² [J/m, per unit depth].
pub fn kinetic_energy(state: &State) -> f64 {
    state
        .mass
        .iter()
        .zip(&state.velocity)
        .map(|(m, v)| 0.5 * m * (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]))
        .sum()
}

/// The decay rate λ of E ≈ E(0) e^{−λt}: minus the least-squares slope
/// of ln E against t over `history` (t, E).
pub fn fitted_rate(history: &[(f64, f64)]) -> f64 {
    let n = history.len() as f64;
    let (mean_t, mean_y) = history
        .iter()
        .fold((0.0, 0.0), |(a, b), (t, e)| (a + t / n, b + e.ln() / n));
    let (sty, stt) = history.iter().fold((0.0, 0.0), |(a, b), (t, e)| {
        let dt = t - mean_t;
        (a + dt * (e.ln() - mean_y), b + dt * dt)
    });
    -sty / stt
}

/// The root mean square over the particles of |v_i − v(x_i, t)|, the
/// exact field at each particle's place, relative to the exact amplitude
/// U e^{−2νk²t}.
pub fn velocity_error(setup: &Setup, state: &State) -> f64 {
    let t = state.time;
    let sum: f64 = state
        .position
        .iter()
        .zip(&state.velocity)
        .map(|(&x, v)| {
            let exact = setup.velocity_at(x, t);
            (0..3).map(|a| (v[a] - exact[a]).powi(2)).sum::<f64>()
        })
        .sum();
    let amplitude = setup.velocity * (-0.5 * setup.decay_rate() * t).exp();
    (sum / state.position.len() as f64).sqrt() / amplitude
}

/// One level's run.
pub struct Solved {
    pub n: usize,
    /// (t, E) from t = 0.
    pub energy: Vec<(f64, f64)>,
    /// The lowest particle pressure over the samples [Pa].
    pub lowest_pressure: f64,
    /// `velocity_error` at the end.
    pub velocity_error: f64,
    pub snapshots: Vec<Snapshot>,
    pub marched: Marched,
}

/// Samples of E(t) after t = 0; every tenth is also a snapshot.
const SAMPLES: usize = 50;

pub fn solve(setup: &Setup, n: usize, progress: &dyn Fn(&str)) -> Result<Solved, String> {
    let (fluid, mut state) = setup.initial(n);
    let times: Vec<f64> = (1..=SAMPLES)
        .map(|k| setup.end * k as f64 / SAMPLES as f64)
        .collect();
    let lowest = |e: &Evaluation| e.pressure.iter().copied().fold(f64::INFINITY, f64::min);
    let start = fluid.evaluate(&state);
    let mut energy = vec![(0.0, kinetic_energy(&state))];
    let mut lowest_pressure = lowest(&start);
    let mut snapshots = vec![Snapshot::of(&state, &start)];
    let marched = march(&fluid, &mut state, &times, progress, |s, e| {
        energy.push((s.time, kinetic_energy(s)));
        lowest_pressure = lowest_pressure.min(lowest(e));
        if energy.len() % 10 == 1 {
            snapshots.push(Snapshot::of(s, e));
        }
    })
    .map_err(|e| format!("N = {n}: {e}"))?;
    Ok(Solved {
        n,
        energy,
        lowest_pressure,
        velocity_error: velocity_error(setup, &state),
        snapshots,
        marched,
    })
}

pub fn run(case: &Case, out_dir: &Path, progress: &dyn Fn(&str)) -> Result<Outcome, CaseError> {
    let setup = setup(&case.path, &case.source, &case.file)?;
    let fail = |e: String| CaseError::new(&case.path, "", None, e);
    let exact = setup.decay_rate();
    let mut levels = Vec::new();
    let mut solved = Vec::new();
    for &n in &setup.resolutions {
        let tell = |m: &str| progress(&format!("N = {n}: {m}"));
        let s = solve(&setup, n, &tell).map_err(fail)?;
        let rate = fitted_rate(&s.energy);
        let particles = n * n;
        levels.push(Level {
            label: n.to_string(),
            h: setup.spacing(n),
            nodes: particles,
            elements: 0,
            dofs: particles,
            errors: BTreeMap::from([("decay_rate".to_string(), (rate / exact - 1.0).abs())]),
            scalars: BTreeMap::from([
                ("decay_rate_per_s".to_string(), rate),
                ("velocity_rms_error".to_string(), s.velocity_error),
                ("lowest_pressure_pa".to_string(), s.lowest_pressure),
                (
                    "throughput_particle_steps_per_s".to_string(),
                    s.marched.throughput(particles),
                ),
            ]),
            effort: s.marched.effort(),
        });
        solved.push(s);
    }
    let mut m: BTreeMap<String, Measured> = BTreeMap::new();
    let orders = vec![record_level_order(&mut m, &levels, "decay_rate", 2.0).map_err(fail)?];
    let finest = solved.last().expect("levels");
    let rate = levels.last().expect("levels").scalars["decay_rate_per_s"];
    m.insert(
        "decay_rate.ratio.finest".into(),
        measured(
            rate / exact,
            "1",
            Some((1.0, "Taylor & Green 1937: 4νk²".into())),
            "analytic",
        ),
    );
    m.insert(
        "velocity.rms_error.finest".into(),
        measured(finest.velocity_error, "1", None, "analytic"),
    );
    let dynamic = 0.5 * setup.fluid.density() * setup.velocity.powi(2);
    let background = setup.fluid.eos.pressure(setup.fluid.density(), 0.0);
    m.insert(
        "pressure.deficit.finest".into(),
        measured(
            (background - finest.lowest_pressure) / dynamic,
            "1",
            Some((
                (background - setup.lowest_pressure(finest.n)) / dynamic,
                "the vortex's lowest pressure on the lattice at t = 0".into(),
            )),
            "analytic",
        ),
    );
    let quantities = case.judge(&m)?;
    let artifacts = write_series(
        case,
        out_dir,
        &finest.n.to_string(),
        &finest.snapshots,
        &format!(
            "particles every tenth of the run, N = {}: velocity, pressure, density",
            finest.n
        ),
    )
    .map_err(fail)?;
    Ok(Outcome {
        quantities,
        studies: vec![Study {
            name: "particle-spacing".into(),
            levels,
            orders,
            gci: vec![],
        }],
        artifacts,
        comparisons: vec![],
        external: None,
        plots: vec![
            energy_plot(&setup, &solved),
            energy_departure_plot(&setup, &solved),
        ],
    })
}

/// E(t)/E(0) of each level against e^{−4νk²t}, on a log scale.
fn energy_plot(setup: &Setup, solved: &[Solved]) -> Plot {
    let t: Vec<f64> = (0..=100).map(|k| setup.end * k as f64 / 100.0).collect();
    let mut series = vec![PlotSeries {
        label: "Taylor & Green (1937), exp(−4νk²t)".into(),
        y: t.iter().map(|t| (-setup.decay_rate() * t).exp()).collect(),
        x: t,
        style: SeriesStyle::Line,
    }];
    for s in solved {
        let e0 = s.energy[0].1;
        series.push(PlotSeries {
            label: format!("SPH (ours), N = {}", s.n),
            x: s.energy.iter().map(|p| p.0).collect(),
            y: s.energy.iter().map(|p| p.1 / e0).collect(),
            style: SeriesStyle::Points,
        });
    }
    Plot {
        name: "kinetic-energy".into(),
        title: "Kinetic energy of the decaying vortex".into(),
        x_label: "t [s]".into(),
        y_label: "E(t) / E(0) [1]".into(),
        log_x: false,
        log_y: true,
        series,
    }
}

/// E(t) / (E(0) e^{−4νk²t}) − 1 of each level: the departures the log
/// scale of `energy_plot` hides, a rate error δλ showing as −δλ t.
fn energy_departure_plot(setup: &Setup, solved: &[Solved]) -> Plot {
    let series = solved
        .iter()
        .map(|s| {
            let e0 = s.energy[0].1;
            PlotSeries {
                label: format!("SPH (ours), N = {}", s.n),
                x: s.energy.iter().map(|p| p.0).collect(),
                y: s.energy
                    .iter()
                    .map(|(t, e)| e / (e0 * (-setup.decay_rate() * t).exp()) - 1.0)
                    .collect(),
                style: SeriesStyle::Points,
            }
        })
        .collect();
    Plot {
        name: "kinetic-energy-departure".into(),
        title: "Kinetic energy against Taylor & Green's decay".into(),
        x_label: "t [s]".into(),
        y_label: "E(t) / (E(0) exp(−4νk²t)) − 1 [1]".into(),
        log_x: false,
        log_y: false,
        series,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use tavi_solver::sph::eos::Eos;
    use tavi_solver::sph::kernel::Kernel;

    /// The case's vortex: L = 1 m, U = 1 m/s, Re = UL/ν = 10, c0 = 10U,
    /// p_b = 600 Pa.
    fn setup() -> Setup {
        Setup {
            fluid: FluidParams {
                eos: Eos::Tait {
                    density: 1000.0,
                    sound_speed: 10.0,
                    exponent: 7.0,
                    background: 600.0,
                },
                viscosity: 100.0,
                artificial_viscosity: 0.0,
                density_diffusion: 0.0,
                kernel: Kernel::CubicSpline,
                smoothing_ratio: 1.3,
            },
            side: 1.0,
            velocity: 1.0,
            resolutions: vec![16, 32, 64],
            end: 0.02,
        }
    }

    /// The field the runs start from and are compared with solves the
    /// incompressible Navier–Stokes equations: by central differences of
    /// step δ = 1e-4 L (errors about (kδ)²/6 ≈ 7e-8 of the scales kU and
    /// kU²) at points off the field's symmetries and at two times, ∇·u = 0 and
    /// ∂u/∂t + (u·∇)u + ∇p/ρ0 − ν∇²u = 0. A sign or factor wrong in the
    /// pressure, or a decay rate other than 2νk² for u, breaks it by
    /// order one.
    #[test]
    fn the_vortex_solves_the_navier_stokes_equations() {
        let s = setup();
        let (k, u, rho0, nu) = (
            s.wavenumber(),
            s.velocity,
            1000.0,
            s.fluid.kinematic_viscosity(),
        );
        let delta = 1e-4;
        for t in [0.0, 0.03] {
            for x in [[0.13, 0.71, 0.0], [0.42, 0.05, 0.0], [0.9, 0.33, 0.0]] {
                let at =
                    |dx: f64, dy: f64, dt: f64| s.velocity_at([x[0] + dx, x[1] + dy, 0.0], t + dt);
                let p = |dx: f64, dy: f64| s.pressure_at([x[0] + dx, x[1] + dy, 0.0], t);
                let v = at(0.0, 0.0, 0.0);
                let d = |a: usize, axis: usize| {
                    let (dx, dy) = if axis == 0 {
                        (delta, 0.0)
                    } else {
                        (0.0, delta)
                    };
                    (at(dx, dy, 0.0)[a] - at(-dx, -dy, 0.0)[a]) / (2.0 * delta)
                };
                let laplacian = |a: usize| {
                    (at(delta, 0.0, 0.0)[a]
                        + at(-delta, 0.0, 0.0)[a]
                        + at(0.0, delta, 0.0)[a]
                        + at(0.0, -delta, 0.0)[a]
                        - 4.0 * v[a])
                        / (delta * delta)
                };
                let grad_p = [
                    (p(delta, 0.0) - p(-delta, 0.0)) / (2.0 * delta),
                    (p(0.0, delta) - p(0.0, -delta)) / (2.0 * delta),
                ];
                assert!((d(0, 0) + d(1, 1)).abs() < 1e-6 * k * u, "∇·u at {x:?}");
                for (a, dp) in grad_p.iter().enumerate() {
                    let dudt = (at(0.0, 0.0, delta)[a] - at(0.0, 0.0, -delta)[a]) / (2.0 * delta);
                    let residual =
                        dudt + v[0] * d(a, 0) + v[1] * d(a, 1) + dp / rho0 - nu * laplacian(a);
                    assert!(
                        residual.abs() < 1e-6 * k * u * u,
                        "component {a} at {x:?}, t = {t}: {residual:e}"
                    );
                }
            }
        }
    }

    /// The lattice starts on the vortex: every particle's pressure by the
    /// law is the field's, its volume m/ρ the cell Δ², and the kinetic
    /// energy is ρ0U²L²/4. That value is exact on a lattice of cell
    /// centres at ρ0 (Σ_i sin² kx_i = N/2 for N ≥ 3), and the density's
    /// departure from ρ0 at first order, (p − p_b)/c0², is orthogonal to
    /// |u|² over the lattice; what is left is the Tait law's second-order
    /// term, (1 − 1/γ)/(2γ) ((p − p_b)/B)² ≤ 8e-5 (B = ρ0c0²/γ, |p − p_b|
    /// ≤ ρ0U²/2). The fitted rate of an exact exponential is its rate.
    #[test]
    fn the_lattice_starts_on_the_vortex_with_its_energy() {
        let s = setup();
        for n in [16, 24] {
            let (_, state) = s.initial(n);
            let d = s.spacing(n);
            for (x, (rho, m)) in state
                .position
                .iter()
                .zip(state.density.iter().zip(&state.mass))
            {
                let p = s.fluid.eos.pressure(*rho, 0.0);
                approx::assert_relative_eq!(p, s.pressure_at(*x, 0.0), max_relative = 1e-10);
                approx::assert_relative_eq!(m / rho, d * d, max_relative = 1e-14);
            }
            let e0 = 1000.0 * 1.0 * 1.0 / 4.0;
            let e = kinetic_energy(&state);
            assert!(
                (e / e0 - 1.0).abs() < 1e-4,
                "N = {n}: E(0) = {e}, ρ0U²L²/4 = {e0}"
            );
        }
        let history: Vec<(f64, f64)> = (0..=10)
            .map(|k| (0.002 * k as f64, 3.0 * (-15.0 * 0.002 * k as f64).exp()))
            .collect();
        approx::assert_relative_eq!(fitted_rate(&history), 15.0, max_relative = 1e-12);
    }
}
