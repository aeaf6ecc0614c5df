//! The `sliding-block` case kind: an elastic block pressed on a rigid
//! plane and then dragged along it, against Coulomb's law: the base sticks
//! while the tangential load T is below μN and slides, carrying exactly
//! T = μN, once it would exceed it.
//!
//! The block [0, L] × [0, W] × [0, H] stands on the plane z = 0 through
//! penalty contact (ε_N, ε_T) with friction μ. Its top face is driven: first
//! down by d (the normal load N builds up, read as Σ f_N), then along x by
//! s up to s_max at fixed d (u_y = 0 throughout). T = −Σ f_T,x, the
//! friction force the block exerts on the plane.
//!
//! What holds exactly, and is asserted:
//! - sticking: while no base node slips, the block is the same as one whose
//!   base is bonded to the plane, up to the penalty's compliance: the
//!   tangential stiffness T/s matches that of the bonded block (a linear
//!   solve with the base clamped) to O(E/(ε h));
//! - sliding: once every base node slips, each carries μ f_N along the
//!   slip, so T = μN to the Newton tolerance, however the pressure is
//!   distributed;
//! - in between, slip starts at the base's edges, where the shear of a
//!   clamped block concentrates (partial slip, as in Cattaneo–Mindlin), so
//!   the curve T(s) bends over before it reaches μN.

use super::{PENALTY, contact_artifact, elastic, measured, own_table};
use crate::case::{Case, CaseError, CaseFile};
use crate::compare::Measured;
use crate::results::{Plot, PlotSeries, SeriesStyle};
use crate::run::Outcome;
use crate::units::Dimension;
use nalgebra::{Point3, Vector3};
use serde::Deserialize;
use std::collections::BTreeMap;
use std::path::Path;
use tavi_solver::contact::friction::Coulomb;
use tavi_solver::contact::obstacle::Obstacle;
use tavi_solver::contact::surface::ContactSurface;
use tavi_solver::contact::{Contact, ContactPoint, Interaction, Penalty};
use tavi_solver::fem::dofs::DofMap;
use tavi_solver::fem::linear_elastic::LinearElastic;
use tavi_solver::fem::linear_solver::LinearSolver;
use tavi_solver::fem::material::{Material, PointState};
use tavi_solver::fem::newton::{Equilibrium, NewtonSettings};
use tavi_solver::fem::solid::{Formulation, Solid};
use tavi_solver::mesh::generate::cuboid;
use tavi_solver::mesh::{TagRef, TetMesh};
use toml::Spanned;

/// The `[sliding]` table.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SlidingSpec {
    /// [L, W, H].
    pub size: [Spanned<String>; 3],
    pub divisions: Spanned<[usize; 3]>,
    /// μ.
    pub friction: Spanned<f64>,
    /// ε_N and ε_T [Pa/m].
    pub penalty: Spanned<String>,
    pub tangential_penalty: Spanned<String>,
    /// d, the top's downward displacement, in `press_steps` steps.
    pub press: Spanned<String>,
    pub press_steps: Spanned<usize>,
    /// s_max, the top's displacement along x, in `drag_steps` steps.
    pub drag: Spanned<String>,
    pub drag_steps: Spanned<usize>,
}

#[derive(Clone, Debug, PartialEq)]
pub struct Setup {
    pub elastic: LinearElastic,
    pub size: [f64; 3],
    pub divisions: [usize; 3],
    pub friction: f64,
    pub penalty: f64,
    pub tangential_penalty: f64,
    pub press: f64,
    pub press_steps: usize,
    pub drag: f64,
    pub drag_steps: usize,
}

pub fn setup(path: &Path, source: &str, file: &CaseFile) -> Result<Setup, CaseError> {
    let (spec, f) = own_table(
        path,
        source,
        file,
        "sliding",
        file.sliding.as_ref(),
        "size, divisions, friction, penalty, tangential_penalty, press, press_steps, drag, drag_steps",
    )?;
    let mut size = [0.0; 3];
    for (l, s) in size.iter_mut().zip(&spec.size) {
        *l = f.positive(s, "size", Dimension::LENGTH)?;
    }
    let divisions = *spec.divisions.get_ref();
    if divisions.iter().any(|&n| n == 0 || n > 40) {
        return f.error(
            Some(spec.divisions.span()),
            "divisions",
            format!("expected 1 to 40 cells per direction, found {divisions:?}"),
        );
    }
    Ok(Setup {
        elastic: elastic(path, source, file)?,
        size,
        divisions,
        friction: f.number_in(&spec.friction, "friction", 1e-6, 10.0)?,
        penalty: f.positive(&spec.penalty, "penalty", PENALTY)?,
        tangential_penalty: f.positive(&spec.tangential_penalty, "tangential_penalty", PENALTY)?,
        press: f.positive(&spec.press, "press", Dimension::LENGTH)?,
        press_steps: f.count_in(&spec.press_steps, "press_steps", 1, 100)?,
        drag: f.positive(&spec.drag, "drag", Dimension::LENGTH)?,
        drag_steps: f.count_in(&spec.drag_steps, "drag_steps", 2, 400)?,
    })
}

/// One converged drag step.
#[derive(Clone, Debug)]
pub struct DragStep {
    /// s [m].
    pub drag: f64,
    /// N = Σ f_N and T = −Σ f_T,x [N] (the drag the plane resists).
    pub normal: f64,
    pub tangential: f64,
    /// Slipping base nodes over active ones.
    pub slipping_fraction: f64,
    /// Σ |f_T| / (μ Σ f_N) over the slipping nodes (1 on the cone).
    pub cone: f64,
    pub iterations: usize,
}

impl DragStep {
    /// T/(μN): 1 on the Coulomb limit.
    pub fn load_ratio(&self, mu: f64) -> f64 {
        self.tangential / (mu * self.normal)
    }
}

/// The block and its driven top.
fn block(setup: &Setup) -> (TetMesh, DofMap, Vec<usize>) {
    let mesh = cuboid([0.0; 3], setup.size, setup.divisions);
    let top = mesh.nodes_with_tag(
        2,
        mesh.resolve_tag(2, &TagRef::Name("z1".into()))
            .expect("cuboid names z1"),
    );
    let mut dofs = DofMap::new(mesh.n_nodes());
    for &n in &top {
        for c in 0..3 {
            dofs.prescribe(n, c, 0.0);
        }
    }
    (mesh, dofs, top)
}

/// The pressed and dragged block.
pub struct Dragged {
    /// Every drag step (the pressing steps are not recorded).
    pub steps: Vec<DragStep>,
    pub mesh: TetMesh,
    /// The final state.
    pub displacement: Vec<f64>,
    pub points: Vec<ContactPoint>,
}

/// Presses and drags the block.
pub fn drag(setup: &Setup) -> Result<Dragged, String> {
    let (mesh, dofs, top) = block(setup);
    let base = ContactSurface::from_tag(
        &mesh,
        mesh.resolve_tag(2, &TagRef::Name("z0".into()))
            .map_err(|e| e.to_string())?,
    )
    .map_err(|e| e.to_string())?;
    let contact = Contact::new(vec![Interaction::Obstacle {
        surface: base,
        obstacle: Obstacle::Plane {
            point: Point3::origin(),
            normal: Vector3::z_axis(),
        },
        penalty: Penalty {
            normal: setup.penalty,
            tangential: setup.tangential_penalty,
            friction: Coulomb {
                coefficient: setup.friction,
            },
        },
    }]);
    let law = Material::LinearElastic(setup.elastic);
    let solid = Solid::uniform(&mesh, &law, &[], Formulation::Standard)
        .map_err(|e| e.to_string())?
        .with_contact(&contact);
    let equilibrium = Equilibrium::new(
        &solid,
        dofs,
        NewtonSettings::default(),
        LinearSolver::Cholesky,
    );
    let mut u = vec![0.0; solid.n_dofs()];
    let states = vec![PointState::default(); mesh.n_tets()];
    let external = vec![0.0; solid.n_dofs()];
    let mut steps = Vec::new();
    let mut last = Vec::new();
    let path = (1..=setup.press_steps)
        .map(|k| (0.0, setup.press * k as f64 / setup.press_steps as f64))
        .chain(
            (1..=setup.drag_steps)
                .map(|k| (setup.drag * k as f64 / setup.drag_steps as f64, setup.press)),
        );
    for (k, (s, d)) in path.enumerate() {
        let mut target = vec![0.0; solid.n_dofs()];
        for &n in &top {
            target[3 * n] = s;
            target[3 * n + 2] = -d;
        }
        let converged = equilibrium
            .solve(k + 1, &mut u, &target, &external, &states, None)
            .map_err(|e| format!("drag {s:e} m, press {d:e} m: {e}"))?;
        let evaluation = converged.evaluation.contact.expect("the block has contact");
        contact.commit(&evaluation, &u);
        if k >= setup.press_steps {
            let points = &evaluation.points;
            steps.push(DragStep {
                drag: s,
                normal: points.iter().map(|p| p.normal_force).sum(),
                tangential: -points.iter().map(|p| p.tangential_force.x).sum::<f64>(),
                slipping_fraction: points.iter().filter(|p| p.slipping).count() as f64
                    / points.len().max(1) as f64,
                cone: {
                    let slipping = points.iter().filter(|p| p.slipping);
                    let (t, n) = slipping.fold((0.0, 0.0), |(t, n), p| {
                        (t + p.tangential_force.norm(), n + p.normal_force)
                    });
                    if n > 0.0 {
                        t / (setup.friction * n)
                    } else {
                        0.0
                    }
                },
                iterations: converged.record.iterations,
            });
        }
        last = evaluation.points;
    }
    Ok(Dragged {
        steps,
        displacement: u,
        points: last,
        mesh,
    })
}

/// T/s of the block with its base bonded to the plane (u = 0 on z = 0).
pub fn bonded_stiffness(setup: &Setup) -> Result<f64, String> {
    let (mesh, mut dofs, top) = block(setup);
    for n in mesh.nodes_with_tag(
        2,
        mesh.resolve_tag(2, &TagRef::Name("z0".into()))
            .map_err(|e| e.to_string())?,
    ) {
        for c in 0..3 {
            dofs.prescribe(n, c, 0.0);
        }
    }
    let law = Material::LinearElastic(setup.elastic);
    let solid =
        Solid::uniform(&mesh, &law, &[], Formulation::Standard).map_err(|e| e.to_string())?;
    let equilibrium = Equilibrium::new(
        &solid,
        dofs,
        NewtonSettings::default(),
        LinearSolver::Cholesky,
    );
    let mut u = vec![0.0; solid.n_dofs()];
    let mut target = vec![0.0; solid.n_dofs()];
    for &n in &top {
        target[3 * n] = setup.drag;
    }
    let states = vec![PointState::default(); mesh.n_tets()];
    let converged = equilibrium
        .solve(
            1,
            &mut u,
            &target,
            &vec![0.0; solid.n_dofs()],
            &states,
            None,
        )
        .map_err(|e| e.to_string())?;
    let reaction: f64 = top.iter().map(|&n| converged.evaluation.force[3 * n]).sum();
    Ok(reaction / setup.drag)
}

pub fn run(case: &Case, out_dir: &Path, progress: &dyn Fn(&str)) -> Result<Outcome, CaseError> {
    let setup = setup(&case.path, &case.source, &case.file)?;
    let fail = |e: String| CaseError::new(&case.path, "", None, e);
    progress("press and drag");
    let dragged = drag(&setup).map_err(fail)?;
    let steps = &dragged.steps;
    let bonded = bonded_stiffness(&setup).map_err(fail)?;
    let mu = setup.friction;
    let first = &steps[0];
    let last = steps.last().expect("two drag steps");
    let mut m: BTreeMap<String, Measured> = BTreeMap::new();
    m.insert(
        "stick.stiffness".into(),
        measured(
            first.tangential / first.drag,
            "N/m",
            Some((
                bonded,
                "T/s of the same block with its base bonded (u = 0 on z = 0)".into(),
            )),
            "analytic",
        ),
    );
    m.insert(
        "stick.slipping_fraction".into(),
        measured(first.slipping_fraction, "1", None, "analytic"),
    );
    m.insert(
        "stick.load_ratio".into(),
        measured(first.load_ratio(mu), "1", None, "analytic"),
    );
    m.insert(
        "slide.slipping_fraction".into(),
        measured(last.slipping_fraction, "1", None, "analytic"),
    );
    m.insert(
        "slide.cone_ratio".into(),
        measured(
            last.cone,
            "1",
            Some((
                1.0,
                "every slipping node on the Coulomb cone, |f_T| = μ f_N".into(),
            )),
            "analytic",
        ),
    );
    m.insert(
        "slide.friction_ratio".into(),
        measured(
            last.tangential / last.normal,
            "1",
            Some((mu, "Coulomb: T = μN once every base node slips".into())),
            "analytic",
        ),
    );
    let below: Vec<&DragStep> = steps
        .iter()
        .filter(|s| s.slipping_fraction == 0.0)
        .collect();
    m.insert(
        "stick.largest_load_ratio".into(),
        measured(
            below.iter().map(|s| s.load_ratio(mu)).fold(0.0, f64::max),
            "1",
            None,
            "analytic",
        ),
    );
    m.insert(
        "load_ratio.max".into(),
        measured(
            steps.iter().map(|s| s.load_ratio(mu)).fold(0.0, f64::max),
            "1",
            None,
            "analytic",
        ),
    );
    m.insert(
        "newton.iterations.max".into(),
        measured(
            steps.iter().map(|s| s.iterations).max().unwrap_or(0) as f64,
            "1",
            None,
            "analytic",
        ),
    );
    let quantities = case.judge(&m)?;
    let artifacts = contact_artifact(
        case,
        out_dir,
        "final",
        (&dragged.mesh, &dragged.displacement, &dragged.points),
        "the block sliding at the end of the drag: displacement, contact force (normal and friction), pressure and gap on the base",
    )
    .map_err(fail)?;
    let s_mm: Vec<f64> = steps.iter().map(|s| s.drag * 1e3).collect();
    let n_last = last.normal;
    Ok(Outcome {
        quantities,
        studies: vec![],
        artifacts,
        comparisons: vec![],
        external: None,
        plots: vec![Plot {
            name: "drag".into(),
            title: format!("Sliding block, μ = {mu}: tangential load against the top's drag"),
            x_label: "s [mm]".into(),
            y_label: "T / (μN)".into(),
            log_x: false,
            log_y: false,
            series: vec![
                PlotSeries {
                    label: "FEM, penalty contact with Coulomb friction".into(),
                    x: s_mm.clone(),
                    y: steps.iter().map(|s| s.load_ratio(mu)).collect(),
                    style: SeriesStyle::Points,
                },
                PlotSeries {
                    label: "bonded base (stick), T = K s".into(),
                    x: vec![0.0, 1.2 * mu * n_last / bonded * 1e3],
                    y: vec![0.0, 1.2],
                    style: SeriesStyle::Line,
                },
                PlotSeries {
                    label: "Coulomb limit T = μN".into(),
                    x: vec![0.0, *s_mm.last().expect("steps")],
                    y: vec![1.0, 1.0],
                    style: SeriesStyle::Line,
                },
                PlotSeries {
                    label: "fraction of base nodes slipping".into(),
                    x: s_mm,
                    y: steps.iter().map(|s| s.slipping_fraction).collect(),
                    style: SeriesStyle::Line,
                },
            ],
        }],
    })
}
