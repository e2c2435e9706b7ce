//! ROS map_server maps: a small YAML file plus a PGM occupancy image (P5 binary or P2 ASCII).
//!
//! Semantics follow map_server's "trinary" mode: with `negate: 0` a pixel value `v` of an image
//! with maximum `m` has occupancy `p = (m - v) / m` (`p = v / m` with `negate: 1`); `p >
//! occupied_thresh` is occupied, `p < free_thresh` is free, anything between is unknown. Image
//! row 0 is the top of the map (largest y); `origin` is the world pose of the lower-left pixel
//! (its yaw must be 0). An optional height image of the same size maps `0..=max` to
//! `0..=max_height` metres for free and occupied cells; without it free cells are floor (z = 0)
//! and occupied cells stand `max_height` high. Unknown cells are walls: never stood on or crossed.

// Diagnostics are the project's one error type (136 B); these are cold paths.
#![allow(clippy::result_large_err)]

use super::{CellKind, GridMap, MAX_CELLS, WALL_MM, mm};
use language::ir::MapFile;
use language::{Diagnostic, Span};
use std::path::{Path, PathBuf};

/// The fields of a map_server YAML this loader uses.
#[derive(Clone, Debug, PartialEq)]
pub struct MapYaml {
    pub image: PathBuf,
    pub resolution: f64,
    pub origin: [f64; 3],
    pub negate: bool,
    pub occupied_thresh: f64,
    pub free_thresh: f64,
}

/// A decoded grey image, row 0 at the top.
#[derive(Clone, Debug, PartialEq)]
pub struct Pgm {
    pub width: usize,
    pub height: usize,
    pub maxval: u16,
    pub pixels: Vec<u16>,
}

pub fn load(
    name: &str,
    file: &MapFile,
    read: &dyn Fn(&Path) -> std::io::Result<Vec<u8>>,
) -> Result<GridMap, Diagnostic> {
    let err = |msg: String| Diagnostic::error("E0401", msg, file.span, "map file named here");
    let yaml_bytes = read(&file.yaml).map_err(|e| err(format!("cannot read map `{}`: {e}", file.yaml.display())))?;
    let yaml_text = String::from_utf8_lossy(&yaml_bytes);
    let yaml = parse_yaml(&yaml_text).map_err(|e| err(format!("map `{}`: {e}", file.yaml.display())))?;
    let dir = file.yaml.parent().unwrap_or(Path::new("."));
    let image_path = if yaml.image.is_absolute() { yaml.image.clone() } else { dir.join(&yaml.image) };
    let image = read_pgm(&image_path, read, file.span)?;
    let heights = match &file.heights {
        Some(p) => {
            let h = read_pgm(p, read, file.span)?;
            if (h.width, h.height) != (image.width, image.height) {
                return Err(err(format!(
                    "height image `{}` is {}×{}, the occupancy image is {}×{}",
                    p.display(),
                    h.width,
                    h.height,
                    image.width,
                    image.height
                )));
            }
            Some(h)
        }
        None => None,
    };
    if !(file.max_height.is_finite() && file.max_height >= 0.0) {
        return Err(err("map file max_height must be a finite, non-negative length".into()));
    }
    if image.width * image.height > MAX_CELLS {
        return Err(err(format!("map image has {} cells, more than {MAX_CELLS}", image.width * image.height)));
    }
    Ok(to_grid(name, &yaml, &image, heights.as_ref(), file.max_height))
}

fn read_pgm(path: &Path, read: &dyn Fn(&Path) -> std::io::Result<Vec<u8>>, span: Span) -> Result<Pgm, Diagnostic> {
    let bytes = read(path).map_err(|e| {
        Diagnostic::error(
            "E0401",
            format!("cannot read map image `{}`: {e}", path.display()),
            span,
            "map file named here",
        )
    })?;
    parse_pgm(&bytes).map_err(|e| {
        Diagnostic::error("E0401", format!("map image `{}`: {e}", path.display()), span, "map file named here")
            .with_help("map_server images must be PGM (P5 binary or P2 ASCII)")
    })
}

/// The grid of a map_server map (trinary interpretation, see the module docs).
pub fn to_grid(name: &str, yaml: &MapYaml, image: &Pgm, heights: Option<&Pgm>, max_height: f64) -> GridMap {
    let (nx, ny) = (image.width, image.height);
    let mut map = GridMap::new_floor(name, [yaml.origin[0], yaml.origin[1]], yaml.resolution, nx, ny);
    let m = image.maxval.max(1) as f64;
    for row in 0..ny {
        let iy = ny - 1 - row;
        for ix in 0..nx {
            let v = image.pixels[row * nx + ix] as f64;
            let p = if yaml.negate { v / m } else { (m - v) / m };
            let layer = heights.map(|h| h.pixels[row * nx + ix] as f64 / h.maxval.max(1) as f64 * max_height);
            let i = iy * nx + ix;
            if p > yaml.occupied_thresh {
                map.kind[i] = CellKind::Obstacle;
                map.height_mm[i] = mm(layer.unwrap_or(max_height));
            } else if p < yaml.free_thresh {
                map.kind[i] = CellKind::Standable;
                map.height_mm[i] = mm(layer.unwrap_or(0.0));
            } else {
                map.kind[i] = CellKind::Unknown;
                map.height_mm[i] = WALL_MM;
            }
        }
    }
    map
}

/// Parse the flat `key: value` YAML map_server writes (comments, quotes and a `[a, b, c]` origin).
pub fn parse_yaml(text: &str) -> Result<MapYaml, String> {
    let mut image = None;
    let mut resolution = None;
    let mut origin = None;
    let mut negate = false;
    let mut occupied_thresh = 0.65;
    let mut free_thresh = 0.196;
    for (n, raw) in text.lines().enumerate() {
        let line = strip_comment(raw).trim();
        if line.is_empty() || line == "---" {
            continue;
        }
        let (key, value) = line.split_once(':').ok_or_else(|| format!("line {}: expected `key: value`", n + 1))?;
        let value = value.trim().trim_matches(|c| c == '"' || c == '\'');
        let num =
            |v: &str| v.trim().parse::<f64>().map_err(|_| format!("line {}: `{}` is not a number", n + 1, v.trim()));
        match key.trim() {
            "image" => image = Some(PathBuf::from(value)),
            "resolution" => resolution = Some(num(value)?),
            "origin" => {
                let inner = value.trim_start_matches('[').trim_end_matches(']');
                let parts: Vec<f64> = inner.split(',').map(num).collect::<Result<_, _>>()?;
                if parts.len() != 3 {
                    return Err(format!("line {}: origin needs three numbers [x, y, yaw]", n + 1));
                }
                origin = Some([parts[0], parts[1], parts[2]]);
            }
            "negate" => negate = num(value)? != 0.0,
            "occupied_thresh" => occupied_thresh = num(value)?,
            "free_thresh" => free_thresh = num(value)?,
            _ => {} // mode, cost scaling and future keys do not change the trinary grid
        }
    }
    let image = image.ok_or("missing `image`")?;
    let resolution = resolution.ok_or("missing `resolution`")?;
    let origin = origin.ok_or("missing `origin`")?;
    if !(resolution.is_finite() && resolution > 0.0) {
        return Err("resolution must be positive".into());
    }
    if !origin.iter().all(|v| v.is_finite()) {
        return Err("origin must be finite".into());
    }
    if origin[2].abs() > 1e-9 {
        return Err("a rotated origin (non-zero yaw) is not supported".into());
    }
    if !(0.0..=1.0).contains(&free_thresh) || !(0.0..=1.0).contains(&occupied_thresh) || free_thresh > occupied_thresh {
        return Err("thresholds must satisfy 0 <= free_thresh <= occupied_thresh <= 1".into());
    }
    Ok(MapYaml { image, resolution, origin, negate, occupied_thresh, free_thresh })
}

fn strip_comment(line: &str) -> &str {
    match line.find('#') {
        Some(i) => &line[..i],
        None => line,
    }
}

/// Decode a PGM (P5 with 8- or 16-bit samples, or P2).
pub fn parse_pgm(bytes: &[u8]) -> Result<Pgm, String> {
    let mut pos = 0usize;
    let magic = header_token(bytes, &mut pos).ok_or("empty file")?;
    let binary = match magic.as_str() {
        "P5" => true,
        "P2" => false,
        other => return Err(format!("unsupported image type `{other}`")),
    };
    let mut field = |what: &str| -> Result<usize, String> {
        let t = header_token(bytes, &mut pos).ok_or(format!("truncated header (no {what})"))?;
        t.parse::<usize>().map_err(|_| format!("bad {what} `{t}`"))
    };
    let width = field("width")?;
    let height = field("height")?;
    let maxval = field("maxval")?;
    if width == 0 || height == 0 || maxval == 0 || maxval > 65535 {
        return Err("width, height and maxval must be positive (maxval ≤ 65535)".into());
    }
    let n = width.checked_mul(height).filter(|n| *n <= MAX_CELLS).ok_or("image too large")?;
    let mut pixels = Vec::with_capacity(n);
    if binary {
        pos += 1; // the single whitespace after maxval
        let wide = maxval > 255;
        let need = n * if wide { 2 } else { 1 };
        let data = bytes.get(pos..pos + need).ok_or("truncated pixel data")?;
        if wide {
            pixels.extend(data.chunks_exact(2).map(|c| u16::from_be_bytes([c[0], c[1]])));
        } else {
            pixels.extend(data.iter().map(|b| *b as u16));
        }
    } else {
        while pixels.len() < n {
            let t = header_token(bytes, &mut pos).ok_or("truncated pixel data")?;
            pixels.push(t.parse::<u16>().map_err(|_| format!("bad pixel `{t}`"))?);
        }
    }
    if pixels.iter().any(|p| *p as usize > maxval) {
        return Err("a pixel exceeds maxval".into());
    }
    Ok(Pgm { width, height, maxval: maxval as u16, pixels })
}

/// Next whitespace-separated header token, skipping `#` comments.
fn header_token(bytes: &[u8], pos: &mut usize) -> Option<String> {
    loop {
        while *pos < bytes.len() && bytes[*pos].is_ascii_whitespace() {
            *pos += 1;
        }
        if *pos < bytes.len() && bytes[*pos] == b'#' {
            while *pos < bytes.len() && bytes[*pos] != b'\n' {
                *pos += 1;
            }
            continue;
        }
        break;
    }
    let start = *pos;
    while *pos < bytes.len() && !bytes[*pos].is_ascii_whitespace() {
        *pos += 1;
    }
    (start < *pos).then(|| String::from_utf8_lossy(&bytes[start..*pos]).into_owned())
}
