//! Gait figures as hand-written SVG, like the paper's Figs. 6–10, plus the ZMP against the support
//! polygons seen from above. Hand-written because each figure is a few polylines with axes; a
//! plotting crate would add a dependency tree (fonts, image back ends) for no gain, and plain
//! text output stays deterministic byte for byte.

use super::timeline::{Contact, Timeline};
use super::whole_body::Motion;
use crate::robot::{self, Data, Foot, Model};
use crate::verify::sole_corners;
use std::fmt::Write as _;

const W: f64 = 640.0;
const H: f64 = 360.0;
const M_LEFT: f64 = 64.0;
const M_RIGHT: f64 = 16.0;
const M_TOP: f64 = 32.0;
const M_BOTTOM: f64 = 44.0;
const COLORS: [&str; 6] = ["#1f77b4", "#d62728", "#2ca02c", "#9467bd", "#ff7f0e", "#17becf"];

/// One curve: label, points (x, y).
pub struct Series {
    pub label: String,
    pub points: Vec<(f64, f64)>,
}

fn bounds(series: &[Series]) -> (f64, f64, f64, f64) {
    let (mut x0, mut x1, mut y0, mut y1) = (f64::INFINITY, f64::NEG_INFINITY, f64::INFINITY, f64::NEG_INFINITY);
    for s in series {
        for &(x, y) in &s.points {
            if x.is_finite() && y.is_finite() {
                x0 = x0.min(x);
                x1 = x1.max(x);
                y0 = y0.min(y);
                y1 = y1.max(y);
            }
        }
    }
    if !x0.is_finite() {
        return (0.0, 1.0, 0.0, 1.0);
    }
    if x1 - x0 < 1e-12 {
        x1 = x0 + 1.0;
    }
    if y1 - y0 < 1e-12 {
        y0 -= 0.5;
        y1 += 0.5;
    }
    let pad = (y1 - y0) * 0.05;
    (x0, x1, y0 - pad, y1 + pad)
}

/// A line chart with axes, ticks at the ends and a legend. `equal` keeps x and y to one scale.
pub fn line_chart(title: &str, xlabel: &str, ylabel: &str, series: &[Series], equal: bool) -> String {
    chart(title, xlabel, ylabel, series, equal, &[])
}

fn chart(
    title: &str,
    xlabel: &str,
    ylabel: &str,
    series: &[Series],
    equal: bool,
    polygons: &[Vec<(f64, f64)>],
) -> String {
    let (mut x0, mut x1, mut y0, mut y1) = bounds(series);
    for p in polygons {
        for &(x, y) in p {
            x0 = x0.min(x);
            x1 = x1.max(x);
            y0 = y0.min(y);
            y1 = y1.max(y);
        }
    }
    let (pw, ph) = (W - M_LEFT - M_RIGHT, H - M_TOP - M_BOTTOM);
    let (mut sx, mut sy) = (pw / (x1 - x0), ph / (y1 - y0));
    if equal {
        let s = sx.min(sy);
        sx = s;
        sy = s;
    }
    let px = |x: f64| M_LEFT + (x - x0) * sx;
    let py = |y: f64| M_TOP + ph - (y - y0) * sy;
    let mut s = String::new();
    let _ = writeln!(
        s,
        r#"<svg xmlns="http://www.w3.org/2000/svg" width="{W}" height="{H}" viewBox="0 0 {W} {H}" font-family="sans-serif" font-size="11">"#
    );
    let _ = writeln!(s, r#"<rect width="{W}" height="{H}" fill="white"/>"#);
    let _ = writeln!(s, r#"<text x="{}" y="18" text-anchor="middle" font-size="13">{}</text>"#, W / 2.0, esc(title));
    let _ = writeln!(
        s,
        r##"<rect x="{M_LEFT}" y="{M_TOP}" width="{pw}" height="{ph}" fill="none" stroke="#888" stroke-width="0.8"/>"##
    );
    for (v, anchor, x, y) in [(x0, "start", M_LEFT, H - M_BOTTOM + 14.0), (x1, "end", W - M_RIGHT, H - M_BOTTOM + 14.0)]
    {
        let _ = writeln!(s, r#"<text x="{x:.1}" y="{y:.1}" text-anchor="{anchor}">{}</text>"#, num(v));
    }
    for (v, y) in [(y0, M_TOP + ph), (y1, M_TOP + 10.0)] {
        let _ = writeln!(s, r#"<text x="{:.1}" y="{y:.1}" text-anchor="end">{}</text>"#, M_LEFT - 4.0, num(v));
    }
    if y0 < 0.0 && y1 > 0.0 && !equal {
        let _ = writeln!(
            s,
            r##"<line x1="{M_LEFT}" y1="{:.1}" x2="{:.1}" y2="{:.1}" stroke="#ccc" stroke-dasharray="3,3"/>"##,
            py(0.0),
            W - M_RIGHT,
            py(0.0)
        );
    }
    let _ = writeln!(s, r#"<text x="{}" y="{}" text-anchor="middle">{}</text>"#, W / 2.0, H - 8.0, esc(xlabel));
    let _ = writeln!(
        s,
        r#"<text x="14" y="{}" text-anchor="middle" transform="rotate(-90 14 {})">{}</text>"#,
        H / 2.0,
        H / 2.0,
        esc(ylabel)
    );
    for poly in polygons {
        let pts: Vec<String> = poly.iter().map(|&(x, y)| format!("{:.1},{:.1}", px(x), py(y))).collect();
        let _ = writeln!(s, r##"<polygon points="{}" fill="#eee" stroke="#999" stroke-width="0.8"/>"##, pts.join(" "));
    }
    for (i, se) in series.iter().enumerate() {
        let c = COLORS[i % COLORS.len()];
        let pts: Vec<String> = se
            .points
            .iter()
            .filter(|p| p.0.is_finite() && p.1.is_finite())
            .map(|&(x, y)| format!("{:.1},{:.1}", px(x), py(y)))
            .collect();
        if se.label.starts_with('|') {
            // Stick segments: pairs of points.
            for pair in pts.chunks(2) {
                if pair.len() == 2 {
                    let (a, b) = (&pair[0], &pair[1]);
                    let (ax, ay) = a.split_once(',').unwrap_or(("0", "0"));
                    let (bx, by) = b.split_once(',').unwrap_or(("0", "0"));
                    let _ =
                        writeln!(s, r#"<line x1="{ax}" y1="{ay}" x2="{bx}" y2="{by}" stroke="{c}" stroke-width="1"/>"#);
                }
            }
        } else {
            let _ =
                writeln!(s, r#"<polyline points="{}" fill="none" stroke="{c}" stroke-width="1.4"/>"#, pts.join(" "));
        }
        let ly = M_TOP + 14.0 + 14.0 * i as f64;
        let lx = W - M_RIGHT - 150.0;
        let _ = writeln!(
            s,
            r#"<line x1="{lx}" y1="{}" x2="{}" y2="{}" stroke="{c}" stroke-width="2"/><text x="{}" y="{ly}">{}</text>"#,
            ly - 4.0,
            lx + 18.0,
            ly - 4.0,
            lx + 22.0,
            esc(se.label.trim_start_matches('|'))
        );
    }
    s.push_str("</svg>\n");
    s
}

fn num(v: f64) -> String {
    if v.abs() >= 100.0 { format!("{v:.0}") } else { format!("{v:.3}") }
}

fn esc(t: &str) -> String {
    t.replace('&', "&amp;").replace('<', "&lt;").replace('>', "&gt;")
}

/// The window of one walking cycle: the first DS + SS + DS + SS after the start (or everything).
fn cycle_window(tl: &Timeline) -> (f64, f64) {
    let walking: Vec<_> = tl.phases.iter().filter(|p| p.kind.name().ends_with("support")).collect();
    if walking.len() >= 6 {
        // Skip the first step (it starts from standing): cycle = two steps.
        (walking[2].t0, walking[5].t1)
    } else {
        (0.0, tl.duration())
    }
}

/// Every gait figure of a compiled mission: `(file name, SVG text)`, in a fixed order.
pub fn figures(model: &Model, tl: &Timeline, m: &Motion) -> Vec<(String, String)> {
    let dt = m.dt;
    let (t0, t1) = cycle_window(tl);
    let ks: Vec<usize> = (0..m.len()).filter(|&k| (t0..=t1).contains(&(k as f64 * dt))).collect();
    let t = |k: usize| k as f64 * dt;
    let mut out = Vec::new();
    let mut data = Data::new(model);

    // Fig. 6: stick figure in the sagittal plane every 0.1 s of the cycle.
    let mut sticks = Series { label: "|legs and torso".into(), points: Vec::new() };
    let every = ((0.1 / dt).round() as usize).max(1);
    for &k in ks.iter().step_by(every) {
        robot::forward_kinematics(model, &mut data, &m.config(k));
        let pelvis = data.pos[0];
        for foot in [Foot::Left, Foot::Right] {
            let j = robot::leg_joints(foot);
            let chain = [pelvis, data.pos[j.start + 3], data.pos[j.start + 4], data.pos[j.start + 5]];
            for w in chain.windows(2) {
                sticks.points.push((w[0].x, w[0].z));
                sticks.points.push((w[1].x, w[1].z));
            }
        }
        sticks.points.push((pelvis.x, pelvis.z));
        sticks.points.push((pelvis.x, pelvis.z + 0.25));
    }
    out.push((
        "gait_stick_figure.svg".into(),
        line_chart("Stick figure of a walking cycle (Fig. 6)", "x (m)", "z (m)", &[sticks], true),
    ));

    // Figs. 7 and 9a: foot position and orientation in the sagittal plane.
    let foot_series = |i: usize, f: &dyn Fn(&super::timeline::FootState) -> f64, name: &str| Series {
        label: format!("{} {name}", if i == 0 { "left" } else { "right" }),
        points: ks.iter().map(|&k| (t(k), f(&m.feet[k][i]))).collect(),
    };
    out.push((
        "gait_foot_position.svg".into(),
        line_chart(
            "Foot position in the sagittal plane (Fig. 7)",
            "t (s)",
            "m",
            &[
                foot_series(0, &|f| f.ankle[0], "ankle x"),
                foot_series(1, &|f| f.ankle[0], "ankle x"),
                foot_series(0, &|f| f.ankle[2], "ankle z"),
                foot_series(1, &|f| f.ankle[2], "ankle z"),
            ],
            false,
        ),
    ));
    out.push((
        "gait_foot_orientation.svg".into(),
        line_chart(
            "Foot orientation in the sagittal plane (Fig. 9a)",
            "t (s)",
            "sole pitch (rad, toe down +)",
            &[foot_series(0, &|f| f.pitch, "pitch"), foot_series(1, &|f| f.pitch, "pitch")],
            false,
        ),
    ));
    // Fig. 8: hip (pelvis) position.
    out.push((
        "gait_hip_position.svg".into(),
        line_chart(
            "Hip position in the sagittal plane (Fig. 8)",
            "t (s)",
            "m",
            &[
                Series {
                    label: "pelvis x".into(),
                    points: ks.iter().map(|&k| (t(k), m.base[k].translation.x)).collect(),
                },
                Series {
                    label: "pelvis z".into(),
                    points: ks.iter().map(|&k| (t(k), m.base[k].translation.z)).collect(),
                },
            ],
            false,
        ),
    ));
    // Fig. 9b: supporting ankle roll.
    let jr = |name: &str| model.joint_index(name).unwrap_or(0);
    let (lr, rr) = (jr("l_ankle_roll"), jr("r_ankle_roll"));
    let support_roll = |i: usize, j: usize| Series {
        label: format!("{} ankle roll (supporting)", if i == 0 { "left" } else { "right" }),
        points: ks
            .iter()
            .map(|&k| (t(k), if m.feet[k][i].contact == Contact::Air { f64::NAN } else { m.q[k][j] }))
            .collect(),
    };
    out.push((
        "gait_ankle_roll.svg".into(),
        line_chart(
            "Angle of the supporting ankle in the lateral plane (Fig. 9b)",
            "t (s)",
            "rad",
            &[support_roll(0, lr), support_roll(1, rr)],
            false,
        ),
    ));
    // Fig. 10: ankle/knee/hip pitch angle, velocity, acceleration (left leg).
    let joints = [("ankle", jr("l_ankle_pitch")), ("knee", jr("l_knee")), ("hip", jr("l_hip_pitch"))];
    for (file, title, unit, pick) in [
        ("gait_joint_angle.svg", "Joint angle, left leg, sagittal plane (Fig. 10)", "rad", 0),
        ("gait_joint_velocity.svg", "Joint velocity, left leg (Fig. 10)", "rad/s", 1),
        ("gait_joint_acceleration.svg", "Joint acceleration, left leg (Fig. 10)", "rad/s²", 2),
    ] {
        let series: Vec<Series> = joints
            .iter()
            .map(|&(name, j)| Series {
                label: name.into(),
                points: ks
                    .iter()
                    .map(|&k| {
                        let v = match pick {
                            0 => m.q[k][j],
                            1 => m.qd[k][j],
                            _ => m.qdd[k][j],
                        };
                        (t(k), v)
                    })
                    .collect(),
            })
            .collect();
        out.push((file.into(), line_chart(title, "t (s)", unit, &series, false)));
    }
    // ZMP against the support polygons, from above (whole mission).
    let mut polys = Vec::new();
    for f in &tl.footsteps {
        let state = super::timeline::FootState {
            ankle: [f.foothold.x, f.foothold.y, f.foothold.z + tl.sole.ankle_height],
            yaw: f.foothold.yaw,
            pitch: 0.0,
            roll: 0.0,
            contact: Contact::Flat,
            foothold: f.foothold,
        };
        polys.push(sole_corners(&state, f.foothold.foot, &tl.sole).iter().map(|c| (c[0], c[1])).collect());
    }
    let every = ((0.02 / dt).round() as usize).max(1);
    let trace = |f: &dyn Fn(usize) -> (f64, f64), label: &str| Series {
        label: label.into(),
        points: (0..m.len()).step_by(every).map(f).collect(),
    };
    out.push((
        "gait_zmp_top.svg".into(),
        chart(
            "ZMP and support polygons from above",
            "x (m)",
            "y (m)",
            &[
                trace(&|k| (m.zmp_ref[k][0], m.zmp_ref[k][1]), "ZMP reference"),
                trace(&|k| (m.zmp[k][0], m.zmp[k][1]), "multibody ZMP"),
                trace(&|k| (m.com[k].x, m.com[k].y), "CoM"),
            ],
            true,
            &polys,
        ),
    ));
    out
}
