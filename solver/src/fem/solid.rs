//! The discrete solid: internal force, strain energy and tangent stiffness
//! of a P1 tetrahedral mesh with one law per region and springs, at a
//! given displacement. The static and dynamic drivers are built on it.
//!
//! Total Lagrangian: every quantity is computed from the reference
//! geometry (cached once) and the displacement (see `finite_strain`).
//! Element work runs in parallel; sums are formed in element order, so
//! the same displacement gives the same numbers on every run.
//!
//! Failures are found here and named: an element whose det F ≤ 0 is
//! inverted (the law is undefined there), a non-finite stress is reported
//! with its element, and both give the element's centroid.

use super::assembly::{CscMatrix, add_block, assemble_with, extend_graph, node_graph};
use super::dofs::DofMap;
use super::finite_strain::{
    ElementVector, deformation_gradient, element_displacements, internal_force, tangent_stiffness,
};
use super::linear_elastic::ElementMatrix;
use super::material::{Material, PointState, Response};
use super::nodal_volume::{NodalVolumes, measure_of, rank_one_block};
use super::p1::P1Tet;
use super::spring::{Spring, SpringEnd};
use crate::contact::{Contact, ContactEvaluation};
use crate::mesh::TetMesh;
use crate::mesh::quality::{self, MeshError};
use nalgebra::{DMatrix, Matrix3, Point3, Vector3};
use rayon::prelude::*;
use std::borrow::Cow;
use thiserror::Error;

/// How the volume change enters the element energy.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum Formulation {
    /// One-point P1: every element carries its own volume change.
    #[default]
    Standard,
    /// Volume change averaged over node patches (see `nodal_volume`), for
    /// nearly incompressible materials.
    NodalVolume,
}

#[derive(Debug, Error, Clone, PartialEq)]
pub enum SolidError {
    #[error("invalid mesh: {0}")]
    Mesh(String),
    #[error("{given} material indices given for {tets} tetrahedra")]
    MaterialCount { given: usize, tets: usize },
    #[error("tetrahedron {element} refers to material {material}, but only {count} are defined")]
    MaterialIndex {
        element: usize,
        material: usize,
        count: usize,
    },
    #[error("spring {spring} refers to node {node}, but the mesh has {nodes} nodes")]
    SpringNode {
        spring: usize,
        node: usize,
        nodes: usize,
    },
    #[error(
        "the nodal-volume formulation needs a law whose energy splits off a bulk part U(θ); material {material} ({description}) has none"
    )]
    NoVolumetricSplit {
        material: usize,
        description: String,
    },
    #[error(
        "tetrahedron {element} is inverted: det F = {det:.3e} at its centroid ({:.4e}, {:.4e}, {:.4e}) m",
        centroid[0], centroid[1], centroid[2]
    )]
    Inverted {
        element: usize,
        det: f64,
        centroid: [f64; 3],
    },
    #[error(
        "the stress is not finite in tetrahedron {element} at its centroid ({:.4e}, {:.4e}, {:.4e}) m",
        centroid[0], centroid[1], centroid[2]
    )]
    NonFinite { element: usize, centroid: [f64; 3] },
}

impl From<MeshError> for SolidError {
    fn from(error: MeshError) -> Self {
        SolidError::Mesh(error.to_string())
    }
}

/// A mesh with its materials and springs, ready for evaluation.
pub struct Solid<'a> {
    pub mesh: &'a TetMesh,
    pub materials: &'a [Material],
    /// Index into `materials` per tetrahedron.
    pub element_material: Cow<'a, [usize]>,
    pub springs: &'a [Spring],
    pub formulation: Formulation,
    /// Contact with other bodies, tools or itself, if any.
    pub contact: Option<&'a Contact>,
    reference: Vec<P1Tet>,
    graph: Vec<Vec<usize>>,
    nodal: Option<NodalVolumes>,
}

/// Everything one evaluation yields.
#[derive(Clone, Debug)]
pub struct Evaluation {
    /// Internal force ∂E/∂u, full dof vector [N].
    pub force: Vec<f64>,
    /// Strain energy E [J] (`None` when a law has no energy).
    pub energy: Option<f64>,
    /// The material state each element would commit.
    pub states: Vec<PointState>,
    /// K_ff and the lifting −K_fp Δu_p, when asked for.
    pub stiffness: Option<(CscMatrix, Vec<f64>)>,
    /// False when slipping friction makes the tangent unsymmetric.
    pub symmetric: bool,
    /// The contact forces and active contacts, when the solid has contact.
    pub contact: Option<ContactEvaluation>,
}

/// One element's contribution.
struct ElementPart {
    force: ElementVector,
    energy: Option<f64>,
    state: PointState,
    error: Option<SolidError>,
}

impl<'a> Solid<'a> {
    /// A mesh of one law throughout.
    pub fn uniform(
        mesh: &'a TetMesh,
        law: &'a Material,
        springs: &'a [Spring],
        formulation: Formulation,
    ) -> Result<Self, SolidError> {
        Self::build(
            mesh,
            std::slice::from_ref(law),
            Cow::Owned(vec![0; mesh.n_tets()]),
            springs,
            formulation,
        )
    }

    /// A mesh with law `materials[element_material[e]]` in tetrahedron e.
    pub fn new(
        mesh: &'a TetMesh,
        materials: &'a [Material],
        element_material: &'a [usize],
        springs: &'a [Spring],
        formulation: Formulation,
    ) -> Result<Self, SolidError> {
        Self::build(
            mesh,
            materials,
            Cow::Borrowed(element_material),
            springs,
            formulation,
        )
    }

    fn build(
        mesh: &'a TetMesh,
        materials: &'a [Material],
        element_material: Cow<'a, [usize]>,
        springs: &'a [Spring],
        formulation: Formulation,
    ) -> Result<Self, SolidError> {
        quality::check(mesh)?;
        if element_material.len() != mesh.n_tets() {
            return Err(SolidError::MaterialCount {
                given: element_material.len(),
                tets: mesh.n_tets(),
            });
        }
        if let Some((element, &material)) = element_material
            .iter()
            .enumerate()
            .find(|(_, m)| **m >= materials.len())
        {
            return Err(SolidError::MaterialIndex {
                element,
                material,
                count: materials.len(),
            });
        }
        for (spring, s) in springs.iter().enumerate() {
            if let Some(&node) = s.nodes().iter().find(|&&n| n >= mesh.n_nodes()) {
                return Err(SolidError::SpringNode {
                    spring,
                    node,
                    nodes: mesh.n_nodes(),
                });
            }
        }
        let reference: Vec<P1Tet> = (0..mesh.n_tets())
            .into_par_iter()
            .map(|e| {
                P1Tet::new(mesh.tet_vertices(e)).expect("quality check rejects degenerate elements")
            })
            .collect();
        let mut graph = node_graph(mesh.n_nodes(), &mesh.tets);
        let spring_nodes: Vec<Vec<usize>> = springs.iter().map(Spring::nodes).collect();
        extend_graph(&mut graph, spring_nodes.iter().map(Vec::as_slice));
        let nodal = match formulation {
            Formulation::Standard => None,
            Formulation::NodalVolume => {
                let nodal = NodalVolumes::new(&mesh.tets, &reference, &element_material, materials)
                    .map_err(|e| SolidError::NoVolumetricSplit {
                        material: e.material,
                        description: e.description,
                    })?;
                extend_graph(&mut graph, nodal.groups.iter().map(|g| g.nodes.as_slice()));
                Some(nodal)
            }
        };
        Ok(Self {
            mesh,
            materials,
            element_material,
            springs,
            formulation,
            contact: None,
            reference,
            graph,
            nodal,
        })
    }

    /// The solid with `contact` added to its forces and tangent.
    pub fn with_contact(self, contact: &'a Contact) -> Self {
        Self {
            contact: Some(contact),
            ..self
        }
    }

    pub fn n_dofs(&self) -> usize {
        3 * self.mesh.n_nodes()
    }

    /// Node couplings of the tangent (elements, springs, nodal patches).
    pub fn graph(&self) -> &[Vec<usize>] {
        &self.graph
    }

    /// Reference geometry of element `e`.
    pub fn reference(&self, e: usize) -> &P1Tet {
        &self.reference[e]
    }

    pub fn material_of(&self, e: usize) -> &Material {
        &self.materials[self.element_material[e]]
    }

    pub fn centroid(&self, e: usize) -> [f64; 3] {
        let v = self.reference[e].vertices;
        ((v[0].coords + v[1].coords + v[2].coords + v[3].coords) / 4.0).into()
    }

    /// F of element `e` at displacement `u`.
    pub fn deformation_gradient(&self, e: usize, u: &[f64]) -> Matrix3<f64> {
        deformation_gradient(
            &self.reference[e],
            &element_displacements(&self.mesh.tets[e], u),
        )
    }

    /// Internal force, energy and states at displacement `u` from the
    /// committed `states`; with `tangent = Some(dofs)`, also K_ff and the
    /// lifting of `dofs`' prescribed values (the prescribed increments).
    pub fn evaluate(
        &self,
        u: &[f64],
        states: &[PointState],
        tangent: Option<&DofMap>,
    ) -> Result<Evaluation, SolidError> {
        let pressures = self.element_pressures(u)?;
        let contact = self
            .contact
            .map(|c| c.evaluate(self.mesh, u, tangent.is_some()));
        // Contacts between nodes couple them in the tangent: the pattern
        // follows the active set of this evaluation.
        let contact_graph = contact.as_ref().and_then(|c| {
            let mut groups = Contact::couplings(c).peekable();
            groups.peek()?;
            let mut graph = self.graph.clone();
            extend_graph(&mut graph, groups);
            Some(graph)
        });
        let element = |e: usize| -> (ElementMatrix, ElementPart) {
            match self.element(e, u, &states[e], pressures.as_ref()) {
                Ok((response, energy)) => {
                    let tet = &self.reference[e];
                    let k = if tangent.is_some() {
                        tangent_stiffness(tet, &response.tangent)
                    } else {
                        ElementMatrix::zeros()
                    };
                    let part = ElementPart {
                        force: internal_force(tet, &response.stress),
                        energy: energy.map(|w| w * tet.volume),
                        state: response.state,
                        error: None,
                    };
                    (k, part)
                }
                Err(error) => (
                    ElementMatrix::zeros(),
                    ElementPart {
                        force: ElementVector::zeros(),
                        energy: None,
                        state: states[e],
                        error: Some(error),
                    },
                ),
            }
        };
        let mut force = vec![0.0; self.n_dofs()];
        let mut energy = Some(0.0);
        let mut new_states = vec![PointState::default(); self.mesh.n_tets()];
        let mut first_error = None;
        let mut sink = |e: usize, part: ElementPart| {
            if first_error.is_none() {
                first_error = part.error;
            }
            for (l, &n) in self.mesh.tets[e].iter().enumerate() {
                for c in 0..3 {
                    force[3 * n + c] += part.force[3 * l + c];
                }
            }
            energy = energy.zip(part.energy).map(|(a, b)| a + b);
            new_states[e] = part.state;
        };
        let mut stiffness = match tangent {
            Some(dofs) => Some(assemble_with(
                &self.mesh.tets,
                contact_graph.as_ref().unwrap_or(&self.graph),
                dofs,
                element,
                &mut sink,
            )),
            None => {
                // Same order of sums as the assembled path.
                let parts: Vec<ElementPart> = (0..self.mesh.n_tets())
                    .into_par_iter()
                    .map(|e| element(e).1)
                    .collect();
                for (e, part) in parts.into_iter().enumerate() {
                    sink(e, part);
                }
                None
            }
        };
        if let Some(error) = first_error {
            return Err(error);
        }
        if let (Some(nodal), Some(pressures)) = (&self.nodal, &pressures) {
            energy = energy.map(|w| w + pressures.nodal_energy);
            if let (Some((matrix, lifting)), Some(dofs)) = (&mut stiffness, tangent) {
                self.add_nodal_tangent(nodal, &pressures.group_theta, u, matrix, lifting, dofs);
            }
        }
        for spring in self.springs {
            let (w, f, k) = self.spring_response(spring, u);
            energy = energy.map(|e| e + w);
            let a = spring.node;
            for c in 0..3 {
                force[3 * a + c] += f[c];
            }
            if let SpringEnd::Node(b) = spring.other {
                for c in 0..3 {
                    force[3 * b + c] -= f[c];
                }
            }
            if let (Some((matrix, lifting)), Some(dofs)) = (&mut stiffness, tangent) {
                add_block(
                    matrix,
                    lifting,
                    dofs,
                    &spring.nodes(),
                    &spring_block(spring, &k),
                );
            }
        }
        if let Some(contact) = &contact {
            force
                .iter_mut()
                .zip(&contact.force)
                .for_each(|(f, c)| *f += c);
            energy = energy.zip(contact.energy).map(|(a, b)| a + b);
            if let (Some((matrix, lifting)), Some(dofs)) = (&mut stiffness, tangent) {
                for (nodes, block) in &contact.blocks {
                    add_block(matrix, lifting, dofs, nodes, block);
                }
            }
        }
        Ok(Evaluation {
            force,
            energy,
            states: new_states,
            stiffness,
            symmetric: contact.as_ref().is_none_or(|c| c.symmetric),
            contact,
        })
    }

    /// The first Piola stress of every element at `u` (under the nodal
    /// formulation, with the patch-averaged bulk part): the element
    /// stresses a read-out averages. For small-strain laws P = σ.
    pub fn element_stresses(
        &self,
        u: &[f64],
        states: &[PointState],
    ) -> Result<Vec<Matrix3<f64>>, SolidError> {
        let pressures = self.element_pressures(u)?;
        (0..self.mesh.n_tets())
            .into_par_iter()
            .map(|e| {
                self.element(e, u, &states[e], pressures.as_ref())
                    .map(|(response, _)| response.stress)
            })
            .collect()
    }

    /// The response of element `e` and its energy density, with the bulk
    /// part replaced by the patch average under the nodal formulation.
    fn element(
        &self,
        e: usize,
        u: &[f64],
        state: &PointState,
        pressures: Option<&Pressures>,
    ) -> Result<(Response, Option<f64>), SolidError> {
        let f = self.deformation_gradient(e, u);
        let material = self.material_of(e);
        let det = f.determinant();
        let inverted = || SolidError::Inverted {
            element: e,
            det,
            centroid: self.centroid(e),
        };
        if det.is_nan() {
            return Err(SolidError::NonFinite {
                element: e,
                centroid: self.centroid(e),
            });
        }
        if det <= 0.0 {
            return Err(inverted());
        }
        let mut response = material.response(&f, state).ok_or_else(inverted)?;
        let mut energy = material.energy(&f);
        if let Some(p) = pressures {
            let measure = measure_of(material);
            let theta = measure.value(&f);
            let bulk = material
                .volumetric(theta)
                .expect("checked with the measure");
            let gradient = measure.gradient(&f);
            let hessian = measure.hessian(&f);
            let average = p.element_pressure[e];
            response.stress += gradient * (average - bulk.first);
            let flat = super::material::flatten(&gradient);
            response.tangent +=
                hessian * (average - bulk.first) - flat * flat.transpose() * bulk.second;
            energy = energy.map(|w| w - bulk.energy);
        }
        if !response.stress.iter().all(|v| v.is_finite()) {
            return Err(SolidError::NonFinite {
                element: e,
                centroid: self.centroid(e),
            });
        }
        Ok((response, energy))
    }

    /// Under the nodal formulation: θ̄ per group, p̄ per element and the
    /// nodal bulk energy.
    fn element_pressures(&self, u: &[f64]) -> Result<Option<Pressures>, SolidError> {
        let Some(nodal) = &self.nodal else {
            return Ok(None);
        };
        let theta: Vec<f64> = (0..self.mesh.n_tets())
            .into_par_iter()
            .map(|e| measure_of(self.material_of(e)).value(&self.deformation_gradient(e, u)))
            .collect();
        if let Some(e) = theta.iter().position(|t| !t.is_finite()) {
            return Err(SolidError::NonFinite {
                element: e,
                centroid: self.centroid(e),
            });
        }
        let group_theta = nodal.averages(&self.reference, &theta);
        let bulk: Vec<_> = nodal
            .groups
            .iter()
            .zip(&group_theta)
            .map(|(g, &t)| {
                self.materials[g.material]
                    .volumetric(t)
                    .expect("checked by NodalVolumes::new")
            })
            .collect();
        let element_pressure = nodal
            .element_groups
            .iter()
            .map(|ids| ids.iter().map(|&g| bulk[g].first).sum::<f64>() / 4.0)
            .collect();
        let nodal_energy = nodal
            .groups
            .iter()
            .zip(&bulk)
            .map(|(g, b)| g.reference_volume * b.energy)
            .sum();
        Ok(Some(Pressures {
            group_theta,
            element_pressure,
            nodal_energy,
        }))
    }

    fn add_nodal_tangent(
        &self,
        nodal: &NodalVolumes,
        group_theta: &[f64],
        u: &[f64],
        matrix: &mut CscMatrix,
        lifting: &mut [f64],
        dofs: &DofMap,
    ) {
        let blocks: Vec<DMatrix<f64>> = (0..nodal.groups.len())
            .into_par_iter()
            .map(|g| {
                let group = &nodal.groups[g];
                let material = &self.materials[group.material];
                let measure = measure_of(material);
                let b = nodal.patch_gradient(g, &self.reference, &self.mesh.tets, |e| {
                    measure.gradient(&self.deformation_gradient(e, u))
                });
                let second = material
                    .volumetric(group_theta[g])
                    .expect("checked by NodalVolumes::new")
                    .second;
                rank_one_block(group.reference_volume * second, &b)
            })
            .collect();
        for (group, block) in nodal.groups.iter().zip(&blocks) {
            add_block(matrix, lifting, dofs, &group.nodes, block);
        }
    }

    fn spring_response(&self, spring: &Spring, u: &[f64]) -> (f64, Vector3<f64>, Matrix3<f64>) {
        let position =
            |n: usize| self.mesh.nodes[n] + Vector3::new(u[3 * n], u[3 * n + 1], u[3 * n + 2]);
        let other: Point3<f64> = match spring.other {
            SpringEnd::Node(b) => position(b),
            SpringEnd::Anchor(x) => x,
        };
        spring.response(&position(spring.node), &other)
    }
}

/// Bulk quantities of the nodal formulation at one displacement.
struct Pressures {
    group_theta: Vec<f64>,
    element_pressure: Vec<f64>,
    nodal_energy: f64,
}

/// [K, −K; −K, K] for a two-node spring, K for a tether.
fn spring_block(spring: &Spring, k: &Matrix3<f64>) -> DMatrix<f64> {
    match spring.other {
        SpringEnd::Anchor(_) => DMatrix::from_fn(3, 3, |i, j| k[(i, j)]),
        SpringEnd::Node(_) => DMatrix::from_fn(6, 6, |i, j| {
            let sign = if (i < 3) == (j < 3) { 1.0 } else { -1.0 };
            sign * k[(i % 3, j % 3)]
        }),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::fem::linear_elastic::LinearElastic;
    use crate::fem::neo_hookean::NeoHookean;
    use crate::fem::statics::solve_default;
    use crate::mesh::generate::cuboid;

    fn clamped_bar(mesh: &TetMesh) -> DofMap {
        // x = 0 fixed axially, lateral motion free but rigid modes removed:
        // u_y = 0 on y = 0, u_z = 0 on z = 0 (symmetry planes).
        let mut dofs = DofMap::new(mesh.n_nodes());
        for (n, x) in mesh.nodes.iter().enumerate() {
            if x.x < 1e-12 {
                dofs.prescribe(n, 0, 0.0);
            }
            if x.y < 1e-12 {
                dofs.prescribe(n, 1, 0.0);
            }
            if x.z < 1e-12 {
                dofs.prescribe(n, 2, 0.0);
            }
        }
        dofs
    }

    /// Two materials in series (E₁ for x < ½, E₂ beyond, ν = 0) under an
    /// end force F: uniaxial stress F/A in both, so u(x) is piecewise
    /// linear, u(1) = F/A (½/E₁ + ½/E₂), and P1 reproduces it exactly (to
    /// the solver's rounding).
    #[test]
    fn materials_by_region_act_in_series() {
        let mesh = cuboid([0.0; 3], [1.0, 0.1, 0.1], [8, 1, 1]);
        let (e1, e2) = (1e6, 4e6);
        let materials = [
            Material::LinearElastic(LinearElastic::from_young_poisson(e1, 0.0).unwrap()),
            Material::LinearElastic(LinearElastic::from_young_poisson(e2, 0.0).unwrap()),
        ];
        let element_material: Vec<usize> = (0..mesh.n_tets())
            .map(|e| {
                let x: f64 = mesh.tet_vertices(e).iter().map(|v| v.x).sum::<f64>() / 4.0;
                usize::from(x > 0.5)
            })
            .collect();
        let solid = Solid::new(
            &mesh,
            &materials,
            &element_material,
            &[],
            Formulation::Standard,
        )
        .unwrap();
        let (force, area) = (2.0, 0.01);
        let tip = mesh.nodes_where(|x| x.x > 1.0 - 1e-12);
        let mut external = vec![0.0; solid.n_dofs()];
        // Consistent nodal forces of a uniform traction on the tip face.
        for (face, _) in crate::mesh::generate::boundary_faces(&mesh.tets) {
            if face.iter().all(|n| tip.contains(n)) {
                let [a, b, c] = face.map(|n| mesh.nodes[n]);
                let share = force / area * (b - a).cross(&(c - a)).norm() / 6.0;
                for n in face {
                    external[3 * n] += share;
                }
            }
        }
        let solution = solve_default(&solid, clamped_bar(&mesh), &external, &[1.0]).unwrap();
        let stress = force / area;
        for (n, x) in mesh.nodes.iter().enumerate() {
            let exact = if x.x <= 0.5 {
                stress * x.x / e1
            } else {
                stress * (0.5 / e1 + (x.x - 0.5) / e2)
            };
            assert!(
                (solution.displacement[3 * n] - exact).abs() <= 1e-12 * stress / e1,
                "node {n}"
            );
        }
    }

    /// A block held only by tethers to its reference positions, pulled by
    /// a uniform force per node: each node moves f/k, the tethers carry it.
    #[test]
    fn tethers_hold_a_free_body() {
        let mesh = cuboid([0.0; 3], [1.0, 1.0, 1.0], [2, 2, 2]);
        let law = Material::LinearElastic(LinearElastic::from_young_poisson(1e3, 0.3).unwrap());
        let k = 50.0;
        let springs: Vec<Spring> = (0..mesh.n_nodes())
            .map(|n| Spring::tether(n, mesh.nodes[n], k))
            .collect();
        let solid = Solid::uniform(&mesh, &law, &springs, Formulation::Standard).unwrap();
        let f = 0.3;
        let external: Vec<f64> = (0..solid.n_dofs())
            .map(|d| if d % 3 == 2 { f } else { 0.0 })
            .collect();
        let solution =
            solve_default(&solid, DofMap::new(mesh.n_nodes()), &external, &[1.0]).unwrap();
        // A uniform translation strains nothing: the tethers alone balance f.
        for (d, u) in solution.displacement.iter().enumerate() {
            let exact = if d % 3 == 2 { f / k } else { 0.0 };
            assert!((u - exact).abs() <= 1e-12, "dof {d}: {u}");
        }
    }

    /// The nodal formulation keeps one group per (node, material): a node
    /// on an interface between two laws carries two, and the corotated laws,
    /// which have no bulk part in J, are refused with the material named.
    #[test]
    fn nodal_groups_split_at_material_interfaces() {
        let mesh = cuboid([0.0; 3], [1.0, 0.1, 0.1], [4, 1, 1]);
        let nh = NeoHookean::from_young_poisson(1e6, 0.49).unwrap();
        let materials = [
            Material::NeoHookean(nh),
            Material::NeoHookean(NeoHookean::from_young_poisson(6e10, 0.3).unwrap()),
        ];
        let element_material: Vec<usize> = (0..mesh.n_tets())
            .map(|e| usize::from(mesh.tet_vertices(e).iter().map(|v| v.x).sum::<f64>() / 4.0 > 0.5))
            .collect();
        let solid = Solid::new(
            &mesh,
            &materials,
            &element_material,
            &[],
            Formulation::NodalVolume,
        )
        .unwrap();
        let nodal = solid.nodal.as_ref().unwrap();
        let interface = mesh
            .nodes
            .iter()
            .filter(|x| (x.x - 0.5).abs() < 1e-12)
            .count();
        assert_eq!(nodal.groups.len(), mesh.n_nodes() + interface);
        let corotational = Material::Corotational(crate::fem::corotational::Corotational {
            elastic: LinearElastic::from_young_poisson(1e6, 0.48).unwrap(),
        });
        let error = Solid::uniform(&mesh, &corotational, &[], Formulation::NodalVolume)
            .err()
            .unwrap();
        assert!(
            matches!(error, SolidError::NoVolumetricSplit { material: 0, .. }),
            "{error}"
        );
    }
}
