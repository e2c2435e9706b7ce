//! Footstep planning: the compound transition model, anytime A*, RRT.
