//! The `hertz-contact` case kind: an elastic body with a paraboloidal tip
//! pressed on a rigid flat, against Hertz's theory (Hertz 1882; Johnson,
//! Contact Mechanics, 1985, §4.2 and eq. 3.45).
//!
//! Hertz's theory is that of a paraboloid z = r²/(2R) on an elastic
//! half-space, for a ≪ R and bodies large beside a. The case meshes a
//! quarter of a block, [0, W]² over the paraboloid tip z = s(x, y) =
//! (x² + y²)/(2R) up to z = H, with a grading β that refines towards the
//! tip: ξ ∈ [0, 1] ↦ (e^(βξ) − 1)/(e^β − 1) in x, y and in z from the tip
//! surface up, the same map on every level, so a study refines it
//! uniformly (h is the smallest cell, at the tip). Symmetry u_x = 0 on
//! x = 0 and u_y = 0 on y = 0; the top face moves down by the indentation
//! d, held laterally; the tip surface meets a rigid plane z = 0 through
//! penalty contact (ε_N). The rigid flat makes E* = E/(1 − ν²).
//!
//! Hertz's relations are taken at the computed total force F (four times
//! the quarter's), so the finite block's compliance, which sets F for a
//! given d, does not enter:
//! - contact radius a = (3 F R / (4 E*))^(1/3), measured from the second
//!   moment of the pressure, a² = (5/2) Σ f r² / Σ f (for p ∝ √(1 − r²/a²),
//!   ⟨r²⟩ = 2a²/5): it uses every contact force, not the node where the
//!   contact happens to end;
//! - peak pressure p0 = 3F/(2π a²), the pressure f/A of the node at the tip;
//! - approach: Hertz's δ = a²/R is the approach of points infinitely deep;
//!   the case measures the approach of the tip relative to the axis point at
//!   depth z*, u_z(0) − u_z(z*), and integrates Hertz's axis strain
//!   ε_z = (σ_z − 2ν σ_r)/E (Johnson eq. 3.45) to the same depth:
//!   δ(ζ) = (a p0 / E)[atan ζ + 2ν S_r(ζ)], ζ = z*/a,
//!   S_r(ζ) = −(1 + ν)(ζ/2 − (ζ²/2) atan(1/ζ) + (1/2) atan ζ) + (1/2) atan ζ,
//!   which tends to a²/R as ζ → ∞.
//!
//! A penalty study on one level shows the results stop depending on ε_N
//! once it is large: the change between successive penalties falls as
//! 1/ε_N (the penetration is p/ε_N).

use super::{PENALTY, contact_artifact, elastic, measured, newton_effort, own_table, record_order};
use crate::case::{Case, CaseError, CaseFile};
use crate::compare::Measured;
use crate::results::{Effort, Level, Plot, PlotSeries, SeriesStyle, Study};
use crate::run::Outcome;
use crate::units::Dimension;
use crate::verification::gci::gci_three_grid;
use nalgebra::{Point3, Unit, Vector3};
use serde::Deserialize;
use std::collections::BTreeMap;
use std::path::Path;
use std::time::Instant;
use tavi_solver::contact::friction::Coulomb;
use tavi_solver::contact::obstacle::Obstacle;
use tavi_solver::contact::surface::ContactSurface;
use tavi_solver::contact::{Contact, ContactPoint, Interaction, Penalty};
use tavi_solver::fem::dofs::DofMap;
use tavi_solver::fem::linear_elastic::LinearElastic;
use tavi_solver::fem::linear_solver::LinearSolver;
use tavi_solver::fem::material::Material;
use tavi_solver::fem::newton::NewtonSettings;
use tavi_solver::fem::solid::{Formulation, Solid};
use tavi_solver::fem::statics::solve_path;
use tavi_solver::mesh::generate::cuboid;
use tavi_solver::mesh::{TagRef, TetMesh};
use toml::Spanned;

/// The `[hertz]` table.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct HertzSpec {
    /// R of the tip z = r²/(2R).
    pub radius: Spanned<String>,
    /// W and H of the quarter block.
    pub width: Spanned<String>,
    pub height: Spanned<String>,
    /// d, the top face's downward displacement.
    pub indentation: Spanned<String>,
    /// β of the grading map.
    pub grading: Spanned<f64>,
    /// Cells per direction of each level, coarse to fine (three or more).
    pub divisions: Spanned<Vec<usize>>,
    /// ε_N of the mesh study [Pa/m].
    pub penalty: Spanned<String>,
    /// ε_N of the penalty study, increasing by a constant ratio …
    pub penalty_study: Spanned<Vec<String>>,
    /// … on the level with these divisions.
    pub penalty_study_divisions: Spanned<usize>,
    /// z* of the approach.
    pub probe_depth: Spanned<String>,
}

/// A `hertz-contact` case, checked and in SI.
#[derive(Clone, Debug, PartialEq)]
pub struct Setup {
    pub elastic: LinearElastic,
    pub radius: f64,
    pub width: f64,
    pub height: f64,
    pub indentation: f64,
    pub grading: f64,
    pub divisions: Vec<usize>,
    pub penalty: f64,
    pub penalty_study: Vec<f64>,
    pub penalty_study_divisions: usize,
    pub probe_depth: f64,
}

/// Hertz's contact of a paraboloid of radius R on a rigid flat.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Hertz {
    pub youngs_modulus: f64,
    pub poissons_ratio: f64,
    pub radius: f64,
}

impl Hertz {
    /// E* = E/(1 − ν²): the flat is rigid.
    pub fn effective_modulus(&self) -> f64 {
        self.youngs_modulus / (1.0 - self.poissons_ratio.powi(2))
    }

    /// a = (3 F R / (4 E*))^(1/3).
    pub fn contact_radius(&self, force: f64) -> f64 {
        (3.0 * force * self.radius / (4.0 * self.effective_modulus())).cbrt()
    }

    /// p0 = 3F/(2π a²).
    pub fn peak_pressure(&self, force: f64) -> f64 {
        3.0 * force / (2.0 * std::f64::consts::PI * self.contact_radius(force).powi(2))
    }

    /// The approach of the surface point on the axis relative to the axis
    /// point at depth z (Johnson eq. 3.45 integrated); a²/R as z → ∞.
    pub fn approach_to_depth(&self, force: f64, depth: f64) -> f64 {
        let a = self.contact_radius(force);
        let p0 = self.peak_pressure(force);
        let nu = self.poissons_ratio;
        let zeta = depth / a;
        let (atan, atan_inv) = (zeta.atan(), (1.0 / zeta).atan());
        let radial =
            -(1.0 + nu) * (0.5 * zeta - 0.5 * zeta * zeta * atan_inv + 0.5 * atan) + 0.5 * atan;
        a * p0 / self.youngs_modulus * (atan + 2.0 * nu * radial)
    }

    /// The pressure p0 √(1 − r²/a²) at radius r.
    pub fn pressure(&self, force: f64, r: f64) -> f64 {
        let a = self.contact_radius(force);
        self.peak_pressure(force) * (1.0 - (r / a).powi(2)).max(0.0).sqrt()
    }
}

pub fn setup(path: &Path, source: &str, file: &CaseFile) -> Result<Setup, CaseError> {
    let (spec, f) = own_table(
        path,
        source,
        file,
        "hertz",
        file.hertz.as_ref(),
        "radius, width, height, indentation, grading, divisions, penalty, penalty_study, penalty_study_divisions, probe_depth",
    )?;
    let elastic = elastic(path, source, file)?;
    let radius = f.positive(&spec.radius, "radius", Dimension::LENGTH)?;
    let width = f.positive(&spec.width, "width", Dimension::LENGTH)?;
    let height = f.positive(&spec.height, "height", Dimension::LENGTH)?;
    if width * width / radius >= height {
        return f.error(
            Some(spec.height.span()),
            "height",
            format!(
                "the tip rises to W²/R = {:.4e} m at the block's corner: the height must exceed it",
                width * width / radius
            ),
        );
    }
    let indentation = f.positive(&spec.indentation, "indentation", Dimension::LENGTH)?;
    let grading = f.number_in(&spec.grading, "grading", 0.0, 10.0)?;
    let divisions = spec.divisions.get_ref().clone();
    if divisions.len() < 3
        || divisions.windows(2).any(|w| w[1] <= w[0])
        || divisions[0] < 2
        || *divisions.last().expect("three") > 40
    {
        return f.error(
            Some(spec.divisions.span()),
            "divisions",
            format!(
                "expected three or more increasing cell counts from 2 to 40, found {divisions:?}"
            ),
        );
    }
    let penalty = f.positive(&spec.penalty, "penalty", PENALTY)?;
    let penalty_study = f.positive_list(&spec.penalty_study, "penalty_study", PENALTY)?;
    let ratios: Vec<f64> = penalty_study.windows(2).map(|w| w[1] / w[0]).collect();
    if penalty_study.len() < 3
        || ratios
            .iter()
            .any(|r| (r / ratios[0] - 1.0).abs() > 1e-9 || *r <= 1.0)
    {
        return f.error(
            Some(spec.penalty_study.span()),
            "penalty_study",
            "expected three or more penalties increasing by a constant ratio (e.g. decades)".into(),
        );
    }
    let penalty_study_divisions = f.count_in(
        &spec.penalty_study_divisions,
        "penalty_study_divisions",
        2,
        40,
    )?;
    let probe_depth = f.positive(&spec.probe_depth, "probe_depth", Dimension::LENGTH)?;
    if probe_depth >= height {
        return f.error(
            Some(spec.probe_depth.span()),
            "probe_depth",
            "expected a depth inside the block (below its height)".into(),
        );
    }
    Ok(Setup {
        elastic,
        radius,
        width,
        height,
        indentation,
        grading,
        divisions,
        penalty,
        penalty_study,
        penalty_study_divisions,
        probe_depth,
    })
}

impl Setup {
    pub fn hertz(&self) -> Hertz {
        Hertz {
            youngs_modulus: self.elastic.youngs_modulus(),
            poissons_ratio: self.elastic.poissons_ratio(),
            radius: self.radius,
        }
    }

    fn grade(&self, xi: f64) -> f64 {
        if self.grading == 0.0 {
            xi
        } else {
            (self.grading * xi).exp_m1() / self.grading.exp_m1()
        }
    }

    /// The graded quarter block with its paraboloid tip, n cells per direction.
    pub fn mesh(&self, n: usize) -> TetMesh {
        let mut mesh = cuboid([0.0; 3], [1.0; 3], [n; 3]);
        for p in &mut mesh.nodes {
            let x = self.width * self.grade(p.x);
            let y = self.width * self.grade(p.y);
            let s = (x * x + y * y) / (2.0 * self.radius);
            *p = Point3::new(x, y, s + (self.height - s) * self.grade(p.z));
        }
        mesh
    }

    /// The smallest cell, at the tip.
    pub fn h(&self, n: usize) -> f64 {
        self.width * self.grade(1.0 / n as f64)
    }
}

/// One solve.
pub struct Solved {
    pub mesh: TetMesh,
    pub displacement: Vec<f64>,
    pub points: Vec<ContactPoint>,
    /// F of the whole body [N].
    pub force: f64,
    /// a from the second moment of the contact forces.
    pub contact_radius: f64,
    /// f/A at the tip.
    pub peak_pressure: f64,
    /// u_z(0) − u_z(z*).
    pub approach: f64,
    pub largest_penetration: f64,
    pub effort: Effort,
    pub dofs: usize,
}

/// Solves the block with n cells per direction and penalty ε_N.
pub fn solve(setup: &Setup, n: usize, penalty: f64) -> Result<Solved, String> {
    solve_mesh(setup, setup.mesh(n), penalty)
}

/// Solves the block on `mesh` (one of [`Setup::mesh`]'s, or its copy read
/// back from `vv export`'s MSH file) with penalty ε_N.
pub fn solve_mesh(setup: &Setup, mesh: TetMesh, penalty: f64) -> Result<Solved, String> {
    let start = Instant::now();
    let tag = |name: &str| {
        mesh.resolve_tag(2, &TagRef::Name(name.into()))
            .map_err(|e| e.to_string())
    };
    let surface = ContactSurface::from_tag(&mesh, tag("z0")?).map_err(|e| e.to_string())?;
    let contact = Contact::new(vec![Interaction::Obstacle {
        surface,
        obstacle: Obstacle::Plane {
            point: Point3::origin(),
            normal: Unit::new_normalize(Vector3::z()),
        },
        penalty: Penalty {
            normal: penalty,
            tangential: penalty,
            friction: Coulomb { coefficient: 0.0 },
        },
    }]);
    let law = Material::LinearElastic(setup.elastic);
    let solid = Solid::uniform(&mesh, &law, &[], Formulation::Standard)
        .map_err(|e| e.to_string())?
        .with_contact(&contact);
    let mut dofs = DofMap::new(mesh.n_nodes());
    for node in mesh.nodes_with_tag(2, tag("x0")?) {
        dofs.prescribe(node, 0, 0.0);
    }
    for node in mesh.nodes_with_tag(2, tag("y0")?) {
        dofs.prescribe(node, 1, 0.0);
    }
    for node in mesh.nodes_with_tag(2, tag("z1")?) {
        dofs.prescribe(node, 0, 0.0);
        dofs.prescribe(node, 1, 0.0);
        dofs.prescribe(node, 2, -setup.indentation);
    }
    let n_free = dofs.n_free();
    let solution = solve_path(
        &solid,
        dofs,
        &vec![0.0; solid.n_dofs()],
        &[1.0],
        NewtonSettings::default(),
        LinearSolver::Cholesky,
        |_, _| {},
    )
    .map_err(|e| e.to_string())?;
    let step = solution.steps.last().expect("one step");
    let points = step.contact.clone();
    if points.is_empty() {
        return Err("no node touches the flat: the indentation is too small for the mesh".into());
    }
    let quarter: f64 = points.iter().map(|p| p.normal_force).sum();
    let second: f64 = points
        .iter()
        .map(|p| {
            let x = mesh.nodes[p.node];
            p.normal_force * (x.x * x.x + x.y * x.y)
        })
        .sum();
    let tip = points
        .iter()
        .find(|p| mesh.nodes[p.node].coords.norm() == 0.0)
        .ok_or("the tip node is not in contact")?;
    let u = &solution.displacement;
    let approach = u[2] - axis_displacement(&mesh, u, setup.probe_depth)?;
    let total_s = start.elapsed().as_secs_f64();
    Ok(Solved {
        force: 4.0 * quarter,
        contact_radius: (2.5 * second / quarter).sqrt(),
        peak_pressure: tip.pressure().expect("surface nodes have areas"),
        approach,
        largest_penetration: points.iter().map(|p| -p.gap).fold(0.0, f64::max),
        effort: Effort {
            linear_solver: "sparse Cholesky (faer), LU where friction slips".into(),
            relative_residual: *step.record.residuals.last().unwrap_or(&0.0),
            total_s,
            solve_s: total_s,
            newton: Some(newton_effort(&solution)),
            ..Effort::default()
        },
        dofs: n_free,
        points,
        displacement: solution.displacement,
        mesh,
    })
}

/// u_z on the axis x = y = 0 at height z, linear between the axis nodes
/// (the axis is a line of mesh edges, along which P1 is linear). The tip
/// node is node 0 of the block (cuboid order), at the origin.
fn axis_displacement(mesh: &TetMesh, u: &[f64], z: f64) -> Result<f64, String> {
    let mut axis: Vec<(f64, usize)> = (0..mesh.n_nodes())
        .filter(|&n| mesh.nodes[n].x == 0.0 && mesh.nodes[n].y == 0.0)
        .map(|n| (mesh.nodes[n].z, n))
        .collect();
    axis.sort_by(|a, b| a.0.total_cmp(&b.0));
    if axis.first().map(|a| a.1) != Some(0) {
        return Err("the tip is not node 0 of the block".into());
    }
    let k = axis
        .windows(2)
        .position(|w| w[0].0 <= z && z <= w[1].0)
        .ok_or("the probe depth is not on the axis")?;
    let ((z0, a), (z1, b)) = (axis[k], axis[k + 1]);
    let t = (z - z0) / (z1 - z0);
    Ok(u[3 * a + 2] * (1.0 - t) + u[3 * b + 2] * t)
}

/// The three quantities held against Hertz, as ratios to Hertz's value at
/// the solve's own force.
fn ratios(setup: &Setup, s: &Solved) -> [(&'static str, f64); 3] {
    let hertz = setup.hertz();
    [
        (
            "contact_radius",
            s.contact_radius / hertz.contact_radius(s.force),
        ),
        (
            "peak_pressure",
            s.peak_pressure / hertz.peak_pressure(s.force),
        ),
        (
            "approach",
            s.approach / hertz.approach_to_depth(s.force, setup.probe_depth),
        ),
    ]
}

pub fn run(case: &Case, out_dir: &Path, progress: &dyn Fn(&str)) -> Result<Outcome, CaseError> {
    let setup = setup(&case.path, &case.source, &case.file)?;
    let fail = |e: String| CaseError::new(&case.path, "", None, e);
    let hertz = setup.hertz();
    let mut measured_values: BTreeMap<String, Measured> = BTreeMap::new();
    let mut levels = Vec::new();
    let mut finest = None;
    let mut iterations = 0;
    for &n in &setup.divisions {
        progress(&format!("{n}³ cells"));
        let s = solve(&setup, n, setup.penalty).map_err(|e| fail(format!("level {n}: {e}")))?;
        let r = ratios(&setup, &s);
        let newton = s.effort.newton.as_ref().expect("Newton");
        iterations = iterations.max(newton.max_step_iterations);
        levels.push(Level {
            label: format!("{n}x{n}x{n}"),
            h: setup.h(n),
            nodes: s.mesh.n_nodes(),
            elements: s.mesh.n_tets(),
            dofs: s.dofs,
            errors: r
                .iter()
                .map(|(name, ratio)| (name.to_string(), (ratio - 1.0).abs()))
                .collect(),
            scalars: BTreeMap::from([
                ("force".to_string(), s.force),
                ("contact_radius".to_string(), s.contact_radius),
                ("peak_pressure".to_string(), s.peak_pressure),
                ("approach".to_string(), s.approach),
                (
                    "hertz_contact_radius".to_string(),
                    hertz.contact_radius(s.force),
                ),
                (
                    "hertz_peak_pressure".to_string(),
                    hertz.peak_pressure(s.force),
                ),
                (
                    "hertz_approach".to_string(),
                    hertz.approach_to_depth(s.force, setup.probe_depth),
                ),
            ]),
            effort: s.effort.clone(),
        });
        finest = Some(s);
    }
    let finest = finest.expect("three levels at least");
    let h: Vec<f64> = levels.iter().map(|l| l.h).collect();
    let mut orders = Vec::new();
    let mut gci = Vec::new();
    for (name, _) in ratios(&setup, &finest) {
        let e: Vec<f64> = levels.iter().map(|l| l.errors[name]).collect();
        orders.push(record_order(&mut measured_values, name, 1.5, &h, &e).map_err(fail)?);
        // GCI of the ratio to Hertz over the three finest levels.
        let k = levels.len();
        let phi: Vec<f64> = levels
            .iter()
            .map(|l| l.scalars[name] / l.scalars[&format!("hertz_{name}")])
            .collect();
        let g = gci_three_grid(
            [h[k - 1], h[k - 2], h[k - 3]],
            [phi[k - 1], phi[k - 2], phi[k - 3]],
        )
        .map_err(|e| fail(format!("GCI of {name}: {e}")))?;
        measured_values.insert(
            format!("gci.{name}.phi_ext"),
            measured(
                g.phi_ext,
                "1",
                Some((1.0, format!("Hertz's {name} at the computed force"))),
                "analytic",
            ),
        );
        measured_values.insert(
            format!("gci.{name}.gci21"),
            measured(g.gci21, "1", None, "analytic"),
        );
        gci.push(g.record(
            format!("{name} / Hertz"),
            "1",
            [h[k - 1], h[k - 2], h[k - 3]],
            [phi[k - 1], phi[k - 2], phi[k - 3]],
            Some(1.0),
        ));
    }
    measured_values.insert(
        "contact_radius_over_tip_cell.finest".into(),
        measured(
            finest.contact_radius / setup.h(*setup.divisions.last().expect("levels")),
            "1",
            None,
            "analytic",
        ),
    );
    measured_values.insert(
        "penetration_over_approach.finest".into(),
        measured(
            finest.largest_penetration / finest.approach,
            "1",
            None,
            "analytic",
        ),
    );
    // Penalty study.
    progress("penalty study");
    let mut study = Vec::new();
    for &penalty in &setup.penalty_study {
        let s = solve(&setup, setup.penalty_study_divisions, penalty)
            .map_err(|e| fail(format!("penalty {penalty:e} Pa/m: {e}")))?;
        iterations = iterations.max(
            s.effort
                .newton
                .as_ref()
                .expect("Newton")
                .max_step_iterations,
        );
        study.push((penalty, s.force, s.peak_pressure));
    }
    let changes: Vec<f64> = study
        .windows(2)
        .map(|w| ((w[1].1 - w[0].1) / w[1].1).abs())
        .collect();
    let ratio = setup.penalty_study[1] / setup.penalty_study[0];
    let k = changes.len();
    measured_values.insert(
        "penalty.order".into(),
        measured(
            (changes[k - 2] / changes[k - 1]).ln() / ratio.ln(),
            "1",
            None,
            "theory",
        ),
    );
    measured_values.insert(
        "penalty.last_change".into(),
        measured(changes[k - 1], "1", None, "analytic"),
    );
    measured_values.insert(
        "newton.iterations.max".into(),
        measured(iterations as f64, "1", None, "analytic"),
    );
    let mut external_plots = Vec::new();
    if let Some(external) = &case.external {
        external_plots =
            compare_with_fenicsx(&setup, &external.outputs, &levels, &mut measured_values)
                .map_err(|e| fail(format!("external: {}: {e}", external.outputs.display())))?;
    }
    let quantities = case.judge(&measured_values)?;
    let artifacts = contact_artifact(
        case,
        out_dir,
        "finest",
        (&finest.mesh, &finest.displacement, &finest.points),
        "finest level: displacement, contact force, pressure and gap on the tip surface",
    )
    .map_err(fail)?;
    Ok(Outcome {
        quantities,
        studies: vec![Study {
            name: "mesh-refinement".into(),
            levels,
            orders,
            gci,
        }],
        artifacts,
        comparisons: vec![],
        external: None,
        plots: plots(&setup, &finest, &study)
            .into_iter()
            .chain(external_plots)
            .collect(),
    })
}

/// The labels of the case's levels, `<n>x<n>x<n>`, as `vv export` names
/// their meshes.
pub fn level_labels(case: &Case) -> Result<Vec<String>, CaseError> {
    let setup = setup(&case.path, &case.source, &case.file)?;
    Ok(setup
        .divisions
        .iter()
        .map(|n| format!("{n}x{n}x{n}"))
        .collect())
}

/// `vv bench-worker` for a hertz-contact level: solves the mesh `vv export`
/// wrote for `label` under `folder`, as FEniCSx's script does, and
/// reports the dofs and the time from the mesh file to the solution.
pub fn bench_level(case: &Case, folder: &Path, label: &str) -> Result<(usize, f64, f64), String> {
    let start = Instant::now();
    let setup = setup(&case.path, &case.source, &case.file).map_err(|e| e.to_string())?;
    if !level_labels(case)
        .map_err(|e| e.to_string())?
        .iter()
        .any(|l| l == label)
    {
        return Err(format!("{}: no level {label:?}", case.path.display()));
    }
    let file = folder.join(crate::export::mesh_file(label));
    let mesh = tavi_solver::mesh::gmsh::read_msh(&file).map_err(|e| e.to_string())?;
    let setup_s = start.elapsed().as_secs_f64();
    let solved = solve_mesh(&setup, mesh, setup.penalty)?;
    Ok((solved.dofs, setup_s, solved.effort.total_s))
}

/// The quantities FEniCSx's script reports, as `vv` measures them.
const SHARED: [&str; 4] = ["force", "contact_radius", "peak_pressure", "approach"];

/// Holds our levels against FEniCSx's solution of the same problem on the
/// same meshes (its penalty integrated by a degree-2 facet rule, ours
/// lumped at the nodes: two discretisations of one penalised problem):
/// `fenicsx.<q>.max_rel_difference` over the levels, and FEniCSx's own
/// errors against Hertz at its force, `fenicsx.<q>.rel_error.finest`, so
/// the report says which code is closer to Hertz. Returns the figure of
/// both codes' errors against h.
fn compare_with_fenicsx(
    setup: &Setup,
    folder: &Path,
    levels: &[Level],
    measured_values: &mut BTreeMap<String, Measured>,
) -> Result<Vec<Plot>, String> {
    let path = folder.join("results.json");
    let text = std::fs::read_to_string(&path).map_err(|e| format!("{}: {e}", path.display()))?;
    let reference: serde_json::Value =
        serde_json::from_str(&text).map_err(|e| format!("{}: {e}", path.display()))?;
    let theirs = |label: &str, q: &str| -> Result<f64, String> {
        reference["levels"]
            .as_array()
            .and_then(|ls| ls.iter().find(|l| l["label"] == label))
            .and_then(|l| l["scalars"][q].as_f64())
            .ok_or_else(|| format!("{}: no scalar {q:?} for level {label}", path.display()))
    };
    let hertz = setup.hertz();
    let exact = |q: &str, force: f64| match q {
        "contact_radius" => Some(hertz.contact_radius(force)),
        "peak_pressure" => Some(hertz.peak_pressure(force)),
        "approach" => Some(hertz.approach_to_depth(force, setup.probe_depth)),
        _ => None,
    };
    let h: Vec<f64> = levels.iter().map(|l| l.h).collect();
    let mut series = Vec::new();
    for q in SHARED {
        let mut difference: f64 = 0.0;
        let mut errors = Vec::new();
        for level in levels {
            let value = theirs(&level.label, q)?;
            difference = difference.max((level.scalars[q] / value - 1.0).abs());
            if let Some(e) = exact(q, theirs(&level.label, "force")?) {
                errors.push((value / e - 1.0).abs());
            }
        }
        measured_values.insert(
            format!("fenicsx.{q}.max_rel_difference"),
            measured(difference, "1", None, "analytic"),
        );
        if let Some(&last) = errors.last() {
            measured_values.insert(
                format!("fenicsx.{q}.rel_error.finest"),
                measured(last, "1", None, "analytic"),
            );
            if q != "contact_radius" {
                series.push(PlotSeries {
                    label: format!("FEniCSx, {q} (consistent penalty)"),
                    x: h.clone(),
                    y: errors,
                    style: SeriesStyle::Points,
                });
                series.push(PlotSeries {
                    label: format!("vv, {q} (lumped penalty)"),
                    x: h.clone(),
                    y: levels.iter().map(|l| l.errors[q]).collect(),
                    style: SeriesStyle::Line,
                });
            }
        }
    }
    Ok(vec![Plot {
        name: "fenicsx".into(),
        title: "Error against Hertz: vv and FEniCSx on the same meshes".into(),
        x_label: "tip cell h [m]".into(),
        y_label: "relative error".into(),
        log_x: true,
        log_y: true,
        series,
    }])
}

/// `vv export` of a hertz-contact case: each level's graded mesh as MSH 2.2
/// (`meshes/<n>x<n>x<n>.msh`, its faces tagged `x0` … `z1`) and
/// `problem.json` with the material, the `[hertz]` values in SI and the
/// levels, for `reference/fenicsx/hertz_contact.py`.
pub fn export(case: &Case, out: &Path) -> Result<(), String> {
    let setup = setup(&case.path, &case.source, &case.file).map_err(|e| e.to_string())?;
    let mut levels = Vec::new();
    for &n in &setup.divisions {
        let label = format!("{n}x{n}x{n}");
        let file = crate::export::mesh_file(&label);
        let mesh = setup.mesh(n);
        let path = out.join(&file);
        std::fs::create_dir_all(path.parent().expect("meshes/ has a parent"))
            .and_then(|()| tavi_solver::mesh::gmsh::write_msh22(&mesh, &path))
            .map_err(|e| format!("{}: {e}", path.display()))?;
        levels.push(serde_json::json!({
            "label": label,
            "mesh": file,
            "nodes": mesh.n_nodes(),
            "cells": mesh.n_tets(),
        }));
    }
    let problem = serde_json::json!({
        "case": case.file.name,
        "kind": case.file.kind.as_str(),
        "material": {
            "model": "linear-elastic",
            "youngs_modulus": setup.elastic.youngs_modulus(),
            "poissons_ratio": setup.elastic.poissons_ratio(),
        },
        "hertz": {
            "radius": setup.radius,
            "indentation": setup.indentation,
            "penalty": setup.penalty,
            "probe_depth": setup.probe_depth,
        },
        "levels": levels,
    });
    crate::export::write_problem(out, &problem)
}

/// The finest level's contact pressures against Hertz's ellipse, and the
/// penalty study.
fn plots(setup: &Setup, finest: &Solved, study: &[(f64, f64, f64)]) -> Vec<Plot> {
    let hertz = setup.hertz();
    let a = hertz.contact_radius(finest.force);
    let p0 = hertz.peak_pressure(finest.force);
    let dense: Vec<f64> = (0..=100).map(|k| 1.2 * k as f64 / 100.0).collect();
    let mut fem: Vec<(f64, f64)> = finest
        .points
        .iter()
        .map(|p| {
            let x = finest.mesh.nodes[p.node];
            (
                (x.x * x.x + x.y * x.y).sqrt() / a,
                p.pressure().unwrap_or(0.0) / p0,
            )
        })
        .collect();
    fem.sort_by(|l, r| l.0.total_cmp(&r.0));
    let last = study.last().map_or(1.0, |s| s.1);
    vec![
        Plot {
            name: "pressure".into(),
            title: "Contact pressure against Hertz, finest level".into(),
            x_label: "r / a (Hertz, at the computed force)".into(),
            y_label: "p / p0".into(),
            log_x: false,
            log_y: false,
            series: vec![
                PlotSeries {
                    label: "Hertz: √(1 − r²/a²)".into(),
                    x: dense.clone(),
                    y: dense
                        .iter()
                        .map(|&r| hertz.pressure(finest.force, r * a) / p0)
                        .collect(),
                    style: SeriesStyle::Line,
                },
                PlotSeries {
                    label: "FEM, nodal f/A (penalty contact)".into(),
                    x: fem.iter().map(|p| p.0).collect(),
                    y: fem.iter().map(|p| p.1).collect(),
                    style: SeriesStyle::Points,
                },
            ],
        },
        Plot {
            name: "penalty".into(),
            title: format!("Penalty study, {0}³ cells", setup.penalty_study_divisions),
            x_label: "ε_N [Pa/m]".into(),
            y_label: "|F/F(largest ε_N) − 1|".into(),
            log_x: true,
            log_y: true,
            series: vec![PlotSeries {
                label: "total contact force".into(),
                x: study[..study.len() - 1].iter().map(|s| s.0).collect(),
                y: study[..study.len() - 1]
                    .iter()
                    .map(|s| (s.1 / last - 1.0).abs().max(1e-16))
                    .collect(),
                style: SeriesStyle::Line,
            }],
        },
    ]
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;

    fn hertz() -> Hertz {
        Hertz {
            youngs_modulus: 2e6,
            poissons_ratio: 0.3,
            radius: 0.05,
        }
    }

    /// Deep below the contact the axis approach is Hertz's δ = a²/R (the
    /// remainder falls as 1/ζ: 1e-6 of it at ζ = 1e6).
    #[test]
    fn the_axis_approach_tends_to_hertz_delta() {
        let h = hertz();
        let f = 0.06;
        let a = h.contact_radius(f);
        assert_relative_eq!(
            h.approach_to_depth(f, 1e6 * a),
            a * a / h.radius,
            max_relative = 1e-5
        );
    }

    /// Its derivative is the axis strain (σ_z − 2ν σ_r)/E of Johnson's eq.
    /// 3.45 (central differences, step 1e-6 a: error ~1e-10 relative).
    #[test]
    fn the_axis_approach_integrates_johnsons_axis_strain() {
        let h = hertz();
        let f = 0.06;
        let (a, p0, nu) = (h.contact_radius(f), h.peak_pressure(f), h.poissons_ratio);
        for zeta in [0.3, 1.0, 2.5] {
            let z = zeta * a;
            let step = 1e-6 * a;
            let strain = (h.approach_to_depth(f, z + step) - h.approach_to_depth(f, z - step))
                / (2.0 * step);
            let sz = -p0 / (1.0 + zeta * zeta);
            let sr =
                p0 * (-(1.0 + nu) * (1.0 - zeta * (1.0 / zeta).atan()) + 0.5 / (1.0 + zeta * zeta));
            assert_relative_eq!(
                -strain,
                (sz - 2.0 * nu * sr) / h.youngs_modulus,
                max_relative = 1e-7
            );
        }
    }

    /// F = ∫ p dA over the contact circle: 2π ∫ p0 √(1 − r²/a²) r dr = (2/3) π a² p0.
    #[test]
    fn the_pressure_integrates_to_the_force() {
        let h = hertz();
        let f = 0.06;
        let a = h.contact_radius(f);
        let n = 200_000;
        let integral: f64 = (0..n)
            .map(|k| {
                let r = (k as f64 + 0.5) / n as f64 * a;
                2.0 * std::f64::consts::PI * r * h.pressure(f, r) * a / n as f64
            })
            .sum();
        assert_relative_eq!(integral, f, max_relative = 1e-5);
    }
}
