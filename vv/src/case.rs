//! The case schema: what a `cases/**/*.toml` file may say, checked on load.
//!
//! A case declares a model (mesh, material, boundary conditions, solver
//! settings), what it measures, and the reference, tolerance and reason each
//! measured quantity is held to. Unknown keys, missing fields, wrong units
//! and expressions that do not parse are reported as
//! `file:line:column: field: what was expected`, before anything runs.
//!
//! Quantities with units are strings ("1 MPa", "0.5 m") converted to SI
//! here, once; the rest of the harness sees SI numbers only.

use crate::units::{Dimension, UnitError, parse_quantity};
use serde::Deserialize;
use std::ops::Range;
use std::path::{Path, PathBuf};
use tavi_solver::mesh::TagRef;
use thiserror::Error;
use toml::Spanned;

/// A case-file error, located in the file.
#[derive(Debug, Error, Clone, PartialEq)]
#[error("{}{}: {message}", file.display(), location.map(|(l, c)| format!(":{l}:{c}")).unwrap_or_default())]
pub struct CaseError {
    pub file: PathBuf,
    /// 1-based line and column, when the error has a place in the file.
    pub location: Option<(usize, usize)>,
    pub message: String,
}

impl CaseError {
    pub fn new(
        file: &Path,
        source: &str,
        span: Option<Range<usize>>,
        message: impl Into<String>,
    ) -> Self {
        Self {
            file: file.to_path_buf(),
            location: span.map(|s| line_column(source, s.start)),
            message: message.into(),
        }
    }
}

/// 1-based (line, column) of byte offset `at`.
pub fn line_column(source: &str, at: usize) -> (usize, usize) {
    let mut at = at.min(source.len());
    while !source.is_char_boundary(at) {
        at -= 1;
    }
    let before = &source[..at];
    let line = before.matches('\n').count() + 1;
    let column = before.rsplit('\n').next().map_or(0, |l| l.chars().count()) + 1;
    (line, column)
}

#[derive(Clone, Copy, Debug, Deserialize, PartialEq, Eq, PartialOrd, Ord)]
#[serde(rename_all = "lowercase")]
pub enum Tier {
    /// Runs by default; the whole quick tier finishes in minutes on 2 cores.
    Quick,
    /// Adds fine levels and long runs, for nightly regression.
    Nightly,
}

impl Tier {
    pub fn as_str(self) -> &'static str {
        match self {
            Tier::Quick => "quick",
            Tier::Nightly => "nightly",
        }
    }
}

/// Which life the case lives: how it is run and what it can measure.
#[derive(Clone, Copy, Debug, Deserialize, PartialEq, Eq)]
#[serde(rename_all = "kebab-case")]
pub enum CaseKind {
    /// Linear elastostatics against a manufactured displacement field, over
    /// a refinement study.
    LinearElasticMms,
    /// Simulated against clinical (or experimental) distributions of a
    /// published source: area metric, noise floor, relative error.
    ClinicalComparison,
    /// A thick tube under internal pressure in plane strain, against Lamé's
    /// closed form, over a refinement study.
    LameCylinder,
    /// Finite-strain statics (neo-Hookean) against a manufactured field,
    /// solved by Newton over a refinement study.
    HyperelasticMms,
    /// Implicit dynamics of a fixed–free bar against its modal solution:
    /// temporal orders, Rayleigh decay, the mesh's first frequency.
    VibratingBar,
    /// A block under homogeneous uniaxial stress along a stretch path,
    /// against the closed-form nominal stress of its law.
    UniaxialStretch,
    /// A stretched bar rotated rigidly through large angles: the
    /// co-rotational law keeps its stresses, the small-strain law does not.
    RigidRotation,
    /// A paraboloidal tip pressed on a rigid flat by penalty contact,
    /// against Hertz's theory, over a refinement and a penalty study.
    HertzContact,
    /// An elastic block pressed on a rigid plane and dragged: sticks below μN, slides at μN.
    SlidingBlock,
    /// Two non-matching meshes pressed together by a uniform pressure: the contact patch test, one- and two-pass.
    ContactPatch,
    /// The deployment paper's sphere contact model holding a
    /// self-expanding ring of springs inside an elastic tube.
    SphereContactRing,
    /// A rigid cylinder expanding an elastic tube through frictionless penalty contact, against Lamé.
    CylinderExpansion,
    /// SPH plane Poiseuille flow from rest against the Morris series, over
    /// particle spacings.
    SphPoiseuille,
    /// SPH Couette flow from rest against its series, over particle spacings.
    SphCouette,
    /// SPH collapse of a water column against Martin & Moyce's surge front.
    SphDamBreak,
    /// The SPH Taylor–Green vortex in a periodic square: the kinetic
    /// energy's decay rate against 4νk², over particle spacings.
    SphTaylorGreen,
    /// An SPH liquid layer at rest on a wall under gravity: hydrostatic
    /// pressure, and stillness.
    SphHydrostatic,
    /// An XPBD hanging chain against its static solution, over substeps
    /// and Gauss–Seidel passes.
    PbdChain,
    /// One valve deployed in an aorta by XPBD, with the checks its CFD
    /// domain must pass.
    PbdDeployment,
    /// A seeded batch of valve placements, each a checked domain, timed
    /// against the wall's vertex count.
    PbdBatch,
}

impl CaseKind {
    /// The name case files use.
    pub fn as_str(self) -> &'static str {
        match self {
            CaseKind::LinearElasticMms => "linear-elastic-mms",
            CaseKind::ClinicalComparison => "clinical-comparison",
            CaseKind::LameCylinder => "lame-cylinder",
            CaseKind::HyperelasticMms => "hyperelastic-mms",
            CaseKind::VibratingBar => "vibrating-bar",
            CaseKind::UniaxialStretch => "uniaxial-stretch",
            CaseKind::RigidRotation => "rigid-rotation",
            CaseKind::HertzContact => "hertz-contact",
            CaseKind::SlidingBlock => "sliding-block",
            CaseKind::ContactPatch => "contact-patch",
            CaseKind::SphereContactRing => "sphere-contact-ring",
            CaseKind::CylinderExpansion => "cylinder-expansion",
            CaseKind::SphPoiseuille => "sph-poiseuille",
            CaseKind::SphCouette => "sph-couette",
            CaseKind::SphDamBreak => "sph-dam-break",
            CaseKind::SphTaylorGreen => "sph-taylor-green",
            CaseKind::SphHydrostatic => "sph-hydrostatic",
            CaseKind::PbdChain => "pbd-chain",
            CaseKind::PbdDeployment => "pbd-deployment",
            CaseKind::PbdBatch => "pbd-batch",
        }
    }
}

/// A `clinical-comparison` case: datasets of one source file, each with a
/// simulated and a comparator row (mean ± SD).
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ComparisonSpec {
    /// Published summaries: source file (`reference/clinical/` or
    /// `reference/literature/`), relative to the case file …
    pub source: Option<Spanned<String>>,
    /// … its dataset ids, one comparison each …
    pub datasets: Option<Spanned<Vec<String>>>,
    /// … and the row labels of the simulated and the comparator values.
    pub simulated: Option<String>,
    pub comparator: Option<String>,
    /// Or per-patient cohorts (CSV `patient,quantity,value,unit`), relative
    /// to the case file, compared quantity by quantity as ECDFs.
    pub simulated_cohort: Option<Spanned<String>>,
    pub comparator_cohort: Option<Spanned<String>>,
    pub quantities: Option<Spanned<Vec<String>>>,
    /// Confidence of the MAVM shift, for cohorts (default 0.95).
    #[serde(default = "default_confidence")]
    pub mavm_confidence: f64,
    /// Monte Carlo draws for the noise floor (default 20 000).
    #[serde(default = "default_draws")]
    pub noise_floor_draws: usize,
    /// Seed of the noise-floor Monte Carlo (default 1).
    #[serde(default = "default_seed")]
    pub seed: u64,
}

fn default_confidence() -> f64 {
    0.95
}
fn default_draws() -> usize {
    20_000
}
fn default_seed() -> u64 {
    1
}

/// The file as written.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CaseFile {
    pub name: String,
    pub description: String,
    pub kind: CaseKind,
    /// The lowest tier that runs this case (default `quick`).
    #[serde(default = "default_tier")]
    pub tier: Tier,
    pub mesh: Option<MeshSpec>,
    pub material: Option<MaterialSpec>,
    /// For `clinical-comparison` cases: what is compared with what.
    pub comparison: Option<ComparisonSpec>,
    pub manufactured: Option<ManufacturedSpec>,
    /// For `lame-cylinder` cases: the internal pressure.
    pub lame: Option<LameSpec>,
    /// For `vibrating-bar` cases: density, initial amplitude, time steps
    /// and damping.
    pub vibrating_bar: Option<VibratingBarSpec>,
    /// For `uniaxial-stretch` cases: the block and the stretch path.
    pub uniaxial: Option<crate::verification::uniaxial::UniaxialSpec>,
    /// For `rigid-rotation` cases: the bar, its stretch and the rotation.
    pub rotation: Option<crate::verification::rigid_rotation::RotationSpec>,
    /// For `hertz-contact` cases: the tip, the block, the indentation and
    /// the studies.
    pub hertz: Option<crate::verification::contact::hertz::HertzSpec>,
    /// For `sliding-block` cases.
    pub sliding: Option<crate::verification::contact::sliding::SlidingSpec>,
    /// For `contact-patch` cases.
    pub patch: Option<crate::verification::contact::patch::PatchSpec>,
    /// For `sphere-contact-ring` cases: the tube, the ring, the contact
    /// and the sphere-radius study.
    pub ring: Option<crate::verification::contact::sphere_ring::RingSpec>,
    /// For `cylinder-expansion` cases.
    pub expansion: Option<crate::verification::contact::expansion::ExpansionSpec>,
    /// For SPH cases: the fluid's law and the discretisation.
    pub fluid: Option<crate::verification::sph::FluidSpec>,
    /// For `sph-poiseuille` and `sph-couette` cases.
    pub channel: Option<crate::verification::sph::channel::ChannelSpec>,
    /// For `sph-dam-break` cases.
    pub dam_break: Option<crate::verification::sph::dam_break::DamBreakSpec>,
    /// For `sph-taylor-green` cases.
    pub taylor_green: Option<crate::verification::sph::taylor_green::TaylorGreenSpec>,
    /// For `sph-hydrostatic` cases.
    pub column: Option<crate::verification::sph::hydrostatic::ColumnSpec>,
    /// For `pbd-chain` cases.
    pub chain: Option<crate::verification::pbd::chain::ChainSpec>,
    /// For `pbd-deployment` and `pbd-batch` cases: aorta, valve, wall and
    /// placements.
    pub deployment: Option<crate::verification::pbd::DeploymentSpec>,
    /// Outputs of an external code that solved the same problem on the
    /// same meshes, to compare with level by level.
    pub external: Option<ExternalSpec>,
    #[serde(default)]
    pub boundary: Vec<BoundarySpec>,
    /// Materials by region: volume tags whose tetrahedra take another
    /// material than `[material]` (linear-elastic study kinds).
    #[serde(default)]
    pub region: Vec<RegionSpec>,
    #[serde(default)]
    pub solver: SolverSpec,
    #[serde(default)]
    pub output: OutputSpec,
    #[serde(default)]
    pub expect: Vec<Spanned<ExpectSpec>>,
}

fn default_tier() -> Tier {
    Tier::Quick
}

/// The load of a `lame-cylinder` case.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LameSpec {
    /// Internal pressure p on the inner wall, e.g. "16 kPa".
    pub pressure: Spanned<String>,
}

/// The dynamics of a `vibrating-bar` case (see
/// `verification::vibrating_bar`). Step counts are per period T = 2π/ω₁
/// of the bar's first axial mode on the finest level.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct VibratingBarSpec {
    /// Mass density, e.g. "1070 kg/m^3".
    pub density: Spanned<String>,
    /// Initial axial displacement of the free end (the mode's amplitude A),
    /// e.g. "10 um".
    pub amplitude: Spanned<String>,
    /// Steps per period of the temporal study, coarse to fine, per integrator.
    pub backward_euler_steps: Spanned<Vec<usize>>,
    pub newmark_steps: Spanned<Vec<usize>>,
    /// Length of each temporal-study run, in periods.
    pub periods: Spanned<f64>,
    /// Steps per period of the q(t) figure (both integrators).
    pub plot_steps: Spanned<usize>,
    /// Rayleigh coefficients of the damped run, C = α M + β K₀: α, e.g.
    /// "340 1/s", and β, e.g. "7.4 us".
    pub damping_mass: Spanned<String>,
    pub damping_stiffness: Spanned<String>,
    /// Steps per period and length in periods of the damped (Newmark) run.
    pub damping_steps: Spanned<usize>,
    pub damping_periods: Spanned<f64>,
}

/// A [`VibratingBarSpec`] checked and in SI.
#[derive(Clone, Debug, PartialEq)]
pub struct BarSettings {
    /// ρ [kg/m³].
    pub density: f64,
    /// A [m].
    pub amplitude: f64,
    pub backward_euler_steps: Vec<usize>,
    pub newmark_steps: Vec<usize>,
    pub periods: f64,
    pub plot_steps: usize,
    /// α [1/s] and β [s].
    pub damping_mass: f64,
    pub damping_stiffness: f64,
    pub damping_steps: usize,
    pub damping_periods: f64,
}

/// Checks `spec` (`at(span, field, message)` locates an error).
fn bar_settings(
    spec: &VibratingBarSpec,
    at: &dyn Fn(Range<usize>, &str, String) -> CaseError,
) -> Result<BarSettings, CaseError> {
    let unit = |s: &Spanned<String>, field: &str, dim: Dimension| -> Result<f64, CaseError> {
        parse_quantity(s.get_ref(), dim).map_err(|e: UnitError| at(s.span(), field, e.to_string()))
    };
    let positive = |s: &Spanned<String>, field: &str, dim: Dimension, zero_ok: bool| {
        let v = unit(s, field, dim)?;
        if v.is_finite() && (v > 0.0 || (zero_ok && v == 0.0)) {
            Ok(v)
        } else {
            let what = if zero_ok { "non-negative" } else { "positive" };
            Err(at(
                s.span(),
                field,
                format!("expected a finite {what} value, found {}", s.get_ref()),
            ))
        }
    };
    let steps = |s: &Spanned<Vec<usize>>, field: &str| {
        let list = s.get_ref();
        if list.len() < 2 || list[0] < 4 || list.windows(2).any(|w| w[1] <= w[0]) {
            Err(at(
                s.span(),
                field,
                format!(
                    "expected two or more increasing step counts per period, each at least 4, found {list:?}"
                ),
            ))
        } else {
            Ok(list.clone())
        }
    };
    let count = |s: &Spanned<usize>, field: &str, least: usize| {
        if *s.get_ref() >= least {
            Ok(*s.get_ref())
        } else {
            Err(at(
                s.span(),
                field,
                format!("expected at least {least}, found {}", s.get_ref()),
            ))
        }
    };
    let periods = |s: &Spanned<f64>, field: &str, least: f64| {
        let v = *s.get_ref();
        if v.is_finite() && v >= least && v > 0.0 {
            Ok(v)
        } else {
            Err(at(
                s.span(),
                field,
                format!(
                    "expected a number of periods of at least {least} (and above 0), found {v}"
                ),
            ))
        }
    };
    let settings = BarSettings {
        density: positive(
            &spec.density,
            "vibrating_bar.density",
            Dimension::DENSITY,
            false,
        )?,
        amplitude: positive(
            &spec.amplitude,
            "vibrating_bar.amplitude",
            Dimension::LENGTH,
            false,
        )?,
        backward_euler_steps: steps(
            &spec.backward_euler_steps,
            "vibrating_bar.backward_euler_steps",
        )?,
        newmark_steps: steps(&spec.newmark_steps, "vibrating_bar.newmark_steps")?,
        periods: periods(&spec.periods, "vibrating_bar.periods", 0.0)?,
        plot_steps: count(&spec.plot_steps, "vibrating_bar.plot_steps", 4)?,
        damping_mass: positive(
            &spec.damping_mass,
            "vibrating_bar.damping_mass",
            Dimension([0, 0, -1]),
            true,
        )?,
        damping_stiffness: positive(
            &spec.damping_stiffness,
            "vibrating_bar.damping_stiffness",
            Dimension::TIME,
            true,
        )?,
        damping_steps: count(&spec.damping_steps, "vibrating_bar.damping_steps", 8)?,
        damping_periods: periods(&spec.damping_periods, "vibrating_bar.damping_periods", 1.0)?,
    };
    if settings.damping_mass == 0.0 && settings.damping_stiffness == 0.0 {
        return Err(at(
            spec.damping_mass.span(),
            "vibrating_bar.damping_mass",
            "the damped run needs damping: give α (damping_mass) or β (damping_stiffness) above zero".into(),
        ));
    }
    Ok(settings)
}

/// External codes whose outputs `vv` reads.
#[derive(Debug, Deserialize, Clone, Copy, PartialEq, Eq)]
#[serde(rename_all = "lowercase")]
pub enum ExternalCode {
    Fenicsx,
    Lammps,
}

impl ExternalCode {
    pub fn as_str(self) -> &'static str {
        match self {
            ExternalCode::Fenicsx => "FEniCSx",
            ExternalCode::Lammps => "LAMMPS",
        }
    }
}

/// Where an external code's outputs for this case live.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ExternalSpec {
    pub code: ExternalCode,
    /// Folder (relative to the case file) holding `results.json`,
    /// `PROVENANCE.toml`, the meshes and one displacement file per level.
    pub outputs: Spanned<String>,
    /// The script that produced them (relative to the case file), which
    /// `vv bench` runs beside our solver.
    pub script: Spanned<String>,
}

#[derive(Debug, Deserialize, Clone, Copy, PartialEq, Eq)]
#[serde(rename_all = "lowercase")]
pub enum Generator {
    Box,
    Tube,
}

/// One level's divisions: `n` (n per direction) or `[nx, ny, nz]`
/// (for a tube: circumferential, radial, axial).
#[derive(Debug, Deserialize, Clone, Copy, PartialEq, Eq)]
#[serde(untagged)]
pub enum Divisions {
    Uniform(usize),
    PerAxis([usize; 3]),
}

impl Divisions {
    pub fn per_axis(self) -> [usize; 3] {
        match self {
            Divisions::Uniform(n) => [n; 3],
            Divisions::PerAxis(n) => n,
        }
    }

    pub fn label(self) -> String {
        let [a, b, c] = self.per_axis();
        format!("{a}x{b}x{c}")
    }
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MeshSpec {
    /// A generated mesh (`box` or `tube`) …
    pub generator: Option<Spanned<Generator>>,
    /// Box edge lengths, e.g. `["1 m", "1 m", "1 m"]`.
    pub size: Option<[Spanned<String>; 3]>,
    /// Box corner (default the origin).
    pub origin: Option<[Spanned<String>; 3]>,
    pub inner_radius: Option<Spanned<String>>,
    pub outer_radius: Option<Spanned<String>>,
    pub length: Option<Spanned<String>>,
    /// Tube only: radii splitting the wall into volume tags `layer1`, … (for
    /// materials by region).
    #[serde(default)]
    pub layer_radii: Vec<Spanned<String>>,
    /// Divisions per level, coarse to fine (quick tier).
    pub divisions: Option<Spanned<Vec<Divisions>>>,
    /// Further levels run in the nightly tier.
    #[serde(default)]
    pub nightly_divisions: Vec<Divisions>,
    /// … or Gmsh files, one per level, relative to the case file.
    pub files: Option<Spanned<Vec<String>>>,
    #[serde(default)]
    pub nightly_files: Vec<String>,
    /// Each level is further refined uniformly this many times (default 0).
    #[serde(default)]
    pub uniform_refinements: usize,
}

#[derive(Debug, Deserialize, Clone, Copy, PartialEq, Eq)]
#[serde(rename_all = "kebab-case")]
pub enum MaterialModel {
    LinearElastic,
    /// Compressible neo-Hookean (Bonet & Wood) from E and ν.
    NeoHookean,
    /// Linear elasticity in the corotated frame, from E and ν.
    Corotational,
    /// LS-DYNA's compressible Mooney–Rivlin (*MAT_027) from A, B and ν.
    MooneyRivlin,
    /// N-term Ogden from μ_p, α_p and the bulk modulus.
    Ogden,
    /// J2 plasticity (corotated) from E, ν and a piecewise-linear
    /// hardening curve.
    J2,
}

/// The law of a region. Which fields a model takes is checked on load
/// (`material_law`): E and ν for the elastic laws; `a`, `b`, ν for
/// Mooney–Rivlin; `mu`, `alpha`, `bulk_modulus` for Ogden; E, ν,
/// `plastic_strain`, `flow_stress` and optionally `failure_strain` for J2.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MaterialSpec {
    pub model: MaterialModel,
    pub youngs_modulus: Option<Spanned<String>>,
    pub poissons_ratio: Option<Spanned<f64>>,
    /// Mooney–Rivlin A = C10 and B = C01, e.g. "0.55 MPa".
    pub a: Option<Spanned<String>>,
    pub b: Option<Spanned<String>>,
    /// Ogden moduli μ_p (stresses) and exponents α_p, one per term.
    pub mu: Option<Spanned<Vec<String>>>,
    pub alpha: Option<Spanned<Vec<f64>>>,
    /// Ogden bulk modulus κ of U(J) = κ/2 (J − 1)².
    pub bulk_modulus: Option<Spanned<String>>,
    /// J2 hardening curve: equivalent plastic strains (the first 0) and the
    /// flow stresses there.
    pub plastic_strain: Option<Spanned<Vec<f64>>>,
    pub flow_stress: Option<Spanned<Vec<String>>>,
    /// J2 equivalent plastic strain at failure (reported, not enforced).
    pub failure_strain: Option<Spanned<f64>>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ManufacturedSpec {
    /// Named constants usable in the expressions, in SI.
    pub constants: Option<Spanned<std::collections::BTreeMap<String, f64>>>,
    /// Displacement components [m] as expressions of x, y, z [m].
    pub ux: Spanned<String>,
    pub uy: Spanned<String>,
    pub uz: Spanned<String>,
}

/// A physical tag as the case writes it: a number or a name.
#[derive(Debug, Deserialize, Clone, PartialEq)]
#[serde(untagged)]
pub enum TagSpec {
    Number(i32),
    Name(String),
}

impl From<&TagSpec> for TagRef {
    fn from(t: &TagSpec) -> Self {
        match t {
            TagSpec::Number(n) => TagRef::Number(*n),
            TagSpec::Name(s) => TagRef::Name(s.clone()),
        }
    }
}

#[derive(Debug, Deserialize, Clone, Copy, PartialEq, Eq)]
#[serde(rename_all = "lowercase")]
pub enum Condition {
    /// Displacement prescribed from the exact (manufactured) field.
    Dirichlet,
    /// Traction t = σ(u) n of the exact field.
    Traction,
}

#[derive(Debug, Deserialize, Clone, Copy, PartialEq, Eq)]
#[serde(rename_all = "lowercase")]
pub enum Component {
    X,
    Y,
    Z,
}

/// A `[[region]]` table: the linear-elastic material of the tetrahedra of
/// some volume tags.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RegionSpec {
    /// Physical volume groups (names or numbers).
    pub tags: Spanned<Vec<TagSpec>>,
    pub youngs_modulus: Spanned<String>,
    pub poissons_ratio: Spanned<f64>,
}

/// A resolved [`RegionSpec`]: tags and (E [Pa], ν).
#[derive(Debug, Clone, PartialEq)]
pub struct Region {
    pub tags: Vec<TagSpec>,
    /// Where the tags are written, for errors about them.
    pub span: Range<usize>,
    pub youngs: f64,
    pub nu: f64,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct BoundarySpec {
    /// Physical surface groups (names or numbers).
    pub tags: Spanned<Vec<TagSpec>>,
    pub condition: Condition,
    /// For Dirichlet conditions: which components (default all three).
    pub components: Option<Vec<Component>>,
}

impl BoundarySpec {
    /// The prescribed components as indices 0–2 (all three by default).
    pub fn component_indices(&self) -> Vec<usize> {
        match &self.components {
            Some(list) => list.iter().map(|c| *c as usize).collect(),
            None => vec![
                Component::X as usize,
                Component::Y as usize,
                Component::Z as usize,
            ],
        }
    }
}

#[derive(Debug, Deserialize, Clone, Copy, PartialEq, Eq, Default)]
#[serde(rename_all = "lowercase")]
pub enum LinearSolverSpec {
    #[default]
    Cholesky,
    Cg,
}

/// How the element energy treats the volume change (see the solver's
/// `nodal_volume` module).
#[derive(Debug, Deserialize, Clone, Copy, PartialEq, Eq, Default)]
#[serde(rename_all = "kebab-case")]
pub enum FormulationSpec {
    /// One-point P1, solved by the linear-static driver.
    #[default]
    Standard,
    /// Volume change averaged over node patches (locking-free for
    /// ν → 0.5), solved by the Newton driver.
    NodalVolume,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SolverSpec {
    #[serde(default)]
    pub linear: LinearSolverSpec,
    #[serde(default)]
    pub formulation: FormulationSpec,
    /// Equal load steps of a Newton solve (finite strain).
    #[serde(default = "default_load_steps")]
    pub load_steps: usize,
    /// Relative residual for conjugate gradients.
    #[serde(default = "default_cg_tolerance")]
    pub cg_tolerance: f64,
    /// Quadrature degree of body forces and tractions.
    #[serde(default = "default_load_degree")]
    pub load_quadrature: usize,
    /// Quadrature degree of error norms and exact scalars.
    #[serde(default = "default_error_degree")]
    pub error_quadrature: usize,
}

impl Default for SolverSpec {
    fn default() -> Self {
        Self {
            linear: LinearSolverSpec::Cholesky,
            formulation: FormulationSpec::Standard,
            load_steps: default_load_steps(),
            cg_tolerance: default_cg_tolerance(),
            load_quadrature: default_load_degree(),
            error_quadrature: default_error_degree(),
        }
    }
}

fn default_load_steps() -> usize {
    1
}
fn default_cg_tolerance() -> f64 {
    1e-10
}
fn default_load_degree() -> usize {
    5
}
fn default_error_degree() -> usize {
    7
}

#[derive(Debug, Deserialize, Default)]
#[serde(deny_unknown_fields)]
pub struct OutputSpec {
    /// Write the finest level's solution and error as VTU (default true).
    pub vtu: Option<bool>,
}

/// A reference value: a number, or `"exact"` for quantities the case can
/// compute exactly (from the manufactured field).
#[derive(Debug, Deserialize, Clone, PartialEq)]
#[serde(untagged)]
pub enum ReferenceSpec {
    Value(f64),
    Named(String),
}

#[derive(Debug, Deserialize, Clone, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct ExpectSpec {
    /// e.g. `order.L2`, `gci.strain_energy.phi_ext`.
    pub quantity: String,
    pub reference: ReferenceSpec,
    /// Where the reference comes from (a theorem, a formula, a citation).
    pub source: String,
    #[serde(default)]
    pub abs_tolerance: f64,
    #[serde(default)]
    pub rel_tolerance: f64,
    /// Why the tolerance is what it is.
    pub why: String,
    /// The verdict is expected to fail, for this reason (a documented
    /// shortcoming); the case then passes only while it does fail.
    pub known_failure: Option<String>,
}

/// A case, loaded and checked: SI values, parsed tags, resolved paths.
#[derive(Debug)]
pub struct Case {
    pub path: PathBuf,
    pub source: String,
    pub file: CaseFile,
    pub levels: Vec<LevelSpec>,
    /// Young's modulus [Pa] and Poisson's ratio, for solid-mechanics kinds.
    pub material: Option<(f64, f64)>,
    /// Internal pressure [Pa], for `lame-cylinder` cases.
    pub pressure: Option<f64>,
    /// Materials by region, in the order written (a later region wins
    /// where two name the same tag).
    pub regions: Vec<Region>,
    /// The dynamics of a `vibrating-bar` case, in SI.
    pub vibrating_bar: Option<BarSettings>,
    /// The external outputs folder and script, resolved against the case file.
    pub external: Option<External>,
}

/// A resolved [`ExternalSpec`].
#[derive(Debug, Clone)]
pub struct External {
    pub code: ExternalCode,
    pub outputs: PathBuf,
    pub script: PathBuf,
}

/// How to build one mesh level.
#[derive(Debug, Clone, PartialEq)]
pub enum LevelSpec {
    Box {
        origin: [f64; 3],
        size: [f64; 3],
        divisions: Divisions,
        refinements: usize,
    },
    Tube {
        inner_radius: f64,
        outer_radius: f64,
        length: f64,
        /// Interfaces splitting the wall into volume tags `layer1`, `layer2`, …
        layer_radii: Vec<f64>,
        divisions: Divisions,
        refinements: usize,
    },
    File {
        path: PathBuf,
        refinements: usize,
    },
}

impl LevelSpec {
    pub fn label(&self) -> String {
        let (base, r) = match self {
            LevelSpec::Box {
                divisions,
                refinements,
                ..
            }
            | LevelSpec::Tube {
                divisions,
                refinements,
                ..
            } => (divisions.label(), *refinements),
            LevelSpec::File { path, refinements } => (
                path.file_name().map_or_else(
                    || path.display().to_string(),
                    |n| n.to_string_lossy().into_owned(),
                ),
                *refinements,
            ),
        };
        if r == 0 {
            base
        } else {
            format!("{base} refined {r}x")
        }
    }
}

/// Reads and checks a case file; `tier` selects which levels run.
pub fn load(path: &Path, tier: Tier) -> Result<Case, CaseError> {
    let source = std::fs::read_to_string(path)
        .map_err(|e| CaseError::new(path, "", None, format!("cannot read the case file: {e}")))?;
    parse(path, source, tier)
}

/// Checks a case given as text (`path` names it in messages and anchors
/// relative mesh paths).
pub fn parse(path: &Path, source: String, tier: Tier) -> Result<Case, CaseError> {
    let file: CaseFile = toml::from_str(&source)
        .map_err(|e| CaseError::new(path, &source, e.span(), e.message().trim().to_string()))?;
    let at = |span: Range<usize>, field: &str, msg: String| {
        CaseError::new(path, &source, Some(span), format!("{field}: {msg}"))
    };
    let unit = |s: &Spanned<String>, field: &str, dim: Dimension| -> Result<f64, CaseError> {
        parse_quantity(s.get_ref(), dim).map_err(|e: UnitError| at(s.span(), field, e.to_string()))
    };
    let missing = |table: &str| {
        CaseError::new(
            path,
            &source,
            None,
            format!(
                "{table}: a {} case needs a [{table}] table",
                file.kind.as_str()
            ),
        )
    };
    let (levels, material) = match file.kind {
        // These kinds mesh their own block; their tables are checked by
        // the kind (and again when it runs).
        CaseKind::UniaxialStretch => {
            crate::verification::uniaxial::setup(path, &source, &file)?;
            (Vec::new(), None)
        }
        CaseKind::RigidRotation => {
            crate::verification::rigid_rotation::setup(path, &source, &file)?;
            (Vec::new(), None)
        }
        CaseKind::HertzContact => {
            crate::verification::contact::hertz::setup(path, &source, &file)?;
            (Vec::new(), None)
        }
        CaseKind::SlidingBlock => {
            crate::verification::contact::sliding::setup(path, &source, &file)?;
            (Vec::new(), None)
        }
        CaseKind::ContactPatch => {
            crate::verification::contact::patch::setup(path, &source, &file)?;
            (Vec::new(), None)
        }
        CaseKind::SphereContactRing => {
            crate::verification::contact::sphere_ring::setup(path, &source, &file)?;
            (Vec::new(), None)
        }
        CaseKind::CylinderExpansion => {
            crate::verification::contact::expansion::setup(path, &source, &file)?;
            (Vec::new(), None)
        }
        CaseKind::SphPoiseuille | CaseKind::SphCouette => {
            crate::verification::sph::channel::setup(path, &source, &file)?;
            (Vec::new(), None)
        }
        CaseKind::SphDamBreak => {
            crate::verification::sph::dam_break::setup(path, &source, &file)?;
            (Vec::new(), None)
        }
        CaseKind::SphTaylorGreen => {
            crate::verification::sph::taylor_green::setup(path, &source, &file)?;
            (Vec::new(), None)
        }
        CaseKind::SphHydrostatic => {
            crate::verification::sph::hydrostatic::setup(path, &source, &file)?;
            (Vec::new(), None)
        }
        CaseKind::PbdChain => {
            crate::verification::pbd::chain::setup(path, &source, &file)?;
            (Vec::new(), None)
        }
        CaseKind::PbdDeployment | CaseKind::PbdBatch => {
            crate::verification::pbd::scene(path, &source, &file)?;
            (Vec::new(), None)
        }
        CaseKind::ClinicalComparison => {
            let c = file
                .comparison
                .as_ref()
                .ok_or_else(|| missing("comparison"))?;
            let published = c.source.is_some()
                && c.datasets.is_some()
                && c.simulated.is_some()
                && c.comparator.is_some();
            let cohorts = c.simulated_cohort.is_some()
                && c.comparator_cohort.is_some()
                && c.quantities.is_some();
            let any_published = c.source.is_some()
                || c.datasets.is_some()
                || c.simulated.is_some()
                || c.comparator.is_some();
            let any_cohort = c.simulated_cohort.is_some()
                || c.comparator_cohort.is_some()
                || c.quantities.is_some();
            let one_kind = (published && !any_cohort) || (cohorts && !any_published);
            if !one_kind {
                return Err(CaseError::new(
                    path,
                    &source,
                    None,
                    "comparison: give either `source`, `datasets`, `simulated` and `comparator` (published summaries) or `simulated_cohort`, `comparator_cohort` and `quantities` (per-patient CSV cohorts)",
                ));
            }
            (Vec::new(), None)
        }
        CaseKind::LinearElasticMms
        | CaseKind::LameCylinder
        | CaseKind::HyperelasticMms
        | CaseKind::VibratingBar => {
            let mesh = file.mesh.as_ref().ok_or_else(|| missing("mesh"))?;
            let material = file.material.as_ref().ok_or_else(|| missing("material"))?;
            match file.kind {
                CaseKind::LinearElasticMms | CaseKind::HyperelasticMms
                    if file.manufactured.is_none() =>
                {
                    return Err(missing("manufactured"));
                }
                CaseKind::HyperelasticMms if material.model == MaterialModel::LinearElastic => {
                    return Err(CaseError::new(
                        path,
                        &source,
                        None,
                        "material.model: a hyperelastic-mms case needs a finite-strain law (\"neo-hookean\"); use kind = \"linear-elastic-mms\" for linear elasticity",
                    ));
                }
                CaseKind::LinearElasticMms | CaseKind::LameCylinder
                    if material.model != MaterialModel::LinearElastic =>
                {
                    return Err(CaseError::new(
                        path,
                        &source,
                        None,
                        format!(
                            "material.model: a {} case is linear-elastic; a finite-strain law needs kind = \"hyperelastic-mms\"",
                            file.kind.as_str()
                        ),
                    ));
                }
                CaseKind::LameCylinder if file.lame.is_none() => return Err(missing("lame")),
                CaseKind::VibratingBar if file.vibrating_bar.is_none() => {
                    return Err(missing("vibrating_bar"));
                }
                CaseKind::VibratingBar if material.model != MaterialModel::LinearElastic => {
                    return Err(CaseError::new(
                        path,
                        &source,
                        None,
                        "material.model: a vibrating-bar case is held to the modal solution of a linear system; use \"linear-elastic\"",
                    ));
                }
                CaseKind::VibratingBar
                    if mesh.generator.as_ref().map(|g| *g.get_ref()) != Some(Generator::Box) =>
                {
                    return Err(CaseError::new(
                        path,
                        &source,
                        None,
                        "mesh: a vibrating-bar case meshes its bar with generator = \"box\" (size = [L, width, height])",
                    ));
                }
                CaseKind::VibratingBar if !file.boundary.is_empty() => {
                    return Err(CaseError::new(
                        path,
                        &source,
                        None,
                        "boundary: a vibrating-bar case fixes its own conditions (all components at x = x0, u_y = u_z = 0 elsewhere); remove the [[boundary]] tables",
                    ));
                }
                CaseKind::LameCylinder if !file.boundary.is_empty() => {
                    return Err(CaseError::new(
                        path,
                        &source,
                        None,
                        "boundary: a lame-cylinder case fixes its own conditions (pressure on `inner`, u_z = 0 on `bottom` and `top`, symmetry lines u_x = 0 at x = 0 and u_y = 0 at y = 0); remove the [[boundary]] tables",
                    ));
                }
                _ => {}
            }
            let base = path.parent().unwrap_or(Path::new("."));
            let refinements = mesh.uniform_refinements;
            let levels = match (&mesh.generator, &mesh.files) {
                (Some(_), Some(files)) => {
                    return Err(at(
                        files.span(),
                        "mesh.files",
                        "give either `generator` or `files`, not both".into(),
                    ));
                }
                (None, Some(files)) => {
                    let mut list: Vec<&String> = files.get_ref().iter().collect();
                    if tier == Tier::Nightly {
                        list.extend(&mesh.nightly_files);
                    }
                    if list.is_empty() {
                        return Err(at(
                            files.span(),
                            "mesh.files",
                            "expected at least one Gmsh file".into(),
                        ));
                    }
                    list.into_iter()
                        .map(|f| LevelSpec::File {
                            path: base.join(f),
                            refinements,
                        })
                        .collect()
                }
                (Some(generator), None) => {
                    let divisions = mesh.divisions.as_ref().ok_or_else(|| {
                        at(
                            generator.span(),
                            "mesh",
                            "a generated mesh needs `divisions`, e.g. divisions = [4, 8, 16]"
                                .into(),
                        )
                    })?;
                    let mut list = divisions.get_ref().clone();
                    if tier == Tier::Nightly {
                        list.extend(&mesh.nightly_divisions);
                    }
                    if list.is_empty() || list.iter().any(|d| d.per_axis().contains(&0)) {
                        return Err(at(
                            divisions.span(),
                            "mesh.divisions",
                            "expected one or more levels of positive divisions".into(),
                        ));
                    }
                    let missing = |field: &str| {
                        at(
                            generator.span(),
                            "mesh",
                            format!("a {:?} mesh needs `{field}`", generator.get_ref()),
                        )
                    };
                    match generator.get_ref() {
                        Generator::Box => {
                            let size = mesh.size.as_ref().ok_or_else(|| missing("size"))?;
                            let lengths =
                                |v: &[Spanned<String>; 3],
                                 field: &str|
                                 -> Result<[f64; 3], CaseError> {
                                    let mut out = [0.0; 3];
                                    for (o, s) in out.iter_mut().zip(v) {
                                        *o = unit(s, field, Dimension::LENGTH)?;
                                    }
                                    Ok(out)
                                };
                            let size = lengths(size, "mesh.size")?;
                            let origin = match &mesh.origin {
                                Some(o) => lengths(o, "mesh.origin")?,
                                None => [0.0; 3],
                            };
                            list.into_iter()
                                .map(|divisions| LevelSpec::Box {
                                    origin,
                                    size,
                                    divisions,
                                    refinements,
                                })
                                .collect()
                        }
                        Generator::Tube => {
                            let get = |v: &Option<Spanned<String>>,
                                       name: &str|
                             -> Result<f64, CaseError> {
                                unit(
                                    v.as_ref().ok_or_else(|| missing(name))?,
                                    &format!("mesh.{name}"),
                                    Dimension::LENGTH,
                                )
                            };
                            let (a, b, l) = (
                                get(&mesh.inner_radius, "inner_radius")?,
                                get(&mesh.outer_radius, "outer_radius")?,
                                get(&mesh.length, "length")?,
                            );
                            if !(0.0 < a && a < b && l > 0.0) {
                                return Err(missing(
                                    "0 < inner_radius < outer_radius and length > 0",
                                ));
                            }
                            let mut layer_radii = Vec::new();
                            for (k, radius) in mesh.layer_radii.iter().enumerate() {
                                let c = unit(
                                    radius,
                                    &format!("mesh.layer_radii[{k}]"),
                                    Dimension::LENGTH,
                                )?;
                                let previous = layer_radii.last().copied().unwrap_or(a);
                                if !(c > previous && c < b) {
                                    return Err(at(
                                        radius.span(),
                                        "mesh.layer_radii",
                                        format!(
                                            "{c:e} m: expected increasing radii strictly between inner_radius and outer_radius"
                                        ),
                                    ));
                                }
                                layer_radii.push(c);
                            }
                            list.into_iter()
                                .map(|divisions| LevelSpec::Tube {
                                    inner_radius: a,
                                    outer_radius: b,
                                    length: l,
                                    layer_radii: layer_radii.clone(),
                                    divisions,
                                    refinements,
                                })
                                .collect()
                        }
                    }
                }
                (None, None) => {
                    return Err(CaseError::new(
                        path,
                        &source,
                        None,
                        "mesh: expected `generator` (box or tube) or `files`",
                    ));
                }
            };
            if matches!(
                material.model,
                MaterialModel::MooneyRivlin
                    | MaterialModel::Ogden
                    | MaterialModel::J2
                    | MaterialModel::Corotational
            ) {
                return Err(CaseError::new(
                    path,
                    &source,
                    None,
                    format!(
                        "material.model: a {} case does not take a {} law (Mooney–Rivlin, Ogden, J2 and co-rotational laws are for uniaxial-stretch and rigid-rotation cases)",
                        file.kind.as_str(),
                        crate::material_law::model_name(material.model)
                    ),
                ));
            }
            crate::material_law::check_fields(path, &source, material)?;
            let (Some(youngs_modulus), Some(poissons_ratio)) =
                (&material.youngs_modulus, &material.poissons_ratio)
            else {
                return Err(CaseError::new(
                    path,
                    &source,
                    None,
                    format!(
                        "material: a {} case needs youngs_modulus and poissons_ratio",
                        file.kind.as_str()
                    ),
                ));
            };
            let youngs = unit(
                youngs_modulus,
                "material.youngs_modulus",
                Dimension::PRESSURE,
            )?;
            let nu = *poissons_ratio.get_ref();
            tavi_solver::fem::linear_elastic::LinearElastic::from_young_poisson(youngs, nu)
                .map_err(|e| {
                    let span = match e {
                        tavi_solver::fem::linear_elastic::MaterialError::PoissonsRatio(_) => {
                            poissons_ratio.span()
                        }
                        _ => youngs_modulus.span(),
                    };
                    at(span, "material", e.to_string())
                })?;
            (levels, Some((youngs, nu)))
        }
    };
    if file.expect.is_empty() {
        return Err(CaseError::new(
            path,
            &source,
            None,
            "expect: a case needs at least one [[expect]]: without a verdict it proves nothing",
        ));
    }
    let solver = &file.solver;
    let max = tavi_solver::fem::quadrature::MAX_DEGREE;
    for (field, degree) in [
        ("solver.load_quadrature", solver.load_quadrature),
        ("solver.error_quadrature", solver.error_quadrature),
    ] {
        if degree > max {
            return Err(CaseError::new(
                path,
                &source,
                None,
                format!("{field}: degree {degree} is above the highest rule offered, {max}"),
            ));
        }
    }
    if !(solver.cg_tolerance > 0.0 && solver.cg_tolerance < 1.0) {
        return Err(CaseError::new(
            path,
            &source,
            None,
            format!(
                "solver.cg_tolerance: expected a relative residual in (0, 1), found {}",
                solver.cg_tolerance
            ),
        ));
    }
    for b in &file.boundary {
        if b.condition == Condition::Traction && b.components.is_some() {
            return Err(at(
                b.tags.span(),
                "boundary.components",
                "components apply to Dirichlet conditions only; a traction acts on all three"
                    .into(),
            ));
        }
    }
    if let Some(c) = &file.comparison {
        if c.noise_floor_draws == 0 {
            return Err(CaseError::new(
                path,
                &source,
                None,
                "comparison.noise_floor_draws: expected at least 1",
            ));
        }
        if !(0.5..1.0).contains(&c.mavm_confidence) {
            return Err(CaseError::new(
                path,
                &source,
                None,
                format!(
                    "comparison.mavm_confidence: expected a confidence in [0.5, 1), found {}",
                    c.mavm_confidence
                ),
            ));
        }
    }
    for expect in &file.expect {
        let e = expect.get_ref();
        // NaN fails every comparison, so `< 0.0 || !finite` rejects it too.
        if e.abs_tolerance < 0.0
            || !e.abs_tolerance.is_finite()
            || e.rel_tolerance < 0.0
            || !e.rel_tolerance.is_finite()
            || (e.abs_tolerance == 0.0 && e.rel_tolerance == 0.0)
        {
            return Err(at(
                expect.span(),
                "expect",
                format!(
                    "{}: give abs_tolerance or rel_tolerance (finite, non-negative, not both zero)",
                    e.quantity
                ),
            ));
        }
        if let ReferenceSpec::Named(n) = &e.reference
            && n != "exact"
        {
            return Err(at(
                expect.span(),
                "expect.reference",
                format!("expected a number or \"exact\", found {n:?}"),
            ));
        }
    }
    let pressure = match &file.lame {
        Some(lame) => {
            let p = unit(&lame.pressure, "lame.pressure", Dimension::PRESSURE)?;
            if p.is_nan() || p <= 0.0 {
                return Err(at(
                    lame.pressure.span(),
                    "lame.pressure",
                    format!("expected a positive internal pressure, found {p} Pa"),
                ));
            }
            Some(p)
        }
        None => None,
    };
    let vibrating_bar = match &file.vibrating_bar {
        Some(spec) => Some(bar_settings(spec, &at)?),
        None => None,
    };
    if !file.region.is_empty()
        && !matches!(
            file.kind,
            CaseKind::LinearElasticMms | CaseKind::LameCylinder
        )
    {
        return Err(CaseError::new(
            path,
            &source,
            Some(file.region[0].tags.span()),
            format!(
                "region: materials by region apply to the linear-elastic study kinds (linear-elastic-mms, lame-cylinder), not to {}",
                file.kind.as_str()
            ),
        ));
    }
    let mut regions = Vec::with_capacity(file.region.len());
    for spec in &file.region {
        let youngs = unit(
            &spec.youngs_modulus,
            "region.youngs_modulus",
            Dimension::PRESSURE,
        )?;
        let nu = *spec.poissons_ratio.get_ref();
        tavi_solver::fem::linear_elastic::LinearElastic::from_young_poisson(youngs, nu).map_err(
            |e| {
                let span = match e {
                    tavi_solver::fem::linear_elastic::MaterialError::PoissonsRatio(_) => {
                        spec.poissons_ratio.span()
                    }
                    _ => spec.youngs_modulus.span(),
                };
                at(span, "region", e.to_string())
            },
        )?;
        regions.push(Region {
            tags: spec.tags.get_ref().clone(),
            span: spec.tags.span(),
            youngs,
            nu,
        });
    }
    let base = path.parent().unwrap_or(Path::new("."));
    let external = file.external.as_ref().map(|e| External {
        code: e.code,
        outputs: base.join(e.outputs.get_ref()),
        script: base.join(e.script.get_ref()),
    });
    Ok(Case {
        path: path.to_path_buf(),
        source,
        file,
        levels,
        material,
        pressure,
        regions,
        vibrating_bar,
        external,
    })
}

/// Test support: `text` parsed as the quick-tier case `cases/t.toml`.
#[cfg(test)]
pub(crate) fn parse_test_case(text: &str) -> Result<Case, CaseError> {
    parse(Path::new("cases/t.toml"), text.to_string(), Tier::Quick)
}

/// Test support: the load error of `text` with its first `from` replaced by
/// `to` (which must occur, so a stale test cannot pass on the original).
#[cfg(test)]
pub(crate) fn error_after_edit(text: &str, from: &str, to: &str) -> CaseError {
    let edited = text.replacen(from, to, 1);
    assert_ne!(edited, text, "replacement {from:?} not found");
    parse_test_case(&edited).expect_err("the edited case must not load")
}

impl Case {
    /// An error located at `span` of this case's file.
    pub fn error_at(&self, span: Range<usize>, message: impl Into<String>) -> CaseError {
        CaseError::new(&self.path, &self.source, Some(span), message)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const GOOD: &str = r#"
name = "t"
description = "d"
kind = "linear-elastic-mms"
[mesh]
generator = "box"
size = ["1 m", "2 m", "50 cm"]
divisions = [2, [2, 3, 4]]
nightly_divisions = [8]
[material]
model = "linear-elastic"
youngs_modulus = "1 MPa"
poissons_ratio = 0.3
[manufactured]
ux = "x"
uy = "0"
uz = "0"
[[boundary]]
tags = ["x0", 3]
condition = "dirichlet"
[[expect]]
quantity = "order.L2"
reference = 2.0
source = "theory"
abs_tolerance = 0.1
why = "because"
"#;

    fn parse_str(s: &str, tier: Tier) -> Result<Case, CaseError> {
        parse(Path::new("cases/t.toml"), s.to_string(), tier)
    }

    #[test]
    fn a_good_case_loads_in_si() {
        let case = parse_str(GOOD, Tier::Quick).unwrap();
        assert_eq!(case.levels.len(), 2);
        assert_eq!(
            case.levels[1],
            LevelSpec::Box {
                origin: [0.0; 3],
                size: [1.0, 2.0, 0.5],
                divisions: Divisions::PerAxis([2, 3, 4]),
                refinements: 0
            }
        );
        assert_eq!(case.material, Some((1e6, 0.3)));
        assert_eq!(parse_str(GOOD, Tier::Nightly).unwrap().levels.len(), 3);
        assert_eq!(
            case.file.boundary[0].tags.get_ref(),
            &vec![TagSpec::Name("x0".into()), TagSpec::Number(3)]
        );
    }

    fn error_of(from: &str, to: &str) -> CaseError {
        error_after_edit(GOOD, from, to)
    }

    #[test]
    fn errors_name_file_line_and_field() {
        let e = error_of("poissons_ratio = 0.3", "poissons_ratio = 0.3\ncolour = 1");
        assert_eq!(e.location.map(|l| l.0), Some(14), "{e}");
        assert!(e.to_string().starts_with("cases/t.toml:14:1: "), "{e}");
        assert!(e.message.contains("unknown field `colour`"), "{e}");

        let e = error_of("youngs_modulus = \"1 MPa\"", "youngs_modulus = \"1 mm\"");
        assert_eq!(e.location.map(|l| l.0), Some(12), "{e}");
        assert!(
            e.message.contains("material.youngs_modulus") && e.message.contains("a length"),
            "{e}"
        );

        let e = error_of("description = \"d\"\n", "");
        assert!(e.message.contains("missing field `description`"), "{e}");

        let e = error_of("why = \"because\"\n", "");
        assert!(e.message.contains("missing field `why`"), "{e}");

        let e = error_of("abs_tolerance = 0.1", "abs_tolerance = 0.0");
        assert!(e.message.contains("abs_tolerance or rel_tolerance"), "{e}");

        let e = error_of("kind = \"linear-elastic-mms\"", "kind = \"mms\"");
        assert_eq!(e.location.map(|l| l.0), Some(4), "{e}");
        assert!(e.message.contains("linear-elastic-mms"), "{e}");

        let e = error_of("poissons_ratio = 0.3", "poissons_ratio = 0.5");
        assert!(e.message.contains("Poisson"), "{e}");
        assert_eq!(
            e.location.map(|l| l.0),
            Some(13),
            "points at poissons_ratio: {e}"
        );

        let no_expect = GOOD.split("[[expect]]").next().unwrap().to_string();
        let e = parse_str(&no_expect, Tier::Quick).unwrap_err();
        assert!(e.message.contains("at least one [[expect]]"), "{e}");

        let e = error_of(
            "condition = \"dirichlet\"",
            "condition = \"dirichlet\"\n[solver]\nerror_quadrature = 20",
        );
        assert!(
            e.message.contains("solver.error_quadrature") && e.message.contains("13"),
            "{e}"
        );

        let e = error_of(
            "condition = \"dirichlet\"",
            "condition = \"traction\"\ncomponents = [\"x\"]",
        );
        assert!(e.message.contains("Dirichlet conditions only"), "{e}");

        let e = error_of("abs_tolerance = 0.1", "abs_tolerance = inf");
        assert!(e.message.contains("finite"), "{e}");
    }
}
