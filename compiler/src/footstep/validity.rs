//! Footstep validity on a height map.
//!
//! A foothold is valid when every cell the sole rectangle touches is standable and of one
//! height within the flatness tolerance (the support height `z` is the highest of them), and no
//! cell within the clearance margin around the sole is higher than `z` plus the tolerance. A
//! cell "touches" the sole when its centre lies within the rectangle grown by the cell's
//! half-extent projected on the sole axes, so every cell the rectangle overlaps is looked at.
//!
//! A step from support `F` that swings the other foot from `G` to `N` is valid when `N` is a
//! valid foothold, the two soles at `F` and `N` keep `foot_gap` apart, the rise or drop
//! `|z_N − z_F|` is at most the step height, and everything the swing sole sweeps (its ankle on
//! the straight path from `G` to `N`, its heading turning with it) outside the two end soles is no
//! higher than the step-over height above the higher of `z_G` and `z_N`.

use super::params::FootstepParams;
use crate::world::terrain::Terrain;
use crate::world::{CellKind, WALL_MM};
use language::ir::Foot;

/// Why a foothold or step is not valid.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Reject {
    /// Part of the sole is off the map or on unknown cells.
    OffMap { x: f64, y: f64 },
    /// Part of the sole is on an obstacle.
    OnObstacle { x: f64, y: f64 },
    /// The cells under the sole differ in height by more than the flatness tolerance (m).
    Uneven { spread: f64 },
    /// Something higher than the sole is within the clearance margin (m, its height above the sole).
    TooClose { x: f64, y: f64, above: f64 },
    /// The two soles would overlap or come closer than the foot gap.
    FeetOverlap,
    /// The new foothold is higher or lower than the support by more than the step height (m).
    Rise { rise: f64 },
    /// The swing would have to clear something this high above the higher endpoint (m).
    SwingBlocked { x: f64, y: f64, above: f64 },
    /// A step-change placement that lands on the support's own height.
    NoHeightChange,
}

impl Reject {
    /// Short phrase naming the constraint, for diagnostics.
    pub fn describe(&self, params: &FootstepParams) -> String {
        match *self {
            Reject::OffMap { x, y } => format!("the sole leaves the known map at ({x:.2} m, {y:.2} m)"),
            Reject::OnObstacle { x, y } => format!("the sole would rest on an obstacle at ({x:.2} m, {y:.2} m)"),
            Reject::Uneven { spread } => format!(
                "the ground under the sole is uneven by {:.1} cm (tolerance {:.1} cm)",
                spread * 100.0,
                params.flatness * 100.0
            ),
            Reject::TooClose { x, y, above } => format!(
                "something {:.1} cm higher is within the {:.1} cm clearance of the sole at ({x:.2} m, {y:.2} m)",
                above * 100.0,
                params.clearance * 100.0
            ),
            Reject::FeetOverlap => {
                format!("the soles would come closer than {:.1} cm to each other", params.foot_gap * 100.0)
            }
            Reject::Rise { rise } => format!(
                "a rise of {:.1} cm is higher than the step height {:.1} cm",
                rise.abs() * 100.0,
                params.step_height * 100.0
            ),
            Reject::SwingBlocked { x, y, above } => format!(
                "the swing would have to clear {:.1} cm at ({x:.2} m, {y:.2} m), more than the step-over height {:.1} cm",
                above * 100.0,
                params.step_over_height * 100.0
            ),
            Reject::NoHeightChange => "a step-change placement must land on another height".into(),
        }
    }
}

/// A sole rectangle in the world: ankle point, heading and the rectangle in the foot frame.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SoleRect {
    pub x: f64,
    pub y: f64,
    pub yaw: f64,
    /// `[x_min, x_max, y_min, y_max]` in the foot frame.
    pub rect: [f64; 4],
}

impl SoleRect {
    pub fn new(params: &FootstepParams, foot: Foot, x: f64, y: f64, yaw: f64) -> SoleRect {
        SoleRect { x, y, yaw, rect: params.sole_rect(foot) }
    }

    /// World corners, counter-clockwise.
    pub fn corners(&self) -> [[f64; 2]; 4] {
        let (s, c) = self.yaw.sin_cos();
        self.corners_at(s, c)
    }

    /// [`SoleRect::corners`] with the heading's sine and cosine given.
    fn corners_at(&self, s: f64, c: f64) -> [[f64; 2]; 4] {
        let r = self.rect;
        [[r[0], r[2]], [r[1], r[2]], [r[1], r[3]], [r[0], r[3]]]
            .map(|[lx, ly]| [self.x + c * lx - s * ly, self.y + s * lx + c * ly])
    }
}

/// Whether two rectangles come closer than `gap` (separating-axis test on the rectangles grown
/// by `gap / 2`).
pub fn soles_too_close(a: &SoleRect, b: &SoleRect, gap: f64) -> bool {
    let grow = |r: &SoleRect| SoleRect {
        rect: [r.rect[0] - gap / 2.0, r.rect[1] + gap / 2.0, r.rect[2] - gap / 2.0, r.rect[3] + gap / 2.0],
        ..*r
    };
    let (a, b) = (grow(a), grow(b));
    let (ca, cb) = (a.corners(), b.corners());
    for r in [&a, &b] {
        let (s, c) = r.yaw.sin_cos();
        for axis in [[c, s], [-s, c]] {
            let proj = |pts: &[[f64; 2]; 4]| {
                let v: Vec<f64> = pts.iter().map(|p| p[0] * axis[0] + p[1] * axis[1]).collect();
                (v.iter().cloned().fold(f64::INFINITY, f64::min), v.iter().cloned().fold(f64::NEG_INFINITY, f64::max))
            };
            let (a0, a1) = proj(&ca);
            let (b0, b1) = proj(&cb);
            if a1 < b0 || b1 < a0 {
                return false;
            }
        }
    }
    true
}

/// Visit the cells whose centres lie in the convex polygon `poly` (vertices in order, either
/// way round, at most six), row by row: for each row of cell centres the polygon's x-interval is
/// computed from its edges, and `f(iy, ix0, ix1)` gets the row's cells `ix0..=ix1` (never
/// empty); `f` returning `false` stops the scan.
pub fn for_rows_in_polygon(
    map: &crate::world::GridMap,
    poly: &[[f64; 2]],
    mut f: impl FnMut(usize, usize, usize) -> bool,
) {
    let res = map.resolution;
    let (mut y0, mut y1) = (f64::INFINITY, f64::NEG_INFINITY);
    for p in poly {
        y0 = y0.min(p[1]);
        y1 = y1.max(p[1]);
    }
    // Multiplied by, not divided: a division per row end would bound the scan's speed.
    let per_cell = 1.0 / res;
    let row = |y: f64| (y - map.origin[1]) * per_cell - 0.5;
    let iy0 = ceil_index(row(y0));
    let Some(iy1) = floor_index(row(y1), map.ny.saturating_sub(1)) else { return };
    let edges = Edges::new(poly);
    for iy in iy0..=iy1 {
        let cy = map.origin[1] + (iy as i64 as f64 + 0.5) * res;
        let Some((xa, xb)) = edges.span(cy) else { continue };
        let col = |x: f64| (x - map.origin[0]) * per_cell - 0.5;
        let ix0 = ceil_index(col(xa));
        let Some(ix1) = floor_index(col(xb), map.nx.saturating_sub(1)) else { continue };
        if ix0 <= ix1 && !f(iy, ix0, ix1) {
            return;
        }
    }
}

/// `v.ceil().max(0.0) as usize` without the library call (no rounding instruction on the
/// baseline x86-64 target): the same value for every `v`.
#[inline]
fn ceil_index(v: f64) -> usize {
    if v > 0.0 && v < 4_503_599_627_370_496.0 {
        // Below 2^52 the truncation is exact and one more than it is the ceiling of a fraction.
        let t = v as i64;
        (if (t as f64) < v { t + 1 } else { t }) as usize
    } else {
        v.ceil().max(0.0) as usize
    }
}

/// `v.floor()` as an index no larger than `max` (below `2^63 − 1`), `None` if it is negative:
/// the same as the library floor for every `v` (the truncation of a non-negative value is its
/// floor, a saturated one is beyond `max` too, NaN gives 0 either way).
#[inline]
fn floor_index(v: f64, max: usize) -> Option<usize> {
    if v < 0.0 { None } else { Some((v as i64 as usize).min(max)) }
}

/// Radius around the ankle point that holds every cell the exact check looks at, for sizing
/// the terrain windows (m).
pub fn check_radius(params: &FootstepParams, resolution: f64) -> f64 {
    let hx = params.sole_heel.max(params.sole_toe) + params.clearance + resolution;
    let hy = params.sole_inner.max(params.sole_outer) + params.clearance + resolution;
    hx.hypot(hy)
}

/// The support height (mm) of a foothold, or why it is not valid.
pub fn foothold_height(
    terrain: &Terrain,
    params: &FootstepParams,
    foot: Foot,
    x: f64,
    y: f64,
    yaw: f64,
) -> Result<i16, Reject> {
    if let Some(z) = terrain.flat_window(x, y) {
        return Ok(z);
    }
    foothold_height_exact(terrain, params, &SoleRect::new(params, foot, x, y, yaw))
}

/// The exact check behind [`foothold_height`], over every cell the sole or its margin touches.
/// Row by row, the cells under the grown sole and those of its clearance margin are x-intervals
/// of the row (the rectangles are convex), taken a run of equal cells at a time
/// ([`Terrain::run`]): the same cells in the same order as one at a time, so the same first
/// obstacle and the same highest margin cell.
pub fn foothold_height_exact(terrain: &Terrain, params: &FootstepParams, sole: &SoleRect) -> Result<i16, Reject> {
    let map = terrain.map;
    let tol = terrain.tol_mm as i32;
    let res = map.resolution;
    let (s, c) = heading_sin_cos(sole.yaw);
    // A hair more than the cell's projected half-extent, so boundary cells are never lost to rounding.
    let grow = 0.5 * res * (c.abs() + s.abs()) + 1e-9;
    let r = sole.rect;
    let m = params.clearance;
    let (mut lo, mut hi) = (i32::MAX, i32::MIN);
    let mut ring: Option<(i32, usize)> = None;
    // Cells whose centres lie in the grown outer rectangle, visited row by row over its span.
    let outer = [r[0] - m - grow, r[1] + m + grow, r[2] - m - grow, r[3] + m + grow];
    let under = [r[0] - grow, r[1] + grow, r[2] - grow, r[3] + grow];
    let corners = SoleRect { rect: outer, ..*sole }.corners_at(s, c);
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
    let outer = Edges::new(&corners);
    let under = Edges::new(&SoleRect { rect: under, ..*sole }.corners_at(s, c));
    // The columns of the cell centres in `rect` on the row of centre height `cy`.
    let per_cell = 1.0 / res;
    let col = |x: f64| (x - map.origin[0]) * per_cell - 0.5;
    let columns = |rect: &Edges, cy: f64| {
        let (xa, xb) = rect.span(cy)?;
        let a = ceil_index(col(xa));
        floor_index(col(xb), map.nx - 1).filter(|&b| a <= b).map(|b| (a, b))
    };
    // The margin's cells `a..b` (cell indices): the highest, the first of them on a tie.
    let mut margin = |a: usize, b: usize| {
        let mut i = a;
        while i < b {
            let h = if map.kind[i] == CellKind::Unknown { WALL_MM as i32 } else { map.height_mm[i] as i32 };
            if ring.is_none_or(|(best, _)| h > best) {
                ring = Some((h, i));
            }
            i += terrain.run(i);
        }
    };
    for iy in iy0..=iy1 {
        let cy = map.origin[1] + (iy as i64 as f64 + 0.5) * res;
        let Some((ix0, ix1)) = columns(&outer, cy) else { continue };
        let row = iy * map.nx;
        let Some((u0, u1)) = columns(&under, cy).map(|(a, b)| (a.max(ix0), b.min(ix1))).filter(|(a, b)| a <= b) else {
            margin(row + ix0, row + ix1 + 1);
            continue;
        };
        margin(row + ix0, row + u0);
        let mut i = row + u0;
        while i < row + u1 + 1 {
            match map.kind[i] {
                CellKind::Standable => {}
                CellKind::Obstacle => {
                    let (cx, cy) = map.cell_center(i - row, iy);
                    return Err(Reject::OnObstacle { x: cx, y: cy });
                }
                CellKind::Unknown => {
                    let (cx, cy) = map.cell_center(i - row, iy);
                    return Err(Reject::OffMap { x: cx, y: cy });
                }
            }
            let h = map.height_mm[i] as i32;
            lo = lo.min(h);
            hi = hi.max(h);
            i += terrain.run(i);
        }
        margin(row + u1 + 1, row + ix1 + 1);
    }
    if hi == i32::MIN {
        return Err(Reject::OffMap { x: sole.x, y: sole.y });
    }
    if hi - lo > tol {
        return Err(Reject::Uneven { spread: (hi - lo) as f64 / 1000.0 });
    }
    if let Some((h, i)) = ring
        && h > hi + tol
    {
        let (x, y) = map.cell_center(i % map.nx, i / map.nx);
        return Err(Reject::TooClose { x, y, above: (h - hi) as f64 / 1000.0 });
    }
    Ok(hi as i16)
}

/// Whether [`foothold_height_exact`] refuses `sole` as [`Reject::OnObstacle`], found from a few
/// cells instead of all: the outer rectangle lies on the map, the map has no unknown cells
/// (which could come first), and one of nine cells whose centres lie in the sole itself (so
/// surely under it, rounding aside) is an obstacle. `false` says nothing; the obstacle cell
/// the exact check names may be another one.
pub fn surely_on_obstacle(terrain: &Terrain, params: &FootstepParams, sole: &SoleRect) -> bool {
    let map = terrain.map;
    if !map.bounded || terrain.has_unknown {
        return false;
    }
    let (s, c) = heading_sin_cos(sole.yaw);
    let r = sole.rect;
    // The outer rectangle's extent on the map (else the exact check says OffMap first).
    let (ax, ay) = (r[0].abs().max(r[1].abs()), r[2].abs().max(r[3].abs()));
    let reach = (c.abs() * ax + s.abs() * ay, s.abs() * ax + c.abs() * ay);
    let m = params.clearance + map.resolution;
    let ext = map.extent().unwrap_or([0.0; 4]);
    if sole.x - reach.0 - m < ext[0]
        || sole.y - reach.1 - m < ext[1]
        || sole.x + reach.0 + m > ext[2]
        || sole.y + reach.1 + m > ext[3]
    {
        return false;
    }
    let (mx, my) = ((r[0] + r[1]) / 2.0, (r[2] + r[3]) / 2.0);
    let (hx, hy) = ((r[1] - r[0]) / 2.0, (r[3] - r[2]) / 2.0);
    let per_cell = 1.0 / map.resolution;
    [
        (0.0, 0.0),
        (-0.6, 0.0),
        (0.6, 0.0),
        (0.0, -0.55),
        (0.0, 0.55),
        (-0.6, -0.55),
        (0.6, -0.55),
        (-0.6, 0.55),
        (0.6, 0.55),
    ]
    .iter()
    .any(|&(fx, fy)| {
        let (lx, ly) = (mx + fx * hx, my + fy * hy);
        // Any cell near the point will do: the one found is checked to lie in the sole.
        let Some(i) = terrain.cell_by(per_cell, sole.x + c * lx - s * ly, sole.y + s * lx + c * ly) else {
            return false;
        };
        if map.kind[i] != CellKind::Obstacle {
            return false;
        }
        let (px, py) = map.cell_center(i % map.nx, i / map.nx);
        let (dx, dy) = (px - sole.x, py - sole.y);
        let (lx, ly) = (c * dx + s * dy, -s * dx + c * dy);
        lx > r[0] && lx < r[1] && ly > r[2] && ly < r[3]
    })
}

/// The highest surface (mm) in the swing corridor from `(gx, gy)` to `(nx, ny)`, if the swing
/// clears it: `Ok(highest)` or the blocking point. `z_top` is the higher endpoint height (mm).
/// The corridor is the sole's width (the widest half on either side of the ankle path), right
/// for a swing along the sole; [`swing_clearance_swept`] takes the headings into account.
pub fn swing_clearance(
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
pub fn swept_half_width(params: &FootstepParams, dx: f64, dy: f64, yaw_from: f64, yaw_to: f64) -> f64 {
    band_half_width(params, dx, dy, (yaw_from, yaw_to), [yaw_from.sin_cos(), yaw_to.sin_cos()])
}

/// [`swept_half_width`] with the headings' sines and cosines (`(sin, cos)` of `yaws.0`, `yaws.1`).
fn band_half_width(params: &FootstepParams, dx: f64, dy: f64, yaws: (f64, f64), sc: [(f64, f64); 2]) -> f64 {
    let a = params.sole_heel.max(params.sole_toe);
    let b = params.sole_inner.max(params.sole_outer);
    let diag = (a * a + b * b).sqrt();
    let len = (dx * dx + dy * dy).sqrt();
    if len < 1e-9 {
        return diag;
    }
    let (ux, uy) = (dx / len, dy / len);
    let across = |(s, c): (f64, f64)| a * (ux * s - uy * c).abs() + b * (ux * c + uy * s).abs();
    let mut turn = (yaws.1 - yaws.0).abs() % std::f64::consts::TAU;
    if turn > std::f64::consts::PI {
        turn = std::f64::consts::TAU - turn;
    }
    (across(sc[0]).max(across(sc[1])) + diag * turn / 2.0).min(diag)
}

/// [`swing_clearance`] for the whole sole of `foot` as the gait swings it: the ankle straight from
/// `from` to `to` (`(x, y, yaw)`), the heading turning the short way in step with it. Two parts:
/// the band the sole sweeps across the ankle's path (see [`swept_half_width`]), and what it
/// sweeps beyond the band's ends outside both end soles (see `swept_ends_clearance`): a corner
/// at an intermediate heading, or of a sole at an angle to its path. The swept sole is
/// [`FootstepParams::swinging`]: lengthened at heel and toe by how far the gait's pitch reaches.
pub fn swing_clearance_swept(
    terrain: &Terrain,
    params: &FootstepParams,
    foot: Foot,
    from: (f64, f64, f64),
    to: (f64, f64, f64),
    z_top: i16,
) -> Result<i16, Reject> {
    // The end headings' sines and cosines serve the band's width and the checks beyond its ends.
    let sc = [heading_sin_cos(from.2), heading_sin_cos(to.2)];
    // The gait pitches the sole in flight: a flat sole that much longer holds its footprint.
    let swinging = params.swinging();
    let half = band_half_width(&swinging, to.0 - from.0, to.1 - from.1, (from.2, to.2), sc);
    let (high, cover) = corridor_clearance(terrain, params, (from.0, from.1), (to.0, to.1), half, z_top)?;
    Ok(high.max(swept_ends_clearance(terrain, params, &swinging, foot, (from, to), sc, z_top, cover)?))
}

/// `yaw.sin_cos()`, remembered per thread by the angle's bits (so the very same values): the
/// search's footholds take a few lattice headings, asked for again on every edge.
fn heading_sin_cos(yaw: f64) -> (f64, f64) {
    use std::cell::Cell;
    // Entries `(bits, sin, cos)`; 0.0 (whose sine and cosine are exact) fills the empty ones.
    thread_local! {
        static MEMO: [Cell<(u64, f64, f64)>; 256] = const { [const { Cell::new((0, 0.0, 1.0)) }; 256] };
    }
    let bits = yaw.to_bits();
    let slot = (bits.wrapping_mul(0x9e37_79b9_7f4a_7c15) >> 56) as usize;
    MEMO.with(|memo| {
        let (key, s, c) = memo[slot].get();
        if key == bits {
            return (s, c);
        }
        let (s, c) = yaw.sin_cos();
        memo[slot].set((bits, s, c));
        (s, c)
    })
}

/// The parts of the swing's sweep beyond the band's ends. A turning sole is placed at `n + 1`
/// poses along the swing, ankle and heading interpolated together, each grown by half the largest
/// move of any sole point between two samples (at most half a cell): the union of the grown soles
/// holds the whole sweep. A straight one sweeps exactly the end soles and a parallelogram. Only
/// the parts beyond the band's ends are scanned, and none that lies in an end sole's clearance
/// margin (checked with the foothold, no higher than `z_top` plus the tolerance) or in a clear
/// terrain window. `cover`: every cell within this distance of the ankle path is known to be
/// clear (the band's terrain windows); then nothing is scanned. `sc`: the end headings' `(sin, cos)`.
#[allow(clippy::too_many_arguments)]
fn swept_ends_clearance(
    terrain: &Terrain,
    params: &FootstepParams,
    swinging: &FootstepParams,
    foot: Foot,
    (from, to): ((f64, f64, f64), (f64, f64, f64)),
    sc: [(f64, f64); 2],
    z_top: i16,
    cover: f64,
) -> Result<i16, Reject> {
    let map = terrain.map;
    let res = map.resolution;
    let (dx, dy) = (to.0 - from.0, to.1 - from.1);
    let Path { len, ux, uy, grow: band_grow } = Path::new((from.0, from.1), (to.0, to.1), res);
    // The turn the short way, as the gait makes it.
    let turn = crate::gait::timeline::unwrap_near(from.2, to.2) - from.2;
    let travel = len + swinging.sole_radius() * turn.abs();
    let n = (travel / res).ceil().max(1.0) as usize;
    let grow = travel / (2.0 * n as f64);
    // The swinging sole sweeps; the end soles' margins are the footholds' own.
    let (r, flat) = (swinging.sole_rect(foot), params.sole_rect(foot));
    // How far from its ankle a grown sample sole holds cell centres.
    let cell = 0.5 * res * std::f64::consts::SQRT_2;
    let reach = (r[0].abs().max(r[1]) + grow + cell).hypot(r[2].abs().max(r[3]) + grow + cell);
    if reach <= cover {
        return Ok(z_top);
    }
    let window_reach = (terrain.window as f64 - 1.0) * res;
    let m = params.clearance;
    // The end soles' clearance margins (grown by the cell's half-extent, as the foothold check).
    let ends = [(from, sc[0]), (to, sc[1])].map(|(h, (s, c))| (h.0, h.1, s, c, m + 0.5 * res * (c.abs() + s.abs())));
    let in_margins = |poly: &[[f64; 2]]| {
        ends.iter().any(|&(x, y, s, c, g)| {
            poly.iter().all(|p| {
                let (lx, ly) = (c * (p[0] - x) + s * (p[1] - y), -s * (p[0] - x) + c * (p[1] - y));
                lx >= flat[0] - g && lx <= flat[1] + g && ly >= flat[2] - g && ly <= flat[3] + g
            })
        })
    };
    let along = |p: [f64; 2]| (p[0] - from.0) * ux + (p[1] - from.1) * uy;
    let mut scan = Highest::new(z_top, terrain.tol_mm, params.step_over_height);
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
            for_rows_in_polygon(map, poly, |iy, ix0, ix1| scan.visit_row(terrain, iy, ix0, ix1));
            scan.result()?;
        }
        return scan.result();
    }
    let per_cell = 1.0 / res;
    for k in 0..=n {
        let u = k as i64 as f64 / n as i64 as f64;
        let (x, y, yaw) = (from.0 + u * dx, from.1 + u * dy, from.2 + u * turn);
        // A clear window around the ankle holds the whole pose: no need for its heading.
        if reach <= window_reach
            && terrain.highs_at(terrain.cell_by(per_cell, x, y)).0 <= z_top.saturating_add(terrain.tol_mm)
        {
            continue;
        }
        let (s, c) = if yaw.to_bits() == from.2.to_bits() {
            sc[0]
        } else if yaw.to_bits() == to.2.to_bits() {
            sc[1]
        } else {
            yaw.sin_cos()
        };
        let e = grow + 0.5 * res * (c.abs() + s.abs()) + 1e-9;
        let quad = [[r[0] - e, r[2] - e], [r[1] + e, r[2] - e], [r[1] + e, r[3] + e], [r[0] - e, r[3] + e]]
            .map(|[lx, ly]| [x + c * lx - s * ly, y + s * lx + c * ly]);
        let t = quad.map(along);
        let lo = t.iter().cloned().fold(f64::INFINITY, f64::min);
        let hi = t.iter().cloned().fold(f64::NEG_INFINITY, f64::max);
        if lo >= -band_grow && hi <= len + band_grow {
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
            for_rows_in_polygon(map, poly, |iy, ix0, ix1| scan.visit_row(terrain, iy, ix0, ix1));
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
/// (`step_over_height` above `z_top`, mm): the scan stops there. Unknown cells are walls. Rows
/// are taken whole: their highest cell decides, and only a blocking row is looked at cell by cell.
struct Highest {
    z_top: i16,
    /// The highest surface (mm) the swing clears.
    limit: i32,
    /// The highest cell so far (`i16::MIN` before any).
    high: i16,
    /// The first blocking cell: its height and centre.
    blocked: Option<(i16, f64, f64)>,
}

impl Highest {
    fn new(z_top: i16, tol: i16, over: f64) -> Highest {
        // Whether a cell `above` mm over `z_top` blocks the swing: rises with `above`, so one
        // threshold decides. Start where it cannot hold yet and step up to where it does.
        let blocks = |above: i32| above > tol as i32 && above as f64 / 1000.0 > over + 1e-9;
        let mut above = (tol as i32).max(((over + 1e-9) * 1000.0).floor().clamp(-70_000.0, 70_000.0) as i32 - 2);
        while above <= 70_000 && !blocks(above) {
            above += 1;
        }
        Highest { z_top, limit: z_top as i32 + above - 1, high: i16::MIN, blocked: None }
    }

    /// Visit the cells `ix0..=ix1` of row `iy`: `false` if the swing cannot clear one of them.
    #[inline(always)]
    fn visit_row(&mut self, terrain: &Terrain, iy: usize, ix0: usize, ix1: usize) -> bool {
        let map = terrain.map;
        let (a, b) = (iy * map.nx + ix0, iy * map.nx + ix1 + 1);
        let heights = &map.height_mm[a..b];
        let kinds = &map.kind[a..b];
        // An unknown cell is a wall, higher than any surface: the row's highest is the wall or
        // the highest surface. Cells of one run are one cell; else one pass without an early
        // exit, so it runs on whole vectors.
        let (mut top, mut unknown) = (i16::MIN, false);
        if terrain.run(a) >= b - a {
            (top, unknown) = (heights[0], kinds[0] == CellKind::Unknown);
        } else {
            for (&h, &k) in heights.iter().zip(kinds) {
                top = top.max(h);
                unknown |= k == CellKind::Unknown;
            }
        }
        let top = if unknown { WALL_MM } else { top };
        if top as i32 > self.limit {
            let cell = |i: usize| if kinds[i] == CellKind::Unknown { WALL_MM } else { heights[i] };
            let i = (0..heights.len()).find(|&i| cell(i) as i32 > self.limit).unwrap_or(0);
            let (x, y) = map.cell_center(ix0 + i, iy);
            self.blocked = Some((cell(i), x, y));
            return false;
        }
        self.high = self.high.max(top);
        true
    }

    /// The highest surface (no lower than `z_top`), or the blocking cell.
    fn result(&self) -> Result<i16, Reject> {
        match self.blocked {
            Some((h, x, y)) => {
                Err(Reject::SwingBlocked { x, y, above: (h as i32 - self.z_top as i32) as f64 / 1000.0 })
            }
            None => Ok(self.high.max(self.z_top)),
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
        // While the foothold windows along the path are level with `z_top`, they answer for the
        // swing windows too (same centres, larger), and their wider cover spares the checks
        // beyond the band's ends: the very same result, for one lookup per sample.
        let mut level = true;
        let per_cell = 1.0 / res;
        for i in 0..=n {
            let t = i as i64 as f64 / n as i64 as f64;
            let (wide, swing) = terrain.highs_at(terrain.cell_by(per_cell, from.0 + t * dx, from.1 + t * dy));
            if level && wide <= z_top {
                continue;
            }
            level = false;
            let w = if narrow { swing } else { wide };
            if w > z_top.saturating_add(tol) {
                fast = false;
                break;
            }
            high = high.max(w);
        }
        if fast {
            // Every point of the path is within half a sample spacing of a window's centre.
            let k = if narrow && !level { terrain.swing_window } else { terrain.window };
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
    let mut scan = Highest::new(z_top, tol, params.step_over_height);
    for_rows_in_polygon(map, &quad, |iy, ix0, ix1| scan.visit_row(terrain, iy, ix0, ix1));
    Ok((scan.result()?, 0.0))
}

/// A convex polygon's edges (at most six), for the x-intervals where rows of cell centres cross
/// it: per edge its y-range and what the crossing needs, worked out once for all rows.
struct Edges {
    /// `(y_lo, y_hi, p_x, p_y, (q_x − p_x) / (q_y − p_y))`, or for a level edge
    /// `(y_lo, y_hi, x_lo, x_hi, 0)`: the slope once, so a row costs no division.
    e: [[f64; 5]; 6],
    level: [bool; 6],
    m: usize,
}

impl Edges {
    fn new(poly: &[[f64; 2]]) -> Edges {
        debug_assert!(poly.len() <= 6);
        let (mut e, mut level) = ([[0.0; 5]; 6], [false; 6]);
        let m = poly.len().min(6);
        for k in 0..m {
            let (p, q) = (poly[k], poly[(k + 1) % poly.len()]);
            // Ordered so that a NaN fails both tests, as it fails the direct comparisons.
            let (lo, hi) = if p[1] <= q[1] { (p[1], q[1]) } else { (q[1], p[1]) };
            level[k] = (q[1] - p[1]).abs() < 1e-15;
            e[k] = if level[k] {
                [lo, hi, p[0].min(q[0]), p[0].max(q[0]), 0.0]
            } else {
                [lo, hi, p[0], p[1], (q[0] - p[0]) / (q[1] - p[1])]
            };
        }
        Edges { e, level, m }
    }

    /// The x-interval where the horizontal line `y = cy` crosses the polygon, if it does.
    #[inline]
    fn span(&self, cy: f64) -> Option<(f64, f64)> {
        let (mut xa, mut xb) = (f64::INFINITY, f64::NEG_INFINITY);
        for (&[lo, hi, px, py, slope], &level) in self.e[..self.m].iter().zip(&self.level) {
            if lo <= cy && cy <= hi {
                if level {
                    xa = xa.min(px);
                    xb = xb.max(py);
                } else {
                    let x = px + (cy - py) * slope;
                    xa = xa.min(x);
                    xb = xb.max(x);
                }
            }
        }
        (xa <= xb).then_some((xa, xb))
    }
}
