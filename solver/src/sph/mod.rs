//! Smoothed-particle hydrodynamics for blood (the FSI papers, 001 and 003
//! in the seeds): smoothing kernels, equations of state, the cell-list
//! neighbour search, the particle lattices cases start from, the continuity, pressure and viscous operators (and
//! their AVX lanes in the plane), no-slip walls of dummy particles, the
//! weakly compressible step that advances them, the team of threads a
//! step runs on, and probes that read the flow at points.

pub mod eos;
pub mod kernel;
pub mod lanes;
pub mod lattice;
pub mod neighbours;
pub mod operators;
pub mod probes;
pub mod team;
pub mod walls;
pub mod wcsph;
