//! The footstep picture (like the seed paper's Figs. 12–15), written by hand as SVG text: the
//! map (obstacles grey, low strips orange, platforms and treads tinted by height, unknown cells
//! hatched grey), the start stance, every planned footstep numbered and coloured by foot (left
//! blue, right red), each navigate goal, and for a failed navigate the states the search
//! explored and where it got stuck. Deterministic: the same plan gives the same bytes.

use super::lower::PlanOutcome;
use super::params::FootstepParams;
use super::validity::SoleRect;
use crate::plan::{Action, Foothold};
use crate::world::{CellKind, GridMap};
use language::ir::{Foot, Mission, Motion};
use std::fmt::Write;

const WIDTH_PX: f64 = 900.0;
const MAX_CELLS_PER_AXIS: usize = 600;

struct View {
    x0: f64,
    y1: f64,
    scale: f64,
}

impl View {
    fn x(&self, x: f64) -> f64 {
        (x - self.x0) * self.scale
    }
    fn y(&self, y: f64) -> f64 {
        (self.y1 - y) * self.scale
    }
}

fn height_colour(kind: CellKind, z_mm: i16, step_over_mm: i32) -> Option<String> {
    match kind {
        CellKind::Unknown => Some("#c8c8c8".into()),
        CellKind::Obstacle if (z_mm as i32) <= step_over_mm => Some("#f0a030".into()),
        CellKind::Obstacle => Some("#505050".into()),
        CellKind::Standable if z_mm == 0 => None,
        CellKind::Standable => {
            // Platforms and treads: lighter green low, darker green high (up to 0.3 m).
            let t = (z_mm as f64 / 300.0).clamp(0.0, 1.0);
            let g = (220.0 - 120.0 * t) as u8;
            let r = (190.0 - 150.0 * t) as u8;
            Some(format!("#{r:02x}{g:02x}{:02x}", (170.0 - 100.0 * t) as u8))
        }
    }
}

/// The plan picture of `outcome` (planned on `map` for `mission`) as an SVG document.
pub fn plot_plan_svg(map: &GridMap, mission: &Mission, outcome: &PlanOutcome, params: &FootstepParams) -> String {
    let steps: Vec<Foothold> = outcome
        .plan
        .actions
        .iter()
        .filter_map(|a| match a.action {
            Action::Step { to, .. } => Some(to),
            _ => None,
        })
        .collect();
    let goals: Vec<language::ir::Pose2> = mission
        .statements
        .iter()
        .filter_map(|s| match s.motion {
            Motion::Navigate { goal, .. } => Some(goal),
            _ => None,
        })
        .collect();
    let ext = map.extent().unwrap_or_else(|| {
        let mut b = [f64::INFINITY, f64::INFINITY, f64::NEG_INFINITY, f64::NEG_INFINITY];
        let pts = steps
            .iter()
            .map(|h| [h.x, h.y])
            .chain(outcome.plan.start.iter().map(|h| [h.x, h.y]))
            .chain(goals.iter().map(|g| [g.x, g.y]));
        for p in pts {
            b = [b[0].min(p[0]), b[1].min(p[1]), b[2].max(p[0]), b[3].max(p[1])];
        }
        [b[0] - 0.5, b[1] - 0.5, b[2] + 0.5, b[3] + 0.5]
    });
    let (w_m, h_m) = ((ext[2] - ext[0]).max(0.1), (ext[3] - ext[1]).max(0.1));
    let view = View { x0: ext[0], y1: ext[3], scale: WIDTH_PX / w_m.max(h_m) };
    let (w_px, h_px) = (w_m * view.scale, h_m * view.scale);
    let mut s = String::new();
    let _ = writeln!(
        s,
        r#"<svg xmlns="http://www.w3.org/2000/svg" width="{:.0}" height="{:.0}" viewBox="0 0 {:.1} {:.1}" font-family="sans-serif">"#,
        w_px,
        h_px + 40.0,
        w_px,
        h_px + 40.0
    );
    let _ = writeln!(s, r#"<title>{} — footstep plan on map {}</title>"#, escape(&mission.name), escape(&map.name));
    let _ =
        writeln!(s, r##"<rect x="0" y="0" width="{w_px:.1}" height="{h_px:.1}" fill="#ffffff" stroke="#000000"/>"##);
    if map.bounded {
        draw_map(&mut s, map, &view, (params.step_over_height * 1000.0).round() as i32);
    }
    // Where a failed search went, and where it stopped.
    for (_, nav) in &outcome.navigations {
        if nav.failure.is_some() {
            for p in &nav.explored {
                let _ = writeln!(
                    s,
                    r##"<circle cx="{:.1}" cy="{:.1}" r="1.2" fill="#9b59b6" opacity="0.35"/>"##,
                    view.x(p[0]),
                    view.y(p[1])
                );
            }
            if let Some(p) = nav.stuck {
                let (x, y) = (view.x(p[0]), view.y(p[1]));
                let _ = writeln!(
                    s,
                    r##"<path d="M{:.1} {:.1}L{:.1} {:.1}M{:.1} {:.1}L{:.1} {:.1}" stroke="#c0392b" stroke-width="3"/><text x="{:.1}" y="{:.1}" font-size="13" fill="#c0392b">stuck</text>"##,
                    x - 8.0,
                    y - 8.0,
                    x + 8.0,
                    y + 8.0,
                    x - 8.0,
                    y + 8.0,
                    x + 8.0,
                    y - 8.0,
                    x + 10.0,
                    y - 10.0
                );
            }
        }
    }
    for g in &goals {
        let (x, y) = (view.x(g.x), view.y(g.y));
        let r = 0.12 * view.scale;
        let (dx, dy) = (g.yaw.cos() * r * 1.6, -g.yaw.sin() * r * 1.6);
        let _ = writeln!(
            s,
            r##"<circle cx="{x:.1}" cy="{y:.1}" r="{r:.1}" fill="none" stroke="#27ae60" stroke-width="2"/><line x1="{x:.1}" y1="{y:.1}" x2="{:.1}" y2="{:.1}" stroke="#27ae60" stroke-width="2"/><text x="{:.1}" y="{:.1}" font-size="13" fill="#27ae60">goal</text>"##,
            x + dx,
            y + dy,
            x + r,
            y - r
        );
    }
    for hold in &outcome.plan.start {
        sole(&mut s, &view, params, hold, "none", "#000000", None);
    }
    let font = (0.035 * view.scale).clamp(6.0, 14.0);
    for (i, hold) in steps.iter().enumerate() {
        let fill = if hold.foot == Foot::Left { "#3b7dd8" } else { "#d83b3b" };
        sole(&mut s, &view, params, hold, fill, fill, Some((i + 1, font)));
    }
    let summary: Vec<String> = outcome
        .plan
        .navigation
        .iter()
        .map(|n| {
            let eps = if n.epsilon.is_finite() { format!("ε={:.2}", n.epsilon) } else { "ε=∞".into() };
            format!("{}: {} steps, cost {:.0}, {}, {} expansions", n.planner, n.steps, n.cost, eps, n.expansions)
        })
        .collect();
    let legend = format!(
        "{} steps (left blue, right red); obstacles grey, low strips orange, platforms green. {}",
        steps.len(),
        summary.join("; ")
    );
    let _ =
        writeln!(s, r##"<text x="6" y="{:.1}" font-size="13" fill="#000000">{}</text>"##, h_px + 16.0, escape(&legend));
    if let Some(d) = outcome.diagnostics.iter().find(|d| d.is_error()) {
        let _ = writeln!(
            s,
            r##"<text x="6" y="{:.1}" font-size="13" fill="#c0392b">{}: {}</text>"##,
            h_px + 34.0,
            d.code,
            escape(&d.message)
        );
    }
    s.push_str("</svg>\n");
    s
}

fn sole(
    s: &mut String,
    view: &View,
    params: &FootstepParams,
    hold: &Foothold,
    fill: &str,
    stroke: &str,
    label: Option<(usize, f64)>,
) {
    let r = SoleRect::new(params, hold.foot, hold.x, hold.y, hold.yaw);
    let pts: Vec<String> = r.corners().iter().map(|p| format!("{:.1},{:.1}", view.x(p[0]), view.y(p[1]))).collect();
    let _ = writeln!(
        s,
        r#"<polygon points="{}" fill="{fill}" fill-opacity="0.45" stroke="{stroke}" stroke-width="1"/>"#,
        pts.join(" ")
    );
    if let Some((n, font)) = label {
        let _ = writeln!(
            s,
            r##"<text x="{:.1}" y="{:.1}" font-size="{font:.1}" text-anchor="middle" dominant-baseline="central" fill="#000000">{n}</text>"##,
            view.x(hold.x),
            view.y(hold.y)
        );
    }
}

/// Cells as horizontal runs of one colour (downsampled to at most 600 cells per axis, keeping
/// the highest cell of each block so thin walls stay visible).
fn draw_map(s: &mut String, map: &GridMap, view: &View, step_over_mm: i32) {
    let stride = map.nx.max(map.ny).div_ceil(MAX_CELLS_PER_AXIS).max(1);
    let (bx, by) = (map.nx.div_ceil(stride), map.ny.div_ceil(stride));
    let rank = |k: CellKind| match k {
        CellKind::Standable => 0,
        CellKind::Unknown => 1,
        CellKind::Obstacle => 2,
    };
    let cell = map.resolution * stride as f64;
    for byi in 0..by {
        let mut run: Option<(usize, String)> = None;
        let flush = |s: &mut String, start: usize, end: usize, colour: &str| {
            let x = map.origin[0] + (start * stride) as f64 * map.resolution;
            let y = map.origin[1] + ((byi + 1) * stride) as f64 * map.resolution;
            let _ = writeln!(
                s,
                r#"<rect x="{:.2}" y="{:.2}" width="{:.2}" height="{:.2}" fill="{colour}"/>"#,
                view.x(x),
                view.y(y.min(map.origin[1] + map.ny as f64 * map.resolution)),
                (end - start) as f64 * cell * view.scale + 0.3,
                cell * view.scale + 0.3
            );
        };
        for bxi in 0..=bx {
            let colour = (bxi < bx).then(|| {
                let mut best: Option<(i32, i16, CellKind)> = None;
                for iy in byi * stride..((byi + 1) * stride).min(map.ny) {
                    for ix in bxi * stride..((bxi + 1) * stride).min(map.nx) {
                        let i = iy * map.nx + ix;
                        let (k, z) = (map.kind[i], map.height_mm[i]);
                        if best.is_none_or(|(r, bz, _)| (rank(k), z) > (r, bz)) {
                            best = Some((rank(k), z, k));
                        }
                    }
                }
                best.and_then(|(_, z, k)| height_colour(k, z, step_over_mm))
            });
            let colour = colour.flatten();
            match (&run, &colour) {
                (Some((_, c)), Some(n)) if c == n => {}
                _ => {
                    if let Some((start, c)) = run.take() {
                        flush(s, start, bxi, &c);
                    }
                    if let Some(n) = colour {
                        run = Some((bxi, n));
                    }
                }
            }
        }
    }
}

fn escape(t: &str) -> String {
    t.replace('&', "&amp;").replace('<', "&lt;").replace('>', "&gt;")
}
