//! The results schema: what a run folder's `results.json` holds.
//!
//! The schema is the contract between the runner, which fills it, and the
//! report, which renders it without re-running physics; reviewers diff it
//! across runs. Field names are stable; `schema_version` changes when they
//! do. Every number carries its unit, and every verdict the reference,
//! tolerance and reason it was judged by.

use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;

/// Version of this schema, written into every `results.json`.
pub const SCHEMA_VERSION: u32 = 1;

/// Everything one `vv run` produced.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
pub struct RunResults {
    pub schema_version: u32,
    /// `vv` and its version, e.g. `"vv 0.1.0"`.
    pub tool: String,
    /// UTC start time, RFC 3339.
    pub started: String,
    /// `quick` or `nightly`.
    pub tier: String,
    pub cases: Vec<CaseResult>,
    /// Files the report wrote (figures, Parquet tables), relative to the run
    /// folder; `index.html` links them.
    #[serde(default)]
    pub report: Vec<Artifact>,
    /// Credibility files held against this run (ASME V&V 40 style).
    #[serde(default)]
    pub credibility: Vec<crate::credibility::Assessment>,
    /// Errors outside any case (a credibility file that does not load).
    #[serde(default)]
    pub errors: Vec<String>,
}

/// Outcome of a whole case: passed only if every verdict passed.
#[derive(Clone, Copy, Debug, Serialize, Deserialize, PartialEq, Eq)]
#[serde(rename_all = "lowercase")]
pub enum Status {
    Passed,
    Failed,
    /// The case could not be run (bad input, solver failure); `error` says why.
    Errored,
}

#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
pub struct CaseResult {
    /// The case's `name`, or its file stem when it failed to load.
    pub name: String,
    /// Path of the case file as given on the command line.
    pub file: String,
    /// What the case demonstrates (from the case file).
    pub description: String,
    pub status: Status,
    /// Present when `status` is `errored`: the message, naming the file and
    /// the line, field or element at fault.
    pub error: Option<String>,
    pub wall_time_s: f64,
    /// Asserted quantities, each with its verdict.
    pub quantities: Vec<Quantity>,
    /// Refinement studies run by the case.
    pub studies: Vec<Study>,
    /// Files written for the case, relative to the run folder.
    pub artifacts: Vec<Artifact>,
    /// Validation comparisons of simulated against comparator distributions.
    #[serde(default)]
    pub comparisons: Vec<Comparison>,
    /// Agreement with an external code on the same meshes, when the case
    /// names its outputs.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub external: Option<ExternalAgreement>,
    /// Side-by-side timing with that code, when `vv run --bench` measured it.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub bench: Option<crate::bench::Bench>,
    /// Curves the case measured (stress against stretch, amplitude against
    /// time, error against step size), each drawn as one figure.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub plots: Vec<Plot>,
}

/// How our solution compares with an external code's on identical meshes.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
pub struct ExternalAgreement {
    /// e.g. `FEniCSx`.
    pub code: String,
    /// Versions of the code and its libraries, from its provenance.
    pub versions: BTreeMap<String, String>,
    /// When and how its outputs were made, from its provenance.
    pub date: String,
    pub command: String,
    /// The outputs folder, as the case names it.
    pub outputs: String,
    pub levels: Vec<LevelAgreement>,
    /// Levels of the case the outputs do not hold (not compared).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub not_in_outputs: Vec<String>,
}

/// One level's agreement.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
pub struct LevelAgreement {
    pub label: String,
    pub nodes: usize,
    /// max_i |u_i − u_i^ext| over all nodal components [m].
    pub max_abs: f64,
    /// max_abs / max_i |u_i|.
    pub rel_max: f64,
    /// ‖u − u^ext‖₂ / ‖u‖₂ over nodal components.
    pub rel_l2: f64,
    /// ‖u − u_exact‖₂ / ‖u_exact‖₂ over the same nodal components: the
    /// discretisation error the code-to-code difference is read against.
    pub exact_rel_l2: f64,
    pub scalars: Vec<ScalarAgreement>,
}

/// A scalar both codes measured on one level.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
pub struct ScalarAgreement {
    pub name: String,
    pub unit: String,
    pub ours: f64,
    pub theirs: f64,
    /// |ours − theirs| / |theirs| (absolute when theirs is 0).
    pub rel_diff: f64,
}

#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
pub struct Quantity {
    /// e.g. `order.L2`, `gci.strain_energy.phi_ext`.
    pub name: String,
    pub value: f64,
    /// SI unit, `"1"` for dimensionless.
    pub unit: String,
    pub reference: Reference,
    pub tolerance: Tolerance,
    /// Why the tolerance is what it is (from the case file).
    pub why: String,
    pub verdict: Verdict,
    /// Set when the case expects this verdict to fail, with the reason (a
    /// documented shortcoming of the model, kept visible for regression).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub known_failure: Option<String>,
}

/// What a quantity is held against.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
pub struct Reference {
    pub value: f64,
    /// `analytic`, `theory` (e.g. the a-priori convergence order), `external`
    /// or `published`.
    pub kind: String,
    /// Where the value comes from: a formula, a code and version, a citation.
    pub source: String,
}

/// Pass when |value − reference| ≤ abs + rel·|reference|.
#[derive(Clone, Copy, Debug, Serialize, Deserialize, PartialEq, Default)]
pub struct Tolerance {
    pub abs: f64,
    pub rel: f64,
}

impl Tolerance {
    pub fn admits(&self, value: f64, reference: f64) -> bool {
        value.is_finite() && (value - reference).abs() <= self.abs + self.rel * reference.abs()
    }
}

#[derive(Clone, Copy, Debug, Serialize, Deserialize, PartialEq, Eq)]
#[serde(rename_all = "lowercase")]
pub enum Verdict {
    Pass,
    Fail,
}

/// A refinement study: one solution per mesh level.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
pub struct Study {
    pub name: String,
    /// Levels from coarsest to finest.
    pub levels: Vec<Level>,
    /// Observed order of each error norm.
    pub orders: Vec<OrderFit>,
    /// Richardson extrapolation and GCI of each scalar, over the three finest levels.
    pub gci: Vec<Gci>,
}

/// The key of our error in a study of two codes (`Level::errors`).
pub const OURS: &str = "ours";

#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
pub struct Level {
    /// e.g. `"8x8x8"` or a mesh file name.
    pub label: String,
    /// Characteristic size h = (V/N)^(1/3) [m].
    pub h: f64,
    pub nodes: usize,
    pub elements: usize,
    /// Number of unknowns solved for (free degrees of freedom).
    pub dofs: usize,
    /// Error norms against the exact field, keyed by norm (`L2` [m], `H1` [1]
    /// seminorm, `energy` [J^(1/2)]), and relative errors [1] of the study
    /// scalars whose exact value is known (`inner_hoop_stress`, …). A study
    /// of two codes against one truth keys ours [`OURS`] and the other's by
    /// its name (`ExternalCode::as_str`), which the report's work–precision
    /// section reads.
    pub errors: BTreeMap<String, f64>,
    /// Scalars the case measures (SI units), keyed by name.
    pub scalars: BTreeMap<String, f64>,
    pub effort: Effort,
}

/// Solver effort and time, so a regression catches a solver that got slower
/// or less robust, not only one that got wrong.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq, Default)]
pub struct Effort {
    /// e.g. `"sparse Cholesky (faer, AMD)"`.
    pub linear_solver: String,
    /// Non-zeros of the assembled matrix (one triangle when symmetric).
    pub matrix_nonzeros: usize,
    /// Non-zeros of the factor, for direct solvers.
    pub factor_nonzeros: Option<usize>,
    /// Iterations, for iterative solvers.
    pub iterations: Option<usize>,
    /// ‖K u − f‖ / ‖f‖ after the solve.
    pub relative_residual: f64,
    pub assembly_s: f64,
    pub solve_s: f64,
    /// From the mesh in memory to the solution (constraints, loads,
    /// assembly, solve), before any error norm.
    pub total_s: f64,
    /// Newton's effort, for levels solved by it.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub newton: Option<NewtonEffort>,
}

/// What Newton's method cost on one level.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
pub struct NewtonEffort {
    pub load_steps: usize,
    /// Summed over the steps.
    pub iterations: usize,
    pub max_step_iterations: usize,
    /// ‖R‖/ref after each iteration of the first step: where quadratic
    /// convergence shows.
    pub first_step_residuals: Vec<f64>,
}

/// Observed order of convergence of one error norm.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
pub struct OrderFit {
    pub norm: String,
    pub unit: String,
    /// The a-priori order for this discretisation.
    pub expected: f64,
    /// Slope of the least-squares line through (ln h, ln e) over all levels.
    pub least_squares: f64,
    /// ln(e_i/e_{i+1}) / ln(h_i/h_{i+1}) for each consecutive pair.
    pub pairwise: Vec<f64>,
}

/// Richardson extrapolation and grid-convergence index of one scalar over
/// three levels, per Celik et al. (2008), J. Fluids Eng. 130:078001.
/// Index 1 is the finest grid.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
pub struct Gci {
    pub quantity: String,
    pub unit: String,
    pub h: [f64; 3],
    pub phi: [f64; 3],
    pub r21: f64,
    pub r32: f64,
    /// Apparent order from the fixed-point iteration.
    pub p: f64,
    /// Fixed-point iterations taken to converge p.
    pub p_iterations: usize,
    /// `monotone` or `oscillatory` (sign of ε32/ε21).
    pub convergence: String,
    pub phi_ext: f64,
    /// |(φ1 − φ2)/φ1|.
    pub ea21: f64,
    /// |(φext − φ1)/φext|.
    pub e_ext21: f64,
    /// Fine-grid GCI, relative (1.25 ea21 / (r21^p − 1)).
    pub gci21: f64,
    pub gci32: f64,
    /// GCI32 / (r21^p GCI21); ≈ 1 in the asymptotic range.
    pub asymptotic_ratio: f64,
    /// Exact value, when the case knows it.
    pub exact: Option<f64>,
}

/// A simulated distribution against its comparator (clinical or
/// experimental), with the area metric between them (Ferson, Oberkampf &
/// Ginzburg 2008) and the sampling noise floor it should be read against.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
pub struct Comparison {
    /// e.g. `mean_gradient`.
    pub quantity: String,
    /// Unit of the quantity and of the area metric.
    pub unit: String,
    pub simulated: Curve,
    pub comparator: Curve,
    /// ∫ |F_sim − F_comparator| dx [unit].
    pub area_metric: f64,
    /// The area metric normalised, each with the denominator it names.
    pub normalised: Vec<Normalised>,
    /// Area metric between two samples of the same sizes drawn from one
    /// distribution with the comparator's spread [unit].
    pub noise_floor: Option<NoiseFloorSummary>,
    /// The modified area validation metric, for per-patient samples.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub mavm: Option<MavmSummary>,
}

/// MAVM (Whiting et al. 2023): d⁺ where the shifted comparator lies to the
/// right of the simulation (it under-predicts), d⁻ to the left [unit].
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
pub struct MavmSummary {
    pub d_plus: f64,
    pub d_minus: f64,
    pub confidence: f64,
}

/// A cumulative distribution as drawn: (x, F(x)) points, increasing in x;
/// steps of an empirical CDF appear as vertical and horizontal segments.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
pub struct Curve {
    pub label: String,
    /// `ecdf` (samples) or the parametric family (`normal`).
    pub kind: String,
    /// Number of samples behind the curve (for a parametric curve fitted to
    /// summary statistics: the sample size of those statistics).
    pub n: usize,
    pub points: Vec<[f64; 2]>,
}

#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
pub struct Normalised {
    /// What the area metric was divided by, e.g. `comparator mean`.
    pub denominator: String,
    pub value: f64,
}

#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
pub struct NoiseFloorSummary {
    pub n: usize,
    pub m: usize,
    /// The σ the floor is scaled by [unit] and where it comes from.
    pub sigma: f64,
    pub sigma_source: String,
    pub median: f64,
    pub p95: f64,
    pub draws: usize,
    pub seed: u64,
}

#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
pub struct Artifact {
    /// `vtu`, `pvd`, `svg`, `png`, `parquet`.
    pub kind: String,
    /// Relative to the run folder.
    pub path: String,
    pub description: String,
}

impl CaseResult {
    /// Status from the verdicts: passed when every quantity passed, or failed
    /// where the case declares a known failure.
    /// A known failure that fails counts as expected; one that passes fails
    /// the case, so the case file is updated when the model improves (strict,
    /// like pytest's `xfail(strict=True)`).
    pub fn status_from_verdicts(quantities: &[Quantity]) -> Status {
        let as_expected = |q: &Quantity| match q.known_failure {
            None => q.verdict == Verdict::Pass,
            Some(_) => q.verdict == Verdict::Fail,
        };
        if quantities.iter().all(as_expected) {
            Status::Passed
        } else {
            Status::Failed
        }
    }
}

/// One figure's worth of measured curves, with what they are held against.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
pub struct Plot {
    /// Unique within the case; names the figure file.
    pub name: String,
    pub title: String,
    /// Axis titles with units, e.g. `"stretch λ [1]"`.
    pub x_label: String,
    pub y_label: String,
    #[serde(default)]
    pub log_x: bool,
    #[serde(default)]
    pub log_y: bool,
    pub series: Vec<PlotSeries>,
}

/// One line or set of points of a [`Plot`].
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
pub struct PlotSeries {
    pub label: String,
    pub x: Vec<f64>,
    pub y: Vec<f64>,
    /// `line` for a closed form or reference, `points` for computed values
    /// (drawn as markers joined by a thin line).
    pub style: SeriesStyle,
}

#[derive(Clone, Copy, Debug, Serialize, Deserialize, PartialEq, Eq)]
#[serde(rename_all = "lowercase")]
pub enum SeriesStyle {
    Line,
    Points,
}
