//! The motion plan: what the footstep planner hands to the gait generator.
//!
//! Every mission statement becomes actions here (walk, turn, sidestep and stairs through the
//! same transition model as `navigate`), each tagged with the index of the statement that
//! produced it so the gait's phases and the verifier's diagnostics point at mission source.

pub use language::ir::Foot;

/// Where a sole rests, in the world frame. `(x, y)` is the vertical projection of the ankle
/// joint on the sole; `z` is the height of the sole's underside (the surface it stands on, m);
/// `yaw` is the sole's heading (rad).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Foothold {
    pub foot: Foot,
    pub x: f64,
    pub y: f64,
    pub z: f64,
    pub yaw: f64,
}

/// How close (m) to a sole something higher than its surface makes a lift-off "near an edge"
/// (the planner keeps its clearance margin, 1 cm, from it; 2 cm and more are cleared by the
/// gait's usual rise).
pub const EDGE_NEAR_LIFT_OFF: f64 = 0.02;

#[derive(Clone, Debug, PartialEq)]
pub enum Action {
    /// Both feet down, still, for `duration` (s).
    Stand { duration: f64 },
    /// Move the foot named in `to` from its current foothold to `to`. `obstacle_height` is the
    /// highest terrain (m, world z) under the straight swing path between the two footholds,
    /// so the gait can lift the swing foot clear of it. `edge_near_lift_off`: something higher
    /// than the surface the foot leaves lies within [`EDGE_NEAR_LIFT_OFF`] of its sole, so the
    /// gait lifts it for longer before it moves.
    Step { to: Foothold, obstacle_height: f64, edge_near_lift_off: bool },
    /// Kick with `foot` toward world yaw `direction` (rad); `strength` in 0..=1.
    Kick { foot: Foot, strength: f64, direction: f64 },
}

#[derive(Clone, Debug, PartialEq)]
pub struct PlannedAction {
    pub action: Action,
    /// Index into `Mission::statements`.
    pub statement: usize,
}

/// How a `navigate` statement was planned.
#[derive(Clone, Debug, PartialEq)]
pub struct NavigationReport {
    pub statement: usize,
    /// `A*` or `RRT`.
    pub planner: &'static str,
    /// Suboptimality bound of the returned plan (1 = optimal under the model; infinite for RRT).
    pub epsilon: f64,
    pub expansions: u64,
    /// Planning time (s). Not part of any output that must be deterministic.
    pub seconds: f64,
    pub steps: usize,
    pub cost: f64,
}

#[derive(Clone, Debug, PartialEq)]
pub struct MotionPlan {
    /// Left and right footholds at the start pose.
    pub start: [Foothold; 2],
    pub actions: Vec<PlannedAction>,
    pub navigation: Vec<NavigationReport>,
}
