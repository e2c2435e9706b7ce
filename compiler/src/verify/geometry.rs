//! Small planar geometry: convex hull, signed distance to a convex polygon, polygon overlap.

/// Convex hull (Andrew's monotone chain), counter-clockwise, into `out` (reused).
pub fn convex_hull(points: &[[f64; 2]], out: &mut Vec<[f64; 2]>) {
    out.clear();
    // At most 8 contact points (two soles): sort a stack copy, no allocation per sample.
    let mut buf = [[0.0f64; 2]; 16];
    let n = points.len().min(16);
    buf[..n].copy_from_slice(&points[..n]);
    let p = &mut buf[..n];
    p.sort_unstable_by(|a, b| a[0].total_cmp(&b[0]).then(a[1].total_cmp(&b[1])));
    let mut m = 0;
    for i in 0..n {
        if m == 0 || (p[i][0] - p[m - 1][0]).abs() >= 1e-12 || (p[i][1] - p[m - 1][1]).abs() >= 1e-12 {
            p[m] = p[i];
            m += 1;
        }
    }
    let p = &p[..m];
    if p.len() < 3 {
        out.extend_from_slice(p);
        return;
    }
    let cross = |o: [f64; 2], a: [f64; 2], b: [f64; 2]| (a[0] - o[0]) * (b[1] - o[1]) - (a[1] - o[1]) * (b[0] - o[0]);
    for &pt in p.iter() {
        while out.len() >= 2 && cross(out[out.len() - 2], out[out.len() - 1], pt) <= 0.0 {
            out.pop();
        }
        out.push(pt);
    }
    let lower = out.len() + 1;
    for &pt in p.iter().rev().skip(1) {
        while out.len() >= lower && cross(out[out.len() - 2], out[out.len() - 1], pt) <= 0.0 {
            out.pop();
        }
        out.push(pt);
    }
    out.pop();
}

fn segment_distance(a: [f64; 2], b: [f64; 2], p: [f64; 2]) -> f64 {
    let (dx, dy) = (b[0] - a[0], b[1] - a[1]);
    let len2 = dx * dx + dy * dy;
    let t = if len2 > 0.0 { (((p[0] - a[0]) * dx + (p[1] - a[1]) * dy) / len2).clamp(0.0, 1.0) } else { 0.0 };
    // Metre-scale coordinates: no overflow for `hypot` to guard against.
    let (ex, ey) = (p[0] - a[0] - t * dx, p[1] - a[1] - t * dy);
    (ex * ex + ey * ey).sqrt()
}

/// Distance of `p` from the boundary of the counter-clockwise convex polygon `hull`: positive
/// inside, negative outside. A degenerate hull (a segment or point) has no inside.
pub fn signed_distance(hull: &[[f64; 2]], p: [f64; 2]) -> f64 {
    if hull.is_empty() {
        return f64::NEG_INFINITY;
    }
    if hull.len() == 1 {
        return -(p[0] - hull[0][0]).hypot(p[1] - hull[0][1]);
    }
    let n = hull.len();
    let mut inside = n >= 3;
    let mut d = f64::INFINITY;
    for i in 0..n {
        let a = hull[i];
        let b = hull[(i + 1) % n];
        d = d.min(segment_distance(a, b, p));
        let c = (b[0] - a[0]) * (p[1] - a[1]) - (b[1] - a[1]) * (p[0] - a[0]);
        if c < 0.0 {
            inside = false;
        }
    }
    if inside { d } else { -d }
}

/// Whether two convex polygons (any orientation) overlap with positive area (separating axes).
pub fn polygons_overlap(a: &[[f64; 2]], b: &[[f64; 2]]) -> bool {
    for poly in [a, b] {
        let n = poly.len();
        for i in 0..n {
            let (p, q) = (poly[i], poly[(i + 1) % n]);
            let axis = [-(q[1] - p[1]), q[0] - p[0]];
            let proj = |s: &[[f64; 2]]| {
                s.iter()
                    .map(|v| v[0] * axis[0] + v[1] * axis[1])
                    .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), x| (lo.min(x), hi.max(x)))
            };
            let (a0, a1) = proj(a);
            let (b0, b1) = proj(b);
            if a1 <= b0 + 1e-12 || b1 <= a0 + 1e-12 {
                return false;
            }
        }
    }
    true
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn hull_and_distance_of_a_square() {
        let pts = [[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 1.0], [0.5, 0.5]];
        let mut h = Vec::new();
        convex_hull(&pts, &mut h);
        assert_eq!(h.len(), 4);
        assert!((signed_distance(&h, [0.5, 0.5]) - 0.5).abs() < 1e-12);
        assert!((signed_distance(&h, [0.9, 0.5]) - 0.1).abs() < 1e-12);
        assert!((signed_distance(&h, [1.5, 0.5]) + 0.5).abs() < 1e-12);
    }

    #[test]
    fn overlap_by_separating_axes() {
        let a = [[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 1.0]];
        let b = [[0.9, 0.9], [2.0, 0.9], [2.0, 2.0], [0.9, 2.0]];
        let c = [[1.1, 0.0], [2.0, 0.0], [2.0, 1.0], [1.1, 1.0]];
        assert!(polygons_overlap(&a, &b));
        assert!(!polygons_overlap(&a, &c));
    }
}
