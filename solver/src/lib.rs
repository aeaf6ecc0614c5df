//! `tavi-solver`: the physics of TAVI simulation as a library.
//!
//! The crate knows nothing about case files, verdicts or reports; it takes
//! meshes, materials and loads through plain Rust types and closures and
//! returns fields and scalars. The harness (`tavi-vv`) decides what to run
//! and what to hold the results against.
//!
//! Units are SI throughout (m, kg, s, Pa).

pub mod anatomy;
pub mod arithmetic;
pub mod contact;
pub mod fem;
pub mod mesh;
pub mod pbd;
pub mod sph;
