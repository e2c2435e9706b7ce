//! `thbipc run --dry-run`: encode every play cycle's frames exactly as playback sends them (SYNC,
//! then the setpoint groups), decode them back from the captured bytes, and check the decoded
//! motion with this crate's own forward kinematics ([`crate::fk`], independent of the gait
//! generator and of `compiler::robot`):
//!
//! - frame timing: one SYNC per period at `k·T` exactly, sequence and sample counters in step, every
//!   setpoint group once per cycle, the cycle's worst-case bits within the bus budget;
//! - decode round trip within half an LSB of the bundle;
//! - joint position limits and velocity limits on the decoded setpoints;
//! - a supporting foot touches its surface and its contact corners do not slide;
//! - no sole point below the surface under it (floor, or a footstep's sole rectangle at its height);
//! - the soles of the two feet never overlap.

use crate::fk::{Kinematics, base_pose};
use crate::load::Playable;
use crate::protocol::{self, FrameKind, Layout, MasterState};
use crate::robot::RobotSetup;
use crate::transport::{CaptureTransport, Transport};
use compiler::bundle::Support;
use nalgebra::{Isometry3, Point3};
use std::collections::BTreeMap;
use std::fmt;
use std::time::Duration;

/// Tolerances (m unless noted).
#[derive(Clone, Copy, Debug)]
pub struct DryRunConfig {
    /// A supporting foot's lowest sole point must be within this of its surface.
    pub contact_tolerance: f64,
    /// A contact corner may move this far horizontally while it stays in contact.
    pub slip_tolerance: f64,
    /// Penetration allowed below a surface (quantisation of the decoded angles).
    pub penetration_tolerance: f64,
}

impl Default for DryRunConfig {
    fn default() -> Self {
        DryRunConfig { contact_tolerance: 0.003, slip_tolerance: 0.002, penetration_tolerance: 0.002 }
    }
}

#[derive(Clone, Debug, PartialEq)]
pub struct Violation {
    pub t: f64,
    pub kind: &'static str,
    pub detail: String,
    /// `file:line:column` of the mission statement that produced the phase, when known.
    pub source: Option<String>,
}

#[derive(Clone, Debug, Default)]
pub struct DryRunReport {
    pub cycles: usize,
    pub frames: usize,
    pub bits_per_cycle: u32,
    pub bus_load: f64,
    pub max_roundtrip_error: f64,
    pub max_slip: f64,
    pub max_penetration: f64,
    pub min_foot_gap: f64,
    pub counts: BTreeMap<&'static str, usize>,
    /// The first violations (at most 50).
    pub violations: Vec<Violation>,
}

impl DryRunReport {
    pub fn ok(&self) -> bool {
        self.counts.is_empty()
    }

    fn violation(&mut self, v: Violation) {
        *self.counts.entry(v.kind).or_default() += 1;
        if self.violations.len() < 50 {
            self.violations.push(v);
        }
    }
}

impl fmt::Display for DryRunReport {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        writeln!(f, "dry run: {} cycles, {} frames encoded and decoded", self.cycles, self.frames)?;
        writeln!(f, "  bus: {} bits per cycle worst case, {:.1} % load", self.bits_per_cycle, self.bus_load * 100.0)?;
        writeln!(f, "  decode round trip: max error {:.6} rad", self.max_roundtrip_error)?;
        writeln!(
            f,
            "  stance slip max {:.3} mm, deepest sole point {:.3} mm below its surface, closest soles {:.1} mm apart",
            self.max_slip * 1e3,
            self.max_penetration * 1e3,
            self.min_foot_gap * 1e3
        )?;
        if self.ok() {
            return writeln!(f, "  result: OK, no violations");
        }
        let total: usize = self.counts.values().sum();
        writeln!(f, "  result: {total} VIOLATIONS")?;
        for (k, n) in &self.counts {
            writeln!(f, "    {k}: {n}")?;
        }
        for v in &self.violations {
            write!(f, "  t={:.3} s {}: {}", v.t, v.kind, v.detail)?;
            if let Some(s) = &v.source {
                write!(f, " (from {s})")?;
            }
            writeln!(f)?;
        }
        Ok(())
    }
}

/// The frames of play cycle `k` as playback sends them: SYNC, then every setpoint group.
pub fn encode_play_cycle(
    layout: &Layout,
    k: usize,
    q: &[f64],
    t: Duration,
    out: &mut dyn Transport,
) -> Result<(), String> {
    out.send(&protocol::encode_sync(k as u16, MasterState::Play, k as u32), t).map_err(|e| e.to_string())?;
    for chunk in &layout.setpoint {
        let f = protocol::encode_setpoint(chunk, q)
            .map_err(|e| format!("joint {} = {} rad does not fit a frame", e.joint, e.value))?;
        out.send(&f, t).map_err(|e| e.to_string())?;
    }
    Ok(())
}

/// Sole outline points (corners, edge midpoints, centre) in the foot frame.
fn sole_points(robot: &RobotSetup, left: bool) -> [Point3<f64>; 9] {
    let s = robot.sole;
    let (ymin, ymax) = if left { (-s.inner, s.outer) } else { (-s.outer, s.inner) };
    let z = -s.ankle_height;
    let (xm, ym) = ((s.toe - s.heel) / 2.0, (ymin + ymax) / 2.0);
    [
        Point3::new(s.toe, ymin, z),
        Point3::new(s.toe, ymax, z),
        Point3::new(-s.heel, ymax, z),
        Point3::new(-s.heel, ymin, z),
        Point3::new(s.toe, ym, z),
        Point3::new(xm, ymax, z),
        Point3::new(-s.heel, ym, z),
        Point3::new(xm, ymin, z),
        Point3::new(xm, ym, z),
    ]
}

/// A footstep's sole rectangle on the ground: (corners xy, height).
struct Surface {
    corners: [[f64; 2]; 4],
    z: f64,
}

fn inside(p: [f64; 2], c: &[[f64; 2]; 4]) -> bool {
    (0..4).all(|i| {
        let (a, b) = (c[i], c[(i + 1) % 4]);
        (b[0] - a[0]) * (p[1] - a[1]) - (b[1] - a[1]) * (p[0] - a[0]) >= -1e-9
    })
}

/// Separating-axis test of two convex quadrilaterals (counter-clockwise); returns the gap (> 0
/// apart, ≤ 0 overlapping) along the best separating edge normal.
fn quad_gap(a: &[[f64; 2]; 4], b: &[[f64; 2]; 4]) -> f64 {
    let mut best = f64::NEG_INFINITY;
    for (p, q) in [(a, b), (b, a)] {
        for i in 0..4 {
            let (e0, e1) = (p[i], p[(i + 1) % 4]);
            let n = [e1[1] - e0[1], -(e1[0] - e0[0])];
            let len = (n[0] * n[0] + n[1] * n[1]).sqrt().max(1e-12);
            let proj = |v: [f64; 2]| (v[0] * n[0] + v[1] * n[1]) / len;
            let pmax = p.iter().map(|&v| proj(v)).fold(f64::NEG_INFINITY, f64::max);
            let qmin = q.iter().map(|&v| proj(v)).fold(f64::INFINITY, f64::min);
            best = best.max(qmin - pmax);
        }
    }
    best
}

fn ccw(mut c: [[f64; 2]; 4]) -> [[f64; 2]; 4] {
    let area: f64 = (0..4).map(|i| c[i][0] * c[(i + 1) % 4][1] - c[(i + 1) % 4][0] * c[i][1]).sum();
    if area < 0.0 {
        c.reverse();
    }
    c
}

/// Runs the dry run of `playable` on `robot`.
pub fn check(
    playable: &Playable,
    robot: &RobotSetup,
    layout: &Layout,
    cfg: &DryRunConfig,
) -> Result<DryRunReport, String> {
    let names: Vec<String> = robot.joints.iter().map(|j| j.name.clone()).collect();
    let kin = Kinematics::from_urdf(&robot.urdf, &names)?;
    let b = &playable.bundle;
    let period = b.header.control_period;
    let n = playable.sample_count();
    let nj = robot.joints.len();

    // 1. Encode exactly as playback would.
    let mut capture = CaptureTransport::default();
    for k in 0..n {
        encode_play_cycle(layout, k, playable.q_at(k), Duration::from_secs_f64(k as f64 * period), &mut capture)?;
    }
    let mut report = DryRunReport {
        cycles: n,
        frames: capture.frames.len(),
        bits_per_cycle: protocol::bits_per_cycle(layout),
        bus_load: protocol::bus_load(layout, robot.bus.bitrate, period),
        min_foot_gap: f64::INFINITY,
        ..DryRunReport::default()
    };
    let source_at = |t: f64| -> Option<String> {
        b.header
            .phases
            .iter()
            .find(|p| t >= p.t_start - 1e-9 && t < p.t_end + 1e-9)
            .map(|p| format!("{}:{}:{}", p.source.file, p.source.line, p.source.column))
    };
    let viol = |report: &mut DryRunReport, t: f64, kind: &'static str, detail: String| {
        report.violation(Violation { t, kind, detail, source: source_at(t) });
    };
    if report.bus_load > robot.bus.max_load {
        let (bits, load) = (report.bits_per_cycle, report.bus_load);
        viol(
            &mut report,
            0.0,
            "bus budget",
            format!("{bits} bits per cycle = {:.1} % > {:.0} %", load * 100.0, robot.bus.max_load * 100.0),
        );
    }

    // 2. Decode the captured bytes back into setpoints, checking the timing of every frame.
    let mut decoded = vec![0.0; n * nj];
    let mut seen = vec![false; layout.setpoint.len()];
    let mut cycle: Option<usize> = None;
    let close = |report: &mut DryRunReport, k: usize, seen: &mut [bool]| {
        if seen.iter().any(|s| !s) {
            let missing = seen.iter().filter(|s| !**s).count();
            report.violation(Violation {
                t: k as f64 * period,
                kind: "frame timing",
                detail: format!("cycle {k}: {missing} setpoint groups missing"),
                source: None,
            });
        }
        seen.iter_mut().for_each(|s| *s = false);
    };
    for (t, f) in &capture.frames {
        let ts = t.as_secs_f64();
        match layout.kind(f.id) {
            FrameKind::Sync => {
                if let Some(k) = cycle {
                    close(&mut report, k, &mut seen);
                }
                let k = cycle.map_or(0, |k| k + 1);
                cycle = Some(k);
                let Some((seq, state, sample)) = protocol::decode_sync(f) else {
                    viol(&mut report, ts, "frame timing", format!("cycle {k}: malformed SYNC"));
                    continue;
                };
                let expect_t = k as f64 * period;
                if (ts - expect_t).abs() > 1e-6 {
                    viol(
                        &mut report,
                        ts,
                        "frame timing",
                        format!("cycle {k}: SYNC at {ts:.6} s, expected {expect_t:.6} s"),
                    );
                }
                if seq != k as u16 || sample != k as u32 || state != MasterState::Play as u8 {
                    viol(
                        &mut report,
                        ts,
                        "frame timing",
                        format!("cycle {k}: SYNC seq {seq} sample {sample}, expected {k}"),
                    );
                }
            }
            FrameKind::Setpoint(c) => {
                let Some(k) = cycle else {
                    viol(&mut report, ts, "frame timing", "setpoint before the first SYNC".into());
                    continue;
                };
                if (ts - k as f64 * period).abs() > 1e-6 {
                    viol(
                        &mut report,
                        ts,
                        "frame timing",
                        format!("cycle {k}: setpoint frame {:03X} outside its cycle", f.id),
                    );
                }
                let c = c as usize;
                if seen[c] {
                    viol(&mut report, ts, "frame timing", format!("cycle {k}: setpoint frame {:03X} sent twice", f.id));
                }
                seen[c] = true;
                if !protocol::decode_setpoint(&layout.setpoint[c], f, &mut decoded[k * nj..(k + 1) * nj]) {
                    viol(
                        &mut report,
                        ts,
                        "frame timing",
                        format!("cycle {k}: setpoint frame {:03X} has the wrong length", f.id),
                    );
                }
            }
            _ => viol(&mut report, ts, "frame timing", format!("unexpected frame {:03X}", f.id)),
        }
    }
    if let Some(k) = cycle {
        close(&mut report, k, &mut seen);
    }
    if cycle.map_or(0, |k| k + 1) != n {
        viol(&mut report, 0.0, "frame timing", format!("{} SYNC frames for {n} samples", cycle.map_or(0, |k| k + 1)));
    }

    // 3. Joint checks on the decoded setpoints.
    let slack = 0.5 * protocol::ANGLE_LSB + 1e-7;
    for k in 0..n {
        let t = k as f64 * period;
        let q = &decoded[k * nj..(k + 1) * nj];
        for (j, ch) in robot.joints.iter().enumerate() {
            let e = (q[j] - playable.q_at(k)[j]).abs();
            report.max_roundtrip_error = report.max_roundtrip_error.max(e);
            if e > slack {
                viol(
                    &mut report,
                    t,
                    "decode",
                    format!("{}: decoded {:.5} rad, bundle {:.5} rad", ch.name, q[j], playable.q_at(k)[j]),
                );
            }
            if q[j] < ch.lower - slack || q[j] > ch.upper + slack {
                viol(
                    &mut report,
                    t,
                    "joint limit",
                    format!("{} = {:.4} rad outside [{}, {}]", ch.name, q[j], ch.lower, ch.upper),
                );
            }
            if k > 0 {
                let v = (q[j] - decoded[(k - 1) * nj + j]).abs() / period;
                if v > ch.velocity + 2.0 * slack / period {
                    viol(
                        &mut report,
                        t,
                        "velocity limit",
                        format!("{} moves at {v:.3} rad/s > {} rad/s", ch.name, ch.velocity),
                    );
                }
            }
        }
    }

    // 4. Kinematic checks with the independent FK.
    let surfaces: Vec<Surface> = b
        .header
        .footsteps
        .iter()
        .map(|fs| {
            let left = fs.foot == 'L';
            let pose = Isometry3::new(
                nalgebra::Vector3::new(fs.x, fs.y, fs.z + robot.sole.ankle_height),
                nalgebra::Vector3::z() * fs.yaw,
            );
            let pts = sole_points(robot, left);
            let c = |i: usize| {
                let p = pose * pts[i];
                [p.x, p.y]
            };
            Surface { corners: ccw([c(0), c(1), c(2), c(3)]), z: fs.z }
        })
        .collect();
    let floor = b.header.footsteps.iter().map(|f| f.z).fold(0.0f64, f64::min);
    let surface_at = |p: [f64; 2]| surfaces.iter().filter(|s| inside(p, &s.corners)).map(|s| s.z).fold(floor, f64::max);
    let pts = [sole_points(robot, true), sole_points(robot, false)];
    // Contact anchors: where each sole corner touched down (None = not in contact).
    let mut anchors: [[Option<[f64; 2]>; 4]; 2] = [[None; 4]; 2];
    for k in 0..n {
        let t = k as f64 * period;
        let q = &decoded[k * nj..(k + 1) * nj];
        let base = base_pose(&b.samples.base[k]);
        let feet = kin.foot_poses(&base, q);
        let support = b.samples.support[k];
        let mut footprint = [[[0.0; 2]; 4]; 2];
        let mut zmin = [0.0f64; 2];
        for side in 0..2 {
            let name = if side == 0 { "left" } else { "right" };
            let world: [Point3<f64>; 9] = std::array::from_fn(|i| feet[side] * pts[side][i]);
            footprint[side] = ccw([
                [world[0].x, world[0].y],
                [world[1].x, world[1].y],
                [world[2].x, world[2].y],
                [world[3].x, world[3].y],
            ]);
            zmin[side] = world.iter().map(|p| p.z).fold(f64::INFINITY, f64::min);
            // Penetration / clearance of every sole point against the surface under it.
            let mut deepest = (0.0f64, 0usize);
            for (i, p) in world.iter().enumerate() {
                let d = surface_at([p.x, p.y]) - p.z;
                if d > deepest.0 {
                    deepest = (d, i);
                }
            }
            report.max_penetration = report.max_penetration.max(deepest.0);
            if deepest.0 > cfg.penetration_tolerance {
                viol(
                    &mut report,
                    t,
                    "penetration",
                    format!("{name} sole point {} is {:.1} mm below the surface", deepest.1, deepest.0 * 1e3),
                );
            }
            let supports = matches!((support, side), (Support::Double, _) | (Support::Left, 0) | (Support::Right, 1));
            if !supports {
                anchors[side] = [None; 4];
                continue;
            }
            // A supporting foot touches: its lowest point is on the surface.
            let lowest = world.iter().map(|p| p.z - surface_at([p.x, p.y])).fold(f64::INFINITY, f64::min);
            if lowest > cfg.contact_tolerance {
                viol(
                    &mut report,
                    t,
                    "stance contact",
                    format!("supporting {name} foot hovers {:.1} mm above the surface", lowest * 1e3),
                );
            }
            // Corners in contact keep their place (heel-toe rolling keeps the contact edge fixed).
            for i in 0..4 {
                let p = world[i];
                let touching = p.z - surface_at([p.x, p.y]) <= cfg.contact_tolerance;
                match (touching, anchors[side][i]) {
                    (true, None) => anchors[side][i] = Some([p.x, p.y]),
                    (true, Some(a)) => {
                        let slip = ((p.x - a[0]).powi(2) + (p.y - a[1]).powi(2)).sqrt();
                        report.max_slip = report.max_slip.max(slip);
                        if slip > cfg.slip_tolerance {
                            viol(
                                &mut report,
                                t,
                                "stance slip",
                                format!("{name} sole corner {i} slid {:.1} mm while supporting", slip * 1e3),
                            );
                            anchors[side][i] = Some([p.x, p.y]);
                        }
                    }
                    (false, _) => anchors[side][i] = None,
                }
            }
        }
        // The soles must not overlap where they are at the same height.
        if (zmin[0] - zmin[1]).abs() < robot.sole.ankle_height {
            let gap = quad_gap(&footprint[0], &footprint[1]);
            report.min_foot_gap = report.min_foot_gap.min(gap);
            if gap <= 0.0 {
                viol(&mut report, t, "foot collision", format!("the soles overlap by {:.1} mm", -gap * 1e3));
            }
        }
    }
    Ok(report)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn quad_gap_measures_separation_and_overlap() {
        let a = [[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 1.0]];
        let b = [[1.5, 0.0], [2.5, 0.0], [2.5, 1.0], [1.5, 1.0]];
        assert!((quad_gap(&a, &b) - 0.5).abs() < 1e-12);
        let c = [[0.8, 0.2], [1.8, 0.2], [1.8, 1.2], [0.8, 1.2]];
        assert!((quad_gap(&a, &c) + 0.2).abs() < 1e-12);
        assert!(inside([0.5, 0.5], &a) && !inside([1.5, 0.5], &a));
    }
}
