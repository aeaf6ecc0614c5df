//! The `sph-dam-break` case kind: a water column of width a and height 2a
//! collapsing along a dry floor, against the surge-front positions that
//! Martin & Moyce measured (1952, Phil. Trans. R. Soc. A 244:312, the
//! n² = 2 column; ANCHORS.md), Z/a against T = t √(2g/a).
//!
//! The tank is a floor of length L_t with side walls at x = 0 and x = L_t,
//! each three layers of wall particles (Adami et al. 2012); the column
//! starts at rest at its hydrostatic density, ρ = ρ(ρ0 g (2a − y)) by the
//! equation of state, so it does not first bounce under its own weight.
//! The front is the largest x of the fluid particles within 2Δ of the
//! floor (the same reduction the LAMMPS driver applies), recorded over
//! time and interpolated to the measured times.
//!
//! Free-surface SPH at this resolution needs the bulk viscosity α
//! (Monaghan 1992) to damp particle noise; it acts as a numerical
//! stabiliser, with wall particles at their prescribed velocity (free
//! slip for the bulk term), so the front runs on an inviscid floor, as the
//! experiment's thin boundary layer nearly allows.
//!
//! With `[external] code = "lammps"`, LAMMPS's front on the same particles
//! is compared with the same measurements.

use super::{
    FluidParams, Marched, Snapshot, WALL_LAYERS, fluid_params, march, walls, write_series,
};
use crate::case::{Case, CaseError, CaseFile};
use crate::compare::Measured;
use crate::results::{Plot, PlotSeries, SeriesStyle};
use crate::run::Outcome;
use crate::units::Dimension;
use crate::verification::fields::{measured, own_table};
use serde::Deserialize;
use std::collections::BTreeMap;
use std::path::Path;
use tavi_solver::sph::lattice::cell_centres;
use tavi_solver::sph::neighbours::Domain;
use tavi_solver::sph::wcsph::{Fluid, State};
use toml::Spanned;

/// The `[dam_break]` table.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DamBreakSpec {
    /// a; the column is 2a tall.
    pub column_width: Spanned<String>,
    /// L_t, at least the front's reach at the last measured time.
    pub tank_length: Spanned<String>,
    /// g.
    pub gravity: Spanned<String>,
    /// Particles across the column's width.
    pub resolution: Spanned<usize>,
    /// The measurements (T, Z/a), with their source.
    pub measured: Spanned<Vec<[f64; 2]>>,
    pub source: String,
    /// Particles across the column for each bench level.
    #[serde(default)]
    pub bench_resolutions: Vec<usize>,
}

#[derive(Clone, Debug, PartialEq)]
pub struct Setup {
    pub fluid: FluidParams,
    pub a: f64,
    pub tank: f64,
    pub gravity: f64,
    pub resolution: usize,
    pub measured: Vec<[f64; 2]>,
    pub source: String,
    pub bench_resolutions: Vec<usize>,
}

pub fn setup(path: &Path, source: &str, file: &CaseFile) -> Result<Setup, CaseError> {
    let (spec, f) = own_table(
        path,
        source,
        file,
        "dam_break",
        file.dam_break.as_ref(),
        "column_width, tank_length, gravity, resolution, measured, source",
    )?;
    let fluid = fluid_params(path, source, file)?;
    let a = f.positive(&spec.column_width, "column_width", Dimension::LENGTH)?;
    let tank = f.positive(&spec.tank_length, "tank_length", Dimension::LENGTH)?;
    let gravity = f.positive(&spec.gravity, "gravity", Dimension([0, 1, -2]))?;
    let resolution = f.count_in(&spec.resolution, "resolution", 8, 200)?;
    let measured = spec.measured.get_ref().clone();
    if measured.is_empty()
        || measured.windows(2).any(|w| w[1][0] <= w[0][0])
        || measured.iter().any(|p| !(p[0] > 0.0 && p[1] >= 1.0))
    {
        return f.error(
            Some(spec.measured.span()),
            "measured",
            "expected (T, Z/a) pairs with increasing T > 0 and Z/a ≥ 1".into(),
        );
    }
    let reach = measured.last().expect("points")[1] * a;
    if tank <= reach {
        return f.error(
            Some(spec.tank_length.span()),
            "tank_length",
            format!("expected a tank longer than the front's last measured reach, {reach:.4} m"),
        );
    }
    if let Some(&n) = spec
        .bench_resolutions
        .iter()
        .find(|&&n| !(8..=400).contains(&n))
    {
        return f.error(
            None,
            "bench_resolutions",
            format!("expected particle counts from 8 to 400, found {n}"),
        );
    }
    Ok(Setup {
        fluid,
        a,
        tank,
        gravity,
        resolution,
        measured,
        source: spec.source.clone(),
        bench_resolutions: spec.bench_resolutions.clone(),
    })
}

impl Setup {
    /// The resolutions `vv bench` and `vv export` take: the bench's, or
    /// the case's own.
    pub fn levels(&self) -> Vec<usize> {
        if self.bench_resolutions.is_empty() {
            vec![self.resolution]
        } else {
            self.bench_resolutions.clone()
        }
    }

    /// √(2g/a), which makes time dimensionless.
    pub fn time_scale(&self) -> f64 {
        (2.0 * self.gravity / self.a).sqrt()
    }

    /// The last measured time [s], where the run ends (a little beyond).
    pub fn end(&self) -> f64 {
        1.02 * self.measured.last().expect("points")[0] / self.time_scale()
    }

    pub fn spacing(&self, n: usize) -> f64 {
        self.a / n as f64
    }

    /// The fixed step both codes take: the CFL limit at the free-fall
    /// speed √(2g·2a) and the force limit at g.
    pub fn time_step(&self, n: usize) -> f64 {
        let speed = (4.0 * self.gravity * self.a).sqrt();
        self.fluid.time_step(self.spacing(n), speed, self.gravity)
    }

    /// The tank and the column at rest, n particles across the column.
    pub fn initial(&self, n: usize) -> (Fluid, State) {
        let d = self.spacing(n);
        let rho0 = self.fluid.density();
        let layers = WALL_LAYERS as f64 * d;
        let columns = (self.tank / d).round() as usize;
        let height = (3.0 * self.a / d).round() as usize;
        let mut wall = cell_centres(
            [-layers, -layers],
            [columns + 2 * WALL_LAYERS, WALL_LAYERS],
            d,
        );
        wall.extend(cell_centres([-layers, 0.0], [WALL_LAYERS, height], d));
        wall.extend(cell_centres(
            [columns as f64 * d, 0.0],
            [WALL_LAYERS, height],
            d,
        ));
        let position = cell_centres([0.0, 0.0], [n, 2 * n], d);
        let top = 2.0 * self.a;
        let density = position
            .iter()
            .map(|x| {
                self.fluid.eos.density(
                    self.fluid.eos.pressure(rho0, 0.0) + rho0 * self.gravity * (top - x[1]),
                )
            })
            .collect();
        let state = super::fluid_state(position, density, rho0, d, walls(wall, [0.0; 3], rho0, d));
        let domain = Domain {
            origin: [-layers, -layers, -1.0],
            lengths: [
                columns as f64 * d + 2.0 * layers,
                4.0 * self.a + layers,
                2.0,
            ],
            periodic: [false, false, false],
        };
        (
            self.fluid.fluid(d, domain, [0.0, -self.gravity, 0.0], true),
            state,
        )
    }
}

/// The front: the largest x of the fluid particles below y = 2Δ.
pub fn front(state: &State, spacing: f64) -> f64 {
    state
        .position
        .iter()
        .filter(|x| x[1] < 2.0 * spacing)
        .map(|x| x[0])
        .fold(f64::NEG_INFINITY, f64::max)
}

/// Linear interpolation of the history (t, x) at t.
fn at(history: &[(f64, f64)], t: f64) -> f64 {
    let k = history
        .partition_point(|p| p.0 < t)
        .clamp(1, history.len() - 1);
    let (a, b) = (history[k - 1], history[k]);
    a.1 + (b.1 - a.1) * (t - a.0) / (b.0 - a.0)
}

/// Front samples over the run.
const SAMPLES: usize = 100;

pub struct Solved {
    /// (t, front) from t = 0.
    pub history: Vec<(f64, f64)>,
    pub snapshots: Vec<Snapshot>,
    pub particles: usize,
    pub marched: Marched,
}

/// The times the front is sampled at [s], the last the end.
pub fn sample_times(setup: &Setup) -> Vec<f64> {
    let end = setup.end();
    (1..=SAMPLES)
        .map(|k| end * k as f64 / SAMPLES as f64)
        .collect()
}

pub fn solve(setup: &Setup, n: usize, progress: &dyn Fn(&str)) -> Result<Solved, String> {
    let (fluid, mut state) = setup.initial(n);
    let spacing = setup.spacing(n);
    let times = sample_times(setup);
    let mut history = vec![(0.0, front(&state, spacing))];
    let mut snapshots = Vec::new();
    let marched = march(&fluid, &mut state, &times, progress, |s, e| {
        history.push((s.time, front(s, spacing)));
        if history.len() % 10 == 1 {
            snapshots.push(Snapshot::of(s, e));
        }
    })
    .map_err(|e| format!("{n} particles across the column: {e}"))?;
    Ok(Solved {
        history,
        snapshots,
        particles: state.position.len() + state.walls.len(),
        marched,
    })
}

pub fn run(case: &Case, out_dir: &Path, progress: &dyn Fn(&str)) -> Result<Outcome, CaseError> {
    let setup = setup(&case.path, &case.source, &case.file)?;
    let fail = |e: String| CaseError::new(&case.path, "", None, e);
    let lammps = super::lammps::Outputs::for_case(case).map_err(fail)?;
    let n = setup.resolution;
    let s = solve(&setup, n, progress).map_err(fail)?;
    let scale = setup.time_scale();
    let a = setup.a;
    let ours: Vec<(f64, f64)> = s.history.iter().map(|(t, x)| (t * scale, x / a)).collect();
    let mut m: BTreeMap<String, Measured> = BTreeMap::new();
    let worst = |curve: &[(f64, f64)]| {
        setup
            .measured
            .iter()
            .map(|p| (at(curve, p[0]) / p[1] - 1.0).abs())
            .fold(0.0, f64::max)
    };
    for p in &setup.measured {
        m.insert(
            format!("front.T{:.3}", p[0]),
            measured(
                at(&ours, p[0]),
                "1",
                Some((p[1], setup.source.clone())),
                "literature",
            ),
        );
    }
    m.insert(
        "front.max_rel_error".into(),
        measured(worst(&ours), "1", None, "literature"),
    );
    m.insert(
        "throughput_particle_steps_per_s".into(),
        measured(s.marched.throughput(s.particles), "1/s", None, "analytic"),
    );
    let mut series = vec![
        PlotSeries {
            label: "Martin & Moyce (1952), n² = 2".to_string(),
            x: setup.measured.iter().map(|p| p[0]).collect(),
            y: setup.measured.iter().map(|p| p[1]).collect(),
            style: SeriesStyle::Points,
        },
        PlotSeries {
            label: format!("SPH (ours), a/Δ = {n}"),
            x: ours.iter().map(|p| p.0).collect(),
            y: ours.iter().map(|p| p.1).collect(),
            style: SeriesStyle::Line,
        },
    ];
    if let Some(outputs) = &lammps {
        let label = n.to_string();
        let theirs = outputs
            .level(&label)
            .ok_or_else(|| fail(format!("{}: no level {label:?}", outputs.shown)))?;
        let mut curve: Vec<(f64, f64)> = theirs
            .front
            .iter()
            .map(|f| (f.time * scale, f.position / a))
            .collect();
        curve.insert(0, (0.0, ours[0].1));
        for p in &setup.measured {
            m.insert(
                format!("lammps.front.T{:.3}", p[0]),
                measured(
                    at(&curve, p[0]),
                    "1",
                    Some((p[1], setup.source.clone())),
                    "literature",
                ),
            );
        }
        let theirs_error = worst(&curve);
        m.insert(
            "lammps.front.max_rel_error".into(),
            measured(theirs_error, "1", None, "reference-code"),
        );
        m.insert(
            "lammps.error_over_ours".into(),
            measured(theirs_error / worst(&ours), "1", None, "reference-code"),
        );
        series.push(PlotSeries {
            label: format!("{}, same particles", outputs.code()),
            x: curve.iter().map(|p| p.0).collect(),
            y: curve.iter().map(|p| p.1).collect(),
            style: SeriesStyle::Line,
        });
    }
    let quantities = case.judge(&m)?;
    let artifacts = write_series(
        case,
        out_dir,
        &n.to_string(),
        &s.snapshots,
        "the collapsing column every tenth of the run: velocity, pressure, density, wall flag",
    )
    .map_err(fail)?;
    Ok(Outcome {
        quantities,
        studies: vec![],
        artifacts,
        comparisons: vec![],
        external: None,
        plots: vec![Plot {
            name: "surge-front".into(),
            title: "Surge front of the collapsing column".into(),
            x_label: "T = t √(2g/a) [1]".into(),
            y_label: "Z/a [1]".into(),
            log_x: false,
            log_y: false,
            series,
        }],
    })
}
