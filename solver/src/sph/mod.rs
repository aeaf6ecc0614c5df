//! Smoothed-particle hydrodynamics for blood (the FSI papers, 001 and 003
//! in the seeds): smoothing kernels and equations of state, the pieces a
//! weakly compressible SPH step is built from.

pub mod eos;
pub mod kernel;
pub mod neighbours;
pub mod operators;
