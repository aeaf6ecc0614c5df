//! The `contact-patch` case kind: the contact patch test (Taylor &
//! Papadopoulos 1991, Int. J. Numer. Meth. Eng. 32:1085; Crisfield 2000).
//! Two stacked blocks with non-matching meshes, pressed together by a
//! uniform pressure p, must carry the uniform stress σ_zz = −p across the
//! interface: the exact solution is a homogeneous uniaxial stress, in the
//! P1 space of both blocks, so any departure is the contact
//! discretisation's.
//!
//! Each block is [0, L]² in x, y; the lower one stands on z = 0 (u_z = 0),
//! the upper one on it, loaded by p on its top; u_x = 0 on x = 0 and
//! u_y = 0 on y = 0 for both; the other faces are free. Penalty
//! node-to-surface contact joins them, two ways:
//! - one pass: the upper block's bottom nodes (slave) against the lower
//!   block's top triangles (master). The master receives Σ_s N_i(ξ_s) f_s,
//!   a nodal quadrature of ∫ N_i p dA that is not exact where slave and
//!   master triangles do not nest, so the master side is loaded unevenly
//!   whatever the penalty: one-pass node-to-segment fails the patch test
//!   (Taylor & Papadopoulos 1991);
//! - two passes: each surface slave to the other, each with ε_N/2. As
//!   ε_N → ∞ both surfaces' nodes are held on the other's, which the
//!   uniform state satisfies, so the departure vanishes in the limit.
//!
//! The measure is the largest |σ_zz/(−p) − 1| over all elements at each
//! penalty of a study, and the total contact force against p L².
//!
//! Observed: one pass stalls at a few percent whatever the penalty, as the
//! theory says; two passes fall towards zero, but more slowly than 1/ε_N
//! (0.2 to 0.6 per decade observed: in the limit the two passes
//! over-constrain the interface, and a penalised over-constrained problem
//! approaches its limit at a locking-like rate). A mortar
//! (segment-to-segment) discretisation would pass exactly; it is not
//! implemented.

use super::{PENALTY, contact_artifact, elastic, measured, own_table};
use crate::case::{Case, CaseError, CaseFile};
use crate::compare::Measured;
use crate::results::{Plot, PlotSeries, SeriesStyle};
use crate::run::Outcome;
use crate::units::Dimension;
use serde::Deserialize;
use std::collections::BTreeMap;
use std::path::Path;
use tavi_solver::contact::friction::Coulomb;
use tavi_solver::contact::surface::ContactSurface;
use tavi_solver::contact::{Contact, Interaction, Penalty};
use tavi_solver::fem::dofs::DofMap;
use tavi_solver::fem::linear_elastic::LinearElastic;
use tavi_solver::fem::linear_solver::LinearSolver;
use tavi_solver::fem::material::Material;
use tavi_solver::fem::newton::NewtonSettings;
use tavi_solver::fem::solid::{Formulation, Solid};
use tavi_solver::fem::statics::solve_path;
use tavi_solver::mesh::generate::{cuboid, union};
use tavi_solver::mesh::{TagRef, TetMesh};
use toml::Spanned;

/// The `[patch]` table.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PatchSpec {
    /// L, the blocks' edge.
    pub size: Spanned<String>,
    /// Cells [nx, ny, nz] of the lower and the upper block.
    pub lower_divisions: Spanned<[usize; 3]>,
    pub upper_divisions: Spanned<[usize; 3]>,
    /// p on the upper block's top.
    pub pressure: Spanned<String>,
    /// ε_N of the study, increasing.
    pub penalties: Spanned<Vec<String>>,
}

#[derive(Clone, Debug, PartialEq)]
pub struct Setup {
    pub elastic: LinearElastic,
    pub size: f64,
    pub lower: [usize; 3],
    pub upper: [usize; 3],
    pub pressure: f64,
    pub penalties: Vec<f64>,
}

pub fn setup(path: &Path, source: &str, file: &CaseFile) -> Result<Setup, CaseError> {
    let (spec, f) = own_table(
        path,
        source,
        file,
        "patch",
        file.patch.as_ref(),
        "size, lower_divisions, upper_divisions, pressure, penalties",
    )?;
    for (field, d) in [
        ("lower_divisions", &spec.lower_divisions),
        ("upper_divisions", &spec.upper_divisions),
    ] {
        if d.get_ref().iter().any(|&n| n == 0 || n > 30) {
            return f.error(
                Some(d.span()),
                field,
                format!(
                    "expected 1 to 30 cells per direction, found {:?}",
                    d.get_ref()
                ),
            );
        }
    }
    if spec.lower_divisions.get_ref()[..2] == spec.upper_divisions.get_ref()[..2] {
        return f.error(
            Some(spec.upper_divisions.span()),
            "upper_divisions",
            "the patch test needs non-matching interface meshes: give the blocks different x or y divisions".into(),
        );
    }
    let penalties = f.positive_list(&spec.penalties, "penalties", PENALTY)?;
    if penalties.len() < 3 || penalties.windows(2).any(|w| w[1] <= w[0]) {
        return f.error(
            Some(spec.penalties.span()),
            "penalties",
            "expected three or more increasing penalties".into(),
        );
    }
    Ok(Setup {
        elastic: elastic(path, source, file)?,
        size: f.positive(&spec.size, "size", Dimension::LENGTH)?,
        lower: *spec.lower_divisions.get_ref(),
        upper: *spec.upper_divisions.get_ref(),
        pressure: f.positive(&spec.pressure, "pressure", Dimension::PRESSURE)?,
        penalties,
    })
}

/// What one solve shows.
struct Patch {
    mesh: TetMesh,
    displacement: Vec<f64>,
    points: Vec<tavi_solver::contact::ContactPoint>,
    /// max |σ_zz/(−p) − 1| over the elements.
    stress: f64,
    /// Σ f_N over both passes against p L².
    force: f64,
    iterations: usize,
}

fn solve(setup: &Setup, penalty: f64, passes: usize) -> Result<Patch, String> {
    let l = setup.size;
    let mesh: TetMesh = union(
        &cuboid([0.0; 3], [l; 3], setup.lower),
        &cuboid([0.0, 0.0, l], [l; 3], setup.upper),
        10,
        "upper.",
    );
    let tag = |name: &str| {
        mesh.resolve_tag(2, &TagRef::Name(name.into()))
            .map_err(|e| e.to_string())
    };
    let surface = |name: &str| -> Result<ContactSurface, String> {
        ContactSurface::from_tag(&mesh, tag(name)?).map_err(|e| e.to_string())
    };
    let share = Penalty {
        normal: penalty / passes as f64,
        tangential: penalty / passes as f64,
        friction: Coulomb { coefficient: 0.0 },
    };
    let search_distance = 0.25 * l;
    let mut interactions = vec![Interaction::Surface {
        slave: surface("upper.z0")?,
        master: surface("z1")?,
        penalty: share,
        search_distance,
    }];
    if passes == 2 {
        interactions.push(Interaction::Surface {
            slave: surface("z1")?,
            master: surface("upper.z0")?,
            penalty: share,
            search_distance,
        });
    }
    let contact = Contact::new(interactions);
    let law = Material::LinearElastic(setup.elastic);
    let solid = Solid::uniform(&mesh, &law, &[], Formulation::Standard)
        .map_err(|e| e.to_string())?
        .with_contact(&contact);
    let mut dofs = DofMap::new(mesh.n_nodes());
    for name in ["x0", "upper.x0"] {
        for node in mesh.nodes_with_tag(2, tag(name)?) {
            dofs.prescribe(node, 0, 0.0);
        }
    }
    for name in ["y0", "upper.y0"] {
        for node in mesh.nodes_with_tag(2, tag(name)?) {
            dofs.prescribe(node, 1, 0.0);
        }
    }
    for node in mesh.nodes_with_tag(2, tag("z0")?) {
        dofs.prescribe(node, 2, 0.0);
    }
    // Consistent nodal loads of the uniform pressure on the top.
    let mut external = vec![0.0; solid.n_dofs()];
    for &face in &mesh.faces_with_tag(tag("upper.z1")?) {
        let [a, b, c] = mesh.faces[face];
        let area = 0.5
            * (mesh.nodes[b] - mesh.nodes[a])
                .cross(&(mesh.nodes[c] - mesh.nodes[a]))
                .norm();
        for n in [a, b, c] {
            external[3 * n + 2] -= setup.pressure * area / 3.0;
        }
    }
    let solution = solve_path(
        &solid,
        dofs,
        &external,
        &[1.0],
        NewtonSettings::default(),
        LinearSolver::Cholesky,
        |_, _| {},
    )
    .map_err(|e| e.to_string())?;
    let stresses = solid
        .element_stresses(&solution.displacement, &solution.states)
        .map_err(|e| e.to_string())?;
    let step = solution.steps.last().expect("one step");
    let total: f64 = step.contact.iter().map(|p| p.normal_force).sum();
    let points = step.contact.clone();
    Ok(Patch {
        mesh,
        displacement: solution.displacement,
        points,
        stress: stresses
            .iter()
            .map(|s| (s[(2, 2)] / -setup.pressure - 1.0).abs())
            .fold(0.0, f64::max),
        force: total / (setup.pressure * l * l),
        iterations: step.record.iterations,
    })
}

pub fn run(case: &Case, out_dir: &Path, progress: &dyn Fn(&str)) -> Result<Outcome, CaseError> {
    let setup = setup(&case.path, &case.source, &case.file)?;
    let fail = |e: String| CaseError::new(&case.path, "", None, e);
    let mut m: BTreeMap<String, Measured> = BTreeMap::new();
    let mut series = Vec::new();
    let mut iterations = 0;
    let mut two_pass_last = None;
    for (passes, name) in [(1, "one_pass"), (2, "two_pass")] {
        let mut study = Vec::new();
        for &penalty in &setup.penalties {
            progress(&format!("{name}, ε_N = {penalty:e} Pa/m"));
            let s = solve(&setup, penalty, passes)
                .map_err(|e| fail(format!("{name}, penalty {penalty:e} Pa/m: {e}")))?;
            iterations = iterations.max(s.iterations);
            study.push(s);
        }
        let last = study.last().expect("three penalties");
        m.insert(
            format!("{name}.stress_deviation"),
            measured(last.stress, "1", None, "analytic"),
        );
        m.insert(
            format!("{name}.force"),
            measured(
                last.force,
                "1",
                Some((1.0, "p L², the load on the top".into())),
                "analytic",
            ),
        );
        let k = study.len();
        let ratio = setup.penalties[k - 1] / setup.penalties[k - 2];
        m.insert(
            format!("{name}.penalty_order"),
            measured(
                (study[k - 2].stress / study[k - 1].stress).ln() / ratio.ln(),
                "1",
                None,
                "theory",
            ),
        );
        series.push(PlotSeries {
            label: match passes {
                1 => "one pass (upper block slave)".into(),
                _ => "two passes (each block slave, ε_N/2 each)".into(),
            },
            x: setup.penalties.clone(),
            y: study.iter().map(|s| s.stress.max(1e-16)).collect(),
            style: SeriesStyle::Line,
        });
        if passes == 2 {
            two_pass_last = study.pop();
        }
    }
    m.insert(
        "newton.iterations.max".into(),
        measured(iterations as f64, "1", None, "analytic"),
    );
    let quantities = case.judge(&m)?;
    let last = two_pass_last.expect("two passes were solved");
    let artifacts = contact_artifact(
        case,
        out_dir,
        "two-pass",
        (&last.mesh, &last.displacement, &last.points),
        "two passes at the largest penalty: displacement, contact force, pressure and gap on both interface surfaces",
    )
    .map_err(fail)?;
    Ok(Outcome {
        quantities,
        studies: vec![],
        artifacts,
        comparisons: vec![],
        external: None,
        plots: vec![Plot {
            name: "patch".into(),
            title: format!(
                "Contact patch test: {:?} cells on {:?}, largest stress departure",
                setup.upper, setup.lower
            ),
            x_label: "ε_N [Pa/m]".into(),
            y_label: "max |σ_zz/(−p) − 1|".into(),
            log_x: true,
            log_y: true,
            series,
        }],
    })
}
