//! Lowering a mission's statements into footsteps: `walk`, `turn`, `sidestep`, stairs and
//! platforms through the same validity checks and reachable area as `navigate`, which plans.
//!
//! Every statement starts and ends with the feet side by side. A step that does not fit the map
//! or the robot's reach is a diagnostic on its statement; a step is never clipped or shortened
//! (a distance is split into equal steps no longer than the gait's step length, exactly).

// Diagnostics are the project's one error type (136 B); these are cold paths.
#![allow(clippy::result_large_err)]

use super::approach::ApproachTable;
use super::model::TransitionModel;
use super::navigate::{NavOutcome, navigate};
use super::params::{FootstepParams, PlanOptions};
use super::search::wrap;
use super::validity::{Reject, SoleRect, foothold_height, soles_too_close, swing_clearance_swept};
use crate::plan::{Action, EDGE_NEAR_LIFT_OFF, Foothold, MotionPlan, PlannedAction};
use crate::world::GridMap;
use crate::world::terrain::Terrain;
use language::ir::{Foot, Mission, Motion, Statement};
use language::{Diagnostic, Span};

/// The plan and everything learnt on the way (for `plot` and reports).
#[derive(Clone, Debug)]
pub struct PlanOutcome {
    /// The plan as far as it goes: on a failure it holds the steps before the failing
    /// statement and, for a navigate, the best partial plan.
    pub plan: MotionPlan,
    pub diagnostics: Vec<Diagnostic>,
    /// Per navigate statement: `(statement index, outcome)`.
    pub navigations: Vec<(usize, NavOutcome)>,
}

/// Plan a whole mission. See [`plan_mission_detailed`].
pub fn plan_mission(
    mission: &Mission,
    world: &GridMap,
    params: &FootstepParams,
    options: &PlanOptions,
) -> Result<MotionPlan, Vec<Diagnostic>> {
    let out = plan_mission_detailed(mission, world, params, options);
    if out.diagnostics.iter().any(Diagnostic::is_error) { Err(out.diagnostics) } else { Ok(out.plan) }
}

/// Plan a whole mission, statement by statement, stopping at the first statement that fails.
pub fn plan_mission_detailed(
    mission: &Mission,
    world: &GridMap,
    params: &FootstepParams,
    options: &PlanOptions,
) -> PlanOutcome {
    let mut outcome = PlanOutcome {
        plan: MotionPlan {
            start: [zero_hold(Foot::Left), zero_hold(Foot::Right)],
            actions: vec![],
            navigation: vec![],
        },
        diagnostics: vec![],
        navigations: vec![],
    };
    if let Err(e) = params.validate() {
        outcome.diagnostics.push(Diagnostic::error("E0412", e, mission.robot_span, "robot"));
        return outcome;
    }
    let model = match TransitionModel::stdlib(&mission.robot) {
        Ok(m) => m,
        Err(e) => {
            outcome.diagnostics.push(
                Diagnostic::error(
                    "E0412",
                    format!("transition model for `{}`: {e}", mission.robot),
                    mission.robot_span,
                    "this robot",
                )
                .with_help("the stdlib ships `transitions/<robot>.toml` for each robot"),
            );
            return outcome;
        }
    };
    // The approach table depends on the model and the options only: a mission that navigates
    // builds it beside the terrain's precomputation instead of at its first `navigate`.
    let navigates = mission.statements.iter().any(|st| matches!(st.motion, Motion::Navigate { .. }));
    let (terrain, approach) = std::thread::scope(|s| {
        let table = navigates.then(|| s.spawn(|| ApproachTable::for_options(&model, options)));
        let terrain = planning_terrain(world, params);
        (terrain, table.map(|t| t.join().expect("the approach table does not panic")))
    });
    let ctx = Ctx { terrain: &terrain, params, model: &model, options, approach };
    // The start stance: feet side by side at the start pose, the gait's stance width apart.
    let s = mission.start;
    let width = if mission.gait.step_width > 0.0 { mission.gait.step_width } else { params.stance_width };
    let (sn, cs) = s.yaw.sin_cos();
    let mut stance = [Foot::Left, Foot::Right].map(|foot| {
        let side = if foot == Foot::Left { 0.5 } else { -0.5 };
        Foothold { foot, x: s.x - sn * side * width, y: s.y + cs * side * width, z: 0.0, yaw: s.yaw }
    });
    for hold in stance.iter_mut() {
        match foothold_height(&terrain, params, hold.foot, hold.x, hold.y, hold.yaw) {
            Ok(z) => hold.z = z as f64 / 1000.0,
            Err(r) => {
                let foot = if hold.foot == Foot::Left { "left" } else { "right" };
                outcome.diagnostics.push(
                    Diagnostic::error(
                        "E0403",
                        format!("start pose invalid: the {foot} foot: {}", r.describe(params)),
                        mission.span,
                        "this mission's start pose",
                    )
                    .with_help("choose a start pose where both feet stand on free, flat ground"),
                );
                outcome.plan.start = stance;
                return outcome;
            }
        }
    }
    outcome.plan.start = stance;
    for (index, st) in mission.statements.iter().enumerate() {
        let r = Lowering { ctx: &ctx, stance: &mut stance, out: &mut outcome, index, span: st.span }.statement(st);
        if let Err(d) = r {
            outcome.diagnostics.push(with_trace(d, st));
            break;
        }
    }
    outcome
}

/// Half width of the swing corridor plus a cell: the radius of the terrain's swing window.
pub fn swing_radius(params: &FootstepParams, resolution: f64) -> f64 {
    params.sole_inner.max(params.sole_outer) + resolution
}

/// The per-map precomputation the planner works on, as `plan_mission` makes it.
pub fn planning_terrain<'a>(map: &'a GridMap, params: &FootstepParams) -> Terrain<'a> {
    let radius = super::validity::check_radius(params, map.resolution);
    Terrain::new(map, radius, swing_radius(params, map.resolution), params.flatness)
}

fn zero_hold(foot: Foot) -> Foothold {
    Foothold { foot, x: 0.0, y: 0.0, z: 0.0, yaw: 0.0 }
}

fn with_trace(mut d: Diagnostic, st: &Statement) -> Diagnostic {
    for call in st.trace.iter().rev() {
        d = d.with_related(*call, "expanded from here");
    }
    d
}

struct Ctx<'a> {
    terrain: &'a Terrain<'a>,
    params: &'a FootstepParams,
    model: &'a TransitionModel,
    options: &'a PlanOptions,
    /// Built with the terrain when the mission navigates (it depends only on the model and the
    /// options).
    approach: Option<ApproachTable>,
}

fn idx(foot: Foot) -> usize {
    if foot == Foot::Left { 0 } else { 1 }
}

fn other(foot: Foot) -> Foot {
    if foot == Foot::Left { Foot::Right } else { Foot::Left }
}

/// Why a requested step cannot be made.
enum StepError {
    Map(Reject),
    Reach { x: f64, y: f64, yaw: f64 },
}

/// Whether something higher than `f`'s surface lies within [`EDGE_NEAR_LIFT_OFF`] of its sole:
/// the foothold check with that margin instead of the planner's clearance refuses it.
fn edge_near(ctx: &Ctx, f: &Foothold) -> bool {
    let wide = FootstepParams { clearance: ctx.params.clearance.max(EDGE_NEAR_LIFT_OFF), ..ctx.params.clone() };
    foothold_height(ctx.terrain, &wide, f.foot, f.x, f.y, f.yaw).is_err()
}

/// Check a step of `foot` to `(x, y, yaw)` from the current stance: a valid foothold, the soles
/// apart, the rise, the swing, and the placement inside the reachable area of the model.
fn check_step(
    ctx: &Ctx,
    stance: &[Foothold; 2],
    foot: Foot,
    x: f64,
    y: f64,
    yaw: f64,
) -> Result<(Foothold, f64), StepError> {
    let p = ctx.params;
    let support = stance[idx(other(foot))];
    let from = stance[idx(foot)];
    let z = foothold_height(ctx.terrain, p, foot, x, y, yaw).map_err(StepError::Map)?;
    let a = SoleRect::new(p, support.foot, support.x, support.y, support.yaw);
    let b = SoleRect::new(p, foot, x, y, yaw);
    if soles_too_close(&a, &b, p.foot_gap) {
        return Err(StepError::Map(Reject::FeetOverlap));
    }
    let rise = z as f64 / 1000.0 - support.z;
    if rise.abs() > p.step_height + 1e-9 {
        return Err(StepError::Map(Reject::Rise { rise }));
    }
    // The placement in the support frame, in the left-foot convention.
    let (s, c) = support.yaw.sin_cos();
    let (dx, dy) = (x - support.x, y - support.y);
    let (lx, mut ly) = (c * dx + s * dy, -s * dx + c * dy);
    let mut dyaw = wrap(yaw - support.yaw);
    if foot == Foot::Right {
        ly = -ly;
        dyaw = -dyaw;
    }
    let step_change = rise.abs() * 1000.0 > ctx.terrain.tol_mm as f64;
    if !ctx.model.reachable.contains(lx, ly, dyaw, step_change)
        || lx.hypot(ly) > p.max_step_length.hypot(p.max_step_width)
    {
        return Err(StepError::Reach { x: lx, y: ly, yaw: dyaw });
    }
    let zt = crate::world::mm(from.z.max(z as f64 / 1000.0));
    let high = swing_clearance_swept(ctx.terrain, p, foot, (from.x, from.y, from.yaw), (x, y, yaw), zt)
        .map_err(StepError::Map)?;
    Ok((Foothold { foot, x, y, z: z as f64 / 1000.0, yaw }, high as f64 / 1000.0))
}

fn foot_name(foot: Foot) -> &'static str {
    if foot == Foot::Left { "left" } else { "right" }
}

fn midpoint(stance: &[Foothold; 2]) -> (f64, f64) {
    ((stance[0].x + stance[1].x) / 2.0, (stance[0].y + stance[1].y) / 2.0)
}

/// A surface along the heading line: starts at `start` (m from the stance midpoint) at height `z`.
#[derive(Clone, Copy, Debug)]
struct Level {
    start: f64,
    end: f64,
    z: f64,
}

/// One statement being lowered: the stance it moves, where its steps go and the span a failure
/// points at.
struct Lowering<'a> {
    ctx: &'a Ctx<'a>,
    stance: &'a mut [Foothold; 2],
    out: &'a mut PlanOutcome,
    index: usize,
    span: Span,
}

impl Lowering<'_> {
    fn statement(&mut self, st: &Statement) -> Result<(), Diagnostic> {
        match &st.motion {
            Motion::Stand { duration } => {
                self.out
                    .plan
                    .actions
                    .push(PlannedAction { action: Action::Stand { duration: *duration }, statement: self.index });
                Ok(())
            }
            Motion::Kick { foot, strength, direction } => {
                self.out.plan.actions.push(PlannedAction {
                    action: Action::Kick { foot: *foot, strength: *strength, direction: *direction },
                    statement: self.index,
                });
                Ok(())
            }
            Motion::Walk { distance, direction } => self.walk(*distance, *direction, st.gait.step_length, "walk"),
            Motion::Turn { angle } => self.turn(*angle, st.gait.max_turn_per_step),
            Motion::Sidestep { distance } => self.sidestep(*distance),
            Motion::Stairs { up, steps } => self.climb(*up, Some(*steps), st.gait.step_length),
            Motion::Platform { up } => self.climb(*up, None, st.gait.step_length),
            Motion::Navigate { goal, planner, deadline } => {
                let deadline = deadline.unwrap_or(self.ctx.options.default_deadline);
                let nav = navigate(
                    self.ctx.terrain,
                    self.ctx.params,
                    self.ctx.model,
                    self.ctx.approach.as_ref(),
                    self.ctx.options,
                    *self.stance,
                    *goal,
                    *planner,
                    deadline,
                    self.index,
                    self.span,
                );
                for &(hold, high) in &nav.steps {
                    self.record_step(hold, high);
                }
                self.out.plan.navigation.push(nav.report.clone());
                let failure = nav.failure.clone();
                self.out.navigations.push((self.index, nav));
                match failure {
                    Some(d) => Err(d),
                    None => Ok(()),
                }
            }
        }
    }

    /// Record a checked step of `to.foot` to `to`, whose swing's highest terrain is `high`.
    fn record_step(&mut self, to: Foothold, high: f64) {
        let from = std::mem::replace(&mut self.stance[idx(to.foot)], to);
        let edge_near_lift_off = edge_near(self.ctx, &from);
        self.out.plan.actions.push(PlannedAction {
            action: Action::Step { to, obstacle_height: high, edge_near_lift_off },
            statement: self.index,
        });
    }

    /// Make a step (checked) and record it.
    fn step(&mut self, what: &str, foot: Foot, target: (f64, f64, f64)) -> Result<(), Diagnostic> {
        match check_step(self.ctx, self.stance, foot, target.0, target.1, target.2) {
            Ok((hold, high)) => {
                self.record_step(hold, high);
                Ok(())
            }
            Err(StepError::Map(r)) => {
                let code = if matches!(r, Reject::Rise { .. }) { "E0405" } else { "E0409" };
                Err(Diagnostic::error(
                    code,
                    format!(
                        "{what}: the step of the {} foot to ({:.2} m, {:.2} m) does not fit: {}",
                        foot_name(foot),
                        target.0,
                        target.1,
                        r.describe(self.ctx.params)
                    ),
                    self.span,
                    "this statement",
                )
                .with_help("steps are never shortened or moved; change the statement or the map"))
            }
            Err(StepError::Reach { x, y, yaw }) => {
                // Past the area's front or back edge: say how far a step reaches that way.
                let r = &self.ctx.model.reachable;
                let help = if x < r.min_forward {
                    format!(
                        "the robot reaches {:.2} m per step backward: use `with step_length {:.2} m` or less, or \
                         turn around and walk forward",
                        -r.min_forward, -r.min_forward
                    )
                } else if x > r.max_forward {
                    format!("the robot reaches {:.2} m per step forward: use a shorter step_length", r.max_forward)
                } else {
                    "use a shorter step_length, a smaller turn per step, or split the motion".to_string()
                };
                Err(Diagnostic::error(
                "E0410",
                format!(
                    "{what}: the {} foot would land {:.2} m ahead, {:.2} m aside and turned {:.0}° from the support foot, outside the robot's reachable area",
                    foot_name(foot),
                    x,
                    y,
                    yaw.to_degrees()
                ),
                self.span,
                "this statement",
            )
            .with_help(help))
            }
        }
    }

    /// Walk `distance` along `direction` (relative to the heading) in equal steps no longer than
    /// `step_length`. Along the heading the feet alternate, leading with the left, and the last
    /// step closes the stance. With a sideways share they move in pairs, as in a side step
    /// ([`Lowering::in_pairs`]): alternating feet would cross over, or stretch the stance wider
    /// than the legs can hold.
    fn walk(&mut self, distance: f64, direction: f64, step_length: f64, what: &str) -> Result<(), Diagnostic> {
        if distance.abs() < 1e-9 {
            return Ok(());
        }
        if !(step_length > 0.0 && distance.is_finite() && direction.is_finite()) {
            return Err(Diagnostic::error(
                "E0410",
                format!("{what}: the step length must be positive"),
                self.span,
                "this statement",
            ));
        }
        let (distance, direction) =
            if distance < 0.0 { (-distance, direction + std::f64::consts::PI) } else { (distance, direction) };
        if direction.sin().abs() > 1e-9 {
            return self.in_pairs(distance, direction, step_length, what);
        }
        let heading = self.stance[0].yaw;
        let n = (distance / step_length - 1e-9).ceil().max(1.0) as usize;
        let stride = distance / n as f64;
        let (su, cu) = (heading + direction).sin_cos();
        let m0 = midpoint(self.stance);
        let lat = [0, 1].map(|i| (self.stance[i].x - m0.0, self.stance[i].y - m0.1));
        let mut foot = Foot::Left;
        for j in 1..=n + 1 {
            let along = stride * j.min(n) as f64;
            let l = lat[idx(foot)];
            let target = (m0.0 + along * cu + l.0, m0.1 + along * su + l.1, heading);
            self.step(what, foot, target)?;
            foot = other(foot);
        }
        Ok(())
    }

    /// Turn in place about the stance midpoint in equal increments no larger than the gait's (and
    /// the model's) turn per step; each increment: the foot on the turning side, then the other.
    fn turn(&mut self, angle: f64, max_turn: f64) -> Result<(), Diagnostic> {
        if angle.abs() < 1e-9 {
            return Ok(());
        }
        let model_max = self.ctx.model.reachable.max_yaw_deg.to_radians();
        let per = if max_turn > 0.0 { max_turn.min(model_max) } else { model_max };
        let n = (angle.abs() / per - 1e-9).ceil().max(1.0) as usize;
        let inc = angle / n as f64;
        let m0 = midpoint(self.stance);
        let h0 = self.stance[0].yaw;
        let (s0, c0) = h0.sin_cos();
        // Lateral offsets in the stance frame.
        let local = [0, 1].map(|i| {
            let (dx, dy) = (self.stance[i].x - m0.0, self.stance[i].y - m0.1);
            (c0 * dx + s0 * dy, -s0 * dx + c0 * dy)
        });
        let lead = if angle > 0.0 { Foot::Left } else { Foot::Right };
        for j in 1..=n {
            let h = h0 + inc * j as f64;
            let (s, c) = h.sin_cos();
            for foot in [lead, other(lead)] {
                let (lx, ly) = local[idx(foot)];
                let target = (m0.0 + c * lx - s * ly, m0.1 + s * lx + c * ly, h);
                self.step("turn", foot, target)?;
            }
        }
        Ok(())
    }

    /// Step sideways by `distance` (positive to the left).
    fn sidestep(&mut self, distance: f64) -> Result<(), Diagnostic> {
        if distance.abs() < 1e-9 {
            return Ok(());
        }
        let side = std::f64::consts::FRAC_PI_2.copysign(distance);
        self.in_pairs(distance.abs(), side, f64::INFINITY, "sidestep")
    }

    /// Move the stance `distance` along `direction` (relative to the heading, with a sideways
    /// share) in equal pairs of steps: the foot on the side of the motion steps out, the other
    /// follows by the same vector. A pair is no longer than `max_stride`, and its sideways share
    /// no wider than the transition model's widest placement allows (the widest stance `navigate`
    /// uses, and one the gait can shift its weight across: at the robot's full 20 cm lateral reach
    /// the leg left behind would need more ankle roll than the joint has).
    fn in_pairs(&mut self, distance: f64, direction: f64, max_stride: f64, what: &str) -> Result<(), Diagnostic> {
        let width = (self.stance[0].x - self.stance[1].x).hypot(self.stance[0].y - self.stance[1].y);
        let widest = self.ctx.model.placements.iter().map(|p| p.y).fold(0.0, f64::max);
        let max_lateral = widest.min(self.ctx.params.max_step_width);
        let room = max_lateral - width;
        if room <= 1e-3 {
            return Err(Diagnostic::error(
                "E0410",
                format!(
                    "{what}: the stance is already {width:.2} m wide, the robot's lateral reach is {max_lateral:.2} m"
                ),
                self.span,
                "this statement",
            ));
        }
        let per = max_stride.min(room / direction.sin().abs());
        let n = (distance / per - 1e-9).ceil().max(1.0) as usize;
        let d = distance / n as f64;
        let heading = self.stance[0].yaw;
        let (su, cu) = (heading + direction).sin_cos();
        let lead = if direction.sin() > 0.0 { Foot::Left } else { Foot::Right };
        for _ in 0..n {
            for foot in [lead, other(lead)] {
                let f = self.stance[idx(foot)];
                self.step(what, foot, (f.x + d * cu, f.y + d * su, heading))?;
            }
        }
        Ok(())
    }

    /// Climb (or descend) the stairs or platform ahead: walk up to the first edge, then for each
    /// level: the lead foot onto it (heel a margin past its edge), the other foot beside it. On a
    /// tread deeper than the robot's reach the feet first walk to the tread's front.
    fn climb(&mut self, up: bool, steps: Option<u32>, step_length: f64) -> Result<(), Diagnostic> {
        let what = match (steps.is_some(), up) {
            (true, true) => "climb stairs up",
            (true, false) => "climb stairs down",
            (false, true) => "step onto the platform",
            (false, false) => "step off the platform",
        };
        let map = self.ctx.terrain.map;
        let heading = self.stance[0].yaw;
        let (su, cu) = heading.sin_cos();
        let m0 = midpoint(self.stance);
        let z0 = self.stance[0].z.max(self.stance[1].z);
        let tol = self.ctx.params.flatness;
        // The height profile ahead, cut into levels.
        let probe = 2.0;
        // A fifth of a cell: each edge is found within 2 mm (at 1 cm cells), well inside the margin.
        let res = map.resolution.min(0.01) / 5.0;
        let n = (probe / res) as usize;
        let mut levels: Vec<Level> = Vec::new();
        for i in 0..=n {
            let t = i as f64 * res;
            let z = map.height_at(m0.0 + t * cu, m0.1 + t * su);
            match levels.last_mut() {
                Some(l) if (z - l.z).abs() <= tol => l.end = t,
                _ => levels.push(Level { start: t, end: t, z }),
            }
        }
        let wanted = steps.unwrap_or(1) as usize;
        // Levels after the current one, going monotonically up (or down).
        let mut chosen: Vec<Level> = Vec::new();
        let mut last_z = z0;
        for l in levels.iter().skip(1) {
            if chosen.len() == wanted {
                break;
            }
            let rises = if up { l.z > last_z + tol } else { l.z < last_z - tol };
            if !rises {
                break;
            }
            if l.z.abs() > 30.0 {
                break; // a wall or the map edge, not a tread
            }
            chosen.push(*l);
            last_z = l.z;
        }
        if chosen.len() < wanted {
            let found = if chosen.is_empty() { "none".to_string() } else { format!("only {}", chosen.len()) };
            let thing = if steps.is_some() { "stair steps" } else { "a platform edge" };
            return Err(Diagnostic::error(
                "E0411",
                format!(
                    "{what}: expected {wanted} {thing} {} within {probe:.1} m ahead, found {found}",
                    if up { "up" } else { "down" }
                ),
                self.span,
                "this statement",
            )
            .with_help("face the stairs or platform before this statement, or correct the count"));
        }
        let p = self.ctx.params;
        let margin = p.clearance + 0.01;
        // Walk up to the first edge: toe (or, going down, the sole's front) a margin before it.
        let approach = chosen[0].start - p.sole_toe - margin;
        if approach > 0.005 {
            self.walk(approach, 0.0, step_length, what)?;
        } else if approach < -0.005 {
            return Err(Diagnostic::error(
                "E0409",
                format!("{what}: the feet are already {:.2} m past the first edge", -approach),
                self.span,
                "this statement",
            ));
        }
        let m = midpoint(self.stance);
        let lat = [0, 1].map(|i| (self.stance[i].x - m.0, self.stance[i].y - m.1));
        // How far along the heading line the stance midpoint is now.
        let along_now = |stance: &[Foothold; 2]| {
            let m = midpoint(stance);
            (m.0 - m0.0) * cu + (m.1 - m0.1) * su
        };
        let reach = p.max_step_length.min(self.ctx.model.reachable.max_forward);
        for (j, l) in chosen.iter().enumerate() {
            // The heel a margin past the edge, or the middle of a tread too shallow for that.
            let top = j + 1 == chosen.len() && l.end >= probe - res;
            let past_edge = l.start + p.sole_heel + margin;
            let middle = (l.start + l.end) / 2.0 + (p.sole_heel - p.sole_toe) / 2.0;
            let along = if top { past_edge } else { middle.min(past_edge) };
            // A tread deeper than the robot's reach: first walk to the front of the current tread
            // (its toe a margin before the next edge), so the step up is one the leg can make.
            if j > 0 && along - along_now(self.stance) > reach + 1e-9 {
                let front = chosen[j - 1].end + res - p.sole_toe - margin;
                let forward = front - along_now(self.stance);
                if forward > 0.005 {
                    self.walk(forward, 0.0, step_length, what)?;
                }
            }
            let t = along - along_now(self.stance);
            let m = midpoint(self.stance);
            let lead = if j % 2 == 0 { Foot::Left } else { Foot::Right };
            for foot in [lead, other(lead)] {
                let o = lat[idx(foot)];
                let target = (m.0 + t * cu + o.0, m.1 + t * su + o.1, heading);
                self.step(what, foot, target)?;
            }
        }
        Ok(())
    }
}
