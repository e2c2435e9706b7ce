//! Shared fixtures of the gait tests and benchmark: a checked mission and a footstep plan built
//! by hand (so the gait is tested independently of the parser and the planner).
#![allow(dead_code)]

use compiler::plan::{Action, Foot, Foothold, MotionPlan, PlannedAction};
use language::ir::{Gait, Mission, Motion, Pose2, Statement};
use language::{SourceDb, Span};

/// The paper's Tab. 1 gait: the planner scenarios' gait with the stdlib `natural` preset's foot
/// lift (3 cm) and a 0.35 rad turn per step.
pub fn tab1(span: Span) -> Gait {
    Gait { foot_lift: 0.03, max_turn_per_step: 0.35, span, ..compiler::footstep::scenarios::default_gait() }
}

pub struct Fixture {
    pub db: SourceDb,
    pub mission: Mission,
    pub plan: MotionPlan,
}

/// A straight walk of `steps` steps of `step` m (the last step brings the feet together), in a
/// mission whose source has one line per statement.
pub fn straight_walk(steps: usize, step: f64, gait: impl Fn(Span) -> Gait) -> Fixture {
    let mut db = SourceDb::new();
    let text = format!(
        "use robot thbip2\nuse gait natural\nmission test start (0 m, 0 m) facing 0 deg {{\n  walk {:.2} m\n  stand 1 s\n}}\n",
        steps as f64 * step
    );
    let file = db.add("test.walk", text.clone());
    let line_span = |needle: &str| {
        let start = text.find(needle).expect("needle");
        Span::new(file, start, start + needle.len())
    };
    let walk_span = line_span(&format!("walk {:.2} m", steps as f64 * step));
    let stand_span = line_span("stand 1 s");
    let g = gait(line_span("use gait natural"));
    let mission = Mission {
        name: "test".into(),
        robot: "thbip2".into(),
        robot_span: line_span("use robot thbip2"),
        map: None,
        start: Pose2::default(),
        gait: g.clone(),
        statements: vec![
            Statement {
                motion: Motion::Walk { distance: steps as f64 * step, direction: 0.0 },
                gait: g.clone(),
                span: walk_span,
                trace: vec![],
            },
            Statement { motion: Motion::Stand { duration: 1.0 }, gait: g.clone(), span: stand_span, trace: vec![] },
        ],
        span: line_span("mission test"),
    };
    let half = g.step_width / 2.0;
    let start = [
        Foothold { foot: Foot::Left, x: 0.0, y: half, z: 0.0, yaw: 0.0 },
        Foothold { foot: Foot::Right, x: 0.0, y: -half, z: 0.0, yaw: 0.0 },
    ];
    let mut actions = Vec::new();
    let mut x = [0.0, 0.0];
    for i in 0..steps {
        let foot = if i % 2 == 0 { Foot::Left } else { Foot::Right };
        let fi = i % 2;
        // Alternate feet; each step moves the swing foot `step` ahead of the stance foot,
        // the first step only half a step ahead... i.e. steady state: `2·step` per swing.
        let target = if i == 0 { step } else { x[1 - fi] + step };
        x[fi] = target;
        let y = if foot == Foot::Left { half } else { -half };
        actions.push(PlannedAction {
            action: Action::Step {
                to: Foothold { foot, x: target, y, z: 0.0, yaw: 0.0 },
                obstacle_height: 0.0,
                edge_near_lift_off: false,
            },
            statement: 0,
        });
    }
    // Close the stance: the trailing foot comes beside the leading one.
    let lead = if x[0] >= x[1] { 0 } else { 1 };
    let trail = 1 - lead;
    let foot = if trail == 0 { Foot::Left } else { Foot::Right };
    let y = if foot == Foot::Left { half } else { -half };
    actions.push(PlannedAction {
        action: Action::Step {
            to: Foothold { foot, x: x[lead], y, z: 0.0, yaw: 0.0 },
            obstacle_height: 0.0,
            edge_near_lift_off: false,
        },
        statement: 0,
    });
    actions.push(PlannedAction { action: Action::Stand { duration: 1.0 }, statement: 1 });
    Fixture { db, mission, plan: MotionPlan { start, actions, navigation: vec![] } }
}

/// A walk over uneven ground: the feet alternate (left first) onto the footholds `(x, z)` (ankle
/// point x along the x axis, support height z; `z` also for the other foot's closing step), then
/// the trailing foot closes beside the last one. Each step's obstacle height is the higher of its
/// two surfaces. Statement 0 is the walk, statement 1 a one-second stand.
pub fn terrain_walk(footholds: &[(f64, f64)], gait: impl Fn(Span) -> Gait) -> Fixture {
    let mut fx = straight_walk(footholds.len(), 0.16, gait);
    let half = fx.mission.gait.step_width / 2.0;
    let mut current = fx.plan.start;
    let mut actions = Vec::new();
    let mut step = |foot: Foot, x: f64, z: f64, current: &mut [Foothold; 2]| {
        let i = if foot == Foot::Left { 0 } else { 1 };
        let y = if foot == Foot::Left { half } else { -half };
        let to = Foothold { foot, x, y, z, yaw: 0.0 };
        let obstacle_height = current[i].z.max(z);
        actions.push(PlannedAction {
            action: Action::Step { to, obstacle_height, edge_near_lift_off: false },
            statement: 0,
        });
        current[i] = to;
    };
    for (i, &(x, z)) in footholds.iter().enumerate() {
        step(if i % 2 == 0 { Foot::Left } else { Foot::Right }, x, z, &mut current);
    }
    let lead = if current[0].x >= current[1].x { 0 } else { 1 };
    let trail_foot = if lead == 0 { Foot::Right } else { Foot::Left };
    let (x, z) = (current[lead].x, current[lead].z);
    step(trail_foot, x, z, &mut current);
    actions.push(PlannedAction { action: Action::Stand { duration: 1.0 }, statement: 1 });
    fx.plan.actions = actions;
    fx
}
