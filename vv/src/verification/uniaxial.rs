//! The `uniaxial-stretch` case kind: a block under homogeneous uniaxial
//! stress, stretched along x through a path of stretches, against the
//! closed-form nominal stress of its law.
//!
//! The block [0, L] × [0, W] × [0, H] holds the symmetry conditions u_x = 0
//! on x = 0, u_y = 0 on y = 0, u_z = 0 on z = 0, and u_x = (λ − 1) L on
//! x = L; the faces y = W and z = H are free. The exact solution is the
//! homogeneous deformation F = diag(λ, s, s) with the lateral stretch s
//! making P22 = P33 = 0. A linear displacement field lies in the P1 space,
//! so every mesh reproduces it exactly: the case verifies the whole
//! pipeline (law → element → assembly → Newton → reactions), not a
//! discretisation. The nominal (first Piola) stress is read from the
//! reactions, P11 = Σ (x-reactions on x = L) / (W H), at every path point.
//!
//! References, per law:
//! - `mooney-rivlin`, `ogden`, `neo-hookean`: the incompressible closed
//!   form P(λ) along F = diag(λ, λ^(−½), λ^(−½)) (Mooney–Rivlin:
//!   2 (λ − λ⁻²)(C10 + C01/λ); Ogden: Σ μ_p (λ^(α_p−1) − λ^(−α_p/2−1));
//!   neo-Hookean: μ (λ − λ⁻²); Treloar, "The Physics of Rubber
//!   Elasticity", 1975; Ogden 1972). The laws are compressible, so they
//!   depart from it by O(μ0/κ); the case file states the tolerance that
//!   ratio sets.
//! - `corotational`, `linear-elastic`: P11 = E (λ − 1) exactly (both are
//!   linear in U − I = F − I at R = I).
//! - `j2`: the exact uniaxial-stress path of `J2Plasticity::uniaxial_stress_path`
//!   in the engineering strain λ − 1 (the corotated law sees the Biot
//!   strain U − I = F − I, and P = R σ̃ = σ̃ at R = I), with the equivalent
//!   plastic strain Σ |Δ(ε − σ/E)| along it.
//!
//! Independently of the closed form, each point is also held against the
//! law's own homogeneous response (s found by a scalar Newton solve on
//! P22(diag(λ, s, s)) = 0; the closed form again for J2): the two differ
//! only by what the pipeline adds, Newton's tolerance and rounding.

use crate::case::{CaseError, CaseFile, Divisions, FormulationSpec, LinearSolverSpec};
use crate::compare::Measured;
use crate::material_law;
use crate::results::{Plot, PlotSeries, SeriesStyle};
use crate::run::Outcome;
use crate::units::{Dimension, parse_quantity};
use serde::Deserialize;
use std::collections::BTreeMap;
use std::path::Path;
use tavi_solver::fem::dofs::DofMap;
use tavi_solver::fem::linear_elastic::LinearElastic;
use tavi_solver::fem::linear_solver::LinearSolver;
use tavi_solver::fem::material::{Material, PointState};
use tavi_solver::fem::newton::NewtonSettings;
use tavi_solver::fem::solid::{Formulation, Solid};
use tavi_solver::fem::statics::solve_path;
use tavi_solver::mesh::TetMesh;
use tavi_solver::mesh::generate::cuboid;
use toml::Spanned;

/// The `[uniaxial]` table.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct UniaxialSpec {
    /// Edge lengths [L, W, H], e.g. `["1 mm", "1 mm", "1 mm"]`.
    pub size: [Spanned<String>; 3],
    /// Cells per direction, `n` or `[nx, ny, nz]`.
    pub divisions: Spanned<Divisions>,
    /// Waypoints of the stretch λ, starting from λ = 1 …
    pub stretch: Option<Spanned<Vec<f64>>>,
    /// … or of the engineering strain λ − 1, starting from 0.
    pub strain: Option<Spanned<Vec<f64>>>,
    /// The largest step between path points, in the waypoints' measure:
    /// each leg between waypoints is split into equal steps no longer.
    pub max_increment: Spanned<f64>,
}

/// How the path is written (and plotted).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum PathMeasure {
    Stretch,
    Strain,
}

/// A `uniaxial-stretch` case, checked and in SI.
#[derive(Clone, Debug, PartialEq)]
pub struct Setup {
    pub law: Material,
    pub size: [f64; 3],
    pub divisions: [usize; 3],
    pub measure: PathMeasure,
    /// λ at each path point (the start, λ = 1, excluded).
    pub stretches: Vec<f64>,
    pub solver: SolverChoice,
}

/// The Newton driver's linear solver and formulation.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SolverChoice {
    pub linear: LinearSolver,
    pub formulation: Formulation,
}

/// Most path points a case may ask for.
const MAX_POINTS: usize = 10_000;

/// Tables a homogeneous-deformation kind fixes itself, with what to do
/// instead: any of them present is an error rather than silently ignored.
pub(crate) fn reject_foreign_tables(
    path: &Path,
    source: &str,
    file: &CaseFile,
    own: &str,
) -> Result<(), CaseError> {
    let kind = file.kind.as_str();
    let present = [
        ("mesh", file.mesh.is_some()),
        ("boundary", !file.boundary.is_empty()),
        ("manufactured", file.manufactured.is_some()),
        ("lame", file.lame.is_some()),
        ("comparison", file.comparison.is_some()),
        // Hertz is solved by FEniCSx too (reference/fenicsx/hertz_contact.py),
        // Poiseuille and the dam break by LAMMPS (reference/lammps/).
        (
            "external",
            file.external.is_some()
                && !matches!(
                    file.kind,
                    crate::case::CaseKind::HertzContact
                        | crate::case::CaseKind::SphPoiseuille
                        | crate::case::CaseKind::SphDamBreak
                ),
        ),
        (
            "fluid",
            file.fluid.is_some() && !file.kind.as_str().starts_with("sph-"),
        ),
        ("vibrating_bar", file.vibrating_bar.is_some()),
    ];
    if let Some((table, _)) = present.iter().find(|(_, p)| *p) {
        return Err(CaseError::new(
            path,
            source,
            None,
            format!(
                "{table}: a {kind} case meshes its own block and fixes its own conditions (size and divisions go in [{own}]); remove [{table}]"
            ),
        ));
    }
    Ok(())
}

/// The [solver] choices a Newton-driven kind honours.
pub(crate) fn solver_choice(file: &CaseFile) -> SolverChoice {
    SolverChoice {
        linear: match file.solver.linear {
            LinearSolverSpec::Cholesky => LinearSolver::Cholesky,
            LinearSolverSpec::Cg => LinearSolver::ConjugateGradient {
                relative_tolerance: file.solver.cg_tolerance,
                max_iterations: 10_000,
            },
        },
        formulation: match file.solver.formulation {
            FormulationSpec::Standard => Formulation::Standard,
            FormulationSpec::NodalVolume => Formulation::NodalVolume,
        },
    }
}

/// Block edge lengths and divisions, checked.
pub(crate) fn block(
    path: &Path,
    source: &str,
    table: &str,
    size: &[Spanned<String>; 3],
    divisions: &Spanned<Divisions>,
) -> Result<([f64; 3], [usize; 3]), CaseError> {
    let mut lengths = [0.0; 3];
    for (l, s) in lengths.iter_mut().zip(size) {
        let at =
            |m: String| CaseError::new(path, source, Some(s.span()), format!("{table}.size: {m}"));
        *l = parse_quantity(s.get_ref(), Dimension::LENGTH).map_err(|e| at(e.to_string()))?;
        if !(*l > 0.0 && l.is_finite()) {
            return Err(at(format!(
                "expected a positive length, found {}",
                s.get_ref()
            )));
        }
    }
    let n = divisions.get_ref().per_axis();
    if n.contains(&0) || n.iter().product::<usize>() > 100_000 {
        return Err(CaseError::new(
            path,
            source,
            Some(divisions.span()),
            format!(
                "{table}.divisions: expected 1 to 100 000 cells in all, at least one per direction, found {n:?}"
            ),
        ));
    }
    Ok((lengths, n))
}

/// The law of a finite-strain kind's `[material]` table.
pub(crate) fn material(path: &Path, source: &str, file: &CaseFile) -> Result<Material, CaseError> {
    let spec = file.material.as_ref().ok_or_else(|| {
        CaseError::new(
            path,
            source,
            None,
            format!(
                "material: a {} case needs a [material] table",
                file.kind.as_str()
            ),
        )
    })?;
    material_law::law(path, source, spec)
}

/// Checks the case's `[uniaxial]` and `[material]` tables (on load, and
/// again when it runs).
pub fn setup(path: &Path, source: &str, file: &CaseFile) -> Result<Setup, CaseError> {
    reject_foreign_tables(path, source, file, "uniaxial")?;
    if file.rotation.is_some() {
        return Err(CaseError::new(
            path,
            source,
            None,
            "rotation: [rotation] belongs to rigid-rotation cases; remove it",
        ));
    }
    let spec = file.uniaxial.as_ref().ok_or_else(|| {
        CaseError::new(
            path,
            source,
            None,
            "uniaxial: a uniaxial-stretch case needs a [uniaxial] table (size, divisions, stretch or strain, max_increment)",
        )
    })?;
    let law = material(path, source, file)?;
    let (size, divisions) = block(path, source, "uniaxial", &spec.size, &spec.divisions)?;
    let at = |span: std::ops::Range<usize>, field: &str, m: String| {
        CaseError::new(path, source, Some(span), format!("uniaxial.{field}: {m}"))
    };
    let (measure, waypoints, field) = match (&spec.stretch, &spec.strain) {
        (Some(s), None) => (PathMeasure::Stretch, s, "stretch"),
        (None, Some(s)) => (PathMeasure::Strain, s, "strain"),
        (Some(s), Some(_)) => {
            return Err(at(
                s.span(),
                "stretch",
                "give either `stretch` or `strain`, not both".into(),
            ));
        }
        (None, None) => {
            return Err(CaseError::new(
                path,
                source,
                None,
                "uniaxial: give the path's waypoints as `stretch` (λ, from 1) or `strain` (λ − 1, from 0)",
            ));
        }
    };
    let offset = match measure {
        PathMeasure::Stretch => 0.0,
        PathMeasure::Strain => 1.0,
    };
    let lambdas: Vec<f64> = waypoints.get_ref().iter().map(|w| w + offset).collect();
    if lambdas.is_empty()
        || lambdas
            .iter()
            .any(|l| !(l.is_finite() && *l > 0.05 && *l < 20.0))
    {
        return Err(at(
            waypoints.span(),
            field,
            "expected one or more waypoints with stretches λ in (0.05, 20)".into(),
        ));
    }
    let mut previous = 1.0;
    for &l in &lambdas {
        if l == previous {
            return Err(at(
                waypoints.span(),
                field,
                format!(
                    "waypoint {} repeats the point before it: each leg must move",
                    l - offset
                ),
            ));
        }
        previous = l;
    }
    let increment = *spec.max_increment.get_ref();
    if !(increment > 0.0 && increment.is_finite()) {
        return Err(at(
            spec.max_increment.span(),
            "max_increment",
            format!("expected a positive step, found {increment}"),
        ));
    }
    let stretches = subdivide(1.0, &lambdas, increment);
    if stretches.len() > MAX_POINTS {
        return Err(at(
            spec.max_increment.span(),
            "max_increment",
            format!(
                "{} path points; at most {MAX_POINTS} (raise max_increment)",
                stretches.len()
            ),
        ));
    }
    let solver = solver_choice(file);
    if solver.formulation == Formulation::NodalVolume && law.volume_measure().is_none() {
        return Err(CaseError::new(
            path,
            source,
            None,
            format!(
                "solver.formulation: the nodal-volume formulation needs a law with a bulk part U(J); {} has none",
                material_law::model_name(file.material.as_ref().expect("checked").model)
            ),
        ));
    }
    Ok(Setup {
        law,
        size,
        divisions,
        measure,
        stretches,
        solver,
    })
}

/// The points of the legs start → w₁ → w₂ → …, each split into the fewest
/// equal steps no longer than `increment`; the start is excluded and every
/// waypoint is hit exactly.
pub fn subdivide(start: f64, waypoints: &[f64], increment: f64) -> Vec<f64> {
    let mut out = Vec::new();
    let mut from = start;
    for &to in waypoints {
        // A relative slack so that a leg of exactly k increments gives k steps.
        let steps = (((to - from).abs() / increment) * (1.0 - 1e-12))
            .ceil()
            .max(1.0) as usize;
        for j in 1..steps {
            out.push(from + (to - from) * j as f64 / steps as f64);
        }
        out.push(to);
        from = to;
    }
    out
}

/// What the FEM run produced along the path.
#[derive(Clone, Debug, PartialEq)]
pub struct PathResult {
    /// P11 from the reactions at each point [Pa].
    pub nominal_stress: Vec<f64>,
    /// Newton iterations of each step.
    pub iterations: Vec<usize>,
    /// Largest final relative residual of any step.
    pub residual: f64,
    /// Elements past the law's failure criterion at the end.
    pub failed_elements: usize,
    /// The largest equivalent plastic strain of any element at the end.
    pub plastic_strain: f64,
}

/// Nodes on the plane `axis` = `value` of `mesh` (to a rounding slack).
pub(crate) fn nodes_on(mesh: &TetMesh, axis: usize, value: f64, scale: f64) -> Vec<usize> {
    mesh.nodes_where(|x| (x[axis] - value).abs() <= 1e-9 * scale)
}

/// Runs the block through the path.
pub fn simulate(setup: &Setup) -> Result<PathResult, String> {
    let [l, w, h] = setup.size;
    let mesh = cuboid([0.0; 3], setup.size, setup.divisions);
    let solid = Solid::uniform(&mesh, &setup.law, &[], setup.solver.formulation)
        .map_err(|e| e.to_string())?;
    let scale = l.max(w).max(h);
    let mut dofs = DofMap::new(mesh.n_nodes());
    let end = nodes_on(&mesh, 0, l, scale);
    // At load factor t = λ − 1 the end moves by t L.
    dofs.prescribe_all(
        (0..3)
            .flat_map(|axis| {
                nodes_on(&mesh, axis, 0.0, scale)
                    .into_iter()
                    .map(move |n| (n, axis, 0.0))
            })
            .chain(end.iter().map(|&n| (n, 0, l))),
    );
    let factors: Vec<f64> = setup.stretches.iter().map(|s| s - 1.0).collect();
    let mut nominal_stress = Vec::with_capacity(factors.len());
    let solution = solve_path(
        &solid,
        dofs,
        &vec![0.0; 3 * mesh.n_nodes()],
        &factors,
        NewtonSettings::default(),
        setup.solver.linear,
        |step, _| {
            let force: f64 = end.iter().map(|&n| step.reaction[3 * n]).sum();
            nominal_stress.push(force / (w * h));
        },
    )
    .map_err(|e| e.to_string())?;
    let last = solution
        .steps
        .last()
        .expect("a path has one point at least");
    Ok(PathResult {
        nominal_stress,
        iterations: solution.steps.iter().map(|s| s.record.iterations).collect(),
        residual: solution
            .steps
            .iter()
            .filter_map(|s| s.record.residuals.last().copied())
            .fold(0.0, f64::max),
        failed_elements: last.failed_elements.len(),
        plastic_strain: solution
            .states
            .iter()
            .map(|s: &PointState| s.equivalent_plastic_strain)
            .fold(0.0, f64::max),
    })
}

/// The closed-form reference of a law along the path, what it is, and
/// whether it is exact for the (compressible) law.
pub fn closed_form(law: &Material, stretches: &[f64]) -> (Vec<f64>, &'static str, bool) {
    let each = |f: &dyn Fn(f64) -> f64| stretches.iter().map(|&l| f(l)).collect();
    match law {
        Material::MooneyRivlin(m) => (
            each(&|l| m.incompressible_uniaxial_stress(l)),
            "incompressible Mooney–Rivlin, P = 2 (λ − λ⁻²)(C10 + C01/λ)",
            false,
        ),
        Material::Ogden(o) => (
            each(&|l| o.incompressible_uniaxial_stress(l)),
            "incompressible Ogden, P = Σ μ_p (λ^(α_p − 1) − λ^(−α_p/2 − 1))",
            false,
        ),
        Material::NeoHookean(n) => (
            each(&|l| n.mu * (l - l.powi(-2))),
            "incompressible neo-Hookean, P = μ (λ − λ⁻²)",
            false,
        ),
        Material::Corotational(c) => {
            let e = material_law::youngs_modulus(&c.elastic);
            (
                each(&|l| e * (l - 1.0)),
                "P = E (λ − 1) (linear in the Biot strain)",
                true,
            )
        }
        Material::LinearElastic(c) => {
            let e = material_law::youngs_modulus(c);
            (
                each(&|l| e * (l - 1.0)),
                "P = E (λ − 1) (small-strain law)",
                true,
            )
        }
        Material::J2(j) => {
            let strains: Vec<f64> = stretches.iter().map(|l| l - 1.0).collect();
            (
                j.uniaxial_stress_path(&strains),
                "exact uniaxial J2 path in ε = λ − 1 (J2Plasticity::uniaxial_stress_path)",
                true,
            )
        }
    }
}

/// P11 of an elastic law under homogeneous uniaxial stress at stretch λ:
/// F = diag(λ, s, s) with P22(F) = 0, s found by Newton's method on the
/// law's own tangent (∂P22/∂s = 𝔸[4][4] + 𝔸[4][8]), safeguarded by
/// bisection. `None` for a law with history (J2) or without a root.
pub fn homogeneous_uniaxial_stress(law: &Material, stretch: f64) -> Option<f64> {
    if matches!(law, Material::J2(_)) {
        return None;
    }
    let f = |s: f64| nalgebra::Matrix3::from_diagonal(&nalgebra::Vector3::new(stretch, s, s));
    let lateral = |s: f64| -> Option<(f64, f64)> {
        let r = law.response(&f(s), &PointState::default())?;
        Some((r.stress[(1, 1)], r.tangent[(4, 4)] + r.tangent[(4, 8)]))
    };
    // Bracket the root around the incompressible guess.
    let guess = stretch.powf(-0.5);
    let (mut lo, mut hi) = (guess, guess);
    let mut tries = 0;
    while lateral(lo)?.0 > 0.0 {
        lo /= 1.5;
        tries += 1;
        if tries > 60 {
            return None;
        }
    }
    while lateral(hi)?.0 < 0.0 {
        hi *= 1.5;
        tries += 1;
        if tries > 120 {
            return None;
        }
    }
    let mut s = guess.clamp(lo, hi);
    for _ in 0..200 {
        let (p, dp) = lateral(s)?;
        if p == 0.0 {
            break;
        }
        if p < 0.0 {
            lo = s
        } else {
            hi = s
        }
        let newton = s - p / dp;
        let next = if dp > 0.0 && newton > lo && newton < hi {
            newton
        } else {
            0.5 * (lo + hi)
        };
        let done = (next - s).abs() <= 4.0 * f64::EPSILON * s;
        s = next;
        if done || hi - lo <= 4.0 * f64::EPSILON * hi {
            break;
        }
    }
    Some(law.response(&f(s), &PointState::default())?.stress[(0, 0)])
}

/// The largest |a − b| over the largest |b|: the error relative to the
/// path's peak stress (robust where the stress passes through zero).
pub fn peak_relative_error(a: &[f64], b: &[f64]) -> f64 {
    let peak = b.iter().fold(0.0f64, |m, v| m.max(v.abs()));
    a.iter()
        .zip(b)
        .map(|(x, y)| (x - y).abs())
        .fold(0.0, f64::max)
        / peak
}

/// The largest |a − b|/|b| over the points where |b| is at least 1 % of the
/// path's peak (nearer zero stress the peak-relative error holds them).
pub fn pointwise_relative_error(a: &[f64], b: &[f64]) -> f64 {
    let peak = b.iter().fold(0.0f64, |m, v| m.max(v.abs()));
    a.iter()
        .zip(b)
        .filter(|(_, y)| y.abs() >= 0.01 * peak)
        .map(|(x, y)| (x - y).abs() / y.abs())
        .fold(0.0, f64::max)
}

/// The equivalent plastic strain of the exact uniaxial path: with the
/// plastic strain εᵖ = ε − σ/E monotone along each step, ε̄ᵖ = Σ |Δεᵖ|.
fn path_plastic_strain(elastic: &LinearElastic, strains: &[f64], stresses: &[f64]) -> f64 {
    let e = material_law::youngs_modulus(elastic);
    let mut previous = 0.0;
    let mut total = 0.0;
    for (eps, sigma) in strains.iter().zip(stresses) {
        let plastic = eps - sigma / e;
        total += (plastic - previous).abs();
        previous = plastic;
    }
    total
}

/// Runs the case.
pub fn run(case: &crate::case::Case, progress: &dyn Fn(&str)) -> Result<Outcome, CaseError> {
    let setup = setup(&case.path, &case.source, &case.file)?;
    progress(&format!("{} path points", setup.stretches.len()));
    let result = simulate(&setup).map_err(|e| CaseError::new(&case.path, "", None, e))?;
    let (reference, reference_name, exact) = closed_form(&setup.law, &setup.stretches);
    let homogeneous: Vec<f64> = match setup.law {
        Material::J2(_) => reference.clone(),
        _ => setup
            .stretches
            .iter()
            .map(|&l| homogeneous_uniaxial_stress(&setup.law, l).unwrap_or(f64::NAN))
            .collect(),
    };
    let p = &result.nominal_stress;
    let mut measured = BTreeMap::new();
    let mut put =
        |name: &str, value: f64, unit: &str, exact: Option<(f64, String)>, kind: &'static str| {
            measured.insert(
                name.to_string(),
                Measured {
                    value,
                    unit: unit.into(),
                    exact,
                    reference_kind: kind,
                },
            );
        };
    let against = if exact {
        "exact"
    } else {
        "incompressible limit"
    };
    put(
        "p11.max_rel_error",
        peak_relative_error(p, &reference),
        "1",
        None,
        "analytic",
    );
    put(
        "p11.max_pointwise_rel_error",
        pointwise_relative_error(p, &reference),
        "1",
        None,
        "analytic",
    );
    put(
        "p11.homogeneous.max_rel_error",
        peak_relative_error(p, &homogeneous),
        "1",
        None,
        "analytic",
    );
    let peak = (0..reference.len())
        .max_by(|&a, &b| reference[a].abs().total_cmp(&reference[b].abs()))
        .expect("one point at least");
    put(
        "p11.at_peak",
        p[peak],
        "Pa",
        Some((
            reference[peak],
            format!(
                "{reference_name} ({against}) at λ = {:.6}",
                setup.stretches[peak]
            ),
        )),
        "analytic",
    );
    put(
        "newton.iterations.max",
        result.iterations.iter().copied().max().unwrap_or(0) as f64,
        "1",
        None,
        "criterion",
    );
    put(
        "solver.relative_residual.max",
        result.residual,
        "1",
        None,
        "analytic",
    );
    put(
        "failure.elements",
        result.failed_elements as f64,
        "1",
        None,
        "criterion",
    );
    if let Material::J2(j) = &setup.law {
        let strains: Vec<f64> = setup.stretches.iter().map(|l| l - 1.0).collect();
        put(
            "plastic_strain.max",
            result.plastic_strain,
            "1",
            Some((
                path_plastic_strain(&j.elastic, &strains, &reference),
                "exact uniaxial path: ε̄ᵖ = Σ |Δ(ε − σ/E)|".into(),
            )),
            "analytic",
        );
    }
    let quantities = case.judge(&measured)?;
    Ok(Outcome {
        quantities,
        studies: vec![],
        artifacts: vec![],
        comparisons: vec![],
        external: None,
        plots: vec![plot(&setup, p, reference_name)],
    })
}

/// P11 against the path measure: the FEM points and the closed form,
/// drawn densely along the same path.
fn plot(setup: &Setup, nominal: &[f64], reference_name: &str) -> Plot {
    let x_of = |l: f64| match setup.measure {
        PathMeasure::Stretch => l,
        PathMeasure::Strain => l - 1.0,
    };
    // Dense sampling of the path, in order: legs between the path points
    // split tenfold (the J2 path has kinks at yield; the elastic curves are
    // smooth).
    let mut dense = Vec::new();
    let mut from = 1.0;
    for &to in &setup.stretches {
        for j in 1..=10 {
            dense.push(from + (to - from) * j as f64 / 10.0);
        }
        from = to;
    }
    let (line, _, _) = closed_form(&setup.law, &dense);
    let mut xs = vec![x_of(1.0)];
    let mut ys = vec![0.0];
    xs.extend(dense.iter().map(|&l| x_of(l)));
    ys.extend(line.iter().map(|p| p * 1e-6));
    Plot {
        name: "nominal-stress".into(),
        title: format!("Uniaxial stress: P11 ({})", setup.law_name()),
        x_label: match setup.measure {
            PathMeasure::Stretch => "stretch λ [1]".into(),
            PathMeasure::Strain => "strain λ − 1 [1]".into(),
        },
        y_label: "nominal stress P11 [MPa]".into(),
        log_x: false,
        log_y: false,
        series: vec![
            PlotSeries {
                label: reference_name.into(),
                x: xs,
                y: ys,
                style: SeriesStyle::Line,
            },
            PlotSeries {
                label: "FEM: x-reactions on x = L / (W H)".into(),
                x: setup.stretches.iter().map(|&l| x_of(l)).collect(),
                y: nominal.iter().map(|p| p * 1e-6).collect(),
                style: SeriesStyle::Points,
            },
        ],
    }
}

impl Setup {
    /// The law's short name for titles.
    fn law_name(&self) -> &'static str {
        match self.law {
            Material::LinearElastic(_) => "linear elastic",
            Material::Corotational(_) => "co-rotational",
            Material::NeoHookean(_) => "neo-Hookean",
            Material::MooneyRivlin(_) => "Mooney–Rivlin",
            Material::Ogden(_) => "Ogden",
            Material::J2(_) => "J2 plasticity",
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::case::{error_after_edit, parse_test_case};
    use tavi_solver::fem::mooney_rivlin::MooneyRivlin;

    const CASE: &str = r#"
name = "u"
description = "d"
kind = "uniaxial-stretch"
[material]
model = "mooney-rivlin"
a = "0.55 MPa"
b = "0.138 MPa"
poissons_ratio = 0.49995
[uniaxial]
size = ["1 mm", "1 mm", "1 mm"]
divisions = 2
stretch = [1.5, 0.81]
max_increment = 0.02
[[expect]]
quantity = "p11.max_rel_error"
reference = 0.0
source = "s"
abs_tolerance = 1e-3
why = "w"
"#;

    fn error_of(from: &str, to: &str) -> CaseError {
        error_after_edit(CASE, from, to)
    }

    #[test]
    fn legs_split_into_equal_steps_hitting_every_waypoint() {
        let s = subdivide(1.0, &[1.5, 0.8], 0.25);
        assert_eq!(s.len(), 5);
        assert_eq!((s[0], s[1], s[4]), (1.25, 1.5, 0.8));
        assert!((s[2] - (1.5 - 0.7 / 3.0)).abs() < 1e-15);
        let s = subdivide(0.0, &[0.004, 0.001], 0.001);
        assert_eq!(s.len(), 7);
        assert_eq!((s[3], s[6]), (0.004, 0.001));
    }

    #[test]
    fn a_case_loads_and_errors_name_field_and_line() {
        let c = parse_test_case(CASE).unwrap();
        let s = setup(&c.path, &c.source, &c.file).unwrap();
        assert_eq!(s.stretches.len(), 25 + 35);
        assert_eq!((s.size, s.divisions), ([1e-3; 3], [2; 3]));

        let e = error_of("max_increment = 0.02", "max_increment = 0");
        assert!(e.message.starts_with("uniaxial.max_increment:"), "{e}");
        assert_eq!(e.location.map(|l| l.0), Some(14), "{e}");

        let e = error_of("stretch = [1.5, 0.81]", "stretch = [1.5, -0.8]");
        assert!(e.message.starts_with("uniaxial.stretch:"), "{e}");

        let e = error_of("stretch = [1.5, 0.81]", "stretch = [1.5, 1.5]");
        assert!(e.message.contains("repeats"), "{e}");

        let e = error_of("stretch = [1.5, 0.81]", "strain = [0.5]\nstretch = [1.5]");
        assert!(e.message.contains("not both"), "{e}");

        let e = error_of("size = [\"1 mm\"", "size = [\"1 MPa\"");
        assert!(
            e.message.starts_with("uniaxial.size:") && e.message.contains("length"),
            "{e}"
        );

        let e = error_of("divisions = 2", "divisions = [1, 0, 1]");
        assert!(e.message.starts_with("uniaxial.divisions:"), "{e}");

        let e = error_of("[uniaxial]", "[mesh]\ngenerator = \"box\"\n[uniaxial]");
        assert!(e.message.starts_with("mesh:"), "{e}");

        let e = error_of("b = \"0.138 MPa\"\n", "");
        assert!(e.message.contains("needs `b`"), "{e}");

        let e = error_of("[uniaxial]\n", "[uniaxial]\ncolour = 1\n");
        assert!(e.message.contains("unknown field `colour`"), "{e}");
    }

    /// The law's homogeneous response approaches the incompressible closed
    /// form as ν → ½, at the rate (½ − ν): the compressibility error.
    #[test]
    fn homogeneous_response_tends_to_the_incompressible_limit() {
        let mut previous = f64::INFINITY;
        for nu in [0.49, 0.499, 0.4999] {
            let m = MooneyRivlin::ls_dyna(0.55e6, 0.138e6, nu).unwrap();
            let law = Material::MooneyRivlin(m);
            let error = [0.7, 1.3, 2.0]
                .iter()
                .map(|&l| {
                    let p = homogeneous_uniaxial_stress(&law, l).unwrap();
                    (p / m.incompressible_uniaxial_stress(l) - 1.0).abs()
                })
                .fold(0.0, f64::max);
            assert!(
                error < previous / 5.0,
                "ν = {nu}: {error:e} vs {previous:e}"
            );
            previous = error;
        }
        assert!(previous < 1e-3, "{previous:e}");
        // Exact for the co-rotational law: P = E (λ − 1), s = 1 − ν (λ − 1).
        let c = Material::Corotational(tavi_solver::fem::corotational::Corotational {
            elastic: LinearElastic::from_young_poisson(2e6, 0.3).unwrap(),
        });
        let p = homogeneous_uniaxial_stress(&c, 1.4).unwrap();
        assert!((p - 2e6 * 0.4).abs() <= 1e-9 * 2e6 * 0.4, "{p}");
    }

    /// The FEM reactions of a 1-cell cube reproduce the law's homogeneous
    /// response to Newton tolerance, and the incompressible closed form to
    /// O(μ/κ); Newton takes few iterations per step.
    #[test]
    fn small_run_matches_the_closed_form() {
        let c = parse_test_case(CASE).unwrap();
        let s = setup(&c.path, &c.source, &c.file).unwrap();
        let r = simulate(&s).unwrap();
        let (reference, _, exact) = closed_form(&s.law, &s.stretches);
        assert!(!exact);
        let homogeneous: Vec<f64> = s
            .stretches
            .iter()
            .map(|&l| homogeneous_uniaxial_stress(&s.law, l).unwrap())
            .collect();
        let pipeline = peak_relative_error(&r.nominal_stress, &homogeneous);
        assert!(pipeline < 1e-9, "FEM vs homogeneous law: {pipeline:e}");
        let limit = pointwise_relative_error(&r.nominal_stress, &reference);
        assert!(limit < 2e-4, "FEM vs incompressible: {limit:e}");
        assert!(r.iterations.iter().all(|&i| i <= 6), "{:?}", r.iterations);
        assert_eq!(r.failed_elements, 0);
    }

    /// J2 through load, unload and reversal: the FEM reactions follow the
    /// exact uniaxial path, and the elements' plastic strain its ε̄ᵖ.
    #[test]
    fn j2_follows_the_exact_path() {
        let case = CASE
            .replace(
                "model = \"mooney-rivlin\"\na = \"0.55 MPa\"\nb = \"0.138 MPa\"\npoissons_ratio = 0.49995",
                "model = \"j2\"\nyoungs_modulus = \"200 GPa\"\npoissons_ratio = 0.3\nplastic_strain = [0.0, 0.005]\nflow_stress = [\"250 MPa\", \"300 MPa\"]\nfailure_strain = 0.47",
            )
            .replace("stretch = [1.5, 0.81]", "strain = [0.004, 0.001, 0.01, -0.01]")
            .replace("max_increment = 0.02", "max_increment = 0.001");
        let c = parse_test_case(&case).unwrap();
        let s = setup(&c.path, &c.source, &c.file).unwrap();
        let r = simulate(&s).unwrap();
        let (reference, _, exact) = closed_form(&s.law, &s.stretches);
        assert!(exact);
        let error = peak_relative_error(&r.nominal_stress, &reference);
        assert!(error < 1e-8, "{error:e}");
        let Material::J2(j) = &s.law else {
            unreachable!()
        };
        let strains: Vec<f64> = s.stretches.iter().map(|l| l - 1.0).collect();
        let plastic = path_plastic_strain(&j.elastic, &strains, &reference);
        assert!(
            (r.plastic_strain - plastic).abs() < 1e-8 * plastic,
            "{} vs {plastic}",
            r.plastic_strain
        );
        assert_eq!(r.failed_elements, 0);
    }
}
