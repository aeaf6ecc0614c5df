//! The `pbd-deployment` case kind: one valve deployed in one aorta, with
//! the checks its CFD domain must pass.
//!
//! Measured after the deployment (`tavi_solver::pbd::deploy::validate`):
//! - `domain.topology_errors`: 0 when the joined surface is closed,
//!   manifold and consistently oriented (1 otherwise, the error named);
//! - `domain.intersections`: triangle pairs of the domain that intersect;
//! - `wall.clearance`: the smallest signed distance of a wall vertex from
//!   the valve, over the contact margin δ (≥ 0: none inside);
//! - `sewing.gap`: the largest distance between a loop vertex and its wall
//!   vertex before the join, over the wall's mean edge length;
//! - `wall.largest_strain`: max |l/L − 1| over the wall's edges;
//! - `wall.decay`: the largest displacement in the outer quarter of the
//!   simulated region over the largest anywhere;
//! - `wall.residual_motion`: the largest motion of a particle in the last
//!   settling step over the mean edge length, how still the wall ended.

use super::{Scene, build_valve, picture, placement, scene, spec, write_domain};
use crate::case::{Case, CaseError};
use crate::compare::Measured;
use crate::results::{Plot, PlotSeries, SeriesStyle};
use crate::run::Outcome;
use crate::verification::fields::{Fields, measured};
use std::collections::BTreeMap;
use std::path::Path;
use std::time::Instant;
use tavi_solver::pbd::collision::SurfaceRays;
use tavi_solver::pbd::deploy::{Deployed, Validity, deploy, validate};
use tavi_solver::pbd::placement::{Placement, radius_at};
use tavi_solver::pbd::valve::Valve;

/// The placement a spec asks for: its own s, or the automatic one.
pub(crate) fn resolve(
    scene: &Scene,
    f: &Fields,
    spec: &super::PlacementSpec,
    valve: &Valve,
) -> Result<Placement, String> {
    let (s, search, mut p) = placement(f, spec).map_err(|e| e.to_string())?;
    match s {
        Some(s) => {
            p.s = s;
            Ok(p)
        }
        None => {
            let rays = SurfaceRays::new(&scene.aorta.wall).map_err(|e| e.to_string())?;
            let auto = Placement::at_narrowest(
                &scene.aorta.centreline,
                &rays,
                valve.ring_height(),
                search,
            )
            .map_err(|e| e.to_string())?;
            p.s = auto.s;
            Ok(p)
        }
    }
}

/// One deployment and its checks, with its wall time [s].
pub(crate) fn deploy_and_check(
    scene: &Scene,
    valve: &Valve,
    placement: &Placement,
) -> Result<(Deployed, Validity, f64), String> {
    let start = Instant::now();
    let a = &scene.aorta;
    let deployed = deploy(
        &a.wall,
        &a.fixed,
        &a.centreline,
        valve,
        placement,
        &scene.settings,
    )
    .map_err(|e| e.to_string())?;
    let seconds = start.elapsed().as_secs_f64();
    let validity = validate(&deployed, valve, scene.settings.region).map_err(|e| e.to_string())?;
    Ok((deployed, validity, seconds))
}

/// The measured quantities of one deployment, named `<prefix>…`.
pub(crate) fn record(
    m: &mut BTreeMap<String, Measured>,
    prefix: &str,
    scene: &Scene,
    deployed: &Deployed,
    v: &Validity,
) {
    let h = deployed.rest.mean_edge_length();
    let exact = |x: f64, unit: &str| measured(x, unit, None, "analytic");
    m.insert(
        format!("{prefix}domain.topology_errors"),
        exact(if v.topology.is_some() { 1.0 } else { 0.0 }, "1"),
    );
    m.insert(
        format!("{prefix}domain.intersections"),
        exact(v.intersections as f64, "1"),
    );
    m.insert(
        format!("{prefix}wall.clearance"),
        exact(v.clearance / scene.settings.xpbd.margin, "1"),
    );
    m.insert(format!("{prefix}sewing.gap"), exact(v.sewing_gap / h, "1"));
    m.insert(
        format!("{prefix}wall.largest_strain"),
        exact(v.largest_strain, "1"),
    );
    m.insert(format!("{prefix}wall.decay"), exact(v.decay, "1"));
    m.insert(
        format!("{prefix}wall.residual_motion"),
        exact(deployed.residual, "1"),
    );
}

pub fn run(case: &Case, out: &Path, progress: &dyn Fn(&str)) -> Result<Outcome, CaseError> {
    let scene = scene(&case.path, &case.source, &case.file)?;
    let (spec, f) = spec(&case.path, &case.source, &case.file)?;
    let fail = |e: String| CaseError::new(&case.path, "", None, e);
    let valve = build_valve(&f, &scene.valve, &spec.valve.size)?;
    let placement = resolve(
        &scene,
        &f,
        spec.placement
            .as_ref()
            .unwrap_or(&super::PlacementSpec::automatic()),
        &valve,
    )
    .map_err(fail)?;
    progress(&format!(
        "deploying at s = {:.3} in a wall of {} vertices",
        placement.s,
        scene.aorta.wall.n_vertices()
    ));
    let (deployed, validity, seconds) = deploy_and_check(&scene, &valve, &placement)
        .map_err(|e| fail(format!("placement at s = {:.3}: {e}", placement.s)))?;
    progress(&format!("deployed in {seconds:.2} s"));
    if let Some(e) = &validity.topology {
        progress(&format!("the domain is not closed: {e}"));
    }
    let mut m = BTreeMap::new();
    record(&mut m, "", &scene, &deployed, &validity);
    let quantities = case.judge(&m)?;
    let stem = crate::report::file_safe(&case.file.name);
    let mut artifacts = write_domain(out, &stem, &deployed).map_err(fail)?;
    let label = format!(
        "s = {:.3}, rotation {:.0}°, tilt {:.1}°",
        placement.s,
        placement.rotation.to_degrees(),
        placement.tilt.to_degrees()
    );
    artifacts.push(picture::write(out, &stem, &[(&deployed, &label)]).map_err(fail)?);
    let displacement = deployed.displacement();
    let distance: Vec<f64> = deployed
        .rest
        .vertices
        .iter()
        .map(|x| (x - deployed.pose.origin).norm())
        .collect();
    let keep: Vec<usize> = (0..distance.len())
        .filter(|&k| distance[k] < 1.5 * scene.settings.region)
        .collect();
    let mut plots = vec![Plot {
        name: "displacement-decay".into(),
        title: "Wall displacement against distance from the valve's origin".into(),
        x_label: "distance from the valve's origin / region radius [1]".into(),
        y_label: "|x − X| / valve size [1]".into(),
        log_x: false,
        log_y: false,
        series: vec![PlotSeries {
            label: format!("{} wall vertices", keep.len()),
            x: keep
                .iter()
                .map(|&k| distance[k] / scene.settings.region)
                .collect(),
            y: keep.iter().map(|&k| displacement[k] / valve.size).collect(),
            style: SeriesStyle::Points,
        }],
    }];
    plots.push(radius_plot(&scene, &valve, &placement).map_err(fail)?);
    Ok(Outcome {
        quantities,
        studies: vec![],
        artifacts,
        comparisons: vec![],
        external: None,
        plots,
    })
}

/// The wall's mean radius about the centre-line along s (the radius the
/// automatic placement looks for a narrowest section of), with the valve's
/// sewing ring marked where it was placed.
fn radius_plot(scene: &Scene, valve: &Valve, placement: &Placement) -> Result<Plot, String> {
    let line = &scene.aorta.centreline;
    let rays = SurfaceRays::new(&scene.aorta.wall).map_err(|e| e.to_string())?;
    let s = line.parameters();
    // The end points lie on the caps.
    let inner = &s[1..s.len() - 1];
    let radius = inner
        .iter()
        .map(|&s| radius_at(line, &rays, s, 16).map(|r| r * 1e3))
        .collect::<Result<Vec<_>, _>>()
        .map_err(|e| e.to_string())?;
    let ring = placement.s + valve.ring_height() / line.length();
    Ok(Plot {
        name: "centreline-radius".into(),
        title: "Mean wall radius along the centre-line".into(),
        x_label: "s [1]".into(),
        y_label: "radius [mm]".into(),
        log_x: false,
        log_y: false,
        series: vec![
            PlotSeries {
                label: "wall, mean over 16 rays in the normal plane".into(),
                x: inner.to_vec(),
                y: radius,
                style: SeriesStyle::Line,
            },
            PlotSeries {
                label: format!(
                    "the valve's sewing ring, radius {:.2} mm",
                    valve.annulus_radius() * 1e3
                ),
                x: vec![ring],
                y: vec![valve.annulus_radius() * 1e3],
                style: SeriesStyle::Points,
            },
        ],
    })
}
