//! The robot numbers the footstep planner needs, and the planner's options.

use language::ir::Foot;

/// Sole geometry and reach (m). The sole rectangle is given in the foot frame: origin at the
/// ankle point (the foothold's `(x, y)`), x forward, y to the robot's left.
#[derive(Clone, Debug, PartialEq)]
pub struct FootstepParams {
    /// Ankle → heel edge (along −x).
    pub sole_heel: f64,
    /// Ankle → toe edge (along +x).
    pub sole_toe: f64,
    /// Ankle → inner (medial) edge.
    pub sole_inner: f64,
    /// Ankle → outer (lateral) edge.
    pub sole_outer: f64,
    /// Largest rise or drop between the support and the new foothold.
    pub step_height: f64,
    /// Tallest obstacle (above the higher of the two swing endpoints) the swing can clear.
    pub step_over_height: f64,
    /// Lateral distance between the ankle points in the stance the planner starts and ends in.
    pub stance_width: f64,
    /// Largest ankle-to-ankle distance along the support heading (from the robot's reach).
    pub max_step_length: f64,
    /// Largest lateral ankle-to-ankle distance.
    pub max_step_width: f64,
    /// Nothing higher than the sole's surface may come closer to the sole edge than this.
    pub clearance: f64,
    /// Cells under one sole may differ in height by at most this.
    pub flatness: f64,
    /// Smallest gap between the two soles.
    pub foot_gap: f64,
    /// How far beyond the flat sole, along the foot, the swinging sole reaches when the gait
    /// pitches it ([`crate::gait::timeline::pitched_sole_reach`] at the largest swing pitch): the
    /// swing check sweeps a sole this much longer at heel and toe.
    pub swing_pitch_reach: f64,
}

/// THBIP-II's sole underside → ankle axes (m), as its robot config has it.
const THBIP2_ANKLE_HEIGHT: f64 = 0.035;

impl Default for FootstepParams {
    /// THBIP-II figures until a robot config is supplied: a 0.12 m × 0.07 m sole centred on the
    /// ankle, 0.04 m step height, 0.03 m step-over height, 0.10 m stance.
    fn default() -> FootstepParams {
        let mut p = FootstepParams {
            sole_heel: 0.06,
            sole_toe: 0.06,
            sole_inner: 0.035,
            sole_outer: 0.035,
            step_height: 0.04,
            step_over_height: 0.03,
            stance_width: 0.10,
            max_step_length: 0.28,
            max_step_width: 0.18,
            clearance: 0.01,
            flatness: 0.005,
            foot_gap: 0.01,
            swing_pitch_reach: 0.0,
        };
        p.swing_pitch_reach = crate::gait::timeline::pitched_sole_reach(
            crate::gait::timeline::MAX_SWING_PITCH,
            THBIP2_ANKLE_HEIGHT,
            p.sole_heel.min(p.sole_toe),
        );
        p
    }
}

impl FootstepParams {
    /// The planner's figures from a robot config (sole rectangle, ankle height and reach); the planner's own
    /// tolerances (clearance, flatness, foot gap) keep their defaults.
    #[allow(clippy::too_many_arguments)]
    pub fn from_robot_numbers(
        heel: f64,
        toe: f64,
        inner: f64,
        outer: f64,
        ankle_height: f64,
        step_height: f64,
        step_over_height: f64,
        max_step_length: f64,
        max_step_width: f64,
        min_foot_separation: f64,
        stance_width: f64,
    ) -> FootstepParams {
        let d = FootstepParams::default();
        FootstepParams {
            sole_heel: heel,
            sole_toe: toe,
            sole_inner: inner,
            sole_outer: outer,
            step_height,
            step_over_height,
            stance_width,
            max_step_length,
            max_step_width,
            foot_gap: (min_foot_separation - inner * 2.0).max(d.foot_gap),
            swing_pitch_reach: crate::gait::timeline::pitched_sole_reach(
                crate::gait::timeline::MAX_SWING_PITCH,
                ankle_height,
                heel.min(toe),
            ),
            ..d
        }
    }

    pub fn sole_length(&self) -> f64 {
        self.sole_heel + self.sole_toe
    }

    pub fn sole_width(&self) -> f64 {
        self.sole_inner + self.sole_outer
    }

    /// Radius of the disk around the ankle point that holds the sole at any heading.
    pub fn sole_radius(&self) -> f64 {
        let x = self.sole_heel.max(self.sole_toe);
        let y = self.sole_inner.max(self.sole_outer);
        x.hypot(y)
    }

    /// These figures with the sole lengthened at heel and toe by [`FootstepParams::swing_pitch_reach`]:
    /// the flat sole whose sweep holds the pitched one's.
    pub fn swinging(&self) -> FootstepParams {
        let reach = self.swing_pitch_reach;
        FootstepParams { sole_heel: self.sole_heel + reach, sole_toe: self.sole_toe + reach, ..self.clone() }
    }

    /// The sole rectangle `[x_min, x_max, y_min, y_max]` in the foot frame of `foot`.
    pub fn sole_rect(&self, foot: Foot) -> [f64; 4] {
        match foot {
            Foot::Left => [-self.sole_heel, self.sole_toe, -self.sole_inner, self.sole_outer],
            Foot::Right => [-self.sole_heel, self.sole_toe, -self.sole_outer, self.sole_inner],
        }
    }

    /// The planner's figures from the robot model's config (`[sole]` and `[reach]`).
    pub fn from_model(model: &crate::robot::Model) -> FootstepParams {
        let (s, r) = (&model.config.sole, &model.config.reach);
        FootstepParams::from_robot_numbers(
            s.heel,
            s.toe,
            s.inner,
            s.outer,
            s.ankle_height,
            r.step_height,
            r.step_over_height,
            r.max_step_length,
            r.max_step_width,
            r.min_foot_separation,
            FootstepParams::default().stance_width,
        )
    }

    /// Check the numbers make sense (positive sizes, tolerances).
    pub fn validate(&self) -> Result<(), String> {
        let all = [
            self.sole_heel,
            self.sole_toe,
            self.sole_inner,
            self.sole_outer,
            self.step_height,
            self.step_over_height,
            self.stance_width,
            self.max_step_length,
            self.max_step_width,
            self.clearance,
            self.flatness,
            self.foot_gap,
            self.swing_pitch_reach,
        ];
        if !all.iter().all(|v| v.is_finite() && *v >= 0.0) {
            return Err("footstep parameters must be finite and non-negative".into());
        }
        if self.sole_length() <= 0.0 || self.sole_width() <= 0.0 {
            return Err("the sole must have a positive length and width".into());
        }
        Ok(())
    }
}

/// How a deadline is enforced.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Budget {
    /// Deterministic: a deadline of `d` seconds allows `d * rate` node expansions, so the same
    /// input gives the same plan on any machine. `rate` is rated from the planner benchmark on
    /// the project's 2-core machine (100 000/s; 110–180 k/s measured for A*, 70–140 k/s for RRT; see
    /// `docs/errors/E0407.md`). With a finite `wall_factor` the
    /// wall clock is also watched, as a safety stop at `wall_factor * d` (which gives up
    /// determinism on a slow machine); the default is infinite.
    Expansions { rate: f64, wall_factor: f64 },
    /// The wall clock: stop at the deadline (results may vary with machine load).
    WallClock,
}

/// Search options for `navigate`.
#[derive(Clone, Debug, PartialEq)]
pub struct PlanOptions {
    /// Deadline when the statement gives none (s).
    pub default_deadline: f64,
    pub budget: Budget,
    /// Hard cap on expansions per navigate, whatever the deadline.
    pub max_expansions: u64,
    /// Hard cap on a search's memory (its graph and OPEN, bytes), whatever the deadline: the
    /// search then ends as when its budget runs out, with the best plan so far and its ε bound.
    /// On the 5 m bench maps the default lasts 290–560 k expansions (3–5.5 s of deadline at the
    /// default budget rate); the whole planner then stays within 64 MB there.
    pub max_search_bytes: usize,
    /// ε of the first (weighted) A* search; improved toward 1.
    pub initial_epsilon: f64,
    /// ε is lowered by this much per improvement round (and snaps to 1 at the end).
    pub epsilon_step: f64,
    /// The goal region: the stance midpoint within this distance of the goal (m) …
    pub goal_tolerance: f64,
    /// … and the heading within this angle of the goal yaw (rad).
    pub goal_yaw_tolerance: f64,
    /// Seed of the RRT's random numbers.
    pub seed: u64,
    /// `auto` switches to RRT after this many expansions without getting closer to the goal (by a
    /// fifth of a step's cost).
    pub stagnation_expansions: u64,
    /// Per-step cost terms (integer units; one step costs `step_cost`).
    pub costs: StepCosts,
    /// Swings the gait could not walk in an earlier plan of the mission: never taken.
    pub avoid: Vec<crate::plan::AvoidedStep>,
    /// Plan the finish again near the goal when the search did not prove its plan optimal
    /// ([`super::polish`]), with up to a twentieth more expansions than the deadline allows.
    pub polish: bool,
    /// Order A*'s first (weighted) round by a heading guide as well ([`super::search::Graph::guide_heading`]).
    pub heading_guide: bool,
}

/// Integer step costs (ordered, no floating-point ties).
#[derive(Clone, Debug, PartialEq)]
pub struct StepCosts {
    pub step: u32,
    /// Per heading bin of turn.
    pub turn: u32,
    /// Per centimetre of rise or drop.
    pub height_per_cm: u32,
    /// Added when the sole comes within `near_distance` of a hazard, scaled by closeness.
    pub near_obstacle: u32,
    pub near_distance: f64,
}

impl StepCosts {
    /// What a swing of `swing` m pays beyond the step cost for its length past `free_swing`
    /// ([`super::TransitionModel::free_swing`]): the step cost per free swing of the excess, so
    /// the step and stride costs of every swing are at least [`StepCosts::stride_rate`] per metre
    /// (the heuristic's stride bound). The free swing is exact on the lattice: the margin only
    /// absorbs rounding.
    #[inline]
    pub fn stride(&self, swing: f64, free_swing: f64) -> u32 {
        let excess = swing - free_swing - 1e-12;
        if excess <= 0.0 { 0 } else { (excess * self.stride_rate(free_swing)).ceil() as u32 }
    }

    /// The step and stride cost every metre of swing pays at least (per m).
    #[inline]
    pub fn stride_rate(&self, free_swing: f64) -> f64 {
        self.step as f64 / free_swing
    }
}

impl Default for PlanOptions {
    fn default() -> PlanOptions {
        PlanOptions {
            default_deadline: 1.0,
            budget: Budget::Expansions { rate: 100_000.0, wall_factor: f64::INFINITY },
            max_expansions: 2_000_000,
            max_search_bytes: 40_000_000,
            initial_epsilon: 3.0,
            epsilon_step: 0.5,
            goal_tolerance: 0.04,
            goal_yaw_tolerance: 0.1,
            seed: 0x7468_6269_7032,
            stagnation_expansions: 3_000,
            costs: StepCosts { step: 1000, turn: 60, height_per_cm: 100, near_obstacle: 300, near_distance: 0.03 },
            avoid: Vec::new(),
            polish: true,
            heading_guide: true,
        }
    }
}
