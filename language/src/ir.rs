//! The checked mission: what the language hands to the compiler.
//!
//! Every name is resolved, every routine call and `repeat` is expanded in order, and every
//! physical value is an SI `f64` (m, rad, s, fractions for `%`). Each statement keeps the span
//! of its source line plus the call sites it was expanded through, so a violation found deep in
//! the compiler points at the mission line behind it.
//!
//! Frames: the world frame is right-handed, z up (ROS REP 103). Map coordinates are world
//! coordinates. Angles are counter-clockwise positive about +z; `yaw` 0 faces +x.

use crate::source::Span;
use serde::Serialize;

/// A planar pose in the world frame (m, m, rad).
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize)]
pub struct Pose2 {
    pub x: f64,
    pub y: f64,
    pub yaw: f64,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize)]
pub enum Foot {
    Left,
    Right,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
pub enum SoleMode {
    /// Heel strike and toe-off: the paper's "natural sole orientation" (Fig. 5).
    HeelToe,
    /// Soles kept parallel to the ground (Fig. 4).
    Level,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
pub enum PlannerChoice {
    AStar,
    Rrt,
    /// A* first; switch to RRT when A* stagnates.
    Auto,
}

/// Gait parameters in effect for a statement (preset + mission overrides + `with` overrides).
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Gait {
    /// Preset name, e.g. `natural`.
    pub preset: String,
    /// Forward step length (m). Tab. 1: 0.16 m.
    pub step_length: f64,
    /// Lateral distance between the feet centres in stance (m).
    pub step_width: f64,
    /// Walking cycle: one single plus one double support (s). Tab. 1: 2 s.
    pub cycle: f64,
    /// Single-support duration (s). Tab. 1: 1.4 s.
    pub single_support: f64,
    /// Double-support duration (s). Tab. 1: 0.6 s.
    pub double_support: f64,
    /// Swing foot lift above the higher of the two footholds (m).
    pub foot_lift: f64,
    pub sole_mode: SoleMode,
    /// Required distance of the ZMP from the support polygon's edge (m).
    pub zmp_margin: f64,
    /// Largest yaw change per step when turning (rad).
    pub max_turn_per_step: f64,
    /// Swing the arms against the legs (true) or hold them (false).
    pub arm_swing: bool,
    /// Where the preset (or the last override) was written.
    pub span: Span,
}

/// A map declared in the mission (or loaded from a map_server file).
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct MapDecl {
    pub name: String,
    /// Extent along x and y (m). For a map file, the file's extent.
    pub size: [f64; 2],
    /// Cell size (m).
    pub resolution: f64,
    /// World position of the map's lower-left corner (m).
    pub origin: [f64; 2],
    pub features: Vec<Feature>,
    /// A ROS map_server map the grid is loaded from, if any; features are drawn on top.
    pub file: Option<MapFile>,
    pub span: Span,
}

#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct MapFile {
    /// Absolute path of the map_server YAML.
    pub yaml: std::path::PathBuf,
    /// Optional height layer: a PGM of the same size, 0..255 mapped to 0..`max_height`.
    pub heights: Option<std::path::PathBuf>,
    /// Height that an occupied cell (or a white height pixel) stands for (m).
    pub max_height: f64,
    pub span: Span,
}

#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Feature {
    pub kind: FeatureKind,
    pub span: Span,
}

/// Map features. Centres and sizes are in metres, yaw in radians, heights above the floor.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub enum FeatureKind {
    /// An obstacle the robot must not stand on.
    Box { center: [f64; 2], size: [f64; 2], yaw: f64, height: f64 },
    /// A low, thin obstacle; can be stepped over when lower than the step-over height.
    Strip { center: [f64; 2], size: [f64; 2], yaw: f64, height: f64 },
    /// An obstacle with a polygonal footprint (counter-clockwise vertices).
    Polygon { points: Vec<[f64; 2]>, height: f64 },
    /// A flat top the robot may stand on.
    Platform { center: [f64; 2], size: [f64; 2], yaw: f64, height: f64 },
    /// A flight of `steps` steps; `at` is the middle of the first riser's bottom edge, the flight
    /// climbs towards `facing`. Each step is `tread` deep and `rise` high.
    Stairs { at: [f64; 2], facing: f64, steps: u32, rise: f64, tread: f64, width: f64 },
}

/// One motion, after expansion. `span` is the statement as written; `trace` lists the call
/// sites (routine calls, `repeat`) it was expanded through, outermost first.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Statement {
    pub motion: Motion,
    pub gait: Gait,
    pub span: Span,
    pub trace: Vec<Span>,
}

#[derive(Clone, Debug, PartialEq, Serialize)]
pub enum Motion {
    /// Stand still in double support (s).
    Stand { duration: f64 },
    /// Walk `distance` (m) along `direction` (rad, relative to the current heading: 0 forward, π backward).
    Walk { distance: f64, direction: f64 },
    /// Turn in place by `angle` (rad, + counter-clockwise = left).
    Turn { angle: f64 },
    /// Step sideways by `distance` (m, + = left).
    Sidestep { distance: f64 },
    /// Climb `steps` stairs of the flight ahead (up) or descend them (down).
    Stairs { up: bool, steps: u32 },
    /// Step onto (up) or off (down) the platform ahead.
    Platform { up: bool },
    /// Kick with `foot`; `strength` in 0..=1 sets the foot speed; `direction` is a world yaw (rad).
    Kick { foot: Foot, strength: f64, direction: f64 },
    /// Plan footsteps to `goal`; `deadline` (s) bounds the planning time.
    Navigate { goal: Pose2, planner: PlannerChoice, deadline: Option<f64> },
}

/// A checked mission, ready for the compiler.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Mission {
    pub name: String,
    /// Robot module name, e.g. `thbip2` (the compiler loads `stdlib/robots/<name>/`).
    pub robot: String,
    pub robot_span: Span,
    pub map: Option<MapDecl>,
    pub start: Pose2,
    /// The gait in effect at the start of the mission.
    pub gait: Gait,
    pub statements: Vec<Statement>,
    pub span: Span,
}

/// Everything a checked file declares that the compiler needs.
#[derive(Clone, Debug, Default, PartialEq, Serialize)]
pub struct Program {
    pub missions: Vec<Mission>,
}
