//! `vv export`: a case's problem as an external code needs it, so that code
//! solves exactly what we solve.
//!
//! Writes, under the output folder, each level's mesh as Gmsh MSH 2.2
//! (`meshes/<level>.msh`, physical names included, coordinates in shortest
//! round-trip form) and `problem.json`: the case kind, material, loads,
//! boundary conditions and quadrature degrees, all in SI, and the list of
//! levels with their mesh files and sizes. The FEniCSx scripts in
//! `reference/fenicsx/` read nothing else.

use crate::case::{Case, CaseKind, Condition, TagSpec};
use crate::report::file_safe;
use crate::verification::elastic_study::build_mesh;
use serde_json::{Value, json};
use std::path::Path;
use tavi_solver::mesh::gmsh::write_msh22;

/// The file name of level `label`'s mesh under `meshes/` (a level read
/// from `tube-0.msh` keeps that name).
pub fn mesh_file(label: &str) -> String {
    let safe = file_safe(label);
    match safe.strip_suffix(".msh") {
        Some(stem) => format!("meshes/{stem}.msh"),
        None => format!("meshes/{safe}.msh"),
    }
}

/// Writes the meshes and `problem.json` of `case` under `out`.
pub fn export(case: &Case, out: &Path) -> Result<(), String> {
    match case.file.kind {
        CaseKind::HertzContact => return crate::verification::contact::hertz::export(case, out),
        CaseKind::SphPoiseuille
        | CaseKind::SphCouette
        | CaseKind::SphDamBreak
        | CaseKind::SphTaylorGreen
        | CaseKind::SphHydrostatic => {
            return crate::verification::sph::lammps::export(case, out);
        }
        CaseKind::PbdChain | CaseKind::PbdDeployment | CaseKind::PbdBatch => {
            return Err(format!(
                "{}: a {} case has no external-code problem to export",
                case.path.display(),
                case.file.kind.as_str()
            ));
        }
        _ => {}
    }
    let mut levels = Vec::new();
    for (index, spec) in case.levels.iter().enumerate() {
        let label = spec.label();
        let mesh = build_mesh(case, index).map_err(|e| e.to_string())?;
        let file = mesh_file(&label);
        let path = out.join(&file);
        std::fs::create_dir_all(path.parent().expect("meshes/ has a parent"))
            .and_then(|()| write_msh22(&mesh, &path))
            .map_err(|e| format!("{}: {e}", path.display()))?;
        levels.push(json!({
            "label": label,
            "mesh": file,
            "nodes": mesh.n_nodes(),
            "cells": mesh.n_tets(),
        }));
    }
    let (youngs, nu) = case.material.ok_or_else(|| {
        format!(
            "{}: only solid-mechanics cases can be exported",
            case.path.display()
        )
    })?;
    let mut problem = json!({
        "case": case.file.name,
        "kind": case.file.kind.as_str(),
        "material": {
            "model": case
                .file
                .material
                .as_ref()
                .map(|m| crate::material_law::model_name(m.model)),
            "youngs_modulus": youngs,
            "poissons_ratio": nu,
        },
        "solver": {
            "linear": match case.file.solver.linear {
                crate::case::LinearSolverSpec::Cholesky => "cholesky",
                crate::case::LinearSolverSpec::Cg => "cg",
            },
            "cg_tolerance": case.file.solver.cg_tolerance,
            "load_quadrature": case.file.solver.load_quadrature,
            "error_quadrature": case.file.solver.error_quadrature,
        },
        "levels": levels,
        "regions": case.regions.iter().map(|r| json!({
            "tags": r.tags.iter().map(|t| match t {
                TagSpec::Number(n) => json!(n),
                TagSpec::Name(s) => json!(s),
            }).collect::<Vec<_>>(),
            "youngs_modulus": r.youngs,
            "poissons_ratio": r.nu,
        })).collect::<Vec<_>>(),
    });
    match case.file.kind {
        CaseKind::LinearElasticMms | CaseKind::HyperelasticMms => {
            let m = case.file.manufactured.as_ref().expect("checked on load");
            problem["manufactured"] = json!({
                "constants": m.constants.as_ref().map(|c| c.get_ref().clone()).unwrap_or_default(),
                "ux": m.ux.get_ref(),
                "uy": m.uy.get_ref(),
                "uz": m.uz.get_ref(),
            });
            problem["boundary"] = Value::Array(
                case.file
                    .boundary
                    .iter()
                    .map(|b| {
                        let tags: Vec<Value> = b
                            .tags
                            .get_ref()
                            .iter()
                            .map(|t| match t {
                                TagSpec::Number(n) => json!(n),
                                TagSpec::Name(s) => json!(s),
                            })
                            .collect();
                        let components = b.component_indices();
                        json!({
                            "tags": tags,
                            "condition": match b.condition {
                                Condition::Dirichlet => "dirichlet",
                                Condition::Traction => "traction",
                            },
                            "components": components,
                        })
                    })
                    .collect(),
            );
        }
        CaseKind::LameCylinder => {
            let lame = crate::verification::lame::problem(case).map_err(|e| e.to_string())?;
            problem["lame"] = json!({
                "pressure": lame.p,
                "inner_radius": lame.a,
                "outer_radius": lame.b,
            });
        }
        CaseKind::VibratingBar => {
            return Err(format!(
                "{}: a vibrating-bar case has no external-code problem to export",
                case.path.display()
            ));
        }
        CaseKind::ClinicalComparison
        | CaseKind::UniaxialStretch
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
        | CaseKind::PbdBatch => {
            unreachable!("has no (E, ν) material: rejected above")
        }
    }
    write_problem(out, &problem)
}

/// Writes `problem.json` under `out` atomically.
pub fn write_problem(out: &Path, problem: &Value) -> Result<(), String> {
    let path = out.join("problem.json");
    let tmp = out.join("problem.json.tmp");
    let text = serde_json::to_string_pretty(problem).expect("JSON values serialise") + "\n";
    std::fs::write(&tmp, text)
        .and_then(|()| std::fs::rename(&tmp, &path))
        .map_err(|e| format!("{}: {e}", path.display()))
}
