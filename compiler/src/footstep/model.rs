//! The compound footstep transition model (seed paper, Section V.B), loaded from stdlib data
//! (`stdlib/transitions/<robot>.toml`).
//!
//! A placement is where the swing foot lands relative to the support foot, written for a right
//! support placing the left foot (x forward, y left, yaw counter-clockwise); a left support uses
//! the mirror image `(x, −y, −yaw)`. The sets nest: `T_a ⊂ T_b ⊂ T_c ⊂ T_d` with 5, 10, 13 and 25
//! placements; `placements[..set_end[l]]` is set `l`. Step-change placements follow and are only
//! used to land on another height.
//!
//! The planner works on a lattice: positions are integer multiples of `position` metres in a
//! frame aligned with the start foot, headings integer multiples of `2π / heading_bins`. For each
//! support heading bin the placement offsets are rotated once and rounded to the lattice
//! ([`TransitionModel::offset`]); the rounding error is at most `position / √2`.

use serde::Deserialize;
use std::f64::consts::TAU;

/// One set of the compound model.
pub const SET_NAMES: [&str; 4] = ["a", "b", "c", "d"];
/// Placements in T_a, T_b, T_c, T_d (the paper's figures).
pub const SET_SIZES: [usize; 4] = [5, 10, 13, 25];

#[derive(Clone, Debug, PartialEq)]
pub struct Placement {
    pub name: String,
    /// 0..=3 for T_a..T_d; 4 for a step-change placement.
    pub level: u8,
    pub x: f64,
    pub y: f64,
    /// Heading change in lattice bins.
    pub yaw_bins: i32,
}

/// The moon-shaped reachable area of the left ankle about a right support (m, rad).
#[derive(Clone, Debug, PartialEq, Deserialize)]
pub struct Reachable {
    pub outer_center: [f64; 2],
    pub outer_radius: f64,
    pub step_change_outer_radius: f64,
    pub inner_center: [f64; 2],
    pub inner_radius: f64,
    pub min_lateral: f64,
    pub min_forward: f64,
    pub max_forward: f64,
    pub min_yaw_deg: f64,
    pub max_yaw_deg: f64,
}

impl Reachable {
    /// Whether a placement `(x, y, dyaw)` (left-foot convention) lies in the area; `step_change`
    /// allows the longer reach onto another height.
    pub fn contains(&self, x: f64, y: f64, dyaw: f64, step_change: bool) -> bool {
        const EPS: f64 = 1e-9;
        let outer = if step_change { self.step_change_outer_radius } else { self.outer_radius };
        let d_out = (x - self.outer_center[0]).hypot(y - self.outer_center[1]);
        let d_in = (x - self.inner_center[0]).hypot(y - self.inner_center[1]);
        let yaw = dyaw.to_degrees();
        d_out <= outer + EPS
            && d_in >= self.inner_radius - EPS
            && y >= self.min_lateral - EPS
            && x >= self.min_forward - EPS
            && x <= self.max_forward + EPS
            && yaw >= self.min_yaw_deg - EPS
            && yaw <= self.max_yaw_deg + EPS
    }
}

#[derive(Clone, Debug)]
pub struct TransitionModel {
    /// Lattice position step (m).
    pub position: f64,
    pub heading_bins: u32,
    /// Stance width the sets were designed for (m).
    pub nominal_width: f64,
    pub reachable: Reachable,
    /// T_d placements in set order, then the step-change placements.
    pub placements: Vec<Placement>,
    /// `placements[..set_end[l]]` is T_l.
    pub set_end: [usize; 4],
    /// `[side][heading][placement]` lattice offsets; side 0 places the left foot.
    table: Vec<(i32, i32)>,
    /// Index of the "feet together" placement (x = 0, y = nominal width, yaw = 0).
    pub together: usize,
    /// [`TransitionModel::free_swing`], [`TransitionModel::swings_after`] and
    /// [`TransitionModel::final_swing`], computed once with the table.
    free_swing: f64,
    swings_after: Vec<f64>,
    final_swing: f64,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct FileLattice {
    position: f64,
    heading_bins: u32,
    nominal_width: f64,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct FilePlacement {
    set: String,
    name: String,
    x: f64,
    y: f64,
    yaw_deg: f64,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct File {
    lattice: FileLattice,
    reachable: Reachable,
    placement: Vec<FilePlacement>,
}

impl TransitionModel {
    /// The model shipped for `robot` in the stdlib.
    pub fn stdlib(robot: &str) -> Result<TransitionModel, String> {
        let path = format!("transitions/{robot}.toml");
        let text = language::stdlib::file(&path).ok_or_else(|| format!("no transition model `<stdlib>/{path}`"))?;
        TransitionModel::from_toml(text)
    }

    /// Parse and check a model: nesting and set sizes, yaws on the heading lattice, every
    /// placement inside the reachable area, one "feet together" placement in T_a.
    pub fn from_toml(text: &str) -> Result<TransitionModel, String> {
        let file: File = toml::from_str(text).map_err(|e| e.to_string())?;
        let l = &file.lattice;
        if !(l.position > 0.0 && l.position.is_finite()) || l.heading_bins < 4 || l.heading_bins > 1024 {
            return Err("lattice.position must be positive and heading_bins in 4..=1024".into());
        }
        let bin = 360.0 / l.heading_bins as f64;
        let mut placements = Vec::new();
        for p in &file.placement {
            let level = match p.set.as_str() {
                "a" => 0,
                "b" => 1,
                "c" => 2,
                "d" => 3,
                "step_change" => 4,
                other => return Err(format!("placement `{}`: unknown set `{other}`", p.name)),
            };
            let bins = p.yaw_deg / bin;
            if (bins - bins.round()).abs() > 1e-6 {
                return Err(format!("placement `{}`: yaw {}° is not a multiple of {bin}°", p.name, p.yaw_deg));
            }
            let yaw_bins = bins.round() as i32;
            if !file.reachable.contains(p.x, p.y, yaw_bins as f64 * bin.to_radians(), level == 4) {
                return Err(format!("placement `{}` lies outside the reachable area", p.name));
            }
            placements.push(Placement { name: p.name.clone(), level, x: p.x, y: p.y, yaw_bins });
        }
        placements.sort_by_key(|p| p.level); // stable: keeps file order within a set
        let mut set_end = [0usize; 4];
        for (lvl, end) in set_end.iter_mut().enumerate() {
            *end = placements.iter().filter(|p| p.level as usize <= lvl).count();
            if *end != SET_SIZES[lvl] {
                return Err(format!("T_{} must hold {} placements, it holds {end}", SET_NAMES[lvl], SET_SIZES[lvl]));
            }
        }
        for (i, a) in placements.iter().enumerate() {
            for b in &placements[..i] {
                if (a.x - b.x).abs() < 1e-9 && (a.y - b.y).abs() < 1e-9 && a.yaw_bins == b.yaw_bins {
                    return Err(format!("placements `{}` and `{}` are the same", b.name, a.name));
                }
            }
        }
        let together = placements[..set_end[0]]
            .iter()
            .position(|p| p.x.abs() < 1e-9 && (p.y - l.nominal_width).abs() < 1e-9 && p.yaw_bins == 0)
            .ok_or("T_a needs the feet-together placement (0, nominal_width, 0)")?;
        let mut model = TransitionModel {
            position: l.position,
            heading_bins: l.heading_bins,
            nominal_width: l.nominal_width,
            reachable: file.reachable,
            placements,
            set_end,
            table: Vec::new(),
            together,
            free_swing: 0.0,
            swings_after: Vec::new(),
            final_swing: 0.0,
        };
        model.build_table();
        let (all, ta) = (0..model.placements.len(), 0..model.set_end[0]);
        model.free_swing = model.longest_swing(ta.clone(), ta);
        model.swings_after = all.clone().map(|p| model.longest_swing(p..p + 1, all.clone())).collect();
        model.final_swing = model.longest_swing(all, together..together + 1);
        Ok(model)
    }

    fn build_table(&mut self) {
        let n = self.placements.len();
        let bins = self.heading_bins as usize;
        self.table = vec![(0, 0); 2 * bins * n];
        for side in 0..2 {
            let mirror = if side == 0 { 1.0 } else { -1.0 };
            for k in 0..bins {
                let (s, c) = (k as f64 * self.bin_angle()).sin_cos();
                for (i, p) in self.placements.iter().enumerate() {
                    let (x, y) = (p.x, mirror * p.y);
                    let (wx, wy) = (c * x - s * y, s * x + c * y);
                    self.table[(side * bins + k) * n + i] =
                        ((wx / self.position).round() as i32, (wy / self.position).round() as i32);
                }
            }
        }
    }

    /// Heading bin size (rad).
    pub fn bin_angle(&self) -> f64 {
        TAU / self.heading_bins as f64
    }

    /// Lattice offset (in lattice units, lattice frame) of placement `i` from a support foot at
    /// heading bin `k`; `placing_left` when the swing foot is the left one.
    #[inline]
    pub fn offset(&self, placing_left: bool, k: u32, i: usize) -> (i32, i32) {
        let side = if placing_left { 0 } else { 1 };
        self.table[(side * self.heading_bins as usize + k as usize) * self.placements.len() + i]
    }

    /// Heading change in bins of placement `i` when placing the given foot.
    #[inline]
    pub fn yaw_bins(&self, placing_left: bool, i: usize) -> i32 {
        let y = self.placements[i].yaw_bins;
        if placing_left { y } else { -y }
    }

    /// Largest turn of one placement (bins).
    pub fn max_turn_bins(&self) -> i32 {
        self.placements.iter().map(|p| p.yaw_bins.abs()).max().unwrap_or(0)
    }

    /// Largest distance any placement puts the swing ankle from the support ankle, including
    /// the lattice rounding (m).
    pub fn max_reach(&self) -> f64 {
        self.placements.iter().map(|p| p.x.hypot(p.y)).fold(0.0, f64::max) + self.position
    }

    /// Largest displacement of the swing ankle in one step, over every pair of consecutive
    /// placements (the one that put the support down, the one the swing makes), with lattice
    /// rounding. Each foot moves at most this far per step it makes.
    pub fn max_swing(&self) -> f64 {
        let mut best: f64 = 0.0;
        let bin = self.bin_angle();
        for prev in &self.placements {
            // Support S placed relative to the swing foot G (G at origin, heading 0), mirrored
            // since S is the other foot; then the swing lands relative to S.
            let (sx, sy, syaw) = (prev.x, -prev.y, -(prev.yaw_bins as f64) * bin);
            let (s, c) = syaw.sin_cos();
            for next in &self.placements {
                let (nx, ny) = (sx + c * next.x - s * next.y, sy + s * next.x + c * next.y);
                best = best.max(nx.hypot(ny));
            }
        }
        best + 2.0 * self.position
    }

    /// Largest swing of two consecutive T_a placements, exact on the lattice (m): the swings of
    /// the sequences T_a is made for. A longer swing pays the stride cost (the search's edge
    /// cost), which lets the heuristic charge every metre of swing at the step cost per this
    /// length.
    pub fn free_swing(&self) -> f64 {
        self.free_swing
    }

    /// Per placement `prev`, the longest swing that can follow it (m, exact on the lattice): the
    /// foot `prev` put the support down beside swings next by at most this much.
    pub fn swings_after(&self) -> &[f64] {
        &self.swings_after
    }

    /// The longest swing of a step into the goal stance (the feet-together placement, m).
    pub fn final_swing(&self) -> f64 {
        self.final_swing
    }

    /// The longest swing, over both sides and every heading, of a foot G when the support S
    /// was placed from G with a placement of `prevs` and G then lands with one of `nexts`
    /// (m, exact: the sum of two lattice offsets).
    fn longest_swing(&self, prevs: std::ops::Range<usize>, nexts: std::ops::Range<usize>) -> f64 {
        let bins = self.heading_bins as i32;
        let mut best = 0i64;
        for s_left in [true, false] {
            for k in 0..bins {
                for prev in prevs.clone() {
                    let (ax, ay) = self.offset(s_left, k as u32, prev);
                    let ks = (k + self.yaw_bins(s_left, prev)).rem_euclid(bins) as u32;
                    for next in nexts.clone() {
                        let (bx, by) = self.offset(!s_left, ks, next);
                        let (x, y) = ((ax + bx) as i64, (ay + by) as i64);
                        best = best.max(x * x + y * y);
                    }
                }
            }
        }
        (best as f64).sqrt() * self.position
    }
}

/// How far (rad) the support's heading may turn from the bearing to the goal before the dynamic
/// calling expands the turning sets ([`escalate`]): T_a's curves turn that far in four steps.
pub const FACING_AWAY: f64 = std::f64::consts::FRAC_PI_4;
/// The sets a support facing away escalates past whatever their placements' validity: T_a and
/// T_b, so it expands T_c at least (T_b's 22.5° turns and T_c's 33.75° pivot).
const FACING_AWAY_SETS: usize = 2;

/// The dynamic calling of T_a … T_d: the assessment of the reachable area already expanded.
///
/// A footstep is expanded with T_a first. After expanding set `level` (0 = T_a), the search
/// calls this with how many of that set's placements land on a valid foothold within the step
/// height (`valid` of `tried`; the swing is only checked on edges the search can use), whether the
/// support foot's reachable area is clear (no hazard within reach plus a sole of the support
/// ankle, from the distance transform), whether the goal is within reach and whether the support
/// faces away from a goal in sight (its heading more than [`FACING_AWAY`] off the bearing to the
/// goal, where the heuristic's grid distance shows the straight line to be the way there).
/// It answers whether to go on to the next set:
///
/// - near the goal: always up to T_d, so the final placements can line the feet up at the goal;
/// - facing away from the goal: up to T_c at least, so the robot can turn toward it where it
///   stands on T_b's turns and T_c's pivots (T_a holds forward steps that lead away from the
///   goal and turns of one heading bin a step, on which turning round walks an arc: the combined
///   example's second `approach` went 0.7 m the wrong way first, 38 steps where 31 do), and on
///   to T_d as the rules below ask (all of T_d everywhere a stance faces away made combined's
///   build 1.5× slower for two steps less). The RRT's extensions, toward aims of any heading,
///   pass `false` ([`super::search::Graph::turn_toward_goal`]): turning toward each random aim
///   cost them their reach (a goal behind a strip: no plan within 300 ms, 90 steps at 1 s);
/// - in a clear area: never (T_a holds the straight and gently curving steps an optimal sequence
///   uses there);
/// - otherwise: when fewer than `min_valid_fraction[level]` of the placements tried so far were
///   valid (T_a → T_b below 100 %, T_b → T_c below 70 %, T_c → T_d below 50 %): obstacles cut
///   into the moon-shaped area and finer placements are needed to thread between them.
pub fn escalate(
    level: usize,
    valid: usize,
    tried: usize,
    clear_area: bool,
    near_goal: bool,
    facing_away: bool,
) -> bool {
    const MIN_VALID_FRACTION: [f64; 3] = [1.0, 0.7, 0.5];
    if level >= 3 {
        return false;
    }
    if near_goal || (facing_away && level < FACING_AWAY_SETS) {
        return true;
    }
    if clear_area {
        return false;
    }
    (valid as f64) < MIN_VALID_FRACTION[level] * tried as f64
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn stdlib_model_nests_with_the_paper_sizes() {
        let m = TransitionModel::stdlib("thbip2").unwrap();
        assert_eq!(m.set_end, SET_SIZES);
        assert_eq!(m.placements.len(), 28);
        assert!(m.placements[m.together].x == 0.0);
        // Rotating by a quarter turn (8 bins of 32) maps (x, y) to (−y, x) exactly.
        let step = m.placements.iter().position(|p| p.name == "step").unwrap();
        assert_eq!(m.offset(true, 0, step), (16, 10));
        assert_eq!(m.offset(true, 8, step), (-10, 16));
        assert_eq!(m.offset(false, 0, step), (16, -10));
    }

    /// The swings the stride cost and the heuristic's short-swing gain rest on.
    #[test]
    fn swing_bounds_follow_the_placements() {
        let m = TransitionModel::stdlib("thbip2").unwrap();
        let (free, after, last) = (m.free_swing(), m.swings_after(), m.final_swing());
        // Two straight 0.16 m steps swing a foot 0.32 m; turned sole frames round to the lattice.
        assert!((0.32..0.33).contains(&free), "{free}");
        assert!(free < m.max_swing());
        // After feet together a swing reaches at most the longest placement (0.20 m forward).
        let together = after[m.together];
        assert!((0.20..0.21).contains(&together), "{together}");
        assert!(after.iter().all(|&a| a <= m.max_swing() + 1e-9));
        assert!((0.20..0.23).contains(&last) && last < free, "{last}");
    }

    #[test]
    fn escalation_follows_the_assessment() {
        assert!(!escalate(0, 5, 5, false, false, false));
        assert!(escalate(0, 4, 5, false, false, false));
        assert!(!escalate(0, 3, 5, true, false, false));
        assert!(escalate(2, 0, 13, true, true, false));
        assert!(!escalate(3, 0, 25, false, true, false));
        // Facing away, even on clear floor with every placement valid: up to T_c (its pivots),
        // and on to T_d only as the assessment asks.
        assert!(escalate(0, 5, 5, true, false, true));
        assert!(escalate(1, 10, 10, true, false, true));
        assert!(!escalate(2, 13, 13, true, false, true));
        assert!(!escalate(2, 13, 13, false, false, true));
        assert!(escalate(2, 5, 13, false, false, true));
    }

    #[test]
    fn malformed_models_are_refused() {
        let good = language::stdlib::file("transitions/thbip2.toml").unwrap();
        let off_lattice = good.replacen("yaw_deg = 11.25", "yaw_deg = 10.0", 1);
        assert!(TransitionModel::from_toml(&off_lattice).unwrap_err().contains("multiple"));
        let too_far = good.replacen("x = 0.16\ny = 0.10", "x = 0.40\ny = 0.10", 1);
        assert!(TransitionModel::from_toml(&too_far).unwrap_err().contains("outside"));
        let wrong_set = good.replacen("set = \"b\"", "set = \"a\"", 1);
        assert!(TransitionModel::from_toml(&wrong_set).unwrap_err().contains("T_a must hold 5"));
    }
}
