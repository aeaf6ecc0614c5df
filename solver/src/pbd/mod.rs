//! Extended position-based dynamics (XPBD, Macklin, Müller & Chentanez
//! 2016) for deforming an aortic wall around a rigid replacement valve, as
//! in the position-based dynamics paper (002 in the seeds): the rigid
//! surgical valve, its placement along the centre-line, the wall's
//! constraints, collisions, sewing and the joined CFD domain.

pub mod collision;
pub mod deploy;
pub mod placement;
pub mod sewing;
pub mod valve;
pub mod xpbd;
