//! THBIP-II model: URDF + robot config loading, kinematics, Newton–Euler dynamics, ZMP, leg IK.
