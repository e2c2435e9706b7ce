//! The swing and foothold checks against a copy of their implementation before the row-wise
//! scans: on random swings and footholds over random maps every result is the same, to the bit,
//! blocking cell and height included. The copy is `reference` below, unchanged but for its paths.

mod common;
mod robot_common;

use common::Posts;
use compiler::footstep::FootstepParams;
use compiler::footstep::lower::swing_radius;
use compiler::footstep::validity::{
    Reject, SoleRect, check_radius, foothold_height_exact, surely_on_obstacle, swing_clearance, swing_clearance_swept,
};
use compiler::robot::Model;
use compiler::world::terrain::Terrain;
use compiler::world::{CellKind, GridMap};
use language::ir::Foot;
use robot_common::Rng;

/// A post course (tall posts) with low boxes of random heights (a few of them near the swing's
/// step-over limit), obstacle and unknown patches on top.
fn random_map(rng: &mut Rng, resolution: f64) -> GridMap {
    let course = Posts { count: 3, spread: 0.3, size: 0.05, yaw: Some(1.5), turns: 1, sidestep: 0.1, resolution };
    let (_, mut map) = course.draw(&mut |lo, hi| rng.range(lo, hi));
    let patches = rng.range(8.0, 30.0) as usize;
    for _ in 0..patches {
        let (cx, cy) = (rng.range(0.5, 1.5), rng.range(0.5, 1.5));
        let (w, h) = (rng.range(0.003, 0.06), rng.range(0.003, 0.06));
        let height = match rng.range(0.0, 3.0) as u32 {
            0 => rng.range(0.0, 80.0) as i16,
            // Around a step-over limit of 10..40 mm above a 0..30 mm top.
            1 => rng.range(10.0, 72.0) as i16,
            _ => rng.range(-20.0, 40.0) as i16,
        };
        let kind = match rng.range(0.0, 10.0) as u32 {
            0 => CellKind::Unknown,
            1 => CellKind::Obstacle,
            _ => CellKind::Standable,
        };
        let res = map.resolution;
        let (ix0, iy0) = (((cx - w / 2.0) / res) as usize, ((cy - h / 2.0) / res) as usize);
        let (ix1, iy1) = (((cx + w / 2.0) / res) as usize, ((cy + h / 2.0) / res) as usize);
        for iy in iy0..=iy1.min(map.ny - 1) {
            for ix in ix0..=ix1.min(map.nx - 1) {
                map.height_mm[iy * map.nx + ix] = height;
                map.kind[iy * map.nx + ix] = kind;
            }
        }
    }
    map
}

/// A heading: any, on the 16 lattice bins, or near the ±π seam.
fn heading(rng: &mut Rng) -> f64 {
    match rng.range(0.0, 3.0) as u32 {
        0 => rng.range(-3.2, 3.2),
        1 => (rng.range(-8.0, 8.0) as i32) as f64 * std::f64::consts::TAU / 16.0,
        _ => std::f64::consts::PI * if rng.next() < 0.5 { 1.0 } else { -1.0 } + rng.range(-0.3, 0.3),
    }
}

#[test]
fn the_swing_checks_give_the_reference_results_to_the_bit() {
    let robot = FootstepParams::from_model(&Model::thbip2().unwrap());
    let mut rng = Rng(0x7377_6570_7421);
    let (mut swings, mut level, mut higher, mut blocked) = (0, 0, 0, 0);
    for case in 0..48 {
        let resolution = [0.005, 0.01, 0.02][case % 3];
        let map = random_map(&mut rng, resolution);
        let mut params = if case % 2 == 0 { robot.clone() } else { FootstepParams::default() };
        params.flatness = [0.005, 0.002, 0.01][case / 3 % 3];
        // The reference predates the pitched sole's reach: with none, the sweeps are the same.
        params.swing_pitch_reach = 0.0;
        // The planner's windows, or ones too small for any band (the exact scan alone).
        let radius = if case % 5 == 4 {
            (0.03, 0.02)
        } else {
            (check_radius(&params, resolution), swing_radius(&params, resolution))
        };
        let terrain = Terrain::new(&map, radius.0, radius.1, params.flatness);
        for _ in 0..400 {
            params.step_over_height =
                if rng.next() < 0.7 { (rng.range(0.0, 41.0) as i32) as f64 / 1000.0 } else { rng.range(0.0, 0.05) };
            let foot = if rng.next() < 0.5 { Foot::Left } else { Foot::Right };
            let from = (rng.range(0.3, 1.7), rng.range(0.3, 1.7), heading(&mut rng));
            let yaw = match rng.range(0.0, 3.0) as u32 {
                0 => from.2,
                1 => heading(&mut rng),
                _ => from.2 + rng.range(-0.7, 0.7),
            };
            let (dx, dy) = if rng.next() < 0.05 { (0.0, 0.0) } else { (rng.range(-0.3, 0.3), rng.range(-0.3, 0.3)) };
            let to = (from.0 + dx, from.1 + dy, yaw);
            let z_top = match rng.range(0.0, 3.0) as u32 {
                0 => 0,
                1 => rng.range(-10.0, 40.0) as i16,
                _ => map.sample(from.0, from.1).0.min(60),
            };
            let new = swing_clearance_swept(&terrain, &params, foot, from, to, z_top);
            let old = reference::swing_clearance_swept(&terrain, &params, foot, from, to, z_top);
            assert_eq!(format!("{new:?}"), format!("{old:?}"), "case {case}: {foot:?} {from:?} to {to:?}, top {z_top}");
            let (a, b) = ((from.0, from.1), (to.0, to.1));
            let new_band = swing_clearance(&terrain, &params, a, b, z_top);
            let old_band = reference::swing_clearance(&terrain, &params, a, b, z_top);
            assert_eq!(
                format!("{new_band:?}"),
                format!("{old_band:?}"),
                "case {case}: band {a:?} to {b:?}, top {z_top}"
            );
            swings += 1;
            match new {
                Ok(h) if h == z_top => level += 1,
                Ok(_) => higher += 1,
                Err(Reject::SwingBlocked { .. }) => blocked += 1,
                Err(r) => panic!("a swing check gave {r:?}"),
            }
        }
    }
    // Every outcome occurs often: level, over something lower than the limit, blocked.
    assert!(
        level > 2000 && higher > 2000 && blocked > 2000,
        "{swings} swings: {level} level, {higher} higher, {blocked} blocked"
    );
    eprintln!("{swings} swings: {level} level, {higher} higher, {blocked} blocked");
}

/// Footholds anywhere on random maps (their margins off the map too), any heading, either foot.
#[test]
fn the_foothold_check_gives_the_reference_results_to_the_bit() {
    let robot = FootstepParams::from_model(&Model::thbip2().unwrap());
    let mut rng = Rng(0x666f_6f74);
    let (mut held, mut refused) = (0, [0; 4]);
    for case in 0..24 {
        let resolution = [0.005, 0.01, 0.02][case % 3];
        let map = random_map(&mut rng, resolution);
        let params = if case % 2 == 0 { robot.clone() } else { FootstepParams::default() };
        let terrain =
            Terrain::new(&map, check_radius(&params, resolution), swing_radius(&params, resolution), params.flatness);
        for _ in 0..2000 {
            let foot = if rng.next() < 0.5 { Foot::Left } else { Foot::Right };
            let (x, y) = if rng.next() < 0.1 {
                (rng.range(-0.1, 2.1), rng.range(-0.1, 2.1))
            } else {
                (rng.range(0.4, 1.6), rng.range(0.4, 1.6))
            };
            let sole = SoleRect::new(&params, foot, x, y, heading(&mut rng));
            let new = foothold_height_exact(&terrain, &params, &sole);
            let old = reference::foothold_height_exact(&terrain, &params, &sole);
            assert_eq!(format!("{new:?}"), format!("{old:?}"), "case {case}: {sole:?}");
            match new {
                Ok(_) => held += 1,
                Err(Reject::OffMap { .. }) => refused[0] += 1,
                Err(Reject::OnObstacle { .. }) => refused[1] += 1,
                Err(Reject::Uneven { .. }) => refused[2] += 1,
                Err(Reject::TooClose { .. }) => refused[3] += 1,
                Err(r) => panic!("a foothold check gave {r:?}"),
            }
        }
    }
    // Held, and refused for each reason (off the map or on unknown cells, on an obstacle,
    // uneven, too close to something higher).
    assert!(held > 5000 && refused.iter().all(|&n| n > 500), "{held} footholds held, refused {refused:?}");
    eprintln!("{held} footholds held, refused {refused:?}");
}

/// The search's shortcut for footholds on an obstacle: where it answers, the exact check refuses
/// the sole as on an obstacle too; on maps with unknown cells (which the exact check could meet
/// first) it never answers.
#[test]
fn the_obstacle_shortcut_agrees_with_the_exact_check() {
    let params = FootstepParams::default();
    let mut rng = Rng(0x6f62_7374);
    let (mut answered, mut on_obstacle) = (0, 0);
    for case in 0..12 {
        let resolution = [0.005, 0.01, 0.02][case % 3];
        let mut map = random_map(&mut rng, resolution);
        let with_unknown = case % 4 == 3;
        if !with_unknown {
            map.kind.iter_mut().filter(|k| **k == CellKind::Unknown).for_each(|k| *k = CellKind::Obstacle);
        }
        let terrain =
            Terrain::new(&map, check_radius(&params, resolution), swing_radius(&params, resolution), params.flatness);
        assert_eq!(terrain.has_unknown, with_unknown && map.kind.contains(&CellKind::Unknown));
        for _ in 0..10_000 {
            let foot = if rng.next() < 0.5 { Foot::Left } else { Foot::Right };
            let (x, y) = (rng.range(-0.05, 2.05), rng.range(-0.05, 2.05));
            let sole = SoleRect::new(&params, foot, x, y, heading(&mut rng));
            let exact = foothold_height_exact(&terrain, &params, &sole);
            on_obstacle += matches!(exact, Err(Reject::OnObstacle { .. })) as usize;
            if surely_on_obstacle(&terrain, &params, &sole) {
                assert!(!terrain.has_unknown, "case {case}: answered on a map with unknown cells");
                assert!(matches!(exact, Err(Reject::OnObstacle { .. })), "case {case}: {sole:?} gave {exact:?}");
                answered += 1;
            }
        }
    }
    // It answers for a good part of the soles on an obstacle (the rest touch one, mostly this
    // map's small patches, with an edge only).
    assert!(answered > 500 && answered * 4 > on_obstacle, "answered {answered} of {on_obstacle} on an obstacle");
    eprintln!("answered {answered} of {on_obstacle} soles on an obstacle");
}

/// The swing and foothold checks as they were, for comparison.
mod reference {
    use compiler::footstep::FootstepParams;
    use compiler::footstep::validity::{Reject, SoleRect};
    use compiler::gait::timeline::unwrap_near;
    use compiler::world::terrain::Terrain;
    use compiler::world::{CellKind, GridMap, WALL_MM};
    use language::ir::Foot;

    /// The cell-by-cell check behind [`foothold_height`].
    pub(super) fn foothold_height_exact(
        terrain: &Terrain,
        params: &FootstepParams,
        sole: &SoleRect,
    ) -> Result<i16, Reject> {
        let map = terrain.map;
        let tol = terrain.tol_mm as i32;
        let res = map.resolution;
        let (s, c) = sole.yaw.sin_cos();
        // A hair more than the cell's projected half-extent, so boundary cells are never lost to rounding.
        let grow = 0.5 * res * (c.abs() + s.abs()) + 1e-9;
        let r = sole.rect;
        let m = params.clearance;
        let (mut lo, mut hi) = (i32::MAX, i32::MIN);
        let mut ring: Option<(i32, f64, f64)> = None;
        // Cells whose centres lie in the grown outer rectangle, visited row by row over its span.
        let outer = SoleRect { rect: [r[0] - m - grow, r[1] + m + grow, r[2] - m - grow, r[3] + m + grow], ..*sole };
        let corners = outer.corners();
        let (mut x0, mut y0, mut x1, mut y1) = (f64::INFINITY, f64::INFINITY, f64::NEG_INFINITY, f64::NEG_INFINITY);
        for p in corners {
            x0 = x0.min(p[0]);
            y0 = y0.min(p[1]);
            x1 = x1.max(p[0]);
            y1 = y1.max(p[1]);
        }
        let ext = map.extent().unwrap_or([0.0; 4]);
        if x0 < ext[0] || y0 < ext[1] || x1 > ext[2] || y1 > ext[3] {
            return Err(Reject::OffMap { x: sole.x, y: sole.y });
        }
        let iy0 = ((y0 - map.origin[1]) / res).floor().max(0.0) as usize;
        let iy1 = (((y1 - map.origin[1]) / res).floor() as usize).min(map.ny - 1);
        let (in_x, in_y) = (r[0] - grow, r[3] + grow);
        let (in_x0, in_y0) = (r[1] + grow, r[2] - grow);
        let (out_x0, out_x1, out_y0, out_y1) = (r[0] - m - grow, r[1] + m + grow, r[2] - m - grow, r[3] + m + grow);
        for iy in iy0..=iy1 {
            let cy = map.origin[1] + (iy as f64 + 0.5) * res;
            // The outer rectangle's x-interval on this row of cell centres: only those cells.
            let Some((xa, xb)) = row_span(&corners, cy) else { continue };
            let ix0 = ((xa - map.origin[0]) / res - 0.5).ceil().max(0.0) as usize;
            let ix1 = ((xb - map.origin[0]) / res - 0.5).floor();
            if ix1 < 0.0 {
                continue;
            }
            let ix1 = (ix1 as usize).min(map.nx - 1);
            let row = iy * map.nx;
            // Foot-frame coordinates of the first cell centre, then stepped along the row.
            let (dx, dy) = (map.origin[0] + (ix0 as f64 + 0.5) * res - sole.x, cy - sole.y);
            let (mut lx, mut ly) = (c * dx + s * dy, -s * dx + c * dy);
            let (step_x, step_y) = (c * res, -s * res);
            for ix in ix0..=ix1 {
                let i = row + ix;
                let (h, kind) = (map.height_mm[i] as i32, map.kind[i]);
                let under = lx >= in_x && lx <= in_x0 && ly >= in_y0 && ly <= in_y;
                if under {
                    match kind {
                        CellKind::Standable => {}
                        CellKind::Obstacle => {
                            let (cx, cy) = map.cell_center(ix, iy);
                            return Err(Reject::OnObstacle { x: cx, y: cy });
                        }
                        CellKind::Unknown => {
                            let (cx, cy) = map.cell_center(ix, iy);
                            return Err(Reject::OffMap { x: cx, y: cy });
                        }
                    }
                    lo = lo.min(h);
                    hi = hi.max(h);
                } else if lx >= out_x0 && lx <= out_x1 && ly >= out_y0 && ly <= out_y1 {
                    let h = if kind == CellKind::Unknown { WALL_MM as i32 } else { h };
                    if ring.is_none_or(|(best, _, _)| h > best) {
                        let (cx, cy) = map.cell_center(ix, iy);
                        ring = Some((h, cx, cy));
                    }
                }
                lx += step_x;
                ly += step_y;
            }
        }
        if hi == i32::MIN {
            return Err(Reject::OffMap { x: sole.x, y: sole.y });
        }
        if hi - lo > tol {
            return Err(Reject::Uneven { spread: (hi - lo) as f64 / 1000.0 });
        }
        if let Some((h, x, y)) = ring
            && h > hi + tol
        {
            return Err(Reject::TooClose { x, y, above: (h - hi) as f64 / 1000.0 });
        }
        Ok(hi as i16)
    }

    /// Visit every cell whose centre lies in the convex quadrilateral `quad` (counter-clockwise or
    /// clockwise), row by row: for each row of cell centres the quad's x-interval is computed from
    /// its edges, so only the cells inside are touched.
    pub(super) fn for_cells_in_quad(map: &GridMap, quad: &[[f64; 2]; 4], f: impl FnMut(usize, usize) -> bool) {
        for_cells_in_polygon(map, quad, f)
    }

    /// [`for_cells_in_quad`] for any convex polygon (vertices in order); `f` returning `false` stops
    /// the scan.
    pub(super) fn for_cells_in_polygon(map: &GridMap, poly: &[[f64; 2]], mut f: impl FnMut(usize, usize) -> bool) {
        let res = map.resolution;
        let (mut y0, mut y1) = (f64::INFINITY, f64::NEG_INFINITY);
        for p in poly {
            y0 = y0.min(p[1]);
            y1 = y1.max(p[1]);
        }
        let row = |y: f64| (y - map.origin[1]) / res - 0.5;
        let iy0 = row(y0).ceil().max(0.0) as usize;
        let iy1 = row(y1).floor();
        if iy1 < 0.0 {
            return;
        }
        let iy1 = (iy1 as usize).min(map.ny.saturating_sub(1));
        for iy in iy0..=iy1 {
            let cy = map.origin[1] + (iy as f64 + 0.5) * res;
            let Some((xa, xb)) = row_span(poly, cy) else { continue };
            let col = |x: f64| (x - map.origin[0]) / res - 0.5;
            let ix0 = col(xa).ceil().max(0.0) as usize;
            let ix1 = col(xb).floor();
            if ix1 < 0.0 {
                continue;
            }
            for ix in ix0..=(ix1 as usize).min(map.nx.saturating_sub(1)) {
                if !f(ix, iy) {
                    return;
                }
            }
        }
    }

    /// The highest surface (mm) in the swing corridor from `(gx, gy)` to `(nx, ny)`, if the swing
    /// clears it: `Ok(highest)` or the blocking point. `z_top` is the higher endpoint height (mm).
    /// The corridor is the sole's width (the widest half on either side of the ankle path), right
    /// for a swing along the sole; [`swing_clearance_swept`] takes the headings into account.
    pub(super) fn swing_clearance(
        terrain: &Terrain,
        params: &FootstepParams,
        from: (f64, f64),
        to: (f64, f64),
        z_top: i16,
    ) -> Result<i16, Reject> {
        corridor_clearance(terrain, params, from, to, params.sole_inner.max(params.sole_outer), z_top).map(|(h, _)| h)
    }

    /// Half the width (m) of the band a sole sweeps when its ankle moves along `(dx, dy)` while its
    /// heading turns from `yaw_from` to `yaw_to` (the short way, linearly, as the gait swings it).
    /// At heading `φ` relative to the path the sole rectangle reaches `a·|sin φ| + b·|cos φ|` across
    /// it (`a`, `b` the longer half-length and half-width); that function changes by at most
    /// `√(a² + b²)` per radian, so over the turn it stays below the larger endpoint value plus
    /// `√(a² + b²)` times half the turn, and never exceeds `√(a² + b²)` (also the value for a swing
    /// in place). No trigonometry beyond the two headings' sines and cosines.
    pub(super) fn swept_half_width(params: &FootstepParams, dx: f64, dy: f64, yaw_from: f64, yaw_to: f64) -> f64 {
        let a = params.sole_heel.max(params.sole_toe);
        let b = params.sole_inner.max(params.sole_outer);
        let diag = (a * a + b * b).sqrt();
        let len = (dx * dx + dy * dy).sqrt();
        if len < 1e-9 {
            return diag;
        }
        let (ux, uy) = (dx / len, dy / len);
        let across = |yaw: f64| {
            let (s, c) = yaw.sin_cos();
            a * (ux * s - uy * c).abs() + b * (ux * c + uy * s).abs()
        };
        let mut turn = (yaw_to - yaw_from).abs() % std::f64::consts::TAU;
        if turn > std::f64::consts::PI {
            turn = std::f64::consts::TAU - turn;
        }
        (across(yaw_from).max(across(yaw_to)) + diag * turn / 2.0).min(diag)
    }

    /// [`swing_clearance`] for the whole sole of `foot` as the gait swings it: the ankle straight from
    /// `from` to `to` (`(x, y, yaw)`), the heading turning the short way in step with it. Two parts:
    /// the band the sole sweeps across the ankle's path (see [`swept_half_width`]), and what it
    /// sweeps beyond the band's ends outside both end soles (see [`swept_ends_clearance`]): a corner
    /// at an intermediate heading, or of a sole at an angle to its path.
    pub(super) fn swing_clearance_swept(
        terrain: &Terrain,
        params: &FootstepParams,
        foot: Foot,
        from: (f64, f64, f64),
        to: (f64, f64, f64),
        z_top: i16,
    ) -> Result<i16, Reject> {
        let half = swept_half_width(params, to.0 - from.0, to.1 - from.1, from.2, to.2);
        let (high, cover) = corridor_clearance(terrain, params, (from.0, from.1), (to.0, to.1), half, z_top)?;
        Ok(high.max(swept_ends_clearance(terrain, params, foot, from, to, z_top, cover)?))
    }

    /// The parts of the swing's sweep beyond the band's ends. A turning sole is placed at `n + 1`
    /// poses along the swing, ankle and heading interpolated together, each grown by half the largest
    /// move of any sole point between two samples (at most half a cell): the union of the grown soles
    /// holds the whole sweep. A straight one sweeps exactly the end soles and a parallelogram. Only
    /// the parts beyond the band's ends are scanned, and none that lies in an end sole's clearance
    /// margin (checked with the foothold, no higher than `z_top` plus the tolerance) or in a clear
    /// terrain window. `cover`: every cell within this distance of the ankle path is known to be
    /// clear (the band's terrain windows); then nothing is scanned.
    fn swept_ends_clearance(
        terrain: &Terrain,
        params: &FootstepParams,
        foot: Foot,
        from: (f64, f64, f64),
        to: (f64, f64, f64),
        z_top: i16,
        cover: f64,
    ) -> Result<i16, Reject> {
        let map = terrain.map;
        let res = map.resolution;
        let (dx, dy) = (to.0 - from.0, to.1 - from.1);
        let Path { len, ux, uy, grow: band_grow } = Path::new((from.0, from.1), (to.0, to.1), res);
        // The turn the short way, as the gait makes it.
        let turn = unwrap_near(from.2, to.2) - from.2;
        let travel = len + params.sole_radius() * turn.abs();
        let n = (travel / res).ceil().max(1.0) as usize;
        let grow = travel / (2.0 * n as f64);
        let r = params.sole_rect(foot);
        // How far from its ankle a grown sample sole holds cell centres.
        let cell = 0.5 * res * std::f64::consts::SQRT_2;
        let reach = (r[0].abs().max(r[1]) + grow + cell).hypot(r[2].abs().max(r[3]) + grow + cell);
        if reach <= cover {
            return Ok(z_top);
        }
        let window_reach = (terrain.window as f64 - 1.0) * res;
        let m = params.clearance;
        // The end soles' clearance margins (grown by the cell's half-extent, as the foothold check).
        let ends = [from, to].map(|h| {
            let (s, c) = h.2.sin_cos();
            (h.0, h.1, s, c, m + 0.5 * res * (c.abs() + s.abs()))
        });
        let in_margins = |poly: &[[f64; 2]]| {
            ends.iter().any(|&(x, y, s, c, g)| {
                poly.iter().all(|p| {
                    let (lx, ly) = (c * (p[0] - x) + s * (p[1] - y), -s * (p[0] - x) + c * (p[1] - y));
                    lx >= r[0] - g && lx <= r[1] + g && ly >= r[2] - g && ly <= r[3] + g
                })
            })
        };
        let along = |p: [f64; 2]| (p[0] - from.0) * ux + (p[1] - from.1) * uy;
        let mut scan = Highest { z_top, tol: terrain.tol_mm, over: params.step_over_height, best: None };
        let clear_window = |h: (f64, f64, f64), poly: &[[f64; 2]]| {
            poly.iter().all(|p| (p[0] - h.0).powi(2) + (p[1] - h.1).powi(2) <= window_reach * window_reach)
                && terrain.window_high(h.0, h.1) <= z_top.saturating_add(terrain.tol_mm)
        };
        if turn.abs() < 1e-12 {
            if len < 1e-9 {
                return Ok(z_top);
            }
            // A straight swing sweeps the end soles and, between them, the parallelogram its two
            // corners furthest either side of the path trace (the sole grown by the cell's
            // half-extent, for the cells it touches): only that reaches beyond the band's ends.
            let (_, _, s, c, g) = ends[0];
            let e = g - m + 1e-9;
            let q = [[r[0] - e, r[2] - e], [r[1] + e, r[2] - e], [r[1] + e, r[3] + e], [r[0] - e, r[3] + e]]
                .map(|[lx, ly]| [c * lx - s * ly, s * lx + c * ly]);
            let side = |p: &[f64; 2]| p[1] * ux - p[0] * uy;
            let (mut lo, mut hi) = (q[0], q[0]);
            for p in &q[1..] {
                if side(p) < side(&lo) {
                    lo = *p;
                }
                if side(p) > side(&hi) {
                    hi = *p;
                }
            }
            let quad = [
                [from.0 + lo[0], from.1 + lo[1]],
                [to.0 + lo[0], to.1 + lo[1]],
                [to.0 + hi[0], to.1 + hi[1]],
                [from.0 + hi[0], from.1 + hi[1]],
            ];
            for (keep, end, h) in [(-1.0, -band_grow, from), (1.0, len + band_grow, to)] {
                let (poly, m) = clip_quad(&quad, |p| keep * (along(p) - end));
                let poly = &poly[..m];
                if m < 3 || in_margins(poly) || clear_window(h, poly) {
                    continue;
                }
                for_cells_in_polygon(map, poly, |ix, iy| scan.visit(map, ix, iy));
                scan.result()?;
            }
            return scan.result();
        }
        for k in 0..=n {
            let u = k as f64 / n as f64;
            let (x, y, yaw) = (from.0 + u * dx, from.1 + u * dy, from.2 + u * turn);
            let (s, c) = yaw.sin_cos();
            let e = grow + 0.5 * res * (c.abs() + s.abs()) + 1e-9;
            let quad = SoleRect { x, y, yaw, rect: [r[0] - e, r[1] + e, r[2] - e, r[3] + e] }.corners();
            let t = quad.map(along);
            let lo = t.iter().cloned().fold(f64::INFINITY, f64::min);
            let hi = t.iter().cloned().fold(f64::NEG_INFINITY, f64::max);
            if lo >= -band_grow && hi <= len + band_grow {
                continue;
            }
            if reach <= window_reach && terrain.window_high(x, y) <= z_top.saturating_add(terrain.tol_mm) {
                continue;
            }
            // The part before the band's start, then the part after its end.
            for (out, keep) in [(lo < -band_grow, -1.0), (hi > len + band_grow, 1.0)] {
                if !out {
                    continue;
                }
                let end = if keep > 0.0 { len + band_grow } else { -band_grow };
                let (poly, m) = clip_quad(&quad, |p| keep * (along(p) - end));
                let poly = &poly[..m];
                if m < 3 || in_margins(poly) {
                    continue;
                }
                for_cells_in_polygon(map, poly, |ix, iy| scan.visit(map, ix, iy));
                scan.result()?;
            }
        }
        scan.result()
    }

    /// The part of the convex quadrilateral `quad` where the affine `side(p) ≥ 0`: a convex
    /// polygon of at most five vertices (`m` of the array).
    fn clip_quad(quad: &[[f64; 2]; 4], side: impl Fn([f64; 2]) -> f64) -> ([[f64; 2]; 6], usize) {
        let mut out = [[0.0; 2]; 6];
        let mut m = 0;
        for e in 0..4 {
            let (p, q) = (quad[e], quad[(e + 1) % 4]);
            let (sp, sq) = (side(p), side(q));
            if sp >= 0.0 && m < 6 {
                out[m] = p;
                m += 1;
            }
            if (sp >= 0.0) != (sq >= 0.0) && m < 6 {
                let t = sp / (sp - sq);
                out[m] = [p[0] + t * (q[0] - p[0]), p[1] + t * (q[1] - p[1])];
                m += 1;
            }
        }
        (out, m)
    }

    /// The highest cell a scan visits, or the first one (in visiting order) the swing cannot clear
    /// (`step_over_height` above `z_top`, mm): the scan stops there. Unknown cells are walls.
    struct Highest {
        z_top: i16,
        tol: i16,
        over: f64,
        best: Option<(i16, f64, f64)>,
    }

    impl Highest {
        fn blocks(&self, h: i16) -> bool {
            let above = h as i32 - self.z_top as i32;
            above > self.tol as i32 && above as f64 / 1000.0 > self.over + 1e-9
        }

        /// Visit cell `(ix, iy)`: `false` if the swing cannot clear it.
        fn visit(&mut self, map: &GridMap, ix: usize, iy: usize) -> bool {
            let i = iy * map.nx + ix;
            let h = if map.kind[i] == CellKind::Unknown { WALL_MM } else { map.height_mm[i] };
            if self.best.is_none_or(|(b, _, _)| h > b) {
                let (cx, cy) = map.cell_center(ix, iy);
                self.best = Some((h, cx, cy));
            }
            !self.blocks(h)
        }

        /// The highest surface (no lower than `z_top`), or the blocking cell.
        fn result(&self) -> Result<i16, Reject> {
            match self.best {
                Some((h, x, y)) if self.blocks(h) => {
                    Err(Reject::SwingBlocked { x, y, above: (h as i32 - self.z_top as i32) as f64 / 1000.0 })
                }
                Some((h, _, _)) => Ok(h.max(self.z_top)),
                None => Ok(self.z_top),
            }
        }
    }

    /// An ankle path's length, unit direction (x for a swing in place) and the allowance of a cell's
    /// half-extent along it (`res` the cell size), shared by the band and the checks beyond its ends.
    struct Path {
        len: f64,
        ux: f64,
        uy: f64,
        grow: f64,
    }

    impl Path {
        fn new(from: (f64, f64), to: (f64, f64), res: f64) -> Path {
            let (dx, dy) = (to.0 - from.0, to.1 - from.1);
            let len = (dx * dx + dy * dy).sqrt();
            let (ux, uy) = if len > 1e-12 { (dx / len, dy / len) } else { (1.0, 0.0) };
            Path { len, ux, uy, grow: 0.5 * res * (ux.abs() + uy.abs()) + 1e-9 }
        }
    }

    /// The corridor check behind both: cells within `half` of the ankle path, between the lines
    /// across its ends. Also returns how far around the path everything was found clear by the
    /// terrain windows (0 when the cells were scanned).
    fn corridor_clearance(
        terrain: &Terrain,
        params: &FootstepParams,
        from: (f64, f64),
        to: (f64, f64),
        half: f64,
        z_top: i16,
    ) -> Result<(i16, f64), Reject> {
        let map = terrain.map;
        if !map.bounded {
            return Ok((z_top, f64::INFINITY));
        }
        let tol = terrain.tol_mm;
        let (dx, dy) = (to.0 - from.0, to.1 - from.1);
        let res = map.resolution;
        let Path { len, ux, uy, grow } = Path::new(from, to, res);
        // Fast path: the terrain windows along the path (every cell, so each corridor cell centre
        // lies within a window) are no higher than the endpoints. A window of half-size `k` cells
        // around a sample holds every cell centre within `(k − 1)·res` of the path, so the swing
        // window serves narrow bands and the foothold window wider ones.
        let n = (len / res).ceil().max(1.0) as usize;
        let need = half + grow;
        let window = if need <= (terrain.swing_window as f64 - 1.0) * res {
            Some(true)
        } else if need <= (terrain.window as f64 - 1.0) * res {
            Some(false)
        } else {
            None
        };
        if let Some(narrow) = window {
            let mut high = z_top;
            let mut fast = true;
            for i in 0..=n {
                let t = i as f64 / n as f64;
                let (x, y) = (from.0 + t * dx, from.1 + t * dy);
                let w = if narrow { terrain.swing_high(x, y) } else { terrain.window_high(x, y) };
                if w > z_top.saturating_add(tol) {
                    fast = false;
                    break;
                }
                high = high.max(w);
            }
            if fast {
                // Every point of the path is within half a sample spacing of a window's centre.
                let k = if narrow { terrain.swing_window } else { terrain.window };
                return Ok((high, (k as f64 - 1.0) * res - 0.5 * len / n as f64));
            }
        }
        // Exact: cells whose centres lie in the corridor grown by the cell half-extent.
        let (a, w) = (grow, half + grow);
        let quad = [
            [from.0 - ux * a + uy * w, from.1 - uy * a - ux * w],
            [to.0 + ux * a + uy * w, to.1 + uy * a - ux * w],
            [to.0 + ux * a - uy * w, to.1 + uy * a + ux * w],
            [from.0 - ux * a - uy * w, from.1 - uy * a + ux * w],
        ];
        let mut scan = Highest { z_top, tol, over: params.step_over_height, best: None };
        for_cells_in_quad(map, &quad, |ix, iy| scan.visit(map, ix, iy));
        Ok((scan.result()?, 0.0))
    }

    /// The x-interval where the horizontal line `y = cy` crosses a convex polygon, if it does.
    fn row_span(poly: &[[f64; 2]], cy: f64) -> Option<(f64, f64)> {
        let (mut xa, mut xb) = (f64::INFINITY, f64::NEG_INFINITY);
        for e in 0..poly.len() {
            let (p, q) = (poly[e], poly[(e + 1) % poly.len()]);
            if (p[1] <= cy && q[1] >= cy) || (q[1] <= cy && p[1] >= cy) {
                if (q[1] - p[1]).abs() < 1e-15 {
                    xa = xa.min(p[0].min(q[0]));
                    xb = xb.max(p[0].max(q[0]));
                } else {
                    let x = p[0] + (cy - p[1]) / (q[1] - p[1]) * (q[0] - p[0]);
                    xa = xa.min(x);
                    xb = xb.max(x);
                }
            }
        }
        (xa <= xb).then_some((xa, xb))
    }
}
