//! Drawing mission map features (boxes, strips, polygons, platforms, stairs) into a grid.
//!
//! A cell belongs to a feature when its centre lies inside the feature's footprint. Where
//! features overlap, the higher top wins (on a tie the later feature wins), so a platform drawn
//! on a platform is the higher one and the cell's kind is the winning feature's.

// Diagnostics are the project's one error type (136 B); these are cold paths.
#![allow(clippy::result_large_err)]

use super::{CellKind, GridMap, mm};
use language::Diagnostic;
use language::ir::{Feature, FeatureKind};

pub fn draw_all(map: &mut GridMap, features: &[Feature]) -> Result<(), Diagnostic> {
    for f in features {
        draw(map, f)?;
    }
    Ok(())
}

/// A footprint test in world coordinates plus the feature's height at a point.
fn shape(kind: &FeatureKind) -> Result<Shape<'_>, &'static str> {
    let finite = |v: &[f64]| v.iter().all(|x| x.is_finite());
    match kind {
        FeatureKind::Box { center, size, yaw, height }
        | FeatureKind::Strip { center, size, yaw, height }
        | FeatureKind::Platform { center, size, yaw, height } => {
            if !finite(&[center[0], center[1], size[0], size[1], *yaw, *height]) || size[0] <= 0.0 || size[1] <= 0.0 {
                return Err("its size must be positive");
            }
            let standable = matches!(kind, FeatureKind::Platform { .. });
            Ok(Shape::Rect {
                center: *center,
                half: [size[0] / 2.0, size[1] / 2.0],
                yaw: *yaw,
                height: *height,
                standable,
            })
        }
        FeatureKind::Polygon { points, height } => {
            if points.len() < 3 || !points.iter().all(|p| finite(p)) || !height.is_finite() {
                return Err("a polygon needs at least three finite vertices");
            }
            Ok(Shape::Polygon { points, height: *height })
        }
        FeatureKind::Stairs { at, facing, steps, rise, tread, width } => {
            if !finite(&[at[0], at[1], *facing, *rise, *tread, *width]) || *tread <= 0.0 || *width <= 0.0 || *steps == 0
            {
                return Err("stairs need at least one step and a positive tread and width");
            }
            Ok(Shape::Stairs { at: *at, facing: *facing, steps: *steps, rise: *rise, tread: *tread, width: *width })
        }
    }
}

enum Shape<'a> {
    Rect { center: [f64; 2], half: [f64; 2], yaw: f64, height: f64, standable: bool },
    Polygon { points: &'a [[f64; 2]], height: f64 },
    Stairs { at: [f64; 2], facing: f64, steps: u32, rise: f64, tread: f64, width: f64 },
}

impl Shape<'_> {
    /// World bounding box `[x0, y0, x1, y1]`.
    fn bbox(&self) -> [f64; 4] {
        let corners: Vec<[f64; 2]> = match self {
            Shape::Rect { center, half, yaw, .. } => {
                let (s, c) = yaw.sin_cos();
                [(-1.0, -1.0), (1.0, -1.0), (1.0, 1.0), (-1.0, 1.0)]
                    .iter()
                    .map(|(a, b)| {
                        let (lx, ly) = (a * half[0], b * half[1]);
                        [center[0] + c * lx - s * ly, center[1] + s * lx + c * ly]
                    })
                    .collect()
            }
            Shape::Polygon { points, .. } => points.to_vec(),
            Shape::Stairs { at, facing, steps, tread, width, .. } => {
                let (s, c) = facing.sin_cos();
                let depth = *steps as f64 * tread;
                [(0.0, -0.5), (1.0, -0.5), (1.0, 0.5), (0.0, 0.5)]
                    .iter()
                    .map(|(a, b)| {
                        let (lx, ly) = (a * depth, b * width);
                        [at[0] + c * lx - s * ly, at[1] + s * lx + c * ly]
                    })
                    .collect()
            }
        };
        let mut b = [f64::INFINITY, f64::INFINITY, f64::NEG_INFINITY, f64::NEG_INFINITY];
        for p in corners {
            b[0] = b[0].min(p[0]);
            b[1] = b[1].min(p[1]);
            b[2] = b[2].max(p[0]);
            b[3] = b[3].max(p[1]);
        }
        b
    }

    /// `(height m, standable)` of the feature at world point `p`, or `None` outside it.
    fn at(&self, p: [f64; 2]) -> Option<(f64, bool)> {
        match self {
            Shape::Rect { center, half, yaw, height, standable } => {
                let (s, c) = yaw.sin_cos();
                let (dx, dy) = (p[0] - center[0], p[1] - center[1]);
                let (lx, ly) = (c * dx + s * dy, -s * dx + c * dy);
                (lx.abs() <= half[0] && ly.abs() <= half[1]).then_some((*height, *standable))
            }
            Shape::Polygon { points, height } => point_in_polygon(p, points).then_some((*height, false)),
            Shape::Stairs { at, facing, steps, rise, tread, width } => {
                let (s, c) = facing.sin_cos();
                let (dx, dy) = (p[0] - at[0], p[1] - at[1]);
                let (along, across) = (c * dx + s * dy, -s * dx + c * dy);
                if along < 0.0 || across.abs() > width / 2.0 {
                    return None;
                }
                let step = (along / tread).floor() as u64;
                (step < *steps as u64).then(|| ((step + 1) as f64 * rise, true))
            }
        }
    }
}

/// Even-odd rule; vertices in either winding.
pub fn point_in_polygon(p: [f64; 2], pts: &[[f64; 2]]) -> bool {
    let mut inside = false;
    let mut j = pts.len() - 1;
    for i in 0..pts.len() {
        let (a, b) = (pts[i], pts[j]);
        if (a[1] > p[1]) != (b[1] > p[1]) && p[0] < (b[0] - a[0]) * (p[1] - a[1]) / (b[1] - a[1]) + a[0] {
            inside = !inside;
        }
        j = i;
    }
    inside
}

fn draw(map: &mut GridMap, feature: &Feature) -> Result<(), Diagnostic> {
    let shape = shape(&feature.kind).map_err(|why| {
        Diagnostic::error("E0402", format!("map feature is malformed: {why}"), feature.span, "this feature")
    })?;
    if !map.bounded {
        return Ok(());
    }
    let b = shape.bbox();
    let ext = map.extent().unwrap_or([0.0; 4]);
    if b[2] < ext[0] || b[3] < ext[1] || b[0] > ext[2] || b[1] > ext[3] {
        return Err(Diagnostic::error(
            "E0402",
            "map feature lies entirely outside the map",
            feature.span,
            format!("outside [{:.2}, {:.2}] × [{:.2}, {:.2}] m", ext[0], ext[2], ext[1], ext[3]),
        ));
    }
    let r = map.resolution;
    let clampi = |v: f64, n: usize| ((v / r).floor().max(0.0) as usize).min(n.saturating_sub(1));
    let (ix0, ix1) = (clampi(b[0] - map.origin[0], map.nx), clampi(b[2] - map.origin[0], map.nx));
    let (iy0, iy1) = (clampi(b[1] - map.origin[1], map.ny), clampi(b[3] - map.origin[1], map.ny));
    for iy in iy0..=iy1 {
        for ix in ix0..=ix1 {
            let (x, y) = map.cell_center(ix, iy);
            if let Some((h, standable)) = shape.at([x, y]) {
                let i = iy * map.nx + ix;
                let hmm = mm(h);
                if hmm >= map.height_mm[i] {
                    map.height_mm[i] = hmm;
                    map.kind[i] = if standable { CellKind::Standable } else { CellKind::Obstacle };
                }
            }
        }
    }
    Ok(())
}
