//! The `pbd-chain` case kind: XPBD against an analytic static solution.
//!
//! A chain of n particles of mass m hangs from a fixed one under gravity
//! g, each link a distance constraint of rest length L0 and compliance
//! α = 1/k. At rest link j (counted from the top) carries the weight of
//! the n − j + 1 particles below it, so the tip hangs at
//!
//! ```text
//! z_tip = −n L0 − m g n (n + 1) / (2k).
//! ```
//!
//! The chain is released from its unstretched shape and run with damping
//! until it is still. Two studies: one Gauss–Seidel pass per substep over
//! more and more substeps (Macklin et al. 2019: the error of the small
//! steps falls as Δt², order 2 in the substep), and more passes with one
//! substep (a converged step is implicit Euler, whose fixed point is the
//! static solution itself, so the error falls to round-off).

use crate::case::{Case, CaseError, CaseFile};
use crate::compare::Measured;
use crate::results::{Effort, Level, Plot, PlotSeries, SeriesStyle, Study};
use crate::run::Outcome;
use crate::units::Dimension;
use crate::verification::fields::{measured, own_table, record_level_order};
use nalgebra::{Point3, Vector3};
use serde::Deserialize;
use std::collections::BTreeMap;
use std::path::Path;
use std::time::Instant;
use tavi_solver::pbd::xpbd::{
    Compliance, Constraints, Distance, Particles, Settings, Workspace, step,
};
use toml::Spanned;

/// The `[chain]` table.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ChainSpec {
    /// n, the hanging particles.
    pub links: Spanned<usize>,
    pub mass: Spanned<String>,
    /// k = 1/α.
    pub stiffness: Spanned<String>,
    pub rest_length: Spanned<String>,
    pub gravity: Spanned<String>,
    /// The step (a frame) that substeps divide.
    pub time_step: Spanned<String>,
    /// Substeps of the first study (one pass each), coarse to fine.
    pub substeps: Spanned<Vec<usize>>,
    /// Passes per step of the second study (one substep).
    pub passes: Spanned<Vec<usize>>,
    /// Steps run, enough for the damped chain to come to rest.
    pub steps: Spanned<usize>,
}

#[derive(Clone, Debug, PartialEq)]
pub struct Setup {
    pub links: usize,
    pub mass: f64,
    pub stiffness: f64,
    pub rest_length: f64,
    pub gravity: f64,
    pub time_step: f64,
    pub substeps: Vec<usize>,
    pub passes: Vec<usize>,
    pub steps: usize,
}

pub fn setup(path: &Path, source: &str, file: &CaseFile) -> Result<Setup, CaseError> {
    let (spec, f) = own_table(
        path,
        source,
        file,
        "chain",
        file.chain.as_ref(),
        "links, mass, stiffness, rest_length, gravity, time_step, substeps, passes, steps",
    )?;
    let increasing = |s: &Spanned<Vec<usize>>, field: &str| {
        let v = s.get_ref();
        if v.len() < 2 || v[0] < 1 || v.windows(2).any(|w| w[1] <= w[0]) {
            return f.error(
                Some(s.span()),
                field,
                format!("expected two or more increasing counts, from 1, found {v:?}"),
            );
        }
        Ok(v.clone())
    };
    Ok(Setup {
        links: f.count_in(&spec.links, "links", 1, 10_000)?,
        mass: f.positive(&spec.mass, "mass", Dimension::MASS)?,
        stiffness: f.positive(&spec.stiffness, "stiffness", Dimension([1, 0, -2]))?,
        rest_length: f.positive(&spec.rest_length, "rest_length", Dimension::LENGTH)?,
        gravity: f.positive(&spec.gravity, "gravity", Dimension([0, 1, -2]))?,
        time_step: f.positive(&spec.time_step, "time_step", Dimension::TIME)?,
        substeps: increasing(&spec.substeps, "substeps")?,
        passes: increasing(&spec.passes, "passes")?,
        steps: f.count_in(&spec.steps, "steps", 1, 10_000_000)?,
    })
}

impl Setup {
    /// m g n (n + 1) / (2k): the tip's static drop below the unstretched
    /// chain.
    pub fn stretch(&self) -> f64 {
        let n = self.links as f64;
        self.mass * self.gravity * n * (n + 1.0) / (2.0 * self.stiffness)
    }

    /// |z_tip − z_exact| / stretch after the run, and the run's effort.
    pub fn tip_error(&self, substeps: usize, passes: usize) -> (f64, Effort) {
        let n = self.links;
        let x = (0..=n)
            .map(|i| Point3::new(0.0, 0.0, -(i as f64) * self.rest_length))
            .collect();
        let free: Vec<bool> = (0..=n).map(|i| i > 0).collect();
        let mut particles = Particles::at_rest(x, &vec![self.mass; n + 1], &free);
        let constraints = Constraints {
            distance: (0..n)
                .map(|i| Distance {
                    ends: [i, i + 1],
                    rest: self.rest_length,
                })
                .collect(),
            bending: vec![],
            area: vec![],
            attachment: vec![],
            compliance: Compliance {
                distance: 1.0 / self.stiffness,
                bending: 0.0,
                area: 0.0,
                attachment: 0.0,
            },
        };
        // The same damping per step whatever the substeps.
        let settings = Settings {
            time_step: self.time_step,
            substeps,
            iterations: passes,
            damping: 0.02 / substeps as f64,
            margin: 0.0,
        };
        let weight = Vector3::new(0.0, 0.0, -self.mass * self.gravity);
        let gravity = |_: &Particles, f: &mut [Vector3<f64>]| f.fill(weight);
        let mut workspace = Workspace::default();
        let start = Instant::now();
        for _ in 0..self.steps {
            step(
                &mut particles,
                &constraints,
                &gravity,
                None,
                &settings,
                &mut workspace,
            )
            .expect("a chain under gravity stays finite");
        }
        let exact = -(n as f64) * self.rest_length - self.stretch();
        let error = (particles.position[n].z - exact).abs() / self.stretch();
        let effort = Effort {
            linear_solver: format!("XPBD, {passes} Gauss–Seidel pass(es) per substep"),
            iterations: Some(self.steps * substeps * passes),
            solve_s: start.elapsed().as_secs_f64(),
            total_s: start.elapsed().as_secs_f64(),
            ..Effort::default()
        };
        (error, effort)
    }
}

pub fn run(case: &Case, _out: &Path, progress: &dyn Fn(&str)) -> Result<Outcome, CaseError> {
    let setup = setup(&case.path, &case.source, &case.file)?;
    let fail = |e: String| CaseError::new(&case.path, "", None, e);
    let level = |label: String, h: f64, error: f64, effort: Effort| Level {
        label,
        h,
        nodes: setup.links + 1,
        elements: setup.links,
        dofs: 3 * setup.links,
        errors: BTreeMap::from([("tip".to_string(), error)]),
        scalars: BTreeMap::new(),
        effort,
    };
    let mut substep_levels = Vec::new();
    for &s in &setup.substeps {
        progress(&format!("{s} substeps"));
        let (e, effort) = setup.tip_error(s, 1);
        substep_levels.push(level(
            format!("{s} substeps"),
            setup.time_step / s as f64,
            e,
            effort,
        ));
    }
    let mut pass_levels = Vec::new();
    for &k in &setup.passes {
        progress(&format!("{k} passes"));
        let (e, effort) = setup.tip_error(1, k);
        pass_levels.push(level(format!("{k} passes"), 1.0 / k as f64, e, effort));
    }
    let mut m: BTreeMap<String, Measured> = BTreeMap::new();
    let orders = vec![record_level_order(&mut m, &substep_levels, "tip", 2.0).map_err(fail)?];
    let most = pass_levels.last().expect("two or more pass counts");
    m.insert(
        "tip.rel_error.most_passes".into(),
        measured(most.errors["tip"], "1", None, "analytic"),
    );
    let quantities = case.judge(&m)?;
    let series = |levels: &[Level], x: &dyn Fn(&Level) -> f64, label: &str| PlotSeries {
        label: label.into(),
        x: levels.iter().map(x).collect(),
        y: levels.iter().map(|l| l.errors["tip"]).collect(),
        style: SeriesStyle::Points,
    };
    let plots = vec![
        Plot {
            name: "substeps".into(),
            title: "Tip error against the substep, one pass each".into(),
            x_label: "substep Δt/n [s]".into(),
            y_label: "|z_tip − z_exact| / (m g n(n+1)/2k) [1]".into(),
            log_x: true,
            log_y: true,
            series: vec![series(&substep_levels, &|l| l.h, "XPBD")],
        },
        Plot {
            name: "passes".into(),
            title: "Tip error against the Gauss–Seidel passes, one substep".into(),
            x_label: "passes per step [1]".into(),
            y_label: "|z_tip − z_exact| / (m g n(n+1)/2k) [1]".into(),
            log_x: true,
            log_y: true,
            series: vec![series(&pass_levels, &|l| 1.0 / l.h, "XPBD")],
        },
    ];
    Ok(Outcome {
        quantities,
        studies: vec![
            Study {
                name: "substeps".into(),
                levels: substep_levels,
                orders,
                gci: vec![],
            },
            Study {
                name: "passes".into(),
                levels: pass_levels,
                orders: vec![],
                gci: vec![],
            },
        ],
        artifacts: vec![],
        comparisons: vec![],
        external: None,
        plots,
    })
}
