//! Pictures of deployed domains for the report: each domain cut open
//! along a plane through the valve's axis and seen from the cut side,
//! flat-shaded (Lambert, one light at the eye), drawn back to front
//! (painter's algorithm) in its own panel of one PNG. The valve's
//! triangles are blue, the wall's red; triangles farther than three valve
//! sizes from the valve's origin are left out, so a panel shows the root.

use crate::results::Artifact;
use nalgebra::{Point3, Vector3};
use plotters::prelude::*;
use std::path::Path;
use tavi_solver::pbd::deploy::Deployed;

/// Panel size in pixels.
const PANEL: u32 = 420;

/// Writes `figures/<stem>-domains.png`, one panel per deployment (in a
/// row of up to four), and returns it as an artifact described by the
/// panels' labels.
pub fn write(out: &Path, stem: &str, domains: &[(&Deployed, &str)]) -> Result<Artifact, String> {
    let folder = out.join("figures");
    std::fs::create_dir_all(&folder).map_err(|e| format!("{}: {e}", folder.display()))?;
    let name = format!("{stem}-domains.png");
    let path = folder.join(&name);
    let temporary = folder.join(format!(".{name}.tmp.png"));
    let columns = domains.len().clamp(1, 4) as u32;
    let rows = (domains.len() as u32).div_ceil(columns).max(1);
    {
        let root =
            BitMapBackend::new(&temporary, (columns * PANEL, rows * PANEL)).into_drawing_area();
        root.fill(&WHITE).map_err(|e| e.to_string())?;
        let panels = root.split_evenly((rows as usize, columns as usize));
        for ((deployed, _), panel) in domains.iter().zip(&panels) {
            draw(panel, deployed).map_err(|e| e.to_string())?;
        }
        root.present().map_err(|e| e.to_string())?;
    }
    std::fs::rename(&temporary, &path).map_err(|e| format!("{}: {e}", path.display()))?;
    let labels: Vec<&str> = domains.iter().map(|(_, label)| *label).collect();
    Ok(Artifact {
        kind: "png".into(),
        path: format!("figures/{name}"),
        description: format!(
            "domains cut open along the valve's axis, valve blue, wall red; left to right: {}",
            labels.join("; ")
        ),
    })
}

fn draw<DB: DrawingBackend>(
    area: &DrawingArea<DB, plotters::coord::Shift>,
    deployed: &Deployed,
) -> Result<(), DrawingAreaErrorKind<DB::ErrorType>> {
    let axis = deployed.pose.axis();
    let origin = deployed.pose.origin;
    // Screen x across, screen y along the axis; the eye looks along
    // −view from the cut side.
    let across: Vector3<f64> = deployed.pose.rotation.column(0).into();
    let view = axis.cross(&across);
    let size = deployed
        .valve
        .vertices
        .iter()
        .map(|v| (v - origin).norm())
        .fold(0.0, f64::max);
    let reach = 3.0 * size;
    let mesh = &deployed.domain;
    let valve_triangles = deployed.valve.n_triangles();
    let mut drawn: Vec<(f64, usize)> = Vec::new();
    for (t, tri) in mesh.triangles.iter().enumerate() {
        let c = centroid(tri.map(|v| mesh.vertices[v]));
        let d = c - origin;
        // Cut open: keep the half behind the plane through the axis.
        if d.norm() < reach && d.dot(&view) < 0.0 {
            drawn.push((d.dot(&view), t));
        }
    }
    drawn.sort_by(|a, b| a.0.total_cmp(&b.0));
    let (w, h) = area.dim_in_pixel();
    let scale = 0.5 * f64::from(w.min(h)) / reach;
    let screen = |p: &Point3<f64>| {
        let d = p - origin;
        (
            (f64::from(w) / 2.0 + scale * d.dot(&across)) as i32,
            (f64::from(h) / 2.0 - scale * d.dot(&axis)) as i32,
        )
    };
    for &(_, t) in &drawn {
        let corners = mesh.triangles[t].map(|v| mesh.vertices[v]);
        let normal = (corners[1] - corners[0]).cross(&(corners[2] - corners[0]));
        let light = normal.normalize().dot(&view).abs();
        let shade = 0.25 + 0.75 * light;
        let colour = if t < valve_triangles {
            RGBColor(
                (60.0 * shade) as u8,
                (110.0 * shade) as u8,
                (230.0 * shade) as u8,
            )
        } else {
            RGBColor(
                (225.0 * shade) as u8,
                (120.0 * shade) as u8,
                (110.0 * shade) as u8,
            )
        };
        area.draw(&Polygon::new(
            corners.iter().map(screen).collect::<Vec<_>>(),
            colour.filled(),
        ))?;
    }
    Ok(())
}

fn centroid([a, b, c]: [Point3<f64>; 3]) -> Point3<f64> {
    Point3::from((a.coords + b.coords + c.coords) / 3.0)
}
