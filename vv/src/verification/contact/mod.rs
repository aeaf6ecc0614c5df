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

pub(crate) use crate::verification::fields::{measured, own_table, record_order};

use crate::case::{Case, CaseError, CaseFile};
use crate::results::{Artifact, NewtonEffort};
use crate::units::Dimension;
use std::path::Path;
use tavi_solver::contact::ContactPoint;
use tavi_solver::fem::linear_elastic::LinearElastic;
use tavi_solver::fem::material::Material;
use tavi_solver::fem::statics::StaticSolution;
use tavi_solver::mesh::TetMesh;
use tavi_solver::mesh::vtu::{VtuField, write_vtu};

/// ε_N, ε_T [Pa/m].
pub const PENALTY: Dimension = Dimension([1, -2, -2]);
/// A spring's stiffness [N/m].
pub const STIFFNESS: Dimension = Dimension([1, 0, -2]);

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
