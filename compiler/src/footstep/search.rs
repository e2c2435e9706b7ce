//! The footstep graph and anytime A* (ARA*, Likhachev et al. 2003) over it.
//!
//! A state is the pair (support foothold `F`, the other foot `G` that swings next), encoded as
//! `F` on the lattice plus the placement that put `F` down relative to `G`. Successors place the
//! swing foot at `F ⊕ t` for the placements the dynamic calling picks ([`super::model::escalate`]);
//! a successor exists when the step is valid ([`super::validity`]). Pairs make the search exact:
//! the swing check of the next step depends on `G`.
//!
//! Costs are integers: `step + |N − G|` (mm of swing) `+ turn · |Δheading bins| + height · |Δz|
//! (cm) + near-obstacle penalty`. The heuristic bounds each foot's remaining swing length by the
//! goal distance ([`super::heuristic`]), the number of steps by those distances over the longest
//! swing and by the heading error over the largest turn, so it never over-estimates.
//!
//! The goal region: the last step is the feet-together placement, with the stance midpoint
//! within `goal_tolerance` of the goal and the heading within `goal_yaw_tolerance`: the plan
//! ends with the feet side by side, and needs no shuffle steps.
//!
//! Ties are broken by `f`, then lower `h`, then creation order: the same input gives the same
//! plan. Memory: one node (~72 B) plus one index entry (~24 B) per generated state.

use super::heuristic::DistanceToGoal;
use super::model::{TransitionModel, escalate};
use super::params::{FootstepParams, PlanOptions};
use super::validity::{Reject, SoleRect, foothold_height, soles_too_close, swing_clearance};
use crate::plan::Foothold;
use crate::world::terrain::Terrain;
use language::ir::{Foot, Pose2};
use std::cmp::Reverse;
use std::collections::{BinaryHeap, HashMap};
use std::hash::{BuildHasherDefault, Hasher};
use std::time::Instant;

/// A small deterministic hasher (FxHash) for lattice keys.
#[derive(Default)]
pub struct FxHasher(u64);

impl Hasher for FxHasher {
    fn finish(&self) -> u64 {
        self.0
    }
    fn write(&mut self, bytes: &[u8]) {
        for b in bytes {
            self.write_u64(*b as u64);
        }
    }
    fn write_u64(&mut self, v: u64) {
        self.0 = (self.0.rotate_left(5) ^ v).wrapping_mul(0x51_7c_c1_b7_27_22_0a_95);
    }
    fn write_u32(&mut self, v: u32) {
        self.write_u64(v as u64)
    }
    fn write_i32(&mut self, v: i32) {
        self.write_u64(v as u32 as u64)
    }
    fn write_u16(&mut self, v: u16) {
        self.write_u64(v as u64)
    }
    fn write_u8(&mut self, v: u8) {
        self.write_u64(v as u64)
    }
}

pub type FxMap<K, V> = HashMap<K, V, BuildHasherDefault<FxHasher>>;

/// Placement index of a root state (its `G` is the given start foot, not a lattice placement).
pub const ROOT: u8 = u8::MAX;
pub const NONE: u32 = u32::MAX;

#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct FootKey {
    pub family: u8,
    pub ix: i32,
    pub iy: i32,
    pub k: u16,
    pub left: bool,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct StateKey {
    pub foot: FootKey,
    pub prev: u8,
}

#[derive(Clone, Debug)]
pub struct Node {
    pub key: StateKey,
    /// The support foothold `F` (world).
    pub hold: Foothold,
    pub z_mm: i16,
    pub parent: u32,
    pub g: u64,
    pub h: u64,
    /// Highest terrain under the swing that put `F` down (world z, m).
    pub swing_high: f64,
    pub goal: bool,
    closed_in: u32,
}

/// The lattice frame of one family of states (anchored at a root's support foot).
#[derive(Clone, Copy, Debug)]
struct Frame {
    x: f64,
    y: f64,
    yaw: f64,
}

/// The goal region.
#[derive(Clone, Copy, Debug)]
pub struct Goal {
    pub pose: Pose2,
    pub tolerance: f64,
    pub yaw_tolerance: f64,
}

/// How many candidate steps were refused, by constraint (for failure diagnostics).
#[derive(Clone, Debug, Default)]
pub struct RejectStats {
    pub counts: [u64; 8],
    /// The first rejection of each kind (deterministic), for naming a location.
    pub first: [Option<Reject>; 8],
}

impl RejectStats {
    fn add(&mut self, r: Reject) {
        let i = match r {
            Reject::OffMap { .. } => 0,
            Reject::OnObstacle { .. } => 1,
            Reject::Uneven { .. } => 2,
            Reject::TooClose { .. } => 3,
            Reject::FeetOverlap => 4,
            Reject::Rise { .. } => 5,
            Reject::SwingBlocked { .. } => 6,
            Reject::NoHeightChange => 7,
        };
        self.counts[i] += 1;
        if self.first[i].is_none() {
            self.first[i] = Some(r);
        }
    }
}

/// The footstep graph: nodes generated so far, their index, and what expanding them needs.
pub struct Graph<'a> {
    pub terrain: &'a Terrain<'a>,
    pub params: &'a FootstepParams,
    pub model: &'a TransitionModel,
    pub options: &'a PlanOptions,
    pub heuristic: &'a DistanceToGoal,
    pub goal: Goal,
    frames: Vec<Frame>,
    pub nodes: Vec<Node>,
    index: FxMap<StateKey, u32>,
    feet: FxMap<FootKey, Result<i16, Reject>>,
    /// `[side][heading][placement]`: the two soles keep their gap.
    apart: Vec<bool>,
    /// The start foot `G` of each root family.
    root_other: Vec<Foothold>,
    pub rejects: RejectStats,
    max_swing: f64,
    pub expansions: u64,
}

impl<'a> Graph<'a> {
    pub fn new(
        terrain: &'a Terrain<'a>,
        params: &'a FootstepParams,
        model: &'a TransitionModel,
        options: &'a PlanOptions,
        heuristic: &'a DistanceToGoal,
        goal: Goal,
    ) -> Graph<'a> {
        let n = model.placements.len();
        let bins = model.heading_bins as usize;
        let mut apart = vec![true; 2 * bins * n];
        for side in 0..2 {
            let placing_left = side == 0;
            let (support, swing) = if placing_left { (Foot::Right, Foot::Left) } else { (Foot::Left, Foot::Right) };
            for k in 0..bins {
                for i in 0..n {
                    let (dx, dy) = model.offset(placing_left, k as u32, i);
                    let yaw = k as f64 * model.bin_angle();
                    let a = SoleRect::new(params, support, 0.0, 0.0, yaw);
                    let nyaw = yaw + model.yaw_bins(placing_left, i) as f64 * model.bin_angle();
                    let b = SoleRect::new(params, swing, dx as f64 * model.position, dy as f64 * model.position, nyaw);
                    apart[(side * bins + k) * n + i] = !soles_too_close(&a, &b, params.foot_gap);
                }
            }
        }
        Graph {
            terrain,
            params,
            model,
            options,
            heuristic,
            goal,
            frames: Vec::new(),
            nodes: Vec::new(),
            index: FxMap::default(),
            feet: FxMap::default(),
            apart,
            root_other: Vec::new(),
            rejects: RejectStats::default(),
            max_swing: model.max_swing(),
            expansions: 0,
        }
    }

    /// Add a root state: support `support` (its lattice is anchored here), `other` swings next.
    /// Returns the node, or why the support foothold itself is invalid.
    pub fn add_root(&mut self, support: Foothold, other: Foothold) -> Result<u32, Reject> {
        let family = self.frames.len() as u8;
        self.frames.push(Frame { x: support.x, y: support.y, yaw: support.yaw });
        self.root_other.push(other);
        let z = foothold_height(self.terrain, self.params, support.foot, support.x, support.y, support.yaw)?;
        let key =
            StateKey { foot: FootKey { family, ix: 0, iy: 0, k: 0, left: support.foot == Foot::Left }, prev: ROOT };
        let hold = Foothold { z: z as f64 / 1000.0, ..support };
        let id = self.nodes.len() as u32;
        let h = self.h(&hold, &other, ROOT);
        self.nodes.push(Node {
            key,
            hold,
            z_mm: z,
            parent: NONE,
            g: 0,
            h,
            swing_high: hold.z,
            goal: false,
            closed_in: 0,
        });
        self.index.insert(key, id);
        Ok(id)
    }

    fn world(&self, f: &FootKey) -> (f64, f64, f64) {
        let fr = self.frames[f.family as usize];
        let (s, c) = fr.yaw.sin_cos();
        let (lx, ly) = (f.ix as f64 * self.model.position, f.iy as f64 * self.model.position);
        (fr.x + c * lx - s * ly, fr.y + s * lx + c * ly, fr.yaw + f.k as f64 * self.model.bin_angle())
    }

    /// The other foot `G` of a node (its parent's support, or the root's start foot).
    pub fn other_foot(&self, id: u32) -> Foothold {
        let n = &self.nodes[id as usize];
        if n.parent == NONE { self.root_other[n.key.foot.family as usize] } else { self.nodes[n.parent as usize].hold }
    }

    /// Heuristic of the state with support `f` and swing foot `g` (see the module docs).
    fn h(&self, f: &Foothold, g: &Foothold, prev: u8) -> u64 {
        if self.is_goal(f, g, prev) {
            return 0;
        }
        let c = &self.options.costs;
        let (df, dg) = (
            self.heuristic.foot_lower_bound(f.x, f.y, f.foot == Foot::Left),
            self.heuristic.foot_lower_bound(g.x, g.y, g.foot == Foot::Left),
        );
        if !df.is_finite() || !dg.is_finite() {
            return u64::MAX;
        }
        // g moves first: it needs n_g swings on steps 1, 3, …; f needs n_f on steps 2, 4, ….
        let swings = |d: f64| (d / self.max_swing - 1e-9).ceil().max(0.0) as u64;
        let (ng, nf) = (swings(dg), swings(df));
        let by_g = if ng > 0 { 2 * ng - 1 } else { 0 };
        let by_f = 2 * nf;
        let yaw_err = (wrap(f.yaw - self.goal.pose.yaw).abs() - self.goal.yaw_tolerance).max(0.0);
        let turn_bins = (yaw_err / self.model.bin_angle() - 1e-9).ceil().max(0.0) as u64;
        let by_turn = (turn_bins as f64 / self.model.max_turn_bins().max(1) as f64).ceil() as u64;
        let steps = by_g.max(by_f).max(by_turn).max(1);
        let dist_mm = ((df + dg) * 1000.0).floor().max(0.0) as u64;
        steps * c.step as u64 + dist_mm + turn_bins * c.turn as u64
    }

    fn is_goal(&self, f: &Foothold, g: &Foothold, prev: u8) -> bool {
        if prev as usize != self.model.together {
            return false;
        }
        let (mx, my) = ((f.x + g.x) / 2.0, (f.y + g.y) / 2.0);
        (mx - self.goal.pose.x).hypot(my - self.goal.pose.y) <= self.goal.tolerance
            && wrap(f.yaw - self.goal.pose.yaw).abs() <= self.goal.yaw_tolerance
    }

    fn foothold(&mut self, key: FootKey) -> Result<i16, Reject> {
        if let Some(r) = self.feet.get(&key) {
            return *r;
        }
        let (x, y, yaw) = self.world(&key);
        let foot = if key.left { Foot::Left } else { Foot::Right };
        let r = foothold_height(self.terrain, self.params, foot, x, y, yaw);
        self.feet.insert(key, r);
        r
    }

    /// Expand node `id`: push `(successor, step cost)` into `out` (cleared first).
    pub fn successors(&mut self, id: u32, out: &mut Vec<(u32, u64)>) {
        out.clear();
        self.expansions += 1;
        let node = self.nodes[id as usize].clone();
        let other = self.other_foot(id);
        let f = node.key.foot;
        let placing_left = !f.left;
        let reach = self.model.max_reach();
        let near_goal =
            (node.hold.x - self.goal.pose.x).hypot(node.hold.y - self.goal.pose.y) <= 2.0 * reach + self.goal.tolerance;
        let clear_area = self.terrain.clearance(node.hold.x, node.hold.y)
            >= reach + self.params.sole_radius() + self.params.clearance;
        let (mut tried, mut valid) = (0usize, 0usize);
        let mut start = 0usize;
        for level in 0..4 {
            let end = self.model.set_end[level];
            for i in start..end {
                tried += 1;
                if self.try_step(&node, &other, placing_left, i, false, out) {
                    valid += 1;
                }
            }
            start = end;
            if !escalate(level, valid, tried, clear_area, near_goal) {
                break;
            }
        }
        if !clear_area {
            for i in self.model.set_end[3]..self.model.placements.len() {
                self.try_step(&node, &other, placing_left, i, true, out);
            }
        }
    }

    #[allow(clippy::too_many_arguments)]
    fn try_step(
        &mut self,
        node: &Node,
        other: &Foothold,
        placing_left: bool,
        i: usize,
        step_change: bool,
        out: &mut Vec<(u32, u64)>,
    ) -> bool {
        let f = node.key.foot;
        let bins = self.model.heading_bins as i32;
        let (dx, dy) = self.model.offset(placing_left, f.k as u32, i);
        let dk = self.model.yaw_bins(placing_left, i);
        let nk = FootKey {
            family: f.family,
            ix: f.ix + dx,
            iy: f.iy + dy,
            k: (f.k as i32 + dk).rem_euclid(bins) as u16,
            left: placing_left,
        };
        let n_placements = self.model.placements.len();
        if !self.apart[((if placing_left { 0 } else { 1 }) * bins as usize + f.k as usize) * n_placements + i] {
            self.rejects.add(Reject::FeetOverlap);
            return false;
        }
        let z = match self.foothold(nk) {
            Ok(z) => z,
            Err(r) => {
                self.rejects.add(r);
                return false;
            }
        };
        let tol = self.terrain.tol_mm as i32;
        let rise = z as i32 - node.z_mm as i32;
        if step_change && rise.abs() <= tol {
            return false; // not a rejection: the placement simply does not apply here
        }
        if rise.abs() as f64 / 1000.0 > self.params.step_height + 1e-9 {
            self.rejects.add(Reject::Rise { rise: rise as f64 / 1000.0 });
            return false;
        }
        let (x, y, yaw) = self.world(&nk);
        let g_z = crate::world::mm(other.z);
        let high = match swing_clearance(self.terrain, self.params, (other.x, other.y), (x, y), z.max(g_z)) {
            Ok(h) => h,
            Err(r) => {
                self.rejects.add(r);
                return false;
            }
        };
        let hold =
            Foothold { foot: if placing_left { Foot::Left } else { Foot::Right }, x, y, z: z as f64 / 1000.0, yaw };
        let c = &self.options.costs;
        let swing_mm = ((x - other.x).hypot(y - other.y) * 1000.0).round() as u64;
        let clearance = self.terrain.clearance(x, y) - self.params.sole_radius();
        let near = if clearance < c.near_distance {
            ((1.0 - clearance.max(0.0) / c.near_distance) * c.near_obstacle as f64).round() as u64
        } else {
            0
        };
        let cost = c.step as u64
            + swing_mm
            + c.turn as u64 * dk.unsigned_abs() as u64
            + c.height_per_cm as u64 * (rise.unsigned_abs() as u64).div_ceil(10)
            + near;
        let key = StateKey { foot: nk, prev: i as u8 };
        let succ = match self.index.get(&key) {
            Some(&s) => s,
            None => {
                let h = self.h(&hold, &node.hold, i as u8);
                if h == u64::MAX {
                    return true; // valid but a dead end: no path to the goal from here
                }
                let s = self.nodes.len() as u32;
                let goal = self.is_goal(&hold, &node.hold, i as u8);
                self.nodes.push(Node {
                    key,
                    hold,
                    z_mm: z,
                    parent: NONE,
                    g: u64::MAX,
                    h,
                    swing_high: high as f64 / 1000.0,
                    goal,
                    closed_in: 0,
                });
                self.index.insert(key, s);
                s
            }
        };
        out.push((succ, cost));
        true
    }

    /// Whether a goal shot from `id` is worth trying: its stance midpoint within
    /// [`SHOT_RADIUS`] of the goal.
    pub fn near_goal_for_shot(&self, id: u32) -> bool {
        let (f, g) = (self.nodes[id as usize].hold, self.other_foot(id));
        let (mx, my) = ((f.x + g.x) / 2.0, (f.y + g.y) / 2.0);
        (mx - self.goal.pose.x).hypot(my - self.goal.pose.y) <= SHOT_RADIUS
    }

    /// The footholds from the root to `id` (roots excluded), each with its swing height.
    pub fn path(&self, id: u32) -> Vec<(Foothold, f64)> {
        let mut out = Vec::new();
        let mut cur = id;
        while cur != NONE {
            let n = &self.nodes[cur as usize];
            if n.parent == NONE {
                break;
            }
            out.push((n.hold, n.swing_high));
            cur = n.parent;
        }
        out.reverse();
        out
    }

    /// Bytes held by the graph's nodes and indexes (approximate: capacities times entry sizes).
    pub fn memory_bytes(&self) -> usize {
        self.nodes.capacity() * std::mem::size_of::<Node>()
            + self.index.capacity() * (std::mem::size_of::<(StateKey, u32)>() + 8)
            + self.feet.capacity() * (std::mem::size_of::<(FootKey, Result<i16, Reject>)>() + 8)
    }
}

/// Wrap an angle to (−π, π].
pub fn wrap(a: f64) -> f64 {
    let mut a = a % std::f64::consts::TAU;
    if a > std::f64::consts::PI {
        a -= std::f64::consts::TAU;
    } else if a <= -std::f64::consts::PI {
        a += std::f64::consts::TAU;
    }
    a
}

/// Goal shots start from states this close to the goal (m).
pub const SHOT_RADIUS: f64 = 1.0;

/// How many greedy steps one goal shot may take.
const SHOT_STEPS: usize = 24;

/// A goal shot (cf. the analytic expansion of hybrid A*): from `id`, repeatedly take the model
/// successor that brings the placed foot closest to its own goal foothold (position, then
/// heading at 0.1 m per rad), preferring a goal state, for up to [`SHOT_STEPS`] steps. Every
/// edge on the way is relaxed exactly as an expansion would (g, parent, OPEN or INCONS), so the
/// shot only adds real paths of the graph: the ε bound and the costs stay those of ARA*. The
/// weighted search alone finds the final side-by-side step slowly, because its admissible
/// per-foot bound cannot see the few turning and sideways steps the last metres need.
/// Returns the goal state reached and its g.
#[allow(clippy::too_many_arguments)]
fn goal_shot(
    graph: &mut Graph,
    id: u32,
    iteration: u32,
    eps: f64,
    open: &mut BinaryHeap<Reverse<(u64, u64, u32)>>,
    incons: &mut Vec<u32>,
    succ: &mut Vec<(u32, u64)>,
) -> Option<(u32, u64)> {
    let targets = goal_targets(graph.model.nominal_width, graph.goal.pose);
    let mut visited: Vec<u32> = vec![id];
    let mut cur = id;
    for _ in 0..SHOT_STEPS {
        graph.successors(cur, succ);
        let g_cur = graph.nodes[cur as usize].g;
        let mut best: Option<(f64, u32, u64)> = None;
        for &(s, c) in succ.iter() {
            if visited.contains(&s) {
                continue;
            }
            let n = &graph.nodes[s as usize];
            let t = targets[if n.hold.foot == Foot::Left { 0 } else { 1 }];
            let metric = if n.goal {
                -1.0
            } else {
                (n.hold.x - t[0]).hypot(n.hold.y - t[1]) + 0.1 * wrap(n.hold.yaw - graph.goal.pose.yaw).abs()
            };
            if best.is_none_or(|(m, _, _)| metric < m) {
                best = Some((metric, s, c));
            }
        }
        let (_, s, c) = best?;
        let ng = g_cur.saturating_add(c);
        let sn = &mut graph.nodes[s as usize];
        if ng < sn.g {
            sn.g = ng;
            sn.parent = cur;
            if sn.closed_in == iteration {
                incons.push(s);
            } else {
                let h = sn.h;
                open.push(Reverse((ng.saturating_add((h as f64 * eps).floor() as u64), h, s)));
            }
        }
        if graph.nodes[s as usize].goal {
            return Some((s, graph.nodes[s as usize].g));
        }
        visited.push(s);
        cur = s;
    }
    None
}

/// The goal ankle positions (left, right) of the goal pose, feet `width` apart.
fn goal_targets(width: f64, pose: Pose2) -> [[f64; 2]; 2] {
    let (s, c) = pose.yaw.sin_cos();
    let h = width / 2.0;
    [[pose.x - s * h, pose.y + c * h], [pose.x + s * h, pose.y - c * h]]
}

/// When the search must stop.
#[derive(Clone, Copy, Debug)]
pub struct Limits {
    pub max_expansions: u64,
    /// Wall-clock stop (None: none).
    pub wall: Option<(Instant, f64)>,
    /// Stop (to hand over to RRT) after this many expansions without a better best-h node,
    /// while no goal has been found.
    pub stagnation: Option<u64>,
}

impl Limits {
    fn out_of_budget(&self, expansions: u64) -> bool {
        if expansions >= self.max_expansions {
            return true;
        }
        if let Some((t0, secs)) = self.wall
            && expansions.is_multiple_of(64)
        {
            return t0.elapsed().as_secs_f64() > secs;
        }
        false
    }
}

#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Stop {
    /// ε reached 1: the plan is optimal under the model.
    Optimal,
    /// The budget ran out (the best plan so far, if any, is returned).
    Budget,
    /// No state is left to expand: no plan exists under the model.
    Exhausted,
    /// No progress for the stagnation window (auto hands over to RRT).
    Stagnated,
}

#[derive(Clone, Debug)]
pub struct SearchResult {
    /// The goal node reached, if any.
    pub goal: Option<u32>,
    /// Suboptimality bound of `goal` (∞ when none).
    pub epsilon: f64,
    /// Expansions and planning time (s) when the first plan was found.
    pub first_solution: Option<(u64, f64)>,
    /// When ε = 1 was proven (expansions, s).
    pub optimal_at: Option<(u64, f64)>,
    pub stop: Stop,
    /// The expanded node closest to the goal (lowest h), for partial plans.
    pub closest: u32,
}

/// ARA*: weighted A* with ε = `initial_epsilon`, then lower ε and repair (reusing the search)
/// until ε = 1 or the limits stop it. `roots` are the start states.
pub fn ara_star(graph: &mut Graph, roots: &[u32], limits: Limits, t0: Instant) -> SearchResult {
    let opts = graph.options;
    let mut eps = opts.initial_epsilon.max(1.0);
    let mut best_goal: Option<u32> = None;
    let mut goal_g = u64::MAX;
    let mut first_solution = None;
    let mut optimal_at = None;
    let mut closest = roots.first().copied().unwrap_or(0);
    let mut closest_h = u64::MAX;
    let mut last_progress = graph.expansions;
    let mut open: BinaryHeap<Reverse<(u64, u64, u32)>> = BinaryHeap::new();
    let mut incons: Vec<u32> = Vec::new();
    let mut succ = Vec::with_capacity(32);
    let mut iteration = 1u32;
    let mut completed_eps = f64::INFINITY;
    let key = |g: u64, h: u64, eps: f64| -> u64 { g.saturating_add((h as f64 * eps).floor() as u64) };
    for &r in roots {
        graph.nodes[r as usize].g = 0;
        let h = graph.nodes[r as usize].h;
        open.push(Reverse((key(0, h, eps), h, r)));
    }
    let stop;
    'outer: loop {
        // improve_path with the current ε
        loop {
            let Some(&Reverse((fk, _, id))) = open.peek() else {
                stop = if best_goal.is_some() { Stop::Optimal } else { Stop::Exhausted };
                break 'outer;
            };
            if goal_g != u64::MAX && goal_g <= fk {
                break;
            }
            open.pop();
            let n = &graph.nodes[id as usize];
            if n.closed_in == iteration || key(n.g, n.h, eps) != fk {
                continue; // stale entry
            }
            if limits.out_of_budget(graph.expansions) {
                stop = Stop::Budget;
                break 'outer;
            }
            graph.nodes[id as usize].closed_in = iteration;
            let (g, h) = (graph.nodes[id as usize].g, graph.nodes[id as usize].h);
            if h < closest_h || (h == closest_h && g < graph.nodes[closest as usize].g) {
                if h < closest_h {
                    last_progress = graph.expansions;
                }
                closest_h = h;
                closest = id;
            }
            if let Some(window) = limits.stagnation
                && best_goal.is_none()
                && graph.expansions - last_progress > window
            {
                stop = Stop::Stagnated;
                break 'outer;
            }
            if best_goal.is_none() && closest == id && last_progress == graph.expansions && graph.near_goal_for_shot(id)
            {
                // A new best state near the goal: try to finish greedily (see `goal_shot`).
                if let Some((s, g)) = goal_shot(graph, id, iteration, eps, &mut open, &mut incons, &mut succ)
                    && g < goal_g
                {
                    goal_g = g;
                    best_goal = Some(s);
                    if first_solution.is_none() {
                        first_solution = Some((graph.expansions, t0.elapsed().as_secs_f64()));
                    }
                }
            }
            graph.successors(id, &mut succ);
            for &(s, c) in &succ {
                let ng = g + c;
                let sn = &mut graph.nodes[s as usize];
                if ng < sn.g {
                    sn.g = ng;
                    sn.parent = id;
                    if sn.goal && ng < goal_g {
                        goal_g = ng;
                        best_goal = Some(s);
                        if first_solution.is_none() {
                            first_solution = Some((graph.expansions, t0.elapsed().as_secs_f64()));
                        }
                    }
                    if sn.closed_in == iteration {
                        incons.push(s);
                    } else {
                        let k = key(ng, sn.h, eps);
                        open.push(Reverse((k, sn.h, s)));
                    }
                }
            }
        }
        completed_eps = eps;
        if eps <= 1.0 {
            optimal_at = Some((graph.expansions, t0.elapsed().as_secs_f64()));
            stop = Stop::Optimal;
            break;
        }
        if opts.epsilon_step <= 0.0 {
            stop = Stop::Budget; // a single weighted search was asked for
            break;
        }
        // Next round: lower ε, merge INCONS into OPEN, re-key, reopen every node.
        eps = (eps - opts.epsilon_step).max(1.0);
        if eps < 1.05 {
            eps = 1.0;
        }
        iteration += 1;
        let mut ids: Vec<u32> = open.drain().map(|Reverse((_, _, id))| id).collect();
        ids.append(&mut incons);
        ids.sort_unstable();
        ids.dedup();
        for id in ids {
            let n = &graph.nodes[id as usize];
            open.push(Reverse((key(n.g, n.h, eps), n.h, id)));
        }
    }
    // The bound: goal cost over the smallest g + h still open or inconsistent.
    let epsilon = match (best_goal, stop) {
        (None, _) => f64::INFINITY,
        (Some(_), Stop::Optimal) if optimal_at.is_some() || open.is_empty() => 1.0,
        (Some(_), _) => {
            let lower = open
                .iter()
                .map(|Reverse((_, _, id))| *id)
                .chain(incons.iter().copied())
                .map(|id| {
                    let n = &graph.nodes[id as usize];
                    n.g.saturating_add(n.h)
                })
                .min()
                .unwrap_or(goal_g);
            (goal_g as f64 / lower.max(1) as f64).max(1.0).min(completed_eps)
        }
    };
    if stop == Stop::Optimal && optimal_at.is_none() {
        optimal_at = Some((graph.expansions, t0.elapsed().as_secs_f64()));
    }
    SearchResult { goal: best_goal, epsilon, first_solution, optimal_at, stop, closest }
}
