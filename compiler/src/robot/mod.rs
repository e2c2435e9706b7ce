//! THBIP-II model: URDF + robot config loading, kinematics, Newton–Euler dynamics, ZMP, leg IK.
//!
//! Pinocchio-style: an immutable [`Model`] built once ([`Model::thbip2`], [`Model::from_strs`]),
//! a reusable [`Data`] workspace, and free functions over `(&Model, &mut Data, …)` that never
//! allocate. All quantities are SI and in the world frame (right-handed, z up, x forward at the
//! start pose). The modules' docs give the frames and the correspondence to the THBIP-II paper's
//! equations: [`kinematics`] eqs. (1)–(13), [`dynamics`] eqs. (14)–(19), [`ik`] the leg IK.
//!
//! Joint order everywhere (`q`, `tau`, bundles, CSV): [`JOINT_NAMES`].

mod body_frame;
pub mod config;
pub mod dynamics;
pub mod error;
pub(crate) mod fastmath;
pub mod ik;
pub mod kinematics;
pub mod model;

pub use config::{JointConfig, RobotConfig};
pub use dynamics::{
    ContactError, Momentum, SupportDynamics, Wrenches, center_of_mass, external_wrench, kinetic_energy, momentum,
    momentum_rate, potential_energy, rnea, support_wrenches, zmp, zmp_of_wrench,
};
pub use error::RobotError;
pub use ik::{Frame, IkError, leg_angles, leg_fk, leg_ik, leg_ik_frames};
pub use kinematics::{
    Acceleration, Config, ContactWrench, Data, State, Velocity, Wrench, forward_kinematics, forward_motion,
};
pub use language::ir::Foot;
pub use model::{Body, GRAVITY, Joint, LegGeometry, Model, NB, NQ, STRETCHED_KNEE_MARGIN, foot_body, leg_joints};

/// The 14 actuated joints in `q` order: left leg (hip yaw → ankle roll), right leg, left and
/// right shoulder pitch. Joint `i` moves body `i + 1`; body 0 is the pelvis.
pub const JOINT_NAMES: [&str; 14] = [
    "l_hip_yaw",
    "l_hip_roll",
    "l_hip_pitch",
    "l_knee",
    "l_ankle_pitch",
    "l_ankle_roll",
    "r_hip_yaw",
    "r_hip_roll",
    "r_hip_pitch",
    "r_knee",
    "r_ankle_pitch",
    "r_ankle_roll",
    "l_shoulder_pitch",
    "r_shoulder_pitch",
];
