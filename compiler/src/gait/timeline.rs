//! Step 1 of the paper and the ZMP reference of Step 2: the phase table, both feet's trajectories
//! (heel strike / toe-off or level soles), the ZMP reference through the support polygons and the
//! ground height the CoM follows. Pure geometry and timing; no robot dynamics here.
//!
//! Timing of one step (Tab. 1): a double-support phase (DS, 0.6 s) in which the weight moves onto
//! the stance foot while the swing foot rolls onto its toe, then single support (SS, 1.4 s) in
//! which the swing foot travels; it lands on its heel and rolls flat during the next DS. One walking
//! cycle = DS + SS = 2 s, 30 % double support. The swing foot's *planning duration* is the window
//! from the start of its toe-off DS through SS to the end of its heel-roll DS: 0.6 + 1.4 + 0.6 =
//! 2.6 s — the paper's "single-supporting phase and two double-supporting phases". Every foot
//! motion starts and ends at rest (position, velocity and acceleration), so phase switches are C².

use super::spline::{Curve, Pva, Quintic};
use crate::bundle::Support;
use crate::plan::{Action, Foot, Foothold, MotionPlan};
use language::ir::{Gait, SoleMode};

/// Sole rectangle in the foot frame (origin at the ankle axes, x forward, y to the left foot's left).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SoleGeometry {
    /// Ankle → heel edge along −x (m).
    pub heel: f64,
    /// Ankle → toe edge along +x (m).
    pub toe: f64,
    /// Ankle → inner (medial) edge (m).
    pub inner: f64,
    /// Ankle → outer (lateral) edge (m).
    pub outer: f64,
    /// Sole underside → ankle axes (m).
    pub ankle_height: f64,
}

impl SoleGeometry {
    /// Lateral offsets (left edge, right edge) in the foot frame: y ∈ [−right, +left].
    pub fn lateral(&self, foot: Foot) -> (f64, f64) {
        match foot {
            Foot::Left => (self.outer, self.inner),
            Foot::Right => (self.inner, self.outer),
        }
    }

    /// The sole's four corners in the foot frame, counter-clockwise from the heel-right corner.
    pub fn corners(&self, foot: Foot) -> [[f64; 2]; 4] {
        let (l, r) = self.lateral(foot);
        [[-self.heel, -r], [self.toe, -r], [self.toe, l], [-self.heel, l]]
    }

    /// The sole's centre in the foot frame.
    pub fn center(&self, foot: Foot) -> [f64; 2] {
        let (l, r) = self.lateral(foot);
        [(self.toe - self.heel) / 2.0, (l - r) / 2.0]
    }
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum PhaseKind {
    /// Initial stand before the first motion, at rest.
    Start,
    Stand,
    DoubleSupport,
    SingleSupport,
    /// Final weight transfer to both feet and settling, ends at rest.
    Stop,
    KickShift,
    KickLift,
    KickWindUp,
    KickStrike,
    KickRetract,
    KickLower,
    KickReturn,
}

impl PhaseKind {
    pub fn name(self) -> &'static str {
        match self {
            PhaseKind::Start => "start",
            PhaseKind::Stand => "stand",
            PhaseKind::DoubleSupport => "double_support",
            PhaseKind::SingleSupport => "single_support",
            PhaseKind::Stop => "stop",
            PhaseKind::KickShift => "kick_shift",
            PhaseKind::KickLift => "kick_lift",
            PhaseKind::KickWindUp => "kick_wind_up",
            PhaseKind::KickStrike => "kick_strike",
            PhaseKind::KickRetract => "kick_retract",
            PhaseKind::KickLower => "kick_lower",
            PhaseKind::KickReturn => "kick_return",
        }
    }
}

#[derive(Clone, Debug, PartialEq)]
pub struct Phase {
    pub kind: PhaseKind,
    pub t0: f64,
    pub t1: f64,
    pub support: Support,
    /// Index into `Mission::statements`.
    pub statement: usize,
}

/// How a sole touches the ground at an instant.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Contact {
    Flat,
    /// Rolling on the toe edge (heel up).
    Toe,
    /// Rolling on the heel edge (toe up).
    Heel,
    Air,
}

/// One foot at one instant: ankle position (world, m), sole yaw, pitch and roll (rad; pitch > 0 =
/// toe down, roll > 0 = the sole's left edge up; the ankle frame is yaw · pitch · roll about the
/// world z, then the foot's y, then its x), the contact, and the foothold it rests on or last left.
/// Only a kicking foot rolls, in the air.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FootState {
    pub ankle: [f64; 3],
    pub yaw: f64,
    pub pitch: f64,
    pub roll: f64,
    pub contact: Contact,
    pub foothold: Foothold,
}

/// A foot's motion from one foothold to the next (or a kick from and back to the same one).
#[derive(Clone, Debug)]
struct FootMove {
    /// Planning window: toe-off start … heel roll end.
    ta: f64,
    tb: f64,
    t_lift: f64,
    t_land: f64,
    from: Foothold,
    to: Foothold,
    /// Toe roll, swing (toe-down → level → toe-up, level at mid-swing so a high lift does not
    /// also ask the ankle to dorsiflex), heel roll.
    pitch: [Curve; 3],
    /// Ankle x, y, z over `[t_lift, t_land]`.
    path: [Curve; 3],
    yaw: Quintic,
    /// A kick's sole roll and arc in the air (none for a step).
    kick: Option<KickSwing>,
}

/// The sole of a kicking foot rolls with the leg's sideways lean: moving the ankle `d` sideways
/// (along the foot's y) from its foothold leans the leg by about `atan(d / span)`, and the sole
/// rolling by as much leaves the ankle-roll joint where it was at lift-off, instead of asking it
/// to hold the sole level under a leg swung out to the side (THBIP-II's ankle roll: ±0.45 rad).
/// At lift-off and touchdown the ankle is over its foothold, so the sole is level there.
///
/// The ankle also rises as it moves away from the hip, by [`KICK_ARC`] of what a circle about the
/// hip would take: the leg swings more than it stretches (a straight strike out to the side asks
/// the knee for its whole speed range just to lengthen the leg), and it stays short of the hip
/// roll limit (a full circle would raise the foot, and lean the leg, further).
#[derive(Clone, Copy, Debug)]
struct KickSwing {
    home: [f64; 2],
    /// The foot's y axis (world xy).
    side: [f64; 2],
    /// Where the kicking leg's hip is over the ground (world xy): half-way to the support ankle,
    /// the pelvis being over the support foot.
    hip: [f64; 2],
}

impl KickSwing {
    /// Sole roll and ankle rise (m) with the ankle at `(x, y)`.
    fn at(&self, x: f64, y: f64) -> (f64, f64) {
        let d = (x - self.home[0]) * self.side[0] + (y - self.home[1]) * self.side[1];
        let r2 = (x - self.hip[0]).powi(2) + (y - self.hip[1]).powi(2);
        let r02 = (self.home[0] - self.hip[0]).powi(2) + (self.home[1] - self.hip[1]).powi(2);
        let l2 = KICK_LEG_SPAN * KICK_LEG_SPAN + r02;
        let rise = KICK_ARC * (KICK_LEG_SPAN - (l2 - r2).max(0.0).sqrt());
        (d.atan2(KICK_LEG_SPAN), rise)
    }
}

/// Fraction of the circle about the hip the kicking ankle follows (see `KickSwing`).
pub const KICK_ARC: f64 = 0.5;

/// Hip centre → ankle height of a lifted kicking leg (m): THBIP-II's walking posture (thigh +
/// shank 0.345 m at 0.3 rad, less the kick lift). It only scales how much of the leg's lean the
/// sole takes; the IK and the verifier see the actual joint angles.
pub const KICK_LEG_SPAN: f64 = 0.29;

#[derive(Clone, Debug)]
struct FootTrack {
    start: Foothold,
    moves: Vec<FootMove>,
}

/// Pivot offset of a roll along the foot's x (toe edge or heel edge).
fn roll_ankle(foothold: &Foothold, sole: &SoleGeometry, pitch: f64) -> [f64; 3] {
    let e = if pitch >= 0.0 { sole.toe } else { -sole.heel };
    let h = sole.ankle_height;
    let (s, c) = pitch.sin_cos();
    let lx = -e * c + h * s + e;
    let lz = e * s + h * c;
    let (sy, cy) = foothold.yaw.sin_cos();
    [foothold.x + cy * lx, foothold.y + sy * lx, foothold.z + lz]
}

impl FootTrack {
    fn eval(&self, t: f64, sole: &SoleGeometry) -> FootState {
        let rest = |f: Foothold| FootState {
            ankle: [f.x, f.y, f.z + sole.ankle_height],
            yaw: f.yaw,
            pitch: 0.0,
            roll: 0.0,
            contact: Contact::Flat,
            foothold: f,
        };
        // Moves are few per foot and sorted; find the last one that started.
        let idx = self.moves.partition_point(|m| m.ta <= t);
        if idx == 0 {
            return rest(self.start);
        }
        let m = &self.moves[idx - 1];
        if t >= m.tb {
            return rest(m.to);
        }
        if t < m.t_lift {
            let pitch = m.pitch[0].eval(t).p;
            return FootState {
                ankle: roll_ankle(&m.from, sole, pitch),
                yaw: m.from.yaw,
                pitch,
                roll: 0.0,
                contact: if pitch > 0.0 { Contact::Toe } else { Contact::Flat },
                foothold: m.from,
            };
        }
        if t >= m.t_land {
            let pitch = m.pitch[2].eval(t).p;
            return FootState {
                ankle: roll_ankle(&m.to, sole, pitch),
                yaw: m.to.yaw,
                pitch,
                roll: 0.0,
                contact: if pitch < 0.0 {
                    Contact::Heel
                } else if pitch > 0.0 {
                    Contact::Toe
                } else {
                    Contact::Flat
                },
                foothold: m.to,
            };
        }
        let mut ankle = [m.path[0].eval(t).p, m.path[1].eval(t).p, m.path[2].eval(t).p];
        let (roll, rise) = m.kick.map_or((0.0, 0.0), |r| r.at(ankle[0], ankle[1]));
        ankle[2] += rise;
        FootState {
            ankle,
            yaw: m.yaw.eval(t).p,
            pitch: m.pitch[1].eval(t).p,
            roll,
            contact: Contact::Air,
            foothold: m.from,
        }
    }
}

/// A foothold record for the bundle: where and when each foot rests.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FootstepTiming {
    pub foothold: Foothold,
    pub t_touchdown: f64,
    pub t_liftoff: f64,
    /// Statement that placed the foot (the start pose: the first statement).
    pub statement: usize,
}

/// The full timeline of a mission: phases, both feet, the ZMP reference and the ground height.
#[derive(Clone, Debug)]
pub struct Timeline {
    pub dt: f64,
    pub sample_count: usize,
    pub phases: Vec<Phase>,
    pub sole: SoleGeometry,
    feet: [FootTrack; 2],
    zmp_knots: Vec<(f64, [f64; 2])>,
    ground_knots: Vec<(f64, f64)>,
    pub footsteps: Vec<FootstepTiming>,
    /// Every swing (and kick). Its planning window runs from the start of the DS before lift-off
    /// to the end of the DS after touchdown (Tab. 1: 0.6 + 1.4 + 0.6 = 2.6 s).
    pub swings: Vec<SwingRecord>,
}

#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SwingRecord {
    pub statement: usize,
    pub foot: Foot,
    pub from: Foothold,
    pub to: Foothold,
    pub t_window_start: f64,
    pub t_liftoff: f64,
    pub t_touchdown: f64,
    pub t_window_end: f64,
    /// The other foot's foothold during the swing.
    pub stance: Foothold,
    pub obstacle_height: f64,
    /// Planned lowest sole point at the top of the swing (world z, m).
    pub apex_sole_z: f64,
    pub kick: bool,
    /// The gait's sole mode for this swing (level soles stay level in the air too).
    pub sole_mode: SoleMode,
}

/// Problems found while laying out the phases.
#[derive(Clone, Debug, PartialEq)]
pub struct TimingError {
    pub statement: usize,
    pub kind: TimingErrorKind,
    pub message: String,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum TimingErrorKind {
    /// Cycle ≠ single + double support (E0513, on the gait span).
    Timing,
    /// The kicking foot would have to pass through the support foot (E0514).
    KickDirection,
}

/// Fixed timing of the start, stop and kick phases (s).
/// As long as the preview horizon: the preview then sees a constant reference at t = 0 and the
/// robot starts exactly at rest.
pub const START_HOLD: f64 = 1.6;
pub const STOP_HOLD: f64 = 1.2;
pub const KICK_SHIFT: f64 = 1.0;
pub const KICK_LIFT: f64 = 0.5;
pub const KICK_WIND_UP: f64 = 0.5;
pub const KICK_RETRACT: f64 = 0.5;
pub const KICK_LOWER: f64 = 0.5;
/// How far the sole's underside rises during a kick (m), winds back and reaches forward.
pub const KICK_LIFT_HEIGHT: f64 = 0.04;
pub const KICK_WIND_BACK: f64 = 0.05;
pub const KICK_REACH: f64 = 0.08;
/// Wind-back + reach: the distance of the strike (m).
pub const KICK_STRIKE_DISTANCE: f64 = KICK_WIND_BACK + KICK_REACH;
/// Step (m) in which the strike distance is split between wind-back and reach.
const KICK_SPLIT_STEP: f64 = 0.005;
/// Least gap (m) between the kicking sole and the support sole, seen from above, along the kick.
pub const KICK_FOOT_GAP: f64 = 0.015;

/// Gap (m) seen from above between a sole on `a` and the sole on `b`: the larger of the two
/// separations along `b`'s axes of `a`'s corners' bounding box from `b`'s rectangle (≤ 0:
/// they overlap; a lower bound of the true distance, exact for parallel feet side by side).
fn sole_gap(a: &Foothold, b: &Foothold, sole: &SoleGeometry) -> f64 {
    let (sb, cb) = b.yaw.sin_cos();
    let (sa, ca) = a.yaw.sin_cos();
    let (mut lo, mut hi) = ([f64::INFINITY; 2], [f64::NEG_INFINITY; 2]);
    for c in sole.corners(a.foot) {
        let w = [a.x + ca * c[0] - sa * c[1] - b.x, a.y + sa * c[0] + ca * c[1] - b.y];
        let l = [cb * w[0] + sb * w[1], -sb * w[0] + cb * w[1]];
        for i in 0..2 {
            lo[i] = lo[i].min(l[i]);
            hi[i] = hi[i].max(l[i]);
        }
    }
    let (left, right) = sole.lateral(b.foot);
    let gx = (lo[0] - sole.toe).max(-sole.heel - hi[0]);
    let gy = (lo[1] - left).max(-right - hi[1]);
    gx.max(gy)
}

/// Peak foot speed of a kick strike (m/s) for a strength in 0..=1.
pub fn kick_speed(strength: f64) -> f64 {
    0.3 + 0.9 * strength.clamp(0.0, 1.0)
}

/// Strike duration that reaches `kick_speed` over the strike distance with a minimum-jerk profile
/// (peak speed of a rest-to-rest quintic = 1.875 · distance / duration).
pub fn kick_strike_duration(strength: f64) -> f64 {
    1.875 * KICK_STRIKE_DISTANCE / kick_speed(strength)
}

/// Sole pitch of toe-off and heel strike for a forward step of `advance` metres (0.16 m and longer:
/// 0.15 rad, which keeps the ankle inside its dorsiflexion limit on long steps).
fn roll_pitch(advance: f64, mode: SoleMode) -> f64 {
    match mode {
        SoleMode::Level => 0.0,
        SoleMode::HeelToe if advance > 0.05 => (0.15 * advance / 0.16).min(0.15),
        SoleMode::HeelToe => 0.0,
    }
}

/// How far (m) the ZMP travels either side of the sole centre during a single support on a foot
/// that the trailing foot leaves flat: as far as keeps it at least as far from the heel and toe
/// edges as from the sides (THBIP-II: 6.5 − 3.75 = 2.75 cm), so the margin is the one of a ZMP at
/// the centre.
fn level_zmp_travel(sole: &SoleGeometry) -> f64 {
    let half_length = (sole.toe + sole.heel) / 2.0;
    let half_width = (sole.inner + sole.outer) / 2.0;
    (half_length - half_width).max(0.0)
}

/// Height change (m) below which a step counts as level (heel strike, no step-up or step-down shaping).
const LEVEL_STEP: f64 = 0.01;

/// Sole lift (m) above the surface it leaves of a foot stepping down (at most the gait's foot lift).
const STEP_DOWN_LIFT: f64 = 0.015;

/// How far the trailing foot is behind the stance foot at lift-off in the Tab. 1 walk (m).
const TAB1_TRAIL: f64 = 0.16;

/// Toe-down sole pitch the swing foot reaches in early swing (rad) when it leaves from its toe:
/// while the lifted foot is still behind the hip the shank leans forward over it, and a level sole
/// would ask the ankle for more dorsiflexion than it has (THBIP-II: 1.0 rad) in the walking crouch.
const SWING_TOE_DOWN: f64 = 0.35;

/// The largest pitch (rad, either way) a sole takes in flight: the early-swing toe-down, whose C²
/// spline peaks past its 0.35 rad knot (up to 0.411 rad in the examples; heel strike pitches
/// the sole at most 0.15 rad, toe-off at most 0.30, a toe-first landing 0.2). Each swing is held
/// to it (a shallower toe-down where the spline would pass it). The footstep planner's swing
/// check sweeps a sole lengthened by [`pitched_sole_reach`] at this pitch.
pub const MAX_SWING_PITCH: f64 = 0.42;

/// How far (m) the footprint of a sole pitched by at most `max_pitch` (rad, either way) reaches
/// beyond the flat sole's heel or toe, the ankle `ankle_height` above the sole and its shorter
/// end `shorter_end` from the ankle: pitching rotates the sole about the ankle, so the end that
/// rises swings out by `ankle_height · sin p − end · (1 − cos p)` (largest at tan p =
/// ankle_height / end) and the end that dips comes in.
pub fn pitched_sole_reach(max_pitch: f64, ankle_height: f64, shorter_end: f64) -> f64 {
    let p = max_pitch.abs().min((ankle_height / shorter_end).atan());
    ankle_height * p.sin() - shorter_end * (1.0 - p.cos())
}

/// Touchdown sole pitch (rad, toe down) of a foot stepping down with heel-toe soles: it lands toe
/// first and rolls flat over the first third of the double support. The toe reaches the lower
/// surface with the ankle toe × sin higher, so the pelvis need not come down as far for the lead
/// leg, and the trailing leg, still flat on the higher surface, is less folded (a 0.20 m step down
/// of 5 cm needs 0.2 rad; 0.15 was not enough).
const TOE_LANDING: f64 = 0.2;

/// Fraction of a step down's swing at its end in which the foot, already over its foothold, only
/// comes down: the platform's edge may be as close behind the landing heel as the planner's
/// clearance margin, and a foot coming down as it moves cut into it.
const STEP_DOWN_DESCENT: f64 = 0.2;

/// Fraction of a step up's swing at its start in which the foot only rises, before it moves
/// forward: a toe moving forward as it rose cut into an edge 2 cm ahead of it from 3 cm rises on.
/// A tenth for every step up holds the lifted foot behind the hip long enough to fold the
/// trailing leg past the ankle's dorsiflexion (navigate_platforms.walk, E0501).
const STEP_UP_RISE: f64 = 0.05;
/// The same when the planner marks an edge within 2 cm of the lift-off sole
/// ([`crate::plan::EDGE_NEAR_LIFT_OFF`]; it keeps its 1 cm clearance): a tenth clears a 5 cm edge
/// 1 cm ahead of the toe, a twentieth cut 11 mm into it.
const STEP_UP_RISE_NEAR_EDGE: f64 = 0.10;

/// Normalised swing time at which the swing foot reaches its apex height (the apex is held until
/// 1 − `APEX_START`); the toe-down pitch peaks there.
const APEX_START: f64 = 0.35;
/// Fraction of the swing an obstacle step spends rising before the foot moves forward (and
/// descending after it stops): enough for a 0.40 m swing (the longest placement pair) to clear a
/// strip as close to either sole as the planner allows (`gait_terrain.rs`); an eighth was not.
const OBSTACLE_RISE: f64 = 0.2;

/// Toe-off sole pitch: the heel-strike pitch, raised when the trailing foot starts further behind
/// the stance foot than in Tab. 1 (`trail`, m). There a straight leg would need more hip extension
/// than the joint has (THBIP-II: 0.5 rad); lifting the heel further raises the ankle (toe × sin)
/// so the knee stays bent and the hip less extended. Capped at 0.30 rad, well inside the ankle's
/// plantarflexion range (0.8 rad) with the leg tilted back.
fn toe_off_pitch(advance: f64, trail: f64, mode: SoleMode) -> f64 {
    let base = roll_pitch(advance, mode);
    if base > 0.0 && trail > TAB1_TRAIL { (base + 3.0 * (trail - TAB1_TRAIL)).min(0.30) } else { base }
}

/// Normalised swing time (0..1) at which a rest-to-rest minimum-jerk move has covered the
/// fraction `f` of its distance (bisection on the monotone quintic).
fn minimum_jerk_time_at(f: f64) -> f64 {
    let (mut lo, mut hi) = (0.0_f64, 1.0_f64);
    for _ in 0..40 {
        let mid = 0.5 * (lo + hi);
        let s = mid * mid * mid * (10.0 - 15.0 * mid + 6.0 * mid * mid);
        if s < f {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    0.5 * (lo + hi)
}

fn round_to(t: f64, dt: f64) -> f64 {
    (t / dt).round() * dt
}

fn foot_index(f: Foot) -> usize {
    match f {
        Foot::Left => 0,
        Foot::Right => 1,
    }
}

fn other(f: Foot) -> Foot {
    match f {
        Foot::Left => Foot::Right,
        Foot::Right => Foot::Left,
    }
}

/// ZMP target on a foothold: the sole centre shifted `forward` along the foot.
fn zmp_on(f: &Foothold, sole: &SoleGeometry, forward: f64) -> [f64; 2] {
    let c = sole.center(f.foot);
    let (s, co) = f.yaw.sin_cos();
    let lx = c[0] + forward;
    [f.x + co * lx - s * c[1], f.y + s * lx + co * c[1]]
}

fn midpoint(a: [f64; 2], b: [f64; 2]) -> [f64; 2] {
    [(a[0] + b[0]) / 2.0, (a[1] + b[1]) / 2.0]
}

/// Unwraps `b` so it is within π of `a`.
pub fn unwrap_near(a: f64, b: f64) -> f64 {
    let mut d = (b - a) % std::f64::consts::TAU;
    if d > std::f64::consts::PI {
        d -= std::f64::consts::TAU;
    } else if d < -std::f64::consts::PI {
        d += std::f64::consts::TAU;
    }
    a + d
}

/// Lays out the phases of `plan`. `gaits[i]` is the gait of statement `i`.
pub fn build(plan: &MotionPlan, gaits: &[&Gait], sole: &SoleGeometry, dt: f64) -> Result<Timeline, Vec<TimingError>> {
    let mut errors = Vec::new();
    let first_statement = plan.actions.first().map_or(0, |a| a.statement);
    let last_statement = plan.actions.last().map_or(0, |a| a.statement);
    let gait_of = |s: usize| gaits.get(s).or(gaits.first()).copied();
    let mut phases: Vec<Phase> = Vec::new();
    let mut feet =
        [FootTrack { start: plan.start[0], moves: Vec::new() }, FootTrack { start: plan.start[1], moves: Vec::new() }];
    let mut current = plan.start;
    let mut footsteps = vec![
        FootstepTiming { foothold: plan.start[0], t_touchdown: 0.0, t_liftoff: f64::NAN, statement: first_statement },
        FootstepTiming { foothold: plan.start[1], t_touchdown: 0.0, t_liftoff: f64::NAN, statement: first_statement },
    ];
    // Index into `footsteps` of each foot's current foothold.
    let mut resting = [0usize, 1usize];
    let mut swings = Vec::new();
    let mid = |c: &[Foothold; 2]| midpoint(zmp_on(&c[0], sole, 0.0), zmp_on(&c[1], sole, 0.0));
    let mut zmp_knots: Vec<(f64, [f64; 2])> = vec![(0.0, mid(&current))];
    let ground0 = (current[0].z + current[1].z) / 2.0;
    let mut ground_knots: Vec<(f64, f64)> = vec![(0.0, ground0)];
    let mut t = round_to(START_HOLD, dt);
    phases.push(Phase { kind: PhaseKind::Start, t0: 0.0, t1: t, support: Support::Double, statement: first_statement });
    zmp_knots.push((t, mid(&current)));
    ground_knots.push((t, ground0));
    // When each foot's last landing roll ends (to avoid overlapping rolls of the same foot).
    let mut roll_free = [0.0f64; 2];

    for (ai, pa) in plan.actions.iter().enumerate() {
        let Some(g) = gait_of(pa.statement) else {
            errors.push(TimingError {
                statement: pa.statement,
                kind: TimingErrorKind::Timing,
                message: "no gait for the statement".into(),
            });
            continue;
        };
        let ds = round_to(g.double_support, dt);
        let ss = round_to(g.single_support, dt);
        match &pa.action {
            Action::Stand { duration } => {
                let d = round_to(*duration, dt);
                if d > 0.0 {
                    let transfer = d.min(ds.max(dt));
                    zmp_knots.push((t + transfer, mid(&current)));
                    phases.push(Phase {
                        kind: PhaseKind::Stand,
                        t0: t,
                        t1: t + d,
                        support: Support::Double,
                        statement: pa.statement,
                    });
                    t += d;
                    zmp_knots.push((t, mid(&current)));
                }
            }
            Action::Step { to, obstacle_height, edge_near_lift_off } => {
                if !(ss > 0.0 && ds > 0.0) || (g.single_support + g.double_support - g.cycle).abs() > 1e-6 {
                    errors.push(TimingError {
                        statement: pa.statement,
                        kind: TimingErrorKind::Timing,
                        message: format!(
                            "walking cycle {:.3} s must equal single support {:.3} s + double support {:.3} s, \
                             each positive",
                            g.cycle, g.single_support, g.double_support
                        ),
                    });
                    continue;
                }
                let swing = to.foot;
                let si = foot_index(swing);
                let stance = current[foot_index(other(swing))];
                let from = current[si];
                // Advance of the step along the stance heading.
                let (sy, cy) = stance.yaw.sin_cos();
                let advance = (to.x - from.x) * cy + (to.y - from.y) * sy;
                let level_step = (to.z - from.z).abs() < LEVEL_STEP;
                let (stepping_up, stepping_down) = (to.z > from.z + LEVEL_STEP, to.z < from.z - LEVEL_STEP);
                let pitch = if level_step { roll_pitch(advance, g.sole_mode) } else { 0.0 };
                let trail = -((from.x - stance.x) * cy + (from.y - stance.y) * sy);
                // Toe-off also onto or off a platform (the toe pivots on the floor it leaves); heel
                // strike only on a level step.
                let toe_off = toe_off_pitch(advance, trail, g.sole_mode);
                // Toe-off only if this foot's previous heel roll has finished by the DS start;
                // heel strike only if the next motion is not this same foot stepping again.
                let toe_pitch = if roll_free[si] <= t + 1e-9 { toe_off } else { 0.0 };
                // Early-swing toe-down: only for a foot that leaves from its toe (a flat lift-off
                // pitching down would dig its toe in).
                // It grows with how far behind the stance foot the swing starts (none from beside it).
                let swing_toe = if toe_pitch > 0.0 {
                    toe_pitch.max(SWING_TOE_DOWN * (trail / TAB1_TRAIL).clamp(0.0, 1.0))
                } else {
                    0.0
                };
                let next_same_foot = matches!(
                    plan.actions.get(ai + 1).map(|a| &a.action),
                    Some(Action::Step { to: n, .. }) if n.foot == swing
                );
                let heel_pitch = if next_same_foot { 0.0 } else { pitch };
                // Sole pitch at touchdown (> 0: toe first, < 0: heel first).
                let landing_pitch = if stepping_down && g.sole_mode == SoleMode::HeelToe && !next_same_foot {
                    TOE_LANDING
                } else {
                    -heel_pitch
                };
                let t_ds = t;
                let t_lift = t + ds;
                let t_land = t_lift + ss;
                // ZMP: onto the stance foot during DS, then heel → toe along it during SS.
                // With heel-toe soles the ZMP moves 1 cm either side of the sole centre. A trailing
                // foot that lifts off flat cannot rise onto its toe as the body passes over it: its
                // shank leans forward with the hip until the ankle's dorsiflexion limit (a long
                // step, or the 18 cm treads of a stair with the rise on top). There the ZMP reaches
                // the stance sole behind its centre at lift-off and travels to as far ahead at
                // touchdown, which holds the CoM (and the hip) back over the trailing foot while
                // it is still down; it stays as far from the heel and the toe as the sole's sides.
                let (back, ahead) = if toe_pitch == 0.0 && (advance > 0.05 || !level_step) {
                    (level_zmp_travel(sole), level_zmp_travel(sole))
                } else {
                    let shift = if pitch > 0.0 { 0.01 } else { 0.0 };
                    (shift, shift)
                };
                zmp_knots.push((t_lift, zmp_on(&stance, sole, -back)));
                zmp_knots.push((t_land, zmp_on(&stance, sole, ahead)));
                // Ground height: half-way between the two feet's surfaces (stepping up or down, each
                // leg takes half of the rise), held until the trailing foot lifts off: dropping to
                // the stance surface earlier would fold the trailing leg left on a higher platform
                // (ankle dorsiflexion) or stretch one left below (hip extension, reach).
                ground_knots.push((t_lift, (stance.z + from.z) / 2.0));
                ground_knots.push((t_land, (stance.z + to.z) / 2.0));
                phases.push(Phase {
                    kind: PhaseKind::DoubleSupport,
                    t0: t_ds,
                    t1: t_lift,
                    support: Support::Double,
                    statement: pa.statement,
                });
                phases.push(Phase {
                    kind: PhaseKind::SingleSupport,
                    t0: t_lift,
                    t1: t_land,
                    support: if swing == Foot::Left { Support::Right } else { Support::Left },
                    statement: pa.statement,
                });
                // Rolls take the third of each DS next to the swing: the landing foot is flat again
                // before the trailing foot rises on its toe, which waits until the ZMP has left it
                // (at 2/3 of the DS the minimum-jerk transfer is 79 % of the way over).
                let half_ds = round_to(ds / 3.0, dt);
                let ta = if toe_pitch > 0.0 { t_lift - half_ds } else { t_lift };
                let tb = if landing_pitch != 0.0 { t_land + half_ds } else { t_land };
                let lift_ankle = roll_ankle(&from, sole, toe_pitch);
                let land_ankle = roll_ankle(to, sole, landing_pitch);
                let corner_drop = sole.toe.max(sole.heel) * swing_toe.max(landing_pitch.abs()).sin();
                // Stepping down, the foot only has to leave its own (higher) surface: lifting it a
                // full foot_lift above that as well would fold the swing leg against the hip, which
                // the stance leg on the lower surface cannot raise (ankle dorsiflexion limit).
                let high = from.z.max(to.z);
                let surface_lift = if stepping_down { g.foot_lift.min(STEP_DOWN_LIFT) } else { g.foot_lift };
                let obstacle_top = if *obstacle_height > high + 1e-3 {
                    obstacle_height + g.foot_lift.min(0.02)
                } else {
                    f64::NEG_INFINITY
                };
                let apex_sole = (high + surface_lift).max(obstacle_top) + corner_drop;
                let apex = apex_sole + sole.ankle_height;
                let tt = t_land - t_lift;
                // The sole is level when the swing foot passes the stance foot (under the hip): toe
                // down while it is behind, where the shank leans forward over a lifted foot and a
                // level sole would ask the ankle for more dorsiflexion than it has; toe up ahead.
                let pass = {
                    let fwd = |p: &Foothold| (p.x - stance.x) * cy + (p.y - stance.y) * sy;
                    let (a, b) = (fwd(&from), fwd(to));
                    if b - a > 1e-6 { (-a / (b - a)).clamp(0.0, 1.0) } else { 0.5 }
                };
                let level_at = minimum_jerk_time_at(pass).clamp(0.35, 0.65);
                // Over an obstacle higher than both surfaces (its edges may be just ahead of the toe
                // and just behind the heel) the foot rises before it moves forward and is over its
                // foothold before it comes down.
                let hold = if *obstacle_height > from.z.max(to.z) + 1e-3 { OBSTACLE_RISE * tt } else { 0.0 };
                let descent = if stepping_down { STEP_DOWN_DESCENT * tt } else { 0.0 };
                let ascent = match (stepping_up, edge_near_lift_off) {
                    (false, _) => 0.0,
                    (true, false) => STEP_UP_RISE * tt,
                    (true, true) => STEP_UP_RISE_NEAR_EDGE * tt,
                };
                let (t_go, t_stop) = (t_lift + hold.max(ascent), t_land - hold.max(descent));
                let path = [
                    Curve::rest_through(&[(t_go, lift_ankle[0]), (t_stop, land_ankle[0])]),
                    Curve::rest_through(&[(t_go, lift_ankle[1]), (t_stop, land_ankle[1])]),
                    Curve::rest_through(&[
                        (t_lift, lift_ankle[2]),
                        (t_lift + APEX_START * tt, apex),
                        (t_lift + (1.0 - APEX_START) * tt, apex),
                        (t_land, land_ankle[2]),
                    ]),
                ];
                // The toe-down no deeper than the ankle's rise allows: while the foot is still over
                // the surface it leaves, its toe stays above it (a low lift, e.g. stepping down).
                let t_toe_down = t_lift + tt * (0.7 * level_at).min(APEX_START);
                let swing_pitch = |toe_down: f64| {
                    if toe_down > toe_pitch {
                        Curve::through(
                            &[
                                (t_lift, toe_pitch),
                                (t_toe_down, toe_down),
                                (t_lift + tt * level_at, 0.0),
                                (t_land, landing_pitch),
                            ],
                            (0.0, 0.0),
                            (0.0, 0.0),
                        )
                    } else {
                        Curve::through(
                            &[(t_lift, toe_pitch), (t_lift + tt * level_at, 0.0), (t_land, landing_pitch)],
                            (0.0, 0.0),
                            (0.0, 0.0),
                        )
                    }
                };
                let toe_clear = |curve: &Curve| {
                    (1..=20).all(|i| {
                        let t = t_lift + tt * level_at * i as f64 / 20.0;
                        let p = curve.eval(t).p;
                        let drop = sole.toe * p.sin() + sole.ankle_height * p.cos();
                        path[2].eval(t).p - drop >= from.z - 1e-4
                    })
                };
                let within_max = |curve: &Curve| {
                    (0..=40).all(|i| curve.eval(t_lift + tt * i as f64 / 40.0).p.abs() <= MAX_SWING_PITCH)
                };
                let mut toe_down = swing_toe;
                let mut pitch_swing = swing_pitch(toe_down);
                while toe_down > toe_pitch && !(toe_clear(&pitch_swing) && within_max(&pitch_swing)) {
                    toe_down = (toe_down - 0.02).max(toe_pitch);
                    pitch_swing = swing_pitch(toe_down);
                }
                let to_yaw = unwrap_near(from.yaw, to.yaw);
                let mv = FootMove {
                    ta,
                    tb,
                    t_lift,
                    t_land,
                    from,
                    to: Foothold { yaw: to_yaw, ..*to },
                    pitch: [
                        Curve::rest_through(&[(ta.min(t_lift - dt), 0.0), (t_lift, toe_pitch)]),
                        pitch_swing,
                        Curve::rest_through(&[(t_land, landing_pitch), (tb.max(t_land + dt), 0.0)]),
                    ],
                    path,
                    // The sole turns as the ankle travels (so over an obstacle it does not turn
                    // while it rises): the planner's swept band assumes no lead.
                    yaw: Quintic::rest_to_rest(t_go, from.yaw, t_stop, to_yaw),
                    kick: None,
                };
                feet[si].moves.push(mv);
                roll_free[si] = tb;
                swings.push(SwingRecord {
                    statement: pa.statement,
                    foot: swing,
                    from,
                    to: *to,
                    t_window_start: t_ds,
                    t_liftoff: t_lift,
                    t_touchdown: t_land,
                    t_window_end: t_land + ds,
                    stance,
                    obstacle_height: *obstacle_height,
                    apex_sole_z: apex_sole - corner_drop,
                    kick: false,
                    sole_mode: g.sole_mode,
                });
                footsteps[resting[si]].t_liftoff = t_lift;
                footsteps.push(FootstepTiming {
                    foothold: *to,
                    t_touchdown: t_land,
                    t_liftoff: f64::NAN,
                    statement: pa.statement,
                });
                resting[si] = footsteps.len() - 1;
                current[si] = Foothold { yaw: to_yaw, ..*to };
                t = t_land;
            }
            Action::Kick { foot, strength, direction } => {
                let ki = foot_index(*foot);
                let support = current[foot_index(other(*foot))];
                let home = current[ki];
                let t0 = t;
                let durations = [
                    (PhaseKind::KickShift, round_to(KICK_SHIFT.max(ds), dt), Support::Double),
                    (PhaseKind::KickLift, round_to(KICK_LIFT, dt), Support::of_stance(other(*foot))),
                    (PhaseKind::KickWindUp, round_to(KICK_WIND_UP, dt), Support::of_stance(other(*foot))),
                    (
                        PhaseKind::KickStrike,
                        round_to(kick_strike_duration(*strength), dt).max(dt),
                        Support::of_stance(other(*foot)),
                    ),
                    (PhaseKind::KickRetract, round_to(KICK_RETRACT, dt), Support::of_stance(other(*foot))),
                    (PhaseKind::KickLower, round_to(KICK_LOWER, dt), Support::of_stance(other(*foot))),
                    (PhaseKind::KickReturn, round_to(KICK_SHIFT.max(ds), dt), Support::Double),
                ];
                let mut bounds = vec![t0];
                for (kind, d, sup) in durations {
                    phases.push(Phase { kind, t0: t, t1: t + d, support: sup, statement: pa.statement });
                    t += d;
                    bounds.push(t);
                }
                let on_support = zmp_on(&support, sole, 0.0);
                zmp_knots.push((bounds[1], on_support));
                zmp_knots.push((bounds[6], on_support));
                zmp_knots.push((bounds[7], mid(&current)));
                ground_knots.push((bounds[1], support.z));
                ground_knots.push((bounds[6], support.z));
                // Kick path along the kick direction through the home foothold, C² through its knots:
                // wound back, then struck forward over KICK_STRIKE_DISTANCE (the strength sets the
                // speed). The wind-back stops short of the support foot (a kick sideways winds back
                // towards it), and the strike is longer ahead by what the wind-back lost.
                let (sd, cd) = direction.sin_cos();
                let h = sole.ankle_height;
                let at = |s: f64| Foothold { x: home.x + cd * s, y: home.y + sd * s, ..home };
                let times = [bounds[1], bounds[2], bounds[3], bounds[4], bounds[5], bounds[6]];
                let along_curve = |wind_back: f64| {
                    let along = [0.0, 0.0, -wind_back, KICK_STRIKE_DISTANCE - wind_back, 0.0, 0.0];
                    Curve::rest_at_knots(&(0..6).map(|i| (times[i], along[i])).collect::<Vec<_>>())
                };
                // Closest approach to the support sole along the path as sampled (the footholds
                // may be rotated against each other, so the ends of the path are not enough).
                let closest = |c: &Curve| {
                    let steps = ((times[5] - times[0]) / 0.01).ceil().max(1.0) as usize;
                    (0..=steps)
                        .map(|i| {
                            let p = at(c.eval(times[0] + (times[5] - times[0]) * i as f64 / steps as f64).p);
                            (sole_gap(&p, &support, sole), p)
                        })
                        .fold((f64::INFINITY, home), |a, b| if b.0 < a.0 { b } else { a })
                };
                // The longest wind-back up to the standard one (5 mm steps) whose path clears the
                // support foot: shorter where winding back would reach towards it. It is never
                // lengthened to end the strike short of the foothold: the foot strikes through the
                // point it was lined up on, or the kick is refused.
                let mut along = along_curve(KICK_WIND_BACK);
                let mut nearest = closest(&along);
                let steps = (KICK_WIND_BACK / KICK_SPLIT_STEP).round() as usize;
                for i in (0..=steps).rev() {
                    let c = along_curve(i as f64 * KICK_SPLIT_STEP);
                    let g = closest(&c);
                    if g.0 >= KICK_FOOT_GAP - 1e-9 {
                        (along, nearest) = (c, g);
                        break;
                    }
                }
                let (gap, p) = nearest;
                if gap < KICK_FOOT_GAP - 1e-9 {
                    errors.push(TimingError {
                        statement: pa.statement,
                        kind: TimingErrorKind::KickDirection,
                        message: format!(
                            "a {:?} kick toward {:.0} deg (world) with the robot facing {:.0} deg would strike \
                             the support foot: the kicking sole {} at ({:.3}, {:.3}) m (at least {:.0} mm needed)",
                            foot,
                            direction.to_degrees(),
                            home.yaw.to_degrees(),
                            if gap > 0.0 {
                                format!("comes within {:.1} mm of it", gap * 1000.0)
                            } else {
                                "runs into it".to_string()
                            },
                            p.x,
                            p.y,
                            KICK_FOOT_GAP * 1000.0
                        ),
                    });
                }
                let samples: Vec<f64> = (0..6).map(|i| along.eval(times[i]).p).collect();
                let kx: Vec<(f64, f64)> = (0..6).map(|i| (times[i], home.x + cd * samples[i])).collect();
                let ky: Vec<(f64, f64)> = (0..6).map(|i| (times[i], home.y + sd * samples[i])).collect();
                let up = [0.0, KICK_LIFT_HEIGHT, KICK_LIFT_HEIGHT + 0.01, KICK_LIFT_HEIGHT, KICK_LIFT_HEIGHT, 0.0];
                let kz: Vec<(f64, f64)> = (0..6).map(|i| (times[i], home.z + h + up[i])).collect();
                feet[ki].moves.push(FootMove {
                    ta: bounds[1],
                    tb: bounds[6],
                    t_lift: bounds[1],
                    t_land: bounds[6],
                    from: home,
                    to: home,
                    pitch: [
                        Curve::rest_through(&[(bounds[1] - dt, 0.0), (bounds[1], 0.0)]),
                        Curve::rest_through(&[(bounds[1], 0.0), (bounds[6], 0.0)]),
                        Curve::rest_through(&[(bounds[6], 0.0), (bounds[6] + dt, 0.0)]),
                    ],
                    // At rest at each knot along the kick: the strike is one minimum-jerk move whose
                    // peak speed is the strength's (`kick_strike_duration`).
                    path: [Curve::rest_at_knots(&kx), Curve::rest_at_knots(&ky), Curve::rest_through(&kz)],
                    yaw: Quintic::rest_to_rest(bounds[1], home.yaw, bounds[6], home.yaw),
                    kick: Some(KickSwing {
                        home: [home.x, home.y],
                        side: [-home.yaw.sin(), home.yaw.cos()],
                        hip: [(home.x + support.x) / 2.0, (home.y + support.y) / 2.0],
                    }),
                });
                swings.push(SwingRecord {
                    statement: pa.statement,
                    foot: *foot,
                    from: home,
                    to: home,
                    t_window_start: bounds[1],
                    t_liftoff: bounds[1],
                    t_touchdown: bounds[6],
                    t_window_end: bounds[6],
                    stance: support,
                    obstacle_height: home.z,
                    apex_sole_z: home.z + KICK_LIFT_HEIGHT,
                    kick: true,
                    sole_mode: g.sole_mode,
                });
                footsteps[resting[ki]].t_liftoff = bounds[1];
                footsteps.push(FootstepTiming {
                    foothold: home,
                    t_touchdown: bounds[6],
                    t_liftoff: f64::NAN,
                    statement: pa.statement,
                });
                resting[ki] = footsteps.len() - 1;
            }
        }
    }
    // Stop: both feet, the ZMP back to the middle, the CoM settles.
    let ds_last = gait_of(last_statement).map_or(0.6, |g| round_to(g.double_support, dt));
    let t_stop = t;
    let settle = round_to(STOP_HOLD, dt);
    let ground_end = (current[0].z + current[1].z) / 2.0;
    zmp_knots.push((t + ds_last, mid(&current)));
    ground_knots.push((t + ds_last, ground_end));
    t += ds_last + settle;
    zmp_knots.push((t, mid(&current)));
    ground_knots.push((t, ground_end));
    phases.push(Phase {
        kind: PhaseKind::Stop,
        t0: t_stop,
        t1: t,
        support: Support::Double,
        statement: last_statement,
    });
    if !errors.is_empty() {
        return Err(errors);
    }
    let sample_count = (t / dt).round() as usize + 1;
    for f in &mut footsteps {
        if f.t_liftoff.is_nan() {
            f.t_liftoff = t;
        }
    }
    dedup_knots(&mut zmp_knots);
    dedup_knots(&mut ground_knots);
    Ok(Timeline { dt, sample_count, phases, sole: *sole, feet, zmp_knots, ground_knots, footsteps, swings })
}

fn dedup_knots<T>(k: &mut Vec<(f64, T)>) {
    // Keep the last of knots at the same time so a segment never has zero length.
    let mut out: Vec<(f64, T)> = Vec::with_capacity(k.len());
    for item in k.drain(..) {
        if let Some(last) = out.last()
            && item.0 <= last.0 + 1e-9
        {
            out.pop();
        }
        out.push(item);
    }
    *k = out;
}

impl Support {
    pub fn of_stance(stance: Foot) -> Support {
        match stance {
            Foot::Left => Support::Left,
            Foot::Right => Support::Right,
        }
    }
}

impl Timeline {
    pub fn time(&self, k: usize) -> f64 {
        k as f64 * self.dt
    }

    pub fn duration(&self) -> f64 {
        self.time(self.sample_count - 1)
    }

    /// Both feet at `t` (left, right).
    pub fn feet(&self, t: f64) -> [FootState; 2] {
        [self.feet[0].eval(t, &self.sole), self.feet[1].eval(t, &self.sole)]
    }

    /// Index of the phase active at `t` (the last one that started).
    pub fn phase_at(&self, t: f64) -> usize {
        self.phases.partition_point(|p| p.t0 <= t + 1e-9).saturating_sub(1)
    }

    /// Fills the ZMP reference (x, y per sample), rest-to-rest quintics between knots.
    pub fn zmp_reference(&self, x: &mut Vec<f64>, y: &mut Vec<f64>) {
        x.clear();
        y.clear();
        sample_knots(&self.zmp_knots, self.dt, self.sample_count, |v| {
            x.push(v[0]);
            y.push(v[1]);
        });
    }

    /// The support-surface height the CoM height follows (m, per sample).
    pub fn ground_height(&self, out: &mut Vec<Pva>) {
        Self::sample_scalar(&self.ground_knots, self.dt, self.sample_count, out);
    }

    /// Samples `n` values every `dt` of the scalar through `knots`: minimum-jerk (rest-to-rest
    /// quintic) segments between knots, held before the first and after the last.
    pub fn sample_scalar(knots: &[(f64, f64)], dt: f64, n: usize, out: &mut Vec<Pva>) {
        out.clear();
        let knots: Vec<(f64, [f64; 2])> = knots.iter().map(|&(t, z)| (t, [z, 0.0])).collect();
        let mut seg = 0;
        for k in 0..n {
            let t = k as f64 * dt;
            while seg + 1 < knots.len() && t > knots[seg + 1].0 {
                seg += 1;
            }
            if seg + 1 >= knots.len() {
                out.push(Pva::rest(knots[seg].1[0]));
            } else {
                let (t0, a) = knots[seg];
                let (t1, b) = knots[seg + 1];
                out.push(Quintic::rest_to_rest(t0, a[0], t1, b[0]).eval(t));
            }
        }
    }
}

fn sample_knots(knots: &[(f64, [f64; 2])], dt: f64, n: usize, mut f: impl FnMut([f64; 2])) {
    let mut seg = 0;
    for k in 0..n {
        let t = k as f64 * dt;
        while seg + 1 < knots.len() && t > knots[seg + 1].0 {
            seg += 1;
        }
        if seg + 1 >= knots.len() {
            f(knots[seg].1);
            continue;
        }
        let (t0, a) = knots[seg];
        let (t1, b) = knots[seg + 1];
        let qx = Quintic::rest_to_rest(t0, a[0], t1, b[0]).eval(t).p;
        let qy = Quintic::rest_to_rest(t0, a[1], t1, b[1]).eval(t).p;
        f([qx, qy]);
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::plan::PlannedAction;

    const SOLE: SoleGeometry = SoleGeometry { heel: 0.045, toe: 0.085, inner: 0.03, outer: 0.045, ankle_height: 0.035 };

    #[test]
    fn a_pitched_sole_reaches_no_further_than_the_planner_sweeps() {
        let reach = pitched_sole_reach(MAX_SWING_PITCH, SOLE.ankle_height, SOLE.heel.min(SOLE.toe));
        let mut furthest: f64 = 0.0;
        for i in -100..=100 {
            let pitch = MAX_SWING_PITCH * i as f64 / 100.0;
            let f = FootState {
                ankle: [0.0, 0.0, SOLE.ankle_height],
                yaw: 0.0,
                pitch,
                roll: 0.0,
                contact: Contact::Air,
                foothold: foothold(Foot::Left, 0.0, 0.0, 0.0),
            };
            for c in crate::verify::sole_corners(&f, Foot::Left, &SOLE) {
                let beyond = (c[0] - SOLE.toe).max(-SOLE.heel - c[0]);
                assert!(
                    beyond <= reach + 1e-12,
                    "pitch {pitch}: corner {c:?} {beyond} m beyond the sole, sweep {reach}"
                );
                furthest = furthest.max(beyond);
            }
        }
        // Tight: THBIP-II's heel swings out 10.4 mm at 0.42 rad toe down.
        assert!(furthest > reach - 1e-4 && (reach - 0.0104).abs() < 1e-4, "furthest {furthest}, reach {reach}");
    }

    fn foothold(foot: Foot, x: f64, y: f64, z: f64) -> Foothold {
        Foothold { foot, x, y, z, yaw: 0.0 }
    }

    fn build_one(
        start: [Foothold; 2],
        actions: Vec<Action>,
        sole_mode: SoleMode,
    ) -> Result<Timeline, Vec<TimingError>> {
        let gait = Gait { sole_mode, ..crate::footstep::scenarios::default_gait() };
        let actions = actions.into_iter().map(|action| PlannedAction { action, statement: 0 }).collect();
        build(&MotionPlan { start, actions, navigation: vec![] }, &[&gait], &SOLE, 0.005)
    }

    #[test]
    fn sole_gap_is_the_distance_between_parallel_feet() {
        let l = foothold(Foot::Left, 0.0, 0.05, 0.0);
        // Side by side 10 cm apart: 10 cm − inner − inner = 4 cm.
        assert!((sole_gap(&foothold(Foot::Right, 0.0, -0.05, 0.0), &l, &SOLE) - 0.04).abs() < 1e-12);
        // 20 cm ahead: 20 cm − toe − heel = 7 cm.
        assert!((sole_gap(&foothold(Foot::Right, 0.20, 0.05, 0.0), &l, &SOLE) - 0.07).abs() < 1e-12);
        // On top of each other: overlapping (negative).
        assert!(sole_gap(&foothold(Foot::Right, 0.0, 0.05, 0.0), &l, &SOLE) < 0.0);
    }

    #[test]
    fn level_soles_meet_the_stance_foot_behind_its_centre_on_a_step_up() {
        let start = [foothold(Foot::Left, 0.0, 0.05, 0.0), foothold(Foot::Right, 0.0, -0.05, 0.0)];
        let up = foothold(Foot::Left, 0.17, 0.05, 0.04);
        let steps = vec![
            Action::Step { to: up, obstacle_height: 0.04, edge_near_lift_off: false },
            Action::Step {
                to: foothold(Foot::Right, 0.35, -0.05, 0.08),
                obstacle_height: 0.08,
                edge_near_lift_off: false,
            },
        ];
        let tl = build_one(start, steps.clone(), SoleMode::Level).expect("timeline");
        // The right foot lifts off flat from 17 cm behind: the ZMP reaches the left sole
        // level_zmp_travel behind its centre, and is as far ahead at touchdown.
        let sw = tl.swings[1];
        let travel = level_zmp_travel(&SOLE);
        assert!((travel - 0.0275).abs() < 1e-12);
        let centre = zmp_on(&up, &SOLE, 0.0);
        let at = |t: f64| tl.zmp_knots.iter().find(|k| (k.0 - t).abs() < 1e-9).expect("knot").1;
        assert!((at(sw.t_liftoff)[0] - (centre[0] - travel)).abs() < 1e-12);
        assert!((at(sw.t_touchdown)[0] - (centre[0] + travel)).abs() < 1e-12);
        // Heel-toe soles: the trailing foot rises onto its toe, and the ZMP meets the stance sole
        // at its centre.
        let natural = build_one(start, steps, SoleMode::HeelToe).expect("timeline");
        let sw = natural.swings[1];
        let at = |t: f64| natural.zmp_knots.iter().find(|k| (k.0 - t).abs() < 1e-9).expect("knot").1;
        assert!((at(sw.t_liftoff)[0] - centre[0]).abs() < 1e-12);
    }

    #[test]
    fn a_side_kick_rolls_the_sole_in_the_air_and_rests_at_its_knots() {
        let start = [foothold(Foot::Left, 0.0, 0.05, 0.0), foothold(Foot::Right, 0.0, -0.05, 0.0)];
        let kick = Action::Kick { foot: Foot::Right, strength: 0.8, direction: -std::f64::consts::FRAC_PI_2 };
        let tl = build_one(start, vec![kick], SoleMode::HeelToe).expect("timeline");
        let phase = |k: PhaseKind| tl.phases.iter().find(|p| p.kind == k).expect("phase").clone();
        let (lift, strike, lower) =
            (phase(PhaseKind::KickLift), phase(PhaseKind::KickStrike), phase(PhaseKind::KickLower));
        // Towards the left foot the wind-back stops 15 mm short of it (4 cm gap at home: 2.5 cm
        // instead of 5 cm).
        let wound = tl.feet(strike.t0)[1];
        let wind_back = wound.ankle[1] + 0.05;
        assert!((wind_back - 0.025).abs() < 1e-9, "wound back to {:?}", wound.ankle);
        // Out to the right the sole rolls with the leg (its left edge up: roll < 0 to the right).
        let struck = tl.feet(strike.t1)[1];
        let reach = KICK_STRIKE_DISTANCE - wind_back;
        assert!((struck.ankle[1] - (-0.05 - reach)).abs() < 1e-9, "struck to {:?}", struck.ankle);
        assert!((struck.roll - (-reach).atan2(KICK_LEG_SPAN)).abs() < 1e-12, "roll {}", struck.roll);
        // Peak speed of the strike at its middle = kick_speed, along −y.
        let mid = (strike.t0 + strike.t1) / 2.0;
        let h = 1e-5;
        let v = (tl.feet(mid + h)[1].ankle[1] - tl.feet(mid - h)[1].ankle[1]) / (2.0 * h);
        let dur = strike.t1 - strike.t0;
        assert!((v + 1.875 * KICK_STRIKE_DISTANCE / dur).abs() < 1e-6, "strike speed {v}");
        // Level and at its foothold at lift-off and touchdown.
        for t in [lift.t0, lower.t1] {
            let f = tl.feet(t)[1];
            assert!(f.roll.abs() < 1e-12 && (f.ankle[1] + 0.05).abs() < 1e-12, "{f:?}");
        }
    }

    #[test]
    fn a_kick_across_the_support_foot_is_a_kick_direction_error() {
        let start = [foothold(Foot::Left, 0.0, 0.05, 0.0), foothold(Foot::Right, 0.0, -0.05, 0.0)];
        let kick = Action::Kick { foot: Foot::Right, strength: 0.8, direction: std::f64::consts::FRAC_PI_2 };
        let e = build_one(start, vec![kick], SoleMode::HeelToe).expect_err("crosses the left foot");
        assert_eq!(e[0].kind, TimingErrorKind::KickDirection, "{e:?}");
        // The left foot kicking out to its left is fine.
        let kick = Action::Kick { foot: Foot::Left, strength: 0.8, direction: std::f64::consts::FRAC_PI_2 };
        assert!(build_one(start, vec![kick], SoleMode::HeelToe).is_ok());
    }
}
