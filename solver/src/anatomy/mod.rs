//! Aortic anatomy: centre-lines with their moving frames and the
//! parametric aorta surface built along one.

pub mod aorta;
pub mod centreline;
