//! What the footstep search precomputes once per map and robot.
//!
//! - Window height ranges: for every cell, the lowest and highest surface over the square window
//!   of half-size `k` cells around it (non-standable cells count as −∞/+∞). `k` is chosen so the
//!   window covers a sole (any heading) plus its clearance margin wherever the sole centre lies in
//!   the cell; a flat window means a foothold there is valid without looking at single cells.
//! - A Euclidean distance transform: distance from each cell centre to the nearest hazard cell
//!   centre (non-standable, or next to a height step larger than the flatness tolerance).
//!
//! Memory: 2 + 2 + 2 + 2 bytes per cell on top of the map's 3 (11 B/cell in all): a 5 m × 5 m map
//! at 0.01 m (250 k cells) takes 2.8 MB, a 30 m × 15 m map at 0.01 m (4.5 M cells) 50 MB and at
//! 0.05 m (180 k cells) 2 MB. Time: O(cells), independent of the window size (van Herk-style
//! sliding extrema, Felzenszwalb–Huttenlocher distance transform).

use super::{CellKind, GridMap};

#[derive(Clone, Debug)]
pub struct Terrain<'m> {
    pub map: &'m GridMap,
    /// Window half-size in cells.
    pub window: usize,
    /// Flatness tolerance (mm).
    pub tol_mm: i16,
    win_lo: Vec<i16>,
    win_hi: Vec<i16>,
    /// Highest surface over the smaller window of half-size `swing_window` (+∞ if not standable).
    swing_hi: Vec<i16>,
    pub swing_window: usize,
    /// Distance to the nearest hazard (mm, saturating at 65 m).
    clearance_mm: Vec<u16>,
}

const LO_BLOCKED: i16 = i16::MIN;
const HI_BLOCKED: i16 = i16::MAX;

impl<'m> Terrain<'m> {
    /// Precompute for footholds whose sole plus margin fits in a disk of `radius` metres;
    /// `tol` is the flatness tolerance (m).
    /// `swing_radius` sizes the second window used along swing paths (the swing sole's half width).
    pub fn new(map: &'m GridMap, radius: f64, swing_radius: f64, tol: f64) -> Terrain<'m> {
        let tol_mm = (tol * 1000.0).round() as i16;
        if !map.bounded {
            return Terrain {
                map,
                window: 0,
                tol_mm,
                win_lo: vec![],
                win_hi: vec![],
                swing_hi: vec![],
                swing_window: 0,
                clearance_mm: vec![],
            };
        }
        let window = (radius / map.resolution + std::f64::consts::FRAC_1_SQRT_2).ceil() as usize;
        let (nx, ny) = (map.nx, map.ny);
        let mut lo: Vec<i16> = (0..nx * ny)
            .map(|i| if map.kind[i] == CellKind::Standable { map.height_mm[i] } else { LO_BLOCKED })
            .collect();
        let mut hi: Vec<i16> = (0..nx * ny)
            .map(|i| if map.kind[i] == CellKind::Standable { map.height_mm[i] } else { HI_BLOCKED })
            .collect();
        let swing_window = (swing_radius / map.resolution + std::f64::consts::FRAC_1_SQRT_2).ceil() as usize;
        let mut swing_hi = hi.clone();
        sliding_extreme_2d(&mut swing_hi, nx, ny, swing_window, true);
        sliding_extreme_2d(&mut lo, nx, ny, window, false);
        sliding_extreme_2d(&mut hi, nx, ny, window, true);
        // Windows clipped by the map border would miss the wall beyond it.
        for iy in 0..ny {
            for ix in 0..nx {
                if ix < window || iy < window || ix + window >= nx || iy + window >= ny {
                    lo[iy * nx + ix] = LO_BLOCKED;
                    hi[iy * nx + ix] = HI_BLOCKED;
                }
                if ix < swing_window || iy < swing_window || ix + swing_window >= nx || iy + swing_window >= ny {
                    swing_hi[iy * nx + ix] = HI_BLOCKED;
                }
            }
        }
        let hazard = hazard_mask(map, tol_mm);
        let clearance_mm = distance_transform(&hazard, nx, ny)
            .into_iter()
            .map(|d2| ((d2 as f64).sqrt() * map.resolution * 1000.0).min(65_000.0) as u16)
            .collect();
        Terrain { map, window, tol_mm, win_lo: lo, win_hi: hi, swing_hi, swing_window, clearance_mm }
    }

    /// The surface height (mm) if everything within the window around `(x, y)` is standable and
    /// flat within the tolerance; `None` means "look closer", not "invalid".
    #[inline]
    pub fn flat_window(&self, x: f64, y: f64) -> Option<i16> {
        if !self.map.bounded {
            return Some(0);
        }
        let (ix, iy) = self.map.cell_of(x, y)?;
        let i = iy * self.map.nx + ix;
        let (lo, hi) = (self.win_lo[i], self.win_hi[i]);
        (lo != LO_BLOCKED && hi != HI_BLOCKED && hi - lo <= self.tol_mm).then_some(hi)
    }

    /// Highest surface (mm) in the window around `(x, y)`, +∞ (`i16::MAX`) if anything there is
    /// not standable or the point is off the map.
    #[inline]
    pub fn window_high(&self, x: f64, y: f64) -> i16 {
        if !self.map.bounded {
            return 0;
        }
        match self.map.cell_of(x, y) {
            Some((ix, iy)) => self.win_hi[iy * self.map.nx + ix],
            None => HI_BLOCKED,
        }
    }

    /// Highest surface (mm) in the swing window around `(x, y)` (+∞ if anything there is not
    /// standable or the point is off the map).
    #[inline]
    pub fn swing_high(&self, x: f64, y: f64) -> i16 {
        if !self.map.bounded {
            return 0;
        }
        match self.map.cell_of(x, y) {
            Some((ix, iy)) => self.swing_hi[iy * self.map.nx + ix],
            None => HI_BLOCKED,
        }
    }

    /// Distance (m) from `(x, y)`'s cell centre to the nearest hazard cell centre; 0 off the map,
    /// large on the unbounded floor.
    #[inline]
    pub fn clearance(&self, x: f64, y: f64) -> f64 {
        if !self.map.bounded {
            return 65.0;
        }
        match self.map.cell_of(x, y) {
            Some((ix, iy)) => self.clearance_mm[iy * self.map.nx + ix] as f64 / 1000.0,
            None => 0.0,
        }
    }

    pub fn memory_bytes(&self) -> usize {
        self.win_lo.len() * 2 + self.win_hi.len() * 2 + self.swing_hi.len() * 2 + self.clearance_mm.len() * 2
    }
}

/// Hazard cells: not standable, or with a 4-neighbour whose height differs by more than `tol`.
/// Cells on the map border count as hazards (beyond is a wall).
pub fn hazard_mask(map: &GridMap, tol_mm: i16) -> Vec<bool> {
    let (nx, ny) = (map.nx, map.ny);
    let mut out = vec![false; nx * ny];
    for iy in 0..ny {
        for ix in 0..nx {
            let i = iy * nx + ix;
            if map.kind[i] != CellKind::Standable || ix == 0 || iy == 0 || ix + 1 == nx || iy + 1 == ny {
                out[i] = true;
                continue;
            }
            let h = map.height_mm[i] as i32;
            out[i] = [i - 1, i + 1, i - nx, i + nx]
                .iter()
                .any(|&j| map.kind[j] != CellKind::Standable || (map.height_mm[j] as i32 - h).abs() > tol_mm as i32);
        }
    }
    out
}

/// Replace each value by the min (or max) over the square window of half-size `k`, clamped to
/// the grid. Row pass then column pass, each O(n) with a monotone deque.
fn sliding_extreme_2d(v: &mut [i16], nx: usize, ny: usize, k: usize, max: bool) {
    let mut buf_in = Vec::with_capacity(nx.max(ny));
    let mut buf_out = vec![0i16; nx.max(ny)];
    let mut deque = std::collections::VecDeque::with_capacity(2 * k + 2);
    for iy in 0..ny {
        buf_in.clear();
        buf_in.extend_from_slice(&v[iy * nx..(iy + 1) * nx]);
        sliding_extreme_1d(&buf_in, &mut buf_out[..nx], k, max, &mut deque);
        v[iy * nx..(iy + 1) * nx].copy_from_slice(&buf_out[..nx]);
    }
    for ix in 0..nx {
        buf_in.clear();
        buf_in.extend((0..ny).map(|iy| v[iy * nx + ix]));
        sliding_extreme_1d(&buf_in, &mut buf_out[..ny], k, max, &mut deque);
        for iy in 0..ny {
            v[iy * nx + ix] = buf_out[iy];
        }
    }
}

fn sliding_extreme_1d(
    input: &[i16],
    out: &mut [i16],
    k: usize,
    max: bool,
    deque: &mut std::collections::VecDeque<usize>,
) {
    deque.clear();
    let n = input.len();
    let better = |a: i16, b: i16| if max { a >= b } else { a <= b };
    let mut next = 0; // next index to push
    for (i, o) in out.iter_mut().enumerate().take(n) {
        let hi = (i + k).min(n - 1);
        while next <= hi {
            while let Some(&back) = deque.back() {
                if better(input[next], input[back]) {
                    deque.pop_back();
                } else {
                    break;
                }
            }
            deque.push_back(next);
            next += 1;
        }
        while let Some(&front) = deque.front() {
            if front + k < i {
                deque.pop_front();
            } else {
                break;
            }
        }
        *o = input[*deque.front().expect("window holds index i")];
    }
}

/// Squared Euclidean distance (in cells²) from each cell to the nearest `true` cell
/// (Felzenszwalb & Huttenlocher 2012). With no `true` cell every distance is +∞.
pub fn distance_transform(seed: &[bool], nx: usize, ny: usize) -> Vec<f32> {
    const INF: f32 = 1e20;
    let mut d: Vec<f32> = seed.iter().map(|s| if *s { 0.0 } else { INF }).collect();
    let n = nx.max(ny);
    let (mut f, mut out) = (vec![0f32; n], vec![0f32; n]);
    let (mut v, mut z) = (vec![0usize; n], vec![0f32; n + 1]);
    for ix in 0..nx {
        for iy in 0..ny {
            f[iy] = d[iy * nx + ix];
        }
        edt_1d(&f[..ny], &mut out[..ny], &mut v, &mut z);
        for iy in 0..ny {
            d[iy * nx + ix] = out[iy];
        }
    }
    for iy in 0..ny {
        f[..nx].copy_from_slice(&d[iy * nx..(iy + 1) * nx]);
        edt_1d(&f[..nx], &mut out[..nx], &mut v, &mut z);
        d[iy * nx..(iy + 1) * nx].copy_from_slice(&out[..nx]);
    }
    d
}

fn edt_1d(f: &[f32], d: &mut [f32], v: &mut [usize], z: &mut [f32]) {
    let n = f.len();
    if n == 0 {
        return;
    }
    let mut k = 0usize;
    v[0] = 0;
    z[0] = f32::NEG_INFINITY;
    z[1] = f32::INFINITY;
    for q in 1..n {
        loop {
            let p = v[k];
            let s = ((f[q] + (q * q) as f32) - (f[p] + (p * p) as f32)) / (2.0 * (q as f32 - p as f32));
            if s <= z[k] && k > 0 {
                k -= 1;
                continue;
            }
            if s <= z[k] {
                // k == 0: replace the first parabola
                v[0] = q;
                z[0] = f32::NEG_INFINITY;
                z[1] = f32::INFINITY;
                break;
            }
            k += 1;
            v[k] = q;
            z[k] = s;
            z[k + 1] = f32::INFINITY;
            break;
        }
    }
    k = 0;
    for (q, dq) in d.iter_mut().enumerate().take(n) {
        while z[k + 1] < q as f32 {
            k += 1;
        }
        let p = v[k];
        let dx = q as f32 - p as f32;
        *dq = dx * dx + f[p];
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn distance_transform_matches_brute_force() {
        let (nx, ny) = (13, 9);
        let seed: Vec<bool> = (0..nx * ny).map(|i| (i * 7919) % 23 == 0).collect();
        let d = distance_transform(&seed, nx, ny);
        for iy in 0..ny {
            for ix in 0..nx {
                let mut best = f32::INFINITY;
                for jy in 0..ny {
                    for jx in 0..nx {
                        if seed[jy * nx + jx] {
                            let (dx, dy) = (ix as f32 - jx as f32, iy as f32 - jy as f32);
                            best = best.min(dx * dx + dy * dy);
                        }
                    }
                }
                assert!((d[iy * nx + ix] - best).abs() < 1e-3, "cell ({ix},{iy}): {} vs {best}", d[iy * nx + ix]);
            }
        }
    }

    #[test]
    fn sliding_window_matches_brute_force() {
        let (nx, ny, k) = (11, 7, 2);
        let base: Vec<i16> = (0..nx * ny).map(|i| ((i * 37) % 19) as i16).collect();
        let mut hi = base.clone();
        sliding_extreme_2d(&mut hi, nx, ny, k, true);
        let mut lo = base.clone();
        sliding_extreme_2d(&mut lo, nx, ny, k, false);
        for iy in 0..ny {
            for ix in 0..nx {
                let (mut mx, mut mn) = (i16::MIN, i16::MAX);
                for jy in iy.saturating_sub(k)..=(iy + k).min(ny - 1) {
                    for jx in ix.saturating_sub(k)..=(ix + k).min(nx - 1) {
                        mx = mx.max(base[jy * nx + jx]);
                        mn = mn.min(base[jy * nx + jx]);
                    }
                }
                assert_eq!(hi[iy * nx + ix], mx);
                assert_eq!(lo[iy * nx + ix], mn);
            }
        }
    }
}
