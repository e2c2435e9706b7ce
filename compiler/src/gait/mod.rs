//! Gait generation: foot trajectories, ZMP preview control with multibody correction, joint IK.
