//! World model: height grid maps from mission declarations or ROS map_server files.
//!
//! A [`GridMap`] is a row-major grid of cells (`ix` along +x, `iy` along +y, cell `(0, 0)` at the
//! map's lower-left corner `origin`), each with a surface height (world z, stored in millimetres)
//! and a [`CellKind`]. Without a map declaration the world is [`GridMap::flat`], an unbounded flat
//! floor at z = 0 on which every foothold is standable.
//!
//! What the footstep search needs from the map beyond the raw cells (window height ranges, the
//! distance transform) is precomputed once per map and robot in [`terrain::Terrain`].

// Diagnostics are the project's one error type (136 B); these are cold paths.
#![allow(clippy::result_large_err)]

pub mod features;
pub mod map_server;
pub mod terrain;

use language::Diagnostic;
use language::ir::MapDecl;
use std::path::Path;

/// Largest number of cells a map may have (a 30 m × 15 m map at 0.005 m is 18 M cells).
pub const MAX_CELLS: usize = 20_000_000;

/// What a cell is, for standing and for pictures.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[repr(u8)]
pub enum CellKind {
    /// The floor, a platform top or a stair tread: a sole may rest here.
    Standable = 0,
    /// A declared obstacle (box, strip, polygon) or an occupied map_server cell.
    Obstacle = 1,
    /// A map_server cell of unknown occupancy: never stood on, never stepped over.
    Unknown = 2,
}

/// Height given to out-of-map and unknown cells: nothing can stand on or step over them.
pub const WALL_MM: i16 = i16::MAX;

/// A height grid map. Sizes: `nx * ny` cells of `resolution` metres.
#[derive(Clone, Debug)]
pub struct GridMap {
    pub name: String,
    /// World position of the lower-left corner of cell (0, 0) (m).
    pub origin: [f64; 2],
    /// Cell size (m).
    pub resolution: f64,
    pub nx: usize,
    pub ny: usize,
    /// False for the unbounded flat floor (no cells are stored).
    pub bounded: bool,
    /// Surface height of each cell, world z in millimetres, row-major (`iy * nx + ix`).
    pub height_mm: Vec<i16>,
    pub kind: Vec<CellKind>,
}

impl GridMap {
    /// The world without a map: an infinite flat floor at z = 0, standable everywhere.
    pub fn flat() -> GridMap {
        GridMap {
            name: "floor".into(),
            origin: [0.0, 0.0],
            resolution: 0.01,
            nx: 0,
            ny: 0,
            bounded: false,
            height_mm: Vec::new(),
            kind: Vec::new(),
        }
    }

    /// A bounded map of flat, standable floor (z = 0).
    pub fn new_floor(name: &str, origin: [f64; 2], resolution: f64, nx: usize, ny: usize) -> GridMap {
        GridMap {
            name: name.into(),
            origin,
            resolution,
            nx,
            ny,
            bounded: true,
            height_mm: vec![0; nx * ny],
            kind: vec![CellKind::Standable; nx * ny],
        }
    }

    /// Build the grid a mission declares: its features, or a map_server file with the features
    /// drawn on top. `read` returns a file's bytes (the CLI passes `std::fs::read`; tests may
    /// serve files from memory).
    pub fn from_decl(decl: &MapDecl, read: &dyn Fn(&Path) -> std::io::Result<Vec<u8>>) -> Result<GridMap, Diagnostic> {
        let mut map = match &decl.file {
            Some(file) => map_server::load(&decl.name, file, read)?,
            None => {
                let res = decl.resolution;
                let ok = res.is_finite()
                    && res > 0.0
                    && decl.size.iter().all(|s| s.is_finite() && *s > 0.0)
                    && decl.origin.iter().all(|o| o.is_finite());
                if !ok {
                    return Err(Diagnostic::error(
                        "E0402",
                        format!("map `{}` has a non-positive size or resolution", decl.name),
                        decl.span,
                        "this map",
                    ));
                }
                let nx = (decl.size[0] / res - 1e-9).ceil().max(1.0);
                let ny = (decl.size[1] / res - 1e-9).ceil().max(1.0);
                if nx * ny > MAX_CELLS as f64 {
                    return Err(too_large(decl, nx * ny));
                }
                GridMap::new_floor(&decl.name, decl.origin, res, nx as usize, ny as usize)
            }
        };
        features::draw_all(&mut map, &decl.features)?;
        Ok(map)
    }

    /// Cell containing world point `(x, y)`, or `None` outside the map (always `None` when unbounded).
    #[inline]
    pub fn cell_of(&self, x: f64, y: f64) -> Option<(usize, usize)> {
        if !self.bounded {
            return None;
        }
        let fx = (x - self.origin[0]) / self.resolution;
        let fy = (y - self.origin[1]) / self.resolution;
        if fx < 0.0 || fy < 0.0 {
            return None;
        }
        // Through i64, the cheaper conversion: the same index for every non-negative value (and
        // NaN: 0), or one as far beyond the map.
        let (ix, iy) = (fx as i64 as usize, fy as i64 as usize);
        (ix < self.nx && iy < self.ny).then_some((ix, iy))
    }

    /// World centre of cell `(ix, iy)`.
    #[inline]
    pub fn cell_center(&self, ix: usize, iy: usize) -> (f64, f64) {
        (self.origin[0] + (ix as f64 + 0.5) * self.resolution, self.origin[1] + (iy as f64 + 0.5) * self.resolution)
    }

    /// Height (mm) and kind at a world point; outside a bounded map: an unknown wall.
    #[inline]
    pub fn sample(&self, x: f64, y: f64) -> (i16, CellKind) {
        if !self.bounded {
            return (0, CellKind::Standable);
        }
        match self.cell_of(x, y) {
            Some((ix, iy)) => {
                let i = iy * self.nx + ix;
                (self.height_mm[i], self.kind[i])
            }
            None => (WALL_MM, CellKind::Unknown),
        }
    }

    /// Surface height (m) at a world point (the wall height outside the map).
    pub fn height_at(&self, x: f64, y: f64) -> f64 {
        self.sample(x, y).0 as f64 / 1000.0
    }

    /// World extent `[x0, y0, x1, y1]` (m); `None` when unbounded.
    pub fn extent(&self) -> Option<[f64; 4]> {
        self.bounded.then(|| {
            [
                self.origin[0],
                self.origin[1],
                self.origin[0] + self.nx as f64 * self.resolution,
                self.origin[1] + self.ny as f64 * self.resolution,
            ]
        })
    }

    /// Bytes held by the cells (heights + kinds).
    pub fn memory_bytes(&self) -> usize {
        self.height_mm.len() * 2 + self.kind.len()
    }
}

fn too_large(decl: &MapDecl, cells: f64) -> Diagnostic {
    Diagnostic::error(
        "E0402",
        format!("map `{}` would have {cells:.0} cells, more than the limit of {MAX_CELLS}", decl.name),
        decl.span,
        "this map",
    )
    .with_help("use a coarser resolution or a smaller extent")
}

/// Metres to the stored millimetre heights, saturating.
pub fn mm(z: f64) -> i16 {
    (z * 1000.0).round().clamp(-32_000.0, 32_000.0) as i16
}

/// Asks the CPU to start loading the cache line holding `value` (a hint: nothing changes but
/// when the line arrives). The search looks up tables far larger than the caches, a few lines
/// per successor; started together, those loads overlap instead of waiting one after another.
#[inline(always)]
#[allow(unsafe_code)]
pub fn prefetch<T>(value: &T) {
    #[cfg(target_arch = "x86_64")]
    // SAFETY: a prefetch only hints at an address, here of a live reference; it never faults.
    unsafe {
        std::arch::x86_64::_mm_prefetch(value as *const T as *const i8, std::arch::x86_64::_MM_HINT_T0);
    }
    #[cfg(not(target_arch = "x86_64"))]
    let _ = value;
}
