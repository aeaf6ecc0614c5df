//! Finite elements on linear tetrahedra: geometry, materials, assembly,
//! loads, linear solvers, error norms, and the linear-static driver.

pub mod assembly;
pub mod dofs;
pub mod linear_elastic;
pub mod linear_solver;
pub mod linear_static;
pub mod load;
pub mod norms;
pub mod ordering;
pub mod p1;
pub mod quadrature;
