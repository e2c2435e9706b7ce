//! Footstep planning (seed paper, Section V): the compound transition model, footstep validity
//! on height maps, anytime A* (ARA*), RRT, and the lowering of every mission statement into
//! footsteps.
//!
//! Entry point: [`plan_mission`] (or [`plan_mission_detailed`] for partial plans and pictures).
//! Module map: [`params`] robot numbers and options, [`model`] the transition model and its
//! dynamic calling, [`validity`] footholds and swings, [`heuristic`] the goal-distance bound, [`approach`] and [`facing`] the free-space bounds,
//! [`search`] the footstep graph and ARA* (its OPEN list: [`open_list`]), [`rrt`] the RRT, [`polish`] a cheaper finish, [`navigate`] one `navigate`
//! statement, [`diagnose`] naming the blocking constraint, [`lower`] statements → plan, [`svg`]
//! the plan picture.

pub mod approach;
pub mod climb;
pub mod diagnose;
pub mod facing;
pub mod heuristic;
pub mod lower;
pub mod model;
pub mod navigate;
pub mod open_list;
pub mod params;
pub mod polish;
pub mod rrt;
pub mod scenarios;
pub mod search;
pub mod svg;
pub mod validity;

pub use lower::{PlanOutcome, plan_mission, plan_mission_detailed};
pub use model::TransitionModel;
pub use params::{Budget, FootstepParams, PlanOptions, StepCosts};
pub use svg::plot_plan_svg;
