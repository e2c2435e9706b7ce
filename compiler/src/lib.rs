//! The THBIP-II compiler: robot model and dynamics, maps, footstep planner, gait generator,
//! verifier and the bundle. Pure and deterministic: no I/O but reading the files a mission names.

pub mod bundle;
pub mod footstep;
pub mod gait;
pub mod pipeline;
pub mod plan;
pub mod robot;
pub mod verify;
pub mod world;
