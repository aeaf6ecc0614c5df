//! Code verification: manufactured solutions, convergence orders, Richardson
//! extrapolation and GCI, and the case kinds built on them.

pub mod contact;
pub mod convergence;
pub mod elastic_study;
pub mod fields;
pub mod gci;
pub mod lame;
pub mod linear_elastic_mms;
pub mod mms;
pub mod pbd;
pub mod rigid_rotation;
pub mod sph;
pub mod uniaxial;
pub mod vibrating_bar;

use crate::case::{Case, CaseError, CaseKind};
use crate::results::Level;
use tavi_solver::mesh::TetMesh;

/// The labels of a case's levels: those of its `[mesh]`, or of the meshes
/// a kind builds itself (Hertz's graded blocks), as `vv list` shows them
/// and `vv bench` times them.
pub fn level_labels(case: &Case) -> Result<Vec<String>, CaseError> {
    match case.file.kind {
        CaseKind::HertzContact => contact::hertz::level_labels(case),
        CaseKind::SphPoiseuille | CaseKind::SphCouette => {
            let setup = sph::channel::setup(&case.path, &case.source, &case.file)?;
            Ok(setup.resolutions.iter().map(|n| n.to_string()).collect())
        }
        CaseKind::SphDamBreak => {
            let setup = sph::dam_break::setup(&case.path, &case.source, &case.file)?;
            Ok(setup.levels().iter().map(|n| n.to_string()).collect())
        }
        CaseKind::SphTaylorGreen => {
            let setup = sph::taylor_green::setup(&case.path, &case.source, &case.file)?;
            Ok(setup.resolutions.iter().map(|n| n.to_string()).collect())
        }
        _ => Ok(case.levels.iter().map(|l| l.label()).collect()),
    }
}

/// Solves one level of a linear-elastic case on `mesh` (for `vv
/// bench-worker`): the level's record and the nodal displacement.
pub fn solve_case_level(
    case: &Case,
    mesh: &TetMesh,
    label: &str,
) -> Result<(Level, Vec<f64>), CaseError> {
    match case.file.kind {
        CaseKind::LinearElasticMms | CaseKind::HyperelasticMms => {
            let problem = linear_elastic_mms::problem(case)?;
            elastic_study::solve_level(case, &problem, mesh, label)
        }
        CaseKind::LameCylinder => {
            let problem = lame::problem(case)?;
            elastic_study::solve_level(case, &problem, mesh, label)
        }
        CaseKind::ClinicalComparison => Err(CaseError::new(
            &case.path,
            "",
            None,
            "a clinical-comparison case solves no mesh",
        )),
        CaseKind::VibratingBar => Err(CaseError::new(
            &case.path,
            "",
            None,
            "a vibrating-bar case integrates in time; it has no static level to solve",
        )),
        CaseKind::UniaxialStretch
        | CaseKind::RigidRotation
        | CaseKind::HertzContact
        | CaseKind::ContactPatch
        | CaseKind::SlidingBlock
        | CaseKind::SphereContactRing
        | CaseKind::CylinderExpansion
        | CaseKind::SphPoiseuille
        | CaseKind::SphCouette
        | CaseKind::SphDamBreak
        | CaseKind::SphTaylorGreen
        | CaseKind::SphHydrostatic
        | CaseKind::PbdChain
        | CaseKind::PbdDeployment
        | CaseKind::PbdBatch => Err(CaseError::new(
            &case.path,
            "",
            None,
            "a uniaxial-stretch, rigid-rotation, contact, SPH or PBD case builds its own geometry; it has no mesh level to solve",
        )),
    }
}
