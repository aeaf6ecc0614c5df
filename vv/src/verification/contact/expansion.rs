//! The `cylinder-expansion` case kind: a rigid cylinder expanding inside
//! an elastic tube (a balloon, or a stent's radial force, on the aortic
//! wall), frictionless, in plane strain, against Lamé's closed form.
//!
//! The tube a ≤ r ≤ b (the `tube` generator) has u_z = 0 on its ends and
//! the symmetry lines u_x = 0 at x = 0, u_y = 0 at y = 0; a rigid cylinder
//! on its axis grows from r = a to a + Δ over the load steps, touching the
//! inner wall through penalty contact ε_N.
//!
//! Closed form, with the penalty: the inner wall moves out by
//! u_r(a) = Δ − p/ε_N (the penetration carries the pressure), and Lamé's
//! cylinder gives u_r(a) = C p with the compliance
//! C = (1 + ν) a [(1 − 2ν) a² + b²] / (E (b² − a²)) (Timoshenko & Goodier
//! 1970, §28, plane strain). Hence the interface pressure
//!   p = Δ / (C + 1/ε_N),
//! the exact solution of the penalised continuum problem, which the
//! discretisation converges to; and p_∞ = Δ/C, that of the ideal contact,
//! which it approaches as 1/(C ε_N). The tube's strains follow from
//! Lamé's u_r(r) at that pressure: the hoop strain u_r/r at the inner and
//! outer walls.

use super::{PENALTY, contact_artifact, elastic, measured, newton_effort, own_table, record_order};
use crate::case::{Case, CaseError, CaseFile};
use crate::compare::Measured;
use crate::results::{Effort, Level, Plot, PlotSeries, SeriesStyle, Study};
use crate::run::Outcome;
use crate::units::Dimension;
use crate::verification::lame::LameCylinder;
use nalgebra::{Point3, Vector3};
use serde::Deserialize;
use std::collections::BTreeMap;
use std::path::Path;
use std::time::Instant;
use tavi_solver::contact::friction::Coulomb;
use tavi_solver::contact::obstacle::{Obstacle, Side};
use tavi_solver::contact::surface::ContactSurface;
use tavi_solver::contact::{Contact, ContactPoint, Interaction, Penalty};
use tavi_solver::fem::dofs::DofMap;
use tavi_solver::fem::linear_elastic::LinearElastic;
use tavi_solver::fem::linear_solver::LinearSolver;
use tavi_solver::fem::material::Material;
use tavi_solver::fem::newton::NewtonSettings;
use tavi_solver::fem::solid::{Formulation, Solid};
use tavi_solver::fem::statics::{load_steps, solve_path};
use tavi_solver::mesh::generate::{TubeSpec, tube};
use tavi_solver::mesh::{TagRef, TetMesh};
use toml::Spanned;

/// The `[expansion]` table.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ExpansionSpec {
    pub inner_radius: Spanned<String>,
    pub outer_radius: Spanned<String>,
    pub length: Spanned<String>,
    /// [circumferential, radial, axial] cells of each level, coarse to fine.
    pub divisions: Spanned<Vec<[usize; 3]>>,
    /// Δ, the cylinder's growth beyond the inner radius.
    pub expansion: Spanned<String>,
    /// ε_N [Pa/m].
    pub penalty: Spanned<String>,
    /// Steps over which the cylinder grows.
    pub load_steps: Spanned<usize>,
}

#[derive(Clone, Debug, PartialEq)]
pub struct Setup {
    pub elastic: LinearElastic,
    pub a: f64,
    pub b: f64,
    pub length: f64,
    pub divisions: Vec<[usize; 3]>,
    pub expansion: f64,
    pub penalty: f64,
    pub load_steps: usize,
}

pub fn setup(path: &Path, source: &str, file: &CaseFile) -> Result<Setup, CaseError> {
    let (spec, f) = own_table(
        path,
        source,
        file,
        "expansion",
        file.expansion.as_ref(),
        "inner_radius, outer_radius, length, divisions, expansion, penalty, load_steps",
    )?;
    let elastic = elastic(path, source, file)?;
    let (a, b, length) = f.tube(&spec.inner_radius, &spec.outer_radius, &spec.length)?;
    let divisions = spec.divisions.get_ref().clone();
    if divisions.len() < 3
        || divisions
            .iter()
            .any(|d| d[0] < 8 || d[1] < 1 || d[2] < 1 || d[0] % 4 != 0)
        || divisions
            .iter()
            .map(|d| d[0] * d[1] * d[2])
            .max()
            .unwrap_or(0)
            > 200_000
    {
        return f.error(
            Some(spec.divisions.span()),
            "divisions",
            format!("expected three or more levels [circumferential, radial, axial], circumferential a multiple of 4 (the symmetry lines need nodes) and at least 8, at most 200 000 cells, found {divisions:?}"),
        );
    }
    let expansion = f.positive(&spec.expansion, "expansion", Dimension::LENGTH)?;
    if expansion > 0.2 * a {
        return f.error(
            Some(spec.expansion.span()),
            "expansion",
            "expected a small expansion (at most a/5): the closed form is linear elasticity".into(),
        );
    }
    Ok(Setup {
        elastic,
        a,
        b,
        length,
        divisions,
        expansion,
        penalty: f.positive(&spec.penalty, "penalty", PENALTY)?,
        load_steps: f.count_in(&spec.load_steps, "load_steps", 1, 100)?,
    })
}

impl Setup {
    /// Lamé's cylinder under unit internal pressure.
    fn unit_lame(&self) -> LameCylinder {
        LameCylinder::new(self.a, self.b, 1.0, &[(self.b, self.elastic)])
    }

    /// C = u_r(a)/p.
    pub fn compliance(&self) -> f64 {
        self.unit_lame().radial_displacement(self.a)
    }

    /// p = Δ/(C + 1/ε_N): the penalised interface pressure.
    pub fn pressure(&self) -> f64 {
        self.expansion / (self.compliance() + 1.0 / self.penalty)
    }

    /// u_r(r) at that pressure.
    pub fn radial_displacement(&self, r: f64) -> f64 {
        self.pressure() * self.unit_lame().radial_displacement(r)
    }
}

struct Solved {
    mesh: TetMesh,
    displacement: Vec<f64>,
    points: Vec<ContactPoint>,
    /// Σ f_N / Σ A over the inner wall.
    pressure: f64,
    /// max |p_i − p| / p over the inner wall's nodes.
    pressure_spread: f64,
    inner_radial: f64,
    outer_radial: f64,
    effort: Effort,
    dofs: usize,
    /// Σ f_N per step, for the figure.
    history: Vec<(f64, f64)>,
}

fn solve(setup: &Setup, divisions: [usize; 3]) -> Result<Solved, String> {
    let start = Instant::now();
    let mesh = tube(TubeSpec {
        inner_radius: setup.a,
        outer_radius: setup.b,
        length: setup.length,
        circumferential: divisions[0],
        radial: divisions[1],
        axial: divisions[2],
    });
    let tag = |name: &str| {
        mesh.resolve_tag(2, &TagRef::Name(name.into()))
            .map_err(|e| e.to_string())
    };
    let inner = ContactSurface::from_tag(&mesh, tag("inner")?).map_err(|e| e.to_string())?;
    let wall_area: f64 = inner.areas.iter().sum();
    let contact = Contact::new(vec![Interaction::Obstacle {
        surface: inner,
        obstacle: Obstacle::Cylinder {
            centre: Point3::origin(),
            axis: Vector3::z_axis(),
            radius: [setup.a, setup.a + setup.expansion],
            side: Side::Outside,
        },
        penalty: Penalty {
            normal: setup.penalty,
            tangential: setup.penalty,
            friction: Coulomb { coefficient: 0.0 },
        },
    }]);
    let law = Material::LinearElastic(setup.elastic);
    let solid = Solid::uniform(&mesh, &law, &[], Formulation::Standard)
        .map_err(|e| e.to_string())?
        .with_contact(&contact);
    let mut dofs = DofMap::new(mesh.n_nodes());
    for end in ["bottom", "top"] {
        for node in mesh.nodes_with_tag(2, tag(end)?) {
            dofs.prescribe(node, 2, 0.0);
        }
    }
    let on_plane = 1e-9 * setup.b;
    for node in mesh.nodes_where(|x| x.x.abs() <= on_plane) {
        dofs.prescribe(node, 0, 0.0);
    }
    for node in mesh.nodes_where(|x| x.y.abs() <= on_plane) {
        dofs.prescribe(node, 1, 0.0);
    }
    let n_free = dofs.n_free();
    let mut history = Vec::new();
    let solution = solve_path(
        &solid,
        dofs,
        &vec![0.0; solid.n_dofs()],
        &load_steps(setup.load_steps),
        NewtonSettings::default(),
        LinearSolver::Cholesky,
        |step, _| {
            history.push((
                step.load_factor,
                step.contact.iter().map(|p| p.normal_force).sum::<f64>(),
            ))
        },
    )
    .map_err(|e| e.to_string())?;
    let step = solution.steps.last().expect("steps");
    let points = step.contact.clone();
    let total: f64 = points.iter().map(|p| p.normal_force).sum();
    let pressure = total / wall_area;
    let pressure_spread = points
        .iter()
        .map(|p| (p.pressure().expect("areas") / pressure - 1.0).abs())
        .fold(0.0, f64::max);
    let u = &solution.displacement;
    let radial_mean = |name: &str| -> Result<f64, String> {
        let nodes = mesh.nodes_with_tag(2, tag(name)?);
        Ok(nodes
            .iter()
            .map(|&n| {
                let x = mesh.nodes[n];
                let r = x.x.hypot(x.y);
                (u[3 * n] * x.x + u[3 * n + 1] * x.y) / r
            })
            .sum::<f64>()
            / nodes.len() as f64)
    };
    let total_s = start.elapsed().as_secs_f64();
    Ok(Solved {
        inner_radial: radial_mean("inner")?,
        outer_radial: radial_mean("outer")?,
        pressure,
        pressure_spread,
        effort: Effort {
            linear_solver: "sparse Cholesky (faer)".into(),
            relative_residual: *step.record.residuals.last().unwrap_or(&0.0),
            total_s,
            solve_s: total_s,
            newton: Some(newton_effort(&solution)),
            ..Effort::default()
        },
        dofs: n_free,
        points,
        history,
        displacement: solution.displacement,
        mesh,
    })
}

pub fn run(case: &Case, out_dir: &Path, progress: &dyn Fn(&str)) -> Result<Outcome, CaseError> {
    let setup = setup(&case.path, &case.source, &case.file)?;
    let fail = |e: String| CaseError::new(&case.path, "", None, e);
    let p = setup.pressure();
    let (inner_exact, outer_exact) = (
        setup.radial_displacement(setup.a),
        setup.radial_displacement(setup.b),
    );
    let mut levels = Vec::new();
    let mut finest = None;
    let mut iterations = 0;
    for d in &setup.divisions {
        let label = format!("{}x{}x{}", d[0], d[1], d[2]);
        progress(&label);
        let s = solve(&setup, *d).map_err(|e| fail(format!("level {label}: {e}")))?;
        iterations = iterations.max(
            s.effort
                .newton
                .as_ref()
                .expect("Newton")
                .max_step_iterations,
        );
        levels.push(Level {
            label,
            h: (std::f64::consts::PI * (setup.b * setup.b - setup.a * setup.a) * setup.length
                / s.mesh.n_tets() as f64)
                .cbrt(),
            nodes: s.mesh.n_nodes(),
            elements: s.mesh.n_tets(),
            dofs: s.dofs,
            errors: BTreeMap::from([
                (
                    "interface_pressure".to_string(),
                    (s.pressure / p - 1.0).abs(),
                ),
                (
                    "inner_hoop_strain".to_string(),
                    (s.inner_radial / inner_exact - 1.0).abs(),
                ),
                (
                    "outer_hoop_strain".to_string(),
                    (s.outer_radial / outer_exact - 1.0).abs(),
                ),
            ]),
            scalars: BTreeMap::from([
                ("interface_pressure".to_string(), s.pressure),
                ("inner_hoop_strain".to_string(), s.inner_radial / setup.a),
                ("outer_hoop_strain".to_string(), s.outer_radial / setup.b),
                ("pressure_spread".to_string(), s.pressure_spread),
            ]),
            effort: s.effort.clone(),
        });
        finest = Some(s);
    }
    let finest = finest.expect("levels");
    let h: Vec<f64> = levels.iter().map(|l| l.h).collect();
    let mut m: BTreeMap<String, Measured> = BTreeMap::new();
    let mut orders = Vec::new();
    for name in [
        "interface_pressure",
        "inner_hoop_strain",
        "outer_hoop_strain",
    ] {
        let e: Vec<f64> = levels.iter().map(|l| l.errors[name]).collect();
        orders.push(record_order(&mut m, name, 2.0, &h, &e).map_err(fail)?);
    }
    m.insert(
        "interface_pressure".into(),
        measured(
            finest.pressure,
            "Pa",
            Some((
                p,
                "Δ/(C + 1/ε_N), Lamé's compliance C with the penalty's".into(),
            )),
            "analytic",
        ),
    );
    m.insert(
        "pressure_spread.finest".into(),
        measured(finest.pressure_spread, "1", None, "analytic"),
    );
    m.insert(
        "newton.iterations.max".into(),
        measured(iterations as f64, "1", None, "analytic"),
    );
    let quantities = case.judge(&m)?;
    let artifacts = contact_artifact(
        case,
        out_dir,
        "finest",
        (&finest.mesh, &finest.displacement, &finest.points),
        "finest level: displacement, contact force, pressure and gap on the inner wall",
    )
    .map_err(fail)?;
    let wall_area = 2.0 * std::f64::consts::PI * setup.a * setup.length;
    let plots = vec![Plot {
        name: "pressure-path".into(),
        title: "Interface pressure as the cylinder grows, finest level".into(),
        x_label: "cylinder growth / Δ".into(),
        y_label: "p / p(Lamé, penalised)".into(),
        log_x: false,
        log_y: false,
        series: vec![
            PlotSeries {
                label: "Lamé: p grows linearly with the interference".into(),
                x: vec![0.0, 1.0],
                y: vec![0.0, 1.0],
                style: SeriesStyle::Line,
            },
            PlotSeries {
                label: "FEM: Σ f_N / (2π a L)".into(),
                x: finest.history.iter().map(|h| h.0).collect(),
                y: finest.history.iter().map(|h| h.1 / wall_area / p).collect(),
                style: SeriesStyle::Points,
            },
        ],
    }];
    Ok(Outcome {
        quantities,
        studies: vec![Study {
            name: "mesh-refinement".into(),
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

#[cfg(test)]
mod tests {
    use super::*;

    /// The compliance formula of the module header against the Lamé solver.
    #[test]
    fn the_compliance_is_lames() {
        let elastic = LinearElastic::from_young_poisson(2e6, 0.3).unwrap();
        let (a, b) = (0.01, 0.02);
        let s = Setup {
            elastic,
            a,
            b,
            length: 0.005,
            divisions: vec![],
            expansion: 1e-4,
            penalty: 1e12,
            load_steps: 1,
        };
        let nu = 0.3;
        let c = (1.0 + nu) * a * ((1.0 - 2.0 * nu) * a * a + b * b) / (2e6 * (b * b - a * a));
        approx::assert_relative_eq!(s.compliance(), c, max_relative = 1e-12);
    }
}
