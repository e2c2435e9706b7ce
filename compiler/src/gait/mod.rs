//! Gait generation: foot trajectories, ZMP preview control with multibody correction, joint IK.

pub mod preview;
pub mod spline;
pub mod svg;
pub mod timeline;
pub mod whole_body;
