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
    /// Swings of this statement's earlier plans that the gait could not walk, which this plan
    /// leaves out ([`AvoidedStep`]).
    pub avoided: usize,
    /// The search ended at its memory budget ([`crate::footstep::PlanOptions::max_search_bytes`])
    /// before its deadline.
    pub memory_capped: bool,
}

/// A swing the gait could not walk: the foot leaving `from` while the other foot stands on
/// `stance`, landing on `to`. When the gait rejects a `navigate`'s swing, the compiler plans again
/// without it and without every swing that asks at least as much of the legs
/// ([`AvoidedStep::covers`]); `statement` is the navigate it came from.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct AvoidedStep {
    pub statement: usize,
    pub from: Foothold,
    pub stance: Foothold,
    pub to: Foothold,
}

impl AvoidedStep {
    /// Whether the swing from `from` over `stance` onto `to` asks at least as much of the legs as
    /// this one, wherever it is: the same foot swings, and it leaves from and lands on footholds
    /// no nearer the stance foot and at least as far above or below it (the same way). The gait
    /// fails such swings where the legs run out of reach, which grows with both.
    pub fn covers(&self, from: &Foothold, stance: &Foothold, to: &Foothold) -> bool {
        const EPS: f64 = 1e-9;
        let reach = |f: &Foothold, s: &Foothold| (f.x - s.x).hypot(f.y - s.y);
        let harder = |mine: &Foothold, theirs: &Foothold| {
            let (dz, dz_theirs) = (mine.z - self.stance.z, theirs.z - stance.z);
            reach(theirs, stance) >= reach(mine, &self.stance) - EPS
                && dz * dz_theirs >= 0.0
                && dz_theirs.abs() >= dz.abs() - EPS
        };
        to.foot == self.to.foot && harder(&self.to, to) && harder(&self.from, from)
    }
}

#[derive(Clone, Debug, PartialEq)]
pub struct MotionPlan {
    /// Left and right footholds at the start pose.
    pub start: [Foothold; 2],
    pub actions: Vec<PlannedAction>,
    pub navigation: Vec<NavigationReport>,
}

#[cfg(test)]
mod tests {
    use super::*;

    fn hold(foot: Foot, x: f64, y: f64, z: f64) -> Foothold {
        Foothold { foot, x, y, z, yaw: 0.0 }
    }

    /// A right foot swinging from 0.18 m behind a left stance to 0.20 m ahead, onto a surface
    /// 4 cm higher.
    fn rejected() -> AvoidedStep {
        let stance = hold(Foot::Left, 1.0, 2.0, 0.0);
        AvoidedStep {
            statement: 0,
            from: hold(Foot::Right, 0.82, 1.9, 0.0),
            stance,
            to: hold(Foot::Right, 1.2, 1.9, 0.04),
        }
    }

    #[test]
    fn an_avoided_swing_covers_the_swings_that_ask_more_of_the_legs_anywhere() {
        let a = rejected();
        let stance = hold(Foot::Left, 3.0, 0.5, 0.10); // elsewhere, on a 10 cm platform
        let from = |dx: f64, dz: f64| hold(Foot::Right, 3.0 + dx, 0.4, 0.10 + dz);
        let to = |dx: f64, dz: f64| hold(Foot::Right, 3.0 + dx, 0.4, 0.10 + dz);
        assert!(a.covers(&a.from, &a.stance, &a.to), "itself");
        assert!(a.covers(&from(-0.18, 0.0), &stance, &to(0.20, 0.04)), "the same swing elsewhere");
        assert!(a.covers(&from(-0.19, 0.0), &stance, &to(0.21, 0.05)), "longer and higher");
        assert!(!a.covers(&from(-0.18, 0.0), &stance, &to(0.19, 0.04)), "landing nearer");
        assert!(!a.covers(&from(-0.17, 0.0), &stance, &to(0.20, 0.04)), "leaving from nearer");
        assert!(!a.covers(&from(-0.18, 0.0), &stance, &to(0.20, 0.03)), "a smaller rise");
        assert!(!a.covers(&from(-0.18, 0.0), &stance, &to(0.20, -0.04)), "a drop, not a rise");
        let left = |f: Foothold| Foothold { foot: Foot::Left, ..f };
        let right_stance = Foothold { foot: Foot::Right, ..stance };
        assert!(!a.covers(&left(from(-0.18, 0.0)), &right_stance, &left(to(0.20, 0.04))), "the other foot");
    }
}
