//! Case kinds of the position-based dynamics paper (002 in the seeds):
//! XPBD against a static solution (`pbd-chain`), one valve deployed in an
//! aorta with the checks its CFD domain must pass (`pbd-deployment`), and
//! a seeded batch of placements with its timing against the wall's vertex
//! count (`pbd-batch`). What the last two share: the `[deployment]` table
//! (aorta, valve, wall and run settings) and the domains they write.

pub mod batch;
pub mod chain;
pub mod deployment;
pub mod picture;

use crate::case::{CaseError, CaseFile};
use crate::results::Artifact;
use crate::units::Dimension;
use crate::verification::fields::{Fields, own_table};
use nalgebra::Point3;
use serde::Deserialize;
use std::path::{Path, PathBuf};
use tavi_solver::anatomy::aorta::{AortaParams, generate};
use tavi_solver::anatomy::centreline::Centreline;
use tavi_solver::mesh::surface::{TriMesh, check_closed, read_stl, write_stl};
use tavi_solver::mesh::vtu::{VtuField, read_surface_vtu, write_surface_vtu};
use tavi_solver::pbd::deploy::{DeploySettings, Deployed};
use tavi_solver::pbd::placement::Placement;
use tavi_solver::pbd::sewing::Sewing;
use tavi_solver::pbd::valve::{Valve, ValveParams, surgical_valve};
use tavi_solver::pbd::xpbd::{Compliance, Settings};
use toml::Spanned;

/// The `[deployment]` table.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DeploymentSpec {
    pub aorta: AortaSpec,
    pub valve: ValveSpec,
    pub wall: WallSpec,
    /// The placement of a `pbd-deployment` case (default: automatic).
    pub placement: Option<PlacementSpec>,
    /// The placements of a `pbd-batch` case.
    pub batch: Option<batch::BatchSpec>,
}

/// `[deployment.aorta]`: a surface file with its centre-line, or the
/// parametric aorta (each parameter optional, defaults in
/// `tavi_solver::anatomy::aorta::AortaParams`).
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct AortaSpec {
    /// A closed surface, `.stl` or `.vtu`, relative to the case file…
    pub mesh: Option<Spanned<String>>,
    /// … and its centre-line, a CSV of x, y, z [m] per line from inlet to
    /// outlet.
    pub centreline: Option<Spanned<String>>,
    /// Vertices per ring of the parametric aorta.
    pub around: Option<Spanned<usize>>,
    pub lvot_radius: Option<Spanned<String>>,
    pub lvot_length: Option<Spanned<String>>,
    pub annulus_radius: Option<Spanned<String>>,
    pub sinus_radius: Option<Spanned<String>>,
    pub sinus_height: Option<Spanned<String>>,
    pub stj_radius: Option<Spanned<String>>,
    pub ascending_radius: Option<Spanned<String>>,
    pub ascending_length: Option<Spanned<String>>,
    pub arch_radius: Option<Spanned<String>>,
    pub arch_angle_degrees: Option<Spanned<f64>>,
    pub outlet_length: Option<Spanned<String>>,
}

/// `[deployment.valve]`.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ValveSpec {
    /// The labelled size (diameter), e.g. "21 mm".
    pub size: Spanned<String>,
    /// Vertices per edge loop (a multiple of 3; default 96).
    pub around: Option<Spanned<usize>>,
}

/// `[deployment.wall]`: the simplified wall material of the paper and the
/// run's settings.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct WallSpec {
    /// E t, the membrane stiffness: distance compliance 1/(E t).
    pub membrane_stiffness: Spanned<String>,
    /// D, the bending stiffness: dihedral compliance 1/D.
    pub bending_stiffness: Spanned<String>,
    pub density: Spanned<String>,
    pub thickness: Spanned<String>,
    /// A uniform pressure on the wall, positive outward (default 0).
    pub pressure: Option<Spanned<String>>,
    /// Radius of the simulated region about the valve's origin.
    pub region: Spanned<String>,
    /// `"refinement"` or `"nearest-vertex"`.
    pub sewing: Spanned<String>,
    pub time_step: Spanned<String>,
    pub substeps: Spanned<usize>,
    pub passes: Spanned<usize>,
    pub growth_steps: Spanned<usize>,
    pub settle_steps: Spanned<usize>,
    /// The smallest fraction of its size the valve may start growing from.
    pub smallest_start: Spanned<f64>,
    /// Contact clearance (default 1 % of the valve's size).
    pub margin: Option<Spanned<String>>,
}

/// A placement: s (absent: automatic, at the narrowest section), the
/// rotation about t and tilt against it in degrees, the offset along n
/// and b.
#[derive(Debug, Deserialize, Clone)]
#[serde(deny_unknown_fields)]
pub struct PlacementSpec {
    pub s: Option<Spanned<f64>>,
    /// Where the automatic placement looks, [s_from, s_to] (default [0.02, 0.4]).
    pub search: Option<Spanned<[f64; 2]>>,
    #[serde(default)]
    pub rotation_degrees: f64,
    #[serde(default)]
    pub tilt_degrees: f64,
    pub offset: Option<Spanned<[String; 2]>>,
    /// A valve size other than `[deployment.valve]`'s, for this placement.
    pub size: Option<Spanned<String>>,
}

impl PlacementSpec {
    /// The automatic placement, nothing turned or moved.
    pub fn automatic() -> PlacementSpec {
        PlacementSpec {
            s: None,
            search: None,
            rotation_degrees: 0.0,
            tilt_degrees: 0.0,
            offset: None,
            size: None,
        }
    }
}

/// An aorta ready for deployment.
#[derive(Clone, Debug)]
pub struct Aorta {
    pub wall: TriMesh,
    pub centreline: Centreline,
    /// Vertices held fixed (the parametric aorta's end caps).
    pub fixed: Vec<usize>,
    /// Where it came from, for the report.
    pub source: String,
}

/// The `[deployment]` table, checked and built.
#[derive(Clone, Debug)]
pub struct Scene {
    pub aorta: Aorta,
    /// The parametric aorta's parameters (for rebuilding it at other
    /// resolutions), `None` for a file.
    pub parametric: Option<AortaParams>,
    pub valve: ValveParams,
    pub settings: DeploySettings,
}

pub(crate) fn spec<'a>(
    path: &'a Path,
    source: &'a str,
    file: &'a CaseFile,
) -> Result<(&'a DeploymentSpec, Fields<'a>), CaseError> {
    own_table(
        path,
        source,
        file,
        "deployment",
        file.deployment.as_ref(),
        "[deployment.aorta], [deployment.valve], [deployment.wall]",
    )
}

/// Checks and builds the aorta, the valve and the settings.
pub fn scene(path: &Path, source: &str, file: &CaseFile) -> Result<Scene, CaseError> {
    let (spec, f) = spec(path, source, file)?;
    let (aorta, parametric) = aorta(path, &f, &spec.aorta)?;
    let valve = valve_params(&f, &spec.valve.size, spec.valve.around.as_ref())?;
    let w = &spec.wall;
    let stiffness = f.positive(
        &w.membrane_stiffness,
        "wall.membrane_stiffness",
        Dimension([1, 0, -2]),
    )?;
    let bending = f.positive(
        &w.bending_stiffness,
        "wall.bending_stiffness",
        Dimension::ENERGY,
    )?;
    let sewing = match w.sewing.get_ref().as_str() {
        "refinement" => Sewing::Refinement,
        "nearest-vertex" => Sewing::NearestVertex,
        other => {
            return f.error(
                Some(w.sewing.span()),
                "wall.sewing",
                format!("expected \"refinement\" or \"nearest-vertex\", found {other:?}"),
            );
        }
    };
    let area_per_triangle = mean_triangle_area(&aorta.wall);
    let margin = match &w.margin {
        Some(m) => f.non_negative(m, "wall.margin", Dimension::LENGTH)?,
        None => 0.01 * valve.size,
    };
    let settings = DeploySettings {
        sewing,
        region: f.positive(&w.region, "wall.region", Dimension::LENGTH)?,
        smallest_start: f.number_in(&w.smallest_start, "wall.smallest_start", 0.05, 1.0)?,
        growth_steps: f.count_in(&w.growth_steps, "wall.growth_steps", 1, 100_000)?,
        settle_steps: f.count_in(&w.settle_steps, "wall.settle_steps", 0, 100_000)?,
        tolerance: DeploySettings::default().tolerance,
        xpbd: Settings {
            time_step: f.positive(&w.time_step, "wall.time_step", Dimension::TIME)?,
            substeps: f.count_in(&w.substeps, "wall.substeps", 1, 1000)?,
            iterations: f.count_in(&w.passes, "wall.passes", 1, 1000)?,
            damping: DeploySettings::default().xpbd.damping,
            margin,
        },
        compliance: Compliance {
            distance: 1.0 / stiffness,
            bending: 1.0 / bending,
            area: area_per_triangle / stiffness,
            attachment: 0.0,
        },
        density: f.positive(&w.density, "wall.density", Dimension::DENSITY)?,
        thickness: f.positive(&w.thickness, "wall.thickness", Dimension::LENGTH)?,
        pressure: match &w.pressure {
            Some(p) => {
                let text = p.get_ref();
                let v = crate::units::parse_quantity(text, Dimension::PRESSURE)
                    .or_else(|e| f.error(Some(p.span()), "wall.pressure", e.to_string()))?;
                if !v.is_finite() {
                    return f.error(
                        Some(p.span()),
                        "wall.pressure",
                        "expected a finite pressure".into(),
                    );
                }
                v
            }
            None => 0.0,
        },
    };
    Ok(Scene {
        aorta,
        parametric,
        valve,
        settings,
    })
}

fn mean_triangle_area(mesh: &TriMesh) -> f64 {
    let total: f64 = (0..mesh.n_triangles()).map(|t| mesh.area(t)).sum();
    total / mesh.n_triangles().max(1) as f64
}

pub(crate) fn valve_params(
    f: &Fields,
    size: &Spanned<String>,
    around: Option<&Spanned<usize>>,
) -> Result<ValveParams, CaseError> {
    let mut p = ValveParams {
        size: f.positive(size, "valve.size", Dimension::LENGTH)?,
        ..ValveParams::default()
    };
    if let Some(a) = around {
        let n = f.count_in(a, "valve.around", 24, 10_000)?;
        if n % 3 != 0 {
            return f.error(
                Some(a.span()),
                "valve.around",
                format!("expected a multiple of 3 (three posts), found {n}"),
            );
        }
        p.around = n;
    }
    Ok(p)
}

/// The valve of `params`, its errors located at `size`.
pub(crate) fn build_valve(
    f: &Fields,
    params: &ValveParams,
    size: &Spanned<String>,
) -> Result<Valve, CaseError> {
    surgical_valve(params).or_else(|e| f.error(Some(size.span()), "valve", e.to_string()))
}

fn aorta(
    path: &Path,
    f: &Fields,
    spec: &AortaSpec,
) -> Result<(Aorta, Option<AortaParams>), CaseError> {
    match (&spec.mesh, &spec.centreline) {
        (Some(mesh), Some(line)) => Ok((from_files(path, f, mesh, line)?, None)),
        (Some(s), None) | (None, Some(s)) => f.error(
            Some(s.span()),
            "aorta",
            "expected both `mesh` (a closed surface) and `centreline` (its centre-line as x, y, z lines), or neither for the parametric aorta".into(),
        ),
        (None, None) => {
            let p = parametric(f, spec)?;
            let built = generate(&p).or_else(|e| f.error(None, "aorta", e.to_string()))?;
            let fixed = built.inlet.iter().chain(&built.outlet).copied().collect();
            Ok((
                Aorta {
                    wall: built.wall,
                    centreline: built.centreline,
                    fixed,
                    source: format!("parametric, {} vertices per ring", p.around),
                },
                Some(p),
            ))
        }
    }
}

/// The parametric aorta's parameters: the defaults, overridden by the
/// table's entries.
pub(crate) fn parametric(f: &Fields, spec: &AortaSpec) -> Result<AortaParams, CaseError> {
    let mut p = AortaParams::default();
    if let Some(a) = &spec.around {
        p = p.with_resolution(f.count_in(a, "aorta.around", 12, 100_000)?);
    }
    let lengths: [(&Option<Spanned<String>>, &str, &mut f64); 10] = [
        (&spec.lvot_radius, "aorta.lvot_radius", &mut p.lvot_radius),
        (&spec.lvot_length, "aorta.lvot_length", &mut p.lvot_length),
        (
            &spec.annulus_radius,
            "aorta.annulus_radius",
            &mut p.annulus_radius,
        ),
        (
            &spec.sinus_radius,
            "aorta.sinus_radius",
            &mut p.sinus_radius,
        ),
        (
            &spec.sinus_height,
            "aorta.sinus_height",
            &mut p.sinus_height,
        ),
        (&spec.stj_radius, "aorta.stj_radius", &mut p.stj_radius),
        (
            &spec.ascending_radius,
            "aorta.ascending_radius",
            &mut p.ascending_radius,
        ),
        (
            &spec.ascending_length,
            "aorta.ascending_length",
            &mut p.ascending_length,
        ),
        (&spec.arch_radius, "aorta.arch_radius", &mut p.arch_radius),
        (
            &spec.outlet_length,
            "aorta.outlet_length",
            &mut p.outlet_length,
        ),
    ];
    for (value, field, target) in lengths {
        if let Some(v) = value {
            *target = f.positive(v, field, Dimension::LENGTH)?;
        }
    }
    if let Some(a) = &spec.arch_angle_degrees {
        p.arch_angle = f
            .number_in(a, "aorta.arch_angle_degrees", 0.0, 270.0)?
            .to_radians();
    }
    Ok(p)
}

fn from_files(
    case: &Path,
    f: &Fields,
    mesh: &Spanned<String>,
    line: &Spanned<String>,
) -> Result<Aorta, CaseError> {
    let folder = case.parent().unwrap_or(Path::new("."));
    let mesh_path: PathBuf = folder.join(mesh.get_ref());
    let wall = match mesh_path.extension().and_then(|e| e.to_str()) {
        Some("stl") => read_stl(&mesh_path).map_err(|e| e.to_string()),
        Some("vtu") => read_surface_vtu(&mesh_path).map_err(|e| e.to_string()),
        _ => Err(format!(
            "{}: expected a .stl or .vtu surface",
            mesh_path.display()
        )),
    }
    .or_else(|e| f.error(Some(mesh.span()), "aorta.mesh", e))?;
    check_closed(&wall).or_else(|e| {
        f.error(
            Some(mesh.span()),
            "aorta.mesh",
            format!(
                "{}: the aorta must be a closed, manifold, consistently oriented surface (its inlet and outlet capped): {e}",
                mesh_path.display()
            ),
        )
    })?;
    let line_path = folder.join(line.get_ref());
    let text = std::fs::read_to_string(&line_path).or_else(|e| {
        f.error(
            Some(line.span()),
            "aorta.centreline",
            format!("{}: {e}", line_path.display()),
        )
    })?;
    let mut points = Vec::new();
    for (number, row) in text.lines().enumerate() {
        let row = row.trim();
        if row.is_empty() || row.starts_with('#') || row.starts_with(|c: char| c.is_alphabetic()) {
            continue;
        }
        let values: Result<Vec<f64>, _> = row.split(',').map(|v| v.trim().parse::<f64>()).collect();
        match values {
            Ok(v) if v.len() == 3 && v.iter().all(|x| x.is_finite()) => {
                points.push(Point3::new(v[0], v[1], v[2]))
            }
            _ => {
                return f.error(
                    Some(line.span()),
                    "aorta.centreline",
                    format!(
                        "{}, line {}: expected three numbers x, y, z [m], found {row:?}",
                        line_path.display(),
                        number + 1
                    ),
                );
            }
        }
    }
    let centreline = Centreline::from_points(points).or_else(|e| {
        f.error(
            Some(line.span()),
            "aorta.centreline",
            format!("{}: {e}", line_path.display()),
        )
    })?;
    Ok(Aorta {
        wall,
        centreline,
        fixed: Vec::new(),
        source: mesh.get_ref().clone(),
    })
}

/// The placement of `spec` (degrees to radians, lengths checked); an
/// automatic one needs the wall, so it is resolved by the caller through
/// [`tavi_solver::pbd::placement::narrowest`].
pub(crate) fn placement(
    f: &Fields,
    spec: &PlacementSpec,
) -> Result<(Option<f64>, [f64; 2], Placement), CaseError> {
    let offset = match &spec.offset {
        Some(o) => {
            let [a, b] = o.get_ref();
            let read = |text: &String| {
                crate::units::parse_quantity(text, Dimension::LENGTH)
                    .ok()
                    .filter(|v| v.is_finite())
                    .map_or_else(
                        || f.error(Some(o.span()), "placement.offset", format!("expected two lengths, e.g. [\"1 mm\", \"0 mm\"], found {text:?}")),
                        Ok,
                    )
            };
            [read(a)?, read(b)?]
        }
        None => [0.0, 0.0],
    };
    let search = match &spec.search {
        Some(r) => {
            let [a, b] = *r.get_ref();
            if !(0.0 <= a && a < b && b <= 1.0) {
                return f.error(
                    Some(r.span()),
                    "placement.search",
                    format!("expected 0 ≤ from < to ≤ 1, found [{a}, {b}]"),
                );
            }
            [a, b]
        }
        None => [0.02, 0.4],
    };
    let s = spec.s.as_ref().map(|s| *s.get_ref());
    let p = Placement {
        s: s.unwrap_or(f64::NAN),
        rotation: spec.rotation_degrees.to_radians(),
        tilt: spec.tilt_degrees.to_radians(),
        offset,
    };
    Ok((s, search, p))
}

/// Writes the wall, the valve and the domain of `deployed` as STL and VTU
/// under `out/fields/`, the wall's VTU with its displacement; returns them
/// as artifacts.
pub(crate) fn write_domain(
    out: &Path,
    stem: &str,
    deployed: &Deployed,
) -> Result<Vec<Artifact>, String> {
    let folder = out.join("fields");
    std::fs::create_dir_all(&folder).map_err(|e| format!("{}: {e}", folder.display()))?;
    let mut artifacts = Vec::new();
    let displacement = deployed.displacement();
    let surfaces: [(&str, &TriMesh, &str); 3] = [
        (
            "wall",
            &deployed.wall,
            "the deformed wall, with its displacement |x − X|",
        ),
        ("valve", &deployed.valve, "the rigid valve as placed"),
        (
            "domain",
            &deployed.domain,
            "the joined CFD domain surface: closed, manifold, outward normals",
        ),
    ];
    for (part, mesh, description) in surfaces {
        let vtu = folder.join(format!("{stem}-{part}.vtu"));
        let fields: Vec<VtuField> = if part == "wall" {
            vec![VtuField {
                name: "displacement",
                components: 1,
                values: &displacement,
            }]
        } else {
            vec![]
        };
        write_surface_vtu(&vtu, mesh, &fields, &[])
            .map_err(|e| format!("{}: {e}", vtu.display()))?;
        let stl = folder.join(format!("{stem}-{part}.stl"));
        write_stl(&stl, mesh).map_err(|e| format!("{}: {e}", stl.display()))?;
        for (kind, file) in [("vtu", &vtu), ("stl", &stl)] {
            artifacts.push(Artifact {
                kind: kind.into(),
                path: format!(
                    "fields/{}",
                    file.file_name().expect("a file").to_string_lossy()
                ),
                description: description.into(),
            });
        }
    }
    Ok(artifacts)
}
