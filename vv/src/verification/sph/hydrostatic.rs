//! The `sph-hydrostatic` case kind: a layer of liquid of depth H at rest on
//! a floor of wall particles under gravity g, periodic sideways, with a
//! free surface on top. It must stay at rest with the hydrostatic pressure
//!   p(y) = p_b + ρ0 g (H − y),
//! the test that the wall pressure extrapolation (Adami et al. 2012,
//! eq. 27) holds the fluid against the body force: walls that push too
//! little let the liquid sink into them, too much lift it, and either sets
//! it moving.
//!
//! The layer starts at its hydrostatic density, ρ = ρ(p(y)) by the
//! equation of state; it then settles from the discrete imbalance (the
//! free surface's truncated kernel) by acoustic waves that the bulk
//! viscosity damps. Measured on each level at the end: the pressure along
//! a vertical line probe against p(y), relative to ρ0 g H, below the top
//! 2h (where the probe's support leaves the liquid); and the stillness,
//! the largest speed over the run relative to the free-fall speed √(gH).

use super::{
    FluidParams, Marched, Snapshot, WALL_LAYERS, fluid_params, march, walls, write_series,
};
use crate::case::{Case, CaseError, CaseFile};
use crate::compare::Measured;
use crate::results::{Level, Plot, PlotSeries, SeriesStyle, Study};
use crate::run::Outcome;
use crate::units::Dimension;
use crate::verification::fields::{measured, own_table, record_level_order};
use serde::Deserialize;
use std::collections::BTreeMap;
use std::path::Path;
use tavi_solver::sph::kernel::Kernel;
use tavi_solver::sph::lattice::cell_centres;
use tavi_solver::sph::neighbours::Domain;
use tavi_solver::sph::probes::{line, sample};
use tavi_solver::sph::wcsph::{Fluid, State};
use toml::Spanned;

/// The `[column]` table.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ColumnSpec {
    /// H.
    pub depth: Spanned<String>,
    /// The periodic cell's width.
    pub width: Spanned<String>,
    pub gravity: Spanned<String>,
    /// Particles over the depth, coarse to fine.
    pub resolutions: Spanned<Vec<usize>>,
    /// How long the layer is watched.
    pub end_time: Spanned<String>,
}

#[derive(Clone, Debug, PartialEq)]
pub struct Setup {
    pub fluid: FluidParams,
    pub depth: f64,
    pub width: f64,
    pub gravity: f64,
    pub resolutions: Vec<usize>,
    pub end_time: f64,
}

pub fn setup(path: &Path, source: &str, file: &CaseFile) -> Result<Setup, CaseError> {
    let (spec, f) = own_table(
        path,
        source,
        file,
        "column",
        file.column.as_ref(),
        "depth, width, gravity, resolutions, end_time",
    )?;
    let fluid = fluid_params(path, source, file)?;
    let depth = f.positive(&spec.depth, "depth", Dimension::LENGTH)?;
    let width = f.positive(&spec.width, "width", Dimension::LENGTH)?;
    let resolutions = f.resolutions(&spec.resolutions, 2, (8, 200), "over the depth")?;
    // The periodic cell must hold the support on the coarsest level.
    if width < 4.0 * fluid.smoothing_ratio * depth / resolutions[0] as f64 {
        return f.error(
            Some(spec.width.span()),
            "width",
            "expected a width of at least twice the kernel support 2h on the coarsest level".into(),
        );
    }
    Ok(Setup {
        fluid,
        depth,
        width,
        gravity: f.positive(&spec.gravity, "gravity", Dimension([0, 1, -2]))?,
        resolutions,
        end_time: f.positive(&spec.end_time, "end_time", Dimension::TIME)?,
    })
}

impl Setup {
    /// p(y) = p_b + ρ0 g (H − y).
    pub fn pressure(&self, y: f64) -> f64 {
        let rho0 = self.fluid.density();
        self.fluid.eos.pressure(rho0, 0.0) + rho0 * self.gravity * (self.depth - y)
    }

    /// The layer at rest, n particles over the depth.
    pub fn initial(&self, n: usize) -> (Fluid, State) {
        let d = self.depth / n as f64;
        let rho0 = self.fluid.density();
        let columns = (self.width / d).round() as usize;
        let width = columns as f64 * d;
        let layers = WALL_LAYERS as f64 * d;
        let floor = cell_centres([0.0, -layers], [columns, WALL_LAYERS], d);
        let position = cell_centres([0.0, 0.0], [columns, n], d);
        let density = position
            .iter()
            .map(|x| self.fluid.eos.density(self.pressure(x[1])))
            .collect();
        let state = super::fluid_state(position, density, rho0, d, walls(floor, [0.0; 3], rho0, d));
        let domain = Domain {
            origin: [0.0, -layers, -1.0],
            lengths: [width, 2.0 * self.depth + layers, 2.0],
            periodic: [true, false, false],
        };
        (
            self.fluid.fluid(d, domain, [0.0, -self.gravity, 0.0], true),
            state,
        )
    }
}

pub struct Solved {
    pub n: usize,
    pub particles: usize,
    /// (y, p) along the probe at the end.
    pub profile: Vec<(f64, f64)>,
    /// (t, max |v|) over the run.
    pub speed: Vec<(f64, f64)>,
    pub snapshots: Vec<Snapshot>,
    pub marched: Marched,
}

/// Samples of the speed history.
const SAMPLES: usize = 50;

pub fn solve(setup: &Setup, n: usize, progress: &dyn Fn(&str)) -> Result<Solved, String> {
    let (fluid, mut state) = setup.initial(n);
    let particles = state.position.len() + state.walls.len();
    let times: Vec<f64> = (1..=SAMPLES)
        .map(|k| setup.end_time * k as f64 / SAMPLES as f64)
        .collect();
    let top = setup.depth - Kernel::SUPPORT * fluid.smoothing_length;
    let x = 0.5 * setup.width;
    let points = line([x, 0.0, 0.0], [x, top, 0.0], 41);
    let (mut profile, mut speed, mut snapshots) = (Vec::new(), Vec::new(), Vec::new());
    let marched = march(&fluid, &mut state, &times, progress, |s, e| {
        let fastest = s
            .velocity
            .iter()
            .map(|v| (v[0] * v[0] + v[1] * v[1]).sqrt())
            .fold(0.0, f64::max);
        speed.push((s.time, fastest));
        if speed.len() % 10 == 0 {
            snapshots.push(Snapshot::of(s, e));
        }
        if speed.len() == SAMPLES {
            profile = points
                .iter()
                .zip(sample(&fluid, s, e, &points))
                .filter_map(|(p, at)| at.map(|at| (p[1], at.pressure)))
                .collect();
        }
    })
    .map_err(|e| format!("{n} particles over the depth: {e}"))?;
    Ok(Solved {
        n,
        particles,
        profile,
        speed,
        snapshots,
        marched,
    })
}

pub fn run(case: &Case, out_dir: &Path, progress: &dyn Fn(&str)) -> Result<Outcome, CaseError> {
    let setup = setup(&case.path, &case.source, &case.file)?;
    let fail = |e: String| CaseError::new(&case.path, "", None, e);
    let scale_p = setup.fluid.density() * setup.gravity * setup.depth;
    let scale_v = (setup.gravity * setup.depth).sqrt();
    let mut levels = Vec::new();
    let mut solved = Vec::new();
    for &n in &setup.resolutions {
        let tell = |m: &str| progress(&format!("{n} over the depth: {m}"));
        let s = solve(&setup, n, &tell).map_err(fail)?;
        let error = s
            .profile
            .iter()
            .map(|(y, p)| (p - setup.pressure(*y)).abs())
            .fold(0.0, f64::max)
            / scale_p;
        let stillness = s.speed.iter().map(|v| v.1).fold(0.0, f64::max) / scale_v;
        levels.push(Level {
            label: n.to_string(),
            h: setup.depth / n as f64,
            nodes: s.particles,
            elements: 0,
            dofs: s.particles,
            errors: BTreeMap::from([("pressure".to_string(), error)]),
            scalars: BTreeMap::from([("speed_max".to_string(), stillness)]),
            effort: s.marched.effort(),
        });
        solved.push(s);
    }
    let mut m: BTreeMap<String, Measured> = BTreeMap::new();
    let orders = vec![record_level_order(&mut m, &levels, "pressure", 1.0).map_err(fail)?];
    let finest = solved.last().expect("levels");
    let last = levels.last().expect("levels");
    m.insert(
        "speed_max.finest".into(),
        measured(last.scalars["speed_max"], "1", None, "analytic"),
    );
    let end_speed = finest.speed.last().map_or(f64::NAN, |v| v.1) / scale_v;
    m.insert(
        "speed_end.finest".into(),
        measured(end_speed, "1", None, "analytic"),
    );
    let quantities = case.judge(&m)?;
    let artifacts = write_series(
        case,
        out_dir,
        &finest.n.to_string(),
        &finest.snapshots,
        "the layer every fifth of the run: velocity, pressure, density, wall flag",
    )
    .map_err(fail)?;
    let depth = setup.depth;
    let plots = vec![
        Plot {
            name: "pressure-profile".into(),
            title: format!("Pressure along the centre line at t = {} s", setup.end_time),
            x_label: "(p − p_b) / (ρ0 g H) [1]".into(),
            y_label: "y / H [1]".into(),
            log_x: false,
            log_y: false,
            series: std::iter::once(PlotSeries {
                label: "hydrostatic".into(),
                x: vec![1.0, 0.0],
                y: vec![0.0, 1.0],
                style: SeriesStyle::Line,
            })
            .chain(solved.iter().map(|s| {
                PlotSeries {
                    label: format!("SPH probe, {} over the depth", s.n),
                    x: s.profile
                        .iter()
                        .map(|(_, p)| (p - setup.pressure(depth)) / scale_p)
                        .collect(),
                    y: s.profile.iter().map(|(y, _)| y / depth).collect(),
                    style: SeriesStyle::Points,
                }
            }))
            .collect(),
        },
        Plot {
            name: "stillness".into(),
            title: "Largest particle speed over time".into(),
            x_label: "t [s]".into(),
            y_label: "max |v| / √(gH) [1]".into(),
            log_x: false,
            log_y: true,
            series: solved
                .iter()
                .map(|s| PlotSeries {
                    label: format!("{} over the depth", s.n),
                    x: s.speed.iter().map(|v| v.0).collect(),
                    y: s.speed.iter().map(|v| v.1 / scale_v).collect(),
                    style: SeriesStyle::Points,
                })
                .collect(),
        },
    ];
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
        plots,
    })
}
