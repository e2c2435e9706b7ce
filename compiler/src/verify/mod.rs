//! Verification of every control sample: ZMP, limits, torques, friction, clearance, bus budget.
