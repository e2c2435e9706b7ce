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
    /// Per cell, how many cells from it rightwards along its row share its kind and height (at
    /// least 1, at most 255): the exact foothold check and the swing scans take a row a run at a
    /// time.
    runs: Vec<u8>,
    /// Some cell is unknown.
    pub has_unknown: bool,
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
                runs: vec![],
                has_unknown: false,
            };
        }
        let window = (radius / map.resolution + std::f64::consts::FRAC_1_SQRT_2).ceil() as usize;
        let swing_window = (swing_radius / map.resolution + std::f64::consts::FRAC_1_SQRT_2).ceil() as usize;
        let (nx, ny) = (map.nx, map.ny);
        let clearance_of = |d2: f32| ((d2 as f64).sqrt() * map.resolution * 1000.0).min(65_000.0) as u16;
        let (mut lo, mut hi, mut swing_hi, clearance_mm);
        if let Some(h) = uniform_height(map) {
            // A level map of standable cells (the common case: an arena): every window is flat at
            // `h`, the only hazards are the border cells, and the nearest border cell lies straight
            // across to the nearest edge.
            lo = vec![h; nx * ny];
            hi = vec![h; nx * ny];
            swing_hi = vec![h; nx * ny];
            clearance_mm = (0..nx * ny)
                .map(|i| {
                    let (ix, iy) = (i % nx, i / nx);
                    let d = ix.min(iy).min(nx - 1 - ix).min(ny - 1 - iy) as f32;
                    clearance_of(d * d)
                })
                .collect();
        } else {
            let standable = |i: usize, blocked: i16| {
                if map.kind[i] == CellKind::Standable { map.height_mm[i] } else { blocked }
            };
            let mut filter = WindowFilter::new(nx, ny);
            swing_hi = filter.run(|i| standable(i, HI_BLOCKED), swing_window, true);
            hi = filter.run(|i| standable(i, HI_BLOCKED), window, true);
            lo = filter.run(|i| standable(i, LO_BLOCKED), window, false);
            drop(filter);
            let hazard = hazard_mask(map, tol_mm);
            clearance_mm = distance_transform(&hazard, nx, ny).into_iter().map(clearance_of).collect();
        }
        // Windows clipped by the map border would miss the wall beyond it.
        block_border(&mut lo, nx, ny, window, LO_BLOCKED);
        block_border(&mut hi, nx, ny, window, HI_BLOCKED);
        block_border(&mut swing_hi, nx, ny, swing_window, HI_BLOCKED);
        let runs = row_runs(map);
        let has_unknown = map.kind.contains(&CellKind::Unknown);
        Terrain { map, window, tol_mm, win_lo: lo, win_hi: hi, swing_hi, swing_window, clearance_mm, runs, has_unknown }
    }

    /// The run of cell `i` (see `runs`): cells `i .. i + run` have its kind and height.
    #[inline]
    pub fn run(&self, i: usize) -> usize {
        self.runs[i] as usize
    }

    /// The surface height (mm) if everything within the window around `(x, y)` is standable and
    /// flat within the tolerance; `None` means "look closer", not "invalid".
    #[inline]
    pub fn flat_window(&self, x: f64, y: f64) -> Option<i16> {
        self.flat_window_at(self.cell(x, y))
    }

    /// The cell index of `(x, y)` ([`GridMap::cell_of`]), for several lookups at one point.
    #[inline]
    pub fn cell(&self, x: f64, y: f64) -> Option<usize> {
        self.map.cell_of(x, y).map(|(ix, iy)| iy * self.map.nx + ix)
    }

    /// Starts loading cell `cell`'s terrain window (see [`super::prefetch`]).
    #[inline]
    pub fn prefetch_window(&self, cell: usize) {
        if let (Some(lo), Some(hi)) = (self.win_lo.get(cell), self.win_hi.get(cell)) {
            super::prefetch(lo);
            super::prefetch(hi);
        }
    }

    /// [`Terrain::flat_window`] at the point of [`Terrain::cell`] `cell`.
    #[inline]
    pub fn flat_window_at(&self, cell: Option<usize>) -> Option<i16> {
        if !self.map.bounded {
            return Some(0);
        }
        let i = cell?;
        let (lo, hi) = (self.win_lo[i], self.win_hi[i]);
        (lo != LO_BLOCKED && hi != HI_BLOCKED && hi - lo <= self.tol_mm).then_some(hi)
    }

    /// The cell holding `(x, y)` on a bounded map, by a multiplication with `per_cell` (`1 /
    /// resolution`) instead of [`GridMap::cell_of`]'s division: for lookups many to a check. On a
    /// cell boundary it may pick the neighbour, which the window checks along a path tolerate
    /// (their cover has a cell to spare).
    #[inline]
    pub fn cell_by(&self, per_cell: f64, x: f64, y: f64) -> Option<usize> {
        let (fx, fy) = ((x - self.map.origin[0]) * per_cell, (y - self.map.origin[1]) * per_cell);
        if !(fx >= 0.0 && fy >= 0.0) {
            return None;
        }
        let (ix, iy) = (fx as i64 as usize, fy as i64 as usize);
        (ix < self.map.nx && iy < self.map.ny).then_some(iy * self.map.nx + ix)
    }

    /// [`Terrain::window_high`] and [`Terrain::swing_high`] of the cell [`Terrain::cell_by`] found
    /// (of a bounded map).
    #[inline]
    pub fn highs_at(&self, cell: Option<usize>) -> (i16, i16) {
        cell.map_or((HI_BLOCKED, HI_BLOCKED), |i| (self.win_hi[i], self.swing_hi[i]))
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
        self.clearance_at(self.cell(x, y))
    }

    /// [`Terrain::clearance`] at the point of [`Terrain::cell`] `cell`.
    #[inline]
    pub fn clearance_at(&self, cell: Option<usize>) -> f64 {
        if !self.map.bounded {
            return 65.0;
        }
        match cell {
            Some(i) => self.clearance_mm[i] as f64 / 1000.0,
            None => 0.0,
        }
    }

    pub fn memory_bytes(&self) -> usize {
        self.win_lo.len() * 2
            + self.win_hi.len() * 2
            + self.swing_hi.len() * 2
            + self.clearance_mm.len() * 2
            + self.runs.len()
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

/// Per cell, the length of the run of cells from it rightwards along its row with its kind and
/// height, capped at 255 (a longer run is taken in pieces).
fn row_runs(map: &GridMap) -> Vec<u8> {
    let mut runs = vec![1u8; map.nx * map.ny];
    for iy in 0..map.ny {
        let row = iy * map.nx;
        for i in (row..row + map.nx.saturating_sub(1)).rev() {
            if map.kind[i] == map.kind[i + 1] && map.height_mm[i] == map.height_mm[i + 1] {
                runs[i] = runs[i + 1].saturating_add(1);
            }
        }
    }
    runs
}

/// Set the cells within `k` of the border to `blocked`.
fn block_border(v: &mut [i16], nx: usize, ny: usize, k: usize, blocked: i16) {
    for iy in 0..ny {
        let row = &mut v[iy * nx..(iy + 1) * nx];
        if iy < k || iy + k >= ny {
            row.fill(blocked);
        } else {
            let edge = k.min(nx);
            row[..edge].fill(blocked);
            row[nx.saturating_sub(k)..].fill(blocked);
        }
    }
}

/// The common height (mm) if every cell is standable at one height.
fn uniform_height(map: &GridMap) -> Option<i16> {
    let h = *map.height_mm.first()?;
    (map.kind.iter().all(|k| *k == CellKind::Standable) && map.height_mm.iter().all(|&z| z == h)).then_some(h)
}

/// Square-window min/max filter (window of half-size `k`, clamped to the grid) by the van
/// Herk–Gil-Werman scheme, separably: a row pass, then a column pass over strips of whole rows
/// (contiguous, cache-friendly), in place. About three comparisons per cell and pass, whatever
/// `k`; memory: the output plus two strip buffers.
struct WindowFilter {
    nx: usize,
    ny: usize,
    /// Block prefix and suffix extrema of the padded sequence (rows of a strip for the column pass).
    prefix: Vec<i16>,
    suffix: Vec<i16>,
    row: Vec<i16>,
    strip: Vec<i16>,
}

/// Columns per strip of the column pass.
const STRIP: usize = 256;

impl WindowFilter {
    fn new(nx: usize, ny: usize) -> WindowFilter {
        WindowFilter { nx, ny, prefix: Vec::new(), suffix: Vec::new(), row: Vec::new(), strip: Vec::new() }
    }

    /// The filtered grid of `value(cell index)`.
    fn run(&mut self, value: impl Fn(usize) -> i16, k: usize, max: bool) -> Vec<i16> {
        let (nx, ny) = (self.nx, self.ny);
        let mut out = vec![0i16; nx * ny];
        for iy in 0..ny {
            self.row.clear();
            self.row.extend((iy * nx..(iy + 1) * nx).map(&value));
            vhgw_1d(&self.row, &mut out[iy * nx..(iy + 1) * nx], k, max, &mut self.prefix, &mut self.suffix);
        }
        for x0 in (0..nx).step_by(STRIP) {
            let w = STRIP.min(nx - x0);
            self.strip.clear();
            for iy in 0..ny {
                self.strip.extend_from_slice(&out[iy * nx + x0..iy * nx + x0 + w]);
            }
            let mut filtered = std::mem::take(&mut self.row);
            filtered.clear();
            filtered.resize(w * ny, 0);
            vhgw(&self.strip, &mut filtered, ny, w, k, max, &mut self.prefix, &mut self.suffix);
            for iy in 0..ny {
                out[iy * nx + x0..iy * nx + x0 + w].copy_from_slice(&filtered[iy * w..(iy + 1) * w]);
            }
            self.row = filtered;
        }
        out
    }
}

/// [`vhgw`] over single values (the row pass), with block loops and no per-item slicing.
fn vhgw_1d(input: &[i16], out: &mut [i16], k: usize, max: bool, padded: &mut Vec<i16>, blocks: &mut Vec<i16>) {
    if max {
        vhgw_1d_with(input, out, k, i16::MIN, i16::max, padded, blocks)
    } else {
        vhgw_1d_with(input, out, k, i16::MAX, i16::min, padded, blocks)
    }
}

#[inline(always)]
fn vhgw_1d_with(
    input: &[i16],
    out: &mut [i16],
    k: usize,
    identity: i16,
    pick: impl Fn(i16, i16) -> i16,
    padded: &mut Vec<i16>,
    blocks: &mut Vec<i16>,
) {
    let n = input.len();
    if n == 0 {
        return;
    }
    let w = 2 * k + 1;
    let len = (n + 2 * k).div_ceil(w) * w;
    padded.clear();
    padded.resize(k, identity);
    padded.extend_from_slice(input);
    padded.resize(len, identity);
    // `blocks` holds the prefix extrema in its first half and the suffix extrema in its second.
    blocks.clear();
    blocks.resize(2 * len, identity);
    let (prefix, suffix) = blocks.split_at_mut(len);
    for ((p, s), v) in prefix.chunks_exact_mut(w).zip(suffix.chunks_exact_mut(w)).zip(padded.chunks_exact(w)) {
        let mut acc = identity;
        for (pj, &x) in p.iter_mut().zip(v) {
            acc = pick(acc, x);
            *pj = acc;
        }
        let mut acc = identity;
        for (sj, &x) in s.iter_mut().zip(v).rev() {
            acc = pick(acc, x);
            *sj = acc;
        }
    }
    for ((o, &a), &b) in out.iter_mut().zip(&suffix[..n]).zip(&prefix[w - 1..w - 1 + n]) {
        *o = pick(a, b);
    }
}

/// One van Herk–Gil-Werman pass over `n` items of `stride` values each (item `j` is
/// `input[j * stride..(j + 1) * stride]`, compared value by value): `out[i]` = the extreme over
/// items `i - k ..= i + k` clamped to `0..n`. The sequence is padded with `k` identity items on
/// each side and cut into blocks of `w = 2k + 1`; the window starting at padded index `i` is
/// then the suffix of its block from `i` joined with the prefix of the next block up to `i + w - 1`.
#[allow(clippy::too_many_arguments)]
fn vhgw(
    input: &[i16],
    out: &mut [i16],
    n: usize,
    stride: usize,
    k: usize,
    max: bool,
    prefix: &mut Vec<i16>,
    suffix: &mut Vec<i16>,
) {
    if n == 0 || stride == 0 {
        return;
    }
    let w = 2 * k + 1;
    let identity = if max { i16::MIN } else { i16::MAX };
    let pick = |a: i16, b: i16| if max { a.max(b) } else { a.min(b) };
    // Padded length, rounded up to whole blocks.
    let len = (n + 2 * k).div_ceil(w) * w;
    let item =
        |j: usize| -> Option<&[i16]> { (j >= k && j - k < n).then(|| &input[(j - k) * stride..(j - k + 1) * stride]) };
    prefix.clear();
    prefix.resize(len * stride, identity);
    suffix.clear();
    suffix.resize(len * stride, identity);
    for j in 0..len {
        let dst = j * stride..(j + 1) * stride;
        let carry = j % w != 0;
        if let Some(src) = item(j) {
            if carry {
                let (done, rest) = prefix.split_at_mut(j * stride);
                let prev = &done[(j - 1) * stride..];
                for ((d, &p), &x) in rest[..stride].iter_mut().zip(prev).zip(src) {
                    *d = pick(p, x);
                }
            } else {
                prefix[dst].copy_from_slice(src);
            }
        } else if carry {
            prefix.copy_within((j - 1) * stride..j * stride, j * stride);
        }
    }
    for j in (0..len).rev() {
        let dst = j * stride..(j + 1) * stride;
        let carry = (j + 1) % w != 0;
        if let Some(src) = item(j) {
            if carry {
                let (head, tail) = suffix.split_at_mut((j + 1) * stride);
                for ((d, &p), &x) in head[j * stride..].iter_mut().zip(&tail[..stride]).zip(src) {
                    *d = pick(p, x);
                }
            } else {
                suffix[dst].copy_from_slice(src);
            }
        } else if carry {
            suffix.copy_within((j + 1) * stride..(j + 2) * stride, j * stride);
        }
    }
    // Output i covers padded indices i ..= i + 2k.
    for i in 0..n {
        let s = &suffix[i * stride..(i + 1) * stride];
        let p = &prefix[(i + w - 1) * stride..(i + w) * stride];
        for ((o, &a), &b) in out[i * stride..(i + 1) * stride].iter_mut().zip(s).zip(p) {
            *o = pick(a, b);
        }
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

    /// A small random map (pseudo-random heights, obstacles, unknown cells).
    fn random_map(nx: usize, ny: usize, seed: u64) -> GridMap {
        let mut x = seed;
        let mut next = move || {
            x = x.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
            (x >> 33) as u32
        };
        let mut height_mm = Vec::new();
        let mut kind = Vec::new();
        for _ in 0..nx * ny {
            let r = next() % 100;
            kind.push(match r {
                0..=5 => CellKind::Obstacle,
                6..=7 => CellKind::Unknown,
                _ => CellKind::Standable,
            });
            // Mostly level patches with a few steps, so flat windows occur.
            height_mm.push(if next() % 7 == 0 { (next() % 60) as i16 } else { 20 });
        }
        GridMap { name: "random".into(), origin: [0.0, 0.0], resolution: 0.01, nx, ny, bounded: true, height_mm, kind }
    }

    /// The precomputation by definition: every window read cell by cell, every distance by a
    /// scan over all hazard cells.
    fn brute_force(map: &GridMap, k: usize, ks: usize, tol_mm: i16) -> (Vec<i16>, Vec<i16>, Vec<i16>, Vec<u16>) {
        let (nx, ny) = (map.nx, map.ny);
        let standable = |i: usize| map.kind[i] == CellKind::Standable;
        let window = |ix: usize, iy: usize, k: usize, max: bool| {
            if ix < k || iy < k || ix + k >= nx || iy + k >= ny {
                return if max { HI_BLOCKED } else { LO_BLOCKED };
            }
            let mut v = if max { i16::MIN } else { i16::MAX };
            for jy in iy - k..=iy + k {
                for jx in ix - k..=ix + k {
                    let i = jy * nx + jx;
                    let z = if standable(i) {
                        map.height_mm[i]
                    } else if max {
                        HI_BLOCKED
                    } else {
                        LO_BLOCKED
                    };
                    v = if max { v.max(z) } else { v.min(z) };
                }
            }
            v
        };
        let hazard = hazard_mask(map, tol_mm);
        let (mut lo, mut hi, mut sw, mut cl) = (vec![], vec![], vec![], vec![]);
        for iy in 0..ny {
            for ix in 0..nx {
                lo.push(window(ix, iy, k, false));
                hi.push(window(ix, iy, k, true));
                sw.push(window(ix, iy, ks, true));
                let mut best = f32::INFINITY;
                for (j, h) in hazard.iter().enumerate() {
                    if *h {
                        let (dx, dy) = (ix as f32 - (j % nx) as f32, iy as f32 - (j / nx) as f32);
                        best = best.min(dx * dx + dy * dy);
                    }
                }
                cl.push(((best as f64).sqrt() * map.resolution * 1000.0).min(65_000.0) as u16);
            }
        }
        (lo, hi, sw, cl)
    }

    #[test]
    fn precomputation_matches_brute_force_on_random_maps() {
        for (seed, nx, ny, radius, swing) in
            [(1u64, 23, 17, 0.03, 0.01), (2, 9, 31, 0.05, 0.02), (3, 40, 40, 0.04, 0.0), (4, 6, 6, 0.02, 0.01)]
        {
            let map = random_map(nx, ny, seed);
            let t = Terrain::new(&map, radius, swing, 0.005);
            let (lo, hi, sw, cl) = brute_force(&map, t.window, t.swing_window, t.tol_mm);
            assert_eq!(t.win_lo, lo, "seed {seed}: window minimum");
            assert_eq!(t.win_hi, hi, "seed {seed}: window maximum");
            assert_eq!(t.swing_hi, sw, "seed {seed}: swing window maximum");
            assert_eq!(t.clearance_mm, cl, "seed {seed}: clearance");
        }
    }

    #[test]
    fn level_map_shortcut_matches_brute_force() {
        let mut map = random_map(37, 29, 5);
        map.kind.iter_mut().for_each(|k| *k = CellKind::Standable);
        map.height_mm.iter_mut().for_each(|z| *z = 40);
        let t = Terrain::new(&map, 0.05, 0.02, 0.005);
        let (lo, hi, sw, cl) = brute_force(&map, t.window, t.swing_window, t.tol_mm);
        assert_eq!((t.win_lo, t.win_hi, t.swing_hi, t.clearance_mm), (lo, hi, sw, cl));
    }

    #[test]
    fn van_herk_matches_a_clamped_window_for_every_size() {
        // Small, and wider than a strip of the column pass.
        for (nx, ny, ks) in [(11, 7, 0..9), (2 * STRIP + 37, 6, 0..4)] {
            check_window_filter(nx, ny, ks);
        }
    }

    fn check_window_filter(nx: usize, ny: usize, ks: std::ops::Range<usize>) {
        let base: Vec<i16> = (0..nx * ny).map(|i| ((i * 37) % 19) as i16 - 5).collect();
        let mut filter = WindowFilter::new(nx, ny);
        for k in ks {
            let hi = filter.run(|i| base[i], k, true);
            let lo = filter.run(|i| base[i], k, false);
            for iy in 0..ny {
                for ix in 0..nx {
                    let (mut mx, mut mn) = (i16::MIN, i16::MAX);
                    for jy in iy.saturating_sub(k)..=(iy + k).min(ny - 1) {
                        for jx in ix.saturating_sub(k)..=(ix + k).min(nx - 1) {
                            mx = mx.max(base[jy * nx + jx]);
                            mn = mn.min(base[jy * nx + jx]);
                        }
                    }
                    assert_eq!(hi[iy * nx + ix], mx, "k {k} ({ix},{iy})");
                    assert_eq!(lo[iy * nx + ix], mn, "k {k} ({ix},{iy})");
                }
            }
        }
    }
}
