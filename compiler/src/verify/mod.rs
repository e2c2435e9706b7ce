//! Verification of every control sample: ZMP, limits, torques, friction, clearance, bus budget.
//!
//! Nothing is clipped or changed: the verifier only reads the motion. Every violated check becomes
//! one diagnostic per (check, statement) at the statement's span, naming the quantity, the worst
//! value, the limit, the time and a hint; the statement's expansion trace is attached as related
//! labels. Codes: see [`codes`] and `docs/errors/E05*.md`.

pub mod bus;
pub mod geometry;

use crate::gait::timeline::{Contact, FootState, SoleGeometry, Timeline};
use crate::gait::whole_body::{Motion, support_surface};
use crate::robot::{self, Data, Foot, JOINT_NAMES, Model, NQ};
use bus::CycleSchedule;
use geometry::{convex_hull, polygons_overlap, signed_distance};
use language::Diagnostic;
use language::ir::Mission;

/// Diagnostic codes of the gait generator and verifier.
pub mod codes {
    pub const IK_UNREACHABLE: &str = "E0501";
    pub const ZMP_MARGIN: &str = "E0502";
    pub const JOINT_POSITION: &str = "E0503";
    pub const JOINT_VELOCITY: &str = "E0504";
    pub const JOINT_ACCELERATION: &str = "E0505";
    pub const JOINT_TORQUE: &str = "E0506";
    pub const FRICTION: &str = "E0507";
    pub const COLLISION: &str = "E0508";
    pub const CLEARANCE: &str = "E0509";
    pub const BUS_LOAD: &str = "E0510";
    pub const ZMP_TRACKING: &str = "E0511";
    pub const CONTINUITY: &str = "E0512";
    pub const GAIT_TIMING: &str = "E0513";
    pub const KICK_DIRECTION: &str = "E0514";
    pub const OFF_MAP: &str = "E0515";
}

/// Largest joint acceleration the harmonic-drive actuators can produce (rad/s²); URDF has no field.
pub const MAX_JOINT_ACCELERATION: f64 = 150.0;
/// Required ground clearance of the swing sole over terrain between the footholds (m).
pub const SWING_CLEARANCE: f64 = 0.01;
/// Tolerated sole penetration into the floor (m): rounding of the sampled roll geometry.
pub const PENETRATION_TOLERANCE: f64 = 5e-4;
/// Largest permitted multibody ZMP tracking error (m), the target.
pub const MAX_TRACKING_ERROR: f64 = 0.002;
/// Largest joint change between two samples, as a multiple of `velocity limit · dt`.
pub const CONTINUITY_FACTOR: f64 = 1.5;

/// Verification figures of one statement.
#[derive(Clone, Debug, PartialEq)]
pub struct StatementReport {
    pub statement: usize,
    pub min_zmp_margin: f64,
    pub peak_torque_ratio: f64,
    pub peak_velocity_ratio: f64,
    pub bus_load: f64,
    pub samples: usize,
}

#[derive(Clone, Debug)]
pub struct Report {
    pub statements: Vec<StatementReport>,
    pub max_tracking_error: f64,
    pub bus_load: f64,
    /// Per sample: joint torques (N·m), kept for plots and tests.
    pub torques: Vec<[f64; NQ]>,
    /// The code and time (s) of each error found (the worst sample of each check in each
    /// statement), in the order of the diagnostics.
    pub errors: Vec<(&'static str, f64)>,
}

/// The worst violation of one check within one statement.
#[derive(Clone, Debug)]
struct Worst {
    code: &'static str,
    statement: usize,
    /// How far past the limit (for choosing the worst; ≥ 0).
    excess: f64,
    what: String,
    value: f64,
    limit: f64,
    unit: &'static str,
    time: f64,
}

fn help(code: &str) -> &'static str {
    match code {
        codes::IK_UNREACHABLE => "the leg cannot reach the foothold: use shorter steps or a smaller step height",
        codes::ZMP_MARGIN => "use shorter steps, a longer walking cycle or double support, or a smaller zmp_margin",
        codes::JOINT_POSITION => "use shorter or narrower steps, smaller turns, or a lower foot lift",
        codes::JOINT_VELOCITY | codes::JOINT_ACCELERATION => {
            "use a longer walking cycle (slower swing), shorter steps, or a weaker kick"
        }
        codes::JOINT_TORQUE => "use a longer cycle, shorter steps, or a weaker kick",
        codes::FRICTION => "slow down (longer cycle) or shorten the steps so less horizontal force is needed",
        codes::COLLISION => "widen the stance (step_width) or reduce the turn per step",
        codes::CLEARANCE => "raise foot_lift or plan around the obstacle",
        codes::BUS_LOAD => "use a longer control period or pack more values per CAN frame",
        codes::ZMP_TRACKING => "use a longer walking cycle or a gentler kick",
        codes::OFF_MAP => {
            "keep the motion on the map: start further from its edge, or walk or kick in another direction"
        }
        codes::CONTINUITY => "the motion jumps between samples: a leg passes near its stretched-knee singularity",
        _ => "",
    }
}

/// Accumulates the worst violation per (code, statement).
#[derive(Default)]
struct Violations {
    worst: Vec<Worst>,
}

impl Violations {
    #[allow(clippy::too_many_arguments)]
    fn add(
        &mut self,
        code: &'static str,
        statement: usize,
        excess: f64,
        what: impl FnOnce() -> String,
        value: f64,
        limit: f64,
        unit: &'static str,
        time: f64,
    ) {
        match self.worst.iter_mut().find(|w| w.code == code && w.statement == statement) {
            Some(w) if w.excess >= excess => {}
            Some(w) => *w = Worst { code, statement, excess, what: what(), value, limit, unit, time },
            None => self.worst.push(Worst { code, statement, excess, what: what(), value, limit, unit, time }),
        }
    }

    /// Adds another chunk's worst of a check, as if its samples came after those seen so far.
    fn merge(&mut self, w: Worst) {
        match self.worst.iter_mut().find(|x| x.code == w.code && x.statement == w.statement) {
            Some(x) if x.excess >= w.excess => {}
            Some(x) => *x = w,
            None => self.worst.push(w),
        }
    }
}

/// Whether a terrain height is the wall the map stands for off its edge and on unknown cells.
fn off_map(ground: f64) -> bool {
    ground >= crate::world::WALL_MM as f64 / 1000.0 - 1e-6
}

/// Sole corners in the world (xy) and their heights.
pub fn sole_corners(f: &FootState, foot: Foot, sole: &SoleGeometry) -> [[f64; 3]; 4] {
    use crate::robot::fastmath::sin_cos;
    let ((sy, cy), (sp, cp), (sr, cr)) = (sin_cos(f.yaw), sin_cos(f.pitch), sin_cos(f.roll));
    let mut out = [[0.0; 3]; 4];
    for (i, c) in sole.corners(foot).iter().enumerate() {
        // Corner in the ankle frame: (cx, cy, −h); roll about x, pitch about y, then yaw about z.
        let (lx, ly0, lz0) = (c[0], c[1], -sole.ankle_height);
        let (ly, lz) = (ly0 * cr - lz0 * sr, ly0 * sr + lz0 * cr);
        let px = lx * cp + lz * sp;
        let pz = -lx * sp + lz * cp;
        out[i] = [f.ankle[0] + cy * px - sy * ly, f.ankle[1] + sy * px + cy * ly, f.ankle[2] + pz];
    }
    out
}

/// Ground contact points of a foot with sole `corners` ([`sole_corners`]; world xy): four
/// corners when flat, an edge when rolling.
fn contact_points(f: &FootState, corners: &[[f64; 3]; 4], out: &mut Vec<[f64; 2]>) {
    let idx: &[usize] = match f.contact {
        Contact::Flat => &[0, 1, 2, 3],
        Contact::Toe => &[1, 2],
        Contact::Heel => &[0, 3],
        Contact::Air => &[],
    };
    for &i in idx {
        out.push([corners[i][0], corners[i][1]]);
    }
}

/// Checks every sample of `motion`. `terrain(x, y)` is the map height (m).
pub fn verify(
    model: &Model,
    mission: &Mission,
    tl: &Timeline,
    motion: &Motion,
    schedule: &CycleSchedule,
    terrain: &(dyn Fn(f64, f64) -> f64 + Sync),
) -> (Report, Vec<Diagnostic>) {
    verify_with_threads(model, mission, tl, motion, schedule, terrain, 0)
}

/// [`verify`] on `threads` worker threads (0: the machine's parallelism, at most 2); the report
/// and the diagnostics are the same for every thread count.
pub fn verify_with_threads(
    model: &Model,
    mission: &Mission,
    tl: &Timeline,
    motion: &Motion,
    schedule: &CycleSchedule,
    terrain: &(dyn Fn(f64, f64) -> f64 + Sync),
    threads: usize,
) -> (Report, Vec<Diagnostic>) {
    let n = motion.len();
    let dt = motion.dt;
    let bus_load = schedule.load();
    // Contiguous chunks of samples on worker threads, merged in order: the report and the
    // diagnostics are the same for any thread count (the worst value of a check in a statement is
    // its first occurrence, which the in-order merge keeps).
    let threads = crate::gait::whole_body::worker_threads(threads);
    let chunks = if threads <= 1 || n < 256 { 1 } else { threads };
    let size = n.div_ceil(chunks.max(1)).max(1);
    let run = |range: std::ops::Range<usize>| check_samples(model, mission, tl, motion, terrain, bus_load, range);
    let parts: Vec<Partial> = if chunks == 1 {
        vec![run(0..n)]
    } else {
        std::thread::scope(|scope| {
            let run = &run;
            let handles: Vec<_> =
                (0..chunks).map(|c| scope.spawn(move || run((c * size).min(n)..((c + 1) * size).min(n)))).collect();
            handles.into_iter().map(|h| h.join().unwrap_or_else(|p| std::panic::resume_unwind(p))).collect()
        })
    };
    let mut v = Violations::default();
    let mut reports: Vec<StatementReport> = Vec::new();
    let mut torques = Vec::with_capacity(n);
    for part in parts {
        torques.extend(part.torques);
        for r in part.reports {
            match reports.iter_mut().find(|x| x.statement == r.statement) {
                Some(x) => {
                    x.min_zmp_margin = x.min_zmp_margin.min(r.min_zmp_margin);
                    x.peak_torque_ratio = x.peak_torque_ratio.max(r.peak_torque_ratio);
                    x.peak_velocity_ratio = x.peak_velocity_ratio.max(r.peak_velocity_ratio);
                    x.samples += r.samples;
                }
                None => reports.push(r),
            }
        }
        for w in part.violations.worst {
            v.merge(w);
        }
    }
    let max_tracking_error = motion.max_tracking_error();
    let mut diags = Vec::new();
    let span_of = |st: usize| mission.statements.get(st).map_or(mission.span, |s| s.span);
    if max_tracking_error > MAX_TRACKING_ERROR {
        let (k, _) = motion
            .zmp
            .iter()
            .zip(&motion.zmp_ref)
            .map(|(z, r)| (z[0] - r[0]).hypot(z[1] - r[1]))
            .enumerate()
            .fold((0, 0.0), |b, (i, e)| if e > b.1 { (i, e) } else { b });
        let st = tl.phases[tl.phase_at(k as f64 * dt)].statement;
        v.add(
            codes::ZMP_TRACKING,
            st,
            max_tracking_error,
            || "multibody ZMP tracking error".into(),
            max_tracking_error,
            MAX_TRACKING_ERROR,
            "m",
            k as f64 * dt,
        );
    }
    if bus_load > schedule.max_load {
        diags.push(
            Diagnostic::error(
                codes::BUS_LOAD,
                format!(
                    "CAN bus load {:.1} % exceeds {:.0} % ({} bits per {:.1} ms cycle at {} bit/s, worst-case stuffing)",
                    bus_load * 100.0,
                    schedule.max_load * 100.0,
                    schedule.bits_per_cycle_worst(),
                    schedule.period * 1000.0,
                    schedule.bitrate
                ),
                mission.robot_span,
                "robot used here",
            )
            .with_help(help(codes::BUS_LOAD)),
        );
    }
    v.worst.sort_by(|a, b| (a.statement, a.code).cmp(&(b.statement, b.code)));
    let errors = v.worst.iter().filter(|w| w.code != codes::ZMP_TRACKING).map(|w| (w.code, w.time)).collect();
    for w in &v.worst {
        let fmt = |x: f64| if w.unit == "m" { format!("{:.1} mm", x * 1000.0) } else { format!("{x:.3} {}", w.unit) };
        // A check without a quantity (unit "") says only what happened, and when.
        let msg = if w.unit.is_empty() {
            format!("{} at t = {:.3} s", w.what, w.time)
        } else {
            format!("{}: {} vs limit {} at t = {:.3} s", w.what, fmt(w.value), fmt(w.limit), w.time)
        };
        let mut d =
            Diagnostic::error(w.code, msg, span_of(w.statement), "the motion of this statement violates the limit")
                .with_help(help(w.code));
        if w.code == codes::ZMP_TRACKING {
            d.severity = language::Severity::Warning;
        }
        if let Some(s) = mission.statements.get(w.statement) {
            for tr in &s.trace {
                d = d.with_related(*tr, "expanded from here");
            }
        }
        diags.push(d);
    }
    reports.sort_by_key(|r| r.statement);
    (Report { statements: reports, max_tracking_error, bus_load, torques, errors }, diags)
}

/// What one chunk of samples found.
struct Partial {
    reports: Vec<StatementReport>,
    violations: Violations,
    torques: Vec<[f64; NQ]>,
}

/// Every per-sample check on the samples `range` of `motion`.
fn check_samples(
    model: &Model,
    mission: &Mission,
    tl: &Timeline,
    motion: &Motion,
    terrain: &(dyn Fn(f64, f64) -> f64 + Sync),
    bus_load: f64,
    range: std::ops::Range<usize>,
) -> Partial {
    let n = motion.len();
    let dt = motion.dt;
    let mu = model.config.contact.friction;
    let sole = &tl.sole;
    let mut data = Data::new(model);
    let mut v = Violations::default();
    let mut reports: Vec<StatementReport> = Vec::new();
    let mut torques = Vec::with_capacity(range.len());
    let mut points: Vec<[f64; 2]> = Vec::with_capacity(8);
    let mut hull: Vec<[f64; 2]> = Vec::with_capacity(8);
    let reuse = motion.dynamics.len() == n;
    for k in range {
        let t = k as f64 * dt;
        let phase = &tl.phases[tl.phase_at(t)];
        let st = phase.statement;
        let gait = mission.statements.get(st).map_or(&mission.gait, |s| &s.gait);
        let rep = match reports.iter_mut().position(|r| r.statement == st) {
            Some(i) => &mut reports[i],
            None => {
                reports.push(StatementReport {
                    statement: st,
                    min_zmp_margin: f64::INFINITY,
                    peak_torque_ratio: 0.0,
                    peak_velocity_ratio: 0.0,
                    bus_load,
                    samples: 0,
                });
                reports.last_mut().expect("just pushed")
            }
        };
        rep.samples += 1;
        let feet = &motion.feet[k];
        let corners = [sole_corners(&feet[0], Foot::Left, sole), sole_corners(&feet[1], Foot::Right, sole)];
        // ZMP inside the support polygon with the gait's margin.
        points.clear();
        contact_points(&feet[0], &corners[0], &mut points);
        contact_points(&feet[1], &corners[1], &mut points);
        convex_hull(&points, &mut hull);
        let z = motion.zmp[k];
        let margin = signed_distance(&hull, z);
        rep.min_zmp_margin = rep.min_zmp_margin.min(margin);
        if margin < gait.zmp_margin {
            v.add(
                codes::ZMP_MARGIN,
                st,
                gait.zmp_margin - margin,
                || format!("ZMP margin inside the support polygon (ZMP at ({:.3}, {:.3}) m)", z[0], z[1]),
                margin,
                gait.zmp_margin,
                "m",
                t,
            );
        }
        // Joint limits.
        let (q, qd, qdd) = (&motion.q[k], &motion.qd[k], &motion.qdd[k]);
        for (j, joint) in model.joints.iter().enumerate() {
            if q[j] < joint.lower || q[j] > joint.upper {
                let (lim, ex) = if q[j] < joint.lower {
                    (joint.lower, joint.lower - q[j])
                } else {
                    (joint.upper, q[j] - joint.upper)
                };
                v.add(codes::JOINT_POSITION, st, ex, || format!("{} position", JOINT_NAMES[j]), q[j], lim, "rad", t);
            }
            let vr = qd[j].abs() / joint.velocity;
            rep.peak_velocity_ratio = rep.peak_velocity_ratio.max(vr);
            if vr > 1.0 {
                v.add(
                    codes::JOINT_VELOCITY,
                    st,
                    vr - 1.0,
                    || format!("{} speed", JOINT_NAMES[j]),
                    qd[j].abs(),
                    joint.velocity,
                    "rad/s",
                    t,
                );
            }
            if qdd[j].abs() > MAX_JOINT_ACCELERATION {
                v.add(
                    codes::JOINT_ACCELERATION,
                    st,
                    qdd[j].abs() / MAX_JOINT_ACCELERATION - 1.0,
                    || format!("{} acceleration", JOINT_NAMES[j]),
                    qdd[j].abs(),
                    MAX_JOINT_ACCELERATION,
                    "rad/s²",
                    t,
                );
            }
            if k > 0 {
                let jump = (q[j] - motion.q[k - 1][j]).abs();
                let lim = CONTINUITY_FACTOR * joint.velocity * dt;
                if jump > lim {
                    v.add(
                        codes::CONTINUITY,
                        st,
                        jump / lim - 1.0,
                        || format!("{} change between samples", JOINT_NAMES[j]),
                        jump,
                        lim,
                        "rad",
                        t,
                    );
                }
            }
        }
        // Torques and contact forces.
        // The generator's last pass computed them with this motion's q, qd, qdd; recompute only
        // when it did not (or when the motion was edited and its dynamics cleared).
        let sample_dynamics = match motion.dynamics.get(k) {
            Some(d) if reuse => *d,
            _ => {
                let cfg = motion.config(k);
                robot::rnea(model, &mut data, &cfg, &motion.velocity(k), &motion.acceleration(k));
                robot::support_wrenches(model, &mut data, phase.support, support_surface(feet)).copied()
            }
        };
        match sample_dynamics {
            Ok(sd) => {
                let tau = sd.tau;
                for (j, joint) in model.joints.iter().enumerate() {
                    let r = tau[j].abs() / joint.effort;
                    rep.peak_torque_ratio = rep.peak_torque_ratio.max(r);
                    if r > 1.0 {
                        v.add(
                            codes::JOINT_TORQUE,
                            st,
                            r - 1.0,
                            || format!("{} torque", JOINT_NAMES[j]),
                            tau[j].abs(),
                            joint.effort,
                            "N·m",
                            t,
                        );
                    }
                }
                for foot in [Foot::Left, Foot::Right] {
                    let cw = sd.foot(foot);
                    if cw.share <= 0.0 {
                        continue;
                    }
                    let ft = cw.force.xy().norm();
                    let fz = cw.force.z;
                    if fz <= 0.0 || ft > mu * fz {
                        let ratio = if fz > 0.0 { ft / fz } else { f64::INFINITY };
                        v.add(
                            codes::FRICTION,
                            st,
                            ratio - mu,
                            || format!("{foot:?} foot tangential/normal force ratio (friction cone)"),
                            ratio,
                            mu,
                            "",
                            t,
                        );
                    }
                }
                torques.push(tau);
            }
            Err(e) => {
                v.add(codes::FRICTION, st, 1.0, || format!("vertical ground reaction ({e})"), 0.0, 0.0, "N", t);
                torques.push([0.0; NQ]);
            }
        }
        // Penetration, foot–foot collision, swing clearance.
        for (i, foot) in [Foot::Left, Foot::Right].into_iter().enumerate() {
            let f = &feet[i];
            for c in &corners[i] {
                let ground = if f.contact == Contact::Air { terrain(c[0], c[1]) } else { f.foothold.z };
                if off_map(ground) {
                    let what = || {
                        format!(
                            "{foot:?} sole leaves the map (off its edge or over an unknown cell) at ({:.2} m, {:.2} m)",
                            c[0], c[1]
                        )
                    };
                    v.add(codes::OFF_MAP, st, 1.0, what, 0.0, 0.0, "", t);
                    continue;
                }
                let depth = ground - c[2];
                if depth > PENETRATION_TOLERANCE {
                    v.add(
                        codes::COLLISION,
                        st,
                        depth,
                        || format!("{foot:?} sole below the floor by"),
                        depth,
                        PENETRATION_TOLERANCE,
                        "m",
                        t,
                    );
                }
            }
        }
        let lo = |c: &[[f64; 3]; 4]| c.iter().map(|p| p[2]).fold(f64::INFINITY, f64::min);
        let hi = |f: &FootState| f.ankle[2] + 0.02;
        let z_overlap = lo(&corners[0]) < hi(&feet[1]) && lo(&corners[1]) < hi(&feet[0]);
        if z_overlap {
            let a = corners[0].map(|c| [c[0], c[1]]);
            let b = corners[1].map(|c| [c[0], c[1]]);
            if polygons_overlap(&a, &b) {
                v.add(codes::COLLISION, st, 1.0, || "left and right soles overlap".to_string(), 0.0, 0.0, "m", t);
            }
        }
        for (i, foot) in [Foot::Left, Foot::Right].into_iter().enumerate() {
            if feet[i].contact != Contact::Air {
                continue;
            }
            // Swings are in time order: the current one is among the last that lifted off.
            let started = tl.swings.partition_point(|s| s.t_liftoff <= t);
            let Some(sw) = tl.swings[..started].iter().rev().take(2).find(|s| s.foot == foot && t <= s.t_touchdown)
            else {
                continue;
            };
            let frac = (t - sw.t_liftoff) / (sw.t_touchdown - sw.t_liftoff);
            if !(0.2..=0.8).contains(&frac) {
                continue;
            }
            // Terrain above the feet's own surfaces is what must be cleared.
            let base = sw.from.z.max(sw.to.z);
            for c in &corners[i] {
                let ground = terrain(c[0], c[1]);
                // Reported once, as E0515, by the check above.
                if off_map(ground) {
                    continue;
                }
                if ground > base + 1e-3 || sw.kick {
                    let gap = c[2] - ground;
                    if gap < SWING_CLEARANCE {
                        v.add(
                            codes::CLEARANCE,
                            st,
                            SWING_CLEARANCE - gap,
                            || format!("{foot:?} swing sole clearance over the map"),
                            gap,
                            SWING_CLEARANCE,
                            "m",
                            t,
                        );
                    }
                }
            }
        }
    }
    Partial { reports, violations: v, torques }
}
