//! The `vibrating-bar` case kind: implicit structural dynamics
//! (`tavi_solver::fem::dynamics`) against the modal solution of the
//! semi-discrete system it integrates.
//!
//! **The bar.** A box [x₀, x₀ + L] × section, fixed at x = x₀ (all three
//! components), u_y = u_z = 0 at every other node, free otherwise. The
//! lateral constraint isolates the axial motion: the free dofs are the
//! axial ones, so the lowest eigenpair *is* the first axial mode, with no
//! mode-selection heuristic and none of the bending and torsion modes of a
//! slender bar (several of which lie below or near the axial one) to
//! confuse it with. The constraint is exact for the continuum: a rod in
//! uniaxial strain obeys the 1-D wave equation with the constrained
//! modulus λ + 2μ = E(1 − ν)/((1 + ν)(1 − 2ν)), which is E at ν = 0 (no
//! lateral contraction, so fixing it changes nothing).
//!
//! **Modal solution.** The discrete eigenpairs of K_ff φ = ω² M φ (M the
//! solver's lumped, diagonal mass) come from the dense symmetric problem
//! M^{-1/2} K M^{-1/2} y = ω² y (nalgebra's `SymmetricEigen`; the systems
//! here have at most a few hundred unknowns), φ = M^{-1/2} y, scaled so
//! that the mean axial displacement of the free end is 1. From u₀ = A φ,
//! v₀ = 0 the semi-discrete system has the exact solution u(t) = φ q(t),
//!
//! q(t) = A e^{−ζωt} (cos ω_d t + (ζω/ω_d) sin ω_d t), ζ = α/(2ω) + βω/2,
//! ω_d = ω √(1 − ζ²),
//!
//! for Rayleigh damping C = α M + β K₀ (C φ = (α + β ω²) M φ): the
//! time-stepping error against it is purely temporal. The computed modal
//! amplitude is the M-orthogonal projection q_h = φᵀ M u_h / φᵀ M φ; what
//! is left, u_h − φ q_h, is the modal leakage (zero up to the Newton
//! tolerance for a linear law, since both integrators act on the
//! eigenspaces of M⁻¹K separately).
//!
//! **What is measured.**
//! - ω₁ of each mesh level against the continuum rod, fixed–free:
//!   ω₁ = (π/2L) √((λ + 2μ)/ρ). The P1/lumped-mass chain has
//!   ω₁ʰ = (2c/h) sin(πh/4L) (c the wave speed, h = L/n), an O(h²)
//!   dispersion error −(πh/4L)²/6; the level study fits its order. Also the
//!   eigen-residual ‖Kφ − ω²Mφ‖/‖ω²Mφ‖ and the modal assurance criterion
//!   (MAC) of φ with the continuum shape sin(π(x − x₀)/2L).
//! - Temporal convergence, undamped, on the finest level: the error
//!   max_n |q_h(t_n) − q(t_n)|/A over the run (one period by default) for
//!   backward Euler and Newmark average acceleration at each step count per
//!   period T = 2π/ω₁ the case lists, with the observed order (least
//!   squares over all Δt and the finest pair). The maximum over the run,
//!   not the final value: after a whole period Newmark's phase error
//!   δ ∝ Δt² enters the final value only as 1 − cos δ ∝ Δt⁴.
//! - The same runs against each integrator's own discrete closed form,
//!   which they must match to the Newton tolerance: backward Euler
//!   q_n/A = Re (1 − iωΔt)^{−n}; average acceleration q_n/A = cos(n ω̃Δt),
//!   tan(ω̃Δt/2) = ωΔt/2 (the scheme is time-symmetric, so from rest at an
//!   extremum the sine part vanishes).
//! - Rayleigh damping: Newmark at a small Δt over several periods; the
//!   extrema of q lie at ω_d t = kπ with |q| = A e^{−ζωt} exactly, so the
//!   least-squares slope of ln|q| at the (parabola-refined) extrema is the
//!   decay rate ζω. Average acceleration damps at ζω/(1 + (ωΔt)²/4): the
//!   relative bias is −(ωΔt)²/4 (−2.5·10⁻⁴ at T/200).
//! - Newton's effort per step (a linear problem: the first iteration
//!   solves it, the second confirms it).

use super::convergence::order_fit;
use super::elastic_study::{build_mesh, linear_solver};
use crate::case::{Case, CaseError, FormulationSpec, LevelSpec};
use crate::compare::Measured;
use crate::results::{Effort, Level, OrderFit, Plot, PlotSeries, SeriesStyle, Study};
use crate::run::Outcome;
use nalgebra::{DMatrix, SymmetricEigen};
use std::collections::BTreeMap;
use std::f64::consts::PI;
use std::time::Instant;
use tavi_solver::fem::dofs::DofMap;
use tavi_solver::fem::dynamics::{Dynamics, Integrator, Rayleigh, lumped_mass};
use tavi_solver::fem::linear_elastic::LinearElastic;
use tavi_solver::fem::material::{Material, PointState};
use tavi_solver::fem::newton::NewtonSettings;
use tavi_solver::fem::solid::{Formulation, Solid};
use tavi_solver::mesh::TetMesh;

/// The bar: geometry, elasticity and density.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Bar {
    /// Corner of the box [m]; the fixed end is the plane x = origin[0].
    pub origin: [f64; 3],
    /// Edge lengths [m]; L = size[0].
    pub size: [f64; 3],
    pub youngs: f64,
    pub nu: f64,
    /// ρ [kg/m³].
    pub density: f64,
}

impl Bar {
    pub fn length(&self) -> f64 {
        self.size[0]
    }

    /// Modulus of uniaxial strain λ + 2μ [Pa] (E at ν = 0).
    pub fn axial_modulus(&self) -> f64 {
        let nu = self.nu;
        self.youngs * (1.0 - nu) / ((1.0 + nu) * (1.0 - 2.0 * nu))
    }

    /// Axial wave speed c = √((λ + 2μ)/ρ) [m/s].
    pub fn wave_speed(&self) -> f64 {
        (self.axial_modulus() / self.density).sqrt()
    }

    /// First fixed–free axial frequency of the continuum rod, ω₁ = πc/(2L)
    /// [rad/s].
    pub fn continuum_omega(&self) -> f64 {
        PI * self.wave_speed() / (2.0 * self.length())
    }

    /// The same for the 1-D chain of `n` linear elements with lumped mass:
    /// (2c/h) sin(πh/4L), h = L/n (its modes are sin(kx_j), k = π/2L, the
    /// half mass at the free end matching the symmetric extension).
    pub fn lumped_rod_omega(&self, n: usize) -> f64 {
        let h = self.length() / n as f64;
        2.0 * self.wave_speed() / h * (PI * h / (4.0 * self.length())).sin()
    }

    fn material(&self) -> Result<Material, String> {
        LinearElastic::from_young_poisson(self.youngs, self.nu)
            .map(Material::LinearElastic)
            .map_err(|e| e.to_string())
    }

    /// Fixed end (all components) and u_y = u_z = 0 everywhere else.
    pub fn dofs(&self, mesh: &TetMesh) -> DofMap {
        let x0 = self.origin[0] + 1e-9 * self.length();
        let mut dofs = DofMap::new(mesh.n_nodes());
        dofs.prescribe_all((0..mesh.n_nodes()).flat_map(|n| {
            let fixed = mesh.nodes[n].x <= x0;
            let first = if fixed { 0 } else { 1 };
            (first..3).map(move |c| (n, c, 0.0))
        }));
        dofs
    }

    /// Nodes of the free end x = x₀ + L.
    fn tip_nodes(&self, mesh: &TetMesh) -> Vec<usize> {
        let x1 = self.origin[0] + self.length() * (1.0 - 1e-9);
        mesh.nodes_where(|x| x.x >= x1)
    }
}

/// The lowest eigenpair of K_ff φ = ω² M φ on one mesh.
#[derive(Clone, Debug, PartialEq)]
pub struct Mode {
    /// ω [rad/s].
    pub omega: f64,
    /// φ over all dofs (zero at prescribed ones), mean axial displacement
    /// of the free end 1.
    pub shape: Vec<f64>,
    /// ‖Kφ − ω²Mφ‖ / ‖ω²Mφ‖ over the free dofs.
    pub residual: f64,
    /// (φᵀMψ)² / (φᵀMφ · ψᵀMψ) with ψ = sin(π(x − x₀)/2L) e_x.
    pub mac: f64,
    /// ω₂/ω₁: how well separated the mode is.
    pub separation: f64,
    /// Free dofs.
    pub unknowns: usize,
}

/// A bar on one mesh: its solid, constraints and lumped mass.
pub struct Model<'m> {
    pub bar: Bar,
    pub mesh: &'m TetMesh,
    pub law: Material,
    pub dofs: DofMap,
    pub mass: Vec<f64>,
    pub formulation: Formulation,
}

impl<'m> Model<'m> {
    pub fn new(bar: Bar, mesh: &'m TetMesh, formulation: Formulation) -> Result<Self, String> {
        let law = bar.material()?;
        let dofs = bar.dofs(mesh);
        let solid = Solid::uniform(mesh, &law, &[], formulation).map_err(|e| e.to_string())?;
        let mass = lumped_mass(&solid, &[bar.density]);
        Ok(Self {
            bar,
            mesh,
            law,
            dofs,
            mass,
            formulation,
        })
    }

    pub fn solid(&self) -> Solid<'_> {
        Solid::uniform(self.mesh, &self.law, &[], self.formulation).expect("checked in Model::new")
    }

    /// The lowest eigenpair, from the dense problem M^{-1/2} K M^{-1/2}.
    pub fn lowest_mode(&self) -> Result<Mode, String> {
        let solid = self.solid();
        let zero = vec![0.0; solid.n_dofs()];
        let states = vec![PointState::default(); self.mesh.n_tets()];
        let (k, _) = solid
            .evaluate(&zero, &states, Some(&self.dofs))
            .map_err(|e| e.to_string())?
            .stiffness
            .expect("tangent requested");
        let m = self.dofs.restrict(&self.mass);
        let n = m.len();
        if n < 2 {
            return Err(format!("the bar has {n} free dofs; it needs at least 2"));
        }
        let scale: Vec<f64> = m.iter().map(|m| 1.0 / m.sqrt()).collect();
        let mut a = DMatrix::<f64>::zeros(n, n);
        for j in 0..n {
            for p in k.col_ptr[j]..k.col_ptr[j + 1] {
                let i = k.row_idx[p];
                a[(i, j)] = k.values[p] * scale[i] * scale[j];
            }
        }
        let eigen = SymmetricEigen::new(a);
        let mut order: Vec<usize> = (0..n).collect();
        order.sort_by(|&i, &j| eigen.eigenvalues[i].total_cmp(&eigen.eigenvalues[j]));
        let (first, second) = (order[0], order[1]);
        let lambda = eigen.eigenvalues[first];
        if lambda <= 0.0 {
            return Err(format!(
                "the lowest eigenvalue ω² = {lambda:.3e} is not positive: the bar is not held"
            ));
        }
        let free: Vec<f64> = (0..n)
            .map(|i| eigen.eigenvectors[(i, first)] * scale[i])
            .collect();
        let mut shape = self.dofs.expand(&free);
        let tip = self.bar.tip_nodes(self.mesh);
        let tip_mean = tip.iter().map(|&t| shape[3 * t]).sum::<f64>() / tip.len() as f64;
        if tip_mean.abs() < 1e-12 * free.iter().fold(0.0_f64, |a, v| a.max(v.abs())) {
            return Err("the lowest mode does not move the free end axially".into());
        }
        shape.iter_mut().for_each(|s| *s /= tip_mean);
        let free = self.dofs.restrict(&shape);
        let mut k_phi = vec![0.0; n];
        k.mul_symmetric(&free, &mut k_phi);
        let inertia: Vec<f64> = free.iter().zip(&m).map(|(p, m)| lambda * m * p).collect();
        let residual = norm(
            &k_phi
                .iter()
                .zip(&inertia)
                .map(|(a, b)| a - b)
                .collect::<Vec<_>>(),
        ) / norm(&inertia);
        let (x0, l) = (self.bar.origin[0], self.bar.length());
        let psi: Vec<f64> = (0..shape.len())
            .map(|d| {
                if d % 3 == 0 {
                    (PI * (self.mesh.nodes[d / 3].x - x0) / (2.0 * l)).sin()
                } else {
                    0.0
                }
            })
            .collect();
        let mac = self.inner(&shape, &psi).powi(2)
            / (self.inner(&shape, &shape) * self.inner(&psi, &psi));
        Ok(Mode {
            omega: lambda.sqrt(),
            shape,
            residual,
            mac,
            separation: (eigen.eigenvalues[second] / lambda).sqrt(),
            unknowns: n,
        })
    }

    /// aᵀ M b over all dofs.
    fn inner(&self, a: &[f64], b: &[f64]) -> f64 {
        a.iter()
            .zip(b)
            .zip(&self.mass)
            .map(|((a, b), m)| a * m * b)
            .sum()
    }

    /// Integrates from u₀ = `amplitude` φ, v₀ = 0 for `steps` steps of `dt`
    /// with `dynamics` (built on this model's solid and constraints).
    pub fn integrate(
        &self,
        dynamics: &Dynamics,
        mode: &Mode,
        amplitude: f64,
        dt: f64,
        steps: usize,
    ) -> Result<Trace, String> {
        let n = self.mass.len();
        let zero = vec![0.0; n];
        let u0: Vec<f64> = mode.shape.iter().map(|p| amplitude * p).collect();
        let mut motion = dynamics
            .start(u0, zero.clone(), &zero)
            .map_err(|e| e.to_string())?;
        let norm2 = self.inner(&mode.shape, &mode.shape);
        let mut trace = Trace {
            dt,
            time: vec![0.0],
            q: vec![1.0],
            leakage: 0.0,
            iterations: Vec::with_capacity(steps),
        };
        for step in 1..=steps {
            let record = dynamics
                .step(step, &mut motion, dt, &zero, &zero)
                .map_err(|e| e.to_string())?;
            trace.iterations.push(record.iterations);
            let u = &motion.displacement;
            let q = self.inner(&mode.shape, u) / norm2;
            let rest: Vec<f64> = u.iter().zip(&mode.shape).map(|(u, p)| u - q * p).collect();
            let leakage = (self.inner(&rest, &rest) / norm2).sqrt() / amplitude;
            trace.leakage = trace.leakage.max(leakage);
            trace.time.push(step as f64 * dt);
            trace.q.push(q / amplitude);
        }
        Ok(trace)
    }
}

fn norm(v: &[f64]) -> f64 {
    v.iter().map(|x| x * x).sum::<f64>().sqrt()
}

/// One time integration: the modal amplitude at each step.
#[derive(Clone, Debug, PartialEq)]
pub struct Trace {
    pub dt: f64,
    /// t_n [s], from 0.
    pub time: Vec<f64>,
    /// q_h(t_n)/A.
    pub q: Vec<f64>,
    /// max_n ‖u_n − φ q_n‖_M / (A ‖φ‖_M).
    pub leakage: f64,
    /// Newton iterations of each step.
    pub iterations: Vec<usize>,
}

impl Trace {
    /// max_n |q_n − exact(t_n, n)| over the steps taken.
    pub fn max_error(&self, exact: impl Fn(f64, usize) -> f64) -> f64 {
        self.time
            .iter()
            .zip(&self.q)
            .enumerate()
            .skip(1)
            .map(|(n, (&t, &q))| (q - exact(t, n)).abs())
            .fold(0.0, f64::max)
    }
}

/// q(t)/A of the semi-discrete system: damped free vibration from rest.
pub fn modal_exact(t: f64, omega: f64, zeta: f64) -> f64 {
    let wd = omega * (1.0 - zeta * zeta).sqrt();
    (-zeta * omega * t).exp() * ((wd * t).cos() + zeta * omega / wd * (wd * t).sin())
}

/// ζ of a mode ω under Rayleigh damping: α/(2ω) + βω/2.
pub fn rayleigh_zeta(rayleigh: Rayleigh, omega: f64) -> f64 {
    rayleigh.mass / (2.0 * omega) + rayleigh.stiffness * omega / 2.0
}

/// Backward Euler's own solution of q̈ + ω²q = 0 from (1, 0):
/// q_n = Re (1 − iωΔt)^{−n}.
pub fn backward_euler_discrete(n: usize, omega_dt: f64) -> f64 {
    // (1 − iθ)^{−n} = (1 + θ²)^{−n/2} e^{i n atan θ}.
    (1.0 + omega_dt * omega_dt).powf(-(n as f64) / 2.0) * (n as f64 * omega_dt.atan()).cos()
}

/// Average acceleration's: q_n = cos(n ω̃Δt), ω̃Δt = 2 atan(ωΔt/2).
pub fn average_acceleration_discrete(n: usize, omega_dt: f64) -> f64 {
    (n as f64 * 2.0 * (omega_dt / 2.0).atan()).cos()
}

/// The extrema of a sampled oscillation: local maxima of |q| at interior
/// samples, each refined by the parabola through it and its neighbours,
/// as (t, |q|).
pub fn extrema(time: &[f64], q: &[f64]) -> Vec<(f64, f64)> {
    (1..q.len().saturating_sub(1))
        .filter(|&n| q[n].abs() >= q[n - 1].abs() && q[n].abs() > q[n + 1].abs())
        .filter_map(|n| {
            let (a, b, c) = (q[n - 1], q[n], q[n + 1]);
            let curvature = a - 2.0 * b + c;
            if curvature == 0.0 {
                return None;
            }
            let s = (a - c) / (2.0 * curvature);
            let dt = time[n + 1] - time[n];
            Some((
                time[n] + s * dt,
                (b - (c - a).powi(2) / (8.0 * curvature)).abs(),
            ))
        })
        .collect()
}

/// The decay rate [1/s] of `peaks` (t, |q|): minus the least-squares slope
/// of ln|q| against t.
pub fn decay_rate(peaks: &[(f64, f64)]) -> Option<f64> {
    if peaks.len() < 2 {
        return None;
    }
    let n = peaks.len() as f64;
    let tm = peaks.iter().map(|p| p.0).sum::<f64>() / n;
    let ym = peaks.iter().map(|p| p.1.ln()).sum::<f64>() / n;
    let sxx: f64 = peaks.iter().map(|p| (p.0 - tm).powi(2)).sum();
    let sxy: f64 = peaks.iter().map(|p| (p.0 - tm) * (p.1.ln() - ym)).sum();
    Some(-sxy / sxx)
}

/// The integrators of the temporal study: key, name, integrator, and its
/// own closed-form solution q_n/A of the undamped mode (n, ωΔt).
type DiscreteSolution = fn(usize, f64) -> f64;
const INTEGRATORS: [(&str, &str, Integrator, DiscreteSolution, f64); 2] = [
    (
        "backward_euler",
        "backward Euler",
        Integrator::BackwardEuler,
        backward_euler_discrete,
        1.0,
    ),
    (
        "newmark",
        "Newmark average acceleration",
        Integrator::AVERAGE_ACCELERATION,
        average_acceleration_discrete,
        2.0,
    ),
];

/// At most this many markers per computed series of a time-history figure.
const MAX_MARKERS: usize = 160;

fn measured(value: f64, unit: &str, exact: Option<(f64, String)>, kind: &'static str) -> Measured {
    Measured {
        value,
        unit: unit.into(),
        exact,
        reference_kind: kind,
    }
}

/// Runs the case; `progress(msg)` is called as each level and run starts.
pub fn run(case: &Case, progress: &dyn Fn(&str)) -> Result<Outcome, CaseError> {
    let settings = case.vibrating_bar.as_ref().expect("checked on load");
    let (youngs, nu) = case.material.expect("checked on load");
    let error = |msg: String| CaseError::new(&case.path, "", None, msg);
    let formulation = match case.file.solver.formulation {
        FormulationSpec::Standard => Formulation::Standard,
        FormulationSpec::NodalVolume => Formulation::NodalVolume,
    };
    let solver = linear_solver(case);
    let mut measured_values = BTreeMap::new();
    let mut plots = Vec::new();

    // Spatial: ω₁ of every level against the continuum rod.
    let mut levels = Vec::new();
    let mut finest = None;
    let mut worst_residual = 0.0_f64;
    for (index, spec) in case.levels.iter().enumerate() {
        let &LevelSpec::Box {
            origin,
            size,
            divisions,
            refinements,
        } = spec
        else {
            return Err(error(
                "mesh: a vibrating-bar case meshes its bar with generator = \"box\"".into(),
            ));
        };
        let label = spec.label();
        progress(&format!(
            "level {}/{} {label}",
            index + 1,
            case.levels.len()
        ));
        let bar = Bar {
            origin,
            size,
            youngs,
            nu,
            density: settings.density,
        };
        let mesh = build_mesh(case, index)?;
        let start = Instant::now();
        let model = Model::new(bar, &mesh, formulation)
            .map_err(|e| error(format!("level {label}: {e}")))?;
        let mode = model
            .lowest_mode()
            .map_err(|e| error(format!("level {label}: {e}")))?;
        let total_s = start.elapsed().as_secs_f64();
        let cells = divisions.per_axis()[0] << refinements;
        let exact = bar.continuum_omega();
        worst_residual = worst_residual.max(mode.residual);
        levels.push(Level {
            label,
            h: bar.length() / cells as f64,
            nodes: mesh.n_nodes(),
            elements: mesh.n_tets(),
            dofs: mode.unknowns,
            errors: BTreeMap::from([("omega_1".to_string(), (mode.omega / exact - 1.0).abs())]),
            scalars: BTreeMap::from([
                ("omega_1".to_string(), mode.omega),
                (
                    "omega_1.lumped_rod".to_string(),
                    bar.lumped_rod_omega(cells),
                ),
                ("mode_1.mac".to_string(), mode.mac),
                ("mode_1.separation".to_string(), mode.separation),
            ]),
            effort: Effort {
                linear_solver: "dense symmetric eigensolver (nalgebra), M^-1/2 K M^-1/2".into(),
                total_s,
                ..Effort::default()
            },
        });
        finest = Some((mesh, bar, mode));
    }
    let (mesh, bar, mode) = finest.expect("a case has at least one level");
    let finest_level = levels.last().expect("levels");
    let exact_omega = bar.continuum_omega();
    let continuum = format!(
        "fixed–free rod ω₁ = (π/2L)√((λ + 2μ)/ρ) = {exact_omega:.6e} rad/s (λ + 2μ = E at ν = 0)"
    );
    measured_values.insert(
        "omega_1.finest".into(),
        measured(
            finest_level.scalars["omega_1"],
            "rad/s",
            Some((exact_omega, continuum)),
            "analytic",
        ),
    );
    measured_values.insert(
        "error.omega_1.finest".into(),
        measured(finest_level.errors["omega_1"], "1", None, "analytic"),
    );
    measured_values.insert(
        "mode_1.mac.finest".into(),
        measured(finest_level.scalars["mode_1.mac"], "1", None, "analytic"),
    );
    measured_values.insert(
        "mode_1.residual.max".into(),
        measured(worst_residual, "1", None, "analytic"),
    );
    let mut orders = Vec::new();
    if levels.len() >= 2 {
        let h: Vec<f64> = levels.iter().map(|l| l.h).collect();
        let e: Vec<f64> = levels.iter().map(|l| l.errors["omega_1"]).collect();
        let fit = order_fit("omega_1", 2.0, &h, &e)
            .map_err(|e| error(format!("study of omega_1: {e}")))?;
        insert_orders(&mut measured_values, "omega_1", &fit);
        orders.push(fit);
    }
    let rod: Vec<f64> = levels
        .iter()
        .map(|l| (l.scalars["omega_1.lumped_rod"] / exact_omega - 1.0).abs())
        .collect();
    plots.push(Plot {
        name: "frequency-dispersion".into(),
        title: "First axial frequency: relative error against the continuum rod".into(),
        x_label: "element length h = L/n [m]".into(),
        y_label: "|ω₁ʰ/ω₁ − 1| [1]".into(),
        log_x: true,
        log_y: true,
        series: vec![
            PlotSeries {
                label: match orders.first() {
                    Some(fit) => format!(
                        "P1 bar, lumped mass (observed order {:.2})",
                        fit.least_squares
                    ),
                    None => "P1 bar, lumped mass".into(),
                },
                x: levels.iter().map(|l| l.h).collect(),
                y: levels.iter().map(|l| l.errors["omega_1"]).collect(),
                style: SeriesStyle::Points,
            },
            PlotSeries {
                label: "1-D lumped chain, (2c/h) sin(πh/4L)".into(),
                x: levels.iter().map(|l| l.h).collect(),
                y: rod,
                style: SeriesStyle::Line,
            },
        ],
    });

    // Temporal: the finest level's first mode, undamped.
    let model =
        Model::new(bar, &mesh, formulation).map_err(|e| error(format!("finest level: {e}")))?;
    let omega = mode.omega;
    let period = 2.0 * PI / omega;
    let solid = model.solid();
    let dynamics = |integrator: Integrator, rayleigh: Rayleigh| {
        Dynamics::new(
            &solid,
            model.dofs.clone(),
            &[bar.density],
            rayleigh,
            integrator,
            NewtonSettings::default(),
            solver,
        )
        .map_err(|e| error(format!("dynamics: {e}")))
    };
    let mut iterations: Vec<usize> = Vec::new();
    let mut leakage = 0.0_f64;
    let mut integrate = |d: &Dynamics, what: &str, dt: f64, steps: usize| {
        progress(what);
        let trace = model
            .integrate(d, &mode, settings.amplitude, dt, steps)
            .map_err(|e| error(format!("{what}: {e}")))?;
        iterations.extend(&trace.iterations);
        leakage = leakage.max(trace.leakage);
        Ok::<Trace, CaseError>(trace)
    };
    let steps_of =
        |per_period: usize, periods: f64| ((per_period as f64 * periods).round() as usize).max(1);
    let mut error_series = Vec::new();
    let mut history = Vec::new();
    let mut finest_points = Vec::new();
    for (key, name, integrator, discrete, expected) in INTEGRATORS {
        let d = dynamics(integrator, Rayleigh::default())?;
        let list = match integrator {
            Integrator::BackwardEuler => &settings.backward_euler_steps,
            _ => &settings.newmark_steps,
        };
        let (mut dts, mut errors, mut deviation) = (Vec::new(), Vec::new(), 0.0_f64);
        for &n in list {
            let dt = period / n as f64;
            let trace = integrate(
                &d,
                &format!("{name}, T/{n}"),
                dt,
                steps_of(n, settings.periods),
            )?;
            errors.push(trace.max_error(|t, _| modal_exact(t, omega, 0.0)));
            deviation = deviation.max(trace.max_error(|_, k| discrete(k, omega * dt)));
            dts.push(dt);
        }
        let fit = order_fit(key, expected, &dts, &errors)
            .map_err(|e| error(format!("study of {key}: {e}")))?;
        insert_orders(&mut measured_values, key, &fit);
        measured_values.insert(
            format!("error.{key}.finest"),
            measured(*errors.last().expect("two or more"), "1", None, "analytic"),
        );
        measured_values.insert(
            format!("deviation.{key}.max"),
            measured(deviation, "1", None, "analytic"),
        );
        error_series.push(PlotSeries {
            label: format!(
                "{name} (observed order {:.2}, finest pair {:.2})",
                fit.least_squares,
                fit.pairwise.last().expect("two or more")
            ),
            x: dts.clone(),
            y: errors.clone(),
            style: SeriesStyle::Points,
        });
        finest_points.push((
            expected,
            *dts.last().expect("two"),
            *errors.last().expect("two"),
            dts[0],
        ));
        let dt = period / settings.plot_steps as f64;
        let trace = integrate(
            &d,
            &format!("{name}, T/{} (figure)", settings.plot_steps),
            dt,
            steps_of(settings.plot_steps, settings.periods),
        )?;
        history.push(PlotSeries {
            label: format!("{name}, Δt = T/{}", settings.plot_steps),
            x: trace.time.iter().map(|t| t / period).collect(),
            y: trace.q.clone(),
            style: SeriesStyle::Points,
        });
    }
    for (expected, dt_fine, e_fine, dt_coarse) in finest_points {
        error_series.push(PlotSeries {
            label: format!("slope {expected}"),
            x: vec![dt_fine, dt_coarse],
            y: vec![e_fine, e_fine * (dt_coarse / dt_fine).powf(expected)],
            style: SeriesStyle::Line,
        });
    }
    let duration = settings.periods;
    let samples = 400;
    history.insert(
        0,
        PlotSeries {
            label: "exact, q = A cos ω₁t".into(),
            x: (0..=samples)
                .map(|i| duration * i as f64 / samples as f64)
                .collect(),
            y: (0..=samples)
                .map(|i| modal_exact(duration * period * i as f64 / samples as f64, omega, 0.0))
                .collect(),
            style: SeriesStyle::Line,
        },
    );
    plots.push(Plot {
        name: "modal-amplitude".into(),
        title: format!(
            "Modal amplitude of the first axial mode, Δt = T/{}",
            settings.plot_steps
        ),
        x_label: "t/T [1]".into(),
        y_label: "q/A [1]".into(),
        log_x: false,
        log_y: false,
        series: history,
    });
    plots.push(Plot {
        name: "temporal-convergence".into(),
        title: "Temporal convergence: max |q_h − q|/A over the run".into(),
        x_label: "Δt [s]".into(),
        y_label: "max |q_h − q|/A [1]".into(),
        log_x: true,
        log_y: true,
        series: error_series,
    });

    // Rayleigh damping: Newmark, decay of the extrema.
    let rayleigh = Rayleigh {
        mass: settings.damping_mass,
        stiffness: settings.damping_stiffness,
    };
    let zeta = rayleigh_zeta(rayleigh, omega);
    if zeta >= 1.0 {
        return Err(error(format!(
            "vibrating_bar: α = {} 1/s and β = {} s give ζ = α/(2ω₁) + βω₁/2 = {zeta:.3} at ω₁ = {omega:.4e} rad/s: overdamped, no oscillation to fit a decay to; choose ζ below 1 (e.g. 0.05)",
            rayleigh.mass, rayleigh.stiffness
        )));
    }
    let d = dynamics(Integrator::AVERAGE_ACCELERATION, rayleigh)?;
    let n = settings.damping_steps;
    let dt = period / n as f64;
    let trace = integrate(
        &d,
        &format!("damped, T/{n}"),
        dt,
        steps_of(n, settings.damping_periods),
    )?;
    let peaks = extrema(&trace.time, &trace.q);
    let rate = decay_rate(&peaks).ok_or_else(|| {
        error(format!(
            "damped run: {} extrema in {} periods, at least 2 are needed for a decay rate",
            peaks.len(),
            settings.damping_periods
        ))
    })?;
    let how = format!(
        "ζ = α/(2ω₁) + βω₁/2 = {zeta:.6} with α = {} 1/s, β = {} s and the mesh's ω₁ = {omega:.6e} rad/s",
        rayleigh.mass, rayleigh.stiffness
    );
    measured_values.insert(
        "damping.decay_rate".into(),
        measured(
            rate,
            "1/s",
            Some((zeta * omega, format!("ζω₁, {how}"))),
            "analytic",
        ),
    );
    measured_values.insert(
        "damping.zeta".into(),
        measured(rate / omega, "1", Some((zeta, how)), "analytic"),
    );
    measured_values.insert(
        "error.damped.max".into(),
        measured(
            trace.max_error(|t, _| modal_exact(t, omega, zeta)),
            "1",
            None,
            "analytic",
        ),
    );
    let damped_periods = settings.damping_periods;
    let stride = trace.q.len().div_ceil(MAX_MARKERS).max(1);
    plots.push(Plot {
        name: "damped-decay".into(),
        title: format!("Rayleigh-damped decay, ζ = {zeta:.4}, Newmark Δt = T/{n}"),
        x_label: "t/T [1]".into(),
        y_label: "q/A [1]".into(),
        log_x: false,
        log_y: false,
        series: vec![
            PlotSeries {
                label: "exact, A e^(−ζω₁t)(cos ω_d t + ζω₁/ω_d sin ω_d t)".into(),
                x: (0..=samples)
                    .map(|i| damped_periods * i as f64 / samples as f64)
                    .collect(),
                y: (0..=samples)
                    .map(|i| {
                        modal_exact(
                            damped_periods * period * i as f64 / samples as f64,
                            omega,
                            zeta,
                        )
                    })
                    .collect(),
                style: SeriesStyle::Line,
            },
            PlotSeries {
                label: format!("Newmark, every {stride} steps"),
                x: trace
                    .time
                    .iter()
                    .step_by(stride)
                    .map(|t| t / period)
                    .collect(),
                y: trace.q.iter().step_by(stride).copied().collect(),
                style: SeriesStyle::Points,
            },
            PlotSeries {
                label: format!(
                    "extrema |q| (decay rate {rate:.5e} 1/s vs ζω₁ = {:.5e})",
                    zeta * omega
                ),
                x: peaks.iter().map(|p| p.0 / period).collect(),
                y: peaks.iter().map(|p| p.1).collect(),
                style: SeriesStyle::Points,
            },
            PlotSeries {
                label: "envelope A e^(−ζω₁t)".into(),
                x: (0..=samples)
                    .map(|i| damped_periods * i as f64 / samples as f64)
                    .collect(),
                y: (0..=samples)
                    .map(|i| {
                        (-zeta * omega * damped_periods * period * i as f64 / samples as f64).exp()
                    })
                    .collect(),
                style: SeriesStyle::Line,
            },
        ],
    });

    measured_values.insert(
        "modal_leakage.max".into(),
        measured(leakage, "1", None, "analytic"),
    );
    let most = iterations.iter().copied().max().unwrap_or(0);
    let mean = iterations.iter().sum::<usize>() as f64 / iterations.len().max(1) as f64;
    measured_values.insert(
        "newton.iterations.max".into(),
        measured(most as f64, "1", None, "theory"),
    );
    measured_values.insert(
        "newton.iterations.mean".into(),
        measured(mean, "1", None, "theory"),
    );

    let quantities = case.judge(&measured_values)?;
    Ok(Outcome {
        quantities,
        studies: vec![Study {
            name: "mesh-refinement".into(),
            levels,
            orders,
            gci: vec![],
        }],
        artifacts: vec![],
        comparisons: vec![],
        external: None,
        plots,
    })
}

/// `order.<name>` (least squares) and `order.<name>.finest_pair`.
fn insert_orders(measured_values: &mut BTreeMap<String, Measured>, name: &str, fit: &OrderFit) {
    measured_values.insert(
        format!("order.{name}"),
        measured(fit.least_squares, "1", None, "theory"),
    );
    measured_values.insert(
        format!("order.{name}.finest_pair"),
        measured(
            *fit.pairwise.last().expect("two or more"),
            "1",
            None,
            "theory",
        ),
    );
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::case::{error_after_edit, parse_test_case};
    use crate::results::Verdict;
    use tavi_solver::fem::linear_solver::LinearSolver;
    use tavi_solver::mesh::generate::cuboid;

    const BAR: Bar = Bar {
        origin: [0.0; 3],
        size: [0.01, 0.001, 0.001],
        youngs: 2e6,
        nu: 0.0,
        density: 1070.0,
    };

    fn bar_mesh(n: usize) -> TetMesh {
        cuboid(BAR.origin, BAR.size, [n, 1, 1])
    }

    /// The dense eigenpair solves K φ = ω² M φ to rounding, checked against
    /// the solid's internal force (K φ of a linear law, assembled apart
    /// from the tangent the eigenproblem used), and is the first axial mode.
    #[test]
    fn lowest_mode_solves_the_generalised_eigenproblem() {
        let mesh = bar_mesh(6);
        let model = Model::new(BAR, &mesh, Formulation::Standard).unwrap();
        let mode = model.lowest_mode().unwrap();
        assert!(mode.residual < 1e-12, "residual {}", mode.residual);
        let solid = model.solid();
        let states = vec![PointState::default(); mesh.n_tets()];
        let force = solid.evaluate(&mode.shape, &states, None).unwrap().force;
        let lambda = mode.omega * mode.omega;
        let mut worst = 0.0_f64;
        let mut scale = 0.0_f64;
        for d in (0..force.len()).filter(|&d| !model.dofs.is_prescribed(d)) {
            let inertia = lambda * model.mass[d] * mode.shape[d];
            worst = worst.max((force[d] - inertia).abs());
            scale = scale.max(inertia.abs());
        }
        assert!(
            worst <= 1e-10 * scale,
            "‖Kφ − ω²Mφ‖∞ = {worst:.3e} vs {scale:.3e}"
        );
        // Lateral components are held; the free end moves by 1 on average.
        assert!(
            (0..mesh.n_nodes())
                .all(|n| mode.shape[3 * n + 1] == 0.0 && mode.shape[3 * n + 2] == 0.0)
        );
        let tip = BAR.tip_nodes(&mesh);
        let mean = tip.iter().map(|&n| mode.shape[3 * n]).sum::<f64>() / tip.len() as f64;
        assert!((mean - 1.0).abs() < 1e-14);
        // First axial: the continuum shape, below the continuum frequency by
        // about the 1-D chain's dispersion, well apart from the second.
        assert!(mode.mac > 0.9999, "MAC {}", mode.mac);
        let error = mode.omega / BAR.continuum_omega() - 1.0;
        let rod = BAR.lumped_rod_omega(6) / BAR.continuum_omega() - 1.0;
        assert!(
            error < 0.0 && (error / rod - 1.0).abs() < 0.2,
            "{error:.3e} vs 1-D {rod:.3e}"
        );
        assert!(mode.separation > 2.5, "ω₂/ω₁ = {}", mode.separation);
    }

    /// The closed forms themselves: the continuum rod, and each
    /// integrator's discrete solution against the exact cosine.
    #[test]
    fn closed_forms_agree_with_their_limits() {
        let c = (2e6_f64 / 1070.0).sqrt();
        assert!((BAR.continuum_omega() - PI * c / 0.02).abs() < 1e-9 * BAR.continuum_omega());
        let rod = BAR.lumped_rod_omega(1000) / BAR.continuum_omega() - 1.0;
        assert!((rod + (PI / 4000.0).powi(2) / 6.0).abs() < 1e-12, "{rod}");
        // Constrained modulus: E(1 − ν)/((1 + ν)(1 − 2ν)) = λ + 2μ.
        let b = Bar { nu: 0.3, ..BAR };
        let m = LinearElastic::from_young_poisson(2e6, 0.3).unwrap();
        assert!((b.axial_modulus() - (m.lambda + 2.0 * m.mu)).abs() < 1e-9 * b.axial_modulus());
        let theta = 1e-3;
        for n in [1, 10, 100] {
            let t = n as f64 * theta;
            assert!((average_acceleration_discrete(n, theta) - t.cos()).abs() < 1e-6 * t.max(1e-3));
            assert!((backward_euler_discrete(n, theta) - t.cos()).abs() < 1e-3 * t.max(1e-3));
        }
        assert_eq!(modal_exact(0.0, 5.0, 0.1), 1.0);
    }

    /// A short run of each integrator matches that integrator's closed-form
    /// solution to the Newton tolerance, keeps to the first mode, and
    /// Newmark's error after one period stays below its phase-error bound
    /// 2π (ωΔt)²/12; backward Euler's amplitude has decayed by its factor.
    #[test]
    fn short_runs_match_their_discrete_solutions_and_error_bounds() {
        let mesh = bar_mesh(4);
        let model = Model::new(BAR, &mesh, Formulation::Standard).unwrap();
        let mode = model.lowest_mode().unwrap();
        let solid = model.solid();
        let omega = mode.omega;
        let n = 16;
        let dt = 2.0 * PI / omega / n as f64;
        for (_, name, integrator, discrete, _) in INTEGRATORS {
            let dynamics = Dynamics::new(
                &solid,
                model.dofs.clone(),
                &[BAR.density],
                Rayleigh::default(),
                integrator,
                NewtonSettings::default(),
                LinearSolver::Cholesky,
            )
            .unwrap();
            let trace = model.integrate(&dynamics, &mode, 1e-5, dt, n).unwrap();
            let deviation = trace.max_error(|_, k| discrete(k, omega * dt));
            assert!(
                deviation < 1e-9,
                "{name}: {deviation:.3e} from its closed form"
            );
            assert!(
                trace.leakage < 1e-9,
                "{name}: leakage {:.3e}",
                trace.leakage
            );
            assert!(
                trace.iterations.iter().all(|&i| i <= 2),
                "{name}: {:?}",
                trace.iterations
            );
            let error = trace.max_error(|t, _| modal_exact(t, omega, 0.0));
            match integrator {
                Integrator::BackwardEuler => {
                    let decay = (1.0 + (omega * dt).powi(2)).powf(-(n as f64) / 2.0);
                    assert!(
                        (trace.q[n] - decay).abs() < 0.05,
                        "{name}: q(T) = {}",
                        trace.q[n]
                    );
                }
                _ => {
                    let bound = 2.0 * PI * (omega * dt).powi(2) / 12.0;
                    assert!(error < bound, "{name}: {error:.3e} ≥ bound {bound:.3e}");
                    assert!(
                        error > 0.5 * bound,
                        "{name}: {error:.3e} suspiciously small"
                    );
                }
            }
        }
    }

    /// The extrema of the exact damped response lie on its envelope, so the
    /// fitted rate is ζω to the parabola's accuracy.
    #[test]
    fn decay_rate_of_the_exact_response_is_zeta_omega() {
        let (omega, zeta) = (3.0, 0.05);
        let dt = 2.0 * PI / omega / 200.0;
        let time: Vec<f64> = (0..=1200).map(|n| n as f64 * dt).collect();
        let q: Vec<f64> = time.iter().map(|&t| modal_exact(t, omega, zeta)).collect();
        let peaks = extrema(&time, &q);
        assert_eq!(peaks.len(), 11);
        let wd = omega * (1.0 - zeta * zeta).sqrt();
        for (k, &(t, a)) in peaks.iter().enumerate() {
            assert!(
                (t - (k + 1) as f64 * PI / wd).abs() < 1e-3 * dt,
                "peak {k} at {t}"
            );
            assert!((a / (-zeta * omega * t).exp() - 1.0).abs() < 1e-6);
        }
        let rate = decay_rate(&peaks).unwrap();
        assert!((rate / (zeta * omega) - 1.0).abs() < 1e-5, "{rate}");
        assert_eq!(decay_rate(&peaks[..1]), None);
    }

    const CASE: &str = r#"
name = "bar"
description = "d"
kind = "vibrating-bar"
[mesh]
generator = "box"
size = ["10 mm", "1 mm", "1 mm"]
divisions = [[4, 1, 1], [8, 1, 1]]
[material]
model = "linear-elastic"
youngs_modulus = "2 MPa"
poissons_ratio = 0.0
[vibrating_bar]
density = "1070 kg/m^3"
amplitude = "10 um"
backward_euler_steps = [256, 512]
newmark_steps = [16, 32]
periods = 1.0
plot_steps = 16
damping_mass = "340 s^-1"
damping_stiffness = "7.4 us"
damping_steps = 100
damping_periods = 3.0
[[expect]]
quantity = "order.newmark.finest_pair"
reference = 2.0
source = "s"
abs_tolerance = 0.1
why = "w"
[[expect]]
quantity = "order.backward_euler.finest_pair"
reference = 1.0
source = "s"
abs_tolerance = 0.1
why = "w"
[[expect]]
quantity = "damping.decay_rate"
reference = "exact"
source = "s"
rel_tolerance = 2e-3
why = "w"
[[expect]]
quantity = "newton.iterations.max"
reference = 1.5
source = "s"
abs_tolerance = 0.5
why = "w"
"#;

    #[test]
    fn a_bar_case_loads_and_passes() {
        let case = parse_test_case(CASE).unwrap();
        let settings = case.vibrating_bar.as_ref().unwrap();
        assert_eq!(settings.density, 1070.0);
        assert!((settings.amplitude - 1e-5).abs() < 1e-20);
        assert!((settings.damping_stiffness - 7.4e-6).abs() < 1e-18);
        assert_eq!(settings.damping_mass, 340.0);
        let outcome = run(&case, &|_| {}).unwrap();
        for q in &outcome.quantities {
            assert_eq!(
                q.verdict,
                Verdict::Pass,
                "{} = {} vs {}",
                q.name,
                q.value,
                q.reference.value
            );
        }
        let names: Vec<&str> = outcome.plots.iter().map(|p| p.name.as_str()).collect();
        assert_eq!(
            names,
            [
                "frequency-dispersion",
                "modal-amplitude",
                "temporal-convergence",
                "damped-decay"
            ]
        );
        assert_eq!(outcome.studies[0].levels.len(), 2);
    }

    fn error_of(from: &str, to: &str) -> CaseError {
        error_after_edit(CASE, from, to)
    }

    #[test]
    fn bad_bar_cases_are_refused_with_the_field() {
        let e = error_of("density = \"1070 kg/m^3\"", "density = \"1070 kg\"");
        assert!(
            e.message.contains("vibrating_bar.density") && e.location.is_some(),
            "{e}"
        );
        let e = error_of("newmark_steps = [16, 32]", "newmark_steps = [32, 16]");
        assert!(e.message.contains("vibrating_bar.newmark_steps"), "{e}");
        let e = error_of(
            "backward_euler_steps = [256, 512]",
            "backward_euler_steps = [512]",
        );
        assert!(e.message.contains("two or more"), "{e}");
        let e = error_of("damping_mass = \"340 s^-1\"", "damping_mass = \"340 s\"");
        assert!(e.message.contains("vibrating_bar.damping_mass"), "{e}");
        let e = error_of(
            "damping_mass = \"340 s^-1\"\ndamping_stiffness = \"7.4 us\"",
            "damping_mass = \"0 s^-1\"\ndamping_stiffness = \"0 s\"",
        );
        assert!(e.message.contains("needs damping"), "{e}");
        let e = error_of("damping_periods = 3.0", "damping_periods = 0.5");
        assert!(e.message.contains("vibrating_bar.damping_periods"), "{e}");
        let e = error_of("amplitude = \"10 um\"", "amplitude = \"-10 um\"");
        assert!(e.message.contains("positive"), "{e}");
        let e = error_of("model = \"linear-elastic\"", "model = \"neo-hookean\"");
        assert!(e.message.contains("linear-elastic"), "{e}");
        let e = error_of(
            "[[expect]]",
            "[[boundary]]\ntags = [\"x0\"]\ncondition = \"dirichlet\"\n[[expect]]",
        );
        assert!(e.message.contains("fixes its own conditions"), "{e}");
        let no_table: String = CASE.split("[vibrating_bar]").next().unwrap().to_string()
            + "[[expect]]\nquantity = \"q\"\nreference = 1.0\nsource = \"s\"\nabs_tolerance = 1.0\nwhy = \"w\"\n";
        let e = parse_test_case(&no_table).unwrap_err();
        assert!(e.message.contains("[vibrating_bar]"), "{e}");
        let e = error_of("plot_steps = 16", "plot_steps = 16\ncolour = 1");
        assert!(e.message.contains("unknown field"), "{e}");
    }

    #[test]
    fn an_overdamped_bar_is_an_error_naming_zeta() {
        // The deployment paper's α = β = 0.1 give ζ ≈ 340 for this mode.
        let s = CASE
            .replacen(
                "damping_mass = \"340 s^-1\"",
                "damping_mass = \"0.1 s^-1\"",
                1,
            )
            .replacen(
                "damping_stiffness = \"7.4 us\"",
                "damping_stiffness = \"0.1 s\"",
                1,
            );
        let Err(e) = run(&parse_test_case(&s).unwrap(), &|_| {}) else {
            panic!("an overdamped bar ran");
        };
        assert!(
            e.message.contains("overdamped") && e.message.contains("ζ ="),
            "{e}"
        );
    }
}
