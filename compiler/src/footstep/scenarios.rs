//! The four planning scenarios of the benchmark (in the spirit of the seed paper's Figs. 12–15):
//! 5 m × 5 m at 0.01 m, start (0.5 m, 2.5 m) and goal (4.5 m, 2.5 m), both facing +x, 4 m apart.
//! Also small helpers that build checked missions directly (for tests, benches and pictures).

use language::Span;
use language::ir::{Feature, FeatureKind, Gait, MapDecl, Mission, Motion, PlannerChoice, Pose2, SoleMode, Statement};

pub const SCENARIOS: [&str; 4] = ["strips", "platforms", "narrow", "minimum"];

pub const START: Pose2 = Pose2 { x: 0.5, y: 2.5, yaw: 0.0 };
pub const GOAL: Pose2 = Pose2 { x: 4.5, y: 2.5, yaw: 0.0 };

fn rect(kind: &str, cx: f64, cy: f64, sx: f64, sy: f64, yaw: f64, h: f64) -> Feature {
    let (center, size, height) = ([cx, cy], [sx, sy], h);
    let kind = match kind {
        "box" => FeatureKind::Box { center, size, yaw, height },
        "strip" => FeatureKind::Strip { center, size, yaw, height },
        _ => FeatureKind::Platform { center, size, yaw, height },
    };
    Feature { kind, span: Span::default() }
}

/// A map declaration of `size` at `resolution` with `features`.
pub fn map_decl(name: &str, size: [f64; 2], resolution: f64, features: Vec<Feature>) -> MapDecl {
    MapDecl { name: name.into(), size, resolution, origin: [0.0, 0.0], features, file: None, span: Span::default() }
}

/// The scenario map `name` (one of [`SCENARIOS`]).
pub fn scenario(name: &str) -> Option<MapDecl> {
    let f = match name {
        // Low strips (2–3 cm, under the 3 cm step-over height) scattered across the route, a few
        // boxes among them.
        "strips" => vec![
            rect("strip", 1.2, 2.5, 0.04, 1.2, 0.0, 0.03),
            rect("strip", 1.7, 2.2, 0.05, 0.8, 0.4, 0.02),
            rect("strip", 2.2, 2.8, 0.03, 1.0, -0.3, 0.03),
            rect("strip", 2.7, 2.4, 0.04, 1.4, 0.0, 0.025),
            rect("strip", 3.2, 2.6, 0.05, 0.9, 0.6, 0.03),
            rect("strip", 3.7, 2.5, 0.04, 1.2, 0.0, 0.02),
            rect("box", 2.0, 3.4, 0.4, 0.4, 0.0, 0.3),
            rect("box", 3.0, 1.6, 0.5, 0.3, 0.3, 0.3),
            rect("box", 2.5, 2.0, 0.2, 0.2, 0.0, 0.3),
        ],
        // Walls leave a 2 m wide band whose floor is a row of platforms 4, 8 and 4 cm high.
        "platforms" => vec![
            rect("box", 2.5, 0.7, 2.6, 1.4, 0.0, 0.5),
            rect("box", 2.5, 4.3, 2.6, 1.4, 0.0, 0.5),
            rect("platform", 1.75, 2.5, 0.7, 2.2, 0.0, 0.04),
            rect("platform", 2.5, 2.5, 0.8, 2.2, 0.0, 0.08),
            rect("platform", 3.25, 2.5, 0.7, 2.2, 0.0, 0.04),
        ],
        // A wall across the map with one 0.40 m gap, 1 m off the straight line.
        "narrow" => vec![rect("box", 2.5, 1.65, 0.2, 3.3, 0.0, 0.5), rect("box", 2.5, 4.35, 0.2, 1.3, 0.0, 0.5)],
        // A cup open toward the start: walking straight at the goal leads into it.
        "minimum" => vec![
            rect("box", 3.0, 2.5, 0.2, 2.2, 0.0, 0.5),
            rect("box", 2.3, 1.5, 1.4, 0.2, 0.0, 0.5),
            rect("box", 2.3, 3.5, 1.4, 0.2, 0.0, 0.5),
        ],
        _ => return None,
    };
    Some(map_decl(name, [5.0, 5.0], 0.01, f))
}

/// The `natural` gait's figures (Tab. 1), as the language would hand them over.
pub fn default_gait() -> Gait {
    Gait {
        preset: "natural".into(),
        step_length: 0.16,
        step_width: 0.10,
        cycle: 2.0,
        single_support: 1.4,
        double_support: 0.6,
        foot_lift: 0.04,
        sole_mode: SoleMode::HeelToe,
        zmp_margin: 0.01,
        max_turn_per_step: 0.25,
        arm_swing: true,
        span: Span::default(),
    }
}

/// A statement with the default gait and a span made from its index (so tests can tell
/// statements apart in diagnostics).
pub fn statement(i: u32, motion: Motion) -> Statement {
    Statement {
        motion,
        gait: default_gait(),
        span: Span { file: Default::default(), start: i * 10, end: i * 10 + 5 },
        trace: vec![],
    }
}

/// A checked mission on `map` from `start` running `motions` in order.
pub fn mission(map: Option<MapDecl>, start: Pose2, motions: Vec<Motion>) -> Mission {
    Mission {
        name: "test".into(),
        robot: "thbip2".into(),
        robot_span: Span::default(),
        map,
        start,
        gait: default_gait(),
        statements: motions.into_iter().enumerate().map(|(i, m)| statement(i as u32, m)).collect(),
        span: Span { file: Default::default(), start: 1000, end: 1001 },
    }
}

/// A navigate motion.
pub fn nav(goal: Pose2, planner: PlannerChoice, deadline: f64) -> Motion {
    Motion::Navigate { goal, planner, deadline: Some(deadline) }
}
