//! LAMMPS-SPH beside our SPH: the problem `vv export` writes for it, the
//! outputs `reference/lammps/sph_lammps.py` makes from it, and the
//! comparison of both codes against the same truth.
//!
//! The export is `problem.json` (the fluid, the body force, the domain, and
//! per level the spacing, h, the support 2h that LAMMPS takes as its
//! cutoff, our Verlet skin, which it takes as its own, the fixed time
//! step, the step count and the output steps) and
//! one `particles-<level>.csv` per level (`x,y,z,vx,vy,vz,density,mass,wall`,
//! shortest round-trip numbers): the same particles for both codes. The
//! outputs are `results.json` (per level: the row profiles at the output
//! steps, or the surge front, and LAMMPS's timings) and `PROVENANCE.toml`.
//!
//! LAMMPS differs from ours in its kernel (Lucy's, support h_LAMMPS = our
//! 2h), its integrator (`fix sph`) and its walls (`fix sph/stationary`:
//! wall particles at rest with continuity density, no extrapolated
//! pressure or mirrored velocity), so the two codes solve different
//! discrete problems and are compared through their errors against the
//! series or the experiment, not against each other.

use super::channel::{Setup as ChannelSetup, Solved as ChannelSolved};
use crate::case::{Case, ExternalCode};
use crate::compare::Measured;
use crate::external::Provenance;
use crate::results::{Level, OURS, Plot, Study};
use crate::verification::fields::{measured, record_order};
use serde::Deserialize;
use serde_json::json;
use std::collections::BTreeMap;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use tavi_solver::sph::wcsph::{Fluid, State};

/// What `vv` reads of LAMMPS's `results.json`.
#[derive(Debug, Deserialize)]
pub struct Results {
    pub levels: Vec<LevelOutputs>,
}

#[derive(Debug, Deserialize)]
pub struct LevelOutputs {
    pub label: String,
    pub particles: usize,
    pub steps: usize,
    pub time_step: f64,
    #[serde(default)]
    pub profiles: Vec<Profile>,
    #[serde(default)]
    pub front: Vec<Front>,
}

#[derive(Debug, Deserialize)]
pub struct Profile {
    pub time: f64,
    pub coordinate: Vec<f64>,
    pub value: Vec<f64>,
}

#[derive(Debug, Deserialize)]
pub struct Front {
    pub time: f64,
    pub position: f64,
}

/// A LAMMPS outputs folder, loaded.
pub struct Outputs {
    /// The folder as the case names it.
    pub shown: String,
    pub results: Results,
    pub provenance: Provenance,
}

impl Outputs {
    /// The case's LAMMPS outputs, when its `[external]` names LAMMPS.
    pub fn for_case(case: &Case) -> Result<Option<Self>, String> {
        let Some(spec) = case
            .external
            .as_ref()
            .filter(|e| e.code == ExternalCode::Lammps)
        else {
            return Ok(None);
        };
        let read = |name: &str| -> Result<(PathBuf, String), String> {
            let path = spec.outputs.join(name);
            std::fs::read_to_string(&path)
                .map(|t| (path.clone(), t))
                .map_err(|e| {
                    format!(
                        "{}: cannot read: {e} (regenerate with reference/lammps/regenerate.sh)",
                        path.display()
                    )
                })
        };
        let (path, text) = read("results.json")?;
        let results: Results = serde_json::from_str(&text)
            .map_err(|e| format!("{}: not a LAMMPS outputs file: {e}", path.display()))?;
        let (path, text) = read("PROVENANCE.toml")?;
        let provenance: Provenance = toml::from_str(&text)
            .map_err(|e| format!("{}: not a provenance file: {}", path.display(), e.message()))?;
        Ok(Some(Self {
            shown: spec.outputs.display().to_string(),
            results,
            provenance,
        }))
    }

    /// The outputs of level `label`.
    pub fn level(&self, label: &str) -> Option<&LevelOutputs> {
        self.results.levels.iter().find(|l| l.label == label)
    }

    /// `LAMMPS <version>`.
    pub fn code(&self) -> String {
        match self.provenance.versions.get("lammps") {
            Some(v) => format!("LAMMPS {v}"),
            None => "LAMMPS".into(),
        }
    }

    /// The code, and where and when its outputs were made.
    pub fn provenance_line(&self) -> String {
        format!(
            "{} (outputs {} of {}, by `{}`)",
            self.code(),
            self.shown,
            self.provenance.date,
            self.provenance.command
        )
    }

    /// Both codes' profile errors against the series, level by level, as
    /// a study (errors `ours` and `LAMMPS`, each with its order), the
    /// measured quantities `lammps.*`, and the profiles of the finest
    /// level both ran, both codes against the series.
    pub fn compare(
        &self,
        setup: &ChannelSetup,
        solved: &[ChannelSolved],
        m: &mut BTreeMap<String, Measured>,
    ) -> Result<(Study, Plot), String> {
        let mut levels = Vec::new();
        let mut last = None;
        for s in solved {
            let label = s.n.to_string();
            let Some(theirs) = self.level(&label) else {
                continue;
            };
            if theirs.profiles.len() != s.profiles.len() {
                return Err(format!(
                    "{}: level {label} has {} profiles, the case {} output times",
                    self.shown,
                    theirs.profiles.len(),
                    s.profiles.len()
                ));
            }
            let spacing = setup.spacing(s.n);
            let scale = setup.velocity_scale();
            let error = |profiles: &mut dyn Iterator<Item = (f64, &[f64])>| {
                profiles
                    .map(|(t, p)| {
                        p.iter()
                            .enumerate()
                            .map(|(j, u)| (u - setup.exact((j as f64 + 0.5) * spacing, t)).abs())
                            .fold(0.0, f64::max)
                    })
                    .fold(0.0, f64::max)
                    / scale
            };
            let ours = error(&mut s.profiles.iter().map(|(t, p)| (*t, p.as_slice())));
            let lammps = error(&mut theirs.profiles.iter().map(|p| (p.time, p.value.as_slice())));
            // The wall row: where a slipping wall shows.
            let wall_row = |p: &[f64], t: f64| (p[0] - setup.exact(0.5 * spacing, t)) / scale;
            let (t_end, ours_end) = s
                .profiles
                .last()
                .map(|(t, p)| (*t, p.as_slice()))
                .expect("times");
            let theirs_end = &theirs.profiles.last().expect("times").value;
            levels.push(Level {
                label: label.clone(),
                h: spacing,
                nodes: s.particles,
                elements: 0,
                dofs: s.particles,
                errors: BTreeMap::from([
                    (OURS.to_string(), ours),
                    (ExternalCode::Lammps.as_str().to_string(), lammps),
                ]),
                scalars: BTreeMap::from([
                    (
                        "ours.wall_row_error.end".to_string(),
                        wall_row(ours_end, t_end),
                    ),
                    (
                        "lammps.wall_row_error.end".to_string(),
                        wall_row(theirs_end, t_end),
                    ),
                ]),
                // Ours: LAMMPS's timings are `vv bench`'s to compare.
                effort: s.marched.effort(),
            });
            last = Some((s, theirs, ours, lammps, wall_row(theirs_end, t_end)));
        }
        let (s, theirs, ours, lammps, wall) = last
            .ok_or_else(|| format!("{}: LAMMPS ran none of the case's resolutions", self.shown))?;
        let h: Vec<f64> = levels.iter().map(|l| l.h).collect();
        let mut orders = Vec::new();
        if levels.len() >= 2 {
            let e: Vec<f64> = levels
                .iter()
                .map(|l| l.errors[ExternalCode::Lammps.as_str()])
                .collect();
            // LAMMPS's walls slip: first order (see the module header).
            orders.push(record_order(m, "lammps.profile", 1.0, &h, &e)?);
        }
        m.insert(
            "lammps.profile.max_error".into(),
            measured(lammps, "1", None, "reference-code"),
        );
        m.insert(
            "lammps.error_over_ours".into(),
            measured(lammps / ours, "1", None, "reference-code"),
        );
        m.insert(
            "lammps.wall_row_error.end".into(),
            measured(wall, "1", None, "reference-code"),
        );
        let profiles: Vec<(f64, Vec<f64>)> = theirs
            .profiles
            .iter()
            .map(|p| (p.time, p.value.clone()))
            .collect();
        let plot = super::channel::profile_plot(setup, s, Some(("LAMMPS", &profiles)));
        Ok((
            Study {
                name: "ours and LAMMPS against the series".into(),
                levels,
                orders,
                gci: vec![],
            },
            plot,
        ))
    }
}

/// The `problem.json` fields every SPH export shares.
pub fn problem(
    case: &Case,
    kind: &str,
    fluid: &Fluid,
    reduce: serde_json::Value,
    levels: Vec<serde_json::Value>,
) -> serde_json::Value {
    let eos = fluid.eos;
    let exponent = match eos {
        tavi_solver::sph::eos::Eos::Tait { exponent, .. } => exponent,
        tavi_solver::sph::eos::Eos::UsUp { .. } => f64::NAN,
    };
    json!({
        "case": case.file.name,
        "kind": kind,
        "dimension": 2,
        "fluid": {
            "density": eos.reference_density(),
            "sound_speed": fluid.sound_speed(),
            "viscosity": fluid.viscosity,
            "artificial_viscosity": fluid.artificial_viscosity,
            "tait_exponent": exponent,
        },
        "body_force": fluid.body_force,
        "domain": {
            "origin": fluid.domain.origin,
            "lengths": fluid.domain.lengths,
            "periodic": fluid.domain.periodic,
        },
        "reduce": reduce,
        "levels": levels,
    })
}

/// One level of `problem.json`, and its particle file written under `out`.
#[allow(clippy::too_many_arguments)]
pub fn level(
    out: &Path,
    label: &str,
    spacing: f64,
    fluid: &Fluid,
    state: &State,
    time_step: f64,
    steps: usize,
    output_steps: &[usize],
    bench_steps: usize,
) -> Result<serde_json::Value, String> {
    let file = format!("particles-{label}.csv");
    let mut text = String::from("x,y,z,vx,vy,vz,density,mass,wall\n");
    let w = &state.walls;
    let rho0 = fluid.eos.reference_density();
    let rows = state
        .position
        .iter()
        .zip(&state.velocity)
        .zip(state.density.iter().zip(&state.mass))
        .map(|((x, v), (r, m))| (x, v, *r, *m, 0))
        .chain(
            w.position
                .iter()
                .zip(&w.velocity)
                .zip(&w.mass)
                .map(|((x, v), m)| (x, v, rho0, *m, 1)),
        );
    for (x, v, r, m, wall) in rows {
        writeln!(
            text,
            "{:?},{:?},{:?},{:?},{:?},{:?},{r:?},{m:?},{wall}",
            x[0], x[1], x[2], v[0], v[1], v[2]
        )
        .expect("writing to a string");
    }
    let path = out.join(&file);
    crate::report::write_atomic(&path, text.as_bytes()).map_err(|e| e.to_string())?;
    Ok(json!({
        "label": label,
        "spacing": spacing,
        "smoothing_length": fluid.smoothing_length,
        "support": tavi_solver::sph::kernel::Kernel::SUPPORT * fluid.smoothing_length,
        "skin": fluid.verlet_skin(state),
        "time_step": time_step,
        "steps": steps,
        "bench_steps": bench_steps,
        "output_steps": output_steps,
        "particles": file,
        "fluid_particles": state.position.len(),
        "wall_particles": w.len(),
    }))
}

/// Steps of one `vv bench` repetition, for both codes.
pub const BENCH_STEPS: usize = 200;

/// The steps `vv bench` times for `case`: `BENCH_STEPS` for the SPH kinds
/// LAMMPS runs, none for the others.
pub fn bench_steps(case: &Case) -> Option<usize> {
    use crate::case::CaseKind;
    matches!(
        case.file.kind,
        CaseKind::SphPoiseuille | CaseKind::SphDamBreak
    )
    .then_some(BENCH_STEPS)
}

/// One level of an SPH case as LAMMPS runs it: the particles at rest, the
/// fixed time step, and the times of the outputs (the last the end).
struct Run {
    label: String,
    spacing: f64,
    fluid: Fluid,
    state: State,
    time_step: f64,
    outputs: Vec<f64>,
}

/// The kind's name and reduction in `problem.json`, and the levels LAMMPS
/// runs, of an SPH case it has a problem for.
fn runs(case: &Case) -> Result<(&'static str, serde_json::Value, Vec<Run>), String> {
    use crate::case::CaseKind;
    let err = |e: crate::case::CaseError| e.to_string();
    let run = |n: usize, spacing, (fluid, state), time_step, outputs| Run {
        label: n.to_string(),
        spacing,
        fluid,
        state,
        time_step,
        outputs,
    };
    match case.file.kind {
        CaseKind::SphPoiseuille => {
            let setup = super::channel::setup(&case.path, &case.source, &case.file).map_err(err)?;
            let runs = setup
                .resolutions
                .iter()
                .map(|&n| {
                    let initial = setup.initial(n);
                    run(
                        n,
                        setup.spacing(n),
                        initial,
                        setup.time_step(n),
                        setup.times.clone(),
                    )
                })
                .collect();
            Ok((
                "sph-poiseuille",
                json!({"profile": {"axis": 1, "component": 0}}),
                runs,
            ))
        }
        CaseKind::SphDamBreak => {
            let setup =
                super::dam_break::setup(&case.path, &case.source, &case.file).map_err(err)?;
            let times = super::dam_break::sample_times(&setup);
            let runs = setup
                .levels()
                .into_iter()
                .map(|n| {
                    let initial = setup.initial(n);
                    run(
                        n,
                        setup.spacing(n),
                        initial,
                        setup.time_step(n),
                        times.clone(),
                    )
                })
                .collect();
            Ok((
                "sph-dam-break",
                json!({"front": {"axis": 0, "floor": 0.0}}),
                runs,
            ))
        }
        other => Err(format!(
            "{}: a {} case has no LAMMPS problem",
            case.path.display(),
            other.as_str()
        )),
    }
}

/// Writes the LAMMPS problem of an SPH case under `out`: every level's
/// particles at rest, the fixed time step, the steps to the end and to
/// each output.
pub fn export(case: &Case, out: &Path) -> Result<(), String> {
    let (kind, reduce, runs) = runs(case)?;
    std::fs::create_dir_all(out).map_err(|e| format!("{}: {e}", out.display()))?;
    let mut levels = Vec::new();
    for r in &runs {
        let outputs: Vec<usize> = r
            .outputs
            .iter()
            .map(|&t| (t / r.time_step).round() as usize)
            .collect();
        let steps = *outputs.last().expect("an end");
        levels.push(level(
            out,
            &r.label,
            r.spacing,
            &r.fluid,
            &r.state,
            r.time_step,
            steps,
            &outputs,
            BENCH_STEPS,
        )?);
    }
    let fluid = &runs.first().ok_or("no levels")?.fluid;
    crate::export::write_problem(out, &problem(case, kind, fluid, reduce, levels))
}

/// `vv bench-worker` for an SPH case: level `label`'s particles at rest,
/// advanced `BENCH_STEPS` steps of the exported time step; returns the
/// particle count, the set-up time and the steps' time [s].
pub fn bench_level(case: &Case, label: &str) -> Result<(usize, f64, f64), String> {
    let start = std::time::Instant::now();
    let (_, _, runs) = runs(case)?;
    let Run {
        fluid,
        mut state,
        time_step,
        ..
    } = runs
        .into_iter()
        .find(|r| r.label == label)
        .ok_or_else(|| format!("{}: no level {label:?}", case.path.display()))?;
    let particles = state.position.len() + state.walls.len();
    let setup_s = start.elapsed().as_secs_f64();
    let solve_s = super::bench_steps(&fluid, &mut state, BENCH_STEPS, time_step)
        .map_err(|e| e.to_string())?;
    Ok((particles, setup_s, solve_s))
}
