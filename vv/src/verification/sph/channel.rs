//! The `sph-poiseuille` and `sph-couette` case kinds: a channel of width L
//! between no-slip walls, periodic along the flow, started from rest,
//! against the series solutions of Morris, Fox & Zhu (1997, J. Comput.
//! Phys. 136:214, eqs. 21–22; ANCHORS.md):
//! - Poiseuille, driven by a body force F along x between walls at rest,
//!   u(y,t) = F y (L − y)/(2ν) − Σ_{n≥0} 4FL²/(νπ³(2n+1)³) sin((2n+1)πy/L) e^{−(2n+1)²π²νt/L²};
//! - Couette, the wall y = L moving at V0 from t = 0,
//!   u(y,t) = V0 y/L + Σ_{n≥1} 2V0 (−1)ⁿ/(nπ) sin(nπy/L) e^{−n²π²νt/L²}.
//!
//! Each level puts N × N fluid particles of spacing Δ = L/N on a square
//! lattice in a periodic cell of length L, with three layers of wall
//! particles (Adami et al. 2012) beyond each wall; the walls lie half a
//! spacing beyond the outer rows. The profile is the mean u_x of each
//! row of fluid particles (a row is the band of height Δ it started in),
//! compared with the series at the row's centre; the error of a level is
//! the largest over the rows and output times, relative to the velocity
//! scale U (F L²/(8ν), the steady peak, or V0). A point probe at the
//! channel's centre records u and p over time.
//!
//! The Poiseuille case may name LAMMPS's outputs for the same particles
//! (`[external] code = "lammps"`, see `lammps`): then both codes' errors
//! against the series appear in one table, level by level.

use super::{
    FluidParams, Marched, Snapshot, WALL_LAYERS, fluid_params, march, walls, write_series,
};
use crate::case::{Case, CaseError, CaseFile};
use crate::compare::Measured;
use crate::results::{Artifact, Level, Plot, PlotSeries, SeriesStyle, Study};
use crate::run::Outcome;
use crate::units::Dimension;
use crate::verification::fields::{measured, own_table, record_level_order};
use serde::Deserialize;
use std::collections::BTreeMap;
use std::f64::consts::PI;
use std::path::Path;
use tavi_solver::sph::lattice::cell_centres;
use tavi_solver::sph::neighbours::Domain;
use tavi_solver::sph::probes::sample;
use tavi_solver::sph::wcsph::{Fluid, State};
use toml::Spanned;

/// The `[channel]` table.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ChannelSpec {
    /// L.
    pub width: Spanned<String>,
    /// N, particles across the channel, coarse to fine.
    pub resolutions: Spanned<Vec<usize>>,
    /// F [m/s²] (Poiseuille).
    pub body_force: Option<Spanned<String>>,
    /// V0 [m/s] of the wall y = L (Couette).
    pub wall_velocity: Option<Spanned<String>>,
    /// Times at which the profiles are compared, the last the end.
    pub times: Spanned<Vec<String>>,
}

/// What drives the flow.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Drive {
    BodyForce(f64),
    MovingWall(f64),
}

#[derive(Clone, Debug, PartialEq)]
pub struct Setup {
    pub fluid: FluidParams,
    pub width: f64,
    pub resolutions: Vec<usize>,
    pub drive: Drive,
    pub times: Vec<f64>,
}

pub fn setup(path: &Path, source: &str, file: &CaseFile) -> Result<Setup, CaseError> {
    let (spec, f) = own_table(
        path,
        source,
        file,
        "channel",
        file.channel.as_ref(),
        "width, resolutions, body_force or wall_velocity, times",
    )?;
    let fluid = fluid_params(path, source, file)?;
    let width = f.positive(&spec.width, "width", Dimension::LENGTH)?;
    let resolutions = f.resolutions(&spec.resolutions, 3, (4, 256), "across the channel")?;
    let poiseuille = file.kind == crate::case::CaseKind::SphPoiseuille;
    let drive = match (poiseuille, &spec.body_force, &spec.wall_velocity) {
        (true, Some(force), None) => {
            Drive::BodyForce(f.positive(force, "body_force", Dimension([0, 1, -2]))?)
        }
        (false, None, Some(v)) => {
            Drive::MovingWall(f.positive(v, "wall_velocity", Dimension::VELOCITY)?)
        }
        (true, _, _) => {
            return f.error(None, "body_force", "a Poiseuille channel is driven by a body force alone: give body_force, not wall_velocity".into());
        }
        (false, _, _) => {
            return f.error(None, "wall_velocity", "a Couette channel is driven by its moving wall alone: give wall_velocity, not body_force".into());
        }
    };
    let times = f.positive_list(&spec.times, "times", Dimension::TIME)?;
    if times.is_empty() || times.windows(2).any(|w| w[1] <= w[0]) {
        return f.error(
            Some(spec.times.span()),
            "times",
            format!(
                "expected increasing output times, found {:?}",
                spec.times.get_ref()
            ),
        );
    }
    if fluid.viscosity <= 0.0 {
        return Err(CaseError::new(
            path,
            source,
            None,
            "fluid.viscosity: a channel flow from rest needs a viscosity above zero",
        ));
    }
    Ok(Setup {
        fluid,
        width,
        resolutions,
        drive,
        times,
    })
}

impl Setup {
    /// U [m/s]: the steady Poiseuille peak F L²/(8ν), or V0.
    pub fn velocity_scale(&self) -> f64 {
        match self.drive {
            Drive::BodyForce(f) => {
                f * self.width * self.width / (8.0 * self.fluid.kinematic_viscosity())
            }
            Drive::MovingWall(v) => v,
        }
    }

    /// The series solution u(y, t), summed until its terms fall below
    /// 1e-16 U (they decay as e^{−k²π²νt/L²}/k³ or /k).
    pub fn exact(&self, y: f64, t: f64) -> f64 {
        let (l, nu) = (self.width, self.fluid.kinematic_viscosity());
        let decay = |k: f64| (-k * k * PI * PI * nu * t / (l * l)).exp();
        let scale = self.velocity_scale();
        let mut u = match self.drive {
            Drive::BodyForce(f) => f * y * (l - y) / (2.0 * nu),
            Drive::MovingWall(v) => v * y / l,
        };
        for n in 0..100_000 {
            let term = match self.drive {
                Drive::BodyForce(f) => {
                    let k = (2 * n + 1) as f64;
                    -4.0 * f * l * l / (nu * PI.powi(3) * k.powi(3))
                        * (k * PI * y / l).sin()
                        * decay(k)
                }
                Drive::MovingWall(v) => {
                    let k = (n + 1) as f64;
                    let sign = if (n + 1) % 2 == 0 { 1.0 } else { -1.0 };
                    2.0 * v * sign / (k * PI) * (k * PI * y / l).sin() * decay(k)
                }
            };
            u += term;
            let bound = match self.drive {
                Drive::BodyForce(f) => {
                    4.0 * f * l * l / (nu * PI.powi(3) * ((2 * n + 1) as f64).powi(3))
                }
                Drive::MovingWall(v) => 2.0 * v / ((n + 1) as f64 * PI),
            };
            if bound * decay(((n + 1) as f64).max(1.0)) < 1e-16 * scale {
                break;
            }
        }
        u
    }

    /// Δ = L/N.
    pub fn spacing(&self, n: usize) -> f64 {
        self.width / n as f64
    }

    /// The fixed step both codes can take at resolution N: below the CFL,
    /// viscous and force limits at the largest speed and force.
    pub fn time_step(&self, n: usize) -> f64 {
        let force = match self.drive {
            Drive::BodyForce(f) => f,
            Drive::MovingWall(_) => 0.0,
        };
        self.fluid
            .time_step(self.spacing(n), self.velocity_scale(), force)
    }

    /// The fluid and its state at rest, N particles across.
    pub fn initial(&self, n: usize) -> (Fluid, State) {
        let (l, d) = (self.width, self.spacing(n));
        let rho0 = self.fluid.density();
        let layers = WALL_LAYERS as f64 * d;
        let below = cell_centres([0.0, -layers], [n, WALL_LAYERS], d);
        let above = cell_centres([0.0, l], [n, WALL_LAYERS], d);
        let top_velocity = match self.drive {
            Drive::BodyForce(_) => 0.0,
            Drive::MovingWall(v) => v,
        };
        let mut wall = walls(below, [0.0; 3], rho0, d);
        let moving = walls(above, [top_velocity, 0.0, 0.0], rho0, d);
        wall.position.extend(moving.position);
        wall.velocity.extend(moving.velocity);
        wall.mass.extend(moving.mass);
        let position = cell_centres([0.0, 0.0], [n, n], d);
        let count = position.len();
        let state = super::fluid_state(position, vec![rho0; count], rho0, d, wall);
        let domain = Domain {
            origin: [0.0, -layers, -1.0],
            lengths: [l, l + 2.0 * layers, 2.0],
            periodic: [true, false, false],
        };
        let force = match self.drive {
            Drive::BodyForce(f) => f,
            Drive::MovingWall(_) => 0.0,
        };
        (self.fluid.fluid(d, domain, [force, 0.0, 0.0], false), state)
    }
}

/// The mean u_x of each row of fluid particles, bottom to top: a row is
/// the band [jΔ, (j+1)Δ) of height.
pub fn row_profile(state: &State, n: usize, spacing: f64) -> Vec<f64> {
    let mut sum = vec![0.0; n];
    let mut count = vec![0usize; n];
    for (x, v) in state.position.iter().zip(&state.velocity) {
        let j = ((x[1] / spacing).floor().max(0.0) as usize).min(n - 1);
        sum[j] += v[0];
        count[j] += 1;
    }
    sum.iter()
        .zip(&count)
        .map(|(s, &c)| if c == 0 { f64::NAN } else { s / c as f64 })
        .collect()
}

/// The largest |u_j − u(y_j, t)| / U over the rows.
fn profile_error(setup: &Setup, profile: &[f64], spacing: f64, t: f64) -> f64 {
    profile
        .iter()
        .enumerate()
        .map(|(j, u)| (u - setup.exact((j as f64 + 0.5) * spacing, t)).abs())
        .fold(0.0, f64::max)
        / setup.velocity_scale()
}

/// One level's run.
pub struct Solved {
    pub n: usize,
    pub particles: usize,
    /// (t, row profile) at each output time.
    pub profiles: Vec<(f64, Vec<f64>)>,
    /// (t, u_x, p) at the centre.
    pub probe: Vec<(f64, f64, f64)>,
    pub snapshots: Vec<Snapshot>,
    pub marched: Marched,
}

/// Points of the centre probe's time history, besides the output times.
const PROBE_SAMPLES: usize = 60;

pub fn solve(setup: &Setup, n: usize, progress: &dyn Fn(&str)) -> Result<Solved, String> {
    let (fluid, mut state) = setup.initial(n);
    let particles = state.position.len() + state.walls.len();
    let end = *setup.times.last().expect("times");
    let mut times: Vec<f64> = (1..=PROBE_SAMPLES)
        .map(|k| end * k as f64 / PROBE_SAMPLES as f64)
        .chain(setup.times.iter().copied())
        .collect();
    times.sort_by(f64::total_cmp);
    times.dedup_by(|a, b| (*a - *b).abs() <= 1e-12 * end);
    let centre = [0.5 * setup.width, 0.5 * setup.width, 0.0];
    let spacing = setup.spacing(n);
    let (mut profiles, mut probe, mut snapshots) = (Vec::new(), Vec::new(), Vec::new());
    let marched = march(&fluid, &mut state, &times, progress, |s, e| {
        if let Some(at) = sample(&fluid, s, e, &[centre])[0] {
            probe.push((s.time, at.velocity[0], at.pressure));
        }
        if setup
            .times
            .iter()
            .any(|t| (t - s.time).abs() <= 1e-12 * end)
        {
            profiles.push((s.time, row_profile(s, n, spacing)));
            snapshots.push(Snapshot::of(s, e));
        }
    })
    .map_err(|e| format!("N = {n}: {e}"))?;
    Ok(Solved {
        n,
        particles,
        profiles,
        probe,
        snapshots,
        marched,
    })
}

fn probe_artifact(case: &Case, out_dir: &Path, s: &Solved) -> Result<Artifact, String> {
    let rel = format!(
        "probes/{}-{}.csv",
        crate::report::file_safe(&case.file.name),
        s.n
    );
    let mut text = String::from("t_s,ux_m_per_s,p_pa\n");
    for (t, u, p) in &s.probe {
        text.push_str(&format!("{t:e},{u:e},{p:e}\n"));
    }
    crate::report::write_atomic(&out_dir.join(&rel), text.as_bytes())
        .map_err(|e| format!("writing {rel}: {e}"))?;
    Ok(Artifact {
        kind: "csv".into(),
        path: rel,
        description: format!("centre probe over time, N = {}: u_x and p", s.n),
    })
}

pub fn run(case: &Case, out_dir: &Path, progress: &dyn Fn(&str)) -> Result<Outcome, CaseError> {
    let setup = setup(&case.path, &case.source, &case.file)?;
    let fail = |e: String| CaseError::new(&case.path, "", None, e);
    let lammps = super::lammps::Outputs::for_case(case).map_err(fail)?;
    let mut levels = Vec::new();
    let mut solved = Vec::new();
    for &n in &setup.resolutions {
        let label = n.to_string();
        let tell = |m: &str| progress(&format!("N = {n}: {m}"));
        let s = solve(&setup, n, &tell).map_err(fail)?;
        let spacing = setup.spacing(n);
        let error = s
            .profiles
            .iter()
            .map(|(t, p)| profile_error(&setup, p, spacing, *t))
            .fold(0.0, f64::max);
        levels.push(Level {
            label,
            h: spacing,
            nodes: s.particles,
            elements: 0,
            dofs: s.particles - 2 * WALL_LAYERS * n,
            errors: BTreeMap::from([("profile".to_string(), error)]),
            scalars: BTreeMap::from([(
                "throughput_particle_steps_per_s".to_string(),
                s.marched.throughput(s.particles),
            )]),
            effort: s.marched.effort(),
        });
        solved.push(s);
    }
    let mut m: BTreeMap<String, Measured> = BTreeMap::new();
    let orders = vec![record_level_order(&mut m, &levels, "profile", 2.0).map_err(fail)?];
    let finest = solved.last().expect("levels");
    let end = *setup.times.last().expect("times");
    // At the end the flow is (nearly) steady: the centre probe's velocity.
    let centre = finest.probe.last().map_or(f64::NAN, |p| p.1);
    m.insert(
        "centre_velocity.end".into(),
        measured(
            centre,
            "m/s",
            Some((
                setup.exact(0.5 * setup.width, end),
                "the series at the centre".into(),
            )),
            "analytic",
        ),
    );
    let mut studies = vec![Study {
        name: "particle-spacing".into(),
        levels,
        orders,
        gci: vec![],
    }];
    let mut plots = vec![profile_plot(&setup, finest, None)];
    if let Some(outputs) = &lammps {
        let (study, plot) = outputs.compare(&setup, &solved, &mut m).map_err(fail)?;
        studies.push(study);
        plots.push(plot);
    }
    plots.push(probe_plot(&setup, finest));
    let quantities = case.judge(&m)?;
    let mut artifacts = write_series(
        case,
        out_dir,
        &finest.n.to_string(),
        &finest.snapshots,
        &format!(
            "particles at the output times, N = {}: velocity, pressure, density, wall flag",
            finest.n
        ),
    )
    .map_err(fail)?;
    artifacts.push(probe_artifact(case, out_dir, finest).map_err(fail)?);
    Ok(Outcome {
        quantities,
        studies,
        artifacts,
        comparisons: vec![],
        external: None,
        plots,
    })
}

/// (t, row profile) at each output time.
pub type Profiles = [(f64, Vec<f64>)];

/// The profiles at the output times against the series, with another
/// code's profiles (label, (t, profile)) where given.
pub fn profile_plot(setup: &Setup, s: &Solved, other: Option<(&str, &Profiles)>) -> Plot {
    let spacing = setup.spacing(s.n);
    let scale = setup.velocity_scale();
    let rows: Vec<f64> = (0..s.n)
        .map(|j| (j as f64 + 0.5) * spacing / setup.width)
        .collect();
    let mut series = Vec::new();
    for (t, profile) in &s.profiles {
        let y: Vec<f64> = (0..=100).map(|k| k as f64 / 100.0).collect();
        series.push(PlotSeries {
            label: format!("series, t = {t:.4} s"),
            x: y.iter()
                .map(|y| setup.exact(y * setup.width, *t) / scale)
                .collect(),
            y,
            style: SeriesStyle::Line,
        });
        series.push(PlotSeries {
            label: format!("SPH (ours), t = {t:.4} s"),
            x: profile.iter().map(|u| u / scale).collect(),
            y: rows.clone(),
            style: SeriesStyle::Points,
        });
    }
    if let Some((code, profiles)) = other {
        for (t, profile) in profiles {
            series.push(PlotSeries {
                label: format!("{code}, t = {t:.4} s"),
                x: profile.iter().map(|u| u / scale).collect(),
                y: rows.clone(),
                style: SeriesStyle::Points,
            });
        }
    }
    Plot {
        name: if other.is_some() {
            "profiles-lammps"
        } else {
            "profiles"
        }
        .into(),
        title: format!(
            "Velocity profiles from rest, N = {}{}",
            s.n,
            other.map_or(String::new(), |(c, _)| format!(", ours and {c}"))
        ),
        x_label: "u_x / U [1]".into(),
        y_label: "y / L [1]".into(),
        log_x: false,
        log_y: false,
        series,
    }
}

fn probe_plot(setup: &Setup, s: &Solved) -> Plot {
    let scale = setup.velocity_scale();
    let end = s.probe.last().map_or(0.0, |p| p.0);
    let t: Vec<f64> = (0..=200).map(|k| end * k as f64 / 200.0).collect();
    Plot {
        name: "centre-probe".into(),
        title: format!("Centre velocity over time, N = {}", s.n),
        x_label: "t [s]".into(),
        y_label: "u_x(L/2) / U [1]".into(),
        log_x: false,
        log_y: false,
        series: vec![
            PlotSeries {
                label: "series".into(),
                y: t.iter()
                    .map(|t| setup.exact(0.5 * setup.width, *t) / scale)
                    .collect(),
                x: t,
                style: SeriesStyle::Line,
            },
            PlotSeries {
                label: "SPH probe (Shepard interpolation)".into(),
                x: s.probe.iter().map(|p| p.0).collect(),
                y: s.probe.iter().map(|p| p.1 / scale).collect(),
                style: SeriesStyle::Points,
            },
        ],
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn setup(drive: Drive) -> Setup {
        Setup {
            fluid: FluidParams {
                eos: tavi_solver::sph::eos::Eos::Tait {
                    density: 1000.0,
                    sound_speed: 1.25e-4,
                    exponent: 7.0,
                    background: 0.0,
                },
                viscosity: 1e-3,
                artificial_viscosity: 0.0,
                density_diffusion: 0.0,
                kernel: tavi_solver::sph::kernel::Kernel::CubicSpline,
                smoothing_ratio: 1.3,
            },
            width: 1e-3,
            resolutions: vec![8, 16, 32],
            drive,
            times: vec![0.5],
        }
    }

    /// The series start from rest (u(y, 0) = 0 to the truncation of a
    /// slowly converging sum at t = 0), keep the walls' velocities at
    /// every time, and approach the steady profiles: F y(L − y)/(2ν) and
    /// V0 y/L. At t = L²/ν the first mode has decayed by e^{−π²}.
    #[test]
    fn the_series_start_at_rest_hold_the_walls_and_settle() {
        let p = setup(Drive::BodyForce(1e-4));
        let c = setup(Drive::MovingWall(1.25e-5));
        let l = 1e-3;
        for s in [&p, &c] {
            let u = s.velocity_scale();
            assert!(s.exact(0.0, 0.1).abs() < 1e-15 * u);
            assert!(
                s.exact(0.5 * l, 1e-6).abs() < 2e-3 * u,
                "{}",
                s.exact(0.5 * l, 1e-6)
            );
        }
        assert!((c.exact(l, 0.05) - 1.25e-5).abs() < 1e-12 * 1.25e-5);
        assert!(p.exact(l, 0.05).abs() < 1e-16);
        let steady = 1e-4 * 0.25 * l * 0.75 * l / (2.0 * 1e-6);
        approx::assert_relative_eq!(p.exact(0.25 * l, 10.0), steady, max_relative = 1e-12);
        approx::assert_relative_eq!(p.velocity_scale(), 1.25e-5, max_relative = 1e-12);
        approx::assert_relative_eq!(
            c.exact(0.25 * l, 10.0),
            0.25 * 1.25e-5,
            max_relative = 1e-12
        );
    }
}
