//! The `pbd-batch` case kind: the paper's use, many placements of one
//! valve in one aorta, each a domain for CFD.
//!
//! The placements are drawn from a seed (ChaCha8): rotation about t and
//! tilt against it uniform in their ranges, the offset uniform over a disc
//! in the normal–binormal plane, all at the automatic position (the
//! sewing ring at the narrowest section). Explicit placements
//! (`[[deployment.batch.extra]]`) follow the drawn ones. The placements run
//! in parallel; each one that fails is recorded with its error and the
//! rest carry on. Every domain is checked as in `pbd-deployment`; the
//! batch reports how many are valid, the worst of each check, and the
//! time per domain. A scaling study deploys the automatic placement in
//! the parametric aorta at each `resolutions` (vertices per ring) and
//! times it against the wall's vertex count.

use super::deployment::{deploy_and_check, resolve};
use super::{PlacementSpec, Scene, build_valve, picture, scene, spec, valve_params, write_domain};
use crate::case::{Case, CaseError};
use crate::compare::Measured;
use crate::results::{Effort, Level, Plot, PlotSeries, SeriesStyle, Study};
use crate::run::Outcome;
use crate::verification::fields::measured;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rayon::prelude::*;
use serde::Deserialize;
use std::collections::BTreeMap;
use std::fmt::Write as _;
use std::path::Path;
use std::time::Instant;
use tavi_solver::anatomy::aorta::generate;
use tavi_solver::pbd::deploy::{Deployed, Validity};
use tavi_solver::pbd::placement::Placement;
use toml::Spanned;

/// `[deployment.batch]`.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct BatchSpec {
    /// Placements drawn.
    pub count: Spanned<usize>,
    pub seed: u64,
    /// [low, high] of the rotation about t and the tilt, degrees.
    pub rotation_degrees: Spanned<[f64; 2]>,
    pub tilt_degrees: Spanned<[f64; 2]>,
    /// Radius of the disc the offset is drawn from.
    pub offset: Spanned<String>,
    /// Vertices per ring of the scaling study's parametric aortas.
    #[serde(default)]
    pub resolutions: Vec<usize>,
    /// Domains pictured (default 4).
    pub pictures: Option<usize>,
    #[serde(default)]
    pub extra: Vec<PlacementSpec>,
}

/// A placement to deploy: its label, the placement (or why it has none)
/// and the valve size it asks for instead of the case's.
type Job = (String, Result<Placement, String>, Option<Spanned<String>>);

/// One placement's outcome.
struct Row {
    label: String,
    placement: Option<Placement>,
    size: f64,
    result: Result<(Deployed, Validity, f64), String>,
}

pub fn run(case: &Case, out: &Path, progress: &dyn Fn(&str)) -> Result<Outcome, CaseError> {
    let scene = scene(&case.path, &case.source, &case.file)?;
    let (spec, f) = spec(&case.path, &case.source, &case.file)?;
    let fail = |e: String| CaseError::new(&case.path, "", None, e);
    let batch = spec.batch.as_ref().ok_or_else(|| {
        fail("deployment.batch: a pbd-batch case needs a [deployment.batch] table (count, seed, rotation_degrees, tilt_degrees, offset)".into())
    })?;
    let count = f.count_in(&batch.count, "batch.count", 1, 100_000)?;
    let range = |r: &Spanned<[f64; 2]>, field: &str| {
        let [a, b] = *r.get_ref();
        if a.is_finite() && b.is_finite() && a <= b {
            Ok([a.to_radians(), b.to_radians()])
        } else {
            f.error(
                Some(r.span()),
                field,
                format!("expected [low, high] degrees with low ≤ high, found [{a}, {b}]"),
            )
        }
    };
    let rotation = range(&batch.rotation_degrees, "batch.rotation_degrees")?;
    let tilt = range(&batch.tilt_degrees, "batch.tilt_degrees")?;
    let offset = f.non_negative(
        &batch.offset,
        "batch.offset",
        crate::units::Dimension::LENGTH,
    )?;
    let valve = build_valve(&f, &scene.valve, &spec.valve.size)?;
    let base = resolve(&scene, &f, &PlacementSpec::automatic(), &valve)
        .map_err(|e| fail(format!("the automatic placement: {e}")))?;

    // Drawn in order from one stream, so the batch is a function of the seed.
    let mut rng = ChaCha8Rng::seed_from_u64(batch.seed);
    let mut jobs: Vec<Job> = (0..count)
        .map(|i| {
            let r = offset * rng.random::<f64>().sqrt();
            let phi = std::f64::consts::TAU * rng.random::<f64>();
            let p = Placement {
                s: base.s,
                rotation: rotation[0] + (rotation[1] - rotation[0]) * rng.random::<f64>(),
                tilt: tilt[0] + (tilt[1] - tilt[0]) * rng.random::<f64>(),
                offset: [r * phi.cos(), r * phi.sin()],
            };
            (format!("drawn {i}"), Ok(p), None)
        })
        .collect();
    for (i, extra) in batch.extra.iter().enumerate() {
        jobs.push((
            format!("extra {i}"),
            resolve(&scene, &f, extra, &valve),
            extra.size.clone(),
        ));
    }
    progress(&format!(
        "{} placements, {} wall vertices",
        jobs.len(),
        scene.aorta.wall.n_vertices()
    ));
    let start = Instant::now();
    let rows: Vec<Row> = jobs
        .into_par_iter()
        .map(|(label, placement, size)| {
            let sized = match &size {
                Some(s) => valve_params(&f, s, spec.valve.around.as_ref())
                    .and_then(|p| build_valve(&f, &p, s))
                    .map_err(|e| e.to_string()),
                None => Ok(valve.clone()),
            };
            let size_m = sized.as_ref().map_or(f64::NAN, |v| v.size);
            let result = match (&placement, &sized) {
                (Ok(p), Ok(v)) => deploy_and_check(&scene, v, p),
                (Err(e), _) | (_, Err(e)) => Err(e.clone()),
            };
            Row {
                label,
                placement: placement.ok(),
                size: size_m,
                result,
            }
        })
        .collect();
    let batch_seconds = start.elapsed().as_secs_f64();
    let tolerance = 1e-9 * valve.size;
    let valid = |r: &Row| matches!(&r.result, Ok((_, v, _)) if v.is_valid(tolerance));
    let drawn = &rows[..count];
    let mut m: BTreeMap<String, Measured> = BTreeMap::new();
    let exact = |x: f64| measured(x, "1", None, "analytic");
    m.insert(
        "batch.valid".into(),
        exact(drawn.iter().filter(|r| valid(r)).count() as f64),
    );
    m.insert(
        "batch.failed".into(),
        exact(drawn.iter().filter(|r| r.result.is_err()).count() as f64),
    );
    m.insert(
        "extra.valid".into(),
        exact(rows[count..].iter().filter(|r| valid(r)).count() as f64),
    );
    m.insert(
        "extra.failed".into(),
        exact(rows[count..].iter().filter(|r| r.result.is_err()).count() as f64),
    );
    let checked: Vec<(&Deployed, &Validity)> = drawn
        .iter()
        .filter_map(|r| r.result.as_ref().ok().map(|(d, v, _)| (d, v)))
        .collect();
    let worst = |key: &dyn Fn(&Deployed, &Validity) -> f64, largest: bool| {
        let values = checked.iter().map(|(d, v)| key(d, v));
        if largest {
            values.fold(f64::NEG_INFINITY, f64::max)
        } else {
            values.fold(f64::INFINITY, f64::min)
        }
    };
    let margin = scene.settings.xpbd.margin;
    m.insert(
        "batch.worst_clearance".into(),
        exact(worst(&|_, v| v.clearance / margin, false)),
    );
    m.insert(
        "batch.worst_gap".into(),
        exact(worst(
            &|d, v| v.sewing_gap / d.rest.mean_edge_length(),
            true,
        )),
    );
    m.insert(
        "batch.worst_strain".into(),
        exact(worst(&|_, v| v.largest_strain, true)),
    );
    m.insert(
        "batch.worst_decay".into(),
        exact(worst(&|_, v| v.decay, true)),
    );
    m.insert(
        "batch.intersections".into(),
        exact(checked.iter().map(|(_, v)| v.intersections).sum::<usize>() as f64),
    );
    let quantities = case.judge(&m)?;

    let stem = crate::report::file_safe(&case.file.name);
    let mut artifacts = vec![write_table(out, &stem, &rows, tolerance).map_err(fail)?];
    let pictured: Vec<(&Deployed, String)> = drawn
        .iter()
        .filter_map(|r| {
            let (d, _, _) = r.result.as_ref().ok()?;
            let p = r.placement?;
            Some((
                d,
                format!(
                    "{}: rotation {:.0}°, tilt {:.1}°",
                    r.label,
                    p.rotation.to_degrees(),
                    p.tilt.to_degrees()
                ),
            ))
        })
        .take(batch.pictures.unwrap_or(4))
        .collect();
    if let Some((first, _)) = pictured.first() {
        artifacts.extend(write_domain(out, &format!("{stem}-first"), first).map_err(fail)?);
        let panels: Vec<(&Deployed, &str)> =
            pictured.iter().map(|(d, l)| (*d, l.as_str())).collect();
        artifacts.push(picture::write(out, &stem, &panels).map_err(fail)?);
    }

    let times: Vec<f64> = rows
        .iter()
        .filter_map(|r| r.result.as_ref().ok().map(|x| x.2))
        .collect();
    let mut studies = vec![];
    let mut plots = vec![];
    let scaling = scaling(&scene, &valve, &base, &batch.resolutions, progress).map_err(fail)?;
    let per_domain = batch_seconds / rows.len() as f64;
    progress(&format!(
        "{} domains in {batch_seconds:.2} s: {per_domain:.3} s per domain on {} threads",
        rows.len(),
        rayon::current_num_threads()
    ));
    if !scaling.is_empty() {
        plots.push(Plot {
            name: "time-per-domain".into(),
            title: "Time per domain against the wall's vertex count".into(),
            x_label: "wall vertices [1]".into(),
            y_label: "time per domain [s]".into(),
            log_x: true,
            log_y: true,
            series: vec![
                PlotSeries {
                    label: "one domain, automatic placement (one thread)".into(),
                    x: scaling.iter().map(|l| l.nodes as f64).collect(),
                    y: scaling.iter().map(|l| l.effort.total_s).collect(),
                    style: SeriesStyle::Points,
                },
                PlotSeries {
                    label: format!(
                        "the batch: wall time / domains, {} threads",
                        rayon::current_num_threads()
                    ),
                    x: vec![scene.aorta.wall.n_vertices() as f64],
                    y: vec![per_domain],
                    style: SeriesStyle::Points,
                },
            ],
        });
        studies.push(Study {
            name: "time-per-domain".into(),
            levels: scaling,
            orders: vec![],
            gci: vec![],
        });
    }
    let checked_rows: Vec<(usize, &Validity)> = drawn
        .iter()
        .enumerate()
        .filter_map(|(i, r)| r.result.as_ref().ok().map(|(_, v, _)| (i, v)))
        .collect();
    plots.push(Plot {
        name: "domain-checks".into(),
        title: "The checks of each domain of the batch".into(),
        x_label: "placement [1]".into(),
        y_label: "value [1]".into(),
        log_x: false,
        log_y: false,
        series: vec![
            PlotSeries {
                label: "clearance / margin (≥ 0: no wall vertex inside the valve)".into(),
                x: checked_rows.iter().map(|(i, _)| *i as f64).collect(),
                y: checked_rows
                    .iter()
                    .map(|(_, v)| v.clearance / margin)
                    .collect(),
                style: SeriesStyle::Points,
            },
            PlotSeries {
                label: "largest edge strain".into(),
                x: checked_rows.iter().map(|(i, _)| *i as f64).collect(),
                y: checked_rows.iter().map(|(_, v)| v.largest_strain).collect(),
                style: SeriesStyle::Points,
            },
            PlotSeries {
                label: "decay: displacement at the region's rim / largest".into(),
                x: checked_rows.iter().map(|(i, _)| *i as f64).collect(),
                y: checked_rows.iter().map(|(_, v)| v.decay).collect(),
                style: SeriesStyle::Points,
            },
        ],
    });
    plots.push(Plot {
        name: "domain-times".into(),
        title: "Time of each domain of the batch".into(),
        x_label: "placement [1]".into(),
        y_label: "time [s]".into(),
        log_x: false,
        log_y: false,
        series: vec![PlotSeries {
            label: format!(
                "{} domains, {} wall vertices",
                times.len(),
                scene.aorta.wall.n_vertices()
            ),
            x: (0..times.len()).map(|i| i as f64).collect(),
            y: times,
            style: SeriesStyle::Points,
        }],
    });
    Ok(Outcome {
        quantities,
        studies,
        artifacts,
        comparisons: vec![],
        external: None,
        plots,
    })
}

/// The automatic placement deployed in the parametric aorta at each
/// resolution, timed.
fn scaling(
    scene: &Scene,
    valve: &tavi_solver::pbd::valve::Valve,
    placement: &Placement,
    resolutions: &[usize],
    progress: &dyn Fn(&str),
) -> Result<Vec<Level>, String> {
    let Some(params) = &scene.parametric else {
        return if resolutions.is_empty() {
            Ok(vec![])
        } else {
            Err("deployment.batch.resolutions: the scaling study needs the parametric aorta".into())
        };
    };
    let mut levels = Vec::new();
    for &around in resolutions {
        let built = generate(&params.clone().with_resolution(around))
            .map_err(|e| format!("{around} per ring: {e}"))?;
        let aorta = super::Aorta {
            fixed: built.inlet.iter().chain(&built.outlet).copied().collect(),
            wall: built.wall,
            centreline: built.centreline,
            source: format!("parametric, {around} per ring"),
        };
        let n = aorta.wall.n_vertices();
        progress(&format!("scaling: {around} per ring, {n} vertices"));
        let at = Scene {
            aorta,
            ..scene.clone()
        };
        let (deployed, validity, seconds) = deploy_and_check(&at, valve, placement)
            .map_err(|e| format!("{around} per ring: {e}"))?;
        levels.push(Level {
            label: format!("{around} per ring"),
            h: deployed.rest.mean_edge_length(),
            nodes: n,
            elements: deployed.rest.n_triangles(),
            dofs: 3 * deployed.free,
            errors: BTreeMap::new(),
            scalars: BTreeMap::from([
                ("clearance".to_string(), validity.clearance),
                ("intersections".to_string(), validity.intersections as f64),
            ]),
            effort: Effort {
                linear_solver: "XPBD, Gauss–Seidel".into(),
                iterations: Some(
                    deployed.steps * scene.settings.xpbd.substeps * scene.settings.xpbd.iterations,
                ),
                solve_s: seconds,
                total_s: seconds,
                ..Effort::default()
            },
        });
    }
    Ok(levels)
}

/// `<case>-batch.csv`: one row per placement with its checks or its error,
/// written to a temporary file and renamed.
fn write_table(
    out: &Path,
    stem: &str,
    rows: &[Row],
    tolerance: f64,
) -> Result<crate::results::Artifact, String> {
    let mut text = String::from(
        "placement,s,rotation_deg,tilt_deg,offset_n_mm,offset_b_mm,size_mm,status,seconds,wall_vertices,clearance_mm,sewing_gap_mm,largest_strain,decay,intersections,error\n",
    );
    for r in rows {
        let (s, rot, tilt, on, ob) =
            r.placement
                .map_or((f64::NAN, f64::NAN, f64::NAN, f64::NAN, f64::NAN), |p| {
                    (
                        p.s,
                        p.rotation.to_degrees(),
                        p.tilt.to_degrees(),
                        p.offset[0] * 1e3,
                        p.offset[1] * 1e3,
                    )
                });
        let _ = write!(
            text,
            "{},{s:.6},{rot:.3},{tilt:.3},{on:.4},{ob:.4},{:.2},",
            r.label,
            r.size * 1e3
        );
        match &r.result {
            Ok((d, v, seconds)) => {
                let status = if v.is_valid(tolerance) {
                    "valid"
                } else {
                    "invalid"
                };
                let topology = v.topology.as_ref().map_or(String::new(), |e| e.to_string());
                let _ = writeln!(
                    text,
                    "{status},{seconds:.4},{},{:.5},{:.5},{:.5},{:.5},{},{}",
                    d.wall.n_vertices(),
                    v.clearance * 1e3,
                    v.sewing_gap * 1e3,
                    v.largest_strain,
                    v.decay,
                    v.intersections,
                    quote(&topology)
                );
            }
            Err(e) => {
                let _ = writeln!(text, "failed,,,,,,,,{}", quote(e));
            }
        }
    }
    let name = format!("{stem}-batch.csv");
    crate::report::write_atomic(&out.join(&name), text.as_bytes()).map_err(|e| e.to_string())?;
    Ok(crate::results::Artifact {
        kind: "csv".into(),
        path: name,
        description: "every placement: its parameters, checks and time, or its error".into(),
    })
}

fn quote(s: &str) -> String {
    format!("\"{}\"", s.replace('"', "\"\""))
}
