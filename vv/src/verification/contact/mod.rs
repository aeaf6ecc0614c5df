//! Case kinds that verify contact (`tavi_solver::contact`) against closed
//! forms: Hertz's sphere on a flat, the contact patch test, a rigid
//! cylinder expanding a tube (Lamé), a block that sticks and then slides
//! (Coulomb), and the deployment paper's sphere model on a stent-like
//! ring. What they share: reading their tables, the Newton effort, and
//! the contact fields they write for ParaView.

pub mod expansion;
pub mod hertz;
pub mod patch;
pub mod sliding;
pub mod sphere_ring;

use crate::case::{Case, CaseError, CaseFile};
use crate::compare::Measured;
use crate::results::NewtonEffort;
use crate::results::{Artifact, OrderFit};
use crate::units::{Dimension, parse_quantity};
use std::collections::BTreeMap;
use std::path::Path;
use tavi_solver::contact::ContactPoint;
use tavi_solver::fem::linear_elastic::LinearElastic;
use tavi_solver::fem::material::Material;
use tavi_solver::fem::statics::StaticSolution;
use tavi_solver::mesh::TetMesh;
use tavi_solver::mesh::vtu::{VtuField, write_vtu};
use toml::Spanned;

/// ε_N, ε_T [Pa/m].
pub const PENALTY: Dimension = Dimension([1, -2, -2]);
/// A spring's stiffness [N/m].
pub const STIFFNESS: Dimension = Dimension([1, 0, -2]);

pub(crate) fn measured(
    value: f64,
    unit: &str,
    exact: Option<(f64, String)>,
    reference_kind: &'static str,
) -> Measured {
    Measured {
        value,
        unit: unit.into(),
        exact,
        reference_kind,
    }
}

/// Reads the fields of one table of a case file, naming the file, the
/// field and its place in errors.
pub(crate) struct Fields<'a> {
    pub path: &'a Path,
    pub source: &'a str,
    pub table: &'static str,
}

impl Fields<'_> {
    pub fn error<T>(
        &self,
        span: Option<std::ops::Range<usize>>,
        field: &str,
        message: String,
    ) -> Result<T, CaseError> {
        Err(CaseError::new(
            self.path,
            self.source,
            span,
            format!("{}.{field}: {message}", self.table),
        ))
    }

    /// A positive, finite quantity of dimension `dimension`.
    pub fn positive(
        &self,
        s: &Spanned<String>,
        field: &str,
        dimension: Dimension,
    ) -> Result<f64, CaseError> {
        let value = match parse_quantity(s.get_ref(), dimension) {
            Ok(v) => v,
            Err(e) => return self.error(Some(s.span()), field, e.to_string()),
        };
        if !(value > 0.0 && value.is_finite()) {
            return self.error(
                Some(s.span()),
                field,
                format!(
                    "expected a positive quantity ({}), found {:?}",
                    dimension.describe(),
                    s.get_ref()
                ),
            );
        }
        Ok(value)
    }

    /// A tube's inner and outer radii and length, a < b.
    pub fn tube(
        &self,
        inner: &Spanned<String>,
        outer: &Spanned<String>,
        length: &Spanned<String>,
    ) -> Result<(f64, f64, f64), CaseError> {
        let a = self.positive(inner, "inner_radius", Dimension::LENGTH)?;
        let b = self.positive(outer, "outer_radius", Dimension::LENGTH)?;
        if b <= a {
            return self.error(
                Some(outer.span()),
                "outer_radius",
                "expected an outer radius above the inner one".into(),
            );
        }
        Ok((a, b, self.positive(length, "length", Dimension::LENGTH)?))
    }

    /// Each entry of a list of positive quantities.
    pub fn positive_list(
        &self,
        s: &Spanned<Vec<String>>,
        field: &str,
        dimension: Dimension,
    ) -> Result<Vec<f64>, CaseError> {
        s.get_ref()
            .iter()
            .map(|text| {
                let spanned = Spanned::new(s.span(), text.clone());
                self.positive(&spanned, field, dimension)
            })
            .collect()
    }

    /// A number in `[low, high]`.
    pub fn number_in(
        &self,
        s: &Spanned<f64>,
        field: &str,
        low: f64,
        high: f64,
    ) -> Result<f64, CaseError> {
        let v = *s.get_ref();
        if !(v.is_finite() && (low..=high).contains(&v)) {
            return self.error(
                Some(s.span()),
                field,
                format!("expected a number in [{low}, {high}], found {v}"),
            );
        }
        Ok(v)
    }

    /// A count in `[low, high]`.
    pub fn count_in(
        &self,
        s: &Spanned<usize>,
        field: &str,
        low: usize,
        high: usize,
    ) -> Result<usize, CaseError> {
        let v = *s.get_ref();
        if !(low..=high).contains(&v) {
            return self.error(
                Some(s.span()),
                field,
                format!("expected a whole number from {low} to {high}, found {v}"),
            );
        }
        Ok(v)
    }
}

/// The kind's own table of a case file (any table another kind owns is
/// refused), with a reader for its fields; `fields` lists them for the
/// error when the table is missing.
pub(crate) fn own_table<'a, T>(
    path: &'a Path,
    source: &'a str,
    file: &CaseFile,
    table: &'static str,
    spec: Option<&'a T>,
    fields: &str,
) -> Result<(&'a T, Fields<'a>), CaseError> {
    crate::verification::uniaxial::reject_foreign_tables(path, source, file, table)?;
    let spec = spec.ok_or_else(|| {
        CaseError::new(
            path,
            source,
            None,
            format!(
                "{table}: a {} case needs a [{table}] table ({fields})",
                file.kind.as_str()
            ),
        )
    })?;
    Ok((
        spec,
        Fields {
            path,
            source,
            table,
        },
    ))
}

/// The `[material]` of a contact case: linear elasticity, as the closed
/// forms assume (small strain).
pub(crate) fn elastic(
    path: &Path,
    source: &str,
    file: &CaseFile,
) -> Result<LinearElastic, CaseError> {
    match crate::verification::uniaxial::material(path, source, file)? {
        Material::LinearElastic(e) => Ok(e),
        other => Err(CaseError::new(
            path,
            source,
            None,
            format!(
                "material.model: a {} case compares with a closed form of linear elasticity; use model = \"linear-elastic\", not {}",
                file.kind.as_str(),
                other.describe()
            ),
        )),
    }
}

/// The order fit of the relative errors `e` of `name` over the levels
/// `h`, recorded as `<name>.rel_error.finest` and `order.<name>`.
pub(crate) fn record_order(
    m: &mut BTreeMap<String, Measured>,
    name: &str,
    expected: f64,
    h: &[f64],
    e: &[f64],
) -> Result<OrderFit, String> {
    let fit = crate::verification::convergence::order_fit(name, expected, h, e)?;
    m.insert(
        format!("{name}.rel_error.finest"),
        measured(*e.last().expect("levels"), "1", None, "analytic"),
    );
    m.insert(
        format!("order.{name}"),
        measured(fit.least_squares, "1", None, "theory"),
    );
    Ok(fit)
}

/// Newton's effort over a path.
pub(crate) fn newton_effort(solution: &StaticSolution) -> NewtonEffort {
    NewtonEffort {
        load_steps: solution.steps.len(),
        iterations: solution.newton_iterations(),
        max_step_iterations: solution
            .steps
            .iter()
            .map(|s| s.record.iterations)
            .max()
            .unwrap_or(0),
        first_step_residuals: solution
            .steps
            .first()
            .map(|s| s.record.residuals.clone())
            .unwrap_or_default(),
    }
}

/// The contact VTU of a case's state, `fields/<case>-<suffix>.vtu` under
/// the run folder, as the report's artifact; none when the case turns VTU
/// output off.
pub(crate) fn contact_artifact(
    case: &Case,
    out_dir: &Path,
    suffix: &str,
    (mesh, u, points): (&TetMesh, &[f64], &[ContactPoint]),
    description: impl Into<String>,
) -> Result<Vec<Artifact>, String> {
    if !case.file.output.vtu.unwrap_or(true) {
        return Ok(Vec::new());
    }
    let rel = format!(
        "fields/{}-{suffix}.vtu",
        crate::report::file_safe(&case.file.name)
    );
    write_contact_vtu(&out_dir.join(&rel), mesh, u, points)
        .map_err(|e| format!("writing {rel}: {e}"))?;
    Ok(vec![Artifact {
        kind: "vtu".into(),
        path: rel,
        description: description.into(),
    }])
}

/// The displacement and the contact fields at the slave nodes: the force
/// the contact exerts on each (normal plus tangential) [N], the pressure
/// f_N / A [Pa] and the gap [m] (zero where no contact is active).
fn write_contact_vtu(
    path: &Path,
    mesh: &TetMesh,
    u: &[f64],
    points: &[ContactPoint],
) -> std::io::Result<()> {
    let mut force = vec![0.0; 3 * mesh.n_nodes()];
    let mut pressure = vec![0.0; mesh.n_nodes()];
    let mut gap = vec![0.0; mesh.n_nodes()];
    for p in points {
        let f = p.normal * p.normal_force + p.tangential_force;
        for c in 0..3 {
            force[3 * p.node + c] += f[c];
        }
        pressure[p.node] += p.pressure().unwrap_or(0.0);
        gap[p.node] = p.gap;
    }
    if let Some(dir) = path.parent() {
        std::fs::create_dir_all(dir)?;
    }
    write_vtu(
        path,
        mesh,
        &[
            VtuField {
                name: "displacement",
                components: 3,
                values: u,
            },
            VtuField {
                name: "contact_force",
                components: 3,
                values: &force,
            },
            VtuField {
                name: "contact_pressure",
                components: 1,
                values: &pressure,
            },
            VtuField {
                name: "contact_gap",
                components: 1,
                values: &gap,
            },
        ],
        &[],
    )
}
